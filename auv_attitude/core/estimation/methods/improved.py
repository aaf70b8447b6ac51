# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``improved``: an error-state Kalman filter of attitude, gyro bias and accelerometer misalignment.

Nine error states: the attitude error (world frame), the gyro bias and the accelerometer
misalignment (body frame).  The bias-corrected gyro is propagated exactly; the covariance grows
with the gyro's noise density, its scale and misalignment error times the rate, and the bias
random walk, and carries how a bias error turns into attitude error (``d(att)/dt = -R
d(bias)``), so that once the slope of the accelerometer-minus-gyro tilt shows the bias, the
drift it caused is taken back too.  The gravity direction corrects roll and pitch (never yaw)
with a variance made of the sensor's noise plus coloured disturbances: sustained accelerations
seen in the low-passed norm error and the lever-arm centripetal term, and varying ones seen as
the deviation of the world-frame specific force from its low-pass.  Gross maneuvers
(low-passed norm error above ``improved_norm_reject``) reject the accelerometer for
``improved_hold_time``; measurements beyond ``improved_innovation_gate`` sigmas are dropped.
On records that start at rest (``init_mode: accel_window``) the rest detector adds the
zero-rate measurement of the bias, and the gravity measurement is instead the specific force
low-passed in the world frame over ``improved_accel_lp_time`` (as the ``vqf`` peer does in its
gyro-integrated frame), kept through gross maneuvers: motions of a body that starts at rest
average out in it, with an error of about the velocity change over the low-pass time
(``improved_accel_lp_floor``, and the low-pass's own norm error).  A launched vehicle's
velocity change does not average out, so from a launcher the instantaneous direction with its
disturbance model is used.  The accelerometer misalignment is what a filter that follows the
accelerometer's level cannot see: here it is a state with Table 1's 10 mrad prior, so a
constant offset between the accelerometer and the gyro attitude is split between the two by
their uncertainties instead of being copied into the estimate.  From an ``accel_window`` start
the window's mean rate is the first bias estimate, its mean norm the gravity it learns.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core.estimation.common import (
    Estimator, jit, P_AN, P_BIAS_LIMIT, P_BSIG, P_G, P_GN, P_INIT_MODE, P_ISIG, P_LEVER, P_MIS,
    P_R_TAU, P_SCALE, P_TDIST, param_index, S_ICOUNT, S_IGSUM, S_ISUM, S_ITIME, S_Q, S_RGLP,
    state_index)
from auv_attitude.core.frames import clip, qeuler, qexp, qintegrate, qmul, qunit
from auv_attitude.core.params import param


@dataclasses.dataclass(frozen=True)
class ImprovedParams:
    """The parameters of ``improved`` (the sensor's figures are common: CommonParams)."""

    improved_gyro_bias_walk: float = param(
        2.5e-4, unit='rad/s/sqrt(s)', low=0.0, high=1.0,
        source="the vqf peer's bias model in motion (0.1 deg/s, forgotten over 100 s): "
               '0.1 deg/s * sqrt(2 / 100 s)',
        description='improved: gyro bias random walk')
    improved_vibration_time: float = param(
        0.1, unit='s', low=1e-4, high=100.0, source='design: motion and vibration of 1-10 Hz',
        description='improved: correlation time of varying accelerations (deviation from '
                    'the low-pass)')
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


#: Error state: attitude (rad, world NED), gyro bias (rad/s, FRD), accelerometer
#: misalignment (rad, FRD).
N_KF = 9

