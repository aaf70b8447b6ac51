# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``improved``: a tilt error-state Kalman filter that measures gravity through the velocity.

Attitude ``q = q_c (x) q_i``: ``q_i`` integrates the gyro, corrected for its bias, scale
factors (and cross-axis terms), from identity at the start; ``q_c`` holds the start attitude
(the launcher's, or the accelerometer window's) and every correction (VQF's split).  Nothing
is low-passed in a frame that could be wrong, so the first estimate needs no restart of
anything (a low-pass of the specific force in the world frame, started before the tilt is
known, remembers the wrong vertical and walks a tilted rest off by degrees).

Error state: the attitude (rad, world NED; heading is carried but never measured), the
horizontal velocity (m/s, north, east), the gyro bias (rad/s, body), the gyro scale factors,
and, when the sensor description gives their priors, the six gyro cross-axis terms and the
accelerometer misalignment (rad, body rotation vector).  The velocity is the integral of the
horizontal world-frame specific force: a tilt error ``e`` makes it grow as ``g e t``, while a
platform's velocity stays bounded.  The measurement is the pseudo-measurement ``v = 0`` with
the variance of the platform's velocity fluctuation (white-equivalent over its correlation
time ``improved_velocity_time``), estimated on line from the velocity itself (its part faster
than that time, peak-held, released over ``improved_motion_release``) above
``improved_velocity_floor``: a zero-velocity update at rest, weak in violent motion.  Through
the double integration the tilt answers linear accelerations as a second-order low-pass
would, with the gain from the covariances: the better the gyro, the longer it averages.  An
innovation beyond ``improved_innovation_gate`` means the velocity really changed: the
velocity restarts and the tilt is not pulled.  From a launcher the velocity is also held
restarted while its fluctuation exceeds ``improved_launch_velocity`` (the launch itself),
until it first falls to that value: then the launch is over for good (a hold that could come
back would let the tilt error it leaves unmeasured read as acceleration and keep itself on,
as in a fast turn from the first sample).

Priors and noises come from the sensor figures (``sensor_*``, docs/SENSORS.md): the attitude
noise from the angle random walk, plus, when the cross-axis terms are not states, the
cross-axis error as noise coherent over ``improved_cross_axis_angle`` turned; the bias random
walk ``2 sigma_bi^2 / T`` from the bias instability and its time, capped at the turn-on
prior; the velocity random walk from the accelerometer noise.

