# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The orientation covariance of an estimate, from the estimator's own state.

What ``imu/data``'s ``orientation_covariance`` carries: the 3x3 covariance (rad^2, row-major 9)
of the attitude error as a small rotation about the world ENU axes (x east, y north, z up),
as REP 145 reads sensor_msgs/Imu; the z entry is the yaw variance.  Computed in world NED
(the kernel's frame) and turned into ENU once: ``cov_enu = C cov_ned C^T`` with
``C = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]`` (:mod:`auv_attitude.core.frames`), since
``R_enu_flu = C R_ned_frd D`` carries a world-frame error rotation ``dtheta_ned`` to
``C dtheta_ned``.

``improved``
    The attitude block of its Kalman error covariance (its state slot ``cov``, 3 x 3, the
    attitude error in world NED, injected on the left; the heading error is carried there but
    never measured).

``accel``, ``gyro``, ``complementary``, ``weighted``
    These carry no covariance, so :func:`update` propagates one beside them, per sample,
    from the physics of the two sensors and the figures of the sensor the estimator
    parameters describe (the ``sensor_*`` figures, docs/SENSORS.md; the same that
    ``improved`` is told):

    * the gyro: its errors accumulate from the start.  A bias ``b`` (1-sigma
      ``sensor_gyro_turn_on_bias``, per body axis; the bias instability, a random walk of
      ``2 sigma^2 / T``, adds less than 2 % of it over a launch and is left out) gives the
      world error ``-int(R b dt)``: its sensitivity
      ``S = int(R dt)`` (3x3) is carried, and the variance is ``sigma_b^2 S S^T``
      (``sigma_b^2 t^2`` while the body does not turn); white noise of density
      ``sensor_gyro_noise_density`` adds ``N^2 dt`` per sample (the angle random walk); the
      cross-axis error (``sensor_gyro_misalignment`` and ``sensor_gyro_rate_error``
      root-sum-squared, ``k``) turns a rotation ``Theta`` (the world-frame integral of the
      rate, signed: a roll that comes back leaves no error, as for a fixed error matrix)
      into an error perpendicular to it, ``k^2 (|Theta|^2 I - Theta Theta^T)``, and the
      scale factor (``sensor_gyro_scale_factor``, ``s``) into one along it,
      ``s^2 Theta Theta^T``; the launcher attitude starts at ``init_attitude_sigma``.
    * the accelerometer: its tilt has the misalignment and the turn-on bias over g
      (``sensor_accel_misalignment``, ``sensor_accel_bias / g``, root-sum-squared) and the
      noise (``sensor_accel_noise_density / sqrt(dt) / g``) on each axis, plus what the
      non-gravity specific force does: the lever arm (``covariance_lever_arm``) turns the
      angular acceleration and the centripetal acceleration into a tilt of about
      ``l (|omega_dot| + |omega|^2) / g`` on either axis (``omega_dot`` from the difference
      of two rate samples, less three sigmas of their white noise); a surge acceleration
      (thrust, drag, the tube exit: a launched vehicle's linear accelerations are along its
      axis) tilts pitch by ``atan(a / g)``, and changes the norm only in second order,
      ``|f|^2 = g^2 + a^2``: so ``a^2 = 2 g e + e^2`` is taken from the norm excess ``e``,
      ``|f| - g`` less three sigmas of the noise and the turn-on bias, when positive.  A
      vertical acceleration changes the norm (either way) and tilts nothing, and a horizontal
      one only raises it: a norm
      below g is taken for a vertical acceleration (a horizontal acceleration hidden by a
      downward one is not seen).
    * the fusion: each method corrects roll and pitch (never yaw) with its accelerometer
      weight ``w`` of the sample (``StreamResult.w_accel``: 1 for ``accel``, 0 for ``gyro``,
      ``cf_kp dt`` for ``complementary``, eq. 8's weight for ``weighted``), so every gyro
      term in the two horizontal world axes is scaled by ``1 - w`` and the accelerometer's
      tilt error enters with ``w``.  Both sensors' errors are taken as coherent (the bias,
      the misalignment last for the run; only white noise averages, and it is the smallest
      term): amplitudes, not variances, are blended.  The accelerations (lever arm, surge)
      are a coloured disturbance with the correlation time ``covariance_disturbance_time``:
      the variance of its blend
      through the weights is carried exactly for a first-order (Gauss-Markov) disturbance,
      so the accelerometer method sees all of it, and a filter that trusts the
      accelerometer little (``complementary``) sees it averaged.
      ``complementary``'s integral term (``cf_ki``, of order 1e-7) is left out; ``weighted``
      with ``weighted_gyro: independent`` blends the gyro-only error with the
      accelerometer's at the output (eq. 8 read literally).

    While gated or in a high maneuver (``w`` near 0) the gyro terms grow; in steady phases the
    accelerometer's small tilt error takes over.  The yaw is never corrected: its variance is
    the gyro's, growing with the bias since the start (from an accelerometer window, whose
    yaw is only ``init_yaw_deg``, it starts at that of a uniform angle, pi^2 / 3).

