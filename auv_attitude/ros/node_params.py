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
The parameters of every node, as the core's configuration dataclasses (no rclpy here).

Each field made with :func:`auv_attitude.core.params.param` becomes a ROS parameter through
:func:`auv_attitude.ros.declare.declare_dataclass`; the CLI validates a configuration with the
same classes before it starts any process, and ``config/*.yaml`` documents every one with its
default (``test/test_config_files.py`` checks that they agree).
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core.params import param
from auv_attitude.ros import graph

#: Longest frame id accepted (a frame id is a short name; a megabyte one is a mistake).
FRAME_ID_MAX = 256
#: ``attitude_estimator``'s ``node.input_mode`` values (:mod:`auv_attitude.ros.periodic`).
INPUT_MODES = ('low_latency', 'low_cpu')


@dataclasses.dataclass(frozen=True)
class InputParams:
    """The IMU input subscription's parameters (prefix ``node.``): estimator and relay."""

    reliability: str = param('best_effort', unit='', choices=('best_effort', 'reliable'),
                             description='QoS reliability of the imu/data_raw subscription: '
                                         'best_effort (sensor data) or reliable')
    depth: int = param(5, unit='messages', low=1, high=100000,
                       description='QoS depth of the imu/data_raw subscription')
    max_batch: int = param(
        100, unit='messages', low=1, high=100000,
        description='Most queued imu/data_raw messages handled in one executor wake-up '
                    '(1 = one message per wake-up, as a plain rclpy callback)')


@dataclasses.dataclass(frozen=True)
class EstimatorNodeParams(InputParams):
    """``attitude_estimator``'s own parameters (prefix ``node.``), after the input's."""

    world_frame_id: str = param('odom', unit='', max_length=FRAME_ID_MAX,
                                description='frame_id of attitude/pose (ENU)')
    roll_pitch_stddev: float = param(
        0.01, unit='rad', low=0.0, high=math.pi,
        description='Standard deviation reported for roll and pitch in orientation_covariance')
    yaw_stddev: float = param(
        1.0, unit='rad', low=0.0, high=10.0,
        description='Standard deviation reported for yaw (unobservable without a heading aid)')
    diagnostics_period: float = param(1.0, unit='s', low=0.05, high=60.0,
                                      description='Period of the /diagnostics messages')
    wait_for: tuple = param(
        (), unit='', items=str,
        description='Subscribe to imu/data_raw only once these outputs are matched, entries '
                    "'<topic>=<n>' (e.g. 'imu/data=2'), so no subscriber misses an estimate")
    wait_timeout: float = param(30.0, unit='s', low=0.0, high=3600.0,
                                description='Subscribe anyway after waiting this long')
    input_mode: str = param(
        'low_latency', unit='', choices=INPUT_MODES,
        description='low_latency: each imu/data_raw message is handled when it arrives; '
                    'low_cpu: a thread wakes every node.period and handles what is queued, '
                    'as CDR bytes (same outputs, a fraction of the CPU)')
    period: float = param(
        0.002, unit='s', low=0.0002, high=0.1,
        description='input_mode low_cpu: wake-up period; node.depth must hold the messages '
                    'of one period')


@dataclasses.dataclass(frozen=True)
class PacingParams:
    """Pacing and start-condition parameters shared by ``launch_sim`` and ``bag_player``."""

    real_time_factor: float = param(
        1.0, unit='', low=0.0, high=1000.0,
        description='Stamp seconds per wall second; 0 publishes as fast as possible '
                    'without losing messages to subscribers that keep up')
    wait_for_subscribers: int = param(
        0, unit='', low=0, high=100,
        description='Wait until this many subscribers match imu/data_raw before starting')
    wait_for: tuple = param(
        (), unit='', items=str,
        description="More start conditions, entries '<topic>=<n>': wait until that data "
                    'topic has n subscribers too')
    wait_timeout: float = param(30.0, unit='s', low=0.0, high=3600.0,
                                description='Give up waiting for subscribers after this long')
    block_size: int = param(100, unit='samples', low=1, high=100000,
                            description='As-fast-as-possible mode: samples per timer tick')


@dataclasses.dataclass(frozen=True)
class LaunchSimParams:
    """Node-level parameters of ``launch_sim`` (the model's are under vehicle., imu., ...)."""

    rate_hz: float = param(100.0, unit='Hz', low=1.0, high=2000.0,
                           description='IMU sample rate; the dynamics step must divide 1/rate_hz')
    seed: int = param(0, unit='', low=0, high=2**31 - 1,
                      description='Seed of the sensor-error and dispersion draws')
    sensor_errors: bool = param(True, unit='', description='Apply the IMU error model')
    disperse: bool = param(False, unit='', description='Draw the launch dispersions')
    frame_id: str = param('imu_link', unit='', max_length=FRAME_ID_MAX,
                          description='frame_id of the IMU messages')
    world_frame_id: str = param('odom', unit='', max_length=FRAME_ID_MAX,
                                description='ENU world frame of the truth')


@dataclasses.dataclass(frozen=True)
class BagPlayerParams:
    """Parameters of ``bag_player``."""

    bag: str = param('', unit='', description='Path of the bag to play (directory or file)')
    imu_topic: str = param(graph.IMU_RAW.absolute(), unit='',
                           description='sensor_msgs/Imu topic of the bag to publish')
    truth_topic: str = param(graph.TRUTH_POSE.absolute(), unit='',
                             description='geometry_msgs/PoseStamped truth to publish too '
                                         '(empty or absent from the bag: none)')
    publish_clock: bool = param(True, unit='', description='Publish /clock from the stamps')
    allow_incomplete: bool = param(False, unit='',
                                   description='Play a bag marked incomplete (a killed run)')


#: The storages :class:`auv_attitude.bags.BagWriter` writes (``bags.STORAGES``, which
#: test_bag_recorder_node checks): written out so that the nodes that do not record never
#: import rosbags (about 0.3 s of every node's start-up).
STORAGES = ('mcap', 'sqlite3')


@dataclasses.dataclass(frozen=True)
class RecorderParams:
    """Parameters of ``bag_recorder`` (topic names relative to the node's namespace)."""

    output: str = param('', unit='',
                        description='Bag directory to write (required; written as '
                                    '<output>.partial until closed)')
    overwrite: bool = param(False, unit='',
                            description='Replace an existing bag at output (else refused)')
    storage: str = param('mcap', unit='', choices=STORAGES,
                         description='rosbag2 storage: mcap (the Jazzy default) or sqlite3')
    topics: tuple = param(tuple(f'{t.name}:{t.msgtype}' for t in graph.SIM_DATA + (
                              graph.END_MARKER,)), unit='', items=str,
                          description="Topics to record: 'name:pkg/msg/Type' (subscribed at "
                                      "start) or 'name' (type discovered from the graph)")
    all_topics: bool = param(False, unit='',
                             description='Also record every topic discovered in the graph '
                                         '(like ros2 bag record -a)')
    discovery_period: float = param(0.5, unit='s', low=0.05, high=60.0,
                                    description='Period of the graph polls for topics to '
                                                'discover and publishers to check')
    marker_topic: str = param(graph.END_MARKER.name, unit='',
                              description='End marker (std_msgs/Header, frame_id samples=N); '
                                          'empty: no marker needed for a complete bag')
    expected_from_marker: tuple = param(tuple(t.name for t in graph.SIM_DATA[:3]),
                                        unit='', items=str,
                                        description='Topics that must hold the N messages the '
                                                    'end marker announces')
    latched_topics: tuple = param((graph.END_MARKER.name,), unit='', items=str,
                                  description='Topics subscribed transient local (latched)')
    diagnostics_period: float = param(1.0, unit='s', low=0.05, high=60.0,
                                      description='Period of the /diagnostics messages')
    flush_period: float = param(0.5, unit='s', low=0.01, high=60.0,
                                description='Longest time written messages stay in memory; '
                                            'what a SIGKILL can lose')


@dataclasses.dataclass(frozen=True)
class EvaluatorParams:
    """Parameters of ``attitude_evaluator``."""

    estimate_topics: tuple = param((graph.ESTIMATE_IMU.name,), unit='', items=str,
                                   description='Estimate topics, one stream each')
    names: tuple = param((), unit='', items=str,
                         description='Stream names, one per estimate topic (default: derived '
                                     'from the topic, /weighted/imu/data -> weighted)')
    estimate_type: str = param('imu', unit='', choices=('imu', 'pose'),
                               description='Message type of the estimate topics: imu '
                                           '(sensor_msgs/Imu) or pose (geometry_msgs/PoseStamped)')
    truth_topic: str = param(graph.TRUTH_POSE.name, unit='',
                             description='Ground-truth topic (geometry_msgs/PoseStamped, ENU/FLU)')
    finished_topic: str = param(graph.END_MARKER.name, unit='',
                                description='End-of-run marker (std_msgs/Header, frame_id '
                                            'samples=N)')
    match_tolerance: float = param(
        0.0, unit='s', low=0.0, high=1.0,
        description='Largest distance of the two truth samples around an estimate stamp for '
                    'interpolating the truth; 0 = exact stamps only')
    time_origin: str = param('first_truth', unit='', choices=('first_truth', 'zero'),
                             description='Origin of the report times and phases: the first '
                                         'ground-truth stamp or stamp 0')
    report_dir: str = param('', unit='',
                            description="Folder of the report files; '' = log the table only")
    overwrite: bool = param(False, unit='',
                            description='Replace a report.json already in report_dir')
    plots: bool = param(True, unit='', description='Write the PNG plots with the report')
    rms_period: float = param(1.0, unit='s', low=0.01, high=60.0,
                              description='Period of the running RMS and /diagnostics')
    drain_timeout: float = param(
        2.0, unit='s', low=0.0, high=600.0,
        description='After the end marker, write the report when nothing new arrived for '
                    'this long even if messages are missing')
    exit_after_report: bool = param(False, unit='',
                                    description='End the process once the report is written')
