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

**Missing samples.**  The forward intervals between received samples (skipped ones included:
they arrived) up to ``max_gap`` are taken in blocks of :data:`BLOCK` consecutive intervals.
Each block shows a period (:func:`_block_period`: its median interval, refined to the block's
length over the periods it spans, or its mean when the median is far below it: stamps in
bursts).  The sample period pools the last :data:`BLOCKS_KEPT` blocks near their median
period (:func:`_pooled`; ``expected_rate`` fixes it instead), so a few odd blocks (a fast
start, a burst) do not move it, and a stream whose rate changes for good is learned again within
:data:`BLOCKS_KEPT` / 2 blocks.  Each block then owes ``length / period - BLOCK`` samples:
its length is immune to the jitter of single stamps, and the samples it lacks never arrived
(dropped by a best-effort subscription, or never sent).  A longer interval (a gap) owes the
samples it would have held, ``interval / period - 1``, when it is no longer than
:data:`MAX_DROPOUT`; a longer one is a jump of the clock (counted once, as a gap, when its
sample is accepted: none missing).  A gap and a block of regular stamps owe whole samples; a
jittered block owes its fraction, and ``missing`` is the balance, rounded and never below 0 (a
block that ends inside the catch-up burst after a pause owes what the next one gives back);
intervals seen before the period is known are counted once it is, and
:attr:`InputGuard.missing` includes the unfinished block and, when the stream was too short to
learn the period, takes the median of what it had.
Missing samples are not among the samples fed, so ``accepted + every skip counter`` is still
the number of samples received.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import statistics

from auv_attitude.core.params import param
import numpy as np

USE, SKIP, RESET, GAP = 'use', 'skip', 'reset', 'gap'
COUNTERS = ('accepted', 'nonfinite', 'gyro_over_range', 'accel_over_range', 'zero_norm',
            'duplicate', 'backwards', 'restart', 'gap', 'bridged', 'resets')
#: Intervals per block of the missing-sample count.
BLOCK = 16
#: Blocks whose mean intervals give the period (their median); the period is first set after
#: :data:`BLOCKS_TO_LEARN` of them.
BLOCKS_KEPT = 128
BLOCKS_TO_LEARN = 4
#: The period has settled when it stayed within :data:`SETTLED` for this many blocks; what came
#: before is counted then, with it.
BLOCKS_TO_SETTLE = 16
SETTLED = 0.005
#: Once settled, the period of regular stamps is worked out again every this many blocks.
RECHECK = 8
#: Blocks whose period is within this fraction of the median of the kept blocks are pooled.
POOL_TOLERANCE = 0.25
#: A block whose every interval is this close (in periods) to a whole multiple of the period has
#: regular stamps: it owes a whole number of samples.
REGULAR = 0.05
#: Intervals this close (in periods, on average) to whole multiples of a period are counted in it.
MULTIPLE_TOLERANCE = 0.1
#: A block whose median interval is below this fraction of its mean interval has bursty stamps.
BURST_RATIO = 0.4
#: s; a longer interval is a jump of the clock, not a dropout: no sample counted missing.
MAX_DROPOUT = 60.0
#: m/s^2 of one g, for the accelerometer's full scale in g.
G_SI = 9.80665
#: The first finite samples whose norms the unit check reads.
UNIT_SAMPLES = 200
#: The units a sensor's readings may be in by mistake, keyed as :func:`unit_suspicions` names
#: them.
ACCEL_IN_G, ACCEL_IN_COUNTS, GYRO_IN_DEG_S = 'accel_g', 'accel_counts', 'gyro_deg_s'


