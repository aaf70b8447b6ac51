# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The one estimator kernel: batched runs and the per-sample stream give the same numbers."""

from concurrent.futures import ThreadPoolExecutor
import itertools
import math

from auv_attitude.core import frames
from auv_attitude.core.analysis import metrics
from auv_attitude.core.estimation import common, estimators as est, kernel, registry
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
import numpy as np
import pytest

NO_MAG = (math.nan, math.nan, math.nan)  # no magnetometer sample

G0 = est.STANDARD_GRAVITY
RATE = 128.0  # Hz: the stamps' dt (ns * 1e-9) and diff(t) are then the same double


def _launch_like(samples: int = 900, seed: int = 4) -> tuple[np.ndarray, ...]:
    """Return (t, f_frd, omega_frd): a roll excursion with surge and noise, then rest."""
    rng = np.random.default_rng(seed)
    t = np.arange(samples) / RATE
    roll = np.radians(110.0) * np.sin(np.pi * np.clip(t / 2.0, 0.0, 1.0)) ** 2
    tm = np.minimum(t, 3.0)
    euler = np.stack([roll, 0.05 * np.sin(tm), 0.1 * tm], -1)
    q = frames.euler_to_quat(euler)
    f = frames.quat_rotate_inverse(q, np.array([0.0, 0.0, -G0]))
    f[:, 0] += np.where(t < 2.0, -3.0, 0.0)  # surge: accelerometer tilt wrong early
    omega = np.gradient(euler, t, axis=0)  # near enough to a body rate for this test
    f += rng.normal(0.0, 0.01, f.shape)
    omega += rng.normal(0.0, 0.003, omega.shape) + 0.005
    return t, f, omega


CASES = [{'method': m, 'gyro_integration': g, 'init_mode': i, 'init_norm_threshold': 0.05,
          'init_rate_threshold': 2.0, 'covariance_disturbance_time': 0.3,
          'weighted_norm_tau': 0.05}
         for m, g, i in itertools.product(est.METHODS, est.GYRO_INTEGRATIONS, est.INIT_MODES)]


@pytest.mark.parametrize('case', CASES, ids=lambda c: '-'.join(
    str(c[k]) for k in ('method', 'gyro_integration', 'init_mode')))
def test_batch_and_stream_give_the_same_estimates_value_for_value(case):
    """The compiled batch loop and the per-message stream path run one step: equal bits."""
    t, f, omega = _launch_like()
    params = est.EstimatorParams(**case)
    batch = est.run(params, f[None], omega[None], t)
    stream = StreamEstimator(params, GuardParams())
    got = []
    assert np.all(np.diff(t) == 1.0 / RATE)
    for k in range(t.size):
        res = stream.process(k * 7812500, frames.frd_to_flu(f[k]),
                             frames.frd_to_flu(omega[k]))
        got.append((res.q_enu_flu, res.w_accel, res.maneuver, res.valid))
    q_batch = np.empty((t.size, 4))
    pose, out = np.empty(7), np.empty(kernel.N_OUT)
    for k, q in enumerate(batch.q_ned_frd[0]):
        out[common.OUTPUT_SLOTS['q_ned_frd']] = q
        kernel.enu_pose(out, pose)
        q_batch[k] = pose[:4]
    valid = batch.valid[0]
    assert valid.any()
    q_stream = np.array([g[0] for g in got])
    np.testing.assert_array_equal(q_stream[valid], q_batch[valid])
    np.testing.assert_array_equal([g[1] for g in got], batch.w_accel[0])
    np.testing.assert_array_equal([g[2] for g in got], batch.maneuver[0])
    np.testing.assert_array_equal([g[3] for g in got], valid)


def test_reference_loop_equals_batch_and_runs_are_independent():
    """Per-sample calls from Python equal the compiled loop; a run ignores its neighbours."""
    t, f, omega = _launch_like(300)
    f2 = np.stack([f, f[::-1], f])
    w2 = np.stack([omega, -omega, omega])
    params = est.EstimatorParams(method='improved', sensor_gyro_bias_instability=1e-3)
    batch = est.run(params, f2, w2, t)
    np.testing.assert_array_equal(est.run_reference(params, f2, w2, t), batch.euler)
    np.testing.assert_array_equal(batch.euler[0], batch.euler[2])
    assert not np.array_equal(batch.euler[0], batch.euler[1])


