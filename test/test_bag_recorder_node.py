# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of the ``bag_recorder`` node.

Real processes (:class:`auv_attitude.apps.runner.ProcessGroup`): the recorder next to a short
``launch_sim``, stopped by SIGINT after the end (complete bag), SIGINT before the end (closed,
marked incomplete) and SIGKILL (``.partial`` readable with ``allow_incomplete``).  In-process
(private context): refused configurations, an incompatible publisher, and the Jazzy type hashes
that rclpy advertises against those written into bags.  conftest.py puts the session on its own
ROS domain, so other runs on the machine cannot add messages.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from auv_attitude import bags
from auv_attitude.apps.runner import config_file, node_command, ProcessGroup
from auv_attitude.core.params import ConfigError
from auv_attitude.nodes.bag_recorder import BagRecorder
from auv_attitude.ros import convert, node_params
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from ros_graph import private_graph
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.pipeline]
ROOT = Path(__file__).resolve().parents[1]
EXPECTED = ('/imu/data_raw', '/imu/data_true', '/ground_truth/pose')


@pytest.fixture(autouse=True)
def local_discovery(monkeypatch):
    """Keep discovery on this host (conftest.py gives the session its own ROS domain)."""
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    monkeypatch.setenv('PYTHONPATH', os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))


def wait_for(predicate, timeout: float, what: str) -> None:
    """Poll predicate until it is true; fail the test after timeout seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    pytest.fail(f'timed out after {timeout:g} s waiting for {what}')


def log(group: ProcessGroup, name: str) -> str:
    """Return everything a process has logged so far."""
    try:
        return (group.log_dir / f'{name}.log').read_text(errors='replace')
    except OSError:
        return ''


#: Runs argv[2:] with files limited to argv[1] bytes (a longer write returns EFBIG).
FILE_SIZE_LIMIT = (
    'import os, resource, signal, sys\n'
    'signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n'
    'resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]),) * 2)\n'
    'os.execv(sys.argv[2], sys.argv[2:])\n')


def start(group: ProcessGroup, out: Path, *, storage: str = 'mcap', duration: float,
          real_time_factor: float, recorder_args: tuple = (),
          file_size_limit: int | None = None) -> None:
    """Start the recorder, wait for its start line, then start launch_sim."""
    command = node_command('bag_recorder')
    if file_size_limit is not None:
        command = [sys.executable, '-c', FILE_SIZE_LIMIT, str(file_size_limit), *command]
    group.start('bag_recorder', command + [
        '--ros-args', '--params-file', str(config_file('bag_recorder.yaml')),
        '-p', f'output:={out}', '-p', f'storage:={storage}', *recorder_args])
    wait_for(lambda: 'bag_recorder: recording into' in log(group, 'bag_recorder') or
             group.procs['bag_recorder'].poll() is not None, 30.0, 'the recorder to start')
    assert group.procs['bag_recorder'].poll() is None, log(group, 'bag_recorder')
    group.start('launch_sim', node_command('launch_sim') + [
        '--ros-args', '--params-file', str(config_file('launch_sim.yaml')),
        '-p', f'scenario.duration:={duration}', '-p', f'real_time_factor:={real_time_factor}',
        '-p', 'wait_for_subscribers:=1',
        # Every data topic matched before the first sample, not only imu/data_raw.
        '-p', 'wait_for:=[imu/data_true=1, ground_truth/pose=1, /clock=1, imu/mag=1]'])


def flushed_imu(partial: Path) -> int:
    """Return how many imu/data_raw messages the recording has flushed so far."""
    try:
        topic = bags.bag_info(partial, allow_incomplete=True).topics.get('/imu/data_raw')
    except bags.BagError:
        return 0
    return topic.count if topic else 0


def imu_stamps(bag: Path, *, allow_incomplete: bool = False) -> list:
    """Return the header stamps (ns) of the recorded imu/data_raw messages, in bag order."""
    return [convert.stamp_to_ns(deserialize_message(raw, Imu).header.stamp)
            for _, _, _, raw in bags.read_raw(bag, ['/imu/data_raw'],
                                              allow_incomplete=allow_incomplete)]


@pytest.mark.parametrize('storage', bags.STORAGES)
def test_a_whole_run_gives_a_complete_bag_with_every_message(tmp_path, storage):
    """Check counts equal the marker's N on each topic, complete=true, stamps increasing."""
    out = tmp_path / 'bag'
    with ProcessGroup(tmp_path / 'logs') as group:
        # /clock too (not by default: a bag_player may not publish it), so that the recorder
        # says when every topic is in before it is stopped.
        start(group, out, storage=storage, duration=1.0, real_time_factor=0.0,
              recorder_args=('-p', 'expected_from_marker:=[imu/data_raw, imu/data_true, '
                                   'ground_truth/pose, /clock]'))
        assert group.wait('launch_sim', timeout=60.0) == 0, log(group, 'launch_sim')
        wait_for(lambda: 'end marker seen and all' in log(group, 'bag_recorder'), 20.0,
                 'the recorder to receive everything the marker announces')
        group.stop('bag_recorder')
        assert group.procs['bag_recorder'].returncode == 0, log(group, 'bag_recorder')
        text = log(group, 'bag_recorder')
    assert f'bag_recorder: closed {out} [complete]: ' in text
    info = bags.bag_info(out)
    assert info.complete and info.storage == storage
    n = int(info.custom['auv_attitude.marker_samples'])
    assert n == 101  # 1 s at 100 Hz, both ends included
    for topic in EXPECTED + ('/clock',):
        assert info.topics[topic].count == n, topic
    assert info.topics['/launch_sim/finished'].count == 1
    assert info.topics['/imu/mag'].count == 51  # the magnetometer at 50 Hz, not in the marker
    assert json.loads(info.custom['auv_attitude.received']) == {
        name: t.count for name, t in info.topics.items()}
    assert json.loads(info.custom['auv_attitude.missing']) == {}
    assert info.custom['auv_attitude.reason'] == ''
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ['metadata.yaml', 'bag' + {'mcap': '.mcap', 'sqlite3': '.db3'}[storage]])
    assert not out.with_name('bag' + bags.PARTIAL_SUFFIX).exists()
    assert imu_stamps(out) == [k * 10_000_000 for k in range(n)]
    times = [t for _, _, t, _ in bags.read_raw(out)]
    assert times == sorted(times) and info.start_ns == times[0] and info.end_ns == times[-1]
    # The latched marker is recorded with the QoS its publisher offers, for ros2 bag play.
    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    qos = {t['topic_metadata']['name']: t['topic_metadata']['offered_qos_profiles']
           for t in meta['topics_with_message_count']}
    assert [q['durability'] for q in qos['/launch_sim/finished']] == ['transient_local']
    assert [q['reliability'] for q in qos['/imu/data_raw']] == ['reliable']


