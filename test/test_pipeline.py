# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
End-to-end tests of ``auv-attitude run``: the real processes, the real bag, the real report.

Each test runs the command as a subprocess, like a user; the runner starts launch_sim, the
estimators, the evaluator and the recorder as separate ROS processes.
"""

import json
import os
from pathlib import Path
import resource
import signal
import subprocess
import sys
import time

from auv_attitude import bags
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu

pytestmark = [pytest.mark.ros, pytest.mark.pipeline]
ROOT = Path(__file__).resolve().parents[1]


def cli(*args, timeout=240):
    """Run ``auv-attitude`` from this checkout; return the completed process."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def processes_mentioning(text: str) -> list[str]:
    """Return the command lines of running processes that contain ``text``."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmd = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
        except OSError:
            continue
        if text in cmd:
            found.append(cmd)
    return found


@pytest.fixture(scope='module')
def pipeline_run(tmp_path_factory):
    """Run the whole graph once: 3 s of launch, two estimators."""
    runs = tmp_path_factory.mktemp('runs')
    result = cli('run', '--duration', 3.0, '--methods', 'gyro,weighted', '--seed', 3,
                 '--runs-dir', runs, '--name', 'r1')
    return runs / 'r1', result


def test_pipeline_runs_to_the_end_and_prints_the_table(pipeline_run):
    """Check the exit code, the printed table and the run folder."""
    run_dir, result = pipeline_run
    assert result.returncode == 0, result.stdout + result.stderr
    table = result.stdout
    assert 'gyro' in table and 'weighted' in table and 'roll' in table.lower()
    for name in ('bag', 'report', 'logs', 'config', 'summary.txt'):
        assert (run_dir / name).exists(), name
    report = json.loads((run_dir / 'report' / 'report.json').read_text())
    names = [e['name'] for e in report['evaluations']]
    assert names == ['gyro', 'weighted']
    for e in report['evaluations']:
        c = e['counts']
        assert c['received'] == 301 and c['matched'] + c['no_estimate'] == 301, c
        assert c['unmatched'] == 0 and c['late'] == 0, c
        assert 0.0 < e['table']['roll']['rms'] < 5.0
    assert list((run_dir / 'report').glob('*.png'))
    assert not processes_mentioning(str(run_dir)), 'processes left running'


def test_pipeline_bag_is_complete_and_holds_every_topic(pipeline_run):
    """Check that the recorder got everything each node published."""
    run_dir, result = pipeline_run
    assert result.returncode == 0, result.stderr
    info = bags.bag_info(run_dir / 'bag')
    assert info.complete and info.storage == 'mcap', (info.custom, result.stdout[-2000:])
    counts = {t: i.count for t, i in info.topics.items()}
    for topic in ('/imu/data_raw', '/imu/data_true', '/ground_truth/pose', '/clock',
                  '/gyro/imu/data', '/gyro/attitude/weights', '/weighted/imu/data',
                  '/weighted/attitude/weights'):
        assert counts[topic] == 301, (topic, counts)
    assert counts['/launch_sim/finished'] == 1, counts
    assert 0 < counts['/weighted/attitude/pose'] <= 301, counts
    assert counts['/diagnostics'] > 0, counts
    assert info.topics['/weighted/imu/data'].msgtype == 'sensor_msgs/msg/Imu'


def test_estimates_missing_from_the_bag_are_reported():
    """Check the pipeline's check of the estimator outputs against the evaluator's count."""
    from auv_attitude.apps.pipeline import unrecorded_estimates
    report = {'weighted': {'received': 301}, 'gyro': {'received': 301}}
    bag = {'/weighted/imu/data': 301, '/weighted/attitude/weights': 301,
           '/gyro/imu/data': 301, '/gyro/attitude/weights': 301}
    assert unrecorded_estimates(bag, report) == []
    bag['/weighted/imu/data'] = 47
    del bag['/gyro/attitude/weights']
    assert unrecorded_estimates(bag, report) == [
        'bag: 254 of the 301 estimates the evaluator received are missing on '
        '/weighted/imu/data',
        'bag: 301 of the 301 estimates the evaluator received are missing on '
        '/gyro/attitude/weights']


def test_pipeline_estimates_equal_an_offline_replay_of_its_bag(pipeline_run, tmp_path):
    """Check that the live estimator and the offline replay give identical estimates."""
    from auv_attitude.apps.replay import load_recording
    run_dir, _ = pipeline_run
    out = tmp_path / 'offline'
    result = cli('replay', run_dir / 'bag', '--method', 'weighted', '--namespace', 'weighted',
                 '--out', out, '--no-plots')
    assert result.returncode == 0, result.stdout + result.stderr
    live = load_recording(run_dir / 'bag', imu_topic='/weighted/imu/data', truth_topic=None)
    offline = load_recording(out / 'bag', imu_topic='/weighted/imu/data', truth_topic=None)
    assert len(live.imu) == len(offline.imu) == 301
    a, b = _orientations(live), _orientations(offline)
    assert np.array_equal(a, b)  # bit for bit (the CDR padding bytes may differ)
    assert np.all(a[:, 5] > 0)  # every sample has an estimate
    assert np.ptp(a[:, 1]) + np.ptp(a[:, 2]) > 0.5  # and the vehicle rolled


def _orientations(rec) -> np.ndarray:
    """Return (N, 15): stamp, quaternion xyzw, orientation covariance of each imu/data."""
    rows = []
    for stamp, _, raw in rec.imu:
        m = deserialize_message(raw, Imu)
        o = m.orientation
        rows.append([stamp, o.x, o.y, o.z, o.w, *m.orientation_covariance, 0.0])
    return np.array(rows)


def _start_realtime_run(runs: Path, name: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, '-m', 'auv_attitude.cli', 'run', '--duration', '6',
         '--real-time-factor', '1', '--methods', 'weighted,improved', '--no-plots',
         '--runs-dir', str(runs), '--name', name],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_data(run_dir: Path, timeout: float = 90.0) -> None:
    """Wait until the recording in progress holds IMU samples (the launch is under way)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            info = bags.bag_info(run_dir / 'bag.partial', allow_incomplete=True)
            if info.topics['/imu/data_raw'].count > 0:
                return
        except (bags.BagError, KeyError):
            pass
        time.sleep(0.2)
    raise AssertionError(f'no IMU sample recorded in {run_dir} after {timeout:g} s')


