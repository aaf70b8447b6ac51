# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The compiled 6-DOF integration and autopilot: fixed-step RK4 of one run at a time.

Compiled by numba (on-disk cache; ``NUMBA_DISABLE_JIT=1`` runs the same source as plain
Python): :func:`fly` advances each run with fixed-step RK4 in scalar arithmetic, one run after
the other (the runs are independent), and writes the outputs with a leading run axis
``(R, S, ...)``.  It takes the arrays that
:mod:`auv_attitude.core.simulation.vehicle_model` assembles, in the layout defined there; the
driver is :func:`auv_attitude.core.simulation.vehicle.simulate`.
"""

from __future__ import annotations

import math

from auv_attitude.core.compiled import jit as _jit
from auv_attitude.core.frames import qeuler, qunit, wrap
from auv_attitude.core.simulation.vehicle_model import (
    C_COVER, C_FIN_MAX, C_FIN_RATE, C_INV_TF, C_INV_TN, C_KF, C_N_MAX, C_Q0, C_Q1, C_QMIN, C_RF,
    C_S_PROP, C_SPIN_H, C_T0, C_T1, C_TAN_STALL, C_TMIN, C_WAKE1, C_XF, F_COVER, F_COVER_M,
    F_CROSS, F_FIN, F_FIN_SQ, F_GYRO, F_LIN, F_SQ, F_THRUST, F_TORQUE, G_DT, G_FF, G_I_ENABLE,
    G_I_LIMIT, G_KD, G_KI, G_KP, G_PSI_REF, G_THETA_REF, G_U_MIN, NF, SC_AUTOPILOT, SC_DEPTH,
    SC_DT, SC_FINS, SC_MOTOR)
import numpy as np


@_jit
def _csr_dot(ptr, col, val, v, out, o0):
    """Write ``out[o0 + i] = sum_k val[k] * v[col[k]]`` over row i of a CSR matrix."""
    for i in range(ptr.size - 1):
        acc = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            acc += val[k] * v[col[k]]
        out[o0 + i] = acc


@_jit
def _prop_torque(c, n, u):
    """Return the hydrodynamic propeller torque N m (before any dispersion scale)."""
    nn = n * abs(n)
    q = c[C_Q0] * nn + c[C_Q1] * c[C_WAKE1] * u * abs(n)
    return max(q, c[C_QMIN] * nn)


@_jit
def _deriv(c, prod, xs2, x, n_cmd, fin_on, cover_coef, cover_m0, cover_m1, torque_scale,
           fin_cmd, feat, scratch, dx):
    """
    Write the state derivative of one run into ``dx``.

    :param c: (len(COEF),) plant coefficients (layout ``C_*``).
    :param prod: the three CSR products of
        :class:`~auv_attitude.core.simulation.vehicle_model.Plant` (A, cross-flow sums, fin
        inflow).
    :param xs2: (2, Ns) strip positions x and -x, m.
    :param x: (NX,) state: body velocity m/s and rate rad/s (FRD), q_ned_frd xyzw,
        propeller rev/s, fin angles rad.
    :param n_cmd: commanded propeller speed rev/s; ``fin_on`` fins deployed; ``cover_coef``
        cover drag coefficient; ``cover_m0``, ``cover_m1`` cover moment N m (pitch, yaw);
        ``torque_scale`` propeller torque dispersion; ``fin_cmd`` (4,) rad; all held over
        the step.
    :param feat: (NF,) feature work vector; ``scratch`` (2 Ns,) work vector.
    :param dx: (NX,) written with the derivative.
    """
    a_ptr, a_col, a_val, s_ptr, s_col, s_val, f_ptr, f_col, f_val = prod
    for i in range(10):
        for j in range(10):
            feat[10 * i + j] = x[i] * x[j]
    for i in range(6):
        feat[F_SQ + i] = x[i] * abs(x[i])
        feat[F_LIN + i] = x[i]
    u = x[0]
    uabs = abs(u)
    # Propeller (Fossen's linearised K_T(J), K_Q(J) written with n and V_a, clamped).
    n = x[10]
    nabs = abs(n)
    nn = n * nabs
    va_n = (c[C_WAKE1] * nabs) * u
    feat[F_THRUST] = max(c[C_T0] * nn + c[C_T1] * va_n, c[C_TMIN] * nn)
    n_dot = (n_cmd - n) * c[C_INV_TN]
    feat[F_TORQUE] = (max(c[C_Q0] * nn + c[C_Q1] * va_n, c[C_QMIN] * nn) * torque_scale
                      + c[C_SPIN_H] * n_dot)
    feat[F_GYRO] = n * x[4]
    feat[F_GYRO + 1] = n * x[5]
    # Tail cover.
    feat[F_COVER] = cover_coef * feat[F_SQ]
    feat[F_COVER_M] = cover_m0
    feat[F_COVER_M + 1] = cover_m1
    # Cross-flow strips: local (v + x r, w - x q) times the local cross-flow speed.
    ns = xs2.shape[1]
    for k in range(ns):
        vw0 = x[1] + xs2[0, k] * x[5]
        vw1 = x[2] + xs2[1, k] * x[4]
        speed = math.sqrt(vw0 * vw0 + vw1 * vw1)
        scratch[k] = vw0 * speed
        scratch[ns + k] = vw1 * speed
    _csr_dot(s_ptr, s_col, s_val, scratch, feat, F_CROSS)
    # Fins (stowed: no force).
    if fin_on:
        cap = c[C_TAN_STALL] * uabs
        _csr_dot(f_ptr, f_col, f_val, x, scratch, 0)
        for i in range(4):
            e = min(max(u * x[11 + i] - scratch[i], -cap), cap)
            feat[F_FIN + i] = uabs * e
            feat[F_FIN_SQ + i] = e * e
    else:
        for i in range(F_FIN, NF):
            feat[i] = 0.0
    _csr_dot(a_ptr, a_col, a_val, feat, dx, 0)
    dx[10] = n_dot
    rate = c[C_FIN_RATE]
    for i in range(4):
        dx[11 + i] = min(max((fin_cmd[i] - x[11 + i]) * c[C_INV_TF], -rate), rate)


@_jit
def _autopilot(c, g, fin_sin, fin_cos, x, integ, fin_cmd):
    """
    Write the fin commands of one run into ``fin_cmd`` and advance its integrators.

    Roll/pitch/yaw PID on the true state with propeller-torque feed-forward, pitch and yaw
    de-rotated by roll, conditional-integration anti-windup, fin mixing and limits.

    :param c: plant coefficients; ``g`` (N_G,) autopilot gains and limits
        (layout ``G_*``).
    :param fin_sin: (4,) sin of the fin roll positions; ``fin_cos`` (4,) their cos.
    :param x: (NX,) state at the start of the step.
    :param integ: (3,) integrator states rad s, updated.
    :param fin_cmd: (4,) written with the fin angle commands rad, within the fin limit.
    """
    u, p, q, r = x[0], x[3], x[4], x[5]
    phi, theta, psi = qeuler(x[6], x[7], x[8], x[9])
    err0 = wrap(phi)
    err1 = theta - g[G_THETA_REF]
    err2 = wrap(psi - g[G_PSI_REF])
    cphi, sphi = math.cos(phi), math.sin(phi)
    # Rates about the roll axis and the de-rotated (level-frame) pitch and yaw axes.
    err = (err0, err1, err2)
    rate = (p, q * cphi - r * sphi, q * sphi + r * cphi)
    tau0 = -(g[G_KP] * err0 + g[G_KD] * rate[0] + g[G_KI] * integ[0])
    tau1 = -(g[G_KP + 1] * err1 + g[G_KD + 1] * rate[1] + g[G_KI + 1] * integ[1])
    tau2 = -(g[G_KP + 2] * err2 + g[G_KD + 2] * rate[2] + g[G_KI + 2] * integ[2])
    tau0 += g[G_FF] * c[C_S_PROP] * _prop_torque(c, x[10], u)
    # Moments per rad of the virtual aileron, elevator and rudder at this speed.
    us = max(u, g[G_U_MIN])
    per_rad = c[C_KF] * (us * us)
    d_a = tau0 / (4.0 * c[C_RF] * per_rad)
    d_e = (cphi * tau1 + sphi * tau2) / (-2.0 * c[C_XF] * per_rad)
    d_r = (cphi * tau2 - sphi * tau1) / (2.0 * c[C_XF] * per_rad)
    lim = c[C_FIN_MAX]
    free = True
    for i in range(4):
        cmd = d_a + fin_sin[i] * d_e + fin_cos[i] * d_r
        fin_cmd[i] = min(max(cmd, -lim), lim)
        free = free and fin_cmd[i] == cmd
    # Conditional integration: only small errors, and not while any fin saturates.
    for i in range(3):
        if abs(err[i]) < g[G_I_ENABLE + i] and free:
            integ[i] += err[i] * g[G_DT]
        integ[i] = min(max(integ[i], -g[G_I_LIMIT]), g[G_I_LIMIT])


@_jit
def _to_ned(x, out):
    """Write the body velocity of the state ``x`` rotated into NED (m/s) into ``out`` (3,)."""
    u, v, w, ex, ey, ez, ew = x[0], x[1], x[2], x[6], x[7], x[8], x[9]
    tx = 2.0 * (ey * w - ez * v)
    ty = 2.0 * (ez * u - ex * w)
    tz = 2.0 * (ex * v - ey * u)
    out[0] = u + ew * tx + ey * tz - ez * ty
    out[1] = v + ew * ty + ez * tx - ex * tz
    out[2] = w + ew * tz + ex * ty - ey * tx


@_jit
def fly(c, g, prod, xs2, fin_sin, fin_cos, sc, steps, per, ap_per, x0, t_cover, t_cover_end,
        cover_moment, torque_scale, states, derivs, p_ned):
    """
    Integrate every run with fixed-step RK4 and write the samples, in place.

    :param c: plant coefficients; ``g`` autopilot gains; ``prod``, ``xs2``, ``fin_sin``,
        ``fin_cos`` as :func:`_deriv` and :func:`_autopilot` take them.
    :param sc: (N_SC,) scenario times and step (layout ``SC_*``).
    :param steps: dynamics steps; ``per`` steps per sample; ``ap_per`` steps per autopilot
        update.
    :param x0: (R, NX) initial states.
    :param t_cover: (R,) start and ``t_cover_end`` (R,) end of the cover separation, s.
    :param cover_moment: (R, 2) cover moment N m (pitch, yaw); ``torque_scale`` (R,).
    :param states: (R, S, NX) written with the state at each sample.
    :param derivs: (R, S, 6) written with the velocity and rate derivatives at each sample.
    :param p_ned: (R, S, 3) written with the position m, NED (trapezoidal rule).
    """
    nx = x0.shape[1]
    dt = sc[SC_DT]
    half = 0.5 * dt
    # A tiny tolerance so that event times on the step grid switch on that step.
    eps = 1e-9 * dt
    k1, k2, k3, k4 = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
    xt = np.empty(nx)
    feat = np.zeros(NF)
    scratch = np.empty(2 * xs2.shape[1])
    fin_cmd = np.empty(4)
    integ = np.empty(3)
    pos = np.empty(3)
    vel = np.empty(3)
    vel_next = np.empty(3)
    for run in range(x0.shape[0]):
        x = x0[run].copy()
        fin_cmd[:] = 0.0
        integ[:] = 0.0
        pos[0], pos[1], pos[2] = 0.0, 0.0, sc[SC_DEPTH]
        _to_ned(x, vel)
        for k in range(steps + 1):
            t = k * dt + eps
            n_cmd = c[C_N_MAX] if t >= sc[SC_MOTOR] else 0.0
            fin_on = t >= sc[SC_FINS]
            cover_coef, cm0, cm1 = 0.0, 0.0, 0.0
            if t >= t_cover[run] and t < t_cover_end[run]:
                cover_coef = c[C_COVER]
                cm0, cm1 = cover_moment[run, 0], cover_moment[run, 1]
            if k % ap_per == 0 and t >= sc[SC_AUTOPILOT]:
                _autopilot(c, g, fin_sin, fin_cos, x, integ, fin_cmd)
            ts = torque_scale[run]
            _deriv(c, prod, xs2, x, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k1)
            if k % per == 0:
                j = k // per
                states[run, j, :] = x
                derivs[run, j, :] = k1[:6]
                p_ned[run, j, :] = pos
            if k == steps:
                break
            for i in range(nx):
                xt[i] = x[i] + half * k1[i]
            _deriv(c, prod, xs2, xt, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k2)
            for i in range(nx):
                xt[i] = x[i] + half * k2[i]
            _deriv(c, prod, xs2, xt, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k3)
            for i in range(nx):
                xt[i] = x[i] + dt * k3[i]
            _deriv(c, prod, xs2, xt, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k4)
            for i in range(nx):
                x[i] = x[i] + (dt / 6.0) * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
            x[6], x[7], x[8], x[9] = qunit(x[6], x[7], x[8], x[9])
            _to_ned(x, vel_next)
            for i in range(3):
                pos[i] = pos[i] + half * (vel[i] + vel_next[i])
                vel[i] = vel_next[i]
