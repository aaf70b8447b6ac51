# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude bench``: time of the batched estimators and speed-up over a plain Python loop.

The Monte Carlo of the registry's methods end to end, each method again on one thread, the
per-sample reference loop and the ``vqf`` package's filter
(:func:`auv_attitude.core.analysis.montecarlo.benchmark`); the table goes to stdout, the
numbers optionally to a JSON file.  The node benchmarks are ``auv_attitude.bench``'s.
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.apps.outputs import check_output, input_paths
from auv_attitude.cli.options import (add_config_estimator, add_config_sim, add_duration,
                                      add_rate_hz, check_memory, estimator_params, launch_config,
                                      POSITIVE, progress, sample_count, SEED, with_duration)
from auv_attitude.core.estimation.estimators import METHODS


def cmd_bench(args) -> int:
    """Time the Monte Carlo end to end, each estimator on one thread and all, beside vqf."""
    from auv_attitude.core.analysis import montecarlo
    from auv_attitude.core.files import write_json
    from auv_attitude.report import montecarlo_report
    sim_path, config = launch_config(args.config_sim)
    est_path, params = estimator_params(args.config_estimator)
    config = with_duration(config, args.duration)
    if args.json is not None:
        check_output('--json', args.json, kind='file', inputs=input_paths(sim_path, est_path),
                     force=args.force)
    samples = sample_count(config, args.rate_hz)
    # The Monte Carlo of the benchmark's methods (the registry's) is held while each is run
    # again on one thread: the memory of one method more.
    check_memory(montecarlo.memory_estimate(args.runs, samples, methods=METHODS + METHODS[:1]),
                 f'bench --runs {args.runs} ({samples} samples per run)')
    bench = montecarlo.benchmark(config, params, runs=args.runs, seed=args.seed,
                                 rate_hz=args.rate_hz, ref_runs=args.ref_runs,
                                 progress=progress('bench'))
    print(montecarlo_report.format_benchmark(bench), flush=True)
    if args.json is not None:
        write_json(args.json, bench, parents=True)
    return 0


def add_parser(sub) -> None:
    """Add the ``bench`` subcommand to the subparsers ``sub``."""
    bench = sub.add_parser('bench', help='time the estimators; speed-up over a Python loop')
    bench.add_argument('--runs', type=POSITIVE, default=500,
                       help='runs of the batched estimators (default 500)')
    bench.add_argument('--ref-runs', type=POSITIVE, default=5,
                       help='runs of the plain-loop reference, scaled per sample (default 5)')
    bench.add_argument('--seed', type=SEED, default=0,
                       help='seed of all draws (default 0)')
    add_rate_hz(bench)
    add_duration(bench)
    bench.add_argument('--json', type=Path,
                       help='also write the numbers as JSON here (default: none)')
    bench.add_argument('--force', action='store_true',
                       help='overwrite an existing --json (default: refused)')
    add_config_sim(bench)
    add_config_estimator(bench)
    bench.set_defaults(func=cmd_bench)
