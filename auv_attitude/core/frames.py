# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Frames, quaternions and Euler angles.

One quaternion order everywhere: (x, y, z, w), as scipy and geometry_msgs use.
``q_a_b`` rotates a vector from frame b into frame a: ``v_a = rotate(q_a_b, v_b)``.

The physics runs in the marine convention (world NED, body FRD, Euler ZYX roll
phi, pitch theta nose-up, yaw psi clockwise from north).  ROS messages use
world ENU and body FLU (REP 103).  The conversion happens once, at the node
boundary, with the exact sign flips and permutations below.

Every array function accepts any leading batch shape ``(...)``.  The scalar forms at the end
(:func:`qmul`, :func:`qunit`, :func:`qexp`, :func:`qintegrate`, :func:`qeuler`, :func:`eulerq`,
:func:`wrap`, :func:`clip`) are the same operations on one quaternion or angle, compiled by
numba, for the compiled loops of the estimators and the simulation.
"""

from __future__ import annotations

import math

from auv_attitude.core.compiled import jit as _jit
import numpy as np

# NED -> ENU world rotation C = [[0,1,0],[1,0,0],[0,0,-1]] and FRD -> FLU body
# rotation D = diag(1,-1,-1), as (x, y, z, w) quaternions.
Q_ENU_NED = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
Q_FRD_FLU = np.array([1.0, 0.0, 0.0, 0.0])


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """
    Wrap angles to [-pi, pi).

    :param angle: any shape, rad.
    :return: same shape, rad.
    """
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """
    Return the unit quaternion of ``q`` with a non-negative w.

    :param q: (..., 4) xyzw.
    :return: (..., 4) xyzw, unit norm, w >= 0.
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0.0, -q, q)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """
    Return the Hamilton product ``a * b`` (apply b first, then a).

    :param a: (..., 4) xyzw.
    :param b: (..., 4) xyzw.
    :return: (..., 4) xyzw.
    """
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """
    Return the conjugate (the inverse of a unit quaternion).

    :param q: (..., 4) xyzw.
    :return: (..., 4) xyzw.
    """
    q = np.asarray(q, dtype=float)
    return np.concatenate([-q[..., :3], q[..., 3:]], axis=-1)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """
    Return the rotation matrix of a unit quaternion.

    :param q: (..., 4) xyzw, ``q_a_b``.
    :return: (..., 3, 3) ``R_a_b`` with ``v_a = R_a_b @ v_b``.
    """
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """
    Rotate vectors: ``v_a = R(q_a_b) v_b``.

    :param q: (..., 4) xyzw unit quaternion ``q_a_b``.
    :param v: (..., 3) vector in frame b.
    :return: (..., 3) vector in frame a.
    """
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    u = q[..., :3]
    w = q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_rotate_inverse(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """
    Rotate vectors back: ``v_b = R(q_a_b)^T v_a``.

    :param q: (..., 4) xyzw unit quaternion ``q_a_b``.
    :param v: (..., 3) vector in frame a.
    :return: (..., 3) vector in frame b.
    """
    return quat_rotate(quat_conjugate(q), v)


def quat_from_rotvec(rotvec: np.ndarray) -> np.ndarray:
    """
    Return the quaternion of a rotation vector (axis times angle).

    :param rotvec: (..., 3) rad.
    :return: (..., 4) xyzw.
    """
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(half)/angle, with its limit 1/2 for tiny angles.
    scale = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0),
                     0.5 - angle * angle / 48.0)
    return np.concatenate([rotvec * scale, np.cos(half)], axis=-1)


