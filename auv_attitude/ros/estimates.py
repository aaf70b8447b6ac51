# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The output messages of one estimate: what ``attitude_estimator`` publishes for each sample.

The live node and the offline replay (:mod:`auv_attitude.apps.replay`) build them here, so both
give the same messages for the same sample.  Topics and their content
(:data:`auv_attitude.ros.graph.ESTIMATOR_OUTPUTS`, with the input's stamp; "the outputs'
frame" is ``base_frame``, or the input's ``frame_id`` when that is ''):

* ``imu/data`` (sensor_msgs/Imu): the input message in the outputs' frame (rates,
  accelerations and their covariances turned by ``mount_rpy_deg``) with ``orientation``
  (that frame in ``world_frame``, xyzw) and ``orientation_covariance`` (rad^2, about the
  world axes: the estimator's own, or ``orientation_stddev``^2 on the diagonal; ``[0] = -1``
  while there is no estimate, REP 145's "not produced").  An input covariance that is not
  finite is passed on as all zeros, the Imu definition's "unknown", never as NaN.  With
  ``publish_corrected_rate`` (the default) and a method that estimates a gyro bias,
  ``angular_velocity`` is the input's rate less that bias (as imu_complementary_filter
  publishes it); otherwise the input's rate;
* ``attitude/weights`` (geometry_msgs/Vector3Stamped): x = W_accel, y = W_gyro, z = maneuver
  state;
* ``attitude/rpy`` (geometry_msgs/Vector3Stamped): roll, pitch, yaw in rad of the published
  orientation (ZYX; REP 103 for ``world_frame`` enu);
* ``attitude/pose`` (geometry_msgs/PoseStamped): the orientation as a pose at the origin of
  ``fixed_frame``;
* ``imu/gyro_bias`` (geometry_msgs/Vector3Stamped): the gyro bias the estimator removes,
  rad/s in the outputs' frame, from the methods that estimate one (their declaration names
  a bias slot);
