# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Check the reported orientation covariance against the actual errors of a Monte Carlo.

K simulated launches (the sensor of ``config/launch_sim.yaml``, Table 1's random noise read per
sample, per run or both) go through :class:`auv_attitude.core.estimation.stream.StreamEstimator`
sample by
sample, as the node runs them, for each method; each sample's
:meth:`~auv_attitude.core.estimation.stream.StreamEstimator.orientation_covariance` (world ENU) is
turned
back into the paper's roll and pitch (world NED, ``J^-1 C cov C J^-T`` with the Euler
Jacobian of the estimate) and compared per phase
(:data:`auv_attitude.core.analysis.metrics.PHASES`)
with the actual wrapped error of the estimate:

* ``err``: RMS of the actual roll (pitch) error, deg, over all runs and valid samples;
* ``sigma``: RMS of the reported 1-sigma, deg (the square root of the mean variance);
* ``ratio`` = err / sigma, and ``nees``: the mean over the samples of the tilt error
  normalised by the reported covariance of the two horizontal world axes, divided by 2 (its
  expectation for an honest Gaussian covariance is 1).

The estimator is told the sensor it runs on, as the Monte Carlo tells it: the ``sensor_*``
figures are set, per reading, from the launch_sim IMU spec
(:func:`auv_attitude.core.analysis.montecarlo.sensor_figures`: under the per-run reading the
random noise is a turn-on bias, under the per-sample reading a noise density).

Criterion (:func:`verdict`): the sigma brackets the error when ``RATIO_LOW <= ratio <=
RATIO_HIGH`` (0.5 to 2) in both axes and ``nees`` is within ``[RATIO_LOW^2, RATIO_HIGH^2]``.
Nothing here asserts: a table is printed (and written with ``--out``).

Usage (from the checkout)::

    .venv/bin/python -m auv_attitude.bench.covariance_check --runs 100 --out /tmp/cov.md
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from auv_attitude.cli.options import count_word
from auv_attitude.core import frames
from auv_attitude.core.analysis import metrics, montecarlo
from auv_attitude.core.estimation import attitude_covariance, estimators
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.core.params import load_parameter_file
from auv_attitude.core.simulation import dataset
from auv_attitude.ros.node_params import estimator_file_params
import numpy as np

RATIO_LOW = 0.5
RATIO_HIGH = 2.0


