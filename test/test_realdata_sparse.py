# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``realdata``, ``import`` and ``replay`` of a CSV whose truth is sparse (1 Hz beside a 100 Hz IMU).

The recording is made here with numpy: a known attitude trajectory (4 s at rest, then roll and
pitch swinging by up to 20 deg and a slow turn, no linear acceleration), its IMU samples at
100 Hz with a little noise, and the truth on every 100th row only (the other rows' truth cells
empty, or ``nan`` on some); nothing depends on the shared data sets.  The commands run as real
processes.
"""

import json
import os
from pathlib import Path
import subprocess
import sys

from auv_attitude.core import frames
from auv_attitude.core.analysis import broad_metrics
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
RATE_HZ = 100.0
DURATION_S = 60.0
TRUTH_EVERY = 100
#: The recording starts at rest (what init_mode=accel_window needs), s.
REST_S = 4.0
#: Inclination RMSE bound for ``improved`` and ``weighted`` on this trajectory, deg.  The
#: truth one second late, or the y axis mirrored, scores far above it (checked below).
BOUND_DEG = 1.0


def _trajectory(n: int):
    """Return (t (N,) s, q (N, 4) xyzw body FLU -> ENU) of the known motion."""
    t = np.arange(n) / RATE_HZ
    ramp = np.clip((t - REST_S) / 3.0, 0.0, 1.0)  # at rest, then the swing grows over 3 s
    swing = ramp * ramp * (3.0 - 2.0 * ramp)
    roll = np.radians(3.0) + swing * np.radians(20.0) * np.sin(2 * np.pi * (t - REST_S) / 7.0)
    pitch = np.radians(-2.0) + swing * np.radians(12.0) * np.sin(2 * np.pi * (t - REST_S) / 5.0)
    yaw = swing * np.radians(30.0) * np.sin(2 * np.pi * (t - REST_S) / 40.0)
    q_ned_frd = frames.euler_to_quat(np.stack([roll, pitch, yaw], axis=1))
    return t, frames.q_ned_frd_to_enu_flu(q_ned_frd)


def _imu(q: np.ndarray, seed: int = 0):
    """Return (gyro, accel) FLU of the motion: the mean rate over each interval, gravity."""
    rng = np.random.default_rng(seed)
    dq = frames.quat_multiply(frames.quat_conjugate(q[:-1]), q[1:])
    dq = frames.quat_normalize(dq)
    half = np.linalg.norm(dq[:, :3], axis=1, keepdims=True)
    angle = 2.0 * np.arctan2(half, dq[:, 3:4])
    rotvec = dq[:, :3] / np.where(half > 0, half, 1.0) * angle
    gyro = np.vstack([rotvec[:1], rotvec]) * RATE_HZ  # sample k: the rate over (k-1, k]
    accel = frames.quat_rotate_inverse(q, np.array([0.0, 0.0, 9.81]))
    return (gyro + rng.normal(0.0, 0.002, gyro.shape),
            accel + rng.normal(0.0, 0.02, accel.shape))


def write_csv(path: Path, *, n: int = int(DURATION_S * RATE_HZ), truth=None) -> Path:
    """
    Write the recording as an import CSV, truth on every TRUTH_EVERY-th row.

    :param truth: a function (k, q_wxyz) -> the four truth cells as text for a truth row
        (default: the values); the other rows get empty cells, ``nan`` on every seventh.
    """
    t, q = _trajectory(n)
    gyro, accel = _imu(q)
    lines = ['time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,q_w,q_x,q_y,q_z']
    for k in range(n):
        row = [repr(float(t[k]))] + [repr(float(v)) for v in (*gyro[k], *accel[k])]
        if k % TRUTH_EVERY == 0:
            wxyz = q[k, [3, 0, 1, 2]]
            row += truth(k, wxyz) if truth else [repr(float(v)) for v in wxyz]
        else:
            row += ['nan'] * 4 if k % 7 == 0 else [''] * 4
        lines.append(','.join(row))
    path.write_text('\n'.join(lines) + '\n')
    return path


def cli(*args, timeout=600):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT)


def test_slerp_and_the_estimate_at_an_instant_between_samples():
    """Check the slerp on a hand case, and estimates_at against nearest-sample picking."""
    z = np.array([0.0, 0.0, 1.0])
    q0 = frames.quat_from_rotvec(np.radians(10.0) * z)
    q1 = frames.quat_from_rotvec(np.radians(30.0) * z)
    half = frames.quat_slerp(q0[None], q1[None], np.array([0.25]))[0]
    np.testing.assert_allclose(half, [0.0, 0.0, np.sin(np.radians(7.5)),
                                      np.cos(np.radians(7.5))], atol=1e-15)
    # A rotation of 90 deg/s about x, sampled at 100 Hz; instants 3 ms after each sample.
    t_ns = np.arange(50) * 10_000_000
    x = np.array([1.0, 0.0, 0.0])
    q = frames.quat_from_rotvec(np.radians(90.0) * (t_ns / 1e9)[:, None] * x)
    inst = t_ns[5:45] + 3_000_000
    want = frames.quat_from_rotvec(np.radians(90.0) * (inst / 1e9)[:, None] * x)
    got, ok = broad_metrics.estimates_at(t_ns, q, None, inst)
    assert ok.all()
    inc, _ = broad_metrics.inclination_heading_deg(got, want)
    assert inc.max() < 1e-6
    nearest, _ = broad_metrics.inclination_heading_deg(q[5:45], want)
    assert nearest.min() > 0.25  # 3 ms at 90 deg/s: what the slerp removes
    # An instant on a sample takes it; one next to a sample without estimate has none.
    valid = np.ones(50, dtype=bool)
    valid[10] = False
    got, ok = broad_metrics.estimates_at(t_ns, q, valid, [t_ns[3], t_ns[10] + 1, -1, t_ns[-1]])
    assert ok.tolist() == [True, False, False, True]
    assert got[0].tobytes() == q[3].tobytes()


def test_realdata_scores_a_sparse_truth_at_its_instants(tmp_path):
    """Check the count of instants, the bound, and what a broken alignment would score."""
    src = write_csv(tmp_path / 'sparse.csv')
    out = tmp_path / 'out'
    done = cli('realdata', src, '--out', out, '--methods', 'improved,weighted', '--no-plots')
    assert done.returncode == 0, done.stderr
    doc = json.loads((out / 'results.json').read_text())
    (trial,) = doc['trials']
    n_truth = int(DURATION_S * RATE_HZ) // TRUTH_EVERY
    n_scored = n_truth - int(broad_metrics.SCORE_FROM_S * RATE_HZ) // TRUTH_EVERY
    assert trial['truth_instants'] == n_truth == 60 and trial['scored_instants'] == n_scored
    assert trial['truth_incomplete'] == 0 and not trial['movement_mask']
    assert trial['score_from_s'] == broad_metrics.SCORE_FROM_S
    for label in ('improved (accel_window)', 'improved (true start)',
                  'weighted (accel_window)', 'weighted (true start)'):
        s = trial['scores'][label]
        assert s['samples'] == n_scored and s['missing'] == 0, (label, s)
        assert s['inclination_rmse_deg'] < BOUND_DEG, (label, s)
    md = (out / 'results.md').read_text()
    assert (f'every truth instant at t >= 10 s after the first sample (no movement mask), '
            f'{n_scored} of {n_truth} truth instants') in md
    # What the bound rejects: the truth one second late, or seen with a mirrored y axis.
    t, q = _trajectory(int(DURATION_S * RATE_HZ))
    rows = np.arange(1000, len(t), TRUTH_EVERY)
    late, _ = broad_metrics.inclination_heading_deg(q[rows], q[rows - 100])
    mirror = frames.quat_multiply(frames.quat_multiply(
        np.array([0.0, 1.0, 0.0, 0.0]), q[rows]), np.array([0.0, 1.0, 0.0, 0.0]))
    mirrored, _ = broad_metrics.inclination_heading_deg(mirror, q[rows])
    assert np.sqrt(np.mean(late ** 2)) > 5 * BOUND_DEG
    assert np.sqrt(np.mean(mirrored ** 2)) > 5 * BOUND_DEG


def test_score_from_is_stated_and_a_span_without_truth_is_refused(tmp_path):
    """Check --score-from: fewer instants from later on; none left is one line, exit 2."""
    src = write_csv(tmp_path / 'sparse.csv')
    done = cli('realdata', src, '--out', tmp_path / 'o', '--methods', 'gyro', '--no-peers',
               '--no-plots', '--score-from', '30')
    assert done.returncode == 0, done.stderr
    (trial,) = json.loads((tmp_path / 'o' / 'results.json').read_text())['trials']
    assert trial['scored_instants'] == 30 and trial['score_from_s'] == 30.0
    assert '--score-from 30' in (tmp_path / 'o' / 'results.md').read_text()
    done = cli('realdata', src, '--out', tmp_path / 'o2', '--methods', 'gyro', '--no-peers',
               '--score-from', '100')
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].startswith('auv-attitude realdata: ')
    assert 'no truth instant among the scored samples' in done.stderr
    assert not (tmp_path / 'o2').exists()


@pytest.mark.parametrize('case', ['zero_norm', 'one_nan_cell', 'all_empty'])
def test_bad_truth_rows_are_one_line_or_counted(case, tmp_path):
    """Check a zero quaternion (refused), a NaN in one cell (skipped, counted), no truth."""
    def truth(k, wxyz):
        cells = [repr(float(v)) for v in wxyz]
        if case == 'zero_norm' and k == 2000:
            return ['0.0'] * 4
        if case == 'one_nan_cell' and k == 2000:
            return cells[:2] + ['nan'] + cells[3:]
        if case == 'all_empty':
            return [''] * 4
        return cells
    src = write_csv(tmp_path / f'{case}.csv', truth=truth)
    out = tmp_path / 'out'
    done = cli('realdata', src, '--out', out, '--methods', 'gyro', '--no-peers', '--no-plots')
    if case == 'one_nan_cell':
        assert done.returncode == 0, done.stderr
        (trial,) = json.loads((out / 'results.json').read_text())['trials']
        assert trial['truth_incomplete'] == 1 and trial['truth_instants'] == 59
        assert trial['scored_instants'] == 49
        assert '1 truth rows incomplete, skipped' in (out / 'results.md').read_text()
        return
    assert done.returncode == 2, done.stdout
    line = done.stderr.strip().splitlines()
    assert len(line) == 1 and line[0].startswith('auv-attitude realdata: '), done.stderr
    assert {'zero_norm': 'truth quaternion of sample 2000 has norm 0.000000',
            'all_empty': 'no sample has a complete truth quaternion (the truth columns are '
                         'empty)'}[case] in line[0]
    assert not out.exists()


def test_import_and_replay_of_a_sparse_truth(tmp_path):
    """Check the bag (IMU at every row, a pose at the truth rows) and replay's score there."""
    src = write_csv(tmp_path / 'sparse.csv')
    bag = tmp_path / 'bag'
    done = cli('import', src, '--out', bag)
    assert done.returncode == 0, done.stderr
    assert '60 truth poses' in done.stdout and '5940 samples have no truth' in done.stdout
    out = tmp_path / 'replay'
    done = cli('replay', bag, '--method', 'improved', '-p', 'init_mode=accel_window',
               '--out', out, '--no-plots')
    assert done.returncode == 0, done.stderr
    (ev,) = json.loads((out / 'report' / 'report.json').read_text())['evaluations']
    # Replay matches estimates to the truth by stamp: the 60 instants but the one at t = 0,
    # before accel_window has its estimate, are scored; the estimates between the instants
    # are counted unmatched (and the truth the IMU rows lack as lost_truth).
    counts = ev['counts']
    assert counts['matched'] == 59 and counts['truth_received'] == 60, counts
    assert counts['unmatched'] == 6000 - counts['no_estimate'] - 59, counts
    assert ev['table']['tilt']['rms'] < BOUND_DEG
    from auv_attitude.apps import imu_log
    log = imu_log.read_log(bag)
    assert len(log) == 6000 and log.truth_missing == 5940
