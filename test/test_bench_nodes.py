# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Smoke tests of the node benchmark (:mod:`auv_attitude.bench.bench_nodes`) and its bare relay.

The bookkeeping (loss, duplicates, latency, memory slope) is checked on synthetic numbers;
the driver runs once end to end at a low rate for about a second per node.  Nothing here
asserts a wall-clock figure: the benchmark reports, it does not judge speed.
"""

import json
import math
from pathlib import Path
import subprocess
import sys
import time

from auv_attitude.bench import cases as bench_cases
from auv_attitude.bench import receiver as bench_receiver
from auv_attitude.bench import report as bench_report
from auv_attitude.bench import stats as bench_stats
from auv_attitude.bench.imu_relay import ImuRelay
from auv_attitude.ros import convert
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

ROOT = Path(__file__).resolve().parents[1]


def test_stream_stats_counts_losses_duplicates_and_reordering():
    """Check loss, duplicate and out-of-order counts and the latency of a known stream."""
    stamps = np.arange(10, dtype=np.int64) * 1_000_000 + 10 ** 18
    # Messages 3 and 7 lost, message 5 arrives twice, 8 and 9 swapped.
    got = stamps[[0, 1, 2, 4, 5, 5, 6, 9, 8]]
    latency_ns = np.array([1, 1, 1, 1, 1, 3, 1, 1, 1]) * 1_000_000
    stats = bench_stats.stream_stats(10, got, got + latency_ns)
    assert stats['received'] == 9
    assert stats['unique'] == 8
    assert stats['lost'] == 2
    assert stats['duplicates'] == 1
    assert stats['out_of_order'] == 1
    assert stats['loss_fraction'] == pytest.approx(0.2)
    assert stats['latency_p50_ms'] == pytest.approx(1.0)
    assert stats['latency_max_ms'] == pytest.approx(3.0)


def test_stream_stats_without_loss_and_with_nothing_received():
    """Check that a complete stream reports zero loss and an empty one loses everything."""
    stamps = np.arange(50, dtype=np.int64) * 2_000_000
    full = bench_stats.stream_stats(50, stamps, stamps + 500_000)
    assert (full['lost'], full['duplicates'], full['out_of_order']) == (0, 0, 0)
    assert full['loss_fraction'] == 0.0
    assert full['latency_p99_ms'] == pytest.approx(0.5)
    empty = bench_stats.stream_stats(50, [], [])
    assert empty['lost'] == 50 and empty['loss_fraction'] == 1.0
    assert math.isnan(empty['latency_p50_ms'])
    with pytest.raises(ValueError):
        bench_stats.stream_stats(3, [1, 2, 3], [1, 2])


def test_tail_lag_shows_a_node_that_falls_behind():
    """Check that a latency growing over the stream (a filling queue) shows in the tail lag."""
    stamps = np.arange(1000, dtype=np.int64) * 1_000_000
    growing = np.linspace(0.5, 200.0, 1000) * 1e6
    stats = bench_stats.stream_stats(1000, stamps, stamps + growing.astype(np.int64))
    assert stats['lost'] == 0
    assert stats['tail_lag_ms'] > 150.0 > stats['latency_p50_ms']


def test_rss_profile_measures_the_growth_per_message():
    """Check the memory slope: 1 MiB per 100k messages is 1024 kB, a flat trace is 0."""
    t = np.linspace(0.0, 100.0, 501)
    rate = 1000.0
    growing = 50 * 2 ** 20 + t * rate / 1e5 * 2 ** 20
    prof = bench_stats.rss_profile(t, growing, t_start=0.0, t_end=100.0, rate_hz=rate)
    assert prof['slope_kb_per_100k'] == pytest.approx(1024.0, rel=1e-6)
    assert prof['rss_start_mb'] == pytest.approx(50.0)
    assert prof['rss_end_mb'] == pytest.approx(51.0)
    flat = bench_stats.rss_profile(t, np.full_like(t, 60 * 2 ** 20), t_start=0.0, t_end=100.0,
                                   rate_hz=rate)
    assert flat['slope_kb_per_100k'] == pytest.approx(0.0, abs=1e-9)
    assert flat['rss_middle_mb'] == pytest.approx(60.0)


def test_summary_takes_the_majority_of_repeats_and_pairs_each_repeat_with_its_relay():
    """Check the highest sustained rates, their ratio and the paired CPU ratio."""
    def case(node, rate, rep, ok, cpu):
        return bench_cases.CaseResult(node=node, rate_hz=rate, samples=10, repeat=rep,
                                      sustained=ok, cpu_us_per_msg=cpu, latency_p50_ms=1.0,
                                      latency_p99_ms=2.0)
    cases = [case('relay', 1000.0, r, True, 400.0) for r in range(3)]
    cases += [case('relay', 2000.0, r, r < 2, 300.0) for r in range(3)]      # 2 of 3
    cases += [case('weighted', 1000.0, r, r > 0, 400.0 * (r + 1)) for r in range(3)]
    cases += [case('weighted', 2000.0, r, r == 0, 900.0) for r in range(3)]  # 1 of 3
    cases += [case('relay_batched', rate, r, True, 300.0) for rate in (1000.0, 4000.0)
              for r in range(3)]
    summary = bench_report.summarize(cases)
    assert summary['highest_sustained_hz'] == {'relay': 2000.0, 'weighted': 1000.0,
                                               'relay_batched': 4000.0}
    weighted = summary['methods']['weighted']
    assert weighted['rate_ratio'] == pytest.approx(0.5)
    assert weighted['rate_ratio_batched_relay'] == pytest.approx(0.25)
    assert summary['methods']['relay_batched']['rate_ratio'] == pytest.approx(2.0)
    assert 'rate_ratio_batched_relay' not in summary['methods']['relay_batched']
    assert weighted['per_rate']['1000']['cpu_ratio'] == pytest.approx(2.0)  # median of 1, 2, 3
    assert weighted['per_rate']['2000']['both_sustained'] == 1
    assert ('weighted / relay: rate ratio 0.50; / relay_batched: 0.25'
            in bench_report.format_table(cases, summary))


def test_node_commands_use_the_same_qos_for_relay_and_estimator():
    """Check the node commands: the same QoS overrides, the shipped config, the method."""
    relay = bench_cases.node_argv('relay', namespace='/b')
    est = bench_cases.node_argv('improved', namespace='/b')
    qos = ['node.reliability:=reliable', f'node.depth:={bench_cases.NODE_DEPTH}', '__ns:=/b']
    for argv in (relay, est):
        assert all(q in argv for q in qos), argv
    assert 'auv_attitude.bench.imu_relay' in relay
    assert 'node.max_batch:=1' in relay  # the plain relay: one message per callback
    batched = bench_cases.node_argv('relay_batched', namespace='/b')
    assert all(q in batched for q in qos) and not any('max_batch' in a for a in batched)
    assert 'method:=improved' in est
    assert est[est.index('--params-file') + 1].endswith('attitude_estimator.yaml')
    variant = bench_cases.node_argv('gyro+cand', namespace='/b', variants={'cand': ['x', 'y']})
    assert variant[:2] == ['x', 'y'] and 'method:=gyro' in variant
    with pytest.raises(ValueError):
        bench_cases.node_argv('kalman', namespace='/b')


def test_an_input_mode_case_runs_the_estimator_with_that_mode_and_period():
    """Check '<method>:low_cpu': the estimator's command with node.input_mode and node.period."""
    plain = bench_cases.node_argv('improved', namespace='/b', period=0.004)
    low = bench_cases.node_argv(bench_cases.node_name('improved', 'low_cpu'), namespace='/b',
                                period=0.004)
    assert bench_cases.node_name('improved', 'low_latency') == 'improved'
    assert not any('input_mode' in a or 'node.period' in a for a in plain)
    assert low == plain + ['-p', 'node.input_mode:=low_cpu', '-p', 'node.period:=0.004']
    variant = bench_cases.node_argv('gyro+cand:low_cpu', namespace='/b',
                                    variants={'cand': ['x', 'y']})
    assert variant[:2] == ['x', 'y'] and variant[-2:] == ['-p', 'node.input_mode:=low_cpu']
    with pytest.raises(ValueError, match='input mode'):
        bench_cases.node_argv('improved:fast', namespace='/b')


