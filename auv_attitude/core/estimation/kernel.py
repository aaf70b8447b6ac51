# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The one implementation of every estimator: a compiled step of one run by one sample.

:func:`step` advances the filter of ONE run by ONE IMU sample, in scalar arithmetic compiled
by numba.  Everything else calls it: :func:`run_batch` loops it over runs and samples inside
compiled code (the Monte Carlo, R = 500), and
:class:`auv_attitude.core.estimation.stream.StreamEstimator`
calls it once per message (the live node and the offline replay, R = 1);
:func:`run_batch_parallel` is the same loop with the runs spread over threads.  So the
paper's logic and ours are written once, and the batched and the streaming estimates are the
same numbers.

The interface is flat float64 arrays, so that a call costs about a microsecond:

- parameters ``p`` (:data:`N_PARAMS`,), built once by :func:`pack_params` (choices as codes);
- state ``s`` (:data:`N_STATE`,), one row per run, laid out by :data:`STATE_SLOTS`;
- output ``out`` (:data:`N_OUT`,), laid out by :data:`OUTPUT_SLOTS`.

Frames and units are those of :mod:`auv_attitude.core.estimation.estimators`: body FRD, world NED,
quaternions xyzw (``q_ned_frd``), angles rad, rates rad/s, specific force m/s^2 (a level
vehicle at rest reads (0, 0, -g)), times s.  The method descriptions are in that module.

