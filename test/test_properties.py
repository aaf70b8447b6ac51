# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Property-based tests (hypothesis): hostile input never breaks the estimator or the node.

The samples mix realistic IMU readings (gravity in some tilt plus noise) with huge, tiny,
NaN, infinite and zero values, on stamps that step regularly, repeat, jump a little or a lot
backwards and leap up to 1e18 ns forwards.  Whatever comes in:

* :class:`auv_attitude.core.estimation.stream.StreamEstimator` never raises; every estimate is a
finite
  unit quaternion with finite Euler angles and weights, or the explicit "no estimate"
  (identity, ``valid`` False); each sample is classified exactly as the rule table of
  :mod:`auv_attitude.core.estimation.input_guard` says (an independent oracle here), so
  ``accepted + nonfinite + gyro_over_range + accel_over_range + zero_norm + duplicate +
  backwards`` is the number of samples fed; resets are counted within ``accepted``, and
  ``resets + bridged == restart + gap`` (each gap is bridged or resets; the stream's
  defence-in-depth reset never fires).
* :mod:`auv_attitude.convert` reads any stamp and any float, and fails on malformed
  duck-typed messages only with the errors the node catches.
* The ``attitude_estimator`` node's callback never raises; everything it publishes survives
  the wire unchanged, contains no NaN or Inf, carries the input's stamp, and reports either a
  unit orientation or ``orientation_covariance[0] = -1``; its ``/diagnostics`` counters add up
  to the number of messages fed.

