# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The Monte Carlo's output: its tables as text, its JSON summary and its .npz export.

:mod:`auv_attitude.core.analysis.montecarlo` computes (the runs, the errors, the RMS per phase,
the error
budget, the benchmark) and returns data; this module turns that data into what
``auv-attitude montecarlo`` and ``auv-attitude bench`` print and write: the table shaped like the
paper's Table 2 with the paper's numbers (:data:`auv_attitude.core.analysis.paper.PAPER_TABLE2`)
beside
ours, Table 2 under both readings of Table 1's random noise side by side, the error budget and
benchmark tables, the JSON summary and the .npz of the runs.  Every file is written atomically
(temporary file, then rename: :mod:`auv_attitude.core.files`, whose ``write_json`` writes the
summary).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping

from auv_attitude.core import frames
from auv_attitude.core.analysis import metrics
from auv_attitude.core.analysis.montecarlo import MonteCarloResult, rms_at_end, SENSOR_DERIVATION
from auv_attitude.core.analysis.paper import PAPER_TABLE2
from auv_attitude.core.files import write_atomic
import numpy as np

#: The paper's Table 2 column each of our names is compared with.
PAPER_COLUMN = {'gyro': 'gyro', 'accel': 'accel', 'weighted': 'weighted',
                'weighted_eq8': 'weighted'}
#: What the readings of Table 1's random noise mean, for the table headings.
READING_TEXT = {'per_sample': 'white, drawn at every sample',
                'per_run': 'one constant offset per run'}


def _fmt(x: float, width: int = 8) -> str:
    return f'{x:{width}.4f}' if math.isfinite(x) else f'{"-":>{width}}'


def _paper(method: str) -> dict[str, float]:
    return PAPER_TABLE2.get(PAPER_COLUMN.get(method, ''), {})


def reading_text(gyro: str, accel: str) -> str:
    """
    Return one line saying how Table 1's random noise was read.

    :param gyro: the gyro's reading, 'per_sample' or 'per_run'.
    :param accel: the accelerometer's reading.
    :return: e.g. ``random noise per_run (one constant offset per run)``.
    """
    if gyro == accel:
        return f'random noise {gyro} ({READING_TEXT.get(gyro, gyro)})'
    return f'random noise: gyro {gyro}, accel {accel}'


def sensor_text(sensor: Mapping[str, float]) -> str:
    """
    Return the sensor figures told to the estimators, short.

    :param sensor: {sensor field: value} (:func:`montecarlo.sensor_figures`).
    :return: one line.
    """
    return ', '.join(f'{k[len("sensor_"):]} {v:.3g}' for k, v in sensor.items())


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
        f'dispersions {"on" if result.disperse else "off"}, '
        + reading_text(result.gyro_noise_reading, result.accel_noise_reading),
        '  ours [paper Table 2]; paper: gyro = Gyroscope, accel = Accelerometer, '
        'weighted = Proposed scheme',
        *(['  weighted_eq8 = weighted with weighted_gyro=independent (eq. 8 read literally: '
           'the gyro attitude integrated on its own from t = 0)'] if 'weighted_eq8' in methods
          else []),
        *([f'  every estimator is told the simulated sensor ({sensor_text(result.sensor)})']
          if result.sensor is not None else []),
        f'{"":8}' + ''.join(f'{m:>{w}}' for m in methods),
    ]
    for axis in metrics.AXES:
        cells = []
        for m in methods:
            ours = _fmt(result.tables[m][axis]['rms'], 7)
            paper = _paper(m).get(axis)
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
    lines.append('')
    end = rms_at_end(result)
    lines.append(f'RMS across runs of the error at the last sample, t = {result.t[-1]:g} s (deg):')
    lines.append(f'{"":8}' + ''.join(f'{m:>{w}}' for m in methods))
    for axis in metrics.AXES:
        lines.append(f'{axis.capitalize():8}' + ''.join(f'{_fmt(end[m][axis], w)}'
                                                        for m in methods))
    excluded = {m: n for m, n in result.invalid_samples.items() if n}
    lines.append('')
    if excluded:
        lines.append('Samples without a valid estimate (left out of the RMS): ' + ', '.join(
            f'{m} {n} of {result.runs * result.t.size}' for m, n in excluded.items()))
    else:
        lines.append('Every sample of every run has a valid estimate (none left out).')
    return '\n'.join(line.rstrip() for line in lines)


