# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Attitude estimators for the launch phase (paper sections 4-6, eqs. (4)-(8)): the batch API.

Conventions: body FRD, world NED, Euler ZYX (roll phi, pitch theta nose-up, yaw psi).
Inputs are the specific force ``f_frd`` in m/s^2 (a level vehicle at rest reads (0, 0, -g))
and the body rate ``omega_frd`` in rad/s.  Every array carries a leading run axis ``R``: the
ROS node feeds one sample at a time (:mod:`auv_attitude.core.estimation.stream`), the Monte
Carlo R = 500 runs at once (:func:`run`); both go through the one compiled step of
:mod:`auv_attitude.core.estimation.kernel`, so they give the same numbers.

The methods (:data:`METHODS`) are the modules of :mod:`auv_attitude.core.estimation.methods`,
listed by :mod:`auv_attitude.core.estimation.registry`; each module describes its method.
:class:`EstimatorParams` is made from their declarations: ``method``, the common parameters
(:class:`~auv_attitude.core.estimation.common.CommonParams`), then each method's own.

Yaw is not observable from gravity: every method carries the gyro-propagated yaw, which drifts
with the gyro bias, unless ``use_mag`` corrects it from the magnetometer (``mag_frd``; the
heading stage of :mod:`auv_attitude.core.estimation.heading`, which never changes the tilt).

Initialisation (``init_mode``): ``launcher`` (default) starts from the known tube attitude
at the first sample (the IMU powers on mid-deceleration, when the accelerometer tilt is tens
of degrees off); ``accel_window`` waits until the samples are steady (the rest detector's
deviations from a ``rest_tau`` low-pass stay within ``rest_*_threshold``, so ordinary sensor
noise passes) and the low-passed norm and rate are within ``init_norm_threshold`` and
``init_rate_threshold``, continuously for ``init_window`` seconds, then takes roll and pitch
from the mean specific force of that window, yaw from ``init_yaw_deg`` and, for
``improved``, the gyro bias from its mean rate.  Until then ``valid`` is False, ``maneuver``
is 0 and the outputs hold the launcher attitude as a finite placeholder.

Bad input never poisons the state: a non-finite or masked gyro sample is replaced by the last
good rate; a non-finite, masked or near-zero specific force gives no accelerometer correction
(weight 0); a non-finite or non-positive ``dt`` propagates nothing.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
import threading
from typing import Any, Mapping

from auv_attitude.core.estimation import common, kernel, registry
from auv_attitude.core.estimation.common import (GYRO_INTEGRATIONS, INIT_MODES, MAG_STATES,
                                                 MANEUVER_BLEND, MANEUVER_HIGH, MANEUVER_INIT,
                                                 MANEUVER_STABLE, RATE_INTERPOLATIONS,
                                                 STANDARD_GRAVITY)
from auv_attitude.core.estimation.methods import weighted as _weighted
from auv_attitude.core.params import (ConfigError, from_mapping, load_parameter_file, param,
                                      validate)
import numpy as np

METHODS = registry.METHODS
_NAN = math.nan
WEIGHTED_GYRO = _weighted.WEIGHTED_GYRO

__all__ = ['BatchOutput', 'EstimatorParams', 'GYRO_INTEGRATIONS', 'INIT_MODES', 'MAG_STATES',
           'MANEUVER_BLEND', 'MANEUVER_HIGH', 'MANEUVER_INIT', 'MANEUVER_STABLE', 'METHODS',
           'RATE_INTERPOLATIONS', 'STANDARD_GRAVITY', 'State', 'StepOutput', 'WEIGHTED_GYRO',
           'init_state', 'load_estimator_params', 'load_profile', 'run', 'run_reference',
           'step']


def _fields(cls: type) -> list:
    """Return (name, type, field) of a parameter class, for make_dataclass."""
    return [(f.name, f.type, dataclasses.field(default=f.default, metadata=f.metadata))
            for f in dataclasses.fields(cls)]