@pytest.mark.parametrize('frame', ['imu_link', 'bench_warmup', ''])
def test_the_receiver_reads_the_header_from_the_serialised_message(frame):
    """Check cdr_header against rclpy's serialisation of an Imu (stamp and frame_id)."""
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_181_710, 999_999_999
    msg.header.frame_id = frame
    msg.linear_acceleration.z = 9.8
    assert bench_receiver.cdr_header(serialize_message(msg)) == (
        1_797_181_710 * 1_000_000_000 + 999_999_999, frame.encode())


@pytest.mark.ros
def test_relay_republishes_the_message_unchanged():
    """Check that imu_relay passes every message through with its stamp and fields."""
    context = rclpy.context.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    relay = probe = None
    got = []
    try:
        relay = ImuRelay(context=context, parameter_overrides=[
            Parameter('node.reliability', value='reliable'), Parameter('node.depth', value=50)])
        probe = rclpy.create_node('probe', context=context)
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, depth=100)
        pub = probe.create_publisher(Imu, 'imu/data_raw', qos)
        probe.create_subscription(Imu, 'imu/data', got.append, qos)
        executor.add_node(relay)
        executor.add_node(probe)
        sent = []
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and len(got) < 20:
            if len(sent) < 20 and pub.get_subscription_count() > 0:
                msg = Imu()
                convert.set_stamp(msg.header.stamp, 1_000_000 * (len(sent) + 1))
                msg.header.frame_id = 'imu_link'
                convert.set_vector3(msg.linear_acceleration, (0.1, -0.2, 9.8))
                msg.angular_velocity_covariance[4] = 7.0
                pub.publish(msg)
                sent.append(msg)
            executor.spin_once(timeout_sec=0.01)
    finally:
        executor.shutdown()
        for node in (relay, probe):
            if node is not None:
                node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert len(got) == 20
    assert [convert.stamp_to_ns(m.header.stamp) for m in got] == [
        convert.stamp_to_ns(m.header.stamp) for m in sent]
    assert got[-1] == sent[-1]