Examples kept with ``@example`` are the failures hypothesis found (see each one's comment).
"""

import functools
import math
from pathlib import Path
import sys
import types

from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation import stream as stream_mod
from auv_attitude.core.estimation.input_guard import COUNTERS, GuardParams, SensorRange
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.ros import convert
from builtin_interfaces.msg import Time
from hypothesis import example, given, HealthCheck, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'attitude_estimator.yaml'
G = estimators.STANDARD_GRAVITY
NS = 1_000_000_000
INT32_MIN, INT32_MAX, UINT32_MAX = -2 ** 31, 2 ** 31 - 1, 2 ** 32 - 1
SKIPS = ('nonfinite', 'gyro_over_range', 'accel_over_range', 'zero_norm', 'duplicate',
         'backwards')  # every rejection counter
GUARD = GuardParams()
SENSOR = SensorRange()
#: What the stream decides on a gap (bridge or reset), which the oracle leaves to it.
DECIDED = ('bridged', 'resets')

# --- Strategies --------------------------------------------------------------------------------

SPECIAL = (0.0, -0.0, 5e-324, 1e-300, -1e-300, 1e-160, 0.05, 1e153, 1e155, -1e200, 1e300,
           -1e300, 1e308, -1e308, sys.float_info.max, math.nan, math.inf, -math.inf)
component = st.one_of(st.sampled_from(SPECIAL), st.floats(-100.0, 100.0),
                      st.floats(allow_nan=True, allow_infinity=True))
hostile_vec = st.tuples(component, component, component)
gravity_vec = st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.floats(G - 3.0, G + 3.0))
rate_vec = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
zero_vec = st.just((0.0, 0.0, 0.0))
f_vec = st.one_of(gravity_vec, hostile_vec, zero_vec)
w_vec = st.one_of(rate_vec, hostile_vec, zero_vec)
# Stamp steps, ns: regular, jitter, repeat, small/large backwards, a long gap, wild leaps.
stamp_step = st.one_of(st.just(10_000_000), st.integers(1, 20_000_000), st.just(0),
                       st.integers(-NS, -1), st.integers(-10 ** 18, -NS - 1),
                       st.integers(NS // 2 + 1, 5 * NS), st.integers(1, 10 ** 18))


@st.composite
def calm_run(draw) -> list:
    """Draw a realistic stretch: gravity at a fixed tilt plus noise, regular stamps."""
    n = draw(st.integers(1, 80))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    roll, pitch = draw(st.floats(-math.pi, math.pi)), draw(st.floats(-1.5, 1.5))
    f_sigma, w_sigma = draw(st.sampled_from((0.0, 0.01, 0.5))), draw(
        st.sampled_from((0.0, 0.001, 0.5)))
    step = draw(st.sampled_from((5_000_000, 10_000_000)))
    f0 = G * np.array([-math.sin(pitch), math.sin(roll) * math.cos(pitch),
                       math.cos(roll) * math.cos(pitch)])  # FLU, +g on z when level
    f = f0 + f_sigma * rng.standard_normal((n, 3))
    w = w_sigma * rng.standard_normal((n, 3))
    return [(step, tuple(map(float, f[k])), tuple(map(float, w[k]))) for k in range(n)]


single = st.tuples(stamp_step, f_vec, w_vec).map(lambda s: [s])
samples_strategy = st.lists(st.one_of(calm_run(), single, single), min_size=1,
                            max_size=25).map(lambda runs: [s for r in runs for s in r][:200])
options_strategy = st.fixed_dictionaries({
    'init_mode': st.sampled_from(estimators.INIT_MODES),
    'gyro_integration': st.sampled_from(estimators.GYRO_INTEGRATIONS),
    'rate_interpolation': st.sampled_from(estimators.RATE_INTERPOLATIONS),
    'weighted_norm_tau': st.sampled_from((0.0, 0.1)),
    'covariance_disturbance_time': st.sampled_from((0.1, 1.0)),
    # improved's optional states: the gyro cross-axis terms, the accelerometer misalignment
    'sensor_gyro_misalignment': st.sampled_from((0.0, 0.01)),
    'sensor_accel_misalignment': st.sampled_from((0.0, 0.01)),
})


# --- Helpers -----------------------------------------------------------------------------------

def _norm(v) -> float:
    with np.errstate(over='ignore'):
        return float(np.linalg.norm(np.asarray(v, dtype=float)))


def guard_oracle(stamped: list, guard: GuardParams) -> tuple[list, dict]:
    """
    Classify samples by the rule table of input_guard, independently of its code.

    :param stamped: [(t_ns, f (3,), omega (3,))].
    :param guard: the thresholds.
    :return: (action per sample: 'skip', 'use', 'restart' or 'gap'; expected counters).
    """
    counts = dict.fromkeys(COUNTERS, 0)
    actions = []
    last = None
    for t_ns, f, w in stamped:
        if not all(math.isfinite(v) for v in (*f, *w)) or not (
                math.isfinite(_norm(f)) and math.isfinite(_norm(w))):
            kind = 'nonfinite'
        elif max(abs(v) for v in w) > SENSOR.gyro_range_si:
            kind = 'gyro_over_range'
        elif max(abs(v) for v in f) > SENSOR.accel_range_si:
            kind = 'accel_over_range'
        elif _norm(f) < guard.min_accel_norm:
            kind = 'zero_norm'
        elif last is None:
            kind = 'use'
        elif t_ns == last:
            kind = 'duplicate'
        elif t_ns < last:
            kind = 'backwards' if (last - t_ns) * 1e-9 <= guard.reset_jump else 'restart'
        else:
            kind = 'gap' if (t_ns - last) * 1e-9 > guard.max_gap else 'use'
        if kind in SKIPS:
            counts[kind] += 1
            actions.append('skip')
            continue
        counts['accepted'] += 1
        if kind != 'use':
            counts[kind] += 1
            counts['resets'] += 1
        last = t_ns
        actions.append(kind)
    return actions, counts


def _undecided(counts: dict) -> dict:
    """Return the counters without those of the stream's gap decision."""
    return {k: v for k, v in counts.items() if k not in DECIDED}


def check_result(res) -> None:
    """Assert one StreamResult is a finite unit estimate or the explicit no-estimate."""
    q = np.asarray(res.q_enu_flu)
    assert q.shape == (4,) and np.all(np.isfinite(q))
    assert abs(np.linalg.norm(q) - 1.0) < 1e-9
    e = np.asarray(res.euler_enu)
    assert e.shape == (3,) and np.all(np.isfinite(e))
    assert np.all(np.abs(e) <= math.pi + 1e-12)
    assert math.isfinite(res.w_accel) and math.isfinite(res.w_gyro)
    assert 0.0 <= res.w_accel <= 1.0
    assert res.w_accel + res.w_gyro == pytest.approx(1.0, abs=1e-12)
    assert res.maneuver in (0, 1, 2, 3)
    if not res.valid:
        np.testing.assert_array_equal(q, [0.0, 0.0, 0.0, 1.0])
        assert res.maneuver == estimators.MANEUVER_INIT


def feed_stream(method: str, options: dict, t0: int, samples: list) -> tuple:
    """Run the samples (stamp steps) through a StreamEstimator; return results and stream."""
    s = StreamEstimator(estimators.EstimatorParams(method=method, **options), GUARD)
    t = t0
    stamped, results = [], []
    for step, f, w in samples:
        t = max(0, t + step)  # ROS stamps are not negative
        stamped.append((t, f, w))
        with np.errstate(all='ignore'):
            results.append(s.process(t, np.array(f, dtype=float), np.array(w, dtype=float)))
    return stamped, results, s


# --- The estimator core ------------------------------------------------------------------------

CALM = [(10_000_000, (0.0, 0.0, G), (0.0, 0.0, 0.0))]
DEFAULTS = {'init_mode': 'launcher', 'gyro_integration': 'quaternion',
            'rate_interpolation': 'trapezoid', 'weighted_norm_tau': 0.1,
            'covariance_disturbance_time': 1.0, 'sensor_gyro_misalignment': 0.0,
            'sensor_accel_misalignment': 0.0}


@pytest.mark.parametrize('method', estimators.METHODS)
@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(options=options_strategy, t0=st.integers(0, 10 ** 12), samples=samples_strategy)
# Found: a finite specific force whose squared norm overflows (1e200) was accepted; the
# low-passed norm error became inf, then NaN on the next sample: NaN weights reached
# attitude/weights and the estimator reset silently (counted only under 'resets').
@example(options=DEFAULTS, t0=0, samples=CALM + [(10_000_000, (1e200, 0.0, 0.0),
                                                  (0.0, 0.0, 0.0))] + CALM * 70)
# Found: the same with the body rate (1e200 rad/s): the quaternion step turned NaN and the
# defence reset reported 'no estimate' with the stale maneuver state of the NaN step.
@example(options=DEFAULTS, t0=0, samples=CALM + [(10_000_000, (0.0, 0.0, G),
                                                  (1e200, 0.0, 0.0))] + CALM * 3)
def test_stream_survives_hostile_input(method, options, t0, samples):
    """Check that any input gives finite unit estimates and counters that add up."""
    stamped, results, s = feed_stream(method, options, t0, samples)
    actions, expected = guard_oracle(stamped, GUARD)
    for res, action in zip(results, actions):
        if action == 'skip':
            assert res is None
        else:
            assert res is not None
            check_result(res)
            if action == 'gap':  # bridged (the estimate goes on) or a reset
                assert res.reset == (None if res.bridged else 'gap')
            else:
                assert res.reset == (None if action == 'use' else action)
                assert not res.bridged
    assert _undecided(s.counts) == _undecided(expected)
    assert sum(s.counts[k] for k in ('accepted',) + SKIPS) == len(samples)
    assert s.counts['resets'] + s.counts['bridged'] == s.counts['restart'] + s.counts['gap']
    assert s.counts['bridged'] == sum(bool(r is not None and r.bridged) for r in results)
    assert s.produced == s.counts['accepted']


def test_stream_defence_reports_no_estimate_if_the_core_ever_returned_nan(monkeypatch):
    """Check that a NaN from the core becomes a counted reset and a finite no-estimate."""
    real = stream_mod.compiled_path()
    o_q = stream_mod.common.OUTPUT_SLOTS['q_ned_frd']
    o_w = stream_mod.common.OUTPUT_SLOTS['w_accel']

    def poisoned(*args):
        real.step(*args)
        out = args[-1]
        out[o_q] = np.nan
        out[o_w] = np.nan

    path = types.SimpleNamespace(**{name: getattr(real, name) for name in (
        'reset', 'enu_pose', 'world_pose', 'cov_reset', 'cov_update', 'covariance')},
        step=poisoned)
    monkeypatch.setattr(stream_mod, 'compiled_path', lambda: path)
    s = StreamEstimator(estimators.EstimatorParams(), GUARD)
    res = s.process(0, np.array([0.0, 0.0, G]), np.zeros(3))
    check_result(res)
    assert not res.valid and res.w_accel == 0.0 and res.w_gyro == 1.0
    assert s.counts['resets'] == 1 and s.counts['accepted'] == 1


# --- Message conversion ------------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(sec=st.integers(INT32_MIN, INT32_MAX), nanosec=st.integers(0, UINT32_MAX))
def test_stamp_to_ns_reads_any_stamp_and_set_stamp_normalises(sec, nanosec):
    """Check that every int32/uint32 stamp converts exactly and round-trips normalised."""
    stamp = Time(sec=sec, nanosec=nanosec)
    t_ns = convert.stamp_to_ns(stamp)
    assert isinstance(t_ns, int) and t_ns == sec * NS + nanosec
    back = Time()
    convert.set_stamp(back, t_ns)
    assert 0 <= back.nanosec < NS and convert.stamp_to_ns(back) == t_ns


@settings(max_examples=200, deadline=None)
@given(f=hostile_vec, w=hostile_vec, sec=st.integers(0, INT32_MAX),
       nanosec=st.integers(0, UINT32_MAX))
def test_imu_arrays_reads_any_float_bit_for_bit(f, w, sec, nanosec):
    """Check that imu_arrays returns every field unchanged (NaN, Inf, huge, tiny)."""
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = f
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = w
    t_ns, f_flu, w_flu = convert.imu_arrays(msg)
    assert t_ns == sec * NS + nanosec
    assert f_flu.shape == (3,) and w_flu.shape == (3,)
    assert f_flu.dtype == np.float64 and w_flu.dtype == np.float64
    np.testing.assert_array_equal(f_flu, np.array(f))  # NaN equals NaN here
    np.testing.assert_array_equal(w_flu, np.array(w))
    assert list(np.signbit(f_flu)) == [math.copysign(1.0, v) < 0 for v in f]


junk = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 400, 10 ** 400),
                 st.text(max_size=5), st.floats(allow_nan=True, allow_infinity=True),
                 st.lists(st.integers(), max_size=2), st.complex_numbers(), st.just(object()))
