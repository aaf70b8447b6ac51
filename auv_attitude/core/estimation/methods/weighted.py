# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``weighted``: the paper's weighting fusion, eq. (8).

``theta = W_gyro theta_gyro + W_accel theta_acc`` with ``W_accel = sigmoid(norm test) *
linear(rate test)`` and ``W_gyro = 1 - W_accel``: the sigmoid of the specific-force norm error
|norm(f) - g| / g (half at ``weighted_norm_threshold``, the paper's 0.3 %) times a linear weight
of the rate that reaches 0 at ``weighted_rate_threshold`` (the paper's 0.1 rad/s).  By default
(``weighted_gyro: fused``) the gyro branch is propagated each sample from the previous FUSED
estimate (not integrated on its own from t = 0), so it cannot drift away while the
accelerometer is trusted and then jump back when the weights change; the blend is done on
wrapped differences.  ``weighted_gyro: independent`` reads eq. (8) literally: the gyro attitude
is integrated on its own from the start and never sees the accelerometer; only the output is
blended.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core.estimation.common import (
    Estimator, inline, param_index, propagate, S_E, S_Q, SIG_CLIP, state_index, tilt_output)
from auv_attitude.core.frames import clip, wrap
from auv_attitude.core.params import param

WEIGHTED_GYRO = ('fused', 'independent')
_PAPER = 'paper sec. 6'


@dataclasses.dataclass(frozen=True)
class WeightedParams:
    """The weighting functions of the paper's section 6."""

    weighted_norm_threshold: float = param(
        0.003, unit='', low=0.0, high=1.0, source=_PAPER + ' (0.3 %)',
        description='weighted: |norm(f) - g| / g at which the sigmoid accel weight is 1/2')
    weighted_norm_width: float = param(
        0.0005, unit='', low=1e-6, high=1.0, source='design; the paper gives no width',
        description='weighted: sigmoid width (1/slope) in units of |norm(f) - g| / g')
    weighted_norm_tau: float = param(
        0.0, unit='s', low=0.0, high=10.0, source=_PAPER + ' (no filter)',
        description='weighted: low-pass time constant of the norm error (0 = raw)')
    weighted_rate_threshold: float = param(
        0.1, unit='rad/s', low=1e-6, high=100.0, source=_PAPER,
        description='weighted: norm(omega) at which the linear rate weight reaches 0')
    weighted_gyro: str = param(
        'fused', unit='', choices=WEIGHTED_GYRO, source='design; independent = paper eq. 8',
        description='weighted: gyro branch propagated from the fused estimate (fused) or '
                    'integrated on its own from the start, as eq. 8 reads (independent)')


#: Own state: norm_lp the low-passed norm error (weighted_norm_tau); q_gyro (xyzw) and
#: euler_gyro (rad) the gyro-only attitude of ``weighted_gyro: independent``.
STATE = (('norm_lp', 1), ('q_gyro', 4), ('euler_gyro', 3))
_P = param_index(WeightedParams)
_P_NORM, _P_WIDTH = _P['weighted_norm_threshold'], _P['weighted_norm_width']
_P_TAU, _P_RATE, _P_GYRO = (_P['weighted_norm_tau'], _P['weighted_rate_threshold'],
                            _P['weighted_gyro'])
_S = state_index(STATE)
_S_NLP, _S_QG, _S_EG = _S['norm_lp'], _S['q_gyro'], _S['euler_gyro']


@inline
def sigmoid_weight(x, threshold, width):
    """Return the decreasing sigmoid 1 / (1 + exp((x - threshold) / width))."""
    return 1.0 / (1.0 + math.exp(clip((x - threshold) / width, -SIG_CLIP, SIG_CLIP)))


@inline
def rate_weight(rate, threshold):
    """Return the linear rate weight clip(1 - rate / threshold, 0, 1)."""
    return clip(1.0 - rate / threshold, 0.0, 1.0)


@inline
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample (see :class:`~auv_attitude.core.estimation.common.Estimator`)."""
    tau = p[_P_TAU]
    norm_lp = s[_S_NLP]
    if tau > 0.0:
        alpha = dt / (tau + dt)
        if ok_f:
            norm_lp = norm_lp + alpha * (norm_error - norm_lp)
        e_gate = norm_lp
    else:
        e_gate = norm_error
    w_accel = 0.0
    if ok_f:
        w_accel = sigmoid_weight(e_gate, p[_P_NORM], p[_P_WIDTH]) * rate_weight(rate,
                                                                                p[_P_RATE])
    if int(p[_P_GYRO]) == 1:
        x, y, z, w, roll, pitch, yaw = propagate(p, s, _S_QG, _S_EG, ix, iy, iz, dt)
        s[_S_QG], s[_S_QG + 1], s[_S_QG + 2], s[_S_QG + 3] = x, y, z, w
        s[_S_EG], s[_S_EG + 1], s[_S_EG + 2] = roll, pitch, yaw
    else:
        x, y, z, w, roll, pitch, yaw = propagate(p, s, S_Q, S_E, ix, iy, iz, dt)
    roll = roll + w_accel * wrap(t_roll - roll)
    pitch = pitch + w_accel * wrap(t_pitch - pitch)
    s[_S_NLP] = norm_lp
    x, y, z, w, roll, pitch, yaw = tilt_output(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw, w_accel


@inline
def reset(p, s):
    """Start the gyro-only attitude at the start attitude."""
    for i in range(4):
        s[_S_QG + i] = s[S_Q + i]
    for i in range(3):
        s[_S_EG + i] = s[S_E + i]


@inline
def initialise(p, s, ready, dt):
    """Hold the gyro-only attitude and the norm low-pass at the start until the estimate."""
    reset(p, s)
    s[_S_NLP] = 0.0


def _covariance(params) -> str:
    return 'output_blend' if params.weighted_gyro == 'independent' else 'fused'


ESTIMATOR = Estimator(
    name='weighted',
    summary="the paper's weighting functions of the norm and rate tests, eq. (8)",
    params=WeightedParams, state=STATE, reset=reset, update=update, initialise=initialise,
    covariance=_covariance)
