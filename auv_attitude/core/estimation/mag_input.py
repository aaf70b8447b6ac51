# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The magnetometer input: each sample checked, corrected for hard and soft iron, paired by stamp.

Pure bookkeeping shared by the live node and the offline replay, as
:mod:`auv_attitude.core.estimation.input_guard` is for the IMU samples, so both treat a bad
magnetometer sample the same way and count it under the same name.

**Correction.**  :func:`correct` is the one place of ``b = soft_iron @ (m - hard_iron)``
(:class:`auv_attitude.core.analysis.mag_calibration.MagCalibration` applies it too).

**Checks** (:class:`MagGuard`, each counted under its own name, in this order):

================  =============================================================  =========
case              condition                                                      action
================  =============================================================  =========
``nonfinite``     any NaN or Inf, or a norm beyond the double range              reject
``saturated``     a component at or beyond ``mag_range`` (the sensor's full      reject
                  scale, T: a clipped axis says nothing of the field's
                  direction)
``zero_norm``     ``|m|`` below :data:`MIN_NORM` (a dead or unread sensor)         reject
``duplicate``     stamp equal to the previous accepted one                       reject
``backwards``     stamp earlier than the previous one by up to ``reset_jump``     reject
``restart``       stamp earlier by more than ``reset_jump`` (a restarted          accept, the
                  stream)                                                        pending
                                                                                 samples
                                                                                 dropped
``implausible``   ``|m|`` above :data:`IMPLAUSIBLE_NORM` (1 mT) but within full   accept,
                  scale                                                          counted
================  =============================================================  =========

