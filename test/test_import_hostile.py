# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude import`` on hostile files (issue 23, items 4, 7 and 8).

Each file is made here.  A refusal is one line on stderr and exit code 2, before the file's
declared sizes are allocated; a file that only looks wrong (units) is imported with a warning
that names the likely unit, counted in the bag's custom data.
"""

import os
from pathlib import Path
import subprocess
import sys
import time
import tracemalloc
import warnings

from auv_attitude import bags
from auv_attitude.apps import imu_log
from auv_attitude.cli import command as cli
from auv_attitude.ros import convert, graph
import h5py
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu

ROOT = Path(__file__).resolve().parents[1]
HEADER = 'time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z'


def _cli(argv):
    """Run the command line in this process; return (rc, stdout, stderr)."""
    import contextlib
    import io
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main(argv)
    return rc, out.getvalue(), err.getvalue()


def _import(tmp_path, src, *extra):
    """Run import into tmp_path/bag; return (rc, stdout, stderr)."""
    return _cli(['import', str(src), '--out', str(tmp_path / 'bag'), *extra])


def _refused(tmp_path, src, message, *extra):
    rc, _, err = _import(tmp_path, src, *extra)
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert not (tmp_path / 'bag').exists()
    assert not (tmp_path / ('bag' + bags.PARTIAL_SUFFIX)).exists()
    return err


def _imu(path):
    return [deserialize_message(raw, Imu)
            for _, _, _, raw in bags.read_raw(path, [graph.IMU_RAW.absolute()])]


def _h5(path, n=200, rate=100.0, **datasets):
    with h5py.File(path, 'w') as fh:
        fh['imu_gyr'] = np.zeros((n, 3))
        fh['imu_acc'] = np.tile([0.0, 0.0, 9.81], (n, 1))
        for name, value in datasets.items():
            fh[name] = value
        if rate is not None:
            fh.attrs['sampling_rate'] = rate
    return path


def test_an_hdf5_declaring_3e8_rows_is_refused_before_anything_is_allocated(tmp_path):
    """Check a 3e8-row dataset in a few KB (never written) and a 4e7-row one."""
    for rows, message in ((300_000_000, 'declares 300000000 samples'),
                          (40_000_000, 'in a file of')):
        path = tmp_path / f'bomb{rows}.hdf5'
        with h5py.File(path, 'w') as fh:
            for name in ('imu_gyr', 'imu_acc'):
                fh.create_dataset(name, shape=(rows, 3), dtype='f8', chunks=(1024, 3))
            fh.attrs['sampling_rate'] = 285.7
        assert path.stat().st_size < 100_000
        tracemalloc.start()
        t0 = time.monotonic()
        _refused(tmp_path, path, message)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert time.monotonic() - t0 < 10.0 and peak < 50e6, (rows, peak)


@pytest.mark.parametrize('rate', ['abc', '', b'', np.array([]), np.array([1.0, 2.0]), True,
                                  float('nan'), -5.0])
def test_a_bad_sampling_rate_is_one_line(tmp_path, rate):
    """Check string, empty, many-valued, boolean and non-positive sampling_rate attributes."""
    path = tmp_path / 'rate.hdf5'
    _h5(path, rate=None)
    with h5py.File(path, 'a') as fh:
        fh.attrs['sampling_rate'] = rate
    _refused(tmp_path, path, 'sampling_rate is')


def test_a_csv_line_beyond_the_limit_is_one_line(tmp_path):
    """Check a header field and a data field longer than the csv module's 131072 limit."""
    for name, text in (('head.csv', HEADER + 'x' * 200_000 + '\n0,0,0,0,0,0,9.8\n'),
                       ('row.csv', HEADER + '\n0,0,0,0,0,0,' + '9' * 200_000 + '\n')):
        path = tmp_path / name
        path.write_text(text)
        _refused(tmp_path, path, 'longer than 65536 bytes')


def test_a_csv_is_read_in_chunks_with_bounded_memory(tmp_path, monkeypatch):
    """Check that reading 100k rows holds one chunk at a time (whole, it would take 5.6 MB)."""
    path = tmp_path / 'long.csv'
    t = np.arange(100_000) * 0.01
    with open(path, 'w') as fh:
        fh.write(HEADER + '\n')
        for k in range(0, len(t), 10_000):
            fh.write(''.join(f'{v:.2f},0.001,0.002,0.003,0.1,0.2,9.8\n' for v in t[k:k + 10_000]))
    monkeypatch.setattr(imu_log, 'CHUNK_ROWS', 2000)
    reader = imu_log.open_csv(path)
    tracemalloc.start()
    rows = last = 0
    for chunk in reader:
        assert len(chunk) <= 2000
        rows += len(chunk)
        last = chunk.t_ns[-1]
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert rows == 100_000 and last == round(t[-1] * 1e9)
    assert peak < 2.0e6, peak


