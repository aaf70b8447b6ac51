# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
One simulated launch data set: truth from the vehicle model, measurements from the IMU model.

This is what the ``launch_sim`` node publishes, what the Monte Carlo feeds to the estimators and
what the plots draw, built in one place.  Random streams are split from one seed so that turning
launch dispersions on or off does not change the sensor-error draws (common random numbers
across estimators and settings).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from auv_attitude.core.simulation import imu_model, mag_model, vehicle
import numpy as np


@dataclasses.dataclass(frozen=True)
class LaunchConfig:
    """Everything that defines a launch: vehicle, scenario, autopilot, IMU and magnetometer."""

    vehicle: Any
    scenario: Any
    autopilot: Any
    imu: Any
    mag: Any = mag_model.MagSpec()

    @classmethod
    def from_flat(cls, flat: Mapping[str, Any]) -> 'LaunchConfig':
        """
        Build and validate a configuration from flat dotted parameter names.

        :param flat: e.g. the ``ros__parameters`` of config/launch_sim.yaml, flattened.
        :return: the configuration.
        :raises auv_attitude.core.params.ConfigError: naming the offending parameter.
        """
        veh, scen, ap = vehicle.load_config(flat)
        return cls(vehicle=veh, scenario=scen, autopilot=ap, imu=imu_model.load_imu_spec(flat),
                   mag=mag_model.load_mag_spec(flat))


@dataclasses.dataclass(frozen=True)
class LaunchData:
    """
    Sampled truth and measurements of N launches (leading axis = run), NED/FRD frames.

    Arrays: ``t`` (S,) s from IMU power-on; ``q_ned_frd`` (R, S, 4) xyzw; ``euler`` (R, S, 3)
    roll, pitch, yaw rad (ZYX); ``p_ned`` (R, S, 3) m; ``f_true`` and ``f_meas`` (R, S, 3)
    specific force at the IMU, m/s^2, FRD; ``omega_true`` (what an error-free gyro reads:
    with ``imu.gyro_sampling: interval_mean`` the mean rate over the interval ending at the
    sample) and ``omega_meas`` (R, S, 3) rad/s, FRD; ``accel_var``, ``gyro_var`` (3,)
    per-sample noise variances.  With a magnetometer (``mag.enabled``): ``mag`` (R, S, 3)
    its readings, tesla, FRD, hard and soft iron in them, NaN on the IMU rows without a
    magnetometer sample; ``mag_t`` (S,) the time of the sample in each row, s (NaN without);
    ``mag_var`` (3,) T^2 its noise variance; ``mag_errors`` the per-run draws
    (:class:`~auv_attitude.core.simulation.mag_model.MagErrors`); all None without one.
    """

    t: np.ndarray
    q_ned_frd: np.ndarray
    euler: np.ndarray
    p_ned: np.ndarray
    f_true: np.ndarray
    f_meas: np.ndarray
    omega_true: np.ndarray
    omega_meas: np.ndarray
    accel_var: np.ndarray
    gyro_var: np.ndarray
    trajectory: Any
    mag: np.ndarray | None = None
    mag_t: np.ndarray | None = None
    mag_var: np.ndarray | None = None
    mag_errors: Any = None

    def mag_calibrated(self) -> np.ndarray | None:
        """
        Return the magnetometer readings with their iron removed (a perfect calibration).

        :return: (R, S, 3) tesla, FRD, NaN rows kept; None without a magnetometer.
        """
        if self.mag is None:
            return None
        return mag_model.remove_iron(self.mag, self.mag_errors)


