# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The launch simulation's driver: :func:`simulate` R launches and sample them at the IMU rate.

The vehicle is a tube-launched decoy AUV with Fossen's REMUS 100 structure, its events (motor
start, tail-cover separation, fin deployment) and its autopilot.  The parts:

- :mod:`~auv_attitude.core.simulation.vehicle_params`: the vehicle, scenario and autopilot
  parameters and :func:`load_config` (re-exported here);
- :mod:`~auv_attitude.core.simulation.vehicle_model`: the model assembled from them (mass
  matrix, term table, coefficients, autopilot gains);
- :mod:`~auv_attitude.core.simulation.vehicle_dynamics`: the compiled RK4 integration and
  autopilot;
- this module: the checks of the rates (:func:`sample_count`), the Monte Carlo dispersions, the
  initial state and the :class:`Trajectory` the integration's samples make.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError
from auv_attitude.core.simulation.vehicle_dynamics import fly
from auv_attitude.core.simulation.vehicle_model import (autopilot_vector, DEG, N_SC, Plant,
                                                        SC_AUTOPILOT, SC_DEPTH, SC_DT, SC_FINS,
                                                        SC_MOTOR)
from auv_attitude.core.simulation.vehicle_params import (AutopilotParams, load_config,
                                                         ScenarioParams, VehicleParams)
import numpy as np

__all__ = ['AutopilotParams', 'load_config', 'sample_count', 'ScenarioParams', 'simulate',
           'Trajectory', 'VehicleParams']

# Order of the Monte Carlo draws (columns of one standard-normal (R, 8) matrix).
_DRAWS = ('launch_speed', 'tipoff_roll_rate', 'tipoff_pitch_rate', 'tipoff_yaw_rate',
          'cover_time', 'prop_torque_scale', 'cover_impulse_pitch', 'cover_impulse_yaw')


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """
    True motion of R launches sampled at the IMU rate, NED/FRD, SI units.

    ``t`` (S,) s from IMU power-on (tube exit) with ``t[k] = k / rate_hz`` for k = 0..K
    INCLUSIVE of ``duration`` (S = duration * rate_hz + 1).  Per run and sample:
    ``q_ned_frd`` (R, S, 4) xyzw; ``euler`` (R, S, 3) roll, pitch, yaw rad (ZYX);
    ``v_frd`` and ``v_dot_frd`` (R, S, 3) body velocity m/s and its derivative m/s^2;
    ``omega_frd`` (R, S, 3) rad/s and ``omega_dot_frd`` (R, S, 3) rad/s^2; ``f_frd``
    (R, S, 3) true specific force at the body origin m/s^2, ``v_dot + omega x v - R^T g``
    (a level vehicle at rest reads (0, 0, -g)); ``p_ned`` (R, S, 3) m; ``rps`` (R, S)
    propeller rev/s; ``fins`` (R, S, 4) fin angles rad (top, starboard, bottom, port);
    ``events`` name -> (R,) event times s (motor_start, cover_separation, cover_released,
    fin_deploy, autopilot_enable); ``launch`` name -> (R,) per-run launch values actually
    flown, SI (launch_speed m/s, tipoff_roll/pitch/yaw_rate rad/s, cover_time s,
    prop_torque_scale, cover_impulse_pitch/yaw N m s); ``gravity`` m/s^2 used for ``f_frd``.
    """

    t: np.ndarray
    q_ned_frd: np.ndarray
    euler: np.ndarray
    v_frd: np.ndarray
    v_dot_frd: np.ndarray
    omega_frd: np.ndarray
    omega_dot_frd: np.ndarray
    f_frd: np.ndarray
    p_ned: np.ndarray
    rps: np.ndarray
    fins: np.ndarray
    events: dict
    launch: dict
    rate_hz: float
    gravity: float

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.q_ned_frd.shape[0])


