# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Before/after timings of two source trees, alternated in one run.

Each ``--tree NAME=PATH`` is a directory holding an ``auv_attitude`` package (and its
``config/``), e.g. ``git archive b25c3fc auv_attitude config | tar -x -C /tmp/before`` and the
checkout itself.  Every measurement is a fresh process with ``PYTHONPATH=PATH`` and its working
directory in ``PATH`` (``python -m`` puts the working directory first on ``sys.path``), and the
trees take turns, repeat after repeat, so that the load of the shared machine falls on both:

* ``stream``: the cost of one :meth:`StreamEstimator.process` call per method (a level IMU at
  100 Hz with noise, after a warm-up; the median of ``--blocks`` timed blocks per process), and
  the process's import and first-call times of the estimator;
* ``batch``: the thread time per sample of each method's compiled batch loop
  (``estimators.run`` over 20 runs x ``--samples``/20 samples of a random motion, the best of
  ``--blocks`` calls after a warm-up; thread time, so that the other processes of a shared
  machine count less than in a wall time);
* ``montecarlo``: ``python -m auv_attitude.cli bench --runs N`` end to end (its JSON: launch
  data, the registry's batched estimators, the reference loop) and the wall time of the process;
* ``startup``: the wall time from starting ``attitude_estimator`` to its ``imu/data_raw``
  subscription in the graph (seen by :class:`auv_attitude.ros.probe.GraphProbe`), and to its
  start log line.

Medians over the repeats are printed with the ratio of each tree to the first one.  Nothing
here asserts a figure: these are benchmarks on a shared machine, read the ratios.

Usage (from the checkout)::

    .venv/bin/python -m auv_attitude.bench.before_after stream --tree before=/tmp/before
        --tree after=. --repeats 5
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import threading
import time

START_LINE = 'attitude_estimator: method='


def _env(tree: Path) -> dict:
    env = dict(os.environ)
    env['PYTHONPATH'] = str(tree)
    return env


def _stream_worker(samples: int, blocks: int) -> dict:
    """Time StreamEstimator.process in this process (the tree is on PYTHONPATH)."""
    t0 = time.perf_counter()
    try:
        from auv_attitude.core.estimation.estimators import EstimatorParams, METHODS
        from auv_attitude.core.estimation.input_guard import GuardParams
        from auv_attitude.core.estimation.stream import StreamEstimator
    except ImportError:  # a tree from before the layer folders
        from auv_attitude.core.estimators import EstimatorParams, METHODS
        from auv_attitude.core.input_guard import GuardParams
        from auv_attitude.core.stream import StreamEstimator
    import numpy as np
    t_import = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    n = samples + 1000
    f = np.array([0.0, 0.0, 9.80665]) + rng.normal(0.0, 0.00981, (n, 3))
    w = np.array([0.01, -0.02, 0.015]) + rng.normal(0.0, np.radians(0.25), (n, 3))
    t_ns = 1_000_000_000 + 10_000_000 * np.arange(n, dtype=np.int64)
    f_rows, w_rows, stamps = list(f), list(w), [int(t) for t in t_ns]
    res = {'import_s': t_import, 'methods': {}}
    for m in METHODS:
        t1 = time.perf_counter()
        est = StreamEstimator(EstimatorParams(method=m), GuardParams())
        est.process(stamps[0], f_rows[0], w_rows[0])
        if m == METHODS[0]:  # the compiled kernel's load (numba cache), after: the first call
            res['first_call_s'] = time.perf_counter() - t1
        for k in range(1, 1000):
            est.process(stamps[k], f_rows[k], w_rows[k])
        per_block = samples // blocks
        costs = []
        for b in range(blocks):
            lo = 1000 + b * per_block
            t1 = time.perf_counter_ns()
            for k in range(lo, lo + per_block):
                est.process(stamps[k], f_rows[k], w_rows[k])
            costs.append((time.perf_counter_ns() - t1) / per_block / 1000.0)
        res['methods'][m] = statistics.median(costs)
    return res


def _batch_worker(samples: int, blocks: int) -> dict:
    """Time each method's batch loop in this process (the tree is on PYTHONPATH)."""
    try:
        from auv_attitude.core.estimation import estimators
    except ImportError:  # a tree from before the layer folders
        from auv_attitude.core import estimators
    import numpy as np
    runs = 20
    n = max(samples // runs, 100)
    rng = np.random.default_rng(1)
    t = np.arange(n) / 100.0
    f = rng.normal(0.0, 0.3, (runs, n, 3))
    f[..., 2] -= 9.81
    w = rng.normal(0.0, 0.2, (runs, n, 3))
    res = {}
    for m in estimators.METHODS:
        params = estimators.EstimatorParams(method=m)
        estimators.run(params, f[:1, :50], w[:1, :50], t[:50])  # compiled, or its cache loaded
        best = math.inf
        for _ in range(blocks):
            t0 = time.thread_time()
            estimators.run(params, f, w, t)
            best = min(best, time.thread_time() - t0)
        res[f'{m} ns'] = best / (runs * n) * 1e9
    return res


def _worker(tree: Path, name: str, args) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), name,
                          str(args.samples), str(args.blocks)], cwd=tree, env=_env(tree),
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _run_stream(tree: Path, args) -> dict:
    return _worker(tree, '_stream_worker', args)


