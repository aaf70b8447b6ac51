# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Issue 22: imu_tools' conventions on a robot stack, where they cost nothing.

* The start: the node's default is ``accel_window`` (a robot is rarely level at power-on);
  every tool that feeds it a simulated launch passes the launcher start.
* ``/tf`` as imu_filter_madgwick publishes it: ``fixed_frame`` -> the IMU messages'
  ``frame_id`` (whatever ``base_frame`` is), ``reverse_tf``; frame ids checked where they
  enter (parameters refused, an input's cut or left without ``/tf``, counted).
* imu_tools' switches accepted when they ask for what the node does, refused with the reason
  otherwise; parameter files keyed ``/**`` apply in a namespace; rclpy's ``qos_overrides``.
* ``imu/data`` carries the bias-corrected rate from the methods that estimate a bias.

The ``~/reset`` service, the lifecycle node and the README's start order run real processes
in ``test_robot_processes.py``.
"""

import math
from pathlib import Path
import subprocess
import sys

from auv_attitude.core import frames as fr
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.nodes.attitude_evaluator import AttitudeEvaluator
from auv_attitude.nodes.launch_sim import LaunchSim
from auv_attitude.ros import convert, estimates, frame_ids, graph
from auv_attitude.ros.boundary import EstimatorBoundary
from auv_attitude.ros.node_params import estimator_file_params, FrameParams, LAUNCH_START
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, ReliabilityPolicy
from ros_graph import private_graph
from sensor_msgs.msg import Imu
import yaml

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
LAUNCH = ROOT / 'launch'
G = 9.80665
RATE = 100.0


def shipped_flat() -> dict:
    """Return the shipped estimator file's flat parameters."""
    return load_parameter_file(CONFIG / 'attitude_estimator.yaml', 'attitude_estimator')


def tilted_rest(seconds: float, roll_deg: float = 20.0, w_flu=(0.0, 0.0, 0.0)):
    """Return (t, f, w) of a still IMU rolled by ``roll_deg`` (FLU specific force)."""
    r = math.radians(roll_deg)
    f = np.array([0.0, G * math.sin(r), G * math.cos(r)])
    n = int(seconds * RATE)
    return [(k / RATE, f, np.array(w_flu, float)) for k in range(n)]


def message(t_s, f, w, frame_id='imu_link'):
    """Return a sensor_msgs/Imu as a driver fills it."""
    msg = Imu()
    convert.fill_imu(msg, t_ns=int(round(t_s * 1e9)), frame_id=frame_id, f_flu=f, omega_flu=w,
                     accel_var=np.full(3, 1e-4), gyro_var=np.full(3, 1e-6))
    return msg


def run(boundary, samples, frame_id='imu_link'):
    """Feed samples through the boundary; return [(res, {key: message})] of the accepted."""
    got = []
    for t, f, w in samples:
        msg = message(t, f, w, frame_id)
        t_ns, f_b, w_b = boundary.read(msg)
        res = boundary.stream.process(t_ns, f_b, w_b)
        if res is not None:
            got.append((res, boundary.messages(msg, res)))
    return got


def node_boundary(frames: FrameParams | None = None, **changes) -> EstimatorBoundary:
    """Return a boundary on the node's shipped parameters (the file, as the node reads it)."""
    params, _ = estimator_file_params({**shipped_flat(), **changes})
    return EstimatorBoundary(params, GuardParams(), None, frames or FrameParams())


def roll_deg(msg: Imu) -> float:
    """Return the ENU roll of an Imu's orientation, deg."""
    o = msg.orientation
    return math.degrees(fr.quat_to_euler(np.array([o.x, o.y, o.z, o.w]))[0])


def one_line(proc: subprocess.CompletedProcess) -> str:
    """Assert exit 2 with one line on stderr, no traceback; return the line."""
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert proc.returncode == 2, (proc.returncode, lines[-20:])
    assert 'Traceback' not in proc.stderr and len(lines) == 1, lines[:20]
    return lines[0]


def estimator_process(*ros_args: str) -> subprocess.CompletedProcess:
    """Run the estimator with ROS arguments until it exits (a refused start exits at once)."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.nodes.attitude_estimator',
                           '--ros-args', *ros_args], cwd=ROOT, capture_output=True, text=True,
                          timeout=180, stdin=subprocess.DEVNULL)


def params_file(path: Path, values: dict, key: str = '/**') -> Path:
    """Write a ROS 2 parameter file of ``values`` under ``key``."""
    path.write_text(yaml.safe_dump({key: {'ros__parameters': values}}))
    return path


# --- the start ----------------------------------------------------------------------------------

def test_the_node_starts_from_the_accelerometer_by_default(context):
    """A node without a parameter file, and one on the shipped file: init_mode accel_window."""
    bare = AttitudeEstimator(context=context)
    try:
        assert bare.get_parameter('init_mode').value == 'accel_window'
        assert bare.params.init_mode == 'accel_window'
    finally:
        bare.destroy_node()
    assert shipped_flat()['init_mode'] == 'accel_window'
    assert estimators.EstimatorParams().init_mode == 'launcher'  # the core's, for launches


def test_a_robot_rolled_20_deg_at_power_on_is_estimated_rolled():
    """The default start on a rolled robot: 20 deg, for gyro-only too; the launcher's says 0."""
    for method in ('weighted', 'gyro'):
        res, msgs = run(node_boundary(method=method), tilted_rest(2.0))[-1]
        assert res.valid and roll_deg(msgs['imu/data']) == pytest.approx(20.0, abs=0.05)
    level = run(node_boundary(method='gyro', **LAUNCH_START), tilted_rest(2.0))[-1][1]
    assert roll_deg(level['imu/data']) == pytest.approx(0.0, abs=1e-9)  # the tube's (0, 0, 0)


def test_every_simulated_launch_starts_at_the_launcher():
    """The CLI's launch tools, the pipeline, both sim_graph files: init_mode launcher."""
    from auv_attitude.apps import pipeline
    from auv_attitude.cli.options import estimator_params
    assert estimator_params(None)[1].init_mode == 'launcher'
    assert pipeline.sim_source(config=CONFIG / 'launch_sim.yaml', seed=0,
                               real_time_factor=0.0).launch
    text = (LAUNCH / 'sim_graph.launch.py').read_text()
    assert "'init_mode': 'launcher'" in text
    xml = (LAUNCH / 'sim_graph.launch.xml').read_text()
    assert '<param name="init_mode" value="launcher"/>' in xml
    assert LAUNCH_START == {'init_mode': 'launcher'}


def test_a_replay_starts_at_the_launcher_only_for_a_launch_bag():
    """launch_sim's bags hold its end marker; an imported real log does not."""
    from auv_attitude import bags
    from auv_attitude.ros.recording import is_simulated_launch
    assert is_simulated_launch(bags.bag_info(ROOT / 'bags' / 'launch_seed0_weighted'))
    assert is_simulated_launch(bags.bag_info(ROOT / 'bags' / 'launch_seed1_all_3s'))
    assert not is_simulated_launch(bags.bag_info(ROOT / 'bags' / 'broad_02_excerpt'))


# --- /tf and frame ids ----------------------------------------------------------------------

def test_tf_goes_from_fixed_frame_to_the_imu_frame_whatever_base_frame_is():
    """A mounted IMU: outputs in base_link, /tf odom -> imu_link with the IMU's orientation."""
    mount = (0.0, 0.0, 90.0)
    q_mount = fr.mount_quaternion(mount)
    samples = tilted_rest(2.0, roll_deg=0.0)
    plain = run(node_boundary(method='weighted'), samples)[-1][1]
    assert (plain['/tf'].header.frame_id, plain['/tf'].child_frame_id) == ('odom', 'imu_link')
    mounted = run(node_boundary(FrameParams(base_frame='base_link', mount_rpy_deg=mount),
                                method='weighted'), samples)[-1][1]
    tf, imu = mounted['/tf'], mounted['imu/data']
    assert imu.header.frame_id == 'base_link'
    assert (tf.header.frame_id, tf.child_frame_id) == ('odom', 'imu_link')
    o, r = imu.orientation, tf.transform.rotation
    q_body = np.array([o.x, o.y, o.z, o.w])
    np.testing.assert_allclose([r.x, r.y, r.z, r.w], fr.quat_multiply(q_body, q_mount),
                               atol=1e-12)
    # the same world attitude as the URDF's base_link -> imu_link (q_mount) composes
    assert tf.transform.translation.x == 0.0


def test_reverse_tf_publishes_the_inverse_from_the_imu_frame():
    """reverse_tf: imu_link -> odom, the conjugate rotation (imu_tools' reverse_tf)."""
    samples = tilted_rest(2.0)
    ahead = run(node_boundary(method='weighted'), samples)[-1][1]['/tf']
    back = run(node_boundary(FrameParams(reverse_tf=True), method='weighted'),
               samples)[-1][1]['/tf']
    assert (back.header.frame_id, back.child_frame_id) == ('imu_link', 'odom')
    a, b = ahead.transform.rotation, back.transform.rotation
    np.testing.assert_allclose([b.x, b.y, b.z, b.w], [-a.x, -a.y, -a.z, a.w], atol=1e-15)


@pytest.mark.parametrize('frame_id', ['', '/imu_link', 'odom', 'imu link', 'imu\tlink'])
def test_an_input_frame_tf2_would_refuse_gets_no_tf_counted(frame_id):
    """Empty, '/...', the parent itself, whitespace: imu/data as is, no /tf, counted."""
    b = node_boundary(method='weighted')
    got = run(b, tilted_rest(1.5), frame_id=frame_id)
    valid = [msgs for res, msgs in got if res.valid]
    assert valid and all('/tf' not in msgs for msgs in valid)
    assert all(msgs['imu/data'].header.frame_id == frame_id for _, msgs in got)
    assert b.frame_counts['tf_refused'] == len(valid)
    assert b.frame_note.startswith('no /tf for this sample: the frame id')


def test_an_over_long_input_frame_id_is_cut_in_every_output_and_counted():
    """A 1 MB frame_id: every output carries its first 256 characters; /tf too; counted."""
    long_id = 'i' * 1_000_000
    b = node_boundary(method='improved')
    got = run(b, tilted_rest(2.0), frame_id=long_id)
    cut = long_id[:frame_ids.FRAME_ID_MAX]
    res, msgs = got[-1]
    assert res.valid
    for name in ('imu/data', 'attitude/rpy', 'attitude/weights', 'imu/gyro_bias'):
        assert msgs[name].header.frame_id == cut, name
    assert msgs['/tf'].child_frame_id == cut
    assert b.frame_counts == {'frame_id_cut': len(got), 'tf_refused': 0}


@pytest.mark.parametrize('values, named', [
    ({'fixed_frame': '/odom'}, "starts with '/'"),
    ({'fixed_frame': ''}, 'is empty'),
    ({'fixed_frame': 'my odom'}, 'whitespace'),
    ({'base_frame': 'base link', 'mount_rpy_deg': [0.0, 0.0, 90.0]}, 'whitespace'),
    ({'base_frame': 'odom'}, 'cannot be its own parent'),
])
def test_frame_parameters_tf2_would_refuse_are_refused(values, named):
    """Refused at start, naming the parameter (the frame_ids rules)."""
    with pytest.raises(ConfigError, match=named):
        estimator_file_params({**shipped_flat(), **values})
    with pytest.raises(ConfigError, match=named):
        estimates.OutputFrames.of(FrameParams(**{k: tuple(v) if isinstance(v, list) else v
                                                 for k, v in values.items()}), 'weighted')


@pytest.mark.parametrize('values, named', [
    ({'frame_id': 'odom'}, 'cannot be its own parent'),
    ({'frame_id': '/imu_link'}, "starts with '/'"),
    ({'world_frame_id': ''}, 'is empty'),
])
def test_launch_sim_refuses_frame_ids_tf2_would_refuse(context, values, named):
    """launch_sim's frame_id and world_frame_id: tf2 frame ids, and different."""
    with pytest.raises(ConfigError, match=named):
        LaunchSim(context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in {**values, 'scenario.duration': 0.5}.items()])


# --- imu_tools' names -----------------------------------------------------------------------

#: imu_filter_madgwick's config/imu_filter.yaml, less its filter gains and with no magnetometer.
MADGWICK = {'stateless': False, 'use_mag': False, 'publish_tf': True, 'reverse_tf': False,
            'fixed_frame': 'odom', 'constant_dt': 0.0, 'publish_debug_topics': False,
            'world_frame': 'enu', 'mag_bias_x': 0.0, 'mag_bias_y': 0.0, 'mag_bias_z': 0.0,
            'orientation_stddev': 0.0, 'remove_gravity_vector': False, 'yaw_offset': 0.0,
            'declination': 0.0}
#: imu_complementary_filter's config/filter_config.yaml, less its gains.
COMPLEMENTARY = {'do_bias_estimation': True, 'use_mag': False, 'fixed_frame': 'odom',
                 'publish_tf': False, 'reverse_tf': False, 'constant_dt': 0.0,
                 'publish_debug_topics': False}


@pytest.mark.parametrize('name, values, method', [('madgwick', MADGWICK, 'weighted'),
                                                  ('complementary', COMPLEMENTARY, 'improved')])
def test_an_imu_tools_file_that_asks_for_what_the_node_does_is_taken(context, tmp_path, name,
                                                                     values, method):
    """Both imu_tools files' switches (their files keyed /**) load: every value is the node's."""
    path = params_file(tmp_path / f'{name}.yaml', values)
    node = AttitudeEstimator(context=context, cli_args=[
        '--ros-args', '--params-file', str(path), '-p', f'method:={method}'])
    try:
        for key, value in values.items():
            assert node.get_parameter(key).value == value, key
        assert node.get_parameter('do_bias_estimation').value == (method == 'improved')
    finally:
        node.destroy_node()


@pytest.mark.parametrize('arg, reason', [
    ('declination:=0.1', "parameter 'declination': 0.1 is refused, only 0.0: use "
                         'mag_declination_deg (deg, east positive)'),
    ('stateless:=true', "parameter 'stateless': True is refused, only False: every method "
                        'keeps a state'),
    ('remove_gravity_vector:=true', 'imu/data keeps the specific force'),
    ('publish_debug_topics:=true', 'there are no imu/rpy/* topics'),
    ('yaw_offset:=0.5', 'use start_yaw and init_yaw_deg'),
    ('do_bias_estimation:=true', "parameter 'do_bias_estimation': True is refused: method "
                                 'weighted estimates no gyro bias; method:=improved does'),
    ('gain:=0.1', "undeclared parameter 'gain' (imu_filter_madgwick's filter gain"),
    ('do_adaptive_gain:=true', "undeclared parameter 'do_adaptive_gain' (the weighted and "
                               'improved methods weigh'),
])
def test_an_imu_tools_value_the_node_does_not_do_is_refused_with_the_reason(arg, reason):
    """Exit 2, one line naming the parameter and why."""
    line = one_line(estimator_process('--params-file', str(CONFIG / 'attitude_estimator.yaml'),
                                      '-p', arg))
    assert line.startswith('attitude_estimator: invalid parameter: ') and reason in line, line


def test_do_bias_estimation_false_is_refused_for_a_method_that_estimates_the_bias():
    """Improved estimates its gyro bias: do_bias_estimation false is refused, true taken."""
    with pytest.raises(ConfigError, match='method improved estimates the gyro bias'):
        estimator_file_params({**shipped_flat(), 'method': 'improved',
                               'do_bias_estimation': False})
    estimator_file_params({**shipped_flat(), 'method': 'improved', 'do_bias_estimation': True})


# --- parameter files in a namespace; qos_overrides ----------------------------------------

@pytest.mark.parametrize('key, applies', [('/**', True), ('attitude_estimator', False)])
def test_a_parameter_file_applies_in_a_namespace_when_keyed_for_any(context, tmp_path, key,
                                                                    applies):
    """The shipped file keyed /** reaches /nav/attitude_estimator; a node-name key does not."""
    text = (CONFIG / 'attitude_estimator.yaml').read_text()
    assert text.count('\n/**:\n') == 1
    path = tmp_path / 'mine.yaml'
    path.write_text(text.replace('\n/**:\n', f'\n{key}:\n').replace(
        'method: weighted ', 'method: improved '))
    node = AttitudeEstimator(context=context, cli_args=[
        '--ros-args', '-r', '__ns:=/nav', '--params-file', str(path)])
    try:
        assert node.get_fully_qualified_name() == '/nav/attitude_estimator'
        assert node.get_parameter('method').value == ('improved' if applies else 'weighted')
    finally:
        node.destroy_node()


def test_qos_overrides_change_the_input_and_the_outputs(context, tmp_path):
    """Check rclpy's qos_overrides.<topic>.<entity>.<policy>: declared, applied, in /nav."""
    values = {'qos_overrides./nav/imu/data_raw.subscription.reliability': 'reliable',
              'qos_overrides./nav/imu/data_raw.subscription.depth': 50,
              'qos_overrides./nav/imu/data.publisher.history': 'keep_all'}
    path = params_file(tmp_path / 'qos.yaml', values)
    with private_graph(lambda ctx: AttitudeEstimator(context=ctx, cli_args=[
            '--ros-args', '-r', '__ns:=/nav', '--params-file', str(path)])) as (node, _, _):
        for name, value in values.items():
            assert node.get_parameter(name).value == value
        assert node.sub.qos_profile.reliability == ReliabilityPolicy.RELIABLE
        assert node.sub.qos_profile.depth == 50
        assert node.pubs['imu/data'].qos_profile.history == HistoryPolicy.KEEP_ALL
        assert node.pubs['attitude/rpy'].qos_profile.history == HistoryPolicy.KEEP_LAST
        names = set(node.list_parameters(['qos_overrides'], 10).names)
        assert {f'qos_overrides./nav/{t.name}.publisher.{p}' for t in graph.ESTIMATOR_OUTPUTS
                for p in ('history', 'depth', 'reliability')} <= names


def test_launch_sim_and_the_evaluator_take_qos_overrides_too(context):
    """launch_sim's publishers and the evaluator's data subscriptions: rclpy's names."""
    sim = LaunchSim(context=context, parameter_overrides=[
        Parameter('scenario.duration', value=0.5),
        Parameter('qos_overrides./imu/data_raw.publisher.reliability', value='best_effort'),
        Parameter('qos_overrides./ground_truth/pose.publisher.depth', value=7)])
    try:
        assert sim.pub_raw.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
        assert sim.pub_pose.qos_profile.depth == 7
        assert sim.pub_true.qos_profile.reliability == ReliabilityPolicy.RELIABLE
    finally:
        sim.destroy_node()
    evaluator = AttitudeEvaluator(context=context, parameter_overrides=[
        Parameter('qos_overrides./imu/data.subscription.reliability', value='best_effort')])
    try:
        subs = {sub.topic_name: sub.qos_profile for sub in evaluator.subscriptions}
        assert subs['/imu/data'].reliability == ReliabilityPolicy.BEST_EFFORT
        assert subs['/ground_truth/pose'].reliability == ReliabilityPolicy.RELIABLE
    finally:
        evaluator.destroy_node()


def test_a_wrong_qos_override_is_refused_in_one_line():
    """A reliability that is not one: exit 2, the parameter and the values it takes."""
    line = one_line(estimator_process(
        '-p', 'qos_overrides./imu/data_raw.subscription.reliability:=fast'))
    assert ("parameter 'qos_overrides./imu/data_raw.subscription.reliability': expected one "
            'of system_default, reliable, best_effort, best_available') in line, line


# --- the bias-corrected rate ----------------------------------------------------------------

def test_imu_data_carries_the_bias_corrected_rate_from_a_method_that_estimates_it():
    """Improved at rest with a gyro bias: imu/data's rate is the input less imu/gyro_bias."""
    bias = (0.01, -0.004, 0.006)
    samples = tilted_rest(30.0, roll_deg=0.0, w_flu=bias)
    res, msgs = run(node_boundary(method='improved'), samples)[-1]
    w, b = msgs['imu/data'].angular_velocity, msgs['imu/gyro_bias'].vector
    assert [w.x, w.y, w.z] == [bias[0] - b.x, bias[1] - b.y, bias[2] - b.z]
    assert max(abs(w.x), abs(w.y), abs(w.z)) < 1e-3  # the bias is learned at rest
    raw = run(node_boundary(FrameParams(publish_corrected_rate=False), method='improved'),
              samples[:50])[-1][1]['imu/data'].angular_velocity
    assert (raw.x, raw.y, raw.z) == bias
    weighted = run(node_boundary(method='weighted'), samples[:50])[-1][1]
    w = weighted['imu/data'].angular_velocity
    assert (w.x, w.y, w.z) == bias and 'imu/gyro_bias' not in weighted


# --- restart (the node's ~/reset; the process test is in test_robot_processes.py) ----------

def test_restart_starts_over_as_at_start_and_keeps_the_input_counters():
    """Launcher start: the tube attitude again at the next sample; accel_window: unknown."""
    samples = tilted_rest(2.0, w_flu=(0.05, 0.0, 0.0))  # gyro only: the roll integrates
    b = node_boundary(method='gyro', **LAUNCH_START)
    before = run(b, samples[:100])[-1][1]['imu/data']
    assert roll_deg(before) == pytest.approx(math.degrees(0.05 * 0.99), abs=1e-6)
    accepted = b.stream.counts['accepted']
    b.restart()
    after = run(b, samples[100:101])[-1][1]['imu/data']
    assert roll_deg(after) == pytest.approx(math.degrees(0.05 * 0.01), abs=1e-6)  # one step
    assert b.stream.counts['accepted'] == accepted + 1  # the counters went on
    window = node_boundary(method='weighted')
    run(window, tilted_rest(1.0))
    window.restart()
    res, msgs = run(window, [(1.0 + k / RATE, f, w) for k, (_, f, w)
                             in enumerate(tilted_rest(0.2))])[0]
    assert not res.valid and msgs['imu/data'].orientation_covariance[0] == -1.0
