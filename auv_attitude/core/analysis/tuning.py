# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Least-squares design of the complementary-filter gains (paper sec. 5, after Min et al. 2011).

The gains (Kp, Ki) of eq. (7) are fitted by minimising the OUTPUT error of the filter, i.e.
the wrapped difference between the filtered roll/pitch and the true roll/pitch summed over
training runs and samples.  This is nonlinear in the gains, so it is solved with
``scipy.optimize.least_squares`` from the best point of a coarse log grid.  The tempting
linear "equation-error" regression (substituting the true angle into the recursion) is
degenerate for this problem (its left side is gyro error, its regressors accelerometer error)
and is deliberately not offered.

The search runs over ``(log Kp, log zeta)`` with ``Ki = (Kp / (2 zeta))^2``, so that the
damping constraint ``zeta >= zeta_min`` (default 0.5) is a simple bound.  ``omega_n = sqrt(Ki)``.
The result is validated on held-out runs drawn with a different seed.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Sequence

from auv_attitude.core import frames
from auv_attitude.core.estimation import estimators
import numpy as np
from scipy.optimize import least_squares

KP_BOUNDS = (1e-3, 20.0)  # rad/s, search range of Kp
ZETA_MAX = 10.0  # upper bound of the damping ratio in the search
KP_GRID = tuple(float(x) for x in np.logspace(-3.0, 1.0, 9))  # rad/s
ZETA_GRID = (0.5, 0.7, 1.0, 2.0, 4.0)


def gains_from_zeta(kp: float, zeta: float) -> float:
    """
    Return Ki for a proportional gain and a damping ratio.

    :param kp: Kp rad/s.
    :param zeta: damping ratio of s^2 + Kp s + Ki.
    :return: Ki rad^2/s^2 = (Kp / (2 zeta))^2.
    """
    return (kp / (2.0 * zeta)) ** 2


def output_error(kp: float, ki: float, f_frd: np.ndarray, omega_frd: np.ndarray,
                 t: np.ndarray, euler_true: np.ndarray, *,
                 base: estimators.EstimatorParams | None = None,
                 window: tuple[float, float] | None = None,
                 axes: Sequence[int] = (0, 1)) -> np.ndarray:
    """
    Return the output-error residuals of the complementary filter with gains (Kp, Ki).

    :param kp: Kp rad/s.
    :param ki: Ki rad^2/s^2.
    :param f_frd: (R, S, 3) measured specific force m/s^2, FRD.
    :param omega_frd: (R, S, 3) measured body rate rad/s, FRD.
    :param t: (S,) sample times s.
    :param euler_true: (R, S, 3) true roll, pitch, yaw rad.
    :param base: other estimator parameters (method is forced to 'complementary').
    :param window: optional (t0, t1) s, the samples that count.
    :param axes: Euler axes that count (0 roll, 1 pitch).
    :return: (n,) wrapped errors rad, scaled by 1/sqrt(n) so that their sum of squares is
        the mean squared error.
    """
    base = base if base is not None else estimators.EstimatorParams()
    p = dataclasses.replace(base, method='complementary', cf_kp=float(kp), cf_ki=float(ki))
    out = estimators.run(p, f_frd, omega_frd, t)
    err = frames.wrap_angle(out.euler[..., list(axes)] - euler_true[..., list(axes)])
    if window is not None:
        t = np.asarray(t, dtype=float)
        err = err[:, (t >= window[0]) & (t <= window[1])]
    err = err.ravel()
    return err / math.sqrt(err.size)


def rms_deg(kp: float, ki: float, f_frd: np.ndarray, omega_frd: np.ndarray, t: np.ndarray,
            euler_true: np.ndarray, *, base: estimators.EstimatorParams | None = None,
            window: tuple[float, float] | None = None) -> tuple[float, float]:
    """
    Return the roll and pitch RMS error of the complementary filter over all runs.

    :param kp: Kp rad/s.
    :param ki: Ki rad^2/s^2.
    :param f_frd: (R, S, 3) specific force m/s^2, FRD.
    :param omega_frd: (R, S, 3) body rate rad/s, FRD.
    :param t: (S,) s.
    :param euler_true: (R, S, 3) rad.
    :param base: other estimator parameters.
    :param window: optional (t0, t1) s.
    :return: (roll, pitch) RMS, deg.
    """
    out = []
    for axis in (0, 1):
        r = output_error(kp, ki, f_frd, omega_frd, t, euler_true, base=base, window=window,
                         axes=(axis,))
        out.append(math.degrees(math.sqrt(float(np.sum(r * r)))))
    return out[0], out[1]