def _check(self) -> None:
    """Validate choices, ranges and the maneuver thresholds."""
    validate(self)
    if self.maneuver_gyro_below > self.maneuver_accel_above:
        raise ConfigError('parameter maneuver_gyro_below must not exceed '
                          'maneuver_accel_above')


#: Every estimator parameter, flat: ``method``, the common ones, then each method's own (in
#: the order of the registry).  Made from the declarations, so a method's parameters are
#: written once, in its module.
EstimatorParams = dataclasses.make_dataclass(
    'EstimatorParams',
    [('method', str, param('weighted', unit='', choices=METHODS, source='design',
                           description='estimator: ' + ', '.join(METHODS)))]
    + _fields(common.CommonParams)
    + [f for e in registry.ESTIMATORS for f in _fields(e.params)],
    frozen=True, namespace={'__post_init__': _check, '__module__': __name__,
                            '__doc__': 'Configuration of the attitude estimator (every field '
                                       'has a unit and a range).'})

#: The estimator parameters that may change while a node runs: every method's own (gains and
#: thresholds) and the common ones of :data:`~auv_attitude.core.estimation.common.COMMON_TUNABLE`.
TUNABLE = tuple(common.COMMON_TUNABLE) + tuple(
    f.name for e in registry.ESTIMATORS for f in dataclasses.fields(e.params))
#: The methods that estimate a gyro bias (and publish it).
BIAS_METHODS = tuple(e.name for e in registry.ESTIMATORS if e.bias is not None)


def load_estimator_params(flat: Mapping[str, Any], *, prefix: str = '') -> EstimatorParams:
    """
    Build and validate estimator parameters from flat names.

    :param flat: e.g. the ``ros__parameters`` of config/attitude_estimator.yaml.
    :param prefix: prefix of the names, '' for that file.
    :return: the parameters.
    :raises ConfigError: naming the offending parameter.
    """
    return from_mapping(EstimatorParams, flat, prefix=prefix)


#: The folder of the shipped sensor profiles (``config/sensors/<name>.yaml``).
PROFILE_FOLDER = 'sensors'


def load_profile(path: str | Path) -> dict[str, float]:
    """
    Return the sensor figures of a sensor profile, validated.

    A profile is a ROS parameter file whose ``/**`` (or ``attitude_estimator``) section sets
    only ``sensor_*`` parameters (docs/SENSORS.md); apply it with
    ``dataclasses.replace(params, **load_profile(path))``, or give it to a node as a second
    ``--params-file``.  A shipped profile's path is
    ``auv_attitude.apps.runner.config_file('sensors/<name>.yaml')``.

    :param path: the YAML file.
    :return: {sensor field: value} of the figures the file sets.
    :raises ConfigError: a file that cannot be read, a key that is not a sensor figure, or a
        value out of its range.
    """
    flat = load_parameter_file(path, 'attitude_estimator')
    unknown = sorted(set(flat) - set(common.SENSOR_FIELDS))
    if unknown:
        raise ConfigError(f'sensor profile {path}: not a sensor figure: {", ".join(unknown)} '
                          f'(a profile sets only {", ".join(common.SENSOR_FIELDS)})')
    checked = from_mapping(EstimatorParams, flat)
    return {k: getattr(checked, k) for k in flat}


