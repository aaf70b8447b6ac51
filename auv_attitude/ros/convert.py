# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Conversion between ROS messages and the arrays of the numerical core.

The functions only read and write message attributes, so they work alike on rclpy message
classes and on the message classes of the rosbags typestore (same field names).  All vectors
here are already in the ROS frames (FLU body, ENU world); the NED/FRD <-> ENU/FLU change is done
by :mod:`auv_attitude.core.frames` before these are called.
"""

from __future__ import annotations

import numpy as np

NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp) -> int:
    """
    Return a builtin_interfaces/Time as integer nanoseconds.

    :param stamp: message with ``sec`` and ``nanosec``.
    :return: ns.
    """
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def set_stamp(stamp, t_ns: int) -> None:
    """
    Write integer nanoseconds into a builtin_interfaces/Time.

    :param stamp: message with ``sec`` and ``nanosec`` (modified in place).
    :param t_ns: time, ns (>= 0).
    """
    stamp.sec, stamp.nanosec = divmod(int(t_ns), NS_PER_S)


def set_vector3(vec, values) -> None:
    """
    Write three floats into a geometry_msgs/Vector3 (or Point).

    :param vec: message with x, y, z (modified in place).
    :param values: (3,).
    """
    vec.x, vec.y, vec.z = (float(v) for v in values)


def set_quaternion(quat, q_xyzw) -> None:
    """
    Write an xyzw quaternion into a geometry_msgs/Quaternion.

    :param quat: message with x, y, z, w (modified in place).
    :param q_xyzw: (4,).
    """
    quat.x, quat.y, quat.z, quat.w = (float(v) for v in q_xyzw)


def fill_imu(msg, *, t_ns: int, frame_id: str, f_flu, omega_flu, accel_var, gyro_var) -> None:
    """
    Fill a sensor_msgs/Imu as an IMU driver does (REP 145): orientation not reported.

    :param msg: sensor_msgs/Imu (modified in place).
    :param t_ns: measurement time, ns.
    :param frame_id: sensor frame.
    :param f_flu: (3,) specific force, m/s^2, FLU (+g on z when level at rest).
    :param omega_flu: (3,) body rate, rad/s, FLU.
    :param accel_var: (3,) per-sample variance of each accelerometer axis, (m/s^2)^2.
    :param gyro_var: (3,) per-sample variance of each gyro axis, (rad/s)^2.
    """
    set_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_id
    set_vector3(msg.linear_acceleration, f_flu)
    set_vector3(msg.angular_velocity, omega_flu)
    msg.orientation_covariance = _cov(np.full(3, np.nan), unknown=True)
    msg.linear_acceleration_covariance = _cov(accel_var)
    msg.angular_velocity_covariance = _cov(gyro_var)


def _cov(diag, unknown: bool = False) -> np.ndarray:
    cov = np.zeros(9)
    if unknown:
        cov[0] = -1.0
    else:
        cov[[0, 4, 8]] = np.asarray(diag, dtype=float)
    return cov


def imu_arrays(msg) -> tuple[int, np.ndarray, np.ndarray]:
    """
    Read the stamp, specific force and body rate of a sensor_msgs/Imu.

    :param msg: sensor_msgs/Imu.
    :return: (t_ns, f_flu (3,) m/s^2, omega_flu (3,) rad/s).
    """
    a = msg.linear_acceleration
    w = msg.angular_velocity
    return (stamp_to_ns(msg.header.stamp), np.array([a.x, a.y, a.z], dtype=float),
            np.array([w.x, w.y, w.z], dtype=float))


def fill_mag(msg, *, t_ns: int, frame_id: str, m_flu) -> None:
    """
    Fill a sensor_msgs/MagneticField as a driver does: tesla, covariance unknown (all zero).

    :param msg: sensor_msgs/MagneticField (modified in place).
    :param t_ns: measurement time, ns.
    :param frame_id: sensor frame (the IMU's, REP 145).
    :param m_flu: (3,) magnetic field, T, FLU.
    """
    set_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_id
    set_vector3(msg.magnetic_field, m_flu)
    msg.magnetic_field_covariance = np.zeros(9)


def mag_arrays(msg) -> tuple[int, np.ndarray]:
    """
    Read the stamp and field of a sensor_msgs/MagneticField.

    :param msg: sensor_msgs/MagneticField.
    :return: (t_ns, m (3,) T in the message's frame).
    """
    b = msg.magnetic_field
    return stamp_to_ns(msg.header.stamp), np.array([b.x, b.y, b.z], dtype=float)


def fill_pose(msg, *, t_ns: int, frame_id: str, q_enu_flu, p_enu) -> None:
    """
    Fill a geometry_msgs/PoseStamped.

    :param msg: geometry_msgs/PoseStamped (modified in place).
    :param t_ns: stamp, ns.
    :param frame_id: world frame (ENU).
    :param q_enu_flu: (4,) xyzw attitude of the body (FLU) in the world (ENU).
    :param p_enu: (3,) position, m, ENU.
    """
    set_stamp(msg.header.stamp, t_ns)
    msg.header.frame_id = frame_id
    set_vector3(msg.pose.position, p_enu)
    set_quaternion(msg.pose.orientation, q_enu_flu)


def pose_arrays(msg) -> tuple[int, np.ndarray]:
    """
    Read the stamp and attitude of a geometry_msgs/PoseStamped.

    :param msg: geometry_msgs/PoseStamped.
    :return: (t_ns, q_enu_flu (4,) xyzw).
    """
    o = msg.pose.orientation
    return stamp_to_ns(msg.header.stamp), np.array([o.x, o.y, o.z, o.w], dtype=float)
