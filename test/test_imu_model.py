# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the IMU error model (auv_attitude.core.simulation.imu_model)."""

from __future__ import annotations

import dataclasses
import hashlib
import math
from pathlib import Path

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, describe, load_parameter_file
from auv_attitude.core.simulation import imu_model
from auv_attitude.core.simulation.imu_model import (
    draw_errors, ImuErrors, ImuSpec, lever_arm_specific_force, load_imu_spec, measure,
    measure_counted, noise_covariance, noise_sigma, random_walk, spec_si, white_noise_sigma)
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
G0 = 9.80665
RATE = 100.0
N_RUNS = 20000

ERROR_FIELDS = ('accel_bias', 'accel_scale_factor', 'accel_misalignment', 'accel_noise',
                'gyro_bias', 'gyro_scale_factor', 'gyro_misalignment', 'gyro_noise')


#: Table 1's random noise read as white noise, drawn at every sample (not the default).
WHITE = {'gyro_noise_reading': 'per_sample', 'accel_noise_reading': 'per_sample'}


def white_spec(**kw) -> ImuSpec:
    """Return Table 1 with its random noise read per sample (white), plus overrides."""
    return ImuSpec(**{**WHITE, **kw})


def zero_spec(**kw) -> ImuSpec:
    """Return a spec with every error term zero, plus overrides."""
    values = dict.fromkeys(ERROR_FIELDS, 0.0)
    values.update(kw)
    return ImuSpec(**values)


