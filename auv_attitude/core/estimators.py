# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Attitude estimators for the launch phase (paper sections 4-6, eqs. (4)-(8)).

Conventions: body FRD, world NED, Euler ZYX (roll phi, pitch theta nose-up, yaw psi).
Inputs are the specific force ``f_frd`` in m/s^2 (a level vehicle at rest reads (0, 0, -g))
and the body rate ``omega_frd`` in rad/s.  Every array carries a leading run axis ``R``: the
ROS node calls with R = 1, the Monte Carlo with R = 500; both call :func:`step`, so they give
the same numbers.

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
    :mod:`auv_attitude.core.tuning` (least squares on the filter output error).
``weighted``
    The paper's eq. (8): ``theta = W_gyro theta_gyro + W_accel theta_acc`` with
    ``W_accel = sigmoid(norm test) * linear(rate test)`` and ``W_gyro = 1 - W_accel``.  The
    gyro branch is propagated each sample from the previous FUSED estimate (not integrated
    on its own from t = 0), so it cannot drift away while the accelerometer is trusted and
    then jump back when the weights change; the blend is done on wrapped differences.
``improved``
    A gated quaternion (Mahony-type) filter: exact quaternion propagation of the
    bias-corrected gyro, a gravity-direction correction ``kp * gate * (a x v_hat)`` that
    never touches yaw, gyro-bias integration only while the gate is open, a maneuver
    detector on the low-passed norm error with a hold time (hysteresis) after a maneuver,
    and an optional compensation of the transport acceleration ``omega x v`` with a
    nominal forward speed.  Its gain is small: the launcher attitude is known, the gyro is
    good over 20 s, and the accelerometer's 10 mrad misalignment is the floor of anything
    that follows it quickly.

Yaw is never observable here (no magnetometer): every method carries the gyro-propagated
yaw, which drifts with the gyro bias.

Initialisation (``init_mode``): ``launcher`` (default) starts from the known tube attitude
at the first sample (the IMU powers on mid-deceleration, when the accelerometer tilt is tens
of degrees off); ``accel_window`` waits until the norm and rate tests pass continuously for
``init_window`` seconds, then takes roll and pitch from the mean specific force of that
window and yaw from ``init_yaw_deg``.  Until then ``valid`` is False, ``maneuver`` is 0 and
the outputs hold the launcher attitude as a finite placeholder.

Bad input never poisons the state: a non-finite or masked gyro sample is replaced by the last
good rate; a non-finite, masked or near-zero specific force gives no accelerometer correction
(weight 0); a non-finite or non-positive ``dt`` propagates nothing.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, from_mapping, param, validate
import numpy as np

METHODS = ('accel', 'gyro', 'complementary', 'weighted', 'improved')
INIT_MODES = ('launcher', 'accel_window')
GYRO_INTEGRATIONS = ('quaternion', 'euler')
RATE_INTERPOLATIONS = ('trapezoid', 'hold')

# Maneuver classes reported per sample.
MANEUVER_INIT = 0  # initialising, no estimate
MANEUVER_HIGH = 1  # high maneuver: gyro only
MANEUVER_BLEND = 2  # transition: blending
MANEUVER_STABLE = 3  # stable: accelerometer trusted

STANDARD_GRAVITY = 9.80665  # m/s^2
_COS_MIN = 1e-6  # |cos(pitch)| floor in the Euler-rate relation (singular at 90 deg)
_PITCH_MAX = 0.5 * math.pi - 1e-6  # rad, Euler-integration pitch clip
_SIG_CLIP = 60.0  # exp() argument clip of the sigmoid
_F_MIN = 0.1  # fraction of g below which a specific force reading carries no tilt

