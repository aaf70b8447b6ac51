# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude montecarlo``: N launches, every estimator, the paper's Table 2 and Figs. 5-10.

The estimators are the Monte Carlo's
(:data:`auv_attitude.core.analysis.montecarlo.DEFAULT_METHODS`: the registry's methods, then
the named variants), all on the same draws, under one or both readings of Table 1's random
noise; optionally the error budget, the figures, a JSON summary and an .npz export.  Progress
goes to stderr, the tables to stdout.
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.apps.outputs import check_output, input_paths, OutputError
from auv_attitude.cli.options import (add_config_estimator, add_config_sim, add_duration,
                                      add_rate_hz, check_memory, count_word, distinct_outputs,
                                      estimator_params, figure_folder, launch_config, POSITIVE,
                                      progress, sample_count, SEED, with_duration)
from auv_attitude.core.analysis.montecarlo import DEFAULT_METHODS, VARIANTS
from auv_attitude.core.estimation.estimators import METHODS


def estimators_run() -> str:
    """Return what the Monte Carlo runs, in words: 'the five methods and the variant x'."""
    text = f'the {count_word(len(METHODS))} methods'
    if VARIANTS:
        text += f' and the variant{"s" if len(VARIANTS) > 1 else ""} {", ".join(VARIANTS)}'
    return text


def cmd_montecarlo(args) -> int:
    """Run N launches and all estimators; print Table 2; write json, plots, npz."""
    from auv_attitude.core.analysis import montecarlo
    from auv_attitude.core.files import write_json
    from auv_attitude.report import montecarlo_report
    sim_path, config = launch_config(args.config_sim)
    est_path, params = estimator_params(args.config_estimator)
    config = with_duration(config, args.duration)
    inputs = input_paths(sim_path, est_path)
    distinct_outputs({'--json': args.json, '--export': args.export, '--plots': args.plots})
    for option in ('--json', '--export'):
        if getattr(args, option[2:]) is not None:
            check_output(option, getattr(args, option[2:]), kind='file', inputs=inputs,
                         force=args.force)
    if args.plots is not None:
        figure_folder('--plots', args.plots, inputs=inputs, force=args.force)
    samples = sample_count(config, args.rate_hz)
    if args.mag and not config.mag.enabled:
        raise OutputError(f'--mag: {sim_path} has no magnetometer (mag.enabled: false)')
    readings = 2 if args.noise_reading == 'both' else 1
    if args.budget_runs is not None and not args.budget:
        raise OutputError('--budget-runs is given without --budget; add --budget or drop it')
    budget_runs = (args.runs if args.budget_runs is None else args.budget_runs) if args.budget \
        else 0
    check_memory(montecarlo.memory_estimate(args.runs, samples, readings=readings,
                                            budget_runs=budget_runs, mag=args.mag),
                 f'montecarlo --runs {args.runs} ({samples} samples per run, '
                 f'{len(montecarlo.DEFAULT_METHODS)} estimators, {readings} noise '
                 f'reading{"s" if readings > 1 else ""})')
    say = progress('montecarlo')
    # The readings of Table 1's random noise to run; the first is the primary one (JSON top
    # level, --export): with 'both', the one the config's gyro uses.
    if args.noise_reading == 'config':
        configs = {'config': config}
    elif args.noise_reading == 'both':
        first = config.imu.gyro_noise_reading
        order = [first] + [r for r in montecarlo.NOISE_READINGS if r != first]
        configs = {r: montecarlo.with_noise_reading(config, r) for r in order}
    else:
        configs = {args.noise_reading: montecarlo.with_noise_reading(config, args.noise_reading)}
    results, budgets = {}, {}
    for i, (reading, cfg) in enumerate(configs.items()):
        if i:
            print(flush=True)
        results[reading] = montecarlo.run_montecarlo(
            cfg, params, runs=args.runs, seed=args.seed, rate_hz=args.rate_hz,
            disperse=args.disperse, progress=say, use_mag=args.mag)
        print(montecarlo_report.format_table(results[reading]), flush=True)
        if args.mag:
            print()
            print(montecarlo_report.format_heading(results[reading]), flush=True)
    if len(results) > 1:
        print()
        print(montecarlo_report.format_readings(results), flush=True)
    result = next(iter(results.values()))
    extra = {'config_files': {'launch_sim': str(sim_path), 'attitude_estimator': str(est_path)},
             'duration_override_s': args.duration}
    if args.budget:
        for reading, cfg in configs.items():
            budgets[reading] = montecarlo.error_budget(
                cfg, params, runs=budget_runs, seed=args.seed, rate_hz=args.rate_hz,
                disperse=args.disperse, progress=say)
            print()
            print(montecarlo_report.format_budget(budgets[reading]), flush=True)
        extra['error_budget'] = next(iter(budgets.values()))
    if len(results) > 1:
        extra['by_noise_reading'] = {
            r: {k: v for k, v in montecarlo_report.to_json_dict(
                res, extra={'error_budget': budgets[r]} if r in budgets else None).items()
                if k in ('noise_reading', 'sensor_told', 'rms_deg', 'rms_at_end_deg', 'tables',
                         'invalid_samples', 'error_budget', 'heading')}
            for r, res in results.items()}
    if args.plots is not None:
        from auv_attitude.report import plots
        for reading, res in results.items():
            folder = args.plots / reading if len(results) > 1 else args.plots
            say(f'writing figures 5-10 to {folder} ...')
            for path in plots.montecarlo_figures(res, folder):
                say(f'wrote {path}')
    if args.export is not None:
        say(f'writing {args.export} ...')
        montecarlo_report.export_npz(result, args.export)
        say(f'wrote {args.export}')
    if args.json is not None:
        write_json(args.json, montecarlo_report.to_json_dict(result, extra=extra), parents=True)
        say(f'wrote {args.json}')
    timings = ', '.join(f'{k} {v:.2f} s' for k, v in result.timings.items())
    say(f'done: {timings}')
    return 0