def fit_complementary_gains(f_frd: np.ndarray, omega_frd: np.ndarray, t: np.ndarray,
                            euler_true: np.ndarray, *,
                            base: estimators.EstimatorParams | None = None,
                            window: tuple[float, float] | None = None,
                            zeta_min: float = 0.5,
                            kp_grid: Sequence[float] = KP_GRID,
                            zeta_grid: Sequence[float] = ZETA_GRID) -> dict[str, Any]:
    """
    Fit (Kp, Ki) by least squares on the filter output error.

    :param f_frd: (R, S, 3) training specific force m/s^2, FRD.
    :param omega_frd: (R, S, 3) training body rate rad/s, FRD.
    :param t: (S,) s.
    :param euler_true: (R, S, 3) true attitude rad.
    :param base: other estimator parameters (init, integration form, gravity).
    :param window: optional (t0, t1) s of the samples that count.
    :param zeta_min: lower bound of the damping ratio (>= 0).
    :param kp_grid: coarse grid of Kp, rad/s.
    :param zeta_grid: coarse grid of zeta (values below ``zeta_min`` are skipped).
    :return: dict with kp, ki, zeta, omega_n, rms_deg (mean-square root over roll and pitch),
        grid (list of (kp, zeta, rms_deg)), nfev, status.
    """
    zetas = [z for z in zeta_grid if z >= zeta_min] or [max(zeta_min, 1e-3)]

    def residual(x: np.ndarray) -> np.ndarray:
        kp, zeta = math.exp(x[0]), math.exp(x[1])
        return output_error(kp, gains_from_zeta(kp, zeta), f_frd, omega_frd, t, euler_true,
                            base=base, window=window)

    grid = []
    best = None
    for kp in kp_grid:
        for zeta in zetas:
            r = residual(np.log([kp, zeta]))
            cost = float(np.sum(r * r))
            grid.append((float(kp), float(zeta), math.degrees(math.sqrt(cost))))
            if best is None or cost < best[0]:
                best = (cost, kp, zeta)
    lo = np.log([KP_BOUNDS[0], max(zeta_min, 1e-3)])
    hi = np.log([KP_BOUNDS[1], ZETA_MAX])
    x0 = np.clip(np.log([best[1], best[2]]), lo + 1e-9, hi - 1e-9)
    sol = least_squares(residual, x0, bounds=(lo, hi), x_scale=1.0, diff_step=1e-3,
                        xtol=1e-6, ftol=1e-9)
    kp, zeta = math.exp(sol.x[0]), math.exp(sol.x[1])
    ki = gains_from_zeta(kp, zeta)
    return {'kp': kp, 'ki': ki, 'zeta': zeta, 'omega_n': math.sqrt(ki),
            'rms_deg': math.degrees(math.sqrt(2.0 * float(sol.cost))), 'grid': grid,
            'nfev': int(sol.nfev), 'status': int(sol.status)}


def design_complementary_gains(config: Any, runs_train: int, runs_val: int, seed: int,
                               rate_hz: float, *,
                               base: estimators.EstimatorParams | None = None,
                               window: tuple[float, float] | None = None,
                               zeta_min: float = 0.5) -> dict[str, Any]:
    """
    Design the complementary-filter gains on simulated launches and validate them.

    Training runs use ``seed``, validation runs ``seed + 1`` (independent sensor errors).

    :param config: a :class:`auv_attitude.core.simulation.dataset.LaunchConfig`.
    :param runs_train: number of training runs.
    :param runs_val: number of validation runs.
    :param seed: seed of the training data.
    :param rate_hz: IMU rate, Hz.
    :param base: other estimator parameters.
    :param window: optional (t0, t1) s of the samples that count.
    :param zeta_min: lower bound of the damping ratio.
    :return: the dict of :func:`fit_complementary_gains` plus train_rms_deg and
        val_rms_deg ((roll, pitch) deg), seed_train, seed_val, runs_train, runs_val, rate_hz.
    """
    from auv_attitude.core.simulation import dataset  # local: the simulator is only needed here

    train = dataset.make_launch_data(config, rate_hz=rate_hz, runs=runs_train, seed=seed)
    val = dataset.make_launch_data(config, rate_hz=rate_hz, runs=runs_val, seed=seed + 1)
    fit = fit_complementary_gains(train.f_meas, train.omega_meas, train.t, train.euler,
                                  base=base, window=window, zeta_min=zeta_min)
    fit['train_rms_deg'] = rms_deg(fit['kp'], fit['ki'], train.f_meas, train.omega_meas,
                                   train.t, train.euler, base=base, window=window)
    fit['val_rms_deg'] = rms_deg(fit['kp'], fit['ki'], val.f_meas, val.omega_meas, val.t,
                                 val.euler, base=base, window=window)
    fit.update(seed_train=int(seed), seed_val=int(seed) + 1, runs_train=int(runs_train),
               runs_val=int(runs_val), rate_hz=float(rate_hz))
    return fit