Every covariance returned is finite, symmetric and positive definite (a floor of
:data:`FLOOR` rad^2 is added on the diagonal).  The per-sample work is compiled by numba, as
the kernel is (a call costs about a microsecond), on the kernel's parameter vector
(:func:`auv_attitude.core.estimation.kernel.pack_params`) and a small memory row laid out by
:data:`MEMORY_SLOTS`.  :class:`auv_attitude.core.estimation.stream.StreamEstimator`
keeps the memory of one stream, feeds :func:`update` every sample and offers
:func:`covariance` of the last one as ``orientation_covariance()``, the one call per sample.
"""

from __future__ import annotations

import math

from auv_attitude.core.compiled import jit as _jit
from auv_attitude.core.estimation import common
import numpy as np

#: rad^2 added on the diagonal: every covariance is positive definite.
FLOOR = 1e-12
#: Variance of a yaw known only as init_yaw_deg (uniform over the circle), rad^2.
YAW_UNKNOWN = math.pi ** 2 / 3.0
#: Noise sigmas of a norm (or a rate difference) that are not taken for motion.
NORM_SIGMAS = 3.0

_C = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

#: Memory of one stream (world NED): sens (int(R dt), 3x3 row-major, s), theta (int(R omega
#: dt), rad), white (gyro white-noise variance per axis, rad^2), init (initial variance per
#: axis, rad^2), acc (the accelerometer's constant tilt error carried, amplitude roll, pitch
#: rad), dist_var (the disturbance's variance carried, rad^2) and dist_cov (its covariance
#: with the unit disturbance, rad), roll, pitch; dist (this sample's disturbance 1-sigma,
#: roll, pitch rad), w_out (the last weight, for weighted_gyro independent), was_valid (0/1),
#: window (0/1: starts from an accelerometer window).
MEMORY_SLOTS = common.slots((('sens', 9), ('theta', 3), ('white', 3), ('init', 3),
                             ('acc', 2), ('dist_var', 2), ('dist_cov', 2), ('dist', 2),
                             ('w_out', 1), ('was_valid', 1), ('window', 1)))
N_MEMORY = max(slot.stop for slot in MEMORY_SLOTS.values())
_M = {name: slot.start for name, slot in MEMORY_SLOTS.items()}
_M_SENS, _M_TH, _M_WH, _M_INIT = _M['sens'], _M['theta'], _M['white'], _M['init']
_M_ACC, _M_WOUT, _M_WAS, _M_WIN = _M['acc'], _M['w_out'], _M['was_valid'], _M['window']
_M_DVAR, _M_DCOV, _M_DIST = _M['dist_var'], _M['dist_cov'], _M['dist']

_P_G, _P_GN, _P_B0 = common.P_G, common.P_GN, common.P_B0
_P_SF, _P_GMIS, _P_GRE = common.P_SF, common.P_GMIS, common.P_GRE
_P_AN, _P_AB, _P_MIS, _P_ISIG = common.P_AN, common.P_AB, common.P_MIS, common.P_ISIG
_P_LEVER, _P_WINDOW, _P_TDIST = common.P_LEVER, common.P_INIT_WINDOW, common.P_TDIST
_P_KIND, _P_COV = common.P_COV_KIND, common.P_COV_SLOT
_FUSED, _OUTPUT_BLEND, _GYRO_ONLY, _KALMAN = (
    common.COVARIANCE_KINDS.index(k) for k in ('fused', 'output_blend', 'gyro_only', 'kalman'))
_S_Q, _S_E = common.S_Q, common.S_E


def ned_to_enu_covariance(cov_ned: np.ndarray) -> np.ndarray:
    """
    Return a world-frame rotation covariance in ENU axes (and an ENU one in NED axes).

    ``C`` is symmetric and its own inverse, so the same call turns ENU back into NED.

    :param cov_ned: (..., 3, 3) rad^2, error rotation about the world NED axes.
    :return: (..., 3, 3) rad^2, about the world ENU axes (``C cov C^T``).
    """
    return _C @ np.asarray(cov_ned, dtype=float) @ _C.T


def euler_jacobian(euler_ned: np.ndarray) -> np.ndarray:
    """
    Return the matrix that turns small ZYX Euler-angle errors into a world-frame rotation.

    :param euler_ned: (3,) roll, pitch, yaw rad (NED/FRD, ZYX).
    :return: (3, 3) J with ``dtheta_ned = J (droll, dpitch, dyaw)``: columns
        ``Rz Ry e_x``, ``Rz e_y``, ``e_z``.
    """
    _, pitch, yaw = (float(v) for v in euler_ned)
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])


@_jit
def reset(p, m, window):
    """
    Write the memory of a stream before its first sample into ``m`` (N_MEMORY,).

    :param p: (N_PARAMS,) kernel parameters.
    :param m: (N_MEMORY,) memory, overwritten.
    :param window: True when the estimate starts from an accelerometer window (accel_window),
        False from the launcher attitude (known to init_attitude_sigma).
    """
    m[:] = 0.0
    for i in range(3):
        m[_M_INIT + i] = p[_P_ISIG] * p[_P_ISIG]
    m[_M_WIN] = 1.0 if window else 0.0


@_jit
def _accel_floor(p):
    """Return the variance of the accelerometer's constant tilt error, rad^2."""
    return p[_P_MIS] * p[_P_MIS] + (p[_P_AB] / p[_P_G]) ** 2


