# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Hard- and soft-iron calibration of a magnetometer from a record turned through many attitudes.

A magnetometer fixed to a vehicle reads ``m = S b + h``: the local field ``b`` (constant norm
``B`` while the vehicle only turns) distorted by the soft iron ``S`` (a 3 x 3 matrix: the
vehicle's magnetisable material and the sensor's scale and cross-axis errors) and offset by
the hard iron ``h`` (the vehicle's own permanent field).  The readings therefore lie on an
ellipsoid ``(m - h)^T Q (m - h) = 1``.  :func:`fit_ellipsoid` fits the general quadric

    a x^2 + b y^2 + c z^2 + 2 d xy + 2 e xz + 2 f yz + 2 g x + 2 h y + 2 i z = 1

to the readings by linear least squares (the algebraic fit), and turns it into the centre
``h = -M^-1 v`` and the correction ``W = B sqrtm(Q)``, symmetric positive definite, so that
``W (m - h)`` has the norm ``B``: the calibrated field, up to a rotation (a fit of readings
alone cannot tell a rotated sensor from the soft iron; the symmetric ``W`` is the one without
rotation).  ``B`` is the field's norm if known (a world magnetic model at the place), else the
geometric mean of the ellipsoid's semi-axes (the correction then keeps the record's volume).

