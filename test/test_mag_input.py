# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the magnetometer input: its checks, its correction and its pairing by stamp."""

import dataclasses

from auv_attitude.core.analysis.mag_calibration import MagCalibration
from auv_attitude.core.estimation import mag_input
from auv_attitude.core.estimation.mag_input import (correct, MagGuard, MagInput,
                                                    MagInputParams, MagPairer, pair)
from auv_attitude.core.params import ConfigError, from_mapping
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

MS = 1_000_000
EARTH = np.array([2.0e-5, -0.3e-5, -4.3e-5])  # T, about 48 uT with a downward dip


def test_correct_is_soft_iron_times_the_reading_less_the_hard_iron():
    rng = np.random.default_rng(0)
    m = rng.normal(size=(5, 3))
    h = rng.normal(size=3)
    s = rng.normal(size=(3, 3))
    expected = np.array([s @ (row - h) for row in m])
    assert np.allclose(correct(m, h, s), expected, rtol=0, atol=1e-14)
    assert np.allclose(correct(m[0], h, s), expected[0], rtol=0, atol=1e-14)
    # The calibration fit applies the same formula (one place of it).
    cal = MagCalibration(hard_iron=h, soft_iron=s, field_norm=1.0, residual_rms=0.0,
                         coverage=0.5, readings=5)
    assert np.array_equal(cal.apply(m), correct(m, h, s))


def test_each_bad_sample_is_rejected_and_counted_by_its_reason():
    g = MagGuard(MagInputParams(mag_range=4.9e-3), reset_jump=1.0)
    assert g.check(0, EARTH)
    cases = [(10, [np.nan, 0.0, 1e-5], 'nonfinite'), (20, [np.inf, 0.0, 0.0], 'nonfinite'),
             (30, [1e200, 1e200, 0.0], 'nonfinite'),  # the norm overflows
             (40, [4.9e-3, 0.0, 1e-5], 'saturated'),  # at full scale: clipped
             (50, [0.0, -5e-3, 0.0], 'saturated'),
             (60, [0.0, 0.0, 0.0], 'zero_norm'), (70, [1e-9, 0.0, 0.0], 'zero_norm'),
             (0, EARTH, 'duplicate'), (-500, EARTH, 'backwards')]
    for t_ms, m, reason in cases:
        before = dict(g.counts)
        assert not g.check(t_ms * MS, np.array(m)), reason
        assert g.counts[reason] == before[reason] + 1, reason
    assert g.counts['accepted'] == 1
    assert g.counts == {**dict.fromkeys(mag_input.GUARD_COUNTERS, 0), 'accepted': 1,
                        'nonfinite': 3, 'saturated': 2, 'zero_norm': 2, 'duplicate': 1,
                        'backwards': 1}


def test_a_strong_field_below_full_scale_is_flagged_not_rejected():
    g = MagGuard(MagInputParams())
    assert g.check(0, np.array([2e-3, 0.0, 0.0]))  # 2 mT: a magnet beside the sensor
    assert g.check(10 * MS, EARTH)
    assert g.counts['implausible'] == 1 and g.counts['accepted'] == 2


def test_a_large_backwards_jump_restarts_the_stream_and_drops_what_was_pending():
    inp = MagInput(MagInputParams(mag_max_age=1.0), reset_jump=1.0)
    assert inp.add(5000 * MS, EARTH)
    assert inp.add(0, EARTH * 2)  # restarted: accepted
    assert inp.counts['restart'] == 1 and inp.counts['superseded'] == 1
    assert np.allclose(inp.take(10 * MS), EARTH * 2)


