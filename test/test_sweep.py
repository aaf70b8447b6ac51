# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of ``auv-attitude sweep``: axes and cells, keys, crossings, the cache, Dask, refusals.

The sweeps run here are tiny (a few cells of a few 2 s runs) so that they cost seconds.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
import subprocess
import sys

from auv_attitude import __version__
from auv_attitude.apps import sweep_runner
from auv_attitude.apps.runner import config_file
from auv_attitude.cli import command as cli
from auv_attitude.core.analysis import sweep
from auv_attitude.core.estimation import estimators
from auv_attitude.core.params import ConfigError, load_parameter_file
import pytest

ROOT = Path(__file__).resolve().parents[1]
SHORT = ('--runs', '3', '--duration', '2', '--no-plots')
TABLE1_GYRO_BIAS = 80.0  # deg/h, config/launch_sim.yaml


def _flat():
    return load_parameter_file(config_file('launch_sim.yaml'), 'launch_sim')


def _run(capsys, *args) -> tuple[int, str, str]:
    """Run the command in this process; return (exit code, stdout, stderr)."""
    try:
        code = cli.main(['sweep', *map(str, args)])
    except SystemExit as err:  # argparse's refusals
        code = err.code
    out = capsys.readouterr()
    return code, out.out, out.err


def _rows(out: Path) -> list:
    return json.loads((out / 'results.json').read_text())['rows']


def _last_run(out: Path) -> dict:
    return json.loads((out / 'sweep.json').read_text())['last_run']


def test_crossing_interpolates_in_log_scale_and_says_when_it_is_off_the_grid():
    """Check the crossing of 1 deg: interpolated, below the grid, beyond it, no data."""
    x, status = sweep.crossing([1, 2, 4], [0.5, 0.8, 1.4], 1.0)
    assert status == 'crossed'
    assert x == pytest.approx(2.0 * 2.0 ** (1.0 / 3.0))  # a third of the way from 2 to 4 in log
    x, _ = sweep.crossing([1, 2, 4], [0.5, 0.8, 1.4], 1.0, log=False)
    assert x == pytest.approx(2.0 + 2.0 / 3.0)
    # The order of the points does not matter, missing values are skipped.
    assert sweep.crossing([4, 3, 1, 2], [1.4, None, 0.5, 0.8], 1.0)[0] == \
        pytest.approx(2.0 * 2.0 ** (1.0 / 3.0))
    assert sweep.crossing([1, 2, 4], [0.5, float('nan'), 2.0], 1.0)[0] == \
        pytest.approx(4.0 ** (1.0 / 3.0))  # a third of the way from 1 to 4 in log
    assert sweep.crossing([1, 2], [1.2, 3.0], 1.0) == (None, 'below_grid')
    assert sweep.crossing([1, 2], [0.2, 0.9], 1.0) == (None, 'beyond_grid')
    assert sweep.crossing([1, 2], [None, None], 1.0) == (None, 'no_data')
    # The first upward crossing is reported, exactly at a grid point when it lands there.
    assert sweep.crossing([1, 2, 4, 8], [0.5, 1.0, 0.7, 2.0], 1.0) == (2.0, 'crossed')


def test_crossings_are_found_along_each_axis_at_every_value_of_the_other():
    """Check the crossing table of a 2 x 3 grid built by hand."""
    a, b = 'gyro_bias', 'gyro_noise'
    rows = [{a: x, b: y, 'method': 'm', 'tilt_rms': 0.4 * x * y}
            for y in (1.0, 2.0) for x in (1.0, 2.0, 4.0)]
    cross = sweep.crossings(rows, [a, b], metrics_=('tilt_rms',), base={a: 1.0, b: 1.0})
    along_a = {c[b]: c for c in cross if c['axis'] == a}
    assert along_a[1.0]['status'] == 'crossed' and along_a[1.0]['at_baseline']
    assert 2.0 < along_a[1.0]['crossing'] < 4.0
    assert along_a[2.0]['crossing'] == pytest.approx(2.0 ** 0.25)
    assert not along_a[2.0]['at_baseline']
    along_b = {c[a]: c['status'] for c in cross if c['axis'] == b}
    assert along_b == {1.0: 'beyond_grid', 2.0: 'crossed', 4.0: 'below_grid'}


