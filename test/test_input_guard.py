# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the per-sample input checks shared by the estimator node and the replay."""

import dataclasses
import math

from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import (GAP, GuardParams, InputGuard, RESET,
                                                      SensorRange)
from auv_attitude.core.estimation.input_guard import SKIP, UNIT_SAMPLES, USE
from auv_attitude.core.estimation.stream import StreamEstimator
import numpy as np
import pytest

F = np.array([0.0, 0.0, 9.8])
W = np.zeros(3)
MS = 1_000_000


def test_normal_stream_is_used_with_dt_from_stamps():
    g = InputGuard(GuardParams())
    assert g.check(0, F, W) == (USE, None)
    action, dt = g.check(10 * MS, F, W)
    assert action == USE and dt == 0.01
    action, dt = g.check(15 * MS, F, W)
    assert action == USE and abs(dt - 0.005) < 1e-15
    assert g.counts['accepted'] == 3


def test_bad_values_are_skipped_and_counted_without_touching_the_clock():
    g = InputGuard(GuardParams())
    g.check(0, F, W)
    assert g.check(10 * MS, np.array([np.nan, 0, 9.8]), W) == (SKIP, None)
    assert g.check(20 * MS, F, np.array([0, np.inf, 0])) == (SKIP, None)
    assert g.check(30 * MS, np.zeros(3), W) == (SKIP, None)
    action, dt = g.check(40 * MS, F, W)
    assert action == USE and abs(dt - 0.04) < 1e-12
    assert g.counts['nonfinite'] == 2 and g.counts['zero_norm'] == 1


def test_repeated_and_slightly_backwards_stamps_are_skipped():
    g = InputGuard(GuardParams(reset_jump=1.0))
    g.check(1000 * MS, F, W)
    assert g.check(1000 * MS, F, W) == (SKIP, None)
    assert g.check(990 * MS, F, W) == (SKIP, None)
    assert g.counts['duplicate'] == 1 and g.counts['backwards'] == 1
    assert g.check(1010 * MS, F, W)[0] == USE


def test_a_large_backwards_jump_is_a_restart_and_a_long_gap_is_reported_with_its_length():
    g = InputGuard(GuardParams(reset_jump=1.0, max_gap=0.5))
    g.check(5000 * MS, F, W)
    assert g.check(0, F, W) == (RESET, None)
    assert g.check(10 * MS, F, W)[0] == USE
    action, dt = g.check(900 * MS, F, W)
    assert action == GAP and dt == pytest.approx(0.89)  # the stream bridges it or resets
    assert g.counts['restart'] == 1 and g.counts['gap'] == 1 and g.counts['resets'] == 1
    assert g.last_gap == pytest.approx(0.89)


# --- samples beyond the sensor's full scale --------------------------------------------

def test_samples_beyond_the_full_scale_are_skipped_and_counted_per_reason():
    g = InputGuard(GuardParams())  # 2000 deg/s, 16 g
    assert g.sensor.gyro_range_si == pytest.approx(math.radians(2000.0))
    assert g.sensor.accel_range_si == pytest.approx(16 * 9.80665)
    g.check(0, F, W)
    assert g.check(10 * MS, F, np.array([1e100, 0.0, 0.0])) == (SKIP, None)
    assert g.check(20 * MS, F, np.array([0.0, -40.0, 0.0])) == (SKIP, None)
    assert g.check(30 * MS, np.array([0.0, 200.0, 9.8]), W) == (SKIP, None)
    assert g.counts['gyro_over_range'] == 2 and g.counts['accel_over_range'] == 1
    assert g.counts['nonfinite'] == 0
    # A saturated sensor reads its full scale exactly: that is a reading.
    at_scale = np.array([g.sensor.gyro_range_si, -g.sensor.gyro_range_si, 0.0])
    action, dt = g.check(40 * MS, np.array([0.0, 0.0, g.sensor.accel_range_si]), at_scale)
    assert action == USE and dt == pytest.approx(0.04)  # the clock did not move on the skips
    assert g.counts['accepted'] == 2


def test_the_ranges_are_parameters():
    rate = np.array([30.0, 0.0, 0.0])  # inside 2000 deg/s, beyond a 500 deg/s gyro
    assert InputGuard(GuardParams()).check(0, F, rate)[0] == USE
    tight = InputGuard(GuardParams(), SensorRange(gyro_range=500.0, accel_range=2.0))
    assert tight.check(0, F, rate) == (SKIP, None)
    assert tight.check(0, np.array([0.0, 0.0, 25.0]), W) == (SKIP, None)
    assert tight.counts['gyro_over_range'] == 1 and tight.counts['accel_over_range'] == 1


