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
The output messages of one estimate: what ``attitude_estimator`` publishes for each sample.

The live node and the offline replay (:mod:`auv_attitude.replay`) build them here, so both
give the same messages for the same sample.  Topics and their content
(:data:`auv_attitude.ros.graph.ESTIMATOR_OUTPUTS`, with the input's stamp; "the outputs'
frame" is ``base_frame``, or the input's ``frame_id`` when that is ''):

* ``imu/data`` (sensor_msgs/Imu): the input message in the outputs' frame (rates,
  accelerations and their covariances turned by ``mount_rpy_deg``) with ``orientation``
  (that frame in ``world_frame``, xyzw) and ``orientation_covariance`` (rad^2, about the
  world axes: the estimator's own, or ``orientation_stddev``^2 on the diagonal; ``[0] = -1``
  while there is no estimate, REP 145's "not produced").  An input covariance that is not
  finite is passed on as all zeros, the Imu definition's "unknown", never as NaN;
* ``attitude/weights`` (geometry_msgs/Vector3Stamped): x = W_accel, y = W_gyro, z = maneuver
  state;
* ``attitude/rpy`` (geometry_msgs/Vector3Stamped): roll, pitch, yaw in rad of the published
  orientation (ZYX; REP 103 for ``world_frame`` enu);
* ``attitude/pose`` (geometry_msgs/PoseStamped): the orientation as a pose at the origin of
  ``fixed_frame``;
* ``imu/gyro_bias`` (geometry_msgs/Vector3Stamped): the gyro bias the estimator removes,
  rad/s in the outputs' frame, from the methods that estimate one (:data:`BIAS_METHODS`);
* ``/tf`` (:data:`auv_attitude.ros.graph.TF`, with ``publish_tf``): a
  geometry_msgs/TransformStamped ``fixed_frame`` -> the outputs' frame, which the node wraps
  in a tf2_msgs/TFMessage and the replay writes as one through rosbags.

``attitude/rpy``, ``attitude/pose``, ``imu/gyro_bias`` and ``/tf`` are built only when the
estimate is valid.
"""

from __future__ import annotations

import dataclasses

from auv_attitude.core import frames as fr
from auv_attitude.core.params import ConfigError
from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import FrameParams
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
#: The methods whose state holds a gyro-bias estimate (core/kernel.py's ``bias`` slot).
BIAS_METHODS = ('improved',)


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
    #: q_world_enu of ``world_frame``.
    q_world: np.ndarray
    #: Whether the method estimates a gyro bias (publishes ``imu/gyro_bias``).
    bias: bool

    @classmethod
    def of(cls, frames: FrameParams, method: str) -> 'OutputFrames':
        """
        Check the frame parameters and compute what the messages need.

        :param frames: the node's :class:`~auv_attitude.ros.node_params.FrameParams`.
        :param method: the estimator method.
        :raises ConfigError: a mount rotation without a ``base_frame`` to name the frame
            the outputs are then in.
        """
        mounted = any(v != 0.0 for v in frames.mount_rpy_deg)
        if mounted and not frames.base_frame:
            raise ConfigError('mount_rpy_deg is set but base_frame is empty: name the body '
                              'frame the outputs are turned into (e.g. base_frame:=base_link)')
        return cls(world_frame=frames.world_frame, fixed_frame=frames.fixed_frame,
                   base_frame=frames.base_frame, publish_tf=frames.publish_tf,
                   orientation_stddev=frames.orientation_stddev,
                   q_mount=fr.mount_quaternion(frames.mount_rpy_deg) if mounted else None,
                   q_world=fr.Q_WORLD_ENU[frames.world_frame], bias=method in BIAS_METHODS)


def body_sample(msg: Imu, out: OutputFrames) -> tuple[int, np.ndarray, np.ndarray]:
    """
    Read an input message and turn it into the outputs' frame, in place.

    With ``mount_rpy_deg`` the rates, the accelerations and their covariances are turned into
    the body frame (a rigid mount: the lever arm's centripetal and tangential accelerations
    are not modelled; the estimators treat them as disturbances) and ``frame_id`` becomes
    ``base_frame``; a covariance that is not finite becomes all zeros ("unknown").

    :param msg: the input sensor_msgs/Imu (modified in place).
    :param out: the node's :class:`OutputFrames`.
    :return: (t_ns, f_flu (3,) m/s^2, omega_flu (3,) rad/s) in the body frame, what the
        estimator takes.
    :raises ValueError, TypeError, AttributeError, OverflowError: an unreadable message.
    """
    t_ns, f, w = convert.imu_arrays(msg)
    if out.q_mount is not None:
        f, w = fr.quat_rotate(out.q_mount, f), fr.quat_rotate(out.q_mount, w)
        convert.set_vector3(msg.linear_acceleration, f)
        convert.set_vector3(msg.angular_velocity, w)
    if out.base_frame:
        msg.header.frame_id = out.base_frame
    for name in ('linear_acceleration_covariance', 'angular_velocity_covariance'):
        setattr(msg, name, _input_covariance(getattr(msg, name), out.q_mount))
    return t_ns, f, w


def _input_covariance(cov, q_mount) -> np.ndarray:
    """Return an input covariance in the outputs' frame; all zeros (unknown) when not finite."""
    cov = np.asarray(cov, dtype=float)
    if not np.all(np.isfinite(cov)):
        return np.zeros(9)  # the Imu definition: all zeros = covariance unknown
    if q_mount is None or cov[0] == -1.0:
        return cov
    return fr.rotate_covariance(q_mount, cov)


def estimate_messages(msg: Imu, res, out: OutputFrames, covariance=None,
                      topics=None) -> dict:
    """
    Build the output messages of one estimate (the node and the offline replay share this).

    :param msg: the input sensor_msgs/Imu, as :func:`body_sample` left it; it becomes
        ``imu/data`` (modified in place).
    :param res: the :class:`auv_attitude.core.stream.StreamResult` of the sample.
    :param out: the node's :class:`OutputFrames`.
    :param covariance: (9,) row-major orientation covariance of the estimate about the ENU
        axes (rad^2), used when ``orientation_stddev`` is 0.
    :param topics: the keys to build (a container of names of :data:`ALL_OUTPUTS`), or
        None for all.
    :return: {relative topic (or ``/tf``): message}, of the requested keys.
    """
    wanted = ALL_OUTPUTS if topics is None else topics
    q = fr.q_enu_flu_to_world(res.q_enu_flu, out.world_frame)
    if not res.valid:
        cov = np.zeros(9)
        cov[0] = -1.0  # REP 145: no orientation estimate
    elif out.orientation_stddev > 0.0:
        cov = np.zeros(9)
        cov[[0, 4, 8]] = out.orientation_stddev ** 2
    else:
        cov = np.asarray(covariance, dtype=float)
        if out.world_frame != 'enu':
            cov = fr.rotate_covariance(out.q_world, cov)
    convert.set_quaternion(msg.orientation, q)
    msg.orientation_covariance = cov
    result = {IMU: msg} if IMU in wanted else {}
    if WEIGHTS in wanted:
        weights = result[WEIGHTS] = Vector3Stamped()
        weights.header = msg.header
        convert.set_vector3(weights.vector, (res.w_accel, res.w_gyro, res.maneuver))
    if not res.valid:
        return result
    if RPY in wanted:
        rpy = result[RPY] = Vector3Stamped()
        rpy.header = msg.header
        convert.set_vector3(rpy.vector, res.euler_enu if out.world_frame == 'enu'
                            else fr.quat_to_euler(q))
    if POSE in wanted:
        pose = result[POSE] = PoseStamped()
        # The input's stamp verbatim: re-normalised through ns, a stamp with nanosec >= 1e9
        # near the end of the int32 seconds would not fit sec any more.
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = out.fixed_frame
        convert.set_quaternion(pose.pose.orientation, q)
    if out.bias and GYRO_BIAS in wanted:
        bias = result[GYRO_BIAS] = Vector3Stamped()
        bias.header = msg.header
        convert.set_vector3(bias.vector, res.gyro_bias_flu)
    if out.publish_tf and TF in wanted:
        tf = result[TF] = TransformStamped()
        tf.header.stamp = msg.header.stamp
        tf.header.frame_id = out.fixed_frame
        tf.child_frame_id = msg.header.frame_id
        convert.set_quaternion(tf.transform.rotation, q)
    return result