_PAPER = 'paper sec. 6'
_LS = 'least-squares fit, auv_attitude.core.tuning (see config/attitude_estimator.yaml)'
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
        'trapezoid', unit='', choices=RATE_INTERPOLATIONS,
        source='design (measured: see module docstring)',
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
        description='accel_window: max |norm(f) - g| / g of a stable sample')
    init_rate_threshold: float = param(
        0.05, unit='rad/s', low=0.0, high=10.0, source='design',
        description='accel_window: max norm(omega) of a stable sample')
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
        0.0005, unit='', low=1e-6, high=1.0, source='research notes 5.6',
        description='weighted: sigmoid width (1/slope) in units of |norm(f) - g| / g')
    weighted_norm_tau: float = param(
        0.0, unit='s', low=0.0, high=10.0, source=_PAPER + ' (no filter)',
        description='weighted: low-pass time constant of the norm error (0 = raw)')
    weighted_rate_threshold: float = param(
        0.1, unit='rad/s', low=1e-6, high=100.0, source=_PAPER,
        description='weighted: norm(omega) at which the linear rate weight reaches 0')
    maneuver_gyro_below: float = param(
        0.1, unit='', low=0.0, high=1.0, source='design',
        description='accel weight below which the sample is classed high maneuver')
    maneuver_accel_above: float = param(
        0.9, unit='', low=0.0, high=1.0, source='design',
        description='accel weight above which the sample is classed stable')
    improved_kp: float = param(
        0.05, unit='rad/s', low=0.0, high=100.0, source=_MC,
        description='improved: gravity-direction correction gain (full gate)')
    improved_ki: float = param(
        0.0, unit='1/s^2', low=0.0, high=100.0, source=_MC,
        description='improved: gyro-bias integral gain (full gate)')
    improved_bias_limit: float = param(
        0.01, unit='rad/s', low=0.0, high=1.0, source='5 x Table 1 gyro bias',
        description='improved: clip of each gyro-bias estimate')
    improved_norm_threshold: float = param(
        0.003, unit='', low=0.0, high=1.0, source=_PAPER + ' (0.3 %)',
        description='improved: low-passed |norm(f) - g| / g at which the gate is 1/2')
    improved_norm_width: float = param(
        0.0005, unit='', low=1e-6, high=1.0, source='research notes 5.6',
        description='improved: sigmoid width of the norm gate')
    improved_norm_tau: float = param(
        0.2, unit='s', low=0.0, high=10.0, source='research notes 5.6',
        description='improved: low-pass time constant of the norm error (0 = raw)')
    improved_rate_threshold: float = param(
        0.1, unit='rad/s', low=1e-6, high=100.0, source=_PAPER,
        description='improved: norm(omega - bias) at which the linear rate gate reaches 0')
    improved_hold_time: float = param(
        0.5, unit='s', low=0.0, high=60.0, source='design',
        description='improved: gate held shut this long after a high-maneuver sample')
    improved_speed: float = param(
        0.0, unit='m/s', low=0.0, high=50.0, source='design (0 = off)',
        description='improved: nominal forward speed for the omega x v compensation')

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
    Filter state of R runs.

    ``q_ned_frd`` (R, 4) xyzw and ``euler`` (R, 3) rad: the current estimate (both kept so the
    Euler-form methods do not round-trip through the quaternion); ``x_i`` (R, 2) rad/s
    complementary integrators (roll, pitch); ``bias`` (R, 3) rad/s gyro-bias estimate, FRD;
    ``norm_lp`` (R,) low-passed norm error; ``hold`` (R,) s remaining gate hold;
    ``omega_last`` (R, 3) rad/s last good gyro sample and ``has_omega`` (R,) bool whether
    there is one; ``initialised`` (R,) bool;
    ``init_time`` (R,) s and ``init_sum`` (R, 3) m/s^2 of the accel_window accumulator.
    """

    q_ned_frd: np.ndarray
    euler: np.ndarray
    x_i: np.ndarray
    bias: np.ndarray
    norm_lp: np.ndarray
    hold: np.ndarray
    omega_last: np.ndarray
    has_omega: np.ndarray
    initialised: np.ndarray
    init_time: np.ndarray
    init_sum: np.ndarray
    init_count: np.ndarray

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.euler.shape[0])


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


_OUTPUT_FIELDS = ('euler', 'q_ned_frd', 'euler_accel', 'w_accel', 'w_gyro', 'maneuver',
                  'valid', 'norm_error', 'bias')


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
    euler = np.tile(launcher_euler(params), (runs, 1))
    return State(
        q_ned_frd=frames.euler_to_quat(euler), euler=euler, x_i=np.zeros((runs, 2)),
        bias=np.zeros((runs, 3)), norm_lp=np.zeros(runs), hold=np.zeros(runs),
        omega_last=np.zeros((runs, 3)), has_omega=np.zeros(runs, dtype=bool),
        initialised=np.full(runs, params.init_mode == 'launcher'),
        init_time=np.zeros(runs), init_sum=np.zeros((runs, 3)),
        init_count=np.zeros(runs, dtype=np.int64))


def accel_tilt(f_frd: np.ndarray) -> np.ndarray:
    """
    Return roll and pitch from the specific force, eq. (5) with atan2.

    :param f_frd: (..., 3) specific force m/s^2, FRD (level at rest: (0, 0, -g)).
    :return: (..., 2) roll in [-pi, pi], pitch in [-pi/2, pi/2], rad.
    """
    f = np.asarray(f_frd, dtype=float)
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    return np.stack([np.arctan2(-fy, -fz), np.arctan2(fx, np.sqrt(fy * fy + fz * fz))], -1)


def euler_rates(euler: np.ndarray, omega_frd: np.ndarray) -> np.ndarray:
    """
    Return ZYX Euler-angle rates of a body rate, eq. (6).

    Singular at |pitch| = 90 deg: |cos(pitch)| is floored at 1e-6.

    :param euler: (..., 3) roll, pitch, yaw rad.
    :param omega_frd: (..., 3) body rate p, q, r rad/s, FRD.
    :return: (..., 3) roll, pitch, yaw rates rad/s.
    """
    euler = np.asarray(euler, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    sp, cp = np.sin(euler[..., 0]), np.cos(euler[..., 0])
    st, ct = np.sin(euler[..., 1]), np.cos(euler[..., 1])
    ct = np.where(np.abs(ct) < _COS_MIN, np.copysign(_COS_MIN, ct), ct)
    p, q, r = w[..., 0], w[..., 1], w[..., 2]
    a = q * sp + r * cp
    return np.stack([p + a * st / ct, q * cp - r * sp, a / ct], -1)


def sigmoid_weight(x: np.ndarray, threshold: float, width: float) -> np.ndarray:
    """
    Return the decreasing sigmoid ``1 / (1 + exp((x - threshold) / width))``.

    :param x: any shape, e.g. the norm error |norm(f) - g| / g.
    :param threshold: value of x where the weight is 1/2.
    :param width: 1/slope, same unit as x, > 0.
    :return: same shape, in (0, 1), monotonically decreasing in x.
    """
    z = np.clip((np.asarray(x, dtype=float) - threshold) / width, -_SIG_CLIP, _SIG_CLIP)
    return 1.0 / (1.0 + np.exp(z))


def rate_weight(rate: np.ndarray, threshold: float) -> np.ndarray:
    """
    Return the linear rate weight ``clip(1 - rate / threshold, 0, 1)``.

    :param rate: any shape, norm of the body rate, rad/s.
    :param threshold: rad/s at which the weight reaches 0.
    :return: same shape, in [0, 1]: 1 at rest, 0 at and above the threshold.
    """
    return np.clip(1.0 - np.asarray(rate, dtype=float) / threshold, 0.0, 1.0)


def _where(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Select per run: ``mask`` (R,) broadcast over trailing axes."""
    return np.where(mask.reshape(mask.shape + (1,) * (a.ndim - 1)), a, b)