def unit_suspicions(f_norms, w_norms) -> list[tuple[str, str]]:
    """
    Return (kind, sentence) per sensor whose readings look like another unit than SI.

    At rest a specific force reads about 9.81 m/s^2, and in any motion a vehicle survives its
    median stays within a few m/s^2 of that: a median norm near 1 is an accelerometer in g, one
    of hundreds or thousands mg or raw counts.  A gyro in deg/s reads 57 times its rad/s value:
    rates whose 99th percentile is above 20 rad/s (1150 deg/s, beyond what a hand or a vehicle
    turns) are most likely deg/s.

    :param f_norms: norms of the specific force of the first samples, as read.
    :param w_norms: norms of the body rate of the same samples, as read.
    :return: ``[(kind, sentence)]``, kind one of :data:`ACCEL_IN_G`, :data:`ACCEL_IN_COUNTS`,
        :data:`GYRO_IN_DEG_S`; empty when both look like m/s^2 and rad/s (or no sample).
    """
    out = []
    if not len(f_norms):
        return out
    norm = float(np.median(f_norms))
    if 0.5 <= norm <= 2.0:
        out.append((ACCEL_IN_G, f'the accelerometer reads a median |a| of {norm:.3f}: that is '
                                'g, not m/s^2 (about 9.81 at rest)'))
    elif 500.0 <= norm <= 20000.0:
        out.append((ACCEL_IN_COUNTS, f'the accelerometer reads a median |a| of {norm:.0f}: that '
                                     'looks like mg or raw counts, not m/s^2 (about 9.81 at '
                                     'rest)'))
    rate = float(np.percentile(w_norms, 99))
    if rate > 20.0:
        out.append((GYRO_IN_DEG_S, f'the gyro reads rates up to {rate:.1f} (99th percentile): '
                                   f'as rad/s that is {math.degrees(rate):.0f} deg/s; most '
                                   'likely deg/s'))
    return out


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


def _regular_period(intervals: np.ndarray) -> float | None:
    """
    Return the period of regular stamps (a driver's measurement times), or None.

    Regular: almost every interval is a whole number of periods (lost samples only lengthen
    intervals, however many there are: a best-effort subscription behind a burst may keep a
    quarter of them).  The period is the cluster of the short intervals (around their 5th
    percentile, which a few odd fast ones at the start do not reach), refined to the intervals'
    total over the periods they span.  Jittered or bursty stamps (a host clock) are not
    regular: None, and the blocks' periods are pooled instead.
    """
    if intervals.size < 4 * BLOCK:
        return None
    low = float(np.percentile(intervals, 5.0))
    if not low > 0.0:
        return None
    short = intervals[np.abs(intervals - low) <= 0.1 * low]
    if short.size < 0.05 * intervals.size:
        return None
    period = float(np.median(short))
    spans = np.round(intervals / period)
    if np.mean(np.abs(intervals / period - spans) < 0.1) < 0.95 or not np.all(spans >= 1):
        return None
    return float(intervals.sum() / spans.sum())


def _single_interval(intervals: np.ndarray) -> float | None:
    """
    Return the period that jittered stamps' single intervals cluster around, or None.

    With every stamp jittered (a host clock) an interval is one period plus the difference of
    two stamps' jitter, and a lost sample adds a whole period: the intervals within half a
    period of the median (most are single while fewer than half the samples are lost) are the
    single ones, and their median is the period, unbiased by the loss (the median of all
    intervals, or a block's length over its intervals, is not).  Bursty stamps (the median far
    below the mean) have no such cluster: None.
    """
    if intervals.size < 4 * BLOCK:
        return None
    median = float(np.median(intervals))
    if not median > BURST_RATIO * float(intervals.mean()):
        return None
    single = intervals[np.abs(intervals - median) < 0.5 * median]
    if single.size < 0.5 * intervals.size:
        return None
    return float(np.median(single))


def _pooled(blocks: list, step: float | None = None) -> float:
    """
    Return the sample period of recent blocks: their length over the periods they span.

    Pooled over the blocks whose own period is within :data:`POOL_TOLERANCE` of the median of
    all (odd blocks left out), so the jitter of the blocks' end stamps averages out.  With
    ``step`` (the single intervals' period of jittered stamps, :func:`_single_interval`) each
    block spans its length in steps, rounded: a period learned from the blocks alone could
    settle where each block's rounding agrees with it, off by the fraction of samples lost.
    """
    if step is not None:
        lengths = np.fromiter((b[1] for b in blocks), float, len(blocks))
        spans = np.round(lengths / step)
        spanned = float(spans.sum())
        return float(lengths[spans > 0].sum()) / spanned if spanned > 0 else step
    median = statistics.median(b[0] for b in blocks)
    near = [b for b in blocks if abs(b[0] - median) <= POOL_TOLERANCE * median]
    spanned = sum(b[2] for b in near)
    return sum(b[1] for b in near) / spanned if spanned > 0 else median


