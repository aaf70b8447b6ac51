# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude replay``: a bag (yours, or one of bags/) through the estimator, offline or live.

Offline (the default) the estimator core runs over the bag and writes OUT/bag (input plus
estimates) and OUT/report (:func:`auv_attitude.apps.replay.replay_offline`); live
(``--live``) the bag player publishes the bag's IMU stream and truth with /clock for a
running graph, or with ``--with-graph`` starts estimators, evaluator and recorder as
``auv-attitude run`` does.  A bag that cannot be read is refused with one line (exit code 2).
"""

from __future__ import annotations

from pathlib import Path
import sys
import tempfile

from auv_attitude.apps.outputs import check_output, input_paths
from auv_attitude.cli.options import (add_config_estimator, add_methods, add_storage, add_timeout,
                                      all_methods, DEFAULT_RUNS_DIR, estimator_parameter_names,
                                      estimator_params, integer, NONNEGATIVE,
                                      parameter_overrides, parse_methods, progress,
                                      PROGRESS_HOLD_S, run_path)
from auv_attitude.core.params import load_parameter_file
from auv_attitude.ros import graph

#: What an offline replay writes into --out (``--force`` replaces only a folder of these).
REPLAY_ENTRIES = ('bag', 'bag.partial', 'report', '.auv-attitude-replay.json')


def cmd_replay(args) -> int:
    """Replay a bag: offline through the estimator core, or live into the ROS graph."""
    from auv_attitude import bags
    try:
        return _replay_live(args) if args.live else _replay_offline(args)
    except bags.IncompleteBagError as err:
        print(f'auv-attitude replay: {err.hint()}', file=sys.stderr)
        return 2
    except bags.BagError as err:
        print(f'auv-attitude replay: {err}', file=sys.stderr)
        return 2


def _replay_offline(args) -> int:
    from auv_attitude.apps.replay import replay_offline
    from auv_attitude.apps.runner import config_file
    from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
    from auv_attitude.core.params import from_mapping
    from auv_attitude.ros.node_params import estimator_file_params, mag_file_params
    path = args.config_estimator or config_file('attitude_estimator.yaml')
    flat = load_parameter_file(path, 'attitude_estimator')
    if args.sensor_profile is not None:  # as a node's second --params-file
        from auv_attitude.core.estimation.estimators import load_profile
        flat.update(load_profile(args.sensor_profile))
    overrides = parameter_overrides(args.param, estimator_parameter_names(flat))
    flat.update(overrides)
    if args.method:
        flat['method'] = args.method
    if args.use_mag:
        flat['use_mag'] = True
    params, frames = estimator_file_params(flat)
    guard = from_mapping(GuardParams, flat, prefix='input.')
    sensor = from_mapping(SensorRange, flat, prefix='imu.')
    mag = mag_file_params(flat)
    inputs = input_paths(args.bag, path, args.sensor_profile)
    if args.out is None:
        out = run_path(args.runs_dir, None, prefix='replay', inputs=inputs)
    else:
        out = check_output('--out', args.out, kind='folder', inputs=inputs, force=args.force,
                           replaceable=REPLAY_ENTRIES)
        if args.force and out.is_dir() and not out.is_symlink():
            from auv_attitude.apps.replay import earlier_output
            earlier_output(out)  # only what an earlier replay wrote, before any work
    result = replay_offline(args.bag, out, params=params, guard=guard, frames=frames,
                            namespace=args.namespace or '', imu_topic=args.imu_topic,
                            truth_topic=args.truth_topic, storage=args.storage,
                            tolerance_s=args.tolerance, plots=not args.no_plots,
                            allow_incomplete=args.allow_incomplete, replace=args.force,
                            sensor=sensor, say=progress('replay', hold_s=PROGRESS_HOLD_S),
                            launch_start='init_mode' not in overrides, mag=mag)
    counts = {k: v for k, v in result['counts'].items() if v}
    print(f'auv-attitude replay: {args.bag} -> {result["bag"]}: {result["estimates"]} '
          f'estimates ({params.method}, init_mode {result["init_mode"]}); input {counts}')
    for text in result['unit_warnings']:
        print(f'warning: {args.imu_topic}: {text}', file=sys.stderr)
    for text in result['mag_unit_warnings']:
        print(f'warning: {graph.IMU_MAG.absolute()}: {text}', file=sys.stderr)
    if result['evaluation'] is not None:
        from auv_attitude.report import evaluation_report as report
        print(report.format_table([result['evaluation']]))
        print(f'report: {out / "report"}')
    else:
        print('no ground truth in the bag: no report')
    return 0


def _replay_live(args) -> int:
    from auv_attitude.apps.pipeline import bag_source, run_pipeline
    from auv_attitude.apps.runner import ProcessGroup
    from auv_attitude.ros.recording import is_simulated_launch, load_recording
    if args.with_graph:  # the arguments and the output first, then the bag, then processes
        est_path, _ = estimator_params(args.config_estimator)
        methods = parse_methods(args.methods)
        inputs = input_paths(args.bag, est_path)
        if args.out is not None:
            run_dir = check_output('--out', args.out, kind='folder', inputs=inputs)
        else:
            run_dir = run_path(args.runs_dir, None, prefix='replay-live', inputs=inputs)
    rec = load_recording(args.bag, imu_topic=args.imu_topic, truth_topic=args.truth_topic,
                         allow_incomplete=args.allow_incomplete)  # check before any process
    source = bag_source(bag=args.bag, real_time_factor=args.rate, imu_topic=args.imu_topic,
                        truth_topic=rec.truth_topic or '', allow_incomplete=args.allow_incomplete,
                        launch=is_simulated_launch(rec.info))
    if args.with_graph:
        run_dir.mkdir(parents=True)
        print(f'auv-attitude replay --live: {args.bag} -> {run_dir}', flush=True)
        return run_pipeline(run_dir, source, methods=methods, estimator_config=est_path,
                            storage=args.storage, plots=not args.no_plots,
                            timeout=args.timeout)
    argv = source.argv + ['-p', f'wait_for_subscribers:={args.wait_for_subscribers}',
                          '-r', f'{graph.IMU_RAW.name}:={args.topic}']
    log_dir = Path(tempfile.mkdtemp(prefix='auv-attitude-replay-'))
    print(f'auv-attitude replay --live: {args.bag}: {len(rec.imu)} samples on {args.topic} '
          f'at real_time_factor {args.rate:g} (log {log_dir}/bag_player.log)', flush=True)
    with ProcessGroup(log_dir) as group:
        group.start('bag_player', argv)
        rc = group.wait('bag_player', timeout=args.timeout)
    print(group.log_tail('bag_player', lines=3))
    return 1 if rc is None else rc


def add_parser(sub) -> None:
    """Add the ``replay`` subcommand to the subparsers ``sub``."""
    rp = sub.add_parser('replay', help='replay a bag offline through the estimator, or live',
                        description='Offline (default): run the estimator core over the bag '
                                    'and write OUT/bag (input plus estimates) and OUT/report. '
                                    "Live (--live): publish the bag's IMU stream and truth "
                                    'with /clock for a running graph, or with --with-graph '
                                    'start estimators, evaluator and recorder as `run` does.')
    rp.add_argument('bag', type=Path, help='rosbag2 bag (directory, .mcap or .db3)')
    rp.add_argument('--live', action='store_true',
                    help='publish into the ROS graph (default: offline)')
    rp.add_argument('--imu-topic', default=graph.IMU_RAW.absolute(),
                    help=f'IMU topic in the bag (default {graph.IMU_RAW.absolute()})')
    rp.add_argument('--truth-topic', default=graph.TRUTH_POSE.absolute(),
                    help="ground truth in the bag ('' : none; default "
                         f'{graph.TRUTH_POSE.absolute()})')
    rp.add_argument('--allow-incomplete', action='store_true',
                    help='accept a bag marked incomplete (a killed recording; default: '
                         'refused)')
    rp.add_argument('--out', type=Path,
                    help='output folder (default RUNS_DIR/replay-<date>-<time>)')
    rp.add_argument('--force', action='store_true',
                    help='replace an existing --out that holds an earlier replay output '
                         '(default: an existing --out is refused)')
    rp.add_argument('--runs-dir', type=Path, default=DEFAULT_RUNS_DIR,
                    help='folder of the output folder when --out is not given (default runs/)')
    add_storage(rp, 'of the output bag')
    rp.add_argument('--no-plots', action='store_true',
                    help='write no PNGs into the report (default: PNGs written)')
    add_config_estimator(rp)
    off = rp.add_argument_group('offline')
    off.add_argument('--method',
                     help="estimator method (default: the config's, weighted as shipped); a "
                          "bag of a simulated launch (it holds launch_sim's end marker) starts "
                          'at the launcher attitude unless -p init_mode=... says otherwise')
    off.add_argument('-p', '--param', action='append', default=[], metavar='NAME=VALUE',
                     help='override an estimator parameter (repeatable), e.g. '
                          '-p weighted_norm_threshold=0.05 or, as ROS writes it, '
                          '-p weighted_norm_threshold:=0.05 (default: none)')
    off.add_argument('--sensor-profile', type=Path, metavar='PROFILE',
                     help='a sensor profile (config/sensors/*.yaml, or one written by '
                          '`auv-attitude calibrate`): its sensor_* figures over the config, '
                          "under -p (default: the config's figures)")
    off.add_argument('--use-mag', action='store_true',
                     help=f"feed the bag's {graph.IMU_MAG.absolute()} to the estimator (the same "
                          "as -p use_mag:=true; default: the config's use_mag)")
    off.add_argument('--namespace',
                     help='publish the estimates under /NAMESPACE/ in the bag (default: no '
                          'namespace)')
    off.add_argument('--tolerance', type=NONNEGATIVE, default=0.0,
                     help='stamp-matching tolerance of the evaluation, s (default exact)')
    live = rp.add_argument_group('live')
    live.add_argument('--rate', type=NONNEGATIVE, default=1.0,
                      help='real-time factor: 1 = recorded pace (default), 0 = as fast as '
                           'possible')
    live.add_argument('--topic', default=graph.IMU_RAW.name,
                      help=f'publish the IMU stream here (default {graph.IMU_RAW.name})')
    live.add_argument('--wait-for-subscribers', type=integer(0, 100), default=0,
                      help='start when this many subscribers listen on --topic (default 0: '
                           'at once)')
    live.add_argument('--with-graph', action='store_true',
                      help='also run estimators, evaluator and recorder (as `run`; default: '
                           'the bag player only)')
    add_methods(live, 'with --with-graph: comma-separated estimators to run (default: '
                      f'{all_methods()})')
    add_timeout(rp)
    rp.set_defaults(func=cmd_replay)