def test_an_impossible_sample_no_longer_throws_the_estimate_off():
    """Check a 1e100 rad/s sample changes nothing: it is skipped before the filter."""
    def run(bad: bool):
        s = StreamEstimator(estimators.EstimatorParams(method='weighted'), GuardParams())
        for k in range(200):
            if bad and k == 100:
                assert s.process(k * 10 * MS, F, np.array([1e100, 0.0, 0.0])) is None
                continue
            res = s.process(k * 10 * MS, F, W)
        return res, s
    clean, _ = run(False)
    hit, stream = run(True)
    assert stream.counts['gyro_over_range'] == 1
    assert hit.valid
    np.testing.assert_allclose(hit.euler_enu, clean.euler_enu, atol=1e-6)


# --- samples missing from the stamps (dropped input) ---------------------------------

def _feed(guard, stamps_ms):
    for t in stamps_ms:
        guard.check(int(t * MS), F, W)


def test_missing_samples_are_counted_once_the_rate_is_learned():
    g = InputGuard(GuardParams())  # expected_rate 0: learned
    kept = [k for k in range(1000) if k % 5 != 4]  # every 5th sample of a 100 Hz stream lost
    _feed(g, [10 * k for k in kept])
    assert g.expected_rate() == pytest.approx(100.0)
    assert g.missing == 1000 // 5 - 1  # the last one lost is after the last received
    assert g.counts['accepted'] == len(kept)
    assert g.counts['accepted'] + g.missing == 1000 - 1


def test_the_rate_is_learned_right_when_most_samples_of_the_start_are_lost():
    """Check: every other sample lost in 15 of the first 20 intervals still gives 100 Hz."""
    g = InputGuard(GuardParams())
    stamps = [20 * k for k in range(16)] + [300 + 10 * k for k in range(1, 200)]
    _feed(g, stamps)
    assert g.expected_rate() == pytest.approx(100.0, rel=1e-3)  # the median of all gives 50
    assert g.counts['accepted'] + g.missing == 300 // 10 + 199 + 1


def test_missing_samples_counted_in_gaps_not_in_jitter_and_from_the_start_with_a_rate():
    g = InputGuard(GuardParams(expected_rate=100.0))
    assert g.expected_rate() == pytest.approx(100.0)
    _feed(g, [0, 10, 24, 30, 50, 60])  # 1.4 periods: jitter; 2 periods: one missing
    assert g.missing == 1
    _feed(g, [2060, 2070])  # a 2 s gap: 199 samples it would have held
    assert g.counts['gap'] == 1 and g.missing == 1 + 199
    learning = InputGuard(GuardParams())
    _feed(learning, [0, 10, 20])
    assert learning.expected_rate() is None and learning.missing == 0


def test_the_input_report_carries_missing_and_the_rate():
    s = StreamEstimator(estimators.EstimatorParams(), GuardParams(expected_rate=100.0))
    for t in (0, 10, 40):
        s.process(t * MS, F, W)
    report = s.input_report()
    assert report['missing'] == 2 and report['expected_rate'] == 100.0
    assert report['accepted'] == 3 and report['gyro_over_range'] == 0


# --- a good stream after a gap is estimated (bridged or re-initialised) -----------

def _tilted(roll_deg: float, pitch_deg: float) -> np.ndarray:
    """Return the FLU specific force at rest at that roll and pitch."""
    r, p = math.radians(roll_deg), math.radians(pitch_deg)
    return 9.80665 * np.array([-math.sin(p), math.sin(r) * math.cos(p),
                               math.cos(r) * math.cos(p)])


@pytest.mark.parametrize('method', estimators.METHODS)
def test_a_gap_at_rest_is_bridged_and_the_estimate_stays_valid(method):
    """Check a few good samples after a gap keep a valid estimate (the burst's last five)."""
    f = _tilted(12.0, -7.0)
    s = StreamEstimator(estimators.EstimatorParams(method=method, init_mode='accel_window'),
                        GuardParams())
    for k in range(200):
        before = s.process(k * 10 * MS, f, W)
    assert before.valid
    after = [s.process((5000 + k) * 10 * MS, f, W) for k in range(5)]  # 48 s later, 5 samples
    assert after[0].bridged and after[0].reset is None
    assert all(r.valid for r in after)
    np.testing.assert_allclose(after[-1].euler_enu[:2], before.euler_enu[:2], atol=1e-3)
    assert s.counts['gap'] == 1 and s.counts['bridged'] == 1 and s.counts['resets'] == 0