Set ``NUMBA_DISABLE_JIT=1`` to run the same source as plain Python (for a debugger).
"""

from __future__ import annotations

import math

import numba
import numpy as np

METHODS = ('accel', 'gyro', 'complementary', 'weighted', 'improved')
INIT_MODES = ('launcher', 'accel_window')
GYRO_INTEGRATIONS = ('quaternion', 'euler')
RATE_INTERPOLATIONS = ('trapezoid', 'hold')
WEIGHTED_GYRO = ('fused', 'independent')

# Maneuver classes reported per sample.
MANEUVER_INIT = 0  # initialising, no estimate
MANEUVER_HIGH = 1  # high maneuver: gyro only
MANEUVER_BLEND = 2  # transition: blending
MANEUVER_STABLE = 3  # stable: accelerometer trusted

COS_MIN = 1e-6  # |cos(pitch)| floor in the Euler-rate relation (singular at 90 deg)
PITCH_MAX = 0.5 * math.pi - 1e-6  # rad, Euler-integration pitch clip
SIG_CLIP = 60.0  # exp() argument clip of the sigmoid
F_MIN = 0.1  # fraction of g below which a specific force reading carries no tilt

_TWO_PI = 2.0 * math.pi
#: The norm of the world-frame low-pass sees the linear acceleration along gravity only: its
#: error squared times this is the isotropic guess of all three axes.
_LP_AXES = 3.0
_NAN = math.nan


def _layout(fields: tuple[tuple[str, int], ...]) -> dict[str, slice]:
    """Return consecutive slices for (name, length) fields."""
    slots, start = {}, 0
    for name, length in fields:
        slots[name] = slice(start, start + length)
        start += length
    return slots


#: Parameter vector: (EstimatorParams field, kind); 'choice' fields hold the index of the value
#: in the matching tuple above, 'flag' fields 0/1.
PARAM_FIELDS = (
    ('method', METHODS), ('gravity', None), ('gyro_integration', GYRO_INTEGRATIONS),
    ('rate_interpolation', RATE_INTERPOLATIONS), ('init_mode', INIT_MODES),
    ('init_roll_deg', None), ('init_pitch_deg', None), ('init_yaw_deg', None),
    ('init_window', None), ('init_norm_threshold', None), ('init_rate_threshold', None),
    ('cf_kp', None), ('cf_ki', None),
    ('weighted_norm_threshold', None), ('weighted_norm_width', None),
    ('weighted_norm_tau', None), ('weighted_rate_threshold', None),
    ('weighted_gyro', WEIGHTED_GYRO),
    ('maneuver_gyro_below', None), ('maneuver_accel_above', None),
    ('improved_gyro_noise', None), ('improved_gyro_bias_sigma', None),
    ('improved_gyro_bias_walk', None), ('improved_gyro_scale', None),
    ('improved_accel_noise', None), ('improved_accel_misalignment', None),
    ('improved_init_sigma', None), ('improved_disturbance_time', None),
    ('improved_vibration_time', None),
    ('improved_lever_arm', None), ('improved_norm_tau', None), ('improved_norm_reject', None),
    ('improved_hold_time', None), ('improved_bias_limit', None),
    ('improved_innovation_gate', None), ('improved_speed', None),
    ('improved_accel_lp_time', None), ('improved_accel_lp_floor', None),
    ('rest_tau', None), ('rest_min_time', None), ('rest_gyro_threshold', None),
    ('rest_accel_threshold', None),
)
N_PARAMS = len(PARAM_FIELDS)
_PI = {name: i for i, (name, _) in enumerate(PARAM_FIELDS)}
_P_METHOD, _P_G, _P_GYRO_INT = _PI['method'], _PI['gravity'], _PI['gyro_integration']
_P_RATE_INTERP, _P_INIT_MODE = _PI['rate_interpolation'], _PI['init_mode']
_P_INIT_ROLL, _P_INIT_PITCH = _PI['init_roll_deg'], _PI['init_pitch_deg']
_P_INIT_YAW, _P_INIT_WINDOW = _PI['init_yaw_deg'], _PI['init_window']
_P_INIT_NORM, _P_INIT_RATE = _PI['init_norm_threshold'], _PI['init_rate_threshold']
_P_CF_KP, _P_CF_KI = _PI['cf_kp'], _PI['cf_ki']
_P_W_NORM, _P_W_WIDTH = _PI['weighted_norm_threshold'], _PI['weighted_norm_width']
_P_W_TAU, _P_W_RATE = _PI['weighted_norm_tau'], _PI['weighted_rate_threshold']
_P_W_GYRO = _PI['weighted_gyro']
_P_GYRO_BELOW, _P_ACCEL_ABOVE = _PI['maneuver_gyro_below'], _PI['maneuver_accel_above']
_P_I_GN, _P_I_BSIG = _PI['improved_gyro_noise'], _PI['improved_gyro_bias_sigma']
_P_I_BWALK, _P_I_SCALE = _PI['improved_gyro_bias_walk'], _PI['improved_gyro_scale']
_P_I_AN, _P_I_MIS = _PI['improved_accel_noise'], _PI['improved_accel_misalignment']
_P_I_ISIG, _P_I_TDIST = _PI['improved_init_sigma'], _PI['improved_disturbance_time']
_P_I_TVIB = _PI['improved_vibration_time']
_P_I_LEVER, _P_I_TAU = _PI['improved_lever_arm'], _PI['improved_norm_tau']
_P_I_REJECT, _P_I_HOLD = _PI['improved_norm_reject'], _PI['improved_hold_time']
_P_I_BIAS_LIMIT, _P_I_GATE = _PI['improved_bias_limit'], _PI['improved_innovation_gate']
_P_I_SPEED = _PI['improved_speed']
_P_I_LPT, _P_I_LPF = _PI['improved_accel_lp_time'], _PI['improved_accel_lp_floor']
_P_R_TAU, _P_R_MIN = _PI['rest_tau'], _PI['rest_min_time']
_P_R_GYRO, _P_R_ACCEL = _PI['rest_gyro_threshold'], _PI['rest_accel_threshold']

_ACCEL, _GYRO, _COMPLEMENTARY, _WEIGHTED, _IMPROVED = range(len(METHODS))

#: Error state of ``improved``: attitude (rad, world NED), gyro bias (rad/s, FRD), accelerometer
#: misalignment (rad, FRD).
N_KF = 9

#: State row of one run: q_ned_frd (xyzw), euler (roll, pitch, yaw rad), x_i (complementary
#: integrators roll, pitch, rad/s), bias (gyro-bias estimate rad/s FRD), norm_lp (low-passed
#: norm error), hold (s of gate hold left), omega_last (last good rate rad/s FRD), has_omega
#: (0/1), initialised (0/1), init_time (s), init_sum (m/s^2) and init_count of the
#: accel_window accumulator; q_gyro, euler_gyro the gyro-only attitude that ``weighted`` with
#: ``weighted_gyro: independent`` integrates on its own (the paper's eq. 8 read literally);
#: rest_gyro_lp (rad/s), rest_accel_lp (m/s^2) low-passed raw samples and rest_time (s) of the
#: rest detector; init_gyro_sum (rad/s) the accel_window gyro accumulator; g_ref (m/s^2) the
#: specific-force norm learned at rest; accel_world_lp (m/s^2, NED) the low-passed specific
#: force in the world frame and accel_dev_lp ((m/s^2)^2) the low-passed squared deviation from
#: it; accel_inertial_lp (m/s^2, NED) the specific force low-passed in the world frame over
#: improved_accel_lp_time, turned with every correction, and accel_lp_age (s) its age since
#: the last reset; misalignment (rad, FRD) the accelerometer
#: misalignment estimate and cov (N_KF x N_KF, row-major) the error covariance of
#: ``improved``.  Last, kf_dx, kf_h and kf_ph are the work vectors of one step's Kalman
#: update (error state, measurement row, P h): they carry nothing from one sample to the
#: next, and keep the per-sample step free of heap allocations.
STATE_SLOTS = _layout((('q_ned_frd', 4), ('euler', 3), ('x_i', 2), ('bias', 3),
                       ('norm_lp', 1), ('hold', 1), ('omega_last', 3), ('has_omega', 1),
                       ('initialised', 1), ('init_time', 1), ('init_sum', 3),
                       ('init_count', 1), ('q_gyro', 4), ('euler_gyro', 3),
                       ('rest_gyro_lp', 3), ('rest_accel_lp', 3), ('rest_time', 1),
                       ('init_gyro_sum', 3), ('g_ref', 1), ('misalignment', 3),
                       ('accel_world_lp', 3), ('accel_dev_lp', 1),
                       ('accel_inertial_lp', 6), ('accel_lp_age', 1), ('cov', N_KF * N_KF),
                       ('kf_dx', N_KF), ('kf_h', N_KF), ('kf_ph', N_KF)))
N_STATE = max(s.stop for s in STATE_SLOTS.values())
_S = {name: slot.start for name, slot in STATE_SLOTS.items()}
_S_Q, _S_E, _S_XI, _S_BIAS = _S['q_ned_frd'], _S['euler'], _S['x_i'], _S['bias']
_S_NLP, _S_HOLD, _S_WLAST = _S['norm_lp'], _S['hold'], _S['omega_last']
_S_HASW, _S_INIT, _S_ITIME = _S['has_omega'], _S['initialised'], _S['init_time']
_S_ISUM, _S_ICOUNT = _S['init_sum'], _S['init_count']
_S_QG, _S_EG = _S['q_gyro'], _S['euler_gyro']
_S_RGLP, _S_RALP, _S_RTIME = _S['rest_gyro_lp'], _S['rest_accel_lp'], _S['rest_time']
_S_ADEV, _S_AWLP = _S['accel_dev_lp'], _S['accel_world_lp']
_S_ILP, _S_LAGE = _S['accel_inertial_lp'], _S['accel_lp_age']
_S_IGSUM, _S_GREF, _S_MU, _S_P = (_S['init_gyro_sum'], _S['g_ref'], _S['misalignment'],
                                  _S['cov'])
_S_DX, _S_H, _S_PH = _S['kf_dx'], _S['kf_h'], _S['kf_ph']

#: Output row of one sample: euler (rad; yaw gyro-propagated), q_ned_frd (xyzw), euler_accel
#: (accelerometer roll, pitch rad), w_accel, w_gyro (sum 1), maneuver (class code), valid
#: (0/1), norm_error (|norm(f) - g| / g), bias (rad/s FRD).
OUTPUT_SLOTS = _layout((('euler', 3), ('q_ned_frd', 4), ('euler_accel', 2), ('w_accel', 1),
                        ('w_gyro', 1), ('maneuver', 1), ('valid', 1), ('norm_error', 1),
                        ('bias', 3)))
N_OUT = max(s.stop for s in OUTPUT_SLOTS.values())
_O = {name: slot.start for name, slot in OUTPUT_SLOTS.items()}
_O_E, _O_Q, _O_TILT = _O['euler'], _O['q_ned_frd'], _O['euler_accel']
_O_WACC, _O_WGYRO, _O_MAN = _O['w_accel'], _O['w_gyro'], _O['maneuver']
_O_VALID, _O_NERR, _O_BIAS = _O['valid'], _O['norm_error'], _O['bias']


def pack_params(params) -> np.ndarray:
    """
    Return the parameter vector of validated estimator parameters.

    :param params: an :class:`auv_attitude.core.estimation.estimators.EstimatorParams`.
    :return: (N_PARAMS,) float64.
    """
    p = np.empty(N_PARAMS)
    for i, (name, choices) in enumerate(PARAM_FIELDS):
        value = getattr(params, name)
        p[i] = choices.index(value) if choices is not None else float(value)
    return p


_jit = numba.njit(cache=True, nogil=True)


# --- scalar helpers (xyzw quaternions) ---------------------------------------------------------

@_jit
def wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return (a + math.pi) % _TWO_PI - math.pi


@_jit
def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


@_jit
def qmul(ax, ay, az, aw, bx, by, bz, bw):
    """Return the Hamilton product a * b of two xyzw quaternions."""
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


@_jit
def qunit(x, y, z, w):
    """Return a quaternion divided by its norm (NaN for a zero quaternion)."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        return _NAN, _NAN, _NAN, _NAN
    return x / n, y / n, z / n, w / n


