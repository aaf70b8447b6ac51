# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Monte Carlo of the launch: N runs, every estimator on the same draws (paper sec. 6, Table 2).

One call simulates N launches (sensor errors drawn per run as in the paper; launch dispersions
optional), runs every estimator over all runs at once (leading axis = run) and scores them with
:func:`auv_attitude.core.metrics.rms_table`, the single definition of the metric: the square
root of the mean, over all runs and all samples from 0 to the end, of the squared wrapped error
in degrees (paper convention: roll phi, pitch theta), plus the same per phase and per run.

Samples where an estimator reports ``valid = False`` (initialising) carry no estimate: their
errors are NaN, they are left out of every RMS and their number is reported.

The paper's Table 2 is reproduced in :data:`PAPER_TABLE2` for comparison only; nothing here is
tuned to it (DESIGN.md section 5).  :func:`error_budget` re-runs the Monte Carlo with one IMU
error term at a time, which says which term produces how much of each figure.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
import time
from typing import Any, Callable, Mapping, Sequence
import warnings

from auv_attitude.core import dataset, estimators, frames, metrics
import numpy as np

#: The paper's Table 2, RMS attitude error in deg over 500 runs, 0-20 s.
PAPER_TABLE2 = {
    'gyro': {'roll': 1.8132, 'pitch': 5.9502},
    'accel': {'roll': 1.5272, 'pitch': 9.4456},
    'weighted': {'roll': 0.4411, 'pitch': 0.7421},
}
#: Column names of the paper's Table 2 for the methods it has.
PAPER_NAMES = {'gyro': 'Gyroscope', 'accel': 'Accelerometer', 'weighted': 'Proposed scheme'}

#: IMU error terms of Table 1, in the order of the error budget.
ERROR_TERMS = ('accel_bias', 'accel_scale_factor', 'accel_misalignment', 'accel_noise',
               'gyro_bias', 'gyro_scale_factor', 'gyro_misalignment', 'gyro_noise')

Progress = Callable[[str], None]


@dataclasses.dataclass(frozen=True)
class MonteCarloResult:
    """
    Outcome of :func:`run_montecarlo`.

    ``t`` (S,) s since IMU power-on; ``data`` the :class:`~auv_attitude.core.dataset.LaunchData`
    (NED/FRD, (R, S, ...)); ``outputs`` {method: BatchOutput}; ``errors_deg`` {method:
    (R, S, 3) wrapped roll, pitch, yaw error deg, NaN where the output is not valid};
    ``tables`` {method: :func:`metrics.rms_table` dict}; ``invalid_samples`` {method: number of
    (run, sample) pairs left out}; ``timings`` seconds: 'data' and one per method;
    ``params`` {method: EstimatorParams}.
    """

    t: np.ndarray
    data: dataset.LaunchData
    outputs: dict[str, estimators.BatchOutput]
    errors_deg: dict[str, np.ndarray]
    tables: dict[str, dict]
    invalid_samples: dict[str, int]
    timings: dict[str, float]
    params: dict[str, estimators.EstimatorParams]
    runs: int
    seed: int
    rate_hz: float
    disperse: bool

    @property
    def methods(self) -> tuple[str, ...]:
        """Return the methods run, in order."""
        return tuple(self.outputs)

    @property
    def duration_s(self) -> float:
        """Return the time span of the samples, s."""
        return float(self.t[-1] - self.t[0])


def params_by_method(params: estimators.EstimatorParams
                     | Mapping[str, estimators.EstimatorParams],
                     methods: Sequence[str] = estimators.METHODS
                     ) -> dict[str, estimators.EstimatorParams]:
    """
    Return one parameter set per method.

    :param params: a base parameter set (its ``method`` is replaced per method) or a mapping
        {method: parameters}; a mapping must cover every method.
    :param methods: the methods wanted.
    :return: {method: parameters with ``method`` set to that method}.
    :raises ValueError: for an unknown method or a mapping that lacks one.
    """
    out = {}
    for m in methods:
        if m not in estimators.METHODS:
            raise ValueError(f'unknown method {m!r}; choose from {", ".join(estimators.METHODS)}')
        if isinstance(params, estimators.EstimatorParams):
            p = params
        elif m in params:
            p = params[m]
        else:
            raise ValueError(f'no estimator parameters for method {m!r}')
        out[m] = dataclasses.replace(p, method=m)
    return out