@pytest.mark.ros
@pytest.mark.pipeline
def test_driver_runs_end_to_end_at_a_low_rate(tmp_path):
    """Check a 1 s sweep at 100 Hz: every node loses nothing, every figure is filled in."""
    out = tmp_path / 'bench.json'
    proc = subprocess.run(
        [sys.executable, '-m', 'auv_attitude.bench.bench_nodes', '--rates', '100',
         '--seconds', '1', '--methods', 'weighted', '--batched-relay', '--listen-all',
         '--input-modes', 'low_latency,low_cpu',
         '--json', str(out), '--log-dir', str(tmp_path / 'logs')],
        cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'highest sustained rate' in proc.stdout
    data = json.loads(out.read_text())
    cases = data['cases']
    assert [c['node'] for c in cases] == ['relay', 'relay_batched', 'weighted',
                                          'weighted:low_cpu']
    for c in cases:
        assert c['error'] is None
        assert c['sent'] == c['samples'] == 100
        assert c['received'] == c['unique'] == 100
        assert c['lost'] == 0 and c['duplicates'] == 0 and c['loss_fraction'] == 0.0
        assert 0.0 < c['latency_p50_ms'] <= c['latency_p99_ms'] <= c['latency_max_ms']
        assert c['cpu_us_per_msg'] > 0.0 and c['rss_end_mb'] > 10.0
        assert isinstance(c['sustained'], bool)  # also needs the pace: timing, not asserted
    # --listen-all: the estimator published its three other outputs too (warm-up included);
    # the relays have none.  The low_cpu estimator (a real process) publishes all four too.
    assert [c['other_received'] >= 300 for c in cases] == [False, False, True, True]
    summary = data['summary']
    assert set(summary['highest_sustained_hz']) == {'relay', 'relay_batched', 'weighted',
                                                    'weighted:low_cpu'}
    assert set(summary['highest_sustained_hz'].values()) <= {0.0, 100.0}
    assert set(summary['methods']['weighted']['per_rate']) == {'100'}
    for role in ('node', 'publisher', 'receiver'):
        assert (tmp_path / 'logs' / 'sweep' / 'weighted_100Hz_0' / f'{role}.log').is_file()
