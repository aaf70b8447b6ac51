# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The names of the graph, defined once: every topic with its message type, and the end marker.

Topic names are relative where a namespace or a remap should move them (``imu/data_raw``,
``attitude/...``) and absolute where ROS fixes them (``/clock``, ``/diagnostics``).  Types
are the ``pkg/msg/Type`` names rosbag2 and the graph use; :meth:`Topic.msg_class` imports the
rclpy class only when a node asks for it, so this module imports no ROS package and the CLI,
the pipeline and the tests read it freely.

The end marker (:data:`END_MARKER`) is a std_msgs/Header sent once, transient local, by the
sources (``launch_sim``, ``bag_player``) after their last sample: ``stamp`` = the last
sample's stamp, ``frame_id`` = ``samples=<N>`` (:func:`finished_frame_id`), N the number of
messages published on each data topic, so a subscriber or recorder can tell whether it lost
any (:func:`finished_samples` reads it).
"""

from __future__ import annotations

import dataclasses
import importlib

from auv_attitude.core.params import ConfigError

IMU_TYPE = 'sensor_msgs/msg/Imu'
POSE_TYPE = 'geometry_msgs/msg/PoseStamped'
VECTOR_TYPE = 'geometry_msgs/msg/Vector3Stamped'
HEADER_TYPE = 'std_msgs/msg/Header'


@dataclasses.dataclass(frozen=True)
class Topic:
    """One topic of the graph: its name (relative or absolute) and its ``pkg/msg/Type``."""

    name: str
    msgtype: str

    def absolute(self, namespace: str = '') -> str:
        """
        Return the fully qualified name in a namespace (an absolute name stays as it is).

        :param namespace: e.g. ``'/weighted'`` or ``'weighted'``; '' for the root.
        :return: e.g. ``'/weighted/imu/data'``.
        """
        if self.name.startswith('/'):
            return self.name
        ns = namespace.strip('/')
        return f'/{ns}/{self.name}' if ns else f'/{self.name}'

    def entry(self, namespace: str = '') -> str:
        """Return ``'<absolute name>:<type>'``, the recorder's ``topics`` entry of the topic."""
        return f'{self.absolute(namespace)}:{self.msgtype}'

    def msg_class(self):
        """Return the rclpy message class of the topic (imported now)."""
        return message_class(self.msgtype)


#: Error-modelled IMU samples (FLU body, REP 145): launch_sim and bag_player publish it.
IMU_RAW = Topic('imu/data_raw', IMU_TYPE)
#: Magnetic field in tesla, the IMU's frame (FLU body, REP 145), beside IMU_RAW: the
#: estimator's heading input with ``use_mag``.
IMU_MAG = Topic('imu/mag', 'sensor_msgs/msg/MagneticField')
#: The same samples without sensor errors (launch_sim).
IMU_TRUE = Topic('imu/data_true', IMU_TYPE)
#: True attitude of the body (FLU) in the world (ENU), the IMU's stamps.
TRUTH_POSE = Topic('ground_truth/pose', POSE_TYPE)
#: Which samples a real recording scores (BROAD's ``movement`` mask, ``auv-attitude import``):
#: a std_msgs/Header at the first sample and at each change, ``stamp`` = that sample's stamp,
#: ``frame_id`` one of :data:`MOVEMENT_STATES`; the state holds until the next message.
TRUTH_MOVEMENT = Topic('ground_truth/movement', HEADER_TYPE)
#: ``frame_id`` of TRUTH_MOVEMENT: (not scored, scored).
MOVEMENT_STATES = ('rest', 'movement')
#: Simulation time, following the samples' stamps.
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock')
#: The sources' end marker (see the module docstring).
END_MARKER = Topic('launch_sim/finished', HEADER_TYPE)
#: The estimator's orientation as a transform (``publish_tf``).  Not among
#: ESTIMATOR_OUTPUTS: tf2_msgs is not one of the PyPI wheels, so the live node publishes it
#: only where a ROS install provides tf2_msgs; the offline replay writes it through rosbags.
TF = Topic('/tf', 'tf2_msgs/msg/TFMessage')
#: Health and counters of every node.
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray')

