# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Figures of a sweep: error against each axis, and tolerances.

The sweep itself is run by :mod:`auv_attitude.apps.sweep_runner`.

``<axis>.png``: RMS tilt, roll and pitch against the axis (the other axes at their baseline),
one line per method, the baseline (Table 1's point for a scale) marked, the threshold drawn.
``tolerance_<a>_<b>.png`` (two numeric axes crossed in a grid): for each value of ``b``, the
value of ``a`` at which each method's RMS tilt crosses the threshold; arrows mark a method that
stays below it over the whole grid (up) or is above it everywhere (down).  ``map_<a>_<b>.png``:
one panel per method, RMS tilt in every cell of the grid with the threshold's contours.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from auv_attitude.core.analysis import sweep
from auv_attitude.report.plots import plt, save_figure

PANELS = (('tilt_rms', 'RMS tilt'), ('roll_rms', 'RMS roll'), ('pitch_rms', 'RMS pitch'))
#: The panel added when the rows have the heading (a sweep with the magnetometer).
HEADING_PANEL = ('heading_rms', 'RMS heading')


def _numeric(rows, axis: str) -> bool:
    return all(isinstance(r[axis], (int, float)) and not isinstance(r[axis], bool)
               for r in rows)


def _label(axis: str) -> str:
    return f'{axis} scale (1 = Table 1)' if sweep.axis_kind(axis) == 'scale' else axis


def _slice(rows, axis: str, axes: Sequence[str], base: Mapping[str, Any], fixed=None):
    """Return the rows where every axis but ``axis`` is at ``fixed`` (default: the baseline)."""
    fixed = dict(base if fixed is None else fixed)
    return [r for r in rows if all(r[o] == fixed.get(o) for o in axes if o != axis)]


def _positive(values) -> bool:
    return all(v > 0 for v in values)


def _plain_ticks(ax, xs=None) -> None:
    """Label a log axis in plain numbers (the grid's values on x), without minor labels."""
    from matplotlib.ticker import NullFormatter, StrMethodFormatter
    if xs is not None:
        ax.set_xticks(list(xs), [f'{v:g}' for v in xs])
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_major_formatter(StrMethodFormatter('{x:g}'))
    ax.yaxis.set_minor_formatter(NullFormatter())


def figure_axis(rows, axis: str, axes: Sequence[str], base: Mapping[str, Any], path: Path, *,
                threshold: float = 1.0) -> Path | None:
    """
    Write RMS tilt, roll and pitch (and heading, with the magnetometer) against one axis.

    One line per method.

    :param rows: the tidy rows (:func:`auv_attitude.core.analysis.sweep.tidy_rows`).
    :param axis: a numeric axis.
    :param axes: the sweep's axes.
    :param base: {axis: baseline value}.
    :param path: the PNG.
    :param threshold: deg, drawn as a horizontal line.
    :return: the path, or None when the baseline slice has fewer than two values.
    """
    sel = _slice(rows, axis, axes, base)
    xs = sorted({r[axis] for r in sel})
    if len(xs) < 2:
        return None
    methods = list(dict.fromkeys(r['method'] for r in sel))
    shown = PANELS + ((HEADING_PANEL,) if any(HEADING_PANEL[0] in r for r in sel) else ())
    fig, panels = plt.subplots(1, len(shown), figsize=(4 * len(shown), 3.8), sharex=True)
    for ax, (col, title) in zip(panels, shown):
        for m in methods:
            pts = sorted((r[axis], r[col]) for r in sel if r['method'] == m and
                         r.get(col) is not None)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker='o', markersize=3,
                    label=m)
        ax.axhline(threshold, color='k', linestyle='--', linewidth=1.0,
                   label=f'{threshold:g} deg')
        if base.get(axis) is not None:
            ax.axvline(base[axis], color='0.5', linestyle=':', linewidth=1.2,
                       label='Table 1' if sweep.axis_kind(axis) == 'scale' else 'baseline')
        if _positive(xs):
            ax.set_xscale('log')
        ax.set_yscale('log')
        _plain_ticks(ax, xs if _positive(xs) else None)
        ax.set_title(f'{title} [deg]')
        ax.set_xlabel(_label(axis))
        ax.grid(True, which='both', alpha=0.3)
    others = ', '.join(f'{o}={base[o]}' for o in axes if o != axis)
    fig.suptitle(f'{axis}' + (f' (at {others})' if others else ''), fontsize=10)
    panels[0].legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def figure_tolerance(rows, cross, a: str, b: str, axes: Sequence[str], base: Mapping[str, Any],
                     path: Path, *, metric: str = 'tilt_rms') -> Path | None:
    """
    Write the threshold crossing of ``a`` against ``b``, one line per method.

    :param rows: the tidy rows (for the grid of ``a``).
    :param cross: the crossings (:func:`auv_attitude.core.analysis.sweep.crossings`).
    :param a: the axis along which the crossing is found (y).
    :param b: the axis it is drawn against (x).
    :param axes: the sweep's axes.
    :param base: {axis: baseline value}.
    :param path: the PNG.
    :param metric: the crossing metric.
    :return: the path, or None with fewer than two values of ``b``.
    """
    lines = [c for c in cross if c['axis'] == a and c['metric'] == metric and
             all(c[o] == base.get(o) for o in axes if o not in (a, b))]
    xs = sorted({c[b] for c in lines})
    if len(xs) < 2:
        return None
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    methods = list(dict.fromkeys(c['method'] for c in lines))
    grid = sorted({r[a] for r in rows})
    top, bottom = grid[-1] * 1.25, grid[0] / 1.25
    for k, m in enumerate(methods):
        pts = sorted((c[b], c) for c in lines if c['method'] == m)
        # Methods off the grid at the same value are drawn side by side, not on top.
        shift = 1.0 + 0.03 * (k - (len(methods) - 1) / 2.0) if _positive(xs) else 1.0
        line = ax.plot([x for x, c in pts if c['status'] == 'crossed'],
                       [c['crossing'] for x, c in pts if c['status'] == 'crossed'],
                       marker='o', markersize=4, label=m)[0]
        for x, c in pts:
            if c['status'] in ('beyond_grid', 'below_grid'):
                up = c['status'] == 'beyond_grid'
                ax.plot([x * shift], [top if up else bottom], marker='^' if up else 'v',
                        color=line.get_color(), linestyle='none', markersize=7)
    ax.plot([base.get(b, 1.0)], [base.get(a, 1.0)], marker='*', color='k', markersize=12,
            linestyle='none', label='Table 1')
    if _positive(xs):
        ax.set_xscale('log')
    if grid[0] > 0:
        ax.set_yscale('log')
        ax.set_ylim(bottom / 1.25, top * 1.25)
        _plain_ticks(ax, xs if _positive(xs) else None)
    ax.set_xlabel(_label(b))
    ax.set_ylabel(f'{a} scale at {metric.replace("_", " ")} = {lines[0]["threshold"]:g} deg')
    ax.set_title(f'{a} each method tolerates ({metric.split("_")[0]} '
                 f'< {lines[0]["threshold"]:g} deg) against {b}\n'
                 '(up: below the threshold over the whole grid; down: above it everywhere)',
                 fontsize=9)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def figure_map(rows, a: str, b: str, axes: Sequence[str], base: Mapping[str, Any], path: Path,
               *, threshold: float = 1.0) -> Path | None:
    """
    Write one panel per method: RMS tilt over the grid of ``a`` (y) x ``b`` (x), with contours.

    Each cell shows its RMS tilt; the solid line is RMS tilt = threshold, the dashed line the
    larger of RMS roll and pitch = threshold; the star is the baseline (Table 1's point).

    :param rows: the tidy rows.
    :param a: the axis drawn upwards.
    :param b: the axis drawn across.
    :param axes: the sweep's axes.
    :param base: {axis: baseline value}.
    :param path: the PNG.
    :param threshold: deg.
    :return: the path, or None when the grid of a x b is not complete (2 x 2 at least, every
        cell with a value).
    """
    import numpy as np
    sel = [r for r in rows if all(r[o] == base.get(o) for o in axes if o not in (a, b))]
    ya, xb = sorted({r[a] for r in sel}), sorted({r[b] for r in sel})
    methods = list(dict.fromkeys(r['method'] for r in sel))
    if len(ya) < 2 or len(xb) < 2:
        return None
    grids = {}
    for col in ('tilt_rms', 'max_roll_pitch_rms'):
        for m in methods:
            z = np.full((len(ya), len(xb)), np.nan)
            for r in sel:
                if r['method'] == m and r[col] is not None:
                    z[ya.index(r[a]), xb.index(r[b])] = r[col]
            grids[col, m] = z
    if any(np.isnan(z).any() for z in grids.values()):  # not a full grid (e.g. oneway)
        return None
    fig, panels = plt.subplots(1, len(methods), figsize=(2.6 * len(methods) + 1.2, 3.4),
                               sharey=True, squeeze=False)
    fig.subplots_adjust(left=0.06, right=0.93, bottom=0.16, top=0.84, wspace=0.06)
    from matplotlib.colors import BoundaryNorm, ListedColormap
    # Bands in units of the threshold: greens below it, reds above.
    bands = [0.0, 0.5, 0.8, 1.0, 1.25, 2.0, 5.0, 1e9]
    colours = ListedColormap(['#1a9850', '#66bd63', '#d9ef8b', '#fee08b', '#fdae61',
                              '#f46d43', '#d73027'])
    norm = BoundaryNorm([b * threshold for b in bands], colours.N)
    for ax, m in zip(panels[0], methods):
        z = grids['tilt_rms', m]
        image = ax.imshow(z, origin='lower', cmap=colours, norm=norm, aspect='auto')
        for i in range(len(ya)):
            for j in range(len(xb)):
                if np.isfinite(z[i, j]):
                    ax.text(j, i, f'{z[i, j]:.2g}', ha='center', va='center', fontsize=6)
        for col, style in (('tilt_rms', '-'), ('max_roll_pitch_rms', '--')):
            g = grids[col, m]
            if np.nanmin(g) < threshold < np.nanmax(g):
                ax.contour(g, levels=[threshold], colors='k', linestyles=style, linewidths=1.3)
        if base.get(a) in ya and base.get(b) in xb:
            ax.plot(xb.index(base[b]), ya.index(base[a]), marker='*', markersize=16,
                    markerfacecolor='none', markeredgecolor='b', linestyle='none')
        ax.set_xticks(range(len(xb)), [f'{v:g}' for v in xb], fontsize=7)
        ax.set_yticks(range(len(ya)), [f'{v:g}' for v in ya], fontsize=7)
        ax.set_title(m, fontsize=9)
        ax.set_xlabel(_label(b), fontsize=7)
    panels[0][0].set_ylabel(_label(a), fontsize=8)
    fig.suptitle(f'RMS tilt [deg] per cell; solid: tilt = {threshold:g} deg, dashed: max(roll, '
                 f'pitch) = {threshold:g} deg; star: Table 1', fontsize=9)
    bar = fig.colorbar(image, cax=fig.add_axes([0.945, 0.16, 0.012, 0.68]))
    bar.set_ticks([b * threshold for b in bands[1:-1]])
    bar.set_label('deg', fontsize=7)
    return save_figure(fig, path)


def sweep_figures(rows, cross, axes: Sequence[str], base: Mapping[str, Any], folder: Path, *,
                  threshold: float = 1.0) -> list[Path]:
    """
    Write every figure a sweep has data for.

    :param rows: tidy rows.
    :param cross: crossings.
    :param axes: the sweep's axes.
    :param base: {axis: baseline value}.
    :param folder: where the PNGs go.
    :param threshold: deg.
    :return: the paths written.
    """
    folder = Path(folder)
    numeric = [a for a in axes if _numeric(rows, a)]
    written = [figure_axis(rows, a, axes, base, folder / f'{a}.png', threshold=threshold)
               for a in numeric]
    for i, a in enumerate(numeric):
        for b in numeric[i + 1:]:
            written.append(figure_tolerance(rows, cross, a, b, axes, base,
                                            folder / f'tolerance_{a}_{b}.png'))
            written.append(figure_tolerance(rows, cross, b, a, axes, base,
                                            folder / f'tolerance_{b}_{a}.png'))
            written.append(figure_map(rows, a, b, axes, base, folder / f'map_{a}_{b}.png',
                                      threshold=threshold))
    return [p for p in written if p is not None]
