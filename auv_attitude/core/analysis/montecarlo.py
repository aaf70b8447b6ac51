# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Monte Carlo of the launch: N runs, every estimator on the same draws (paper sec. 6, Table 2).

One call simulates N launches (sensor errors drawn per run as in the paper; launch dispersions
optional), runs every estimator over all runs at once (leading axis = run) and scores them with
:func:`auv_attitude.core.analysis.metrics.rms_table`, the single definition of the metric: the
square
root of the mean, over all runs and all samples from 0 to the end, of the squared wrapped error
in degrees (paper convention: roll phi, pitch theta), plus the same per phase and per run.

Samples where an estimator reports ``valid = False`` (initialising) carry no estimate: their
errors are NaN, they are left out of every RMS and their number is reported.

Besides the registry's methods, the Monte Carlo runs named variants (:data:`VARIANTS`): today
``weighted_eq8``, the ``weighted`` method with ``weighted_gyro='independent'``, the paper's
eq. 8 read literally (a gyro attitude integrated on its own from t = 0, blended with the
accelerometer attitude), beside ``weighted`` as configured (fused-state propagation by
default).  Table 1's random noise can be read per sample (white) or once per run (a constant
offset, ``ImuSpec.gyro_noise_reading`` / ``accel_noise_reading``); :func:`with_noise_reading`
sets both sensors to one reading, so the same Monte Carlo can be run under each.

Every estimator is told the sensor it runs on (``tell_sensor``, the default): the ``sensor_*``
figures of the estimator parameters are replaced by :func:`sensor_figures` of the simulated IMU
under its noise reading (:data:`SENSOR_DERIVATION` says how each follows from the
:class:`~auv_attitude.core.simulation.imu_model.ImuSpec`), as a user gives a sensor profile;
only ``improved`` (and the orientation covariance, not scored here) reads them.

With the magnetometer (``use_mag``, :mod:`auv_attitude.core.simulation.mag_model`) every
method runs with ``use_mag`` on the calibrated field (the simulated iron removed) and is told
the place's declination; the heading (the wrapped yaw error) is scored per phase as roll and
pitch are, and the same runs are repeated with the launch tube's and the thruster's fields
switched off (:func:`undisturbed`, the same draws otherwise), so that the heading error once
the tube's field has decayed can be set beside the undisturbed one (:func:`tube_decay`).
Without it the magnetometer is left out of the data (:func:`without_mag`): the outputs are
those of a Monte Carlo without one, to the bit.

Nothing here is tuned to the paper's Table 2
(:data:`auv_attitude.core.analysis.paper.PAPER_TABLE2`,
for comparison only).  :func:`error_budget` re-runs the Monte Carlo with one IMU error term at a
time, which says which term produces how much of each figure; :func:`benchmark` times the
Monte Carlo end to end and each estimator on one thread and on all, beside the ``vqf``
package's filter.  ``parallel`` (the default) spreads each estimator's runs over numba's
threads: the runs are independent, so the numbers are the same to the bit.
Everything here computes and returns data: the text tables, the JSON summary and the .npz
export are made from it by :mod:`auv_attitude.report.montecarlo_report`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any, Callable, Mapping, Sequence
import warnings

from auv_attitude.core import frames
from auv_attitude.core.analysis import metrics
from auv_attitude.core.estimation import estimators, kernel
from auv_attitude.core.simulation import dataset, imu_model, mag_model
import numpy as np

#: IMU error terms of Table 1, in the order of the error budget.
ERROR_TERMS = ('accel_bias', 'accel_scale_factor', 'accel_misalignment', 'accel_noise',
               'gyro_bias', 'gyro_scale_factor', 'gyro_misalignment', 'gyro_noise')

#: Named estimator variants run beside the methods: {name: (method, parameter overrides)}.
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    'weighted_eq8': ('weighted', {'weighted_gyro': 'independent'}),
}
#: What the Monte Carlo runs by default: the registry's methods, then the variants.
DEFAULT_METHODS = tuple(estimators.METHODS) + tuple(VARIANTS)
#: The readings of Table 1's random noise (see :mod:`auv_attitude.core.simulation.imu_model`).
NOISE_READINGS = imu_model.NOISE_READING_CHOICES
#: The magnetometer's disturbances that the undisturbed comparison switches off.
MAG_DISTURBANCES = ('tube_disturbance', 'thruster_disturbance')
#: The tube's field has decayed once it stays below this fraction of the horizontal earth
#: field (a heading error of at most atan(0.01) = 0.57 deg if the filter followed it).
TUBE_DECAYED = 0.01
#: The heading's error axis (the yaw column of the Euler errors).
HEADING = 'yaw'

Progress = Callable[[str], None]