@pytest.mark.parametrize('case', ['moving', 'tilted', 'tolerance 0', 'invalid before'])
def test_a_gap_that_cannot_be_bridged_re_initialises_and_becomes_valid_again(case):
    f = _tilted(12.0, -7.0)
    guard = GuardParams(gap_tilt_tolerance=0.0 if case == 'tolerance 0' else 3.0)
    params = estimators.EstimatorParams(method='weighted', init_mode='accel_window')
    s = StreamEstimator(params, guard)
    for k in range(5 if case == 'invalid before' else 200):
        s.process(k * 10 * MS, f, W)
    first = {'moving': (f, np.array([0.0, 0.0, 0.5])),
             'tilted': (_tilted(30.0, -7.0), W)}.get(case, (f, W))
    res = s.process(5000 * 10 * MS, *first)
    assert res.reset == 'gap' and not res.bridged and not res.valid
    assert s.counts['resets'] == 1 and s.counts['bridged'] == 0
    # A good stream after it: valid again once the accelerometer window (init_window) is met.
    results = [s.process((5001 + k) * 10 * MS, first[0], W) for k in range(300)]
    assert results[-1].valid
    assert not results[int(params.init_window * 100) - 2].valid


def test_the_gap_tolerance_is_an_angle_between_the_estimate_and_the_accelerometer():
    base = GuardParams(gap_tilt_tolerance=5.0)
    for tilt, bridged in ((4.0, True), (6.0, False)):
        s = StreamEstimator(estimators.EstimatorParams(method='accel'), base)
        for k in range(10):
            s.process(k * 10 * MS, _tilted(0.0, 0.0), W)
        res = s.process(10_000 * MS, _tilted(tilt, 0.0), W)
        assert res.bridged is bridged, tilt
    assert dataclasses.replace(base, gap_tilt_tolerance=0.0).gap_tilt_tolerance == 0.0


def test_skipped_samples_arrived_so_they_are_not_missing():
    g = InputGuard(GuardParams(expected_rate=100.0))
    g.check(0, F, W)
    g.check(10 * MS, F, np.array([1e100, 0.0, 0.0]))  # over range: skipped, but it came
    g.check(20 * MS, np.array([np.nan, 0.0, 9.8]), W)  # non-finite: skipped, but it came
    g.check(30 * MS, F, W)
    g.check(30 * MS, F, W)  # duplicate
    g.check(25 * MS, F, W)  # slightly backwards: no interval
    g.check(40 * MS, F, W)
    assert g.missing == 0 and g.counts['accepted'] == 3
    g.check(5000 * MS, F, W)  # a 4.96 s gap: 495 missing
    g.check(10 * MS, F, W)  # a restarted stream: nothing missing
    g.check(20 * MS, F, W)
    assert g.missing == 495 and g.counts['restart'] == 1


# --- The missing count and the learned rate on ordinary and odd streams -----------------------

def test_a_few_fast_samples_at_the_start_do_not_set_the_rate():
    """5 samples 1 ms apart, then a lossless 100 Hz stream: 100 Hz, none missing."""
    g = InputGuard(GuardParams())
    _feed(g, [0, 1, 2, 3, 4] + [14 + 10 * k for k in range(2000)])
    assert g.expected_rate() == pytest.approx(100.0, rel=1e-3)  # was 1000 Hz
    assert g.missing == 0


def test_host_clock_stamps_give_the_rate_and_the_samples_really_lost():
    """
    1 kHz stamped on a host clock when published: jitter, pauses and catch-up bursts, 3 % lost.

    A publisher loop that is late by 2-20 ms now and then publishes what it owes at once.
    """
    rng = np.random.default_rng(4)
    n = 180_000  # 180 s at 1 kHz
    t = np.arange(n) + rng.normal(0.0, 0.15, n)
    late = np.zeros(n)
    for start in rng.choice(n - 30, 2000, replace=False):  # 2000 pauses of 2-20 ms
        late[start:start + 25] = np.maximum(late[start:start + 25],
                                            rng.uniform(2.0, 20.0) - np.arange(25))
    stamps = t + np.maximum(late, 0.0)
    for k in range(1, n):  # a later publish never gets an earlier stamp: 10 us at least
        stamps[k] = max(stamps[k], stamps[k - 1] + 0.01)
    lost = rng.random(n) < 0.03
    g = InputGuard(GuardParams())
    _feed(g, stamps[~lost])
    assert g.expected_rate() == pytest.approx(1000.0, rel=0.01)
    truth = int(lost[1:-1].sum())
    assert abs(g.missing - truth) <= 0.05 * truth, (g.missing, truth)


def test_a_stamp_far_ahead_is_one_jump_not_millions_of_missing_samples():
    g = InputGuard(GuardParams())
    _feed(g, [10 * k for k in range(200)])
    g.check(int(1e6 * 1e9), F, W)  # one stamp 1e6 s ahead (a clock jump)
    assert g.counts['gap'] == 1
    assert g.missing == 0