@_jit
def _accel_sigma(p, dt):
    """Return the per-sample accelerometer noise, m/s^2 (density / sqrt(dt))."""
    return p[_P_AN] / math.sqrt(dt) if dt > 0.0 else p[_P_AN]


@_jit
def accel_tilt_sigma(p, fx, fy, fz, wx, wy, wz, lx, ly, lz, dt):
    """
    Return the 1-sigma errors (rad) of the accelerometer tilt of one sample.

    Returns (constant, roll disturbance, pitch disturbance): the constant part (misalignment
    and noise) is the same on both axes.

    ``f`` specific force m/s^2, ``w`` the body rate and ``l`` the previous sample's, rad/s,
    in one body frame (FLU or FRD: only norms are used); ``dt`` s since the previous sample.
    """
    g = p[_P_G]
    sig_a = _accel_sigma(p, dt)
    base = _accel_floor(p) + (sig_a / g) ** 2
    rate2 = wx * wx + wy * wy + wz * wz
    dw = 0.0
    if dt > 0.0:
        # The difference of two rate samples carries sqrt(2) x 3 axes of white noise
        # (density sensor_gyro_noise_density): NORM_SIGMAS of that are not taken for motion.
        d = math.sqrt((wx - lx) ** 2 + (wy - ly) ** 2 + (wz - lz) ** 2)
        floor = NORM_SIGMAS * math.sqrt(6.0) * p[_P_GN] / math.sqrt(dt)
        dw = max(d - floor, 0.0) / dt
    lever = (p[_P_LEVER] * (dw + rate2) / g) ** 2
    f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    e = max(f_norm - g - NORM_SIGMAS * math.hypot(sig_a, p[_P_AB]), 0.0)
    surge = math.atan(math.sqrt(2.0 * g * e + e * e) / g) ** 2
    return math.sqrt(base), math.sqrt(lever), math.sqrt(lever + surge)


