# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``auv-attitude`` command.

``auv-attitude run``        the main job: the simulated launch as a real ROS graph, with a summary
``auv-attitude replay``     a bag (yours, or one of bags/) through the estimator, offline or live
``auv-attitude plot``       PNGs of the paper's Figures 2-4 (truth, accelerometer, gyro)
``auv-attitude montecarlo`` N launches, all five estimators, the paper's Table 2 and Figs. 5-10
``auv-attitude bench``      time of the batched estimators and speed-up over a plain Python loop
``auv-attitude sweep``      IMU selection study: error against each sensor-error term, on Dask
``auv-attitude import``     a real IMU log (BROAD HDF5 or CSV) as a bag that replay reads
``auv-attitude realdata``   every method and public peers scored on real recordings, BROAD's way
``auv-attitude recover``    a killed recording copied into a finished bag (marked incomplete)

Exit codes: 0 done; 2 a usage error, a refused path or a bad input, reported in one line
before any work; 1 a failure while working; ``run`` also 3 (it completed but lost or could not
match messages) and 4 (the evaluation completed and its table is printed, but the recorder
failed: a full disk, a file-size limit); 130 Ctrl-C.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
from pathlib import Path
import sys
import tempfile
import time

from auv_attitude.apps.outputs import check_output, input_paths, OutputError
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.core.params import ConfigError, load_parameter_file, shown
from auv_attitude.ros import graph

