# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Attitude estimators for the launch phase (paper sections 4-6, eqs. (4)-(8)).

Conventions: body FRD, world NED, Euler ZYX (roll phi, pitch theta nose-up, yaw psi).
Inputs are the specific force ``f_frd`` in m/s^2 (a level vehicle at rest reads (0, 0, -g))
and the body rate ``omega_frd`` in rad/s.  Every array carries a leading run axis ``R``: the
ROS node feeds one sample at a time (:mod:`auv_attitude.core.estimation.stream`), the Monte Carlo
R = 500
runs at once (:func:`run`); both go through the one compiled step of
:mod:`auv_attitude.core.estimation.kernel`, so they give the same numbers.

Methods (:data:`METHODS`):

``accel``
    Tilt from the accelerometer, eq. (5) with atan2 so that |roll| > 90 deg keeps its
    quadrant: ``phi = atan2(-f_y, -f_z)``, ``theta = atan2(f_x, sqrt(f_y^2 + f_z^2))``.
    Yaw is not observable from gravity; it is propagated with the gyro (same predictor as
    below) so that the published quaternion is complete.
``gyro``
    Pure integration of the gyro from the initial attitude.  ``gyro_integration`` selects the
    exact quaternion exp-map step ``q <- q (x) exp(omega dt / 2)`` (default: global, no
    Euler-rate singularity at |pitch| = 90 deg, no +-180 deg wrap in the state, exact for a
    rate held constant over a sample) or forward-Euler integration of the Euler-rate relation
    eq. (6) (the paper's form, first order in dt: it ignores the non-commutativity of the
    rotations within a step, which matters while roll spins at 150 deg/s and pitch/yaw rates
    are non-zero).
``complementary``
    The 2nd-order complementary filter of eq. (7) on roll and pitch, discretised as
    ``e = wrap(theta_acc - theta_hat)``, ``x_I += Ki e dt``,
    ``theta_hat += dt (theta_dot_gyro + Kp e + x_I)``.  Gains from
    :mod:`auv_attitude.core.analysis.tuning` (least squares on the filter output error).
``weighted``
    The paper's eq. (8): ``theta = W_gyro theta_gyro + W_accel theta_acc`` with
    ``W_accel = sigmoid(norm test) * linear(rate test)`` and ``W_gyro = 1 - W_accel``.  The
    gyro branch is propagated each sample from the previous FUSED estimate (not integrated
    on its own from t = 0), so it cannot drift away while the accelerometer is trusted and
    then jump back when the weights change; the blend is done on wrapped differences.