@dataclasses.dataclass(frozen=True)
class MonteCarloResult:
    """
    Outcome of :func:`run_montecarlo`.

    ``t`` (S,) s since IMU power-on; ``data`` the
    :class:`~auv_attitude.core.simulation.dataset.LaunchData`
    (NED/FRD, (R, S, ...)); ``outputs`` {method: BatchOutput}; ``errors_deg`` {method:
    (R, S, 3) wrapped roll, pitch, yaw error deg, NaN where the output is not valid};
    ``tables`` {method: :func:`metrics.rms_table` dict}; ``invalid_samples`` {method: number of
    (run, sample) pairs left out}; ``timings`` seconds: 'data' and one per method;
    ``params`` {method: EstimatorParams}; ``gyro_noise_reading`` and ``accel_noise_reading``
    the readings of Table 1's random noise the data were drawn with; ``sensor`` the sensor
    figures the estimators were told (:func:`sensor_figures`), None when they kept their own.
    Methods are the names run (the registry's methods and the :data:`VARIANTS`).  With the
    magnetometer (``use_mag``): ``heading`` and ``heading_undisturbed`` {method: the
    :func:`metrics.rms_table` entry of the wrapped yaw error, deg}, of these runs and of the
    same runs without the tube's and the thruster's fields; ``mag`` the magnetometer's
    summary (:func:`tube_decay` and the heading after it); all None without it.
    """

    t: np.ndarray
    data: dataset.LaunchData
    outputs: dict[str, estimators.BatchOutput]
    errors_deg: dict[str, np.ndarray]
    tables: dict[str, dict]
    invalid_samples: dict[str, int]
    timings: dict[str, float]
    params: dict[str, estimators.EstimatorParams]
    runs: int
    seed: int
    rate_hz: float
    disperse: bool
    gyro_noise_reading: str = 'per_sample'
    accel_noise_reading: str = 'per_sample'
    sensor: dict[str, float] | None = None
    use_mag: bool = False
    heading: dict[str, dict] | None = None
    heading_undisturbed: dict[str, dict] | None = None
    mag: dict[str, Any] | None = None

    @property
    def methods(self) -> tuple[str, ...]:
        """Return the methods run, in order."""
        return tuple(self.outputs)

    @property
    def duration_s(self) -> float:
        """Return the time span of the samples, s."""
        return float(self.t[-1] - self.t[0])


#: Bytes per (run, sample) held by the launch data a Monte Carlo keeps: ``f_meas`` and
#: ``omega_meas``, (R, S, 3) float64 each (the truth is broadcast from one launch).
_DATA_HELD = 2 * 3 * 8
#: ... and at the peak of drawing them (the IMU model's buffer of unit normals, (R, S, 3)
#: float64, alive with both measurements).
_DATA_PEAK = 3 * 3 * 8
#: Bytes per (run, sample) held per method: the kernel's output rows (N_OUT float64, which
#: every field of the BatchOutput views), ``maneuver`` (int64) and ``valid`` (bool) copies,
#: and the (3,) float64 Euler error.
_PER_METHOD = 8 * kernel.N_OUT + 8 + 1 + 3 * 8
#: Bytes per (run, sample) alive while one method is scored (the wrapped-error temporaries).
_SCORING = 2 * 3 * 8
#: ... held with the magnetometer: its readings and their calibrated copy, (R, S, 3) float64.
_MAG_HELD = 2 * 3 * 8


def memory_estimate(runs: int, samples: int, *, methods: Sequence[str] = DEFAULT_METHODS,
                    readings: int = 1, budget_runs: int = 0, mag: bool = False) -> int:
    """
    Estimate the peak memory of :func:`run_montecarlo` (and :func:`error_budget`), bytes.

    The arrays grow with runs x samples; the interpreter and the libraries (a constant of a
    few hundred MB) are not counted.  ``readings`` results are kept side by side (the CLI's
    ``--noise-reading both``); the error budget runs one case and one method at a time next
    to them.  With no ``methods`` it is the memory of the launch data alone (the plots).

    :param runs: runs of the Monte Carlo.
    :param samples: samples per run (:func:`auv_attitude.core.simulation.vehicle.sample_count`).
    :param methods: the methods and variants run.
    :param readings: Monte Carlo results held at once.
    :param budget_runs: runs per error-budget case (0: no budget).
    :param mag: with the magnetometer (its readings held, and the undisturbed runs, one method
        at a time, beside them).
    :return: bytes.
    """
    held = (_DATA_HELD + len(methods) * _PER_METHOD + (_MAG_HELD if mag else 0)) \
        * int(runs) * int(samples)
    transient = max(_DATA_PEAK - _DATA_HELD, _SCORING if methods else 0)
    if mag:
        transient += _MAG_HELD + _PER_METHOD
    budget = (_DATA_PEAK + _PER_METHOD + _SCORING) * int(budget_runs) * int(samples)
    return int(readings) * held + transient * int(runs) * int(samples) + budget


def params_by_method(params: estimators.EstimatorParams
                     | Mapping[str, estimators.EstimatorParams],
                     methods: Sequence[str] = estimators.METHODS
                     ) -> dict[str, estimators.EstimatorParams]:
    """
    Return one parameter set per method or variant.

    A variant of :data:`VARIANTS` takes the parameters of its method (from the mapping under
    its own name if there, else under its method's name) with its overrides applied.

    :param params: a base parameter set (its ``method`` is replaced per method) or a mapping
        {method: parameters}; a mapping must cover every method.
    :param methods: the methods (or variant names) wanted.
    :return: {name: parameters with ``method`` set to the name's method}.
    :raises ValueError: for an unknown method or a mapping that lacks one.
    """
    out = {}
    for m in methods:
        method, overrides = VARIANTS.get(m, (m, {}))
        if method not in estimators.METHODS:
            raise ValueError(f'unknown method {m!r}; choose from '
                             f'{", ".join(estimators.METHODS + tuple(VARIANTS))}')
        if isinstance(params, estimators.EstimatorParams):
            p = params
        elif m in params:
            p = params[m]
        elif method in params and m in VARIANTS:
            p = params[method]
        else:
            raise ValueError(f'no estimator parameters for method {m!r}')
        out[m] = dataclasses.replace(p, method=method, **overrides)
    return out


def without_mag(launch_config: dataset.LaunchConfig) -> dataset.LaunchConfig:
    """Return the configuration with no magnetometer (``mag.enabled`` off)."""
    return dataclasses.replace(launch_config,
                               mag=dataclasses.replace(launch_config.mag, enabled=False))