DEFAULT_RUNS_DIR = Path('runs')
#: What an offline replay writes into --out (``--force`` replaces only a folder of these).
REPLAY_ENTRIES = ('bag', 'bag.partial', 'report')


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit code 2)."""

    def error(self, message: str):
        """Print ``<prog>: error: <message>`` and exit with 2."""
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def _integer(low: int, high: int | None = None):
    """Return an argparse type: an integer in [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{shown(text)} is not an integer') from None
        if value < low or (high is not None and value > high):
            limits = f'>= {low}' if high is None else f'in [{low}, {high}]'
            raise argparse.ArgumentTypeError(f'{value} is not {limits}')
        return value
    return parse


def _number(low: float, *, strict: bool):
    """Return an argparse type: a finite number > low (strict) or >= low."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{shown(text)} is not a number') from None
        if not math.isfinite(value) or (value <= low if strict else value < low):
            raise argparse.ArgumentTypeError(
                f'{shown(text)} is not a finite number {">" if strict else ">="} {low:g}')
        return value
    return parse


_POSITIVE = _integer(1)
_SEED = _integer(0)
_SECONDS = _number(0.0, strict=True)
_NONNEGATIVE = _number(0.0, strict=False)


def _available_memory() -> int | None:
    """Return the bytes this process can still allocate (MemAvailable, cgroup limit), or None."""
    found = []
    try:
        for line in Path('/proc/meminfo').read_text().splitlines():
            if line.startswith('MemAvailable:'):
                found.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    try:
        limit = Path('/sys/fs/cgroup/memory.max').read_text().strip()
        used = Path('/sys/fs/cgroup/memory.current').read_text().strip()
        if limit.isdigit() and used.isdigit():
            found.append(int(limit) - int(used))
    except OSError:
        pass
    return min(found) if found else None


def _gib(n: float) -> str:
    for unit, size in (('TiB', 2 ** 40), ('GiB', 2 ** 30), ('MiB', 2 ** 20)):
        if n >= size:
            return f'{n / size:.1f} {unit}'
    return f'{n / 2 ** 20:.2f} MiB'


def _check_memory(need: int, what: str) -> None:
    """Refuse a computation whose arrays would not fit in the memory available now."""
    have = _available_memory()
    if have is not None and need > have:
        raise OutputError(f'{what} needs about {_gib(need)} of memory for its arrays; this '
                          f'machine has {_gib(have)} available: use fewer runs')


def _stamp() -> str:
    return datetime.datetime.now().strftime('%Y%m%d-%H%M%S')


def _run_path(base: Path, name: str | None, *, prefix: str = 'run', inputs=(),
              option: str = '--runs-dir') -> Path:
    """Check a run folder ``base/name`` before any work (refused: one OutputError line)."""
    if name is not None and (not name or name in ('.', '..') or '/' in name):
        raise OutputError(f'--name {shown(name)}: expected a folder name (no /, not . or ..)')
    check_output(option, base, kind='folder', inputs=inputs, may_exist=True)
    path = base / (name or f'{prefix}-{_stamp()}')
    if os.path.lexists(path):
        raise OutputError(f'{path} exists; choose another --name')
    check_output(option, path, kind='folder', inputs=inputs)
    return path


def _launch_config(path: Path | None):
    from auv_attitude.apps.runner import config_file
    from auv_attitude.core.simulation.dataset import LaunchConfig
    path = path or config_file('launch_sim.yaml')
    return path, LaunchConfig.from_flat(load_parameter_file(path, 'launch_sim'))


def _methods(text: str) -> tuple:
    methods = tuple(m.strip() for m in text.split(',') if m.strip())
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods or len(set(methods)) != len(methods):
        raise ConfigError(f'--methods {shown(text)}: expected distinct names among '
                          f'{", ".join(METHODS)}')
    return methods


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
    LaunchConfig.from_flat(flat)  # validate everything before starting anything
    from_mapping(LaunchSimParams, {**flat, 'seed': args.seed}, strict=False)
    from_mapping(PacingParams, {**flat, 'real_time_factor': args.real_time_factor},
                 strict=False)
    est_path, _ = _estimator_params(args.config_estimator)
    methods = _methods(args.methods)
    run_dir = _run_path(args.runs_dir, args.name, inputs=input_paths(cfg_path, est_path))
    run_dir.mkdir(parents=True)
    print(f'auv-attitude run: {run_dir} (launch_sim seed {args.seed}, real_time_factor '
          f'{args.real_time_factor:g}; estimators {", ".join(methods)})', flush=True)
    source = sim_source(config=cfg_path, seed=args.seed,
                        real_time_factor=args.real_time_factor, extra=extra)
    return run_pipeline(run_dir, source, methods=methods, estimator_config=est_path,
                        storage=args.storage, plots=not args.no_plots, timeout=args.timeout)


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
    from auv_attitude.ros.node_params import estimator_file_params
    import yaml
    path = args.config_estimator or config_file('attitude_estimator.yaml')
    flat = load_parameter_file(path, 'attitude_estimator')
    for item in args.param:
        name, sep, value = item.partition('=')
        if not sep:
            raise ConfigError(f'-p {shown(item)}: expected name=value')
        flat[name.strip()] = yaml.safe_load(value)
    if args.method:
        flat['method'] = args.method
    params, frames = estimator_file_params(flat)
    guard = from_mapping(GuardParams, flat, prefix='input.')
    sensor = from_mapping(SensorRange, flat, prefix='imu.')
    inputs = input_paths(args.bag, path)
    if args.out is None:
        out = _run_path(args.runs_dir, None, prefix='replay', inputs=inputs)
    else:
        out = check_output('--out', args.out, kind='folder', inputs=inputs, force=args.force,
                           replaceable=REPLAY_ENTRIES)
    result = replay_offline(args.bag, out, params=params, guard=guard, frames=frames,
                            namespace=args.namespace or '', imu_topic=args.imu_topic,
                            truth_topic=args.truth_topic, storage=args.storage,
                            tolerance_s=args.tolerance, plots=not args.no_plots,
                            allow_incomplete=args.allow_incomplete, replace=args.force,
                            sensor=sensor)
    counts = {k: v for k, v in result['counts'].items() if v}
    print(f'auv-attitude replay: {args.bag} -> {result["bag"]}: {result["estimates"]} '
          f'estimates ({params.method}); input {counts}')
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
    from auv_attitude.ros.recording import load_recording
    if args.with_graph:  # the arguments and the output first, then the bag, then processes
        est_path, _ = _estimator_params(args.config_estimator)
        methods = _methods(args.methods)
        inputs = input_paths(args.bag, est_path)
        if args.out is not None:
            run_dir = check_output('--out', args.out, kind='folder', inputs=inputs)
        else:
            run_dir = _run_path(args.runs_dir, None, prefix='replay-live', inputs=inputs)
    rec = load_recording(args.bag, imu_topic=args.imu_topic, truth_topic=args.truth_topic,
                         allow_incomplete=args.allow_incomplete)  # check before any process
    source = bag_source(bag=args.bag, real_time_factor=args.rate, imu_topic=args.imu_topic,
                        truth_topic=rec.truth_topic or '', allow_incomplete=args.allow_incomplete)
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


def cmd_plot(args) -> int:
    """Write the paper's Figures 2-4 as PNGs."""
    import numpy as np

    from auv_attitude.core.analysis import montecarlo
    from auv_attitude.core.simulation.dataset import make_launch_data
    from auv_attitude.report import plots
    cfg_path, config = _launch_config(args.config)
    out = _figure_folder('--out', Path(args.out), inputs=input_paths(cfg_path),
                         force=args.force)
    samples = _samples(config, args.rate_hz)
    _check_memory(montecarlo.memory_estimate(args.runs, samples, methods=()),
                  f'plot --runs {args.runs} ({samples} samples per run)')
    t0 = time.monotonic()
    data = make_launch_data(config, rate_hz=args.rate_hz, runs=args.runs, seed=args.seed)
    written = [
        plots.figure_euler(data.t, data.euler[0], out / 'fig2_euler_true.png'),
        plots.figure_accel(data.t, data.f_true[0], data.f_meas, out / 'fig3_accel.png'),
        plots.figure_gyro(data.t, data.omega_true[0], data.omega_meas, out / 'fig4_gyro.png'),
    ]
    roll = np.degrees(data.euler[0, :, 0])
    print(f'auv-attitude plot: {args.runs} runs, seed {args.seed}, {time.monotonic() - t0:.1f} s; '
          f'peak |roll| {np.abs(roll).max():.1f} deg at t = {data.t[np.abs(roll).argmax()]:.2f} s')
    for path in written:
        print(f'  wrote {path}')
    return 0


def _distinct_outputs(outputs: dict) -> None:
    """Refuse two output options that name the same path, or one inside the other."""
    given = [(k, Path(os.path.realpath(v)), v) for k, v in outputs.items() if v is not None]
    for i, (a, pa, va) in enumerate(given):
        for b, pb, vb in given[i + 1:]:
            if pa == pb or pa in pb.parents or pb in pa.parents:
                raise OutputError(f'{a} {va} and {b} {vb} overlap (the same path, or one '
                                  'inside the other); give them separate paths')


def _figure_folder(option: str, path: Path, *, inputs, force: bool) -> Path:
    """Check a folder of figures: new, empty, or (with --force) one whose PNGs are replaced."""
    try:
        empty = path.is_dir() and not any(path.iterdir())
    except OSError:
        empty = False
    return check_output(option, path, kind='folder', inputs=inputs, force=force,
                        may_exist=path.is_dir() and (empty or force))


def _samples(config, rate_hz: float) -> int:
    """Check the IMU rate against the launch (ConfigError) and return the samples per run."""
    from auv_attitude.core.simulation import vehicle
    return vehicle.sample_count(config.scenario, rate_hz)


def _estimator_params(path: Path | None):
    from auv_attitude.apps.runner import config_file
    from auv_attitude.ros.node_params import estimator_file_params
    path = path or config_file('attitude_estimator.yaml')
    return path, estimator_file_params(load_parameter_file(path, 'attitude_estimator'))[0]


def _with_duration(config, duration: float | None):
    import dataclasses
    if duration is None:
        return config
    return dataclasses.replace(config, scenario=dataclasses.replace(config.scenario,
                                                                    duration=duration))


def _progress(prefix: str):
    start = time.monotonic()

    def say(text: str) -> None:
        print(f'[{prefix} {time.monotonic() - start:6.1f} s] {text}', file=sys.stderr, flush=True)
    return say


def cmd_montecarlo(args) -> int:
    """Run N launches and all estimators; print Table 2; write json, plots, npz."""
    from auv_attitude.core.analysis import montecarlo
    from auv_attitude.core.files import write_json
    from auv_attitude.report import montecarlo_report
    sim_path, config = _launch_config(args.config_sim)
    est_path, params = _estimator_params(args.config_estimator)
    config = _with_duration(config, args.duration)
    inputs = input_paths(sim_path, est_path)
    _distinct_outputs({'--json': args.json, '--export': args.export, '--plots': args.plots})
    for option in ('--json', '--export'):
        if getattr(args, option[2:]) is not None:
            check_output(option, getattr(args, option[2:]), kind='file', inputs=inputs,
                         force=args.force)
    if args.plots is not None:
        _figure_folder('--plots', args.plots, inputs=inputs, force=args.force)
    samples = _samples(config, args.rate_hz)
    readings = 2 if args.noise_reading == 'both' else 1
    if args.budget_runs is not None and not args.budget:
        raise OutputError('--budget-runs is given without --budget; add --budget or drop it')
    budget_runs = (args.runs if args.budget_runs is None else args.budget_runs) if args.budget \
        else 0
    _check_memory(montecarlo.memory_estimate(args.runs, samples, readings=readings,
                                             budget_runs=budget_runs),
                  f'montecarlo --runs {args.runs} ({samples} samples per run, '
                  f'{len(montecarlo.DEFAULT_METHODS)} estimators, {readings} noise '
                  f'reading{"s" if readings > 1 else ""})')
    say = _progress('montecarlo')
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
            disperse=args.disperse, progress=say)
        print(montecarlo_report.format_table(results[reading]), flush=True)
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
                if k in ('noise_reading', 'rms_deg', 'rms_at_end_deg', 'tables',
                         'invalid_samples', 'error_budget')}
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