@pytest.mark.parametrize('method', est.METHODS)
def test_the_threaded_batch_loop_equals_the_serial_one(method):
    """The runs spread over threads give the serial loop's outputs and states, bit for bit."""
    t, f, omega = _launch_like(400)
    runs = 9
    rng = np.random.default_rng(2)
    f9 = f[None] + rng.normal(0.0, 0.05, (runs,) + f.shape)
    w9 = omega[None] + rng.normal(0.0, 0.01, (runs,) + omega.shape)
    f9[3, 40:50] = np.nan  # bad input in one run
    valid = np.ones((runs, t.size), dtype=bool)
    valid[5, 100:120] = False
    params = est.EstimatorParams(method=method)
    one = est.run(params, f9, w9, t, valid_input=valid)
    many = est.run(params, f9, w9, t, valid_input=valid, parallel=True)
    for name in ('euler', 'q_ned_frd', 'euler_accel', 'w_accel', 'maneuver', 'valid',
                 'norm_error', 'bias'):
        assert getattr(one, name).tobytes() == getattr(many, name).tobytes(), name
    assert one.state.data.tobytes() == many.state.data.tobytes()


def test_threaded_runs_launched_from_two_python_threads_at_once_agree():
    """Two Python threads asking for the threaded loop at once: no abort, the same numbers."""
    t, f, omega = _launch_like(300)
    f8 = np.repeat(f[None], 8, axis=0)
    w8 = np.repeat(omega[None], 8, axis=0)
    params = est.EstimatorParams(method='improved')
    serial = est.run(params, f8, w8, t).euler
    with ThreadPoolExecutor(2) as pool:
        jobs = [pool.submit(est.run, params, f8, w8, t, parallel=True) for _ in range(6)]
        for job in jobs:
            assert job.result().euler.tobytes() == serial.tobytes()


def test_the_compiled_euler_errors_are_the_metric_to_the_bit():
    """kernel.euler_errors_deg gives metrics.euler_error_deg's bits, NaN where not valid."""
    rng = np.random.default_rng(6)
    e = rng.uniform(-7.0, 7.0, (5, 300, 3))
    truth = rng.uniform(-4.0, 4.0, (1, 300, 3))
    e[0, :3] = [[math.pi, -math.pi, 0.0], [1e-300, -0.0, 2 * math.pi], [3 * math.pi, 0.0, 1.0]]
    truth[0, :3] = [[-math.pi, math.pi, -0.0], [0.0, 0.0, 0.0], [0.0, math.pi, 1.0]]
    valid = rng.random((5, 300)) > 0.05
    full = np.broadcast_to(truth, e.shape)
    want = np.where(valid[..., None], metrics.euler_error_deg(e, full), np.nan)
    got = np.empty(e.shape)
    kernel.euler_errors_deg(e, full, valid, got)
    assert np.isnan(got).any() and got.tobytes() == want.tobytes()


def test_state_views_follow_the_kernel_layout():
    """Each named state field reads its own slots; launcher mode starts initialised."""
    p = est.EstimatorParams(init_roll_deg=30.0, init_pitch_deg=-10.0, init_yaw_deg=45.0)
    s = est.init_state(p, 2)
    assert s.runs == 2 and s.data.shape == (2, kernel.N_STATE)
    np.testing.assert_allclose(s.euler, np.radians([[30.0, -10.0, 45.0]] * 2))
    np.testing.assert_allclose(frames.quat_to_euler(s.q_ned_frd), s.euler, atol=1e-12)
    assert s.initialised.all() and s.initialised.dtype == bool
    assert not s.has_omega.any() and s.init_count.dtype == np.int64
    waiting = est.init_state(est.EstimatorParams(init_mode='accel_window'), 1)
    assert not waiting.initialised.any()
    with pytest.raises(AttributeError):
        s.no_such_field  # noqa: B018


def test_parameter_vector_codes_every_choice_and_value():
    """pack_params writes each field at its index, choices as their position."""
    p = est.EstimatorParams(method='complementary', gyro_integration='euler', cf_kp=0.25)
    v = kernel.pack_params(p)
    assert v.shape == (kernel.N_PARAMS,)
    assert v[common.P_METHOD] == est.METHODS.index('complementary')
    assert v[common.P_GYRO_INT] == 1
    own = common.param_index(registry.get('complementary').params)
    assert v[own['cf_kp']] == 0.25 and own['cf_kp'] == common.N_COMMON_PARAMS
    assert v[common.P_BIAS_SLOT] == -1.0 and v[common.P_COV_SLOT] == -1.0
    assert v[common.P_COV_KIND] == common.COVARIANCE_KINDS.index('fused')
    # A choice of a method's own parameters, and the layout facts of improved.
    w = kernel.pack_params(est.EstimatorParams(method='weighted', weighted_gyro='independent'))
    assert w[common.param_index(registry.get('weighted').params)['weighted_gyro']] == 1
    assert w[common.P_COV_KIND] == common.COVARIANCE_KINDS.index('output_blend')
    i = kernel.pack_params(est.EstimatorParams(method='improved'))
    slots = registry.get('improved').state_slots
    assert i[common.P_BIAS_SLOT] == slots['bias'].start
    assert i[common.P_COV_SLOT] == slots['cov'].start