At rest (the rest detector of ``accel_window`` records) only the bias along gravity is
measured, from the mean rate, with a variance that allows an undetected slow turn
(``improved_slow_turn_rate`` correlated over ``improved_slow_turn_time``); the horizontal bias
comes from the zero-velocity update as everywhere, so a vehicle cruising at constant velocity
does not give its slow pitch and roll rates away as bias, and no bias is taken from the start
window.  The quaternions, the velocity and a few integrals run every sample; the covariance
and the measurements every ``improved_kf_period`` from those integrals (first order in the
interval: the filter's own dynamics are below 1 Hz).
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core.estimation.common import (
    Estimator, P_AB, P_AN, P_B0, P_BI, P_BIAS_LIMIT, P_BT, P_G, P_GMIS, P_GN, P_GRE,
    P_ISIG, P_MIS, P_SF, param_index, S_INIT, S_Q, state_index)
from auv_attitude.core.estimation.methods import improved_kalman as kf
from auv_attitude.core.frames import qeuler, qmul, qunit
from auv_attitude.core.params import param

_DESIGN = 'platform motion, docs/SENSORS.md'


@dataclasses.dataclass(frozen=True)
class ImprovedParams:
    """The platform-motion constants of ``improved`` (the sensor's figures are common)."""

    improved_start_tilt_sigma: float = param(
        0.1, unit='rad', low=1e-4, high=1.0,
        source='an accelerometer tilt under an unknown acceleration of about 1 m/s^2',
        description='improved, accel_window: 1-sigma tilt of the first estimate')
    improved_velocity_floor: float = param(
        0.02, unit='m/s', low=1e-4, high=10.0, source=_DESIGN,
        description='improved: smallest velocity fluctuation of a platform at apparent rest '
                    '(sway, vibration): how hard a zero-velocity update pulls')
    improved_velocity_time: float = param(
        1.0, unit='s', low=0.01, high=100.0, source=_DESIGN,
        description='improved: correlation time of the velocity fluctuation (faster motions '
                    'are fluctuation, slower ones the trend)')
    improved_motion_release: float = param(
        1.0, unit='s', low=0.0, high=100.0, source=_DESIGN + ': about one stroke of a manoeuvre',
        description='improved: release time of the peak-held velocity fluctuation')
    improved_launch_velocity: float = param(
        0.2, unit='m/s', low=0.0, high=100.0, source=_DESIGN + ': tube exit, first seconds',
        description='improved, launcher: velocity fluctuation above which the velocity carries '
                    'no tilt and is held restarted (0 = off)')
    improved_slow_turn_rate: float = param(
        0.001745, unit='rad/s', low=0.0, high=1.0, source=_DESIGN + ': 0.1 deg/s',
        description='improved: rate a platform at apparent rest may turn about gravity unseen '
                    '(the variance of the rest measurement of the bias along gravity)')
    improved_slow_turn_time: float = param(
        10.0, unit='s', low=0.0, high=1000.0, source=_DESIGN,
        description='improved: correlation time of that undetected turn')
    improved_rate_error_angle: float = param(
        1.0, unit='rad', low=0.0, high=100.0,
        source='a rate-proportional error is coherent over about one manoeuvre (a radian '
               'turned)',
        description='improved: the angle turned over which sensor_gyro_rate_error adds '
                    'coherently (attitude noise: its square times this times the angle '
                    'turned)')
    improved_innovation_gate: float = param(
        5.0, unit='sigma', low=1.0, high=1e6, source='design',
        description='improved: normalised velocity innovation beyond which the velocity is '
                    'taken to have changed (restarted) instead of pulling the tilt')
    improved_kf_period: float = param(
        0.1, unit='s', low=0.0, high=1.0,
        source='design: the correction dynamics are below 1 Hz',
        description='improved: interval of the covariance prediction and the measurements')


#: Own state: q_i, q_c (xyzw) the gyro integral and the start-and-corrections attitude;
#: bias (rad/s FRD), scale (''), cross (the gyro cross-axis terms xy xz yx yz zx zy, ''),
#: misalignment (rad FRD) the estimates; velocity (m/s NED north, east) and velocity_lp its
#: low-pass; motion ((m/s)^2) the peak-held velocity fluctuation; trust the accelerometer
#: trust of the last correction; launch 1 from a launcher start until the launch is over
#: (the velocity held restarted), else 0; layout the error-state size and where the
#: cross-axis and misalignment blocks start (-1: none); acc_* what the Kalman step needs,
#: accumulated since the last one (time, integrals of R, R w, R w_j, the vertical specific
#: force, the misalignment coupling, the attitude noise, the rate, the rest time, the accelerometer
#: samples); kf the error covariance (row-major, the layout's size) and the work rows of one
#: Kalman step; cov the attitude block (3 x 3, world NED) the covariance model reads.
STATE = (('q_i', 4), ('q_c', 4), ('bias', 3), ('scale', 3), ('cross', 6),
         ('misalignment', 3), ('velocity', 2), ('velocity_lp', 2), ('motion', 1), ('trust', 1),
         ('launch', 1), ('layout', 3), ('acc_t', 1), ('acc_r', 9), ('acc_s', 9),
         ('acc_x', 18), ('acc_az', 1), ('acc_m', 6), ('acc_q', 1), ('acc_w', 3), ('acc_rest', 1),
         ('acc_f', 1), ('kf', kf.NX * kf.NX), ('kf_dx', kf.NX), ('kf_ph', 2 * kf.NX),
         ('kf_ap', 5 * kf.NX), ('cov', 9))

_P = param_index(ImprovedParams)
_P_TILT0, _P_VFL, _P_TV = (_P['improved_start_tilt_sigma'], _P['improved_velocity_floor'],
                           _P['improved_velocity_time'])
_P_MREL, _P_VMAX = _P['improved_motion_release'], _P['improved_launch_velocity']
_P_SLOW, _P_TSLOW = _P['improved_slow_turn_rate'], _P['improved_slow_turn_time']
_P_XANG = _P['improved_rate_error_angle']
_P_GATE, _P_KFDT = _P['improved_innovation_gate'], _P['improved_kf_period']
_S = state_index(STATE)
_S_QI, _S_QC, _S_B, _S_SC, _S_X = _S['q_i'], _S['q_c'], _S['bias'], _S['scale'], _S['cross']
_S_MU, _S_V, _S_VLP, _S_MOT = _S['misalignment'], _S['velocity'], _S['velocity_lp'], _S['motion']
_S_TRUST, _S_LAY, _S_AT, _S_AR = _S['trust'], _S['layout'], _S['acc_t'], _S['acc_r']
_S_LAUNCH = _S['launch']
_S_AS, _S_AX, _S_AZ, _S_AM = _S['acc_s'], _S['acc_x'], _S['acc_az'], _S['acc_m']
_S_AQ, _S_AW, _S_AREST, _S_AF = _S['acc_q'], _S['acc_w'], _S['acc_rest'], _S['acc_f']
_S_KF, _S_DX, _S_PH, _S_AP, _S_COV = (_S['kf'], _S['kf_dx'], _S['kf_ph'], _S['kf_ap'],
                                      _S['cov'])
#: The cross-axis pairs (rate error axis, rate axis) in the order of the ``cross`` slot.
_PAIRS = ((0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1))
#: Variance of a heading known only as init_yaw_deg (uniform over the circle), rad^2.
_YAW_UNKNOWN = math.pi ** 2 / 3.0
#: Readings beyond these are faults, not motion (no IMU measures 100 rev/s or 1000 g): such a
#: sample propagates nothing (a rate) or gives no velocity (a specific force), so that a
#: finite but absurd value cannot overflow the covariance.
_RATE_MAX = 200.0 * math.pi  # rad/s
_F_MAX = 1000.0 * 9.80665  # m/s^2


@kf.jit_np
def _rotvec_q(rx, ry, rz):
    """Return the xyzw quaternion of a rotation vector (series below 0.1 rad, exact to 1e-15)."""
    a2 = rx * rx + ry * ry + rz * rz
    if a2 < 1e-2:
        k = 0.5 + a2 * (-1.0 / 48.0 + a2 * (1.0 / 3840.0 - a2 / 645120.0))
        c = 1.0 + a2 * (-0.125 + a2 * (1.0 / 384.0 - a2 / 46080.0))
        return rx * k, ry * k, rz * k, c
    a = math.sqrt(a2)
    k = math.sin(0.5 * a) / a
    return rx * k, ry * k, rz * k, math.cos(0.5 * a)


@kf.jit_np
def _clear_acc(s):
    for i in range(_S_AT, _S_AF + 1):
        s[i] = 0.0


@kf.jit_np
def _start(p, s, launcher):
    """Start the filter at the attitude in the common state (launcher or window)."""
    s[_S_QC], s[_S_QC + 1], s[_S_QC + 2], s[_S_QC + 3] = s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3]
    s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3] = 0.0, 0.0, 0.0, 1.0
    for i in range(_S_B, _S_LAUNCH + 1):
        s[i] = 0.0
    s[_S_TRUST] = 1.0
    _clear_acc(s)
    # The error-state layout: the gyro cross-axis terms and the accelerometer misalignment
    # when the sensor description gives their priors.
    n = kf.IX
    ix = -1
    if p[P_GMIS] > 0.0:
        ix = n
        n += 6
    mis0 = math.hypot(p[P_MIS], p[P_AB] / p[P_G])
    im = -1
    if mis0 > 0.0:
        im = n
        n += 3
    s[_S_LAY], s[_S_LAY + 1], s[_S_LAY + 2] = n, ix, im
    for i in range(n * n):
        s[_S_KF + i] = 0.0
    d = n + 1
    b0 = max(p[P_B0], p[P_BI])
    for i in range(3):
        s[_S_KF + (kf.IB + i) * d] = b0 * b0
        s[_S_KF + (kf.IS + i) * d] = p[P_SF] * p[P_SF]
    if ix >= 0:
        for i in range(6):
            s[_S_KF + (ix + i) * d] = p[P_GMIS] * p[P_GMIS]
    v0 = p[_P_VFL] * p[_P_VFL]
    s[_S_KF + kf.IV * d] = v0
    s[_S_KF + (kf.IV + 1) * d] = v0
    if launcher:  # the known attitude; a launch is under way
        a0 = p[P_ISIG] * p[P_ISIG]
        for i in range(3):
            s[_S_KF + i * d] = a0
        s[_S_MOT] = 4.0 * p[_P_VMAX] * p[_P_VMAX]
        s[_S_LAUNCH] = 1.0 if p[_P_VMAX] > 0.0 else 0.0
    else:  # from the accelerometer: its tilt error is R mu, correlated with mu
        a0 = p[_P_TILT0] * p[_P_TILT0]
        s[_S_KF] = a0
        s[_S_KF + d] = a0
        s[_S_KF + 2 * d] = _YAW_UNKNOWN
    if im >= 0:
        m0 = mis0 * mis0
        for i in range(3):
            s[_S_KF + (im + i) * d] = m0
        if not launcher:
            x, y, z, w = s[_S_QC], s[_S_QC + 1], s[_S_QC + 2], s[_S_QC + 3]
            r0 = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w))
            r1 = (2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w))
            for i in range(2):
                ri = r0 if i == 0 else r1
                for j in range(2):
                    rj = r0 if j == 0 else r1
                    s[_S_KF + i * n + j] += m0 * (ri[0] * rj[0] + ri[1] * rj[1] + ri[2] * rj[2])
                for k in range(3):
                    s[_S_KF + i * n + im + k] = m0 * ri[k]
                    s[_S_KF + (im + k) * n + i] = m0 * ri[k]
    kf.write_cov(s, _S_KF, n, _S_COV)


