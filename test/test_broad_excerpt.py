# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The shipped real-data excerpt (bags/broad_02_excerpt, BROAD trial 02, CC BY 4.0) replayed.

``auv-attitude replay --method improved -p init_mode=accel_window`` (the documented way to
replay a recording that starts at rest) must hold BROAD's inclination RMSE over the movement
samples within :data:`BOUND_DEG`.  VQF, with its defaults, scores 0.43 deg on the whole trial
(bags/README.md); a filter that never estimates the gyro bias of this MEMS IMU (about 0.34 deg/s)
drifts by degrees within the 22 s of movement.  The ``realdata`` benchmark runs the same per-sample
path: its estimates equal the replay's bit for bit.
"""

import json
from pathlib import Path

from auv_attitude import bags
from auv_attitude.apps import imu_log, realdata
from auv_attitude.cli import command as cli
from auv_attitude.core.analysis import broad_metrics
from auv_attitude.ros import convert, graph
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu

EXCERPT = Path(__file__).resolve().parents[1] / 'bags' / 'broad_02_excerpt'
#: Inclination RMSE bound over the excerpt's movement samples, deg.
BOUND_DEG = 2.0


def _replay(tmp_path: Path, *args) -> dict:
    """Run ``auv-attitude replay`` on the excerpt; return {stamp ns: (q xyzw, valid)}."""
    out = tmp_path / 'replay'
    assert cli.main(['replay', str(EXCERPT), '--out', str(out), '--no-plots', *args]) == 0
    est = {}
    for _, _, _, raw in bags.read_raw(out / 'bag', [graph.ESTIMATE_IMU.absolute()]):
        m = deserialize_message(raw, Imu)
        o = m.orientation
        est[convert.stamp_to_ns(m.header.stamp)] = (
            np.array([o.x, o.y, o.z, o.w]), m.orientation_covariance[0] != -1.0)
    return est


def _as_arrays(log: imu_log.ImuLog, est: dict) -> tuple[np.ndarray, np.ndarray]:
    q = np.full((len(log), 4), np.nan)
    valid = np.zeros(len(log), dtype=bool)
    for k, t in enumerate(log.t_ns.tolist()):
        if t in est:
            q[k], valid[k] = est[t]
    return q, valid


def test_the_excerpt_is_small_cited_and_starts_at_rest():
    """Check size, licence, citation, and a window that starts at rest and then moves."""
    size = sum(p.stat().st_size for p in EXCERPT.rglob('*') if p.is_file())
    assert size <= 5_000_000
    assert 'Attribution 4.0 International' in (EXCERPT / 'LICENSE').read_text()
    assert 'doi:10.3390/data6070072' in (EXCERPT / 'CITATION.md').read_text()
    log = imu_log.read_log(EXCERPT)
    assert log.movement is not None and log.truth_missing == 0
    first_move = int(np.flatnonzero(log.movement)[0])
    rest_s = (log.t_ns[first_move] - log.t_ns[0]) / 1e9
    assert 5.0 <= rest_s <= 10.0 and log.movement[first_move:].all()
    gyro_rest = np.linalg.norm(log.omega_flu[:first_move].mean(axis=0))
    assert np.degrees(gyro_rest) > 0.2  # the MEMS gyro bias this excerpt is about


def test_improved_with_accel_window_stays_within_the_bound_on_real_data(tmp_path):
    """Check the BROAD score of ``replay --method improved -p init_mode=accel_window``."""
    log = imu_log.read_log(EXCERPT)
    est = _replay(tmp_path, '--method', 'improved', '-p', 'init_mode=accel_window')
    q, valid = _as_arrays(log, est)
    s = broad_metrics.score(q, log.q_enu_flu, log.movement, valid)
    assert s['missing'] == 0, (
        f'{s["missing"]} of {s["movement"]} movement samples have no estimate: '
        'init_mode=accel_window did not initialise during the 8 s of rest')
    assert s['inclination_rmse_deg'] <= BOUND_DEG, s


def test_realdata_runs_what_replay_runs(tmp_path):
    """Check that the benchmark's estimates equal the replay's, bit for bit (true start)."""
    log = imu_log.read_log(EXCERPT)
    params, guard = realdata.estimator_config('weighted', mode=realdata.MODE_TRUE_START,
                                              log=log)
    q_bench, valid_bench = realdata.run_package(log, params, guard)
    args = ['--method', 'weighted', '-p', 'init_mode=launcher']
    for name in ('init_roll_deg', 'init_pitch_deg', 'init_yaw_deg'):
        args += ['-p', f'{name}={getattr(params, name)!r}']
    q_replay, valid_replay = _as_arrays(log, _replay(tmp_path, *args))
    assert valid_bench.all()
    np.testing.assert_array_equal(valid_replay, valid_bench)
    assert q_replay.tobytes() == q_bench.tobytes()


def test_realdata_command_writes_the_table_json_and_a_chart(tmp_path, capsys, monkeypatch):
    """Check the command's outputs on the excerpt bag, and that a missing peer is named."""
    peers = tuple(p for p in realdata.PEERS if p.label == 'VQF') + (
        realdata.Peer('Nobody', 'auv_attitude_no_such_peer', lambda log: None),)
    monkeypatch.setattr(realdata, 'PEERS', peers)
    out = tmp_path / 'out'
    assert cli.main(['realdata', str(EXCERPT), '--out', str(out), '--methods', 'gyro']) == 0
    err = capsys.readouterr().err
    assert 'auv_attitude_no_such_peer' in err
    doc = json.loads((out / 'results.json').read_text())
    scores = doc['trials'][0]['scores']
    assert doc['trials'][0]['trial'] == 'broad_02_excerpt'
    assert doc['missing_peers'] == ['auv_attitude_no_such_peer']
    assert {'gyro (accel_window)', 'gyro (true start)'} <= set(scores)
    true_start = scores['gyro (true start)']
    assert true_start['samples'] == true_start['movement'] > 6000 and true_start['missing'] == 0
    # Gyro integration alone drifts with this IMU's bias: more than a degree, less than 30.
    assert 1.0 < true_start['inclination_rmse_deg'] < 30.0
    if 'vqf' not in doc['missing_peers']:
        pytest.importorskip('vqf')
        assert scores['VQF']['inclination_rmse_deg'] < 1.0
    md = (out / 'results.md').read_text()
    assert 'auv-attitude realdata' in md and '| gyro (true start) |' in md
    assert (out / 'broad_02_excerpt_inclination.png').stat().st_size > 1000
    assert cli.main(['realdata', str(EXCERPT), '--out', str(out)]) == 2  # out exists
