# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The simulated magnetometer: the earth field, the launch tube, the thrusters, the sample rows.

Plain tests of :mod:`auv_attitude.core.simulation.mag_model` through the data set the Monte
Carlo and launch_sim use, each against the model's own definition (the truth attitude and
position of the same launch), and an in-process test of launch_sim's ``imu/mag``.
"""

import dataclasses
import math
from pathlib import Path
import time

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.core.simulation import dataset, mag_model
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'launch_sim.yaml'
FLAT = load_parameter_file(CONFIG, 'launch_sim')
RATE = 100.0


def config(duration=3.0, **mag):
    """Return the shipped configuration, ``duration`` s long, with magnetometer overrides."""
    flat = {**FLAT, 'scenario.duration': duration, **{f'mag.{k}': v for k, v in mag.items()}}
    return dataset.LaunchConfig.from_flat(flat)


def data(cfg, *, runs=3, seed=5, **kwargs):
    """Return the launch data of a configuration."""
    return dataset.make_launch_data(cfg, rate_hz=RATE, runs=runs, seed=seed, **kwargs)


def to_world(d, mag):
    """Turn magnetometer rows (on IMU stamps) in the world (NED) with the truth attitude."""
    rows = np.isfinite(d.mag_t)
    return frames.quat_rotate(d.q_ned_frd[:, rows], mag[:, rows]), rows


def test_the_earth_field_has_the_configured_norm_dip_and_declination():
    cfg = config(total_intensity=47.0e-6, inclination_deg=64.0, declination_deg=-7.5,
                 noise=0.0, tube_disturbance=False, thruster_disturbance=False)
    d = data(cfg)
    w, _ = to_world(d, d.mag_calibrated())  # iron drawn and removed: the earth field is left
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), 47.0e-6, rtol=1e-9)
    dip = np.degrees(np.arctan2(w[..., 2], np.hypot(w[..., 0], w[..., 1])))
    np.testing.assert_allclose(dip, 64.0, atol=1e-7)
    np.testing.assert_allclose(np.degrees(np.arctan2(w[..., 1], w[..., 0])), -7.5, atol=1e-7)
    # The raw reading carries the iron: not the earth field's norm.
    raw, _ = to_world(d, d.mag)
    assert np.max(np.abs(np.linalg.norm(raw, axis=-1) - 47.0e-6)) > 0.2e-6
    np.testing.assert_allclose(mag_model.earth_field_ned(cfg.mag),
                               np.median(w.reshape(-1, 3), axis=0), rtol=1e-9)


def test_the_tube_field_decays_with_the_distance_from_the_tube_mouth():
    cfg = config(tube_fraction=0.8, tube_decay_length=1.5, thruster_disturbance=False)
    d = data(cfg, sensor_errors=False)
    w, rows = to_world(d, d.mag)
    tube = w - mag_model.earth_field_ned(cfg.mag)
    distance = np.linalg.norm(d.p_ned[:, rows] - d.p_ned[:, :1], axis=-1)
    assert distance[0, -1] > 10.0  # the launch leaves the tube's field behind
    np.testing.assert_allclose(np.linalg.norm(tube, axis=-1),
                               0.8 * 50.0e-6 * np.exp(-distance / 1.5), rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(tube[:, 0], axis=-1), 0.8 * 50.0e-6, rtol=1e-9)
    # One world-fixed direction per run, another in each run.
    u = tube[:, :20] / np.linalg.norm(tube[:, :20], axis=-1, keepdims=True)
    np.testing.assert_allclose(u, np.broadcast_to(u[:, :1], u.shape), atol=1e-6)
    assert np.min(np.linalg.norm(u[0, 0] - u[1:, 0], axis=-1)) > 0.05
    # Switched off: none, whatever the distance.
    off = data(dataclasses.replace(cfg, mag=dataclasses.replace(cfg.mag,
                                                                tube_disturbance=False)),
               sensor_errors=False)
    w_off, _ = to_world(off, off.mag)
    np.testing.assert_allclose(w_off, np.broadcast_to(mag_model.earth_field_ned(cfg.mag),
                                                      w_off.shape), atol=1e-15)


def test_the_thruster_field_starts_at_propulsion_start_with_a_ripple():
    cfg = config(tube_disturbance=False, thruster_field=3.0e-6, thruster_ripple=0.2)
    d = data(cfg, sensor_errors=False)
    rows = np.isfinite(d.mag_t)
    t = d.t[rows]
    earth_body = frames.quat_rotate_inverse(d.q_ned_frd[:, rows],
                                            mag_model.earth_field_ned(cfg.mag))
    extra = np.linalg.norm(d.mag[:, rows] - earth_body, axis=-1)
    start = d.trajectory.events['motor_start'][0]
    assert start == cfg.scenario.motor_start_time > 0.0
    assert np.all(extra[:, t < start] < 1e-15)
    after = extra[:, t >= start]
    assert np.all((after >= 3.0e-6 * 0.8 - 1e-15) & (after <= 3.0e-6 * 1.2 + 1e-15))
    assert np.all(np.ptp(after, axis=1) > 3.0e-6 * 0.2)  # it ripples (0.5 Hz over 2.7 s)
    # Body-fixed: one direction per run.
    v = (d.mag[:, rows] - earth_body)[:, t >= start]
    u = v / np.linalg.norm(v, axis=-1, keepdims=True)
    np.testing.assert_allclose(u, np.broadcast_to(u[:, :1], u.shape), atol=1e-9)


def test_rows_without_a_magnetometer_sample_are_nan():
    d = data(config())  # 50 Hz beside 100 Hz
    rows = np.isfinite(d.mag_t)
    assert rows.sum() == 151 and rows[::2].all() and not rows[1::2].any()
    assert np.all(np.isnan(d.mag[:, ~rows])) and np.all(np.isfinite(d.mag[:, rows]))
    np.testing.assert_array_equal(d.mag_t[rows], d.t[rows])
    # 30 Hz: each sample goes to the first IMU sample at or after it, read at its own time.
    cfg = config(rate_hz=30.0, noise=0.0, tube_disturbance=False, thruster_disturbance=False)
    d = data(cfg, sensor_errors=False)
    rows = np.flatnonzero(np.isfinite(d.mag_t))
    t_mag = np.arange(91) / 30.0
    np.testing.assert_allclose(d.mag_t[rows], t_mag, atol=1e-12)
    assert np.all(d.t[rows] >= t_mag - 1e-12) and np.all(d.t[rows] - t_mag < 0.01)
    assert np.any(d.t[rows] - t_mag > 1e-3)  # some fall between IMU samples
    q, _ = mag_model.truth_at(d.t, d.trajectory.q_ned_frd, d.trajectory.p_ned, rows, t_mag)
    np.testing.assert_allclose(frames.quat_rotate(q, d.mag[:, rows]),
                               np.broadcast_to(mag_model.earth_field_ned(cfg.mag),
                                               (3, rows.size, 3)), atol=1e-15)
    with pytest.raises(ConfigError, match="'mag.rate_hz': 200 Hz is above the IMU rate"):
        data(config(rate_hz=200.0))


def test_the_seed_decides_and_the_magnetometer_changes_no_other_draw():
    cfg = config()
    a, b, c = data(cfg), data(cfg), data(cfg, seed=6)
    np.testing.assert_array_equal(a.mag, b.mag)
    assert not np.allclose(a.mag[:, ::2], c.mag[:, ::2])
    off = data(dataclasses.replace(cfg, mag=dataclasses.replace(cfg.mag, enabled=False)))
    assert off.mag is None and off.mag_t is None and off.mag_calibrated() is None
    np.testing.assert_array_equal(off.f_meas, a.f_meas)
    np.testing.assert_array_equal(off.omega_meas, a.omega_meas)
    # The undisturbed case: the same iron, noise and launch; only the disturbances differ.
    calm = data(dataclasses.replace(cfg, mag=dataclasses.replace(
        cfg.mag, tube_disturbance=False, thruster_disturbance=False)))
    np.testing.assert_array_equal(calm.mag_errors.hard_iron, a.mag_errors.hard_iron)
    np.testing.assert_array_equal(calm.f_meas, a.f_meas)
    late = np.isfinite(a.mag_t) & (a.t > 2.5)
    before = np.isfinite(a.mag_t) & (a.t < cfg.scenario.motor_start_time)
    assert np.max(np.abs(a.mag[:, late] - calm.mag[:, late])) > 1e-6  # the thruster
    assert np.max(np.abs(a.mag[:, before] - calm.mag[:, before])) > 10e-6  # the tube
    # The first runs of a larger draw are the runs of a smaller one.
    np.testing.assert_array_equal(data(cfg, runs=5).mag[:3], a.mag)


def test_bad_magnetometer_parameters_are_refused_with_their_name():
    with pytest.raises(ConfigError, match="'mag.tube_fraction'"):
        config(tube_fraction=-0.5)
    with pytest.raises(ConfigError, match="'mag.inclination_deg'"):
        config(inclination_deg=91.0)
    with pytest.raises(ConfigError, match="'mag.enabled': expected true or false"):
        config(enabled='yes')
    assert math.isclose(config().mag.total_intensity, 50.0e-6)


# --- launch_sim publishes imu/mag -------------------------------------------------------------

def run_sim(overrides, *, timeout=60.0):
    """Run launch_sim with the shipped config plus overrides; return what a probe received."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from auv_attitude.nodes.launch_sim import LaunchSim
    from sensor_msgs.msg import Imu, MagneticField
    from std_msgs.msg import Header
    overrides = {'wait_for': ['imu/mag=1'], 'real_time_factor': 0.0, 'wait_for_subscribers': 1,
                 'scenario.duration': 2.0, 'seed': 3, **overrides}
    context = rclpy.context.Context()
    rclpy.init(context=context)
    received = {'imu/data_raw': [], 'imu/mag': [], 'launch_sim/finished': []}
    executor = SingleThreadedExecutor(context=context)
    sim = probe = None
    try:
        sim = LaunchSim(context=context, cli_args=['--ros-args', '--params-file', str(CONFIG)],
                        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        probe = rclpy.create_node('probe', context=context)
        qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_ALL, depth=1000)
        probe.create_subscription(Imu, 'imu/data_raw', received['imu/data_raw'].append, qos)
        probe.create_subscription(MagneticField, 'imu/mag', received['imu/mag'].append, qos)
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
                    len(received['imu/data_raw']) == sim.n_samples:
                break
        return sim, received
    finally:
        executor.shutdown()
        for node in (sim, probe):
            if node is not None:
                node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.mark.ros
