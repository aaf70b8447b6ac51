# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The plot of ``auv-attitude calibrate-mag``: raw and corrected readings on the three planes.

Three panels (the x-y, x-z and y-z planes of the sensor), in uT: the raw readings (gray) with
the outline of the fitted ellipsoid's projection on the plane (dashed), and the corrected
readings (:meth:`auv_attitude.core.analysis.mag_calibration.MagCalibration.apply`, blue) with
the circle of the field norm about the origin (black): a good calibration puts the corrected
readings on that circle wherever the record turned through the plane.
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.report.plots import plt, save_figure
import numpy as np

#: Readings drawn per set at most (evenly thinned: a long record stays a small PNG).
MAX_POINTS = 5000
PLANES = ((0, 1), (0, 2), (1, 2))
AXES = 'xyz'
UT_PER_T = 1e6


def ellipse_outline(cal, i: int, j: int, points: int = 200) -> np.ndarray:
    """
    Return the outline of the fitted ellipsoid projected on the plane of axes i and j.

    The raw readings lie on ``{m : |W (m - h)| = B}`` (W the soft-iron correction, h the hard
    iron, B the field norm).  Its shadow on a coordinate plane is the ellipse whose shape
    matrix is the (i, j) block of ``B^2 (W^T W)^-1``.

    :param cal: the calibration.
    :param i: first axis (0..2).
    :param j: second axis.
    :param points: points of the outline.
    :return: (points, 2) outline, the readings' unit.
    """
    inv = cal.field_norm ** 2 * np.linalg.inv(cal.soft_iron.T @ cal.soft_iron)
    block = inv[np.ix_([i, j], [i, j])]
    evals, evecs = np.linalg.eigh(block)
    a = np.linspace(0.0, 2.0 * np.pi, points)
    unit = np.stack([np.cos(a), np.sin(a)], axis=1)
    return cal.hard_iron[[i, j]] + (unit * np.sqrt(np.maximum(evals, 0.0))) @ evecs.T


def figure_mag_calibration(m: np.ndarray, cal, path: Path, title: str) -> Path:
    """
    Write the plot of a magnetometer calibration.

    :param m: (N, 3) raw readings, tesla.
    :param cal: their :class:`~auv_attitude.core.analysis.mag_calibration.MagCalibration`.
    :param path: the PNG.
    :param title: the figure's title (the command).
    :return: the path written.
    """
    m = np.asarray(m, dtype=float)
    m = m[np.all(np.isfinite(m), axis=1)]
    m = m[::max(1, len(m) // MAX_POINTS)]
    corrected = cal.apply(m)
    circle = np.linspace(0.0, 2.0 * np.pi, 200)
    b = cal.field_norm * UT_PER_T
    fig, axes = plt.subplots(1, 3, figsize=(13.5, 4.9))
    for ax, (i, j) in zip(axes, PLANES):
        ax.plot(m[:, i] * UT_PER_T, m[:, j] * UT_PER_T, '.', color='tab:gray', markersize=1.5,
                alpha=0.5, label='raw')
        outline = ellipse_outline(cal, i, j) * UT_PER_T
        ax.plot(outline[:, 0], outline[:, 1], '--', color='tab:red', linewidth=1.0,
                label='fitted ellipsoid (outline)')
        ax.plot(corrected[:, i] * UT_PER_T, corrected[:, j] * UT_PER_T, '.', color='tab:blue',
                markersize=1.5, alpha=0.5, label='corrected')
        ax.plot(b * np.cos(circle), b * np.sin(circle), '-', color='black', linewidth=1.0,
                label=f'field norm {b:.2f} uT')
        ax.set_xlabel(f'{AXES[i]} [uT]')
        ax.set_ylabel(f'{AXES[j]} [uT]')
        ax.set_aspect('equal', adjustable='datalim')
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc='upper right', fontsize=7, markerscale=6)
    hard = ', '.join(f'{v * UT_PER_T:+.2f}' for v in cal.hard_iron)
    fig.suptitle(f'{title}\nhard iron [{hard}] uT, residual {cal.residual_rms * UT_PER_T:.3f} '
                 f'uT, coverage {cal.coverage:.3f}, {cal.readings} readings', fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