def undisturbed(spec: mag_model.MagSpec) -> mag_model.MagSpec:
    """Return the magnetometer with the :data:`MAG_DISTURBANCES` switched off."""
    return dataclasses.replace(spec, **dict.fromkeys(MAG_DISTURBANCES, False))


#: How each magnetometer figure told to the estimators follows from the simulation.
MAG_DERIVATION = {
    'use_mag': 'true',
    'mag_declination_deg': 'mag.declination_deg of the place',
    'sensor_mag_noise': 'mag.noise (white, per axis and sample)',
    'sensor_mag_rate': 'mag.rate_hz',
    'sensor_mag_delay': 'the mean age of a magnetometer sample at the IMU sample it goes to '
                        '(0 when the rates divide: each sample lies on an IMU stamp)',
}


def mag_figures(spec: mag_model.MagSpec, data: dataset.LaunchData) -> dict[str, Any]:
    """
    Return the estimator parameters that describe the simulated magnetometer and place.

    :data:`MAG_DERIVATION` says how each follows.  The reference field (``mag_reference_*``)
    is not told: the estimators learn it, as they would without a magnetic model at hand.

    :param spec: the simulated magnetometer.
    :param data: the launches (the magnetometer's sample times).
    :return: {estimator field: value}.
    """
    return {'use_mag': True, 'mag_declination_deg': spec.declination_deg,
            'sensor_mag_noise': spec.noise, 'sensor_mag_rate': spec.rate_hz,
            'sensor_mag_delay': float(np.nanmean(data.t - data.mag_t))}


def with_noise_reading(launch_config: dataset.LaunchConfig,
                       reading: str) -> dataset.LaunchConfig:
    """
    Return the configuration with both sensors' random noise read one way.

    :param launch_config: vehicle, scenario, autopilot and IMU.
    :param reading: 'per_sample' (white noise) or 'per_run' (one offset per run).
    :return: the same configuration with ``imu.gyro_noise_reading`` and
        ``imu.accel_noise_reading`` set to ``reading``.
    :raises ValueError: for an unknown reading.
    """
    if reading not in NOISE_READINGS:
        raise ValueError(f'unknown noise reading {reading!r}; choose from '
                         f'{", ".join(NOISE_READINGS)}')
    imu = dataclasses.replace(launch_config.imu, gyro_noise_reading=reading,
                              accel_noise_reading=reading)
    return dataclasses.replace(launch_config, imu=imu)


#: How each sensor figure told to the estimators follows from the simulated IMU (ImuSpec, in
#: SI; a 'max' figure of ``spec_is`` is a uniform bound, 1-sigma = figure / sqrt(3)).
SENSOR_DERIVATION = {
    'sensor_gyro_noise_density': 'white part of gyro_noise: per-sample sigma * sqrt(1 / rate) '
                                 '(0 when read per run)',
    'sensor_gyro_bias_instability': '0: the simulated bias is constant over a run',
    'sensor_gyro_bias_time': 'the default (no instability to correlate)',
    'sensor_gyro_turn_on_bias': 'gyro_bias, root-sum-squared with gyro_noise when it is read per '
                                'run (a constant offset is a bias)',
    'sensor_gyro_scale_factor': 'gyro_scale_factor',
    'sensor_gyro_misalignment': 'gyro_misalignment (each of the six terms)',
    'sensor_gyro_rate_error': '0: the simulated gyro error is its scale factor and misalignment',
    'sensor_accel_noise_density': 'white part of accel_noise: per-sample sigma * sqrt(1 / rate) '
                                  '(0 when read per run)',
    'sensor_accel_bias': 'accel_bias, root-sum-squared with accel_noise when it is read per run',
    'sensor_accel_misalignment': 'accel_misalignment (accel_scale_factor, 300 ppm, is left out: '
                                 'its tilt error is below 0.02 deg)',
}


def sensor_figures(spec: imu_model.ImuSpec, rate_hz: float) -> dict[str, float]:
    """
    Return the ``sensor_*`` estimator parameters that describe a simulated IMU.

    :data:`SENSOR_DERIVATION` gives each figure's derivation: what a user would write in a
    profile of this sensor, read the way the simulation draws it.

    :param spec: the simulated IMU (its noise readings included).
    :param rate_hz: IMU rate, Hz.
    :return: {sensor field: value}, in the units of the estimator parameters.
    """
    si = imu_model.spec_si(spec)
    k = 1.0 if spec.spec_is == 'sigma' else 1.0 / math.sqrt(3.0)
    accel_sigma, gyro_sigma = imu_model.noise_sigma(spec, rate_hz)
    accel_white, gyro_white = imu_model.white_noise_sigma(spec, rate_hz)
    gyro_offset = float(gyro_sigma[0]) if spec.gyro_noise_reading == 'per_run' else 0.0
    accel_offset = float(accel_sigma[0]) if spec.accel_noise_reading == 'per_run' else 0.0
    root_dt = math.sqrt(1.0 / float(rate_hz))
    default = estimators.EstimatorParams()
    return {
        'sensor_gyro_noise_density': float(gyro_white[0]) * root_dt,
        'sensor_gyro_bias_instability': 0.0,
        'sensor_gyro_bias_time': default.sensor_gyro_bias_time,
        'sensor_gyro_turn_on_bias': math.hypot(k * si.gyro_bias, gyro_offset),
        'sensor_gyro_scale_factor': k * si.gyro_scale_factor,
        'sensor_gyro_misalignment': k * si.gyro_misalignment,
        'sensor_gyro_rate_error': 0.0,
        'sensor_accel_noise_density': float(accel_white[0]) * root_dt,
        'sensor_accel_bias': math.hypot(k * si.accel_bias, accel_offset),
        'sensor_accel_misalignment': k * si.accel_misalignment,
    }


