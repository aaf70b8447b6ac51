# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude import``: BROAD-shaped HDF5 and CSV files made here, round trip and bad files.

The files are written by the tests (h5py, plain text), so nothing depends on the shared data
set.  The bag is read back with rclpy: every field must equal the file's value bit for bit.
"""

from pathlib import Path

from auv_attitude import bags
from auv_attitude.apps import imu_log
from auv_attitude.cli import command as cli
from auv_attitude.ros import convert, graph
from geometry_msgs.msg import PoseStamped
import h5py
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, MagneticField
from std_msgs.msg import Header

RATE = 285.7142857142857


def _sample_data(n=300, seed=0):
    """Return gyro, accel, quaternion (w, x, y, z, three NaN rows), position and movement."""
    rng = np.random.default_rng(seed)
    gyro = rng.normal(0.0, 0.3, (n, 3))
    accel = rng.normal(0.0, 0.2, (n, 3)) + [0.0, 0.0, 9.81]
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    quat[[5, 6, n - 10]] = np.nan
    pos = rng.normal(size=(n, 3))
    movement = np.zeros(n, dtype=bool)
    movement[n // 3:n - 50] = True
    return gyro, accel, quat, pos, movement


def _write_h5(path: Path, **drop_or_replace) -> Path:
    gyro, accel, quat, pos, movement = _sample_data()
    data = {'imu_gyr': gyro, 'imu_acc': accel, 'opt_quat': quat, 'opt_pos': pos,
            'movement': movement, 'imu_mag': np.zeros_like(gyro)}
    data.update(drop_or_replace)
    with h5py.File(path, 'w') as fh:
        for k, v in data.items():
            if v is not None:
                fh[k] = v
        fh.attrs['sampling_rate'] = RATE
    return path


def _read_bag(path):
    out = {}
    for topic, _, t_bag, raw in bags.read_raw(path, None):
        cls = {graph.IMU_RAW.absolute(): Imu, graph.TRUTH_POSE.absolute(): PoseStamped,
               graph.TRUTH_MOVEMENT.absolute(): Header,
               graph.IMU_MAG.absolute(): MagneticField}[topic]
        out.setdefault(topic, []).append((t_bag, deserialize_message(raw, cls)))
    return out


def test_broad_hdf5_round_trip_is_bit_for_bit(tmp_path, capsys):
    """Check every IMU value, truth quaternion and stamp; the NaN truth samples skipped."""
    src = _write_h5(tmp_path / 'trial.hdf5')
    gyro, accel, quat, pos, movement = _sample_data()
    assert cli.main(['import', str(src), '--out', str(tmp_path / 'bag')]) == 0
    said = capsys.readouterr().out
    assert '3 samples have no truth' in said and '297 truth poses' in said
    msgs = _read_bag(tmp_path / 'bag')
    imu = msgs[graph.IMU_RAW.absolute()]
    assert len(imu) == 300
    t_expected = np.round(np.arange(300) * (1e9 / RATE)).astype(np.int64)
    for k, (t_bag, m) in enumerate(imu):
        t_ns, f, w = convert.imu_arrays(m)
        assert t_ns == t_bag == t_expected[k]
        assert f.tobytes() == accel[k].tobytes() and w.tobytes() == gyro[k].tobytes()
        assert m.orientation_covariance[0] == -1.0
        assert m.header.frame_id == imu_log.LaunchSimParams().frame_id
        assert not np.any(m.angular_velocity_covariance)  # unknown
    poses = msgs[graph.TRUTH_POSE.absolute()]
    finite = np.flatnonzero(np.all(np.isfinite(quat), axis=1))
    assert len(poses) == len(finite) == 297
    for k, (t_bag, m) in zip(finite, poses):
        t_ns, q_xyzw = convert.pose_arrays(m)
        assert t_ns == t_bag == t_expected[k]
        assert q_xyzw.tobytes() == quat[k, [1, 2, 3, 0]].tobytes()
        p = m.pose.position
        assert np.array([p.x, p.y, p.z]).tobytes() == pos[k].tobytes()
    changes = msgs[graph.TRUTH_MOVEMENT.absolute()]
    assert [(convert.stamp_to_ns(h.stamp), h.frame_id) for _, h in changes] == [
        (t_expected[0], 'rest'), (t_expected[100], 'movement'), (t_expected[250], 'rest')]
    info = bags.bag_info(tmp_path / 'bag')
    assert info.custom['auv_attitude.import.truth_skipped'] == '3'
    back = imu_log.read_log(tmp_path / 'bag')  # what realdata reads from a bag
    np.testing.assert_array_equal(back.movement, movement)
    np.testing.assert_array_equal(back.q_enu_flu, quat[:, [1, 2, 3, 0]])


def test_csv_round_trip_and_window(tmp_path):
    """Check a CSV (columns in any order, optional truth and movement) and --start/--end."""
    gyro, accel, quat, _, movement = _sample_data(50)
    t = 100.0 + np.arange(50) * 0.01
    cols = {'accel_x': accel[:, 0], 'time': t, 'gyro_x': gyro[:, 0], 'gyro_y': gyro[:, 1],
            'gyro_z': gyro[:, 2], 'accel_y': accel[:, 1], 'accel_z': accel[:, 2],
            'q_w': quat[:, 0], 'q_x': quat[:, 1], 'q_y': quat[:, 2], 'q_z': quat[:, 3],
            'movement': movement.astype(int)}
    path = tmp_path / 'log.csv'
    lines = [','.join(cols)] + [','.join(repr(float(v[k])) for v in cols.values())
                                for k in range(50)]
    path.write_text('\n'.join(lines) + '\n')
    assert cli.main(['import', str(path), '--out', str(tmp_path / 'all'),
                     '--gyro-stddev', '0.002']) == 0
    imu = _read_bag(tmp_path / 'all')[graph.IMU_RAW.absolute()]
    assert len(imu) == 50
    for k, (_, m) in enumerate(imu):
        t_ns, f, w = convert.imu_arrays(m)
        assert t_ns == round(t[k] * 1e9)
        assert f.tobytes() == accel[k].tobytes() and w.tobytes() == gyro[k].tobytes()
        assert m.angular_velocity_covariance[0] == pytest.approx(4e-6)
    assert len(_read_bag(tmp_path / 'all')[graph.TRUTH_POSE.absolute()]) == 50 - 3
    assert cli.main(['import', str(path), '--out', str(tmp_path / 'cut'), '--start', '100.1',
                     '--end', '100.2']) == 0
    cut = _read_bag(tmp_path / 'cut')[graph.IMU_RAW.absolute()]
    assert [convert.stamp_to_ns(m.header.stamp) for _, m in cut] == [
        round(v * 1e9) for v in t[10:20]]


def test_broad_imu_mag_is_imported_in_tesla_and_read_back_paired(tmp_path, capsys):
    """Check BROAD's imu_mag (uT) as /imu/mag in tesla, one message per sample, IMU stamps."""
    rng = np.random.default_rng(3)
    mag_ut = rng.normal(0.0, 30.0, (300, 3)) + [20.0, -5.0, -40.0]
    src = _write_h5(tmp_path / 'trial.hdf5', imu_mag=mag_ut)
    assert imu_log.read_broad(src).mag_flu.tobytes() == (mag_ut * 1e-6).tobytes()
    assert cli.main(['import', str(src), '--out', str(tmp_path / 'bag')]) == 0
    assert '300 magnetometer samples' in capsys.readouterr().out
    msgs = _read_bag(tmp_path / 'bag')
    imu, mag = msgs[graph.IMU_RAW.absolute()], msgs[graph.IMU_MAG.absolute()]
    assert len(mag) == 300
    for (t_imu, m_imu), (t_mag, m) in zip(imu, mag):
        t_ns, field = convert.mag_arrays(m)
        assert t_ns == t_mag == t_imu and m.header.frame_id == m_imu.header.frame_id
    got = np.array([convert.mag_arrays(m)[1] for _, m in mag])
    assert got.tobytes() == (mag_ut * 1e-6).tobytes()
    back = imu_log.read_log(tmp_path / 'bag')
    assert back.mag_flu.tobytes() == (mag_ut * 1e-6).tobytes()
    # A window and a concatenation carry the field with the samples.
    part = back.window(0.1, 0.5)
    keep = (back.t_ns >= 1e8) & (back.t_ns < 5e8)
    assert np.array_equal(part.mag_flu, back.mag_flu[keep])
    joined = imu_log.ImuLog.concatenate([back.take(~keep), back.take(keep)])
    assert joined.mag_flu.shape == (300, 3)