@dataclasses.dataclass(frozen=True)
class State:
    """
    Filter state of R runs: ``data`` (R, kernel.N_STATE), one kernel state row per run.

    The named slots of the method's state (``method``: the common ones of
    :data:`~auv_attitude.core.estimation.common.COMMON_STATE`, then the method's own) read
    as views: ``q_ned_frd`` (R, 4) xyzw, ``euler`` (R, 3) rad, ``omega_last`` (R, 3) rad/s,
    ``has_omega`` (R,) bool, ``initialised`` (R,) bool, ``init_time`` (R,) s, ``init_sum``
    (R, 3) m/s^2, ``init_count`` (R,) int, and e.g. ``bias`` (R, 3) rad/s FRD of
    ``improved``.
    """

    data: np.ndarray
    method: str

    _FLAGS = ('has_omega', 'initialised')

    def __getattr__(self, name: str) -> np.ndarray:
        """Return the named state field (see the class docstring)."""
        if name.startswith('__') or name in ('data', 'method'):
            raise AttributeError(name)
        slot = registry.get(self.method).state_slots.get(name)
        if slot is None:
            raise AttributeError(name)
        v = self.data[:, slot]
        if slot.stop - slot.start == 1:
            v = v[:, 0]
        if name in self._FLAGS:
            return v != 0.0
        return v.astype(np.int64) if name == 'init_count' else v

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.data.shape[0])


@dataclasses.dataclass(frozen=True)
class StepOutput:
    """
    Estimator output of one sample for R runs.

    ``euler`` (R, 3) roll, pitch, yaw rad (yaw gyro-propagated, or from the field with use_mag);
    ``q_ned_frd`` (R, 4) xyzw; ``euler_accel`` (R, 2) accelerometer roll, pitch rad;
    ``w_accel`` and ``w_gyro`` (R,) with ``w_accel + w_gyro = 1``; ``maneuver`` (R,) int
    (0 initialising, 1 high maneuver, 2 blending, 3 stable); ``valid`` (R,) bool;
    ``norm_error`` (R,) |norm(f) - g| / g; ``bias`` (R, 3) rad/s gyro-bias estimate;
    ``mag_state`` (R,) int, the heading stage's (:data:`MAG_STATES`: 0 no measurement, 1
    corrected by the field, 2 field disturbed, coasting); ``heading_sigma`` (R,) rad, 1-sigma
    of the heading (pi / sqrt(3), a uniform heading, without ``use_mag``).
    """

    euler: np.ndarray
    q_ned_frd: np.ndarray
    euler_accel: np.ndarray
    w_accel: np.ndarray
    w_gyro: np.ndarray
    maneuver: np.ndarray
    valid: np.ndarray
    norm_error: np.ndarray
    bias: np.ndarray
    mag_state: np.ndarray
    heading_sigma: np.ndarray


@dataclasses.dataclass(frozen=True)
class BatchOutput:
    """
    Stacked :class:`StepOutput` of S samples: every field has shape (R, S, ...).

    ``t`` (S,) or (R, S) s; ``state`` the final :class:`State`.
    """

    t: np.ndarray
    euler: np.ndarray
    q_ned_frd: np.ndarray
    euler_accel: np.ndarray
    w_accel: np.ndarray
    w_gyro: np.ndarray
    maneuver: np.ndarray
    valid: np.ndarray
    norm_error: np.ndarray
    bias: np.ndarray
    mag_state: np.ndarray
    heading_sigma: np.ndarray
    state: State


def _unpack(out: np.ndarray) -> dict[str, np.ndarray]:
    """Split kernel output rows (..., N_OUT) into the named fields, with their dtypes."""
    fields = {}
    for name, slot in common.OUTPUT_SLOTS.items():
        v = out[..., slot]
        if slot.stop - slot.start == 1:
            v = v[..., 0]
        if name in ('maneuver', 'mag_state'):
            v = v.astype(np.int64)
        elif name == 'valid':
            v = v != 0.0
        fields[name] = v
    return fields


def launcher_euler(params: EstimatorParams) -> np.ndarray:
    """
    Return the launcher attitude.

    :param params: estimator parameters.
    :return: (3,) roll, pitch, yaw rad.
    """
    return np.radians([params.init_roll_deg, params.init_pitch_deg, params.init_yaw_deg])