UNREADABLE = (AttributeError, TypeError, ValueError, OverflowError)  # what the node catches


def _duck_imu(stamp: tuple, accel: tuple, gyro: tuple, drop: str | None):
    ns = types.SimpleNamespace
    msg = ns(header=ns(stamp=ns(sec=stamp[0], nanosec=stamp[1])),
             linear_acceleration=ns(x=accel[0], y=accel[1], z=accel[2]),
             angular_velocity=ns(x=gyro[0], y=gyro[1], z=gyro[2]))
    if drop == 'angular_velocity':
        del msg.angular_velocity
    elif drop == 'z':
        del msg.linear_acceleration.z
    elif drop == 'stamp':
        del msg.header.stamp
    return msg


duck_imu = st.builds(_duck_imu, st.tuples(junk, junk), st.tuples(junk, junk, junk),
                     st.tuples(junk, junk, junk),
                     st.sampled_from((None, None, 'angular_velocity', 'z', 'stamp')))


@settings(max_examples=200, deadline=None)
@given(msg=duck_imu)
@example(msg=_duck_imu((math.inf, 0), (0.0, 0.0, G), (0.0, 0.0, 0.0), None))
def test_imu_arrays_fails_on_malformed_messages_only_with_caught_errors(msg):
    """Check that a malformed duck-typed message reads as floats or raises a caught error."""
    try:
        t_ns, f_flu, w_flu = convert.imu_arrays(msg)
    except UNREADABLE:
        return
    assert isinstance(t_ns, int)
    assert f_flu.shape == (3,) and w_flu.shape == (3,) and f_flu.dtype == np.float64


