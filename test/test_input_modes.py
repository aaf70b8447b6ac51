# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The estimator's two input modes (``node.input_mode``): low_latency and low_cpu.

* The CDR reader and writers (:mod:`auv_attitude.ros.cdr`) against rclpy's serialiser, for
  frame ids of every length up to a few alignments, and the messages they leave to rclpy.
* One input stream (good samples, NaN samples and covariances, repeated and backwards stamps,
  a gap, a restart, frame ids of several lengths, messages only rclpy's deserialiser reads,
  malformed messages, a gain changed half-way) through a node in each mode, on real rclpy:
  every message on all four outputs is the same, field for field and double for double; the
  counters, /diagnostics and the closing report agree, except that only low_cpu sees (and
  counts) the malformed messages; nothing published is NaN; ``imu/data``'s rate is the
  input's less the bias ``improved`` removes (``publish_corrected_rate``) in both.
* A wrong ``node.input_mode`` or ``node.period`` is refused at start, in one line.
"""

from pathlib import Path
import struct
import subprocess
import sys
import time

from auv_attitude.core.estimation.stream import StreamResult
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.ros import cdr, convert, estimates, graph
from auv_attitude.ros.node_params import FrameParams, LAUNCH_START
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from ros_graph import private_graph, simulated_stream
from sensor_msgs.msg import Imu

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
OUTPUTS = {t.name: t.msg_class() for t in graph.ESTIMATOR_OUTPUTS}
FRAMES = ('', 'a', 'imu', 'imu_lin', 'imu_link', 'imu_link_1', 'imu_link_front_12345',
          'capteur_inertiel_\u00e9\u00e8')


def imu_bytes(t_ns, f, w, frame_id='imu_link', accel_var=1e-4) -> bytes:
    """Return the CDR bytes of an IMU driver's message (rclpy's serialiser)."""
    msg = Imu()
    convert.fill_imu(msg, t_ns=int(t_ns), frame_id=frame_id, f_flu=f, omega_flu=w,
                     accel_var=np.full(3, accel_var), gyro_var=np.full(3, 1e-5))
    return serialize_message(msg)


def _layout(raw: bytes, byte_order: str = '<') -> tuple[int, int]:
    """Return (end of the frame_id, start of the doubles) of a message with a Header."""
    (length,) = struct.unpack_from(byte_order + 'I', raw, 12)
    end = 16 + length
    return end, 4 + ((end - 4 + 7) & ~7)


def big_endian(raw: bytes) -> bytes:
    """Re-encode a little-endian Imu as big-endian CDR (valid; only rclpy reads it)."""
    sec, nanosec, length = struct.unpack_from('<iII', raw, 4)
    end, start = _layout(raw)
    doubles = struct.unpack_from('<37d', raw, start)
    return (b'\x00\x00\x00\x00' + struct.pack('>iII', sec, nanosec, length) + raw[16:end]
            + bytes(start - end) + struct.pack('>37d', *doubles))


def canonical(raw: bytes) -> bytes:
    """Return the bytes of a published message with its padding zeroed (Fast CDR leaves junk)."""
    end, start = _layout(raw)
    return raw[:end] + bytes(start - end) + raw[start:]


@pytest.fixture(scope='module')
def stream():
    """Return 3 s of one simulated launch: stamps (ns), f and omega in FLU."""
    return simulated_stream()


# ---------------------------------------------------------------------------------------------
# The CDR reader and writers against rclpy's serialiser


@pytest.mark.parametrize('frame_id', FRAMES)
def test_the_cdr_reader_reads_what_rclpy_writes(frame_id):
    f, w = np.array([0.1, -0.2, 9.7]), np.array([1e-3, -2e-3, 3e-3])
    raw = imu_bytes(-1_500_000_001, f, w, frame_id=frame_id, accel_var=2e-4)
    msg = cdr.decode_imu(raw + b'\x01\x02\x03\x04')  # bytes after the message are ignored
    ref = deserialize_message(raw, Imu)
    assert msg.t_ns == convert.stamp_to_ns(ref.header.stamp) == -1_500_000_001
    assert msg.f_flu == tuple(f) and msg.omega_flu == tuple(w)
    cov = msg.covariances()
    assert cov['linear_acceleration_covariance'] == tuple(ref.linear_acceleration_covariance)
    assert cov['angular_velocity_covariance'] == tuple(ref.angular_velocity_covariance)


@pytest.mark.parametrize('frame_id', FRAMES)
@pytest.mark.parametrize('valid', [True, False])
def test_the_cdr_writers_write_what_the_message_path_publishes(frame_id, valid):
    raw = imu_bytes(1_234_567_890_123, np.array([0.1, -0.2, 9.7]), np.array([1e-3, 0, 0]),
                    frame_id=frame_id)
    # a non-finite input covariance is passed on as unknown, by both paths
    patched = bytearray(raw)
    struct.pack_into('<d', patched, _layout(raw)[1] + 8 * cdr.LINEAR_ACCELERATION_COV + 16,
                     float('nan'))
    raw = bytes(patched)
    q = np.array([0.1, -0.2, 0.3, 0.9])
    res = StreamResult(q_enu_flu=q / np.linalg.norm(q), euler_enu=np.array([0.01, -0.02, 1.5]),
                       valid=valid, w_accel=0.25, w_gyro=0.75, maneuver=2, reset=None,
                       gyro_bias_flu=np.array([1e-3, -2e-3, 3e-3]))
    out = estimates.OutputFrames.of(FrameParams(fixed_frame=frame_id or 'odom'), 'improved')
    cov = np.diag([4e-4, 5e-4, 0.3]).reshape(9) if valid else None
    msg = cdr.decode_imu(raw)
    values = estimates.estimate_values(res, out, cov, graph.ESTIMATOR_OUTPUT_NAMES,
                                       msg.covariances(), None, msg.omega_flu)
    got = cdr.estimate_bytes(msg, values, {})
    want = estimates.estimate_messages(deserialize_message(raw, Imu), res, out, cov,
                                       graph.ESTIMATOR_OUTPUT_NAMES)
    assert sorted(got) == sorted(want) == sorted(
        graph.ESTIMATOR_OUTPUT_NAMES if valid else [estimates.IMU, estimates.WEIGHTS])
    for name, message in want.items():
        assert canonical(got[name]) == canonical(serialize_message(message)), name
        assert deserialize_message(got[name], type(message)) == message, name
    imu = deserialize_message(got[estimates.IMU], Imu)
    assert list(imu.linear_acceleration_covariance) == [0.0] * 9  # unknown
    assert imu.orientation_covariance[0] == (4e-4 if valid else -1.0)


def _frame(raw: bytes, name: bytes, length: int | None = None) -> bytes:
    """Return ``raw`` with the frame_id bytes ``name`` and length field ``length``."""
    end, start = _layout(raw)
    head = raw[:12] + struct.pack('<I', len(name) if length is None else length) + name
    return head + bytes(-(len(head) - 4) % 8) + raw[start:]


def odd_messages(raw: bytes) -> dict:
    """Return {case: bytes} of messages the CDR reader leaves to rclpy (valid or not)."""
    return {'big_endian': big_endian(raw),
            'no_final_nul': _frame(raw, b'imu_linkX'),
            'inner_nul': _frame(raw, b'im\x00u_link\x00'),
            'not_utf8': _frame(raw, b'\xff\xfeu_link\x00'),
            'empty_string': _frame(raw, b''),
            'truncated': raw[:200],
            'short': raw[:10],
            'string_too_long': _frame(raw, b'imu_link\x00', length=10_000)}


def test_messages_the_reader_leaves_alone_are_exactly_those_it_cannot_be_sure_of(stream):
    t_ns, f, w = stream
    for case, raw in odd_messages(imu_bytes(t_ns[0], f[0], w[0])).items():
        assert cdr.decode_imu(raw) is None, case


# ---------------------------------------------------------------------------------------------
# One stream through both modes


def input_stream(stream) -> tuple[list, list, int]:
    """Return (first half, second half) of the test stream as CDR bytes, and the malformed."""
    t_ns, f, w = stream

    def sample(k, **kw):
        return imu_bytes(t_ns[k], f[k], w[k], frame_id=FRAMES[k % len(FRAMES)], **kw)

    nan_f, inf_w = f[60].copy(), w[62].copy()
    nan_f[1], inf_w[0] = np.nan, np.inf
    first = [sample(k) for k in range(50)]
    first += [imu_bytes(t_ns[50], f[50], w[50], accel_var=np.nan),  # covariance -> unknown
              imu_bytes(t_ns[60], nan_f, w[60]),  # non-finite: skipped
              imu_bytes(t_ns[61], f[61], w[61]),
              imu_bytes(t_ns[61], f[61], w[61]),  # repeated stamp: skipped
              imu_bytes(t_ns[55], f[55], w[55]),  # backwards: skipped
              imu_bytes(t_ns[62], f[62], inf_w),  # non-finite gyro: skipped
              imu_bytes(t_ns[63], np.zeros(3), w[63])]  # dead accelerometer: skipped
    odd = odd_messages(sample(64))
    malformed = [odd.pop(case) for case in ('truncated', 'short', 'string_too_long')]
    k = 64
    for raw in odd.values():  # valid messages that rclpy's deserialiser reads
        first.append(_restamp(raw, t_ns[k]))
        k += 1
    first += malformed
    first += [sample(j) for j in range(k, 150)]
    second = [sample(j) for j in range(150, 200)]
    second += [imu_bytes(t_ns[j] + 2_000_000_000, f[j], w[j]) for j in range(200, 230)]  # gap
    second += [sample(j) for j in range(0, 40)]  # restarted stream
    return first, second, len(malformed)


def _restamp(raw: bytes, t_ns: int) -> bytes:
    order = '<' if raw[1] == 1 else '>'
    out = bytearray(raw)
    struct.pack_into(order + 'iI', out, 4, *divmod(int(t_ns), 1_000_000_000))
    return bytes(out)


def run_mode(mode: str, first: list, second: list) -> dict:
    """Publish the stream (bytes) into a node in ``mode``; return everything that came out."""
    overrides = {'node.reliability': 'reliable', 'node.depth': 5000, 'node.input_mode': mode,
                 'node.max_batch': 16, 'method': 'improved', **LAUNCH_START}  # a launch
    got = {name: [] for name in OUTPUTS}
    diagnostics = []
    with private_graph(lambda context: AttitudeEstimator(
            context=context,
            cli_args=['--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml')],
            parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])) as (
                node, probe, executor):
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, depth=1000)
        pub = probe.create_publisher(Imu, graph.ESTIMATOR_INPUT.name, qos)
        for name, msg_type in OUTPUTS.items():
            probe.create_subscription(msg_type, name, got[name].append, qos, raw=True)
        probe.create_subscription(DiagnosticArray, graph.DIAGNOSTICS.name, diagnostics.append,
                                  10)

        def spin_until(cond, timeout=30.0):
            deadline = time.monotonic() + timeout
            while not cond() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
            assert cond(), mode

        spin_until(lambda: pub.get_subscription_count() == 1 and all(
            p.get_subscription_count() == 1 for p in node.pubs.values()))
        expected = 0
        for half in (first, second):
            before = len(got[estimates.IMU])
            for raw in half:
                pub.publish(raw)
            expected += sum(cdr.decode_imu(r) is not None or r[1] == 0 for r in half)
            # every message is handled before the next half (or the gain change) goes in
            spin_until(lambda: node.stream.guard.counts['accepted'] + sum(
                node.stream.rejects().values()) > before and _settled(node, got, executor))
            if half is first:
                result = node.set_parameters([Parameter('improved_velocity_floor', value=0.03)])
                assert result[0].successful
        diagnostics.clear()
        spin_until(lambda: diagnostics, timeout=5.0)
        return {'outputs': got, 'counts': dict(node.stream.counts),
                'missing': node.stream.missing, 'summary': node.summary(),
                'estimated': node.estimated,
                'diagnostics': {kv.key: kv.value for kv in diagnostics[-1].status[0].values},
                'wakeups': None if node.input is None else node.input.wakeups}


def _settled(node, got, executor) -> bool:
    """Return whether no output arrived for 0.5 s."""
    count = sum(map(len, got.values()))
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)
    return sum(map(len, got.values())) == count


def _finite(msg) -> bool:
    values = []
    for field in ('orientation', 'vector', 'pose'):
        sub = getattr(msg, field, None)
        if sub is not None:
            values += ([sub.position.x, sub.position.y, sub.position.z, sub.orientation.x,
                        sub.orientation.y, sub.orientation.z, sub.orientation.w]
                       if field == 'pose' else [sub.x, sub.y, sub.z] + (
                           [sub.w] if field == 'orientation' else []))
    for field in ('orientation_covariance', 'angular_velocity_covariance',
                  'linear_acceleration_covariance'):
        values += list(getattr(msg, field, ()))
    return bool(values) and all(np.isfinite(values))


def test_both_modes_publish_the_same_messages_and_count_alike(stream):
    first, second, malformed = input_stream(stream)
    fast = run_mode('low_latency', first, second)
    low = run_mode('low_cpu', first, second)
    assert low['wakeups'] > 0 and fast['wakeups'] is None
    for name, msg_type in OUTPUTS.items():
        a, b = fast['outputs'][name], low['outputs'][name]
        assert len(a) == len(b) > 0, name
        assert [canonical(x) for x in a] == [canonical(y) for y in b], name
        msgs = [deserialize_message(y, msg_type) for y in b]
        assert msgs == [deserialize_message(x, msg_type) for x in a], name
        assert all(map(_finite, msgs)), f'{name}: a NaN was published'
    imu = [deserialize_message(y, Imu) for y in low['outputs'][estimates.IMU]]
    # the NaN covariance went out as unknown; the frames read by rclpy went out as it read them
    assert list(imu[50].linear_acceleration_covariance) == [0.0] * 9  # unknown
    assert [m.header.frame_id for m in imu[51:57]] == [
        'imu_link', FRAMES[0], 'imu_linkX', 'im', '\ufffd\ufffdu_link', '']
    # the counters agree, but malformed messages reach only the low_cpu mode (counted there)
    want = dict(fast['counts'], nonfinite=fast['counts']['nonfinite'] + malformed)
    assert low['counts'] == want
    assert fast['counts']['nonfinite'] == 2 and fast['counts']['duplicate'] == 1
    assert fast['counts']['backwards'] == 1 and fast['counts']['zero_norm'] == 1
    assert fast['counts']['resets'] == 2 and low['missing'] == fast['missing'] > 0
    assert low['estimated'] == fast['estimated'] == len(imu)
    # imu/data's rate is the input's less the bias improved removes (publish_corrected_rate)
    bias = {}
    for y in low['outputs'][estimates.GYRO_BIAS]:  # the first of each stamp (a restart repeats)
        m = deserialize_message(y, OUTPUTS[estimates.GYRO_BIAS])
        bias.setdefault(convert.stamp_to_ns(m.header.stamp), m.vector)
    raw = {}
    for r in first:
        if cdr.decode_imu(r) is not None:
            m = cdr.decode_imu(r)
            raw.setdefault(m.t_ns, m.omega_flu)
    checked = 0
    for m in imu[:140]:  # the first half, before the restart repeats stamps
        t_ns = convert.stamp_to_ns(m.header.stamp)
        if t_ns in bias and t_ns in raw:
            b, w = bias[t_ns], m.angular_velocity
            assert (w.x, w.y, w.z) == (raw[t_ns][0] - b.x, raw[t_ns][1] - b.y,
                                       raw[t_ns][2] - b.z)
            checked += 1
    # (improved holds its bias prior through a launch's first seconds, so the bias is its prior
    # here; test_robot_conventions checks a bias the filter has learned at rest)
    assert checked > 50
    assert low['summary'] == fast['summary'].replace(
        f"'nonfinite': {fast['counts']['nonfinite']}", f"'nonfinite': {want['nonfinite']}")
    assert low['diagnostics'] == dict(fast['diagnostics'], nonfinite=str(want['nonfinite']))


# ---------------------------------------------------------------------------------------------
# Start-up refusals


@pytest.mark.parametrize('override, named', [('node.input_mode:=fast', 'node.input_mode'),
                                             ('node.period:=0.0', 'node.period')])
def test_a_wrong_input_mode_or_period_is_refused_in_one_line(override, named):
    proc = subprocess.run([sys.executable, '-m', 'auv_attitude.nodes.attitude_estimator',
                           '--ros-args', '-p', override], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, stdin=subprocess.DEVNULL)
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert proc.returncode == 2, lines[-20:]
    assert len(lines) == 1 and 'Traceback' not in proc.stderr, lines[:20]
    assert named in lines[0] and lines[0].startswith('attitude_estimator: invalid parameter')