def test_a_fifo_is_refused_without_hanging(tmp_path):
    """Check a named pipe given as the log: refused at once (it was opened twice, and hung)."""
    fifo = tmp_path / 'pipe.csv'
    os.mkfifo(fifo)
    done = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'import', str(fifo),
                           '--out', str(tmp_path / 'bag')], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().splitlines() == [
        f'auv-attitude import: {fifo} is a FIFO (named pipe), not a regular file; save the log '
        'to a file and import that']


@pytest.mark.parametrize('first, second', [(1e10, 1e10 + 0.01), (0.0, 1e10), (-1.0, 0.0)])
def test_times_outside_a_ros_stamp_are_one_line_without_warnings(tmp_path, first, second):
    """Check times near 1e10 s (int64 ns overflow; int32 s in a ROS stamp) and negative ones."""
    path = tmp_path / 'late.csv'
    path.write_text(f'{HEADER}\n{first!r},0,0,0,0,0,9.8\n{second!r},0,0,0,0,0,9.8\n')
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        err = _refused(tmp_path, path, 'times must lie in [0, 2147483647] s')
    assert 'negative' in err if first < 0 else 'beyond 2147483647 s' in err


def test_a_bom_and_quoted_numbers_are_read(tmp_path):
    """Check a UTF-8 byte-order mark before the header and numbers in double quotes."""
    path = tmp_path / 'excel.csv'
    path.write_bytes('\ufeff'.encode() + (
        '"time","gyro_x","gyro_y","gyro_z","accel_x","accel_y","accel_z"\n'
        '"0.00","0.1","0.2","0.3","0.0","0.0","9.81"\n'
        '0.01,"0.1",0.2,0.3,0.0,0.0,9.81\n').encode())
    rc, out, err = _import(tmp_path, path)
    assert rc == 0, err
    msgs = _imu(tmp_path / 'bag')
    assert [convert.imu_arrays(m)[0] for m in msgs] == [0, 10_000_000]
    assert convert.imu_arrays(msgs[0])[2].tolist() == [0.1, 0.2, 0.3]


def test_an_accelerometer_in_g_and_a_gyro_in_deg_s_are_named_and_counted(tmp_path):
    """Check the unit warnings (|a| = 1 at rest; rates of hundreds) and the unit options."""
    path = tmp_path / 'units.csv'
    rows = [f'{k * 0.01:.2f},{90.0 * np.sin(k / 10):.6f},0,{45.0:.1f},0,0,1.0'
            for k in range(300)]
    path.write_text(HEADER + '\n' + '\n'.join(rows) + '\n')
    rc, out, err = _import(tmp_path, path)
    assert rc == 0, err
    assert 'that is g, not m/s^2' in out and 'most likely deg/s' in out
    assert '2 unit warning(s)' in out
    assert bags.bag_info(tmp_path / 'bag').custom['auv_attitude.import.warnings'] == '2'
    (tmp_path / 'first').mkdir()
    os.rename(tmp_path / 'bag', tmp_path / 'first' / 'bag')
    # replayed as it was imported, the estimator's input check names both units too
    rc, out, err = _cli(['replay', str(tmp_path / 'first' / 'bag'), '--out',
                         str(tmp_path / 'replayed'), '--method', 'weighted'])
    assert rc == 0, err
    assert 'that is g, not m/s^2' in err and 'most likely deg/s' in err, err
    rc, out, err = _import(tmp_path, path, '--accel-unit', 'g', '--gyro-unit', 'deg/s')
    assert rc == 0 and 'warning' not in out, out
    t_ns, f, w = convert.imu_arrays(_imu(tmp_path / 'bag')[0])
    assert f[2] == pytest.approx(9.80665) and w[2] == pytest.approx(np.radians(45.0))
    info = bags.bag_info(tmp_path / 'bag')
    assert info.custom['auv_attitude.import.warnings'] == '0'
    assert info.custom['auv_attitude.import.units'] == 'gyro deg/s, accel g'


def test_imported_topics_carry_their_offered_qos(tmp_path):
    """Check offered_qos_profiles: the samples reliable, the movement state transient local."""
    path = _h5(tmp_path / 'trial.hdf5', opt_quat=np.tile([1.0, 0, 0, 0], (200, 1)),
               movement=np.arange(200) > 50)
    rc, _, err = _import(tmp_path, path)
    assert rc == 0, err
    qos = bags.bag_info(tmp_path / 'bag').qos
    assert qos[graph.IMU_RAW.absolute()] == qos[graph.TRUTH_POSE.absolute()] == \
        'reliable/volatile'
    assert qos[graph.TRUTH_MOVEMENT.absolute()] == 'reliable/transient_local'
