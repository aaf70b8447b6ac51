# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of :mod:`auv_attitude.bags` on real files: round trips, metadata, kills and bad bags.

Messages are built and serialised with rclpy (the bytes a raw subscription hands over); no ROS
graph is needed.
"""

from pathlib import Path
import shutil
import sqlite3

from auv_attitude import bags
from auv_attitude.ros import convert, graph
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
from test_bag_recovery import run_and_kill
import yaml

pytestmark = pytest.mark.ros
EXT = {'mcap': '.mcap', 'sqlite3': '.db3'}
# What Jazzy's rclpy advertises for std_msgs/msg/Header (TopicEndpointInfo.topic_type_hash).
HEADER_RIHS01 = 'RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01'
T0 = 1_700_000_000_000_000_000  # a bag time, ns since the epoch


def imu(k: int) -> Imu:
    """Return a distinct Imu message for sample k."""
    m = Imu()
    convert.fill_imu(m, t_ns=k * 10_000_000, frame_id='imu_link', f_flu=(0.1 * k, -0.2, 9.8),
                     omega_flu=(0.01, 0.02 * k, -0.03), accel_var=(1e-4,) * 3,
                     gyro_var=(2e-5,) * 3)
    return m


def pose(k: int) -> PoseStamped:
    """Return a distinct PoseStamped message for sample k."""
    m = PoseStamped()
    c, s = np.cos(0.01 * k), np.sin(0.01 * k)
    convert.fill_pose(m, t_ns=k * 10_000_000, frame_id='odom', q_enu_flu=(s, 0.0, 0.0, c),
                      p_enu=(k, 2.0, -3.0))
    return m


def write_bag(path: Path, storage: str, n: int = 50) -> list:
    """Write n Imu + n PoseStamped + one marker; return the (topic, type, t, raw) written."""
    written = []
    with bags.BagWriter(path, storage=storage) as w:
        w.add_topic('/imu/data_raw', 'sensor_msgs/msg/Imu', qos='reliable')
        w.add_topic('/ground_truth/pose', 'geometry_msgs/msg/PoseStamped',
                    qos='reliable/volatile,best_effort/volatile')
        w.add_topic('/launch_sim/finished', 'std_msgs/msg/Header', qos='transient_local')
        for k in range(n):
            for topic, msgtype, msg in (('/imu/data_raw', 'sensor_msgs/msg/Imu', imu(k)),
                                        ('/ground_truth/pose', 'geometry_msgs/msg/PoseStamped',
                                         pose(k))):
                t = T0 + k * 10_000_000 + len(written)
                raw = serialize_message(msg)
                w.write(topic, t, raw)
                written.append((topic, msgtype, t, raw))
        marker = Header()
        marker.frame_id = graph.finished_frame_id(n)
        raw = serialize_message(marker)
        w.write('/launch_sim/finished', written[-1][2] + 1, raw)
        written.append(('/launch_sim/finished', 'std_msgs/msg/Header', written[-1][2] + 1, raw))
        w.set_info('auv_attitude.test', 'round trip')
        assert w.counts == {'/imu/data_raw': n, '/ground_truth/pose': n,
                            '/launch_sim/finished': 1}
        assert w.partial.is_dir() and (w.partial / bags.INCOMPLETE_FILE).is_file()
        assert not path.exists()
    return written


@pytest.fixture(params=bags.STORAGES)
def storage(request):
    """Run a test for each storage plugin."""
    return request.param


@pytest.fixture
def good_bag(tmp_path, storage):
    """Return a freshly written bag, its storage and what was written into it."""
    path = tmp_path / 'run'
    return path, storage, write_bag(path, storage)


def test_round_trip_gives_back_the_same_bytes_values_counts_and_times(good_bag):
    """Check that read_raw returns every message as written and bag_info describes it."""
    path, storage, written = good_bag
    assert sorted(p.name for p in path.iterdir()) == sorted(['metadata.yaml',
                                                             'run' + EXT[storage]])
    assert not path.with_name('run' + bags.PARTIAL_SUFFIX).exists()
    got = list(bags.read_raw(path))
    assert got == written
    info = bags.bag_info(path)
    assert info.storage == storage and info.complete
    assert info.topics == {'/imu/data_raw': bags.TopicInfo('sensor_msgs/msg/Imu', 50),
                           '/ground_truth/pose': bags.TopicInfo('geometry_msgs/msg/PoseStamped',
                                                                50),
                           '/launch_sim/finished': bags.TopicInfo('std_msgs/msg/Header', 1)}
    assert (info.start_ns, info.end_ns) == (written[0][2], written[-1][2])
    assert info.custom['auv_attitude.test'] == 'round trip'
    assert info.custom[bags.KEY_COMPLETE] == 'true'
    # Values: the rosbags typestore decodes what rclpy encoded, and encodes it back to the same
    # message (not always the same bytes: rclpy leaves the CDR alignment padding unspecified).
    topic, msgtype, _, raw = got[2 * 7]
    assert topic == '/imu/data_raw'
    msg = bags.deserialize(raw, msgtype)
    assert msg.header.stamp.nanosec == 70_000_000 and msg.header.frame_id == 'imu_link'
    np.testing.assert_allclose([msg.linear_acceleration.x, msg.angular_velocity.y], [0.7, 0.14])
    assert msg.orientation_covariance[0] == -1.0
    assert deserialize_message(bags.serialize(msg, msgtype), Imu) == imu(7)
    back = deserialize_message(got[2 * 7 + 1][3], PoseStamped)
    assert convert.pose_arrays(back)[0] == 70_000_000
    assert graph.finished_samples(bags.deserialize(got[-1][3], got[-1][1])) == 50
    # The storage file itself is accepted too, and a topic filter without the leading slash.
    assert bags.bag_info(path / ('run' + EXT[storage])).topics == info.topics
    only = list(bags.read_raw(path, ['launch_sim/finished']))
    assert only == written[-1:]


def test_metadata_has_what_rosbag2_needs(good_bag):
    """Check metadata.yaml: version 9, storage, files, cdr, QoS profiles, Jazzy type hashes."""
    path, storage, _ = good_bag
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9
    assert meta['storage_identifier'] == storage
    assert meta['ros_distro'] == 'jazzy'  # the message definitions' distribution
    assert meta['relative_file_paths'] == ['run' + EXT[storage]]
    assert meta['files'][0]['path'] == 'run' + EXT[storage]
    assert meta['message_count'] == 101
    assert meta['compression_mode'] == '' and meta['compression_format'] == ''
    topics = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    assert {n: t['message_count'] for n, t in topics.items()} == {
        '/imu/data_raw': 50, '/ground_truth/pose': 50, '/launch_sim/finished': 1}
    for name, entry in topics.items():
        tm = entry['topic_metadata']
        assert tm['serialization_format'] == 'cdr'
        assert tm['type_description_hash'] == bags.type_hash(tm['type'])
        assert tm['type_description_hash'].startswith('RIHS01_')
        for q in tm['offered_qos_profiles']:
            assert set(q) >= {'history', 'depth', 'reliability', 'durability', 'deadline',
                              'lifespan', 'liveliness', 'liveliness_lease_duration',
                              'avoid_ros_namespace_conventions'}
    assert topics['/launch_sim/finished']['topic_metadata']['type_description_hash'] == \
        HEADER_RIHS01
    qos = {n: [(q['reliability'], q['durability'])
               for q in t['topic_metadata']['offered_qos_profiles']] for n, t in topics.items()}
    assert qos == {'/imu/data_raw': [('reliable', 'volatile')],
                   '/ground_truth/pose': [('reliable', 'volatile'), ('best_effort', 'volatile')],
                   '/launch_sim/finished': [('reliable', 'transient_local')]}
    assert meta['custom_data'][bags.KEY_COMPLETE] == 'true'
    # Message definitions travel with the bag (other tools decode without our typestore).
    storage_file = path / ('run' + EXT[storage])
    if storage == 'mcap':
        data = storage_file.read_bytes()
        assert data.startswith(b'\x89MCAP0\r\n') and data.endswith(b'\x89MCAP0\r\n')
        assert b'ros2msg' in data and b'geometry_msgs/Vector3 angular_velocity' in data
    else:
        conn = sqlite3.connect(storage_file)
        try:
            defs = dict(conn.execute(
                'SELECT topic_type, encoded_message_definition FROM message_definitions'))
        finally:
            conn.close()
        assert 'geometry_msgs/Vector3 angular_velocity' in defs['sensor_msgs/msg/Imu']
        assert set(defs) == {t['topic_metadata']['type'] for t in topics.values()}
        conn = sqlite3.connect(storage_file)
        try:
            assert conn.execute('SELECT ros_distro FROM schema').fetchone() == ('jazzy',)
        finally:
            conn.close()


def test_existing_paths_unknown_storage_and_types_are_refused(tmp_path):
    """Check the writer's refusals, each naming the problem."""
    path = tmp_path / 'run'
    write_bag(path, 'mcap', n=2)
    with pytest.raises(bags.BagError, match='already exists'):
        bags.BagWriter(path)
    with pytest.raises(bags.BagError, match="unknown storage 'rosbag1'"):
        bags.BagWriter(tmp_path / 'other', storage='rosbag1')
    with pytest.raises(bags.BagError, match='must not end in'):
        bags.BagWriter(tmp_path / 'x.partial')
    w = bags.BagWriter(tmp_path / 'other')
    with pytest.raises(bags.BagError, match="'sensor_msgs/msg/Imuu' is not in the ROS 2 Jazzy"):
        w.add_topic('/imu', 'sensor_msgs/msg/Imuu')
    with pytest.raises(bags.BagError, match='fully qualified'):
        w.add_topic('imu', 'sensor_msgs/msg/Imu')
    with pytest.raises(bags.BagError, match="QoS 'fast' not understood"):
        w.add_topic('/imu', 'sensor_msgs/msg/Imu', qos='fast')
    w.add_topic('/imu', 'sensor_msgs/msg/Imu')
    for msgtype in ('std_msgs/msg/Header', 'sensor_msgs/msg/Imu'):
        with pytest.raises(bags.BagError, match=r'/imu was already added \(as sensor_msgs'):
            w.add_topic('/imu', msgtype)
    with pytest.raises(bags.BagError, match="topic '/nope' was not added"):
        w.write('/nope', 1, b'')
    with pytest.raises(bags.BagError, match='non-negative int'):
        w.write('/imu', -5, serialize_message(Imu()))
    with pytest.raises(bags.BagError, match='set by close'):
        w.set_info(bags.KEY_COMPLETE, 'true')
    # A second writer cannot take over a .partial that exists (running or killed).
    with pytest.raises(bags.BagError, match='other.partial already exists'):
        bags.BagWriter(tmp_path / 'other')
    assert w.close() == tmp_path / 'other'
    assert w.close() == tmp_path / 'other'  # closing twice is harmless
    with pytest.raises(bags.BagError, match='already closed'):
        w.write('/imu', 1, serialize_message(Imu()))
    # overwrite replaces the old bag only when the new one is closed.
    w = bags.BagWriter(path, overwrite=True)
    assert bags.bag_info(path).topics['/imu/data_raw'].count == 2
    w.add_topic('/only', 'std_msgs/msg/Header')
    w.write_msg('/only', 5, bags.message_class('std_msgs/msg/Header')(
        stamp=bags.message_class('builtin_interfaces/msg/Time')(sec=1, nanosec=2),
        frame_id='f'))
    w.close()
    info = bags.bag_info(path)
    assert list(info.topics) == ['/only'] and info.start_ns == info.end_ns == 5
    assert not any(p.name.startswith('run.') for p in tmp_path.iterdir())


