# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The registered estimators, and the compiled dispatch from a method's code to its functions.

:data:`ESTIMATORS` is the one list of methods: every per-method list of the package reads it
(the ``method`` choices, the node's parameters and which may change at run time, the YAML
validation, ``imu/gyro_bias``, the covariance model, the Monte Carlo's methods, the launch
files' choices, the benchmarks, the docs' table, the tests).  A method's code is its position
here.  To add an estimator: write its module in :mod:`auv_attitude.core.estimation.methods`
(an :class:`~auv_attitude.core.estimation.common.Estimator` named ``ESTIMATOR``), import it and
append it below, and add its three calls to the dispatchers (their branches are in the same
order); its parameters go into ``config/attitude_estimator.yaml`` with their defaults.
"""

from __future__ import annotations

from auv_attitude.core.compiled import inline
from auv_attitude.core.estimation.common import Estimator
from auv_attitude.core.estimation.methods import accel, complementary, gyro, improved, weighted

ESTIMATORS: tuple[Estimator, ...] = (accel.ESTIMATOR, gyro.ESTIMATOR, complementary.ESTIMATOR,
                                     weighted.ESTIMATOR, improved.ESTIMATOR)
METHODS = tuple(e.name for e in ESTIMATORS)
BY_NAME = {e.name: e for e in ESTIMATORS}
CODE = {e.name: i for i, e in enumerate(ESTIMATORS)}


def get(method: str) -> Estimator:
    """
    Return the declaration of a method.

    :param method: a name of :data:`METHODS`.
    :raises ValueError: naming the methods there are.
    """
    try:
        return BY_NAME[method]
    except KeyError:
        raise ValueError(f'unknown method {method!r}: {", ".join(METHODS)}') from None


# The dispatch: one branch per method, in the order of ESTIMATORS (test_registry checks it).

@inline
def reset(m, p, s):
    """Call the ``reset`` of method code ``m``."""
    if m == 0:
        accel.reset(p, s)
    elif m == 1:
        gyro.reset(p, s)
    elif m == 2:
        complementary.reset(p, s)
    elif m == 3:
        weighted.reset(p, s)
    else:
        improved.reset(p, s)


@inline
def initialise(m, p, s, ready, dt):
    """Call the ``initialise`` of method code ``m``."""
    if m == 0:
        accel.initialise(p, s, ready, dt)
    elif m == 1:
        gyro.initialise(p, s, ready, dt)
    elif m == 2:
        complementary.initialise(p, s, ready, dt)
    elif m == 3:
        weighted.initialise(p, s, ready, dt)
    else:
        improved.initialise(p, s, ready, dt)


@inline
def update(m, p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Call the ``update`` of method code ``m``; return its (q, roll, pitch, yaw, w_accel)."""
    if m == 0:
        return accel.update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt,
                            norm_error, rate, t_roll, t_pitch, rest)
    if m == 1:
        return gyro.update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt,
                           norm_error, rate, t_roll, t_pitch, rest)
    if m == 2:
        return complementary.update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt,
                                    norm_error, rate, t_roll, t_pitch, rest)
    if m == 3:
        return weighted.update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt,
                               norm_error, rate, t_roll, t_pitch, rest)
    return improved.update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt,
                           norm_error, rate, t_roll, t_pitch, rest)