def quat_integrate_body_rate(q_w_b: np.ndarray, omega_b: np.ndarray, dt) -> np.ndarray:
    """
    Propagate an attitude by a body rate held constant over dt (exact step).

    :param q_w_b: (..., 4) xyzw body-to-world attitude.
    :param omega_b: (..., 3) body rate, rad/s, in body axes.
    :param dt: scalar or (...,) s.
    :return: (..., 4) xyzw, normalised.
    """
    dt = np.asarray(dt, dtype=float)[..., None] if np.ndim(dt) else float(dt)
    dq = quat_from_rotvec(np.asarray(omega_b, dtype=float) * dt)
    q = quat_multiply(q_w_b, dq)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_slerp(q0: np.ndarray, q1: np.ndarray, s: np.ndarray) -> np.ndarray:
    """
    Interpolate on the shortest arc between two attitudes.

    :param q0: (N, 4) xyzw unit quaternions, the attitude at s = 0.
    :param q1: (N, 4) xyzw unit quaternions, the attitude at s = 1.
    :param s: (N,) interpolation fraction in [0, 1].
    :return: (N, 4) xyzw, unit norm.
    """
    q0 = quat_normalize(q0)
    q1 = quat_normalize(q1)
    q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0.0, -q1, q1)
    dq = quat_normalize(quat_multiply(quat_conjugate(q0), q1))
    v = dq[..., :3]
    sin_half = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(sin_half, dq[..., 3:4])
    axis = v / np.where(sin_half > 1e-15, sin_half, 1.0)
    step = quat_from_rotvec(axis * angle * np.asarray(s, dtype=float)[..., None])
    return quat_normalize(quat_multiply(q0, step))


def euler_to_quat(euler: np.ndarray) -> np.ndarray:
    """
    Return the quaternion of ZYX Euler angles ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    :param euler: (..., 3) roll, pitch, yaw, rad.
    :return: (..., 4) xyzw body-to-world.
    """
    euler = np.asarray(euler, dtype=float)
    hr, hp, hy = np.moveaxis(0.5 * euler, -1, 0)
    cr, sr = np.cos(hr), np.sin(hr)
    cp, sp = np.cos(hp), np.sin(hp)
    cy, sy = np.cos(hy), np.sin(hy)
    return np.stack([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ], axis=-1)


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """
    Return ZYX Euler angles of a body-to-world quaternion.

    Pitch is clipped to [-pi/2, pi/2]; roll and yaw are in [-pi, pi].

    :param q: (..., 4) xyzw.
    :return: (..., 3) roll, pitch, yaw, rad.
    """
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def frd_to_flu(v_frd: np.ndarray) -> np.ndarray:
    """
    Convert body vectors FRD -> FLU: (x, -y, -z).  Its own inverse.

    :param v_frd: (..., 3).
    :return: (..., 3).
    """
    v = np.array(v_frd, dtype=float, copy=True)
    v[..., 1:] *= -1.0
    return v


flu_to_frd = frd_to_flu