def test_units_are_suspected_once_enough_samples_came():
    for scale, kind in ((1e6, 'uT'), (1e4, 'gauss'), (1e9, 'nT')):
        g = MagGuard(MagInputParams())  # read before the full scale: saturated ones too
        for k in range(mag_input.UNIT_SAMPLES):
            g.check(k * 10 * MS, EARTH * scale)
            if k < mag_input.UNIT_SAMPLES - 1:
                assert g.unit_warnings == []
        assert len(g.unit_warnings) == 1 and kind in g.unit_warnings[0], (scale, g.unit_warnings)
    g = MagGuard(MagInputParams())
    for k in range(2 * mag_input.UNIT_SAMPLES):
        g.check(k * 10 * MS, EARTH)
    assert g.unit_warnings == []


@pytest.mark.parametrize('values, said', [
    ((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0), 'is singular'),
    ((1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0), 'is singular'),
    ((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, float('nan')), 'non-finite'),
])
def test_a_soft_iron_matrix_that_cannot_correct_a_field_is_refused_in_one_line(values, said):
    with pytest.raises(ConfigError, match="'mag_soft_iron'") as refused:
        MagInputParams(mag_soft_iron=values)
    assert said in str(refused.value) and '\n' not in str(refused.value)
    with pytest.raises(ConfigError, match='expected 9 numbers'):
        from_mapping(MagInputParams, {'mag_soft_iron': [1.0, 0.0]})


def test_the_correction_is_applied_to_what_is_paired():
    h = np.array([1e-5, -2e-5, 3e-6])
    s = np.array([[1.1, 0.02, 0.0], [0.02, 0.95, 0.01], [0.0, 0.01, 1.03]])
    p = MagInputParams(mag_bias_x=h[0], mag_bias_y=h[1], mag_bias_z=h[2],
                       mag_soft_iron=tuple(s.ravel()))
    inp = MagInput(p)
    raw = EARTH + h
    inp.add(0, raw)
    assert np.allclose(inp.take(0), s @ (raw - h), rtol=0, atol=1e-18)


def _stream(t_imu, t_mag, mag, max_age):
    """Feed a pairer as a node would: every sample stamped at or before an IMU one first."""
    pairer = MagPairer(max_age)
    out = np.full((len(t_imu), 3), np.nan)
    j = 0
    for i, t in enumerate(t_imu):
        while j < len(t_mag) and t_mag[j] <= t:
            pairer.add(int(t_mag[j]), mag[j])
            j += 1
        got = pairer.take(int(t))
        if got is not None:
            out[i] = got
    return out, pairer.counts


@pytest.mark.parametrize('imu_hz, mag_hz, offset_ms, max_age', [
    (100.0, 100.0, 0.0, 0.0),  # synchronous (BROAD)
    (100.0, 13.0, 3.0, 0.05),  # a slower magnetometer
    (50.0, 220.0, 1.0, 0.05),  # a faster one
    (100.0, 10.0, 3.0, 0.005),  # 7 ms to the next IMU sample, max age 5 ms: all stale
])
def test_the_stream_and_the_arrays_pair_alike(imu_hz, mag_hz, offset_ms, max_age):
    rng = np.random.default_rng(1)
    t_imu = np.round(np.arange(0, 3.0, 1 / imu_hz) * 1e9).astype(np.int64)
    t_mag = np.round((np.arange(0, 3.0, 1 / mag_hz) + offset_ms / 1e3) * 1e9).astype(np.int64)
    mag = rng.normal(size=(len(t_mag), 3))
    counts = {}
    batch = pair(t_imu, t_mag, mag, max_age, counts)
    streamed, stream_counts = _stream(t_imu, t_mag, mag, max_age)
    assert np.array_equal(np.isnan(batch), np.isnan(streamed))
    assert np.array_equal(batch[~np.isnan(batch)], streamed[~np.isnan(streamed)])
    assert counts == stream_counts
    rows = batch[~np.isnan(batch[:, 0])]
    # Each magnetometer sample at most once, and none newer than its IMU stamp.
    assert len({tuple(r) for r in rows}) == len(rows)
    idx = np.flatnonzero(~np.isnan(batch[:, 0]))
    for i in idx:
        j = int(np.flatnonzero((mag == batch[i]).all(axis=1))[0])
        assert t_mag[j] <= t_imu[i] and t_imu[i] - t_mag[j] <= max_age * 1e9
    assert counts['paired'] == len(rows)
    if mag_hz < imu_hz and max_age >= 0.01:
        # one measurement per magnetometer sample (all of them: each lags by offset_ms)
        assert counts['paired'] == int((t_mag <= t_imu[-1]).sum())
        assert counts['superseded'] == 0 and counts['stale'] == 0
    if mag_hz > imu_hz:
        assert counts['paired'] == len(t_imu) - 1 and counts['superseded'] > 0
    if imu_hz == 100.0 and mag_hz == 10.0:
        assert counts['paired'] == 0 and counts['stale'] == int((t_mag <= t_imu[-1]).sum())