def format_heading(result: MonteCarloResult) -> str:
    """
    Return the heading table of a Monte Carlo run with the magnetometer.

    Per method and phase the RMS of the wrapped yaw error with the launch tube's and the
    thruster's fields (disturbed), without them (undisturbed, the same draws otherwise) and
    the difference; when the tube's field has decayed and the heading after it; the share of
    samples the filter called disturbed.

    :param result: a Monte Carlo run with ``use_mag``.
    :return: multi-line text ('' without the magnetometer).
    """
    if not result.use_mag or result.heading is None:
        return ''
    mag = result.mag
    spec = mag['spec']
    names = list(metrics.PHASES)
    lines = [
        f'Heading: RMS of the wrapped yaw error (deg), every method with use_mag, the '
        f'magnetometer at {spec["rate_hz"]:g} Hz (F {spec["total_intensity"] * 1e6:g} uT, dip '
        f'{spec["inclination_deg"]:g} deg, noise {spec["noise"] * 1e6:g} uT, iron removed)',
        f'  disturbed: the field of the launch tube ({spec["tube_fraction"]:g} F at the mouth, '
        f'exp(-d / {spec["tube_decay_length"]:g} m)'
        f'{"" if spec["tube_disturbance"] else ", off"}) and of the thruster '
        f'({spec["thruster_field"] * 1e6:g} uT from motor start'
        f'{"" if spec["thruster_disturbance"] else ", off"}); undisturbed: the same runs '
        'without both; compass: the heading of the calibrated field itself, turned to the '
        'world with the true attitude (no filter: the share of the errors of the field)',
        f'{"method":15}{"case":13}' + ''.join(f'{n:>11}' for n in names) + f'{"all":>11}',
    ]
    for m in result.heading:
        dist, calm = result.heading[m], result.heading_undisturbed[m]
        for case, row in (('disturbed', dist), ('undisturbed', calm)):
            lines.append(f'{m if case == "disturbed" else "":15}{case:13}'
                         + ''.join(_fmt(row['phases'][n], 11) for n in names)
                         + _fmt(row['rms'], 11))
        lines.append(f'{"":15}{"difference":13}'
                     + ''.join(_fmt(dist['phases'][n] - calm['phases'][n], 11) for n in names)
                     + _fmt(dist['rms'] - calm['rms'], 11))
    ratio = mag['ratio_at_phase_start']
    lines.append('')
    lines.append(f'The field of the tube over the horizontal earth field '
                 f'({mag["horizontal_field_uT"]:.3g} uT) at the start of each phase, largest of '
                 'the runs: ' + ', '.join(f'{n} {ratio[n]:.3g}' for n in names)
                 + f'; below {mag["decayed_below"]:g} from t = {mag["decayed_s"]:g} s.')
    lines.append(f'Heading RMS (deg) from t = {mag["decayed_s"]:g} s, the field of the tube '
                 'decayed:')
    lines.append(f'{"method":15}{"disturbed":>12}{"undisturbed":>12}{"difference":>12}')
    for m, v in mag['after_decay'].items():
        lines.append(f'{m:15}{_fmt(v["disturbed"], 12)}{_fmt(v["undisturbed"], 12)}'
                     f'{_fmt(v["difference"], 12)}')
    fractions = {m: f for m, f in mag['disturbed_fraction'].items() if f is not None}
    if fractions:
        lines.append('Share of samples the filter called the field disturbed (mag_state 2):')
        lines.append(f'{"method":15}' + ''.join(f'{n:>11}' for n in names))
        for m, f in fractions.items():
            lines.append(f'{m:15}' + ''.join(_fmt(f.get(n, math.nan), 11) for n in names))
    return '\n'.join(lines)