def told_sensor(params: Mapping[str, estimators.EstimatorParams],
                figures: Mapping[str, Any]) -> dict[str, estimators.EstimatorParams]:
    """Return the parameters with their sensor figures replaced by ``figures``."""
    return {m: dataclasses.replace(p, **figures) for m, p in params.items()}


def rms_at_end(result: MonteCarloResult) -> dict[str, dict[str, float]]:
    """
    Return the RMS across runs of the error at the last sample (the paper's Fig. 6 at 20 s).

    :param result: the Monte Carlo.
    :return: {method: {'roll', 'pitch'}} deg, RMS over the runs with a valid last sample
        (NaN if none).
    """
    out = {}
    for m, err in result.errors_deg.items():
        last = err[:, -1, :]
        with warnings.catch_warnings():  # no valid run at the end gives an empty-slice warning
            warnings.simplefilter('ignore', RuntimeWarning)
            out[m] = {a: float(np.sqrt(np.nanmean(last[:, k] ** 2)))
                      for k, a in enumerate(metrics.AXES)}
    return out


def errors_deg(output: estimators.BatchOutput, euler_true: np.ndarray) -> np.ndarray:
    """
    Return the wrapped Euler errors of an output, NaN where the output is not valid.

    :func:`metrics.euler_error_deg` per sample, compiled (:func:`kernel.euler_errors_deg`,
    the same numbers to the bit) so that no full-size temporaries are made.

    :param output: estimator output, euler (R, S, 3) rad, valid (R, S).
    :param euler_true: (R, S, 3) true roll, pitch, yaw rad.
    :return: (R, S, 3) deg, estimate minus truth wrapped to [-180, 180).
    """
    est = np.asarray(output.euler, dtype=float)
    err = np.empty(est.shape)
    kernel.euler_errors_deg(est, np.broadcast_to(np.asarray(euler_true, dtype=float), est.shape),
                            np.asarray(output.valid, dtype=np.bool_), err)
    return err


def _table(t: np.ndarray, err: np.ndarray) -> dict:
    with warnings.catch_warnings():  # runs that are all NaN give empty-slice warnings
        warnings.simplefilter('ignore', RuntimeWarning)
        return metrics.rms_table(t, err)


def heading_table(t: np.ndarray, err: np.ndarray) -> dict:
    """
    Return the heading's statistics: :func:`metrics.error_stats` of the wrapped yaw error.

    :param t: (S,) s.
    :param err: (R, S, 3) wrapped roll, pitch, yaw errors, deg (:func:`errors_deg`), or
        (R, S) a heading error alone.
    :return: {rms, phases {phase: rms}, run_rms_mean, run_rms_std, run_rms_p95, max_abs}, deg.
    """
    err = np.asarray(err)
    if err.ndim == 3:
        err = err[..., metrics.EULER_AXES.index(HEADING)]
    with warnings.catch_warnings():  # runs that are all NaN give empty-slice warnings
        warnings.simplefilter('ignore', RuntimeWarning)
        return metrics.error_stats(t, err)


#: The name of the field's own heading in the heading tables (:func:`compass_error_deg`).
COMPASS = 'compass'


def compass_error_deg(data: dataset.LaunchData, mag_frd: np.ndarray,
                      declination_deg: float) -> np.ndarray:
    """
    Return the heading error of the field itself: what a compass told the true tilt reads.

    The calibrated field turned to the world with the true attitude; its horizontal direction
    against the place's magnetic north (east of true north by the declination).  It is zero
    for the earth field alone: the noise and the disturbances' share of any heading error that
    follows the field.

    :param data: the launches (truth).
    :param mag_frd: (R, S, 3) calibrated field, tesla, FRD, NaN rows without a sample.
    :param declination_deg: the place's declination, deg east.
    :return: (R, S) deg, wrapped, NaN rows kept.
    """
    w = frames.quat_rotate(data.q_ned_frd, mag_frd)
    return np.degrees(frames.wrap_angle(np.arctan2(w[..., 1], w[..., 0])
                                        - math.radians(declination_deg)))


def _window_rms(t: np.ndarray, err: np.ndarray, t_from: float) -> float:
    """Return the heading RMS from ``t_from`` on, of (R, S, 3) Euler or (R, S) heading errors."""
    sel = np.asarray(t) >= t_from
    if not sel.any():
        return float('nan')
    err = np.asarray(err)
    e = err[..., metrics.EULER_AXES.index(HEADING)] if err.ndim == 3 else err
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', RuntimeWarning)
        return float(metrics.rms(e[:, sel]))