def test_an_exception_inside_with_closes_the_bag_marked_incomplete(tmp_path, storage):
    """Check that leaving `with` by an exception gives a readable bag marked incomplete."""
    path = tmp_path / 'run'
    with pytest.raises(ValueError, match='sensor unplugged'):
        with bags.BagWriter(path, storage=storage) as w:
            w.add_topic('/imu', 'sensor_msgs/msg/Imu')
            for k in range(5):
                w.write('/imu', T0 + k, serialize_message(imu(k)))
            raise ValueError('sensor unplugged')
    with pytest.raises(bags.BagError, match='marked incomplete.*ValueError: sensor unplugged'):
        bags.bag_info(path)
    with pytest.raises(bags.BagError, match='allow_incomplete'):
        bags.read_raw(path)
    info = bags.bag_info(path, allow_incomplete=True)
    assert not info.complete and info.topics['/imu'].count == 5
    assert info.custom[bags.KEY_COMPLETE] == 'false'
    assert 'sensor unplugged' in (path / bags.INCOMPLETE_FILE).read_text()
    assert len(list(bags.read_raw(path, allow_incomplete=True))) == 5


CHILD = r"""
from auv_attitude import bags
from auv_attitude.ros import convert
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu
import sys, time
w = bags.BagWriter(sys.argv[1], storage=sys.argv[2], flush_every=10, flush_period=3600.0)
w.add_topic('/imu', 'sensor_msgs/msg/Imu')
for k in range(int(sys.argv[3])):
    m = Imu()
    convert.set_stamp(m.header.stamp, k)
    w.write('/imu', 1000 + k, serialize_message(m))
print('written', flush=True)
time.sleep(120)
"""


