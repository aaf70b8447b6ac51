# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The heading stage: every method's yaw corrected by the magnetometer, its tilt never touched.

With ``use_mag`` the kernel's step passes each method's attitude ``q6`` (its own, 6D) through
:func:`step`, which returns ``q9 = Rz(delta) q6``: a rotation by the heading correction
``delta`` about the world vertical, applied on the world side, so roll and pitch (the
direction of gravity in the body) are exactly the method's.  The method's state never sees
``delta``: a disturbed field can cost heading, never tilt.

A small Kalman filter estimates ``delta``, ``eps`` the magnetometer's slowly changing heading
error (the calibration's residual, a quiet place's own field) and ``b``, the gyro bias the
method's yaw still carries (body FRD, rad/s: the whole bias for a method that estimates none
or did not start at rest, where it learns the part about gravity; the residual for one that
did).  The method's yaw drifts at ``r . b`` (``r`` the world vertical in body
axes), so ``delta`` drifts at ``-r . b``; a constant bias becomes observable as the body
turns.  Its noise: the gyro's angle random walk and rate-proportional error
(``sensor_gyro_noise_density``, ``sensor_gyro_rate_error`` over a radian turned, as
``improved``), the bias wandering as ``sensor_gyro_bias_instability`` says.

A magnetometer sample ``m`` (body FRD, calibrated) measures ``delta``: rotated into the world
by ``q6``, its horizontal part points at magnetic north plus the declination, so
``delta + eps = declination - atan2(m_east, m_north)`` with the white noise
``sensor_mag_noise`` over the horizontal field (once per sample of the magnetometer's own rate
``sensor_mag_rate``), after the field is turned forward by the rate over ``sensor_mag_delay``
(plus the rate times that delay, correlated over a stroke of the manoeuvre).  ``eps`` is a
first-order Gauss-Markov error correlated over ``mag_error_time``, of 1-sigma
``mag_field_error`` times the field over its horizontal part and of the method's tilt error
seen through the dip (from its Kalman covariance, when it has one): the white noise averages
out within a second, the correlated error only as it changes, so the heading follows the
field over tens of seconds and the gyro in between.