The residual (the RMS of ``|W (m - h)| - B``) says how well an ellipsoid describes the record:
noise, a field that changed during the turns (a disturbance, a steel structure approached), or
too few attitudes.  ``coverage`` (the smallest over the three axes of the spread of the unit
directions, 0 for readings along one line, about 0.58 for the whole sphere) says whether the
turns were enough: the fit of a record that covers one plane is not determined.  It is checked
twice: on the readings about their mean before the fit (a line or a circle leaves the quadric
undetermined), and on the corrected readings, the directions about the fitted centre, after it.
A record that covers only a cap of the sphere (a sensor tilted a little about level, say)
passes the first check but leaves the fit free to put a small ellipsoid's centre anywhere
behind the cap: that shows as semi-axes far apart, so a fit whose longest semi-axis exceeds
:data:`MAX_AXIS_RATIO` times its shortest is refused too (no magnetometer's soft iron distorts
the field 2:1; BROAD's translation trials 11 and 25, which hardly turn, fit 5.7:1 with a field
norm of 5 uT against the 44 uT their readings have).
"""

from __future__ import annotations

import dataclasses

from auv_attitude.core.estimation.mag_input import correct
import numpy as np

#: The least ``coverage`` for a determined fit (a record turned about one axis only covers a
#: circle, whose smallest spread is 0).
MIN_COVERAGE = 0.15
#: The fewest readings of a fit (nine unknowns, and enough to average the noise).
MIN_READINGS = 50
#: The largest ratio of the fitted ellipsoid's longest to shortest semi-axis; beyond it the fit
#: is taken as undetermined by the readings, not as an iron (see the module docstring).
MAX_AXIS_RATIO = 2.0
#: The largest residual, as a fraction of the field norm, of a fit without warning: above it the
#: field changed during the turns (BROAD's trials 28 and 29, a magnet beside the IMU: 11 % and
#: 9 %; their undisturbed trials 02 and 07: 1.7 % and 1.9 %).
MAX_RELATIVE_RESIDUAL = 0.05


class MagCalibrationError(ValueError):
    """A record from which no ellipsoid can be fitted; the message says why."""


@dataclasses.dataclass(frozen=True)
class MagCalibration:
    """A hard- and soft-iron calibration: ``b = soft_iron @ (m - hard_iron)``."""

    hard_iron: np.ndarray  # (3,) offset, the readings' unit
    soft_iron: np.ndarray  # (3, 3) symmetric correction
    field_norm: float  # the norm the corrected readings have
    residual_rms: float  # RMS of |corrected| - field_norm, the readings' unit
    coverage: float  # smallest spread of the corrected directions over the three axes
    readings: int  # readings fitted

    @property
    def warnings(self) -> list[str]:
        """Return what makes the calibration doubtful (empty when nothing does)."""
        rel = self.residual_rms / self.field_norm
        if rel <= MAX_RELATIVE_RESIDUAL:
            return []
        return [f'the residual is {100.0 * rel:.1f} % of the field norm (above '
                f'{100.0 * MAX_RELATIVE_RESIDUAL:g} %): the field changed during the turns (a '
                'magnet, steel or a current nearby?); record again away from it']

    def apply(self, m: np.ndarray) -> np.ndarray:
        """Return the corrected readings of (..., 3) raw readings."""
        return correct(m, self.hard_iron, self.soft_iron)


def coverage(m: np.ndarray) -> float:
    """
    Return how well readings cover the directions: the smallest axis spread of their units.

    :param m: (N, 3) readings (their centre removed, or raw when the offset is small).
    :return: the square root of the smallest eigenvalue of the unit directions' covariance
        (0 along a line or on a plane's circle seen edge-on; 1/sqrt(3) over the sphere).
    """
    m = np.asarray(m, dtype=float)
    norms = np.linalg.norm(m, axis=1)
    units = m[norms > 0.0] / norms[norms > 0.0, None]
    if len(units) < 3:
        return 0.0
    cov = np.cov(units.T)
    return float(np.sqrt(max(float(np.linalg.eigvalsh(cov)[0]), 0.0)))


def fit_ellipsoid(m: np.ndarray, field_norm: float | None = None) -> MagCalibration:
    """
    Fit the hard and soft iron of a magnetometer record (see the module docstring).

    :param m: (N, 3) readings, any unit (tesla, uT); non-finite rows are left out.
    :param field_norm: the local field's norm in the readings' unit (None: the geometric mean
        of the fitted ellipsoid's semi-axes).
    :return: the calibration.
    :raises MagCalibrationError: too few finite readings, too little coverage (before or after
        the fit), readings on no ellipsoid (the fitted quadric is not one), or an ellipsoid the
        readings do not determine (semi-axes more than :data:`MAX_AXIS_RATIO` apart).
    """
    m = np.asarray(m, dtype=float)
    if m.ndim != 2 or m.shape[1] != 3:
        raise MagCalibrationError(f'expected (N, 3) readings, got shape {m.shape}')
    m = m[np.all(np.isfinite(m), axis=1)]
    if len(m) < MIN_READINGS:
        raise MagCalibrationError(f'{len(m)} finite readings; a fit takes at least '
                                  f'{MIN_READINGS}, from many attitudes')
    # Centred and scaled first: the algebraic fit is then well conditioned in any unit.
    centre0 = m.mean(axis=0)
    scale = float(np.sqrt(np.mean(np.sum((m - centre0) ** 2, axis=1))))
    if not scale > 0.0:
        raise MagCalibrationError('the readings do not change: turn the sensor through many '
                                  'attitudes')
    u = (m - centre0) / scale
    spread = coverage(u)
    if spread < MIN_COVERAGE:
        raise MagCalibrationError(
            f'the readings cover too few directions (coverage {spread:.3f}, at least '
            f'{MIN_COVERAGE} is needed; a turn about one axis covers a circle): turn the sensor '
            'about every axis')
    x, y, z = u.T
    design = np.column_stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z,
                              2 * x, 2 * y, 2 * z])
    coef, *_ = np.linalg.lstsq(design, np.ones(len(u)), rcond=None)
    a, b, c, d, e, f, g, h, i = coef
    mq = np.array([[a, d, e], [d, b, f], [e, f, c]])
    v = np.array([g, h, i])
    try:
        centre = -np.linalg.solve(mq, v)
    except np.linalg.LinAlgError:
        raise MagCalibrationError('the readings lie on no ellipsoid (singular quadric)') from None
    k = 1.0 + float(centre @ mq @ centre)
    q = mq / k
    evals, evecs = np.linalg.eigh(q)
    if not (k > 0.0 and np.all(evals > 0.0)):
        raise MagCalibrationError('the readings lie on no ellipsoid (the fitted quadric is not '
                                  'one): a field that changed during the turns?')
    semi_axes = scale / np.sqrt(evals)  # in the readings' unit
    ratio = float(semi_axes.max() / semi_axes.min())
    if ratio > MAX_AXIS_RATIO:
        raise MagCalibrationError(
            f'the readings do not determine the ellipsoid (its semi-axes come out {ratio:.2f}:1, '
            f'at most {MAX_AXIS_RATIO:g}:1 is a magnetometer; the record covers too small a part '
            'of the sphere): turn the sensor about every axis')
    norm = float(np.exp(np.mean(np.log(semi_axes)))) if field_norm is None else float(field_norm)
    if not (np.isfinite(norm) and norm > 0.0):
        raise MagCalibrationError(f'field_norm is {field_norm!r}, expected a positive number')
    # W = norm * sqrtm(Q) in the readings' unit: Q there is q / scale^2.
    soft = norm * (evecs * (np.sqrt(evals) / scale)) @ evecs.T
    hard = centre0 + scale * centre
    corrected = (m - hard) @ soft.T
    spread = coverage(corrected)  # the directions about the fitted centre
    if spread < MIN_COVERAGE:
        raise MagCalibrationError(
            f'the readings cover too few directions about the fitted centre (coverage '
            f'{spread:.3f}, at least {MIN_COVERAGE} is needed): turn the sensor about every axis')
    resid = np.linalg.norm(corrected, axis=1) - norm
    return MagCalibration(hard_iron=hard, soft_iron=soft, field_norm=norm,
                          residual_rms=float(np.sqrt(np.mean(resid ** 2))), coverage=spread,
                          readings=len(m))