def errors_deg(output: estimators.BatchOutput, euler_true: np.ndarray) -> np.ndarray:
    """
    Return the wrapped Euler errors of an output, NaN where the output is not valid.

    :param output: estimator output, euler (R, S, 3) rad, valid (R, S).
    :param euler_true: (R, S, 3) true roll, pitch, yaw rad.
    :return: (R, S, 3) deg, estimate minus truth wrapped to [-180, 180).
    """
    err = metrics.euler_error_deg(output.euler, euler_true)
    return np.where(np.asarray(output.valid, dtype=bool)[..., None], err, np.nan)


def _table(t: np.ndarray, err: np.ndarray) -> dict:
    with warnings.catch_warnings():  # runs that are all NaN give empty-slice warnings
        warnings.simplefilter('ignore', RuntimeWarning)
        return metrics.rms_table(t, err)


def _say(progress: Progress | None, text: str) -> None:
    if progress is not None:
        progress(text)


def run_estimators(data: dataset.LaunchData,
                   params: Mapping[str, estimators.EstimatorParams], *,
                   progress: Progress | None = None
                   ) -> tuple[dict, dict, dict, dict, dict]:
    """
    Run every method on the same data and score it.

    :param data: the launches (NED/FRD).
    :param params: {method: parameters}, run in this order.
    :param progress: optional callable receiving one line of text per method.
    :return: (outputs, errors_deg, tables, invalid_samples, timings) keyed by method.
    """
    outputs, errs, tables, invalid, timings = {}, {}, {}, {}, {}
    for i, (m, p) in enumerate(params.items()):
        t0 = time.perf_counter()
        out = estimators.run(p, data.f_meas, data.omega_meas, data.t)
        timings[m] = time.perf_counter() - t0
        outputs[m] = out
        errs[m] = errors_deg(out, data.euler)
        tables[m] = _table(data.t, errs[m])
        invalid[m] = int(np.size(out.valid) - np.count_nonzero(out.valid))
        _say(progress, f'estimator {i + 1}/{len(params)} {m}: {timings[m]:.2f} s, RMS roll '
                       f'{tables[m]["roll"]["rms"]:.4f} pitch {tables[m]["pitch"]["rms"]:.4f} deg')
    return outputs, errs, tables, invalid, timings


def run_montecarlo(launch_config: dataset.LaunchConfig,
                   estimator_params: estimators.EstimatorParams
                   | Mapping[str, estimators.EstimatorParams], *,
                   runs: int, seed: int, rate_hz: float, disperse: bool = False,
                   methods: Sequence[str] = estimators.METHODS,
                   progress: Progress | None = None) -> MonteCarloResult:
    """
    Simulate ``runs`` launches and run every method on the same draws.

    :param launch_config: vehicle, scenario, autopilot and IMU.
    :param estimator_params: base parameters (method replaced per method) or {method: params}.
    :param runs: number of runs N (>= 1).
    :param seed: seed of every draw; the same seed gives bit-identical results.
    :param rate_hz: IMU rate, Hz.
    :param disperse: also draw launch dispersions per run (else one nominal launch).
    :param methods: methods to run (default all five).
    :param progress: optional callable receiving lines of progress text.
    :return: the result.
    """
    if int(runs) < 1:
        raise ValueError('runs must be >= 1')
    plist = params_by_method(estimator_params, methods)
    _say(progress, f'simulating {runs} launches at {rate_hz:g} Hz (seed {seed}, '
                   f'dispersions {"on" if disperse else "off"}) ...')
    t0 = time.perf_counter()
    data = dataset.make_launch_data(launch_config, rate_hz=rate_hz, runs=int(runs),
                                    seed=int(seed), disperse=disperse)
    t_data = time.perf_counter() - t0
    _say(progress, f'launch data: {data.t.size} samples x {runs} runs in {t_data:.2f} s')
    outputs, errs, tables, invalid, timings = run_estimators(data, plist, progress=progress)
    return MonteCarloResult(t=data.t, data=data, outputs=outputs, errors_deg=errs, tables=tables,
                            invalid_samples=invalid, timings={'data': t_data, **timings},
                            params=plist, runs=int(runs), seed=int(seed),
                            rate_hz=float(rate_hz), disperse=bool(disperse))


