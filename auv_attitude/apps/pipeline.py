# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The whole graph in one command: a source, one estimator per method, the evaluator, the recorder.

Every node is a separate ROS process (:class:`auv_attitude.apps.runner.ProcessGroup`), started in
this order so nothing published is missed: ``bag_recorder`` (every topic of the run, types
given, so it subscribes at once), ``attitude_evaluator`` (scores ``/<method>/imu/data`` against
``/ground_truth/pose``, writes the report when the source's end marker has come and every stream
has drained, then exits), one ``attitude_estimator`` per method in the namespace ``/<method>``
(input remapped to ``/imu/data_raw``, reliable and deep so nothing is dropped; each subscribes to
its input only once the evaluator and the recorder are matched on its outputs).  Start-up is
decided by the graph, seen by a probe node (:class:`auv_attitude.ros.probe.GraphProbe`): once
it shows every subscription of the recorder and the evaluator and every estimator's outputs and
input subscription, the source (``launch_sim`` or ``bag_player``) starts; it waits for the
estimators and the recorder on the IMU, the evaluator and the recorder on the truth, and
publishes as fast as possible.  An endpoint that never appears ends the run with one line
naming the node and the topic.

When the evaluator has exited, the run waits until the probe has seen each estimator's
diagnostics once more (their final counters, which the recorder receives too), then the
recorder is stopped (it closes the bag, marked complete only if it received
everything the source announced) and the rest are shut down.  The run folder holds
``bag/`` (rosbag2, mcap by default), ``report/`` (report.json, report.md, PNGs), ``config/``
(the parameter files the nodes got), ``logs/`` (one log per process) and ``summary.txt``.

Any node exiting with an error, a time-out, or Ctrl-C stops every process (SIGINT, SIGTERM,
SIGKILL in turn) and returns non-zero, naming the node and the last lines of its log.  A
recorder that failed to write (a full disk, a file-size limit) does not void the evaluation: the
table is printed with the recorder's failure named under it, and the run returns 4.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import sys
import time

from auv_attitude.apps.runner import config_file, node_command, ProcessGroup
from auv_attitude.core.analysis.evaluation import PROBLEM_COUNTS
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.ros import graph
from auv_attitude.ros.node_params import LAUNCH_START
from auv_attitude.ros.probe import Endpoint, GraphProbe
import yaml

#: Seconds to wait for every node's endpoints in the graph before starting the source.
START_TIMEOUT = 60.0
#: Seconds to wait, after the evaluator's end, for each estimator's final diagnostics.
FINAL_DIAGNOSTICS_TIMEOUT = 10.0
#: Node names of the processes (their fully qualified names in the graph).
RECORDER_NODE = '/bag_recorder'
EVALUATOR_NODE = '/attitude_evaluator'


@dataclasses.dataclass(frozen=True)
class Source:
    """
    What feeds the graph.

    ``name``: process name (launch_sim or bag_player); ``argv``: its command without the
    IMU subscriber wait (added here); ``expected``: source topics the recorder checks against
    the end marker's count; ``wait_for``: the source's other start conditions (its relative
    topic names: the evaluator and the recorder on the truth, the recorder on the rest);
    ``launch``: it is a simulated launch, so the estimators start at the launcher attitude
    (``init_mode: launcher`` over their parameter file).
    """

    name: str
    argv: list
    expected: tuple
    wait_for: tuple
    launch: bool = False


def sim_source(*, config: Path, seed: int, real_time_factor: float,
               extra: dict | None = None, magnetometer: bool = False) -> Source:
    """
    Return the simulated launch as a source.

    :param config: launch_sim parameter file.
    :param seed: seed of the sensor-error draws.
    :param real_time_factor: 0 = as fast as possible.
    :param extra: more ``name: value`` parameter overrides.
    :param magnetometer: the launch has one (``mag.enabled``): it also waits for the
        recorder on ``imu/mag``.
    """
    argv = node_command('launch_sim') + ['--ros-args', '--params-file', str(config),
                                         '-p', f'seed:={seed}',
                                         '-p', f'real_time_factor:={real_time_factor}']
    for k, v in (extra or {}).items():
        argv += ['-p', f'{k}:={v}']
    return Source('launch_sim', argv, tuple(t.absolute() for t in graph.SIM_DATA),
                  (f'{graph.IMU_TRUE.name}=1', f'{graph.TRUTH_POSE.name}=2',
                   f'{graph.CLOCK.name}=1') + ((f'{graph.IMU_MAG.name}=1',) if magnetometer
                                               else ()), launch=True)


