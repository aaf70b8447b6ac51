# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude run``: the whole ROS graph on a simulated launch, with its Table-2-shaped summary.

launch_sim, one attitude_estimator per method, the attitude_evaluator and the bag_recorder run
as ROS processes (:func:`auv_attitude.apps.pipeline.run_pipeline`); the bag, the report and the
logs stay in a run folder.  Every parameter is checked before any process starts.
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.apps.outputs import input_paths
from auv_attitude.cli.options import (add_config_estimator, add_config_sim, add_duration,
                                      add_methods, add_storage, add_timeout, all_methods,
                                      DEFAULT_RUNS_DIR, estimator_params, NONNEGATIVE,
                                      parse_methods, run_path, SEED)
from auv_attitude.core.params import load_parameter_file


def cmd_run(args) -> int:
    """Run the whole graph on a simulated launch; print the Table-2-shaped RMS table."""
    from auv_attitude.apps.pipeline import run_pipeline, sim_source
    from auv_attitude.apps.runner import config_file
    from auv_attitude.core.params import from_mapping
    from auv_attitude.core.simulation.dataset import LaunchConfig
    from auv_attitude.ros.node_params import LaunchSimParams, PacingParams
    cfg_path = args.config or config_file('launch_sim.yaml')
    flat = load_parameter_file(cfg_path, 'launch_sim')
    extra = {} if args.duration is None else {'scenario.duration': args.duration}
    flat.update(extra)
    launch = LaunchConfig.from_flat(flat)  # validate everything before starting anything
    from_mapping(LaunchSimParams, {**flat, 'seed': args.seed}, strict=False)
    from_mapping(PacingParams, {**flat, 'real_time_factor': args.real_time_factor},
                 strict=False)
    est_path, _ = estimator_params(args.config_estimator)
    methods = parse_methods(args.methods)
    run_dir = run_path(args.runs_dir, args.name, inputs=input_paths(cfg_path, est_path))
    run_dir.mkdir(parents=True)
    print(f'auv-attitude run: {run_dir} (launch_sim seed {args.seed}, real_time_factor '
          f'{args.real_time_factor:g}; estimators {", ".join(methods)})', flush=True)
    source = sim_source(config=cfg_path, seed=args.seed,
                        real_time_factor=args.real_time_factor, extra=extra,
                        magnetometer=launch.mag.enabled)
    return run_pipeline(run_dir, source, methods=methods, estimator_config=est_path,
                        storage=args.storage, plots=not args.no_plots, timeout=args.timeout)


def add_parser(sub) -> None:
    """Add the ``run`` subcommand to the subparsers ``sub``."""
    run = sub.add_parser('run', help='the main job: the whole graph on a simulated launch',
                         description='Run launch_sim, one attitude_estimator per method, the '
                                     'attitude_evaluator and the bag_recorder as ROS processes; '
                                     "print the RMS table in the shape of the paper's Table 2; "
                                     'leave the bag, the report and the logs in a run folder.')
    add_config_sim(run, '--config')
    add_config_estimator(run)
    add_methods(run, 'comma-separated estimators, one process each (default: '
                     f'{all_methods()})')
    run.add_argument('--seed', type=SEED, default=0,
                     help='seed of the sensor-error draws (default 0)')
    add_duration(run)
    run.add_argument('--real-time-factor', type=NONNEGATIVE, default=0.0,
                     help='0 = as fast as possible (default), 1 = real time')
    add_storage(run, 'of the recording')
    run.add_argument('--no-plots', action='store_true',
                     help='write no PNGs into the report (default: PNGs written)')
    run.add_argument('--runs-dir', type=Path, default=DEFAULT_RUNS_DIR,
                     help='folder for run folders (default runs/)')
    run.add_argument('--name', help='name of the run folder (default run-<date>-<time>)')
    add_timeout(run)
    run.set_defaults(func=cmd_run)
