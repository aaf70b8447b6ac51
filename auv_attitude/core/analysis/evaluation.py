# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Score an attitude estimate stream against the ground truth, aligned on the stamps.

Shared by the ``attitude_evaluator`` node, the offline replay and the pipeline runner, so the
three give the same numbers.  Estimates and truth arrive as ROS quaternions (body FLU in the
world ENU, xyzw) with integer nanosecond stamps; they are matched on the stamp (the
measurement time, never the arrival time), converted to the paper's convention (NED/FRD, Euler
ZYX roll phi, pitch theta) and scored with :mod:`auv_attitude.core.analysis.metrics`, the metric
code of
the Monte Carlo: wrapped Euler errors, the tilt error, the RMS overall and per phase.  The
heading error is BROAD's (:func:`auv_attitude.core.analysis.broad_metrics.errors_deg`:
``2·atan(|d_z / d_w|)`` of ``d = q_est ⊗ q_true⁻¹`` in the world frame, the rotation about the
vertical that the error holds), the one ``auv-attitude realdata`` scores: unlike the Euler yaw
error it is defined at any pitch (the Euler yaw is not near +-90 deg) and it is 0 for an error
that only tilts.  Without a magnetometer the heading is the gyro's integral
(unobservable); with one (``use_mag``) it is what the magnetometer makes observable.