#: Own state: bias (rad/s FRD) the gyro-bias estimate; norm_lp the low-passed signed norm
#: error; hold (s) of accelerometer rejection left; g_ref (m/s^2) the specific-force norm
#: learned at rest; misalignment (rad, FRD) the accelerometer misalignment estimate;
#: accel_world_lp (m/s^2, NED) the low-passed specific force in the world frame and
#: accel_dev_lp ((m/s^2)^2) the low-passed squared deviation from it; accel_inertial_lp
#: (m/s^2, NED, two stages) the specific force low-passed in the world frame over
#: improved_accel_lp_time, turned with every correction, and accel_lp_age (s) its age since
#: the last reset; cov (N_KF x N_KF, row-major) the error covariance.  Last, kf_dx, kf_h and
#: kf_ph are the work vectors of one step's Kalman update (error state, measurement row, P h):
#: they carry nothing from one sample to the next, and keep the step free of heap allocations.
STATE = (('bias', 3), ('norm_lp', 1), ('hold', 1), ('g_ref', 1), ('misalignment', 3),
         ('accel_world_lp', 3), ('accel_dev_lp', 1), ('accel_inertial_lp', 6),
         ('accel_lp_age', 1), ('cov', N_KF * N_KF), ('kf_dx', N_KF), ('kf_h', N_KF),
         ('kf_ph', N_KF))

_P = param_index(ImprovedParams)
_P_I_BWALK, _P_I_TVIB = _P['improved_gyro_bias_walk'], _P['improved_vibration_time']
_P_I_TAU, _P_I_REJECT = _P['improved_norm_tau'], _P['improved_norm_reject']
_P_I_HOLD, _P_I_GATE = _P['improved_hold_time'], _P['improved_innovation_gate']
_P_I_SPEED = _P['improved_speed']
_P_I_LPT, _P_I_LPF = _P['improved_accel_lp_time'], _P['improved_accel_lp_floor']
_S = state_index(STATE)
_S_BIAS, _S_NLP, _S_HOLD, _S_GREF = _S['bias'], _S['norm_lp'], _S['hold'], _S['g_ref']
_S_MU, _S_AWLP, _S_ADEV = _S['misalignment'], _S['accel_world_lp'], _S['accel_dev_lp']
_S_ILP, _S_LAGE, _S_P = _S['accel_inertial_lp'], _S['accel_lp_age'], _S['cov']
_S_DX, _S_H, _S_PH = _S['kf_dx'], _S['kf_h'], _S['kf_ph']

#: The norm of the world-frame low-pass sees the linear acceleration along gravity only: its
#: error squared times this is the isotropic guess of all three axes.
_LP_AXES = 3.0


@jit
def _kf_reset(p, s, sig_att, sig_bias):
    """Set the error covariance of ``improved``: attitude, bias, misalignment 1-sigma."""
    for i in range(N_KF * N_KF):
        s[_S_P + i] = 0.0
    for i in range(3):
        s[_S_P + i * (N_KF + 1)] = sig_att * sig_att
        s[_S_P + (3 + i) * (N_KF + 1)] = sig_bias * sig_bias
        s[_S_P + (6 + i) * (N_KF + 1)] = p[P_MIS] * p[P_MIS]


@jit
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


@jit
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