@kf.jit_np
def _kalman(p, s, r2x, r2y, r2z, bx, by, bz):
    """Predict the covariance over the accumulated interval, measure, inject; clear the sums."""
    n = int(s[_S_LAY])
    ix = int(s[_S_LAY + 1])
    im = int(s[_S_LAY + 2])
    t = s[_S_AT]
    kf.predict(s, _S_KF, n, ix, im, _S_AP, _S_AR, _S_AS, _S_AX, _S_AZ, _S_AM)
    for i in range(3):
        s[_S_KF + i * (n + 1)] += s[_S_AQ]
    qv = p[P_AN] * p[P_AN] * t
    s[_S_KF + kf.IV * (n + 1)] += qv
    s[_S_KF + (kf.IV + 1) * (n + 1)] += qv
    cap = max(p[P_B0], p[P_BI]) ** 2
    qb = 2.0 * p[P_BI] * p[P_BI] / p[P_BT] * t
    for i in range(3):
        j = _S_KF + (kf.IB + i) * (n + 1)
        if s[j] < cap:
            s[j] += qb
    for i in range(n):
        s[_S_DX + i] = 0.0
    if s[_S_AF] > 0.0:
        # The velocity's fluctuation (its part faster than improved_velocity_time), peak-held.
        t_v = p[_P_TV]
        a_l = t / (t_v + t)
        s[_S_VLP] += a_l * (s[_S_V] - s[_S_VLP])
        s[_S_VLP + 1] += a_l * (s[_S_V + 1] - s[_S_VLP + 1])
        ex, ey = s[_S_V] - s[_S_VLP], s[_S_V + 1] - s[_S_VLP + 1]
        e_m = 0.5 * (ex * ex + ey * ey)
        if e_m > s[_S_MOT]:
            s[_S_MOT] = e_m
        else:
            s[_S_MOT] += t / (p[_P_MREL] + t) * (e_m - s[_S_MOT])
        floor2 = p[_P_VFL] * p[_P_VFL]
        sig_v2 = floor2 + s[_S_MOT]
        var_v = sig_v2 * max(1.0, 2.0 * t_v / t)
        gate2 = p[_P_GATE] * p[_P_GATE]
        r0, r1 = -s[_S_V], -s[_S_V + 1]
        nis0 = r0 * r0 / (s[_S_KF + kf.IV * (n + 1)] + var_v)
        nis1 = r1 * r1 / (s[_S_KF + (kf.IV + 1) * (n + 1)] + var_v)
        if s[_S_LAUNCH] > 0.0 and sig_v2 <= p[_P_VMAX] * p[_P_VMAX]:
            # The launch is over, for good.  A hold that came back whenever the fluctuation
            # rose again would leave the tilt unmeasured in every later manoeuvre, and the
            # tilt error it lets grow reads as acceleration and keeps it on (a fast turn).
            s[_S_LAUNCH] = 0.0
        if nis0 > gate2 or nis1 > gate2 or s[_S_LAUNCH] > 0.0:
            # The velocity really changed: forget it, the tilt is not pulled.
            s[_S_V] = s[_S_V + 1] = s[_S_VLP] = s[_S_VLP + 1] = 0.0
            kf.forget(s, _S_KF, n, kf.IV, sig_v2)
            kf.forget(s, _S_KF, n, kf.IV + 1, sig_v2)
            s[_S_TRUST] = 0.0
        else:
            kf.pair_update(s, _S_KF, n, kf.IV, r0, r1, var_v, _S_DX, _S_PH)
            s[_S_TRUST] = floor2 / sig_v2
    if s[_S_AREST] > 0.0 and s[_S_AREST] >= 0.999 * t:
        # At rest the mean rate along gravity is the bias along gravity.
        resid = (r2x * (s[_S_AW] / t - bx) + r2y * (s[_S_AW + 1] / t - by)
                 + r2z * (s[_S_AW + 2] / t - bz))
        var = (p[P_GN] * p[P_GN] + 2.0 * p[_P_SLOW] * p[_P_SLOW] * p[_P_TSLOW]) / t
        kf.vec3_update(s, _S_KF, n, kf.IB, r2x, r2y, r2z, resid, var, _S_DX, _S_PH)
    # Inject: the attitude on the left (world frame), the rest added.
    x, y, z, w = qunit(s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3])
    s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3] = x, y, z, w
    dx = _S_DX
    if s[dx] != 0.0 or s[dx + 1] != 0.0 or s[dx + 2] != 0.0:
        dqx, dqy, dqz, dqw = _rotvec_q(s[dx], s[dx + 1], s[dx + 2])
        x, y, z, w = qunit(*qmul(dqx, dqy, dqz, dqw, s[_S_QC], s[_S_QC + 1], s[_S_QC + 2],
                                 s[_S_QC + 3]))
        s[_S_QC], s[_S_QC + 1], s[_S_QC + 2], s[_S_QC + 3] = x, y, z, w
    lim = p[P_BIAS_LIMIT]
    for i in range(3):
        v = s[_S_B + i] + s[dx + kf.IB + i]
        s[_S_B + i] = -lim if v < -lim else lim if v > lim else v
        s[_S_SC + i] += s[dx + kf.IS + i]
    if ix >= 0:
        for i in range(6):
            s[_S_X + i] += s[dx + ix + i]
    if im >= 0:
        for i in range(3):
            s[_S_MU + i] += s[dx + im + i]
    s[_S_V] += s[dx + kf.IV]
    s[_S_V + 1] += s[dx + kf.IV + 1]
    kf.write_cov(s, _S_KF, n, _S_COV)
    _clear_acc(s)


