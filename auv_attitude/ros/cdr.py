# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0
"""
The CDR bytes of the estimator's messages, read and written without rclpy's message classes.

The node's ``low_cpu`` input mode (:mod:`auv_attitude.ros.periodic`) takes ``imu/data_raw``
as serialised bytes and publishes bytes, which saves the conversion of every message to and
from a Python object.  The layouts (plain CDR, little-endian, as rmw_fastrtps_cpp writes it):
an encapsulation header of 4 bytes (``00 01 00 00``), then the std_msgs/Header: ``sec`` int32,
``nanosec`` uint32, the ``frame_id`` string (uint32 length counting its final NUL, the
characters, the NUL), padding to a multiple of 8 (counted from the end of the encapsulation
header), then the doubles:

* sensor_msgs/Imu: orientation (4), orientation_covariance (9), angular_velocity (3),
  angular_velocity_covariance (9), linear_acceleration (3), linear_acceleration_covariance
  (9);
* geometry_msgs/Vector3Stamped: x, y, z;
* geometry_msgs/PoseStamped: position (3), orientation (4).

:func:`decode_imu` reads only what it is sure the ROS deserialiser reads the same way: a
little-endian message whose ``frame_id`` ends with its NUL, has no other NUL, is UTF-8 and
fits the outputs (:data:`auv_attitude.ros.frame_ids.FRAME_ID_MAX` characters; a longer one
is cut, which the message path does).
Anything else (a big-endian message, such a ``frame_id``, a malformed message) is left to
rclpy's deserialiser, so both input modes see the same fields.  The encoders write the bytes
``rclpy.serialization.serialize_message`` writes for the same fields, except the padding:
Fast CDR leaves whatever its buffer held there, these write zeros.  Bytes after the last field
of an input are dropped (the deserialiser ignores them too).
"""

from __future__ import annotations

import struct

from auv_attitude.ros.convert import NS_PER_S
from auv_attitude.ros.estimates import GYRO_BIAS, IMU, POSE, RPY, WEIGHTS
from auv_attitude.ros.frame_ids import FRAME_ID_MAX

#: The encapsulation header of little-endian plain CDR.
ENCAPSULATION = b'\x00\x01\x00\x00'
_HEAD = struct.Struct('<iII')  # sec, nanosec, frame_id length (with its NUL)
_IMU = struct.Struct('<37d')
_VECTOR3 = struct.Struct('<3d')
_POSE = struct.Struct('<7d')
_ZEROS = bytes(8)
#: Bytes of the Imu doubles.
IMU_DOUBLES_SIZE = _IMU.size
#: Where each Imu field starts among its 37 doubles.
ORIENTATION, ORIENTATION_COV, ANGULAR_VELOCITY, ANGULAR_VELOCITY_COV = 0, 4, 13, 16
LINEAR_ACCELERATION, LINEAR_ACCELERATION_COV = 25, 28
#: Start of each passed-on input covariance among the doubles, by field name.
COVARIANCE_AT = {'angular_velocity_covariance': ANGULAR_VELOCITY_COV,
                 'linear_acceleration_covariance': LINEAR_ACCELERATION_COV}


def _aligned(end: int) -> int:
    """Return the offset of the first double after a header ending at ``end`` (bytes)."""
    return 4 + ((end - 4 + 7) & ~7)


class ImuBytes:
    """
    One sensor_msgs/Imu read from its CDR bytes.

    ``t_ns`` the stamp, ns; ``f_flu`` and ``omega_flu`` (3,) tuples of the linear acceleration
    and the angular velocity; ``doubles`` the 37 doubles; ``prefix`` the canonical bytes up to
    the first double (encapsulation, header, zeroed padding), which ``imu/data`` and the
    Vector3Stamped outputs start with.
    """

    __slots__ = ('t_ns', 'f_flu', 'omega_flu', 'doubles', 'prefix')

    def __init__(self, t_ns: int, doubles: tuple, prefix: bytes):
        """Keep the decoded fields (see the class docstring)."""
        self.t_ns = t_ns
        self.doubles = doubles
        self.f_flu = doubles[LINEAR_ACCELERATION:LINEAR_ACCELERATION + 3]
        self.omega_flu = doubles[ANGULAR_VELOCITY:ANGULAR_VELOCITY + 3]
        self.prefix = prefix

    def covariances(self) -> dict:
        """Return {input covariance name: its 9 values} (the names of COVARIANCE_AT)."""
        d = self.doubles
        return {name: d[at:at + 9] for name, at in COVARIANCE_AT.items()}


