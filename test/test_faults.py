# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Faults with the real processes: an estimator killed mid-run and restarted.

launch_sim (real time), an attitude_estimator and the attitude_evaluator run as separate
processes; the estimator is stopped during the roll (at a simulated time read from the truth
stamps) and started again with ``init_mode:=accel_window`` (a node restarted mid-run cannot
assume the tube attitude).  Every start is decided by the graph (the estimator's input
subscription), not by log text.  The evaluator must report the gap, and the restarted estimator
must re-initialise from its rest detector's stable window and converge once the vehicle is
steady.  The other faults are covered where they belong: the recorder killed (test_bags.py,
test_bag_recorder_node.py), a pipeline node dying and Ctrl-C (test_pipeline.py).
"""

import json
import time

from auv_attitude.apps import pipeline
from auv_attitude.apps.runner import config_file, node_command, ProcessGroup
from auv_attitude.ros.probe import Endpoint, GraphProbe
from geometry_msgs.msg import PoseStamped
import pytest
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.pipeline]

ESTIMATOR_NODE = '/w/attitude_estimator'
ESTIMATOR_INPUT = '/imu/data_raw'
DURATION_S = 16.0  # simulated launch, s, at real time: the restarted estimator's start-up
#                   (seconds: the compiled kernel loads) leaves a steady phase to judge it
RATE_HZ = 100.0  # launch_sim.yaml imu.rate_hz
KILL_AT_S = 2.5  # simulated time of the kill: the vehicle is rolling
START_TIMEOUT_S = 120.0  # launch_sim computes the launch first: seconds on a loaded machine


def _estimator(ns: str, *extra: str) -> list:
    return node_command('attitude_estimator') + [
        '--ros-args', '-r', f'__ns:=/{ns}', '-r', 'imu/data_raw:=/imu/data_raw',
        '--params-file', str(config_file('attitude_estimator.yaml')),
        '-p', 'method:=weighted', '-p', 'node.reliability:=reliable', '-p', 'node.depth:=10000',
        '-p', "node.wait_for:=['imu/data=1']",
        '-p', 'init_mode:=launcher', *extra]  # fed a launch; the restarted one: accel_window


def _input_subscriptions(probe: GraphProbe) -> set:
    """Return the endpoint ids of the estimator's input subscriptions in the graph now."""
    return {tuple(i.endpoint_gid)
            for i in probe.node.get_subscriptions_info_by_topic(ESTIMATOR_INPUT)
            if f'{i.node_namespace.rstrip("/")}/{i.node_name}' == ESTIMATOR_NODE}


def test_estimator_killed_and_restarted_reinitialises_and_the_gap_is_reported(tmp_path):
    """Check the gap in the report and the convergence after a restart mid-run."""
    report_dir = tmp_path / 'report'
    eval_cfg = tmp_path / 'evaluator.yaml'
    eval_cfg.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'estimate_topics': ['/w/imu/data'], 'names': ['w'], 'truth_topic': '/ground_truth/pose',
        'finished_topic': '/launch_sim/finished', 'report_dir': str(report_dir),
        'plots': False, 'exit_after_report': True, 'drain_timeout': 3.0}}}))
    truth = []
    with ProcessGroup(tmp_path / 'logs') as group, GraphProbe() as probe:
        probe.node.create_subscription(
            PoseStamped, '/ground_truth/pose',
            lambda m: truth.append(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), 1000)
        group.start('evaluator', node_command('attitude_evaluator') + [
            '--ros-args', '--params-file', str(eval_cfg)])
        group.start('estimator', _estimator('w'))
        # Started when the graph shows its input subscription (made once the evaluator
        # listens to its output), not when its log says so.
        bad = pipeline._wait_in_graph(group, probe, {'estimator': [
            Endpoint(ESTIMATOR_NODE, ESTIMATOR_INPUT, 'subscription')]}, START_TIMEOUT_S)
        assert bad is None, (bad, group.log_tail('estimator'))
        first = _input_subscriptions(probe)
        group.start('launch_sim', node_command('launch_sim') + [
            '--ros-args', '--params-file', str(config_file('launch_sim.yaml')),
            '-p', 'real_time_factor:=1.0', '-p', f'scenario.duration:={DURATION_S}',
            '-p', 'wait_for_subscribers:=1', '-p', "wait_for:=['ground_truth/pose=2']"])
        # Kill during the roll, on the launch's own clock (the truth stamps), not after a sleep.
        deadline = time.monotonic() + START_TIMEOUT_S
        while not truth or truth[-1] - truth[0] < KILL_AT_S:
            assert time.monotonic() < deadline and group.procs['launch_sim'].poll() is None, \
                group.log_tail('launch_sim')
            probe.spin(0.01)
        group.stop('estimator', grace=0.0)  # SIGINT is not waited for: SIGTERM, then SIGKILL
        assert group.procs['estimator'].poll() is not None
        group.start('estimator_restarted', _estimator('w', '-p', 'init_mode:=accel_window'))
        # The restarted estimator (seconds of start-up: the compiled kernel loads) is up when
        # the graph shows a new input subscription of it, and that must be during the launch.
        deadline = time.monotonic() + START_TIMEOUT_S
        while not _input_subscriptions(probe) - first:
            assert group.procs['estimator_restarted'].poll() is None, \
                group.log_tail('estimator_restarted')
            assert time.monotonic() < deadline, 'the restarted estimator never subscribed'
            probe.spin(0.05)
        assert group.procs['launch_sim'].poll() is None, 'the launch ended before the restart'
        assert group.wait('evaluator', timeout=90.0) == 0, group.log_tail('evaluator')
        assert group.wait('launch_sim', timeout=30.0) == 0
        assert group.procs['estimator_restarted'].poll() is None, 'restarted estimator died'
    rep = json.loads((report_dir / 'report.json').read_text())
    (ev,) = rep['evaluations']
    c = ev['counts']
    assert c['truth_received'] == c['truth_expected'] == int(DURATION_S * RATE_HZ) + 1
    # The gap is reported, not hidden: samples lost while no estimator ran.
    assert c['lost_estimates'] > 50 and c['truth_without_estimate'] >= c['lost_estimates']
    (gap, *_) = ev['gaps_s']
    assert 0.5 < gap[0] < 4.0 and gap[1] - gap[0] > 0.5, ev['gaps_s']
    # ... and it ended early enough for the steady phase to judge the restarted estimator.
    assert gap[1] < DURATION_S - 4.0, ev['gaps_s']
    assert any('no estimate over' in w for w in rep['warnings'])
    # The restarted estimator re-initialised from the accelerometer and converged.
    assert c['no_estimate'] > 0
    steady = ev['table']
    assert steady['roll']['phases']['steady'] < 1.5 and steady['pitch']['phases']['steady'] < 1.5
    log = (tmp_path / 'logs' / 'estimator_restarted.log').read_text()
    assert 'init_mode=accel_window' in log
