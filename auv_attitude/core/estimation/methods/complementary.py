# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``complementary``: the 2nd-order complementary filter of eq. (7) on roll and pitch.

Discretised as ``e = wrap(theta_acc - theta_hat)``, ``x_I += Ki e dt``,
``theta_hat += dt (theta_dot_gyro + Kp e + x_I)``.  Gains from
:mod:`auv_attitude.core.analysis.tuning` (least squares on the filter output error).
"""

from __future__ import annotations

import dataclasses

from auv_attitude.core.estimation.common import (Estimator, inline, no_reset, param_index,
                                                 propagate, S_E, S_Q, state_index, tilt_output)
from auv_attitude.core.frames import wrap
from auv_attitude.core.params import param

_LS = 'least-squares fit, auv_attitude.core.analysis.tuning (see config/attitude_estimator.yaml)'


@dataclasses.dataclass(frozen=True)
class ComplementaryParams:
    """The gains of eq. (7)."""

    cf_kp: float = param(
        0.009760173238033992, unit='rad/s', low=0.0, high=100.0, source=_LS,
        description='complementary filter proportional gain Kp of eq. 7')
    cf_ki: float = param(
        2.861771520162061e-07, unit='rad^2/s^2', low=0.0, high=1000.0, source=_LS,
        description='complementary filter integral gain Ki of eq. 7')


#: Own state: x_i, the integrators of roll and pitch (rad/s).
STATE = (('x_i', 2),)
_P = param_index(ComplementaryParams)
_P_KP, _P_KI = _P['cf_kp'], _P['cf_ki']
_S_XI = state_index(STATE)['x_i']


@inline
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample (see :class:`~auv_attitude.core.estimation.common.Estimator`)."""
    x, y, z, w, roll, pitch, yaw = propagate(p, s, S_Q, S_E, ix, iy, iz, dt)
    er = wrap(t_roll - s[S_E]) if ok_f else 0.0
    ep = wrap(t_pitch - s[S_E + 1]) if ok_f else 0.0
    s[_S_XI] += p[_P_KI] * er * dt
    s[_S_XI + 1] += p[_P_KI] * ep * dt
    roll = roll + dt * (p[_P_KP] * er + s[_S_XI])
    pitch = pitch + dt * (p[_P_KP] * ep + s[_S_XI + 1])
    w_accel = min(p[_P_KP] * dt, 1.0) if ok_f else 0.0
    x, y, z, w, roll, pitch, yaw = tilt_output(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw, w_accel


@inline
def initialise(p, s, ready, dt):
    """Keep the integrators at zero until the first estimate."""
    s[_S_XI] = s[_S_XI + 1] = 0.0


reset = no_reset

ESTIMATOR = Estimator(
    name='complementary', summary='the 2nd-order complementary filter of eq. (7)',
    params=ComplementaryParams, state=STATE, reset=no_reset, update=update,
    initialise=initialise)