def _multiples(intervals: list, period: float) -> float:
    """Return how far intervals are from whole multiples of a period, on average (0 to 0.5)."""
    return sum(abs(d / period - round(d / period)) for d in intervals) / len(intervals)


def _block_period(length: float, intervals: list, period: float | None) -> float:
    """
    Return the sample period a block of intervals shows, s.

    The block's length over the whole number of periods it spans (its length in periods,
    rounded once: a lost sample adds one, the jitter, the pauses and the catch-up bursts of
    single stamps add nothing), so that they do not bias it.  The period it counts in: the one
    learned so far when the block agrees with it (its median interval within
    :data:`POOL_TOLERANCE`, its intervals whole multiples of it, or bursty stamps); else the
    shortest intervals when the others are whole multiples of them (samples lost: they only
    lengthen intervals, so most intervals may be two periods or more); else the median interval
    (jittered stamps).  Bursty stamps (the median far below the mean: a host clock that stamps
    what a driver read at once) with no period yet give the mean interval.
    """
    median = statistics.median(intervals)
    mean = length / len(intervals)
    bursty = median <= BURST_RATIO * mean
    if period is not None and (bursty or abs(median - period) <= POOL_TOLERANCE * period
                               or _multiples(intervals, period) < MULTIPLE_TOLERANCE):
        step = period
    else:
        shortest = min(intervals)
        short = statistics.median([d for d in intervals if d <= 1.5 * shortest])
        if short < 0.75 * median and _multiples(intervals, short) < MULTIPLE_TOLERANCE:
            step = short
        elif bursty:
            return mean
        else:
            step = median
    spanned = round(length / step)
    return length / spanned if spanned > 0 else step


