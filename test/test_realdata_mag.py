# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""``realdata`` with a magnetometer: the peers' 9D estimates scored on heading, no alignment."""

import csv

from auv_attitude.apps import imu_log, realdata
from auv_attitude.core import frames
from auv_attitude.core.analysis import broad_metrics
import numpy as np
import pytest

RATE = 100.0
B_T = 48e-6
DIP_DEG = 62.0
DECL_DEG = 0.0  # north from the field, as BROAD's truth


def simulated(n=6000, seed=2):
    """Return stamps, body rates, specific force, field (FLU, T) and truth of a turned IMU."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / RATE
    t = np.arange(n) * dt
    rest = t < 5.0
    w = np.stack([0.6 * np.sin(0.31 * t), 0.5 * np.sin(0.23 * t + 1.0),
                  0.8 * np.sin(0.17 * t + 2.0)], axis=1)
    w[rest] = 0.0
    q = np.empty((n, 4))
    q[0] = frames.quat_from_rotvec(np.radians([0.0, 0.0, 30.0]))  # facing 30 deg left of east
    for k in range(1, n):  # constant rate over each interval, the sample at its end
        q[k] = frames.quat_multiply(q[k - 1], frames.quat_from_rotvec(w[k] * dt))
    q = frames.quat_normalize(q)
    dip = np.radians(DIP_DEG)
    b_world = B_T * np.array([0.0, np.cos(dip), -np.sin(dip)])  # ENU: magnetic north, down
    inv = frames.quat_conjugate(q)
    mag = frames.quat_rotate(inv, np.broadcast_to(b_world, (n, 3)))
    f = frames.quat_rotate(inv, np.broadcast_to([0.0, 0.0, 9.81], (n, 3)))
    w_meas = w + rng.normal(0.0, 0.002, (n, 3))
    f_meas = f + rng.normal(0.0, 0.02, (n, 3))
    m_meas = mag + rng.normal(0.0, 0.05e-6, (n, 3))
    return (np.round(t * 1e9).astype(np.int64), w_meas, f_meas, m_meas, q, ~rest)


def write_csv(path, every=1, with_mag=True, hard_iron=(0.0, 0.0, 0.0)):
    """Write the simulated recording as an import CSV, the field on one row in ``every``."""
    t_ns, w, f, m, q, movement = simulated()
    m = m + np.asarray(hard_iron)
    with open(path, 'w', newline='') as fh:
        out = csv.writer(fh)
        out.writerow(['time', 'gyro_x', 'gyro_y', 'gyro_z', 'accel_x', 'accel_y', 'accel_z',
                      'q_w', 'q_x', 'q_y', 'q_z', 'movement']
                     + list(imu_log.CSV_MAG) * with_mag)
        for k in range(len(t_ns)):
            mag = [f'{v:.9e}' for v in m[k]] if k % every == 0 else ['', '', '']
            out.writerow([f'{t_ns[k] / 1e9:.6f}', *w[k], *f[k], q[k, 3], *q[k, :3],
                          int(movement[k])] + mag * with_mag)
    return m


@pytest.mark.parametrize('every', [1, 4])
def test_the_peers_9d_headings_are_scored_in_enu_without_alignment(tmp_path, every):
    """
    Check every 9D peer's heading on a simulated IMU whose world is ENU with magnetic north.

    A peer in the wrong world frame (Madgwick's and Fusion's NWU unconverted) would be 90 deg
    off; with the field on one sample in four (a slower magnetometer) it still holds.
    """
    rec = tmp_path / 'sim.csv'
    write_csv(rec, every=every)
    result = realdata.score_recording(rec, methods=(), peers=True)
    nine_d = [p.label for p in realdata.PEERS if p.mag]
    assert result['nine_d'] == nine_d
    assert result['mag_samples'] == -(-6000 // every)
    for label in nine_d:
        s = result['scores'][label]
        assert s['samples'] == result['scored_instants'] > 5000
        assert s['heading_rmse_deg'] < 3.0, (label, s)
        assert s['inclination_rmse_deg'] < 3.0, (label, s)
        assert s['total_rmse_deg'] >= max(s['heading_rmse_deg'], s['inclination_rmse_deg'])
    md = realdata.format_markdown([result])
    heading = md.split('9D (with the magnetometer): heading RMSE')[1].split('\n\n')[1]
    rows = [line.split(' | ')[0].lstrip('| ') for line in heading.splitlines()[2:]]
    assert rows == nine_d  # the 9D table holds the 9D rows only
    assert '9D: total error RMSE' in md and 'Heading RMSE of the 6D estimates' in md


def test_without_magnetometer_no_9d_row_and_the_tables_are_as_before(tmp_path):
    """Check that a recording without magnetometer gets no 9D row and no 9D table."""
    rec = tmp_path / 'sim.csv'
    write_csv(rec, with_mag=False)
    result = realdata.score_recording(rec, methods=(), peers=True)
    assert result['nine_d'] == [] and result['mag_samples'] == 0
    assert not any(p.label in result['scores'] for p in realdata.PEERS if p.mag)
    md = realdata.format_markdown([result])
    assert '9D' not in md and 'Heading RMSE of the 6D estimates' in md


def test_the_estimator_files_iron_calibration_is_applied_as_the_node_applies_it(tmp_path,
                                                                                monkeypatch):
    """Check mag_bias_x/y/z of the parameters: a 30 uT hard iron turns the heading off, undone."""
    hard = np.array([30e-6, -10e-6, 5e-6])
    rec = tmp_path / 'sim.csv'
    write_csv(rec, hard_iron=hard)
    monkeypatch.setattr(realdata, 'PEERS', tuple(p for p in realdata.PEERS
                                                 if p.label == 'VQF 9D'))
    raw = realdata.score_recording(rec, methods=(), peers=True)
    fixed = realdata.score_recording(rec, methods=(), peers=True, overrides={
        'mag_bias_x': float(hard[0]), 'mag_bias_y': float(hard[1]), 'mag_bias_z': float(hard[2])})
    assert raw['scores']['VQF 9D']['heading_rmse_deg'] > 10.0
    assert fixed['scores']['VQF 9D']['heading_rmse_deg'] < 1.0
    log = realdata.calibrated(imu_log.read_log(rec), overrides={'mag_bias_x': float(hard[0])})
    np.testing.assert_allclose(log.mag_flu[:, 0], imu_log.read_log(rec).mag_flu[:, 0] - hard[0])


def test_the_nwu_to_enu_turn_is_a_quarter_turn_about_up():
    """Check the fixed turn: a body facing north in NWU (identity) faces north in ENU."""
    north_enu = frames.quat_from_rotvec(np.radians([0.0, 0.0, 90.0]))
    got = realdata._nwu_to_enu(np.array([[0.0, 0.0, 0.0, 1.0]]))
    _, heading, total = broad_metrics.errors_deg(got, north_enu[None])
    assert heading[0] == pytest.approx(0.0, abs=1e-9) and total[0] == pytest.approx(0.0, abs=1e-6)


def test_the_package_9d_rows_find_the_heading_that_6d_cannot(tmp_path):
    """
    Check the 9D rows of a method: use_mag fed with the magnetometer, each sample its row.

    From accel_window (yaw 0 in ENU: facing east) the 6D heading stays 30 deg off (the
    simulated IMU faces 30 deg left of east); the 9D run finds it from the field, with its tilt
    no worse than the 6D run's.
    """
    rec = tmp_path / 'sim.csv'
    write_csv(rec, every=2)
    result = realdata.score_recording(rec, methods=('improved',), peers=False)
    six, nine = (result['scores'][f'improved{d} (accel_window)'] for d in ('', ' 9D'))
    assert six['heading_rmse_deg'] > 25.0
    assert nine['heading_rmse_deg'] < 2.0
    assert nine['inclination_rmse_deg'] <= six['inclination_rmse_deg'] + 0.05
    assert result['nine_d'] == ['improved 9D (accel_window)', 'improved 9D (true start)']
    assert result['scores']['improved 9D (true start)']['heading_rmse_deg'] < 2.0