def test_a_broad_file_in_tesla_is_suspected_as_a_unit_problem(tmp_path, capsys):
    """imu_mag already in tesla reads 5e-11 T after the uT conversion: warned, written."""
    src = _write_h5(tmp_path / 'trial.hdf5', imu_mag=np.full((300, 3), 30e-6))
    assert cli.main(['import', str(src), '--out', str(tmp_path / 'bag')]) == 0
    said = capsys.readouterr().out
    assert 'magnetometer reads a median |m| of 5.196e-11 T' in said and 'as if it were uT' in said


def test_csv_mag_columns_with_empty_rows_give_messages_only_where_there_is_a_reading(tmp_path):
    """A 100 Hz IMU with a 25 Hz magnetometer: one row in four has mag_x..z, the others empty."""
    rows = []
    expected = {}
    for k in range(40):
        t = 0.01 * k
        if k % 4 == 1:
            m = (2e-5 + k * 1e-8, -3e-6, -4.1e-5)
            expected[round(t * 1e9)] = m
            tail = ','.join(repr(v) for v in m)
        else:
            tail = ',,'
        rows.append(f'{t!r},0.1,0.2,0.3,0.0,0.0,9.81,{tail}')
    path = _csv(tmp_path / 'log.csv', rows,
                header='time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z')
    log = imu_log.read_csv(path)
    assert int(np.isnan(log.mag_flu[:, 0]).sum()) == 30
    assert cli.main(['import', str(path), '--out', str(tmp_path / 'bag')]) == 0
    mag = _read_bag(tmp_path / 'bag')[graph.IMU_MAG.absolute()]
    got = {convert.mag_arrays(m)[0]: tuple(convert.mag_arrays(m)[1]) for _, m in mag}
    assert got == expected
    back = imu_log.read_log(tmp_path / 'bag')
    assert np.array_equal(np.isnan(back.mag_flu), np.isnan(log.mag_flu))
    assert np.array_equal(back.mag_flu[~np.isnan(log.mag_flu)],
                          log.mag_flu[~np.isnan(log.mag_flu)])


