# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude sweep``: the IMU selection study, error against each sensor-error term, on Dask.

A grid or list of cells over IMU error-term scales, the reading of the random noise and
estimator or launch_sim parameters, each cell a seeded Monte Carlo of every method
(:mod:`auv_attitude.apps.sweep_runner`); the options add to or override a YAML sweep file.
See docs/SWEEP.md.
"""

from __future__ import annotations

import os
from pathlib import Path

from auv_attitude.apps import sweep_runner
from auv_attitude.apps.outputs import input_paths, OutputError
from auv_attitude.cli.options import (add_config_estimator, add_config_sim, add_duration,
                                      check_memory, count_word, estimator_params, integer,
                                      launch_config, POSITIVE, progress, sample_count, SECONDS,
                                      SEED, with_duration)
from auv_attitude.core.analysis.montecarlo import VARIANTS
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.core.params import load_parameter_file


def cmd_sweep(args) -> int:
    """Run a sweep of sensor-error scalings and estimator parameters; tables, crossings, plots."""
    from auv_attitude.core.analysis import montecarlo, sweep
    import shlex
    sim_path, sim_config = launch_config(args.config_sim)
    flat = load_parameter_file(sim_path, 'launch_sim')
    est_path, params = estimator_params(args.config_estimator)
    given = sweep_runner.load_sweep_file(args.sweep) if args.sweep is not None else {}
    axes = dict(given.get('axes', {}))
    for item in args.axis:
        name, text = sweep.parse_assignment(item)
        axes[name] = sweep.axis_values(name, text)
    cells = list(given.get('cells', [])) + [sweep_runner.parse_cell(c) for c in args.cell]
    spec = sweep_runner.SweepSpec(axes=axes, cells=cells,
                                  design=args.design or given.get('design')
                                  or ('cells' if cells else 'grid'))
    for key in ('runs', 'seed', 'rate_hz', 'duration', 'threshold', 'disperse', 'magnetometer'):
        value = getattr(args, key)
        if value is not None or key in given:
            setattr(spec, key, value if value is not None else given[key])
    if args.methods is not None or 'methods' in given:
        spec.methods = sweep_runner.check_methods(
            args.methods.split(',') if args.methods is not None else given['methods'])
    if spec.duration is not None:
        flat['scenario.duration'] = float(spec.duration)
    if args.scheduler is not None and args.workers is not None:
        raise OutputError('--workers and --scheduler are both given; --workers sizes a local '
                          'cluster, --scheduler uses an existing one: give one')
    workers = len(os.sched_getaffinity(0)) if args.workers is None else args.workers
    inputs = input_paths(sim_path, est_path, args.sweep)
    reused = sweep_runner.check_out(args.out, inputs)
    samples = sample_count(with_duration(sim_config, spec.duration), spec.rate_hz)
    at_once = max(workers, 1) if args.scheduler is None else 1
    estimate = sweep_runner.check_size(spec, samples, workers=at_once,
                                       max_hours=args.max_hours)  # before any cell is built
    if args.scheduler is not None:  # before any work: an address, a Dask scheduler, imports
        sweep_runner.check_cluster(args.scheduler)
    tasks, base = sweep_runner.make_tasks(spec, flat, params)
    per_cell = montecarlo.memory_estimate(spec.runs, samples, methods=spec.methods,
                                          mag=spec.magnetometer)
    check_memory(per_cell * (max(workers, 1) if args.scheduler is None else 1),
                 f'sweep --runs {spec.runs} ({samples} samples per run, '
                 f'{len(spec.methods)} methods, {max(workers, 1)} cell(s) at once)')
    say = progress('sweep')
    say(f'{args.out}{" (an earlier sweep: its cells are reused)" if reused else ""}: '
        f'{len(tasks)} cells, design {spec.design}, axes {", ".join(tasks[0].cell)}; '
        f'at least {sweep_runner.duration_text(estimate)} of compute '
        + ("on the cluster's workers" if args.scheduler else f'on {at_once} worker(s)')
        + ' (the idle rate; a loaded machine takes longer)')
    result = sweep_runner.run_sweep(tasks, args.out, workers=workers, scheduler=args.scheduler,
                                    say=say)
    words = ['sweep', '--out', str(args.out)]
    words += ['--sweep', str(args.sweep)] if args.sweep is not None else []
    words += [w for a in args.axis for w in ('--axis', a)]
    words += [w for c in args.cell for w in ('--cell', c)]
    for key in ('design', 'runs', 'seed', 'rate_hz', 'duration', 'threshold', 'methods',
                'workers', 'scheduler', 'config_sim', 'config_estimator'):
        if getattr(args, key) is not None:
            words += ['--' + key.replace('_', '-'), str(getattr(args, key))]
    words += ['--disperse'] * bool(args.disperse) + ['--mag'] * bool(args.magnetometer)
    words += ['--no-plots'] * args.no_plots
    written = sweep_runner.write_outputs(
        args.out, spec, tasks, base, result, command='auv-attitude ' + shlex.join(words),
        config_files={'launch_sim': str(sim_path), 'attitude_estimator': str(est_path)},
        plots=not args.no_plots)
    for metric in ('tilt_rms', 'max_roll_pitch_rms'):
        print(sweep_runner.format_crossings(written['crossings'], metric), flush=True)
    say(f'done: {result["computed"]} cells computed, {result["cached"]} cached, in '
        f'{result["wall_s"]:.1f} s ({result["scheduler"]}); tables in {args.out}')
    return 0


def add_parser(sub) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sub``."""
    sw = sub.add_parser('sweep', help='IMU selection study: a grid of sensor-error scalings, '
                                      'each a Monte Carlo of every estimator, on Dask',
                        description='Run a seeded Monte Carlo (the same seed in every cell) '
                                    'of every estimator in each cell of a grid or list over '
                                    'IMU error-term scales (1 = Table 1), the reading of the '
                                    'random noise and estimator or launch_sim parameters; '
                                    'cells run on a Dask LocalCluster (or an existing '
                                    'cluster) and are cached in OUT/cells, so a rerun resumes. '
                                    'Writes OUT/results.csv/.json (one row per cell and '
                                    'method), OUT/crossings.csv/.json (where each method '
                                    'crosses --threshold) and OUT/plots. See docs/SWEEP.md.')
    sw.add_argument('--out', type=Path, required=True,
                    help='output folder: new, empty, or an earlier sweep output (resumed)')
    sw.add_argument('--sweep', type=Path, metavar='FILE',
                    help='YAML sweep file (axes, design, cells, runs, seed, ...; see '
                         'auv_attitude/apps/sweep_runner.py); the options below add to it or '
                         'override it (default: none, the sweep is the options)')
    sw.add_argument('--axis', action='append', default=[], metavar='NAME=VALUES',
                    help='an axis (repeatable): an error term (gyro_bias, gyro_scale_factor, '
                         'gyro_misalignment, gyro_noise, accel_*; a scale, 1 = Table 1), '
                         'imu_scale (all eight terms), noise_reading (per_run, per_sample), '
                         'est.<estimator parameter> or sim.<section>.<name>; VALUES comma-'
                         'separated or lin:START:STOP:COUNT / log:START:STOP:COUNT (default: '
                         "none besides the sweep file's)")
    sw.add_argument('--cell', action='append', default=[], metavar="'NAME=VALUE ...'",
                    help='one cell (repeatable), e.g. --cell "gyro_bias=2 gyro_noise=0.5"; '
                         'axes it does not name stay at their baseline (default: none)')
    sw.add_argument('--design', choices=('grid', 'oneway', 'cells'),
                    help='grid: every combination of the axes (default); oneway: each axis '
                         'alone, the others at baseline; cells: the --cell list')
    sw.add_argument('--runs', type=POSITIVE, help='runs per cell (default 500)')
    sw.add_argument('--seed', type=SEED, help='seed of every cell (default 1)')
    sw.add_argument('--rate-hz', type=SECONDS, help='IMU rate, Hz (default 100)')
    add_duration(sw, kind=SECONDS)
    sw.add_argument('--disperse', action='store_const', const=True,
                    help='also draw launch dispersions per run (scenario.sigma_*; default: '
                         "one nominal launch, or the sweep file's disperse)")
    sw.add_argument('--mag', dest='magnetometer', action='store_const', const=True,
                    help='run every method with the magnetometer (use_mag) and add the heading '
                         'per phase, undisturbed beside it, to the tables; sim.mag.* axes vary '
                         "it (default: no magnetometer, or the sweep file's magnetometer)")
    sw.add_argument('--methods', help=f'comma-separated methods (default the '
                                      f'{count_word(len(METHODS))}; '
                                      f'{", ".join(VARIANTS) or "no variant"} may be added)')
    sw.add_argument('--threshold', type=SECONDS,
                    help='error, deg, whose crossing is reported and plotted (default 1)')
    sw.add_argument('--workers', type=integer(0, 256),
                    help='worker processes of the local Dask cluster, one thread each '
                         '(default: the CPUs this process may use); 0 = in this process, '
                         'no Dask')
    sw.add_argument('--scheduler', metavar='ADDRESS',
                    help='address of a running Dask scheduler (e.g. tcp://host:8786) to use '
                         'instead of a local cluster (default: none, a local cluster)')
    sw.add_argument('--max-hours', type=SECONDS, default=sweep_runner.DEFAULT_MAX_HOURS,
                    help='refuse a sweep whose estimated compute time (at the idle rate, a '
                         'lower bound: a loaded machine takes up to ten times longer) is '
                         f'longer, h (default {sweep_runner.DEFAULT_MAX_HOURS:g})')
    sw.add_argument('--no-plots', action='store_true',
                    help='write no PNGs into OUT/plots (default: PNGs written)')
    add_config_sim(sw, named=False)
    add_config_estimator(sw, named=False)
    sw.set_defaults(func=cmd_sweep)