# --- The node ----------------------------------------------------------------------------------

def make_node(ctx, method: str, overrides: dict | None = None) -> tuple:
    """Build the node on the shipped config; capture what it publishes instead of sending it."""
    node = AttitudeEstimator(
        context=ctx, cli_args=['--ros-args', '--params-file', str(CONFIG)],
        parameter_overrides=[Parameter(k, value=v)
                             for k, v in {'method': method, **(overrides or {})}.items()])
    sent = []
    node.listened = lambda: frozenset(node.pubs)  # as if every output had a subscriber
    for name, pub in node.pubs.items():
        pub.publish = functools.partial(lambda topic, m: sent.append((topic, m)), name)
    node.pub_diag.publish = functools.partial(lambda topic, m: sent.append((topic, m)),
                                              '/diagnostics')
    return node, sent


def _floats(msg):
    """Yield every float of a message, recursively (arrays and nested messages included)."""
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if isinstance(value, float):
            yield value
        elif hasattr(value, 'get_fields_and_field_types'):
            yield from _floats(value)
        elif isinstance(value, (list, tuple, np.ndarray)) or hasattr(value, 'tolist'):
            for v in value:
                if hasattr(v, 'get_fields_and_field_types'):
                    yield from _floats(v)
                elif isinstance(v, (float, np.floating)):
                    yield float(v)