def killed_recording(tmp_path: Path, storage: str, n: int) -> Path:
    """Write n messages in a child process, SIGKILL it; return the final bag path."""
    path = tmp_path / 'run'
    run_and_kill(CHILD, str(path), storage, str(n))
    return path


def test_a_killed_writer_leaves_a_partial_bag_readable_with_allow_incomplete(tmp_path, storage):
    """Check SIGKILL: .partial with INCOMPLETE.txt, refused by default, flushed part readable."""
    path = killed_recording(tmp_path, storage, 95)
    partial = path.with_name('run' + bags.PARTIAL_SUFFIX)
    assert not path.exists() and partial.is_dir()
    assert 'killed' in (partial / bags.INCOMPLETE_FILE).read_text()
    assert not (partial / 'metadata.yaml').exists()
    with pytest.raises(bags.BagError, match=r'does not exist, but .*run\.partial does.*killed'):
        bags.bag_info(path)
    with pytest.raises(bags.BagError, match=r'incomplete.*killed.*allow_incomplete=True'):
        bags.bag_info(partial)
    with pytest.raises(bags.BagError, match='incomplete'):
        bags.read_raw(partial)
    info = bags.bag_info(partial, allow_incomplete=True)
    assert not info.complete and info.storage == storage
    assert info.topics['/imu'].msgtype == 'sensor_msgs/msg/Imu'
    got = list(bags.read_raw(partial, allow_incomplete=True))
    # Flushed every 10 messages: the first 90 survive the kill, in order, byte for byte.
    assert len(got) == info.topics['/imu'].count == 90
    for k, (topic, msgtype, t, raw) in enumerate(got):
        assert (topic, msgtype, t) == ('/imu', 'sensor_msgs/msg/Imu', 1000 + k)
        assert convert.stamp_to_ns(deserialize_message(raw, Imu).header.stamp) == k
    assert (info.start_ns, info.end_ns) == (1000, 1089)