def to_json_dict(result: MonteCarloResult, *,
                 extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """
    Return the JSON summary of a Monte Carlo.

    Keys: runs, seed, rate_hz, duration_s, samples, disperse, methods, rms_deg ({method:
    {roll, pitch}}), paper_rms_deg, tables (the full per-phase and per-run statistics of
    :func:`metrics.rms_table`), invalid_samples, timings_s, estimator_params, and ``extra``.

    :param result: the Monte Carlo.
    :param extra: more keys (e.g. the configuration files used).
    :return: a JSON-serialisable dict.
    """
    out = {
        'runs': result.runs,
        'seed': result.seed,
        'rate_hz': result.rate_hz,
        'duration_s': result.duration_s,
        'samples': int(result.t.size),
        'disperse': result.disperse,
        'methods': list(result.methods),
        'metric': 'sqrt(mean over all runs and samples of the squared wrapped error), deg; '
                  'paper convention roll phi, pitch theta; phases ' + ', '.join(
                      f'{k} [{lo:g}, {hi:g}) s' for k, (lo, hi) in metrics.PHASES.items()),
        'rms_deg': {m: {a: tab[a]['rms'] for a in metrics.AXES}
                    for m, tab in result.tables.items()},
        'paper_rms_deg': PAPER_TABLE2,
        'tables': result.tables,
        'invalid_samples': result.invalid_samples,
        'timings_s': result.timings,
        'estimator_params': {m: dataclasses.asdict(p) for m, p in result.params.items()},
    }
    if extra:
        out.update(extra)
    return out


def _atomic(path: Path, write: Callable[[Any], None], mode: str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    try:
        with open(tmp, mode) as fh:
            write(fh)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_json(obj: Mapping[str, Any], path: str | Path) -> Path:
    """
    Write a JSON file atomically (temporary file, then rename); NaN is written as null.

    :param obj: JSON-serialisable mapping.
    :param path: output file.
    :return: the path written.
    """
    text = json.dumps(_nan_to_none(obj), indent=2, allow_nan=False) + '\n'
    return _atomic(Path(path), lambda fh: fh.write(text), 'w')


def _nan_to_none(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {k: _nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_nan_to_none(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def export_arrays(result: MonteCarloResult) -> dict[str, np.ndarray]:
    """
    Return the arrays of :func:`export_npz`.

    :param result: the Monte Carlo.
    :return: {name: array}, see :func:`export_npz`.
    """
    d = result.data
    out = {
        't': np.asarray(result.t, dtype=float),
        'accel': frames.frd_to_flu(d.f_meas),
        'gyro': frames.frd_to_flu(d.omega_meas),
        'q_true': frames.q_ned_frd_to_enu_flu(d.q_ned_frd),
        'euler_true_deg': np.degrees(d.euler),
    }
    for m, err in result.errors_deg.items():
        est = np.degrees(result.outputs[m].euler)
        out[f'euler_{m}_deg'] = np.where(np.isnan(err), np.nan, est)
    return out


def export_npz(result: MonteCarloResult, path: str | Path) -> Path:
    """
    Write the runs as an .npz (atomically: temporary file, then rename).

    Arrays: ``t`` (S,) s; ``accel`` (N, S, 3) specific force m/s^2 and ``gyro`` (N, S, 3) body
    rate rad/s, both ROS FLU body frame (a level vehicle at rest reads +g on z); ``q_true``
    (N, S, 4) xyzw body FLU to world ENU; ``euler_true_deg`` and ``euler_<method>_deg``
    (N, S, 3) roll, pitch, yaw deg in the paper's convention (NED/FRD, ZYX), NaN where an
    estimate is not valid.

    :param result: the Monte Carlo.
    :param path: output file (.npz).
    :return: the path written.
    """
    arrays = export_arrays(result)
    return _atomic(Path(path), lambda fh: np.savez(fh, **arrays), 'wb')


def _fmt(x: float, width: int = 8) -> str:
    return f'{x:{width}.4f}' if math.isfinite(x) else f'{"-":>{width}}'


def format_table(result: MonteCarloResult) -> str:
    """
    Return the paper-shaped Table 2 with the paper's numbers, per-phase RMS and spread.

    :param result: the Monte Carlo.
    :return: multi-line text.
    """
    methods = result.methods
    w = 16
    lines = [
        f'Table 2: RMS attitude error (deg), {result.runs} runs x {result.t.size} samples, '
        f'{result.t[0]:g}-{result.t[-1]:g} s at {result.rate_hz:g} Hz, seed {result.seed}, '
        f'dispersions {"on" if result.disperse else "off"}',
        '  ours [paper Table 2]; paper: gyro = Gyroscope, accel = Accelerometer, '
        'weighted = Proposed scheme',
        f'{"":8}' + ''.join(f'{m:>{w}}' for m in methods),
    ]
    for axis in metrics.AXES:
        cells = []
        for m in methods:
            ours = _fmt(result.tables[m][axis]['rms'], 7)
            paper = PAPER_TABLE2.get(m, {}).get(axis)
            cells.append(f'{ours} [{paper:.4f}]' if paper is not None else f'{ours}{"":9}')
        lines.append(f'{axis.capitalize():8}' + ''.join(f'{c:>{w}}' for c in cells))
    lines.append('')
    names = list(metrics.PHASES)
    lines.append('RMS per phase (deg): ' + ', '.join(
        f'{k} [{lo:g}, {hi:g}) s' for k, (lo, hi) in metrics.PHASES.items()))
    lines.append(f'{"method":15}{"axis":7}' + ''.join(f'{n:>11}' for n in names)
                 + f'{"all":>11}')
    for m in methods:
        for axis in metrics.AXES:
            tab = result.tables[m][axis]
            lines.append(f'{m:15}{axis:7}' + ''.join(f'{_fmt(tab["phases"][n], 11)}'
                                                     for n in names)
                         + _fmt(tab['rms'], 11))
    lines.append('')
    lines.append('Spread across runs of the per-run RMS (deg) and the largest |error|:')
    lines.append(f'{"method":15}{"axis":7}{"mean":>9}{"std":>9}{"p95":>9}{"max|e|":>10}')
    for m in methods:
        for axis in metrics.AXES:
            tab = result.tables[m][axis]
            lines.append(f'{m:15}{axis:7}{_fmt(tab["run_rms_mean"], 9)}'
                         f'{_fmt(tab["run_rms_std"], 9)}{_fmt(tab["run_rms_p95"], 9)}'
                         f'{_fmt(tab["max_abs"], 10)}')
    excluded = {m: n for m, n in result.invalid_samples.items() if n}
    lines.append('')
    if excluded:
        lines.append('Samples without a valid estimate (left out of the RMS): ' + ', '.join(
            f'{m} {n} of {result.runs * result.t.size}' for m, n in excluded.items()))
    else:
        lines.append('Every sample of every run has a valid estimate (none left out).')
    return '\n'.join(line.rstrip() for line in lines)


def error_budget(launch_config: dataset.LaunchConfig,
                 estimator_params: estimators.EstimatorParams
                 | Mapping[str, estimators.EstimatorParams], *,
                 runs: int, seed: int, rate_hz: float, disperse: bool = False,
                 methods: Sequence[str] = estimators.METHODS, terms: Sequence[str] = ERROR_TERMS,
                 progress: Progress | None = None) -> dict[str, Any]:
    """
    Measure how much of each RMS figure each IMU error term produces.

    Runs the Monte Carlo once with no sensor error (the floor of the method and the
    trajectory), once per term with only that term of Table 1 on, and once with all of them.
    The same seed is used throughout, so the trajectory is common and the draws of a term are
    statistically those of the full run.  With independent terms the squared figures add
    roughly: ``rss_of_terms`` is ``sqrt(none^2 + sum(term^2 - none^2))``, to compare with
    ``all``; a large departure flags an interaction between terms.

    :param launch_config: vehicle, scenario, autopilot and IMU (the full error spec).
    :param estimator_params: base parameters or {method: params}.
    :param runs: number of runs per configuration.
    :param seed: seed.
    :param rate_hz: IMU rate, Hz.
    :param disperse: launch dispersions.
    :param methods: methods to score.
    :param terms: error terms to isolate (fields of ImuSpec).
    :param progress: optional callable receiving lines of progress text.
    :return: {'runs', 'seed', 'rate_hz', 'terms', 'rms_deg': {case: {method: {roll, pitch}}},
        'rss_of_terms': {method: {roll, pitch}}} with cases 'none', each term and 'all'.
    """
    spec = launch_config.imu
    off = dict.fromkeys(ERROR_TERMS, 0.0)
    cases = [('none', dataclasses.replace(spec, **off))]
    for term in terms:
        cases.append((term, dataclasses.replace(spec, **{**off, term: getattr(spec, term)})))
    cases.append(('all', spec))
    plist = params_by_method(estimator_params, methods)
    rms_deg = {}
    for i, (name, imu) in enumerate(cases):
        t0 = time.perf_counter()
        cfg = dataclasses.replace(launch_config, imu=imu)
        data = dataset.make_launch_data(cfg, rate_hz=rate_hz, runs=runs, seed=seed,
                                        disperse=disperse)
        rms_deg[name] = {}
        for m, p in plist.items():
            out = estimators.run(p, data.f_meas, data.omega_meas, data.t)
            err = errors_deg(out, data.euler)
            rms_deg[name][m] = {a: float(metrics.rms(err[..., k]))
                                for k, a in enumerate(metrics.AXES)}
        _say(progress, f'error budget {i + 1}/{len(cases)} {name}: '
                       f'{time.perf_counter() - t0:.1f} s')
    rss = {m: {a: math.sqrt(max(0.0, rms_deg['none'][m][a] ** 2 + sum(
        rms_deg[term][m][a] ** 2 - rms_deg['none'][m][a] ** 2 for term in terms)))
        for a in metrics.AXES} for m in plist}
    return {'runs': int(runs), 'seed': int(seed), 'rate_hz': float(rate_hz),
            'terms': list(terms), 'rms_deg': rms_deg, 'rss_of_terms': rss}


def format_budget(budget: Mapping[str, Any]) -> str:
    """
    Return the error budget as text: one row per case, roll/pitch per method.

    :param budget: the dict of :func:`error_budget`.
    :return: multi-line text.
    """
    rms_deg = budget['rms_deg']
    methods = list(next(iter(rms_deg.values())))
    lines = [f'Error budget: RMS roll/pitch (deg) with one IMU error term of Table 1 at a time '
             f'({budget["runs"]} runs, seed {budget["seed"]})',
             f'{"case":20}' + ''.join(f'{m:>17}' for m in methods)]

    def row(name: str, values: Mapping[str, Mapping[str, float]]) -> str:
        return f'{name:20}' + ''.join(
            f'{values[m]["roll"]:8.4f}/{values[m]["pitch"]:<8.4f}' for m in methods)

    for name, values in rms_deg.items():
        lines.append(row(name, values))
    lines.append(row('sum of terms (rss)', budget['rss_of_terms']))
    return '\n'.join(line.rstrip() for line in lines)


def benchmark(launch_config: dataset.LaunchConfig,
              estimator_params: estimators.EstimatorParams
              | Mapping[str, estimators.EstimatorParams], *,
              runs: int, seed: int, rate_hz: float, ref_runs: int,
              methods: Sequence[str] = estimators.METHODS,
              progress: Progress | None = None) -> dict[str, Any]:
    """
    Time the batched estimators against the plain per-sample Python loop.

    :func:`estimators.run` is timed on all ``runs``; :func:`estimators.run_reference` (where it
    supports the method) on the first ``ref_runs`` runs only, scaled per sample to ``runs``
    runs.  The agreement of the two on those runs is reported too.  Timings are one
    measurement on a shared machine: read the ratios, not the digits.

    :param launch_config: vehicle, scenario, autopilot and IMU.
    :param estimator_params: base parameters or {method: params}.
    :param runs: runs of the batched timing.
    :param seed: seed.
    :param rate_hz: IMU rate, Hz.
    :param ref_runs: runs of the reference timing (<= runs).
    :param methods: methods to time.
    :param progress: optional callable receiving lines of progress text.
    :return: dict with runs, samples, duration_s, rate_hz, ref_runs, data_s, total_s and
        methods {method: {run_s, samples_per_s, ref_s, ref_s_scaled, speedup,
        ref_max_abs_diff_deg}} (reference keys None where unsupported).
    """
    plist = params_by_method(estimator_params, methods)
    ref_runs = max(1, min(int(ref_runs), int(runs)))
    t_start = time.perf_counter()
    data = dataset.make_launch_data(launch_config, rate_hz=rate_hz, runs=int(runs),
                                    seed=int(seed))
    data_s = time.perf_counter() - t_start
    _say(progress, f'launch data: {runs} runs x {data.t.size} samples in {data_s:.2f} s')
    samples = int(data.t.size)
    res = {}
    for m, p in plist.items():
        t0 = time.perf_counter()
        out = estimators.run(p, data.f_meas, data.omega_meas, data.t)
        run_s = time.perf_counter() - t0
        entry = {'run_s': run_s, 'samples_per_s': runs * samples / run_s, 'ref_s': None,
                 'ref_s_scaled': None, 'speedup': None, 'ref_max_abs_diff_deg': None}
        try:
            t0 = time.perf_counter()
            ref = estimators.run_reference(p, data.f_meas[:ref_runs], data.omega_meas[:ref_runs],
                                           data.t)
            ref_s = time.perf_counter() - t0
        except estimators.ConfigError as err:
            entry['ref_unsupported'] = str(err)
        else:
            scaled = ref_s * runs / ref_runs
            diff = metrics.euler_error_deg(out.euler[:ref_runs, :, :2], ref[..., :2])
            entry.update(ref_s=ref_s, ref_s_scaled=scaled, speedup=scaled / run_s,
                         ref_samples_per_s=ref_runs * samples / ref_s,
                         ref_max_abs_diff_deg=float(np.max(np.abs(diff))))
        res[m] = entry
        _say(progress, f'bench {m}: run {run_s:.2f} s'
                       + (f', reference {entry["ref_s"]:.2f} s on {ref_runs} runs'
                          if entry['ref_s'] is not None else ''))
    return {'runs': int(runs), 'samples': samples, 'duration_s': float(data.t[-1] - data.t[0]),
            'rate_hz': float(rate_hz), 'ref_runs': ref_runs, 'data_s': data_s,
            'estimators_s': sum(e['run_s'] for e in res.values()),
            'total_s': time.perf_counter() - t_start, 'methods': res}


def format_benchmark(bench: Mapping[str, Any]) -> str:
    """
    Return the benchmark as text.

    :param bench: the dict of :func:`benchmark`.
    :return: multi-line text.
    """
    n, s = bench['runs'], bench['samples']
    lines = [
        f'Benchmark: {n} runs x {bench["duration_s"]:g} s x {bench["rate_hz"]:g} Hz '
        f'({s} samples per run, {n * s:,} samples per estimator)',
        f'  launch data (vehicle + IMU model): {bench["data_s"]:.2f} s',
        f'  all {len(bench["methods"])} estimators, batched run(): '
        f'{bench["estimators_s"]:.2f} s; total wall time {bench["total_s"]:.2f} s',
        f'  reference = estimators.run_reference (plain per-sample Python loop), timed on '
        f'{bench["ref_runs"]} run(s) and scaled per sample to {n} runs',
        f'{"method":15}{"run [s]":>9}{"samples/s":>13}{"ref [s]":>9}{"ref scaled [s]":>16}'
        f'{"ref samples/s":>15}{"speed-up":>10}{"max|diff| deg":>15}',
    ]
    for m, e in bench['methods'].items():
        if e['ref_s'] is None:
            ref = f'{"-":>9}{"-":>16}{"-":>15}{"-":>10}{"(unsupported)":>15}'
        else:
            ref = (f'{e["ref_s"]:9.2f}{e["ref_s_scaled"]:16.1f}{e["ref_samples_per_s"]:15,.0f}'
                   f'{e["speedup"]:9.1f}x{e["ref_max_abs_diff_deg"]:15.2e}')
        lines.append(f'{m:15}{e["run_s"]:9.2f}{e["samples_per_s"]:13,.0f}' + ref)
    lines.append('  one measurement on a shared 2-core machine: compare ratios, not digits')
    return '\n'.join(lines)