def _pid_of(run_dir: Path, needle: str) -> int:
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                cmd = (entry / 'cmdline').read_bytes().decode(errors='replace')
            except OSError:
                continue
            if needle in cmd and 'cli' not in cmd:
                return int(entry.name)
    raise AssertionError(f'no process with {needle!r}')


def test_a_node_dying_stops_the_run_and_is_named(tmp_path):
    """Check that killing one estimator mid-run stops every process and names it."""
    proc = _start_realtime_run(tmp_path, 'dies')
    run_dir = tmp_path / 'dies'
    try:
        _wait_for_data(run_dir)
        os.kill(_pid_of(run_dir, '__ns:=/improved'), signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 1, err
    assert 'estimator_improved' in err
    assert not processes_mentioning(str(run_dir)), 'processes left running'


def test_ctrl_c_stops_every_process_and_marks_the_bag_incomplete(tmp_path):
    """Check that SIGINT to the runner ends everything and leaves an incomplete-marked bag."""
    proc = _start_realtime_run(tmp_path, 'int')
    run_dir = tmp_path / 'int'
    try:
        _wait_for_data(run_dir)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert not processes_mentioning(str(run_dir)), 'processes left running'
    with pytest.raises(bags.BagError, match='incomplete'):
        bags.bag_info(run_dir / 'bag')
    info = bags.bag_info(run_dir / 'bag', allow_incomplete=True)
    assert not info.complete
    assert 0 < info.topics['/imu/data_raw'].count < 601
    # The recorder closed the bag itself (no bag.partial left), and the Ctrl-C cut no message
    # out of the middle of the recording: the IMU stamps run without a hole.
    assert not (run_dir / 'bag.partial').exists()
    stamps = [deserialize_message(raw, Imu).header.stamp for _, _, _, raw in
              bags.read_raw(run_dir / 'bag', ['/imu/data_raw'], allow_incomplete=True)]
    ns = np.array([s.sec * 1_000_000_000 + s.nanosec for s in stamps])
    assert ns.size == info.topics['/imu/data_raw'].count
    assert np.all(np.diff(ns) == 10_000_000), np.flatnonzero(np.diff(ns) != 10_000_000)


def _file_size_limit(nbytes: int):
    """Return a preexec_fn: files may grow to nbytes; a longer write returns EFBIG."""
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


def test_a_recorder_that_cannot_write_leaves_the_table_and_is_named(tmp_path):
    """Check `run` under a file-size limit: the RMS table, the recorder's cause, exit 4."""
    proc = subprocess.run(
        [sys.executable, '-m', 'auv_attitude.cli', 'run', '--duration', '10', '--methods',
         'weighted', '--no-plots', '--runs-dir', str(tmp_path), '--name', 'small'],
        cwd=ROOT, capture_output=True, text=True, timeout=240,
        preexec_fn=_file_size_limit(512 * 1024))
    out, err = proc.stdout, proc.stderr
    assert proc.returncode == 4, out + err
    assert 'Traceback' not in out + err
    rows = [line.split() for line in out.splitlines() if line.startswith('weighted ')]
    assert rows and rows[0][4] == '1001', out  # the table the evaluator measured
    assert 'bag_recorder failed (exit code 1): bag_recorder: FAILED: write failed: File too ' \
        'large' in out
    run_dir = tmp_path / 'small'
    assert (run_dir / 'summary.txt').read_text() in out + '\n'
    info = bags.bag_info(run_dir / 'bag', allow_incomplete=True)
    assert info.custom[bags.KEY_REASON] == 'write failed: File too large'
    assert 'killed' not in (run_dir / 'bag' / bags.INCOMPLETE_FILE).read_text()
    assert not processes_mentioning(str(run_dir)), 'processes left running'