def test_sigint_before_the_end_closes_the_bag_marked_incomplete(tmp_path):
    """Check that Ctrl-C mid-run gives a valid bag with complete=false and the reason."""
    out = tmp_path / 'bag'
    with ProcessGroup(tmp_path / 'logs') as group:
        start(group, out, duration=3.0, real_time_factor=1.0)
        wait_for(lambda: flushed_imu(out.with_name('bag.partial')) > 0, 30.0,
                 'the first flushed IMU messages')
        group.stop('bag_recorder')
        assert group.procs['bag_recorder'].returncode == 0, log(group, 'bag_recorder')
        assert group.procs['launch_sim'].poll() is None  # the run was not over
        text = log(group, 'bag_recorder')
    assert f'bag_recorder: closed {out} [INCOMPLETE (stopped before launch_sim/finished)]' in text
    with pytest.raises(bags.BagError, match='marked incomplete.*stopped before '
                                            'launch_sim/finished'):
        bags.bag_info(out)
    info = bags.bag_info(out, allow_incomplete=True)
    assert not info.complete
    assert info.custom['auv_attitude.reason'] == 'stopped before launch_sim/finished'
    assert info.custom['auv_attitude.marker_samples'] == ''
    assert info.topics['/launch_sim/finished'].count == 0
    count = info.topics['/imu/data_raw'].count
    assert 0 < count < 301
    assert json.loads(info.custom['auv_attitude.received'])['/imu/data_raw'] == count
    assert 'stopped before' in (out / bags.INCOMPLETE_FILE).read_text()
    assert imu_stamps(out, allow_incomplete=True) == [k * 10_000_000 for k in range(count)]


def test_sigkill_leaves_a_partial_bag_readable_with_allow_incomplete(tmp_path):
    """Check that a killed recorder leaves <output>.partial whose flushed messages read back."""
    out = tmp_path / 'bag'
    partial = out.with_name('bag' + bags.PARTIAL_SUFFIX)
    with ProcessGroup(tmp_path / 'logs') as group:
        start(group, out, duration=3.0, real_time_factor=1.0)
        wait_for(lambda: flushed_imu(partial) > 0, 30.0, 'the first flushed IMU messages')
        seen = flushed_imu(partial)
        os.killpg(group.procs['bag_recorder'].pid, signal.SIGKILL)
        assert group.wait('bag_recorder', timeout=10.0) == -signal.SIGKILL
    assert not out.exists() and partial.is_dir()
    assert 'killed' in (partial / bags.INCOMPLETE_FILE).read_text()
    with pytest.raises(bags.BagError, match=r'bag\.partial does: that recording was killed'):
        bags.bag_info(out)
    with pytest.raises(bags.BagError, match='incomplete'):
        bags.bag_info(partial)
    info = bags.bag_info(partial, allow_incomplete=True)
    assert not info.complete
    stamps = imu_stamps(partial, allow_incomplete=True)
    assert len(stamps) >= seen > 0
    assert stamps == [k * 10_000_000 for k in range(len(stamps))]