**Disturbances.**  A field whose norm or dip (angle below the horizontal, from ``q6``'s tilt)
differs from the reference by more than ``mag_norm_tolerance`` / ``mag_dip_tolerance_deg`` is
disturbed, and so is one whose heading innovation is beyond ``mag_innovation_gate`` sigma: no
correction, the heading coasts on the gyro and ``b``, its variance growing.  The reference is
``mag_reference_norm`` / ``mag_reference_dip_deg`` when given, else learned: the first
``mag_reference_time`` of steady field (norm and dip within the tolerances of their running
mean), then followed slowly while undisturbed; a new steady field that lasts four times that
replaces it (the platform moved to another place).  A field that passes the norm and dip tests
but fails the gate for ``mag_reacquire_time`` is taken: the heading, not the field, was wrong.
Every correction is the Kalman gain (below 1) times the innovation, so re-acquisition after
coasting never jumps further than the error it removes.

**Start.**  From a launcher the heading is known (``init_yaw_deg``, ``init_attitude_sigma``);
from an ``accel_window`` start it is not, and the first measurement after the start sets it.
"""

from __future__ import annotations

import math

from auv_attitude.core.compiled import jit
from auv_attitude.core.estimation.common import (
    MAG_CORRECTED, MAG_DISTURBED, MAG_NONE, P_B0, P_BI, P_BIAS_SLOT, P_BT, P_COV_SLOT, P_DECL,
    P_GN,
    P_GRE, P_INIT_MODE, P_ISIG, P_MDELAY, P_MDT, P_MET, P_MFE, P_MGATE, P_MN, P_MNT, P_MRATE,
    P_MRD, P_MREACQ, P_MRN, P_MRT, S_HB, S_HD, S_HP, S_MCAND, S_MREF, S_MTRK)
from auv_attitude.core.frames import qmul, wrap

#: Variance of a heading known only as a placeholder (uniform over the circle), rad^2.
YAW_UNKNOWN = math.pi ** 2 / 3.0
#: Below this fraction of its norm the horizontal field gives no heading (near a magnetic
#: pole: the dip beyond about 87 deg).
_H_MIN = 0.05
#: The error state: delta, eps, the bias (3); its covariance is row-major at S_HP.
_N = 5
#: s, the correlation time of a manoeuvre's rate (a stroke, as improved_motion_release).
_STROKE = 1.0
#: The field's horizontal fraction assumed before any field is seen (a dip of 70 deg).
_H_FRACTION = 0.34


@jit
def _bias_prior(p):
    """Return the 1-sigma of the bias the method's yaw carries, rad/s."""
    if p[P_BIAS_SLOT] >= 0.0 and int(p[P_INIT_MODE]) == 1:
        # The method estimates a bias and started at rest, where it learned it: what it leaves.
        return max(p[P_BI], 1e-6)
    return max(p[P_B0], p[P_BI], 1e-6)


@jit
def _eps_var(p, s, fraction):
    """
    Return the variance of the correlated heading error for a horizontal fraction of the field.

    The field's own error over its horizontal part, and the method's tilt error seen through
    the dip (a tilt error e turns the measured heading by about tan(dip) e), from its Kalman
    covariance when it has one.
    """
    f = max(fraction, _H_MIN)
    e = p[P_MFE] / f
    v = e * e
    c = int(p[P_COV_SLOT])
    if c >= 0:
        tan2 = (1.0 - f * f) / (f * f)
        v += tan2 * 0.5 * (s[c] + s[c + 4])
    return v


@jit
def reset(p, s):
    """Write the heading stage's state before the first sample."""
    s[S_HD] = s[S_HD + 1] = 0.0
    for i in range(3):
        s[S_HB + i] = 0.0
    for i in range(_N * _N):
        s[S_HP + i] = 0.0
    launcher = int(p[P_INIT_MODE]) == 0
    s[S_HP] = p[P_ISIG] * p[P_ISIG] if launcher else YAW_UNKNOWN
    s[S_HP + _N + 1] = _eps_var(p, s, _H_FRACTION)
    b0 = _bias_prior(p)
    for i in range(2, _N):
        s[S_HP + i * (_N + 1)] = b0 * b0
    if p[P_MRN] > 0.0:
        s[S_MREF], s[S_MREF + 1] = p[P_MRN], math.radians(p[P_MRD])
    else:
        s[S_MREF] = s[S_MREF + 1] = 0.0
    s[S_MCAND] = s[S_MCAND + 1] = s[S_MCAND + 2] = 0.0
    s[S_MTRK] = 1.0 if launcher else 0.0
    s[S_MTRK + 1] = MAG_NONE
    s[S_MTRK + 2] = 0.0
    s[S_MTRK + 3] = 0.0


@jit
def _propagate(p, s, r0, r1, r2, rate, dt):
    """Advance the error state over dt: delta' = -r . b, eps first-order, the noises."""
    a = (-r0 * dt, -r1 * dt, -r2 * dt)
    s[S_HD] += a[0] * s[S_HB] + a[1] * s[S_HB + 1] + a[2] * s[S_HB + 2]
    phi = math.exp(-dt / p[P_MET])
    s[S_HD + 1] *= phi
    h = S_HP
    # P' = F P F^T, F = I but row 0: (1, 0, a), row 1: (0, phi, 0, 0, 0).
    for j in range(_N):  # rows 0 and 1 of F P
        s[h + j] += (a[0] * s[h + 2 * _N + j] + a[1] * s[h + 3 * _N + j]
                     + a[2] * s[h + 4 * _N + j])
        s[h + _N + j] *= phi
    for i in range(_N):  # then columns 0 and 1 of (F P) F^T
        s[h + i * _N] += (a[0] * s[h + i * _N + 2] + a[1] * s[h + i * _N + 3]
                          + a[2] * s[h + i * _N + 4])
        s[h + i * _N + 1] *= phi
    s[h] += (p[P_GN] * p[P_GN] + p[P_GRE] * p[P_GRE] * rate) * dt
    frac = math.cos(s[S_MREF + 1]) if s[S_MREF] > 0.0 else _H_FRACTION
    s[h + _N + 1] += _eps_var(p, s, frac) * (1.0 - phi * phi)
    cap = _bias_prior(p) ** 2
    qb = 2.0 * p[P_BI] * p[P_BI] / p[P_BT] * dt
    for i in range(2, _N):
        k = h + i * (_N + 1)
        if s[k] < cap:
            s[k] += qb


@jit
def _update(s, nu, r):
    """Measure delta + eps with innovation nu and variance r."""
    h = S_HP
    hp = (s[h] + s[h + _N], s[h + 1] + s[h + _N + 1], s[h + 2] + s[h + _N + 2],
          s[h + 3] + s[h + _N + 3], s[h + 4] + s[h + _N + 4])
    sv = hp[0] + hp[1] + r
    s[S_HD] = wrap(s[S_HD] + hp[0] / sv * nu)
    s[S_HD + 1] += hp[1] / sv * nu
    for i in range(3):
        s[S_HB + i] += hp[2 + i] / sv * nu
    for i in range(_N):
        for j in range(_N):
            s[h + i * _N + j] -= hp[i] * hp[j] / sv
    for i in range(_N):
        k = h + i * (_N + 1)
        if s[k] < 1e-14:
            s[k] = 1e-14


@jit
def _candidate(p, s, norm, dip, dt):
    """Follow the running mean of a steady field; return its steady time."""
    c = S_MCAND
    tol_d = math.radians(p[P_MDT])
    if (s[c + 2] > 0.0 and abs(norm - s[c]) <= p[P_MNT] * s[c]
            and abs(dip - s[c + 1]) <= tol_d):
        s[c + 2] += dt
        a = dt / s[c + 2]
        s[c] += a * (norm - s[c])
        s[c + 1] += a * (dip - s[c + 1])
    else:
        s[c], s[c + 1], s[c + 2] = norm, dip, 1e-9
    return s[c + 2]


@jit
def step(p, s, mx, my, mz, qx, qy, qz, qw, wx, wy, wz, dt):
    """
    Advance the heading stage by one IMU sample; return q9 (xyzw) and the state code.

    :param p: the parameter vector.
    :param s: the run's state row (the heading slots are updated).
    :param mx: magnetometer sample x, body FRD, calibrated (NaN: none at this sample);
        likewise my, mz.
    :param qx: the method's attitude q_ned_frd xyzw (likewise qy, qz, qw).
    :param wx: the body rate x, rad/s FRD (likewise wy, wz).
    :param dt: s since the previous sample.
    """
    r0, r1 = 2.0 * (qx * qz - qy * qw), 2.0 * (qy * qz + qx * qw)
    r2 = 1.0 - 2.0 * (qx * qx + qy * qy)
    rate = math.sqrt(wx * wx + wy * wy + wz * wz)
    if dt > 0.0:
        _propagate(p, s, r0, r1, r2, rate, dt)
        s[S_MTRK + 2] += dt
    t = S_MTRK
    ok = math.isfinite(mx) and math.isfinite(my) and math.isfinite(mz)
    norm = math.sqrt(mx * mx + my * my + mz * mz) if ok else 0.0
    if ok and norm > 0.0:
        # The field when the gyro sample was taken: a world-fixed field turns in the body
        # at -w x m.
        tau = p[P_MDELAY]
        mx, my, mz = (mx - tau * (wy * mz - wz * my), my - tau * (wz * mx - wx * mz),
                      mz - tau * (wx * my - wy * mx))
        dtm = s[t + 2]
        s[t + 2] = 0.0
        # The field in the world frame of q6: north, east, down.
        n0 = (1.0 - 2.0 * (qy * qy + qz * qz)) * mx + 2.0 * (qx * qy - qz * qw) * my \
            + 2.0 * (qx * qz + qy * qw) * mz
        n1 = 2.0 * (qx * qy + qz * qw) * mx + (1.0 - 2.0 * (qx * qx + qz * qz)) * my \
            + 2.0 * (qy * qz - qx * qw) * mz
        n2 = r0 * mx + r1 * my + r2 * mz
        horiz = math.sqrt(n0 * n0 + n1 * n1)
        dip = math.atan2(n2, horiz)
        steady = _candidate(p, s, norm, dip, dtm)
        ref = S_MREF
        learned = not p[P_MRN] > 0.0
        if s[ref] == 0.0 and steady >= p[P_MRT]:
            s[ref], s[ref + 1] = s[S_MCAND], s[S_MCAND + 1]
        disturbed = False
        if s[ref] > 0.0:
            disturbed = (abs(norm - s[ref]) > p[P_MNT] * s[ref]
                         or abs(dip - s[ref + 1]) > math.radians(p[P_MDT]))
            if disturbed and learned and steady >= 4.0 * p[P_MRT]:
                s[ref], s[ref + 1] = s[S_MCAND], s[S_MCAND + 1]  # a new place
                disturbed = False
        code = MAG_DISTURBED
        if not disturbed and horiz > _H_MIN * norm:
            z = math.radians(p[P_DECL]) - math.atan2(n1, n0)
            nu = wrap(z - s[S_HD] - s[S_HD + 1])
            # A sample faster than the magnetometer's own rate repeats its noise; the error of
            # the delay follows the rate, correlated over a stroke of the manoeuvre.
            rw = (p[P_MN] / horiz) ** 2
            rd = (rate * tau) ** 2
            if dtm > 0.0:
                rw = rw * max(1.0, 1.0 / (p[P_MRATE] * dtm)) + rd * max(1.0, 2.0 * _STROKE / dtm)
            else:
                rw += rd
            h = S_HP
            if s[t] == 0.0:  # the first measurement sets the unknown heading
                ve = _eps_var(p, s, horiz / norm)
                s[S_HD], s[S_HD + 1] = wrap(z), 0.0
                for j in range(_N):
                    s[h + j] = s[h + _N + j] = s[h + j * _N] = s[h + j * _N + 1] = 0.0
                s[h], s[h + 1], s[h + _N], s[h + _N + 1] = rw + ve, -ve, -ve, ve
                s[t] = 1.0
                code = MAG_CORRECTED
            else:
                hp0 = s[h] + s[h + _N]
                hp1 = s[h + 1] + s[h + _N + 1]
                take = nu * nu <= p[P_MGATE] * p[P_MGATE] * (hp0 + hp1 + rw)
                if not take:
                    s[t + 3] += dtm
                    if s[t + 3] >= p[P_MREACQ] and steady >= p[P_MREACQ]:
                        s[h] = max(s[h], nu * nu)  # the heading, not the field, was wrong
                        take = True
                if take:
                    s[t + 3] = 0.0
                    _update(s, nu, rw)
                    code = MAG_CORRECTED
            if s[ref] > 0.0 and code == MAG_CORRECTED and learned and dtm > 0.0:
                a = dtm / (4.0 * p[P_MRT] + dtm)  # follow a slowly changing reference
                s[ref] += a * (norm - s[ref])
                s[ref + 1] += a * (dip - s[ref + 1])
        s[t + 1] = code
    elif s[t + 2] > p[P_MREACQ]:
        s[t + 1] = MAG_NONE  # no magnetometer sample for a while
    if s[t] == 0.0:
        return qx, qy, qz, qw, MAG_NONE
    hd = 0.5 * s[S_HD]
    x, y, z, w = qmul(0.0, 0.0, math.sin(hd), math.cos(hd), qx, qy, qz, qw)
    return x, y, z, w, s[t + 1]


@jit
def sigma(s):
    """Return the 1-sigma of the heading, rad (a heading not yet measured: uniform)."""
    if s[S_MTRK] == 0.0:
        return math.sqrt(YAW_UNKNOWN)
    return math.sqrt(max(s[S_HP], 0.0))
