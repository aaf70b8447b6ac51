# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The one-run float step must agree with the vectorised estimators.step to rounding."""

import dataclasses
import itertools
import math

from auv_attitude.core import estimators as est
from auv_attitude.core import scalar_step as ss
import numpy as np
import pytest

G = est.STANDARD_GRAVITY


def _samples(seed=0, bad=False):
    """Return (f_frd, omega_frd, dt) of 1.5 s at rest then 2.5 s of rolling and pitching."""
    rng = np.random.default_rng(seed)
    n_rest, n_move = 150, 250
    n = n_rest + n_move
    f = np.tile([0.0, 0.0, -G], (n, 1)) + rng.normal(0.0, 1e-3 * G, (n, 3))
    w = rng.normal(0.0, math.radians(0.25), (n, 3))
    k = np.arange(n_move)
    w[n_rest:, 0] += 2.5 * np.sin(2 * np.pi * k / 120.0)
    w[n_rest:, 1] += 0.6 * np.cos(2 * np.pi * k / 90.0)
    f[n_rest:, 0] += 3.0 * np.sin(2 * np.pi * k / 70.0)
    dt = np.full(n, 0.01)
    dt[0] = 0.0
    if bad:
        f[[170, 260]] = np.nan
        w[[200, 300]] = np.inf
        f[[220, 320]] = 0.2  # below 0.1 g: no tilt from this sample
        dt[[240, 330]] = [np.nan, -0.01]
    return f, w, dt


CASES = [{'method': m, 'gyro_integration': g, 'init_mode': i}
         for m, g, i in itertools.product(est.METHODS, est.GYRO_INTEGRATIONS, est.INIT_MODES)]
CASES += [{'method': 'weighted', 'weighted_norm_tau': 0.2, 'rate_interpolation': 'hold'},
          {'method': 'improved', 'improved_speed': 5.0, 'improved_ki': 0.01, 'improved_kp': 0.5},
          {'method': 'complementary', 'cf_kp': 0.5, 'cf_ki': 0.05, 'init_roll_deg': 20.0}]


@pytest.mark.parametrize('bad', [False, True], ids=['clean', 'bad_input'])
@pytest.mark.parametrize('case', CASES, ids=lambda c: '-'.join(map(str, c.values())))
def test_step_one_equals_the_vectorised_step(case, bad):
    """Check every output of step_one against estimators.step over a whole stream."""
    p = dataclasses.replace(est.EstimatorParams(), **case)
    f, w, dt = _samples(bad=bad)
    state, scalar = est.init_state(p, 1), ss.init_scalar(p)
    initialised = 0
    for k in range(len(dt)):
        state, out = est.step(p, state, f[k][None], w[k][None], dt[k])
        scalar, got = ss.step_one(p, scalar, f[k], w[k], dt[k])
        for name in ('euler', 'q_ned_frd', 'euler_accel', 'bias'):
            np.testing.assert_allclose(getattr(got, name), getattr(out, name)[0], rtol=0,
                                       atol=1e-12, err_msg=f'{name} at sample {k}')
        for name in ('w_accel', 'w_gyro', 'norm_error'):
            assert getattr(got, name) == pytest.approx(float(getattr(out, name)[0]), abs=1e-12)
        assert got.maneuver == int(out.maneuver[0]) and got.valid == bool(out.valid[0])
        initialised += got.valid
    assert initialised > 100  # the accel_window mode did initialise on the rest segment


def test_non_finite_intermediates_give_nan_as_numpy_does():
    """Check that an overflowing rotation gives NaN (the stream then resets), never raises."""
    p = est.EstimatorParams(method='gyro')
    s = ss.init_scalar(p)
    s, out = ss.step_one(p, s, (0.0, 0.0, -G), (1e200, 1e200, 0.0), 0.0)
    s, out = ss.step_one(p, s, (0.0, 0.0, -G), (1e200, 1e200, 0.0), 3600.0)
    state, ref = est.step(p, est.init_state(p, 1), np.array([[0.0, 0.0, -G]]),
                          np.array([[1e200, 1e200, 0.0]]), 0.0)
    with np.errstate(all='ignore'):
        state, ref = est.step(p, state, np.array([[0.0, 0.0, -G]]),
                              np.array([[1e200, 1e200, 0.0]]), 3600.0)
    assert np.all(np.isnan(out.q_ned_frd)) and np.all(np.isnan(ref.q_ned_frd))
    back = ss.Scalar.from_state(state).to_state()
    for field in dataclasses.fields(est.State):
        np.testing.assert_allclose(getattr(back, field.name), getattr(state, field.name))


def test_frame_helpers_equal_the_vectorised_ones():
    """Check the float quaternion helpers against auv_attitude.core.frames."""
    from auv_attitude.core import frames
    rng = np.random.default_rng(4)
    for _ in range(200):
        e = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi])
        q = frames.euler_to_quat(e)
        np.testing.assert_allclose(ss.euler_to_quat(e), q, atol=1e-15)
        np.testing.assert_allclose(ss.quat_to_euler(q), frames.quat_to_euler(q), atol=1e-12)
        np.testing.assert_allclose(ss.q_ned_frd_to_enu_flu(q), frames.q_ned_frd_to_enu_flu(q),
                                   atol=1e-15)
