# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
One estimator fed one IMU sample at a time: what the live node and the offline replay both run.

It joins the input guard (:mod:`auv_attitude.core.estimation.input_guard`) and the estimator step
(:mod:`auv_attitude.core.estimation.kernel`) with the reset rules, in the ROS frames of the
samples
(FLU body, ENU world).  Because the node and ``auv-attitude replay`` (offline) call this same
class on the same samples in the same order, they produce the same estimates bit for bit.

Reset rules: a restarted stream (a large backwards jump of the stamps) starts over from the
launcher attitude, as at power-on.  A gap longer than ``max_gap`` (a sensor that paused, or
input dropped by a best-effort subscription) is **bridged** when the estimate before it was
valid and the first sample after it shows the sensor at rest (specific-force norm within
``init_norm_threshold`` of g, rate below ``init_rate_threshold``: the estimator's own test of
a stable sample) with an accelerometer tilt within ``input.gap_tilt_tolerance`` of the
estimate: the estimate goes on from that sample (nothing is integrated over the gap) and stays
valid.  Otherwise the attitude may have moved while nobody watched, and the estimator
re-initialises from a stable accelerometer window (``valid`` False until it has one), so a
gap never leaves a wrong estimate marked valid, and a good stream after it is estimated again.
"""

from __future__ import annotations

import dataclasses
import math
import types

from auv_attitude.core import compiled, frames
from auv_attitude.core.estimation import aot, attitude_covariance, common, estimators, kernel
from auv_attitude.core.estimation.input_guard import (GAP, GuardParams, InputGuard, RESET,
                                                      SensorRange, SKIP)
import numpy as np

_O_WACC, _O_WGYRO, _O_MAN = common.O_WACC, common.O_WGYRO, common.O_MAN
_O_VALID, _O_Q, _O_BIAS = common.O_VALID, common.O_Q, common.O_BIAS
_O_MAGS, _O_HSIG = common.O_MAGS, common.O_HSIG
_S_WLAST = common.S_WLAST
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


@dataclasses.dataclass(frozen=True)
class StreamResult:
    """
    What one accepted sample produced.

    ``q_enu_flu`` (4,) xyzw body FLU in world ENU (identity while not ``valid``);
    ``euler_enu`` (3,) REP 103 roll, pitch, yaw rad; ``q_world_flu`` and ``euler_world`` the
    same in the stream's ``world_frame`` (the ENU ones themselves for enu);
    ``w_accel``, ``w_gyro`` fusion weights;
    ``maneuver`` state (0 initialising, 1 high maneuver, 2 blending, 3 stable);
    ``reset`` None, 'restart' or 'gap' when this sample re-initialised the estimator;
    ``bridged`` True when this sample ended a gap and the estimate went on;
    ``mag_state`` the heading stage's (0 no measurement, 1 corrected by the field, 2 field
    disturbed: coasting) and ``heading_sigma`` its 1-sigma, rad;
    ``gyro_bias_flu`` (3,) the gyro bias the estimator removes, rad/s, FLU body (zeros for the
    methods that estimate none).
    """

    q_enu_flu: np.ndarray
    euler_enu: np.ndarray
    valid: bool
    w_accel: float
    w_gyro: float
    maneuver: int
    reset: str | None
    bridged: bool = False
    gyro_bias_flu: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    q_world_flu: np.ndarray | None = None
    euler_world: np.ndarray | None = None
    mag_state: int = 0
    heading_sigma: float = math.pi / math.sqrt(3.0)

    def __post_init__(self):
        """Take the ENU attitude as the world-frame one when none is given."""
        if self.q_world_flu is None:
            object.__setattr__(self, 'q_world_flu', self.q_enu_flu)
        if self.euler_world is None:
            object.__setattr__(self, 'euler_world', self.euler_enu)


_AOT = aot.load()


def compiled_path():
    """
    Return the compiled functions one message goes through.

    The ahead-of-time compiled module of these sources when it was built (no numba in the
    process: a node starts in a fraction of the time), else numba's functions (compiled, or
    loaded from numba's cache, when first called).

    :return: a namespace with ``step``, ``reset``, ``enu_pose``, ``world_pose``,
        ``cov_reset``, ``cov_update``, ``covariance``.
    """
    if _AOT is not None:
        return _AOT
    compiled.materialize()
    return types.SimpleNamespace(
        step=kernel.step, reset=kernel.reset, enu_pose=kernel.enu_pose,
        world_pose=kernel.world_pose, cov_reset=attitude_covariance.reset,
        cov_update=attitude_covariance.update, covariance=attitude_covariance.covariance)


def compiled_path_is_numba() -> bool:
    """Return whether the stream runs numba's functions (no ahead-of-time module)."""
    return _AOT is None