@jit
def _filter(p, s, fx, fy, fz, f_norm, wx, wy, wz, ix, iy, iz, dt, ok_f, rest):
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
    x, y, z, w = qintegrate(s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3],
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
        sf = p[P_SCALE] * rate * dt
        q_att = p[P_GN] * p[P_GN] * dt + sf * sf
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
        a_r = dt / (p[P_R_TAU] + dt)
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
        use_lp = t_lp > 0.0 and int(p[P_INIT_MODE]) == 1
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
                cen = rate * rate * p[P_LEVER]
                var_s = p[P_AN] * p[P_AN] / dt
                var = var_s + (2.0 * v_lp * t_eff + cen * cen * p[P_TDIST]) / dt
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
            var_s = p[P_AN] * p[P_AN] / dt
            cen = rate * rate * p[P_LEVER]
            d_acc = g_ref * dist
            # Sustained accelerations (seen in the norm, and the centripetal term) stay
            # correlated for improved_disturbance_time, varying ones (the deviation from
            # the low-pass) for improved_vibration_time: per-sample variance = density / dt.
            var = var_s + ((d_acc * d_acc + cen * cen) * p[P_TDIST]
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
        tau_r = p[P_R_TAU]
        var_r = p[P_GN] * p[P_GN] / (2.0 * tau_r)
        for kk in range(3):
            h[3 + kk] = 1.0
            _kf_scalar_update(s, h, s[S_RGLP + kk] - s[_S_BIAS + kk], var_r, dx,
                              p[_P_I_GATE])
            h[3 + kk] = 0.0
        if ok_f:
            g_ref = g_ref + dt / (tau_r + dt) * (f_norm - g_ref)
    # Inject the error state: attitude on the left (world frame), bias and misalignment added.
    dqx, dqy, dqz, dqw = qexp(dx[0], dx[1], dx[2])
    x, y, z, w = qunit(*qmul(dqx, dqy, dqz, dqw, x, y, z, w))
    s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3] = x, y, z, w
    # The world-frame low-pass turns with the estimate (first order: m += dtheta x m).
    for j in (_S_ILP, _S_ILP + 3):
        mx_, my_, mz_ = s[j], s[j + 1], s[j + 2]
        s[j] += dx[1] * mz_ - dx[2] * my_
        s[j + 1] += dx[2] * mx_ - dx[0] * mz_
        s[j + 2] += dx[0] * my_ - dx[1] * mx_
    lim = p[P_BIAS_LIMIT]
    for i in range(3):
        s[_S_BIAS + i] = clip(s[_S_BIAS + i] + dx[3 + i], -lim, lim)
        s[_S_MU + i] += dx[6 + i]
    s[_S_GREF] = g_ref
    return trust, norm_lp, hold


@jit
def reset(p, s):
    """Write the state before the first sample: gravity as configured, the prior covariance."""
    s[_S_GREF] = p[P_G]
    _kf_reset(p, s, p[P_ISIG], p[P_BSIG])


@jit
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample (see :class:`~auv_attitude.core.estimation.common.Estimator`)."""
    trust, norm_lp, hold = _filter(p, s, fx, fy, fz, f_norm, wx, wy, wz, ix, iy, iz, dt, ok_f,
                                   rest)
    s[_S_NLP] = norm_lp
    s[_S_HOLD] = hold
    x, y, z, w = s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3]
    roll, pitch, yaw = qeuler(x, y, z, w)
    return x, y, z, w, roll, pitch, yaw, trust


@jit
def initialise(p, s, ready, dt):
    """Hold the filter at its start until the window ends; then start from the window."""
    for i in range(3):
        s[_S_BIAS + i] = 0.0
        s[_S_MU + i] = 0.0
    s[_S_HOLD] = 0.0
    s[_S_NLP] = 0.0
    if ready:
        # The window was a rest: its mean rate is the gyro bias, its mean norm g.
        n = max(s[S_ICOUNT], 1.0)
        lim = p[P_BIAS_LIMIT]
        for i in range(3):
            s[_S_BIAS + i] = clip(s[S_IGSUM + i] / n, -lim, lim)
        s[_S_GREF] = math.sqrt(s[S_ISUM] ** 2 + s[S_ISUM + 1] ** 2 + s[S_ISUM + 2] ** 2) / n
        t_win = max(s[S_ITIME], dt)
        sig_b = min(p[P_BSIG], 3.0 * p[P_GN] / math.sqrt(t_win))
        _kf_reset(p, s, p[P_MIS], sig_b)


ESTIMATOR = Estimator(
    name='improved',
    summary='an error-state Kalman filter of attitude, gyro bias and accelerometer '
            'misalignment, with a coloured model of the accelerations and, from rest, a '
            'world-frame low-pass of gravity',
    params=ImprovedParams, state=STATE, reset=reset, update=update, initialise=initialise,
    bias='bias', covariance='kalman')
