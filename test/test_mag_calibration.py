# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the magnetometer's hard- and soft-iron fit against a simulated sensor of known iron."""

from auv_attitude.core.analysis.mag_calibration import fit_ellipsoid, MagCalibrationError
import numpy as np
import pytest

B = 48.0  # uT, a mid-latitude field
HARD = np.array([21.0, -14.5, 33.0])  # uT
SOFT = np.array([[1.12, 0.05, -0.03], [0.05, 0.91, 0.04], [-0.03, 0.04, 1.03]])  # symmetric


def record(n=600, noise=0.1, seed=4, hard=HARD, soft=SOFT):
    """Return readings of a sensor of known iron turned through random attitudes, and b."""
    rng = np.random.default_rng(seed)
    b = rng.normal(size=(n, 3))
    b *= B / np.linalg.norm(b, axis=1, keepdims=True)
    return b @ soft.T + hard + rng.normal(0.0, noise, (n, 3)), b


def test_the_fit_recovers_the_iron_of_a_simulated_sensor():
    """Hard iron within 0.05 uT, soft-iron correction the inverse of the distortion to 0.3 %."""
    m, b = record()
    cal = fit_ellipsoid(m, field_norm=B)
    np.testing.assert_allclose(cal.hard_iron, HARD, atol=0.05)
    np.testing.assert_allclose(cal.soft_iron @ SOFT, np.eye(3), atol=3e-3)
    assert cal.residual_rms == pytest.approx(0.1, rel=0.25)  # the noise, nothing else
    corrected = cal.apply(m)
    assert np.sqrt(np.mean((np.linalg.norm(corrected, axis=1) - B) ** 2)) < 0.15
    np.testing.assert_allclose(corrected, b, atol=0.6)  # the field itself, no rotation left
    assert cal.coverage > 0.5 and cal.readings == 600


def test_without_the_field_norm_the_correction_keeps_the_volume_and_the_shape():
    """field_norm None: the geometric mean of the semi-axes; W S a multiple of the identity."""
    m, _ = record(seed=5)
    cal = fit_ellipsoid(m)
    scale = cal.field_norm / B
    assert scale == pytest.approx(np.cbrt(np.linalg.det(SOFT)), rel=2e-3)
    np.testing.assert_allclose(cal.soft_iron @ SOFT, scale * np.eye(3), atol=3e-3)


def test_units_do_not_matter():
    """The same record in tesla gives the same calibration scaled by 1e-6."""
    m, _ = record(seed=6)
    in_ut, in_t = fit_ellipsoid(m, field_norm=B), fit_ellipsoid(m * 1e-6, field_norm=B * 1e-6)
    np.testing.assert_allclose(in_t.hard_iron, in_ut.hard_iron * 1e-6, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(in_t.soft_iron, in_ut.soft_iron, rtol=1e-7)


def test_a_field_that_changed_during_the_turns_shows_in_the_residual():
    """A disturbance of 5 uT on a tenth of the record: the residual says so (> 10x the noise)."""
    m, _ = record(seed=7)
    assert fit_ellipsoid(m, field_norm=B).warnings == []
    m[:60] += np.array([5.0, -3.0, 2.0])
    assert fit_ellipsoid(m, field_norm=B).residual_rms > 1.0
    m[:150] += np.array([15.0, -10.0, 8.0])  # a magnet beside it for a quarter of the turns
    (warning,) = fit_ellipsoid(m, field_norm=B).warnings
    assert 'the field changed during the turns' in warning


def test_a_record_of_a_cap_of_the_sphere_is_refused_not_fitted_anywhere():
    """Tilts within 35 deg of level, any yaw: the centre is not determined; refused."""
    rng = np.random.default_rng(10)
    n = 800
    tilt = np.radians(rng.uniform(0.0, 35.0, n))
    azimuth = rng.uniform(0.0, 2.0 * np.pi, n)
    # the field's direction in the sensor stays within 35 deg of one direction
    b = B * np.column_stack([np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth),
                             np.cos(tilt)])
    m = b @ SOFT.T + HARD + rng.normal(0.0, 0.3, (n, 3))
    with pytest.raises(MagCalibrationError, match='do not determine|too few directions'):
        fit_ellipsoid(m)


def test_records_that_cannot_give_a_fit_are_refused_with_the_reason():
    """A turn about one axis only, too few readings, a constant reading; NaN rows left out."""
    rng = np.random.default_rng(8)
    yaw = rng.uniform(0, 2 * np.pi, 400)
    circle = np.column_stack([B * np.cos(yaw), B * np.sin(yaw), np.zeros(400)]) + HARD
    with pytest.raises(MagCalibrationError, match='cover too few directions'):
        fit_ellipsoid(circle + rng.normal(0, 0.1, circle.shape))
    m, _ = record(n=40)
    with pytest.raises(MagCalibrationError, match='at least 50'):
        fit_ellipsoid(m)
    with pytest.raises(MagCalibrationError, match='do not change'):
        fit_ellipsoid(np.tile(HARD, (100, 1)))
    m, _ = record(seed=9)
    m[::10] = np.nan
    cal = fit_ellipsoid(m, field_norm=B)
    assert cal.readings == 540
    np.testing.assert_allclose(cal.hard_iron, HARD, atol=0.08)
