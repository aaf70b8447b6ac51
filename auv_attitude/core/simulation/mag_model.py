# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Magnetometer model beside the IMU: the earth field, the launcher's steel, the thrusters, iron.

Per run ``r`` and magnetometer sample ``j`` (time ``t_j``), in FRD body axes at the sensor::

    m = A R_bw(t_j) (B_earth + B_tube(d_j)) + h + B_thruster(t_j) + n

- ``B_earth`` (NED, tesla): the field of a place, from its total intensity ``F``, inclination
  (dip) ``I`` (positive down) and declination ``D`` (east of true north):
  ``F (cos I cos D, cos I sin D, sin I)``.
- ``B_tube(d) = tube_fraction F u_r exp(-d / tube_decay_length)`` (NED): the steel launch tube's
  distortion of the field, a world-frame vector of a fixed fraction of ``F`` in a direction
  ``u_r`` drawn once per run (uniform on the sphere), decaying with the distance ``d`` of the
  vehicle from the tube mouth (its position at t = 0, tube exit: ``d = |p(t) - p(0)|``, the
  distance travelled on the straight exit path).
- ``R_bw`` the true attitude, world to body (the inverse of ``q_ned_frd``), interpolated on
  the shortest arc to the magnetometer's own time when it falls between IMU samples.
- ``A = I + E`` the soft-iron matrix (``E`` symmetric, its six terms drawn once per run) and
  ``h`` the hard-iron offset (three values per run), tesla.
- ``B_thruster(t) = thruster_field v_r (1 + thruster_ripple sin(2 pi f (t - t_m) + phi_r))``
  for ``t >= t_m``, the motor start of the launch (``scenario.motor_start_time``), else 0: the
  field of the motor current, body-fixed, in a direction ``v_r`` and with a ripple phase
  ``phi_r`` drawn once per run.  It is added after the soft iron: it is the vehicle's own
  field, which a calibration made before the motor runs does not see.
- ``n`` white noise, ``N(0, noise^2)`` per axis and sample.

The magnetometer samples at ``rate_hz`` from t = 0; each sample goes to the first IMU sample at
or after its time (the IMU row at which it is the newest magnetometer sample), and the rows
without one are NaN.  The per-run values are drawn from one block of unit draws
(:func:`draw_mag_errors`) whether or not a disturbance is on, so switching one off (the
"undisturbed" comparison) changes nothing else.  docs/IMU_MODEL.md section 7 describes the
model, its defaults and their sources.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, NamedTuple

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, from_mapping, param, validate
import numpy as np

DEG = math.pi / 180.0  # rad per degree
#: Standard normals drawn per run, in this column order: hard iron xyz, soft iron (xx, yy, zz,
#: xy, xz, yz), tube direction xyz, thruster direction xyz, ripple phase (two: the angle of a
#: normal pair is uniform).
N_DRAWS = 17

_ASSUMED = 'assumed'
_PLACE = ('assumed: a mid-latitude place (the earth field is about 25-65 uT, its dip about '
          '60-70 deg at 45-60 deg latitude)')


