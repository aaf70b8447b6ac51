# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``gyro``: pure integration of the gyro from the initial attitude.

``gyro_integration`` selects the exact quaternion exp-map step ``q <- q (x) exp(omega dt / 2)``
(default: global, no Euler-rate singularity at |pitch| = 90 deg, no +-180 deg wrap in the state,
exact for a rate held constant over a sample) or forward-Euler integration of the Euler-rate
relation eq. (6) (the paper's form, first order in dt: it ignores the non-commutativity of the
rotations within a step, which matters while roll spins at 150 deg/s and pitch/yaw rates are
non-zero).
"""

from __future__ import annotations

import dataclasses

from auv_attitude.core.estimation.common import (Estimator, inline, no_initialise, no_reset,
                                                 propagate, S_E, S_Q)


@dataclasses.dataclass(frozen=True)
class GyroParams:
    """``gyro`` has no parameters of its own."""


@inline
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample (see :class:`~auv_attitude.core.estimation.common.Estimator`)."""
    x, y, z, w, roll, pitch, yaw = propagate(p, s, S_Q, S_E, ix, iy, iz, dt)
    return x, y, z, w, roll, pitch, yaw, 0.0


reset = no_reset
initialise = no_initialise

ESTIMATOR = Estimator(
    name='gyro', summary='the gyro integrated from the start attitude (eq. 6, or exact)',
    params=GyroParams, state=(), reset=reset, update=update, initialise=initialise,
    covariance='gyro_only')