def cmd_bench(args) -> int:
    """Time the Monte Carlo end to end, each estimator on one thread and all, beside vqf."""
    from auv_attitude.core.analysis import montecarlo
    from auv_attitude.core.files import write_json
    from auv_attitude.report import montecarlo_report
    sim_path, config = _launch_config(args.config_sim)
    est_path, params = _estimator_params(args.config_estimator)
    config = _with_duration(config, args.duration)
    if args.json is not None:
        check_output('--json', args.json, kind='file', inputs=input_paths(sim_path, est_path),
                     force=args.force)
    samples = _samples(config, args.rate_hz)
    # The Monte Carlo of the five methods is held while each is run again on one thread.
    _check_memory(montecarlo.memory_estimate(args.runs, samples,
                                             methods=montecarlo.DEFAULT_METHODS[:6]),
                  f'bench --runs {args.runs} ({samples} samples per run)')
    bench = montecarlo.benchmark(config, params, runs=args.runs, seed=args.seed,
                                 rate_hz=args.rate_hz, ref_runs=args.ref_runs,
                                 progress=_progress('bench'))
    print(montecarlo_report.format_benchmark(bench), flush=True)
    if args.json is not None:
        write_json(args.json, bench, parents=True)
    return 0


def _check_bag_out(out: Path, inputs) -> None:
    """Refuse a bag ``--out`` that is or holds an input, or whose ``.partial`` exists."""
    from auv_attitude import bags
    check_output('--out', out, kind='folder', inputs=inputs)
    partial = out.with_name(out.name + bags.PARTIAL_SUFFIX)
    if os.path.lexists(partial):
        raise OutputError(f'--out {out}: {partial} exists (an unfinished bag of that name); '
                          'choose another --out')


