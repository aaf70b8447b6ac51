# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The compiled step of one run by one sample, for every estimator, and the loops over it.

:func:`step` advances the filter of ONE run by ONE IMU sample, in scalar arithmetic compiled
by numba: the checks of the input, the rate over the interval, the accelerometer tilt and the
rest detector that every method shares, then the method's own ``update`` (through
:mod:`auv_attitude.core.estimation.registry`), the maneuver class, and the ``accel_window``
start.  Everything else calls it: :func:`run_batch` loops it over runs and samples inside
compiled code (the Monte Carlo, R = 500), and
:class:`auv_attitude.core.estimation.stream.StreamEstimator` calls it once per message (the
live node and the offline replay, R = 1; ahead-of-time compiled by
:mod:`auv_attitude.core.estimation.aot`); :mod:`auv_attitude.core.estimation.kernel_parallel`
has the same loop with the runs spread over threads.  So each estimator is written once, and
the batched and the streaming estimates are the same numbers.

The interface is flat float64 arrays, so that a call costs about a microsecond: parameters
``p`` (:data:`N_PARAMS`,) from :func:`pack_params`, state ``s`` (:data:`N_STATE`,) one row per
run, output ``out`` (:data:`N_OUT`,); their layouts are in
:mod:`auv_attitude.core.estimation.common`, each method's own part in its declaration.

Frames and units: body FRD, world NED, quaternions xyzw (``q_ned_frd``), angles rad, rates
rad/s, specific force m/s^2 (a level vehicle at rest reads (0, 0, -g)), times s.

Set ``NUMBA_DISABLE_JIT=1`` to run the same source as plain Python (for a debugger).
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core.compiled import jit
from auv_attitude.core.estimation import heading, registry
from auv_attitude.core.estimation.common import (
    accel_tilt, COMMON_PARAMS, CommonParams, COVARIANCE_KINDS, F_MIN, MAG_NONE,
    MANEUVER_BLEND, MANEUVER_HIGH, MANEUVER_INIT, MANEUVER_STABLE, N_COMMON_PARAMS, N_OUT,
    O_BIAS, O_E, O_HSIG, O_MAGS, O_MAN, O_NERR, O_Q, O_TILT, O_VALID, O_WACC, O_WGYRO,
    P_ACCEL_ABOVE, P_BIAS_LIMIT, P_BIAS_SLOT, P_G, P_GYRO_BELOW, P_INIT_MODE, P_INIT_NORM,
    P_INIT_PITCH, P_INIT_RATE, P_INIT_ROLL, P_INIT_WINDOW, P_INIT_YAW, P_METHOD, P_R_ACCEL,
    P_R_GYRO, P_R_MIN, P_R_TAU, P_RATE_INTERP, P_USE_MAG, S_E, S_HASW, S_ICOUNT, S_IGSUM,
    S_INIT, S_ISUM, S_ITIME, S_Q, S_RALP, S_RGLP, S_RTIME, S_WLAST, state_index)
from auv_attitude.core.frames import eulerq, qeuler, qmul, qunit, wrap
import numpy as np

_NAN = math.nan
#: heading_sigma without use_mag: nothing measures the heading.
_SIGMA_UNKNOWN = math.sqrt(heading.YAW_UNKNOWN)

#: Length of the parameter vector and of the state row: the common part and the longest
#: method's own part (every method's arrays have the same shape).
N_PARAMS = N_COMMON_PARAMS + max(len(dataclasses.fields(e.params)) for e in registry.ESTIMATORS)
N_STATE = max(e.state_size for e in registry.ESTIMATORS)

__all__ = ['MANEUVER_BLEND', 'MANEUVER_HIGH', 'MANEUVER_INIT', 'MANEUVER_STABLE', 'N_OUT',
           'N_PARAMS', 'N_STATE', 'pack_params', 'reset', 'run_batch', 'step']


def _value(field: dataclasses.Field, value) -> float:
    """Return a parameter as a float of the vector: a choice as its index, a flag as 0/1."""
    choices = field.metadata.get('choices')
    return float(choices.index(value)) if choices is not None else float(value)


_COMMON_FIELDS = dataclasses.fields(CommonParams)