def level_at_rest(samples: int, runs: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Return true (f, omega) of a level vehicle at rest, FRD, (runs, samples, 3)."""
    f = np.zeros((runs, samples, 3))
    f[..., 2] = -G0
    return f, np.zeros((runs, samples, 3))


# --- spec and conversions ---------------------------------------------------------------


def test_defaults_are_table1_in_datasheet_units():
    """Check the defaults are the paper's Table 1 in datasheet units."""
    spec = ImuSpec()
    assert (spec.accel_bias, spec.accel_scale_factor, spec.accel_misalignment,
            spec.accel_noise) == (0.1, 300.0, 10.0, 1.0)
    assert (spec.gyro_bias, spec.gyro_scale_factor, spec.gyro_misalignment,
            spec.gyro_noise) == (80.0, 5000.0, 1.0, 0.25)
    assert spec.spec_is == 'sigma' and spec.noise_is == 'per_sample'
    # Table 1's random noise is read once per run by default (docs/IMU_MODEL.md section 3).
    assert spec.gyro_noise_reading == 'per_run' and spec.accel_noise_reading == 'per_run'
    assert spec.g == G0
    assert len(spec.r_imu) == 3


def test_every_field_is_documented():
    """Check every field has a unit, a description and a source."""
    for entry in describe(ImuSpec, prefix='imu.'):
        assert entry['description'], entry['name']
        assert entry['source'], entry['name']
        assert 'unit' in entry


def test_si_conversion():
    """Check the datasheet -> SI conversions."""
    si = spec_si(ImuSpec())
    assert si.accel_bias == pytest.approx(0.1e-3 * G0)
    assert si.accel_scale_factor == pytest.approx(3.0e-4)
    assert si.accel_misalignment == pytest.approx(0.010)
    assert si.accel_noise == pytest.approx(1.0e-3 * G0)
    assert si.gyro_bias == pytest.approx(80.0 / 3600.0 * math.pi / 180.0)
    assert si.gyro_bias == pytest.approx(3.8785e-4, rel=1e-4)
    assert si.gyro_scale_factor == pytest.approx(5.0e-3)
    assert si.gyro_misalignment == pytest.approx(math.radians(1.0))
    assert si.gyro_noise == pytest.approx(math.radians(0.25))
    assert si.accel_range == pytest.approx(16.0 * G0)
    assert si.gyro_range == pytest.approx(math.radians(2000.0))


# --- drawn statistics ---------------------------------------------------------------------


@pytest.fixture(scope='module')
def sigma_draw() -> ImuErrors:
    """Return 20000 runs drawn from the default spec."""
    return draw_errors(ImuSpec(), N_RUNS, np.random.default_rng(20260101), rate_hz=RATE)


def test_sigma_draw_shapes(sigma_draw):
    """Check the shapes of the drawn errors."""
    e = sigma_draw
    assert e.runs == N_RUNS
    for name in ('accel_bias', 'accel_scale', 'gyro_bias', 'gyro_scale'):
        assert getattr(e, name).shape == (N_RUNS, 3), name
    assert e.accel_misalignment.shape == (N_RUNS, 3, 3)
    assert e.gyro_misalignment.shape == (N_RUNS, 3, 3)
    assert e.accel_noise_sigma.shape == (3,) and e.gyro_noise_sigma.shape == (3,)
    assert e.rate_hz == RATE


def test_sigma_draw_statistics(sigma_draw):
    """Check the drawn std against the 1-sigma figures, zero diagonal, independence."""
    e, si = sigma_draw, spec_si(ImuSpec())
    # Sample std of N normals has relative std error 1/sqrt(2N) = 0.5 %: 3 % is 6 sigma.
    pairs = [(e.accel_bias, si.accel_bias), (e.accel_scale, si.accel_scale_factor),
             (e.gyro_bias, si.gyro_bias), (e.gyro_scale, si.gyro_scale_factor)]
    for values, sigma in pairs:
        np.testing.assert_allclose(values.std(axis=0), sigma, rtol=0.03)
        np.testing.assert_allclose(values.mean(axis=0), 0.0, atol=4.0 * sigma / math.sqrt(N_RUNS))
    off = ~np.eye(3, dtype=bool)
    for m, sigma in ((e.accel_misalignment, si.accel_misalignment),
                     (e.gyro_misalignment, si.gyro_misalignment)):
        np.testing.assert_allclose(m[:, off].std(axis=0), sigma, rtol=0.03)
        assert np.all(np.diagonal(m, axis1=1, axis2=2) == 0.0)
        # Six independent off-diagonal terms: not skew-symmetric, uncorrelated.
        corr = np.corrcoef(m[:, off].T)
        assert np.max(np.abs(corr - np.eye(6))) < 0.05
    assert np.corrcoef(e.accel_bias[:, 0], e.gyro_bias[:, 0])[0, 1] == pytest.approx(0, abs=0.05)


def test_max_mode_is_uniform_and_bounded():
    """Check 'max' draws stay within +-value with std value/sqrt(3)."""
    spec = ImuSpec(spec_is='max')
    si = spec_si(spec)
    e = draw_errors(spec, N_RUNS, np.random.default_rng(7), rate_hz=RATE)
    off = ~np.eye(3, dtype=bool)
    cases = [(e.accel_bias, si.accel_bias), (e.accel_scale, si.accel_scale_factor),
             (e.accel_misalignment[:, off], si.accel_misalignment),
             (e.gyro_bias, si.gyro_bias), (e.gyro_scale, si.gyro_scale_factor),
             (e.gyro_misalignment[:, off], si.gyro_misalignment)]
    for values, bound in cases:
        assert np.all(np.abs(values) <= bound)
        assert np.max(np.abs(values)) > 0.99 * bound  # the whole interval is used
        np.testing.assert_allclose(values.std(axis=0), bound / math.sqrt(3.0), rtol=0.03)
    assert np.all(np.diagonal(e.gyro_misalignment, axis1=1, axis2=2) == 0.0)
    # The noise stays a normal with the same per-sample sigma.
    np.testing.assert_allclose(e.gyro_noise_sigma, si.gyro_noise)


def test_same_seed_identical_and_different_seed_different():
    """Check seeding: equal seeds bit-identical, different seeds differ."""
    spec = ImuSpec()
    a = draw_errors(spec, 50, np.random.default_rng(42), rate_hz=RATE)
    b = draw_errors(spec, 50, np.random.default_rng(42), rate_hz=RATE)
    c = draw_errors(spec, 50, np.random.default_rng(43), rate_hz=RATE)
    for f in dataclasses.fields(ImuErrors):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        assert np.array_equal(va, vb), f.name
    assert not np.array_equal(a.gyro_bias, c.gyro_bias)
    assert not np.array_equal(a.accel_misalignment, c.accel_misalignment)

    f_true, w_true = level_at_rest(200, runs=50)
    m1 = measure(spec, a, f_true, w_true, np.random.default_rng(5))
    m2 = measure(spec, b, f_true, w_true, np.random.default_rng(5))
    m3 = measure(spec, a, f_true, w_true, np.random.default_rng(6))
    assert np.array_equal(m1[0], m2[0]) and np.array_equal(m1[1], m2[1])
    assert not np.array_equal(m1[0], m3[0]) and not np.array_equal(m1[1], m3[1])


def test_first_runs_do_not_depend_on_run_count():
    """Check the first runs of a draw do not depend on the run count."""
    spec = ImuSpec()
    small = draw_errors(spec, 5, np.random.default_rng(9), rate_hz=RATE)
    large = draw_errors(spec, 500, np.random.default_rng(9), rate_hz=RATE)
    assert np.array_equal(small.gyro_bias, large.gyro_bias[:5])
    assert np.array_equal(small.accel_misalignment, large.accel_misalignment[:5])


def test_bad_runs_and_rate_are_refused():
    """Check a bad run count or rate raises ValueError."""
    rng = np.random.default_rng(0)
    for runs in (0, -3, 2.5, True):
        with pytest.raises(ValueError):
            draw_errors(ImuSpec(), runs, rng, rate_hz=RATE)
    for rate in (0.0, -100.0, math.inf, math.nan):
        with pytest.raises(ValueError):
            draw_errors(ImuSpec(), 3, rng, rate_hz=rate)
        with pytest.raises(ValueError):
            noise_covariance(ImuSpec(), rate)


# --- measurement ---------------------------------------------------------------------------


def test_error_free_spec_returns_input_exactly():
    """Check an all-zero spec returns the input bit for bit."""
    spec = zero_spec()
    rng = np.random.default_rng(1)
    e = draw_errors(spec, 4, rng, rate_hz=RATE)
    f_true = rng.normal(0.0, 20.0, (4, 300, 3))
    w_true = rng.normal(0.0, 2.0, (4, 300, 3))
    f, w = measure(spec, e, f_true, w_true, np.random.default_rng(2))
    assert np.array_equal(f, f_true)
    assert np.array_equal(w, w_true)


def test_static_noise_std_matches_sigma():
    """Check the noise of a long static record against the per-sample sigma."""
    spec = zero_spec(accel_noise=1.0, gyro_noise=0.25, **WHITE)
    e = draw_errors(spec, 2, np.random.default_rng(3), rate_hz=RATE)
    f_true, w_true = level_at_rest(100000, runs=2)
    f, w = measure(spec, e, f_true, w_true, np.random.default_rng(4))
    np.testing.assert_allclose((f - f_true).std(axis=1), 1.0e-3 * G0, rtol=0.02)
    np.testing.assert_allclose((w - w_true).std(axis=1), math.radians(0.25), rtol=0.02)
    np.testing.assert_allclose((w - w_true).mean(axis=1), 0.0, atol=5 * math.radians(0.25) / 300)
    # Samples are white: lag-1 autocorrelation near zero.
    d = (w - w_true)[0, :, 0]
    assert abs(np.corrcoef(d[:-1], d[1:])[0, 1]) < 0.02


def test_static_bias_is_constant_per_run():
    """Check the bias is the drawn constant on every sample of its run."""
    spec = zero_spec(accel_bias=0.1, gyro_bias=80.0)
    e = draw_errors(spec, 3, np.random.default_rng(3), rate_hz=RATE)
    f_true, w_true = level_at_rest(10, runs=3)
    f, w = measure(spec, e, f_true, w_true, np.random.default_rng(4))
    np.testing.assert_allclose(w, np.broadcast_to(e.gyro_bias[:, None, :], w.shape), atol=0)
    np.testing.assert_allclose(f - f_true, np.broadcast_to(e.accel_bias[:, None, :], f.shape),
                               rtol=1e-9, atol=1e-15)


def test_scale_factor_and_misalignment_on_known_input():
    """Check (I + S + M) x on a hand-computed case."""
    spec = zero_spec()
    e = draw_errors(spec, 1, np.random.default_rng(0), rate_hz=RATE)
    s_a = np.array([[1e-3, -2e-3, 3e-3]])
    s_g = np.array([[5e-3, 0.0, -5e-3]])
    m_g = np.zeros((1, 3, 3))
    m_g[0, 1, 0] = 0.01  # x rate leaks into y
    m_g[0, 2, 0] = -0.02  # and into z
    e = dataclasses.replace(e, accel_scale=s_a, gyro_scale=s_g, gyro_misalignment=m_g)
    f_true = np.array([[[1.0, 2.0, -G0]]])
    w_true = np.array([[[2.0, 0.0, 0.5]]])
    f, w = measure(spec, e, f_true, w_true, np.random.default_rng(1))
    np.testing.assert_allclose(f[0, 0], [1.001, 2.0 * 0.998, -G0 * 1.003], rtol=1e-12)
    np.testing.assert_allclose(w[0, 0], [2.0 * 1.005, 0.01 * 2.0, 0.5 * 0.995 - 0.02 * 2.0],
                               rtol=1e-12)


def test_drawn_scale_factor_statistics_through_measure():
    """Check the scale-factor spread seen through measure()."""
    spec = zero_spec(gyro_scale_factor=5000.0)
    e = draw_errors(spec, N_RUNS, np.random.default_rng(11), rate_hz=RATE)
    w_true = np.zeros((1, 1, 3))
    w_true[..., 0] = math.radians(100.0)
    _, w = measure(spec, e, np.zeros((1, 1, 3)), w_true, np.random.default_rng(1))
    ratio = w[:, 0, 0] / w_true[0, 0, 0] - 1.0
    assert ratio.std() == pytest.approx(5.0e-3, rel=0.03)
    np.testing.assert_array_equal(w[:, 0, 1:], 0.0)


def test_one_trajectory_broadcasts_over_runs():
    """Check one trajectory broadcasts over runs and bad shapes are refused."""
    spec = ImuSpec()
    e = draw_errors(spec, 7, np.random.default_rng(0), rate_hz=RATE)
    f_true, w_true = level_at_rest(20, runs=1)
    f, w = measure(spec, e, f_true, w_true, np.random.default_rng(1))
    assert f.shape == (7, 20, 3) and w.shape == (7, 20, 3)
    with pytest.raises(ValueError, match='f_true_frd'):
        measure(spec, e, np.zeros((3, 20, 3)), np.zeros((3, 20, 3)), np.random.default_rng(1))
    with pytest.raises(ValueError, match='omega_true_frd'):
        measure(spec, e, f_true, np.zeros((20, 3)), np.random.default_rng(1))


def test_range_clip_saturates_and_counts():
    """Check the full-scale clip and the per-run clip counts."""
    spec = zero_spec()
    e = draw_errors(spec, 2, np.random.default_rng(0), rate_hz=RATE)
    w_true = np.zeros((2, 5, 3))
    w_true[0, 1, 2] = math.radians(2500.0)
    w_true[0, 3, 0] = -math.radians(3000.0)
    w_true[0, 3, 1] = math.radians(2100.0)  # same sample: counted once
    f_true = np.zeros((2, 5, 3))
    f_true[1, 4, 0] = 20.0 * G0
    out = measure_counted(spec, e, f_true, w_true, np.random.default_rng(1))
    assert np.max(np.abs(out.omega_meas_frd)) == pytest.approx(math.radians(2000.0))
    assert out.omega_meas_frd[0, 3, 0] == pytest.approx(-math.radians(2000.0))
    assert out.f_meas_frd[1, 4, 0] == pytest.approx(16.0 * G0)
    np.testing.assert_array_equal(out.gyro_clipped, [2, 0])
    np.testing.assert_array_equal(out.accel_clipped, [0, 1])
    off = dataclasses.replace(spec, clip_to_range=False)
    out = measure_counted(off, e, f_true, w_true, np.random.default_rng(1))
    assert np.array_equal(out.omega_meas_frd, w_true)
    np.testing.assert_array_equal(out.gyro_clipped, [0, 0])


# --- noise conventions ---------------------------------------------------------------------


def test_per_sample_noise_is_independent_of_rate():
    """Check per-sample variances do not depend on the rate, under either reading."""
    for spec in (white_spec(), ImuSpec()):
        for rate in (50.0, 100.0, 400.0):
            accel_var, gyro_var = noise_covariance(spec, rate)
            np.testing.assert_allclose(accel_var, (1.0e-3 * G0) ** 2)
            np.testing.assert_allclose(gyro_var, math.radians(0.25) ** 2)
            assert accel_var.shape == (3,) and gyro_var.shape == (3,)


def test_density_conversion():
    """Check sigma = density * sqrt(rate / 2) and its random walk."""
    spec = white_spec(noise_is='density', accel_noise=0.1, gyro_noise=0.01)
    for rate in (100.0, 200.0):
        accel_sigma, gyro_sigma = noise_sigma(spec, rate)
        np.testing.assert_allclose(accel_sigma, 0.1e-3 * G0 * math.sqrt(rate / 2.0))
        np.testing.assert_allclose(gyro_sigma, math.radians(0.01) * math.sqrt(rate / 2.0))
        accel_var, gyro_var = noise_covariance(spec, rate)
        np.testing.assert_allclose(gyro_var, gyro_sigma ** 2)
        # With a density the random walk does not depend on the rate: density / sqrt(2).
        vrw, arw = random_walk(spec, rate)
        assert arw == pytest.approx(math.radians(0.01) / math.sqrt(2.0))
        assert vrw == pytest.approx(0.1e-3 * G0 / math.sqrt(2.0))
    # Round trip: the per-sample sigma at 100 Hz, given back as a density, gives it again.
    per_sample = white_spec()
    density = white_spec(noise_is='density', gyro_noise=0.25 / math.sqrt(50.0),
                         accel_noise=1.0 / math.sqrt(50.0))
    for a, b in zip(noise_sigma(per_sample, 100.0), noise_sigma(density, 100.0)):
        np.testing.assert_allclose(a, b)
    assert not np.allclose(noise_sigma(per_sample, 400.0)[1], noise_sigma(density, 400.0)[1])


def test_rate_is_optional_only_for_per_sample_noise():
    """Check draw_errors needs rate_hz for density noise, not for per-sample noise."""
    e = draw_errors(ImuSpec(), 3, np.random.default_rng(0))
    assert e.rate_hz is None
    np.testing.assert_allclose(e.gyro_noise_sigma, math.radians(0.25))
    with_rate = draw_errors(ImuSpec(), 3, np.random.default_rng(0), rate_hz=RATE)
    assert np.array_equal(e.gyro_bias, with_rate.gyro_bias)
    with pytest.raises(ValueError, match='rate_hz'):
        draw_errors(white_spec(noise_is='density'), 3, np.random.default_rng(0))


def test_density_noise_drawn_at_rate():
    """Check density noise is drawn with the rate given to draw_errors."""
    spec = zero_spec(noise_is='density', gyro_noise=0.01, **WHITE)
    e = draw_errors(spec, 1, np.random.default_rng(0), rate_hz=800.0)
    _, w = measure(spec, e, *level_at_rest(50000), np.random.default_rng(1))
    assert w.std() == pytest.approx(math.radians(0.01) * 20.0, rel=0.02)


def test_random_walk_at_100hz():
    """Check ARW and VRW of Table 1 at 100 Hz, read per sample (white)."""
    vrw, arw = random_walk(white_spec(), 100.0)
    assert math.degrees(arw) * 60.0 == pytest.approx(1.5)  # deg/sqrt(h)
    assert vrw * 60.0 == pytest.approx(0.0588, rel=1e-3)  # m/s/sqrt(h)
    assert math.degrees(arw * math.sqrt(20.0)) == pytest.approx(0.1118, rel=1e-3)


def test_integrated_gyro_noise_matches_arw():
    """Check integrated white gyro noise grows as ARW * sqrt(t)."""
    spec = zero_spec(gyro_noise=0.25, **WHITE)
    e = draw_errors(spec, 4000, np.random.default_rng(0), rate_hz=RATE)
    _, w = measure(spec, e, *level_at_rest(1000), np.random.default_rng(1))
    angle = w[:, :, 0].sum(axis=1) / RATE  # 10 s of integration
    _, arw = random_walk(spec, RATE)
    assert angle.std() == pytest.approx(arw * math.sqrt(10.0), rel=0.05)


# --- lever arm -----------------------------------------------------------------------------


def test_lever_arm_centripetal():
    """Check constant yaw rate with r along x gives -omega^2 r on x."""
    w0 = 3.0
    r = np.array([0.2, 0.0, 0.0])
    f0 = np.zeros((1, 4, 3))
    f0[..., 2] = -G0
    omega = np.zeros((1, 4, 3))
    omega[..., 2] = w0
    f = lever_arm_specific_force(f0, omega, np.zeros_like(omega), r)
    np.testing.assert_allclose(f[..., 0], -w0 ** 2 * 0.2)
    np.testing.assert_allclose(f[..., 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(f[..., 2], -G0)


def test_lever_arm_tangential():
    """Check angular acceleration about z with r along x gives +omega_dot r on y."""
    r = np.array([0.2, 0.0, 0.0])
    omega_dot = np.zeros((2, 3, 3))
    omega_dot[..., 2] = 5.0
    f = lever_arm_specific_force(np.zeros((2, 3, 3)), np.zeros((2, 3, 3)), omega_dot, r)
    np.testing.assert_allclose(f[..., 1], 5.0 * 0.2)  # z x x = +y
    np.testing.assert_allclose(f[..., [0, 2]], 0.0)


def test_lever_arm_roll_about_x_with_radial_offset():
    """Check the launch roll case with the IMU below the roll axis."""
    p, p_dot = 2.7, 33.0
    r = np.array([0.0, 0.0, 0.05])
    f = lever_arm_specific_force(np.zeros((1, 1, 3)), np.array([[[p, 0.0, 0.0]]]),
                                 np.array([[[p_dot, 0.0, 0.0]]]), r)
    np.testing.assert_allclose(f[0, 0], [0.0, -p_dot * 0.05, -p ** 2 * 0.05])


def test_lever_arm_zero_offset_and_general_case():
    """Check r = 0 is exact and a general case against the BAC-CAB form."""
    rng = np.random.default_rng(3)
    f0 = rng.normal(size=(5, 7, 3))
    w = rng.normal(size=(5, 7, 3))
    wd = rng.normal(size=(5, 7, 3))
    assert np.array_equal(lever_arm_specific_force(f0, w, wd, np.zeros(3)), f0)
    r = rng.normal(size=3)
    f = lever_arm_specific_force(f0, w, wd, r)
    expected = f0 + np.cross(wd, r) + w * (w @ r)[..., None] - r * (w * w).sum(-1)[..., None]
    np.testing.assert_allclose(f, expected, atol=1e-12)


# --- configuration -------------------------------------------------------------------------


def test_load_imu_spec_defaults_and_values():
    """Check loading from flat dotted names."""
    assert load_imu_spec({}) == ImuSpec()
    spec = load_imu_spec({'imu.gyro_bias': 10, 'imu.r_imu': [0.1, 0.0, 0.0],
                          'imu.spec_is': 'max', 'vehicle.mass': 100.0})
    assert spec.gyro_bias == 10.0 and spec.r_imu == (0.1, 0.0, 0.0) and spec.spec_is == 'max'


@pytest.mark.parametrize('key, value', [
    ('imu.accel_bias', -0.1),
    ('imu.gyro_noise', -1.0),
    ('imu.r_imu', [0.1, 0.2]),
    ('imu.spec_is', 'maximum'),
    ('imu.noise_is', 'psd'),
    ('imu.gyro_noise_reading', 'per_launch'),
    ('imu.accel_noise_reading', 'once'),
    ('imu.gyro_bias', 'eighty'),
    ('imu.clip_to_range', 1),
    ('imu.gyro_bais', 80.0),
])
def test_bad_values_raise_config_error_naming_the_parameter(key, value):
    """Check a bad value raises ConfigError naming the parameter."""
    with pytest.raises(ConfigError, match=key.replace('.', r'\.')):
        load_imu_spec({key: value})


@pytest.mark.parametrize('name, value', [
    ('accel_bias', -0.1), ('r_imu', (0.1, 0.2)), ('spec_is', 'maximum'),
    ('noise_is', 'psd'), ('gyro_noise', math.nan),
])
def test_direct_construction_is_validated(name, value):
    """Check ImuSpec(...) validates its fields too."""
    with pytest.raises(ConfigError, match=name):
        ImuSpec(**{name: value})


def test_launch_sim_yaml_imu_section_equals_defaults():
    """Check config/launch_sim.yaml imu: equals the defaults and is commented."""
    path = ROOT / 'config' / 'launch_sim.yaml'
    flat = load_parameter_file(path, 'launch_sim')
    imu_keys = {k[len('imu.'):] for k in flat if k.startswith('imu.')}
    assert imu_keys == {f.name for f in dataclasses.fields(ImuSpec)}
    assert load_imu_spec(flat) == ImuSpec()
    text = path.read_text(encoding='utf-8')
    block = text[text.index('    imu:'):]
    for f in dataclasses.fields(ImuSpec):
        line = next(ln for ln in block.splitlines() if ln.strip().startswith(f.name + ':'))
        assert '#' in line, f'{f.name} has no unit/source comment'


# --- the reading of Table 1's random noise ---------------------------------------------------


def _reference_case(spec: ImuSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Return (f_true, omega_true, f_meas, omega_meas) of a fixed seeded case, 4 runs x 200."""
    t = np.arange(200) / 100.0
    f = np.zeros((1, 200, 3))
    f[..., 2] = -G0
    f[..., 0] = np.sin(t)
    w = np.zeros((1, 200, 3))
    w[..., 0] = 2.0 * np.cos(3.0 * t)
    w[..., 1] = 0.1 * t
    e = draw_errors(spec, 4, np.random.default_rng(11), rate_hz=100.0)
    fm, wm = measure(spec, e, f, w, np.random.default_rng(12))
    return f, w, fm, wm


def test_per_sample_reading_is_bit_identical_to_the_old_code():
    """Check per_sample white noise gives the bytes the code gave before the reading existed."""
    # Digests computed with the code before gyro_noise_reading / accel_noise_reading existed.
    _, _, fm, wm = _reference_case(ImuSpec(gyro_noise_reading='per_sample',
                                           accel_noise_reading='per_sample'))
    assert hashlib.sha256(fm.tobytes()).hexdigest() == (
        'bd9ac432e8ce03d381879ebee595ec83e762ee66cba65ff73893eba8ad1198c7')
    assert hashlib.sha256(wm.tobytes()).hexdigest() == (
        'd744c6708c932e64bcad724f6fbe825a88a635fdf993c28d75eca3a7015dd9fa')


def _noise_part(spec, errors, x, y, sensor):
    """Return y minus everything but the random noise, (R, S, 3)."""
    x = np.broadcast_to(x, y.shape)
    matrix = errors.gyro_matrix() if sensor == 'gyro' else errors.accel_matrix()
    bias = errors.gyro_bias if sensor == 'gyro' else errors.accel_bias
    return y - x - np.einsum('rij,rsj->rsi', matrix, x) - bias[:, None, :]


def test_per_run_noise_is_constant_within_a_run_and_spread_across_runs():
    """Check per_run: one offset per run and axis, zero mean, std the declared 1-sigma."""
    spec = zero_spec(gyro_noise=0.25, accel_noise=1.0, gyro_noise_reading='per_run',
                     accel_noise_reading='per_run')
    runs = 4000
    f, w = level_at_rest(50)
    e = draw_errors(spec, runs, np.random.default_rng(5), rate_hz=RATE)
    fm, wm = measure(spec, e, f, w, np.random.default_rng(6))
    si = spec_si(spec)
    for y, x, sensor, sigma in ((wm, w, 'gyro', si.gyro_noise), (fm, f, 'accel', si.accel_noise)):
        n = _noise_part(spec, e, x, y, sensor)
        assert np.max(np.ptp(n, axis=1)) < 1e-12 * max(1.0, G0)  # constant within each run
        offset = n[:, 0, :]
        # Sample std of 4000 normals: relative std error 1.1 %, 6 % is over 5 sigma.
        np.testing.assert_allclose(offset.std(axis=0), sigma, rtol=0.06)
        np.testing.assert_allclose(offset.mean(axis=0), 0.0, atol=5.0 * sigma / math.sqrt(runs))
        assert np.max(np.abs(np.corrcoef(offset.T) - np.eye(3))) < 0.1  # independent axes
        assert len(np.unique(offset[:, 0])) == runs  # a new offset in every run


def test_per_run_gyro_noise_integrates_to_a_ramp():
    """Check a 0.25 deg/s offset held over 10 s gives 2.5 deg (1-sigma), not the ARW."""
    spec = zero_spec(gyro_noise=0.25, gyro_noise_reading='per_run')
    e = draw_errors(spec, 4000, np.random.default_rng(0), rate_hz=RATE)
    _, w = measure(spec, e, *level_at_rest(1000), np.random.default_rng(1))
    angle = np.degrees(w[:, :, 0].sum(axis=1) / RATE)
    assert angle.std() == pytest.approx(2.5, rel=0.06)
    assert random_walk(spec, RATE)[1] == 0.0  # no white noise left: no angle random walk


def test_one_sensors_reading_leaves_every_other_draw_unchanged():
    """Check per_run gyro noise changes the gyro noise term only (same stream use)."""
    f, w, fm0, wm0 = _reference_case(white_spec())
    spec = ImuSpec(gyro_noise_reading='per_run', accel_noise_reading='per_sample')
    _, _, fm1, wm1 = _reference_case(spec)
    assert fm1.tobytes() == fm0.tobytes()  # accelerometer bit-identical
    e = draw_errors(spec, 4, np.random.default_rng(11), rate_hz=100.0)
    n0 = _noise_part(spec, e, w, wm0, 'gyro')
    n1 = _noise_part(spec, e, w, wm1, 'gyro')
    # The held offset is the first sample's white-noise draw of the same run.
    np.testing.assert_allclose(n1, np.broadcast_to(n0[:, :1, :], n1.shape), atol=1e-15)
    both = ImuSpec(gyro_noise_reading='per_run', accel_noise_reading='per_run')
    _, _, fm2, wm2 = _reference_case(both)
    assert wm2.tobytes() == wm1.tobytes() and fm2.tobytes() != fm0.tobytes()


def test_per_run_reading_has_no_white_noise_but_publishes_the_offset_variance():
    """Check a per_run sensor: no white part, and its covariance is the offset's variance."""
    spec = ImuSpec(gyro_noise_reading='per_run', accel_noise_reading='per_sample')
    si = spec_si(spec)
    accel_white, gyro_white = white_noise_sigma(spec, RATE)
    np.testing.assert_array_equal(gyro_white, 0.0)
    np.testing.assert_allclose(accel_white, si.accel_noise)
    # noise_sigma is the figure: the 1-sigma of the offset over runs.
    np.testing.assert_allclose(noise_sigma(spec, RATE)[1], si.gyro_noise)
    # The published covariance is the variance of the error a consumer sees on one sample,
    # the same under both readings (docs/IMU_MODEL.md section 4), not the white part.
    accel_var, gyro_var = noise_covariance(spec, RATE)
    np.testing.assert_allclose(gyro_var, si.gyro_noise ** 2)
    np.testing.assert_allclose(accel_var, si.accel_noise ** 2)
    for other in (ImuSpec(), white_spec()):
        for a, b in zip(noise_covariance(other, RATE), (accel_var, gyro_var)):
            np.testing.assert_array_equal(a, b)
    # Measured: over runs, the noise error of any one sample has that variance.
    zero = zero_spec(gyro_noise=0.25, accel_noise=1.0)
    e = draw_errors(zero, 4000, np.random.default_rng(7), rate_hz=RATE)
    f, w = level_at_rest(20)
    fm, wm = measure(zero, e, f, w, np.random.default_rng(8))
    accel_var, gyro_var = noise_covariance(zero, RATE)
    for err, var in ((wm - w, gyro_var), (fm - f, accel_var)):
        # Over 4000 runs the sample variance has a relative std error of 2.2 %.
        np.testing.assert_allclose(err[:, 13, :].var(axis=0), var, rtol=0.12)
        assert np.max(np.ptp(err, axis=1)) < 1e-9  # and it is the same on every sample


@pytest.mark.parametrize('name', ['gyro_noise_reading', 'accel_noise_reading'])
def test_per_run_with_density_is_refused(name):
    """Check a constant offset cannot be given as a spectral density."""
    other = 'accel_noise_reading' if name == 'gyro_noise_reading' else 'gyro_noise_reading'
    with pytest.raises(ConfigError, match=name):
        ImuSpec(noise_is='density', **{name: 'per_run', other: 'per_sample'})
    with pytest.raises(ConfigError, match=name):
        load_imu_spec({'imu.noise_is': 'density', f'imu.{name}': 'per_run',
                       f'imu.{other}': 'per_sample'})
    # The default reading is per_run, so a density needs both readings set to per_sample.
    with pytest.raises(ConfigError, match='noise_is per_sample'):
        ImuSpec(noise_is='density')
    assert white_spec(noise_is='density').noise_is == 'density'


def test_module_has_no_ros_imports():
    """Check the core module imports no ROS."""
    source = Path(imu_model.__file__).read_text(encoding='utf-8')
    assert 'rclpy' not in source and '_msgs' not in source.replace('sensor_msgs/Imu', '')


def test_an_interval_mean_gyro_integrates_back_to_the_attitude():
    """Check: integrating interval-mean samples over each interval gives the attitude exactly."""
    t = np.arange(201) / 100.0
    rotvec = np.stack([2.0 * np.sin(3.0 * t), 0.5 * t ** 2, np.cos(t) - 1.0], axis=-1)
    q = frames.quat_from_rotvec(rotvec)[None]
    point = np.zeros((1, t.size, 3))  # the instant rate: wrong on purpose, only sample 0 read
    w = imu_model.sampled_rate(q, point, 100.0, 'interval_mean')
    assert w.shape == (1, t.size, 3) and np.all(w[0, 0] == 0.0)
    est = q[0, 0]
    for k in range(1, t.size):
        est = frames.quat_integrate_body_rate(est, w[0, k], 0.01)
        np.testing.assert_allclose(np.abs(np.sum(est * q[0, k])), 1.0, atol=1e-12)
    assert imu_model.sampled_rate(q, point, 100.0, 'point') is point
    with pytest.raises(ValueError, match='interval_mean'):
        imu_model.sampled_rate(q, point, 100.0, 'average')
