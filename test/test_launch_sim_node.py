# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
In-process tests of the ``launch_sim`` node.

A private rclpy context, the node and a probe node on one executor, spun until the scenario
ends; the probe checks counts, stamps, frames, units and covariances.
"""

from pathlib import Path
import time

from auv_attitude.core import frames
from auv_attitude.core.simulation import dataset, imu_model
from auv_attitude.nodes.launch_sim import LaunchSim
from auv_attitude.ros import convert, graph
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, MagneticField
from std_msgs.msg import Header

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'launch_sim.yaml'
G = 9.80665


def run_sim(overrides, *, timeout=60.0):
    """Run launch_sim with the shipped config plus overrides; return what a probe received."""
    overrides = {'wait_for': ['ground_truth/pose=1'], **overrides}  # the probe, no recorder
    context = rclpy.context.Context()
    rclpy.init(context=context)
    received = {'imu/data_raw': [], 'imu/data_true': [], 'ground_truth/pose': [], '/clock': [],
                'imu/mag': [], 'launch_sim/finished': []}
    executor = SingleThreadedExecutor(context=context)
    sim = probe = None
    try:
        sim = LaunchSim(context=context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
                        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        probe = rclpy.create_node('probe', context=context)
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, depth=1000)
        for name, msg_type in (('imu/data_raw', Imu), ('imu/data_true', Imu),
                               ('ground_truth/pose', PoseStamped), ('/clock', Clock),
                               ('imu/mag', MagneticField)):
            probe.create_subscription(msg_type, name, received[name].append, qos)
        probe.create_subscription(
            Header, 'launch_sim/finished', received['launch_sim/finished'].append,
            QoSProfile(reliability=ReliabilityPolicy.RELIABLE, depth=1,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        executor.add_node(sim)
        executor.add_node(probe)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
            if sim.done and received['launch_sim/finished'] and \
                    len(received['/clock']) == sim.n_samples:
                break
        return sim, received
    finally:
        executor.shutdown()
        for node in (sim, probe):
            if node is not None:
                node.destroy_node()
        rclpy.try_shutdown(context=context)


FAST = {'real_time_factor': 0.0, 'scenario.duration': 3.0, 'wait_for_subscribers': 1, 'seed': 7}
WHITE = {'imu.gyro_noise_reading': 'per_sample', 'imu.accel_noise_reading': 'per_sample'}


@pytest.fixture(scope='module')
def fast_run():
    """Run the shipped config: Table 1's random noise once per run (per_run)."""
    return run_sim(FAST)


@pytest.fixture(scope='module')
def white_run():
    """Run the same seed with the random noise read as white noise (per_sample)."""
    return run_sim({**FAST, **WHITE})


def test_every_sample_arrives_once_with_the_same_stamps(fast_run):
    sim, rx = fast_run
    n = sim.n_samples
    assert n == 301
    stamps = {k: [convert.stamp_to_ns(m.header.stamp) for m in v]
              for k, v in rx.items() if k not in ('/clock', 'imu/mag', 'launch_sim/finished')}
    stamps['/clock'] = [convert.stamp_to_ns(m.clock) for m in rx['/clock']]
    for name, s in stamps.items():
        assert len(s) == n, name
        assert s == stamps['imu/data_raw'], name
    s = np.array(stamps['imu/data_raw'])
    assert s[0] == 0
    assert np.all(np.diff(s) == 10_000_000)
    assert convert.stamp_to_ns(rx['launch_sim/finished'][0].stamp) == s[-1]
    assert graph.finished_samples(rx['launch_sim/finished'][0]) == sim.n_samples