def pack_params(params) -> np.ndarray:
    """
    Return the parameter vector of validated estimator parameters.

    The common fields, the layout facts of the method's declaration (its code, its bias and
    covariance slots, its covariance kind), then the method's own fields.

    :param params: an :class:`auv_attitude.core.estimation.estimators.EstimatorParams`.
    :return: (N_PARAMS,) float64.
    """
    est = registry.get(params.method)
    p = np.zeros(N_PARAMS)
    for i, field in enumerate(_COMMON_FIELDS):
        p[i] = _value(field, getattr(params, field.name))
    own = state_index(est.state)
    kind = est.covariance_kind(params)
    p[P_METHOD] = registry.CODE[est.name]
    p[P_BIAS_SLOT] = own[est.bias] if est.bias is not None else -1.0
    p[COMMON_PARAMS.index('cov_slot')] = own['cov'] if kind == 'kalman' else -1.0
    p[COMMON_PARAMS.index('covariance_kind')] = COVARIANCE_KINDS.index(kind)
    for i, field in enumerate(dataclasses.fields(est.params)):
        p[N_COMMON_PARAMS + i] = _value(field, getattr(params, field.name))
    return p


@jit
def reset(p, s):
    """
    Write the state before the first sample into ``s`` (N_STATE,).

    In ``launcher`` mode the run is initialised at the launcher attitude; in ``accel_window``
    mode it holds that attitude as a placeholder and waits for a stable window.
    """
    roll = math.radians(p[P_INIT_ROLL])
    pitch = math.radians(p[P_INIT_PITCH])
    yaw = math.radians(p[P_INIT_YAW])
    s[:] = 0.0
    s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3] = eulerq(roll, pitch, yaw)
    s[S_E], s[S_E + 1], s[S_E + 2] = roll, pitch, yaw
    s[S_INIT] = 1.0 if int(p[P_INIT_MODE]) == 0 else 0.0
    heading.reset(p, s)
    registry.reset(int(p[P_METHOD]), p, s)


@jit
def _rest_detect(p, s, fx, fy, fz, wx, wy, wz, dt, ok):
    """
    Update the rest detector and return whether the sensor is at rest.

    Rest: for at least rest_min_time, every gyro and accelerometer sample stays within
    rest_gyro_threshold / rest_accel_threshold of its own low-pass (time constant rest_tau)
    and the low-passed gyro is within the bias limit.
    """
    if not ok:
        s[S_RTIME] = 0.0
        return False
    if s[S_HASW] == 0.0 or dt <= 0.0:
        a = 1.0
    else:
        a = dt / (p[P_R_TAU] + dt)
    dg = 0.0
    da = 0.0
    big = 0.0
    vals = (wx, wy, wz, fx, fy, fz)
    for i in range(3):
        s[S_RGLP + i] += a * (vals[i] - s[S_RGLP + i])
        s[S_RALP + i] += a * (vals[3 + i] - s[S_RALP + i])
        e = vals[i] - s[S_RGLP + i]
        dg += e * e
        e = vals[3 + i] - s[S_RALP + i]
        da += e * e
        big = max(big, abs(s[S_RGLP + i]))
    if (dg < p[P_R_GYRO] * p[P_R_GYRO] and da < p[P_R_ACCEL] * p[P_R_ACCEL]
            and big < p[P_BIAS_LIMIT]):
        s[S_RTIME] += dt
    else:
        s[S_RTIME] = 0.0
    return s[S_RTIME] >= p[P_R_MIN]


@jit
def _window(p, s, fx, fy, fz, wx, wy, wz, dt, ok_f, ok_w):
    """
    Advance the ``accel_window`` start by one sample; return (ready, roll, pitch, yaw).

    Wait for init_window seconds of stable samples, then start from the mean specific force
    of the window (yaw from init_yaw_deg).  Stable: the rest detector's deviations are small
    (so ordinary sensor noise passes) and the low-passed norm and rate are those of a sensor
    at rest.  Until then the attitude is the launcher's, a finite placeholder.
    """
    g = p[P_G]
    gl = s[S_RGLP:S_RGLP + 3]
    al = s[S_RALP:S_RALP + 3]
    a_norm = math.sqrt(al[0] * al[0] + al[1] * al[1] + al[2] * al[2])
    g_rate = math.sqrt(gl[0] * gl[0] + gl[1] * gl[1] + gl[2] * gl[2])
    stable = (ok_f and ok_w and s[S_RTIME] > 0.0
              and abs(a_norm - g) / g < p[P_INIT_NORM] and g_rate < p[P_INIT_RATE])
    if stable:
        s[S_ITIME] += dt
        s[S_ISUM] += fx
        s[S_ISUM + 1] += fy
        s[S_ISUM + 2] += fz
        s[S_IGSUM] += wx
        s[S_IGSUM + 1] += wy
        s[S_IGSUM + 2] += wz
        s[S_ICOUNT] += 1.0
    else:
        s[S_ITIME] = 0.0
        s[S_ISUM] = s[S_ISUM + 1] = s[S_ISUM + 2] = 0.0
        s[S_IGSUM] = s[S_IGSUM + 1] = s[S_IGSUM + 2] = 0.0
        s[S_ICOUNT] = 0.0
    ready = stable and s[S_ITIME] >= p[P_INIT_WINDOW]
    yaw = math.radians(p[P_INIT_YAW])
    if ready:
        n = max(s[S_ICOUNT], 1.0)
        roll, pitch = accel_tilt(s[S_ISUM] / n, s[S_ISUM + 1] / n, s[S_ISUM + 2] / n)
    else:
        roll = math.radians(p[P_INIT_ROLL])
        pitch = math.radians(p[P_INIT_PITCH])
    return ready, roll, pitch, yaw