def _steps_per_period(name: str, rate_hz: Any, dt: float) -> int:
    """
    Return the number of dynamics steps in one period of a rate.

    :param name: parameter name for the error message.
    :param rate_hz: rate, Hz.
    :param dt: dynamics step, s.
    :return: integer k with 1 / rate_hz = k * dt.
    :raises ConfigError: naming the parameter when the rate is not 1 / (k * dt).
    """
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float)) or not (
            math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ConfigError(f'parameter {name!r}: expected a positive rate in Hz, '
                          f'got {rate_hz!r}')
    ratio = 1.0 / (rate_hz * dt)
    per = int(round(ratio))
    if per < 1 or abs(ratio - per) > 1e-9 * ratio:
        raise ConfigError(f'parameter {name!r}: {rate_hz!r} Hz is not 1 / (k * dt) for an '
                          f'integer k with scenario.dt = {dt!r} s')
    return per


def _sample_count(scenario: ScenarioParams, rate_hz: float) -> int:
    """
    Return the number of sample intervals K in the duration.

    :param scenario: scenario parameters.
    :param rate_hz: IMU sample rate, Hz (already checked).
    :return: K = duration * rate_hz.
    :raises ConfigError: naming rate_hz when the duration is not a whole number of samples.
    """
    samples = scenario.duration * rate_hz
    count = int(round(samples))
    if count < 1 or abs(samples - count) > 1e-6:
        raise ConfigError(f"parameter 'rate_hz': scenario.duration = {scenario.duration!r} s "
                          f'is not a whole number of samples at {rate_hz!r} Hz')
    return count


def sample_count(scenario: ScenarioParams, rate_hz: Any) -> int:
    """
    Check an IMU rate against the scenario and return the number of samples of one launch.

    The same checks as :func:`simulate` makes, without simulating: callers can refuse a bad
    rate (or size their memory) before any work.

    :param scenario: scenario parameters (duration, dynamics step).
    :param rate_hz: IMU sample rate, Hz.
    :return: S = duration * rate_hz + 1 samples (both ends included).
    :raises ConfigError: naming rate_hz when it is not 1 / (k * dt) or does not divide the
        duration.
    """
    _steps_per_period('rate_hz', rate_hz, scenario.dt)
    return _sample_count(scenario, rate_hz) + 1


def _initial_conditions(scenario: ScenarioParams, runs: int, rng: np.random.Generator | None,
                        disperse: bool) -> dict[str, np.ndarray]:
    """
    Return the per-run launch values, dispersed or nominal.

    :param scenario: scenario parameters.
    :param runs: number of runs R.
    :param rng: random generator (used only when disperse).
    :param disperse: draw the Monte Carlo dispersions.
    :return: name -> (R,) values (SI: m/s, rad/s, s, scale, N m s).
    """
    sc = scenario
    nominal = np.array([sc.launch_speed, sc.tipoff_roll_rate_dps * DEG,
                        sc.tipoff_pitch_rate_dps * DEG, sc.tipoff_yaw_rate_dps * DEG,
                        sc.cover_separation_time, 1.0, sc.cover_impulse_pitch,
                        sc.cover_impulse_yaw])
    values = np.broadcast_to(nominal, (runs, len(_DRAWS))).copy()
    if disperse:
        if rng is None:
            raise ConfigError('simulate(disperse=True) needs an explicit rng')
        sigma = np.array([sc.sigma_launch_speed] + [sc.sigma_tipoff_rate_dps * DEG] * 3
                         + [sc.sigma_cover_time, sc.sigma_prop_torque_scale]
                         + [sc.sigma_cover_impulse] * 2)
        values += sigma * rng.standard_normal((runs, len(_DRAWS)))
        values[:, 0] = np.maximum(values[:, 0], 0.0)
        values[:, 4] = np.maximum(values[:, 4], 0.0)
        values[:, 5] = np.maximum(values[:, 5], 0.0)
    return {name: values[:, i].copy() for i, name in enumerate(_DRAWS)}


def simulate(vehicle: VehicleParams, scenario: ScenarioParams, autopilot: AutopilotParams, *,
             rate_hz: float = 100.0, runs: int = 1, rng: np.random.Generator | None = None,
             disperse: bool = False) -> Trajectory:
    """
    Simulate R launches at once with fixed-step RK4 and sample them at the IMU rate.

    Inputs (motor command, fin deployment, cover drag, autopilot fin commands) are evaluated at
    the start of each step and held over it; the autopilot updates at ``autopilot.rate_hz``
    on the true state (ideal attitude, as paper Fig. 2) and its commands are held in between.
    The quaternion is renormalised after every step; the position is integrated with the
    trapezoidal rule.  ``v_dot`` and ``omega_dot`` are the model derivatives at each sample
    (not finite differences), so ``f_frd`` is exact.  A zero cover-separation duration means
    no cover event.

    :param vehicle: vehicle parameters.
    :param scenario: scenario parameters (duration, step, events, dispersions).
    :param autopilot: autopilot parameters.
    :param rate_hz: IMU sample rate, Hz; ``1 / (rate_hz * dt)`` must be an integer and
        ``duration * rate_hz`` a whole number.
    :param runs: number of runs R (>= 1).
    :param rng: random generator for the dispersions (required when ``disperse``).
    :param disperse: draw launch speed, tip-off rates, cover time and impulse and propeller
        torque scale per run from the scenario's sigmas (else all runs are nominal).
    :return: the sampled trajectory, leading axis = run.
    :raises ConfigError: for an incompatible rate_hz or autopilot.rate_hz, a bad run count or
        a missing rng.
    """
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ConfigError(f"parameter 'runs': expected an integer >= 1, got {runs!r}")
    runs = int(runs)
    dt = scenario.dt
    per = _steps_per_period('rate_hz', rate_hz, dt)
    count = _sample_count(scenario, rate_hz)
    ap_per = _steps_per_period('autopilot.rate_hz', autopilot.rate_hz, dt)
    steps = per * count
    plant = Plant(vehicle)
    init = _initial_conditions(scenario, runs, rng, disperse)

    tube = np.array([scenario.tube_roll_deg, scenario.tube_pitch_deg, scenario.tube_yaw_deg])
    q0 = frames.euler_to_quat(tube * DEG)
    x0 = np.zeros((runs, Plant.NX))
    x0[:, 0] = init['launch_speed']
    x0[:, 3] = init['tipoff_roll_rate']
    x0[:, 4] = init['tipoff_pitch_rate']
    x0[:, 5] = init['tipoff_yaw_rate']
    x0[:, 6:10] = q0
    theta_ref = tube[1] * DEG if autopilot.hold_tube_attitude else 0.0
    gains = autopilot_vector(vehicle, autopilot, (theta_ref, tube[2] * DEG), ap_per * dt)
    sc = np.empty(N_SC)
    sc[SC_DT], sc[SC_DEPTH] = dt, scenario.launch_depth
    sc[SC_MOTOR], sc[SC_FINS] = scenario.motor_start_time, scenario.fin_deploy_time
    sc[SC_AUTOPILOT] = scenario.autopilot_enable_time

    t_cover = init['cover_time']
    t_cover_end = t_cover + scenario.cover_separation_duration
    cover_len = max(scenario.cover_separation_duration, dt)
    cover_moment = np.stack([init['cover_impulse_pitch'], init['cover_impulse_yaw']],
                            axis=-1) / cover_len

    n_s = count + 1
    states = np.empty((runs, n_s, Plant.NX))
    derivs = np.empty((runs, n_s, 6))
    p_ned = np.empty((runs, n_s, 3))
    fly(plant.coef, gains, plant.products, plant.xs2, plant.fin_sin, plant.fin_cos, sc, steps,
        per, ap_per, x0, t_cover, t_cover_end, cover_moment, init['prop_torque_scale'],
        states, derivs, p_ned)

    q_ned_frd = states[..., 6:10] / np.linalg.norm(states[..., 6:10], axis=-1, keepdims=True)
    v_frd = states[..., 0:3]
    omega = states[..., 3:6]
    v_dot = derivs[..., 0:3]
    g_frd = frames.quat_rotate_inverse(q_ned_frd, np.array([0.0, 0.0, vehicle.gravity]))
    f_frd = v_dot + np.cross(omega, v_frd) - g_frd
    events = {
        'motor_start': np.full(runs, scenario.motor_start_time),
        'cover_separation': t_cover.copy(),
        'cover_released': t_cover_end.copy(),
        'fin_deploy': np.full(runs, scenario.fin_deploy_time),
        'autopilot_enable': np.full(runs, scenario.autopilot_enable_time),
    }
    return Trajectory(
        t=np.arange(n_s) / float(rate_hz), q_ned_frd=q_ned_frd,
        euler=frames.quat_to_euler(q_ned_frd), v_frd=np.ascontiguousarray(v_frd),
        v_dot_frd=np.ascontiguousarray(v_dot), omega_frd=np.ascontiguousarray(omega),
        omega_dot_frd=np.ascontiguousarray(derivs[..., 3:6]), f_frd=f_frd,
        p_ned=p_ned, rps=np.ascontiguousarray(states[..., 10]),
        fins=np.ascontiguousarray(states[..., 11:15]), events=events, launch=init,
        rate_hz=float(rate_hz), gravity=vehicle.gravity)
