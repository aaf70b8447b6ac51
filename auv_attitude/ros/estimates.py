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

What goes into each output is decided once, by :func:`estimate_values`: the messages here and
the CDR bytes of the node's ``low_cpu`` input mode (:mod:`auv_attitude.ros.cdr`) are both
written from its values.
"""

from __future__ import annotations

import math

from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import EstimatorNodeParams
from geometry_msgs.msg import PoseStamped, Vector3Stamped
import numpy as np
from sensor_msgs.msg import Imu

IMU = graph.ESTIMATE_IMU.name
WEIGHTS = graph.ESTIMATE_WEIGHTS.name
RPY = graph.ESTIMATE_RPY.name
POSE = graph.ESTIMATE_POSE.name
#: The input covariances that ``imu/data`` passes on (as unknown when one is not finite).
PASSED_COVARIANCES = ('angular_velocity_covariance', 'linear_acceleration_covariance')
#: REP 145: covariance unknown.
UNKNOWN_COVARIANCE = (-1.0,) + (0.0,) * 8


def orientation_covariance(res, node_params: EstimatorNodeParams) -> np.ndarray:
    """
    Return the ``orientation_covariance`` of an estimate (9,), row-major, rad^2.

    :param res: the :class:`auv_attitude.core.stream.StreamResult` of the sample.
    :param node_params: the node's parameters (reported standard deviations).
    :return: diagonal roll/pitch, yaw variances; ``[0] = -1`` while there is no estimate.
    """
    cov = np.zeros(9)
    if res.valid:
        cov[[0, 4, 8]] = [node_params.roll_pitch_stddev ** 2, node_params.roll_pitch_stddev ** 2,
                          node_params.yaw_stddev ** 2]
    else:
        cov[0] = -1.0
    return cov


def estimate_values(res, node_params: EstimatorNodeParams, topics, covariances) -> dict:
    """
    Return what goes into each output of one estimate, as plain values.

    :param res: the :class:`auv_attitude.core.stream.StreamResult` of the sample.
    :param node_params: the node's parameters (frames, reported standard deviations).
    :param topics: the relative topics to fill (a container of names).
    :param covariances: {name in :data:`PASSED_COVARIANCES`: the input's 9 values}.
    :return: {relative topic: values}, of the requested topics: ``imu/data``: (orientation
        xyzw, orientation_covariance (9,), {input covariance name: its replacement}, the
        covariances that are not finite replaced by :data:`UNKNOWN_COVARIANCE`);
        ``attitude/weights`` and ``attitude/rpy``: (x, y, z); ``attitude/pose``: (frame_id,
        orientation xyzw).  ``attitude/rpy`` and ``attitude/pose`` only when the estimate is
        valid.
    """
    out = {}
    if IMU in topics:
        replaced = {name: UNKNOWN_COVARIANCE for name in PASSED_COVARIANCES
                    if not all(map(math.isfinite, covariances[name]))}
        out[IMU] = (res.q_enu_flu, orientation_covariance(res, node_params), replaced)
    if WEIGHTS in topics:
        out[WEIGHTS] = (res.w_accel, res.w_gyro, float(res.maneuver))
    if res.valid and RPY in topics:
        out[RPY] = tuple(res.euler_enu)
    if res.valid and POSE in topics:
        out[POSE] = (node_params.world_frame_id, res.q_enu_flu)
    return out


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
    wanted = graph.ESTIMATOR_OUTPUT_NAMES if topics is None else topics
    values = estimate_values(res, node_params, wanted,
                             {name: getattr(msg, name) for name in PASSED_COVARIANCES})
    out = {}
    if IMU in values:
        q, cov, replaced = values[IMU]
        convert.set_quaternion(msg.orientation, q)
        msg.orientation_covariance = cov
        for name, unknown in replaced.items():
            setattr(msg, name, unknown)
        out[IMU] = msg
    for name in (WEIGHTS, RPY):
        if name in values:
            vec = out[name] = Vector3Stamped()
            vec.header = msg.header
            convert.set_vector3(vec.vector, values[name])
    if POSE in values:
        frame_id, q = values[POSE]
        pose = out[POSE] = PoseStamped()
        # The input's stamp verbatim: re-normalised through ns, a stamp with nanosec >= 1e9
        # near the end of the int32 seconds would not fit sec any more.
        pose.header.stamp = msg.header.stamp
        pose.header.frame_id = frame_id
        convert.set_quaternion(pose.pose.orientation, q)
    return out
