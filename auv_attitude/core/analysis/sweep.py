# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
IMU selection studies: a grid (or a list) of cells, each a seeded Monte Carlo of every estimator.

A sweep varies named *axes*; a *cell* gives each axis one value.  The axes are:

- an IMU error term of Table 1 (:data:`auv_attitude.core.analysis.montecarlo.ERROR_TERMS`:
  ``gyro_bias``, ``gyro_scale_factor``, ``gyro_misalignment``, ``gyro_noise`` and the accel
  counterparts): the value is a *scale* of the term's figure in the launch_sim configuration
  (1 = Table 1).  ``gyro_noise`` / ``accel_noise`` scale Table 1's random noise, which under the
  ``per_run`` reading is the turn-on offset held for the whole run (docs/IMU_MODEL.md
  section 3);
- ``imu_scale``: one scale of all eight terms at once (the grade of the whole IMU), multiplied
  with a term's own scale;
- ``noise_reading``: how Table 1's random noise is read for both sensors, ``per_run`` or
  ``per_sample`` (:func:`auv_attitude.core.analysis.montecarlo.with_noise_reading`);
- ``est.<name>``: the value of an estimator parameter (:class:`EstimatorParams` field, for every
  method);
- ``sim.<section>.<name>``: the value of a launch_sim parameter (``vehicle.``, ``scenario.``,
  ``autopilot.``, ``imu.`` or ``mag.``, the flat names of config/launch_sim.yaml): e.g. the
  magnetometer's disturbances ``sim.mag.tube_fraction``, ``sim.mag.tube_decay_length``,
  ``sim.mag.thruster_field``, its noise ``sim.mag.noise``, or ``sim.mag.tube_disturbance`` with
  true, false.

A sweep with the magnetometer (:attr:`CellTask.use_mag`) runs every method with ``use_mag``
and adds the heading (the wrapped yaw error, per phase, and beside it the same runs without the
tube's and the thruster's fields: :func:`auv_attitude.core.analysis.montecarlo.run_montecarlo`)
to each cell and row.