def test_a_rate_that_changes_for_good_is_learned_again():
    g = InputGuard(GuardParams())
    _feed(g, [10 * k for k in range(1000)] + [10_000 + 5 * k for k in range(1, 2000)])
    assert g.expected_rate() == pytest.approx(200.0)
    assert g.missing == 0


def test_a_stall_early_in_a_short_stream_is_counted():
    """6 samples, a 33 s stall (a node that compiled on its first message), 20 more."""
    g = InputGuard(GuardParams())
    _feed(g, [10 * k for k in range(6)] + [33_050 + 10 * k for k in range(20)])
    assert g.expected_rate() is None  # too short to learn
    assert g.missing == 3300 - 1  # the stall's samples, at the median interval of the stream
    assert g.counts['gap'] == 1


@pytest.mark.parametrize('kept', [0.7, 0.5, 0.3, 0.2])
def test_most_samples_lost_still_gives_the_rate_and_the_count(kept):
    """A best-effort subscription behind a burst keeps a fraction of a 100 Hz stream."""
    rng = np.random.default_rng(1)
    got = np.sort(rng.choice(20_000, int(20_000 * kept), replace=False))
    g = InputGuard(GuardParams())
    _feed(g, 10 * got)
    assert g.expected_rate() == pytest.approx(100.0, rel=1e-3)
    truth = got[-1] - got[0] + 1 - got.size
    assert abs(g.missing - truth) <= 0.01 * truth


def test_a_node_lagging_behind_a_burst_keeps_runs_and_loses_runs():
    """Runs of 3 samples kept, 10 lost, from the first sample on: 100 Hz and every loss counted."""
    got = [k for k in range(40_000) if k % 13 < 3]
    g = InputGuard(GuardParams())
    _feed(g, [10 * k for k in got])
    assert g.expected_rate() == pytest.approx(100.0, rel=1e-6)
    assert g.missing == got[-1] - got[0] + 1 - len(got)


@pytest.mark.parametrize('scale, rate_scale, kinds', [
    (1.0, 1.0, []), (1.0 / 9.80665, 1.0, ['g, not m/s^2']),
    (1000.0 / 9.80665, 1.0, ['mg or raw counts']), (1.0, math.degrees(1.0), ['deg/s']),
    (1.0 / 9.80665, math.degrees(1.0), ['g, not m/s^2', 'deg/s'])])
def test_the_first_samples_name_a_sensor_in_the_wrong_unit(scale, rate_scale, kinds):
    """|a| near 1 (g), near 1000 (mg); rates of hundreds (deg/s): named once, after 200."""
    guard = InputGuard(GuardParams(), SensorRange(gyro_range=1e5, accel_range=1e4))
    rng = np.random.default_rng(3)
    for k in range(300):
        w = np.array([0.5 * math.sin(k / 10.0), 0.0, 0.6]) + rng.normal(0.0, 0.01, 3)
        guard.check(k * 10 * MS, F * scale, w * rate_scale)
        if k < 198:
            assert guard.unit_warnings == []
    assert len(guard.unit_warnings) == len(kinds)
    for text, kind in zip(guard.unit_warnings, kinds):
        assert kind in text
    assert guard.counts['accepted'] == 300  # a warning, the samples are still used


def test_samples_beyond_the_range_still_count_for_the_unit_check():
    """A gyro in deg/s beyond the default full scale: skipped and counted, and named."""
    guard = InputGuard(GuardParams())
    for k in range(UNIT_SAMPLES):
        guard.check(k * 10 * MS, F, np.array([90.0, 0.0, 0.0]))  # 90 deg/s read as rad/s
    assert guard.counts['gyro_over_range'] == UNIT_SAMPLES
    assert any('deg/s' in text for text in guard.unit_warnings)


@pytest.mark.parametrize('jitter_ms, lost', [(2.0, 0.1), (2.0, 0.03), (3.0, 0.1)])
def test_jittered_stamps_with_losses_count_what_was_lost(jitter_ms, lost):
    """
    Host-clock stamps (every stamp jittered, uniform) at 100 Hz, a fraction lost at random.

    The period is the single intervals', not a block's length over its intervals (that
    learned 10.6 ms and counted 1164 of 2626 lost samples at 2 ms and 10 %).
    """
    rng = np.random.default_rng(2)
    n = 26000
    t = np.arange(n) * 10 * MS + (rng.uniform(-jitter_ms, jitter_ms, n) * MS).astype(np.int64)
    keep = rng.random(n) > lost
    guard = InputGuard(GuardParams())
    for k in np.nonzero(keep)[0]:
        guard.check(int(t[k]), F, W)
    dropped = int(np.count_nonzero(~keep))
    assert guard.period == pytest.approx(0.01, rel=3e-3)
    assert abs(guard.missing - dropped) <= 0.06 * dropped, (guard.missing, dropped)