@_jit
def from_rotvec(rx, ry, rz):
    """Return the xyzw quaternion of a rotation vector (rad)."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if not math.isfinite(angle):
        return _NAN, _NAN, _NAN, _NAN
    half = 0.5 * angle
    k = math.sin(half) / angle if angle > 1e-12 else 0.5 - angle * angle / 48.0
    return rx * k, ry * k, rz * k, math.cos(half)


@_jit
def integrate(x, y, z, w, wx, wy, wz, dt):
    """Propagate q_ned_frd by a body rate (rad/s, FRD) held over dt (s): exact exp map."""
    dx, dy, dz, dw = from_rotvec(wx * dt, wy * dt, wz * dt)
    x, y, z, w = qmul(x, y, z, w, dx, dy, dz, dw)
    return qunit(x, y, z, w)


@_jit
def quat_to_euler(x, y, z, w):
    """Return ZYX roll, pitch, yaw (rad) of an xyzw body-to-world quaternion."""
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(_clip(2.0 * (w * y - z * x), -1.0, 1.0)),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@_jit
def euler_to_quat(roll, pitch, yaw):
    """Return the xyzw quaternion of ZYX Euler angles (rad)."""
    hr, hp, hy = 0.5 * roll, 0.5 * pitch, 0.5 * yaw
    cr, sr = math.cos(hr), math.sin(hr)
    cp, sp = math.cos(hp), math.sin(hp)
    cy, sy = math.cos(hy), math.sin(hy)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


@_jit
def accel_tilt(fx, fy, fz):
    """Return roll, pitch (rad) from a specific force (FRD), eq. (5) with atan2."""
    return math.atan2(-fy, -fz), math.atan2(fx, math.sqrt(fy * fy + fz * fz))


@_jit
def euler_rates(roll, pitch, wx, wy, wz):
    """Return ZYX Euler-angle rates of a body rate (FRD), eq. (6), |cos(pitch)| floored."""
    sp, cp = math.sin(roll), math.cos(roll)
    st, ct = math.sin(pitch), math.cos(pitch)
    if abs(ct) < COS_MIN:
        ct = math.copysign(COS_MIN, ct)
    a = wy * sp + wz * cp
    return wx + a * st / ct, wy * cp - wz * sp, a / ct


@_jit
def sigmoid_weight(x, threshold, width):
    """Return the decreasing sigmoid 1 / (1 + exp((x - threshold) / width))."""
    return 1.0 / (1.0 + math.exp(_clip((x - threshold) / width, -SIG_CLIP, SIG_CLIP)))


@_jit
def rate_weight(rate, threshold):
    """Return the linear rate weight clip(1 - rate / threshold, 0, 1)."""
    return _clip(1.0 - rate / threshold, 0.0, 1.0)


_H = math.sqrt(0.5)


@_jit
def enu_pose(out, pose):
    """
    Write the ROS attitude of a step's output ``out`` (N_OUT,) into ``pose`` (7,).

    ``pose`` = q_enu_flu xyzw (w >= 0), then roll, pitch, yaw rad (REP 103).
    ``R_enu_flu = C R_ned_frd D`` as :func:`auv_attitude.core.frames.q_ned_frd_to_enu_flu`,
    in floats, so the per-message path makes one compiled call for it.
    """
    x, y, z, w = qmul(out[_O_Q], out[_O_Q + 1], out[_O_Q + 2], out[_O_Q + 3],
                      1.0, 0.0, 0.0, 0.0)
    x, y, z, w = qunit(*qmul(_H, _H, 0.0, 0.0, x, y, z, w))
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    pose[0], pose[1], pose[2], pose[3] = x, y, z, w
    pose[4], pose[5], pose[6] = quat_to_euler(x, y, z, w)


@_jit
def euler_errors_deg(est, true, valid, out):
    """
    Write wrapped Euler errors in degrees into ``out``, NaN where a sample is not valid.

    :func:`auv_attitude.core.analysis.metrics.euler_error_deg` (the definition) compiled:
    ``degrees(wrap(est - true))`` in the same operations, so the same numbers to the bit.

    :param est: (R, S, 3) estimated roll, pitch, yaw rad.
    :param true: (R, S, 3) true roll, pitch, yaw rad (a broadcast view is fine).
    :param valid: (R, S) bool.
    :param out: (R, S, 3) written, deg in [-180, 180) or NaN.
    """
    for r in range(est.shape[0]):
        for k in range(est.shape[1]):
            for i in range(3):
                out[r, k, i] = (math.degrees(wrap(est[r, k, i] - true[r, k, i]))
                                if valid[r, k] else _NAN)


# --- the step ------------------------------------------------------------------------------------

@_jit
def reset(p, s):
    """
    Write the state before the first sample into ``s`` (N_STATE,).

    In ``launcher`` mode the run is initialised at the launcher attitude; in ``accel_window``
    mode it holds that attitude as a placeholder and waits for a stable window.
    """
    roll = math.radians(p[_P_INIT_ROLL])
    pitch = math.radians(p[_P_INIT_PITCH])
    yaw = math.radians(p[_P_INIT_YAW])
    s[:] = 0.0
    s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3] = euler_to_quat(roll, pitch, yaw)
    s[_S_E], s[_S_E + 1], s[_S_E + 2] = roll, pitch, yaw
    s[_S_QG:_S_QG + 4] = s[_S_Q:_S_Q + 4]
    s[_S_EG:_S_EG + 3] = s[_S_E:_S_E + 3]
    s[_S_INIT] = 1.0 if int(p[_P_INIT_MODE]) == 0 else 0.0
    s[_S_GREF] = p[_P_G]
    _kf_reset(p, s, p[_P_I_ISIG], p[_P_I_BSIG])


@_jit
def _kf_reset(p, s, sig_att, sig_bias):
    """Set the error covariance of ``improved``: attitude, bias, misalignment 1-sigma."""
    for i in range(N_KF * N_KF):
        s[_S_P + i] = 0.0
    for i in range(3):
        s[_S_P + i * (N_KF + 1)] = sig_att * sig_att
        s[_S_P + (3 + i) * (N_KF + 1)] = sig_bias * sig_bias
        s[_S_P + (6 + i) * (N_KF + 1)] = p[_P_I_MIS] * p[_P_I_MIS]


@_jit
def _kf_gain_row(s, dx, i, k, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8):
    """Add ``k * innov`` to dx[i]; subtract ``k * (a0, ..., a8)`` from covariance row i."""
    dx[i] += k * innov
    row = _S_P + i * N_KF
    s[row] -= k * a0
    s[row + 1] -= k * a1
    s[row + 2] -= k * a2
    s[row + 3] -= k * a3
    s[row + 4] -= k * a4
    s[row + 5] -= k * a5
    s[row + 6] -= k * a6
    s[row + 7] -= k * a7
    s[row + 8] -= k * a8


@_jit
def _kf_scalar_update(s, h, resid, var, dx, gate):
    """
    One scalar measurement ``resid = h . dx_true + noise(var)`` into the error state dx.

    Returns False (and changes nothing) when the innovation exceeds ``gate`` sigmas.  The
    products P h are summed over the non-zero entries of h in column order, into nine
    locals (a0..a8 = P h), so that the compiled step keeps them in registers.
    """
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = 0.0
    for j in range(N_KF):
        hj = h[j]
        if hj != 0.0:
            c = _S_P + j
            a0 += s[c] * hj
            a1 += s[c + N_KF] * hj
            a2 += s[c + 2 * N_KF] * hj
            a3 += s[c + 3 * N_KF] * hj
            a4 += s[c + 4 * N_KF] * hj
            a5 += s[c + 5 * N_KF] * hj
            a6 += s[c + 6 * N_KF] * hj
            a7 += s[c + 7 * N_KF] * hj
            a8 += s[c + 8 * N_KF] * hj
    sv = (var + h[0] * a0 + h[1] * a1 + h[2] * a2 + h[3] * a3 + h[4] * a4 + h[5] * a5
          + h[6] * a6 + h[7] * a7 + h[8] * a8)
    innov = resid
    for j in range(N_KF):
        innov -= h[j] * dx[j]
    if not (sv > 0.0) or innov * innov > gate * gate * sv:
        return False
    _kf_gain_row(s, dx, 0, a0 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 1, a1 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 2, a2 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 3, a3 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 4, a4 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 5, a5 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 6, a6 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 7, a7 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    _kf_gain_row(s, dx, 8, a8 / sv, innov, a0, a1, a2, a3, a4, a5, a6, a7, a8)
    return True


@_jit
def _improved(p, s, fx, fy, fz, f_norm, wx, wy, wz, ix, iy, iz, dt, ok_f, rest):
    """
    Error-state Kalman filter of attitude, gyro bias and accelerometer misalignment.

    Propagates the bias-corrected gyro exactly (exp map), grows the covariance with the
    gyro's noise, scale/misalignment and bias walk; corrects with the gravity direction,
    whose variance is the sensor's plus a coloured disturbance from the low-passed norm error
    and the lever-arm centripetal acceleration; rejects the accelerometer (with a hold) during
    gross maneuvers; at rest adds the zero-rate measurement of the bias.  Writes q, bias,
    misalignment and covariance into s; returns (accelerometer trust in [0, 1], norm_lp, hold).
    """
    bx, by, bz = s[_S_BIAS], s[_S_BIAS + 1], s[_S_BIAS + 2]
    wcx, wcy, wcz = wx - bx, wy - by, wz - bz
    rate = math.sqrt(wcx * wcx + wcy * wcy + wcz * wcz)
    x, y, z, w = integrate(s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3],
                           ix - bx, iy - by, iz - bz, dt)
    # R_ned_frd of the prediction.
    r00, r01, r02 = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)
    r10, r11, r12 = 2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)
    r20, r21, r22 = 2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)

    # Covariance: P <- Phi P Phi^T + Q with d(att)/dt = -R d(bias).
    if dt > 0.0:
        for c in range(N_KF):
            t0 = s[_S_P + 3 * N_KF + c]
            t1 = s[_S_P + 4 * N_KF + c]
            t2 = s[_S_P + 5 * N_KF + c]
            s[_S_P + c] -= dt * (r00 * t0 + r01 * t1 + r02 * t2)
            s[_S_P + N_KF + c] -= dt * (r10 * t0 + r11 * t1 + r12 * t2)
            s[_S_P + 2 * N_KF + c] -= dt * (r20 * t0 + r21 * t1 + r22 * t2)
        for r in range(N_KF):
            t0 = s[_S_P + r * N_KF + 3]
            t1 = s[_S_P + r * N_KF + 4]
            t2 = s[_S_P + r * N_KF + 5]
            s[_S_P + r * N_KF] -= dt * (r00 * t0 + r01 * t1 + r02 * t2)
            s[_S_P + r * N_KF + 1] -= dt * (r10 * t0 + r11 * t1 + r12 * t2)
            s[_S_P + r * N_KF + 2] -= dt * (r20 * t0 + r21 * t1 + r22 * t2)
        sf = p[_P_I_SCALE] * rate * dt
        q_att = p[_P_I_GN] * p[_P_I_GN] * dt + sf * sf
        q_bias = p[_P_I_BWALK] * p[_P_I_BWALK] * dt
        for i in range(3):
            s[_S_P + i * (N_KF + 1)] += q_att
            s[_S_P + (3 + i) * (N_KF + 1)] += q_bias

    # Maneuver detection on the low-passed signed norm error against the learned gravity.
    g_ref = s[_S_GREF]
    norm_lp = s[_S_NLP]
    if ok_f:
        e_n = (f_norm - g_ref) / g_ref
        tau = p[_P_I_TAU]
        alpha = dt / (tau + dt) if tau > 0.0 else 1.0
        norm_lp = norm_lp + alpha * (e_n - norm_lp)
    dist = abs(norm_lp)
    dev = s[_S_ADEV]
    if ok_f:
        # Varying accelerations, also those perpendicular to gravity that leave the norm
        # unchanged: the squared deviation of the specific force, in the world frame (where
        # gravity stands still while the body turns), from its low-pass.
        awx = r00 * fx + r01 * fy + r02 * fz
        awy = r10 * fx + r11 * fy + r12 * fz
        awz = r20 * fx + r21 * fy + r22 * fz
        if s[_S_AWLP + 2] == 0.0:
            s[_S_AWLP], s[_S_AWLP + 1], s[_S_AWLP + 2] = awx, awy, awz
        a_r = dt / (p[_P_R_TAU] + dt)
        s[_S_AWLP] += a_r * (awx - s[_S_AWLP])
        s[_S_AWLP + 1] += a_r * (awy - s[_S_AWLP + 1])
        s[_S_AWLP + 2] += a_r * (awz - s[_S_AWLP + 2])
        ex = awx - s[_S_AWLP]
        ey = awy - s[_S_AWLP + 1]
        ez = awz - s[_S_AWLP + 2]
        tau = p[_P_I_TAU]
        alpha = dt / (tau + dt) if tau > 0.0 else 1.0
        dev = dev + alpha * (ex * ex + ey * ey + ez * ez - dev)
        s[_S_ADEV] = dev
    if ok_f and dist > p[_P_I_REJECT]:
        hold = p[_P_I_HOLD]
    else:
        hold = max(s[_S_HOLD] - dt, 0.0)

    dx = s[_S_DX:_S_DX + N_KF]
    h = s[_S_H:_S_H + N_KF]
    for i in range(N_KF):
        dx[i] = 0.0
        h[i] = 0.0
    trust = 0.0
    if ok_f and dt > 0.0:
        u = p[_P_I_SPEED]
        if u > 0.0:  # transport acceleration omega x (u, 0, 0) of a vehicle moving forward
            fy = fy - wcz * u
            fz = fz + wcy * u
            f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        t_lp = p[_P_I_LPT]
        # From rest (accel_window) the gravity measurement is the low-pass; from a launcher
        # it is the instantaneous direction: a launched vehicle's velocity change (tube
        # exit, deceleration) does not average out, so there the low-pass carries a bias.
        use_lp = t_lp > 0.0 and int(p[_P_INIT_MODE]) == 1
        if use_lp and f_norm > 0.0:
            # The misalignment-corrected specific force (I - [mu x]) f, low-passed in the
            # world frame (two stages, restarted after a sample without a usable specific
            # force, turned with every correction): the body's turning is taken out by the
            # attitude, so what the low-pass removes is the linear acceleration, whose
            # integral (the velocity) stays bounded.  Its error, the low-passed acceleration,
            # is estimated from the low-pass's own norm error and a velocity-change floor,
            # correlated over its age.
            mx, my, mz = s[_S_MU], s[_S_MU + 1], s[_S_MU + 2]
            cx = fx - (my * fz - mz * fy)
            cy = fy - (mz * fx - mx * fz)
            cz = fz - (mx * fy - my * fx)
            cw = (r00 * cx + r01 * cy + r02 * cz, r10 * cx + r11 * cy + r12 * cz,
                  r20 * cx + r21 * cy + r22 * cz)
            age = s[_S_LAGE]
            t_st = 0.5 * t_lp  # two first-order stages of half the time each
            a_l = dt / (min(age, t_st) + dt)
            for i in range(3):
                s[_S_ILP + 3 + i] += a_l * (cw[i] - s[_S_ILP + 3 + i])
                s[_S_ILP + i] += a_l * (s[_S_ILP + 3 + i] - s[_S_ILP + i])
            age += dt
            s[_S_LAGE] = age
            t_eff = min(age, t_lp)
            mx_, my_, mz_ = s[_S_ILP], s[_S_ILP + 1], s[_S_ILP + 2]
            m_norm = math.sqrt(mx_ * mx_ + my_ * my_ + mz_ * mz_)
            if m_norm > 0.0:
                k = g_ref / m_norm
                e_lp = m_norm - g_ref
                # A velocity change dv leaves about dv / t_eff in a low-pass of age t_eff.
                dv = p[_P_I_LPF] * t_lp
                v_lp = _LP_AXES * e_lp * e_lp + (dv / t_eff) ** 2
                cen = rate * rate * p[_P_I_LEVER]
                var_s = p[_P_I_AN] * p[_P_I_AN] / dt
                var = var_s + (2.0 * v_lp * t_eff + cen * cen * p[_P_I_TDIST]) / dt
                trust = (dv / t_lp) ** 2 / v_lp
                # m = -g e_z + g dtheta x e_z: x = g dtheta_y, y = -g dtheta_x.
                h[1] = g_ref
                _kf_scalar_update(s, h, mx_ * k, var, dx, p[_P_I_GATE])
                h[1] = 0.0
                h[0] = -g_ref
                _kf_scalar_update(s, h, my_ * k, var, dx, p[_P_I_GATE])
                h[0] = 0.0
        if f_norm > 0.0 and hold <= 0.0 and not use_lp:
            k = g_ref / f_norm
            zx, zy, zz = fx * k, fy * k, fz * k
            vx, vy, vz = r20, r21, r22  # R^T e_down, predicted 'down' in body axes
            mx, my, mz = s[_S_MU], s[_S_MU + 1], s[_S_MU + 2]
            # predicted f = -g (I + [mu x]) v
            px = -g_ref * (vx + my * vz - mz * vy)
            py = -g_ref * (vy + mz * vx - mx * vz)
            pz = -g_ref * (vz + mx * vy - my * vx)
            var_s = p[_P_I_AN] * p[_P_I_AN] / dt
            cen = rate * rate * p[_P_I_LEVER]
            d_acc = g_ref * dist
            # Sustained accelerations (seen in the norm, and the centripetal term) stay
            # correlated for improved_disturbance_time, varying ones (the deviation from
            # the low-pass) for improved_vibration_time: per-sample variance = density / dt.
            var = var_s + ((d_acc * d_acc + cen * cen) * p[_P_I_TDIST]
                           + dev * p[_P_I_TVIB]) / dt
            trust = var_s / var
            res = (zx - px, zy - py, zz - pz)
            rows = ((r10, r00, 0.0, -vz, vy), (r11, r01, vz, 0.0, -vx),
                    (r12, r02, -vy, vx, 0.0))
            for kk in range(3):
                a0, a1, m0, m1, m2 = rows[kk]
                h[0] = -g_ref * a0
                h[1] = g_ref * a1
                h[6] = g_ref * m0
                h[7] = g_ref * m1
                h[8] = g_ref * m2
                _kf_scalar_update(s, h, res[kk], var, dx, p[_P_I_GATE])
            h[0] = h[1] = h[6] = h[7] = h[8] = 0.0
    if not (ok_f and dt > 0.0):
        s[_S_LAGE] = 0.0
    if rest:
        # At rest the true rate is zero: the low-passed gyro measures the bias.
        tau_r = p[_P_R_TAU]
        var_r = p[_P_I_GN] * p[_P_I_GN] / (2.0 * tau_r)
        for kk in range(3):
            h[3 + kk] = 1.0
            _kf_scalar_update(s, h, s[_S_RGLP + kk] - s[_S_BIAS + kk], var_r, dx,
                              p[_P_I_GATE])
            h[3 + kk] = 0.0
        if ok_f:
            g_ref = g_ref + dt / (tau_r + dt) * (f_norm - g_ref)
    # Inject the error state: attitude on the left (world frame), bias and misalignment added.
    dqx, dqy, dqz, dqw = from_rotvec(dx[0], dx[1], dx[2])
    x, y, z, w = qunit(*qmul(dqx, dqy, dqz, dqw, x, y, z, w))
    s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3] = x, y, z, w
    # The world-frame low-pass turns with the estimate (first order: m += dtheta x m).
    for j in (_S_ILP, _S_ILP + 3):
        mx_, my_, mz_ = s[j], s[j + 1], s[j + 2]
        s[j] += dx[1] * mz_ - dx[2] * my_
        s[j + 1] += dx[2] * mx_ - dx[0] * mz_
        s[j + 2] += dx[0] * my_ - dx[1] * mx_
    lim = p[_P_I_BIAS_LIMIT]
    for i in range(3):
        s[_S_BIAS + i] = _clip(s[_S_BIAS + i] + dx[3 + i], -lim, lim)
        s[_S_MU + i] += dx[6 + i]
    s[_S_GREF] = g_ref
    return trust, norm_lp, hold


@_jit
def _rest_detect(p, s, fx, fy, fz, wx, wy, wz, dt, ok):
    """
    Update the rest detector and return whether the sensor is at rest.

    Rest: for at least rest_min_time, every gyro and accelerometer sample stays within
    rest_gyro_threshold / rest_accel_threshold of its own low-pass (time constant rest_tau)
    and the low-passed gyro is within the bias limit.
    """
    if not ok:
        s[_S_RTIME] = 0.0
        return False
    if s[_S_HASW] == 0.0 or dt <= 0.0:
        a = 1.0
    else:
        a = dt / (p[_P_R_TAU] + dt)
    dg = 0.0
    da = 0.0
    big = 0.0
    vals = (wx, wy, wz, fx, fy, fz)
    for i in range(3):
        s[_S_RGLP + i] += a * (vals[i] - s[_S_RGLP + i])
        s[_S_RALP + i] += a * (vals[3 + i] - s[_S_RALP + i])
        e = vals[i] - s[_S_RGLP + i]
        dg += e * e
        e = vals[3 + i] - s[_S_RALP + i]
        da += e * e
        big = max(big, abs(s[_S_RGLP + i]))
    if (dg < p[_P_R_GYRO] * p[_P_R_GYRO] and da < p[_P_R_ACCEL] * p[_P_R_ACCEL]
            and big < p[_P_I_BIAS_LIMIT]):
        s[_S_RTIME] += dt
    else:
        s[_S_RTIME] = 0.0
    return s[_S_RTIME] >= p[_P_R_MIN]


@_jit
def _propagate(p, s, iq, ie, ix, iy, iz, dt):
    """Return the gyro prediction (q xyzw, roll, pitch, yaw) of the attitude at s[iq], s[ie]."""
    if int(p[_P_GYRO_INT]) == 0:
        x, y, z, w = integrate(s[iq], s[iq + 1], s[iq + 2], s[iq + 3], ix, iy, iz, dt)
        roll, pitch, yaw = quat_to_euler(x, y, z, w)
    else:
        dr, dp, dy = euler_rates(s[ie], s[ie + 1], ix, iy, iz)
        roll = wrap(s[ie] + dt * dr)
        pitch = _clip(s[ie + 1] + dt * dp, -PITCH_MAX, PITCH_MAX)
        yaw = wrap(s[ie + 2] + dt * dy)
        x, y, z, w = euler_to_quat(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw


@_jit
def step(p, s, fx, fy, fz, wx, wy, wz, dt, valid, out):
    """
    Advance one run by one IMU sample, in place.

    The attitude in ``s`` refers to the previous sample; ``dt`` is the time since then (0 for
    the very first sample, whose attitude is the initial one).  Bad input never poisons the
    state: a non-finite gyro sample is replaced by the last good rate; a non-finite or
    near-zero specific force gives no accelerometer correction (weight 0); a non-finite or
    non-positive ``dt`` propagates nothing; ``valid`` False ignores both sensors.

    :param p: (N_PARAMS,) from :func:`pack_params`.
    :param s: (N_STATE,) state of the run, updated in place.
    :param fx: specific force x m/s^2, FRD body (likewise fy, fz).
    :param wx: body rate x rad/s, FRD body (likewise wy, wz).
    :param dt: s since the previous sample.
    :param valid: False to ignore this sample's f and omega.
    :param out: (N_OUT,) written with this sample's output.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        dt = 0.0
    g = p[_P_G]
    method = int(p[_P_METHOD])
    ok_w = valid and math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)
    ok_f = valid and math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)
    if not ok_w:
        wx, wy, wz = s[_S_WLAST], s[_S_WLAST + 1], s[_S_WLAST + 2]
    if int(p[_P_RATE_INTERP]) == 0 and s[_S_HASW] != 0.0:
        ix = 0.5 * (s[_S_WLAST] + wx)
        iy = 0.5 * (s[_S_WLAST + 1] + wy)
        iz = 0.5 * (s[_S_WLAST + 2] + wz)
    else:
        ix, iy, iz = wx, wy, wz
    if not ok_f:
        fx = fy = fz = 0.0
    f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    ok_f = ok_f and f_norm > F_MIN * g
    if not ok_f:
        fx, fy, fz, f_norm = 0.0, 0.0, -g, g
    norm_error = abs(f_norm - g) / g if ok_f else 1.0
    rate = math.sqrt(wx * wx + wy * wy + wz * wz)
    t_roll, t_pitch = accel_tilt(fx, fy, fz)
    # A vehicle launched from a tube is never at rest while it runs: cruising at constant
    # velocity reads like rest to an IMU, and its small true rates would be taken for bias.
    # So the rest detector (the accel_window start, and improved's zero-rate measurement)
    # runs only on records that start at rest.
    rest_bias = False
    if int(p[_P_INIT_MODE]) == 1:
        rest_bias = _rest_detect(p, s, fx, fy, fz, wx, wy, wz, dt, ok_f and ok_w)

    # The paper's maneuver detector (used by 'weighted', reported by the others).
    tau = p[_P_W_TAU]
    norm_lp = s[_S_NLP]
    if tau > 0.0:
        alpha = dt / (tau + dt)
        if ok_f:
            norm_lp = norm_lp + alpha * (norm_error - norm_lp)
        e_gate = norm_lp
    else:
        e_gate = norm_error
    w_paper = 0.0
    if ok_f and method == _WEIGHTED:  # the weight only 'weighted' uses
        w_paper = (sigmoid_weight(e_gate, p[_P_W_NORM], p[_P_W_WIDTH])
                   * rate_weight(rate, p[_P_W_RATE]))

    hold = s[_S_HOLD]
    if method == _IMPROVED:
        w_accel, norm_lp, hold = _improved(p, s, fx, fy, fz, f_norm, wx, wy, wz, ix, iy, iz,
                                           dt, ok_f, rest_bias)
        x, y, z, w = s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3]
        roll, pitch, yaw = quat_to_euler(x, y, z, w)
    else:
        if method == _WEIGHTED and int(p[_P_W_GYRO]) == 1:
            # Eq. (8) read literally: the gyro attitude is integrated on its own from the
            # start and never sees the accelerometer; only the output is blended.
            x, y, z, w, roll, pitch, yaw = _propagate(p, s, _S_QG, _S_EG, ix, iy, iz, dt)
            s[_S_QG], s[_S_QG + 1], s[_S_QG + 2], s[_S_QG + 3] = x, y, z, w
            s[_S_EG], s[_S_EG + 1], s[_S_EG + 2] = roll, pitch, yaw
        else:
            x, y, z, w, roll, pitch, yaw = _propagate(p, s, _S_Q, _S_E, ix, iy, iz, dt)
        if method == _GYRO:
            w_accel = 0.0
        else:
            if method == _ACCEL:
                w_accel = 1.0 if ok_f else 0.0
                if ok_f:
                    roll, pitch = t_roll, t_pitch
            elif method == _COMPLEMENTARY:
                er = wrap(t_roll - s[_S_E]) if ok_f else 0.0
                ep = wrap(t_pitch - s[_S_E + 1]) if ok_f else 0.0
                s[_S_XI] += p[_P_CF_KI] * er * dt
                s[_S_XI + 1] += p[_P_CF_KI] * ep * dt
                roll = roll + dt * (p[_P_CF_KP] * er + s[_S_XI])
                pitch = pitch + dt * (p[_P_CF_KP] * ep + s[_S_XI + 1])
                w_accel = min(p[_P_CF_KP] * dt, 1.0) if ok_f else 0.0
            else:  # weighted, eq. (8) on wrapped differences
                w_accel = w_paper
                roll = roll + w_accel * wrap(t_roll - roll)
                pitch = pitch + w_accel * wrap(t_pitch - pitch)
            roll = wrap(roll)
            pitch = _clip(pitch, -PITCH_MAX, PITCH_MAX)
            x, y, z, w = euler_to_quat(roll, pitch, yaw)
        s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3] = x, y, z, w

    if w_accel < p[_P_GYRO_BELOW]:
        maneuver = MANEUVER_HIGH
    elif w_accel > p[_P_ACCEL_ABOVE]:
        maneuver = MANEUVER_STABLE
    else:
        maneuver = MANEUVER_BLEND

    if int(p[_P_INIT_MODE]) == 1 and s[_S_INIT] == 0.0:
        # accel_window: wait for init_window seconds of stable samples, then start from
        # the mean specific force of the window (yaw from init_yaw_deg).  Stable: the rest
        # detector's deviations are small (so ordinary sensor noise passes) and the
        # low-passed norm and rate are those of a sensor at rest.
        gl = s[_S_RGLP:_S_RGLP + 3]
        al = s[_S_RALP:_S_RALP + 3]
        a_norm = math.sqrt(al[0] * al[0] + al[1] * al[1] + al[2] * al[2])
        g_rate = math.sqrt(gl[0] * gl[0] + gl[1] * gl[1] + gl[2] * gl[2])
        stable = (ok_f and ok_w and s[_S_RTIME] > 0.0
                  and abs(a_norm - g) / g < p[_P_INIT_NORM] and g_rate < p[_P_INIT_RATE])
        if stable:
            s[_S_ITIME] += dt
            s[_S_ISUM] += fx
            s[_S_ISUM + 1] += fy
            s[_S_ISUM + 2] += fz
            s[_S_IGSUM] += wx
            s[_S_IGSUM + 1] += wy
            s[_S_IGSUM + 2] += wz
            s[_S_ICOUNT] += 1.0
        else:
            s[_S_ITIME] = 0.0
            s[_S_ISUM] = s[_S_ISUM + 1] = s[_S_ISUM + 2] = 0.0
            s[_S_IGSUM] = s[_S_IGSUM + 1] = s[_S_IGSUM + 2] = 0.0
            s[_S_ICOUNT] = 0.0
        ready = stable and s[_S_ITIME] >= p[_P_INIT_WINDOW]
        yaw = math.radians(p[_P_INIT_YAW])
        if ready:
            n = max(s[_S_ICOUNT], 1.0)
            roll, pitch = accel_tilt(s[_S_ISUM] / n, s[_S_ISUM + 1] / n, s[_S_ISUM + 2] / n)
        else:
            roll = math.radians(p[_P_INIT_ROLL])
            pitch = math.radians(p[_P_INIT_PITCH])
        x, y, z, w = euler_to_quat(roll, pitch, yaw)
        s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3] = x, y, z, w
        s[_S_QG], s[_S_QG + 1], s[_S_QG + 2], s[_S_QG + 3] = x, y, z, w
        s[_S_EG], s[_S_EG + 1], s[_S_EG + 2] = roll, pitch, yaw
        s[_S_XI] = s[_S_XI + 1] = 0.0
        s[_S_BIAS] = s[_S_BIAS + 1] = s[_S_BIAS + 2] = 0.0
        s[_S_MU] = s[_S_MU + 1] = s[_S_MU + 2] = 0.0
        hold = 0.0
        norm_lp = 0.0
        if ready:
            s[_S_INIT] = 1.0
            if method == _IMPROVED:
                # The window was a rest: its mean rate is the gyro bias, its mean norm g.
                n = max(s[_S_ICOUNT], 1.0)
                lim = p[_P_I_BIAS_LIMIT]
                for i in range(3):
                    s[_S_BIAS + i] = _clip(s[_S_IGSUM + i] / n, -lim, lim)
                s[_S_GREF] = math.sqrt(s[_S_ISUM] ** 2 + s[_S_ISUM + 1] ** 2
                                       + s[_S_ISUM + 2] ** 2) / n
                t_win = max(s[_S_ITIME], dt)
                sig_b = min(p[_P_I_BSIG], 3.0 * p[_P_I_GN] / math.sqrt(t_win))
                _kf_reset(p, s, p[_P_I_MIS], sig_b)
        else:
            maneuver = MANEUVER_INIT
            w_accel = 0.0

    s[_S_E], s[_S_E + 1], s[_S_E + 2] = roll, pitch, yaw
    s[_S_NLP] = norm_lp
    s[_S_HOLD] = hold
    s[_S_WLAST], s[_S_WLAST + 1], s[_S_WLAST + 2] = wx, wy, wz
    if ok_w:
        s[_S_HASW] = 1.0

    out[_O_E], out[_O_E + 1], out[_O_E + 2] = roll, pitch, yaw
    out[_O_Q], out[_O_Q + 1], out[_O_Q + 2], out[_O_Q + 3] = x, y, z, w
    out[_O_TILT], out[_O_TILT + 1] = t_roll, t_pitch
    out[_O_WACC] = w_accel
    out[_O_WGYRO] = 1.0 - w_accel
    out[_O_MAN] = maneuver
    out[_O_VALID] = s[_S_INIT]
    out[_O_NERR] = norm_error
    out[_O_BIAS], out[_O_BIAS + 1], out[_O_BIAS + 2] = (s[_S_BIAS], s[_S_BIAS + 1],
                                                        s[_S_BIAS + 2])


