# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Attitude error statistics, shared by the Monte Carlo, the evaluator node and the replay.

Errors are wrapped differences of the paper's Euler angles (roll phi, pitch theta).  The RMS
of a set of runs is the square root of the mean, over all runs and all samples, of the squared
wrapped error, in degrees; the same statistic restricted to the samples of a phase gives the
per-phase figures, and the per-run RMS gives the spread across runs.  The tilt error is the
angle between the true and the estimated direction of gravity seen from the body, free of
Euler wrapping and blind to yaw.
"""

from __future__ import annotations

from auv_attitude.core import frames
import numpy as np

#: Phases of the launch (s since IMU power-on), as the paper describes Fig. 8.
PHASES = {'transient': (0.0, 4.0), 'blending': (4.0, 6.0), 'steady': (6.0, np.inf)}
AXES = ('roll', 'pitch')
#: The columns of an Euler error array (roll, pitch, yaw): what :func:`rms_table` may summarise.
EULER_AXES = ('roll', 'pitch', 'yaw')


def euler_error_deg(euler_est: np.ndarray, euler_true: np.ndarray) -> np.ndarray:
    """
    Return wrapped Euler errors in degrees.

    :param euler_est: (..., 3) roll, pitch, yaw, rad.
    :param euler_true: (..., 3) roll, pitch, yaw, rad.
    :return: (..., 3) estimate minus truth, wrapped to [-180, 180) deg.
    """
    return np.degrees(frames.wrap_angle(np.asarray(euler_est) - np.asarray(euler_true)))


def tilt_error_deg(q_est: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """
    Return the angle between the estimated and the true vertical, expressed in the body.

    :param q_est: (..., 4) xyzw body-to-world.
    :param q_true: (..., 4) xyzw body-to-world (same convention as q_est).
    :return: (...,) deg.
    """
    z = np.array([0.0, 0.0, 1.0])
    a = frames.quat_rotate_inverse(q_est, z)
    b = frames.quat_rotate_inverse(q_true, z)
    cos = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def rotation_error_deg(q_est: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """
    Return the angle of the whole rotation from the true to the estimated attitude.

    Roll, pitch and yaw errors together, as trajectory tools report it (the angle of
    ``q_est * q_true^-1``).

    :param q_est: (..., 4) xyzw body-to-world.
    :param q_true: (..., 4) xyzw body-to-world (same convention as q_est).
    :return: (...,) deg in [0, 180].
    """
    d = frames.quat_multiply(q_est, frames.quat_conjugate(q_true))
    w = np.abs(d[..., 3]) / np.linalg.norm(d, axis=-1)
    return np.degrees(2.0 * np.arccos(np.clip(w, 0.0, 1.0)))


def rms(x: np.ndarray, axis=None) -> np.ndarray:
    """
    Return the root mean square, ignoring NaN (samples with no estimate).

    :param x: any shape.
    :param axis: axis or axes to reduce (None: all).
    :return: the RMS.
    """
    return np.sqrt(np.nanmean(np.square(x), axis=axis))


def error_stats(t: np.ndarray, e: np.ndarray) -> dict:
    """
    Summarise one wrapped error of R runs: overall, per phase, spread across runs.

    :param t: (S,) s since IMU power-on.
    :param e: (R, S) wrapped error, deg (NaN: no estimate).
    :return: {rms (all runs and samples), phases ({name: rms}), run_rms_mean, run_rms_std,
        run_rms_p95, max_abs}.
    """
    t = np.asarray(t)
    e = np.asarray(e)
    per_run = rms(e, axis=1)
    phases = {}
    for name, (lo, hi) in PHASES.items():
        sel = (t >= lo) & (t < hi)
        phases[name] = float(rms(e[:, sel])) if sel.any() else float('nan')
    return {
        'rms': float(rms(e)),
        'phases': phases,
        'run_rms_mean': float(np.nanmean(per_run)),
        'run_rms_std': float(np.nanstd(per_run)),
        'run_rms_p95': float(np.nanpercentile(per_run, 95)),
        'max_abs': float(np.nanmax(np.abs(e))),
    }


def rms_table(t: np.ndarray, err_deg: np.ndarray, *, axes: tuple = AXES) -> dict:
    """
    Summarise roll and pitch (or other) errors of R runs with :func:`error_stats`.

    :param t: (S,) s since IMU power-on.
    :param err_deg: (R, S, 2 or 3) wrapped errors, deg (roll, pitch[, yaw]).
    :param axes: the columns summarised, names of :data:`EULER_AXES` (default roll, pitch).
    :return: {'roll': {...}, 'pitch': {...}} (one entry per axis) each with rms (all runs and
        samples), phases ({name: rms}), run_rms_mean, run_rms_std, run_rms_p95,
        max_abs.
    """
    err = np.asarray(err_deg)
    return {axis: error_stats(t, err[..., EULER_AXES.index(axis)]) for axis in axes}