def test_frames_units_and_covariances(fast_run):
    sim, rx = fast_run
    raw = rx['imu/data_raw']
    assert {m.header.frame_id for m in raw} == {'imu_link'}
    assert {m.header.frame_id for m in rx['ground_truth/pose']} == {'odom'}
    spec = sim.config.imu
    assert (spec.gyro_noise_reading, spec.accel_noise_reading) == ('per_run', 'per_run')
    acc_var, gyr_var = imu_model.noise_covariance(spec, 100.0)
    for m in raw[:5]:
        assert m.orientation_covariance[0] == -1.0
        np.testing.assert_allclose(np.asarray(m.linear_acceleration_covariance)[[0, 4, 8]],
                                   acc_var)
        np.testing.assert_allclose(np.asarray(m.angular_velocity_covariance)[[0, 4, 8]],
                                   gyr_var)
    # Table 1: 1 mg and 0.25 deg/s, the 1-sigma of the per-run offset, published as it is
    # (docs/IMU_MODEL.md section 4), not the zero variance of its white part.
    assert np.sqrt(acc_var[0]) == pytest.approx(1e-3 * G, rel=1e-6)
    assert np.sqrt(gyr_var[0]) == pytest.approx(np.radians(0.25), rel=1e-6)
    # REP 145 / REP 103: specific force in m/s^2, FLU, about +g on z while nearly level; the
    # launch begins with a drag deceleration, so forward specific force is negative.
    _, f0, _ = convert.imu_arrays(rx['imu/data_true'][0])
    assert f0[0] < -1.0
    assert 0.9 * G < f0[2] < 1.1 * G
    q = np.array([convert.pose_arrays(m)[1] for m in rx['ground_truth/pose']])
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)


def _white_variance(rx, field):
    """Return the white-noise variance in raw - true of one field, per axis (robust)."""
    raw = np.array([convert.imu_arrays(m)[field] for m in rx['imu/data_raw']])
    true = np.array([convert.imu_arrays(m)[field] for m in rx['imu/data_true']])
    # Differencing the error removes bias, a per-run noise offset and the slowly varying
    # scale-factor and misalignment terms and leaves twice the white-noise variance; the median
    # absolute deviation ignores the few samples of the sharp cover-separation spike.
    d = np.diff(raw - true, axis=0)
    mad = np.median(np.abs(d - np.median(d, axis=0)), axis=0)
    return (1.4826 * mad) ** 2 / 2.0


def _published(rx):
    """Return the (accel, gyro) covariance diagonals of the first raw message."""
    m = rx['imu/data_raw'][0]
    return (np.asarray(m.linear_acceleration_covariance)[[0, 4, 8]],
            np.asarray(m.angular_velocity_covariance)[[0, 4, 8]])


def test_raw_differs_from_true_by_the_published_noise(fast_run, white_run):
    _, rx_run = fast_run
    _, rx_white = white_run
    pub_run, pub_white = _published(rx_run), _published(rx_white)
    for field, var, i in ((2, np.radians(0.25) ** 2, 1), (1, (1e-3 * G) ** 2, 0)):
        # Both readings publish the variance of Table 1's random noise.
        np.testing.assert_allclose(pub_run[i], var, rtol=1e-9)
        np.testing.assert_array_equal(pub_white[i], pub_run[i])
        # per_sample: that variance is white noise, sample to sample.
        np.testing.assert_allclose(_white_variance(rx_white, field), var, rtol=0.3)
        # per_run: no white noise is left ...
        assert np.all(_white_variance(rx_run, field) < 0.05 * var)
        # ... and the same seed's raw data differ only in the noise term: per_run holds the
        # first sample's draw, so raw_run - raw_white = n[0] - n[k], of the published variance.
        a = np.array([convert.imu_arrays(m)[field] for m in rx_run['imu/data_raw']])
        b = np.array([convert.imu_arrays(m)[field] for m in rx_white['imu/data_raw']])
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_allclose((a - b)[1:].var(axis=0), var, rtol=0.3)


def test_without_sensor_errors_raw_equals_true():
    sim, rx = run_sim({'real_time_factor': 0.0, 'scenario.duration': 0.5,
                       'wait_for_subscribers': 1, 'sensor_errors': False})
    for a, b in zip(rx['imu/data_raw'], rx['imu/data_true']):
        _, fa, wa = convert.imu_arrays(a)
        _, fb, wb = convert.imu_arrays(b)
        assert np.array_equal(fa, fb) and np.array_equal(wa, wb)
    assert len(rx['imu/data_raw']) == sim.n_samples == 51


def test_real_time_pacing_follows_the_factor():
    start = time.monotonic()
    sim, rx = run_sim({'real_time_factor': 2.0, 'scenario.duration': 1.0,
                       'wait_for_subscribers': 1})
    wall = time.monotonic() - start
    assert len(rx['imu/data_raw']) == sim.n_samples == 101
    # 1 s of simulated time at twice real time needs at least 0.5 s of wall time.
    assert wall >= 0.5