class StreamEstimator:
    """Run one estimator on a stream of samples, rejecting and counting bad ones."""

    def __init__(self, params: estimators.EstimatorParams, guard: GuardParams,
                 sensor: SensorRange | None = None, constant_dt: float = 0.0,
                 world_frame: str = 'enu'):
        """
        Start at the launcher attitude (or as ``params.init_mode`` says).

        :param params: estimator parameters.
        :param guard: input-check thresholds.
        :param sensor: the IMU's full-scale ranges (default: a common MEMS IMU's).
        :param constant_dt: s; > 0 integrates every accepted sample over this interval
            instead of the difference of the stamps (imu_tools' ``constant_dt``, for a
            sensor whose stamps jitter).  The stamps still order the samples and find the
            gaps.
        :param world_frame: the world frame of ``q_world_flu``, ``euler_world`` and
            :meth:`orientation_covariance` (imu_tools' ``world_frame``: enu, ned or nwu).
        """
        if not (math.isfinite(constant_dt) and constant_dt >= 0.0):
            raise ValueError(f'constant_dt {constant_dt!r}: expected a finite value >= 0')
        if world_frame not in frames.Q_WORLD_ENU:
            raise ValueError(f'world_frame {world_frame!r}: expected one of '
                             f'{", ".join(frames.Q_WORLD_ENU)}')
        self.world_frame = world_frame
        self._q_world = None if world_frame == 'enu' else frames.Q_WORLD_ENU[world_frame]
        self.constant_dt = float(constant_dt)
        self.params = params
        self.active = params
        self.guard = InputGuard(guard, sensor)
        self._valid = False  # whether the last estimate was valid
        self._k = compiled_path()
        self._p = kernel.pack_params(self.active)
        self._s = np.empty(kernel.N_STATE)
        self._out = np.empty(kernel.N_OUT)
        self._pose = np.empty(14)
        self._k.reset(self._p, self._s)
        self._cov = np.empty(attitude_covariance.N_MEMORY)  # the covariance model's memory
        self._cov_out = np.empty(9)
        self._k.cov_reset(self._p, self._cov, self.active.init_mode == 'accel_window')
        self.produced = 0

    @property
    def state(self) -> estimators.State:
        """Return (a copy of) the filter state as an R = 1 :class:`estimators.State`."""
        return estimators.State(self._s[None].copy(), self.active.method)

    @state.setter
    def state(self, state: estimators.State) -> None:
        self._s[:] = state.data[0]

    @property
    def counts(self) -> dict:
        """Return the input counters (accepted, each rejection, resets)."""
        return self.guard.counts

    def rejects(self) -> dict:
        """Return the non-zero rejection and reset counters."""
        return {k: v for k, v in self.guard.counts.items() if k != 'accepted' and v}

    @property
    def missing(self) -> int:
        """Return the samples that never arrived, from the stamps (see input_guard)."""
        return self.guard.missing

    def input_report(self) -> dict:
        """Return the input counters with ``missing`` and ``expected_rate`` (Hz, or None)."""
        rate = self.guard.expected_rate()
        return {**self.guard.counts, 'missing': self.guard.missing,
                'expected_rate': None if rate is None else round(rate, 6)}

    def _bridgeable(self, f_flu: np.ndarray, omega_flu: np.ndarray) -> bool:
        """Return whether a gap may be bridged: see the module docstring."""
        tolerance = self.guard.params.gap_tilt_tolerance
        if tolerance <= 0.0 or not self._valid:
            return False
        p = self.params
        fx, fy, fz = float(f_flu[0]), -float(f_flu[1]), -float(f_flu[2])  # FRD
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        w_norm = math.sqrt(sum(float(v) * float(v) for v in omega_flu))
        if (abs(f_norm - p.gravity) / p.gravity >= p.init_norm_threshold
                or w_norm >= p.init_rate_threshold):
            return False
        # At rest the specific force is -g: in FRD, -(third row of R(q_ned_frd)) * g.
        x, y, z, w = self._out[_O_Q:_O_Q + 4].tolist()
        px, py, pz = -2.0 * (x * z - w * y), -2.0 * (y * z + w * x), -(1.0 - 2.0 * (x * x + y * y))
        cos_angle = (px * fx + py * fy + pz * fz) / f_norm / math.sqrt(px * px + py * py + pz * pz)
        return math.acos(max(-1.0, min(1.0, cos_angle))) <= math.radians(tolerance)

    def set_params(self, params: estimators.EstimatorParams) -> None:
        """
        Use new (validated) parameters from the next sample on, keeping the filter state.

        :param params: the new parameters; the initialisation mode of the current track stays.
        """
        self.params = params
        self.active = dataclasses.replace(params, init_mode=self.active.init_mode)
        self._p = kernel.pack_params(self.active)

    def orientation_covariance(self) -> np.ndarray:
        """
        Return the orientation covariance of the last sample processed (REP 145's Imu field).

        From the estimator's own state (:mod:`auv_attitude.core.estimation.attitude_covariance`):
        rad^2, row-major (9,), about the axes of ``world_frame``, finite and positive definite.

        :return: (9,) rad^2.
        """
        self._k.covariance(self._p, self._s, self._cov, self._cov_out)
        if self._q_world is not None:
            return frames.rotate_covariance(self._q_world, self._cov_out)
        return self._cov_out.copy()

    def count_unreadable(self) -> None:
        """Count a sample that could not even be read (a malformed message)."""
        self.guard.counts['nonfinite'] += 1

    def process(self, t_ns: int, f_flu: np.ndarray, omega_flu: np.ndarray,
                mag_flu: np.ndarray | None = None) -> StreamResult | None:
        """
        Feed one sample.

        :param t_ns: measurement stamp, ns.
        :param f_flu: (3,) specific force, m/s^2, FLU body.
        :param omega_flu: (3,) body rate, rad/s, FLU body.
        :param mag_flu: (3,) magnetic field, tesla, FLU body, calibrated, when a magnetometer
            sample belongs to this sample (read with ``use_mag``), else None.
        :return: the estimate at this stamp, or None when the sample was rejected (counted).
        """
        action, dt = self.guard.check(t_ns, f_flu, omega_flu)
        if action == SKIP:
            return None
        reset = None
        bridged = False
        if action == GAP:
            dt = None  # nothing is integrated over a gap
            if self._bridgeable(f_flu, omega_flu):
                self.guard.counts['bridged'] += 1
                bridged = True
            else:
                self.guard.counts['resets'] += 1
                self.guard.last_reset_reason = 'gap'
                action = RESET
        if action == RESET:
            reset = self.guard.last_reset_reason
            self.active = (self.params if reset == 'restart'
                           else dataclasses.replace(self.params, init_mode='accel_window'))
            self._p = kernel.pack_params(self.active)
            self._k.reset(self._p, self._s)
            self._k.cov_reset(self._p, self._cov, self.active.init_mode == 'accel_window')
        if dt is not None and self.constant_dt > 0.0:
            dt = self.constant_dt
        lx, ly, lz = self._s[_S_WLAST:_S_WLAST + 3].tolist()  # the previous rate, FRD
        # The kernel's step for one run; FLU -> FRD is (x, -y, -z).
        out = self._out
        if mag_flu is None:
            mx = my = mz = math.nan
        else:
            mx, my, mz = float(mag_flu[0]), -float(mag_flu[1]), -float(mag_flu[2])
        self._k.step(self._p, self._s, float(f_flu[0]), -float(f_flu[1]), -float(f_flu[2]),
                     float(omega_flu[0]), -float(omega_flu[1]), -float(omega_flu[2]),
                     mx, my, mz, 0.0 if dt is None else float(dt), True, out)
        if self._q_world is None:
            self._k.enu_pose(out, self._pose)
        else:
            self._k.world_pose(out, self._q_world, self._pose)
        o = out.tolist()
        pose = self._pose[:7 if self._q_world is None else 14].tolist()
        valid, w_accel, w_gyro = o[_O_VALID] != 0.0, o[_O_WACC], o[_O_WGYRO]
        maneuver = int(o[_O_MAN])
        mag_state, heading_sigma = int(o[_O_MAGS]), o[_O_HSIG]
        if not all(map(math.isfinite, pose + [w_accel, w_gyro])):
            # Defence in depth: the core never produces this; if it did, start over and
            # report no estimate (no NaN may reach a message).
            self.guard.counts['resets'] += 1
            self._k.reset(self._p, self._s)
            self._k.cov_reset(self._p, self._cov, self.active.init_mode == 'accel_window')
            valid, w_accel, w_gyro = False, 0.0, 1.0
            maneuver = estimators.MANEUVER_INIT
            mag_state, heading_sigma = 0, math.pi / math.sqrt(3.0)
        self._k.cov_update(self._p, self._s, self._cov, valid, w_accel, float(f_flu[0]),
                           float(f_flu[1]), float(f_flu[2]), float(omega_flu[0]),
                           float(omega_flu[1]), float(omega_flu[2]), lx, -ly, -lz,
                           0.0 if dt is None else float(dt))
        self._valid = valid
        self.produced += 1
        q_world = euler_world = None
        if valid:
            q_enu_flu, euler_enu = np.array(pose[:4]), np.array(pose[4:7])
            if self._q_world is not None:
                q_world, euler_world = np.array(pose[7:11]), np.array(pose[11:14])
        else:
            q_enu_flu, euler_enu = _IDENTITY.copy(), np.zeros(3)
        bias = o[_O_BIAS:_O_BIAS + 3]
        return StreamResult(q_enu_flu=q_enu_flu, euler_enu=euler_enu, valid=valid,
                            w_accel=w_accel, w_gyro=w_gyro, maneuver=maneuver, reset=reset,
                            bridged=bridged,
                            gyro_bias_flu=np.array([bias[0], -bias[1], -bias[2]]),
                            q_world_flu=q_world, euler_world=euler_world,
                            mag_state=mag_state, heading_sigma=heading_sigma)


def warm() -> float:
    """
    Compile (or load from numba's cache) everything a node calls per message.

    :func:`auv_attitude.core.estimation.estimators.warm_kernel`, then this module's path with the
    orientation covariance model (compiled code of its own).

    :return: seconds it took.
    """
    import time
    t0 = time.perf_counter()
    estimators.warm_kernel()
    stream = StreamEstimator(estimators.EstimatorParams(method='improved'), GuardParams())
    for k in range(2):
        stream.process(k * 10_000_000, np.array([0.0, 0.0, 9.8]), np.zeros(3))
        stream.orientation_covariance()
    return time.perf_counter() - t0