def decode_imu(raw: bytes) -> ImuBytes | None:
    """
    Read a serialised sensor_msgs/Imu, or return None when rclpy's deserialiser must.

    :param raw: the CDR bytes of one message.
    :return: the fields, or None for a message this reader leaves alone (see the module
        docstring: not little-endian, a ``frame_id`` without its final NUL, with another NUL,
        not UTF-8 or too long, too short).
    """
    if len(raw) < 16 or raw[:2] != b'\x00\x01':
        return None
    sec, nanosec, length = _HEAD.unpack_from(raw, 4)
    end = 16 + length
    if length == 0 or end > len(raw) or raw[end - 1] != 0:
        return None
    name = raw[16:end - 1]
    if 0 in name:
        return None
    try:
        if len(name.decode()) > FRAME_ID_MAX:
            return None  # the outputs take it cut (EstimatorBoundary.read), counted
    except UnicodeDecodeError:
        return None
    start = _aligned(end)
    if start + IMU_DOUBLES_SIZE > len(raw):
        return None
    return ImuBytes(sec * NS_PER_S + nanosec, _IMU.unpack_from(raw, start),
                    raw[:end] + _ZEROS[:start - end])


def imu(msg: ImuBytes, orientation, orientation_covariance, replaced: dict,
        rate=None) -> bytes:
    """
    Return the CDR bytes of the input Imu with its orientation filled.

    :param msg: the decoded input.
    :param orientation: (4,) xyzw.
    :param orientation_covariance: (9,).
    :param replaced: {input covariance name: its 9 new values}.
    :param rate: (3,) the angular velocity to publish (the bias-corrected one), or None for
        the input's.
    :return: the bytes of ``imu/data``.
    """
    d = list(msg.doubles)
    d[ORIENTATION:ORIENTATION + 4] = orientation
    d[ORIENTATION_COV:ORIENTATION_COV + 9] = orientation_covariance
    for name, values in replaced.items():
        at = COVARIANCE_AT[name]
        d[at:at + 9] = values
    if rate is not None:
        d[ANGULAR_VELOCITY:ANGULAR_VELOCITY + 3] = rate
    return msg.prefix + _IMU.pack(*d)


def vector3_stamped(msg: ImuBytes, xyz) -> bytes:
    """
    Return the CDR bytes of a geometry_msgs/Vector3Stamped with the input's header.

    :param msg: the decoded input (its header is copied).
    :param xyz: the vector.
    :return: the bytes.
    """
    return msg.prefix + _VECTOR3.pack(*xyz)


def frame_header_tail(frame_id: str) -> bytes:
    """
    Return a header's ``frame_id`` as CDR bytes after the stamp, padded for the doubles after.

    :param frame_id: the frame id.
    :return: length, characters, NUL and the padding to the first double.
    """
    data = frame_id.encode() + b'\x00'
    end = 16 + len(data)
    return struct.pack('<I', len(data)) + data + _ZEROS[:_aligned(end) - end]


def pose_stamped(msg: ImuBytes, frame_tail: bytes, orientation) -> bytes:
    """
    Return the CDR bytes of a geometry_msgs/PoseStamped at the origin, with the input's stamp.

    :param msg: the decoded input (its stamp is copied).
    :param frame_tail: :func:`frame_header_tail` of the pose's frame id.
    :param orientation: (4,) xyzw.
    :return: the bytes.
    """
    return msg.prefix[:12] + frame_tail + _POSE.pack(0.0, 0.0, 0.0, *orientation)


def estimate_bytes(msg: ImuBytes, values: dict, frame_tails: dict) -> dict:
    """
    Encode the outputs of one estimate, as :func:`auv_attitude.ros.estimates.estimate_messages`.

    :param msg: the decoded input.
    :param values: :func:`auv_attitude.ros.estimates.estimate_values` of the estimate.
    :param frame_tails: a cache {frame id: :func:`frame_header_tail`}, filled as needed.
    :return: {relative topic: CDR bytes}, of the topics in ``values``.
    """
    out = {}
    for name, value in values.items():
        if name == IMU:
            out[name] = imu(msg, *value)
        elif name in (WEIGHTS, RPY, GYRO_BIAS):
            out[name] = vector3_stamped(msg, value)
        elif name == POSE:
            frame_id, orientation = value
            tail = frame_tails.get(frame_id)
            if tail is None:
                tail = frame_tails[frame_id] = frame_header_tail(frame_id)
            out[name] = pose_stamped(msg, tail, orientation)
        else:
            raise KeyError(f'no CDR encoder for the output {name!r}')
    return out
