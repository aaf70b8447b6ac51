# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The heading stage (``use_mag``): heading from the field, tilt untouched, disturbances coasted.

A synthetic sensor turns about the vertical and rocks in roll and pitch in the earth field
(20 uT north, 45 uT down: a dip of 66 deg); its gyro has a bias about the vertical that no
method's rest detector sees (the run has no rest), so without the magnetometer the yaw drifts.
"""

import math

from auv_attitude.core import frames
from auv_attitude.core.estimation import common, estimators as est
import numpy as np
import pytest

RATE = 100.0
G = est.STANDARD_GRAVITY
FIELD_NED = np.array([20e-6, 0.0, 45e-6])  # T
BIAS_Z = 0.01  # rad/s, about the body z axis


def motion(seconds: float = 120.0, seed: int = 1, rest: float = 0.0):
    """Return (t, f, w, mag (FRD), true euler (S, 3)) of a turning, rocking sensor."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * RATE)) / RATE
    u = np.maximum(t - rest, 0.0)
    roll = 0.2 * np.sin(2 * np.pi * u / 7.0)
    pitch = 0.15 * np.sin(2 * np.pi * u / 11.0)
    yaw = 1.5 * np.sin(2 * np.pi * u / 40.0) + 0.3
    euler = np.stack([roll, pitch, yaw], axis=1)
    q = frames.euler_to_quat(euler)  # q_ned_frd xyzw
    # Body rates from the attitude's derivative (finite differences of the quaternion).
    dq = frames.quat_multiply(frames.quat_conjugate(q[:-1]), q[1:])
    w = 2.0 * dq[:, :3] * np.sign(dq[:, 3:4]) * RATE
    w = np.vstack([w, w[-1:]])
    f = frames.quat_rotate_inverse(q, np.array([0.0, 0.0, -G]))
    m = frames.quat_rotate_inverse(q, FIELD_NED)
    w = w + [0.0, 0.0, BIAS_Z] + rng.normal(0.0, 0.002, w.shape)
    f = f + rng.normal(0.0, 0.02, f.shape)
    m = m + rng.normal(0.0, 0.3e-6, m.shape)
    return t, f, w, m, euler


def run(method: str = 'improved', mag=None, **kw):
    """Run a method from a known launcher attitude; return the outputs and the truth."""
    t, f, w, m, euler = motion()
    params = est.EstimatorParams(
        method=method, use_mag=mag is not None or kw.pop('use_mag', False),
        init_roll_deg=math.degrees(euler[0, 0]), init_pitch_deg=math.degrees(euler[0, 1]),
        init_yaw_deg=math.degrees(euler[0, 2]), sensor_mag_delay=0.0, **kw)
    m = m if mag is None else mag(t, m)
    out = est.run(params, f[None], w[None], t, mag_frd=m[None])
    return out, euler, t


def yaw_error_deg(out, euler):
    """Return the wrapped yaw error of every sample, deg."""
    return np.degrees(np.angle(np.exp(1j * (out.euler[0, :, 2] - euler[:, 2]))))


@pytest.mark.parametrize('method', est.METHODS)
def test_the_magnetometer_never_changes_the_tilt(method):
    """Roll and pitch are the same bits with and without use_mag, even in a disturbed field."""
    def disturbed(t, m):
        m = m.copy()
        m[(t > 30) & (t < 50)] *= 1.5
        return m
    off, _, _ = run(method, use_mag=False)
    on, _, _ = run(method, mag=disturbed)
    # q9 = Rz(delta) q6 leaves the body's gravity direction as it is.
    down = np.array([0.0, 0.0, 1.0])
    g_off = frames.quat_rotate_inverse(off.q_ned_frd[0], down)
    g_on = frames.quat_rotate_inverse(on.q_ned_frd[0], down)
    np.testing.assert_allclose(g_on, g_off, atol=1e-12)
    assert (on.mag_state[0] != common.MAG_NONE).mean() > 0.9


def test_heading_holds_where_the_gyro_drifts():
    """A 0.01 rad/s bias about z drifts the 6D yaw by tens of degrees; 9D stays within 2 deg."""
    off, euler, t = run('gyro', use_mag=False)
    on, _, _ = run('gyro', mag=lambda t, m: m)
    late = t > 60
    assert np.abs(yaw_error_deg(off, euler)[late]).max() > 30.0
    assert np.abs(yaw_error_deg(on, euler)[late]).max() < 2.0
    assert np.sqrt(np.mean(yaw_error_deg(on, euler)[late] ** 2)) < 1.0
    assert np.all(on.heading_sigma[0] > 0) and np.all(np.isfinite(on.heading_sigma[0]))


def test_a_disturbed_field_is_coasted_through_and_reacquired_without_a_jump():
    """A field 50 % too strong for 20 s: flagged, the heading coasts, then comes back smoothly."""
    def disturbed(t, m):
        m = m.copy()
        bad = (t > 60) & (t < 80)
        # A magnet: a strong field of its own along body x, changing the norm and the dip.
        m[bad] += [40e-6, 10e-6, 0.0]
        return m
    on, euler, t = run('improved', mag=disturbed)
    state = on.mag_state[0]
    bad = (t > 60.5) & (t < 80)
    assert (state[bad] == common.MAG_DISTURBED).mean() > 0.99
    assert (state[(t > 85)] == common.MAG_CORRECTED).mean() > 0.99
    err = yaw_error_deg(on, euler)
    assert np.abs(err[bad]).max() < 2.0  # coasting on the gyro and its bias estimate
    # Re-acquisition: no step larger than the error it removes, and the error never grows.
    yaw = np.unwrap(on.euler[0, :, 2])
    step = np.abs(np.diff(np.degrees(yaw)) - np.diff(np.degrees(np.unwrap(euler[:, 2]))))
    after = (t[1:] > 80) & (t[1:] < 90)
    assert step[after].max() <= np.abs(err[1:][after]).max() + 0.05
    assert np.abs(err[t > 80]).max() < 2.0
    # The sigma grew while coasting and shrank after.
    sig = on.heading_sigma[0]
    assert sig[np.searchsorted(t, 79.9)] > sig[np.searchsorted(t, 60.0)]
    assert sig[np.searchsorted(t, 100.0)] < sig[np.searchsorted(t, 79.9)]


