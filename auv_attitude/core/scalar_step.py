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
:func:`auv_attitude.core.estimators.step` for one run, in plain floats: the live node's hot path.

``estimators.step`` is vectorised over R runs; with R = 1 (a live node, the offline replay)
its ~150 numpy calls on 3-element arrays cost ~180 us per sample, most of it call overhead.
:func:`step_one` is the same arithmetic, operation for operation, on Python floats (~15 us).
It covers every method, both gyro integrations and both initialisation modes; it agrees with
``estimators.step`` to rounding (test/test_scalar_step.py checks 1e-12 on launches and on bad
input).  ``valid_input`` is not supported: the stream's input guard rejects such samples first.

Body FRD, world NED, quaternions xyzw, angles rad, as in :mod:`auv_attitude.core.estimators`.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core import estimators as est
import numpy as np

_TWO_PI = 2.0 * math.pi
_H = math.sqrt(0.5)
_NAN4 = (math.nan,) * 4


@dataclasses.dataclass(frozen=True)
class Scalar:
    """
    Filter state of one run in floats (the fields of :class:`estimators.State`, R dropped).

    ``q`` (4,) xyzw q_ned_frd; ``euler`` (3,) rad; ``x_i`` (2,) rad/s; ``bias`` (3,) rad/s FRD;
    ``omega_last`` (3,) rad/s; ``init_sum`` (3,) m/s^2; the others scalars.
    """

    q: tuple
    euler: tuple
    x_i: tuple
    bias: tuple
    norm_lp: float
    hold: float
    omega_last: tuple
    has_omega: bool
    initialised: bool
    init_time: float
    init_sum: tuple
    init_count: int

    @classmethod
    def from_state(cls, state: est.State) -> 'Scalar':
        """
        Take run 0 of a vectorised state.

        :param state: an :class:`estimators.State`.
        :return: the scalar state.
        """
        def t(a):
            return tuple(float(v) for v in a[0])
        return cls(q=t(state.q_ned_frd), euler=t(state.euler), x_i=t(state.x_i),
                   bias=t(state.bias), norm_lp=float(state.norm_lp[0]),
                   hold=float(state.hold[0]), omega_last=t(state.omega_last),
                   has_omega=bool(state.has_omega[0]), initialised=bool(state.initialised[0]),
                   init_time=float(state.init_time[0]), init_sum=t(state.init_sum),
                   init_count=int(state.init_count[0]))

    def to_state(self) -> est.State:
        """Return the equivalent :class:`estimators.State` with R = 1."""
        def a(v, dtype=float):
            return np.array([v], dtype=dtype)
        return est.State(q_ned_frd=a(self.q), euler=a(self.euler), x_i=a(self.x_i),
                         bias=a(self.bias), norm_lp=a(self.norm_lp), hold=a(self.hold),
                         omega_last=a(self.omega_last), has_omega=a(self.has_omega, bool),
                         initialised=a(self.initialised, bool), init_time=a(self.init_time),
                         init_sum=a(self.init_sum), init_count=a(self.init_count, np.int64))


@dataclasses.dataclass(frozen=True)
class ScalarOutput:
    """Output of one sample: the fields of :class:`estimators.StepOutput` for one run."""

    euler: tuple
    q_ned_frd: tuple
    euler_accel: tuple
    w_accel: float
    w_gyro: float
    maneuver: int
    valid: bool
    norm_error: float
    bias: tuple


def init_scalar(params: est.EstimatorParams) -> Scalar:
    """
    Return the state before the first sample (as :func:`estimators.init_state` with R = 1).

    :param params: estimator parameters.
    :return: the state.
    """
    return Scalar.from_state(est.init_state(params, 1))


def _wrap(a: float) -> float:
    return (a + math.pi) % _TWO_PI - math.pi


def _clip(v: float, lo: float, hi: float) -> float:
    return lo if v < lo else hi if v > hi else v