def cmd_import(args) -> int:
    """Turn a BROAD HDF5 file or a CSV into a rosbag2 bag with IMU, truth and movement."""
    from auv_attitude.apps import imu_log
    _check_bag_out(args.out, input_paths(args.file))
    try:
        log = imu_log.read_log(args.file)
        if args.start is not None or args.end is not None:
            log = log.window(args.start, args.end)
        res = imu_log.write_bag(log, args.out, storage=args.storage,
                                gyro_stddev=args.gyro_stddev, accel_stddev=args.accel_stddev)
    except imu_log.LogError as err:
        print(f'auv-attitude import: {err}', file=sys.stderr)
        return 2
    print(f'auv-attitude import: {args.file} -> {res["bag"]}: {res["imu"]} IMU samples, '
          f'{res["poses"]} truth poses, {res["movement_changes"]} movement changes')
    if res['truth_skipped']:
        print(f'  {res["truth_skipped"]} samples have no truth (NaN, e.g. markers lost): '
              'no pose written for them')
    return 0


def cmd_recover(args) -> int:
    """Copy an incomplete recording (a killed recorder's .partial) into a finished bag."""
    from auv_attitude import bags
    _check_bag_out(args.out, input_paths(args.bag))
    try:
        info = bags.recover_bag(args.bag, args.out, storage=args.storage)
    except bags.BagError as err:
        print(f'auv-attitude recover: {err}', file=sys.stderr)
        return 2
    print(f'auv-attitude recover: {args.bag} -> {info.path}: {info.message_count} messages on '
          f'{len(info.topics)} topics, a finished rosbag2 bag marked incomplete: '
          f'{bags.clip(info.custom.get(bags.KEY_REASON, ""))}')
    return 0