def tube_decay(spec: mag_model.MagSpec, data: dataset.LaunchData) -> dict[str, Any]:
    """
    Say when the launch tube's field has decayed, from the launches' distances from the mouth.

    :param spec: the simulated magnetometer.
    :param data: the launches (with their magnetometer draws).
    :return: {'horizontal_field_uT', 'ratio_at_phase_start' {phase: the largest over the runs
        of the tube's field over the horizontal earth field at the phase's first sample},
        'decayed_s': the first IMU time after which that ratio stays below
        :data:`TUBE_DECAYED` (0 with the tube's field off; NaN if it never does)}.
    """
    horizontal = spec.total_intensity * math.cos(math.radians(spec.inclination_deg))
    distance = np.linalg.norm(data.trajectory.p_ned - data.trajectory.p_ned[:, :1], axis=-1)
    field = mag_model.tube_field_ned(spec, data.mag_errors, distance)
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = np.max(np.linalg.norm(field, axis=-1), axis=0) / horizontal
    t = data.t
    above = np.flatnonzero(~(ratio < TUBE_DECAYED))
    if above.size == 0:
        decayed = float(t[0])
    elif above[-1] + 1 < t.size:
        decayed = float(t[above[-1] + 1])
    else:
        decayed = float('nan')
    starts = {name: int(np.searchsorted(t, lo)) for name, (lo, _) in metrics.PHASES.items()}
    return {'horizontal_field_uT': horizontal * 1e6,
            'ratio_at_phase_start': {name: float(ratio[k]) if k < t.size else float('nan')
                                     for name, k in starts.items()},
            'decayed_s': decayed, 'decayed_below': TUBE_DECAYED}


def _disturbed_fraction(t: np.ndarray, output: Any) -> dict[str, float] | None:
    """Return the fraction of samples per phase the filter called disturbed (mag_state 2)."""
    state = getattr(output, 'mag_state', None)
    if state is None:
        return None
    state = np.asarray(state)
    return {name: float(np.mean(state[:, (t >= lo) & (t < hi)] == 2))
            for name, (lo, hi) in metrics.PHASES.items() if np.any((t >= lo) & (t < hi))}


def _say(progress: Progress | None, text: str) -> None:
    if progress is not None:
        progress(text)


def _run(p: estimators.EstimatorParams, data: dataset.LaunchData, mag_frd: np.ndarray | None,
         parallel: bool) -> estimators.BatchOutput:
    """Run one method over the launches, with the magnetometer's field when given."""
    return estimators.run(p, data.f_meas, data.omega_meas, data.t, mag_frd=mag_frd,
                          parallel=parallel)


def run_estimators(data: dataset.LaunchData,
                   params: Mapping[str, estimators.EstimatorParams], *,
                   progress: Progress | None = None, parallel: bool = True,
                   mag_frd: np.ndarray | None = None
                   ) -> tuple[dict, dict, dict, dict, dict]:
    """
    Run every method on the same data and score it.

    :param data: the launches (NED/FRD).
    :param params: {name: parameters}, run in this order.
    :param progress: optional callable receiving one line of text per method.
    :param parallel: spread the runs over numba's threads (the same numbers either way).
    :param mag_frd: (R, S, 3) calibrated magnetic field, tesla, FRD, NaN rows without a
        sample, for the methods run with ``use_mag`` (None: no magnetometer).
    :return: (outputs, errors_deg, tables, invalid_samples, timings) keyed by method.
    """
    outputs, errs, tables, invalid, timings = {}, {}, {}, {}, {}
    for i, (m, p) in enumerate(params.items()):
        t0 = time.perf_counter()
        out = _run(p, data, mag_frd, parallel)
        timings[m] = time.perf_counter() - t0
        outputs[m] = out
        errs[m] = errors_deg(out, data.euler)
        tables[m] = _table(data.t, errs[m])
        invalid[m] = int(np.size(out.valid) - np.count_nonzero(out.valid))
        _say(progress, f'estimator {i + 1}/{len(params)} {m}: {timings[m]:.2f} s, RMS roll '
                       f'{tables[m]["roll"]["rms"]:.4f} pitch {tables[m]["pitch"]["rms"]:.4f} deg')
    return outputs, errs, tables, invalid, timings


