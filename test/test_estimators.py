# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the attitude estimators on analytic cases and seeded synthetic launches."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from auv_attitude.core import frames
from auv_attitude.core.analysis import montecarlo
from auv_attitude.core.estimation import estimators as est
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.ros.node_params import estimator_file_params, ESTIMATOR_NODE_DEFAULTS
from auv_attitude.ros.node_params import split_frames
import numpy as np
import pytest

G0 = 9.80665
DEG = math.pi / 180.0
CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'attitude_estimator.yaml'
LAUNCH_CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'launch_sim.yaml'


def gravity_force(euler: np.ndarray) -> np.ndarray:
    """Return the specific force of a vehicle at rest, R^T (0, 0, -g), FRD."""
    return frames.quat_rotate_inverse(frames.euler_to_quat(euler),
                                      np.broadcast_to([0.0, 0.0, -G0], np.shape(euler)))


def synthetic_launch(runs: int, seed: int, *, rate_hz: float = 100.0, duration: float = 12.0,
                     errors: bool = True) -> dict[str, np.ndarray]:
    """
    Return a prescribed launch-like trajectory and its IMU measurements.

    Roll dips to -110 deg and back within 4 s, pitch and yaw wobble, the surge acceleration
    decays from -5 m/s^2; f = a_body - R^T g_ned (no transport term), Table-1-like errors.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration * rate_hz)) + 1) / rate_hz
    bump = np.where(t < 4.0, np.sin(np.pi * t / 4.0) ** 2, 0.0)
    dbump = np.where(t < 4.0, np.pi / 4.0 * np.sin(np.pi * t / 2.0), 0.0)
    roll, droll = -110 * DEG * bump, -110 * DEG * dbump
    pitch = 3 * DEG * np.sin(0.8 * t) * np.exp(-t / 4.0)
    dpitch = 3 * DEG * np.exp(-t / 4.0) * (0.8 * np.cos(0.8 * t) - np.sin(0.8 * t) / 4.0)
    yaw, dyaw = -2 * DEG * np.sin(0.5 * t), -1 * DEG * np.cos(0.5 * t)
    euler = np.stack([roll, pitch, yaw], -1)
    sp, cp, st, ct = np.sin(roll), np.cos(roll), np.sin(pitch), np.cos(pitch)
    omega = np.stack([droll - dyaw * st, dpitch * cp + dyaw * sp * ct,
                      -dpitch * sp + dyaw * cp * ct], -1)
    a_body = np.zeros_like(euler)
    a_body[:, 0] = -5.0 * np.exp(-t / 1.5) + 3.0 * np.exp(-((t - 1.8) / 0.5) ** 2)
    f = a_body + gravity_force(euler)
    euler = np.broadcast_to(euler, (runs,) + euler.shape).copy()
    f = np.broadcast_to(f, euler.shape).copy()
    omega = np.broadcast_to(omega, euler.shape).copy()
    if errors:
        def matrix(sf: float, mis: float) -> np.ndarray:
            m = rng.normal(0.0, mis, (runs, 3, 3))
            idx = np.arange(3)
            m[:, idx, idx] = rng.normal(0.0, sf, (runs, 3))
            return np.eye(3) + m
        ma, mg = matrix(300e-6, 10e-3), matrix(5000e-6, 1 * DEG)
        f = (np.einsum('rij,rsj->rsi', ma, f) + rng.normal(0, 0.1e-3 * G0, (runs, 1, 3))
             + rng.normal(0, 1e-3 * G0, f.shape))
        omega = (np.einsum('rij,rsj->rsi', mg, omega)
                 + rng.normal(0, 80 * DEG / 3600, (runs, 1, 3))
                 + rng.normal(0, 0.25 * DEG, omega.shape))
    return {'t': t, 'euler': euler, 'f': f, 'omega': omega}


def rms_deg(out: est.BatchOutput, euler: np.ndarray, mask: np.ndarray | None = None
            ) -> np.ndarray:
    """Return roll and pitch RMS errors, deg."""
    err = frames.wrap_angle(out.euler[..., :2] - euler[..., :2])
    if mask is not None:
        err = err[:, mask]
    return np.degrees(np.sqrt(np.mean(err ** 2, axis=(0, 1))))


@pytest.fixture(scope='module')
def launch() -> dict[str, np.ndarray]:
    """Return 8 seeded synthetic launches with sensor errors."""
    return synthetic_launch(8, seed=7)


def params(**kw) -> est.EstimatorParams:
    """Return estimator parameters with test gains for the complementary filter."""
    kw.setdefault('cf_kp', 0.5)
    kw.setdefault('cf_ki', 0.06)
    return est.EstimatorParams(**kw)


# --- configuration ----------------------------------------------------------------------------

def test_every_field_documented_and_yaml_matches_defaults() -> None:
    """Check: every field documented and yaml matches defaults."""
    flat = load_parameter_file(CONFIG, 'attitude_estimator')
    fields = {f.name: f for f in dataclasses.fields(est.EstimatorParams)}
    # Dotted names (node.*, input.*), the frames and imu_tools' switches belong to the ROS
    # node; test_config_files checks them.  The file has the node's start (accel_window).
    flat = split_frames(flat)[0]
    assert {k for k in flat if '.' not in k} == set(fields)
    defaults = est.EstimatorParams(**ESTIMATOR_NODE_DEFAULTS)
    for name, f in fields.items():
        assert f.metadata['unit'] is not None and f.metadata['description'], name
        if isinstance(f.default, float):
            assert f.metadata['low'] is not None and f.metadata['high'] is not None, name
        assert flat[name] == getattr(defaults, name), name
    assert est.load_estimator_params(flat) == defaults


@pytest.mark.parametrize('bad', [{'method': 'kalman'}, {'gyro_integration': 'rk4'},
                                 {'init_mode': 'guess'}, {'weighted_norm_threshold': -1.0},
                                 {'cf_kp': float('nan')}])
def test_bad_parameters_are_refused(bad: dict) -> None:
    """Check: bad parameters are refused."""
    with pytest.raises(ConfigError):
        est.EstimatorParams(**bad)
    with pytest.raises(ConfigError):
        est.load_estimator_params(bad)


def test_scenario_default_matches_launcher_default() -> None:
    """Check: scenario default matches launcher default."""
    flat = load_parameter_file(LAUNCH_CONFIG, 'launch_sim')
    p = est.EstimatorParams()
    for axis in ('roll', 'pitch', 'yaw'):
        assert flat.get(f'scenario.tube_{axis}_deg', 0.0) == getattr(p, f'init_{axis}_deg')


# --- building blocks --------------------------------------------------------------------------

def test_accel_tilt_exact_on_static_attitudes_including_roll_past_90() -> None:
    """Check: accel tilt exact on static attitudes including roll past 90."""
    rolls = np.radians([0.0, 30.0, -60.0, 89.0, 95.0, 120.0, -120.0, 179.0, -179.5])
    pitches = np.radians([0.0, 10.0, -45.0, 60.0, -20.0, 5.0, -5.0, 30.0, -80.0])
    euler = np.stack([rolls, pitches, np.radians(np.arange(rolls.size) * 37.0 - 150.0)], -1)
    tilt = est.accel_tilt(gravity_force(euler))
    np.testing.assert_allclose(frames.wrap_angle(tilt - euler[:, :2]), 0.0, atol=1e-12)
    # The paper's atan(f_y / f_z) would fold roll 120 deg onto -60 deg.
    assert math.degrees(tilt[5, 0]) == pytest.approx(120.0, abs=1e-9)


def test_gyro_quaternion_exact_for_constant_rate() -> None:
    """Check: gyro quaternion exact for constant rate."""
    omega = np.array([1.9, -0.3, 0.4])  # rad/s, a fast roll with pitch and yaw rates
    t = np.arange(301) / 100.0
    q0 = frames.euler_to_quat(np.radians([10.0, -5.0, 30.0]))
    p = params(method='gyro', init_roll_deg=10.0, init_pitch_deg=-5.0, init_yaw_deg=30.0)
    out = est.run(p, np.tile([0.0, 0.0, -G0], (1, t.size, 1)),
                  np.tile(omega, (1, t.size, 1)), t)
    truth = frames.quat_multiply(q0, frames.quat_from_rotvec(t[:, None] * omega))
    dot = np.abs(np.sum(out.q_ned_frd[0] * truth, axis=-1))
    np.testing.assert_allclose(dot, 1.0, atol=1e-12)


def test_gyro_euler_exact_for_constant_roll_rate() -> None:
    """Check: gyro euler exact for constant roll rate."""
    t = np.arange(201) / 100.0
    p = params(method='gyro', gyro_integration='euler')
    out = est.run(p, np.tile([0.0, 0.0, -G0], (1, t.size, 1)),
                  np.tile([2.5, 0.0, 0.0], (1, t.size, 1)), t)
    np.testing.assert_allclose(frames.wrap_angle(out.euler[0, :, 0] - 2.5 * t), 0.0,
                               atol=1e-12)
    np.testing.assert_allclose(out.euler[0, :, 1:], 0.0, atol=1e-15)


def test_euler_and_quaternion_integration_agree_at_small_angles() -> None:
    """Check: euler and quaternion integration agree at small angles."""
    rng = np.random.default_rng(3)
    t = np.arange(1001) / 100.0
    omega = 0.02 * np.sin(np.outer(t, [1.0, 1.7, 0.6]) + rng.uniform(0, 6, 3))[None]
    f = np.tile([0.0, 0.0, -G0], (1, t.size, 1))
    a = est.run(params(method='gyro'), f, omega, t).euler
    b = est.run(params(method='gyro', gyro_integration='euler'), f, omega, t).euler
    assert np.max(np.abs(a)) > 1e-3  # the attitude does move
    np.testing.assert_allclose(a, b, atol=2e-5)  # second order: 1e-3 of the angles


def test_euler_rates_match_quaternion_derivative() -> None:
    """Check: euler rates match quaternion derivative."""
    euler = np.radians([100.0, 20.0, -40.0])
    omega = np.array([0.7, -0.2, 0.3])
    h = 1e-6
    q1 = frames.quat_integrate_body_rate(frames.euler_to_quat(euler), omega, h)
    numeric = frames.wrap_angle(frames.quat_to_euler(q1) - euler) / h
    np.testing.assert_allclose(est.euler_rates(euler, omega), numeric, atol=1e-5)


def test_weights_sum_to_one_sigmoid_monotone_and_limits() -> None:
    """Check: weights sum to one sigmoid monotone and limits."""
    x = np.linspace(0.0, 0.02, 401)
    s = est.sigmoid_weight(x, 0.003, 0.0005)
    assert np.all(np.diff(s) < 0.0)
    assert s[0] > 0.997 and s[-1] < 1e-12
    assert est.sigmoid_weight(0.003, 0.003, 0.0005) == pytest.approx(0.5)
    assert np.all(np.isfinite(est.sigmoid_weight(np.array([-1e9, 1e9]), 0.003, 1e-6)))
    r = est.rate_weight(np.array([0.0, 0.05, 0.1, 2.0]), 0.1)
    np.testing.assert_allclose(r, [1.0, 0.5, 0.0, 0.0])
    d = synthetic_launch(2, seed=1, duration=6.0)
    out = est.run(params(), d['f'], d['omega'], d['t'])
    np.testing.assert_array_equal(out.w_accel + out.w_gyro, 1.0)
    assert out.w_accel.min() >= 0.0 and out.w_accel.max() <= 1.0


# --- complementary filter ---------------------------------------------------------------------

def test_complementary_converges_to_accel_with_gyro_bias() -> None:
    """Check: complementary converges to accel with gyro bias."""
    t = np.arange(6001) / 100.0
    tilt = np.radians([10.0, -5.0, 0.0])
    f = np.tile(gravity_force(tilt), (1, t.size, 1))
    omega = np.tile([0.01, -0.02, 0.005], (1, t.size, 1))  # constant bias, rad/s
    out = est.run(params(method='complementary', cf_kp=0.8, cf_ki=0.16), f, omega, t)
    np.testing.assert_allclose(out.euler[0, -1, :2], tilt[:2], atol=1e-4)
    # Type-2 loop: the integrator absorbs the bias in Euler rates.
    assert np.all(np.abs(out.state.x_i) > 0.004)


def test_complementary_step_response_matches_design() -> None:
    """A step in the accelerometer tilt follows (Kp s + Ki) / (s^2 + Kp s + Ki)."""
    kp, ki = 1.2, 0.36  # zeta = 1, omega_n = 0.6 rad/s
    rate = 1000.0
    t = np.arange(int(15 * rate) + 1) / rate
    step_angle = 0.05
    euler = np.zeros((t.size, 3))
    euler[:, 1] = np.where(t > 0.0, step_angle, 0.0)
    f = gravity_force(euler)[None]
    out = est.run(params(method='complementary', cf_kp=kp, cf_ki=ki), f,
                  np.zeros_like(f), t)
    wn = math.sqrt(ki)
    # Critically damped (Kp s + Ki)/(s + wn)^2 step response.
    analytic = step_angle * (1.0 - np.exp(-wn * t) * (1.0 + wn * t) + kp * t * np.exp(-wn * t))
    np.testing.assert_allclose(out.euler[0, :, 1], analytic, atol=step_angle * 5e-3)
    assert out.euler[0, :, 1].max() > step_angle * 1.05  # the designed overshoot


# --- weighted fusion --------------------------------------------------------------------------

def test_weighted_follows_gyro_in_maneuver_and_accel_when_stable() -> None:
    """Check: weighted follows gyro in maneuver and accel when stable."""
    t = np.arange(801) / 100.0
    maneuver = t < 3.0
    omega = np.zeros((t.size, 3))
    omega[maneuver, 0] = 0.5  # rad/s roll: fails the rate test
    truth = np.zeros((t.size, 3))
    truth[:, 0] = np.minimum(t, 3.0) * 0.5
    f = gravity_force(truth)
    f[maneuver, 0] += 2.0  # surge: fails the norm test and ruins accel pitch
    f[~maneuver] = gravity_force(truth[~maneuver] + np.radians([0.5, -0.3, 0.0]))
    p = params(method='weighted')
    out = est.run(p, f[None], omega[None], t)
    gyro = est.run(params(method='gyro'), f[None], omega[None], t)
    np.testing.assert_allclose(out.euler[0, maneuver], gyro.euler[0, maneuver], atol=1e-12)
    assert np.all(out.maneuver[0, maneuver][1:] == est.MANEUVER_HIGH)
    late = t > 3.1
    np.testing.assert_allclose(out.euler[0, late, :2], out.euler_accel[0, late], atol=1e-4)
    assert np.all(out.maneuver[0, late] == est.MANEUVER_STABLE)
    assert np.all(out.w_accel[0, late] > 0.99)


def test_weighted_beats_single_sensors_on_synthetic_launch(launch: dict) -> None:
    """Check: weighted beats single sensors on synthetic launch."""
    # improved is told the sensor it is given: Table 1, its random noise white (per sample).
    spec = {'improved': est.load_profile(CONFIG.parent / 'sensors' / 'table1_per_sample.yaml')}
    res = {m: rms_deg(est.run(params(method=m, **spec.get(m, {})), launch['f'],
                              launch['omega'], launch['t']), launch['euler'])
           for m in ('accel', 'gyro', 'weighted', 'improved')}
    assert res['weighted'][1] < 1.0 and res['weighted'][0] < 1.0
    assert res['accel'][1] > 3.0 * res['weighted'][1]
    assert res['improved'][1] < res['weighted'][1]


# --- robustness, consistency, reference -------------------------------------------------------

@pytest.mark.parametrize('method', est.METHODS)
def test_no_nan_from_nan_zero_or_masked_input(method: str, launch: dict) -> None:
    """Check: no nan from nan zero or masked input."""
    f, omega = launch['f'][:2].copy(), launch['omega'][:2].copy()
    f[0, 100] = np.nan
    f[0, 101] = 0.0
    f[1, 200:205] = np.inf
    omega[0, 150] = np.nan
    omega[1, 300, 2] = -np.inf
    mask = np.ones(f.shape[:2], dtype=bool)
    mask[1, 400:410] = False
    t = launch['t'].copy()
    out = est.run(params(method=method), f, omega, t, valid_input=mask)
    for name in ('euler', 'q_ned_frd', 'w_accel', 'w_gyro', 'bias'):
        assert np.all(np.isfinite(getattr(out, name))), name
    ref = est.run(params(method=method), launch['f'][:2], launch['omega'][:2], t)
    err = np.degrees(np.abs(frames.wrap_angle(out.euler - ref.euler)))
    assert err.max() < 2.0  # a few lost samples cost little


def test_nan_gyro_propagates_last_good_rate() -> None:
    """Check: nan gyro propagates last good rate."""
    p = params(method='gyro')
    state = est.init_state(p, 1)
    f = np.array([[0.0, 0.0, -G0]])
    state, _ = est.step(p, state, f, np.array([[1.0, 0.0, 0.0]]), 0.0)
    state, _ = est.step(p, state, f, np.array([[1.0, 0.0, 0.0]]), 0.01)
    state, out = est.step(p, state, f, np.array([[np.nan, 0.0, 0.0]]), 0.01)
    assert out.euler[0, 0] == pytest.approx(0.02, abs=1e-12)
    state, out = est.step(p, state, f, np.array([[1.0, 0.0, 0.0]]), float('nan'))
    assert out.euler[0, 0] == pytest.approx(0.02, abs=1e-12)  # bad dt: no propagation


@pytest.mark.parametrize('method', est.METHODS)
@pytest.mark.parametrize('integration', est.GYRO_INTEGRATIONS)
def test_batch_equals_single_runs_bit_for_bit(method: str, integration: str,
                                              launch: dict) -> None:
    """Check: batch equals single runs bit for bit."""
    p = params(method=method, gyro_integration=integration, weighted_norm_tau=0.05)
    n = 600
    f, omega, t = launch['f'][:4, :n], launch['omega'][:4, :n], launch['t'][:n]
    batch = est.run(p, f, omega, t)
    for r in range(4):
        single = est.run(p, f[r:r + 1], omega[r:r + 1], t)
        for name in ('euler', 'q_ned_frd', 'w_accel', 'maneuver', 'valid', 'bias'):
            np.testing.assert_array_equal(getattr(batch, name)[r], getattr(single, name)[0])
    # The node's path: one step per message with R = 1.
    state = est.init_state(p, 1)
    for k in range(n):
        state, out = est.step(p, state, f[2:3, k], omega[2:3, k],
                              t[k] - t[k - 1] if k else 0.0)
        assert np.array_equal(out.euler[0], batch.euler[2, k])


@pytest.mark.parametrize('method', est.METHODS)
@pytest.mark.parametrize('integration', est.GYRO_INTEGRATIONS)
@pytest.mark.parametrize('interp', est.RATE_INTERPOLATIONS)
def test_reference_loop_matches_batch(method: str, integration: str, interp: str,
                                      launch: dict) -> None:
    """Check: the per-sample float loop (the live hot path) matches the batch."""
    p = params(method=method, gyro_integration=integration, rate_interpolation=interp)
    f, omega, t = launch['f'][:2], launch['omega'][:2], launch['t']
    ref = est.run_reference(p, f, omega, t)
    batch = est.run(p, f, omega, t).euler
    np.testing.assert_allclose(frames.wrap_angle(ref - batch), 0.0, atol=1e-9)


def test_trapezoid_rate_reduces_integration_error(launch: dict) -> None:
    """Check: trapezoid rate reduces integration error."""
    d = synthetic_launch(1, seed=0, errors=False)
    errs = {}
    for interp in est.RATE_INTERPOLATIONS:
        out = est.run(params(method='gyro', rate_interpolation=interp), d['f'], d['omega'],
                      d['t'])
        errs[interp] = np.max(np.abs(frames.wrap_angle(out.euler - d['euler'])))
    assert errs['trapezoid'] < 0.2 * errs['hold']


# --- initialisation ---------------------------------------------------------------------------

def test_accel_window_initialisation() -> None:
    """Check: accel window initialisation."""
    t = np.arange(401) / 100.0
    tilt = np.radians([4.0, -3.0, 0.0])
    f = np.tile(gravity_force(tilt), (t.size, 1))
    f[t < 1.0, 0] += 3.0  # deceleration at power-on: norm test fails
    omega = np.zeros((t.size, 3))
    p = params(method='weighted', init_mode='accel_window', init_window=0.5,
               init_yaw_deg=20.0)
    out = est.run(p, f[None], omega[None], t)
    first = int(np.argmax(out.valid[0]))
    # Stable once the rest detector's low-pass has settled after the 3 m/s^2 step
    # (deviation 3 exp(-t / rest_tau) below rest_accel_threshold), then init_window.
    settle = p.rest_tau * math.log(3.0 / p.rest_accel_threshold)
    assert t[first] == pytest.approx(1.0 + settle + 0.5, abs=0.02)
    assert not out.valid[0, :first].any() and out.valid[0, first:].all()
    assert np.all(out.maneuver[0, :first] == est.MANEUVER_INIT)
    np.testing.assert_allclose(out.euler[0, first], [tilt[0], tilt[1], 20 * DEG], atol=1e-9)
    assert np.all(np.isfinite(out.euler))
    launcher = est.run(params(method='weighted'), f[None], omega[None], t)
    assert launcher.valid.all()


def test_improved_from_rest_keeps_the_tilt_under_motion_that_comes_back() -> None:
    """
    Check: from rest, the tilt stays right under back-and-forth motion while the bias moves.

    A tilted body at rest for 5 s, then shaken north and south (4 m/s^2 at 0.5 Hz: a velocity
    swinging by 2.5 m/s, so the zero-velocity measurement is weak all the time) while its
    gyro bias moves 0.2 deg/s away from the one at rest, for 55 s: the velocity the shaking
    gives comes back, so the tilt stays right; the gyro alone drifts by degrees.
    """
    t = np.arange(6001) / 100.0
    euler = np.radians([5.0, -3.0, 0.0])
    q = np.tile(frames.euler_to_quat(euler), (t.size, 1))
    f_world = np.zeros((t.size, 3))
    f_world[:, 2] = -G0
    moving = t >= 5.0
    f_world[moving, 0] = 4.0 * np.sin(np.pi * (t[moving] - 5.0))
    f = frames.quat_rotate_inverse(q, f_world)
    omega = np.full((t.size, 3), [0.004, -0.003, 0.0])  # bias at rest, rad/s
    omega[moving, :2] += np.radians(0.2) * np.array([1.0, 1.0]) / math.sqrt(2.0)
    late = t >= 40.0
    out = est.run(params(method='improved', init_mode='accel_window'), f[None], omega[None], t)
    assert out.valid[0, t >= 3.0].all()
    err = np.degrees(np.abs(frames.wrap_angle(out.euler[0, :, :2] - euler[:2])))
    # Measured 0.91 deg at most after 40 s (the vqf peer: 0.97; weighted 4.3, gyro 21).
    assert err[late].max() < 1.5
    gyro = est.run(params(method='gyro', init_mode='accel_window'), f[None], omega[None], t)
    err = np.degrees(np.abs(frames.wrap_angle(gyro.euler[0, :, :2] - euler[:2])))
    assert err[late].max() > 3.0


def test_launcher_mode_starts_at_launcher_attitude() -> None:
    """Check: launcher mode starts at launcher attitude."""
    p = params(method='weighted', init_roll_deg=5.0, init_pitch_deg=30.0, init_yaw_deg=-90.0)
    f = np.tile([-4.9, 0.0, -G0], (1, 3, 1))  # decelerating: accel tilt is far off
    out = est.run(p, f, np.zeros_like(f), np.arange(3) / 100.0)
    np.testing.assert_allclose(out.euler[0, 0], np.radians([5.0, 30.0, -90.0]), atol=1e-12)


# --- the simulated launch (small seeded Monte Carlo) ------------------------------------------

@pytest.mark.parametrize('reading', ['per_sample', 'per_run'])
def test_improved_beats_weighted_on_simulated_launch(reading: str) -> None:
    """Check: improved beats weighted under both readings of Table 1's noise."""
    dataset = pytest.importorskip('auv_attitude.core.simulation.dataset')
    sim = load_parameter_file(LAUNCH_CONFIG, 'launch_sim')
    sim.update({'imu.gyro_noise_reading': reading, 'imu.accel_noise_reading': reading})
    config = dataset.LaunchConfig.from_flat(sim)
    data = dataset.make_launch_data(config, rate_hz=100.0, runs=20, seed=20260)
    flat = load_parameter_file(CONFIG, 'attitude_estimator')
    # Every method is told the simulated sensor, as the Monte Carlo tells it.
    sensor = montecarlo.sensor_figures(config.imu, 100.0)
    res = {}
    for method in ('accel', 'gyro', 'weighted', 'improved'):
        p = dataclasses.replace(estimator_file_params(flat, launch=True)[0], method=method,
                                **sensor)
        res[method] = rms_deg(est.run(p, data.f_meas, data.omega_meas, data.t), data.euler)
    assert np.all(res['weighted'] < 1.0)
    assert res['accel'][1] > 3.0 * res['weighted'][1]
    # Measured (20 runs, roll / pitch deg): per_sample improved 0.19 / 0.34, weighted
    # 0.41 / 0.50, gyro 0.28 / 0.39; per_run improved 0.51 / 0.48, weighted 0.59 / 0.56,
    # gyro 2.9 / 2.4.  A filter that lost its bias or misalignment estimates would sit at the
    # accelerometer's misalignment floor (0.6-0.75) or drift as the gyro does.
    assert np.all(res['improved'] < 0.95 * res['weighted'])
    assert np.all(res['improved'] < res['gyro'])
    if reading == 'per_run':
        assert np.all(res['improved'] < 0.3 * res['gyro'])