def format_readings(results: Mapping[str, MonteCarloResult]) -> str:
    """
    Return Table 2 under each reading of Table 1's random noise, side by side with the paper's.

    One row per method and axis: the RMS over 0 to the end under each reading, the paper's
    figure, and the RMS across runs at the last sample under each reading.

    :param results: {reading name: Monte Carlo}, e.g. {'per_sample': ..., 'per_run': ...},
        all with the same methods.
    :return: multi-line text.
    """
    names = list(results)
    first = results[names[0]]
    ends = {r: rms_at_end(res) for r, res in results.items()}
    t_end = f'{first.t[-1]:g}'
    lines = [f"Table 2 under each reading of Table 1's random noise: RMS error (deg), "
             f'{first.runs} runs, seed {first.seed}; [paper Table 2]',
             '  ' + '; '.join(f'{r} = {READING_TEXT.get(r, r)}' for r in names),
             f'{"method":15}{"axis":7}' + ''.join(f'{r:>12}' for r in names) + f'{"paper":>10}'
             + ''.join(f'{r + " @" + t_end + "s":>18}' for r in names)]
    for m in first.methods:
        for axis in metrics.AXES:
            paper = _paper(m).get(axis)
            lines.append(f'{m:15}{axis:7}'
                         + ''.join(_fmt(results[r].tables[m][axis]['rms'], 12) for r in names)
                         + (f'{paper:10.4f}' if paper is not None else f'{"-":>10}')
                         + ''.join(_fmt(ends[r][m][axis], 18) for r in names))
    return '\n'.join(line.rstrip() for line in lines)


def format_budget(budget: Mapping[str, Any]) -> str:
    """
    Return the error budget as text: one row per case, roll/pitch per method.

    :param budget: the dict of :func:`error_budget`.
    :return: multi-line text.
    """
    rms_deg = budget['rms_deg']
    methods = list(next(iter(rms_deg.values())))
    reading = reading_text(budget.get('gyro_noise_reading', 'per_sample'),
                           budget.get('accel_noise_reading', 'per_sample'))
    lines = [f'Error budget: RMS roll/pitch (deg) with one IMU error term of Table 1 at a time '
             f'({budget["runs"]} runs, seed {budget["seed"]}, {reading})',
             f'{"case":20}' + ''.join(f'{m:>17}' for m in methods)]

    def row(name: str, values: Mapping[str, Mapping[str, float]]) -> str:
        return f'{name:20}' + ''.join(
            f'{values[m]["roll"]:8.4f}/{values[m]["pitch"]:<8.4f}' for m in methods)

    for name, values in rms_deg.items():
        lines.append(row(name, values))
    lines.append(row('sum of terms (rss)', budget['rss_of_terms']))
    return '\n'.join(line.rstrip() for line in lines)


def format_benchmark(bench: Mapping[str, Any]) -> str:
    """
    Return the benchmark as text.

    :param bench: the dict of :func:`benchmark`.
    :return: multi-line text.
    """
    n, s = bench['runs'], bench['samples']
    methods = bench['methods']
    peer = bench['vqf']
    chunk = bench['runs_per_call_1thread']
    lines = [
        f'Benchmark: {n} runs x {bench["duration_s"]:g} s x {bench["rate_hz"]:g} Hz '
        f'({s} samples per run, {n * s:,} samples per estimator)',
        f'  compiled code loaded (numba cache): {bench["load_s"]:.2f} s',
        f'  Table 2 end to end (run_montecarlo, {len(methods)} estimators, '
        f'{bench["threads"]} threads): '
        f'{bench["table2_s"]:.2f} s = launch data (vehicle + IMU model) {bench["data_s"]:.2f} s'
        f' + estimators {bench["estimators_s"]:.2f} s + scoring; CPU time '
        f'{bench["table2_cpu_s"]:.2f} s',
        f'  the same estimators on one thread: {bench["estimators_serial_s"]:.2f} s; '
        f'on one thread, {chunk} runs per call: '
        f'{bench["estimators_1thread_s"]:.2f} s; total wall time {bench["total_s"]:.2f} s',
        f'  reference = estimators.run_reference (plain per-sample Python loop), timed on '
        f'{bench["ref_runs"]} run(s) and scaled per sample to {n} runs; vqf = the vqf '
        f"package's VQF.updateBatch, one thread, one run per call, same samples",
        f'{"method":15}{"Table 2 [s]":>12}{"1 thread [s]":>13}{f"{chunk}/call [s]":>13}'
        f'{"samples/s":>13}{"vs vqf":>8}{"same":>6}{"ref samples/s":>15}{"speed-up":>10}'
        f'{"max|diff| deg":>15}',
    ]
    vqf_rate = peer.get('samples_per_s')
    for m, e in methods.items():
        if e['ref_s'] is None:
            ref = f'{"-":>15}{"-":>10}{"(unsupported)":>15}'
        else:
            ref = (f'{e["ref_samples_per_s"]:15,.0f}{e["speedup"]:9.1f}x'
                   f'{e["ref_max_abs_diff_deg"]:15.2e}')
        ratio = (f'{e["samples_per_s_1thread"] / vqf_rate:7.2f}x' if vqf_rate
                 else f'{"-":>8}')
        lines.append(f'{m:15}{e["run_s"]:12.2f}{e["run_serial_s"]:13.2f}'
                     f'{e["run_1thread_s"]:13.2f}{e["samples_per_s_1thread"]:13,.0f}{ratio}'
                     f'{"yes" if e["threads_identical"] else "NO":>6}' + ref)
    if vqf_rate:
        lines.append(f'{"vqf":15}{"-":>12}{"-":>13}{peer["run_s"]:13.2f}{vqf_rate:13,.0f}'
                     f'{1.0:7.2f}x')
    else:
        lines.append(f'{"vqf":15}{peer["unavailable"]}')
    lines.append(f'  samples/s and vs vqf: the one-thread {chunk}-runs-per-call timing; same = '
                 'the one-thread outputs equal the threaded Table 2 ones to the bit')
    lines.append('  one measurement on a shared 2-core machine: compare ratios, not digits')
    return '\n'.join(lines)