def add_parser(sub) -> None:
    """Add the ``montecarlo`` subcommand to the subparsers ``sub``."""
    mc = sub.add_parser('montecarlo', help="N launches, all estimators, the paper's Table 2",
                        description='Run N simulated launches (sensor errors drawn per run) and '
                                    f'all {count_word(len(DEFAULT_METHODS))} estimators '
                                    f'({estimators_run()}) on the same draws; print a table '
                                    "shaped like the paper's Table 2 with its numbers beside "
                                    'ours. Progress goes to stderr, the table to stdout.')
    mc.add_argument('--runs', type=POSITIVE, default=500, help='number of runs (default 500)')
    mc.add_argument('--seed', type=SEED, default=1, help='seed of all draws (default 1)')
    add_rate_hz(mc)
    add_duration(mc)
    mc.add_argument('--disperse', action='store_true',
                    help='also draw launch dispersions per run (scenario.sigma_*; default: '
                         'one nominal launch)')
    mc.add_argument('--json', type=Path,
                    help='write the summary as JSON here (default: none written)')
    mc.add_argument('--plots', type=Path,
                    help="write the paper's Figures 5-10 as PNGs here (default: none)")
    mc.add_argument('--export', type=Path,
                    help='write the runs as .npz (FLU/ENU IMU and truth, Euler deg) here '
                         '(default: none)')
    mc.add_argument('--force', action='store_true',
                    help='overwrite existing --json / --export files and write into an '
                         'existing, non-empty --plots folder (default: refused)')
    mc.add_argument('--budget', action='store_true',
                    help='also measure the error budget (one IMU error term at a time; '
                         'default: not measured)')
    mc.add_argument('--budget-runs', type=POSITIVE,
                    help='with --budget: runs per budget case (default --runs)')
    mc.add_argument('--mag', action='store_true',
                    help='run every method with the magnetometer (use_mag, the mag.* of the '
                         'launch_sim file, its iron removed) and print the heading RMS per '
                         'phase beside the same runs without the fields of the launch tube '
                         'and the thruster (default: no magnetometer; Table 2 as without one)')
    mc.add_argument('--noise-reading', choices=('both', 'per_sample', 'per_run', 'config'),
                    default='both',
                    help="how Table 1's random noise is read, for both sensors: per_sample "
                         '(white), per_run (one constant offset per run), both (default: '
                         'the Monte Carlo under each, Table 2 side by side; --plots DIR gets '
                         'DIR/per_sample and DIR/per_run; --json and --export the one the '
                         "config's gyro uses at the top level), config (as imu.*_noise_reading "
                         'in the launch_sim file say)')
    add_config_sim(mc, named=False)
    add_config_estimator(mc, named=False)
    mc.set_defaults(func=cmd_montecarlo)
