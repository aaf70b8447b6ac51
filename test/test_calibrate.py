# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude calibrate``: figures recovered from simulated sensors of known figures.

The sensors are made here with numpy: white noise of density N (a sample of interval dt has
sigma N / sqrt(dt)), flicker noise of coefficient B (two-sided PSD B^2 / (2 pi f): its Allan
deviation is the flat 0.664 B), a rate random walk K (the integral of white noise of density
K: Allan deviation K sqrt(tau / 3)) and a constant turn-on bias.  The Allan deviation's own
scatter sets the bounds: N within 10 % (the -1/2 line is read where thousands of clusters
fit), B within a factor 1.5 (over 18 simulated axes of the test's figures the estimate ranged
0.59-1.18 B: flicker's long cluster times scatter), K within 25 % (0.78-1.08 K over 15), the
means within a few sigma of the mean.  The command runs as a real process on a CSV made here
and on a bag made from it by ``auv-attitude import``; its profile loads with ``load_profile``
and drives replay.
"""

from pathlib import Path
import subprocess
import sys

from auv_attitude.apps import calibrate, imu_log
from auv_attitude.cli import command as cli
from auv_attitude.core.analysis import allan
from auv_attitude.core.estimation import estimators
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
G = 9.80665
#: The simulated gyro (rad/s) and accelerometer (m/s^2) of the end-to-end tests.
GYRO_N, GYRO_B, GYRO_BIAS = 2e-4, 1e-4, np.array([3e-3, -2e-3, 1e-3])
ACCEL_N, ACCEL_BIAS = 1.5e-3, np.array([0.02, -0.01, 0.03])
TILT = np.array([0.1, -0.05, 1.0]) / np.linalg.norm([0.1, -0.05, 1.0])


def run_cli(*args, timeout=120):
    """Run ``auv-attitude`` from this checkout as a process; return the completed process."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def flicker(rng, n: int, dt: float, b: float, k: int = 3) -> np.ndarray:
    """Return (n, k) flicker noise of coefficient ``b`` (two-sided PSD b^2 / (2 pi f))."""
    f = np.fft.rfftfreq(n, dt)
    one_sided = np.zeros_like(f)
    one_sided[1:] = b * b / (np.pi * f[1:])
    amp = np.sqrt(one_sided * n / (2.0 * dt))[:, None]
    spec = amp * (rng.normal(size=(f.size, k)) + 1j * rng.normal(size=(f.size, k))) / np.sqrt(2)
    return np.fft.irfft(spec, n, axis=0)


def sensor(rng, n: int, dt: float, *, white: float, flick: float = 0.0, rrw: float = 0.0,
           bias=0.0) -> np.ndarray:
    """Return (n, 3) samples of white noise, flicker, rate random walk and a constant bias."""
    x = white / np.sqrt(dt) * rng.normal(size=(n, 3)) + bias
    if flick:
        x += flicker(rng, n, dt, flick)
    if rrw:
        x += np.cumsum(rrw * np.sqrt(dt) * rng.normal(size=(n, 3)), axis=0)
    return x


def _log(rng, seconds: float, rate: float, *, flick: float = GYRO_B) -> imu_log.ImuLog:
    n, dt = int(seconds * rate), 1.0 / rate
    gyro = sensor(rng, n, dt, white=GYRO_N, flick=flick, bias=GYRO_BIAS)
    accel = sensor(rng, n, dt, white=ACCEL_N, bias=G * TILT + ACCEL_BIAS)
    t_ns = np.round(np.arange(n) * dt * 1e9).astype(np.int64)
    return imu_log.ImuLog(source=Path('sim'), t_ns=t_ns, omega_flu=gyro, f_flu=accel)


def write_csv(path: Path, log: imu_log.ImuLog, nan_rows=()) -> Path:
    """Write a log as a CSV in the import format (NaN in the gyro of ``nan_rows``)."""
    gyro = log.omega_flu.copy()
    gyro[list(nan_rows), 1] = np.nan
    data = np.column_stack([log.t_ns / 1e9, gyro, log.f_flu])
    np.savetxt(path, data, delimiter=',', fmt=['%.6f'] + ['%.10g'] * 6, comments='',
               header='time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z')
    return path


def test_white_noise_follows_its_line_and_has_no_floor():
    """Check adev = N / sqrt(tau) at every cluster time, N read at 1 s, no floor, no RRW."""
    rng = np.random.default_rng(0)
    dt, n = 0.01, 200_000
    x = sensor(rng, n, dt, white=GYRO_N)
    tau, adev = allan.allan_deviation(x, dt)
    assert tau[0] == dt and tau[-1] <= n * dt / allan.MIN_CLUSTERS
    clusters = n * dt / tau
    # Scatter of one point: about 1 / sqrt(2 (clusters - 1)); 4 sigma.
    assert np.all(np.abs(adev / (GYRO_N / np.sqrt(tau))[:, None] - 1)
                  < 4 / np.sqrt(2 * (clusters - 1))[:, None])
    for i in range(3):
        fit = allan.fit_axis(tau, adev[:, i], n * dt)
        assert abs(fit.noise_density / GYRO_N - 1) < 0.02
        assert fit.white_taus[0] == dt
        assert fit.bias_instability is None and 'not resolvable' in fit.bias_note
        assert fit.rate_random_walk is None and 'not resolvable' in fit.rrw_note
    # A brute-force Allan deviation of one cluster size agrees with the cumulative sums.
    m = 7
    means = np.array([x[k:k + m, 0].mean() for k in range(n - m + 1)])
    brute = np.sqrt(0.5 * np.mean((means[m:] - means[:-m]) ** 2))
    assert allan.allan_deviation(x[:, :1], dt, np.array([m]))[1][0, 0] == pytest.approx(
        brute, rel=1e-9)


def test_flicker_floor_gives_the_bias_instability():
    """Check N within 10 % and B within a factor 1.5 on white noise plus flicker."""
    rng = np.random.default_rng(0)
    dt, seconds = 0.01, 3000.0
    x = sensor(rng, int(seconds / dt), dt, white=GYRO_N, flick=GYRO_B)
    tau, adev = allan.allan_deviation(x, dt)
    for i in range(3):
        fit = allan.fit_axis(tau, adev[:, i], seconds)
        assert abs(fit.noise_density / GYRO_N - 1) < 0.10
        assert fit.bias_instability is not None, fit.bias_note
        assert 1 / 1.5 < fit.bias_instability / GYRO_B < 1.5, fit.bias_note
        assert fit.bias_tau > (GYRO_N / (allan.BIAS_FACTOR * GYRO_B)) ** 2  # past the knee


def test_rate_random_walk_from_the_plus_half_line():
    """Check K within 25 % where the +1/2 slope shows, and its absence in a short record."""
    rng = np.random.default_rng(1)
    dt, seconds, k = 0.01, 2000.0, 2e-4
    x = sensor(rng, int(seconds / dt), dt, white=GYRO_N, rrw=k)
    tau, adev = allan.allan_deviation(x, dt)
    for i in range(3):
        fit = allan.fit_axis(tau, adev[:, i], seconds)
        assert abs(fit.noise_density / GYRO_N - 1) < 0.10
        assert fit.rate_random_walk is not None, fit.rrw_note
        assert abs(fit.rate_random_walk / k - 1) < 0.25, fit.rrw_note
    short = x[:3000]  # 30 s: the white noise only
    tau, adev = allan.allan_deviation(short, dt)
    fit = allan.fit_axis(tau, adev[:, 0], 30.0)
    assert fit.rate_random_walk is None and 'not resolvable' in fit.rrw_note
    assert fit.bias_instability is None and 'less than 100 s' in fit.bias_note


def test_the_turn_on_biases_skipped_samples_stamps_and_motion():
    """Check the means, NaN counted and skipped, non-uniform stamps and motion named."""
    rng = np.random.default_rng(2)
    log = _log(rng, 60.0, 100.0, flick=0.0)
    cal = calibrate.calibrate(log)
    sigma = GYRO_N / np.sqrt(60.0)
    assert np.all(np.abs(cal.gyro.mean - GYRO_BIAS) < 4 * sigma)
    along = np.linalg.norm(G * TILT + ACCEL_BIAS) - G
    assert abs(cal.accel_along - along) < 4 * ACCEL_N / np.sqrt(60.0)
    assert not cal.warnings and 'no bias instability' in cal.notes[0]
    bad = log.omega_flu.copy()
    bad[[10, 20, 30]] = np.nan
    cal = calibrate.calibrate(imu_log.ImuLog(source=Path('sim'), t_ns=log.t_ns,
                                             omega_flu=bad, f_flu=log.f_flu))
    assert cal.samples == len(log) - 3
    assert any('3 samples with a non-finite' in w for w in cal.warnings)
    assert any('non-uniform stamps' in w for w in cal.warnings)  # the three holes
    jitter = log.t_ns + rng.integers(0, 3_000_000, len(log))
    cal = calibrate.calibrate(imu_log.ImuLog(source=Path('sim'), t_ns=np.sort(jitter),
                                             omega_flu=log.omega_flu, f_flu=log.f_flu))
    assert any('non-uniform stamps' in w for w in cal.warnings)
    moving = log.omega_flu.copy()
    moving[2000:4000, 2] += 0.5 * np.sin(np.linspace(0.0, 2 * np.pi, 2000))
    cal = calibrate.calibrate(imu_log.ImuLog(source=Path('sim'), t_ns=log.t_ns,
                                             omega_flu=moving, f_flu=log.f_flu))
    assert [w for w in cal.warnings if w.startswith('motion')] == [
        w for w in cal.warnings if w.startswith('motion: gyro_z')] != []


def test_cli_on_a_csv_writes_a_loadable_profile_and_plot(tmp_path):
    """Check the command as a process: figures against the truth, NaN counted, the PNG."""
    rng = np.random.default_rng(3)
    seconds = 1500.0
    log = _log(rng, seconds, 100.0)
    csv = write_csv(tmp_path / 'rest.csv', log, nan_rows=(100, 5000))
    out = tmp_path / 'imu.yaml'
    res = run_cli('calibrate', csv, '--out', out)
    assert res.returncode == 0, res.stderr
    assert '2 samples with a non-finite gyro or accelerometer value skipped' in res.stdout
    profile = estimators.load_profile(out)
    assert abs(profile['sensor_gyro_noise_density'] / GYRO_N - 1) < 0.10
    assert abs(profile['sensor_accel_noise_density'] / ACCEL_N - 1) < 0.10
    assert 1 / 1.5 < profile['sensor_gyro_bias_instability'] / GYRO_B < 1.5
    assert profile['sensor_gyro_bias_time'] > 1.0
    rms = np.sqrt(np.mean(GYRO_BIAS ** 2))
    assert abs(profile['sensor_gyro_turn_on_bias'] - rms) < 4 * (GYRO_N / np.sqrt(seconds)
                                                                 + GYRO_B)
    along = np.linalg.norm(G * TILT + ACCEL_BIAS) - G
    assert abs(profile['sensor_accel_bias'] - abs(along)) < 4 * ACCEL_N / np.sqrt(seconds)
    assert set(profile) == set(estimators.common.SENSOR_FIELDS) - set(calibrate.NOT_AT_REST)
    text = out.read_text()
    assert text.count('\n/**:\n  ros__parameters:\n') == 1
    assert max(len(line) for line in text.splitlines()) <= calibrate.WIDTH
    assert '# sensor_gyro_scale_factor: not set' in text
    assert 'gyro rate random walk' in text and 'sqrt(2 ln2 / pi)' in text
    png = out.with_suffix('.png')
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_cli_on_an_imported_bag_and_the_profile_drives_replay(tmp_path):
    """Check a bag made by import (--start/--end, --imu-topic) and replay -p of its figures."""
    rng = np.random.default_rng(4)
    csv = write_csv(tmp_path / 'rest.csv', _log(rng, 40.0, 100.0, flick=0.0))
    bag = tmp_path / 'bag'
    assert cli.main(['import', str(csv), '--out', str(bag)]) == 0
    out = tmp_path / 'p.yaml'
    assert cli.main(['calibrate', str(bag), '--out', str(out), '--start', '5', '--end', '35',
                     '--no-plot']) == 0
    assert not out.with_suffix('.png').exists()
    profile = estimators.load_profile(out)
    assert 'sensor_gyro_bias_instability' not in profile  # 30 s: not resolvable
    assert abs(profile['sensor_gyro_noise_density'] / GYRO_N - 1) < 0.10
    assert 'stamps 5.000-34.990 s' in out.read_text()
    items = [w for k, v in profile.items() for w in ('-p', f'{k}={v!r}')]
    assert cli.main(['replay', str(bag), '--out', str(tmp_path / 'replay'), '--no-plots',
                     '--method', 'improved', *items]) == 0
    res = run_cli('calibrate', bag, '--out', tmp_path / 'q.yaml', '--imu-topic', '/nope')
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "no IMU topic '/nope'" in res.stderr


def test_refusals_are_one_line_and_keep_the_users_file(tmp_path):
    """Check a too-short record, an existing --out without --force (kept byte for byte)."""
    rng = np.random.default_rng(5)
    short = write_csv(tmp_path / 'short.csv', _log(rng, 8.0, 100.0, flick=0.0))
    res = run_cli('calibrate', short, '--out', tmp_path / 'p.yaml')
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert 'needs at least 10 s' in res.stderr and not (tmp_path / 'p.yaml').exists()
    csv = write_csv(tmp_path / 'rest.csv', _log(rng, 20.0, 100.0, flick=0.0))
    mine = tmp_path / 'mine.yaml'
    mine.write_bytes(b'# my own profile\n/**:\n  ros__parameters: {}\n')
    before = mine.read_bytes()
    res = run_cli('calibrate', csv, '--out', mine)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert 'already exists' in res.stderr and mine.read_bytes() == before
    assert not mine.with_suffix('.png').exists()
    assert cli.main(['calibrate', str(csv), '--out', str(mine), '--force', '--no-plot']) == 0
    assert mine.read_bytes() != before and 'sensor_gyro_noise_density' in estimators.load_profile(
        mine)
    res = run_cli('calibrate', csv, '--out', tmp_path / 'x.yaml', '--start', '30')
    assert res.returncode == 2 and 'no sample in the window' in res.stderr