def stream_run(params: estimators.EstimatorParams, t: np.ndarray, f_frd: np.ndarray,
               omega_frd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Run one launch through a StreamEstimator sample by sample.

    :param params: the estimator's parameters.
    :param t: (S,) s.
    :param f_frd: (S, 3) specific force m/s^2, FRD.
    :param omega_frd: (S, 3) body rate rad/s, FRD.
    :return: (q_ned_frd (S, 4) xyzw, valid (S,) bool, cov_enu (S, 3, 3) rad^2).
    """
    stream = StreamEstimator(params, GuardParams())
    f_flu, w_flu = frames.frd_to_flu(f_frd), frames.frd_to_flu(omega_frd)
    t_ns = np.round(np.asarray(t) * 1e9).astype(np.int64)
    n = t_ns.size
    q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    valid = np.zeros(n, dtype=bool)
    cov = np.tile(np.eye(3), (n, 1, 1))
    for k in range(n):
        res = stream.process(int(t_ns[k]), f_flu[k], w_flu[k])
        if res is None:
            continue
        valid[k] = res.valid
        q[k] = res.q_enu_flu
        cov[k] = stream.orientation_covariance().reshape(3, 3)
    return frames.q_enu_flu_to_ned_frd(q), valid, cov


def _euler_sigma(q_ned_frd: np.ndarray, cov_enu: np.ndarray) -> np.ndarray:
    """Return (S, 2) roll and pitch 1-sigma rad of world-ENU covariances."""
    euler = frames.quat_to_euler(q_ned_frd)
    out = np.empty((euler.shape[0], 2))
    for k in range(euler.shape[0]):
        j_inv = np.linalg.inv(attitude_covariance.euler_jacobian(euler[k]))
        c = j_inv @ attitude_covariance.ned_to_enu_covariance(cov_enu[k]) @ j_inv.T
        out[k] = np.sqrt(np.maximum(np.diag(c)[:2], 0.0))
    return out


def _tilt_nees(q_est: np.ndarray, q_true: np.ndarray, cov_enu: np.ndarray) -> np.ndarray:
    """Return (S,) the horizontal error rotation normalised by its covariance, NED."""
    d = frames.quat_multiply(q_est, frames.quat_conjugate(q_true))  # q_est = exp(e) q_true
    d = np.where(d[..., 3:4] < 0.0, -d, d)
    half = np.linalg.norm(d[..., :3], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(half, d[..., 3:4])
    e_ned = d[..., :3] * np.where(half > 1e-15, angle / np.maximum(half, 1e-300), 2.0)
    cov_ned = attitude_covariance.ned_to_enu_covariance(cov_enu)  # C is its own inverse
    h = cov_ned[:, :2, :2]
    return np.einsum('si,sij,sj->s', e_ned[:, :2], np.linalg.inv(h), e_ned[:, :2])


def check(data: dataset.LaunchData, params: estimators.EstimatorParams) -> dict:
    """
    Compare the reported covariance with the actual errors of every run of a data set.

    :param data: the launches (NED/FRD).
    :param params: the estimator's parameters (one method).
    :return: {phase: {'roll': {err, sigma, ratio, peak_sigma}, 'pitch': {...}, 'nees',
        'samples'}}, degrees; phases of :data:`metrics.PHASES` and 'all'.
    """
    runs = data.f_meas.shape[0]
    err, sig, nees, ok = [], [], [], []
    for r in range(runs):
        q, valid, cov = stream_run(params, data.t, data.f_meas[r], data.omega_meas[r])
        euler = frames.quat_to_euler(q)
        err.append(metrics.euler_error_deg(euler, data.euler[r])[:, :2])
        sig.append(np.degrees(_euler_sigma(q, cov)))
        nees.append(_tilt_nees(q, data.q_ned_frd[r], cov))
        ok.append(valid)
    err, sig, nees, ok = map(np.array, (err, sig, nees, ok))
    out = {}
    for name, (lo, hi) in {**metrics.PHASES, 'all': (-np.inf, np.inf)}.items():
        sel = ok & ((data.t >= lo) & (data.t < hi))[None, :]
        row = {'samples': int(sel.sum())}
        for i, axis in enumerate(metrics.AXES):
            e = float(np.sqrt(np.mean(err[..., i][sel] ** 2))) if sel.any() else float('nan')
            s = float(np.sqrt(np.mean(sig[..., i][sel] ** 2))) if sel.any() else float('nan')
            peak = float(np.max(sig[..., i][sel])) if sel.any() else float('nan')
            row[axis] = {'err': e, 'sigma': s, 'ratio': e / s if s > 0 else float('inf'),
                         'peak_sigma': peak}
        row['nees'] = float(np.mean(nees[sel]) / 2.0) if sel.any() else float('nan')
        out[name] = row
    return out


def verdict(row: dict) -> bool:
    """Return whether one phase's reported sigma brackets its actual error (the criterion)."""
    ratios = [row[a]['ratio'] for a in metrics.AXES]
    return (all(RATIO_LOW <= r <= RATIO_HIGH for r in ratios)
            and RATIO_LOW ** 2 <= row['nees'] <= RATIO_HIGH ** 2)


def format_table(results: dict) -> str:
    """
    Return the markdown table of :func:`run` results.

    :param results: {reading: {method: check() dict}}.
    :return: the table text.
    """
    lines = ['| reading | method | phase | roll err / sigma (ratio) | pitch err / sigma (ratio) '
             '| tilt NEES / 2 | brackets |', '|---|---|---|---|---|---|---|']
    for reading, by_method in results.items():
        for method, phases in by_method.items():
            for phase, row in phases.items():
                cells = [f'{row[a]["err"]:.3f} / {row[a]["sigma"]:.3f} ({row[a]["ratio"]:.2f})'
                         for a in metrics.AXES]
                lines.append(f'| {reading} | {method} | {phase} | {cells[0]} | {cells[1]} | '
                             f'{row["nees"]:.2f} | {"yes" if verdict(row) else "**no**"} |')
    return '\n'.join(lines)


def run(launch_config: dataset.LaunchConfig, params: estimators.EstimatorParams, *,
        runs: int, seed: int, readings, methods, rate_hz: float = 100.0,
        progress=None) -> dict:
    """
    Simulate the launches under each reading and check every method.

    :param launch_config: vehicle, scenario, autopilot and IMU.
    :param params: base estimator parameters (the method replaced per method).
    :param runs: launches per reading.
    :param seed: seed of the draws (the same for each reading).
    :param readings: readings of Table 1's random noise ('per_sample', 'per_run').
    :param methods: methods to check.
    :param rate_hz: IMU rate, Hz.
    :param progress: optional callable receiving one line per method.
    :return: {reading: {method: :func:`check` dict}}.
    """
    results = {}
    for reading in readings:
        cfg = montecarlo.with_noise_reading(launch_config, reading)
        data = dataset.make_launch_data(cfg, rate_hz=rate_hz, runs=runs, seed=seed)
        results[reading] = {}
        sensor = montecarlo.sensor_figures(cfg.imu, rate_hz)
        for method in methods:
            t0 = time.perf_counter()
            p = dataclasses.replace(params, method=method, **sensor)
            results[reading][method] = check(data, p)
            if progress is not None:
                progress(f'{reading} {method} (gyro turn-on bias '
                         f'{sensor["sensor_gyro_turn_on_bias"]:.3g} rad/s): '
                         f'{time.perf_counter() - t0:.1f} s')
    return results


def main(argv: list[str] | None = None) -> int:
    """Run the check and print (and optionally write) the table."""
    from auv_attitude.apps.outputs import check_output, input_paths, OutputError
    from auv_attitude.apps.runner import config_file
    ap = argparse.ArgumentParser(prog='python -m auv_attitude.bench.covariance_check',
                                 description=__doc__.split('\n\n')[0].strip())
    ap.add_argument('--runs', type=int, default=100, help='launches per reading (default 100)')
    ap.add_argument('--seed', type=int, default=1, help='seed of the draws (default 1)')
    ap.add_argument('--reading', choices=('both', 'per_sample', 'per_run'), default='both',
                    help="reading of Table 1's random noise (default both)")
    ap.add_argument('--methods', default=','.join(estimators.METHODS),
                    help='comma-separated methods (default: all '
                         f'{count_word(len(estimators.METHODS))})')
    ap.add_argument('--duration', type=float,
                    help='simulated time, s (default: scenario.duration of the config, 20 s)')
    ap.add_argument('--out', help='also write the table (markdown) here (default: none)')
    args = ap.parse_args(argv)
    sim, est = config_file('launch_sim.yaml'), config_file('attitude_estimator.yaml')
    if args.out is not None:
        try:
            check_output('--out', args.out, kind='file', inputs=input_paths(sim, est))
        except OutputError as err:
            print(f'covariance_check: error: {err}', file=sys.stderr)
            return 2
    cfg = dataset.LaunchConfig.from_flat(load_parameter_file(sim, 'launch_sim'))
    if args.duration is not None:
        scenario = dataclasses.replace(cfg.scenario, duration=args.duration)
        cfg = dataclasses.replace(cfg, scenario=scenario)
    params = estimator_file_params(load_parameter_file(est, 'attitude_estimator'),
                                   launch=True)[0]
    readings = ('per_sample', 'per_run') if args.reading == 'both' else (args.reading,)
    methods = tuple(m.strip() for m in args.methods.split(',') if m.strip())
    t0 = time.perf_counter()
    results = run(cfg, params, runs=args.runs, seed=args.seed, readings=readings,
                  methods=methods,
                  progress=lambda text: print(f'[{time.perf_counter() - t0:6.1f} s] {text}',
                                              file=sys.stderr, flush=True))
    table = format_table(results)
    print(table)
    if args.out is not None:
        with open(args.out, 'x', encoding='utf-8') as fh:
            fh.write(table + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