Every sample is accounted for.  Of the ``received`` estimate messages each is exactly one of:
``matched`` (scored), ``unmatched`` (no truth at its stamp), ``no_estimate`` (the estimator
said it had none yet), ``invalid`` (non-finite or zero quaternion) or a repeated stamp
(``estimate_duplicates``, the first one counts).  ``late`` messages arrived after the report
was written and are not scored.  When the number of messages the source published is known,
``lost_truth`` and ``lost_estimates`` say how many never arrived.
"""

from __future__ import annotations

import dataclasses
import warnings

from auv_attitude.core import frames
from auv_attitude.core.analysis import broad_metrics, metrics
import numpy as np

#: Count names whose non-zero value means the run did not score every sample.
PROBLEM_COUNTS = ('unmatched', 'invalid', 'duplicates', 'late', 'truth_invalid', 'truth_late',
                  'lost_truth', 'lost_estimates', 'truth_without_estimate')


def uncovered_spans(truth_t_ns: np.ndarray, est_t_ns: np.ndarray, *,
                    tolerance_ns: int) -> tuple[np.ndarray, list]:
    """
    Find the truth samples no estimate message covers, and group them into gaps.

    :param truth_t_ns: (M,) sorted unique truth stamps, ns.
    :param est_t_ns: (N,) sorted estimate stamps, ns (any message, with or without estimate).
    :param tolerance_ns: an estimate within this distance covers a truth stamp.
    :return: ((M,) bool uncovered, [(first_ns, last_ns)] runs of consecutive uncovered truth
        samples).
    """
    truth = np.asarray(truth_t_ns, dtype=np.int64)
    est = np.asarray(est_t_ns, dtype=np.int64)
    if est.size == 0:
        uncovered = np.ones(truth.size, dtype=bool)
    else:
        i = np.clip(np.searchsorted(est, truth), 1, est.size) - 1
        j = np.clip(i + 1, 0, est.size - 1)
        near = np.minimum(np.abs(truth - est[i]), np.abs(est[j] - truth))
        uncovered = near > int(tolerance_ns)
    spans = []
    k = 0
    while k < truth.size:
        if uncovered[k]:
            start = k
            while k + 1 < truth.size and uncovered[k + 1]:
                k += 1
            spans.append((int(truth[start]), int(truth[k])))
        k += 1
    return uncovered, spans


def quat_valid(q: np.ndarray) -> np.ndarray:
    """
    Tell which quaternions can be used: finite and of non-zero norm.

    :param q: (..., 4) xyzw.
    :return: (...,) bool.
    """
    q = np.asarray(q, dtype=float)
    finite = np.all(np.isfinite(q), axis=-1)
    with np.errstate(invalid='ignore', over='ignore'):
        norm = np.linalg.norm(np.where(np.isfinite(q), q, 0.0), axis=-1)
    return finite & (norm > 1e-9)


def match_truth(est_t_ns, truth_t_ns, truth_q, *,
                tolerance_ns: int) -> tuple[np.ndarray, np.ndarray]:
    """
    Find the true attitude at each estimate stamp.

    A stamp equal to a truth stamp takes that truth sample.  Otherwise, when
    ``tolerance_ns > 0`` and the two truth samples bracketing the stamp are both within
    ``tolerance_ns`` of it, the truth is interpolated between them (slerp).  Anything else is
    unmatched (NaN).

    :param est_t_ns: (N,) integer estimate stamps, ns.
    :param truth_t_ns: (M,) integer truth stamps, ns, strictly increasing (sort and remove
        repeated stamps first, see :func:`sort_truth`).
    :param truth_q: (M, 4) xyzw true attitudes (any one convention, unit norm).
    :param tolerance_ns: largest distance, ns, of each bracketing truth sample for
        interpolation; 0 = exact stamps only.
    :return: (q (N, 4) xyzw truth at each estimate stamp, NaN where unmatched;
        matched (N,) bool).
    :raises ValueError: when the truth stamps are not strictly increasing.
    """
    est = np.asarray(est_t_ns, dtype=np.int64).reshape(-1)
    tt = np.asarray(truth_t_ns, dtype=np.int64).reshape(-1)
    tq = np.asarray(truth_q, dtype=float).reshape(-1, 4)
    if tq.shape[0] != tt.size:
        raise ValueError(f'truth_q has {tq.shape[0]} rows for {tt.size} stamps')
    if tolerance_ns < 0:
        raise ValueError(f'tolerance_ns must be >= 0, got {tolerance_ns}')
    out = np.full((est.size, 4), np.nan)
    matched = np.zeros(est.size, dtype=bool)
    if tt.size == 0 or est.size == 0:
        return out, matched
    if np.any(np.diff(tt) <= 0):
        raise ValueError('truth_t_ns must be strictly increasing (sort and deduplicate first)')
    i = np.searchsorted(tt, est, side='left')  # tt[i - 1] < est <= tt[i]
    hi = np.minimum(i, tt.size - 1)
    exact = (i < tt.size) & (tt[hi] == est)
    out[exact] = tq[hi[exact]]
    matched |= exact
    if tolerance_ns > 0:
        lo = np.maximum(i - 1, 0)
        near = (~exact & (i > 0) & (i < tt.size) & (est - tt[lo] <= tolerance_ns)
                & (tt[hi] - est <= tolerance_ns))
        if np.any(near):
            lo, hi = lo[near], hi[near]
            s = (est[near] - tt[lo]) / (tt[hi] - tt[lo]).astype(float)
            out[near] = frames.quat_slerp(tq[lo], tq[hi], s)
            matched |= near
    return out, matched


def sort_truth(truth_t_ns, truth_q) -> tuple[np.ndarray, np.ndarray, int, int]:
    """
    Sort truth samples by stamp, keep the first of repeated stamps, drop unusable attitudes.

    :param truth_t_ns: (M,) integer stamps, ns, in arrival order.
    :param truth_q: (M, 4) xyzw attitudes.
    :return: (t_ns (K,) strictly increasing, q (K, 4), duplicates (repeated stamps removed),
        invalid (non-finite or zero quaternions removed)).
    """
    t = np.asarray(truth_t_ns, dtype=np.int64).reshape(-1)
    q = np.asarray(truth_q, dtype=float).reshape(-1, 4)
    order = np.argsort(t, kind='stable')
    t, q = t[order], q[order]
    first = np.ones(t.size, dtype=bool)
    first[1:] = t[1:] != t[:-1]
    duplicates = int(t.size - np.count_nonzero(first))
    t, q = t[first], q[first]
    ok = quat_valid(q)
    return t[ok], q[ok], duplicates, int(t.size - np.count_nonzero(ok))


def attitude_errors(q_est_enu_flu, q_true_enu_flu) -> tuple[np.ndarray, np.ndarray,
                                                            np.ndarray, np.ndarray]:
    """
    Return the paper's Euler angles of estimate and truth, their wrapped errors and the tilt.

    :param q_est_enu_flu: (..., 4) xyzw estimated attitude, body FLU in world ENU (ROS).
    :param q_true_enu_flu: (..., 4) xyzw true attitude, body FLU in world ENU (ROS).
    :return: (euler_est_deg (..., 3), euler_true_deg (..., 3): roll phi, pitch theta, yaw psi
        deg, NED/FRD ZYX; err_deg (..., 3) estimate minus truth wrapped to [-180, 180) deg;
        tilt_deg (...,) angle between the estimated and the true vertical, deg).
    """
    q_est = frames.q_enu_flu_to_ned_frd(q_est_enu_flu)
    q_true = frames.q_enu_flu_to_ned_frd(q_true_enu_flu)
    e_est = frames.quat_to_euler(q_est)
    e_true = frames.quat_to_euler(q_true)
    return (np.degrees(e_est), np.degrees(e_true), metrics.euler_error_deg(e_est, e_true),
            metrics.tilt_error_deg(q_est, q_true))


def _nan_axis() -> dict:
    return {'rms': float('nan'), 'phases': {name: float('nan') for name in metrics.PHASES},
            'run_rms_mean': float('nan'), 'run_rms_std': float('nan'),
            'run_rms_p95': float('nan'), 'max_abs': float('nan')}


def _angle_summary(t: np.ndarray, x: np.ndarray) -> dict:
    """Return {'rms', 'phases', 'max_abs'} of one angle error series (NaN where empty)."""
    phases = {}
    for name, (lo, hi) in metrics.PHASES.items():
        sel = (t >= lo) & (t < hi)
        phases[name] = float(metrics.rms(x[sel])) if sel.any() else float('nan')
    if not x.size:
        return {'rms': float('nan'), 'phases': phases, 'max_abs': float('nan')}
    return {'rms': float(metrics.rms(x)), 'phases': phases,
            'max_abs': float(np.nanmax(np.abs(x)))}


def score_table(t: np.ndarray, err_deg: np.ndarray, tilt_deg: np.ndarray,
                rotation_deg: np.ndarray | None = None,
                heading_deg: np.ndarray | None = None) -> dict:
    """
    Summarise one stream's errors with the Monte Carlo's metric (one run).

    :param t: (M,) s since the time origin.
    :param err_deg: (M, 3) wrapped roll, pitch, yaw errors, deg.
    :param tilt_deg: (M,) tilt errors, deg.
    :param rotation_deg: (M,) whole-rotation errors, deg (:func:`metrics.rotation_error_deg`);
        None leaves 'rotation' out.
    :param heading_deg: (M,) BROAD heading errors, deg, in [0, 180]
        (:func:`auv_attitude.core.analysis.broad_metrics.errors_deg`); None leaves 'heading' out.
    :return: {'roll': ..., 'pitch': ...} as :func:`metrics.rms_table` (R = 1), plus 'tilt',
        'yaw' (the wrapped Euler yaw error), 'heading' and 'rotation' (both unobservable
        without a magnetometer: reported, not scored by the paper), each {'rms', 'phases',
        'max_abs'}; NaN where there are no samples.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    err = np.asarray(err_deg, dtype=float).reshape(-1, 3)
    tilt = np.asarray(tilt_deg, dtype=float).reshape(-1)
    with warnings.catch_warnings():  # an empty phase gives an empty-slice warning
        warnings.simplefilter('ignore', RuntimeWarning)
        if t.size == 0:
            table = {axis: _nan_axis() for axis in metrics.AXES}
        else:
            table = metrics.rms_table(t, err[None, :, :2])
        table['tilt'] = _angle_summary(t, tilt)
        table['yaw'] = _angle_summary(t, err[:, 2])
        if heading_deg is not None:
            table['heading'] = _angle_summary(
                t, np.asarray(heading_deg, dtype=float).reshape(-1))
        if rotation_deg is not None:
            table['rotation'] = _angle_summary(
                t, np.asarray(rotation_deg, dtype=float).reshape(-1))
    return table


