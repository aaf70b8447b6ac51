# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The orientation covariance follows the estimator's state and brackets the actual errors."""

import dataclasses
import math

from auv_attitude.apps.runner import config_file
from auv_attitude.bench import covariance_check
from auv_attitude.core.analysis import metrics, montecarlo
from auv_attitude.core.estimation import attitude_covariance, estimators
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.core.params import load_parameter_file
from auv_attitude.core.simulation import dataset
from auv_attitude.ros.node_params import estimator_file_params
import numpy as np
import pytest

G = 9.80665
RATE = 100.0


#: The shipped launch's sensor (Table 1, its random noise read per run: launch_sim's reading), as
#: its profile describes it: the estimator is told the sensor it runs on.
SENSOR = estimators.load_profile(config_file('sensors/table1_per_run.yaml'))


def _params(method: str, **kw) -> estimators.EstimatorParams:
    base = estimator_file_params(
        load_parameter_file(config_file('attitude_estimator.yaml'), 'attitude_estimator'),
        launch=True)[0]
    return dataclasses.replace(base, method=method, **{**SENSOR, **kw})


def _feed(stream, f_flu, w_flu, seconds: float, start_ns: int = 0) -> np.ndarray:
    """Feed constant samples at RATE; return the (9,) covariance after the last one."""
    n = int(round(seconds * RATE))
    for k in range(n + 1):
        res = stream.process(start_ns + int(round(k * 1e9 / RATE)), np.asarray(f_flu, float),
                             np.asarray(w_flu, float))
        assert res is not None
    return stream.orientation_covariance()


@pytest.fixture(scope='module')
def launches():
    """Ten per-run launches of the shipped sensor (20 s: the steady phase converges)."""
    cfg = dataset.LaunchConfig.from_flat(
        load_parameter_file(config_file('launch_sim.yaml'), 'launch_sim'))
    cfg = montecarlo.with_noise_reading(cfg, 'per_run')
    return dataset.make_launch_data(cfg, rate_hz=RATE, runs=10, seed=5)


@pytest.fixture(scope='module')
def tables(launches):
    """Check the covariance of three methods on the launches."""
    return {m: covariance_check.check(launches, _params(m))
            for m in ('gyro', 'weighted', 'improved')}


def test_enu_axes_are_the_ned_axes_swapped_and_up_is_down():
    """A variance about north (NED x) is about ENU y; the down/up term keeps its variance."""
    cov = np.diag([4.0, 1.0, 9.0])
    cov[0, 2] = cov[2, 0] = 0.5
    enu = attitude_covariance.ned_to_enu_covariance(cov)
    assert np.allclose(np.diag(enu), [1.0, 4.0, 9.0])
    assert enu[1, 2] == pytest.approx(-0.5)
    assert np.allclose(attitude_covariance.ned_to_enu_covariance(enu), cov)


def test_gyro_only_at_rest_grows_as_the_bias_and_the_random_walk_say():
    """Level, no rotation: sigma^2 = init^2 + bias^2 t^2 + N^2 t on every axis."""
    p = _params('gyro', **estimators.load_profile(config_file('sensors/table1_per_sample.yaml')))
    stream = StreamEstimator(p, GuardParams())
    t = 5.0
    cov = _feed(stream, [0.0, 0.0, G], [0.0, 0.0, 0.0], t).reshape(3, 3)
    want = (p.init_attitude_sigma ** 2 + (p.sensor_gyro_turn_on_bias * t) ** 2
            + p.sensor_gyro_noise_density ** 2 * t)
    assert np.allclose(np.diag(cov), want, rtol=1e-6)
    assert np.allclose(cov - np.diag(np.diag(cov)), 0.0, atol=1e-12)