def test_a_sample_is_used_once_and_a_stopped_magnetometer_goes_stale():
    pairer = MagPairer(max_age=0.05)
    pairer.add(0, EARTH)
    assert np.array_equal(pairer.take(5 * MS), EARTH)
    assert pairer.take(10 * MS) is None  # used already
    pairer.add(20 * MS, EARTH * 2)
    assert pairer.holds(15 * MS) and pairer.holds(20 * MS) and not pairer.holds(21 * MS)
    assert pairer.take(15 * MS) is None  # stamped after this IMU sample: held
    assert pairer.take(100 * MS) is None  # 80 ms old: stale
    assert pairer.counts == {'paired': 1, 'stale': 1, 'superseded': 0}


def test_a_message_that_arrives_after_its_imu_sample_pairs_with_the_next_one():
    pairer = MagPairer(max_age=0.05)
    assert pairer.take(10 * MS) is None  # the IMU sample of 10 ms comes first
    pairer.add(10 * MS, EARTH)  # its magnetometer sample after it
    assert np.array_equal(pairer.take(20 * MS), EARTH)  # 10 ms old: taken


def test_the_pairer_holds_a_bounded_number_of_samples():
    pairer = MagPairer(max_age=0.05)
    for k in range(mag_input.MAX_PENDING + 10):
        pairer.add(k * MS, EARTH)
    assert pairer.counts['superseded'] == 10


def test_params_are_frozen_and_checked_like_the_others():
    p = MagInputParams()
    assert np.array_equal(p.soft_iron, np.eye(3)) and not p.hard_iron.any()
    with pytest.raises(ConfigError, match="'mag_range'"):
        from_mapping(MagInputParams, {'mag_range': 0.0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mag_range = 1.0


_VALUE = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.sampled_from([0.0, 2e-5, -4.3e-5, 4.9e-3, 2e-3, 1e200]))
_EVENT = st.tuples(st.booleans(),  # a magnetometer sample (True) or an IMU stamp
                   st.integers(-3_000, 3_000),  # ms, a stamp
                   st.tuples(_VALUE, _VALUE, _VALUE))


@settings(max_examples=200, deadline=None)
@given(st.lists(_EVENT, max_size=60))
def test_hostile_streams_never_raise_and_the_counters_add_up(events):
    """Any values and stamps: every sample counted once; what is paired is finite, in range."""
    inp = MagInput(MagInputParams(), reset_jump=1.0)
    fed = taken = 0
    for is_mag, t_ms, m in events:
        if is_mag:
            inp.add(t_ms * MS, np.array(m))
            fed += 1
        else:
            got = inp.take(t_ms * MS)
            if got is not None:
                taken += 1
                assert np.all(np.isfinite(got)) and np.max(np.abs(got)) < 4.9e-3
                assert np.linalg.norm(got) >= mag_input.MIN_NORM
    c = inp.counts
    rejected = sum(c[k] for k in ('nonfinite', 'saturated', 'zero_norm', 'duplicate',
                                  'backwards'))
    assert c['accepted'] + rejected == fed
    assert c['paired'] == taken
    assert c['paired'] + c['stale'] + c['superseded'] <= c['accepted']