def _run_montecarlo(tree: Path, args) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        js = Path(tmp) / 'bench.json'
        t0 = time.perf_counter()
        subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'bench', '--runs',
                        str(args.runs), '--json', str(js)], cwd=tree, env=_env(tree),
                       capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        bench = json.loads(js.read_text())
    res = {'wall_s': wall, 'data_s': bench['data_s'], 'estimators_s': bench['estimators_s'],
           'total_s': bench['total_s']}
    for m, e in bench['methods'].items():
        res[f'run_s.{m}'] = e['run_s']
    return res


def _run_startup(tree: Path, args, probe, index: int) -> dict:
    from auv_attitude.ros.graph import ESTIMATOR_INPUT
    from auv_attitude.ros.probe import Endpoint
    ns = f'/startup_{os.getpid()}_{index}'
    endpoint = Endpoint(f'{ns}/attitude_estimator', ESTIMATOR_INPUT.absolute(ns), 'subscription')
    cmd = [sys.executable, '-m', 'auv_attitude.nodes.attitude_estimator', '--ros-args',
           '--params-file', str(tree / 'config' / 'attitude_estimator.yaml'),
           '-r', f'__ns:={ns}']
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=tree, env=_env(tree), stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    logged = {}

    def read():
        for line in proc.stderr:
            if START_LINE in line and 'log_s' not in logged:
                logged['log_s'] = time.perf_counter() - t0

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    seen = None
    try:
        while time.perf_counter() - t0 < args.timeout and proc.poll() is None:
            if probe.has(endpoint):
                seen = time.perf_counter() - t0
                break
            probe.spin(0.005)
        deadline = time.perf_counter() + 5.0
        while 'log_s' not in logged and time.perf_counter() < deadline:
            time.sleep(0.01)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if seen is None:
        raise RuntimeError(f'{endpoint} never appeared (exit code {proc.returncode})')
    return {'subscription_s': seen, 'log_s': logged.get('log_s', float('nan'))}


def _report(name: str, trees: dict, rows: dict) -> dict:
    """Print median per key and tree, and the ratio to the first tree."""
    first = next(iter(trees))
    keys = list(rows[first][0])
    medians = {t: {k: statistics.median(r[k] for r in rows[t]) for k in keys} for t in trees}
    head = f'{name:24s}' + ''.join(f'{t:>14s}' for t in trees) + ''.join(
        f'{t + "/" + first:>16s}' for t in trees if t != first)
    print(head)
    for k in keys:
        line = f'{k:24s}' + ''.join(f'{medians[t][k]:14.4g}' for t in trees)
        line += ''.join(f'{medians[t][k] / medians[first][k]:16.3f}' for t in trees if t != first)
        print(line)
    return medians


def _flatten_stream(res: dict) -> dict:
    row = {f'{m} us': v for m, v in res['methods'].items()}
    row.update(import_s=res['import_s'], first_call_s=res['first_call_s'])
    return row


def main(argv: list[str] | None = None) -> int:
    """Run the before/after comparison named on the command line."""
    argv = sys.argv[1:] if argv is None else argv
    workers = {'_stream_worker': _stream_worker, '_batch_worker': _batch_worker}
    if argv and argv[0] in workers:
        print(json.dumps(workers[argv[0]](int(argv[1]), int(argv[2]))))
        return 0
    p = argparse.ArgumentParser(prog='python -m auv_attitude.bench.before_after',
                                description=__doc__.split('\n\n')[0])
    p.add_argument('what', choices=('stream', 'batch', 'montecarlo', 'startup'))
    p.add_argument('--tree', action='append', required=True, metavar='NAME=PATH',
                   help='a tree holding auv_attitude/ (repeat; the first is the reference)')
    p.add_argument('--repeats', type=int, default=5, help='processes per tree, alternated')
    p.add_argument('--samples', type=int, default=20000,
                   help='stream, batch: timed samples')
    p.add_argument('--blocks', type=int, default=5,
                   help='stream: timed blocks per method; batch: timed calls (the best)')
    p.add_argument('--runs', type=int, default=500, help='montecarlo: runs')
    p.add_argument('--timeout', type=float, default=60.0, help='startup: give up after, s')
    p.add_argument('--json', type=Path, help='also write every repeat as JSON here')
    args = p.parse_args(argv)
    trees = {}
    for item in args.tree:
        name, _, path = item.partition('=')
        trees[name] = Path(path).resolve()
    rows = {t: [] for t in trees}
    started = 0
    probe = None
    if args.what == 'startup':
        from auv_attitude.ros.probe import GraphProbe
        probe = GraphProbe('before_after_probe')
    try:
        for i in range(args.repeats):
            for t, path in trees.items():
                if args.what == 'stream':
                    row = _flatten_stream(_run_stream(path, args))
                elif args.what == 'batch':
                    row = _worker(path, '_batch_worker', args)
                elif args.what == 'montecarlo':
                    row = _run_montecarlo(path, args)
                else:
                    started += 1
                    row = _run_startup(path, args, probe, started)
                rows[t].append(row)
                print(f'# repeat {i + 1}/{args.repeats} {t}: '
                      + ', '.join(f'{k} {v:.4g}' for k, v in row.items()), flush=True)
    finally:
        if probe is not None:
            probe.close()
    medians = _report(args.what, trees, rows)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({'trees': {t: str(p) for t, p in trees.items()},
                                         'repeats': rows, 'medians': medians}, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