def to_json_dict(result: MonteCarloResult, *,
                 extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """
    Return the JSON summary of a Monte Carlo.

    Keys: runs, seed, rate_hz, duration_s, samples, disperse, noise_reading ({gyro, accel}),
    methods, rms_deg ({method: {roll, pitch}}), rms_at_end_deg (the same across runs at the
    last sample), paper_rms_deg, tables (the full per-phase and per-run statistics of
    :func:`metrics.rms_table`), invalid_samples, timings_s, estimator_params, sensor_told (the
    sensor figures the estimators were told and how each follows from the simulated IMU, or
    None), with the magnetometer ``heading`` ({disturbed, undisturbed: {method: the yaw
    error's rms_table entry}, mag: the magnetometer, the tube's decay and the heading after
    it}), and ``extra``.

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
        'noise_reading': {'gyro': result.gyro_noise_reading,
                          'accel': result.accel_noise_reading},
        'methods': list(result.methods),
        'metric': 'sqrt(mean over all runs and samples of the squared wrapped error), deg; '
                  'paper convention roll phi, pitch theta; phases ' + ', '.join(
                      f'{k} [{lo:g}, {hi:g}) s' for k, (lo, hi) in metrics.PHASES.items()),
        'rms_deg': {m: {a: tab[a]['rms'] for a in metrics.AXES}
                    for m, tab in result.tables.items()},
        'rms_at_end_deg': rms_at_end(result),
        'paper_rms_deg': PAPER_TABLE2,
        'tables': result.tables,
        'invalid_samples': result.invalid_samples,
        'timings_s': result.timings,
        'estimator_params': {m: dataclasses.asdict(p) for m, p in result.params.items()},
        'sensor_told': ({'figures': result.sensor, 'derivation': SENSOR_DERIVATION}
                        if result.sensor is not None else None),
    }
    if result.use_mag:
        out['heading'] = {'metric': 'the same, of the wrapped yaw error',
                          'disturbed': result.heading, 'undisturbed': result.heading_undisturbed,
                          'mag': result.mag}
    if extra:
        out.update(extra)
    return out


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
    if d.mag is not None:
        out['mag'] = frames.frd_to_flu(d.mag)
        out['mag_t'] = np.asarray(d.mag_t, dtype=float)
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
    estimate is not valid.  With the magnetometer also ``mag`` (N, S, 3) its raw readings,
    tesla, FLU (iron in them), NaN on the rows without a sample, and ``mag_t`` (S,) s, the
    time of the sample in each row.

    :param result: the Monte Carlo.
    :param path: output file (.npz).
    :return: the path written.
    """
    arrays = export_arrays(result)
    return write_atomic(path, lambda fh: np.savez(fh, **arrays), parents=True)