#: attitude_estimator's outputs (in the order it publishes them).
ESTIMATE_IMU = Topic('imu/data', IMU_TYPE)
ESTIMATE_WEIGHTS = Topic('attitude/weights', VECTOR_TYPE)
ESTIMATE_RPY = Topic('attitude/rpy', VECTOR_TYPE)
ESTIMATE_POSE = Topic('attitude/pose', POSE_TYPE)
#: The gyro bias the estimator removes (rad/s, the outputs' frame), by the methods that
#: estimate one (``improved``).
ESTIMATE_GYRO_BIAS = Topic('imu/gyro_bias', VECTOR_TYPE)
ESTIMATOR_OUTPUTS = (ESTIMATE_IMU, ESTIMATE_WEIGHTS, ESTIMATE_RPY, ESTIMATE_POSE,
                     ESTIMATE_GYRO_BIAS)
ESTIMATOR_OUTPUT_NAMES = frozenset(t.name for t in ESTIMATOR_OUTPUTS)
#: attitude_estimator's input.
ESTIMATOR_INPUT = IMU_RAW

#: launch_sim's data topics; bag_player publishes the same but imu/data_true.
SIM_DATA = (IMU_RAW, IMU_TRUE, TRUTH_POSE, CLOCK)
PLAYER_DATA = (IMU_RAW, TRUTH_POSE, CLOCK)

#: Key of the end marker's ``frame_id``.
_SAMPLES_KEY = 'samples'


def evaluation_rms(stream: str) -> Topic:
    """
    Return the evaluator's running-RMS topic of one estimate stream.

    :param stream: the stream name, e.g. ``'weighted'``.
    :return: ``evaluation/<stream>/rms`` (geometry_msgs/Vector3Stamped, relative).
    """
    return Topic(f'evaluation/{stream}/rms', VECTOR_TYPE)


def finished_frame_id(samples: int) -> str:
    """
    Return the ``frame_id`` of an end marker.

    :param samples: number of messages published on each data topic.
    :return: ``'samples=<N>'``.
    """
    return f'{_SAMPLES_KEY}={int(samples)}'


def finished_samples(msg) -> int | None:
    """
    Read the sample count of an end marker (std_msgs/Header).

    :param msg: the marker.
    :return: the number of messages published on each data topic, or None if the marker
        does not carry one.
    """
    key, _, value = str(msg.frame_id).partition('=')
    if key != _SAMPLES_KEY or not value.isdigit():
        return None
    return int(value)


def status_name(node: str, what: str) -> str:
    """
    Return the ``name`` of a node's DiagnosticStatus: the node's fully qualified name first.

    Several estimators run side by side in their own namespaces; the fully qualified name keeps
    their statuses apart for a diagnostics aggregator and for the pipeline's probe.

    :param node: fully qualified node name, e.g. ``'/weighted/attitude_estimator'``.
    :param what: what the status is about, e.g. ``'attitude estimator'``.
    :return: e.g. ``'/weighted/attitude_estimator: attitude estimator'``.
    """
    return f'{node}: {what}'


def status_node(name: str) -> str:
    """
    Return the node of a DiagnosticStatus named by :func:`status_name`.

    :param name: the status name.
    :return: the fully qualified node name ('' when the name does not start with one).
    """
    node, sep, _ = name.partition(': ')
    return node if sep and node.startswith('/') else ''


def message_class(msgtype: str):
    """
    Import the rclpy message class of a type name.

    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: the class.
    :raises ConfigError: when the name is malformed or the class cannot be imported.
    """
    parts = msgtype.split('/')
    if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
        raise ConfigError(f'message type {msgtype!r}: expected package/msg/Name')
    try:
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError) as err:
        raise ConfigError(f'message type {msgtype!r} cannot be imported: {err}') from err