def run_montecarlo(launch_config: dataset.LaunchConfig,
                   estimator_params: estimators.EstimatorParams
                   | Mapping[str, estimators.EstimatorParams], *,
                   runs: int, seed: int, rate_hz: float, disperse: bool = False,
                   methods: Sequence[str] = DEFAULT_METHODS,
                   progress: Progress | None = None, parallel: bool = True,
                   tell_sensor: bool = True, use_mag: bool = False) -> MonteCarloResult:
    """
    Simulate ``runs`` launches and run every method on the same draws.

    :param launch_config: vehicle, scenario, autopilot and IMU.
    :param estimator_params: base parameters (method replaced per method) or {method: params}.
    :param runs: number of runs N (>= 1).
    :param seed: seed of every draw; the same seed gives bit-identical results.
    :param rate_hz: IMU rate, Hz.
    :param disperse: also draw launch dispersions per run (else one nominal launch).
    :param methods: methods and variants to run (default every method, then the variants).
    :param progress: optional callable receiving lines of progress text.
    :param parallel: spread each estimator's runs over numba's threads (``NUMBA_NUM_THREADS``
        caps them; the same numbers to the bit either way).
    :param tell_sensor: give the estimators the simulated sensor's figures
        (:func:`sensor_figures`) instead of the ``sensor_*`` of their parameters.
    :param use_mag: run every method with the magnetometer (``launch_config.mag``, which must
        be enabled), score the heading and repeat the runs undisturbed (module docstring);
        else the magnetometer is left out of the data.
    :return: the result.
    :raises ValueError: for no run, or ``use_mag`` without a magnetometer.
    """
    if int(runs) < 1:
        raise ValueError('runs must be >= 1')
    if use_mag and not launch_config.mag.enabled:
        raise ValueError('use_mag needs the magnetometer: mag.enabled is false')
    if not use_mag:
        launch_config = without_mag(launch_config)
    plist = params_by_method(estimator_params, methods)
    imu = launch_config.imu
    sensor = sensor_figures(imu, rate_hz) if tell_sensor else None
    if sensor is not None:
        plist = told_sensor(plist, sensor)
        _say(progress, 'estimators told the simulated sensor: ' + ', '.join(
            f'{k} {v:.4g}' for k, v in sensor.items()))
    _say(progress, f'simulating {runs} launches at {rate_hz:g} Hz (seed {seed}, '
                   f'dispersions {"on" if disperse else "off"}, random noise: gyro '
                   f'{imu.gyro_noise_reading}, accel {imu.accel_noise_reading}) ...')
    t0 = time.perf_counter()
    data = dataset.make_launch_data(launch_config, rate_hz=rate_hz, runs=int(runs),
                                    seed=int(seed), disperse=disperse)
    t_data = time.perf_counter() - t0
    _say(progress, f'launch data: {data.t.size} samples x {runs} runs in {t_data:.2f} s')
    mag_frd = None
    if use_mag:
        told = mag_figures(launch_config.mag, data)
        plist = told_sensor(plist, told)
        _say(progress, 'estimators told the magnetometer: ' + ', '.join(
            f'{k} {v:.4g}' for k, v in told.items()))
        mag_frd = data.mag_calibrated()
    outputs, errs, tables, invalid, timings = run_estimators(data, plist, progress=progress,
                                                             parallel=parallel, mag_frd=mag_frd)
    heading = calm = mag = None
    if use_mag:
        mag = tube_decay(launch_config.mag, data)
        compass = compass_error_deg(data, mag_frd, launch_config.mag.declination_deg)
        del mag_frd
        heading = {COMPASS: heading_table(data.t, compass)}
        heading.update({m: heading_table(data.t, e) for m, e in errs.items()})
        after = {COMPASS: _window_rms(data.t, compass, mag['decayed_s'])}
        after.update({m: _window_rms(data.t, e, mag['decayed_s']) for m, e in errs.items()})
        del compass
        t0 = time.perf_counter()
        calm, calm_after = _undisturbed_heading(launch_config.mag, data, plist, runs=int(runs),
                                                seed=int(seed), parallel=parallel,
                                                progress=progress)
        timings['undisturbed'] = time.perf_counter() - t0
        mag['after_decay'] = {m: {'disturbed': v, 'undisturbed': calm_after[m],
                                  'difference': v - calm_after[m]} for m, v in after.items()}
        mag['disturbed_fraction'] = {m: _disturbed_fraction(data.t, outputs[m]) for m in plist}
        mag['spec'] = dataclasses.asdict(launch_config.mag)
        mag['told'] = {'figures': told, 'derivation': MAG_DERIVATION}
    return MonteCarloResult(t=data.t, data=data, outputs=outputs, errors_deg=errs, tables=tables,
                            invalid_samples=invalid, timings={'data': t_data, **timings},
                            params=plist, runs=int(runs), seed=int(seed),
                            rate_hz=float(rate_hz), disperse=bool(disperse),
                            gyro_noise_reading=imu.gyro_noise_reading,
                            accel_noise_reading=imu.accel_noise_reading, sensor=sensor,
                            use_mag=bool(use_mag), heading=heading, heading_undisturbed=calm,
                            mag=mag)


def _undisturbed_heading(spec: mag_model.MagSpec, data: dataset.LaunchData,
                         params: Mapping[str, estimators.EstimatorParams], *, runs: int,
                         seed: int, parallel: bool, progress: Progress | None
                         ) -> tuple[dict[str, dict], dict[str, float]]:
    """
    Run every method on the same launches and IMU samples, the magnetometer undisturbed.

    The magnetometer is sampled again with :func:`undisturbed` (the same iron and noise, the
    seed's own streams); one method's output is alive at a time.

    :return: ({method: :func:`heading_table`}, {method: heading RMS after the tube's field has
        decayed (:func:`tube_decay`), deg}), both with the field's own heading
        (:data:`COMPASS`) first.
    """
    mag = dataset.magnetometer(undisturbed(spec), data.trajectory, runs=runs, seed=seed)
    mag_frd = mag_model.remove_iron(mag['mag'], mag['mag_errors'])
    decayed = tube_decay(spec, data)['decayed_s']
    compass = compass_error_deg(data, mag_frd, spec.declination_deg)
    tables = {COMPASS: heading_table(data.t, compass)}
    after = {COMPASS: _window_rms(data.t, compass, decayed)}
    for m, p in params.items():
        err = errors_deg(_run(p, data, mag_frd, parallel), data.euler)
        tables[m] = heading_table(data.t, err)
        after[m] = _window_rms(data.t, err, decayed)
        _say(progress, f'undisturbed {m}: heading RMS {tables[m]["rms"]:.4f} deg')
    return tables, after


