# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
What to do with each incoming IMU sample: use it, skip it, or reset the filter.

Pure bookkeeping shared by the live node and the offline replay, so both treat bad input the
same way and count it the same way.  The rules (each counted under its own name):

====================  =======================================================  =========
case                  condition                                                action
====================  =======================================================  =========
``nonfinite``         any NaN or Inf in the specific force or the body rate,   skip
                      or a norm beyond the double range (a value above ~1e154)
``gyro_over_range``   an axis of the body rate beyond ``imu.gyro_range``       skip
                      (no gyro reads it: a corrupt sample)
``accel_over_range``  an axis of the specific force beyond ``imu.accel_range``  skip
``zero_norm``         specific-force norm below ``min_accel_norm`` (dead)      skip
``duplicate``         stamp equal to the previous accepted stamp               skip
``backwards``         stamp earlier than the previous one by up to             skip
                      ``reset_jump``
``restart``           stamp earlier by more than ``reset_jump`` (a restarted    reset
                      bag)
``gap``               stamp later by more than ``max_gap``                     gap
====================  =======================================================  =========

A reset re-initialises the estimator exactly as at start-up and uses the sample as the first
one of the new track; the first sample after start-up or a reset has no dt and only
initialises.  A gap is decided by :class:`auv_attitude.core.estimation.stream.StreamEstimator`:
bridged
(the estimate goes on) or a reset.  Nothing is ever averaged, interpolated or invented.