@dataclasses.dataclass(frozen=True)
class MagSpec:
    """The magnetometer, the earth field at the place and the disturbances, SI units."""

    enabled: bool = param(
        True, unit='', source='design: the heading work needs one; false = a 6D IMU',
        description='a magnetometer beside the IMU (false: no magnetometer samples, launch_sim '
                    'publishes no imu/mag)')
    rate_hz: float = param(
        50.0, unit='Hz', low=0.1, high=1000.0,
        source='assumed: typical MEMS magnetometer output rates are 10-100 Hz',
        description='magnetometer sample rate, at most the IMU rate; each sample goes to the '
                    'first IMU sample at or after its time')
    total_intensity: float = param(
        50.0e-6, unit='T', low=1.0e-6, high=1.0e-3, source=_PLACE,
        description='total intensity F of the earth field at the place')
    inclination_deg: float = param(
        60.0, unit='deg', low=-90.0, high=90.0, source=_PLACE,
        description='inclination (dip) of the earth field, positive down (NED)')
    declination_deg: float = param(
        0.0, unit='deg', low=-180.0, high=180.0,
        source="assumed 0, as the estimators' default mag_declination_deg",
        description='declination of the earth field, east of true north positive')
    noise: float = param(
        0.3e-6, unit='T', low=0.0, high=1.0e-4,
        source='assumed: MEMS magnetometer datasheets give 0.1-0.6 uT rms',
        description='white noise per axis and sample, 1-sigma')
    hard_iron: float = param(
        1.0e-6, unit='T', low=0.0, high=1.0e-3, source=_ASSUMED + ': small (a few % of F)',
        description='hard-iron offset per axis, 1-sigma, drawn once per run')
    soft_iron: float = param(
        0.01, unit='', low=0.0, high=0.3, source=_ASSUMED + ': small (1 %)',
        description='soft iron: each of the six terms of the symmetric deviation of the '
                    'soft-iron matrix from identity, 1-sigma, drawn once per run')
    tube_disturbance: bool = param(
        True, unit='', source='design: a steel launch tube distorts the field',
        description="add the launch tube's field (false: the undisturbed case)")
    tube_fraction: float = param(
        0.5, unit='', low=0.0, high=10.0,
        source=_ASSUMED + ': a steel tube around the sensor can bend the field by half of it',
        description="magnitude of the tube's field at the tube mouth, as a fraction of the "
                    'total intensity; its direction is drawn once per run')
    tube_decay_length: float = param(
        2.0, unit='m', low=0.01, high=1000.0,
        source=_ASSUMED + ": a few tube diameters (the tube is about the vehicle's 0.25 m)",
        description="length L of the decay exp(-d / L) of the tube's field with the distance "
                    'd from the tube mouth')
    thruster_disturbance: bool = param(
        True, unit='', source='design: the motor current has a field',
        description="add the thruster current's field from motor start (false: the "
                    'undisturbed case)')
    thruster_field: float = param(
        2.0e-6, unit='T', low=0.0, high=1.0e-3,
        source=_ASSUMED + ': tens of amperes a few decimetres from the sensor',
        description='magnitude of the body-fixed field of the motor current; its direction is '
                    'drawn once per run')
    thruster_ripple: float = param(
        0.1, unit='', low=0.0, high=1.0, source=_ASSUMED,
        description="relative amplitude of the slow ripple of the thruster's field")
    thruster_ripple_hz: float = param(
        0.5, unit='Hz', low=0.0, high=100.0, source=_ASSUMED + ': slow load changes',
        description="frequency of the ripple of the thruster's field; its phase is drawn once "
                    'per run')

    def __post_init__(self) -> None:
        """Validate every field against its declared type, range and choices."""
        validate(self, prefix='mag.')


def load_mag_spec(flat: Mapping[str, Any], *, prefix: str = 'mag.') -> MagSpec:
    """
    Build a :class:`MagSpec` from flat dotted parameter names.

    :param flat: flat mapping (``{'mag.rate_hz': 50.0, ...}``); other names are ignored.
    :param prefix: prefix of the magnetometer parameters.
    :return: the validated spec; missing names keep their defaults.
    :raises ConfigError: naming the offending parameter.
    """
    return from_mapping(MagSpec, flat, prefix=prefix)


def earth_field_ned(spec: MagSpec) -> np.ndarray:
    """
    Return the earth field of the place.

    :param spec: the magnetometer spec.
    :return: (3,) tesla, NED.
    """
    inc, dec = spec.inclination_deg * DEG, spec.declination_deg * DEG
    return spec.total_intensity * np.array([math.cos(inc) * math.cos(dec),
                                            math.cos(inc) * math.sin(dec), math.sin(inc)])


def noise_variance(spec: MagSpec) -> np.ndarray:
    """
    Return the per-sample noise variance of each axis (a sign flip to FLU keeps it).

    :param spec: the magnetometer spec.
    :return: (3,) T^2.
    """
    return np.full(3, spec.noise ** 2)


@dataclasses.dataclass(frozen=True)
class MagErrors:
    """
    The per-run draws of the magnetometer model, SI units.

    :param hard_iron: (R, 3) tesla, FRD.
    :param soft_iron: (R, 3, 3) the symmetric soft-iron matrix ``A`` (identity + deviation).
    :param tube_direction: (R, 3) unit vector, NED, of the tube's field.
    :param thruster_direction: (R, 3) unit vector, FRD, of the thruster's field.
    :param ripple_phase: (R,) rad.
    :param noise_sigma: 1-sigma of the white noise, tesla (0 without sensor errors).
    """

    hard_iron: np.ndarray
    soft_iron: np.ndarray
    tube_direction: np.ndarray
    thruster_direction: np.ndarray
    ripple_phase: np.ndarray
    noise_sigma: float

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.hard_iron.shape[0])


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def draw_mag_errors(spec: MagSpec, runs: int, rng: np.random.Generator, *,
                    sensor_errors: bool = True) -> MagErrors:
    """
    Draw the per-run values of ``runs`` runs.

    One ``(runs, N_DRAWS)`` block of standard normals is taken from ``rng`` in every case
    (columns: :data:`N_DRAWS`), so the first k runs are the same for any ``runs >= k`` and no
    switch changes another term's draw.  Directions are normalised normal triples (uniform on
    the sphere), the phase the angle of a normal pair (uniform on the circle).

    :param spec: the magnetometer spec.
    :param runs: R >= 1.
    :param rng: seeded numpy Generator.
    :param sensor_errors: draw the iron and the noise (else none: ``A = I``, ``h = 0``, no
        noise; the disturbances are the environment's and stay as configured).
    :return: the draws.
    """
    runs = int(runs)
    unit = rng.standard_normal((runs, N_DRAWS))
    phase = np.arctan2(unit[:, 15], unit[:, 16])
    k = 1.0 if sensor_errors else 0.0
    soft = np.broadcast_to(np.eye(3), (runs, 3, 3)).copy()
    e = k * spec.soft_iron * unit[:, 3:9]
    for c, (i, j) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))):
        soft[:, i, j] += e[:, c]
        if i != j:
            soft[:, j, i] += e[:, c]
    return MagErrors(hard_iron=k * spec.hard_iron * unit[:, 0:3], soft_iron=soft,
                     tube_direction=_unit(unit[:, 9:12]),
                     thruster_direction=_unit(unit[:, 12:15]), ripple_phase=phase,
                     noise_sigma=k * spec.noise)


