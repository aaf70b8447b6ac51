# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the Monte Carlo and its report: metric, JSON and NPZ outputs, determinism, CLI."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
import subprocess
import sys

from auv_attitude.apps.runner import config_file
from auv_attitude.cli import command as cli
from auv_attitude.core import frames
from auv_attitude.core.analysis import metrics, montecarlo
from auv_attitude.core.estimation import estimators as est
from auv_attitude.core.params import load_parameter_file
from auv_attitude.core.simulation.dataset import LaunchConfig
from auv_attitude.report import montecarlo_report
from auv_attitude.ros.node_params import estimator_file_params
import numpy as np
import pytest

RUNS = 8
SEED = 5
RATE_HZ = 100.0
DURATION = 8.0  # s: long enough for all three phases (transient, blending, steady)
G0 = 9.80665
PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'


def _config(duration: float) -> LaunchConfig:
    cfg = LaunchConfig.from_flat(load_parameter_file(config_file('launch_sim.yaml'),
                                                     'launch_sim'))
    return dataclasses.replace(cfg, scenario=dataclasses.replace(cfg.scenario,
                                                                 duration=duration))


@pytest.fixture(scope='module')
def config() -> LaunchConfig:
    """Return the shipped launch configuration, shortened to DURATION."""
    return _config(DURATION)


@pytest.fixture(scope='module')
def base() -> est.EstimatorParams:
    """Return the shipped estimator parameters, started at the launcher (a launch)."""
    return estimator_file_params(load_parameter_file(
        config_file('attitude_estimator.yaml'), 'attitude_estimator'), launch=True)[0]


@pytest.fixture(scope='module')
def result(config: LaunchConfig, base: est.EstimatorParams) -> montecarlo.MonteCarloResult:
    """Return one small Monte Carlo of all five methods."""
    return montecarlo.run_montecarlo(config, base, runs=RUNS, seed=SEED, rate_hz=RATE_HZ)


@pytest.fixture(scope='module')
def exported(result: montecarlo.MonteCarloResult, tmp_path_factory) -> dict[str, np.ndarray]:
    """Return the arrays read back from the exported .npz file."""
    path = montecarlo_report.export_npz(result, tmp_path_factory.mktemp('npz') / 'mc.npz')
    with np.load(path) as npz:
        return {k: npz[k] for k in npz.files}


def test_json_has_required_keys(result: montecarlo.MonteCarloResult) -> None:
    """Check: the summary carries runs, seed, rate, duration and roll/pitch of five methods."""
    doc = json.loads(json.dumps(montecarlo_report.to_json_dict(result)))
    assert doc['runs'] == RUNS and doc['seed'] == SEED and doc['rate_hz'] == RATE_HZ
    assert doc['duration_s'] == pytest.approx(DURATION)
    assert set(doc['rms_deg']) == {'accel', 'gyro', 'complementary', 'weighted', 'improved',
                                   'weighted_eq8'}
    imu = _config(DURATION).imu
    assert doc['noise_reading'] == {'gyro': imu.gyro_noise_reading,
                                    'accel': imu.accel_noise_reading}
    assert set(doc['rms_at_end_deg']) == set(doc['rms_deg'])
    assert doc['estimator_params']['weighted_eq8']['method'] == 'weighted'
    for m, v in doc['rms_deg'].items():
        assert set(v) == {'roll', 'pitch'}
        assert 0.0 < v['roll'] < 90.0 and 0.0 < v['pitch'] < 90.0
        assert set(doc['tables'][m]['roll']['phases']) == set(metrics.PHASES)
    assert doc['paper_rms_deg']['weighted'] == {'roll': 0.4411, 'pitch': 0.7421}