def init_state(params: EstimatorParams, runs: int) -> State:
    """
    Return the state before the first sample.

    :param params: estimator parameters.
    :param runs: number of runs R (>= 1).
    :return: the state; in ``launcher`` mode already initialised at the launcher attitude.
    """
    runs = int(runs)
    if runs < 1:
        raise ValueError('runs must be >= 1')
    data = np.empty((runs, kernel.N_STATE))
    p = kernel.pack_params(params)
    for row in data:
        kernel.reset(p, row)
    return State(data, params.method)


def _vectorised(fn, *args: np.ndarray) -> tuple[np.ndarray, ...]:
    """Apply a scalar kernel helper element-wise (for analysis and tests, not hot paths)."""
    res = np.vectorize(fn, otypes=None)(*(np.asarray(a, dtype=float) for a in args))
    return res if isinstance(res, tuple) else (res,)


def accel_tilt(f_frd: np.ndarray) -> np.ndarray:
    """
    Return roll and pitch from the specific force, eq. (5) with atan2 (:func:`common.accel_tilt`).

    :param f_frd: (..., 3) specific force m/s^2, FRD (level at rest: (0, 0, -g)).
    :return: (..., 2) roll in [-pi, pi], pitch in [-pi/2, pi/2], rad.
    """
    f = np.asarray(f_frd, dtype=float)
    return np.stack(_vectorised(common.accel_tilt, f[..., 0], f[..., 1], f[..., 2]), -1)