``improved``
    An error-state Kalman filter of nine states: the attitude error (world frame), the gyro
    bias and the accelerometer misalignment (body frame).  The bias-corrected gyro is
    propagated exactly; the covariance grows with the gyro's noise density, its scale and
    misalignment error times the rate, and the bias random walk, and carries how a bias error
    turns into attitude error (``d(att)/dt = -R d(bias)``), so that once the slope of the
    accelerometer-minus-gyro tilt shows the bias, the drift it caused is taken back too.  The
    gravity direction corrects roll and pitch (never yaw) with a variance made of the sensor's
    noise plus coloured disturbances: sustained accelerations seen in the low-passed norm
    error and the lever-arm centripetal term, and varying ones seen as the deviation of the
    world-frame specific force from its low-pass.  Gross maneuvers (low-passed norm error
    above ``improved_norm_reject``) reject the accelerometer for ``improved_hold_time``;
    measurements beyond ``improved_innovation_gate`` sigmas are dropped.  On records that
    start at rest (``init_mode: accel_window``) the rest detector adds the zero-rate
    measurement of the bias, and the gravity measurement is instead the specific force
    low-passed in the world frame over ``improved_accel_lp_time`` (as the ``vqf`` peer does
    in its gyro-integrated frame), kept through gross maneuvers: motions of a body that starts
    at rest average out in it, with an error of about the velocity change over the low-pass
    time (``improved_accel_lp_floor``, and the low-pass's own norm error).  A launched
    vehicle's velocity change does not average out, so from a launcher the instantaneous
    direction with its disturbance model is used.  The accelerometer misalignment is what a
    filter that follows the accelerometer's level cannot see: here it is a state with Table
    1's 10 mrad prior, so a constant offset between the accelerometer and the gyro attitude is
    split between the two by their uncertainties instead of being copied into the estimate.

Yaw is never observable here (no magnetometer): every method carries the gyro-propagated
yaw, which drifts with the gyro bias.

Initialisation (``init_mode``): ``launcher`` (default) starts from the known tube attitude
at the first sample (the IMU powers on mid-deceleration, when the accelerometer tilt is tens
of degrees off); ``accel_window`` waits until the samples are steady (the rest detector's
deviations from a ``rest_tau`` low-pass stay within ``rest_*_threshold``, so ordinary sensor
noise passes) and the low-passed norm and rate are within ``init_norm_threshold`` and
``init_rate_threshold``, continuously for ``init_window`` seconds, then takes roll and pitch
from the mean specific force of that window, yaw from ``init_yaw_deg`` and, for
``improved``, the gyro bias from its mean rate.  Until then ``valid`` is False, ``maneuver``
is 0 and the outputs hold the launcher attitude as a finite placeholder.

Bad input never poisons the state: a non-finite or masked gyro sample is replaced by the last
good rate; a non-finite, masked or near-zero specific force gives no accelerometer correction
(weight 0); a non-finite or non-positive ``dt`` propagates nothing.
"""

from __future__ import annotations

import dataclasses
import threading
from typing import Any, Mapping

from auv_attitude.core.estimation import kernel
from auv_attitude.core.params import ConfigError, from_mapping, param, validate
import numpy as np

STANDARD_GRAVITY = 9.80665  # m/s^2

# The choices and maneuver classes are the kernel's (it codes them); named here for users.
METHODS = kernel.METHODS
INIT_MODES = kernel.INIT_MODES
GYRO_INTEGRATIONS = kernel.GYRO_INTEGRATIONS
RATE_INTERPOLATIONS = kernel.RATE_INTERPOLATIONS
WEIGHTED_GYRO = kernel.WEIGHTED_GYRO
MANEUVER_INIT = kernel.MANEUVER_INIT
MANEUVER_HIGH = kernel.MANEUVER_HIGH
MANEUVER_BLEND = kernel.MANEUVER_BLEND
MANEUVER_STABLE = kernel.MANEUVER_STABLE

_PAPER = 'paper sec. 6'
_LS = 'least-squares fit, auv_attitude.core.analysis.tuning (see config/attitude_estimator.yaml)'
_MC = 'tuned on Monte Carlo training runs (see config/attitude_estimator.yaml)'


@dataclasses.dataclass(frozen=True)
class EstimatorParams:
    """Configuration of the attitude estimator (every field has a unit and a range)."""

    method: str = param(
        'weighted', unit='', choices=METHODS, source='design',
        description='estimator: accel, gyro, complementary, weighted or improved')
    gravity: float = param(
        STANDARD_GRAVITY, unit='m/s^2', low=9.7, high=9.9, source='standard gravity',
        description='magnitude of gravity used by the norm tests')
    gyro_integration: str = param(
        'quaternion', unit='', choices=GYRO_INTEGRATIONS, source='design',
        description='gyro propagation of accel/gyro/complementary/weighted: quaternion '
                    '(exact exp map) or euler (forward Euler on eq. 6)')
    rate_interpolation: str = param(
        'hold', unit='', choices=RATE_INTERPOLATIONS,
        source='exact for a gyro whose sample is the mean rate over the interval ending at '
               "it (a MEMS gyro's, launch_sim's imu.gyro_sampling); trapezoid suits point "
               'samples',
        description='rate over a sample interval: trapezoid (mean of the previous and the '
                    'current sample) or hold (current sample only)')
    init_mode: str = param(
        'launcher', unit='', choices=INIT_MODES, source='design',
        description='initial attitude: launcher (init_*_deg at the first sample) or '
                    'accel_window (first stable accelerometer window)')
    init_roll_deg: float = param(
        0.0, unit='deg', low=-180.0, high=180.0, source='launch_sim scenario.tube_roll_deg',
        description='launcher (tube) roll at IMU power-on')
    init_pitch_deg: float = param(
        0.0, unit='deg', low=-89.0, high=89.0, source='launch_sim scenario.tube_pitch_deg',
        description='launcher (tube) pitch at IMU power-on, nose up positive')
    init_yaw_deg: float = param(
        0.0, unit='deg', low=-180.0, high=180.0, source='launch_sim scenario.tube_yaw_deg',
        description='launcher (tube) yaw at IMU power-on; also the yaw of accel_window')
    init_window: float = param(
        0.5, unit='s', low=0.0, high=60.0, source='design',
        description='accel_window: stable time needed before the first estimate')
    init_norm_threshold: float = param(
        0.01, unit='', low=0.0, high=1.0, source='design',
        description='accel_window: max |norm(low-passed f) - g| / g of a stable sample')
    init_rate_threshold: float = param(
        0.05, unit='rad/s', low=0.0, high=10.0, source='design',
        description='accel_window: max norm(low-passed omega) of a stable sample')
    cf_kp: float = param(
        0.009760173238033992, unit='rad/s', low=0.0, high=100.0, source=_LS,
        description='complementary filter proportional gain Kp of eq. 7')
    cf_ki: float = param(
        2.861771520162061e-07, unit='rad^2/s^2', low=0.0, high=1000.0, source=_LS,
        description='complementary filter integral gain Ki of eq. 7')
    weighted_norm_threshold: float = param(
        0.003, unit='', low=0.0, high=1.0, source=_PAPER + ' (0.3 %)',
        description='weighted: |norm(f) - g| / g at which the sigmoid accel weight is 1/2')
    weighted_norm_width: float = param(
        0.0005, unit='', low=1e-6, high=1.0, source='design; the paper gives no width',
        description='weighted: sigmoid width (1/slope) in units of |norm(f) - g| / g')
    weighted_norm_tau: float = param(
        0.0, unit='s', low=0.0, high=10.0, source=_PAPER + ' (no filter)',
        description='weighted: low-pass time constant of the norm error (0 = raw)')
    weighted_rate_threshold: float = param(
        0.1, unit='rad/s', low=1e-6, high=100.0, source=_PAPER,
        description='weighted: norm(omega) at which the linear rate weight reaches 0')
    weighted_gyro: str = param(
        'fused', unit='', choices=WEIGHTED_GYRO, source='design; independent = paper eq. 8',
        description='weighted: gyro branch propagated from the fused estimate (fused) or '
                    'integrated on its own from the start, as eq. 8 reads (independent)')
    maneuver_gyro_below: float = param(
        0.1, unit='', low=0.0, high=1.0, source='design',
        description='accel weight below which the sample is classed high maneuver')
    maneuver_accel_above: float = param(
        0.9, unit='', low=0.0, high=1.0, source='design',
        description='accel weight above which the sample is classed stable')
    improved_gyro_noise: float = param(
        4.4e-4, unit='rad/s/sqrt(Hz)', low=1e-7, high=1.0,
        source='Table 1: 0.25 deg/s at 100 Hz',
        description='improved: gyro white-noise density (angle random walk)')
    improved_gyro_bias_sigma: float = param(
        0.0044, unit='rad/s', low=1e-6, high=1.0,
        source='0.25 deg/s: Table 1 random noise read as a turn-on offset (per run)',
        description='improved: 1-sigma gyro bias before any measurement (launcher start)')
    improved_gyro_bias_walk: float = param(
        2.5e-4, unit='rad/s/sqrt(s)', low=0.0, high=1.0,
        source="the vqf peer's bias model in motion (0.1 deg/s, forgotten over 100 s): "
               '0.1 deg/s * sqrt(2 / 100 s)',
        description='improved: gyro bias random walk')
    improved_gyro_scale: float = param(
        0.02, unit='', low=0.0, high=1.0,
        source='Table 1: 5000 ppm scale factor and 1 deg misalignment',
        description='improved: gyro scale-factor and misalignment error per unit rate')
    improved_accel_noise: float = param(
        1e-3, unit='m/s^2/sqrt(Hz)', low=1e-6, high=10.0, source='Table 1: 1 mg at 100 Hz',
        description='improved: accelerometer white-noise density')
    improved_accel_misalignment: float = param(
        0.01, unit='rad', low=0.0, high=0.5, source='Table 1: 10 mrad',
        description='improved: 1-sigma accelerometer misalignment (estimated)')
    improved_init_sigma: float = param(
        0.0035, unit='rad', low=1e-6, high=3.0, source='design: launcher attitude to 0.2 deg',
        description='improved: 1-sigma launcher attitude at the first sample')
    improved_disturbance_time: float = param(
        1.0, unit='s', low=1e-3, high=100.0, source='design',
        description='improved: correlation time of sustained non-gravitational acceleration '
                    '(norm error, centripetal)')
    improved_vibration_time: float = param(
        0.1, unit='s', low=1e-4, high=100.0, source='design: motion and vibration of 1-10 Hz',
        description='improved: correlation time of varying accelerations (deviation from '
                    'the low-pass)')
    improved_lever_arm: float = param(
        0.1, unit='m', low=0.0, high=10.0, source='design',
        description='improved: distance from the rotation centre for the centripetal term')
    improved_norm_tau: float = param(
        0.2, unit='s', low=0.0, high=10.0, source='design (the paper has no low-pass)',
        description='improved: low-pass time constant of the signed norm error')
    improved_norm_reject: float = param(
        0.05, unit='', low=0.0, high=10.0, source='design',
        description='improved: low-passed |norm(f) - g| / g above which the accelerometer '
                    'is rejected (high maneuver)')
    improved_hold_time: float = param(
        0.5, unit='s', low=0.0, high=60.0, source='design',
        description='improved: accelerometer rejected this long after a high maneuver')
    improved_bias_limit: float = param(
        0.035, unit='rad/s', low=0.0, high=1.0, source='2 deg/s, as VQF clips its bias',
        description='improved: clip of each gyro-bias estimate')
    improved_innovation_gate: float = param(
        5.0, unit='sigma', low=1.0, high=1e6, source='design',
        description='improved: accelerometer and rest measurements beyond this are rejected')
    improved_speed: float = param(
        0.0, unit='m/s', low=0.0, high=50.0, source='design (0 = off)',
        description='improved: nominal forward speed for the omega x v compensation')
    improved_accel_lp_time: float = param(
        3.0, unit='s', low=0.0, high=60.0,
        source="the vqf peer's default accelerometer low-pass (0 = the instantaneous gravity "
               'direction)',
        description='improved, from rest (accel_window): time constant of the world-frame '
                    'low-pass of the specific force that is the gravity measurement')
    improved_accel_lp_floor: float = param(
        0.05, unit='m/s^2', low=1e-6, high=10.0,
        source='design: a velocity change of 0.15 m/s over the 3 s low-pass',
        description='improved, from rest: linear acceleration assumed left in a full-length '
                    'low-pass (a velocity change of this times improved_accel_lp_time)')
    rest_tau: float = param(
        0.5, unit='s', low=1e-3, high=60.0, source='VQF restFilterTau',
        description='rest detector: low-pass time constant of gyro and accelerometer')
    rest_min_time: float = param(
        1.5, unit='s', low=0.0, high=600.0, source='VQF restMinT',
        description='rest detector: time within the thresholds before rest is declared')
    rest_gyro_threshold: float = param(
        0.035, unit='rad/s', low=1e-6, high=10.0, source='VQF restThGyr (2 deg/s)',
        description='rest detector: max deviation of a gyro sample from its low-pass')
    rest_accel_threshold: float = param(
        0.5, unit='m/s^2', low=1e-6, high=100.0, source='VQF restThAcc',
        description='rest detector: max deviation of an accelerometer sample from its low-pass')

    def __post_init__(self) -> None:
        """Validate choices and ranges."""
        validate(self)
        if self.maneuver_gyro_below > self.maneuver_accel_above:
            raise ConfigError('parameter maneuver_gyro_below must not exceed '
                              'maneuver_accel_above')


def load_estimator_params(flat: Mapping[str, Any], *, prefix: str = '') -> EstimatorParams:
    """
    Build and validate estimator parameters from flat names.

    :param flat: e.g. the ``ros__parameters`` of config/attitude_estimator.yaml.
    :param prefix: prefix of the names, '' for that file.
    :return: the parameters.
    :raises ConfigError: naming the offending parameter.
    """
    return from_mapping(EstimatorParams, flat, prefix=prefix)


@dataclasses.dataclass(frozen=True)
class State:
    """
    Filter state of R runs: ``data`` (R, kernel.N_STATE), one kernel state row per run.

    The named fields of :data:`kernel.STATE_SLOTS` read as views: ``q_ned_frd`` (R, 4) xyzw,
    ``euler`` (R, 3) rad, ``x_i`` (R, 2) rad/s, ``bias`` (R, 3) rad/s FRD, ``norm_lp`` (R,),
    ``hold`` (R,) s, ``omega_last`` (R, 3) rad/s, ``has_omega`` (R,) bool,
    ``initialised`` (R,) bool, ``init_time`` (R,) s, ``init_sum`` (R, 3) m/s^2,
    ``init_count`` (R,) int.
    """

    data: np.ndarray

    _FLAGS = ('has_omega', 'initialised')

    def __getattr__(self, name: str) -> np.ndarray:
        """Return the named state field (see the class docstring)."""
        slot = kernel.STATE_SLOTS.get(name)
        if slot is None:
            raise AttributeError(name)
        v = self.data[:, slot]
        if slot.stop - slot.start == 1:
            v = v[:, 0]
        if name in self._FLAGS:
            return v != 0.0
        return v.astype(np.int64) if name == 'init_count' else v

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.data.shape[0])


_OUTPUT_FIELDS = tuple(kernel.OUTPUT_SLOTS)


@dataclasses.dataclass(frozen=True)
class StepOutput:
    """
    Estimator output of one sample for R runs.

    ``euler`` (R, 3) roll, pitch, yaw rad (yaw is gyro-propagated, unobservable);
    ``q_ned_frd`` (R, 4) xyzw; ``euler_accel`` (R, 2) accelerometer roll, pitch rad;
    ``w_accel`` and ``w_gyro`` (R,) with ``w_accel + w_gyro = 1``; ``maneuver`` (R,) int
    (0 initialising, 1 high maneuver, 2 blending, 3 stable); ``valid`` (R,) bool;
    ``norm_error`` (R,) |norm(f) - g| / g; ``bias`` (R, 3) rad/s gyro-bias estimate.
    """

    euler: np.ndarray
    q_ned_frd: np.ndarray
    euler_accel: np.ndarray
    w_accel: np.ndarray
    w_gyro: np.ndarray
    maneuver: np.ndarray
    valid: np.ndarray
    norm_error: np.ndarray
    bias: np.ndarray


@dataclasses.dataclass(frozen=True)
class BatchOutput:
    """
    Stacked :class:`StepOutput` of S samples: every field has shape (R, S, ...).

    ``t`` (S,) or (R, S) s; ``state`` the final :class:`State`.
    """

    t: np.ndarray
    euler: np.ndarray
    q_ned_frd: np.ndarray
    euler_accel: np.ndarray
    w_accel: np.ndarray
    w_gyro: np.ndarray
    maneuver: np.ndarray
    valid: np.ndarray
    norm_error: np.ndarray
    bias: np.ndarray
    state: State


def _unpack(out: np.ndarray) -> dict[str, np.ndarray]:
    """Split kernel output rows (..., N_OUT) into the named fields, with their dtypes."""
    fields = {}
    for name, slot in kernel.OUTPUT_SLOTS.items():
        v = out[..., slot]
        if slot.stop - slot.start == 1:
            v = v[..., 0]
        if name == 'maneuver':
            v = v.astype(np.int64)
        elif name == 'valid':
            v = v != 0.0
        fields[name] = v
    return fields


def launcher_euler(params: EstimatorParams) -> np.ndarray:
    """
    Return the launcher attitude.

    :param params: estimator parameters.
    :return: (3,) roll, pitch, yaw rad.
    """
    return np.radians([params.init_roll_deg, params.init_pitch_deg, params.init_yaw_deg])


def init_state(params: EstimatorParams, runs: int) -> State:
    """
    Return the state before the first sample.

    :param params: estimator parameters.
    :param runs: number of runs R (>= 1).
    :return: the state; in ``launcher`` mode already initialised at the launcher attitude.
    """
    runs = int(runs)
    if runs < 1:
        raise ValueError('runs must be >= 1')
    data = np.empty((runs, kernel.N_STATE))
    p = kernel.pack_params(params)
    for row in data:
        kernel.reset(p, row)
    return State(data)


def _vectorised(fn, *args: np.ndarray) -> tuple[np.ndarray, ...]:
    """Apply a scalar kernel helper element-wise (for analysis and tests, not hot paths)."""
    res = np.vectorize(fn, otypes=None)(*(np.asarray(a, dtype=float) for a in args))
    return res if isinstance(res, tuple) else (res,)


def accel_tilt(f_frd: np.ndarray) -> np.ndarray:
    """
    Return roll and pitch from the specific force, eq. (5) with atan2 (:func:`kernel.accel_tilt`).

    :param f_frd: (..., 3) specific force m/s^2, FRD (level at rest: (0, 0, -g)).
    :return: (..., 2) roll in [-pi, pi], pitch in [-pi/2, pi/2], rad.
    """
    f = np.asarray(f_frd, dtype=float)
    return np.stack(_vectorised(kernel.accel_tilt, f[..., 0], f[..., 1], f[..., 2]), -1)


def euler_rates(euler: np.ndarray, omega_frd: np.ndarray) -> np.ndarray:
    """
    Return ZYX Euler-angle rates of a body rate, eq. (6) (:func:`kernel.euler_rates`).

    Singular at |pitch| = 90 deg: |cos(pitch)| is floored at 1e-6.

    :param euler: (..., 3) roll, pitch, yaw rad.
    :param omega_frd: (..., 3) body rate p, q, r rad/s, FRD.
    :return: (..., 3) roll, pitch, yaw rates rad/s.
    """
    e = np.asarray(euler, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    return np.stack(_vectorised(kernel.euler_rates, e[..., 0], e[..., 1], w[..., 0],
                                w[..., 1], w[..., 2]), -1)


def sigmoid_weight(x: np.ndarray, threshold: float, width: float) -> np.ndarray:
    """
    Return the decreasing sigmoid ``1 / (1 + exp((x - threshold) / width))``.

    :param x: any shape, e.g. the norm error |norm(f) - g| / g.
    :param threshold: value of x where the weight is 1/2.
    :param width: 1/slope, same unit as x, > 0.
    :return: same shape, in (0, 1), monotonically decreasing in x.
    """
    return _vectorised(kernel.sigmoid_weight, x, threshold, width)[0]


def rate_weight(rate: np.ndarray, threshold: float) -> np.ndarray:
    """
    Return the linear rate weight ``clip(1 - rate / threshold, 0, 1)``.

    :param rate: any shape, norm of the body rate, rad/s.
    :param threshold: rad/s at which the weight reaches 0.
    :return: same shape, in [0, 1]: 1 at rest, 0 at and above the threshold.
    """
    return _vectorised(kernel.rate_weight, rate, threshold)[0]


def _sample_dt(t: np.ndarray, runs: int) -> np.ndarray:
    """Return dt per sample, (R, S), with 0 for the first sample."""
    t = np.asarray(t, dtype=float)
    if t.ndim == 1:
        return np.broadcast_to(np.diff(t, prepend=t[:1]), (runs, t.size))
    if t.ndim != 2 or t.shape[0] != runs:
        raise ValueError('t must be (S,) or (R, S)')
    return np.diff(t, axis=1, prepend=t[:, :1])


_PARALLEL = threading.Lock()


def _advance(params: EstimatorParams, state: State, f: np.ndarray, w: np.ndarray,
             dts: np.ndarray, valid: np.ndarray, parallel: bool = False
             ) -> tuple[np.ndarray, np.ndarray]:
    """Run the kernel on copies; return (final state rows, output rows (R, S, N_OUT))."""
    runs, samples = f.shape[:2]
    s = np.array(state.data, dtype=float, order='C', copy=True)
    out = np.empty((runs, samples, kernel.N_OUT))
    args = (kernel.pack_params(params), s, np.ascontiguousarray(f, dtype=float),
            np.ascontiguousarray(w, dtype=float), np.ascontiguousarray(dts, dtype=float),
            np.ascontiguousarray(valid, dtype=np.bool_), out)
    # numba's workqueue threading layer (its fallback without OpenMP or TBB) is not
    # thread-safe: one threaded launch at a time, a concurrent caller (say, a thread of a
    # worker pool) takes the serial loop, which gives the same numbers.
    if parallel and runs > 1 and _PARALLEL.acquire(blocking=False):
        try:
            kernel.run_batch_parallel(*args)
        finally:
            _PARALLEL.release()
    else:
        kernel.run_batch(*args)
    return s, out


def step(params: EstimatorParams, state: State, f_frd: np.ndarray, omega_frd: np.ndarray,
         dt: Any, valid_input: np.ndarray | None = None) -> tuple[State, StepOutput]:
    """
    Advance the estimator by one IMU sample (:func:`kernel.step` for each run).

    The attitude in ``state`` refers to the previous sample; ``dt`` is the time since then
    (0 for the very first sample, whose attitude is the initial one).

    :param params: estimator parameters.
    :param state: state of R runs (not modified).
    :param f_frd: (R, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, 3) body rate rad/s, FRD body.
    :param dt: scalar or (R,) s since the previous sample.
    :param valid_input: optional (R,) bool; False means ignore this sample's f and omega.
    :return: (new state, output of this sample).
    """
    runs = state.runs
    f = np.asarray(f_frd, dtype=float).reshape(runs, 1, 3)
    w = np.asarray(omega_frd, dtype=float).reshape(runs, 1, 3)
    dts = np.broadcast_to(np.asarray(dt, dtype=float), (runs,)).reshape(runs, 1)
    valid = (np.ones((runs, 1), dtype=bool) if valid_input is None else
             np.broadcast_to(np.asarray(valid_input, dtype=bool), (runs,)).reshape(runs, 1))
    s, out = _advance(params, state, f, w, dts, valid)
    return State(s), StepOutput(**_unpack(out[:, 0]))


def run(params: EstimatorParams, f_frd: np.ndarray, omega_frd: np.ndarray, t: np.ndarray, *,
        valid_input: np.ndarray | None = None, state: State | None = None,
        parallel: bool = False) -> BatchOutput:
    """
    Run the estimator over S samples of R runs (:func:`kernel.run_batch`, compiled).

    With ``parallel`` the runs are spread over numba's threads
    (:func:`kernel.run_batch_parallel`; ``NUMBA_NUM_THREADS`` caps them): the same numbers
    to the bit, in less wall time on a machine with idle cores.

    :param params: estimator parameters.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD body.
    :param t: (S,) or (R, S) sample times s (the first sample gets dt = 0).
    :param valid_input: optional (R, S) bool mask of usable samples.
    :param state: optional initial state (default :func:`init_state`).
    :param parallel: spread the runs over threads (one thread if False).
    :return: stacked outputs, every field (R, S, ...), and the final state.
    """
    f = np.asarray(f_frd, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    if f.ndim != 3 or f.shape[-1] != 3 or w.shape != f.shape:
        raise ValueError('f_frd and omega_frd must both be (R, S, 3)')
    runs, samples = f.shape[:2]
    dts = _sample_dt(t, runs)
    if dts.shape[1] != samples:
        raise ValueError('t does not match the number of samples')
    valid = (np.ones((runs, samples), dtype=bool) if valid_input is None else
             np.broadcast_to(np.asarray(valid_input, dtype=bool), (runs, samples)))
    if state is None:
        state = init_state(params, runs)
    s, out = _advance(params, state, f, w, dts, valid, parallel)
    return BatchOutput(t=np.asarray(t, dtype=float), state=State(s), **_unpack(out))


def run_reference(params: EstimatorParams, f_frd: np.ndarray, omega_frd: np.ndarray,
                  t: np.ndarray) -> np.ndarray:
    """
    Run one estimator sample by sample from Python: the per-message path of a live node.

    Each sample is one call of :func:`kernel.step` from the interpreter, as
    :class:`auv_attitude.core.estimation.stream.StreamEstimator` makes it; this is the speed
    baseline of
    the compiled batch loop of :func:`run`, and gives the same numbers.

    :param params: estimator parameters.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD body.
    :param t: (S,) sample times s.
    :return: (R, S, 3) roll, pitch, yaw rad.
    """
    f_all = np.asarray(f_frd, dtype=float).tolist()
    w_all = np.asarray(omega_frd, dtype=float).tolist()
    dts = _sample_dt(t, 1)[0].tolist()
    p = kernel.pack_params(params)
    s = np.empty(kernel.N_STATE)
    out = np.empty(kernel.N_OUT)
    euler = kernel.OUTPUT_SLOTS['euler']
    rows = []
    for f_run, w_run in zip(f_all, w_all):
        kernel.reset(p, s)
        for f, w, dt in zip(f_run, w_run, dts):
            kernel.step(p, s, f[0], f[1], f[2], w[0], w[1], w[2], dt, True, out)
            rows.append(out[euler].tolist())
    return np.array(rows, dtype=float).reshape(len(f_all), len(dts), 3)


def warm_kernel() -> float:
    """
    Compile (or load from numba's on-disk cache) every entry point of the estimator kernel.

    The first call in a fresh checkout or install compiles for tens of seconds; afterwards each
    process loads the cached machine code (:mod:`auv_attitude.core.analysis.warm` compiles all
    of the core's compiled code).

    :return: seconds it took.
    """
    import time
    t0 = time.perf_counter()
    p = kernel.pack_params(EstimatorParams())
    s = np.zeros((1, kernel.N_STATE))
    out = np.zeros((1, 1, kernel.N_OUT))
    kernel.reset(p, s[0])
    kernel.step(p, s[0], 0.0, 0.0, -9.8, 0.0, 0.0, 0.0, 0.01, True, out[0, 0])
    for loop in (kernel.run_batch, kernel.run_batch_parallel):
        loop(p, s, np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.zeros((1, 1)),
             np.ones((1, 1), dtype=np.bool_), out)
    kernel.qunit(*kernel.qmul(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0))
    kernel.enu_pose(out[0, 0], np.zeros(7))
    kernel.quat_to_euler(0.0, 0.0, 0.0, 1.0)
    kernel.euler_to_quat(0.0, 0.0, 0.0)
    kernel.from_rotvec(0.0, 0.0, 0.0)
    kernel.accel_tilt(0.0, 0.0, -9.8)
    kernel.euler_rates(0.0, 0.0, 0.0, 0.0, 0.0)
    kernel.sigmoid_weight(0.0, 0.0, 1.0)
    kernel.rate_weight(0.0, 1.0)
    kernel.wrap(0.0)
    kernel.euler_errors_deg(np.zeros((1, 1, 3)), np.zeros((1, 1, 3)),
                            np.ones((1, 1), dtype=np.bool_), np.empty((1, 1, 3)))
    return time.perf_counter() - t0