def test_same_seed_is_bit_identical(result: montecarlo.MonteCarloResult,
                                    config: LaunchConfig, base: est.EstimatorParams) -> None:
    """Check: the same seed gives identical numbers; another seed does not."""
    again = montecarlo.run_montecarlo(config, base, runs=RUNS, seed=SEED, rate_hz=RATE_HZ)
    other = montecarlo.run_montecarlo(config, base, runs=RUNS, seed=SEED + 1, rate_hz=RATE_HZ)

    def numbers(r: montecarlo.MonteCarloResult) -> str:
        doc = montecarlo_report.to_json_dict(r)
        del doc['timings_s']  # wall times are the only thing allowed to differ
        return json.dumps(doc, sort_keys=True)

    assert numbers(again) == numbers(result)
    a, b = montecarlo_report.export_arrays(result), montecarlo_report.export_arrays(again)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k
    assert numbers(other) != numbers(result)
    c = montecarlo_report.export_arrays(other)
    assert not np.array_equal(c['accel'], a['accel'])
    assert np.array_equal(c['euler_true_deg'], a['euler_true_deg'])  # launch is not dispersed


def test_one_thread_gives_the_threaded_numbers_to_the_bit(
        result: montecarlo.MonteCarloResult, config: LaunchConfig,
        base: est.EstimatorParams) -> None:
    """Check: the runs spread over threads (the default) give exactly one thread's numbers."""
    one = montecarlo.run_montecarlo(config, base, runs=RUNS, seed=SEED, rate_hz=RATE_HZ,
                                    parallel=False)
    a, b = montecarlo_report.export_arrays(result), montecarlo_report.export_arrays(one)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k
    for m in result.methods:
        assert result.outputs[m].state.data.tobytes() == one.outputs[m].state.data.tobytes()
    assert result.tables == one.tables


def test_benchmark_times_every_method_and_the_vqf_peer(base: est.EstimatorParams) -> None:
    """Check the benchmark on a tiny Monte Carlo: every figure there, threads agree, vqf."""
    bench = montecarlo.benchmark(_config(1.0), base, runs=4, seed=SEED, rate_hz=RATE_HZ,
                                 ref_runs=2)
    assert bench['runs'] == 4 and bench['samples'] == 101 and bench['threads'] >= 1
    assert set(bench['methods']) == set(est.METHODS)
    assert bench['table2_s'] >= bench['data_s'] + bench['estimators_s'] > 0.0
    assert bench['estimators_1thread_s'] == pytest.approx(
        sum(e['run_1thread_s'] for e in bench['methods'].values()))
    assert bench['estimators_serial_s'] == pytest.approx(
        sum(e['run_serial_s'] for e in bench['methods'].values()))
    for m, e in bench['methods'].items():
        assert e['threads_identical'], m
        assert e['samples_per_s'] == pytest.approx(4 * 101 / e['run_s'])
        assert e['samples_per_s_1thread'] == pytest.approx(4 * 101 / e['run_1thread_s'])
        assert e['samples_per_s_serial'] == pytest.approx(4 * 101 / e['run_serial_s'])
        assert e['ref_max_abs_diff_deg'] == 0.0, m
    assert bench['vqf']['samples_per_s'] == pytest.approx(4 * 101 / bench['vqf']['run_s'])
    text = montecarlo_report.format_benchmark(bench)
    assert 'Table 2 end to end' in text and '\nvqf ' in text and ' NO ' not in text