def euler_rates(euler: np.ndarray, omega_frd: np.ndarray) -> np.ndarray:
    """
    Return ZYX Euler-angle rates of a body rate, eq. (6) (:func:`common.euler_rates`).

    Singular at |pitch| = 90 deg: |cos(pitch)| is floored at 1e-6.

    :param euler: (..., 3) roll, pitch, yaw rad.
    :param omega_frd: (..., 3) body rate p, q, r rad/s, FRD.
    :return: (..., 3) roll, pitch, yaw rates rad/s.
    """
    e = np.asarray(euler, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    return np.stack(_vectorised(common.euler_rates, e[..., 0], e[..., 1], w[..., 0],
                                w[..., 1], w[..., 2]), -1)


def sigmoid_weight(x: np.ndarray, threshold: float, width: float) -> np.ndarray:
    """
    Return the decreasing sigmoid ``1 / (1 + exp((x - threshold) / width))``.

    :param x: any shape, e.g. the norm error |norm(f) - g| / g.
    :param threshold: value of x where the weight is 1/2.
    :param width: 1/slope, same unit as x, > 0.
    :return: same shape, in (0, 1), monotonically decreasing in x.
    """
    return _vectorised(_weighted.sigmoid_weight, x, threshold, width)[0]


def rate_weight(rate: np.ndarray, threshold: float) -> np.ndarray:
    """
    Return the linear rate weight ``clip(1 - rate / threshold, 0, 1)``.

    :param rate: any shape, norm of the body rate, rad/s.
    :param threshold: rad/s at which the weight reaches 0.
    :return: same shape, in [0, 1]: 1 at rest, 0 at and above the threshold.
    """
    return _vectorised(_weighted.rate_weight, rate, threshold)[0]


def _sample_dt(t: np.ndarray, runs: int) -> np.ndarray:
    """Return dt per sample, (R, S), with 0 for the first sample."""
    t = np.asarray(t, dtype=float)
    if t.ndim == 1:
        return np.broadcast_to(np.diff(t, prepend=t[:1]), (runs, t.size))
    if t.ndim != 2 or t.shape[0] != runs:
        raise ValueError('t must be (S,) or (R, S)')
    return np.diff(t, axis=1, prepend=t[:, :1])


_PARALLEL = threading.Lock()


def _mag_rows(mag_frd: np.ndarray | None, runs: int, samples: int) -> np.ndarray:
    """Return the kernel's magnetometer array: (R, S, 3), or (R, 0, 3) for none."""
    if mag_frd is None:
        return np.empty((runs, 0, 3))
    m = np.asarray(mag_frd, dtype=float)
    if m.shape != (runs, samples, 3):
        raise ValueError(f'mag_frd must be (R, S, 3) = {(runs, samples, 3)}, not {m.shape}')
    return m


def _advance(params: EstimatorParams, state: State, f: np.ndarray, w: np.ndarray,
             dts: np.ndarray, valid: np.ndarray, parallel: bool = False,
             mag: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run the kernel on copies; return (final state rows, output rows (R, S, N_OUT))."""
    runs, samples = f.shape[:2]
    s = np.array(state.data, dtype=float, order='C', copy=True)
    out = np.empty((runs, samples, kernel.N_OUT))
    args = (kernel.pack_params(params), s, np.ascontiguousarray(f, dtype=float),
            np.ascontiguousarray(w, dtype=float),
            np.ascontiguousarray(_mag_rows(mag, runs, samples)),
            np.ascontiguousarray(dts, dtype=float),
            np.ascontiguousarray(valid, dtype=np.bool_), out)
    # numba's workqueue threading layer (its fallback without OpenMP or TBB) is not
    # thread-safe: one threaded launch at a time, a concurrent caller (say, a thread of a
    # worker pool) takes the serial loop, which gives the same numbers.
    if parallel and runs > 1 and _PARALLEL.acquire(blocking=False):
        try:
            from auv_attitude.core.estimation import kernel_parallel
            kernel_parallel.run_batch_parallel(*args)
        finally:
            _PARALLEL.release()
    else:
        kernel.run_batch(*args)
    return s, out


def step(params: EstimatorParams, state: State, f_frd: np.ndarray, omega_frd: np.ndarray,
         dt: Any, valid_input: np.ndarray | None = None, mag_frd: np.ndarray | None = None
         ) -> tuple[State, StepOutput]:
    """
    Advance the estimator by one IMU sample (:func:`kernel.step` for each run).

    The attitude in ``state`` refers to the previous sample; ``dt`` is the time since then
    (0 for the very first sample, whose attitude is the initial one).

    :param params: estimator parameters.
    :param state: state of R runs (not modified).
    :param f_frd: (R, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, 3) body rate rad/s, FRD body.
    :param dt: scalar or (R,) s since the previous sample.
    :param valid_input: optional (R,) bool; False means ignore this sample's f and omega.
    :param mag_frd: optional (R, 3) magnetic field, FRD body, calibrated (NaN: no sample);
        read with ``use_mag``.
    :return: (new state, output of this sample).
    """
    runs = state.runs
    f = np.asarray(f_frd, dtype=float).reshape(runs, 1, 3)
    w = np.asarray(omega_frd, dtype=float).reshape(runs, 1, 3)
    dts = np.broadcast_to(np.asarray(dt, dtype=float), (runs,)).reshape(runs, 1)
    valid = (np.ones((runs, 1), dtype=bool) if valid_input is None else
             np.broadcast_to(np.asarray(valid_input, dtype=bool), (runs,)).reshape(runs, 1))
    m = None if mag_frd is None else np.asarray(mag_frd, dtype=float).reshape(runs, 1, 3)
    s, out = _advance(params, state, f, w, dts, valid, mag=m)
    return State(s, params.method), StepOutput(**_unpack(out[:, 0]))


def run(params: EstimatorParams, f_frd: np.ndarray, omega_frd: np.ndarray, t: np.ndarray, *,
        mag_frd: np.ndarray | None = None, valid_input: np.ndarray | None = None,
        state: State | None = None, parallel: bool = False) -> BatchOutput:
    """
    Run the estimator over S samples of R runs (:func:`kernel.run_batch`, compiled).

    With ``parallel`` the runs are spread over numba's threads
    (:func:`kernel_parallel.run_batch_parallel`; ``NUMBA_NUM_THREADS`` caps them): the same numbers
    to the bit, in less wall time on a machine with idle cores.

    :param params: estimator parameters.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD body.
    :param t: (S,) or (R, S) sample times s (the first sample gets dt = 0).
    :param mag_frd: optional (R, S, 3) magnetic field, FRD body, calibrated (tesla, or any
        unit the ``mag_reference_norm`` and ``sensor_mag_noise`` share), NaN rows where no
        magnetometer sample belongs to an IMU sample; read with ``use_mag``.
    :param valid_input: optional (R, S) bool mask of usable samples.
    :param state: optional initial state (default :func:`init_state`).
    :param parallel: spread the runs over threads (one thread if False).
    :return: stacked outputs, every field (R, S, ...), and the final state.
    """
    f = np.asarray(f_frd, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    if f.ndim != 3 or f.shape[-1] != 3 or w.shape != f.shape:
        raise ValueError('f_frd and omega_frd must both be (R, S, 3)')
    runs, samples = f.shape[:2]
    dts = _sample_dt(t, runs)
    if dts.shape[1] != samples:
        raise ValueError('t does not match the number of samples')
    valid = (np.ones((runs, samples), dtype=bool) if valid_input is None else
             np.broadcast_to(np.asarray(valid_input, dtype=bool), (runs, samples)))
    if state is None:
        state = init_state(params, runs)
    s, out = _advance(params, state, f, w, dts, valid, parallel, mag_frd)
    return BatchOutput(t=np.asarray(t, dtype=float), state=State(s, params.method),
                       **_unpack(out))


def run_reference(params: EstimatorParams, f_frd: np.ndarray, omega_frd: np.ndarray,
                  t: np.ndarray) -> np.ndarray:
    """
    Run one estimator sample by sample from Python: the per-message path of a live node.

    Each sample is one call of :func:`kernel.step` from the interpreter, as
    :class:`auv_attitude.core.estimation.stream.StreamEstimator` makes it; this is the speed
    baseline of
    the compiled batch loop of :func:`run`, and gives the same numbers.

    :param params: estimator parameters.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD body.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD body.
    :param t: (S,) sample times s.
    :return: (R, S, 3) roll, pitch, yaw rad.
    """
    f_all = np.asarray(f_frd, dtype=float).tolist()
    w_all = np.asarray(omega_frd, dtype=float).tolist()
    dts = _sample_dt(t, 1)[0].tolist()
    p = kernel.pack_params(params)
    s = np.empty(kernel.N_STATE)
    out = np.empty(kernel.N_OUT)
    euler = common.OUTPUT_SLOTS['euler']
    rows = []
    for f_run, w_run in zip(f_all, w_all):
        kernel.reset(p, s)
        for f, w, dt in zip(f_run, w_run, dts):
            kernel.step(p, s, f[0], f[1], f[2], w[0], w[1], w[2], _NAN, _NAN, _NAN, dt, True,
                        out)
            rows.append(out[euler].tolist())
    return np.array(rows, dtype=float).reshape(len(f_all), len(dts), 3)


def warm_kernel() -> float:
    """
    Compile (or load from numba's on-disk cache) every entry point of the estimator kernel.

    Every method's step (each is a branch of the one compiled step), both batch loops, and
    the helpers this module vectorises.  The first call in a fresh checkout or install
    compiles for tens of seconds; afterwards each process loads the cached machine code
    (:mod:`auv_attitude.core.analysis.warm` compiles all of the core's compiled code).

    :return: seconds it took.
    """
    import time
    t0 = time.perf_counter()
    p = kernel.pack_params(EstimatorParams())
    s = np.zeros((1, kernel.N_STATE))
    out = np.zeros((1, 1, kernel.N_OUT))
    kernel.reset(p, s[0])
    kernel.step(p, s[0], 0.0, 0.0, -9.8, 0.0, 0.0, 0.0, _NAN, _NAN, _NAN, 0.01, True,
                out[0, 0])
    from auv_attitude.core.estimation import kernel_parallel
    for loop in (kernel.run_batch, kernel_parallel.run_batch_parallel):
        loop(p, s, np.zeros((1, 1, 3)), np.zeros((1, 1, 3)), np.zeros((1, 0, 3)), np.zeros((1, 1)),
             np.ones((1, 1), dtype=np.bool_), out)
    kernel.enu_pose(out[0, 0], np.zeros(7))
    kernel.world_pose(out[0, 0], np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(14))
    common.accel_tilt(0.0, 0.0, -9.8)
    common.euler_rates(0.0, 0.0, 0.0, 0.0, 0.0)
    _weighted.sigmoid_weight(0.0, 0.0, 1.0)
    _weighted.rate_weight(0.0, 1.0)
    kernel.euler_errors_deg(np.zeros((1, 1, 3)), np.zeros((1, 1, 3)),
                            np.ones((1, 1), dtype=np.bool_), np.empty((1, 1, 3)))
    return time.perf_counter() - t0


def _row(field: dataclasses.Field, tunable: bool) -> str:
    meta = field.metadata
    if meta.get('choices'):
        allowed = ' \\| '.join(meta['choices'])
    elif meta.get('low') is not None or meta.get('high') is not None:
        allowed = f'[{meta.get("low")}, {meta.get("high")}]'
    else:
        allowed = ''
    cells = (f'`{field.name}`', f'`{field.default!r}`', meta.get('unit') or "''", allowed,
             'yes' if tunable else 'no', meta.get('description', ''), meta.get('source', ''))
    return '| ' + ' | '.join(str(c).replace('|', '\\|') if i != 3 else c
                             for i, c in enumerate(cells)) + ' |'


_HEAD = ('| parameter | default | unit | allowed | tunable | what it is | from |\n'
         '|---|---|---|---|---|---|---|')


def docs_markdown() -> str:
    """
    Return docs/ESTIMATORS.md: every registered estimator and its parameters, from the code.

    :return: Markdown text (``python -m auv_attitude.core.estimation.estimators`` prints it).
    """
    lines = ['# The estimators', '',
             'Written by `python -m auv_attitude.core.estimation.estimators > docs/ESTIMATORS.md`'
             ' from the declarations in `auv_attitude/core/estimation/methods/` (a test keeps '
             'this file equal to its output). Every parameter is a parameter of the '
             '`attitude_estimator` node and a key of `config/attitude_estimator.yaml`.', '',
             '| method | what it is | own state | gyro bias (`imu/gyro_bias`) | covariance |',
             '|---|---|---|---|---|']
    for e in registry.ESTIMATORS:
        kind = e.covariance_kind(EstimatorParams(method=e.name))
        if callable(e.covariance):
            kind += ' (at the defaults; it depends on a parameter)'
        state = ', '.join(f'{n} ({k})' for n, k in e.state) or 'none'
        lines.append(f'| `{e.name}` | {e.summary} | {state} | {e.bias or "no"} | {kind} |')
    lines += ['', '## Parameters every method reads', '',
              '`method` chooses the estimator (' + ', '.join(f'`{m}`' for m in METHODS)
              + '). A tunable parameter may change while the node runs (`ros2 param set`); '
              'the others are read at start.', '', _HEAD]
    lines += [_row(f, f.name in TUNABLE) for f in dataclasses.fields(common.CommonParams)]
    for e in registry.ESTIMATORS:
        fields = dataclasses.fields(e.params)
        lines += ['', f'## `{e.name}`', '', e.summary[0].upper() + e.summary[1:] + '.', '']
        lines += ([_HEAD] + [_row(f, f.name in TUNABLE) for f in fields] if fields
                  else ['No parameters of its own.'])
    return '\n'.join(lines) + '\n'


if __name__ == '__main__':
    print(docs_markdown(), end='')
