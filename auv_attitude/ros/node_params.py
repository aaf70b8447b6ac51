# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The parameters of every node, as the core's configuration dataclasses (no rclpy here).

Each field made with :func:`auv_attitude.core.params.param` becomes a ROS parameter through
:func:`auv_attitude.ros.declare.declare_dataclass`; the CLI validates a configuration with the
same classes before it starts any process, and ``config/*.yaml`` documents every one with its
default (``test/test_config_files.py`` checks that they agree).
"""

from __future__ import annotations

import dataclasses

from auv_attitude.core.params import ConfigError, from_mapping, param, shown
from auv_attitude.ros import graph
from auv_attitude.ros.frame_ids import check_distinct, check_frame_id, FRAME_ID_MAX

#: ``attitude_estimator``'s defaults where they differ from the core's
#: (:class:`~auv_attitude.core.estimation.estimators.EstimatorParams`): a robot is rarely level
#: at power-on, so the node starts from the first stable accelerometer window, as imu_tools
#: does; the core (Monte Carlo, sweeps, tuning) keeps the paper's launcher start.
ESTIMATOR_NODE_DEFAULTS = {'init_mode': 'accel_window'}
#: The start of a simulated launch: the tube attitude at power-on is known.  Every tool that
#: feeds the estimator a launch puts it over the parameter file's (``run``, the
#: ``sim_graph`` launch files, ``montecarlo``, ``sweep``, ``bench``, ``replay`` of a bag that
#: launch_sim made).
LAUNCH_START = {'init_mode': 'launcher'}
#: ``attitude_estimator``'s ``node.input_mode`` values (:mod:`auv_attitude.ros.periodic`).
INPUT_MODES = ('low_latency', 'low_cpu')


@dataclasses.dataclass(frozen=True)
class InputParams:
    """The IMU input subscription's parameters (prefix ``node.``): estimator and relay."""

    reliability: str = param('best_effort', unit='', choices=('best_effort', 'reliable'),
                             description='QoS reliability of the imu/data_raw subscription: '
                                         'best_effort (sensor data) or reliable')
    depth: int = param(100, unit='messages', low=1, high=100000,
                       description='QoS depth of the imu/data_raw subscription (100: 1 s at '
                                   '100 Hz; a best-effort reader drops what its history cannot '
                                   'hold while the node is held up)')
    max_batch: int = param(
        100, unit='messages', low=1, high=100000,
        description='Most queued imu/data_raw messages handled in one executor wake-up '
                    '(1 = one message per wake-up, as a plain rclpy callback)')


@dataclasses.dataclass(frozen=True)
class EstimatorNodeParams(InputParams):
    """``attitude_estimator``'s own parameters (prefix ``node.``), after the input's."""

    diagnostics_period: float = param(1.0, unit='s', low=0.05, high=60.0,
                                      description='Period of the /diagnostics messages')
    rate_tolerance: float = param(
        0.1, unit='', low=0.0, high=10.0,
        description='Input rate check of /diagnostics: WARN when the rate of imu/data_raw '
                    'over a diagnostics period is outside expected_rate * (1 +- this); '
                    '0 = no rate check (diagnostic_updater FrequencyStatus tolerance)')
    min_stamp_delay: float = param(
        -1.0, unit='s', low=-3600.0, high=0.0,
        description='Stamp check of /diagnostics: ERROR when a sample is stamped more than '
                    '-min_stamp_delay in the future of the node clock')
    max_stamp_delay: float = param(
        0.5, unit='s', low=0.0, high=3600.0,
        description='Stamp check of /diagnostics: ERROR when a sample arrives more than this '
                    'after its stamp (node clock, use_sim_time honoured); 0 = no stamp check')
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


#: ``world_frame`` values (see :data:`auv_attitude.core.frames.Q_WORLD_ENU`).
WORLD_FRAMES = ('enu', 'ned', 'nwu')


@dataclasses.dataclass(frozen=True)
class FrameParams:
    """
    ``attitude_estimator``'s frames and outputs, under imu_tools' names (no prefix).

    ``world_frame``, ``fixed_frame``, ``publish_tf``, ``reverse_tf``, ``constant_dt`` and
    ``orientation_stddev`` mean what they mean to imu_filter_madgwick and
    imu_complementary_filter (``/tf`` is ``fixed_frame`` -> the IMU messages' ``frame_id``,
    or its inverse); ``publish_corrected_rate`` is what imu_complementary_filter does with
    its bias estimate; ``base_frame``, ``mount_rpy_deg`` and ``start_yaw`` are this package's
    (the README's robot-stack section has the table and the TF tree).
    """

    world_frame: str = param('enu', unit='', choices=WORLD_FRAMES,
                             description='World frame of the published orientation: enu '
                                         '(REP 103), ned or nwu')
    fixed_frame: str = param('odom', unit='', max_length=FRAME_ID_MAX,
                             description='Parent frame of /tf and frame_id of attitude/pose')
    base_frame: str = param('', unit='', max_length=FRAME_ID_MAX,
                            description='Body frame of the outputs (imu/data, attitude/*, '
                                        "imu/gyro_bias) with mount_rpy_deg; '' = the input's "
                                        'frame_id, no mount (never the /tf child: that is '
                                        "the IMU's frame)")
    publish_tf: bool = param(True, unit='',
                             description="Publish the IMU frame's orientation on /tf, "
                                         "fixed_frame -> the input's frame_id (offline "
                                         'replay writes it into its bag)')
    reverse_tf: bool = param(False, unit='',
                             description="Publish /tf the other way round: the input's "
                                         'frame_id -> fixed_frame (for an IMU frame that '
                                         "already has a parent, imu_tools' reverse_tf)")
    constant_dt: float = param(0.0, unit='s', low=0.0, high=1.0,
                               description='Integrate every sample over this interval '
                                           'instead of the stamps difference; 0 = stamps')
    orientation_stddev: float = param(
        0.0, unit='rad', low=0.0, high=10.0,
        description='Report this fixed standard deviation on every axis of '
                    "orientation_covariance; 0 = from the estimator's state")
    publish_corrected_rate: bool = param(
        True, unit='',
        description="imu/data's angular_velocity with the estimated gyro bias removed, from "
                    'the methods that estimate one (improved; as imu_complementary_filter); '
                    'the others, and false, pass the raw rate on')
    mount_rpy_deg: tuple = param((0.0, 0.0, 0.0), unit='deg', low=-180.0, high=180.0,
                                 description='Roll, pitch, yaw of the IMU frame in the body '
                                             '(base_frame) frame; the inputs are turned into '
                                             'the body frame before the estimator')
    start_yaw: str = param('auto', unit='', choices=('auto', 'zero', 'init_yaw_deg'),
                           description='Yaw at start: zero (0 in world_frame, as imu_tools), '
                                       'init_yaw_deg (the heading from north given there), '
                                       'auto (init_yaw_deg from a launcher, zero from '
                                       'accel_window)')


def check_frames(frames: FrameParams) -> None:
    """
    Refuse frame ids that cannot name TF frames, and a base frame that is its own parent.

    :param frames: the estimator's frame parameters.
    :raises ConfigError: naming the parameter (:mod:`auv_attitude.ros.frame_ids`).
    """
    check_frame_id('fixed_frame', frames.fixed_frame)
    check_frame_id('base_frame', frames.base_frame, required=False)
    if frames.base_frame:
        check_distinct(('fixed_frame', frames.fixed_frame), ('base_frame', frames.base_frame))


@dataclasses.dataclass(frozen=True)
class ImuToolsParams:
    """
    imu_tools' switches that ask for what ``attitude_estimator`` does, at that value only.

    Declared (read-only) so that an imu_filter_madgwick or imu_complementary_filter parameter
    file that sets them to what this node does is taken as it is; another value is refused at
    start with the reason (:data:`IMU_TOOLS_REFUSED`, :func:`check_imu_tools`).  The default
    is the only value accepted.  ``do_bias_estimation`` follows the method
    (:func:`check_imu_tools`); the gains (``gain``, ``zeta``, ``gain_acc``, ...) are refused
    whatever their value (:data:`IMU_TOOLS_ONLY`).
    """

    stateless: bool = param(False, unit='',
                            description="imu_filter_madgwick's accelerometer-only output; only "
                                        'false: every method keeps a state')
    remove_gravity_vector: bool = param(
        False, unit='', description="imu_filter_madgwick's gravity removal; only false: "
                                    'imu/data keeps the specific force')
    publish_debug_topics: bool = param(
        False, unit='', description="imu_tools' imu/rpy/* topics; only false: attitude/rpy "
                                    'and attitude/weights are the outputs here')
    yaw_offset: float = param(0.0, unit='rad',
                              description="imu_filter_madgwick's yaw offset; only 0.0: use "
                                          'start_yaw and init_yaw_deg')
    declination: float = param(0.0, unit='rad',
                               description="imu_filter_madgwick's magnetic declination; only "
                                           '0.0: use mag_declination_deg')


#: Why another value of an :class:`ImuToolsParams` switch is refused.
IMU_TOOLS_REFUSED = {
    'stateless': 'every method keeps a state (method:=accel is the accelerometer-only tilt)',
    'remove_gravity_vector': 'imu/data keeps the specific force (REP 145)',
    'publish_debug_topics': 'there are no imu/rpy/* topics: attitude/rpy (rad) and '
                            'attitude/weights are published to their subscribers',
    'yaw_offset': 'use start_yaw and init_yaw_deg',
    'declination': 'use mag_declination_deg (deg, east positive)',
}
#: imu_complementary_filter's bias switch: declared with what the method does.
DO_BIAS_ESTIMATION = 'do_bias_estimation'
#: Every imu_tools switch the estimator declares.
IMU_TOOLS_NAMES = frozenset(f.name for f in dataclasses.fields(ImuToolsParams)) | {
    DO_BIAS_ESTIMATION}


def check_imu_tools(values: dict, method: str) -> None:
    """
    Refuse an imu_tools switch set to something this node does not do, with the reason.

    :param values: {name: value} of the :class:`ImuToolsParams` names and
        :data:`DO_BIAS_ESTIMATION`, as declared.
    :param method: the estimator method.
    :raises ConfigError: naming the parameter, the value and why.
    """
    from auv_attitude.core.estimation.estimators import BIAS_METHODS
    for f in dataclasses.fields(ImuToolsParams):
        value = values.get(f.name, f.default)
        if isinstance(value, bool) != isinstance(f.default, bool) or value != f.default:
            raise ConfigError(f'parameter {f.name!r}: {shown(value)} is refused, only '
                              f'{shown(f.default)}: {IMU_TOOLS_REFUSED[f.name]}')
    bias = values.get(DO_BIAS_ESTIMATION, method in BIAS_METHODS)
    if bias != (method in BIAS_METHODS):
        why = (f'method {method} estimates the gyro bias' if not bias else
               f'method {method} estimates no gyro bias; '
               + ', '.join(f'method:={m}' for m in BIAS_METHODS) + ' does')
        raise ConfigError(f'parameter {DO_BIAS_ESTIMATION!r}: {shown(bias)} is refused: '
                          f'{why}')


#: imu_tools parameters with no counterpart here, and what to use instead: refused at start
#: with this reason (:func:`auv_attitude.ros.declare.refuse_undeclared`), never ignored.
_GAINS = 'the gains are per method: cf_kp, cf_ki (complementary), weighted_*, improved_*'
IMU_TOOLS_ONLY = {
    'gain': f"imu_filter_madgwick's filter gain; {_GAINS}",
    'zeta': f"imu_filter_madgwick's bias gain; {_GAINS}",
    'gain_acc': f"imu_complementary_filter's gain; {_GAINS}",
    'gain_mag': "the heading filter's gains are the mag_* parameters",
    'bias_alpha': 'improved estimates the gyro bias (its prior: the sensor_gyro_* figures)',
    'do_adaptive_gain': 'the weighted and improved methods weigh the accelerometer by the '
                        'maneuver: choose the method',
}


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


#: ``launch_sim``'s pacing defaults where they differ from :class:`PacingParams`' (which
#: ``bag_player`` keeps): it waits for its subscribers, so that nodes started before it, as the
#: README starts them, lose nothing: the estimator and the recorder on the IMU, the evaluator
#: and the recorder on the truth (``wait_timeout`` later it starts anyway, with a warning).
LAUNCH_SIM_NODE_DEFAULTS = {'wait_for_subscribers': 2,
                            'wait_for': (f'{graph.TRUTH_POSE.name}=2',)}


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
                              graph.IMU_MAG, graph.END_MARKER)), unit='', items=str,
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


def split_frames(flat: dict) -> tuple[dict, dict]:
    """
    Split the flat parameters of an ``attitude_estimator`` file into estimator and frames.

    The estimator's names, :class:`FrameParams`', the magnetometer input's
    (:class:`~auv_attitude.core.estimation.mag_input.MagInputParams`) and imu_tools' switches
    (:class:`ImuToolsParams`, :data:`DO_BIAS_ESTIMATION`) share the empty prefix (as
    imu_tools' names do), so the estimator's loader must see none of the others.

    :param flat: e.g. the ``ros__parameters`` of config/attitude_estimator.yaml.
    :return: (every other name, the :class:`FrameParams` names).
    """
    from auv_attitude.core.estimation.mag_input import MAG_INPUT_NAMES
    names = {f.name for f in dataclasses.fields(FrameParams)}
    switches = IMU_TOOLS_NAMES | MAG_INPUT_NAMES
    return ({k: v for k, v in flat.items() if k not in names and k not in switches},
            {k: v for k, v in flat.items() if k in names})


def estimator_file_params(flat: dict, *, launch: bool = False):
    """
    Load the estimator parameters and the frame parameters of an ``attitude_estimator`` file.

    :param flat: the file's flat parameters (dotted names, node.* and the rest, are left to
        their own loaders).
    :param launch: the estimator is fed a simulated launch: :data:`LAUNCH_START` replaces the
        file's start (callers apply their own overrides after).
    :return: (:class:`auv_attitude.core.estimation.estimators.EstimatorParams`,
        :class:`FrameParams`).
    :raises ConfigError: naming the offending parameter (an imu_tools switch too,
        :func:`check_imu_tools`).
    """
    from auv_attitude.core.estimation.estimators import load_estimator_params
    rest, frames = split_frames(flat)
    if launch:
        rest.update(LAUNCH_START)
    frame_params = from_mapping(FrameParams, frames)
    check_frames(frame_params)
    params = load_estimator_params(rest)
    check_imu_tools({k: v for k, v in flat.items() if k in IMU_TOOLS_NAMES}, params.method)
    return params, frame_params


def mag_file_params(flat: dict):
    """
    Load the magnetometer input's parameters of an ``attitude_estimator`` file.

    :param flat: the file's flat parameters (the other names are left alone).
    :return: :class:`auv_attitude.core.estimation.mag_input.MagInputParams`.
    :raises ConfigError: naming the offending parameter (a singular ``mag_soft_iron`` too).
    """
    from auv_attitude.core.estimation.mag_input import MAG_INPUT_NAMES, MagInputParams
    return from_mapping(MagInputParams, {k: v for k, v in flat.items() if k in MAG_INPUT_NAMES})