def _classify(params: EstimatorParams, w_accel: np.ndarray) -> np.ndarray:
    return np.where(w_accel < params.maneuver_gyro_below, MANEUVER_HIGH,
                    np.where(w_accel > params.maneuver_accel_above, MANEUVER_STABLE,
                             MANEUVER_BLEND))


def step(params: EstimatorParams, state: State, f_frd: np.ndarray, omega_frd: np.ndarray,
         dt: Any, valid_input: np.ndarray | None = None) -> tuple[State, StepOutput]:
    """
    Advance the estimator by one IMU sample.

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
    f = np.asarray(f_frd, dtype=float).reshape(runs, 3)
    w = np.asarray(omega_frd, dtype=float).reshape(runs, 3)
    dt = np.broadcast_to(np.asarray(dt, dtype=float), (runs,))
    dt = np.where(np.isfinite(dt) & (dt > 0.0), dt, 0.0)
    g = params.gravity

    ok_w = np.isfinite(w).all(-1)
    ok_f = np.isfinite(f).all(-1)
    if valid_input is not None:
        valid_input = np.broadcast_to(np.asarray(valid_input, dtype=bool), (runs,))
        ok_w = ok_w & valid_input
        ok_f = ok_f & valid_input
    w = _where(ok_w, w, state.omega_last)
    if params.rate_interpolation == 'trapezoid':
        w_int = _where(state.has_omega, 0.5 * (state.omega_last + w), w)
    else:
        w_int = w
    f = _where(ok_f, f, np.zeros_like(f))
    f_norm = np.sqrt(np.sum(f * f, axis=-1))
    ok_f = ok_f & (f_norm > _F_MIN * g)
    f = _where(ok_f, f, np.broadcast_to(np.array([0.0, 0.0, -g]), f.shape))
    f_norm = np.where(ok_f, f_norm, g)
    norm_error = np.where(ok_f, np.abs(f_norm - g) / g, 1.0)
    rate = np.sqrt(np.sum(w * w, axis=-1))
    tilt = accel_tilt(f)

    # The paper's maneuver detector (used by 'weighted', reported by the others).
    if params.weighted_norm_tau > 0.0:
        alpha = dt / (params.weighted_norm_tau + dt)
        norm_lp = np.where(ok_f, state.norm_lp + alpha * (norm_error - state.norm_lp),
                           state.norm_lp)
        e_gate = norm_lp
    else:
        norm_lp = state.norm_lp
        e_gate = norm_error
    w_paper = (sigmoid_weight(e_gate, params.weighted_norm_threshold,
                              params.weighted_norm_width)
               * rate_weight(rate, params.weighted_rate_threshold))
    w_paper = np.where(ok_f, w_paper, 0.0)

    method = params.method
    x_i, bias, hold = state.x_i, state.bias, state.hold
    if method == 'improved':
        q, bias, norm_lp, hold, w_accel = _improved(params, state, f, f_norm, w, w_int, dt,
                                                    ok_f, norm_error)
        euler = frames.quat_to_euler(q)
    else:
        if params.gyro_integration == 'quaternion':
            q_pred = frames.quat_integrate_body_rate(state.q_ned_frd, w_int, dt)
            e_pred = frames.quat_to_euler(q_pred)
        else:
            q_pred = None
            e_pred = state.euler + dt[:, None] * euler_rates(state.euler, w_int)
            e_pred = np.stack([frames.wrap_angle(e_pred[:, 0]),
                               np.clip(e_pred[:, 1], -_PITCH_MAX, _PITCH_MAX),
                               frames.wrap_angle(e_pred[:, 2])], -1)
        if method == 'gyro':
            w_accel = np.zeros(runs)
            euler = e_pred
            q = q_pred if q_pred is not None else frames.euler_to_quat(euler)
        else:
            if method == 'accel':
                w_accel = ok_f.astype(float)
                rp = np.where(ok_f[:, None], tilt, e_pred[:, :2])
            elif method == 'complementary':
                err = np.where(ok_f[:, None], frames.wrap_angle(tilt - state.euler[:, :2]),
                               0.0)
                x_i = state.x_i + params.cf_ki * err * dt[:, None]
                rp = e_pred[:, :2] + dt[:, None] * (params.cf_kp * err + x_i)
                w_accel = np.where(ok_f, np.minimum(params.cf_kp * dt, 1.0), 0.0)
            else:  # weighted, eq. (8) on wrapped differences
                w_accel = w_paper
                rp = e_pred[:, :2] + w_accel[:, None] * frames.wrap_angle(tilt - e_pred[:, :2])
            euler = np.stack([frames.wrap_angle(rp[:, 0]),
                              np.clip(rp[:, 1], -_PITCH_MAX, _PITCH_MAX), e_pred[:, 2]], -1)
            q = frames.euler_to_quat(euler)

    maneuver = _classify(params, w_accel)
    omega_last = w
    initialised = state.initialised
    init_time, init_sum, init_count = state.init_time, state.init_sum, state.init_count
    if params.init_mode == 'accel_window' and not bool(np.all(initialised)):
        (q, euler, x_i, bias, hold, initialised, init_time, init_sum,
         init_count) = _accel_window(params, state, q, euler, x_i, bias, hold, f, ok_f,
                                     norm_error, rate, dt)
        maneuver = np.where(initialised, maneuver, MANEUVER_INIT)
        w_accel = np.where(initialised, w_accel, 0.0)
    new_state = State(q_ned_frd=q, euler=euler, x_i=x_i, bias=bias, norm_lp=norm_lp,
                      hold=hold, omega_last=omega_last,
                      has_omega=state.has_omega | ok_w, initialised=initialised,
                      init_time=init_time, init_sum=init_sum, init_count=init_count)
    out = StepOutput(euler=euler, q_ned_frd=q, euler_accel=tilt, w_accel=w_accel,
                     w_gyro=1.0 - w_accel, maneuver=maneuver, valid=initialised.copy(),
                     norm_error=norm_error, bias=bias)
    return new_state, out


def _improved(params: EstimatorParams, state: State, f: np.ndarray, f_norm: np.ndarray,
              w: np.ndarray, w_int: np.ndarray, dt: np.ndarray, ok_f: np.ndarray,
              norm_error: np.ndarray) -> tuple[np.ndarray, ...]:
    """Gated quaternion filter with bias estimation; returns (q, bias, norm_lp, hold, gate)."""
    w_c = w - state.bias
    if params.improved_norm_tau > 0.0:
        alpha = dt / (params.improved_norm_tau + dt)
        norm_lp = np.where(ok_f, state.norm_lp + alpha * (norm_error - state.norm_lp),
                           state.norm_lp)
    else:
        norm_lp = norm_error
    rate = np.sqrt(np.sum(w_c * w_c, axis=-1))
    gate = (sigmoid_weight(norm_lp, params.improved_norm_threshold, params.improved_norm_width)
            * rate_weight(rate, params.improved_rate_threshold))
    gate = np.where(ok_f, gate, 0.0)
    high = gate < params.maneuver_gyro_below
    hold = np.where(high, params.improved_hold_time, np.maximum(state.hold - dt, 0.0))
    gate = np.where(hold > 0.0, 0.0, gate)

    q_pred = frames.quat_integrate_body_rate(state.q_ned_frd, w_int - state.bias, dt)
    if params.improved_speed > 0.0:
        u = params.improved_speed
        f = f - np.stack([np.zeros_like(f_norm), w_c[:, 2] * u, -w_c[:, 1] * u], -1)
        f_norm = np.sqrt(np.sum(f * f, axis=-1))
        f_norm = np.where(f_norm > 0.0, f_norm, 1.0)
    a = -f / f_norm[:, None]  # measured 'down' direction in body axes
    x, y, z, qw = q_pred[:, 0], q_pred[:, 1], q_pred[:, 2], q_pred[:, 3]
    # Predicted 'down' (NED z) in body axes: R^T e3 = third row of R_ned_frd.
    v = np.stack([2.0 * (x * z - y * qw), 2.0 * (y * z + x * qw), 1.0 - 2.0 * (x * x + y * y)],
                 -1)
    err = np.cross(a, v)  # rotation (body) that turns v towards a; no yaw component
    k = (params.improved_kp * gate * dt)[:, None]
    q = frames.quat_multiply(q_pred, frames.quat_from_rotvec(k * err))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    bias = np.clip(state.bias - (params.improved_ki * gate * dt)[:, None] * err,
                   -params.improved_bias_limit, params.improved_bias_limit)
    return q, bias, norm_lp, hold, gate


def _accel_window(params: EstimatorParams, state: State, q: np.ndarray, euler: np.ndarray,
                  x_i: np.ndarray, bias: np.ndarray, hold: np.ndarray, f: np.ndarray,
                  ok_f: np.ndarray, norm_error: np.ndarray, rate: np.ndarray, dt: np.ndarray
                  ) -> tuple[np.ndarray, ...]:
    """Initialise runs from the first stable accelerometer window."""
    waiting = ~state.initialised
    stable = ok_f & (norm_error < params.init_norm_threshold) & (
        rate < params.init_rate_threshold)
    init_time = np.where(waiting & stable, state.init_time + dt, 0.0)
    init_sum = _where(waiting & stable, state.init_sum + f, np.zeros_like(f))
    init_count = np.where(waiting & stable, state.init_count + 1, 0)
    ready = waiting & stable & (init_time >= params.init_window)
    mean_f = init_sum / np.maximum(init_count, 1)[:, None]
    e0 = np.concatenate([accel_tilt(mean_f), np.full((state.runs, 1),
                                                     math.radians(params.init_yaw_deg))], -1)
    placeholder = np.tile(launcher_euler(params), (state.runs, 1))
    euler = _where(ready, e0, _where(waiting, placeholder, euler))
    q = _where(waiting, frames.euler_to_quat(euler), q)
    x_i = _where(waiting, np.zeros_like(x_i), x_i)
    bias = _where(waiting, np.zeros_like(bias), bias)
    hold = np.where(waiting, 0.0, hold)
    initialised = state.initialised | ready
    return q, euler, x_i, bias, hold, initialised, init_time, init_sum, init_count


def _sample_dt(t: np.ndarray, runs: int) -> np.ndarray:
    """Return dt per sample, (S,) or (S, R), with 0 for the first sample."""
    t = np.asarray(t, dtype=float)
    if t.ndim == 1:
        return np.diff(t, prepend=t[:1])
    if t.shape[0] != runs:
        raise ValueError('t must be (S,) or (R, S)')
    return np.ascontiguousarray(np.diff(t, axis=1, prepend=t[:, :1]).T)


def run(params: EstimatorParams, f_frd: np.ndarray, omega_frd: np.ndarray, t: np.ndarray, *,
        valid_input: np.ndarray | None = None, state: State | None = None) -> BatchOutput:
    """
    Run the estimator over S samples of R runs (loop over samples, vectorised over runs).

    :param params: estimator parameters.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD body.
    :param t: (S,) or (R, S) sample times s (the first sample gets dt = 0).
    :param valid_input: optional (R, S) bool mask of usable samples.
    :param state: optional initial state (default :func:`init_state`).
    :return: stacked outputs, every field (R, S, ...), and the final state.
    """
    f = np.asarray(f_frd, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    if f.ndim != 3 or f.shape[-1] != 3 or w.shape != f.shape:
        raise ValueError('f_frd and omega_frd must both be (R, S, 3)')
    runs, samples = f.shape[:2]
    dts = _sample_dt(t, runs)
    if dts.shape[0] != samples:
        raise ValueError('t does not match the number of samples')
    f_s = np.ascontiguousarray(np.moveaxis(f, 1, 0))
    w_s = np.ascontiguousarray(np.moveaxis(w, 1, 0))
    v_s = None
    if valid_input is not None:
        v_s = np.ascontiguousarray(np.broadcast_to(np.asarray(valid_input, dtype=bool),
                                                   (runs, samples)).T)
    if state is None:
        state = init_state(params, runs)
    outs = []
    for k in range(samples):
        state, out = step(params, state, f_s[k], w_s[k], dts[k],
                          None if v_s is None else v_s[k])
        outs.append(out)
    stacked = {name: np.stack([getattr(o, name) for o in outs], axis=1)
               for name in _OUTPUT_FIELDS}
    return BatchOutput(t=np.asarray(t, dtype=float), state=state, **stacked)


# --- Plain scalar reference (speed benchmark and cross-check) --------------------------------

def run_reference(params: EstimatorParams, f_frd: np.ndarray, omega_frd: np.ndarray,
                  t: np.ndarray) -> np.ndarray:
    """
    Run one estimator sample by sample on plain floats: the per-sample loop of a live node.

    Each run goes through :func:`auv_attitude.core.scalar_step.step_one` (the hot path of the
    live node and of the offline replay), one sample at a time; this is the speed baseline of
    the batched :func:`run` and agrees with it to rounding for every method and option.

    :param params: estimator parameters.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD body.
    :param t: (S,) sample times s.
    :return: (R, S, 3) roll, pitch, yaw rad.
    """
    from auv_attitude.core import scalar_step
    f_all = np.asarray(f_frd, dtype=float).tolist()
    w_all = np.asarray(omega_frd, dtype=float).tolist()
    dts = _sample_dt(t, len(f_all)).tolist()
    out = []
    for f_run, w_run in zip(f_all, w_all):
        state = scalar_step.init_scalar(params)
        rows = []
        for f, w, dt in zip(f_run, w_run, dts):
            state, res = scalar_step.step_one(params, state, tuple(f), tuple(w), dt)
            rows.append(res.euler)
        out.append(rows)
    return np.array(out, dtype=float).reshape(len(f_all), len(dts), 3)