@_jit
def run_batch(p, s, f, w, dts, valid, out):
    """
    Run :func:`step` over S samples of R runs, in place.

    :param p: (N_PARAMS,) from :func:`pack_params`.
    :param s: (R, N_STATE) state, updated in place to the state after the last sample.
    :param f: (R, S, 3) specific force m/s^2, FRD body.
    :param w: (R, S, 3) body rate rad/s, FRD body.
    :param dts: (R, S) s since the previous sample (0 for the first).
    :param valid: (R, S) bool, False to ignore a sample.
    :param out: (R, S, N_OUT) written with every sample's output.
    """
    runs, samples = f.shape[0], f.shape[1]
    for r in range(runs):
        sr = s[r]
        for k in range(samples):
            step(p, sr, f[r, k, 0], f[r, k, 1], f[r, k, 2], w[r, k, 0], w[r, k, 1],
                 w[r, k, 2], dts[r, k], valid[r, k], out[r, k])


@numba.njit(cache=True, nogil=True, parallel=True)
def run_batch_parallel(p, s, f, w, dts, valid, out):
    """
    Run :func:`step` as :func:`run_batch` does, the runs spread over numba's threads.

    The runs are independent and each is the same sequence of :func:`step` calls, so the
    outputs are those of :func:`run_batch` to the bit, whatever the number of threads.
    Same arguments as :func:`run_batch`.
    """
    runs, samples = f.shape[0], f.shape[1]
    for r in numba.prange(runs):
        sr = s[r]
        for k in range(samples):
            step(p, sr, f[r, k, 0], f[r, k, 1], f[r, k, 2], w[r, k, 0], w[r, k, 1],
                 w[r, k, 2], dts[r, k], valid[r, k], out[r, k])