def test_axes_expand_into_grid_oneway_and_listed_cells():
    """Check the three designs, the spaced values and the refusals of bad axes."""
    assert sweep.axis_values('gyro_bias', 'log:0.25:4:5') == (0.25, 0.5, 1.0, 2.0, 4.0)
    assert sweep.axis_values('gyro_bias', 'lin:0:2:3') == (0.0, 1.0, 2.0)
    assert sweep.axis_values('noise_reading', 'per_run,per_sample') == ('per_run', 'per_sample')
    axes = {'gyro_bias': (1.0, 2.0, 4.0), 'noise_reading': ('per_run', 'per_sample')}
    grid = sweep.expand(axes)
    assert len(grid) == 6 and grid[1] == {'gyro_bias': 1.0, 'noise_reading': 'per_sample'}
    base = {'gyro_bias': 1.0, 'noise_reading': 'per_run'}
    oneway = sweep.expand(axes, design='oneway', base=base)
    assert oneway == [base, {'gyro_bias': 2.0, 'noise_reading': 'per_run'},
                      {'gyro_bias': 4.0, 'noise_reading': 'per_run'},
                      {'gyro_bias': 1.0, 'noise_reading': 'per_sample'}]
    listed = sweep.expand({}, design='cells', cells=[{'gyro_bias': 2.0}, {'gyro_noise': 0.5}],
                          base={'gyro_bias': 1.0, 'gyro_noise': 1.0})
    assert listed == [{'gyro_bias': 2.0, 'gyro_noise': 1.0}, {'gyro_bias': 1.0, 'gyro_noise': 0.5}]
    for name, values, words in [('gyro_bais', '1,2', 'unknown axis'),
                                ('gyro_bias', '1,-2', 'not a finite number >= 0'),
                                ('gyro_bias', '1,1.0', 'given twice'),
                                ('gyro_bias', 'log:0:4:3', 'positive ends'),
                                ('noise_reading', 'white', 'not a reading'),
                                ('est.method', 'gyro', 'not an axis'),
                                ('sim.hull.mass', '90', 'section')]:
        with pytest.raises(ConfigError, match=words):
            sweep.axis_values(name, values)


def test_a_cell_scales_its_terms_and_its_key_follows_what_determines_it():
    """Check apply_cell (term x imu_scale, est. and sim. values, ranges) and cell_key."""
    params = estimators.EstimatorParams()
    config, p = sweep.apply_cell({'gyro_bias': 2.0, 'imu_scale': 1.5, 'est.cf_kp': 0.02,
                                  'sim.scenario.launch_speed': 12.0}, _flat(), params)
    base, _ = sweep.apply_cell({}, _flat(), params)
    assert config.imu.gyro_bias == pytest.approx(TABLE1_GYRO_BIAS * 3.0)
    assert config.imu.accel_bias == pytest.approx(base.imu.accel_bias * 1.5)
    assert p.cf_kp == 0.02 and config.scenario.launch_speed == 12.0
    with pytest.raises(ConfigError, match='gyro_misalignment=20.*gyro_misalignment'):
        sweep.apply_cell({'gyro_misalignment': 20.0}, _flat(), params)  # beyond 10 deg

    def key(**changes):
        task = sweep.CellTask(cell={}, config=base, params=params, runs=3, seed=1, rate_hz=100.0,
                              disperse=False, methods=('gyro',))
        return sweep.cell_key(dataclasses.replace(task, **changes), version=__version__,
                              digest=sweep.code_digest())

    assert key() == key() == key(cell={'label': 'not part of the key'})
    assert len({key(), key(runs=4), key(seed=2), key(config=config), key(params=p),
                key(methods=('gyro', 'accel'))}) == 6
    assert sweep.cell_key(sweep.CellTask({}, base, params, 3, 1, 100.0, False, ('gyro',)),
                          version='9.9.9', digest=sweep.code_digest()) != key()