def check_published(msg) -> None:
    """Assert a message has no NaN/Inf anywhere and survives the wire unchanged."""
    assert all(math.isfinite(v) for v in _floats(msg)), msg
    assert deserialize_message(serialize_message(msg), type(msg)) == msg


def diagnostics_values(sent: list) -> dict:
    """Return the KeyValues of the last /diagnostics message captured."""
    arrays = [m for topic, m in sent if topic == '/diagnostics']
    assert arrays, 'no /diagnostics published'
    check_published(arrays[-1])
    return {kv.key: kv.value for kv in arrays[-1].status[0].values}


@st.composite
def imu_spec(draw) -> list:
    """Draw hostile Imu contents: (sec, nanosec, f, omega, orientation) per message."""
    t = draw(st.integers(0, 10 ** 12))
    out = []
    for step, f, w in draw(samples_strategy)[:60]:
        t = min(max(t + step, INT32_MIN * NS), INT32_MAX * NS + NS - 1)
        sec, nanosec = divmod(t, NS)
        form = draw(st.sampled_from(('normal', 'normal', 'unnormalised', 'raw')))
        if form == 'unnormalised':  # same instant, nanosec >= 1e9 (legal on the wire)
            k = min((UINT32_MAX - nanosec) // NS, sec - INT32_MIN)
            sec, nanosec = sec - k, nanosec + k * NS
        elif form == 'raw':
            sec = draw(st.integers(INT32_MIN, INT32_MAX))
            nanosec = draw(st.integers(0, UINT32_MAX))
        orientation = draw(st.one_of(hostile_vec.map(lambda v: v + (math.nan,)),
                                     st.just((0.0, 0.0, 0.0, 1.0))))
        out.append((sec, nanosec, f, w, orientation))
    return out


def imu_message(sec, nanosec, f, w, orientation) -> Imu:
    """Build a sensor_msgs/Imu from a drawn spec; orientation fields get garbage too."""
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
    msg.header.frame_id = 'imu_link'
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = f
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = w
    o = msg.orientation
    o.x, o.y, o.z, o.w = orientation
    msg.orientation_covariance = np.full(9, orientation[0])
    msg.linear_acceleration_covariance = np.full(9, 1e-4)
    msg.angular_velocity_covariance = np.full(9, 1e-5)
    return msg


TOP_STAMP = [(INT32_MAX, UINT32_MAX, (0.0, 0.0, G), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]


@pytest.mark.ros
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(method=st.sampled_from(estimators.METHODS), spec=imu_spec())
# Found: attitude/pose re-normalised the stamp through ns; sec = 2**31 - 1 with
# nanosec = 2**32 - 1 gave sec 2**31 + 3, which the wire silently wrapped to a negative.
@example(method='weighted', spec=TOP_STAMP)
@example(method='improved', spec=[(0, 0, (0.0, 0.0, G), (0.0, 0.0, 0.0), (0.0,) * 4),
                                  (0, 10 ** 7, (1e200, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0,) * 4)]
         + [(0, 10 ** 7 * k, (0.0, 0.0, G), (0.0, 0.0, 0.0), (0.0,) * 4) for k in range(2, 80)])
def test_node_callback_survives_hostile_messages(context, method, spec):
    """Check that the node publishes only finite, unit or explicit-unknown estimates."""
    node, sent = make_node(context, method)
    try:
        msgs = [imu_message(*s) for s in spec]
        stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in msgs]
        fed = []
        for msg, stamp in zip(msgs, stamps):
            start = len(sent)
            with np.errstate(all='ignore'):
                node._on_imu(msg)
            out = dict(sent[start:])
            assert len(out) == len(sent) - start  # one message per topic per sample
            fed.append(out)
            if not out:
                continue
            valid = {'imu/data', 'attitude/weights', 'attitude/rpy', 'attitude/pose'}
            if method == 'improved':
                valid.add('imu/gyro_bias')  # the one method that estimates a bias
            assert set(out) in ({'imu/data', 'attitude/weights'}, valid)
            for m in out.values():
                check_published(m)
                assert (m.header.stamp.sec, m.header.stamp.nanosec) == stamp
            imu = out['imu/data']
            q = np.array([imu.orientation.x, imu.orientation.y, imu.orientation.z,
                          imu.orientation.w])
            assert abs(np.linalg.norm(q) - 1.0) < 1e-9
            cov = np.asarray(imu.orientation_covariance)
            if cov[0] == -1.0:  # no estimate: identity, nothing on rpy and pose
                np.testing.assert_array_equal(q, [0.0, 0.0, 0.0, 1.0])
                assert 'attitude/pose' not in out and 'attitude/rpy' not in out
            else:
                assert np.all(cov[[0, 4, 8]] > 0.0)
                pose = out['attitude/pose'].pose
                np.testing.assert_array_equal(
                    [pose.orientation.x, pose.orientation.y, pose.orientation.z,
                     pose.orientation.w], q)
                assert out['attitude/pose'].header.frame_id == node.frames.fixed_frame
            wv = out['attitude/weights'].vector
            assert 0.0 <= wv.x <= 1.0 and wv.x + wv.y == pytest.approx(1.0, abs=1e-12)
            assert wv.z in (0.0, 1.0, 2.0, 3.0)
        actions, expected = guard_oracle(
            [(sec * NS + nanosec, f, w) for sec, nanosec, f, w, _ in spec], GUARD)
        assert [bool(out) for out in fed] == [a != 'skip' for a in actions]
        node._publish_diagnostics()
        values = diagnostics_values(sent)
        assert _undecided({k: int(values[k]) for k in COUNTERS}) == _undecided(expected)
        assert sum(int(values[k]) for k in ('accepted',) + SKIPS) == len(msgs)
        assert int(values['estimated']) == int(values['accepted']) == sum(map(bool, fed))
        assert (int(values['resets']) + int(values['bridged'])
                == int(values['restart']) + int(values['gap']))
        assert not any('nan' in v.lower() or 'inf' in v.lower() for v in values.values())
    finally:
        node.destroy_node()


@pytest.mark.ros
def test_node_counts_unreadable_messages_and_keeps_running(context):
    """Check that malformed messages are counted under nonfinite and the node goes on."""
    node, sent = make_node(context, 'weighted')
    try:
        bad = [  # the last two raised OverflowError, which the callback did not catch
            _duck_imu((0, 0), (0.0, 0.0, G), (0.0, 0.0, 0.0), 'angular_velocity'),
            _duck_imu((0, 0), ('abc', 0.0, G), (0.0, 0.0, 0.0), None),
            _duck_imu((0, 0), (0.0, 0.0, G), (0.0, 0.0, 0.0), 'stamp'),
            None,
            _duck_imu((math.inf, 0), (0.0, 0.0, G), (0.0, 0.0, 0.0), None),
            _duck_imu((0, 0), (10 ** 400, 0.0, G), (0.0, 0.0, 0.0), None),
        ]
        for msg in bad:
            node._on_imu(msg)
        good = imu_message(1, 0, (0.0, 0.0, G), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        node._on_imu(good)
        node._publish_diagnostics()
        values = diagnostics_values(sent)
        assert values['nonfinite'] == str(len(bad))
        assert values['accepted'] == '1' and values['estimated'] == '1'
        assert sum(1 for topic, _ in sent if topic == 'imu/data') == 1
    finally:
        node.destroy_node()
