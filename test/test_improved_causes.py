# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
One test per cause of the failures of the former ``improved`` on data nobody tuned it to.

Issue 21: the former filter (an error-state Kalman filter correcting with the gravity
direction, a world-frame low-pass of the specific force from rest, a zero-rate bias update at
rest) walked a motionless tilted IMU off by 2 deg, grew its error on a real AUV cruising with a
good gyro, took a record's initial motion for gyro bias and lost the tilt during fast spins.
Each test below is a short synthetic record with exact truth, run as ``auv-attitude replay
--method improved -p init_mode=accel_window`` runs it (the
:class:`~auv_attitude.core.estimation.stream.StreamEstimator`, the shipped defaults, no sensor
profile), and scored on the inclination error (BROAD's definition) over the 60 s after the
first estimate.  Each failed on the former filter (commit a3cc425, the numbers in the
docstrings) and passes on the present one.  Then: the launch from a launcher with the filter
told its sensor, bad input, and the batch and stream paths.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.apps.runner import config_file
from auv_attitude.core import frames
from auv_attitude.core.analysis import broad_metrics, montecarlo
from auv_attitude.core.estimation import common, kernel
from auv_attitude.core.estimation import estimators as est
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.core.simulation import dataset
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

G = 9.80665
DEG = math.pi / 180.0
FLU = np.array([1.0, -1.0, -1.0])
SHIPPED = est.load_estimator_params(
    {k: v for k, v in load_parameter_file(config_file('attitude_estimator.yaml'),
                                          'attitude_estimator').items()
     if k in {f.name for f in dataclasses.fields(est.EstimatorParams)}})
REPLAY = dataclasses.replace(SHIPPED, method='improved', init_mode='accel_window')


def record(euler_ned: np.ndarray, rate_hz: float, *, gyro_bias=(0.0, 0.0, 0.0),
           gyro_scale: float = 0.0, gyro_noise: float = 0.0, accel_noise: float = 0.0,
           seed: int = 0) -> dict[str, np.ndarray]:
    """
    Return the IMU samples of a trajectory at rest in translation (gravity only).

    :param euler_ned: (N, 3) roll, pitch, yaw rad of the body (FRD in NED).
    :param rate_hz: sample rate, Hz.
    :param gyro_bias: rad/s per FRD axis; ``gyro_scale`` the scale-factor error of every axis;
        ``gyro_noise`` rad/s and ``accel_noise`` m/s^2 per sample (white, seeded).
    :return: {'t_ns', 'f_flu', 'w_flu' (N, 3), 'q_enu_flu' (N, 4) the truth}; each gyro sample
        is the mean rate over the interval that ends at it (a MEMS gyro's, the shipped hold).
    """
    rng = np.random.default_rng(seed)
    q = frames.euler_to_quat(euler_ned)
    rot = Rotation.from_quat(q)
    f = rot.inv().apply([0.0, 0.0, -G])
    w = np.zeros_like(f)
    w[1:] = (rot[:-1].inv() * rot[1:]).as_rotvec() * rate_hz
    w[0] = w[1]
    w = w * (1.0 + gyro_scale) + np.asarray(gyro_bias) + gyro_noise * rng.standard_normal(w.shape)
    f = f + accel_noise * rng.standard_normal(f.shape)
    n = len(q)
    return {'t_ns': np.round(np.arange(n) * 1e9 / rate_hz).astype(np.int64),
            'f_flu': f * FLU, 'w_flu': w * FLU, 'q_enu_flu': frames.q_ned_frd_to_enu_flu(q)}


def replay(rec: dict, params: est.EstimatorParams = REPLAY) -> tuple[np.ndarray, np.ndarray]:
    """Run the stream path over a record; return (q_enu_flu (N, 4), NaN where none; valid)."""
    stream = StreamEstimator(params, GuardParams())
    n = len(rec['t_ns'])
    q = np.full((n, 4), np.nan)
    valid = np.zeros(n, dtype=bool)
    for k in range(n):
        res = stream.process(int(rec['t_ns'][k]), rec['f_flu'][k], rec['w_flu'][k])
        if res is not None and res.valid:
            q[k], valid[k] = res.q_enu_flu, True
    return q, valid


def inclination_after_start(rec: dict, scored: np.ndarray | None = None,
                            params: est.EstimatorParams = REPLAY) -> tuple[float, float]:
    """Return (RMS, peak) inclination error, deg, over the 60 s after the first estimate."""
    q, valid = replay(rec, params)
    assert valid.any(), 'no estimate at all'
    first = int(np.argmax(valid))
    t = rec['t_ns'] * 1e-9
    sel = (t >= t[first]) & (t < t[first] + 60.0)
    assert valid[sel].all(), 'the estimate was lost after it started'
    if scored is not None:
        sel &= scored
    inc, _ = broad_metrics.inclination_heading_deg(q[sel], rec['q_enu_flu'][sel])
    return float(np.sqrt(np.mean(inc ** 2))), float(np.max(inc))


def constant(n: int, roll_deg: float, pitch_deg: float) -> np.ndarray:
    """Return (n, 3) Euler angles of a body held at one attitude."""
    return np.tile(np.radians([roll_deg, pitch_deg, 0.0]), (n, 1))


# --- C1: the tilted rest --------------------------------------------------------------------

def test_c1_a_static_tilt_does_not_walk_world_frame_lowpass_started_in_the_placeholder():
    """
    C1: a motionless IMU at 20 deg roll, exact sensors, 10 s at 200 Hz: peak <= 0.05 deg.

    Cause: the former filter low-passed the specific force in the world frame from the first
    sample, while the attitude was still the level placeholder of the accel_window start: the
    low-pass held gravity tilted by the true tilt, and pulled the estimate from 20.0 to 22.3
    deg after the first estimate (1.92 RMS, 2.27 peak).  Now nothing is low-passed in a frame
    that can be wrong.
    """
    rms, peak = inclination_after_start(record(constant(2000, 20.0, 0.0), 200.0))
    assert peak <= 0.05, (rms, peak)


@pytest.mark.parametrize('roll, pitch', [(20.0, 0.0), (0.0, 45.0), (60.0, 30.0), (-75.0, 10.0),
                                         (5.0, 80.0)])
def test_c1b_a_tilted_rest_with_gyro_bias_stays_within_0_1_deg_rms(roll, pitch):
    """
    C1b (the issue's case): a rest at a tilt up to 80 deg, 0.3 deg/s of gyro bias per axis.

    62 s at 200 Hz, gyro noise 0.005 rad/s and accelerometer noise 0.02 m/s^2 per sample:
    RMS <= 0.1 deg and peak <= 0.3 deg over the 60 s after the first estimate (the former
    filter: 0.39-0.85 RMS, 0.90-2.28 peak; VQF 0.06-0.09 / 0.24-0.34).  Cause: the low-pass
    of C1, and the bias a slowly learning filter lets integrate.
    """
    rec = record(constant(12400, roll, pitch), 200.0, gyro_bias=np.full(3, 0.3 * DEG),
                 gyro_noise=0.005, accel_noise=0.02, seed=21)
    rms, peak = inclination_after_start(rec)
    assert rms <= 0.1 and peak <= 0.3, (rms, peak)


# --- C2: a cruise with a good gyro ------------------------------------------------------------

def test_c2_a_cruise_at_constant_velocity_keeps_its_tilt_rest_detector_took_rates_for_bias():
    """
    C2: a vehicle cruising at constant velocity, pitch +-1 deg over 40 s, exact sensors.

    120 s at 100 Hz (at most 0.16 deg/s of pitch rate): RMS <= 0.1 deg (the former filter
    0.73, VQF 0.22).  Cause: a vehicle at constant velocity reads as at rest, and the former
    zero-rate update took its slow true rates for gyro bias, on all three axes, with the
    variance of one white sample; the wrong bias then integrated into tilt.  Now at rest only
    the bias along gravity is measured, allowing an undetected slow turn, and the horizontal
    bias comes from the zero-velocity measurement.
    """
    t = np.arange(12000) / 100.0
    euler = np.zeros((t.size, 3))
    euler[:, 1] = 1.0 * DEG * np.sin(2.0 * np.pi * t / 40.0)
    rms, peak = inclination_after_start(record(euler, 100.0))
    assert rms <= 0.1, (rms, peak)


# --- C3: a record that starts in motion ------------------------------------------------------

def test_c3_a_record_starting_in_slow_motion_window_mean_rate_taken_as_bias():
    """
    C3: the record starts while the body pitches up at 0.5 deg/s (20 s, then holds 10 deg).

    Exact sensors, 60 s at 100 Hz: RMS <= 0.1 deg (the former filter 3.52, VQF 0.93).  Cause:
    the accel_window start passed the slow pitching as stable and took the window's mean rate
    for the gyro bias, which the rest update then kept.  Now no bias is taken from the window.
    """
    t = np.arange(6000) / 100.0
    euler = np.zeros((t.size, 3))
    euler[:, 1] = np.radians(np.minimum(0.5 * t, 10.0))
    rms, peak = inclination_after_start(record(euler, 100.0))
    assert rms <= 0.1, (rms, peak)


# --- C4: sustained fast rotation -------------------------------------------------------------

def test_c4_a_fast_spin_with_a_gyro_scale_error_keeps_its_tilt_accelerometer_switched_off():
    """
    C4: 5 s at rest, 30 s of roll at 360 deg/s about a horizontal axis, gyro scale -0.3 %.

    IMU at the rotation centre (gravity only), 200 Hz: RMS <= 0.5 deg over the spin and after
    (the former filter 16.2, VQF 2.8).  Cause: the former filter's lever-arm term from the
    instantaneous rate switched the accelerometer off during the whole spin, and its scale
    error was white noise, so it believed the gyro exactly when a scale error accumulates.
    Now the scale factors are states and the rate-proportional error adds coherently with the
    angle turned.
    """
    t = np.arange(8000) / 200.0
    euler = np.zeros((t.size, 3))
    euler[:, 0] = np.where(t < 5.0, 0.0, 2.0 * np.pi * (np.minimum(t, 35.0) - 5.0))
    rec = record(euler, 200.0, gyro_scale=-0.003)
    rms, peak = inclination_after_start(rec, scored=t >= 5.0)
    assert rms <= 0.5, (rms, peak)


# --- C5: a true start in motion ------------------------------------------------------------

def moving_record(euler_ned: np.ndarray, accel_ned: np.ndarray, rate_hz: float, *,
                  gyro_bias=(0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """Return the IMU samples of a trajectory with its acceleration (m/s^2 NED), as record."""
    q = frames.euler_to_quat(euler_ned)
    rot = Rotation.from_quat(q)
    f = rot.inv().apply(accel_ned - np.array([0.0, 0.0, G]))
    w = np.zeros_like(f)
    w[1:] = (rot[:-1].inv() * rot[1:]).as_rotvec() * rate_hz
    w[0] = w[1]
    w = w + np.asarray(gyro_bias)
    return {'t_ns': np.round(np.arange(len(q)) * 1e9 / rate_hz).astype(np.int64),
            'f_flu': f * FLU, 'w_flu': w * FLU, 'q_enu_flu': frames.q_ned_frd_to_enu_flu(q)}


def test_c5_a_true_start_in_a_fast_turn_is_not_held_as_a_launch_for_the_whole_run():
    """
    C5: a vehicle turning at 37 deg/s from the first sample, started at its true attitude.

    2 m/s (1.3 m/s^2 of centripetal acceleration), roll +-20 deg over 7 s, pitch +-15 deg
    over 11 s, a gyro bias of 1 deg/s per axis (within the default sensor's turn-on prior),
    exact otherwise, 80 s at 100 Hz, from the launcher attitude set to the truth: RMS <= 1.5
    deg over 20-60 s (the former filter 5.83, the velocity held restarted at about half the
    Kalman steps).  Cause: from a launcher the velocity was held restarted whenever its
    fluctuation exceeded improved_launch_velocity, at any time of the run; in a fast turn
    the acceleration and the tilt error the unmeasured bias makes read as that fluctuation,
    so the hold came back again and again and the tilt was hardly ever measured.  Now the
    launch ends for good when the fluctuation first falls to that value.
    """
    rate = 100.0
    t = np.arange(8000) / rate
    euler = np.zeros((t.size, 3))
    euler[:, 0] = 20.0 * DEG * np.sin(2.0 * np.pi * t / 7.0 + 0.5)
    euler[:, 1] = 15.0 * DEG * np.sin(2.0 * np.pi * t / 11.0 + 1.0)
    turn = 37.0 * DEG
    euler[:, 2] = turn * t
    accel = np.zeros((t.size, 3))  # centripetal, at 2 m/s along the heading
    accel[:, 0] = -2.0 * turn * np.sin(euler[:, 2])
    accel[:, 1] = 2.0 * turn * np.cos(euler[:, 2])
    rec = moving_record(euler, accel, rate, gyro_bias=np.full(3, 1.0 * DEG))
    roll, pitch, yaw = np.degrees(euler[0])
    true_start = dataclasses.replace(REPLAY, init_mode='launcher', init_roll_deg=roll,
                                     init_pitch_deg=pitch, init_yaw_deg=yaw)
    rms, peak = inclination_after_start(rec, scored=t >= 20.0, params=true_start)
    assert rms <= 1.5, (rms, peak)


# --- the launch, told its sensor --------------------------------------------------------------

@pytest.mark.parametrize('reading', ['per_sample', 'per_run'])
def test_from_a_launcher_improved_told_its_sensor_beats_every_other_method(reading):
    """
    The launch Monte Carlo (20 runs): improved, told the simulated sensor, is the lowest.

    In roll and pitch over the whole run and in the steady phase, against every other
    method, under both readings of Table 1's random noise; and well below its own measured
    failure modes: the same filter told a sensor without cross-axis and misalignment
    description sits at the accelerometer's misalignment floor (0.6-0.75 deg).
    """
    launch = dataset.LaunchConfig.from_flat(
        load_parameter_file(config_file('launch_sim.yaml'), 'launch_sim'))
    launch = montecarlo.with_noise_reading(launch, reading)
    launcher = dataclasses.replace(SHIPPED, init_mode='launcher')  # as every simulated launch
    res = montecarlo.run_montecarlo(launch, launcher, runs=20, seed=20260, rate_hz=100.0,
                                    methods=montecarlo.DEFAULT_METHODS, parallel=False)
    assert res.sensor == montecarlo.sensor_figures(launch.imu, 100.0)
    for axis in ('roll', 'pitch'):
        mine = res.tables['improved'][axis]
        for m in res.methods:
            if m != 'improved':
                theirs = res.tables[m][axis]
                assert mine['rms'] < theirs['rms'], (m, axis)
                assert mine['phases']['steady'] < theirs['phases']['steady'], (m, axis)
        assert mine['phases']['steady'] < 0.55, axis


def test_the_shipped_table1_profiles_are_what_the_monte_carlo_tells():
    """config/sensors/table1_*.yaml describe launch_sim's IMU as the Monte Carlo derives it."""
    launch = dataset.LaunchConfig.from_flat(
        load_parameter_file(config_file('launch_sim.yaml'), 'launch_sim'))
    for reading in montecarlo.NOISE_READINGS:
        spec = montecarlo.with_noise_reading(launch, reading).imu
        want = montecarlo.sensor_figures(spec, 100.0)
        got = est.load_profile(config_file(f'sensors/table1_{reading}.yaml'))
        assert set(got) == set(want)
        for key, value in want.items():
            assert got[key] == pytest.approx(value, rel=1e-3, abs=1e-12), key


@pytest.mark.parametrize('name', ['consumer_mems', 'fog', 'table1_per_sample',
                                  'table1_per_run'])
def test_a_shipped_profile_sets_every_sensor_figure_for_any_node(name, tmp_path):
    """Each profile is a /** parameter file setting each sensor figure, and nothing else."""
    path = config_file(f'sensors/{name}.yaml')
    assert set(load_parameter_file(path, 'any_node_name')) == set(common.SENSOR_FIELDS)
    params = dataclasses.replace(REPLAY, **est.load_profile(path))
    assert params.sensor_gyro_noise_density == est.load_profile(path)[
        'sensor_gyro_noise_density']
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    improved_velocity_floor: 0.1\n')
    with pytest.raises(ConfigError, match='not a sensor figure'):
        est.load_profile(bad)
    bad.write_text('/**:\n  ros__parameters:\n    sensor_gyro_scale_factor: -1.0\n')
    with pytest.raises(ConfigError, match='sensor_gyro_scale_factor'):
        est.load_profile(bad)


# --- bad input, and the two paths --------------------------------------------------------------

PROFILES = ['default', 'table1_per_sample']


def _profile(name: str) -> dict:
    return {} if name == 'default' else est.load_profile(config_file(f'sensors/{name}.yaml'))


@pytest.mark.parametrize('profile', PROFILES)
@pytest.mark.parametrize('mode', est.INIT_MODES)
def test_nan_inf_and_invalid_input_keep_the_output_finite(profile, mode):
    """NaN, inf, a zero or huge specific force, bad dt, masked samples: finite, unit, valid."""
    rec = record(constant(3000, 10.0, -5.0), 100.0, gyro_bias=(0.002, -0.001, 0.003),
                 gyro_noise=0.002, accel_noise=0.01, seed=3)
    f, w = rec['f_flu'] * FLU, rec['w_flu'] * FLU  # FRD
    f[500] = np.nan
    f[501] = 0.0
    f[502] = [1e200, 0.0, 0.0]
    f[600:605] = np.inf
    w[700] = np.nan
    w[701, 2] = -np.inf
    w[702] = [0.0, 1e200, 0.0]
    t = rec['t_ns'] * 1e-9
    t[800] = np.nan
    valid = np.ones(t.size, dtype=bool)
    valid[900:920] = False
    p = dataclasses.replace(SHIPPED, method='improved', init_mode=mode, init_roll_deg=10.0,
                            init_pitch_deg=-5.0, **_profile(profile))
    with np.errstate(all='ignore'):
        out = est.run(p, f[None], w[None], t, valid_input=valid[None])
    for name in ('euler', 'q_ned_frd', 'w_accel', 'bias'):
        assert np.all(np.isfinite(getattr(out, name))), name
    assert np.allclose(np.linalg.norm(out.q_ned_frd, axis=-1), 1.0)
    assert out.valid[0, 1000:].all()
    assert np.all(np.isfinite(out.state.data))
    err = np.degrees(np.abs(frames.wrap_angle(out.euler[0, -1, :2] - np.radians([10.0, -5.0]))))
    assert err.max() < 0.5


@pytest.mark.parametrize('profile', PROFILES)
@pytest.mark.parametrize('mode', est.INIT_MODES)
def test_batch_equals_stream_bit_for_bit_with_every_state_layout(profile, mode):
    """The compiled batch loop and the stream give the same estimates and covariances."""
    rate = 128.0  # 7812500 ns: the stream's dt from the stamps is the batch's to the bit
    t = np.arange(3840) / rate
    euler = np.zeros((t.size, 3))
    euler[:, 0] = 0.6 * np.sin(0.7 * t) * (t > 5.0)
    euler[:, 2] = 0.2 * np.maximum(t - 5.0, 0.0)
    rec = record(euler, rate, gyro_bias=(0.003, 0.002, -0.004), gyro_scale=0.002,
                 gyro_noise=0.002, accel_noise=0.02, seed=4)
    assert np.all(np.diff(rec['t_ns']) == 7812500)
    p = dataclasses.replace(SHIPPED, method='improved', init_mode=mode, **_profile(profile))
    batch = est.run(p, (rec['f_flu'] * FLU)[None], (rec['w_flu'] * FLU)[None], t)
    stream = StreamEstimator(p, GuardParams())
    pose, out = np.empty(7), np.empty(kernel.N_OUT)
    for k in range(t.size):
        res = stream.process(int(rec['t_ns'][k]), rec['f_flu'][k], rec['w_flu'][k])
        assert res.valid == batch.valid[0, k]
        if res.valid:
            out[common.OUTPUT_SLOTS['q_ned_frd']] = batch.q_ned_frd[0, k]
            kernel.enu_pose(out, pose)
            np.testing.assert_array_equal(res.q_enu_flu, pose[:4])
        cov = stream.orientation_covariance().reshape(3, 3)
        assert np.all(np.linalg.eigvalsh(cov) > 0.0)
    assert batch.valid[0, -1]
    np.testing.assert_array_equal(stream.state.data[0], batch.state.data[0])