def test_a_write_failure_stops_the_recording_at_once_in_one_line(tmp_path):
    """Check a file-size limit: one error line, the bag closed with the cause, exit code 1."""
    out = tmp_path / 'bag'
    with ProcessGroup(tmp_path / 'logs') as group:
        start(group, out, duration=10.0, real_time_factor=0.0, file_size_limit=400 * 1024)
        assert group.wait('launch_sim', timeout=60.0) == 0, log(group, 'launch_sim')
        # It still counts what it receives, so it still knows when the run is over.
        wait_for(lambda: 'end marker seen and all' in log(group, 'bag_recorder'), 20.0,
                 'the recorder to count everything the marker announces')
        # The bag was closed at the failure, long before the stop.
        assert (out / 'metadata.yaml').is_file()
        group.stop('bag_recorder')
        assert group.procs['bag_recorder'].returncode == 1
        text = log(group, 'bag_recorder')
    assert 'Traceback' not in text and 'OSError' not in text, text
    errors = [line for line in text.splitlines() if line.startswith('[ERROR]')]
    assert len(errors) == 1 and '(File too large); recording stopped' in errors[0], text
    assert 'bag_recorder: FAILED: write failed: File too large; recording stopped there: ' \
        f'{out} (marked incomplete) keeps ' in text
    info = bags.bag_info(out, allow_incomplete=True)
    assert not info.complete and info.custom[bags.KEY_REASON] == 'write failed: File too large'
    note = (out / bags.INCOMPLETE_FILE).read_text()
    assert 'write failure' in note and 'killed' not in note
    count = info.topics['/imu/data_raw'].count
    assert 0 < count < 1001
    assert imu_stamps(out, allow_incomplete=True) == [k * 10_000_000 for k in range(count)]
    from rosbags.rosbag2 import Reader
    with Reader(out) as reader:
        assert sum(1 for _ in reader.messages()) == info.message_count