@_jit
def update(p, s, m, valid, w_accel, fx, fy, fz, wx, wy, wz, lx, ly, lz, dt):
    """
    Advance the memory ``m`` by one sample the estimator produced.

    :param p: (N_PARAMS,) kernel parameters.
    :param s: (N_STATE,) kernel state after the sample.
    :param m: (N_MEMORY,) memory, updated in place.
    :param valid: whether the sample's estimate is valid.
    :param w_accel: the sample's accelerometer weight in [0, 1].
    :param fx: specific force x m/s^2, FLU body (likewise fy, fz).
    :param wx: body rate x rad/s, FLU body (likewise wy, wz); ``lx, ly, lz`` the previous
        sample's.
    :param dt: s the estimator propagated over (0 for none).
    """
    if not valid:
        m[_M_WAS] = 0.0
        return
    if not (math.isfinite(dt) and dt > 0.0):
        dt = 0.0
    if m[_M_WAS] == 0.0 and m[_M_WIN] != 0.0:
        # The first estimate from an accelerometer window: its tilt has the misalignment
        # and the noise averaged over the window; its yaw is only init_yaw_deg.
        reset(p, m, True)
        n = max(p[_P_WINDOW] / dt, 1.0) if dt > 0.0 else 1.0
        sig_a = _accel_sigma(p, dt)
        m[_M_INIT] = m[_M_INIT + 1] = _accel_floor(p) + (sig_a / p[_P_G]) ** 2 / n
        m[_M_INIT + 2] = YAW_UNKNOWN
    m[_M_WAS] = 1.0
    kind = int(p[_P_KIND])
    if kind == _KALMAN:
        return
    x, y, z, w = s[_S_Q], s[_S_Q + 1], s[_S_Q + 2], s[_S_Q + 3]
    r = ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)),
         (2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)),
         (2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)))
    bx, by, bz = wx, -wy, -wz  # FRD
    independent = kind == _OUTPUT_BLEND
    wa = 0.0
    if kind == _FUSED:
        wa = min(max(w_accel, 0.0), 1.0)
    gn2 = p[_P_GN] * p[_P_GN] * dt
    for i in range(3):
        keep = 1.0 - wa if i < 2 else 1.0
        ri = r[i]
        for j in range(3):
            m[_M_SENS + 3 * i + j] = keep * (m[_M_SENS + 3 * i + j] + ri[j] * dt)
        m[_M_TH + i] = keep * (m[_M_TH + i] + (ri[0] * bx + ri[1] * by + ri[2] * bz) * dt)
        m[_M_WH + i] = keep * keep * (m[_M_WH + i] + gn2)
        m[_M_INIT + i] = keep * keep * m[_M_INIT + i]
    if kind == _GYRO_ONLY:
        return
    sig_c, dist_r, dist_p = accel_tilt_sigma(p, fx, fy, fz, wx, wy, wz, lx, ly, lz, dt)
    m[_M_DIST], m[_M_DIST + 1] = dist_r, dist_p
    if independent:
        m[_M_WOUT] = w_accel
        m[_M_ACC] = m[_M_ACC + 1] = sig_c
        return
    # The disturbance d = sigma u, u of unit variance and first order: u' = a u + ... .  The
    # estimate's error x' = (1 - w) x + w sigma' u' has E[x' u'] = (1 - w) a E[x u] + w sigma'
    # and Var x' = (1 - w)^2 Var x + w^2 sigma'^2 + 2 (1 - w) w sigma' a E[x u].
    a = math.exp(-dt / p[_P_TDIST])
    for k in range(2):
        sig = dist_r if k == 0 else dist_p
        c = m[_M_DCOV + k]
        m[_M_DVAR + k] = ((1.0 - wa) ** 2 * m[_M_DVAR + k] + wa * wa * sig * sig
                          + 2.0 * (1.0 - wa) * wa * sig * a * c)
        m[_M_DCOV + k] = (1.0 - wa) * a * c + wa * sig
        m[_M_ACC + k] = (1.0 - wa) * m[_M_ACC + k] + wa * sig_c