def sample_rows(t: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the magnetometer's sample times and the IMU rows they go to.

    :param t: (S,) IMU sample times, s, increasing, from t[0].
    :param rate_hz: magnetometer rate, Hz, at most the IMU's.
    :return: ``(rows, t_mag)``: (M,) int index of the first IMU sample at or after each
        magnetometer sample (distinct, increasing) and (M,) its time, s.
    :raises ConfigError: when the magnetometer is faster than the IMU.
    """
    t = np.asarray(t, dtype=float)
    if t.size > 1 and rate_hz * (t[1] - t[0]) > 1.0 + 1e-9:
        raise ConfigError(f"parameter 'mag.rate_hz': {rate_hz:g} Hz is above the IMU rate "
                          f'({1.0 / (t[1] - t[0]):g} Hz); at most one magnetometer sample '
                          'goes to an IMU sample')
    span = float(t[-1] - t[0])
    count = int(math.floor(span * rate_hz + 1e-9)) + 1
    t_mag = t[0] + np.arange(count) / float(rate_hz)
    # A tolerance of 1e-9 of a period: a sample on an IMU stamp goes to that stamp's row.
    tol = 1e-9 * (t[1] - t[0]) if t.size > 1 else 0.0
    rows = np.searchsorted(t, t_mag - tol, side='left')
    keep = rows < t.size
    return rows[keep], t_mag[keep]


def _at(t: np.ndarray, rows: np.ndarray, t_mag: np.ndarray) -> np.ndarray:
    """Return the fraction (M,) of the way from row-1 to row at each magnetometer time."""
    prev = np.maximum(rows - 1, 0)
    dt = t[rows] - t[prev]
    with np.errstate(invalid='ignore', divide='ignore'):
        s = np.where(dt > 0.0, (t_mag - t[prev]) / dt, 1.0)
    return np.clip(s, 0.0, 1.0)


def truth_at(t: np.ndarray, q_ned_frd: np.ndarray, p_ned: np.ndarray, rows: np.ndarray,
             t_mag: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the true attitude and position at the magnetometer's sample times.

    Between two IMU samples the attitude is interpolated on the shortest arc and the position
    linearly; a time on an IMU sample takes that sample's values exactly.

    :param t: (S,) IMU sample times, s.
    :param q_ned_frd: (R, S, 4) xyzw true attitude.
    :param p_ned: (R, S, 3) true position, m.
    :param rows: (M,) rows of :func:`sample_rows`.
    :param t_mag: (M,) magnetometer times, s.
    :return: (R, M, 4) xyzw and (R, M, 3) m.
    """
    s = _at(np.asarray(t, dtype=float), rows, t_mag)
    prev = np.maximum(rows - 1, 0)
    q1, p1 = q_ned_frd[:, rows], p_ned[:, rows]
    between = s < 1.0 - 1e-12
    if not between.any():
        return np.array(q1), np.array(p1)
    q = np.array(q1)
    p = np.array(p1)
    q0, p0 = q_ned_frd[:, prev[between]], p_ned[:, prev[between]]
    sb = s[between]
    runs = q.shape[0]
    q[:, between] = frames.quat_slerp(q0.reshape(-1, 4), q1[:, between].reshape(-1, 4),
                                      np.broadcast_to(sb, (runs, sb.size)).reshape(-1)
                                      ).reshape(runs, -1, 4)
    p[:, between] = p0 + (p1[:, between] - p0) * sb[:, None]
    return q, p


def tube_field_ned(spec: MagSpec, errors: MagErrors, distance: np.ndarray) -> np.ndarray:
    """
    Return the launch tube's field at distances from the tube mouth.

    :param spec: the magnetometer spec (zero when ``tube_disturbance`` is off).
    :param errors: the per-run draws (the direction).
    :param distance: (R or 1, M) m from the tube mouth.
    :return: (R, M, 3) tesla, NED.
    """
    on = float(spec.tube_disturbance)
    size = on * spec.tube_fraction * spec.total_intensity * np.exp(
        -np.asarray(distance, dtype=float) / spec.tube_decay_length)
    return size[..., None] * errors.tube_direction[:, None, :]


def thruster_field_frd(spec: MagSpec, errors: MagErrors, t_mag: np.ndarray,
                       motor_start: np.ndarray) -> np.ndarray:
    """
    Return the thruster current's field: zero before the motor start, then on with a ripple.

    :param spec: the magnetometer spec (zero when ``thruster_disturbance`` is off).
    :param errors: the per-run draws (direction, ripple phase).
    :param t_mag: (M,) s.
    :param motor_start: (R or 1,) s, the motor start of each run.
    :return: (R, M, 3) tesla, FRD.
    """
    t_on = np.asarray(motor_start, dtype=float)[:, None]
    since = np.asarray(t_mag, dtype=float)[None, :] - t_on
    ripple = 1.0 + spec.thruster_ripple * np.sin(
        2.0 * math.pi * spec.thruster_ripple_hz * since + errors.ripple_phase[:, None])
    size = float(spec.thruster_disturbance) * spec.thruster_field * np.where(
        since >= 0.0, ripple, 0.0)
    return size[..., None] * errors.thruster_direction[:, None, :]


class MagMeasurement(NamedTuple):
    """Magnetometer samples on the IMU's rows."""

    mag_frd: np.ndarray   # (R, S, 3) tesla, FRD; NaN on rows without a sample
    t_mag: np.ndarray     # (S,) s, the time of the sample in each row; NaN without one


def measure_mag(spec: MagSpec, errors: MagErrors, t: np.ndarray, q_ned_frd: np.ndarray,
                p_ned: np.ndarray, motor_start: np.ndarray,
                rng: np.random.Generator) -> MagMeasurement:
    """
    Sample the magnetometer over a launch (the module's model).

    :param spec: the magnetometer spec.
    :param errors: the per-run draws, :func:`draw_mag_errors`.
    :param t: (S,) IMU sample times, s, from tube exit (t = 0: the vehicle at the mouth).
    :param q_ned_frd: (R or 1, S, 4) xyzw true attitude.
    :param p_ned: (R or 1, S, 3) true position, m.
    :param motor_start: (R or 1,) motor start, s.
    :param rng: seeded numpy Generator of the noise: one (R, M, 3) block of normals.
    :return: the samples on the IMU rows.
    """
    runs = errors.runs
    t = np.asarray(t, dtype=float)
    rows, t_mag = sample_rows(t, spec.rate_hz)
    q, p = truth_at(t, np.asarray(q_ned_frd, dtype=float), np.asarray(p_ned, dtype=float),
                    rows, t_mag)
    p0 = np.asarray(p_ned, dtype=float)[:, :1]
    distance = np.linalg.norm(p - p0, axis=-1)
    b_world = earth_field_ned(spec) + tube_field_ned(spec, errors, distance)
    b_body = frames.quat_rotate_inverse(q, b_world)
    reading = np.einsum('rij,rmj->rmi', errors.soft_iron, b_body)
    reading += errors.hard_iron[:, None, :]
    reading += thruster_field_frd(spec, errors, t_mag, np.broadcast_to(
        np.asarray(motor_start, dtype=float), (runs,)))
    noise = rng.standard_normal((runs, t_mag.size, 3))
    reading += errors.noise_sigma * noise
    out = np.full((runs, t.size, 3), np.nan)
    out[:, rows] = reading
    stamps = np.full(t.size, np.nan)
    stamps[rows] = t_mag
    return MagMeasurement(out, stamps)


def remove_iron(mag_frd: np.ndarray, errors: MagErrors) -> np.ndarray:
    """
    Return the readings with their hard and soft iron removed (a perfect calibration).

    ``A^-1 (m - h)``: what a sensor calibrated before the launch gives (the thruster's field,
    which appears only once the motor runs, stays in it).  NaN rows stay NaN.

    :param mag_frd: (R, S, 3) tesla, FRD.
    :param errors: the per-run draws.
    :return: (R, S, 3) tesla, FRD.
    """
    inv = np.linalg.inv(errors.soft_iron)
    return np.einsum('rij,rsj->rsi', inv, np.asarray(mag_frd) - errors.hard_iron[:, None, :])