def bag_source(*, bag: Path, real_time_factor: float, imu_topic: str, truth_topic: str,
               allow_incomplete: bool = False, launch: bool = False) -> Source:
    """
    Return a recorded bag, played by ``bag_player``, as a source.

    :param bag: the bag.
    :param real_time_factor: 0 = as fast as possible.
    :param imu_topic: IMU topic in the bag.
    :param truth_topic: ground-truth topic in the bag ('' : none).
    :param allow_incomplete: play a bag marked incomplete.
    :param launch: the bag is a simulated launch
        (:func:`auv_attitude.ros.recording.is_simulated_launch`).
    """
    argv = node_command('bag_player') + [
        '--ros-args', '-p', f'bag:={Path(bag).resolve()}',
        '-p', f'real_time_factor:={real_time_factor}', '-p', f'imu_topic:={imu_topic}',
        '-p', f'truth_topic:={truth_topic}', '-p', f'allow_incomplete:={allow_incomplete}']
    expected = (graph.IMU_RAW.absolute(), graph.CLOCK.absolute()) + (
        (graph.TRUTH_POSE.absolute(),) if truth_topic else ())
    wait_for = ((f'{graph.TRUTH_POSE.name}=2',) if truth_topic else ()) + (
        f'{graph.CLOCK.name}=1',)
    return Source('bag_player', argv, expected, wait_for, launch=launch)


