# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The estimator on a robot stack.

World frames, mount, start-up yaw, constant_dt, the gyro-bias output, unknown input
covariances, /tf, diagnostics, imu_tools' names, evo.

Most checks run the ROS boundary (:class:`auv_attitude.ros.boundary.EstimatorBoundary`, what
the node and the offline replay both run) on synthetic sensor_msgs/Imu messages; /tf, the
diagnostics and the refusals run the real node, and evo reads a real replayed bag.
"""

import json
import math
import os
from pathlib import Path
import shutil
import subprocess
import sys
import time

from auv_attitude import bags
from auv_attitude.core import frames as fr
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.topic_status import ERROR, OK, TopicStatus, WARN
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.ros import convert, graph
from auv_attitude.ros.boundary import EstimatorBoundary
from auv_attitude.ros.node_params import estimator_file_params, FrameParams
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
from rclpy.parameter import Parameter
from ros_graph import private_graph
from sensor_msgs.msg import Imu

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
BAG = ROOT / 'bags' / 'launch_seed0_weighted'
G = 9.80665
RATE = 100.0


def shipped(**changes):
    """Return the shipped estimator parameters with ``changes`` (launcher start unless given)."""
    params, _ = estimator_file_params(load_parameter_file(CONFIG / 'attitude_estimator.yaml',
                                                          'attitude_estimator'), launch=True)
    return estimators.EstimatorParams(**{**params.__dict__, **changes})


def message(t_s, f_flu, w_flu, frame_id='imu_link', gyro_cov=None):
    """Return a sensor_msgs/Imu as a driver fills it."""
    msg = Imu()
    convert.fill_imu(msg, t_ns=int(round(t_s * 1e9)), frame_id=frame_id, f_flu=f_flu,
                     omega_flu=w_flu, accel_var=np.full(3, 1e-4), gyro_var=np.full(3, 1e-6))
    if gyro_cov is not None:
        msg.angular_velocity_covariance = gyro_cov
    return msg


def run_boundary(boundary, samples):
    """Feed (t, f, w) samples; return [(res, {key: message})] of the accepted ones."""
    got = []
    for t, f, w in samples:
        msg = message(t, f, w)
        t_ns, f_b, w_b = boundary.read(msg)
        res = boundary.stream.process(t_ns, f_b, w_b)
        if res is not None:
            got.append((res, boundary.messages(msg, res)))
    return got


def at_rest(seconds, f_flu=(0.0, 0.0, G), w_flu=(0.0, 0.0, 0.0), rate=RATE, jitter=None):
    """Return (t, f, w) of a still IMU; ``jitter`` (n,) s added to each stamp."""
    n = int(seconds * rate)
    t = np.arange(n) / rate
    if jitter is not None:
        t = t + jitter[:n]
    return [(t[k], np.array(f_flu, float), np.array(w_flu, float)) for k in range(n)]


def quat(msg):
    """Return the xyzw orientation of an Imu message."""
    o = msg.orientation
    return np.array([o.x, o.y, o.z, o.w])


# --- world frames and the start-up yaw ------------------------------------------------------

@pytest.mark.parametrize('world', ['enu', 'ned', 'nwu'])
def test_zero_start_yaw_is_zero_in_every_world_frame(world):
    """From rest (accel_window, start_yaw auto = zero) the published yaw starts at 0."""
    b = EstimatorBoundary(shipped(method='weighted', init_mode='accel_window'), GuardParams(),
                          None, FrameParams(world_frame=world))
    res, msgs = run_boundary(b, at_rest(2.0))[-1]
    assert res.valid
    q = quat(msgs['imu/data'])
    roll, pitch, yaw = fr.quat_to_euler(q)
    assert abs(yaw) < 1e-9
    up_body = fr.quat_rotate(q, [0.0, 0.0, 1.0])  # FLU z in the world frame
    up_world = {'enu': [0, 0, 1], 'ned': [0, 0, -1], 'nwu': [0, 0, 1]}[world]
    np.testing.assert_allclose(up_body, up_world, atol=1e-6)
    rpy = msgs['attitude/rpy'].vector
    np.testing.assert_allclose([rpy.x, rpy.y, rpy.z], [roll, pitch, yaw], atol=1e-12)
    # The same attitude as ENU's, in another frame.
    enu = EstimatorBoundary(shipped(method='weighted', init_mode='accel_window'),
                            GuardParams(), None, FrameParams(start_yaw='init_yaw_deg',
                                                             world_frame='enu'))
    heading = fr.ZERO_YAW_HEADING_DEG[world]
    enu.set_params(shipped(method='weighted', init_mode='accel_window',
                           init_yaw_deg=heading))
    enu.stream.__init__(enu.params, GuardParams())
    res_enu, _ = run_boundary(enu, at_rest(2.0))[-1]
    np.testing.assert_allclose(fr.q_enu_flu_to_world(res_enu.q_enu_flu, world), q, atol=1e-9)


def test_start_yaw_follows_the_launcher_unless_told_zero():
    """A launcher start keeps its heading (auto); 'zero' starts ENU yaw at 0 (facing east)."""
    params = shipped(method='gyro', init_yaw_deg=30.0)
    auto = run_boundary(EstimatorBoundary(params, GuardParams(), None, FrameParams()),
                        at_rest(0.1))[-1][0]
    assert math.degrees(auto.euler_enu[2]) == pytest.approx(60.0, abs=1e-9)  # 90 - heading
    zero = run_boundary(EstimatorBoundary(params, GuardParams(), None,
                                          FrameParams(start_yaw='zero')), at_rest(0.1))[-1][0]
    assert zero.euler_enu[2] == pytest.approx(0.0, abs=1e-9)


# --- mount, constant_dt, bias, covariances --------------------------------------------------

def test_a_rotated_mount_is_turned_into_the_body_frame():
    """An IMU mounted rolled 90 deg on a level vehicle: level with the mount, 90 without."""
    f_imu = fr.quat_rotate(fr.quat_conjugate(fr.mount_quaternion([90.0, 0.0, 0.0])),
                           [0.0, 0.0, G])  # the level body's specific force in the IMU frame
    w_imu = np.array([0.0, 0.0, 0.0])
    params = shipped(method='weighted', init_mode='accel_window')
    samples = at_rest(2.0, f_flu=f_imu, w_flu=w_imu)
    plain = run_boundary(EstimatorBoundary(params, GuardParams(), None, FrameParams()),
                         samples)[-1][0]
    assert abs(math.degrees(plain.euler_enu[0])) == pytest.approx(90.0, abs=0.01)
    mounted = FrameParams(mount_rpy_deg=(90.0, 0.0, 0.0), base_frame='base_link')
    res, msgs = run_boundary(EstimatorBoundary(params, GuardParams(), None, mounted),
                             samples)[-1]
    assert abs(math.degrees(res.euler_enu[0])) < 0.01
    out = msgs['imu/data']
    # the outputs in the body frame; /tf on the IMU's frame, as imu_filter_madgwick's
    assert out.header.frame_id == 'base_link' and msgs['/tf'].child_frame_id == 'imu_link'
    a = out.linear_acceleration
    np.testing.assert_allclose([a.x, a.y, a.z], [0.0, 0.0, G], atol=1e-9)
    with pytest.raises(ConfigError, match='base_frame'):
        EstimatorBoundary(params, GuardParams(), None, FrameParams(mount_rpy_deg=(0, 0, 5.0)))


def test_constant_dt_integrates_over_the_given_interval_not_the_stamps():
    """Stamps jittered by +-3 ms around 100 Hz: constant_dt integrates the true 0.2 rad."""
    rng = np.random.default_rng(3)
    jitter = rng.uniform(-0.003, 0.003, 400)
    jitter[0], jitter[199] = 0.0, 0.004
    samples = at_rest(2.0, w_flu=(0.0, 0.0, 0.1), jitter=jitter)
    params = shipped(method='gyro')
    yaw = {}
    for dt in (0.0, 0.01):
        b = EstimatorBoundary(params, GuardParams(), None,
                              FrameParams(constant_dt=dt, start_yaw='zero'))
        yaw[dt] = run_boundary(b, samples)[-1][0].euler_enu[2]
    true = 0.1 * (len(samples) - 1) / RATE
    assert yaw[0.01] == pytest.approx(true, abs=1e-9)
    assert yaw[0.0] == pytest.approx(0.1 * (samples[-1][0] - samples[0][0]), abs=1e-9)
    assert abs(yaw[0.0] - true) > 3e-4  # the stamps: the last one's 4 ms is in it


def test_improved_publishes_its_gyro_bias_in_the_body_frame():
    """A still IMU with a bias on x and z (FLU): imu/gyro_bias converges to it, signs kept."""
    bias = np.array([0.01, 0.0, -0.006])
    samples = at_rest(60.0, w_flu=bias)
    got = run_boundary(EstimatorBoundary(shipped(method='improved', init_mode='accel_window'),
                                         GuardParams(), None, FrameParams()), samples)
    msg = got[-1][1]['imu/gyro_bias']
    np.testing.assert_allclose([msg.vector.x, msg.vector.y, msg.vector.z], bias, atol=1e-3)
    assert msg.header.frame_id == 'imu_link'
    weighted = run_boundary(EstimatorBoundary(shipped(method='weighted'), GuardParams(), None,
                                              FrameParams()), samples[:10])
    assert all('imu/gyro_bias' not in msgs for _, msgs in weighted)


def test_an_unknown_input_covariance_is_passed_on_as_all_zeros():
    """A NaN in the input's covariance: all zeros (the Imu definition's unknown), no NaN."""
    b = EstimatorBoundary(shipped(method='weighted'), GuardParams(), None, FrameParams())
    msg = message(0.0, [0.0, 0.0, G], [0.0, 0.0, 0.0], gyro_cov=[float('nan')] + [0.0] * 8)
    t_ns, f, w = b.read(msg)
    out = b.messages(msg, b.stream.process(t_ns, f, w))['imu/data']
    assert list(out.angular_velocity_covariance) == [0.0] * 9
    assert list(out.linear_acceleration_covariance)[0] == pytest.approx(1e-4)


def test_orientation_stddev_fixes_the_reported_covariance():
    """orientation_stddev > 0 reports that deviation on every axis, as imu_tools does."""
    b = EstimatorBoundary(shipped(method='weighted'), GuardParams(), None,
                          FrameParams(orientation_stddev=0.05))
    res, msgs = run_boundary(b, at_rest(0.2))[-1]
    cov = np.asarray(msgs['imu/data'].orientation_covariance).reshape(3, 3)
    np.testing.assert_allclose(cov, np.diag([0.0025] * 3))


# --- diagnostics ----------------------------------------------------------------------------

def test_topic_status_reads_like_diagnostic_updater():
    """Rate and stamp checks: met, too low, too high, nothing, late, future, zero."""
    s = TopicStatus(0.1, -1.0, 0.5)
    ns = 1_000_000_000
    level, msg, _ = s.report(0, 100.0)  # the first report opens the window
    assert level == WARN and msg == 'No data since last update.'
    for k in range(100):
        s.tick(k * ns // 100 + 1000, k * ns // 100 + 1)
    level, msg, values = s.report(ns, 100.0)
    assert (level, msg) == (OK, 'Desired frequency met'), msg
    assert dict(values)['Actual frequency (Hz)'] == '100.000000'
    for k in range(50):
        s.tick(ns + k * ns // 50, ns + k * ns // 50)
    assert s.report(2 * ns, 100.0)[:2] == (WARN, 'Frequency too low.')
    # Nothing in the last period: the 5-report window still holds 150 samples over 3 s.
    assert s.report(3 * ns, 100.0)[:2] == (WARN, 'Frequency too low.; No data since last '
                                                 'update.')
    late = TopicStatus(0.0, -1.0, 0.5)
    late.tick(10 * ns, 9 * ns)  # 1 s late
    late.tick(10 * ns, 12 * ns)  # 2 s in the future
    late.tick(10 * ns, 0)
    level, msg, values = late.report(11 * ns, None)
    assert level == ERROR
    assert msg == ('Timestamps too far in future seen.; Timestamps too late.; '
                   'Zero timestamp seen.')
    assert dict(values)['Latest timestamp delay:'] == '1.000000'
    off = TopicStatus(0.0, -1.0, 0.0)
    off.tick(10 * ns, 0)
    assert off.report(11 * ns, 100.0) == (OK, 'Timestamps are reasonable.', [])


def _live(overrides, samples, seconds=2.5):
    """Run the node in process on the samples; return (node, diagnostics, its log lines)."""
    diags = []
    with private_graph(lambda context: AttitudeEstimator(
            context=context, parameter_overrides=[Parameter(k, value=v)
                                                  for k, v in overrides.items()])) as (
            node, probe, executor):
        probe.create_subscription(DiagnosticArray, '/diagnostics', diags.append, 10)
        pub = probe.create_publisher(Imu, 'imu/data_raw', 100)
        deadline = time.monotonic() + 10.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        start = time.monotonic()
        k = 0
        while time.monotonic() - start < seconds:
            while k < len(samples) and samples[k][0] <= time.monotonic() - start:
                pub.publish(message(*samples[k]))
                k += 1
            executor.spin_once(timeout_sec=0.002)
        return node, diags


def test_the_node_reports_rate_and_stamp_delay_under_its_own_name():
    """Stamps from 0 on the wall clock: the topic status says they are late, named by node."""
    samples = at_rest(3.0)
    node, diags = _live({'node.diagnostics_period': 0.5, 'node.reliability': 'reliable'},
                        samples)
    names = {s.name for arr in diags for s in arr.status}
    assert names == {'/attitude_estimator: attitude estimator',
                     '/attitude_estimator: /imu/data_raw topic status'}, names
    topic = [s for arr in diags for s in arr.status if s.name.endswith('topic status')][-1]
    values = {kv.key: kv.value for kv in topic.values}
    assert topic.level == bytes([ERROR]) and 'Timestamps too late.' in topic.message
    assert float(values['Latest timestamp delay:']) > 1e6  # stamps from 1970
    rate = float(values['Actual frequency (Hz)'])
    assert 50.0 < rate < 150.0, values  # paced at 100 Hz (a loaded machine may lag)


def test_publish_tf_without_tf2_msgs_says_so_once(capfd):
    """Here tf2_msgs is not importable: one warning, no /tf; with it, /tf is advertised."""
    node, _ = _live({}, at_rest(0.5), seconds=0.6)
    log = capfd.readouterr().err
    try:
        import tf2_msgs.msg  # noqa: F401
    except ImportError:
        assert node.pub_tf is None and node.tf_message is None
        assert log.count('tf2_msgs is not importable') == 1, log[-2000:]
    else:
        assert node.pub_tf is not None and node.pub_tf.topic_name == graph.TF.name
        assert 'tf2_msgs is not importable' not in log
    off, _ = _live({'publish_tf': False}, at_rest(0.2), seconds=0.3)
    assert off.pub_tf is None
    assert 'tf2_msgs' not in capfd.readouterr().err


def test_an_imu_tools_name_without_counterpart_is_refused_with_the_reason():
    """``-p gain:=0.1`` (imu_filter_madgwick's) is refused, saying what to use instead."""
    proc = subprocess.run([sys.executable, '-m', 'auv_attitude.nodes.attitude_estimator',
                           '--ros-args', '-p', 'gain:=0.1'], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "imu_filter_madgwick's filter gain" in lines[0], lines
    assert 'cf_kp' in lines[0]


# --- a replayed bag: /tf, evo, mcap ---------------------------------------------------------

@pytest.fixture(scope='module')
def replayed(tmp_path_factory):
    """Replay the example bag offline with ``improved``; return the output folder."""
    out = tmp_path_factory.mktemp('replay') / 'out'
    proc = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'replay', str(BAG),
                           '--method', 'improved', '--out', str(out), '--no-plots'],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out


def test_the_replayed_bag_carries_tf(replayed):
    """One transform per estimate: odom -> the IMU frame, the estimate's orientation."""
    tfs = [(t, bags.deserialize(raw, graph.TF.msgtype))
           for _, _, t, raw in bags.read_raw(replayed / 'bag', [graph.TF.name])]
    imu = [(t, bags.deserialize(raw, graph.IMU_TYPE))
           for _, _, t, raw in bags.read_raw(replayed / 'bag', [graph.ESTIMATE_IMU.absolute()])]
    assert len(tfs) == len(imu) == 2001
    for (t_tf, tf), (t_imu, m) in zip(tfs[::97], imu[::97]):
        (tr,) = tf.transforms
        assert t_tf == t_imu and tr.header.stamp == m.header.stamp
        assert (tr.header.frame_id, tr.child_frame_id) == ('odom', 'imu_link')
        r, o = tr.transform.rotation, m.orientation
        assert (r.x, r.y, r.z, r.w) == (o.x, o.y, o.z, o.w)


def test_evo_and_the_mcap_reader_give_the_reports_rotation_rmse(replayed, tmp_path):
    """evo_ape's rotation-angle RMSE of the replayed bag equals our report's, and mcap's."""
    from geometry_msgs.msg import PoseStamped
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    report = json.loads((replayed / 'report' / 'report.json').read_text())
    ours = report['evaluations'][0]['table']['rotation']['rms']
    evo = Path(sys.executable).with_name('evo_ape')
    env = {**os.environ, 'HOME': str(tmp_path)}  # evo writes its settings under ~/.evo
    proc = subprocess.run([str(evo), 'bag2', str(replayed / 'bag'),
                           graph.TRUTH_POSE.absolute(), graph.ESTIMATE_POSE.absolute(),
                           '--pose_relation', 'angle_deg', '--no_warnings',
                           '--save_results', str(tmp_path / 'ape.zip')],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    rmse = float(next(line.split()[1] for line in proc.stdout.splitlines()
                      if line.strip().startswith('rmse')))
    assert rmse == pytest.approx(ours, abs=1e-5)
    poses = {graph.TRUTH_POSE.absolute(): {}, graph.ESTIMATE_POSE.absolute(): {}}
    (mcap_file,) = (replayed / 'bag').glob('*.mcap')
    with open(mcap_file, 'rb') as fh:
        for _, channel, msg in make_reader(fh).iter_messages(topics=list(poses)):
            pose = deserialize_message(msg.data, PoseStamped)
            poses[channel.topic][convert.stamp_to_ns(pose.header.stamp)] = \
                convert.pose_arrays(pose)[1]
    truth, est = poses.values()
    stamps = sorted(set(truth) & set(est))
    q_err = fr.quat_multiply(np.array([est[s] for s in stamps]),
                             fr.quat_conjugate(np.array([truth[s] for s in stamps])))
    angle = np.degrees(2.0 * np.arccos(np.clip(np.abs(q_err[:, 3]), 0.0, 1.0)))
    assert math.sqrt(np.mean(angle ** 2)) == pytest.approx(ours, abs=1e-6)


def test_replay_without_tf_writes_none(tmp_path):
    """publish_tf:=false: the replayed bag has no /tf."""
    out = tmp_path / 'o'
    proc = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'replay', str(BAG),
                           '--method', 'weighted', '--out', str(out), '--no-plots',
                           '-p', 'publish_tf=false'],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert graph.TF.name not in bags.bag_info(out / 'bag').topics
    shutil.rmtree(out)


def test_the_published_covariance_comes_from_the_filter_state(replayed):
    """Check improved's covariance: larger in the launch transient than when steady."""
    imu = [bags.deserialize(raw, graph.IMU_TYPE)
           for _, _, _, raw in bags.read_raw(replayed / 'bag', [graph.ESTIMATE_IMU.absolute()])]
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in imu])
    cov = np.array([m.orientation_covariance for m in imu])
    assert np.all(np.isfinite(cov)) and np.all(cov[:, [0, 4, 8]] > 0.0)
    tilt = np.sqrt(cov[:, 0] + cov[:, 4])
    assert np.median(tilt[(t > 1.0) & (t < 4.0)]) > 1.5 * np.median(tilt[t > 10.0])
    # yaw, unobserved, is the least known: as known as roll at the launcher, then growing
    assert np.all(cov[:, 8] >= cov[:, 0] * (1 - 1e-3)) and cov[-1, 8] > 10.0 * cov[-1, 0]