def test_the_same_numbers_on_a_two_worker_local_cluster_as_in_this_process(tmp_path, capsys):
    """Check a small sweep run serially and on a 2-worker LocalCluster: identical results."""
    args = ('--axis', 'gyro_bias=1,8', '--axis', 'noise_reading=per_run,per_sample',
            '--methods', 'gyro,weighted,improved', *SHORT)
    code, out, err = _run(capsys, '--out', tmp_path / 'serial', '--workers', '0', *args)
    assert code == 0, err
    # The cluster runs in a child process, as a user runs it (and no Dask thread is left here).
    done = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'sweep', '--out',
                           str(tmp_path / 'dask'), '--workers', '2', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert 'LocalCluster 2 worker' in done.stderr
    assert _last_run(tmp_path / 'dask')['workers'] == 2
    serial, dask = _rows(tmp_path / 'serial'), _rows(tmp_path / 'dask')
    assert len(serial) == 4 * 3 and serial == dask
    # The cells differ (the sweep is not comparing a constant): gyro bias x8 moves gyro's RMS.
    gyro = {(r['gyro_bias'], r['noise_reading']): r['tilt_rms'] for r in serial
            if r['method'] == 'gyro'}
    assert gyro[8.0, 'per_run'] != gyro[1.0, 'per_run']
    assert all(r['runs'] == 3 and r['tilt_run_p95'] >= r['tilt_run_p50'] and
               r['max_roll_pitch_rms'] == max(r['roll_rms'], r['pitch_rms']) for r in serial)


def test_an_interrupted_sweep_resumes_and_a_rerun_computes_nothing(tmp_path, capsys):
    """Check the cell cache: half the cells, then all (half computed), then all again (none)."""
    out = tmp_path / 'sw'
    common = ('--out', out, '--workers', '0', '--methods', 'gyro,complementary', *SHORT)
    assert _run(capsys, *common, '--axis', 'gyro_bias=0.5,2')[0] == 0
    assert _last_run(out) | {'wall_s': 0, 'cell_s': 0} == {
        'computed': 2, 'cached': 0, 'wall_s': 0, 'cell_s': 0, 'workers': 0,
        'scheduler': 'in-process'}
    half = _rows(out)
    assert _run(capsys, *common, '--axis', 'gyro_bias=0.5,1,2,4')[0] == 0
    assert (_last_run(out)['computed'], _last_run(out)['cached']) == (2, 2)
    full = _rows(out)
    kept = {(r['gyro_bias'], r['method']): r for r in full}
    assert all(kept[r['gyro_bias'], r['method']] | {'cell': 0} == r | {'cell': 0} for r in half)
    cells = sorted(os.listdir(out / 'cells'))
    assert len(cells) == 4
    # An unreadable cell file (a disk full mid-write) is computed again, the others are not.
    (out / 'cells' / cells[0]).write_text('{"key": ')
    code, stdout, err = _run(capsys, *common, '--axis', 'gyro_bias=0.5,1,2,4')
    assert code == 0 and (_last_run(out)['computed'], _last_run(out)['cached']) == (1, 3)
    assert _rows(out) == full
    assert _run(capsys, *common, '--axis', 'gyro_bias=0.5,1,2,4')[0] == 0
    assert (_last_run(out)['computed'], _last_run(out)['cached']) == (0, 4)
    history = json.loads((out / 'sweep.json').read_text())['history']
    assert [(h['computed'], h['cached']) for h in history] == [(2, 0), (2, 2), (1, 3), (0, 4)]
    assert 'tilt_rms reaches 1 deg' in stdout and 'gyro_bias' in stdout


def test_a_sweep_stopped_by_ctrl_c_resumes_from_its_done_cells(tmp_path, capsys, monkeypatch):
    """Check an interrupted sweep (Ctrl-C after its first cell): the rerun computes the rest."""
    out = tmp_path / 'sw'
    args = ('--out', out, '--workers', '0', '--methods', 'gyro', '--axis', 'gyro_bias=1,2,4',
            *SHORT)
    real, calls = sweep.run_cell, []

    def first_then_ctrl_c(task):
        calls.append(task.cell)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(sweep, 'run_cell', first_then_ctrl_c)
    assert _run(capsys, *args)[0] == 130
    assert len(os.listdir(out / 'cells')) == 1 and not (out / 'results.json').exists()
    monkeypatch.setattr(sweep, 'run_cell', real)
    assert _run(capsys, *args)[0] == 0
    assert (_last_run(out)['computed'], _last_run(out)['cached']) == (2, 1)
    assert [r['gyro_bias'] for r in _rows(out)] == [1.0, 2.0, 4.0]


