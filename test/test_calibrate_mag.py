# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""``auv-attitude calibrate-mag`` on a recording of a simulated sensor of known iron."""

import csv

from auv_attitude.apps import imu_log
from auv_attitude.cli import calibrate_mag, command as cli
from auv_attitude.core import frames
from auv_attitude.core.params import load_parameter_file
import numpy as np
import pytest

B_UT = 48.0
DIP_DEG = 62.0
HARD_UT = np.array([21.0, -14.5, 33.0])
SOFT = np.array([[1.12, 0.05, -0.03], [0.05, 0.91, 0.04], [-0.03, 0.04, 1.03]])
RATE = 50.0


def turning_attitudes(n, *, only_yaw=False, seed=0):
    """Return (n, 4) xyzw body FLU -> ENU attitudes of a sensor turned by hand."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    if only_yaw:  # turned on a table: one axis only
        rotvec = np.stack([np.zeros(n), np.zeros(n), 0.8 * t], axis=1)
        return frames.quat_from_rotvec(rotvec)
    w = rng.uniform(0.2, 0.7, 3)
    euler = np.stack([np.pi * np.sin(w[0] * t), 1.4 * np.sin(w[1] * t + 1.0), w[2] * 3.0 * t],
                     axis=1)
    return frames.euler_to_quat(euler)


def write_record(path, *, only_yaw=False, n=4000, noise_ut=0.1, with_mag=True):
    """Write a CSV in the import format: gyro and accel, and the distorted field in tesla."""
    q = turning_attitudes(n, only_yaw=only_yaw)
    dip = np.radians(DIP_DEG)
    b_world = B_UT * np.array([0.0, np.cos(dip), -np.sin(dip)])  # ENU: north, down
    b_body = frames.quat_rotate(frames.quat_conjugate(q), np.broadcast_to(b_world, (n, 3)))
    rng = np.random.default_rng(1)
    m_ut = b_body @ SOFT.T + HARD_UT + rng.normal(0.0, noise_ut, (n, 3))
    g_body = frames.quat_rotate(frames.quat_conjugate(q), np.broadcast_to([0, 0, 9.81], (n, 3)))
    with open(path, 'w', newline='') as fh:
        w = csv.writer(fh)
        w.writerow(['time', 'gyro_x', 'gyro_y', 'gyro_z', 'accel_x', 'accel_y', 'accel_z']
                   + (['mag_x', 'mag_y', 'mag_z'] if with_mag else []))
        for k in range(n):
            w.writerow([f'{k / RATE:.6f}', 0.0, 0.0, 0.0, *g_body[k]]
                       + ([f'{v * 1e-6:.9e}' for v in m_ut[k]] if with_mag else []))
    return b_body


def csv_magnetometer(path):
    """Read the mag_x..z columns of a CSV (tesla) with numpy, apart from the package's reader."""
    with open(path) as fh:
        header = fh.readline().strip().split(',')
    data = np.loadtxt(path, delimiter=',', skiprows=1)
    return data[:, [header.index(c) for c in ('mag_x', 'mag_y', 'mag_z')]]