def test_same_seed_same_data_other_seed_other_data():
    def gyro(seed):
        _, rx = run_sim({'real_time_factor': 0.0, 'scenario.duration': 0.2,
                         'wait_for_subscribers': 1, 'seed': seed})
        return np.array([convert.imu_arrays(m)[2] for m in rx['imu/data_raw']])
    a, b, c = gyro(3), gyro(3), gyro(4)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_out_of_range_parameter_is_refused_with_its_name():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(Exception, match='rate_hz'):
            LaunchSim(context=context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
                      parameter_overrides=[Parameter('rate_hz', value=-1.0)])
    finally:
        rclpy.try_shutdown(context=context)


class _FullWriter:
    """A publisher whose KEEP_ALL history is full for the first ``full`` publishes."""

    topic_name = '/imu/data_raw'

    def __init__(self, full: int, error: str = 'Failed to publish: cannot publish data'):
        self.full, self.error, self.sent = full, error, []

    def publish(self, msg):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        if self.full > 0:
            self.full -= 1
            raise _rclpy.RCLError(self.error)
        self.sent.append(msg)


def test_a_full_writer_history_is_waited_for_counted_and_bounded(monkeypatch):
    """Check PacedPublisher.send: back-pressure retried and counted; other errors propagate."""
    from auv_attitude.ros import pacing
    from types import SimpleNamespace
    node = SimpleNamespace(stalls=0)
    writer = _FullWriter(full=3)
    pacing.PacedPublisher.send(node, writer, 'sample')
    assert writer.sent == ['sample'] and node.stalls == 1  # one wait, sent once
    pacing.PacedPublisher.send(node, writer, 'next')
    assert writer.sent == ['sample', 'next'] and node.stalls == 1
    with pytest.raises(Exception, match='context is invalid'):
        pacing.PacedPublisher.send(node, _FullWriter(1, 'publisher context is invalid'), 'x')
    monkeypatch.setattr(pacing, 'STALL_TIMEOUT_S', 0.05)
    with pytest.raises(RuntimeError, match='/imu/data_raw: a reliable subscriber took nothing'):
        pacing.PacedPublisher.send(node, _FullWriter(full=10 ** 6), 'stuck')
    assert node.stalls == 2


def test_imu_mag_is_the_field_in_tesla_flu_in_the_imu_frame(fast_run):
    sim, rx = fast_run
    mags = rx['imu/mag']
    assert len(mags) == sim.n_mag == sim.mag_published == 151  # 50 Hz beside 100 Hz, 3 s
    assert {m.header.frame_id for m in mags} == {'imu_link'}
    stamps = np.array([convert.stamp_to_ns(m.header.stamp) for m in mags])
    np.testing.assert_array_equal(stamps, np.arange(151) * 20_000_000)
    b = np.array([[m.magnetic_field.x, m.magnetic_field.y, m.magnetic_field.z] for m in mags])
    # The same launch in the core, FRD turned to FLU, in tesla.
    d = dataset.make_launch_data(sim.config, rate_hz=100.0, runs=1, seed=7)
    np.testing.assert_array_equal(b, frames.frd_to_flu(d.mag[0, np.isfinite(d.mag_t)]))
    assert np.all(np.isfinite(b)) and 20e-6 < np.median(np.linalg.norm(b, axis=-1)) < 80e-6
    cov = np.array([m.magnetic_field_covariance for m in mags])
    np.testing.assert_allclose(cov[:, [0, 4, 8]], sim.config.mag.noise ** 2)
    assert sim.config.mag.noise == 0.3e-6 and np.all(cov[:, [1, 2, 3, 5, 6, 7]] == 0.0)


def test_without_a_magnetometer_there_is_no_imu_mag():
    sim, rx = run_sim({'real_time_factor': 0.0, 'scenario.duration': 0.5,
                       'wait_for_subscribers': 1, 'mag.enabled': False})
    assert sim.pub_mag is None and rx['imu/mag'] == []
    assert len(rx['imu/data_raw']) == sim.n_samples == 51