@pytest.mark.parametrize('args, words', [
    (('--axis', 'gyro_bais=1,2'), 'unknown axis'),
    (('--axis', 'gyro_bias'), 'expected NAME=VALUES'),
    (('--axis', 'gyro_bias=1,x2'), 'not a finite number'),
    (('--axis', 'gyro_misalignment=1,20'), 'gyro_misalignment'),
    (('--axis', 'gyro_bias=1,2', '--methods', 'gyro,kalman'), 'methods'),
    (('--axis', 'gyro_bias=1,2', '--workers', '2', '--scheduler', 'tcp://127.0.0.1:1'),
     '--scheduler'),
    (('--axis', 'gyro_bias=1,2', '--workers', '-1'), '--workers'),
    (('--runs', '3'), 'no axis'),
    (('--cell', 'gyro_bias=2', '--design', 'grid'), 'design cells'),
])
def test_bad_arguments_are_one_line_and_exit_2(tmp_path, capsys, args, words):
    """Check each refusal: exit 2, one stderr line, nothing written."""
    code, out, err = _run(capsys, '--out', tmp_path / 'sw', *args)
    assert code == 2 and out == '', err
    assert len(err.strip().splitlines()) == 1 and words in err, err
    assert not (tmp_path / 'sw').exists()


def test_out_is_never_a_folder_of_the_users_and_a_sweep_file_is_checked(tmp_path, capsys):
    """Check --out (a user's folder, a file) and a sweep file with an unknown key."""
    mine = tmp_path / 'mine'
    mine.mkdir()
    (mine / 'notes.txt').write_text('keep')
    code, _, err = _run(capsys, '--out', mine, '--axis', 'gyro_bias=1,2', *SHORT)
    assert code == 2 and 'not an earlier sweep output' in err and 'notes.txt' in err
    assert sorted(os.listdir(mine)) == ['notes.txt']
    code, _, err = _run(capsys, '--out', mine / 'notes.txt', '--axis', 'gyro_bias=1,2', *SHORT)
    assert code == 2 and 'is not a folder' in err
    bad = tmp_path / 'sweep.yaml'
    bad.write_text('axes: {gyro_bias: [1, 2]}\nrun: 5\n')
    code, _, err = _run(capsys, '--out', tmp_path / 'sw', '--sweep', bad)
    assert code == 2 and "unknown key 'run'" in err and len(err.strip().splitlines()) == 1
    bad.write_text('axes: {gyro_bias: [1, 2]}\nruns: 0\n')
    code, _, err = _run(capsys, '--out', tmp_path / 'sw', '--sweep', bad)
    assert code == 2 and 'runs 0 is not an integer >= 1' in err
    assert not (tmp_path / 'sw').exists()


def test_the_shipped_sweep_file_is_valid():
    """Check config/sweep_gyro.yaml: its axes include Table 1's point and make 40+ cells."""
    path = ROOT / 'config' / 'sweep_gyro.yaml'
    given = sweep_runner.load_sweep_file(path)
    cells = sweep.expand(given['axes'], design=given['design'])
    assert len(cells) >= 40 and given['runs'] >= 500
    assert all(1.0 in v for v in given['axes'].values())


def test_figures_are_written_and_an_earlier_sweeps_stale_ones_removed(tmp_path, capsys):
    """Check the PNGs of a 2 x 2 grid, then a 1-axis rerun: only the figures it writes stay."""
    out = tmp_path / 'sw'
    common = ('--out', out, '--workers', '0', '--methods', 'gyro,weighted', '--runs', '2',
              '--duration', '1')
    assert _run(capsys, *common, '--axis', 'gyro_bias=1,4', '--axis', 'gyro_noise=1,2')[0] == 0
    plots = out / 'plots'
    assert sorted(os.listdir(plots)) == [
        'gyro_bias.png', 'gyro_noise.png', 'map_gyro_bias_gyro_noise.png',
        'tolerance_gyro_bias_gyro_noise.png', 'tolerance_gyro_noise_gyro_bias.png']
    assert all((plots / p).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' for p in os.listdir(plots))
    (plots / 'mine.png').write_bytes(b'not ours')
    assert _run(capsys, *common, '--axis', 'gyro_bias=1,4')[0] == 0
    assert sorted(os.listdir(plots)) == ['gyro_bias.png', 'mine.png']