class InputGuard:
    """Classify samples by their stamps and values, keep the counters."""

    def __init__(self, params: GuardParams, sensor: SensorRange | None = None):
        self.params = params
        self.sensor = SensorRange() if sensor is None else sensor
        self._w_max = self.sensor.gyro_range_si
        self._f_max = self.sensor.accel_range_si
        self.last_ns: int | None = None
        self.counts = dict.fromkeys(COUNTERS, 0)
        self._fixed = params.expected_rate > 0.0
        #: Expected sample period, s (None while it is being learned).
        self.period: float | None = 1.0 / params.expected_rate if self._fixed else None
        #: Periods spanned minus intervals received, of the blocks and gaps so far: a block
        #: that ends inside the catch-up burst after a pause owes what the next one gives back,
        #: so the balance is kept, not each block's count clipped at 0.
        self._counted = 0.0
        self._block_len = 0.0  # s, the intervals of the unfinished block
        self._block: list[float] = []
        #: (period, length, periods spanned) of each of the last BLOCKS_KEPT blocks
        self._means: list[tuple[float, float, float]] = []
        #: (length, intervals, block) of what came before the period settled
        self._pending: list[tuple[float, int, list | None]] = []
        self._since_change = 0  # blocks since the learned period last moved by SETTLED
        self._recent: collections.deque = collections.deque(maxlen=BLOCK * BLOCKS_KEPT)
        self._regular: float | None = None  # the period of regular stamps, when they are
        self._single: float | None = None  # else the single intervals' (jittered stamps)
        self._blocks_seen = 0
        self._seen_ns: int | None = None  # stamp of the latest sample received
        #: Why the last RESET happened: 'restart' (a gap returns GAP).
        self.last_reset_reason: str | None = None
        #: Length of the last gap, s.
        self.last_gap: float = 0.0
        #: :func:`unit_suspicions` of the first :data:`UNIT_SAMPLES` finite samples (empty
        #: until they have come, or when the units look right).
        self.unit_warnings: list[str] = []
        self._unit_norms: list[tuple[float, float]] | None = []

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
        if self._unit_norms is not None:
            self._check_units(f_norm, w_norm)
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

    def _check_units(self, f_norm: float, w_norm: float) -> None:
        """Keep the norms of the first samples; judge their units once there are enough."""
        self._unit_norms.append((f_norm, w_norm))
        if len(self._unit_norms) >= UNIT_SAMPLES:
            f_norms, w_norms = zip(*self._unit_norms)
            self.unit_warnings = [text for _, text in unit_suspicions(f_norms, w_norms)]
            self._unit_norms = None

    def _count_missing(self, t_ns: int) -> None:
        """Count the samples missing before this received one (any values, any action)."""
        seen = self._seen_ns
        if seen is None or seen - t_ns > self.params.reset_jump * 1e9:
            self._seen_ns = t_ns  # the first sample, or a restarted stream: nothing missing
        elif t_ns > seen:
            self._interval((t_ns - seen) * 1e-9)
            self._seen_ns = t_ns

    def _interval(self, dt: float) -> None:
        """Take one forward interval into the blocks, or count it as a gap."""
        if dt > self.params.max_gap:
            if dt <= MAX_DROPOUT:  # longer: the clock jumped (the gap itself is counted)
                self._count(dt, 1, None)
            return
        self._block_len += dt
        self._block.append(dt)
        self._recent.append(dt)
        if len(self._block) < BLOCK:
            return
        length, block = self._block_len, self._block
        self._block_len, self._block = 0.0, []
        if not self._fixed:
            period = _block_period(length, block, self.period)
            self._means.append((period, length, length / period))
            del self._means[:-BLOCKS_KEPT]
            if len(self._means) >= BLOCKS_TO_LEARN:
                self._blocks_seen += 1
                if (self._since_change < BLOCKS_TO_SETTLE or self._regular is None
                        or self._blocks_seen % RECHECK == 0):
                    recent = np.fromiter(self._recent, float, len(self._recent))
                    self._regular = _regular_period(recent)
                    self._single = None if self._regular is not None else _single_interval(
                        recent)
                period = (self._regular if self._regular is not None
                          else _pooled(self._means, self._single))
                if self.period is None or abs(period - self.period) > SETTLED * self.period:
                    self._since_change = 0
                self._since_change += 1
                self.period = period
        self._count(length, BLOCK, block)

    def _count(self, length: float, intervals: int, block: list | None) -> None:
        """
        Count the samples missing in ``intervals`` intervals of ``length`` s in all.

        A gap (``block`` None), or a block of regular stamps (every interval a whole multiple
        of the period, to within :data:`REGULAR`), owes a whole number of samples; the jittered
        blocks of a host clock owe their fraction (the balance, see the module docstring).
        """
        if self.period is None or (not self._fixed
                                   and self._since_change < BLOCKS_TO_SETTLE):
            # Not settled yet (the first blocks behind a burst may show a multiple of the
            # period): kept, and counted with the period once it holds.
            self._pending.append((length, intervals, block))
            return
        if self._pending:
            pending, self._pending = self._pending, []
            for item in pending:
                self._count(*item)
        self._counted += self._owed(length, intervals, block, self.period)

    @staticmethod
    def _owed(length: float, intervals: int, block: list | None, period: float) -> float:
        """Return the samples a block or a gap lacks (whole when its stamps are regular)."""
        owed = length / period - intervals
        if block is None or max(abs(d / period - round(d / period)) for d in block) < REGULAR:
            owed = round(owed)
        return owed

    @property
    def missing(self) -> int:
        """Return the samples that never arrived, from the stamps (see the module docstring)."""
        period = self.period
        if period is None:
            # Too short a stream to learn the period: the median of what it had.
            means = list(self._means)
            if self._block:
                last = _block_period(self._block_len, self._block, None)
                means.append((last, self._block_len, self._block_len / last))
            if not means:
                return 0
            period = _pooled(means)
        total = self._counted + sum(self._owed(*item, period) for item in self._pending)
        if self._block:
            total += self._owed(self._block_len, len(self._block), self._block, period)
        return max(int(round(total)), 0)

    def expected_rate(self) -> float | None:
        """Return the expected sample rate, Hz (given or learned), or None while learning."""
        return None if self.period is None else 1.0 / self.period