* ``/tf`` (:data:`auv_attitude.ros.graph.TF`, with ``publish_tf``): a
  geometry_msgs/TransformStamped ``fixed_frame`` -> the IMU's frame (the input's
  ``frame_id``, as imu_filter_madgwick publishes it, whatever ``base_frame`` is), the
  orientation of that frame (with a mount, the body's turned by ``mount_rpy_deg``); with
  ``reverse_tf`` the inverse, the IMU's frame -> ``fixed_frame``.  The node wraps it in a
  tf2_msgs/TFMessage and the replay writes one through rosbags.  A sample whose frame cannot
  be a child of ``fixed_frame`` (:func:`auv_attitude.ros.frame_ids.tf_problem`) gets none.

``attitude/rpy``, ``attitude/pose``, ``imu/gyro_bias`` and ``/tf`` are built only when the
estimate is valid.

What goes into each output is decided once, by :func:`estimate_values`: the messages here and
the CDR bytes of the node's ``low_cpu`` input mode (:mod:`auv_attitude.ros.cdr`) are both
written from its values.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core import frames as fr
from auv_attitude.core.estimation.estimators import BIAS_METHODS
from auv_attitude.core.params import ConfigError
from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import check_frames, FrameParams
from geometry_msgs.msg import PoseStamped, TransformStamped, Vector3Stamped
import numpy as np
from sensor_msgs.msg import Imu

IMU = graph.ESTIMATE_IMU.name
WEIGHTS = graph.ESTIMATE_WEIGHTS.name
RPY = graph.ESTIMATE_RPY.name
POSE = graph.ESTIMATE_POSE.name
GYRO_BIAS = graph.ESTIMATE_GYRO_BIAS.name
TF = graph.TF.name
#: Every key :func:`estimate_messages` may return.
ALL_OUTPUTS = graph.ESTIMATOR_OUTPUT_NAMES | {TF}
#: The input covariances that ``imu/data`` passes on (as unknown when one is not finite).
PASSED_COVARIANCES = ('angular_velocity_covariance', 'linear_acceleration_covariance')
#: The Imu definition's "covariance unknown": all zeros.
UNKNOWN_COVARIANCE = (0.0,) * 9


@dataclasses.dataclass(frozen=True)
class OutputFrames:
    """What :func:`estimate_messages` needs of the node's frame parameters, computed once."""

    world_frame: str
    fixed_frame: str
    base_frame: str
    publish_tf: bool
    orientation_stddev: float
    #: q_body_imu of ``mount_rpy_deg``, or None for an IMU aligned with the body.
    q_mount: np.ndarray | None
    #: Whether the method estimates a gyro bias (publishes ``imu/gyro_bias``).
    bias: bool
    #: ``/tf`` from the IMU's frame to ``fixed_frame`` (imu_tools' ``reverse_tf``).
    reverse_tf: bool = False
    #: ``imu/data`` carries the bias-corrected rate (``publish_corrected_rate`` and ``bias``).
    corrected_rate: bool = False

    @classmethod
    def of(cls, frames: FrameParams, method: str) -> 'OutputFrames':
        """
        Check the frame parameters and compute what the messages need.

        :param frames: the node's :class:`~auv_attitude.ros.node_params.FrameParams`.
        :param method: the estimator method.
        :raises ConfigError: a mount rotation without a ``base_frame`` to name the frame
            the outputs are then in; a frame id that cannot name a TF frame
            (:func:`auv_attitude.ros.node_params.check_frames`).
        """
        check_frames(frames)
        mounted = any(v != 0.0 for v in frames.mount_rpy_deg)
        if mounted and not frames.base_frame:
            raise ConfigError('mount_rpy_deg is set but base_frame is empty: name the body '
                              'frame the outputs are turned into (e.g. base_frame:=base_link)')
        bias = method in BIAS_METHODS
        return cls(world_frame=frames.world_frame, fixed_frame=frames.fixed_frame,
                   base_frame=frames.base_frame, publish_tf=frames.publish_tf,
                   orientation_stddev=frames.orientation_stddev,
                   q_mount=fr.mount_quaternion(frames.mount_rpy_deg) if mounted else None,
                   bias=bias, reverse_tf=frames.reverse_tf,
                   corrected_rate=bias and frames.publish_corrected_rate)


def orientation_covariance(res, out: OutputFrames, covariance) -> np.ndarray:
    """
    Return the ``orientation_covariance`` of an estimate (9,), row-major, rad^2.

    :param res: the :class:`auv_attitude.core.estimation.stream.StreamResult` of the sample.
    :param out: the node's :class:`OutputFrames`.
    :param covariance: (9,) the estimator's covariance about the ``world_frame`` axes (used
        when ``orientation_stddev`` is 0).
    :return: about the ``world_frame`` axes; ``[0] = -1`` while there is no estimate.
    """
    if not res.valid:
        cov = np.zeros(9)
        cov[0] = -1.0  # REP 145: no orientation estimate
    elif out.orientation_stddev > 0.0:
        cov = np.zeros(9)
        cov[[0, 4, 8]] = out.orientation_stddev ** 2
    else:
        cov = np.asarray(covariance, dtype=float)
    return cov


def _passed_covariances(covariances: dict, q_mount) -> dict:
    """Return the input covariances to replace: unknown when not finite, turned by a mount."""
    replaced = {}
    for name in PASSED_COVARIANCES:
        cov = covariances[name]
        if not all(map(math.isfinite, cov)):
            replaced[name] = UNKNOWN_COVARIANCE
        elif q_mount is not None and cov[0] != -1.0:
            replaced[name] = tuple(fr.rotate_covariance(q_mount, cov))
    return replaced


def corrected_rate(rate, res) -> tuple:
    """
    Return a rate less the estimator's gyro bias (``imu/data``'s ``publish_corrected_rate``).

    :param rate: (3,) the input's angular velocity in the outputs' frame, rad/s.
    :param res: the sample's StreamResult (``gyro_bias_flu`` in the same frame).
    :return: (x, y, z) rad/s.
    """
    b = res.gyro_bias_flu
    return (float(rate[0]) - float(b[0]), float(rate[1]) - float(b[1]),
            float(rate[2]) - float(b[2]))


def tf_rotation(q, out: OutputFrames):
    """
    Return the orientation ``/tf`` carries: the IMU frame's, or its inverse (``reverse_tf``).

    :param q: (4,) xyzw the outputs' (body) frame in ``world_frame``.
    :param out: the node's :class:`OutputFrames` (a mount turns the body into the IMU frame).
    :return: (4,) xyzw.
    """
    if out.q_mount is not None:
        q = fr.quat_multiply(np.asarray(q, dtype=float), out.q_mount)
    return fr.quat_conjugate(np.asarray(q, dtype=float)) if out.reverse_tf else q


def estimate_values(res, out: OutputFrames, covariance, topics, covariances,
                    tf_child: str | None, rate=None) -> dict:
    """
    Return what goes into each output of one estimate, as plain values.

    :param res: the :class:`auv_attitude.core.estimation.stream.StreamResult` of the sample.
    :param out: the node's :class:`OutputFrames`.
    :param covariance: (9,) the estimator's orientation covariance (``world_frame`` axes), or
        None when not valid.
    :param topics: the keys to fill (a container of names of :data:`ALL_OUTPUTS`).
    :param covariances: {name in :data:`PASSED_COVARIANCES`: the input's 9 values}.
    :param tf_child: the IMU's frame (the input's ``frame_id``), the other end of ``/tf``
        from ``fixed_frame``; None: no ``/tf`` for this sample (a frame tf2 would refuse).
    :param rate: (3,) the input's angular velocity in the outputs' frame, rad/s (needed with
        ``out.corrected_rate``).
    :return: {key: values}, of the requested keys: ``imu/data``: (orientation xyzw,
        orientation_covariance (9,), {input covariance name: its replacement}, the corrected
        angular velocity (x, y, z) or None to keep the input's);
        ``attitude/weights``, ``attitude/rpy`` and ``imu/gyro_bias``: (x, y, z);
        ``attitude/pose``: (frame_id, orientation xyzw); ``/tf``: (parent, child,
        orientation xyzw).  All but ``imu/data`` and ``attitude/weights`` only when the
        estimate is valid.
    """
    q = res.q_world_flu
    values = {}
    if IMU in topics:
        values[IMU] = (q, orientation_covariance(res, out, covariance),
                       _passed_covariances(covariances, out.q_mount),
                       corrected_rate(rate, res) if out.corrected_rate else None)
    if WEIGHTS in topics:
        values[WEIGHTS] = (res.w_accel, res.w_gyro, float(res.maneuver))
    if not res.valid:
        return values
    if RPY in topics:
        values[RPY] = tuple(res.euler_world)
    if POSE in topics:
        values[POSE] = (out.fixed_frame, q)
    if out.bias and GYRO_BIAS in topics:
        values[GYRO_BIAS] = tuple(res.gyro_bias_flu)
    if out.publish_tf and TF in topics and tf_child is not None:
        ends = ((tf_child, out.fixed_frame) if out.reverse_tf else
                (out.fixed_frame, tf_child))
        values[TF] = (*ends, tf_rotation(q, out))
    return values


def estimate_messages(msg: Imu, res, out: OutputFrames, covariance=None,
                      topics=None, tf_child: str | None = None) -> dict:
    """
    Build the output messages of one estimate (the node and the offline replay share this).

    :param msg: the input sensor_msgs/Imu, as
        :meth:`auv_attitude.ros.boundary.EstimatorBoundary.read` left it; it becomes
        ``imu/data`` (modified in place).
    :param res: the :class:`auv_attitude.core.estimation.stream.StreamResult` of the sample.
    :param out: the node's :class:`OutputFrames`.
    :param covariance: (9,) row-major orientation covariance of the estimate about the
        ``world_frame`` axes (rad^2), used when ``orientation_stddev`` is 0.
    :param topics: the keys to build (a container of names of :data:`ALL_OUTPUTS`), or
        None for all.
    :param tf_child: the IMU's frame for ``/tf`` (see :func:`estimate_values`; None: no
        ``/tf``).
    :return: {relative topic (or ``/tf``): message}, of the requested keys.
    """
    wanted = ALL_OUTPUTS if topics is None else topics
    w = msg.angular_velocity
    values = estimate_values(res, out, covariance, wanted,
                             {name: getattr(msg, name) for name in PASSED_COVARIANCES},
                             tf_child, (w.x, w.y, w.z))
    result = {}
    if IMU in values:
        q, cov, replaced, rate = values[IMU]
        convert.set_quaternion(msg.orientation, q)
        msg.orientation_covariance = cov
        for name, value in replaced.items():
            setattr(msg, name, value)
        if rate is not None:
            convert.set_vector3(msg.angular_velocity, rate)
        result[IMU] = msg
    for name in (WEIGHTS, RPY, GYRO_BIAS):
        if name in values:
            vec = result[name] = Vector3Stamped()
            vec.header = msg.header
            convert.set_vector3(vec.vector, values[name])
    if POSE in values:
        frame_id, q = values[POSE]
        pose = result[POSE] = PoseStamped()
        # The input's stamp verbatim: re-normalised through ns, a stamp with nanosec >= 1e9
        # near the end of the int32 seconds would not fit sec any more.
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = frame_id
        convert.set_quaternion(pose.pose.orientation, q)
    if TF in values:
        result[TF] = transform(msg.header.stamp, *values[TF])
    return result


def transform(stamp, parent: str, child: str, q) -> TransformStamped:
    """
    Return the ``/tf`` transform of an estimate: a rotation, no translation.

    :param stamp: builtin_interfaces/Time of the estimate.
    :param parent: ``fixed_frame`` (the IMU's frame with ``reverse_tf``).
    :param child: the IMU's frame (``fixed_frame`` with ``reverse_tf``).
    :param q: (4,) xyzw rotation of the child in the parent.
    """
    tf = TransformStamped()
    tf.header.stamp = stamp
    tf.header.frame_id = parent
    tf.child_frame_id = child
    convert.set_quaternion(tf.transform.rotation, q)
    return tf