def spin_until(executor, predicate, timeout: float) -> bool:
    """Spin until predicate() is true or timeout seconds have passed; return predicate()."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and not predicate():
        executor.spin_once(timeout_sec=0.02)
    return predicate()


def make_recorder(context, **overrides) -> BagRecorder:
    """Build the recorder in a private context with parameter overrides."""
    return BagRecorder(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in overrides.items()])


def test_bad_configurations_are_refused_naming_the_parameter(tmp_path):
    """Check refusals: no output, an existing bag, an unknown type, an unrecorded expected."""
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(ConfigError, match="'output'.*required"):
            make_recorder(context)
        (tmp_path / 'old').mkdir()
        with pytest.raises(ConfigError, match="'output'.*old already exists"):
            make_recorder(context, output=str(tmp_path / 'old'))
        with pytest.raises(ConfigError, match="'topics'.*'sensor_msgs/msg/Imuu' is not in"):
            make_recorder(context, output=str(tmp_path / 'a'),
                          topics=['/imu:sensor_msgs/msg/Imuu'])
        with pytest.raises(ConfigError, match="'expected_from_marker': /imu/data_true not in"):
            make_recorder(context, output=str(tmp_path / 'b'),
                          topics=['imu/data_raw:sensor_msgs/msg/Imu'],
                          expected_from_marker=['imu/data_raw', 'imu/data_true'])
        with pytest.raises(ConfigError, match="'topics': 'bad name!' is not a valid topic"):
            make_recorder(context, output=str(tmp_path / 'd'),
                          topics=['bad name!:std_msgs/msg/Header'], marker_topic='')
        with pytest.raises(ConfigError, match="'storage'"):
            make_recorder(context, output=str(tmp_path / 'c'), storage='rosbag1')
        assert sorted(p.name for p in tmp_path.iterdir()) == ['old']  # nothing left behind
    finally:
        rclpy.try_shutdown(context=context)


def test_incompatible_publisher_marks_the_bag_incomplete_and_hashes_match_rclpy(tmp_path):
    """Check a best-effort publisher is reported, and bag type hashes equal rclpy's."""
    with private_graph(lambda context: make_recorder(
            context, output=str(tmp_path / 'bag'), marker_topic='',
            topics=['/x:std_msgs/msg/Header', '/y:sensor_msgs/msg/Imu'],
            expected_from_marker=['/x'])) as (rec, probe, executor):
        pub_x = probe.create_publisher(Header, '/x', QoSProfile(depth=10))
        probe.create_publisher(Imu, '/y', QoSProfile(
            depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        sub_x = rec.topics['/x'].sub
        assert spin_until(executor, lambda: pub_x.get_subscription_count() == 1 and
                          sub_x.get_publisher_count() == 1, 10.0)
        for k in range(5):
            msg = Header()
            msg.frame_id = f'm{k}'
            pub_x.publish(msg)
        assert spin_until(executor, lambda: rec.counts()['/x'] == 5 and
                          'qos:/y' in rec.problems, 10.0), (rec.counts(), rec.problems)
        complete, reason = rec.status()
        assert not complete and 'publisher of /y has a QoS incompatible' in reason
        # The RIHS01 hashes rclpy advertises are those the bags record (Jazzy definitions).
        for cls, name in ((Imu, 'sensor_msgs/msg/Imu'), (PoseStamped,
                                                         'geometry_msgs/msg/PoseStamped'),
                          (Clock, 'rosgraph_msgs/msg/Clock'), (Header, 'std_msgs/msg/Header'),
                          (DiagnosticArray, 'diagnostic_msgs/msg/DiagnosticArray')):
            topic = '/hash/' + name.replace('/', '_')
            probe.create_publisher(cls, topic, 1)
            infos = probe.get_publishers_info_by_topic(topic)
            assert [str(i.topic_type_hash) for i in infos] == [bags.type_hash(name)], name
        path = rec.close_bag()
    info = bags.bag_info(path, allow_incomplete=True)
    assert not info.complete and 'incompatible' in info.custom['auv_attitude.reason']
    assert info.topics['/x'].count == 5 and info.topics['/y'].count == 0
    assert [deserialize_message(raw, Header).frame_id
            for _, _, _, raw in bags.read_raw(path, ['/x'], allow_incomplete=True)] == \
        [f'm{k}' for k in range(5)]


def test_messages_still_queued_at_the_stop_are_recorded(tmp_path):
    """Check close_bag takes what the middleware still holds: a recorder behind loses nothing."""
    out = tmp_path / 'bag'
    with private_graph(lambda context: make_recorder(
            context, output=str(out), topics=['/t:std_msgs/msg/Header'], marker_topic='',
            expected_from_marker=[])) as (rec, probe, executor):
        pub = probe.create_publisher(Header, '/t', QoSProfile(
            depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        assert spin_until(executor, lambda: pub.get_subscription_count() == 1, 10.0)
        for i in range(300):  # published while the recorder does not spin
            pub.publish(Header(frame_id=str(i)))
        time.sleep(1.0)
        assert rec.topics['/t'].received == 0
        rec.close_bag()
        assert rec.topics['/t'].received == 300
        got = [deserialize_message(raw, Header).frame_id
               for topic, _, _, raw in bags.read_raw(out, ['/t'])]
        assert got == [str(i) for i in range(300)]


def test_a_stop_after_the_context_shut_down_still_drains_and_closes_the_bag(tmp_path):
    """Check Ctrl-C's path: the context is gone when the bag closes, the graph cannot be read."""
    out = tmp_path / 'bag'
    with private_graph(lambda context: make_recorder(
            context, output=str(out), topics=['/t:std_msgs/msg/Header'],
            expected_from_marker=[])) as (rec, probe, executor):
        pub = probe.create_publisher(Header, '/t', QoSProfile(
            depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        assert spin_until(executor, lambda: pub.get_subscription_count() == 1, 10.0)
        for i in range(50):  # nothing taken yet: the topic enters the bag during the drain
            pub.publish(Header(frame_id=str(i)))
        time.sleep(1.0)
        rclpy.try_shutdown(context=rec.context)  # what rclpy's SIGINT handler does first
        assert not rec.context.ok()
        assert rec.close_bag() == out and rec.close_error is None
    info = bags.bag_info(out, allow_incomplete=True)
    assert not info.complete
    assert info.custom['auv_attitude.reason'] == 'stopped before launch_sim/finished'
    assert info.topics['/t'].count == 50
    assert not out.with_name('bag.partial').exists()


def test_the_recorder_offers_the_storages_the_bag_writer_writes():
    """Check the parameter's choices, written out so that other nodes never import rosbags."""
    assert node_params.STORAGES == bags.STORAGES
    code = ('import sys; import auv_attitude.nodes.attitude_estimator, '
            'auv_attitude.nodes.launch_sim; print(sorted(m for m in sys.modules '
            "if m.split('.')[0] == 'rosbags' or m.startswith('auv_attitude.bags')))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == '[]', out.stdout