def _qmul(a, b) -> tuple:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def _qunit(q) -> tuple:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n == 0.0:
        return _NAN4  # numpy: 0 / 0
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def _from_rotvec(rx: float, ry: float, rz: float) -> tuple:
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if not math.isfinite(angle):
        return _NAN4  # numpy: sin(inf) is NaN (math.sin raises); the stream resets on it
    half = 0.5 * angle
    s = math.sin(half) / angle if angle > 1e-12 else 0.5 - angle * angle / 48.0
    return (rx * s, ry * s, rz * s, math.cos(half))


def _integrate(q, w, dt: float) -> tuple:
    return _qunit(_qmul(q, _from_rotvec(w[0] * dt, w[1] * dt, w[2] * dt)))


def quat_to_euler(q) -> tuple:
    """
    Return ZYX Euler angles of a quaternion (:func:`frames.quat_to_euler` in floats).

    :param q: (4,) xyzw.
    :return: (3,) roll, pitch, yaw rad.
    """
    x, y, z, w = q
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(_clip(2.0 * (w * y - z * x), -1.0, 1.0)),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def euler_to_quat(e) -> tuple:
    """
    Return the quaternion of ZYX Euler angles (:func:`frames.euler_to_quat` in floats).

    :param e: (3,) roll, pitch, yaw rad.
    :return: (4,) xyzw.
    """
    hr, hp, hy = 0.5 * e[0], 0.5 * e[1], 0.5 * e[2]
    cr, sr = math.cos(hr), math.sin(hr)
    cp, sp = math.cos(hp), math.sin(hp)
    cy, sy = math.cos(hy), math.sin(hy)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def q_ned_frd_to_enu_flu(q) -> tuple:
    """
    Convert an attitude NED/FRD -> ENU/FLU (:func:`frames.q_ned_frd_to_enu_flu` in floats).

    :param q: (4,) xyzw q_ned_frd.
    :return: (4,) xyzw q_enu_flu, unit, w >= 0.
    """
    r = _qunit(_qmul((_H, _H, 0.0, 0.0), _qmul(q, (1.0, 0.0, 0.0, 0.0))))
    return (-r[0], -r[1], -r[2], -r[3]) if r[3] < 0.0 else r


def _tilt(fx: float, fy: float, fz: float) -> tuple:
    return (math.atan2(-fy, -fz), math.atan2(fx, math.sqrt(fy * fy + fz * fz)))


def _sigmoid(x: float, threshold: float, width: float) -> float:
    return 1.0 / (1.0 + math.exp(_clip((x - threshold) / width, -est._SIG_CLIP, est._SIG_CLIP)))


def _rate_weight(rate: float, threshold: float) -> float:
    return _clip(1.0 - rate / threshold, 0.0, 1.0)


def _classify(p: est.EstimatorParams, w_accel: float) -> int:
    if w_accel < p.maneuver_gyro_below:
        return est.MANEUVER_HIGH
    return est.MANEUVER_STABLE if w_accel > p.maneuver_accel_above else est.MANEUVER_BLEND