def make_launch_data(config: LaunchConfig, *, rate_hz: float, runs: int, seed: int,
                     disperse: bool = False, sensor_errors: bool = True) -> LaunchData:
    """
    Simulate ``runs`` launches and their IMU measurements.

    :param config: vehicle, scenario, autopilot and IMU configuration.
    :param rate_hz: IMU sample rate, Hz.
    :param runs: number of runs R (>= 1).
    :param seed: seed of all random draws; the same seed gives bit-identical data.
    :param disperse: draw launch dispersions per run (else every run flies the same launch).
    :param sensor_errors: apply the IMU error model (else measurements equal the truth; the
        magnetometer then has no iron and no noise, its disturbances stay as configured).
    :return: the data set.
    """
    root = np.random.SeedSequence(int(seed))
    rng_launch, rng_errors, rng_noise = (np.random.default_rng(s) for s in root.spawn(3))
    sim_runs = runs if disperse else 1
    traj = vehicle.simulate(config.vehicle, config.scenario, config.autopilot, rate_hz=rate_hz,
                            runs=sim_runs, rng=rng_launch, disperse=disperse)
    shape = (runs,) + traj.f_frd.shape[1:]
    f_true = imu_model.lever_arm_specific_force(traj.f_frd, traj.omega_frd, traj.omega_dot_frd,
                                                config.imu.r_imu)
    f_true = np.broadcast_to(f_true, shape)
    # What an error-free gyro reads (imu.gyro_sampling), not the instant rate.
    omega_true = np.broadcast_to(imu_model.sampled_rate(
        traj.q_ned_frd, traj.omega_frd, rate_hz, config.imu.gyro_sampling), shape)
    accel_var, gyro_var = imu_model.noise_covariance(config.imu, rate_hz)
    if sensor_errors:
        errors = imu_model.draw_errors(config.imu, runs, rng_errors, rate_hz=rate_hz)
        f_meas, omega_meas = imu_model.measure(config.imu, errors, f_true, omega_true, rng_noise)
    else:
        f_meas, omega_meas = f_true.copy(), omega_true.copy()
    mag = magnetometer(config.mag, traj, runs=runs, seed=seed, sensor_errors=sensor_errors)
    return LaunchData(
        t=traj.t,
        q_ned_frd=np.broadcast_to(traj.q_ned_frd, (runs,) + traj.q_ned_frd.shape[1:]),
        euler=np.broadcast_to(traj.euler, shape),
        p_ned=np.broadcast_to(traj.p_ned, shape),
        f_true=f_true, f_meas=f_meas, omega_true=omega_true, omega_meas=omega_meas,
        accel_var=accel_var, gyro_var=gyro_var, trajectory=traj, **mag)


def magnetometer(spec: mag_model.MagSpec, trajectory: vehicle.Trajectory, *, runs: int,
                 seed: int, sensor_errors: bool = True) -> dict[str, Any]:
    """
    Sample the magnetometer over simulated launches (the ``mag`` fields of :class:`LaunchData`).

    Its draws come from the seed's own streams (the fourth and fifth children of the seed's
    ``SeedSequence``; the launch and the IMU take the first three), so a magnetometer on or
    off, or a disturbance switched off, changes no other draw: the same seed with another
    ``spec`` gives the same launches, IMU samples, iron and noise.

    :param spec: the magnetometer spec.
    :param trajectory: the launches (:func:`vehicle.simulate`), 1 or ``runs`` of them.
    :param runs: R.
    :param seed: the data set's seed.
    :param sensor_errors: draw the iron and the noise.
    :return: {'mag', 'mag_t', 'mag_var', 'mag_errors'}, all None when ``spec.enabled`` is off.
    """
    if not spec.enabled:
        return {'mag': None, 'mag_t': None, 'mag_var': None, 'mag_errors': None}
    rng_draws, rng_noise = (np.random.default_rng(s)
                            for s in np.random.SeedSequence(int(seed)).spawn(5)[3:])
    errors = mag_model.draw_mag_errors(spec, runs, rng_draws, sensor_errors=sensor_errors)
    out = mag_model.measure_mag(spec, errors, trajectory.t, trajectory.q_ned_frd,
                                trajectory.p_ned, trajectory.events['motor_start'], rng_noise)
    return {'mag': out.mag_frd, 'mag_t': out.t_mag,
            'mag_var': mag_model.noise_variance(spec) * (1.0 if sensor_errors else 0.0),
            'mag_errors': errors}


def warm() -> float:
    """
    Compile (or load from numba's cache) the simulation: the 6-DOF loop and the IMU model.

    A launch of one run over 0.01 s goes through every compiled function of the simulation.

    :return: seconds it took.
    """
    import time
    t0 = time.perf_counter()
    config = LaunchConfig(vehicle.VehicleParams(), vehicle.ScenarioParams(duration=0.01),
                          vehicle.AutopilotParams(), imu_model.ImuSpec())
    make_launch_data(config, rate_hz=100.0, runs=1, seed=0)
    return time.perf_counter() - t0