@kf.jit_np
def reset(p, s):
    """Write the state before the first sample: started at the launcher attitude."""
    _start(p, s, True)


@kf.jit_np
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample (see :class:`~auv_attitude.core.estimation.common.Estimator`)."""
    if s[S_INIT] == 0.0:  # an accel_window start still waits: keep the placeholder
        x, y, z, w = s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3]
        roll, pitch, yaw = qeuler(x, y, z, w)
        return x, y, z, w, roll, pitch, yaw, 0.0
    if not (abs(ix) < _RATE_MAX and abs(iy) < _RATE_MAX and abs(iz) < _RATE_MAX):
        dt = 0.0
    ok_f = ok_f and f_norm < _F_MAX
    bx, by, bz = s[_S_B], s[_S_B + 1], s[_S_B + 2]
    has_x = s[_S_LAY + 1] >= 0.0
    cx = ix - bx - s[_S_SC] * ix
    cy = iy - by - s[_S_SC + 1] * iy
    cz = iz - bz - s[_S_SC + 2] * iz
    if has_x:
        cx -= s[_S_X] * iy + s[_S_X + 1] * iz
        cy -= s[_S_X + 2] * ix + s[_S_X + 3] * iz
        cz -= s[_S_X + 4] * ix + s[_S_X + 5] * iy
    if dt > 0.0:
        dqx, dqy, dqz, dqw = _rotvec_q(cx * dt, cy * dt, cz * dt)
        # A product of unit quaternions stays unit to rounding; renormalised at the Kalman step.
        x, y, z, w = qmul(s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3], dqx, dqy, dqz, dqw)
        s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3] = x, y, z, w
    x, y, z, w = qmul(s[_S_QC], s[_S_QC + 1], s[_S_QC + 2], s[_S_QC + 3],
                      s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3])
    if dt > 0.0:
        r00, r01, r02 = 1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)
        r10, r11, r12 = 2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)
        r20, r21, r22 = 2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)
        kf.accumulate(s, _S_AR, _S_AS, r00, r01, r02, r10, r11, r12, r20, r21, r22, ix, iy, iz,
                      dt)
        if has_x:
            kf.accumulate_cross(s, _S_AX, r00, r01, r02, r10, r11, r12, r20, r21, r22, ix, iy,
                                iz, dt)
        s[_S_AT] += dt
        turn = math.sqrt(cx * cx + cy * cy + cz * cz) * dt
        s[_S_AQ] += p[P_GN] * p[P_GN] * dt + p[P_GRE] * p[P_GRE] * p[_P_XANG] * turn
        s[_S_AW] += ix * dt
        s[_S_AW + 1] += iy * dt
        s[_S_AW + 2] += iz * dt
        if rest:
            s[_S_AREST] += dt
        if ok_f:
            im = int(s[_S_LAY + 2])
            if im >= 0:
                mx, my, mz = s[_S_MU], s[_S_MU + 1], s[_S_MU + 2]
                fx, fy, fz = (fx - (my * fz - mz * fy), fy - (mz * fx - mx * fz),
                              fz - (mx * fy - my * fx))
            awx = r00 * fx + r01 * fy + r02 * fz
            awy = r10 * fx + r11 * fy + r12 * fz
            awz = r20 * fx + r21 * fy + r22 * fz
            # The velocity: the integral of the horizontal specific force (gravity is vertical).
            s[_S_V] += dt * awx
            s[_S_V + 1] += dt * awy
            s[_S_AZ] += awz * dt
            if im >= 0:
                kf.accumulate_misalignment(s, _S_AM, r00, r01, r02, r10, r11, r12, r20, r21,
                                           r22, awx, awy, awz, dt)
            s[_S_AF] += 1.0
        else:
            s[_S_AZ] -= p[P_G] * dt  # no reading: the velocity learns nothing from this sample
        if s[_S_AT] >= p[_P_KFDT] - 0.5 * dt:
            _kalman(p, s, r20, r21, r22, bx, by, bz)
            x, y, z, w = qmul(s[_S_QC], s[_S_QC + 1], s[_S_QC + 2], s[_S_QC + 3],
                              s[_S_QI], s[_S_QI + 1], s[_S_QI + 2], s[_S_QI + 3])
    roll, pitch, yaw = qeuler(x, y, z, w)
    return x, y, z, w, roll, pitch, yaw, s[_S_TRUST]


@kf.jit_np
def initialise(p, s, ready, dt):
    """Start the filter from the accelerometer window's attitude when the window ends."""
    if ready:
        _start(p, s, False)


ESTIMATOR = Estimator(
    name='improved',
    summary='a tilt error-state Kalman filter that measures gravity through the velocity it '
            'implies, with gyro bias and scale factors (and cross-axis terms, accelerometer '
            'misalignment when the sensor description gives them) as states, its priors from '
            'the sensor figures',
    params=ImprovedParams, state=STATE, reset=reset, update=update, initialise=initialise,
    bias='bias', covariance='kalman')