def cmd_realdata(args) -> int:
    """Score every method and the installed peers on real recordings; table, JSON, charts."""
    from auv_attitude.apps import imu_log, realdata
    import shlex
    import yaml
    check_output('--out', args.out, kind='folder',
                 inputs=input_paths(*args.trials, args.config_estimator))
    overrides = {}
    for item in args.param:
        name, sep, value = item.partition('=')
        if not sep:
            raise ConfigError(f'-p {shown(item)}: expected name=value')
        overrides[name.strip()] = yaml.safe_load(value)
    missing = realdata.missing_peers() if not args.no_peers else []
    if missing:
        print(f'auv-attitude realdata: peers not installed, skipped: {", ".join(missing)} '
              '(pip install them to compare)', file=sys.stderr)
    say = _progress('realdata')
    results = []
    try:
        for path in args.trials:
            results.append(realdata.score_recording(
                path, methods=_methods(args.methods), overrides=overrides,
                config=args.config_estimator, peers=not args.no_peers, progress=say))
    except (imu_log.LogError, ValueError) as err:
        print(f'auv-attitude realdata: {err}', file=sys.stderr)
        return 2
    words = ['realdata', *map(str, args.trials), '--out', str(args.out)]
    words += [] if args.methods == ','.join(METHODS) else ['--methods', args.methods]
    words += [w for item in args.param for w in ('-p', item)]
    words += ['--no-peers'] * args.no_peers + ['--no-plots'] * args.no_plots
    command = 'auv-attitude ' + ' '.join(shlex.quote(w) for w in words)
    written = realdata.write_outputs(results, args.out, command=command, missing=missing,
                                     plots=not args.no_plots)
    print(realdata.format_markdown(results, missing=missing), flush=True)
    for path in written:
        say(f'wrote {path}')
    return 0


