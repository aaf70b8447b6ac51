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
(:data:`auv_attitude.ros.graph.ESTIMATOR_OUTPUTS`, with the input's stamp):

* ``imu/data`` (sensor_msgs/Imu): the input message with ``orientation`` (body FLU in the
  world ENU, xyzw) and ``orientation_covariance`` filled (diagonal, rad^2; ``[0] = -1`` while
  there is no estimate); an input covariance that is not finite is passed on as unknown;
* ``attitude/weights`` (geometry_msgs/Vector3Stamped): x = W_accel, y = W_gyro, z = maneuver
  state;
* ``attitude/rpy`` (geometry_msgs/Vector3Stamped): roll, pitch, yaw in rad, REP 103;
* ``attitude/pose`` (geometry_msgs/PoseStamped): the orientation as a pose at the origin.
"""

from __future__ import annotations

from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import EstimatorNodeParams
from geometry_msgs.msg import PoseStamped, Vector3Stamped
import numpy as np
from sensor_msgs.msg import Imu

IMU = graph.ESTIMATE_IMU.name
WEIGHTS = graph.ESTIMATE_WEIGHTS.name
RPY = graph.ESTIMATE_RPY.name
POSE = graph.ESTIMATE_POSE.name


def estimate_messages(msg: Imu, res, node_params: EstimatorNodeParams, topics=None) -> dict:
    """
    Build the output messages of one estimate (the node and the offline replay share this).

    :param msg: the input sensor_msgs/Imu; it becomes ``imu/data`` (modified in place).
    :param res: the :class:`auv_attitude.core.stream.StreamResult` of the sample.
    :param node_params: the node's
        :class:`~auv_attitude.ros.node_params.EstimatorNodeParams` (frames, reported standard
        deviations).
    :param topics: the relative topics to build (a container of names), or None for all.
    :return: {relative topic: message}, of the requested topics; ``attitude/rpy`` and
        ``attitude/pose`` only when the estimate is valid.
    """
    cov = np.zeros(9)
    if res.valid:
        cov[[0, 4, 8]] = [node_params.roll_pitch_stddev ** 2, node_params.roll_pitch_stddev ** 2,
                          node_params.yaw_stddev ** 2]
    else:
        cov[0] = -1.0
    convert.set_quaternion(msg.orientation, res.q_enu_flu)
    msg.orientation_covariance = cov
    for name in ('linear_acceleration_covariance', 'angular_velocity_covariance'):
        if not np.all(np.isfinite(getattr(msg, name))):
            unknown = np.zeros(9)
            unknown[0] = -1.0  # REP 145: covariance unknown (the input's was not finite)
            setattr(msg, name, unknown)
    wanted = graph.ESTIMATOR_OUTPUT_NAMES if topics is None else topics
    out = {IMU: msg} if IMU in wanted else {}
    if WEIGHTS in wanted:
        weights = out[WEIGHTS] = Vector3Stamped()
        weights.header = msg.header
        convert.set_vector3(weights.vector, (res.w_accel, res.w_gyro, res.maneuver))
    if res.valid and RPY in wanted:
        rpy = out[RPY] = Vector3Stamped()
        rpy.header = msg.header
        convert.set_vector3(rpy.vector, res.euler_enu)
    if res.valid and POSE in wanted:
        pose = out[POSE] = PoseStamped()
        # The input's stamp verbatim: re-normalised through ns, a stamp with nanosec >= 1e9
        # near the end of the int32 seconds would not fit sec any more.
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = node_params.world_frame_id
        convert.set_quaternion(pose.pose.orientation, res.q_enu_flu)
    return out