def ned_to_enu(v_ned: np.ndarray) -> np.ndarray:
    """
    Convert world vectors NED -> ENU: (y, x, -z).  Its own inverse.

    :param v_ned: (..., 3).
    :return: (..., 3).
    """
    v = np.asarray(v_ned, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


enu_to_ned = ned_to_enu


def q_ned_frd_to_enu_flu(q_ned_frd: np.ndarray) -> np.ndarray:
    """
    Convert an attitude: ``R_enu_flu = C R_ned_frd D``.

    :param q_ned_frd: (..., 4) xyzw.
    :return: (..., 4) xyzw ``q_enu_flu`` with w >= 0.
    """
    q = quat_multiply(Q_ENU_NED, quat_multiply(q_ned_frd, Q_FRD_FLU))
    return quat_normalize(q)


def q_enu_flu_to_ned_frd(q_enu_flu: np.ndarray) -> np.ndarray:
    """
    Convert an attitude: ``R_ned_frd = C^T R_enu_flu D``.

    :param q_enu_flu: (..., 4) xyzw.
    :return: (..., 4) xyzw ``q_ned_frd`` with w >= 0.
    """
    q = quat_multiply(quat_conjugate(Q_ENU_NED), quat_multiply(q_enu_flu, Q_FRD_FLU))
    return quat_normalize(q)


#: World frames an attitude can be published in (imu_tools' ``world_frame``), each as the
#: rotation from ENU into it: ``q_world_flu = q_world_enu * q_enu_flu``.  NED: x north,
#: y east, z down; NWU: x north, y west, z up (``[[0,1,0],[-1,0,0],[0,0,1]]``, -90 deg about z).
Q_WORLD_ENU = {
    'enu': np.array([0.0, 0.0, 0.0, 1.0]),
    'ned': Q_ENU_NED,  # its own inverse
    'nwu': np.array([0.0, 0.0, -np.sqrt(0.5), np.sqrt(0.5)]),
}

#: The heading (NED yaw, deg, clockwise from north) whose attitude has a yaw of 0 in each
#: world frame (ENU yaw 0 faces east; NED and NWU yaw 0 face north).  test_frames checks it.
ZERO_YAW_HEADING_DEG = {'enu': 90.0, 'ned': 0.0, 'nwu': 0.0}


def q_enu_flu_to_world(q_enu_flu: np.ndarray, world_frame: str) -> np.ndarray:
    """
    Express a body (FLU) attitude in another world frame (:data:`Q_WORLD_ENU`).

    :param q_enu_flu: (..., 4) xyzw.
    :param world_frame: 'enu', 'ned' or 'nwu'.
    :return: (..., 4) xyzw ``q_world_flu`` with w >= 0 (``q_enu_flu`` itself for 'enu').
    """
    if world_frame == 'enu':
        return np.asarray(q_enu_flu, dtype=float)
    return quat_normalize(quat_multiply(Q_WORLD_ENU[world_frame], q_enu_flu))


def mount_quaternion(mount_rpy_deg) -> np.ndarray:
    """
    Return the rotation of an IMU mounted on the body: ``v_body = rotate(q_body_imu, v_imu)``.

    :param mount_rpy_deg: (3,) roll, pitch, yaw of the IMU frame in the body frame, deg
        (ZYX, both frames FLU as REP 103).
    :return: (4,) xyzw ``q_body_imu``.
    """
    return euler_to_quat(np.radians(np.asarray(mount_rpy_deg, dtype=float)))


def rotate_covariance(q: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """
    Rotate a 3x3 covariance into another frame: ``R C R^T``.

    :param q: (4,) xyzw rotation from the covariance's frame into the new one.
    :param cov: (9,) or (3, 3), row-major.
    :return: (9,) row-major.
    """
    r = quat_to_matrix(q)
    return (r @ np.asarray(cov, dtype=float).reshape(3, 3) @ r.T).reshape(9)


# --- scalar forms, compiled (one sample inside a compiled loop) -----------------------------

_TWO_PI = 2.0 * math.pi
_NAN = math.nan


@_jit
def wrap(a: float) -> float:
    """Wrap an angle to [-pi, pi) (:func:`wrap_angle` of one angle)."""
    return (a + math.pi) % _TWO_PI - math.pi


@_jit
def clip(v: float, lo: float, hi: float) -> float:
    """Return ``v`` clipped to [lo, hi]."""
    return lo if v < lo else hi if v > hi else v


@_jit
def qmul(ax, ay, az, aw, bx, by, bz, bw):
    """Return the Hamilton product a * b of two xyzw quaternions (:func:`quat_multiply`)."""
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
def qexp(rx, ry, rz):
    """Return the xyzw quaternion of a rotation vector, rad (:func:`quat_from_rotvec`)."""
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if not math.isfinite(angle):
        return _NAN, _NAN, _NAN, _NAN
    half = 0.5 * angle
    k = math.sin(half) / angle if angle > 1e-12 else 0.5 - angle * angle / 48.0
    return rx * k, ry * k, rz * k, math.cos(half)


@_jit
def qintegrate(x, y, z, w, wx, wy, wz, dt):
    """Propagate a body-to-world quaternion by a body rate (rad/s) held over dt (s): exact."""
    dx, dy, dz, dw = qexp(wx * dt, wy * dt, wz * dt)
    x, y, z, w = qmul(x, y, z, w, dx, dy, dz, dw)
    return qunit(x, y, z, w)


@_jit
def qeuler(x, y, z, w):
    """Return ZYX roll, pitch, yaw (rad) of an xyzw body-to-world quaternion (quat_to_euler)."""
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(clip(2.0 * (w * y - z * x), -1.0, 1.0)),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@_jit
def eulerq(roll, pitch, yaw):
    """Return the xyzw quaternion of ZYX Euler angles, rad (:func:`euler_to_quat`)."""
    hr, hp, hy = 0.5 * roll, 0.5 * pitch, 0.5 * yaw
    cr, sr = math.cos(hr), math.sin(hr)
    cp, sp = math.cos(hp), math.sin(hp)
    cy, sy = math.cos(hy), math.sin(hy)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)
