# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``accel``: roll and pitch from the accelerometer alone, eq. (5) with atan2.

``phi = atan2(-f_y, -f_z)``, ``theta = atan2(f_x, sqrt(f_y^2 + f_z^2))``, so that |roll| >
90 deg keeps its quadrant.  Yaw is not observable from gravity; it is propagated with the gyro
(``gyro_integration``) so that the published quaternion is complete.  A sample without a usable
specific force keeps the gyro prediction.
"""

from __future__ import annotations

import dataclasses

from auv_attitude.core.estimation.common import (Estimator, inline, no_initialise, no_reset,
                                                 propagate, S_E, S_Q, tilt_output)


@dataclasses.dataclass(frozen=True)
class AccelParams:
    """``accel`` has no parameters of its own."""


@inline
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample (see :class:`~auv_attitude.core.estimation.common.Estimator`)."""
    x, y, z, w, roll, pitch, yaw = propagate(p, s, S_Q, S_E, ix, iy, iz, dt)
    w_accel = 1.0 if ok_f else 0.0
    if ok_f:
        roll, pitch = t_roll, t_pitch
    x, y, z, w, roll, pitch, yaw = tilt_output(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw, w_accel


reset = no_reset
initialise = no_initialise

ESTIMATOR = Estimator(
    name='accel', summary='the accelerometer tilt of eq. (5), yaw from the gyro',
    params=AccelParams, state=(), reset=reset, update=update, initialise=initialise)