def test_accel_only_pitch_sigma_is_the_surge_tilt_and_a_low_norm_adds_nothing():
    """A forward 2 m/s^2 on a level vehicle: pitch sigma about atan(2 / g); norm < g: floor."""
    p = _params('accel')
    floor = math.hypot(p.sensor_accel_misalignment, p.sensor_accel_bias / G)
    surge = StreamEstimator(p, GuardParams())
    cov = _feed(surge, [2.0, 0.0, G], [0.0, 0.0, 0.0], 0.2).reshape(3, 3)
    # Level, yaw 0 (north): pitch is about NED east = ENU x; roll about north = ENU y.
    # The norm excess less three noise sigmas: a little under the 2 m/s^2.
    assert math.sqrt(cov[0, 0]) == pytest.approx(math.atan(2.0 / G), rel=0.1)
    assert math.sqrt(cov[0, 0]) > 10.0 * floor
    assert math.sqrt(cov[1, 1]) == pytest.approx(floor, rel=0.05)
    heave = StreamEstimator(p, GuardParams())
    cov = _feed(heave, [0.0, 0.0, G - 1.0], [0.0, 0.0, 0.0], 0.2).reshape(3, 3)
    assert math.sqrt(cov[0, 0]) == pytest.approx(floor, rel=0.05)


def test_a_restart_starts_the_covariance_over_and_an_accel_window_leaves_yaw_unknown():
    """After a backwards jump the covariance is that of the start; from rest yaw is unknown."""
    p = _params('weighted')
    stream = StreamEstimator(p, GuardParams())
    first = _feed(stream, [0.0, 0.0, G], [0.0, 0.0, 0.0], 0.0)
    later = _feed(stream, [0.0, 0.0, G], [0.0, 0.0, 0.0], 3.0, start_ns=10_000_000)
    assert later[8] > 10.0 * first[8]
    again = _feed(stream, [0.0, 0.0, G], [0.0, 0.0, 0.0], 0.0, start_ns=0)  # a restart
    assert np.allclose(again, first)
    rest = StreamEstimator(_params('weighted', init_mode='accel_window'), GuardParams())
    cov = _feed(rest, [0.0, 0.0, G], [0.0, 0.0, 0.0], 3.0)
    assert cov[8] > attitude_covariance.YAW_UNKNOWN * 0.99
    assert cov[0] < 1e-3


@pytest.mark.parametrize('method', estimators.METHODS)
def test_the_covariance_is_finite_positive_definite_and_yaw_largest(launches, method):
    """Every sample of a launch: finite, symmetric, positive definite; yaw the largest."""
    _, _, cov = covariance_check.stream_run(_params(method), launches.t, launches.f_meas[0],
                                            launches.omega_meas[0])
    assert np.all(np.isfinite(cov))
    assert np.allclose(cov, np.transpose(cov, (0, 2, 1)))
    assert np.all(np.linalg.eigvalsh(cov) > 0.0)
    late = launches.t >= 6.0
    tilt = np.maximum(cov[late, 0, 0], cov[late, 1, 1])
    if method in ('gyro', 'complementary'):  # (almost) no correction: yaw drifts as tilt
        assert np.all(cov[late, 2, 2] > 0.3 * tilt)
    else:  # the tilt is corrected, yaw never: yaw is the largest in the steady phase
        assert np.all(cov[late, 2, 2] > 2.0 * tilt)


@pytest.mark.parametrize('method', ('gyro', 'weighted', 'improved'))
def test_the_reported_sigma_is_within_3x_of_the_actual_error_per_phase(tables, method):
    """Per phase and axis the RMS sigma and the RMS error are within a factor of 3."""
    table = tables[method]
    for phase in metrics.PHASES:
        for axis in metrics.AXES:
            ratio = table[phase][axis]['ratio']
            assert 1.0 / 3.0 <= ratio <= 3.0, (phase, axis, table[phase][axis])


@pytest.mark.parametrize('method', ('weighted', 'improved'))
def test_the_sigma_is_larger_in_the_high_maneuver_than_in_the_steady_phase(tables, method):
    """The transient (gated accelerometer) reports more than the steady phase."""
    table = tables[method]
    for axis in metrics.AXES:
        transient, steady = table['transient'][axis], table['steady'][axis]
        assert transient['sigma'] > steady['sigma'], axis
        assert transient['peak_sigma'] > 1.5 * steady['sigma'], axis