def test_npz_shapes_and_frames(result: montecarlo.MonteCarloResult,
                               exported: dict[str, np.ndarray]) -> None:
    """Check: the export has the documented shapes and the ROS FLU/ENU frames."""
    samples = result.t.size
    assert exported['t'].shape == (samples,)
    for name in ('accel', 'gyro', 'euler_true_deg') + tuple(
            f'euler_{m}_deg' for m in est.METHODS):
        assert exported[name].shape == (RUNS, samples, 3), name
    assert exported['q_true'].shape == (RUNS, samples, 4)
    # Steady, nearly level at the end: an FLU accelerometer reads about +g on z.
    last = exported['accel'][:, -1]
    assert np.all(np.abs(last[:, 2] - G0) < 0.1)
    assert np.all(np.abs(last[:, :2]) < 0.5)
    np.testing.assert_array_equal(exported['gyro'][..., 0], result.data.omega_meas[..., 0])
    np.testing.assert_array_equal(exported['gyro'][..., 1:], -result.data.omega_meas[..., 1:])
    np.testing.assert_allclose(np.linalg.norm(exported['q_true'], axis=-1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(exported['euler_true_deg'], np.degrees(result.data.euler))
    # q_true is body FLU -> world ENU of the same attitude.
    back = frames.quat_to_euler(frames.q_enu_flu_to_ned_frd(exported['q_true']))
    err = frames.wrap_angle(back - result.data.euler)
    assert np.max(np.abs(err)) < 1e-9


def test_table_rms_equals_recomputation(result: montecarlo.MonteCarloResult,
                                        exported: dict[str, np.ndarray]) -> None:
    """Check: every RMS of the table follows from the exported arrays alone."""
    t = exported['t']
    for m in est.METHODS:
        err = (exported[f'euler_{m}_deg'] - exported['euler_true_deg'] + 180.0) % 360.0 - 180.0
        for i, axis in enumerate(metrics.AXES):
            tab = result.tables[m][axis]
            e = err[..., i]
            assert tab['rms'] == pytest.approx(np.sqrt(np.nanmean(e ** 2)), rel=1e-9, abs=1e-12)
            for name, (lo, hi) in metrics.PHASES.items():
                sel = (t >= lo) & (t < hi)
                assert tab['phases'][name] == pytest.approx(
                    np.sqrt(np.nanmean(e[:, sel] ** 2)), rel=1e-9, abs=1e-12)
            per_run = np.sqrt(np.nanmean(e ** 2, axis=1))
            assert tab['run_rms_std'] == pytest.approx(np.std(per_run), rel=1e-9, abs=1e-12)
    # The accelerometer is fooled by the launch accelerations: pitch far worse in the transient.
    acc = result.tables['accel']['pitch']['phases']
    assert acc['transient'] > 3.0 * acc['steady']


def test_invalid_samples_are_excluded(result: montecarlo.MonteCarloResult,
                                      base: est.EstimatorParams) -> None:
    """Check: samples before an accel_window initialisation are NaN, counted, not scored."""
    p = dataclasses.replace(base, init_mode='accel_window')
    outputs, errs, tables, invalid, _ = montecarlo.run_estimators(result.data, {'weighted': p})
    valid = outputs['weighted'].valid
    assert 0 < invalid['weighted'] == np.count_nonzero(~valid) < valid.size
    assert np.all(np.isnan(errs['weighted'][~valid]))
    e = errs['weighted'][..., 0]
    assert tables['weighted']['roll']['rms'] == pytest.approx(np.sqrt(np.mean(e[valid] ** 2)))


def test_params_by_method(base: est.EstimatorParams) -> None:
    """Check: a base set is specialised per method; a mapping must cover every method."""
    got = montecarlo.params_by_method(base)
    assert tuple(got) == est.METHODS and all(got[m].method == m for m in est.METHODS)
    both = montecarlo.params_by_method(base, montecarlo.DEFAULT_METHODS)
    assert tuple(both) == est.METHODS + ('weighted_eq8',)
    eq8 = both['weighted_eq8']
    assert eq8.method == 'weighted' and eq8.weighted_gyro == 'independent'
    assert both['weighted'].weighted_gyro == base.weighted_gyro
    assert dataclasses.replace(eq8, weighted_gyro=base.weighted_gyro) == both['weighted']
    # A variant takes its method's parameters from a mapping, overrides applied.
    tuned = dataclasses.replace(base, weighted_rate_threshold=0.2)
    got = montecarlo.params_by_method({'weighted': tuned}, ('weighted_eq8',))
    assert got['weighted_eq8'].weighted_rate_threshold == 0.2
    assert got['weighted_eq8'].weighted_gyro == 'independent'
    with pytest.raises(ValueError, match='improved'):
        montecarlo.params_by_method({'gyro': base}, ('gyro', 'improved'))
    with pytest.raises(ValueError, match='unknown'):
        montecarlo.params_by_method(base, ('kalman',))


def test_format_table(result: montecarlo.MonteCarloResult) -> None:
    """Check: the text table is Table 2 shaped, with the paper's numbers and our own."""
    text = montecarlo_report.format_table(result)
    lines = text.splitlines()
    roll = next(line for line in lines if line.startswith('Roll'))
    pitch = next(line for line in lines if line.startswith('Pitch'))
    for number in ('[1.8132]', '[1.5272]', '[0.4411]'):
        assert number in roll
    for number in ('[5.9502]', '[9.4456]', '[0.7421]'):
        assert number in pitch
    assert f'{result.tables["improved"]["pitch"]["rms"]:.4f}' in pitch
    header = next(line for line in lines if line.strip().startswith('accel'))
    for m in montecarlo.DEFAULT_METHODS:
        assert m in header
    # weighted_eq8 is compared with the paper's proposed scheme too.
    assert roll.count('[0.4411]') == 2 and pitch.count('[0.7421]') == 2
    assert 'transient' in text and 'p95' in text
    assert f'random noise {result.gyro_noise_reading}' in lines[0] and 'last sample' in text


def test_with_noise_reading(config: LaunchConfig) -> None:
    """Check: both sensors are set to the reading, nothing else changes, a bad one is refused."""
    cfg = montecarlo.with_noise_reading(config, 'per_run')
    assert cfg.imu.gyro_noise_reading == cfg.imu.accel_noise_reading == 'per_run'
    assert dataclasses.replace(cfg.imu, gyro_noise_reading=config.imu.gyro_noise_reading,
                               accel_noise_reading=config.imu.accel_noise_reading) == config.imu
    assert (cfg.vehicle, cfg.scenario, cfg.autopilot) == (
        config.vehicle, config.scenario, config.autopilot)
    with pytest.raises(ValueError, match='unknown noise reading'):
        montecarlo.with_noise_reading(config, 'per_flight')


def _under(config: LaunchConfig, base: est.EstimatorParams,
           reading: str) -> montecarlo.MonteCarloResult:
    return montecarlo.run_montecarlo(montecarlo.with_noise_reading(config, reading), base,
                                     runs=RUNS, seed=SEED, rate_hz=RATE_HZ)


@pytest.fixture(scope='module')
def per_run(config: LaunchConfig, base: est.EstimatorParams) -> montecarlo.MonteCarloResult:
    """Return the small Monte Carlo with the random noise read once per run."""
    return _under(config, base, 'per_run')


@pytest.fixture(scope='module')
def per_sample(config: LaunchConfig, base: est.EstimatorParams) -> montecarlo.MonteCarloResult:
    """Return the small Monte Carlo with the random noise read as white noise."""
    return _under(config, base, 'per_sample')


def test_per_run_reading_drifts_the_gyro(per_sample: montecarlo.MonteCarloResult,
                                         per_run: montecarlo.MonteCarloResult) -> None:
    """Check: a constant 0.25 deg/s offset per run makes gyro-only drift, weighted does not."""
    assert (per_run.gyro_noise_reading, per_run.accel_noise_reading) == ('per_run', 'per_run')
    # Same trajectory, same bias/scale/misalignment draws: only the noise term differs.
    np.testing.assert_array_equal(per_run.data.f_true, per_sample.data.f_true)
    end_white = montecarlo.rms_at_end(per_sample)['gyro']
    end_run = montecarlo.rms_at_end(per_run)['gyro']
    # 0.25 deg/s held for 8 s is 2 deg per axis (1-sigma); white noise integrates to 0.07 deg.
    for axis in metrics.AXES:
        assert end_run[axis] > 3.0 * end_white[axis]
        assert 0.5 < end_run[axis] < 8.0
        # The accelerometer-weighted blend is not fooled by the gyro offset at the end.
        assert per_run.tables['weighted'][axis]['phases']['steady'] < 0.5 * (
            per_run.tables['gyro'][axis]['phases']['steady'])
    text = montecarlo_report.format_readings({'per_sample': per_sample, 'per_run': per_run})
    assert 'per_sample' in text and 'per_run' in text and '5.9502' in text
    row = next(line for line in text.splitlines() if line.startswith('gyro') and 'roll' in line)
    assert f'{per_sample.tables["gyro"]["roll"]["rms"]:.4f}' in row
    assert f'{per_run.tables["gyro"]["roll"]["rms"]:.4f}' in row
    assert f'{end_run["roll"]:.4f}' in row


def test_rms_at_end_is_the_last_sample(result: montecarlo.MonteCarloResult) -> None:
    """Check: rms_at_end is the RMS across runs of the last sample's error."""
    end = montecarlo.rms_at_end(result)
    for m, err in result.errors_deg.items():
        for k, axis in enumerate(metrics.AXES):
            assert end[m][axis] == pytest.approx(np.sqrt(np.mean(err[:, -1, k] ** 2)))


def test_error_budget_isolates_terms(base: est.EstimatorParams) -> None:
    """Check: no sensor error leaves the gyro exact; 'all' equals the plain Monte Carlo."""
    cfg = _config(1.5)
    budget = montecarlo.error_budget(cfg, base, runs=3, seed=2, rate_hz=RATE_HZ,
                                     methods=('gyro', 'accel'),
                                     terms=('gyro_bias', 'accel_noise'))
    assert list(budget['rms_deg']) == ['none', 'gyro_bias', 'accel_noise', 'all']
    rms = budget['rms_deg']
    assert rms['none']['gyro']['roll'] < 0.05
    assert rms['gyro_bias']['gyro']['roll'] > rms['none']['gyro']['roll']
    assert rms['accel_noise']['gyro'] == rms['none']['gyro']  # gyro blind to the accelerometer
    plain = montecarlo.run_montecarlo(cfg, base, runs=3, seed=2, rate_hz=RATE_HZ,
                                      methods=('gyro', 'accel'))
    for m in ('gyro', 'accel'):
        assert rms['all'][m]['pitch'] == pytest.approx(plain.tables[m]['pitch']['rms'])
    assert 'gyro_bias' in montecarlo_report.format_budget(budget)
    assert budget['gyro_noise_reading'] == cfg.imu.gyro_noise_reading


def test_error_budget_keeps_the_noise_reading(base: est.EstimatorParams) -> None:
    """Check: under per_run the gyro noise case is an offset, worse than white noise."""
    cfg = _config(3.0)
    kw = {'runs': 4, 'seed': 2, 'rate_hz': RATE_HZ, 'methods': ('gyro',),
          'terms': ('gyro_noise',)}
    white = montecarlo.error_budget(montecarlo.with_noise_reading(cfg, 'per_sample'), base, **kw)
    held = montecarlo.error_budget(montecarlo.with_noise_reading(cfg, 'per_run'), base, **kw)
    assert held['gyro_noise_reading'] == 'per_run'
    assert held['rms_deg']['none'] == white['rms_deg']['none']
    assert (held['rms_deg']['gyro_noise']['gyro']['roll']
            > 2.0 * white['rms_deg']['gyro_noise']['gyro']['roll'])
    assert 'per_run' in montecarlo_report.format_budget(held).splitlines()[0]


def _is_png(path: Path) -> bool:
    data = path.read_bytes()
    return data[:8] == PNG_SIGNATURE and len(data) > 10_000


def test_cli_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Check: the command writes json, figures and npz, and refuses to overwrite them."""
    js, npz, plots = tmp_path / 'mc.json', tmp_path / 'mc.npz', tmp_path / 'plots'
    argv = ['montecarlo', '--runs', '4', '--seed', '3', '--duration', '7',
            '--noise-reading', 'per_sample',
            '--json', str(js), '--export', str(npz), '--plots', str(plots)]
    assert cli.main(argv) == 0
    out = capsys.readouterr()
    assert 'Table 2' in out.out and '[9.4456]' in out.out
    assert 'simulating 4 launches' in out.err
    doc = json.loads(js.read_text())
    assert doc['runs'] == 4 and doc['seed'] == 3 and doc['duration_s'] == pytest.approx(7.0)
    assert set(doc['rms_deg']) == set(montecarlo.DEFAULT_METHODS)
    assert doc['noise_reading'] == {'gyro': 'per_sample', 'accel': 'per_sample'}
    assert 'by_noise_reading' not in doc
    assert Path(doc['config_files']['launch_sim']).name == 'launch_sim.yaml'
    with np.load(npz) as data:
        assert data['accel'].shape == (4, 701, 3)
    names = sorted(p.name for p in plots.iterdir())
    assert names == ['fig10_mean.png', 'fig10b_rms_over_time.png', 'fig5_accel.png',
                     'fig6_gyro.png', 'fig7_complementary.png', 'fig8_weights.png',
                     'fig9_weighted.png']
    assert all(_is_png(plots / n) for n in names)

    before = js.read_bytes(), npz.read_bytes()
    assert cli.main(argv[:-2]) != 0
    err = capsys.readouterr().err
    assert 'already exists' in err and '--force' in err
    assert (js.read_bytes(), npz.read_bytes()) == before  # untouched
    assert cli.main(['montecarlo', '--runs', '2', '--seed', '4', '--duration', '2',
                     '--json', str(js), '--force']) == 0
    assert json.loads(js.read_text())['runs'] == 2
    assert not list(tmp_path.glob('.*.tmp'))  # atomic writes leave no temporary file


def test_cli_noise_reading_both(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Check: both readings run, print side by side, and land in the JSON and figure folders."""
    js, plots = tmp_path / 'mc.json', tmp_path / 'plots'
    # 2 s of launch: what is checked here is the layout of the output, not the numbers.
    assert cli.main(['montecarlo', '--runs', '3', '--seed', '3', '--duration', '2',
                     '--json', str(js), '--plots', str(plots), '--budget', '--budget-runs',
                     '2']) == 0
    out = capsys.readouterr().out
    assert out.count('Table 2: RMS attitude error') == 2
    assert 'random noise per_sample' in out and 'random noise per_run' in out
    assert "Table 2 under each reading of Table 1's random noise" in out
    assert out.count('Error budget') == 2
    doc = json.loads(js.read_text())
    by = doc['by_noise_reading']
    primary = _config(2.0).imu.gyro_noise_reading  # the shipped config's reading comes first
    assert list(by) == [primary] + [r for r in ('per_sample', 'per_run') if r != primary]
    assert by['per_run']['noise_reading'] == {'gyro': 'per_run', 'accel': 'per_run'}
    assert doc['rms_deg'] == by[primary]['rms_deg']  # top level: the primary reading
    assert by['per_run']['rms_deg'] != by['per_sample']['rms_deg']
    assert by['per_run']['error_budget']['gyro_noise_reading'] == 'per_run'
    assert doc['error_budget'] == by[primary]['error_budget']
    for reading in ('per_sample', 'per_run'):
        assert _is_png(plots / reading / 'fig6_gyro.png')
        assert _is_png(plots / reading / 'fig10_mean.png')
    with pytest.raises(SystemExit):
        cli.main(['montecarlo', '--runs', '2', '--noise-reading', 'per_flight'])


def test_core_montecarlo_imports_no_report_module() -> None:
    """Check: the numerics import neither report module, and both reports share one Table 2."""
    code = ('import sys; import auv_attitude.core.analysis.montecarlo; '
            'print(sorted(m for m in sys.modules if m.startswith("auv_attitude") '
            'and not m.startswith("auv_attitude.core")))')
    out = subprocess.run([sys.executable, '-c', code], check=True, capture_output=True,
                         text=True).stdout
    assert out.strip() == "['auv_attitude']"
    from auv_attitude.core.analysis import paper
    from auv_attitude.report import evaluation_report as report
    assert report.PAPER_TABLE2 is paper.PAPER_TABLE2 is montecarlo_report.PAPER_TABLE2
    assert montecarlo_report.to_json_dict.__module__ == 'auv_attitude.report.montecarlo_report'
    assert not hasattr(montecarlo, 'format_table') and not hasattr(montecarlo, 'PAPER_TABLE2')