The earth's field is 25-65 uT everywhere; a reading 100 times that is most likely a fault,
but beside steel, a magnet or a motor fields of a few mT are real, so such a sample is only
flagged (the estimator's disturbance detection decides what it is worth).  The checks read the
raw reading, before the correction: the full scale is the sensor's.

**Units.**  ``sensor_msgs/MagneticField`` is in tesla: the earth's field reads about 5e-5.  A
driver that publishes uT reads about 50, one in gauss about 0.5, one in nT about 50000
(:func:`unit_suspicions`, judged once on the first :data:`UNIT_SAMPLES` finite samples and
warned about once, as the IMU's units are).

**Pairing** (:class:`MagPairer` for a stream, :func:`pair` for arrays, the same rule): an IMU
sample at stamp ``t`` gets the newest magnetometer sample stamped at or before ``t``, no
older than ``mag_max_age``, and not used before.  Each magnetometer sample is used at most
once, so a magnetometer slower than the IMU gives one measurement per its own sample (the IMU
samples between get none), and one faster than the IMU gives the newest sample per IMU
sample (the older ones are ``superseded``).  A newest sample older than ``mag_max_age`` at the
IMU stamp is dropped as ``stale`` (a late or stopped magnetometer gives no measurement rather
than an old one).  The pairer holds the samples stamped after the IMU's latest stamp until an
IMU sample reaches them (a magnetometer message may arrive before the IMU message of the same
instant), at most :data:`MAX_PENDING` of them.
"""

from __future__ import annotations

import collections
import dataclasses
import math

from auv_attitude.core.params import ConfigError, param, shown
import numpy as np

#: T; a norm below this is no reading (one count of a 16-bit magnetometer is about 1.5e-7 T).
MIN_NORM = 1e-8
#: T; a norm above this (15 times the strongest earth field) is flagged ``implausible``.
IMPLAUSIBLE_NORM = 1e-3
#: The first finite samples whose norms the unit check reads.
UNIT_SAMPLES = 50
#: Most samples the pairer holds ahead of the IMU (a stopped IMU must not grow it).
MAX_PENDING = 1000
#: The guard's counters (:class:`MagGuard`), then the pairing's (:class:`MagPairer`).
GUARD_COUNTERS = ('accepted', 'nonfinite', 'saturated', 'zero_norm', 'duplicate', 'backwards',
                  'restart', 'implausible')
PAIR_COUNTERS = ('paired', 'stale', 'superseded')
#: The units a magnetometer may be read in by mistake, keyed as :func:`unit_suspicions` names
#: them.
MAG_IN_UT, MAG_IN_GAUSS, MAG_IN_NT, MAG_TOO_SMALL = 'mag_ut', 'mag_gauss', 'mag_nt', 'mag_small'
IDENTITY9 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
#: Largest condition number of a soft-iron matrix taken (a correction is near a scaled
#: rotation; beyond this it is singular for any purpose).
MAX_CONDITION = 1e6


@dataclasses.dataclass(frozen=True)
class MagInputParams:
    """The magnetometer input's calibration and checks (no prefix, imu_tools' bias names)."""

    mag_bias_x: float = param(0.0, unit='T', low=-0.1, high=0.1,
                              description="Hard-iron offset removed from the magnetometer's "
                                          'x reading (imu_filter_madgwick mag_bias_x)')
    mag_bias_y: float = param(0.0, unit='T', low=-0.1, high=0.1,
                              description="Hard-iron offset removed from the magnetometer's "
                                          'y reading (imu_filter_madgwick mag_bias_y)')
    mag_bias_z: float = param(0.0, unit='T', low=-0.1, high=0.1,
                              description="Hard-iron offset removed from the magnetometer's "
                                          'z reading (imu_filter_madgwick mag_bias_z)')
    mag_soft_iron: tuple = param(
        IDENTITY9, unit='', low=-1e6, high=1e6,
        description='Soft-iron correction, 9 numbers row-major: field = this @ (reading - '
                    'mag_bias); identity = none; a singular matrix is refused')
    mag_max_age: float = param(
        0.05, unit='s', low=0.0, high=10.0, source='design: a heading error of at most the '
        'turn rate times this, 3 deg at 60 deg/s',
        description='An IMU sample takes the newest unused magnetometer sample stamped at or '
                    'before it and no older than this; older ones are dropped (stale)')
    mag_range: float = param(
        4.9e-3, unit='T', low=1e-6, high=1.0,
        source='a common MEMS magnetometer full scale (AK8963, AK09916: +-4912 uT)',
        description='Magnetometer full scale per axis; a sample with an axis at or beyond '
                    '+-this is rejected (saturated)')

    def __post_init__(self):
        """Refuse a non-finite or singular soft-iron matrix (one line)."""
        soft_iron_matrix(self.mag_soft_iron)

    @property
    def hard_iron(self) -> np.ndarray:
        """Return the hard-iron offset, (3,) T."""
        return np.array([self.mag_bias_x, self.mag_bias_y, self.mag_bias_z])

    @property
    def soft_iron(self) -> np.ndarray:
        """Return the soft-iron matrix, (3, 3)."""
        return soft_iron_matrix(self.mag_soft_iron)


#: The names of :class:`MagInputParams` (they share the estimator's empty prefix).
MAG_INPUT_NAMES = frozenset(f.name for f in dataclasses.fields(MagInputParams))


def soft_iron_matrix(values) -> np.ndarray:
    """
    Return 9 row-major numbers as a soft-iron matrix, refusing what cannot correct a field.

    :param values: 9 numbers.
    :return: (3, 3).
    :raises ConfigError: not 9 numbers, a non-finite one, or a singular matrix (condition
        number above :data:`MAX_CONDITION`): one line naming ``mag_soft_iron``.
    """
    try:
        m = np.asarray(values, dtype=float).reshape(3, 3)
    except (TypeError, ValueError):
        raise ConfigError(f"parameter 'mag_soft_iron': {shown(values)} is not 9 numbers "
                          '(row-major 3 x 3)') from None
    if not np.all(np.isfinite(m)):
        raise ConfigError(f"parameter 'mag_soft_iron': {shown(tuple(values))} has a "
                          'non-finite entry')
    cond = float(np.linalg.cond(m))
    if not cond <= MAX_CONDITION:
        raise ConfigError(f"parameter 'mag_soft_iron': {shown(tuple(values))} is singular "
                          f'(condition number {cond:.3g}, at most {MAX_CONDITION:g}): it would '
                          'flatten the field onto a plane or a line')
    return m


def correct(m: np.ndarray, hard_iron: np.ndarray, soft_iron: np.ndarray) -> np.ndarray:
    """
    Return calibrated readings: ``soft_iron @ (m - hard_iron)``.

    :param m: (3,) or (..., 3) raw readings, any unit.
    :param hard_iron: (3,) offset, the readings' unit.
    :param soft_iron: (3, 3) correction.
    :return: the same shape as ``m``.
    """
    return (np.asarray(m, dtype=float) - hard_iron) @ np.asarray(soft_iron).T


def unit_suspicions(norms) -> list[tuple[str, str]]:
    """
    Return (kind, sentence) when magnetometer readings look like another unit than tesla.

    The earth's field is 25-65 uT (2.5e-5 to 6.5e-5 T); with a vehicle's own field and steel
    nearby the median norm stays within a few times that.  A median norm of 2 to 2000 is uT
    (or mG), 0.05 to 2 gauss, 2000 to 2e6 nT; one below 1e-7 T but not zero (a dead sensor)
    is tesla converted once more (divided by 1e6 as if it were uT).

    :param norms: norms of the first readings, as read.
    :return: ``[(kind, sentence)]`` with kind one of :data:`MAG_IN_UT`, :data:`MAG_IN_GAUSS`,
        :data:`MAG_IN_NT`, :data:`MAG_TOO_SMALL`; empty when the readings look like tesla (or
        no reading).
    """
    if not len(norms):
        return []
    norm = float(np.median(norms))
    if 0.0 < norm < 1e-7:
        return [(MAG_TOO_SMALL, f'the magnetometer reads a median |m| of {norm:.4g} T, far '
                                'below the earth field (2.5e-5 to 6.5e-5 T): a reading in T '
                                'converted as if it were uT?')]
    for low, high, kind, unit in ((0.05, 2.0, MAG_IN_GAUSS, 'gauss'),
                                  (2.0, 2000.0, MAG_IN_UT, 'uT'),
                                  (2000.0, 2e6, MAG_IN_NT, 'nT')):
        if low <= norm < high:
            return [(kind, f'the magnetometer reads a median |m| of {norm:.4g}: that is '
                           f'{unit}, not T (the earth field is 2.5e-5 to 6.5e-5 T)')]
    return []


class MagGuard:
    """Check magnetometer samples by their values and stamps, keep the counters."""

    def __init__(self, params: MagInputParams, reset_jump: float = 1.0):
        """
        Start with no sample.

        :param params: the full scale (``mag_range``) and the rest of the input's parameters.
        :param reset_jump: s; a stamp earlier than the previous by more than this is a
            restarted stream (the IMU guard's ``input.reset_jump``).
        """
        self.params = params
        self.reset_jump_ns = int(round(reset_jump * 1e9))
        self.counts = dict.fromkeys(GUARD_COUNTERS, 0)
        self.last_ns: int | None = None
        #: :func:`unit_suspicions` of the first :data:`UNIT_SAMPLES` finite samples.
        self.unit_warnings: list[str] = []
        self._unit_norms: list[float] | None = []
        #: Whether the last accepted sample restarted the stream.
        self.restarted = False

    def check(self, t_ns: int, m: np.ndarray) -> bool:
        """
        Check one sample (the module docstring's table).

        :param t_ns: measurement stamp, ns.
        :param m: (3,) raw reading, T.
        :return: whether it is accepted (``implausible`` ones are).
        """
        x, y, z = float(m[0]), float(m[1]), float(m[2])
        self.restarted = False
        if not all(map(math.isfinite, (x, y, z))):
            self.counts['nonfinite'] += 1
            return False
        norm = math.sqrt(x * x + y * y + z * z)
        if not math.isfinite(norm):
            self.counts['nonfinite'] += 1
            return False
        if self._unit_norms is not None:
            self._unit_norms.append(norm)
            if len(self._unit_norms) >= UNIT_SAMPLES:
                self.unit_warnings = [text for _, text in unit_suspicions(self._unit_norms)]
                self._unit_norms = None
        if max(abs(x), abs(y), abs(z)) >= self.params.mag_range:
            self.counts['saturated'] += 1
            return False
        if norm < MIN_NORM:
            self.counts['zero_norm'] += 1
            return False
        if self.last_ns is not None:
            if t_ns == self.last_ns:
                self.counts['duplicate'] += 1
                return False
            if t_ns < self.last_ns:
                if self.last_ns - t_ns <= self.reset_jump_ns:
                    self.counts['backwards'] += 1
                    return False
                self.counts['restart'] += 1
                self.restarted = True
        self.last_ns = t_ns
        self.counts['accepted'] += 1
        if norm > IMPLAUSIBLE_NORM:
            self.counts['implausible'] += 1
        return True


class MagPairer:
    """Pair magnetometer samples to IMU stamps, one at a time (the module docstring's rule)."""

    def __init__(self, max_age: float):
        """
        Start with no sample.

        :param max_age: s, the oldest a sample may be at the IMU stamp.
        """
        self.max_age_ns = int(round(max_age * 1e9))
        self.counts = dict.fromkeys(PAIR_COUNTERS, 0)
        self._pending: collections.deque = collections.deque()  # (t_ns, (3,)), increasing

    def add(self, t_ns: int, m: np.ndarray) -> None:
        """
        Hold a checked magnetometer sample until an IMU sample reaches its stamp.

        :param t_ns: its stamp, ns, later than the previous one added (:class:`MagGuard`).
        :param m: (3,) its value (calibrated, any frame).
        """
        self._pending.append((t_ns, m))
        if len(self._pending) > MAX_PENDING:
            self._pending.popleft()
            self.counts['superseded'] += 1

    def clear(self) -> None:
        """Drop the samples held (a restarted stream), counted as superseded."""
        self.counts['superseded'] += len(self._pending)
        self._pending.clear()

    def holds(self, t_ns: int) -> bool:
        """
        Return whether a sample held is stamped at or after ``t_ns``.

        Then every sample up to ``t_ns`` has been added (stamps increase): the caller need not
        look for more before :meth:`take` at ``t_ns``.
        """
        return bool(self._pending) and self._pending[-1][0] >= t_ns

    def take(self, t_ns: int) -> np.ndarray | None:
        """
        Return the magnetometer sample of the IMU sample stamped ``t_ns``, or None.

        :param t_ns: the IMU sample's stamp, ns.
        :return: (3,) the newest unused sample stamped at or before ``t_ns`` when it is no
            older than ``max_age``, else None.
        """
        pending = self._pending
        newest = None
        while pending and pending[0][0] <= t_ns:
            if newest is not None:
                self.counts['superseded'] += 1
            newest = pending.popleft()
        if newest is None:
            return None
        if t_ns - newest[0] > self.max_age_ns:
            self.counts['stale'] += 1
            return None
        self.counts['paired'] += 1
        return newest[1]


def pair(t_imu_ns: np.ndarray, t_mag_ns: np.ndarray, mag: np.ndarray, max_age: float,
         counts: dict | None = None) -> np.ndarray:
    """
    Pair magnetometer samples to IMU stamps, all at once (:class:`MagPairer`'s rule).

    :param t_imu_ns: (N,) IMU stamps, ns, in the order the samples come.
    :param t_mag_ns: (M,) magnetometer stamps, ns, strictly increasing.
    :param mag: (M, 3) magnetometer values.
    :param max_age: s, the oldest a sample may be at the IMU stamp.
    :param counts: a dict that receives :data:`PAIR_COUNTERS` (added to), or None.
    :return: (N, 3): each IMU sample's magnetometer sample, NaN rows without one.
    """
    t_imu = np.asarray(t_imu_ns, dtype=np.int64)
    t_mag = np.asarray(t_mag_ns, dtype=np.int64)
    mag = np.asarray(mag, dtype=float).reshape(-1, 3)
    if len(t_mag) != len(mag):
        raise ValueError(f'{len(t_mag)} magnetometer stamps, {len(mag)} samples')
    if np.any(np.diff(t_mag) <= 0):
        raise ValueError('magnetometer stamps must be strictly increasing')
    out = np.full((len(t_imu), 3), np.nan)
    if not len(t_imu):
        return out
    newest = np.searchsorted(t_mag, t_imu, side='right') - 1  # at or before each stamp
    reached = np.maximum.accumulate(newest)  # the newest sample any IMU sample so far reached
    before = np.concatenate([[-1], reached[:-1]])
    new = newest > before  # a sample no earlier IMU sample took or passed
    age = t_imu - t_mag[np.maximum(newest, 0)]
    fresh = new & (age <= int(round(max_age * 1e9)))
    out[fresh] = mag[newest[fresh]]
    if counts is not None:
        for key in PAIR_COUNTERS:
            counts.setdefault(key, 0)
        counts['paired'] += int(fresh.sum())
        counts['stale'] += int((new & ~fresh).sum())
        counts['superseded'] += int((reached[-1] + 1) - new.sum()) if reached[-1] >= 0 else 0
    return out


class MagInput:
    """
    A magnetometer stream between its messages and the estimator: check, correct, pair.

    :meth:`add` takes each magnetometer sample as it comes, :meth:`take` gives the sample of
    each IMU sample (the module docstring); :attr:`counts` has every counter.
    """

    def __init__(self, params: MagInputParams, reset_jump: float = 1.0):
        """
        Start with no sample.

        :param params: calibration, full scale and pairing age.
        :param reset_jump: s, the IMU guard's ``input.reset_jump`` (a restarted stream).
        """
        self.params = params
        self.guard = MagGuard(params, reset_jump)
        self.pairer = MagPairer(params.mag_max_age)
        self._hard, self._soft = params.hard_iron, params.soft_iron
        self._identity = not self._hard.any() and np.array_equal(self._soft, np.eye(3))

    def add(self, t_ns: int, m: np.ndarray) -> bool:
        """
        Check a raw sample; correct and hold it for pairing when accepted.

        :param t_ns: stamp, ns.
        :param m: (3,) raw reading, T, the IMU frame.
        :return: whether it was accepted (counted either way).
        """
        if not self.guard.check(t_ns, m):
            return False
        if self.guard.restarted:
            self.pairer.clear()
        b = np.array(m, dtype=float) if self._identity else correct(m, self._hard, self._soft)
        self.pairer.add(t_ns, b)
        return True

    def take(self, t_ns: int) -> np.ndarray | None:
        """Return the corrected sample paired with the IMU stamp ``t_ns``, or None."""
        return self.pairer.take(t_ns)

    def count_unreadable(self) -> None:
        """Count a magnetometer message that could not even be read."""
        self.guard.counts['nonfinite'] += 1

    @property
    def counts(self) -> dict:
        """Return every counter: the guard's, then the pairing's."""
        return {**self.guard.counts, **self.pairer.counts}

    def rejects(self) -> dict:
        """Return the non-zero rejection counters (``implausible`` too: a flag worth saying)."""
        return {k: v for k, v in self.guard.counts.items() if k != 'accepted' and v}