def _write_params(path: Path, params: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': params}}, sort_keys=False))
    return path


def _estimator_node(method: str) -> str:
    """Return the fully qualified name of the estimator node of ``method``."""
    return f'/{method}/attitude_estimator'


def _expected_endpoints(methods, recorded: list[str], evaluated: list[str]) -> dict:
    """
    Return what the graph must show before the source starts, per process.

    :param methods: the estimator methods.
    :param recorded: the fully qualified topics the recorder subscribes to at start.
    :param evaluated: the fully qualified topics the evaluator subscribes to.
    :return: {process name: [Endpoint]}.
    """
    out = {'bag_recorder': [Endpoint(RECORDER_NODE, t, 'subscription') for t in recorded],
           'attitude_evaluator': [Endpoint(EVALUATOR_NODE, t, 'subscription')
                                  for t in evaluated]}
    for m in methods:
        node = _estimator_node(m)
        # The estimator subscribes to its input only once its outputs are matched
        # (node.wait_for), so its input subscription appears last.
        out[f'estimator_{m}'] = [Endpoint(node, t.absolute(m), 'publisher')
                                 for t in graph.ESTIMATOR_OUTPUTS] + [
            Endpoint(node, graph.ESTIMATOR_INPUT.absolute(), 'subscription')]
    return out


def _wait_in_graph(group: ProcessGroup, probe: GraphProbe, expected: dict,
                   timeout: float) -> tuple[str, str] | None:
    """
    Wait until the graph shows every expected endpoint, or a process exits, or time runs out.

    :return: None when all are there, else (process name, why) of one that failed.
    """
    deadline = time.monotonic() + timeout
    while True:
        for name in expected:
            if group.procs[name].poll() is not None:
                return name, 'did not start'
        missing = {name: probe.missing(endpoints) for name, endpoints in expected.items()}
        missing = {name: m for name, m in missing.items() if m}
        if not missing:
            return None
        if time.monotonic() > deadline:
            name, endpoints = next(iter(missing.items()))
            more = sum(len(m) for m in missing.values()) - 1
            return name, (f'did not start: after {timeout:g} s the graph shows no '
                          f'{endpoints[0]}' + (f' (and {more} more endpoints missing)'
                                               if more else ''))
        probe.spin(0.05)


def _wait_final_diagnostics(probe: GraphProbe, methods, since: float,
                            timeout: float) -> str | None:
    """
    Wait until each estimator's diagnostics arrived after ``since`` (its final counters).

    :return: None, or the name of an estimator whose diagnostics never came.
    """
    deadline = time.monotonic() + timeout
    while True:
        late = [m for m in methods if probe.status_seen.get(_estimator_node(m), 0.0) <= since]
        if not late:
            return None
        if time.monotonic() > deadline:
            return late[0]
        probe.spin(0.05)


def _fail(group: ProcessGroup, name: str, why: str) -> int:
    code = group.procs[name].poll()
    print(f'auv-attitude: {name} {why}' + (f' (exit code {code})' if code is not None else '')
          + f'; last lines of {group.log_dir / (name + ".log")}:\n' + group.log_tail(name),
          file=sys.stderr)
    return 1


def run_pipeline(run_dir: Path, source: Source, *, methods=METHODS,
                 estimator_config: Path | None = None, storage: str = 'mcap',
                 plots: bool = True, timeout: float = 600.0) -> int:
    """
    Run the graph to the end of the source; leave the bag, the report and the logs.

    :param run_dir: the run folder (created by the caller, empty).
    :param source: what feeds the graph.
    :param methods: estimator methods, one process each.
    :param estimator_config: attitude_estimator parameter file (default: the shipped one).
    :param storage: 'mcap' or 'sqlite3'.
    :param plots: PNGs in the report.
    :param timeout: give up after this many seconds.
    :return: 0 on success, 1 when a node failed or the time ran out, 3 when the run completed
        but messages were lost, 4 when the evaluation completed (its table is printed) but the
        recorder failed (a write error such as a full disk: the bag holds what was written
        before it, marked incomplete).
    """
    from auv_attitude.report import evaluation_report as report
    run_dir = Path(run_dir)
    estimator_config = estimator_config or config_file('attitude_estimator.yaml')
    cfg = run_dir / 'config'
    recorded = list(graph.SIM_DATA) + [graph.IMU_MAG, graph.END_MARKER]
    recorded = [(t, '') for t in recorded] + [(t, m) for m in methods
                                              for t in graph.ESTIMATOR_OUTPUTS]
    recorded += [(graph.DIAGNOSTICS, '')] + [(graph.evaluation_rms(m), '') for m in methods]
    topics = [t.entry(ns) for t, ns in recorded]
    evaluated = [graph.ESTIMATE_IMU.absolute(m) for m in methods]
    rec_cfg = _write_params(cfg / 'bag_recorder.yaml', {
        'output': str(run_dir / 'bag'), 'storage': storage, 'topics': topics,
        'expected_from_marker': list(source.expected)})
    eval_cfg = _write_params(cfg / 'attitude_evaluator.yaml', {
        'estimate_topics': evaluated, 'names': list(methods),
        'estimate_type': 'imu', 'truth_topic': graph.TRUTH_POSE.absolute(),
        'finished_topic': graph.END_MARKER.absolute(), 'report_dir': str(run_dir / 'report'),
        'plots': plots, 'exit_after_report': True})
    est_cfg = _write_params(cfg / 'attitude_estimator_pipeline.yaml', {
        'node.reliability': 'reliable', 'node.depth': 100000,
        # launch_sim publishes as fast as possible on stamps from 0: the arrival rate and the
        # stamps' delay on the wall clock say nothing; the estimators would fight over one
        # /tf child frame (and tf2_msgs is not here, see graph.TF)
        'node.rate_tolerance': 0.0, 'node.max_stamp_delay': 0.0, 'publish_tf': False,
        # evaluator + recorder on imu/data, the recorder on the rest
        'node.wait_for': [f'{t.name}={2 if t == graph.ESTIMATE_IMU else 1}'
                          for t in graph.ESTIMATOR_OUTPUTS],
        # a simulated launch starts at the launcher attitude (the node's default is a robot's)
        **(LAUNCH_START if source.launch else {})})
    expected = _expected_endpoints(
        methods, [t.absolute(ns) for t, ns in recorded],
        evaluated + [graph.TRUTH_POSE.absolute(), graph.END_MARKER.absolute()])
    start = time.monotonic()
    with ProcessGroup(run_dir / 'logs') as group, GraphProbe() as probe:
        try:
            group.start('bag_recorder', node_command('bag_recorder') + [
                '--ros-args', '--params-file', str(rec_cfg)])
            group.start('attitude_evaluator', node_command('attitude_evaluator') + [
                '--ros-args', '--params-file', str(eval_cfg)])
            for m in methods:
                group.start(f'estimator_{m}', node_command('attitude_estimator') + [
                    '--ros-args', '-r', f'__ns:=/{m}',
                    '-r', f'{graph.ESTIMATOR_INPUT.name}:={graph.ESTIMATOR_INPUT.absolute()}',
                    # The magnetometer beside it (read with use_mag only).
                    '-r', f'{graph.IMU_MAG.name}:={graph.IMU_MAG.absolute()}',
                    '--params-file', str(estimator_config), '--params-file', str(est_cfg),
                    '-p', f'method:={m}'])
            bad = _wait_in_graph(group, probe, expected, START_TIMEOUT)
            if bad is not None:
                return _fail(group, *bad)
            # Every subscriber matched before the first sample: estimators and recorder on
            # the IMU, and source.wait_for on the other topics.
            group.start(source.name, source.argv + [
                '-p', f'wait_for_subscribers:={len(methods) + 1}',
                '-p', 'wait_for:=[' + ', '.join(f"'{w}'" for w in source.wait_for) + ']'])
            print(f'auv-attitude: {source.name}, {len(methods)} estimators '
                  f'({", ".join(methods)}), evaluator and recorder running; logs in '
                  f'{group.log_dir}', flush=True)
            while group.procs['attitude_evaluator'].poll() is None:
                failed = group.failed()
                if failed:
                    return _fail(group, failed[0][0], 'failed')
                if time.monotonic() - start > timeout:
                    return _fail(group, source.name, f'run timed out after {timeout:g} s')
                probe.spin(0.05)
            ended = time.monotonic()
            if group.procs['attitude_evaluator'].returncode != 0:
                return _fail(group, 'attitude_evaluator', 'failed')
            if group.wait(source.name, timeout=30.0) != 0:
                return _fail(group, source.name, 'failed')
            silent = _wait_final_diagnostics(probe, methods, ended, FINAL_DIAGNOSTICS_TIMEOUT)
            if silent is not None:
                return _fail(group, f'estimator_{silent}',
                             f'published no diagnostics (final counters) within '
                             f'{FINAL_DIAGNOSTICS_TIMEOUT:g} s after the evaluator ended')
            group.stop('bag_recorder')
            recorder = _recorder_failure(group)
        except KeyboardInterrupt:
            print('auv-attitude: interrupted; stopping every process', file=sys.stderr)
            raise
    return _summarise(run_dir, methods, source, report, recorder_failure=recorder)


def _recorder_failure(group: ProcessGroup) -> str:
    """Return '' when the recorder exited with 0, else one line: its code and its last word."""
    code = group.procs['bag_recorder'].returncode
    if code == 0:
        return ''
    lines = group.log_tail('bag_recorder', lines=40).splitlines()
    said = [line for line in lines if line.startswith('bag_recorder: FAILED')]
    last = said[-1] if said else (lines[-1] if lines else 'no output')
    return f'bag_recorder failed (exit code {code}): {last}'


def unrecorded_estimates(bag_counts: dict, report_counts: dict) -> list[str]:
    """
    Check an estimator's outputs in the bag against what the evaluator received of them.

    The recorder checks the source's topics against the end marker; it cannot know how many
    estimates to expect.  Each estimate is one ``/<stream>/imu/data`` and one
    ``/<stream>/attitude/weights`` message, and the evaluator counts the estimates it received.

    :param bag_counts: {topic: messages in the bag}.
    :param report_counts: the report's ``counts`` ({stream name: counts with ``received``}).
    :return: one line per topic holding fewer estimates than the evaluator received.
    """
    out = []
    for name, counts in report_counts.items():
        received = int(counts.get('received', 0))
        for topic in (graph.ESTIMATE_IMU.absolute(name),
                      graph.ESTIMATE_WEIGHTS.absolute(name)):
            recorded = bag_counts.get(topic, 0)
            if recorded < received:
                out.append(f'bag: {received - recorded} of the {received} estimates the '
                           f'evaluator received are missing on {topic}')
    return out


def _summarise(run_dir: Path, methods, source: Source, report, *,
               recorder_failure: str = '') -> int:
    """Print the table and the recording counts; write summary.txt; return the exit code."""
    from auv_attitude import bags
    rep = report.load_report(run_dir / 'report' / 'report.json')
    lines = [report.format_table(rep), '']
    lost = [recorder_failure] if recorder_failure else []
    bag = run_dir / 'bag'
    if not bag.exists() and bag.with_name('bag' + bags.PARTIAL_SUFFIX).is_dir():
        bag = bag.with_name('bag' + bags.PARTIAL_SUFFIX)
    try:
        info = bags.bag_info(bag, allow_incomplete=True)
    except bags.BagError as err:
        lines.append(f'bag {bag}: UNREADABLE ({err})')
        lost.append('the bag cannot be read')
        info = None
    if info is not None:
        lines.append(f'bag {info.path} ({info.storage}): '
                     f'{"complete" if info.complete else "INCOMPLETE"}; '
                     f'{sum(t.count for t in info.topics.values())} messages on '
                     f'{len(info.topics)} topics')
        if not info.complete:
            lost.append(f'bag marked incomplete: {info.custom.get("auv_attitude.reason", "")}')
        if not recorder_failure:  # else the bag ends at the failure, which says it all
            lost += unrecorded_estimates({t: i.count for t, i in info.topics.items()},
                                         rep.get('counts', {}))
    for name, counts in rep.get('counts', {}).items():
        if any(counts.get(k) for k in PROBLEM_COUNTS):
            lost.append(f'{name}: ' + ', '.join(f'{counts[k]} {k}' for k in PROBLEM_COUNTS
                                                if counts.get(k)))
    lines.append(f'report {run_dir / "report"}: ' + ', '.join(sorted(
        p.name for p in (run_dir / 'report').iterdir())))
    if lost:
        lines += ['WARNING: this run lost or could not match messages:'] + lost
    text = '\n'.join(lines)
    print(text, flush=True)
    try:
        (run_dir / 'summary.txt').write_text(text + '\n')
    except OSError as err:  # the disk that failed the recorder may fail this too
        print(f'auv-attitude: summary.txt not written ({err.strerror})', file=sys.stderr)
    return 4 if recorder_failure else 3 if lost else 0