@pytest.mark.parametrize('kind', ['csv', 'bag'])
def test_the_command_recovers_the_known_iron_and_writes_the_node_parameters(
        tmp_path, capsys, kind):
    """Check the parameter file: hard iron, soft iron, comments; the plot beside it."""
    rec = tmp_path / 'turns.csv'
    write_record(rec)
    m = csv_magnetometer(rec)
    if kind == 'bag':  # the same record imported: read back from its imu/mag
        bag = tmp_path / 'turns'
        imu_log.write_bag(imu_log.read_log(rec), bag)
        rec = bag
    np.testing.assert_allclose(calibrate_mag.read_magnetometer(rec), m, rtol=1e-12)
    out = tmp_path / 'mag.yaml'
    assert cli.main(['calibrate-mag', str(rec), '--out', str(out),
                     '--field-norm-ut', f'{B_UT:g}']) == 0
    printed = capsys.readouterr().out
    assert 'readings ->' in printed and 'coverage' in printed
    flat = load_parameter_file(out, 'attitude_estimator')
    assert set(flat) == {'mag_bias_x', 'mag_bias_y', 'mag_bias_z', 'mag_soft_iron'}
    hard_t = np.array([flat['mag_bias_x'], flat['mag_bias_y'], flat['mag_bias_z']])
    np.testing.assert_allclose(hard_t * 1e6, HARD_UT, atol=0.05)
    soft = np.array(flat['mag_soft_iron'], dtype=float).reshape(3, 3)
    assert all(isinstance(v, float) for v in flat['mag_soft_iron'])  # doubles, for ROS
    np.testing.assert_allclose(soft @ SOFT, np.eye(3), atol=3e-3)
    text = out.read_text()
    for word in ('residual', 'field norm', 'coverage', 'readings: 4000', 'calibrate-mag'):
        assert word in text, word
    # the readings corrected with the written parameters have the field's norm
    corrected = (m - hard_t) @ soft.T
    assert np.abs(np.linalg.norm(corrected, axis=1) * 1e6 - B_UT).max() < 0.6
    plot = out.with_suffix('.png')
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and plot.stat().st_size > 20_000


def test_an_existing_output_is_kept_without_force(tmp_path, capsys):
    """Check that --out is never overwritten without --force (one line, exit 2)."""
    rec = tmp_path / 'turns.csv'
    write_record(rec, n=1500)
    out = tmp_path / 'mag.yaml'
    out.write_text('mine\n')
    assert cli.main(['calibrate-mag', str(rec), '--out', str(out), '--no-plot']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(out) in err
    assert out.read_text() == 'mine\n'
    assert cli.main(['calibrate-mag', str(rec), '--out', str(out), '--no-plot', '--force']) == 0
    assert 'mag_soft_iron' in out.read_text() and not out.with_suffix('.png').exists()


def test_a_record_turned_about_one_axis_is_refused_in_one_line(tmp_path, capsys):
    """Check the refusal of a record without enough directions; nothing is written."""
    rec = tmp_path / 'table.csv'
    write_record(rec, only_yaw=True, n=1500)
    out = tmp_path / 'mag.yaml'
    assert cli.main(['calibrate-mag', str(rec), '--out', str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'coverage' in err[0] and 'turn the sensor about every axis' in err[0]
    assert not out.exists() and not out.with_suffix('.png').exists()


def test_a_record_without_magnetometer_is_refused_in_one_line(tmp_path, capsys):
    """Check the refusal of a recording that has no magnetometer reading."""
    rec = tmp_path / 'imu.csv'
    write_record(rec, n=200, with_mag=False)
    assert cli.main(['calibrate-mag', str(rec), '--out', str(tmp_path / 'm.yaml')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and 'no magnetometer reading' in err[0]


def test_the_plot_outline_is_the_shadow_of_the_fitted_ellipsoid():
    """Check the projected outline against the extreme readings of a dense ellipsoid."""
    from auv_attitude.core.analysis.mag_calibration import fit_ellipsoid
    from auv_attitude.report.mag_calibration_plot import ellipse_outline
    rng = np.random.default_rng(3)
    b = rng.normal(size=(20000, 3))
    b *= B_UT / np.linalg.norm(b, axis=1, keepdims=True)
    m = b @ SOFT.T + HARD_UT
    cal = fit_ellipsoid(m, field_norm=B_UT)
    for i, j in ((0, 1), (0, 2), (1, 2)):
        outline = ellipse_outline(cal, i, j)
        # along each plane axis the outline reaches as far as the readings do
        for k, axis in enumerate((i, j)):
            assert outline[:, k].max() == pytest.approx(m[:, axis].max(), abs=0.1)
            assert outline[:, k].min() == pytest.approx(m[:, axis].min(), abs=0.1)