def cmd_sweep(args) -> int:
    """Run a sweep of sensor-error scalings and estimator parameters; tables, crossings, plots."""
    from auv_attitude.apps import sweep_runner
    from auv_attitude.core.analysis import montecarlo, sweep
    import shlex
    sim_path, _ = _launch_config(args.config_sim)
    flat = load_parameter_file(sim_path, 'launch_sim')
    est_path, params = _estimator_params(args.config_estimator)
    given = sweep_runner.load_sweep_file(args.sweep) if args.sweep is not None else {}
    axes = dict(given.get('axes', {}))
    for item in args.axis:
        name, text = sweep.parse_assignment(item)
        axes[name] = sweep.axis_values(name, text)
    cells = list(given.get('cells', [])) + [sweep_runner.parse_cell(c) for c in args.cell]
    spec = sweep_runner.SweepSpec(axes=axes, cells=cells,
                                  design=args.design or given.get('design')
                                  or ('cells' if cells else 'grid'))
    for key in ('runs', 'seed', 'rate_hz', 'duration', 'threshold', 'disperse'):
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
    tasks, base = sweep_runner.make_tasks(spec, flat, params)
    samples = _samples(tasks[0].config, spec.rate_hz)
    per_cell = montecarlo.memory_estimate(spec.runs, samples, methods=spec.methods)
    _check_memory(per_cell * (max(workers, 1) if args.scheduler is None else 1),
                  f'sweep --runs {spec.runs} ({samples} samples per run, '
                  f'{len(spec.methods)} methods, {max(workers, 1)} cell(s) at once)')
    say = _progress('sweep')
    say(f'{args.out}{" (an earlier sweep: its cells are reused)" if reused else ""}: '
        f'{len(tasks)} cells, design {spec.design}, axes {", ".join(tasks[0].cell)}')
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
    words += ['--disperse'] * bool(args.disperse) + ['--no-plots'] * args.no_plots
    written = sweep_runner.write_outputs(
        args.out, spec, tasks, base, result, command='auv-attitude ' + shlex.join(words),
        config_files={'launch_sim': str(sim_path), 'attitude_estimator': str(est_path)},
        plots=not args.no_plots)
    for metric in ('tilt_rms', 'max_roll_pitch_rms'):
        print(sweep_runner.format_crossings(written['crossings'], metric), flush=True)
    say(f'done: {result["computed"]} cells computed, {result["cached"]} cached, in '
        f'{result["wall_s"]:.1f} s ({result["scheduler"]}); tables in {args.out}')
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the command."""
    parser = _Parser(prog='auv-attitude', description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    from auv_attitude import __version__
    parser.add_argument('--version', action='version', version=f'auv-attitude {__version__}')
    sub = parser.add_subparsers(dest='command', required=True,
                                help='the subcommand to run (required)')

    run = sub.add_parser('run', help='the main job: the whole graph on a simulated launch',
                         description='Run launch_sim, one attitude_estimator per method, the '
                                     'attitude_evaluator and the bag_recorder as ROS processes; '
                                     "print the RMS table in the shape of the paper's Table 2; "
                                     'leave the bag, the report and the logs in a run folder.')
    run.add_argument('--config', type=Path,
                     help='launch_sim parameter file (default: the shipped '
                          'config/launch_sim.yaml)')
    run.add_argument('--config-estimator', type=Path,
                     help='attitude_estimator parameter file (default: the shipped '
                          'config/attitude_estimator.yaml)')
    run.add_argument('--methods', default=','.join(METHODS),
                     help='comma-separated estimators, one process each (default: all five)')
    run.add_argument('--seed', type=_SEED, default=0,
                     help='seed of the sensor-error draws (default 0)')
    run.add_argument('--duration', type=float,
                     help='simulated time, s (default: scenario.duration of the config, '
                          '20 s)')
    run.add_argument('--real-time-factor', type=_NONNEGATIVE, default=0.0,
                     help='0 = as fast as possible (default), 1 = real time')
    run.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                     help='rosbag2 storage of the recording (default mcap)')
    run.add_argument('--no-plots', action='store_true',
                     help='write no PNGs into the report (default: PNGs written)')
    run.add_argument('--runs-dir', type=Path, default=DEFAULT_RUNS_DIR,
                     help='folder for run folders (default runs/)')
    run.add_argument('--name', help='name of the run folder (default run-<date>-<time>)')
    run.add_argument('--timeout', type=_SECONDS, default=600.0,
                     help='give up after this many s (default 600)')
    run.set_defaults(func=cmd_run)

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
    rp.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                    help='rosbag2 storage of the output bag (default mcap)')
    rp.add_argument('--no-plots', action='store_true',
                    help='write no PNGs into the report (default: PNGs written)')
    rp.add_argument('--config-estimator', type=Path,
                    help='attitude_estimator parameter file (default: the shipped '
                         'config/attitude_estimator.yaml)')
    off = rp.add_argument_group('offline')
    off.add_argument('--method',
                     help="estimator method (default: the config's, weighted as shipped)")
    off.add_argument('-p', '--param', action='append', default=[], metavar='NAME=VALUE',
                     help='override an estimator parameter (repeatable), e.g. '
                          '-p weighted_norm_threshold=0.05 (default: none)')
    off.add_argument('--namespace',
                     help='publish the estimates under /NAMESPACE/ in the bag (default: no '
                          'namespace)')
    off.add_argument('--tolerance', type=_NONNEGATIVE, default=0.0,
                     help='stamp-matching tolerance of the evaluation, s (default exact)')
    live = rp.add_argument_group('live')
    live.add_argument('--rate', type=_NONNEGATIVE, default=1.0,
                      help='real-time factor: 1 = recorded pace (default), 0 = as fast as '
                           'possible')
    live.add_argument('--topic', default=graph.IMU_RAW.name,
                      help=f'publish the IMU stream here (default {graph.IMU_RAW.name})')
    live.add_argument('--wait-for-subscribers', type=_integer(0, 100), default=0,
                      help='start when this many subscribers listen on --topic (default 0: '
                           'at once)')
    live.add_argument('--with-graph', action='store_true',
                      help='also run estimators, evaluator and recorder (as `run`; default: '
                           'the bag player only)')
    live.add_argument('--methods', default=','.join(METHODS),
                      help='with --with-graph: comma-separated estimators to run (default: '
                           'all five)')
    rp.add_argument('--timeout', type=_SECONDS, default=600.0,
                    help='give up after this many s (default 600)')
    rp.set_defaults(func=cmd_replay)

    plot = sub.add_parser('plot', help="PNGs of the paper's Figures 2-4")
    plot.add_argument('--out', default='runs/plots', help='output folder (default runs/plots)')
    plot.add_argument('--force', action='store_true',
                      help='write into an existing, non-empty --out (its figures replaced; '
                           'default: refused)')
    plot.add_argument('--runs', type=_POSITIVE, default=10,
                      help='runs with sensor errors drawn (default 10)')
    plot.add_argument('--seed', type=_SEED, default=0,
                      help='seed of the sensor-error draws (default 0)')
    plot.add_argument('--rate-hz', type=_SECONDS, default=100.0,
                      help='IMU rate, Hz (default 100)')
    plot.add_argument('--config', type=Path,
                      help='launch_sim parameter file (default: the shipped '
                           'config/launch_sim.yaml)')
    plot.set_defaults(func=cmd_plot)

    mc = sub.add_parser('montecarlo', help="N launches, all estimators, the paper's Table 2",
                        description='Run N simulated launches (sensor errors drawn per run) and '
                                    'all five estimators on the same draws; print a table '
                                    "shaped like the paper's Table 2 with its numbers beside "
                                    'ours. Progress goes to stderr, the table to stdout.')
    mc.add_argument('--runs', type=_POSITIVE, default=500, help='number of runs (default 500)')
    mc.add_argument('--seed', type=_SEED, default=1, help='seed of all draws (default 1)')
    mc.add_argument('--rate-hz', type=_SECONDS, default=100.0,
                    help='IMU rate, Hz (default 100)')
    mc.add_argument('--duration', type=float,
                    help='simulated time, s (default: scenario.duration of the config, 20 s)')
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
    mc.add_argument('--budget-runs', type=_POSITIVE,
                    help='with --budget: runs per budget case (default --runs)')
    mc.add_argument('--noise-reading', choices=('both', 'per_sample', 'per_run', 'config'),
                    default='both',
                    help="how Table 1's random noise is read, for both sensors: per_sample "
                         '(white), per_run (one constant offset per run), both (default: '
                         'the Monte Carlo under each, Table 2 side by side; --plots DIR gets '
                         'DIR/per_sample and DIR/per_run; --json and --export the one the '
                         "config's gyro uses at the top level), config (as imu.*_noise_reading "
                         'in the launch_sim file say)')
    mc.add_argument('--config-sim', type=Path,
                    help='launch_sim parameter file (default: the shipped one)')
    mc.add_argument('--config-estimator', type=Path,
                    help='attitude_estimator parameter file (default: the shipped one)')
    mc.set_defaults(func=cmd_montecarlo)

    bench = sub.add_parser('bench', help='time the estimators; speed-up over a Python loop')
    bench.add_argument('--runs', type=_POSITIVE, default=500,
                       help='runs of the batched estimators (default 500)')
    bench.add_argument('--ref-runs', type=_POSITIVE, default=5,
                       help='runs of the plain-loop reference, scaled per sample (default 5)')
    bench.add_argument('--seed', type=_SEED, default=0,
                       help='seed of all draws (default 0)')
    bench.add_argument('--rate-hz', type=_SECONDS, default=100.0,
                       help='IMU rate, Hz (default 100)')
    bench.add_argument('--duration', type=float,
                       help='simulated time, s (default: scenario.duration of the config, '
                            '20 s)')
    bench.add_argument('--json', type=Path,
                       help='also write the numbers as JSON here (default: none)')
    bench.add_argument('--force', action='store_true',
                       help='overwrite an existing --json (default: refused)')
    bench.add_argument('--config-sim', type=Path,
                       help='launch_sim parameter file (default: the shipped '
                            'config/launch_sim.yaml)')
    bench.add_argument('--config-estimator', type=Path,
                       help='attitude_estimator parameter file (default: the shipped '
                            'config/attitude_estimator.yaml)')
    bench.set_defaults(func=cmd_bench)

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
    sw.add_argument('--runs', type=_POSITIVE, help='runs per cell (default 500)')
    sw.add_argument('--seed', type=_SEED, help='seed of every cell (default 1)')
    sw.add_argument('--rate-hz', type=_SECONDS, help='IMU rate, Hz (default 100)')
    sw.add_argument('--duration', type=_SECONDS,
                    help='simulated time, s (default: scenario.duration of the config, 20 s)')
    sw.add_argument('--disperse', action='store_const', const=True,
                    help='also draw launch dispersions per run (scenario.sigma_*; default: '
                         "one nominal launch, or the sweep file's disperse)")
    sw.add_argument('--methods', help='comma-separated methods (default the five; '
                                      'weighted_eq8 may be added)')
    sw.add_argument('--threshold', type=_SECONDS,
                    help='error, deg, whose crossing is reported and plotted (default 1)')
    sw.add_argument('--workers', type=_integer(0, 256),
                    help='worker processes of the local Dask cluster, one thread each '
                         '(default: the CPUs this process may use); 0 = in this process, '
                         'no Dask')
    sw.add_argument('--scheduler', metavar='ADDRESS',
                    help='address of a running Dask scheduler (e.g. tcp://host:8786) to use '
                         'instead of a local cluster (default: none, a local cluster)')
    sw.add_argument('--no-plots', action='store_true',
                    help='write no PNGs into OUT/plots (default: PNGs written)')
    sw.add_argument('--config-sim', type=Path,
                    help='launch_sim parameter file (default: the shipped one)')
    sw.add_argument('--config-estimator', type=Path,
                    help='attitude_estimator parameter file (default: the shipped one)')
    sw.set_defaults(func=cmd_sweep)

    imp = sub.add_parser('import', help='a real IMU log (BROAD HDF5 or CSV) as a bag',
                         description='Write FILE as a rosbag2 bag that replay reads: '
                                     f'{graph.IMU_RAW.absolute()} (sensor_msgs/Imu), and when '
                                     f'the file has them {graph.TRUTH_POSE.absolute()} '
                                     '(PoseStamped, one per sample with finite truth) and '
                                     f'{graph.TRUTH_MOVEMENT.absolute()} (std_msgs/Header per '
                                     'change of the movement mask). CSV header: time, gyro_x..z '
                                     '(rad/s), accel_x..z (m/s^2), optional q_w..q_z (body -> '
                                     'ENU), pos_x..z (m), movement (0/1); see '
                                     'auv_attitude/apps/imu_log.py.')
    imp.add_argument('file', type=Path,
                     help='BROAD trial (.hdf5/.h5) or CSV (.csv) to read (required)')
    imp.add_argument('--out', type=Path, required=True,
                     help='bag directory to create (required; must not exist)')
    imp.add_argument('--start', type=float,
                     help='keep samples from this time, s (an excerpt; default: from the '
                          'first sample)')
    imp.add_argument('--end', type=float,
                     help='keep samples before this time, s (default: to the last sample)')
    imp.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                     help='rosbag2 storage of the bag (default mcap)')
    imp.add_argument('--gyro-stddev', type=_NONNEGATIVE, default=0.0,
                     help='per-sample gyro noise, rad/s, for the covariance (default 0: '
                          'unknown)')
    imp.add_argument('--accel-stddev', type=_NONNEGATIVE, default=0.0,
                     help='per-sample accelerometer noise, m/s^2, for the covariance '
                          '(default 0: unknown)')
    imp.set_defaults(func=cmd_import)

    rc = sub.add_parser('recover', help='a killed or incomplete recording as a finished bag',
                        description='Copy every message an incomplete recording holds (a killed '
                                    "recorder's <name>.partial, or a bag marked incomplete) "
                                    'into a new bag that rosbags, the mcap readers and ros2 bag '
                                    'open; it is marked incomplete and says what was recovered. '
                                    'The recording itself is not changed.')
    rc.add_argument('bag', type=Path,
                    help='the recording (a .partial directory or a bag; required)')
    rc.add_argument('--out', type=Path, required=True,
                    help='bag directory to create (required; must not exist)')
    rc.add_argument('--storage', choices=('mcap', 'sqlite3'),
                    help="storage of the new bag (default: the recording's)")
    rc.set_defaults(func=cmd_recover)

    rd = sub.add_parser('realdata', help="score every method on real recordings, BROAD's way",
                        description='Run every method through the replay path (init_mode '
                                    'accel_window, and the launcher attitude set to the true '
                                    'first attitude) and the installed public filters (vqf, '
                                    'ahrs, imufusion) on each recording; score the inclination '
                                    'RMSE over the movement samples (heading RMSE beside it); '
                                    'write OUT/results.md, OUT/results.json and a bar chart '
                                    'per trial.')
    rd.add_argument('trials', type=Path, nargs='+',
                    help='BROAD HDF5 files, CSVs or bags made by import (one or more, '
                         'required)')
    rd.add_argument('--out', type=Path, required=True,
                    help='output folder (required; must not exist)')
    rd.add_argument('--methods', default=','.join(METHODS),
                    help='comma-separated package methods (default: all)')
    rd.add_argument('-p', '--param', action='append', default=[], metavar='NAME=VALUE',
                    help='override an estimator parameter for every method (repeatable; '
                         'default: none)')
    rd.add_argument('--config-estimator', type=Path,
                    help='attitude_estimator parameter file (default: the shipped '
                         'config/attitude_estimator.yaml)')
    rd.add_argument('--no-peers', action='store_true',
                    help="only the package's methods (default: also the installed peers)")
    rd.add_argument('--no-plots', action='store_true',
                    help='write no bar charts (default: one per trial)')
    rd.set_defaults(func=cmd_realdata)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``auv-attitude``."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except OutputError as err:
        print(f'auv-attitude {args.command}: error: {err}', file=sys.stderr)
        return 2
    except ConfigError as err:
        print(f'auv-attitude: invalid configuration: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('auv-attitude: interrupted; all processes stopped', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