def test_a_record_cut_by_the_kill_is_dropped_not_fatal(tmp_path):
    """Check that a partly written last mcap record loses that record only."""
    path = killed_recording(tmp_path, 'mcap', 95)
    storage_file = path.with_name('run' + bags.PARTIAL_SUFFIX) / 'run.mcap'
    data = storage_file.read_bytes()
    before = list(bags.read_raw(storage_file, allow_incomplete=True))
    for cut in (7, 1000):  # inside the last message index; inside the last chunk
        storage_file.write_bytes(data[:-cut])
        after = list(bags.read_raw(storage_file, allow_incomplete=True))
        assert after == before[:len(after)]
        # A chunk holds the 10 messages of one flush: all of it or none of it is readable.
        assert len(after) == (90 if cut == 7 else 80)


def corrupt(path: Path, storage: str, tmp_path: Path, name: str, edit) -> Path:
    """Copy a bag and apply edit(copy_dir, storage_file)."""
    copy = tmp_path / name
    shutil.copytree(path, copy)
    edit(copy, copy / ('run' + EXT[storage]))
    return copy


def test_bad_bags_are_refused_with_a_message_naming_the_problem(good_bag, tmp_path):
    """Check zero-byte, truncated, garbage-metadata, wrong-type and missing bags."""
    path, storage, _ = good_bag

    def expect(bag, pattern):
        with pytest.raises(bags.BagError, match=pattern) as err:
            bags.bag_info(bag)
        assert str(bag) in str(err.value)
        with pytest.raises(bags.BagError, match=pattern):
            bags.read_raw(bag, allow_incomplete=True)

    expect(tmp_path / 'nothing', 'does not exist')
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    expect(empty, r'empty file \(0 bytes\)')
    expect(corrupt(path, storage, tmp_path, 'zero', lambda d, f: f.write_bytes(b'')),
           r'storage file run\.\w+ is empty \(0 bytes\)')
    data = (path / ('run' + EXT[storage])).read_bytes()
    for cut in (len(data) // 2, len(data) - 10):
        expect(corrupt(path, storage, tmp_path, f'cut{cut}',
                       lambda d, f, c=cut: f.write_bytes(data[:c])), 'truncated')

    def edit_meta(old, new):
        def edit(d, f):
            meta = d / 'metadata.yaml'
            meta.write_text(meta.read_text().replace(old, new))
        return edit

    expect(corrupt(path, storage, tmp_path, 'garbage',
                   lambda d, f: (d / 'metadata.yaml').write_text('{{: [unclosed')),
           'metadata.yaml cannot be parsed')
    expect(corrupt(path, storage, tmp_path, 'notmeta',
                   lambda d, f: (d / 'metadata.yaml').write_text('just: a mapping\n')),
           'metadata.yaml is not rosbag2 metadata')
    expect(corrupt(path, storage, tmp_path, 'nometa', lambda d, f: (d / 'metadata.yaml').unlink()),
           'metadata.yaml is missing')
    expect(corrupt(path, storage, tmp_path, 'badtype',
                   edit_meta('sensor_msgs/msg/Imu', 'sensor_msgs/msg/Imuu')),
           r"type 'sensor_msgs/msg/Imuu' is not in the ROS 2 Jazzy typestore")

    def other_type(d, f):
        meta = d / 'metadata.yaml'
        tree = yaml.safe_load(meta.read_text())
        for t in tree['rosbag2_bagfile_information']['topics_with_message_count']:
            if t['topic_metadata']['name'] == '/imu/data_raw':
                t['topic_metadata']['type'] = 'std_msgs/msg/Header'
                t['topic_metadata']['type_description_hash'] = bags.type_hash(
                    'std_msgs/msg/Header')
        meta.write_text(yaml.safe_dump(tree))

    expect(corrupt(path, storage, tmp_path, 'othertype', other_type),
           r'says /imu/data_raw is std_msgs/msg/Header but run\.\w+ stores sensor_msgs/msg/Imu')
    expect(corrupt(path, storage, tmp_path, 'badhash',
                   edit_meta(bags.type_hash('sensor_msgs/msg/Imu'), 'RIHS01_' + '0' * 64)),
           "differs from ROS 2 Jazzy's")
    expect(corrupt(path, storage, tmp_path, 'badstorage',
                   edit_meta(f'storage_identifier: {storage}', 'storage_identifier: rosbag1')),
           "unknown storage 'rosbag1'")
    expect(corrupt(path, storage, tmp_path, 'badcount',
                   edit_meta('message_count: 50', 'message_count: 51')),
           'says 51 messages on .* holds 50')
    with pytest.raises(bags.BagError, match=r'has no topic /nope; it has /ground_truth/pose'):
        bags.read_raw(path, ['/nope'])


def test_message_helpers():
    """Check message_class / serialize / deserialize against rclpy and their errors."""
    cls = bags.message_class('geometry_msgs/msg/PoseStamped')
    time_cls = bags.message_class('builtin_interfaces/msg/Time')
    header_cls = bags.message_class('std_msgs/msg/Header')
    point = bags.message_class('geometry_msgs/msg/Point')(x=1.0, y=2.0, z=3.0)
    quat = bags.message_class('geometry_msgs/msg/Quaternion')(x=0.0, y=0.0, z=0.0, w=1.0)
    msg = cls(header=header_cls(stamp=time_cls(sec=4, nanosec=5), frame_id='odom'),
              pose=bags.message_class('geometry_msgs/msg/Pose')(position=point,
                                                                orientation=quat))
    raw = bags.serialize(msg, 'geometry_msgs/msg/PoseStamped')
    back = deserialize_message(raw, PoseStamped)
    assert convert.pose_arrays(back)[0] == 4_000_000_005 and back.pose.position.y == 2.0
    assert bags.deserialize(serialize_message(back), 'geometry_msgs/msg/PoseStamped') == msg
    with pytest.raises(bags.BagError, match="'nav_msgs/msg/Nope' is not in"):
        bags.message_class('nav_msgs/msg/Nope')
    with pytest.raises(bags.BagError, match='cannot decode 3 bytes as sensor_msgs/msg/Imu'):
        bags.deserialize(b'\x00\x01\x00', 'sensor_msgs/msg/Imu')
    assert [(q.reliability.name, q.durability.name) for q in bags.parse_qos(
        'transient_local, best_effort')] == [('RELIABLE', 'TRANSIENT_LOCAL'),
                                             ('BEST_EFFORT', 'VOLATILE')]
    assert bags.parse_qos('') == []


def test_a_bag_without_messages_is_valid_and_keeps_its_topics(tmp_path, storage):
    """Check an empty recording: topics with zero counts, times 0, complete."""
    path = tmp_path / 'run'
    with bags.BagWriter(path, storage=storage) as w:
        w.add_topic('/imu', 'sensor_msgs/msg/Imu')
    info = bags.bag_info(path)
    assert info.complete and info.topics == {'/imu': bags.TopicInfo('sensor_msgs/msg/Imu', 0)}
    assert (info.start_ns, info.end_ns, info.message_count) == (0, 0, 0)
    assert list(bags.read_raw(path)) == []
