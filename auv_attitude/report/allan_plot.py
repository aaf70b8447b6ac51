# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The Allan deviation plot of ``auv-attitude calibrate``: each axis and the lines fitted to it.

One log-log panel per sensor (gyro, accelerometer): each axis's overlapping Allan deviation as
points joined by a line, and in the axis's colour, dashed, the lines its figures were read
from (:mod:`auv_attitude.core.analysis.allan`): the white noise's -1/2 line, the bias
instability's floor (0.664 B) and the rate random walk's +1/2 line where resolved.
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.core.analysis import allan
from auv_attitude.report.plots import plt, save_figure
import numpy as np

COLOURS = ('tab:red', 'tab:green', 'tab:blue')


def _panel(ax, tau: np.ndarray, adev: np.ndarray, fits, name: str, unit: str) -> None:
    for i, (label, fit) in enumerate(zip(('x', 'y', 'z'), fits)):
        c = COLOURS[i]
        ax.loglog(tau, adev[:, i], 'o-', color=c, markersize=3, linewidth=1.0,
                  label=f'{name}_{label}')
        ax.loglog(tau, fit.white_line(tau), '--', color=c, linewidth=0.8, alpha=0.7)
        ax.plot([allan.TAU_WHITE], [fit.noise_density], 's', color=c, markersize=5,
                fillstyle='none')
        if fit.bias_instability is not None:
            ax.axhline(allan.BIAS_FACTOR * fit.bias_instability, color=c, linestyle=':',
                       linewidth=0.8)
        line = fit.rrw_line(tau)
        if line is not None:
            ax.loglog(tau, line, '-.', color=c, linewidth=0.8, alpha=0.7)
    ax.set_ylabel(f'Allan deviation [{unit}]')
    ax.set_title(f'{name}: -1/2 line (white noise, N at tau = {allan.TAU_WHITE:g} s, squares), '
                 f'floor 0.664 B (dotted), +1/2 line (rate random walk)', fontsize=8)
    ax.grid(True, which='both', alpha=0.3)
    lo, hi = np.nanmin(adev), np.nanmax(adev)
    ax.set_ylim(lo / 3.0, hi * 3.0)
    ax.legend(loc='upper right', fontsize=8)


def figure_allan(curves, path: Path, title: str) -> Path:
    """
    Write the Allan plot of the gyro and accelerometer.

    :param curves: the sensors, each with ``name``, ``unit``, ``tau`` (M,), ``adev`` (M, 3)
        and ``fits`` (three :class:`~auv_attitude.core.analysis.allan.AxisFit`).
    :param path: the PNG.
    :param title: the figure's title (the recording).
    :return: the path written.
    """
    fig, axes = plt.subplots(len(curves), 1, figsize=(8, 4.2 * len(curves)), squeeze=False)
    for ax, c in zip(axes[:, 0], curves):
        _panel(ax, c.tau, c.adev, c.fits, c.name, c.unit)
    axes[-1, 0].set_xlabel('cluster time tau [s]')
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