@_jit
def covariance(p, s, m, out):
    """
    Write the orientation covariance of the last sample into ``out`` (9,).

    :param p: (N_PARAMS,) kernel parameters.
    :param s: (N_STATE,) kernel state after the sample.
    :param m: (N_MEMORY,) memory after the sample.
    :param out: (9,) written: rad^2 about the world ENU axes, row-major; finite, symmetric,
        positive definite.
    """
    c = np.empty((3, 3))
    kind = int(p[_P_KIND])
    if kind == _KALMAN:
        cov = int(p[_P_COV])
        for i in range(3):
            for j in range(3):
                c[i, j] = s[cov + 3 * i + j]
    else:
        b2 = p[_P_B0] * p[_P_B0]
        k2 = p[_P_GMIS] * p[_P_GMIS] + p[_P_GRE] * p[_P_GRE]
        s2 = p[_P_SF] * p[_P_SF]
        th2 = m[_M_TH] ** 2 + m[_M_TH + 1] ** 2 + m[_M_TH + 2] ** 2
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for k in range(3):
                    acc += m[_M_SENS + 3 * i + k] * m[_M_SENS + 3 * j + k]
                c[i, j] = b2 * acc + (s2 - k2) * m[_M_TH + i] * m[_M_TH + j]
            c[i, i] += m[_M_WH + i] + m[_M_INIT + i] + k2 * th2
        if kind != _GYRO_ONLY:
            var_r = m[_M_ACC] ** 2 + m[_M_DVAR]
            var_p = m[_M_ACC + 1] ** 2 + m[_M_DVAR + 1]
            if kind == _OUTPUT_BLEND:
                # Eq. 8 read literally: the gyro-only error and this sample's accelerometer
                # error are blended at the output.
                wo = min(max(m[_M_WOUT], 0.0), 1.0)
                for i in range(3):
                    for j in range(3):
                        c[i, j] *= (1.0 - wo if i < 2 else 1.0) * (1.0 - wo if j < 2 else 1.0)
                var_r = wo * wo * (m[_M_ACC] ** 2 + m[_M_DIST] ** 2)
                var_p = wo * wo * (m[_M_ACC + 1] ** 2 + m[_M_DIST + 1] ** 2)
            pitch, yaw = s[_S_E + 1], s[_S_E + 2]
            cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
            jr = (cy * cp, sy * cp, -sp)  # world axis of a roll error (Rz Ry e_x)
            jp = (-sy, cy, 0.0)  # ... of a pitch error (Rz e_y)
            for i in range(3):
                for j in range(3):
                    c[i, j] += jr[i] * jr[j] * var_r + jp[i] * jp[j] * var_p
    if p[common.P_USE_MAG] != 0.0 and s[common.S_MTRK] != 0.0:
        # The heading stage measures the heading: its variance about the vertical, its error
        # independent of the tilt's (heading.py).
        c[2, 2] = max(s[common.S_HP], 0.0)
        c[0, 2] = c[2, 0] = c[1, 2] = c[2, 1] = 0.0
    # ENU = C c C: swap the first two axes, flip the sign of the terms with the third.
    perm = (1, 0, 2)
    sign = (1.0, 1.0, -1.0)
    ok = True
    for i in range(3):
        for j in range(3):
            v = sign[i] * sign[j] * c[perm[i], perm[j]] + (FLOOR if i == j else 0.0)
            ok = ok and math.isfinite(v)
            out[3 * i + j] = v
    if not ok:  # never a NaN in a message: say "nothing known"
        for i in range(9):
            out[i] = YAW_UNKNOWN if i % 4 == 0 else 0.0