Every cell is a Monte Carlo with the same seed (:func:`run_cell`): cells differ only by what
their axes change, so they are comparable.  Everything that determines a cell (its
configuration and estimator parameters after the axes are applied, runs, seed, rate, methods,
the package version and a digest of the core's source) is hashed into its key
(:func:`cell_key`), which names its cache file.  The rest of this module is the pure part of the
study: expanding the axes into cells (:func:`expand`), the tidy table (one row per cell and
method, :func:`tidy_rows`) and where a method crosses a threshold along an axis
(:func:`crossing`, :func:`crossings`).  Running the cells (serially or on Dask) and writing
the files is :mod:`auv_attitude.apps.sweep_runner`'s.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
from pathlib import Path
import time
from typing import Any, Iterable, Mapping, Sequence
import warnings

from auv_attitude.core.analysis import metrics, montecarlo
from auv_attitude.core.estimation import estimators
from auv_attitude.core.files import jsonable
from auv_attitude.core.params import ConfigError, shown
from auv_attitude.core.simulation.dataset import LaunchConfig
import numpy as np

#: Axis that scales all eight error terms together.
IMU_SCALE = 'imu_scale'
#: Axis of the reading of Table 1's random noise.
NOISE_READING = 'noise_reading'
#: Prefix of an estimator-parameter axis.
EST_PREFIX = 'est.'
#: Prefix of a launch_sim-parameter axis.
SIM_PREFIX = 'sim.'
#: Sections of launch_sim a ``sim.`` axis may name.
SIM_SECTIONS = ('vehicle', 'scenario', 'autopilot', 'imu', 'mag')
#: Ways of making cells from axes.
DESIGNS = ('grid', 'oneway', 'cells')
#: Metrics of the tidy table: the three errors, and what is computed of each.
ERRORS = ('roll', 'pitch', 'tilt')
#: The crossing metrics of every sweep, and of a sweep with the magnetometer.
CROSSING_METRICS = ('tilt_rms', 'max_roll_pitch_rms', 'roll_rms', 'pitch_rms')
HEADING_METRICS = ('heading_rms',)
PERCENTILES = (50, 95)
#: Version of the cell-file layout (part of every key).
CELL_FORMAT = 1


def axis_kind(name: str) -> str:
    """
    Return the kind of an axis: 'scale', 'reading', 'est' or 'sim'.

    :param name: the axis name.
    :return: the kind.
    :raises ConfigError: for an unknown name.
    """
    if name in montecarlo.ERROR_TERMS or name == IMU_SCALE:
        return 'scale'
    if name == NOISE_READING:
        return 'reading'
    if name.startswith(EST_PREFIX):
        field = name[len(EST_PREFIX):]
        if field not in {f.name for f in dataclasses.fields(estimators.EstimatorParams)} \
                or field == 'method':
            raise ConfigError(f'axis {shown(name)}: {shown(field)} is not an estimator '
                              'parameter (see config/attitude_estimator.yaml; method is not '
                              'an axis: every cell runs every method)')
        return 'est'
    if name.startswith(SIM_PREFIX):
        section = name[len(SIM_PREFIX):].split('.')[0]
        if section not in SIM_SECTIONS or '.' not in name[len(SIM_PREFIX):]:
            raise ConfigError(f'axis {shown(name)}: expected sim.<section>.<name> with a '
                              f'section among {", ".join(SIM_SECTIONS)}')
        return 'sim'
    raise ConfigError(f'unknown axis {shown(name)}; choose an error term '
                      f'({", ".join(montecarlo.ERROR_TERMS)}), {IMU_SCALE}, {NOISE_READING}, '
                      f'{EST_PREFIX}<estimator parameter> or {SIM_PREFIX}<section>.<name>')


#: Most values one axis takes (a ``lin:``/``log:`` COUNT or a list); checked before expanding.
MAX_AXIS_VALUES = 1000


def _spaced(text: str, name: str) -> list[float]:
    """Expand ``lin:a:b:n`` or ``log:a:b:n`` into n values from a to b."""
    parts = text.split(':')
    try:
        lo, hi, n = float(parts[1]), float(parts[2]), int(parts[3])
        if len(parts) != 4:
            raise ValueError
    except (ValueError, IndexError):
        raise ConfigError(f'axis {name}: {shown(text)}: expected {parts[0]}:START:STOP:COUNT, '
                          'e.g. log:0.25:16:7') from None
    if n < 2 or not (math.isfinite(lo) and math.isfinite(hi)) or lo == hi:
        raise ConfigError(f'axis {name}: {shown(text)}: expected COUNT >= 2 and two different '
                          'finite ends')
    if n > MAX_AXIS_VALUES:
        raise ConfigError(f'axis {name}: {shown(text)}: COUNT {n} is more than the '
                          f'{MAX_AXIS_VALUES} values an axis takes')
    if parts[0] == 'log':
        if lo <= 0.0 or hi <= 0.0:
            raise ConfigError(f'axis {name}: {shown(text)}: log spacing needs positive ends')
        values = np.geomspace(lo, hi, n)
    else:
        values = np.linspace(lo, hi, n)
    # Rounded to 12 significant digits so that 'log:0.25:16:7' gives 1.0 exactly.
    return [float(f'{v:.12g}') for v in values]


def _check_values(name: str, values: list) -> tuple:
    kind = axis_kind(name)
    if not values:
        raise ConfigError(f'axis {name}: no values')
    if len(values) > MAX_AXIS_VALUES:
        raise ConfigError(f'axis {name}: {len(values)} values, more than the '
                          f'{MAX_AXIS_VALUES} an axis takes')
    out = []
    for v in values:
        if kind == 'scale':
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v < 0.0:
                raise ConfigError(f'axis {name}: scale {shown(v)} is not a finite number >= 0')
            v = float(v)
        elif kind == 'reading' and v not in montecarlo.NOISE_READINGS:
            raise ConfigError(f'axis {name}: {shown(v)} is not a reading; choose from '
                              f'{", ".join(montecarlo.NOISE_READINGS)}')
        out.append(v)
    if len(set(map(repr, out))) != len(out):
        raise ConfigError(f'axis {name}: a value is given twice ({", ".join(map(str, out))})')
    return tuple(out)


def axis_values(name: str, spec: Any) -> tuple:
    """
    Return the values of an axis from its specification, checked.

    :param name: the axis name (:func:`axis_kind`).
    :param spec: a list of values; or a string: comma-separated values (each read as YAML,
        so ``1,2.5,per_run,true`` are numbers, words and booleans) or ``lin:START:STOP:COUNT`` /
        ``log:START:STOP:COUNT`` (evenly or geometrically spaced, ends included).
    :return: the values, in the order given.
    :raises ConfigError: for an unknown axis or a bad value.
    """
    import yaml
    if isinstance(spec, str):
        text = spec.strip()
        if text.split(':')[0] in ('lin', 'log'):
            values = _spaced(text, name)
        elif text.count(',') >= MAX_AXIS_VALUES:  # before reading each value
            raise ConfigError(f'axis {name}: {text.count(",") + 1} values, more than the '
                              f'{MAX_AXIS_VALUES} an axis takes')
        else:
            try:
                values = [yaml.safe_load(v) for v in text.split(',') if v.strip()]
            except yaml.YAMLError:
                raise ConfigError(f'axis {name}: {shown(text)} is not a list of values') \
                    from None
    elif isinstance(spec, (list, tuple)):
        values = list(spec)
    else:
        values = [spec]
    return _check_values(name, values)


def parse_assignment(text: str) -> tuple[str, str]:
    """
    Split ``NAME=VALUES`` (a command-line axis or cell entry).

    :param text: the text.
    :return: (name, values text).
    :raises ConfigError: without an '='.
    """
    name, sep, value = text.partition('=')
    if not sep or not name.strip():
        raise ConfigError(f'{shown(text)}: expected NAME=VALUES, e.g. gyro_bias=0.5,1,2')
    return name.strip(), value.strip()


def baseline(name: str, config: LaunchConfig, params: estimators.EstimatorParams) -> Any:
    """
    Return the value of an axis that leaves the configuration as it is.

    Scales: 1.0 (Table 1 in the shipped configuration).  ``noise_reading``: the gyro's reading
    in ``config``.  ``est.`` and ``sim.`` axes: the configured value.

    :param name: the axis name.
    :param config: the launch configuration (from the launch_sim file).
    :param params: the estimator parameters (from the attitude_estimator file).
    :return: the value.
    """
    kind = axis_kind(name)
    if kind == 'scale':
        return 1.0
    if kind == 'reading':
        return config.imu.gyro_noise_reading
    if kind == 'est':
        return getattr(params, name[len(EST_PREFIX):])
    section, _, field = name[len(SIM_PREFIX):].partition('.')
    return getattr(getattr(config, section), field, None)


def expand(axes: Mapping[str, Sequence], *, design: str = 'grid',
           cells: Sequence[Mapping[str, Any]] = (),
           base: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """
    Return the cells of a sweep, each a dict giving every axis one value.

    'grid': every combination of the axes' values (the last axis varies fastest).  'oneway':
    the baseline cell, then each axis's values with every other axis at its baseline (one term
    at a time; the baseline cell once).  'cells': the given cells, an axis a cell does not name
    at its baseline (the axes of the sweep are those the cells name, plus ``axes``).

    :param axes: {name: values} in order.
    :param design: one of :data:`DESIGNS`.
    :param cells: with 'cells': the cells, {name: value}.
    :param base: {name: baseline value} for every axis ('oneway' and 'cells').
    :return: the cells, no two alike.
    :raises ConfigError: for a bad design, no cells, or a cell given twice.
    """
    base = dict(base or {})
    if design not in DESIGNS:
        raise ConfigError(f'design {shown(design)}: choose from {", ".join(DESIGNS)}')
    names = list(axes)
    if design == 'grid':
        if cells:
            raise ConfigError('cells are given with design grid; use design cells')
        out = [dict(zip(names, combo)) for combo in itertools.product(*axes.values())]
    elif design == 'oneway':
        if cells:
            raise ConfigError('cells are given with design oneway; use design cells')
        out = [{n: base[n] for n in names}]
        for n in names:
            for v in axes[n]:
                cell = {m: base[m] for m in names}
                cell[n] = v
                if cell not in out:
                    out.append(cell)
    else:
        if not cells:
            raise ConfigError('design cells needs at least one cell')
        for c in cells:
            names += [n for n in c if n not in names]
        out = []
        for c in cells:
            cell = {n: c[n] if n in c else base[n] for n in names}
            if cell in out:
                raise ConfigError(f'cell {describe(cell)} is given twice')
            out.append(cell)
    if not out or not names:
        raise ConfigError('the sweep has no axis: give at least one (e.g. --axis '
                          'gyro_bias=0.5,1,2)')
    return out


def describe(cell: Mapping[str, Any]) -> str:
    """Return ``name=value ...`` of a cell, for messages."""
    return ' '.join(f'{k}={v:g}' if isinstance(v, float) else f'{k}={v}'
                    for k, v in cell.items())


def apply_cell(cell: Mapping[str, Any], flat_sim: Mapping[str, Any],
               params: estimators.EstimatorParams
               ) -> tuple[LaunchConfig, estimators.EstimatorParams]:
    """
    Return the launch configuration and estimator parameters of a cell, validated.

    ``sim.`` values replace launch_sim parameters, then the noise reading is set, then each
    error term is multiplied by its scale and by ``imu_scale``; ``est.`` values replace
    estimator parameters.

    :param cell: {axis: value}.
    :param flat_sim: the flat launch_sim parameters (``params.load_parameter_file``).
    :param params: the base estimator parameters.
    :return: (configuration, estimator parameters).
    :raises ConfigError: naming the cell and the parameter refused (e.g. a scale that takes
        a term beyond its range in :class:`auv_attitude.core.simulation.imu_model.ImuSpec`).
    """
    flat = dict(flat_sim)
    flat.update({k[len(SIM_PREFIX):]: v for k, v in cell.items() if axis_kind(k) == 'sim'})
    est = {k[len(EST_PREFIX):]: v for k, v in cell.items() if axis_kind(k) == 'est'}
    try:
        config = LaunchConfig.from_flat(flat)
        if NOISE_READING in cell:
            config = montecarlo.with_noise_reading(config, cell[NOISE_READING])
        common = float(cell.get(IMU_SCALE, 1.0))
        scaled = {t: getattr(config.imu, t) * common * float(cell.get(t, 1.0))
                  for t in montecarlo.ERROR_TERMS}
        config = dataclasses.replace(config, imu=dataclasses.replace(config.imu, **scaled))
        params = dataclasses.replace(params, **est)
    except (ConfigError, ValueError, TypeError) as err:
        raise ConfigError(f'cell {describe(cell)}: {err}') from None
    return config, params


def code_digest() -> str:
    """
    Return a digest of the core's source files: a change of the model or the estimators.

    This module is left out (a change of its reduction bumps :data:`CELL_FORMAT` instead), so
    that editing the tables or the crossings does not throw the computed cells away.
    """
    h = hashlib.sha256()
    here = Path(__file__).resolve()
    core = here.parents[1]
    for path in sorted(p for p in core.rglob('*.py') if p != here):
        h.update(str(path.relative_to(core)).encode() + b'\0' + path.read_bytes() + b'\0')
    return h.hexdigest()[:16]


@dataclasses.dataclass(frozen=True)
class CellTask:
    """
    Everything a worker needs to compute one cell (picklable; no file is read by the worker).

    ``cell`` {axis: value}; ``config`` and ``params`` with the axes applied; ``key`` the
    cell's :func:`cell_key`; ``use_mag`` every method with the magnetometer, the heading
    scored (the configuration's ``mag`` must be enabled).
    """

    cell: dict
    config: LaunchConfig
    params: estimators.EstimatorParams
    runs: int
    seed: int
    rate_hz: float
    disperse: bool
    methods: tuple
    key: str = ''
    use_mag: bool = False


def cell_key(task: CellTask, *, version: str, digest: str) -> str:
    """
    Return the hash of everything that determines a cell's numbers.

    :param task: the cell (its ``key`` is not part of the hash).
    :param version: the package version.
    :param digest: :func:`code_digest`.
    :return: 20 hex digits.
    """
    what = {'format': CELL_FORMAT, 'version': version, 'code': digest,
            'config': jsonable(task.config, nan_as_null=False),
            'params': jsonable(task.params, nan_as_null=False),
            'runs': int(task.runs), 'seed': int(task.seed), 'rate_hz': float(task.rate_hz),
            'disperse': bool(task.disperse), 'methods': list(task.methods),
            'use_mag': bool(task.use_mag)}
    text = json.dumps(what, sort_keys=True, allow_nan=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _rms(x: np.ndarray, axis=None):
    with warnings.catch_warnings():  # an all-NaN slice (no valid sample) gives NaN
        warnings.simplefilter('ignore', RuntimeWarning)
        return metrics.rms(x, axis=axis)


def _listed(x: np.ndarray) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(x, dtype=float)]


def run_cell(task: CellTask) -> dict[str, Any]:
    """
    Compute one cell: the Monte Carlo of every method, reduced to what the table needs.

    :param task: the cell.
    :return: the cell record: key, cell, runs, seed, rate_hz, disperse, seconds (compute time)
        and methods {method: {rms {roll, pitch, tilt}, phases {phase: {roll, pitch, tilt}},
        per_run {roll, pitch, tilt: list of the R per-run RMS}, invalid_samples}}, deg
        (None where a method has no valid sample); with ``use_mag`` each method also has
        heading {rms, phases {phase: rms}, per_run, undisturbed {rms, phases}, after_decay
        {disturbed, undisturbed, from_s}}, deg.
    """
    t0 = time.perf_counter()
    # One thread per cell: the sweep spreads cells over the workers (the Monte Carlo's own
    # thread pool would only oversubscribe their cores; the numbers are the same either way).
    res = montecarlo.run_montecarlo(task.config, task.params, runs=task.runs, seed=task.seed,
                                    rate_hz=task.rate_hz, disperse=task.disperse,
                                    methods=task.methods, parallel=False,
                                    use_mag=task.use_mag)
    t = res.t
    methods = {}
    for m in res.methods:
        out = res.outputs[m]
        tilt = metrics.tilt_error_deg(out.q_ned_frd, res.data.q_ned_frd)
        tilt = np.where(np.asarray(out.valid, dtype=bool), tilt, np.nan)
        err = {'roll': res.errors_deg[m][..., 0], 'pitch': res.errors_deg[m][..., 1],
               'tilt': tilt}
        phases = {}
        for name, (lo, hi) in metrics.PHASES.items():
            sel = (t >= lo) & (t < hi)
            phases[name] = {k: float(_rms(e[:, sel])) if sel.any() else None
                            for k, e in err.items()}
        methods[m] = {'rms': {k: float(_rms(e)) for k, e in err.items()},
                      'phases': phases,
                      'per_run': {k: _listed(_rms(e, axis=1)) for k, e in err.items()},
                      'invalid_samples': int(res.invalid_samples[m])}
        if res.use_mag:
            head, calm = res.heading[m], res.heading_undisturbed[m]
            after = res.mag['after_decay'][m]
            methods[m]['heading'] = {
                'rms': head['rms'], 'phases': head['phases'],
                'per_run': _listed(_rms(res.errors_deg[m][
                    ..., metrics.EULER_AXES.index(montecarlo.HEADING)], axis=1)),
                'undisturbed': {'rms': calm['rms'], 'phases': calm['phases']},
                'after_decay': {'disturbed': after['disturbed'],
                                'undisturbed': after['undisturbed'],
                                'from_s': res.mag['decayed_s']}}
        del out, tilt, err
    return {'format': CELL_FORMAT, 'key': task.key,
            'cell': jsonable(task.cell, nan_as_null=False),
            'runs': int(task.runs), 'seed': int(task.seed), 'rate_hz': float(task.rate_hz),
            'disperse': bool(task.disperse), 'methods': jsonable(methods, nan_as_null=False),
            'seconds': time.perf_counter() - t0}


def _finite(v: Any) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def tidy_rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """
    Return the tidy table: one row per cell and method.

    Columns: ``cell`` (index), ``key``, the axes, ``method``, ``runs``, ``seed``,
    ``<error>_rms`` (roll, pitch, tilt; all runs and samples), ``<error>_rms_<phase>``,
    ``max_roll_pitch_rms`` (the larger of roll and pitch: the paper's criterion is each axis),
    ``<error>_run_p50`` / ``_p95`` (percentiles across runs of the per-run RMS) and
    ``invalid_samples``; with the magnetometer also ``heading_rms``, ``heading_rms_<phase>``,
    ``heading_undisturbed_rms``, ``heading_undisturbed_rms_<phase>``, ``heading_run_p50`` /
    ``_p95``, ``heading_after_decay``, ``heading_after_decay_undisturbed`` (from
    ``heading_decayed_s``, the tube's field decayed) and their difference
    ``heading_after_decay_excess``; deg, None where there is no valid sample.

    :param records: cell records (:func:`run_cell`), in cell order.
    :return: the rows.
    """
    rows = []
    for i, rec in enumerate(records):
        for m, r in rec['methods'].items():
            row = {'cell': i, 'key': rec['key'], **rec['cell'], 'method': m,
                   'runs': rec['runs'], 'seed': rec['seed']}
            for e in ERRORS:
                row[f'{e}_rms'] = _finite(r['rms'][e])
            for e in ERRORS:
                for ph in metrics.PHASES:
                    row[f'{e}_rms_{ph}'] = _finite(r['phases'][ph][e])
            rp = (row['roll_rms'], row['pitch_rms'])
            row['max_roll_pitch_rms'] = None if None in rp else max(rp)
            for e in ERRORS:
                for p in PERCENTILES:
                    row[f'{e}_run_p{p}'] = _percentile(r['per_run'][e], p)
            row['invalid_samples'] = r['invalid_samples']
            if 'heading' in r:
                row.update(_heading_columns(r['heading']))
            rows.append(row)
    return rows


def _percentile(values: Sequence[float | None], p: float) -> float | None:
    per_run = np.array([np.nan if v is None else v for v in values])
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        return _finite(float(np.nanpercentile(per_run, p)))


def _heading_columns(h: Mapping[str, Any]) -> dict[str, Any]:
    """Return the heading columns of a row (:func:`tidy_rows`) from a cell's heading record."""
    row = {'heading_rms': _finite(h['rms'])}
    row.update({f'heading_rms_{ph}': _finite(h['phases'][ph]) for ph in metrics.PHASES})
    row['heading_undisturbed_rms'] = _finite(h['undisturbed']['rms'])
    row.update({f'heading_undisturbed_rms_{ph}': _finite(h['undisturbed']['phases'][ph])
                for ph in metrics.PHASES})
    for p in PERCENTILES:
        row[f'heading_run_p{p}'] = _percentile(h['per_run'], p)
    after = h['after_decay']
    row['heading_decayed_s'] = _finite(after['from_s'])
    row['heading_after_decay'] = _finite(after['disturbed'])
    row['heading_after_decay_undisturbed'] = _finite(after['undisturbed'])
    both = (row['heading_after_decay'], row['heading_after_decay_undisturbed'])
    row['heading_after_decay_excess'] = None if None in both else both[0] - both[1]
    return row


def crossing(xs: Sequence[float], ys: Sequence[float | None], threshold: float, *,
             log: bool = True) -> tuple[float | None, str]:
    """
    Return where a curve first rises through a threshold, interpolated.

    Points are taken in increasing ``x`` (points with no ``y`` are left out).  The crossing is
    the first step from below the threshold to at or above it, interpolated linearly in
    ``log x`` (``log`` and every x > 0) or in ``x``, and linearly in ``y``.

    :param xs: axis values.
    :param ys: the metric at each value (None or NaN: no value).
    :param threshold: e.g. 1 deg.
    :param log: interpolate in log x when every x is positive.
    :return: (x at the crossing, 'crossed'); (None, 'below_grid') when the first point is
        already at or above the threshold; (None, 'beyond_grid') when no point reaches it;
        (None, 'no_data') with no point.
    """
    pts = sorted((float(x), float(y)) for x, y in zip(xs, ys)
                 if y is not None and math.isfinite(y))
    if not pts:
        return None, 'no_data'
    if pts[0][1] >= threshold:
        return None, 'below_grid'
    use_log = log and pts[0][0] > 0.0
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if y0 < threshold <= y1:
            f = (threshold - y0) / (y1 - y0)
            if use_log:
                return float(math.exp(math.log(x0) + f * (math.log(x1) - math.log(x0)))), \
                    'crossed'
            return float(x0 + f * (x1 - x0)), 'crossed'
    return None, 'beyond_grid'


def crossings(rows: Sequence[Mapping[str, Any]], axes: Sequence[str], *,
              threshold: float = 1.0,
              metrics_: Iterable[str] | None = None,
              base: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """
    Return, along each numeric axis, where each method's metric crosses the threshold.

    One line per numeric axis, method, metric and combination of the other axes' values
    (lines of one point are left out).  ``at_baseline`` marks the line where every other axis
    is at its baseline (Table 1's point for scales).

    :param rows: :func:`tidy_rows`.
    :param axes: the sweep's axes.
    :param threshold: deg.
    :param metrics_: the row columns to look at (default :data:`CROSSING_METRICS`, and
        :data:`HEADING_METRICS` when the rows have the heading).
    :param base: {axis: baseline value}.
    :return: rows {axis, metric, method, <other axes>, at_baseline, threshold, crossing,
        status, points}.
    """
    base = dict(base or {})
    if metrics_ is None:
        metrics_ = CROSSING_METRICS + (HEADING_METRICS if any('heading_rms' in r for r in rows)
                                       else ())
    out = []
    for a in axes:
        values = [r[a] for r in rows]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            continue
        others = [o for o in axes if o != a]
        groups: dict = {}
        for r in rows:
            groups.setdefault((r['method'],) + tuple(repr(r[o]) for o in others), []).append(r)
        for (method, *_), group in groups.items():
            if len(group) < 2:
                continue
            fixed = {o: group[0][o] for o in others}
            for mt in metrics_:
                x, status = crossing([g[a] for g in group], [g[mt] for g in group], threshold,
                                     log=axis_kind(a) == 'scale')
                out.append({'axis': a, 'metric': mt, 'method': method, **fixed,
                            'at_baseline': all(fixed[o] == base.get(o) for o in others),
                            'threshold': float(threshold), 'crossing': x, 'status': status,
                            'points': len(group)})
    return out