def step_one(p: est.EstimatorParams, s: Scalar, f_frd, omega_frd,
             dt: float) -> tuple[Scalar, ScalarOutput]:
    """
    Advance the estimator of one run by one IMU sample (:func:`estimators.step`, R = 1).

    :param p: estimator parameters.
    :param s: the state (not modified).
    :param f_frd: (3,) specific force m/s^2, FRD body.
    :param omega_frd: (3,) body rate rad/s, FRD body.
    :param dt: s since the previous sample (0 for the first one).
    :return: (new state, output of this sample).
    """
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0.0):
        dt = 0.0
    g = p.gravity
    fx, fy, fz = (float(v) for v in f_frd)
    wx, wy, wz = (float(v) for v in omega_frd)
    ok_w = math.isfinite(wx) and math.isfinite(wy) and math.isfinite(wz)
    ok_f = math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)
    if not ok_w:
        wx, wy, wz = s.omega_last
    if p.rate_interpolation == 'trapezoid' and s.has_omega:
        lx, ly, lz = s.omega_last
        w_int = (0.5 * (lx + wx), 0.5 * (ly + wy), 0.5 * (lz + wz))
    else:
        w_int = (wx, wy, wz)
    if not ok_f:
        fx = fy = fz = 0.0
    f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    ok_f = ok_f and f_norm > est._F_MIN * g
    if not ok_f:
        fx, fy, fz, f_norm = 0.0, 0.0, -g, g
    norm_error = abs(f_norm - g) / g if ok_f else 1.0
    rate = math.sqrt(wx * wx + wy * wy + wz * wz)
    tilt = _tilt(fx, fy, fz)

    if p.weighted_norm_tau > 0.0:
        alpha = dt / (p.weighted_norm_tau + dt)
        norm_lp = s.norm_lp + alpha * (norm_error - s.norm_lp) if ok_f else s.norm_lp
        e_gate = norm_lp
    else:
        norm_lp = s.norm_lp
        e_gate = norm_error
    w_paper = (_sigmoid(e_gate, p.weighted_norm_threshold, p.weighted_norm_width)
               * _rate_weight(rate, p.weighted_rate_threshold)) if ok_f else 0.0

    x_i, bias, hold = s.x_i, s.bias, s.hold
    if p.method == 'improved':
        q, bias, norm_lp, hold, w_accel = _improved(p, s, (fx, fy, fz), f_norm, (wx, wy, wz),
                                                    w_int, dt, ok_f, norm_error)
        euler = quat_to_euler(q)
    else:
        if p.gyro_integration == 'quaternion':
            q_pred = _integrate(s.q, w_int, dt)
            e_pred = quat_to_euler(q_pred)
        else:
            q_pred = None
            r0, r1, r2 = s.euler
            sp, cp = math.sin(r0), math.cos(r0)
            st, ct = math.sin(r1), math.cos(r1)
            if abs(ct) < est._COS_MIN:
                ct = math.copysign(est._COS_MIN, ct)
            p_, q_, r_ = w_int
            a = q_ * sp + r_ * cp
            e_pred = (_wrap(r0 + dt * (p_ + a * st / ct)),
                      _clip(r1 + dt * (q_ * cp - r_ * sp), -est._PITCH_MAX, est._PITCH_MAX),
                      _wrap(r2 + dt * (a / ct)))
        if p.method == 'gyro':
            w_accel = 0.0
            euler = e_pred
            q = q_pred if q_pred is not None else euler_to_quat(euler)
        else:
            if p.method == 'accel':
                w_accel = 1.0 if ok_f else 0.0
                rp = tilt if ok_f else e_pred[:2]
            elif p.method == 'complementary':
                err = ((_wrap(tilt[0] - s.euler[0]), _wrap(tilt[1] - s.euler[1])) if ok_f
                       else (0.0, 0.0))
                x_i = (s.x_i[0] + p.cf_ki * err[0] * dt, s.x_i[1] + p.cf_ki * err[1] * dt)
                rp = (e_pred[0] + dt * (p.cf_kp * err[0] + x_i[0]),
                      e_pred[1] + dt * (p.cf_kp * err[1] + x_i[1]))
                w_accel = min(p.cf_kp * dt, 1.0) if ok_f else 0.0
            else:  # weighted
                w_accel = w_paper
                rp = (e_pred[0] + w_accel * _wrap(tilt[0] - e_pred[0]),
                      e_pred[1] + w_accel * _wrap(tilt[1] - e_pred[1]))
            euler = (_wrap(rp[0]), _clip(rp[1], -est._PITCH_MAX, est._PITCH_MAX), e_pred[2])
            q = euler_to_quat(euler)

    maneuver = _classify(p, w_accel)
    initialised = s.initialised
    init_time, init_sum, init_count = s.init_time, s.init_sum, s.init_count
    if p.init_mode == 'accel_window' and not initialised:
        stable = ok_f and norm_error < p.init_norm_threshold and rate < p.init_rate_threshold
        if stable:
            init_time = s.init_time + dt
            init_sum = (s.init_sum[0] + fx, s.init_sum[1] + fy, s.init_sum[2] + fz)
            init_count = s.init_count + 1
        else:
            init_time, init_sum, init_count = 0.0, (0.0, 0.0, 0.0), 0
        ready = stable and init_time >= p.init_window
        if ready:
            n = max(init_count, 1)
            euler = _tilt(init_sum[0] / n, init_sum[1] / n, init_sum[2] / n) + (
                math.radians(p.init_yaw_deg),)
        else:
            euler = (math.radians(p.init_roll_deg), math.radians(p.init_pitch_deg),
                     math.radians(p.init_yaw_deg))
        q = euler_to_quat(euler)
        x_i, bias, hold = (0.0, 0.0), (0.0, 0.0, 0.0), 0.0
        initialised = ready
        if not initialised:
            maneuver, w_accel = est.MANEUVER_INIT, 0.0
    new = Scalar(q=q, euler=euler, x_i=x_i, bias=bias, norm_lp=norm_lp, hold=hold,
                 omega_last=(wx, wy, wz), has_omega=s.has_omega or ok_w,
                 initialised=initialised, init_time=init_time, init_sum=init_sum,
                 init_count=init_count)
    out = ScalarOutput(euler=euler, q_ned_frd=q, euler_accel=tilt, w_accel=w_accel,
                       w_gyro=1.0 - w_accel, maneuver=maneuver, valid=initialised,
                       norm_error=norm_error, bias=bias)
    return new, out