def test_a_csv_in_microtesla_is_warned_about(tmp_path, capsys):
    rows = [f'{0.01 * k!r},0.1,0.2,0.3,0.0,0.0,9.81,20.0,-3.0,-41.0' for k in range(60)]
    path = _csv(tmp_path / 'log.csv', rows,
                header='time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z')
    assert cli.main(['import', str(path), '--out', str(tmp_path / 'bag')]) == 0
    said = capsys.readouterr().out
    assert 'uT, not T' in said and 'mag_x, mag_y, mag_z in tesla' in said


def _csv(path: Path, rows, header='time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z'):
    path.write_text(header + '\n' + '\n'.join(rows) + '\n')
    return path


GOOD_ROW = '{t},0.1,0.2,0.3,0.0,0.0,9.81'


@pytest.mark.parametrize('case, make, message', [
    ('missing dataset', lambda d: _write_h5(d / 'a.hdf5', imu_acc=None),
     'missing dataset imu_acc'),
    ('wrong shape', lambda d: _write_h5(d / 'a.hdf5', imu_gyr=np.zeros((300, 2))),
     'gyro has shape (300, 2)'),
    ('quaternion shape', lambda d: _write_h5(d / 'a.hdf5', opt_quat=np.zeros((300, 3))),
     'opt_quat has shape'),
    ('non-finite IMU', lambda d: _write_h5(
        d / 'a.hdf5', imu_acc=np.where(np.arange(300)[:, None] == 7, np.nan,
                                       np.full((300, 3), 9.81))),
     'non-finite accel samples, the first at sample 7'),
    ('not HDF5', lambda d: (d / 'a.hdf5').write_text('hello') and d / 'a.hdf5',
     'not a readable HDF5 file'),
    ('stamps backwards', lambda d: _csv(
        d / 'a.csv', [GOOD_ROW.format(t=t) for t in (0.0, 0.01, 0.005, 0.02)]),
     'time does not increase at sample 2'),
    ('missing column', lambda d: _csv(d / 'a.csv', ['0,1,2,3,4,5'],
                                      header='time,gyro_x,gyro_y,gyro_z,accel_x,accel_y'),
     'missing column accel_z'),
    ('unknown column', lambda d: _csv(d / 'a.csv', [GOOD_ROW.format(t=0) + ',1'],
                                      header='time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,'
                                             'accel_z,temperature'),
     'unknown column temperature'),
    ('not a number', lambda d: _csv(d / 'a.csv', [GOOD_ROW.format(t=0), 'x,1,2,3,4,5,6']),
     'a.csv: '),
    ('non-finite CSV gyro', lambda d: _csv(d / 'a.csv', [GOOD_ROW.format(t=0),
                                                         '0.01,nan,0,0,0,0,9.8']),
     'non-finite gyro samples, the first at sample 1'),
    ('partial quaternion', lambda d: _csv(d / 'a.csv', [GOOD_ROW.format(t=0) + ',1'],
                                          header='time,gyro_x,gyro_y,gyro_z,accel_x,'
                                                 'accel_y,accel_z,q_w'),
     'columns q_w without q_x'),
    ('no such file', lambda d: d / 'missing.csv', 'no such file'),
    ('partial magnetometer', lambda d: _csv(d / 'a.csv', [GOOD_ROW.format(t=0) + ',1e-5'],
                                            header='time,gyro_x,gyro_y,gyro_z,accel_x,'
                                                   'accel_y,accel_z,mag_x'),
     'columns mag_x without mag_y, mag_z'),
    ('magnetometer shape', lambda d: _write_h5(d / 'a.hdf5', imu_mag=np.zeros((300, 2))),
     'imu_mag has shape (300, 2)'),
])
def test_bad_files_get_one_line_and_a_nonzero_exit(tmp_path, capsys, case, make, message):
    """Check each bad file: exit 2, one line on stderr naming the problem, nothing written."""
    src = make(tmp_path)
    before = src.read_bytes() if src.exists() else None
    assert cli.main(['import', str(src), '--out', str(tmp_path / 'bag')]) == 2, case
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not (tmp_path / 'bag').exists()
    assert not (tmp_path / ('bag' + bags.PARTIAL_SUFFIX)).exists()
    assert (src.read_bytes() if src.exists() else None) == before


def test_an_existing_out_is_refused_and_left_alone(tmp_path, capsys):
    """Check that --out naming an existing file or folder is refused before anything."""
    src = _write_h5(tmp_path / 'trial.hdf5')
    for out in (tmp_path / 'folder', tmp_path / 'file'):
        if out.name == 'folder':
            out.mkdir()
            (out / 'keep.txt').write_text('mine')
        else:
            out.write_text('mine')
        assert cli.main(['import', str(src), '--out', str(out)]) == 2
        err = capsys.readouterr().err
        assert 'exists' in err and len(err.strip().splitlines()) == 1
    assert (tmp_path / 'folder' / 'keep.txt').read_text() == 'mine'
    assert (tmp_path / 'file').read_text() == 'mine'
    assert sorted(p.name for p in (tmp_path / 'folder').iterdir()) == ['keep.txt']


def test_an_empty_window_is_refused(tmp_path, capsys):
    """Check that a --start/--end holding no sample is one clear line."""
    src = _write_h5(tmp_path / 'trial.hdf5')
    assert cli.main(['import', str(src), '--out', str(tmp_path / 'bag'), '--start', '99']) == 2
    assert 'no sample in the window' in capsys.readouterr().err
