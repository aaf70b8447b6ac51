# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the least-squares complementary-filter gain design."""

from __future__ import annotations

import math

from auv_attitude.core import frames
from auv_attitude.core.analysis import tuning
from auv_attitude.core.estimation import estimators as est
import numpy as np
import pytest

G0 = 9.80665
SMALL_GRID = {'kp_grid': (0.03, 0.1, 0.3, 1.0, 3.0), 'zeta_grid': (0.5, 1.0, 2.0)}
# Coarser still: one decade apart, enough to start the refinement on the right side.
COARSE_GRID = {'kp_grid': (0.1, 1.0, 10.0), 'zeta_grid': (1.0, 2.0)}
# The wobble is slow (0.2-0.3 rad/s) and the fitted bandwidths are below 5 rad/s, so 10 Hz
# over 16 s resolves it; the cost of every filter run is proportional to the sample count.
RATE_HZ = 10.0
DURATION = 16.0


def quasi_static(runs: int, seed: int, *, rate_hz: float = RATE_HZ, duration: float = DURATION,
                 accel_noise: float = 0.03, gyro_bias: float = 0.004
                 ) -> dict[str, np.ndarray]:
    """
    Return a slow roll/pitch wobble with a noisy accelerometer and a biased gyro.

    The accelerometer tilt is noisy but unbiased and the gyro is smooth but drifts, so the
    output-error optimum is an interior point: neither gain can go to 0 or infinity.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * rate_hz) + 1) / rate_hz
    phase = rng.uniform(0.0, 2.0 * np.pi, (runs, 1, 2))
    freq = np.array([0.3, 0.2])
    amp = np.radians([8.0, 4.0])
    ang = amp * np.sin(freq * t[None, :, None] + phase)
    dang = amp * freq * np.cos(freq * t[None, :, None] + phase)
    euler = np.concatenate([ang, np.zeros((runs, t.size, 1))], -1)
    # Small angles, zero yaw: body rates from the inverse of eq. (6).
    sp, cp = np.sin(ang[..., 0]), np.cos(ang[..., 0])
    omega = np.stack([dang[..., 0], dang[..., 1] * cp, -dang[..., 1] * sp], -1)
    omega = omega + rng.normal(0.0, gyro_bias, (runs, 1, 3))
    f = frames.quat_rotate_inverse(frames.euler_to_quat(euler),
                                   np.broadcast_to([0.0, 0.0, -G0], euler.shape))
    f = f + rng.normal(0.0, accel_noise * G0, f.shape)
    return {'t': t, 'euler': euler, 'f': f, 'omega': omega}


@pytest.fixture(scope='module')
def fitted() -> tuple[dict, dict]:
    """Return the data and the fit on 6 training runs."""
    data = quasi_static(6, seed=11)
    fit = tuning.fit_complementary_gains(data['f'], data['omega'], data['t'], data['euler'],
                                         **SMALL_GRID)
    return data, fit


def test_fit_recovers_sensible_gains(fitted: tuple[dict, dict]) -> None:
    """Check: fit recovers sensible gains."""
    _, fit = fitted
    assert 0.02 < fit['kp'] < 5.0
    assert fit['ki'] > 0.0
    assert fit['zeta'] >= 0.5 - 1e-12
    assert fit['ki'] == pytest.approx(tuning.gains_from_zeta(fit['kp'], fit['zeta']))
    assert fit['omega_n'] == pytest.approx(math.sqrt(fit['ki']))
    best_grid = min(rms for _, _, rms in fit['grid'])
    assert fit['rms_deg'] <= best_grid + 1e-9  # the refinement never loses to the grid


def test_objective_is_lower_than_at_neighbours(fitted: tuple[dict, dict]) -> None:
    """Check: objective is lower than at neighbours."""
    data, fit = fitted

    def cost(kp: float, zeta: float) -> float:
        r = tuning.output_error(kp, tuning.gains_from_zeta(kp, zeta), data['f'],
                                data['omega'], data['t'], data['euler'])
        return float(np.sum(r * r))

    c0 = cost(fit['kp'], fit['zeta'])
    for dk, dz in ((1.25, 1.0), (0.8, 1.0), (1.0, 1.25), (1.0, 0.8)):
        zeta = fit['zeta'] * dz
        if zeta < 0.5:
            continue  # outside the constraint
        assert cost(fit['kp'] * dk, zeta) > c0


def test_validation_on_held_out_runs(fitted: tuple[dict, dict]) -> None:
    """Check: validation on held out runs."""
    _, fit = fitted
    val = quasi_static(6, seed=12)
    roll, pitch = tuning.rms_deg(fit['kp'], fit['ki'], val['f'], val['omega'], val['t'],
                                 val['euler'])
    accel = est.run(est.EstimatorParams(method='accel'), val['f'], val['omega'], val['t'])
    gyro = est.run(est.EstimatorParams(method='gyro'), val['f'], val['omega'], val['t'])
    for out in (accel, gyro):
        err = frames.wrap_angle(out.euler[..., :2] - val['euler'][..., :2])
        single = np.degrees(np.sqrt(np.mean(err ** 2, axis=(0, 1))))
        assert roll < single[0] and pitch < single[1]


def test_more_accel_noise_gives_lower_gain() -> None:
    """Check: ten times the accel noise gives a clearly lower gain (same gyro, same motion)."""
    quiet = quasi_static(4, seed=5, accel_noise=0.01)
    noisy = quasi_static(4, seed=5, accel_noise=0.1)
    fq = tuning.fit_complementary_gains(quiet['f'], quiet['omega'], quiet['t'],
                                        quiet['euler'], **COARSE_GRID)
    fn = tuning.fit_complementary_gains(noisy['f'], noisy['omega'], noisy['t'],
                                        noisy['euler'], **COARSE_GRID)
    assert fn['kp'] < 0.5 * fq['kp']


def test_window_restricts_the_objective() -> None:
    """Check: window restricts the objective."""
    data = quasi_static(2, seed=3, duration=10.0)
    full = tuning.output_error(0.5, 0.06, data['f'], data['omega'], data['t'], data['euler'])
    part = tuning.output_error(0.5, 0.06, data['f'], data['omega'], data['t'], data['euler'],
                               window=(5.0, 10.0))
    n_part = int(np.sum(data['t'] >= 5.0)) * 2 * 2
    assert full.size == data['t'].size * 2 * 2
    assert part.size == n_part