def _improved(p: est.EstimatorParams, s: Scalar, f, f_norm: float, w, w_int, dt: float,
              ok_f: bool, norm_error: float) -> tuple:
    """Gated quaternion filter (estimators._improved in floats)."""
    bx, by, bz = s.bias
    wcx, wcy, wcz = w[0] - bx, w[1] - by, w[2] - bz
    if p.improved_norm_tau > 0.0:
        alpha = dt / (p.improved_norm_tau + dt)
        norm_lp = s.norm_lp + alpha * (norm_error - s.norm_lp) if ok_f else s.norm_lp
    else:
        norm_lp = norm_error
    rate = math.sqrt(wcx * wcx + wcy * wcy + wcz * wcz)
    gate = (_sigmoid(norm_lp, p.improved_norm_threshold, p.improved_norm_width)
            * _rate_weight(rate, p.improved_rate_threshold)) if ok_f else 0.0
    hold = p.improved_hold_time if gate < p.maneuver_gyro_below else max(s.hold - dt, 0.0)
    if hold > 0.0:
        gate = 0.0
    q_pred = _integrate(s.q, (w_int[0] - bx, w_int[1] - by, w_int[2] - bz), dt)
    fx, fy, fz = f
    if p.improved_speed > 0.0:
        u = p.improved_speed
        fx, fy, fz = fx - 0.0, fy - wcz * u, fz + wcy * u
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        if not f_norm > 0.0:
            f_norm = 1.0
    ax, ay, az = -fx / f_norm, -fy / f_norm, -fz / f_norm
    x, y, z, qw = q_pred
    vx, vy, vz = 2.0 * (x * z - y * qw), 2.0 * (y * z + x * qw), 1.0 - 2.0 * (x * x + y * y)
    ex, ey, ez = ay * vz - az * vy, az * vx - ax * vz, ax * vy - ay * vx
    k = p.improved_kp * gate * dt
    q = _qunit(_qmul(q_pred, _from_rotvec(k * ex, k * ey, k * ez)))
    ki = p.improved_ki * gate * dt
    lim = p.improved_bias_limit
    bias = (_clip(bx - ki * ex, -lim, lim), _clip(by - ki * ey, -lim, lim),
            _clip(bz - ki * ez, -lim, lim))
    return q, bias, norm_lp, hold, gate