@jit
def step(p, s, fx, fy, fz, wx, wy, wz, mx, my, mz, dt, valid, out):
    """
    Advance one run by one IMU sample, in place.

    The attitude in ``s`` refers to the previous sample; ``dt`` is the time since then (0 for
    the very first sample, whose attitude is the initial one).  Bad input never poisons the
    state: a non-finite gyro sample is replaced by the last good rate; a non-finite or
    near-zero specific force gives no accelerometer correction (weight 0); a non-finite or
    non-positive ``dt`` propagates nothing; ``valid`` False ignores both sensors.

    What the method's ``update`` is given: the specific force ``f`` (m/s^2 FRD; (0, 0, -g)
    when not usable) and its norm, ``ok_f`` whether it is usable, the sample's rate ``w`` and
    the rate over the interval ``i`` (rad/s FRD; ``rate_interpolation``), ``dt``, the norm
    error |norm(f) - g| / g (1 when not usable), the norm of ``w``, the accelerometer roll and
    pitch of eq. (5), and whether the rest detector sees the sensor at rest (only on records
    that start at rest).

    :param p: (N_PARAMS,) from :func:`pack_params`.
    :param s: (N_STATE,) state of the run, updated in place.
    :param fx: specific force x m/s^2, FRD body (likewise fy, fz).
    :param wx: body rate x rad/s, FRD body (likewise wy, wz).
    :param mx: magnetic field x, FRD body, calibrated, any unit (likewise my, mz); NaN when no
        magnetometer sample belongs to this sample.  Read only with ``use_mag``
        (:mod:`auv_attitude.core.estimation.heading`).
    :param dt: s since the previous sample.
    :param valid: False to ignore this sample's f and omega.
    :param out: (N_OUT,) written with this sample's output.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        dt = 0.0
    g = p[P_G]
    method = int(p[P_METHOD])
    ok_w = valid and math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)
    ok_f = valid and math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)
    if not ok_w:
        wx, wy, wz = s[S_WLAST], s[S_WLAST + 1], s[S_WLAST + 2]
    if int(p[P_RATE_INTERP]) == 0 and s[S_HASW] != 0.0:
        ix = 0.5 * (s[S_WLAST] + wx)
        iy = 0.5 * (s[S_WLAST + 1] + wy)
        iz = 0.5 * (s[S_WLAST + 2] + wz)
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
    window = int(p[P_INIT_MODE]) == 1
    rest = False
    if window:
        rest = _rest_detect(p, s, fx, fy, fz, wx, wy, wz, dt, ok_f and ok_w)

    x, y, z, w, roll, pitch, yaw, w_accel = registry.update(
        method, p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
        t_roll, t_pitch, rest)

    if w_accel < p[P_GYRO_BELOW]:
        maneuver = MANEUVER_HIGH
    elif w_accel > p[P_ACCEL_ABOVE]:
        maneuver = MANEUVER_STABLE
    else:
        maneuver = MANEUVER_BLEND

    if window and s[S_INIT] == 0.0:
        ready, roll, pitch, yaw = _window(p, s, fx, fy, fz, wx, wy, wz, dt, ok_f, ok_w)
        x, y, z, w = eulerq(roll, pitch, yaw)
        s[S_E], s[S_E + 1], s[S_E + 2] = roll, pitch, yaw
        s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3] = x, y, z, w
        if ready:
            s[S_INIT] = 1.0
        else:
            maneuver = MANEUVER_INIT
            w_accel = 0.0
        registry.initialise(method, p, s, ready, dt)

    s[S_Q], s[S_Q + 1], s[S_Q + 2], s[S_Q + 3] = x, y, z, w
    s[S_E], s[S_E + 1], s[S_E + 2] = roll, pitch, yaw
    mag_state = MAG_NONE
    if p[P_USE_MAG] != 0.0 and s[S_INIT] != 0.0:
        # The heading stage: the output's yaw from the field; the method's state stays 6D.
        x, y, z, w, mag_state = heading.step(p, s, mx, my, mz, x, y, z, w, wx, wy, wz, dt)
        roll, pitch, yaw = qeuler(x, y, z, w)
    s[S_WLAST], s[S_WLAST + 1], s[S_WLAST + 2] = wx, wy, wz
    if ok_w:
        s[S_HASW] = 1.0

    out[O_E], out[O_E + 1], out[O_E + 2] = roll, pitch, yaw
    out[O_Q], out[O_Q + 1], out[O_Q + 2], out[O_Q + 3] = x, y, z, w
    out[O_TILT], out[O_TILT + 1] = t_roll, t_pitch
    out[O_WACC] = w_accel
    out[O_WGYRO] = 1.0 - w_accel
    out[O_MAN] = maneuver
    out[O_VALID] = s[S_INIT]
    out[O_NERR] = norm_error
    out[O_MAGS] = mag_state
    out[O_HSIG] = heading.sigma(s) if p[P_USE_MAG] != 0.0 else _SIGMA_UNKNOWN
    b = int(p[P_BIAS_SLOT])
    if b >= 0:
        out[O_BIAS], out[O_BIAS + 1], out[O_BIAS + 2] = s[b], s[b + 1], s[b + 2]
    else:
        out[O_BIAS] = out[O_BIAS + 1] = out[O_BIAS + 2] = 0.0


@jit
def run_batch(p, s, f, w, m, dts, valid, out):
    """
    Run :func:`step` over S samples of R runs, in place.

    :param p: (N_PARAMS,) from :func:`pack_params`.
    :param s: (R, N_STATE) state, updated in place to the state after the last sample.
    :param f: (R, S, 3) specific force m/s^2, FRD body.
    :param w: (R, S, 3) body rate rad/s, FRD body.
    :param m: (R, S, 3) magnetic field, FRD body, NaN rows without a sample; or (R, 0, 3)
        for no magnetometer at all.
    :param dts: (R, S) s since the previous sample (0 for the first).
    :param valid: (R, S) bool, False to ignore a sample.
    :param out: (R, S, N_OUT) written with every sample's output.
    """
    runs, samples = f.shape[0], f.shape[1]
    has_m = m.shape[1] == samples
    for r in range(runs):
        sr = s[r]
        for k in range(samples):
            if has_m:
                mx, my, mz = m[r, k, 0], m[r, k, 1], m[r, k, 2]
            else:
                mx = my = mz = _NAN
            step(p, sr, f[r, k, 0], f[r, k, 1], f[r, k, 2], w[r, k, 0], w[r, k, 1],
                 w[r, k, 2], mx, my, mz, dts[r, k], valid[r, k], out[r, k])


_H = math.sqrt(0.5)


@jit
def enu_pose(out, pose):
    """
    Write the ROS attitude of a step's output ``out`` (N_OUT,) into ``pose`` (7,).

    ``pose`` = q_enu_flu xyzw (w >= 0), then roll, pitch, yaw rad (REP 103).
    ``R_enu_flu = C R_ned_frd D`` as :func:`auv_attitude.core.frames.q_ned_frd_to_enu_flu`,
    in floats, so the per-message path makes one compiled call for it.
    """
    x, y, z, w = qmul(out[O_Q], out[O_Q + 1], out[O_Q + 2], out[O_Q + 3], 1.0, 0.0, 0.0, 0.0)
    x, y, z, w = qunit(*qmul(_H, _H, 0.0, 0.0, x, y, z, w))
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    pose[0], pose[1], pose[2], pose[3] = x, y, z, w
    pose[4], pose[5], pose[6] = qeuler(x, y, z, w)


@jit
def world_pose(out, q_world_enu, pose):
    """
    Write the attitude of a step's output in ENU and in another world frame into ``pose``.

    ``pose`` (14,): :func:`enu_pose`'s seven values, then q_world_flu = q_world_enu q_enu_flu
    (xyzw, w >= 0) and its roll, pitch, yaw, as
    :func:`auv_attitude.core.frames.q_enu_flu_to_world` (``world_frame``).

    :param out: (N_OUT,) a step's output.
    :param q_world_enu: (4,) xyzw rotation from ENU into the world frame.
    :param pose: (14,) written.
    """
    enu_pose(out, pose)
    x, y, z, w = qunit(*qmul(q_world_enu[0], q_world_enu[1], q_world_enu[2], q_world_enu[3],
                             pose[0], pose[1], pose[2], pose[3]))
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    pose[7], pose[8], pose[9], pose[10] = x, y, z, w
    pose[11], pose[12], pose[13] = qeuler(x, y, z, w)


@jit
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