def error_budget(launch_config: dataset.LaunchConfig,
                 estimator_params: estimators.EstimatorParams
                 | Mapping[str, estimators.EstimatorParams], *,
                 runs: int, seed: int, rate_hz: float, disperse: bool = False,
                 methods: Sequence[str] = DEFAULT_METHODS, terms: Sequence[str] = ERROR_TERMS,
                 progress: Progress | None = None, parallel: bool = True,
                 tell_sensor: bool = True) -> dict[str, Any]:
    """
    Measure how much of each RMS figure each IMU error term produces.

    Runs the Monte Carlo once with no sensor error (the floor of the method and the
    trajectory), once per term with only that term of Table 1 on, and once with all of them.
    The same seed is used throughout, so the trajectory is common and the draws of a term are
    statistically those of the full run.  With independent terms the squared figures add
    roughly: ``rss_of_terms`` is ``sqrt(none^2 + sum(term^2 - none^2))``, to compare with
    ``all``; a large departure flags an interaction between terms.  The readings of the
    random noise (``imu.gyro_noise_reading``, ``imu.accel_noise_reading``) are kept in every
    case, so the noise terms are white noise or per-run offsets as configured.  The
    estimators are the same in every case: told the full sensor (``tell_sensor``), not each
    case's.

    :param launch_config: vehicle, scenario, autopilot and IMU (the full error spec).
    :param estimator_params: base parameters or {method: params}.
    :param runs: number of runs per configuration.
    :param seed: seed.
    :param rate_hz: IMU rate, Hz.
    :param disperse: launch dispersions.
    :param methods: methods to score.
    :param terms: error terms to isolate (fields of ImuSpec).
    :param progress: optional callable receiving lines of progress text.
    :param parallel: spread each estimator's runs over numba's threads.
    :param tell_sensor: give the estimators the full spec's :func:`sensor_figures`.
    :return: {'runs', 'seed', 'rate_hz', 'terms', 'gyro_noise_reading',
        'accel_noise_reading', 'rms_deg': {case: {method: {roll, pitch}}},
        'rss_of_terms': {method: {roll, pitch}}} with cases 'none', each term and 'all'.
    """
    spec = launch_config.imu
    off = dict.fromkeys(ERROR_TERMS, 0.0)
    cases = [('none', dataclasses.replace(spec, **off))]
    for term in terms:
        cases.append((term, dataclasses.replace(spec, **{**off, term: getattr(spec, term)})))
    cases.append(('all', spec))
    plist = params_by_method(estimator_params, methods)
    if tell_sensor:
        plist = told_sensor(plist, sensor_figures(spec, rate_hz))
    rms_deg = {}
    for i, (name, imu) in enumerate(cases):
        t0 = time.perf_counter()
        cfg = without_mag(dataclasses.replace(launch_config, imu=imu))
        data = dataset.make_launch_data(cfg, rate_hz=rate_hz, runs=runs, seed=seed,
                                        disperse=disperse)
        rms_deg[name] = {}
        for m, p in plist.items():
            out = estimators.run(p, data.f_meas, data.omega_meas, data.t, parallel=parallel)
            err = errors_deg(out, data.euler)
            rms_deg[name][m] = {a: float(metrics.rms(err[..., k]))
                                for k, a in enumerate(metrics.AXES)}
        _say(progress, f'error budget {i + 1}/{len(cases)} {name}: '
                       f'{time.perf_counter() - t0:.1f} s')
    rss = {m: {a: math.sqrt(max(0.0, rms_deg['none'][m][a] ** 2 + sum(
        rms_deg[term][m][a] ** 2 - rms_deg['none'][m][a] ** 2 for term in terms)))
        for a in metrics.AXES} for m in plist}
    return {'runs': int(runs), 'seed': int(seed), 'rate_hz': float(rate_hz),
            'terms': list(terms), 'gyro_noise_reading': spec.gyro_noise_reading,
            'accel_noise_reading': spec.accel_noise_reading, 'rms_deg': rms_deg,
            'rss_of_terms': rss}


def _vqf_rate(data: dataset.LaunchData, rate_hz: float) -> dict[str, Any]:
    """
    Time the ``vqf`` package's compiled filter (6D, online) on the same samples.

    One ``VQF(1 / rate_hz).updateBatch`` per run, one thread, on the samples turned to FLU
    (the frame vqf's z-up convention expects; the cost does not depend on it).

    :param data: the launches.
    :param rate_hz: IMU rate, Hz.
    :return: {'run_s', 'samples_per_s'} or {'unavailable': reason}.
    """
    try:
        import vqf
    except ImportError as err:
        return {'unavailable': f'vqf not installed ({err})'}
    flu = np.array([1.0, -1.0, -1.0])
    gyr = np.ascontiguousarray(data.omega_meas * flu)
    acc = np.ascontiguousarray(data.f_meas * flu)
    t0 = time.perf_counter()
    for r in range(gyr.shape[0]):
        vqf.VQF(1.0 / rate_hz).updateBatch(gyr[r], acc[r])
    run_s = time.perf_counter() - t0
    return {'run_s': run_s, 'samples_per_s': gyr.shape[0] * gyr.shape[1] / run_s}


#: Runs per call of the benchmark's one-thread timing: its output rows then reuse memory the
#: process already has, as a peer filter's per-run outputs do, instead of timing the first use
#: of fresh memory (slow on these VMs).
_BENCH_CHUNK = 50


