# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Faults with the real processes: an estimator killed mid-run and restarted.

launch_sim (real time x2), an attitude_estimator and the attitude_evaluator run as separate
processes; the estimator is SIGKILLed during the roll and started again with
``init_mode:=accel_window`` (a node restarted mid-run cannot assume the tube attitude).  The
evaluator must report the gap, and the restarted estimator must converge once the vehicle is
steady.  The other faults are covered where they belong: the recorder killed (test_bags.py,
test_bag_recorder_node.py), a pipeline node dying and Ctrl-C (test_pipeline.py).
"""

import json
from pathlib import Path
import time

from auv_attitude.runner import config_file, node_command, ProcessGroup
import pytest
import yaml

pytestmark = [pytest.mark.ros, pytest.mark.pipeline]


def _estimator(ns: str, *extra: str) -> list:
    return node_command('attitude_estimator') + [
        '--ros-args', '-r', f'__ns:=/{ns}', '-r', 'imu/data_raw:=/imu/data_raw',
        '--params-file', str(config_file('attitude_estimator.yaml')),
        '-p', 'method:=weighted', '-p', 'node.reliability:=reliable', '-p', 'node.depth:=10000',
        '-p', "node.wait_for:=['imu/data=1']", *extra]


def _wait_for_text(path: Path, text: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.is_file() and text in path.read_text(errors='replace'):
            return
        time.sleep(0.05)
    raise AssertionError(f'{text!r} never appeared in {path}')


def test_estimator_killed_and_restarted_reinitialises_and_the_gap_is_reported(tmp_path):
    """Check the gap in the report and the convergence after a restart mid-run."""
    report_dir = tmp_path / 'report'
    eval_cfg = tmp_path / 'evaluator.yaml'
    eval_cfg.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'estimate_topics': ['/w/imu/data'], 'names': ['w'], 'truth_topic': '/ground_truth/pose',
        'finished_topic': '/launch_sim/finished', 'report_dir': str(report_dir),
        'plots': False, 'exit_after_report': True, 'drain_timeout': 3.0}}}))
    with ProcessGroup(tmp_path / 'logs') as group:
        group.start('evaluator', node_command('attitude_evaluator') + [
            '--ros-args', '--params-file', str(eval_cfg)])
        group.start('estimator', _estimator('w'))
        _wait_for_text(group.log_dir / 'estimator.log', 'attitude_estimator: method=')
        group.start('launch_sim', node_command('launch_sim') + [
            '--ros-args', '--params-file', str(config_file('launch_sim.yaml')),
            '-p', 'real_time_factor:=2.0', '-p', 'scenario.duration:=14.0',
            '-p', 'wait_for_subscribers:=1', '-p', "wait_for:=['ground_truth/pose=1']"])
        _wait_for_text(group.log_dir / 'launch_sim.log', 'launch_sim: ')
        time.sleep(1.5)  # about 2-3 s of launch: the vehicle is rolling
        group.stop('estimator', grace=0.0)  # SIGINT is not waited for: SIGTERM, then SIGKILL
        assert group.procs['estimator'].poll() is not None
        time.sleep(0.5)
        group.start('estimator_restarted', _estimator('w', '-p', 'init_mode:=accel_window'))
        assert group.wait('evaluator', timeout=90.0) == 0, group.log_tail('evaluator')
        assert group.wait('launch_sim', timeout=30.0) == 0
        assert group.procs['estimator_restarted'].poll() is None, 'restarted estimator died'
    rep = json.loads((report_dir / 'report.json').read_text())
    (ev,) = rep['evaluations']
    c = ev['counts']
    assert c['truth_received'] == c['truth_expected'] == 1401
    # The gap is reported, not hidden: samples lost while no estimator ran.
    assert c['lost_estimates'] > 50 and c['truth_without_estimate'] >= c['lost_estimates']
    (gap, *_) = ev['gaps_s']
    assert 0.5 < gap[0] < 4.0 and gap[1] - gap[0] > 0.5, ev['gaps_s']
    assert any('no estimate over' in w for w in rep['warnings'])
    # The restarted estimator re-initialised from the accelerometer and converged.
    assert c['no_estimate'] > 0
    steady = ev['table']
    assert steady['roll']['phases']['steady'] < 1.5 and steady['pitch']['phases']['steady'] < 1.5
    log = (tmp_path / 'logs' / 'estimator_restarted.log').read_text()
    assert 'init_mode=accel_window' in log