def problems(counts: dict) -> list[str]:
    """
    Describe what kept a run from scoring every sample.

    :param counts: the counts of an :class:`Evaluation`.
    :return: one short phrase per non-zero problem count (empty when the run is complete),
        e.g. ``['3 lost_truth', '1 unmatched']``; ``'no matched sample'`` when nothing scored.
    """
    out = [f'{counts[k]} {k}' for k in PROBLEM_COUNTS if counts.get(k)]
    if not counts.get('matched'):
        out.append('no matched sample')
    return out


@dataclasses.dataclass
class Evaluation:
    """
    One estimate stream scored against the truth.

    ``t`` (M,) s since the time origin of the matched samples, in stamp order;
    ``euler_est_deg`` and ``euler_true_deg`` (M, 3) roll phi, pitch theta, yaw psi, deg, the
    paper's NED/FRD ZYX convention; ``err_deg`` (M, 3) estimate minus truth wrapped to
    [-180, 180) deg; ``tilt_deg`` (M,) deg; ``heading_deg`` (M,) BROAD's heading error, deg, in
    [0, 180]; ``rotation_deg`` (M,) the angle of the whole error rotation, deg; ``table``
    from :func:`score_table`; ``counts``: received, matched, unmatched, no_estimate, invalid,
    duplicates (estimate_duplicates + truth_duplicates), late, truth_received, truth_invalid,
    truth_late, truth_expected (None if unknown), lost_truth and lost_estimates (None when
    the expected number is unknown);
    ``origin_ns`` the time origin, ns.
    """

    name: str
    t: np.ndarray
    euler_est_deg: np.ndarray
    euler_true_deg: np.ndarray
    err_deg: np.ndarray
    tilt_deg: np.ndarray
    table: dict
    counts: dict
    origin_ns: int = 0
    gaps: list = dataclasses.field(default_factory=list)
    rotation_deg: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    heading_deg: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))

    @property
    def problems(self) -> list[str]:
        """Return the phrases of :func:`problems` for this stream's counts."""
        return problems(self.counts)