def test_an_unknown_heading_is_set_by_the_first_field_and_declination_turns_it():
    """accel_window starts at yaw 0; with the field the heading is the truth (plus declination)."""
    t, f, w, m, euler = motion(60.0, rest=5.0)
    for decl in (0.0, 12.0):
        params = est.EstimatorParams(method='improved', init_mode='accel_window', use_mag=True,
                                     mag_declination_deg=decl, sensor_mag_delay=0.0)
        out = est.run(params, f[None], w[None], t, mag_frd=m[None])
        valid = out.valid[0]
        assert valid.any()
        d = out.euler[0, valid, 2] - euler[valid, 2] - math.radians(decl)
        err = np.degrees(np.angle(np.exp(1j * d)))
        assert np.abs(err).max() < 3.0, decl


def test_bad_samples_and_a_slow_magnetometer_give_finite_output():
    """A magnetometer at a tenth of the IMU rate, with NaN, inf, zero and absurd samples."""
    def slow_and_bad(t, m):
        m = np.where((np.arange(len(t)) % 10 == 0)[:, None], m, np.nan)
        m[100] = np.inf
        m[200] = 0.0
        m[300] = 1e300
        m[400] = [-1e-300, 0.0, 0.0]
        return m
    on, euler, t = run('improved', mag=slow_and_bad)
    for name in ('euler', 'q_ned_frd', 'heading_sigma'):
        assert np.all(np.isfinite(getattr(on, name))), name
    assert np.abs(yaw_error_deg(on, euler)[t > 60]).max() < 2.0


def test_a_field_turned_but_of_the_right_norm_and_dip_is_gated_then_taken():
    """A field turned 40 deg about the vertical: gated as disturbed, taken after the wait."""
    def turned(t, m):
        m = m.copy()
        late = t > 40
        c, s = math.cos(math.radians(40)), math.sin(math.radians(40))
        # Turn the world field itself: the body sees R^T Rz(40) B.
        _, _, _, m0, euler = motion()
        q = frames.euler_to_quat(euler)
        turned_field = np.array([c * FIELD_NED[0], s * FIELD_NED[0], FIELD_NED[2]])
        m[late] = frames.quat_rotate_inverse(q[late], turned_field)
        return m
    on, euler, t = run('improved', mag=turned, mag_reacquire_time=10.0)
    state = on.mag_state[0]
    assert (state[(t > 40.5) & (t < 49)] == common.MAG_DISTURBED).mean() > 0.9
    err = yaw_error_deg(on, euler)
    assert np.abs(err[(t > 40) & (t < 50)]).max() < 2.0  # held while gated
    assert abs(err[-1] + 40.0) < 3.0  # taken: north is now the new field's, 40 deg east


def test_the_stream_gives_the_batch_numbers_with_the_magnetometer():
    """The node's path (FLU, one message at a time, a slower magnetometer) is the batch's."""
    from auv_attitude.core.estimation.input_guard import GuardParams
    from auv_attitude.core.estimation.stream import StreamEstimator
    t, f, w, m, euler = motion(30.0)
    m[np.arange(len(t)) % 3 != 0] = np.nan
    params = est.EstimatorParams(method='improved', use_mag=True,
                                 init_yaw_deg=math.degrees(euler[0, 2]))
    batch = est.run(params, f[None], w[None], t, mag_frd=m[None])
    stream = StreamEstimator(params, GuardParams())
    flu = np.array([1.0, -1.0, -1.0])
    q = []
    for k in range(len(t)):
        res = stream.process(int(round(t[k] * 1e9)), f[k] * flu, w[k] * flu,
                             None if np.isnan(m[k, 0]) else m[k] * flu)
        q.append(res.q_enu_flu)
        assert res.mag_state == batch.mag_state[0, k]
    np.testing.assert_allclose(np.array(q), frames.q_ned_frd_to_enu_flu(batch.q_ned_frd[0]),
                               atol=1e-9)


def test_the_published_covariance_carries_the_heading_sigma():
    """With the field, the orientation covariance about the vertical is the heading stage's."""
    from auv_attitude.core.estimation.input_guard import GuardParams
    from auv_attitude.core.estimation.stream import StreamEstimator
    t, f, w, m, euler = motion(20.0)
    flu = np.array([1.0, -1.0, -1.0])
    for use_mag in (False, True):
        stream = StreamEstimator(est.EstimatorParams(method='improved', use_mag=use_mag),
                                 GuardParams())
        for k in range(len(t)):
            res = stream.process(int(round(t[k] * 1e9)), f[k] * flu, w[k] * flu, m[k] * flu)
        cov = stream.orientation_covariance().reshape(3, 3)
        assert np.all(np.isfinite(cov)) and np.all(np.linalg.eigvalsh(cov) > 0)
        if use_mag:
            assert cov[2, 2] == pytest.approx(res.heading_sigma ** 2, rel=1e-6, abs=1e-9)
            assert res.heading_sigma < math.radians(3.0)