**Missing samples.**  Every forward interval between two received samples (skipped ones
included: they arrived) is also compared with the expected sample period
(``expected_rate``; 0 learns it from the first :data:`LEARN_INTERVALS` intervals up to
``max_gap``: the median of those within 1.5x the shortest, since a lost sample only lengthens
an interval): an interval longer than 1.5 periods counts ``round(interval / period) -
1`` samples under ``missing`` (a gap counts the samples it would have held).  Those are
samples that never arrived (dropped by a best-effort subscription, or never sent); they are
not among the samples fed, so ``accepted + every skip counter`` is still the number of
samples received.
"""

from __future__ import annotations

import dataclasses
import math
import statistics

from auv_attitude.core.params import param
import numpy as np

USE, SKIP, RESET, GAP = 'use', 'skip', 'reset', 'gap'
COUNTERS = ('accepted', 'nonfinite', 'gyro_over_range', 'accel_over_range', 'zero_norm',
            'duplicate', 'backwards', 'restart', 'gap', 'bridged', 'resets')
#: Intervals whose median is the expected sample period when ``expected_rate`` is 0.
LEARN_INTERVALS = 20
#: An interval longer than this many expected periods has samples missing.
MISSING_AFTER = 1.5
#: m/s^2 of one g, for the accelerometer's full scale in g.
G_SI = 9.80665


@dataclasses.dataclass(frozen=True)
class GuardParams:
    """Thresholds of the input checks (prefix ``input.``)."""

    max_gap: float = param(0.5, unit='s', low=1e-3, high=3600.0,
                           description='A stamp gap longer than this resets the estimator '
                                       '(or is bridged, see gap_tilt_tolerance)')
    reset_jump: float = param(1.0, unit='s', low=0.0, high=3600.0,
                              description='A stamp jump backwards larger than this resets the '
                                          'estimator (a restarted bag); smaller ones are skipped')
    min_accel_norm: float = param(0.1, unit='m/s^2', low=0.0, high=100.0,
                                  description='Specific-force norms below this are rejected as '
                                              'a dead accelerometer')
    expected_rate: float = param(
        0.0, unit='Hz', low=0.0, high=100000.0,
        description='IMU sample rate, for counting the samples missing in longer intervals '
                    '(dropped input); 0 = the median interval of the first 20')
    gap_tilt_tolerance: float = param(
        3.0, unit='deg', low=0.0, high=90.0, source='design',
        description='After a gap, the estimate goes on (bridged) when the first sample is at '
                    'rest and its accelerometer tilt is within this of the estimate; else the '
                    'estimator re-initialises from an accelerometer window; 0 = always reset')


@dataclasses.dataclass(frozen=True)
class SensorRange:
    """
    The IMU's full-scale ranges (prefix ``imu.``): beyond them a sample is no reading.

    In the datasheet's units, deg/s and g, as launch_sim's ``imu.gyro_range`` /
    ``imu.accel_range``, so one parameter file means the same sensor to both nodes;
    :attr:`gyro_range_si` and :attr:`accel_range_si` are the limits the checks use.
    """

    gyro_range: float = param(
        2000.0, unit='deg/s', low=0.1, high=1e6,
        source='typical MEMS full scale (launch_sim imu.gyro_range)',
        description='Gyro full scale per axis; a sample with an axis beyond +-this is '
                    'skipped (gyro_over_range)')
    accel_range: float = param(
        16.0, unit='g', low=1e-3, high=1e4,
        source='typical MEMS full scale (launch_sim imu.accel_range)',
        description='Accelerometer full scale per axis; a sample with an axis beyond +-this '
                    'is skipped (accel_over_range)')

    @property
    def gyro_range_si(self) -> float:
        """Return the gyro full scale, rad/s."""
        return math.radians(self.gyro_range)

    @property
    def accel_range_si(self) -> float:
        """Return the accelerometer full scale, m/s^2."""
        return self.accel_range * G_SI


class InputGuard:
    """Classify samples by their stamps and values, keep the counters."""

    def __init__(self, params: GuardParams, sensor: SensorRange | None = None):
        self.params = params
        self.sensor = SensorRange() if sensor is None else sensor
        self._w_max = self.sensor.gyro_range_si
        self._f_max = self.sensor.accel_range_si
        self.last_ns: int | None = None
        self.counts = dict.fromkeys(COUNTERS, 0)
        #: Samples that never arrived, from the intervals (see the module docstring).
        self.missing = 0
        #: Expected sample period, s (None while it is being learned).
        self.period: float | None = (1.0 / params.expected_rate if params.expected_rate > 0.0
                                     else None)
        self._learning: list[float] = []
        self._seen_ns: int | None = None  # stamp of the latest sample received
        #: Why the last RESET happened: 'restart' (a gap returns GAP).
        self.last_reset_reason: str | None = None
        #: Length of the last gap, s.
        self.last_gap: float = 0.0

    def check(self, t_ns: int, f: np.ndarray, omega: np.ndarray) -> tuple[str, float | None]:
        """
        Classify one sample.

        :param t_ns: measurement stamp, ns.
        :param f: (3,) specific force, m/s^2 (any body frame).
        :param omega: (3,) body rate, rad/s.
        :return: (action, dt) with action USE (dt in s, or None for the first sample of a
            track), SKIP (dt None), RESET (dt None: the sample starts a new track) or GAP
            (dt the gap, s: the caller bridges it or resets).
        """
        p = self.params
        self._count_missing(t_ns)
        # Plain floats: this runs once per live sample, where numpy's call overhead on
        # 3-element arrays costs more than the arithmetic.  A float product that overflows
        # is inf, as numpy's.
        fx, fy, fz = float(f[0]), float(f[1]), float(f[2])
        wx, wy, wz = float(omega[0]), float(omega[1]), float(omega[2])
        if not all(map(math.isfinite, (fx, fy, fz, wx, wy, wz))):
            self.counts['nonfinite'] += 1
            return SKIP, None
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        w_norm = math.sqrt(wx * wx + wy * wy + wz * wz)
        if not (math.isfinite(f_norm) and math.isfinite(w_norm)):
            # Finite values whose squared norm overflows: no sensor reads them, and the
            # estimator's norm tests would turn them into NaN that poisons its state.
            self.counts['nonfinite'] += 1
            return SKIP, None
        if max(abs(wx), abs(wy), abs(wz)) > self._w_max:
            self.counts['gyro_over_range'] += 1
            return SKIP, None
        if max(abs(fx), abs(fy), abs(fz)) > self._f_max:
            self.counts['accel_over_range'] += 1
            return SKIP, None
        if f_norm < p.min_accel_norm:
            self.counts['zero_norm'] += 1
            return SKIP, None
        if self.last_ns is None:
            self.last_ns = t_ns
            self.counts['accepted'] += 1
            return USE, None
        dt = (t_ns - self.last_ns) * 1e-9
        if dt == 0.0:
            self.counts['duplicate'] += 1
            return SKIP, None
        if dt < 0.0:
            if -dt <= p.reset_jump:
                self.counts['backwards'] += 1
                return SKIP, None
            self.counts['restart'] += 1
            self.counts['resets'] += 1
            self.last_reset_reason = 'restart'
            self.counts['accepted'] += 1
            self.last_ns = t_ns
            return RESET, None
        self.last_ns = t_ns
        self.counts['accepted'] += 1
        if dt > p.max_gap:
            self.counts['gap'] += 1
            self.last_gap = dt
            return GAP, dt
        return USE, dt

    def _count_missing(self, t_ns: int) -> None:
        """Count the samples missing before this received one (any values, any action)."""
        seen = self._seen_ns
        if seen is None or seen - t_ns > self.params.reset_jump * 1e9:
            self._seen_ns = t_ns  # the first sample, or a restarted stream: nothing missing
        elif t_ns > seen:
            self._interval((t_ns - seen) * 1e-9)
            self._seen_ns = t_ns

    def _interval(self, dt: float) -> None:
        """Count the samples missing in one forward interval (learning the period first)."""
        if self.period is not None:
            self.missing += self._missing_in(dt)
            return
        if dt > self.params.max_gap:
            self._learning.append(dt)  # counted once the period is known, never learned from
            return
        self._learning.append(dt)
        steps = [d for d in self._learning if d <= self.params.max_gap]
        if len(steps) >= LEARN_INTERVALS:
            # A lost sample lengthens an interval and nothing shortens one, so the period is
            # the median of the intervals near the shortest: drops while learning (a node
            # starting under load behind a depth-5 queue) do not halve the learned rate.
            shortest = min(steps)
            self.period = statistics.median(
                [d for d in steps if d <= MISSING_AFTER * shortest])
            self.missing += sum(self._missing_in(d) for d in self._learning)
            self._learning = []

    def _missing_in(self, dt: float) -> int:
        period = self.period
        if dt <= MISSING_AFTER * period:
            return 0
        return max(int(round(dt / period)) - 1, 0)

    def expected_rate(self) -> float | None:
        """Return the expected sample rate, Hz (given or learned), or None while learning."""
        return None if self.period is None else 1.0 / self.period