def evaluate(name: str, est_t_ns, q_est_enu_flu, est_valid, truth_t_ns, truth_q_enu_flu, *,
             tolerance_ns: int, origin_ns: int | None = None, expected: int | None = None,
             late: int = 0, truth_late: int = 0,
             expected_estimates: bool = True) -> Evaluation:
    """
    Score one estimate stream against the truth.

    :param name: name of the estimate stream (e.g. 'weighted').
    :param est_t_ns: (N,) integer estimate stamps, ns, in arrival order.
    :param q_est_enu_flu: (N, 4) xyzw estimates, body FLU in world ENU (ROS).
    :param est_valid: (N,) bool, False where the message said it had no estimate (Imu
        ``orientation_covariance[0] == -1``).
    :param truth_t_ns: (M,) integer truth stamps, ns, in arrival order.
    :param truth_q_enu_flu: (M, 4) xyzw true attitudes, body FLU in world ENU.
    :param tolerance_ns: see :func:`match_truth`; 0 = exact stamps only.
    :param origin_ns: time origin of ``t`` and of the phases, ns; default the first truth
        stamp (else the first estimate stamp).
    :param expected: number of messages the source published on the truth topic and on this
        estimate topic (e.g. from the simulator's end marker), or None if unknown.
    :param late: estimate messages that arrived after the report (not scored).
    :param truth_late: truth messages that arrived after the report (not scored).
    :param expected_estimates: False when this stream need not carry ``expected`` messages
        (a pose topic published only while valid): lost_estimates is then None.
    :return: the :class:`Evaluation`.
    """
    est_t = np.asarray(est_t_ns, dtype=np.int64).reshape(-1)
    q_est = np.asarray(q_est_enu_flu, dtype=float).reshape(-1, 4)
    valid = np.asarray(est_valid, dtype=bool).reshape(-1)
    if not est_t.size == q_est.shape[0] == valid.size:
        raise ValueError(f'{name}: {est_t.size} stamps, {q_est.shape[0]} quaternions, '
                         f'{valid.size} valid flags')
    truth_raw = np.asarray(truth_t_ns, dtype=np.int64).reshape(-1)
    t_truth, q_truth, truth_dups, truth_invalid = sort_truth(truth_raw, truth_q_enu_flu)

    order = np.argsort(est_t, kind='stable')
    est_t, q_est, valid = est_t[order], q_est[order], valid[order]
    first = np.ones(est_t.size, dtype=bool)
    first[1:] = est_t[1:] != est_t[:-1]
    est_dups = int(est_t.size - np.count_nonzero(first))
    est_t, q_est, valid = est_t[first], q_est[first], valid[first]
    good = quat_valid(q_est)
    usable = valid & good
    q_true, matched = match_truth(est_t[usable], t_truth, q_truth, tolerance_ns=int(tolerance_ns))

    if origin_ns is None:
        origin_ns = int(t_truth[0]) if t_truth.size else (int(est_t[0]) if est_t.size else 0)
    t_m = est_t[usable][matched]
    t = (t_m - int(origin_ns)) / 1e9
    if t_m.size:
        euler_est, euler_true, err, tilt = attitude_errors(q_est[usable][matched],
                                                           q_true[matched])
        rotation = metrics.rotation_error_deg(q_est[usable][matched], q_true[matched])
        heading = broad_metrics.errors_deg(q_est[usable][matched], q_true[matched])[1]
    else:
        euler_est = euler_true = err = np.zeros((0, 3))
        tilt = rotation = heading = np.zeros(0)

    uncovered, spans = uncovered_spans(t_truth, est_t, tolerance_ns=int(tolerance_ns))
    unique_truth = t_truth.size + truth_invalid
    unique_est = est_t.size
    counts = {
        'received': int(est_t.size + est_dups),
        'matched': int(t_m.size),
        'unmatched': int(np.count_nonzero(usable) - t_m.size),
        'no_estimate': int(np.count_nonzero(~valid)),
        'invalid': int(np.count_nonzero(valid & ~good)),
        'duplicates': int(est_dups + truth_dups),
        'estimate_duplicates': est_dups,
        'truth_duplicates': truth_dups,
        'late': int(late),
        'truth_received': int(truth_raw.size),
        'truth_invalid': truth_invalid,
        'truth_late': int(truth_late),
        'truth_expected': None if expected is None else int(expected),
        'lost_truth': (None if expected is None
                       else max(0, int(expected) - unique_truth - int(truth_late))),
        'lost_estimates': (None if expected is None or not expected_estimates
                           else max(0, int(expected) - unique_est - int(late))),
        'truth_without_estimate': (int(np.count_nonzero(uncovered)) if expected_estimates
                                   else None),
    }
    gaps = [((a - int(origin_ns)) / 1e9, (b - int(origin_ns)) / 1e9) for a, b in spans]
    return Evaluation(name=name, t=t, euler_est_deg=euler_est, euler_true_deg=euler_true,
                      err_deg=err, tilt_deg=tilt,
                      table=score_table(t, err, tilt, rotation, heading),
                      counts=counts, origin_ns=int(origin_ns),
                      gaps=gaps if expected_estimates else [], rotation_deg=rotation,
                      heading_deg=heading)