def test_launch_sim_publishes_the_field_in_tesla_flu_in_the_imu_frame():
    from auv_attitude.ros import convert
    sim, rx = run_sim({'frame_id': 'mag_test_link'})
    mags, imus = rx['imu/mag'], rx['imu/data_raw']
    assert len(imus) == sim.n_samples == 201
    assert len(mags) == sim.n_mag == 101 == sim.mag_published  # 50 Hz beside 100 Hz
    assert {m.header.frame_id for m in mags} == {'mag_test_link'}
    stamps = np.array([convert.stamp_to_ns(m.header.stamp) for m in mags])
    np.testing.assert_array_equal(stamps, np.arange(101) * 20_000_000)
    b = np.array([[m.magnetic_field.x, m.magnetic_field.y, m.magnetic_field.z] for m in mags])
    assert np.all(np.isfinite(b))
    # The same launch in the core: FRD -> FLU, tesla.
    d = dataset.make_launch_data(sim.config, rate_hz=100.0, runs=1, seed=3)
    rows = np.isfinite(d.mag_t)
    np.testing.assert_array_equal(b, frames.frd_to_flu(d.mag[0, rows]))
    assert 20e-6 < np.median(np.linalg.norm(b, axis=-1)) < 80e-6  # tesla, not gauss or uT
    cov = np.array([m.magnetic_field_covariance for m in mags[:3]])
    np.testing.assert_allclose(cov[:, [0, 4, 8]], (0.3e-6) ** 2)
    assert np.all(cov[:, [1, 2, 3, 5, 6, 7]] == 0.0)
    # Without a magnetometer: no imu/mag at all, the IMU as before.
    sim, rx = run_sim({'mag.enabled': False, 'wait_for': ['ground_truth/pose=0']})
    assert sim.pub_mag is None and rx['imu/mag'] == []
    assert len(rx['imu/data_raw']) == sim.n_samples
