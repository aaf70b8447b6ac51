# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
In-process tests of the ``attitude_estimator`` node.

A recorded sample stream (one simulated launch) is published as sensor_msgs/Imu into the node
on a private context; its outputs must equal the batch core's on the same samples, and bad
input must be counted, never published as NaN.
"""

from pathlib import Path
import time

from auv_attitude.core import frames
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.ros import convert
from auv_attitude.ros.node_params import LAUNCH_START
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from ros_graph import private_graph, simulated_stream
from sensor_msgs.msg import Imu

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parents[1] / 'config'
LOSSLESS = {'node.reliability': 'reliable', 'node.depth': 5000}


@pytest.fixture(scope='module')
def stream():
    """Return 3 s of one simulated launch: stamps (ns), f and omega in FLU."""
    return simulated_stream()


def graph(overrides):
    """Return :func:`ros_graph.private_graph` with the estimator on the shipped config."""
    overrides = {**LAUNCH_START, **overrides}  # the samples are a simulated launch
    return private_graph(lambda context: AttitudeEstimator(
        context=context,
        cli_args=['--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml')],
        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()]))


def feed(samples, overrides, *, after=None, settle=0.5, expect=None):
    """
    Publish samples into a fresh node; return the node and what came out.

    Waits until ``imu/data`` has been quiet for ``settle`` s, or (``expect``) until it and
    ``attitude/weights`` hold that many messages: a loaded machine may pause a lossless stream
    for longer than settle.
    """
    out = {'imu/data': [], 'attitude/weights': [], '/diagnostics': []}
    with graph(overrides) as (node, probe, executor):
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, depth=1000)
        pub = probe.create_publisher(Imu, 'imu/data_raw', qos)
        probe.create_subscription(Imu, 'imu/data', out['imu/data'].append, qos)
        probe.create_subscription(Vector3Stamped, 'attitude/weights',
                                  out['attitude/weights'].append, qos)
        probe.create_subscription(DiagnosticArray, '/diagnostics', out['/diagnostics'].append,
                                  10)
        deadline = time.monotonic() + 10.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        for t_ns, f, w in samples:
            msg = Imu()
            convert.fill_imu(msg, t_ns=int(t_ns), frame_id='imu_link', f_flu=f, omega_flu=w,
                             accel_var=np.full(3, 1e-4), gyro_var=np.full(3, 1e-5))
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.0)
        if after is not None:
            after(node, executor)
        deadline = time.monotonic() + 20.0
        quiet = time.monotonic()
        count = -1
        while time.monotonic() < deadline and (
                min(len(out['imu/data']), len(out['attitude/weights'])) < expect
                if expect is not None
                else time.monotonic() - quiet < settle):
            executor.spin_once(timeout_sec=0.01)
            if len(out['imu/data']) != count:
                count, quiet = len(out['imu/data']), time.monotonic()
        # A diagnostics message published after the last output (a loaded machine may have
        # sent the last one before the node had read everything).
        seen = len(out['/diagnostics'])
        end = time.monotonic() + 2.5
        while time.monotonic() < end and len(out['/diagnostics']) <= seen:
            executor.spin_once(timeout_sec=0.05)
        return node, out


def _quats(msgs):
    return np.array([[m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w]
                     for m in msgs])


@pytest.mark.parametrize('method', estimators.METHODS)
def test_live_node_equals_the_batch_core(stream, method):
    t_ns, f, w = stream
    node, out = feed(zip(t_ns, f, w), {**LOSSLESS, 'method': method}, expect=t_ns.size)
    assert len(out['imu/data']) == t_ns.size
    got = _quats(out['imu/data'])
    params = node.params
    batch = estimators.run(params, frames.flu_to_frd(f)[None], frames.flu_to_frd(w)[None],
                           t_ns * 1e-9)
    want = frames.q_ned_frd_to_enu_flu(batch.q_ned_frd[0])
    np.testing.assert_allclose(got, want, atol=1e-9)
    weights = np.array([[m.vector.x, m.vector.y, m.vector.z] for m in out['attitude/weights']])
    np.testing.assert_allclose(weights[:, 0], batch.w_accel[0], atol=1e-12)
    np.testing.assert_array_equal(weights[:, 2], batch.maneuver[0])
    # REP 145: the input is passed through, orientation and its covariance are filled.
    first = out['imu/data'][0]
    assert first.header.frame_id == 'imu_link'
    assert convert.stamp_to_ns(first.header.stamp) == t_ns[0]
    ref = StreamEstimator(node.params, node.stream.guard.params)  # the state's covariance
    ref.process(int(t_ns[0]), f[0], w[0])
    np.testing.assert_allclose(first.orientation_covariance, ref.orientation_covariance(),
                               rtol=1e-12)
    assert first.linear_acceleration.z == pytest.approx(f[0, 2])


def test_bad_input_is_counted_and_never_published_as_nan(stream):
    t_ns, f, w = stream
    samples = [(t_ns[k], f[k], w[k]) for k in range(50)]
    nan_f = f[50].copy()
    nan_f[1] = np.nan
    samples += [
        (t_ns[50], nan_f, w[50]),                    # non-finite: skipped
        (t_ns[49], f[49], w[49]),                    # repeated stamp: skipped
        (t_ns[40], f[40], w[40]),                    # 0.09 s backwards: skipped
        (t_ns[51], np.zeros(3), w[51]),              # dead accelerometer: skipped
        (t_ns[52], f[52], np.array([np.inf, 0, 0])),  # non-finite gyro: skipped
    ]
    samples += [(t_ns[k], f[k], w[k]) for k in range(53, 100)]
    samples += [(t_ns[k] + 2_000_000_000, f[k], w[k]) for k in range(100, 120)]  # gap: reset
    samples += [(t_ns[k], f[k], w[k]) for k in range(0, 30)]  # restarted stream: reset
    node, out = feed(samples, LOSSLESS)
    counts = node.stream.counts
    assert counts['nonfinite'] == 2
    assert counts['duplicate'] == 1
    assert counts['backwards'] == 1
    assert counts['zero_norm'] == 1
    assert counts['gap'] == 1 and counts['restart'] == 1 and counts['resets'] == 2
    assert len(out['imu/data']) == len(samples) - 5
    q = _quats(out['imu/data'])
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-9)
    # After the gap the node re-initialises from a stable accelerometer window, which the
    # launch transient does not offer: orientation is reported as unknown meanwhile.
    after_gap = out['imu/data'][97:117]
    assert all(m.orientation_covariance[0] == -1.0 for m in after_gap)
    # After the restart it starts again from the launcher attitude.
    assert out['imu/data'][-30].orientation_covariance[0] > 0.0
    diag = {kv.key: kv.value for kv in out['/diagnostics'][-1].status[0].values}
    assert diag['nonfinite'] == '2' and diag['resets'] == '2'


def test_an_accelerometer_in_g_is_named_in_the_log_and_counted_in_diagnostics(stream):
    """The stream in g instead of m/s^2: a warning naming g, WARN, suspect_units 1."""
    t_ns, f, w = stream
    samples = [(t_ns[k], f[k] / 9.80665, w[k]) for k in range(250)]
    node, out = feed(samples, LOSSLESS, expect=250)
    assert node.stream.guard.unit_warnings and 'that is g' in node.stream.guard.unit_warnings[0]
    status = out['/diagnostics'][-1].status[0]
    diag = {kv.key: kv.value for kv in status.values}
    assert diag['suspect_units'] == '1' and 'input units suspect' in status.message
    assert status.level == DiagnosticStatus.WARN
    assert "'suspect_units': 1" in node.summary()


def test_gains_change_at_run_time_and_bad_values_are_refused(stream):
    results = {}

    def change(node, executor):
        results['ok'] = node.set_parameters([Parameter('weighted_norm_threshold', value=0.01)])
        results['range'] = node.set_parameters([Parameter('weighted_norm_threshold',
                                                          value=5.0)])
        results['ro'] = node.set_parameters([Parameter('method', value='gyro')])

    t_ns, f, w = stream
    node, _ = feed(zip(t_ns[:10], f[:10], w[:10]), LOSSLESS, after=change)
    assert results['ok'][0].successful
    assert node.params.weighted_norm_threshold == 0.01
    assert not results['range'][0].successful
    assert not results['ro'][0].successful
    assert node.params.method == 'weighted'


def test_wrong_parameters_are_refused_with_their_name():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(Exception, match='method'):
            AttitudeEstimator(context=context,
                              parameter_overrides=[Parameter('method', value='kalman')])
        with pytest.raises(Exception, match='node.reliability'):
            AttitudeEstimator(context=context,
                              parameter_overrides=[Parameter('node.reliability', value='x')])
    finally:
        rclpy.try_shutdown(context=context)


def test_a_backlog_is_taken_in_batches_and_only_listened_outputs_are_built(stream):
    """Check node.max_batch per wake-up, order kept, and outputs built only for subscribers."""
    t_ns, f, w = stream
    with graph({**LOSSLESS, 'node.max_batch': 10}) as (node, probe, executor):
        built = dict.fromkeys(node.pubs, 0)
        for name, pub in node.pubs.items():
            def counting(m, name=name, publish=pub.publish):
                built[name] += 1
                publish(m)
            pub.publish = counting
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, depth=1000)
        pub = probe.create_publisher(Imu, 'imu/data_raw', qos)
        got, rpy = [], []
        probe.create_subscription(Imu, 'imu/data', got.append, qos)

        def spin_until(cond, timeout=10.0):
            deadline = time.monotonic() + timeout
            while not cond() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
            assert cond()

        def send(ks):
            for k in ks:
                msg = Imu()
                convert.fill_imu(msg, t_ns=int(t_ns[k]), frame_id='imu_link', f_flu=f[k],
                                 omega_flu=w[k], accel_var=np.full(3, 1e-4),
                                 gyro_var=np.full(3, 1e-5))
                pub.publish(msg)

        spin_until(lambda: pub.get_subscription_count() == 1
                   and node.pubs['imu/data'].get_subscription_count() == 1)
        send(range(25))  # queued while nothing spins
        time.sleep(1.0)
        spin_until(lambda: node.estimated > 0)
        assert node.estimated == 10  # one wake-up took the first message and 9 more
        spin_until(lambda: len(got) == 25)
        assert [convert.stamp_to_ns(m.header.stamp) for m in got] == list(t_ns[:25])
        assert built == {'imu/data': 25, 'attitude/weights': 0, 'attitude/rpy': 0,
                         'attitude/pose': 0, 'imu/gyro_bias': 0}
        probe.create_subscription(Vector3Stamped, 'attitude/rpy', rpy.append, qos)
        spin_until(lambda: node.pubs['attitude/rpy'].get_subscription_count() == 1)
        send(range(25, 30))
        spin_until(lambda: len(got) == 30 and len(rpy) == 5)
        assert built == {'imu/data': 30, 'attitude/weights': 0, 'attitude/rpy': 5,
                         'attitude/pose': 0, 'imu/gyro_bias': 0}
        assert [convert.stamp_to_ns(m.header.stamp) for m in rpy] == list(t_ns[25:30])