def benchmark(launch_config: dataset.LaunchConfig,
              estimator_params: estimators.EstimatorParams
              | Mapping[str, estimators.EstimatorParams], *,
              runs: int, seed: int, rate_hz: float, ref_runs: int,
              methods: Sequence[str] = estimators.METHODS,
              progress: Progress | None = None) -> dict[str, Any]:
    """
    Time the Monte Carlo end to end, each estimator on one thread and on all, and peers.

    First the compiled code is loaded (``load_s``: numba's on-disk cache, or a compilation
    in a fresh checkout).  Then :func:`run_montecarlo` runs ``methods`` on ``runs`` launches
    as ``auv-attitude montecarlo`` does (``table2_s``, wall time, and ``table2_cpu_s``: the
    launch data, the estimators with the runs spread over numba's threads, and the scoring;
    ``data_s`` and each method's ``run_s`` are its parts).  On the same data each method is
    timed again on one thread, all runs in one call (``run_serial_s``) and
    :data:`_BENCH_CHUNK` runs per call (``run_1thread_s``); both must give the Monte Carlo's
    outputs to the bit (``threads_identical``), and
    :func:`estimators.run_reference` (the per-sample Python loop of a live node, where it
    supports the method) on the first ``ref_runs`` runs,
    scaled per sample to ``runs`` runs.  ``vqf`` times the ``vqf`` package's compiled filter
    on the same samples, one thread.  Timings are one measurement on a shared machine: read
    the ratios, not the digits.

    :param launch_config: vehicle, scenario, autopilot and IMU.
    :param estimator_params: base parameters or {method: params}.
    :param runs: runs of the batched timing.
    :param seed: seed.
    :param rate_hz: IMU rate, Hz.
    :param ref_runs: runs of the reference timing (<= runs).
    :param methods: methods to time.
    :param progress: optional callable receiving lines of progress text.
    :return: dict with runs, samples, duration_s, rate_hz, ref_runs, threads, load_s,
        table2_s, table2_cpu_s (CPU time of all threads), runs_per_call_1thread, data_s,
        estimators_s, estimators_serial_s, estimators_1thread_s, total_s, vqf and methods
        {method: {run_s, samples_per_s, run_serial_s, samples_per_s_serial, run_1thread_s,
        samples_per_s_1thread,
        threads_identical, ref_s, ref_s_scaled, speedup, ref_max_abs_diff_deg}} (reference
        keys None where unsupported).
    """
    import numba
    # Told the simulated sensor as run_montecarlo tells them, so that every timing and every
    # comparison below runs the same filters as the Monte Carlo's.
    plist = told_sensor(params_by_method(estimator_params, methods),
                        sensor_figures(launch_config.imu, rate_hz))
    ref_runs = max(1, min(int(ref_runs), int(runs)))
    t_start = time.perf_counter()
    estimators.warm_kernel()
    load_s = time.perf_counter() - t_start
    _say(progress, f'compiled code loaded in {load_s:.2f} s')
    t0, c0 = time.perf_counter(), time.process_time()
    result = run_montecarlo(launch_config, plist, runs=int(runs), seed=int(seed),
                            rate_hz=rate_hz, methods=tuple(plist), progress=progress,
                            tell_sensor=False)
    table2_s, table2_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    data = result.data
    samples = int(data.t.size)
    res = {}
    keys = ('euler', 'q_ned_frd', 'valid', 'maneuver', 'bias')
    for m, p in plist.items():
        run_s = result.timings[m]
        out = result.outputs[m]
        t0 = time.perf_counter()
        serial = estimators.run(p, data.f_meas, data.omega_meas, data.t, parallel=False)
        serial_s = time.perf_counter() - t0
        identical = all(np.array_equal(getattr(serial, k), getattr(out, k), equal_nan=True)
                        for k in keys)
        del serial
        one_s = 0.0
        for a in range(0, int(runs), _BENCH_CHUNK):
            b = a + _BENCH_CHUNK
            t0 = time.perf_counter()
            one = estimators.run(p, data.f_meas[a:b], data.omega_meas[a:b], data.t,
                                 parallel=False)
            one_s += time.perf_counter() - t0
            identical = identical and all(
                np.array_equal(getattr(one, k), getattr(out, k)[a:b], equal_nan=True)
                for k in keys)
            del one
        entry = {'run_s': run_s, 'samples_per_s': runs * samples / run_s,
                 'run_serial_s': serial_s, 'samples_per_s_serial': runs * samples / serial_s,
                 'run_1thread_s': one_s, 'samples_per_s_1thread': runs * samples / one_s,
                 'threads_identical': identical, 'ref_s': None, 'ref_s_scaled': None,
                 'speedup': None, 'ref_max_abs_diff_deg': None}
        try:
            t0 = time.perf_counter()
            ref = estimators.run_reference(p, data.f_meas[:ref_runs], data.omega_meas[:ref_runs],
                                           data.t)
            ref_s = time.perf_counter() - t0
        except estimators.ConfigError as err:
            entry['ref_unsupported'] = str(err)
        else:
            scaled = ref_s * runs / ref_runs
            diff = metrics.euler_error_deg(out.euler[:ref_runs, :, :2], ref[..., :2])
            entry.update(ref_s=ref_s, ref_s_scaled=scaled, speedup=scaled / run_s,
                         ref_samples_per_s=ref_runs * samples / ref_s,
                         ref_max_abs_diff_deg=float(np.max(np.abs(diff))))
        res[m] = entry
        _say(progress, f'bench {m}: one thread {serial_s:.2f} s, {_BENCH_CHUNK} runs per call '
                       f'{one_s:.2f} s'
                       + (f', reference {entry["ref_s"]:.2f} s on {ref_runs} runs'
                          if entry['ref_s'] is not None else ''))
    peer = _vqf_rate(data, rate_hz)
    _say(progress, 'bench vqf: ' + (f'{peer["run_s"]:.2f} s' if 'run_s' in peer
                                    else peer['unavailable']))
    return {'runs': int(runs), 'samples': samples, 'duration_s': float(data.t[-1] - data.t[0]),
            'rate_hz': float(rate_hz), 'ref_runs': ref_runs,
            'threads': int(numba.get_num_threads()), 'load_s': load_s, 'table2_s': table2_s,
            'table2_cpu_s': table2_cpu_s, 'runs_per_call_1thread': _BENCH_CHUNK,
            'data_s': result.timings['data'],
            'estimators_s': sum(e['run_s'] for e in res.values()),
            'estimators_serial_s': sum(e['run_serial_s'] for e in res.values()),
            'estimators_1thread_s': sum(e['run_1thread_s'] for e in res.values()),
            'total_s': time.perf_counter() - t_start, 'vqf': peer, 'methods': res}