def test_step_input_rules_nan_and_dt():
    """Non-finite dt propagates nothing; a NaN rate reuses the last good one; invalid skips."""
    p = kernel.pack_params(est.EstimatorParams(method='gyro', rate_interpolation='hold'))
    s = np.empty(kernel.N_STATE)
    out = np.empty(kernel.N_OUT)
    kernel.reset(p, s)
    roll = common.OUTPUT_SLOTS['euler'].start
    kernel.step(p, s, 0.0, 0.0, -G0, 1.0, 0.0, 0.0, *NO_MAG, math.nan, True, out)
    assert out[roll] == 0.0
    kernel.step(p, s, 0.0, 0.0, -G0, 1.0, 0.0, 0.0, *NO_MAG, 0.01, True, out)
    assert out[roll] == pytest.approx(0.01, abs=1e-12)
    kernel.step(p, s, 0.0, 0.0, -G0, math.nan, 0.0, 0.0, *NO_MAG, 0.01, True, out)
    assert out[roll] == pytest.approx(0.02, abs=1e-12)
    kernel.step(p, s, math.inf, 0.0, -G0, 5.0, 0.0, 0.0, *NO_MAG, 0.01, False, out)
    assert out[roll] == pytest.approx(0.03, abs=1e-12)  # invalid: last good rate, no accel
    assert np.isfinite(out).all()


def test_scalar_quaternion_helpers_equal_the_frames_module():
    """The compiled scalar helpers and the vectorised frames functions agree to rounding."""
    rng = np.random.default_rng(7)
    e = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], (50, 3))
    q = frames.euler_to_quat(e)
    b = frames.euler_to_quat(e[::-1])
    rv = rng.normal(0.0, 1.0, (50, 3))
    for k in range(50):
        np.testing.assert_allclose(frames.eulerq(*e[k]), q[k], atol=1e-15)
        np.testing.assert_allclose(frames.qeuler(*q[k]), frames.quat_to_euler(q[k]),
                                   atol=1e-12)
        np.testing.assert_allclose(frames.qmul(*q[k], *b[k]), frames.quat_multiply(q[k], b[k]),
                                   atol=1e-15)
        np.testing.assert_allclose(frames.qexp(*rv[k]), frames.quat_from_rotvec(rv[k]),
                                   atol=1e-15)
        out = np.zeros(kernel.N_OUT)
        out[common.OUTPUT_SLOTS['q_ned_frd']] = q[k]
        pose = np.empty(7)
        kernel.enu_pose(out, pose)
        q_enu = frames.q_ned_frd_to_enu_flu(q[k])
        np.testing.assert_allclose(pose[:4], q_enu, atol=1e-15)
        np.testing.assert_allclose(pose[4:], frames.quat_to_euler(q_enu), atol=1e-12)
    assert frames.wrap(math.pi) == -math.pi and frames.wrap(-3 * math.pi) == -math.pi


@pytest.mark.parametrize('integration', est.GYRO_INTEGRATIONS)
def test_weighted_independent_is_eq8_literally(integration):
    """Independent: the gyro attitude is gyro-only; the output blends it with the accel tilt."""
    t, f, omega = _launch_like()
    common = {'gyro_integration': integration, 'weighted_norm_threshold': 0.05}
    lit = est.run(est.EstimatorParams(method='weighted', weighted_gyro='independent', **common),
                  f[None], omega[None], t)
    gyro = est.run(est.EstimatorParams(method='gyro', **common), f[None], omega[None], t)
    fused = est.run(est.EstimatorParams(method='weighted', **common), f[None], omega[None], t)
    g = gyro.euler[0, :, :2]
    want = g + lit.w_accel[0, :, None] * frames.wrap_angle(lit.euler_accel[0] - g)
    np.testing.assert_allclose(frames.wrap_angle(lit.euler[0, :, :2] - want), 0.0, atol=1e-9)
    np.testing.assert_allclose(lit.euler[0, :, 2], gyro.euler[0, :, 2], atol=1e-12)
    assert 0.0 < lit.w_accel.max() and lit.w_accel.min() < 1.0
    assert np.abs(lit.euler - fused.euler).max() > 1e-3  # a different filter, not a relabel