class RunningRms:
    """Running RMS of roll, pitch, tilt (and heading) errors, updated sample by sample."""

    def __init__(self) -> None:
        self.count = 0
        self._sum_sq = np.zeros(3)
        self.heading_count = 0
        self._heading_sum_sq = 0.0

    def add(self, err_roll_deg, err_pitch_deg, tilt_deg, heading_deg=None) -> None:
        """
        Add samples; a sample with any non-finite value is ignored.

        :param err_roll_deg: scalar or (K,) wrapped roll errors, deg.
        :param err_pitch_deg: scalar or (K,) wrapped pitch errors, deg.
        :param tilt_deg: scalar or (K,) tilt errors, deg.
        :param heading_deg: scalar or (K,) BROAD heading errors, deg (None: not counted);
            a non-finite one is ignored on its own.
        """
        if heading_deg is not None:
            h = np.atleast_1d(np.asarray(heading_deg, dtype=float)).reshape(-1)
            h = h[np.isfinite(h)]
            self._heading_sum_sq += float(np.sum(np.square(h)))
            self.heading_count += int(h.size)
        e = np.stack(np.broadcast_arrays(np.atleast_1d(np.asarray(err_roll_deg, dtype=float)),
                                         np.atleast_1d(np.asarray(err_pitch_deg, dtype=float)),
                                         np.atleast_1d(np.asarray(tilt_deg, dtype=float))),
                     axis=-1).reshape(-1, 3)
        e = e[np.all(np.isfinite(e), axis=1)]
        self._sum_sq += np.sum(np.square(e), axis=0)
        self.count += int(e.shape[0])

    @property
    def value(self) -> tuple[float, float, float]:
        """Return the RMS so far (roll, pitch, tilt), deg; NaN before the first sample."""
        if self.count == 0:
            return (float('nan'),) * 3
        r, p, t = np.sqrt(self._sum_sq / self.count)
        return float(r), float(p), float(t)

    @property
    def heading(self) -> float:
        """Return the heading RMS so far, deg; NaN before the first heading sample."""
        if self.heading_count == 0:
            return float('nan')
        return float(np.sqrt(self._heading_sum_sq / self.heading_count))
