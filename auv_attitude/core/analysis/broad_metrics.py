# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The error metric of BROAD (Laidig et al., Data 6(7):72, 2021): inclination, heading, total.

With q_e the estimate and q_o the optical truth, both sensor -> reference (here body FLU ->
world ENU, xyzw), the error quaternion in the reference frame is ``d = q_e ⊗ q_o⁻¹``.  It splits
into a rotation about the reference's vertical (the heading error, unobservable without a
magnetometer) and one about a horizontal axis (the inclination error, what roll/pitch estimation
is about):

* inclination = ``2·acos(√(d_w² + d_z²))``;
* heading = ``2·atan(|d_z / d_w|)``;
* total (the angle of the whole error rotation, BROAD's 9D error) = ``2·acos(|d_w|)``.

A heading offset of the estimate (a rotation about the vertical applied in the reference frame)
leaves the inclination unchanged, so estimators whose yaw starts anywhere are scored alike.  Both
are blind to the sign of d.  The score of a trial is the RMS of the inclination over the samples
that BROAD marks as ``movement`` (the rest phases at the start and end are for initialisation).

A 6D estimate (no magnetometer) has an arbitrary heading: only its inclination is scored.  A 9D
estimate (with the magnetometer) is scored on its heading and total error too: BROAD's reference
frame is ENU with north from the magnetic field, so the heading of an estimate that points its
world x east and y at magnetic north is compared with no alignment.  The three errors are tied:
``cos(total/2) = cos(inclination/2) cos(heading/2)`` (the error splits into a rotation about the
vertical, then one about a horizontal axis).
"""

from __future__ import annotations

from auv_attitude.core import frames
import numpy as np

#: Where scoring starts on a recording without BROAD's movement mask, s after its first sample
#: (the filters converge first; ``auv-attitude realdata --score-from``).
SCORE_FROM_S = 10.0


def error_quaternion(q_est: np.ndarray, q_ref: np.ndarray) -> np.ndarray:
    """
    Return ``d = q_est ⊗ q_ref⁻¹``, the error of the estimate in the reference (world) frame.

    :param q_est: (..., 4) xyzw, sensor -> world.
    :param q_ref: (..., 4) xyzw, sensor -> world (the truth).
    :return: (..., 4) xyzw, normalised.
    """
    q_est = frames.quat_normalize(np.asarray(q_est, dtype=float))
    q_ref = frames.quat_normalize(np.asarray(q_ref, dtype=float))
    return frames.quat_normalize(frames.quat_multiply(q_est, frames.quat_conjugate(q_ref)))


def errors_deg(q_est: np.ndarray, q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                              np.ndarray]:
    """
    Return BROAD's inclination, heading and total errors of each sample.

    A NaN in either quaternion gives NaN errors for that sample.

    :param q_est: (..., 4) xyzw, sensor -> world (ENU: z up).
    :param q_ref: (..., 4) xyzw, sensor -> world (the truth).
    :return: (inclination, heading, total), each (...,) deg in [0, 180].
    """
    d = error_quaternion(q_est, q_ref)
    dz, dw = d[..., 2], d[..., 3]
    inclination = 2.0 * np.arccos(np.clip(np.sqrt(dw * dw + dz * dz), 0.0, 1.0))
    with np.errstate(divide='ignore', invalid='ignore'):
        heading = 2.0 * np.arctan(np.abs(dz / dw))
    heading = np.where(np.isnan(dz) | np.isnan(dw), np.nan, heading)
    total = 2.0 * np.arccos(np.clip(np.abs(dw), 0.0, 1.0))
    return np.degrees(inclination), np.degrees(heading), np.degrees(total)


def inclination_heading_deg(q_est: np.ndarray,
                            q_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return BROAD's inclination and heading errors of each sample (:func:`errors_deg`).

    :param q_est: (..., 4) xyzw, sensor -> world (ENU: z up).
    :param q_ref: (..., 4) xyzw, sensor -> world (the truth).
    :return: (inclination (...,) deg in [0, 180], heading (...,) deg in [0, 180]).
    """
    inclination, heading, _ = errors_deg(q_est, q_ref)
    return inclination, heading


def score(q_est: np.ndarray, q_ref: np.ndarray, movement: np.ndarray,
          est_valid: np.ndarray | None = None) -> dict:
    """
    Score one trial the BROAD way: RMS errors over the movement samples with truth.

    A movement sample counts when its truth is finite; among those, a sample whose estimate is
    missing (``est_valid`` False, e.g. before an initialisation) is counted in ``missing`` and
    left out of the RMS, so a score with ``missing > 0`` covers fewer samples than BROAD's.

    :param q_est: (N, 4) xyzw estimates, sensor -> world.
    :param q_ref: (N, 4) xyzw truth at the same samples, sensor -> world; NaN where missing.
    :param movement: (N,) bool, BROAD's movement mask.
    :param est_valid: (N,) bool, whether each estimate exists (default: all).
    :return: {'inclination_rmse_deg', 'heading_rmse_deg', 'total_rmse_deg' (the 9D error),
        'inclination_max_deg', 'heading_max_deg', 'samples' (scored), 'movement' (movement
        samples), 'no_truth' (movement samples without truth), 'missing' (movement samples
        with truth but no estimate)}; the RMS values are NaN when no sample is scored.
    """
    q_est = np.asarray(q_est, dtype=float).reshape(-1, 4)
    q_ref = np.asarray(q_ref, dtype=float).reshape(-1, 4)
    movement = np.asarray(movement, dtype=bool).reshape(-1)
    if not len(q_est) == len(q_ref) == len(movement):
        raise ValueError(f'score: {len(q_est)} estimates, {len(q_ref)} truth samples and '
                         f'{len(movement)} movement flags: expected the same number')
    valid = (np.ones(len(q_est), dtype=bool) if est_valid is None
             else np.asarray(est_valid, dtype=bool).reshape(-1))
    has_truth = np.all(np.isfinite(q_ref), axis=1)
    valid = valid & np.all(np.isfinite(q_est), axis=1)
    used = movement & has_truth & valid
    inc, head, total = errors_deg(q_est[used], q_ref[used])
    n = int(used.sum())

    def rms(x):
        return float(np.sqrt(np.mean(x ** 2))) if n else float('nan')
    return {
        'inclination_rmse_deg': rms(inc),
        'heading_rmse_deg': rms(head),
        'total_rmse_deg': rms(total),
        'inclination_max_deg': float(inc.max()) if n else float('nan'),
        'heading_max_deg': float(head.max()) if n else float('nan'),
        'samples': n,
        'movement': int(movement.sum()),
        'no_truth': int((movement & ~has_truth).sum()),
        'missing': int((movement & has_truth & ~valid).sum()),
    }


def estimates_at(t_ns: np.ndarray, q: np.ndarray, valid: np.ndarray | None,
                 instants_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the estimate at each truth instant, slerped between the two samples around it.

    An instant equal to a sample's stamp takes that sample's estimate; one between two samples
    takes the slerp (:func:`auv_attitude.core.frames.quat_slerp`) of their estimates at its
    fraction of the interval, so a truth instant between IMU samples is not scored against an
    estimate up to half a sample period away.  An instant outside the samples, or next to a
    sample without an estimate, has none.

    :param t_ns: (N,) sample stamps, ns, strictly increasing.
    :param q: (N, 4) xyzw estimates (NaN where none).
    :param valid: (N,) bool, whether each estimate exists (None: where finite).
    :param instants_ns: (M,) truth instants, ns.
    :return: (q (M, 4) xyzw, NaN where none; ok (M,) bool).
    """
    t = np.asarray(t_ns, dtype=np.int64).reshape(-1)
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    inst = np.asarray(instants_ns, dtype=np.int64).reshape(-1)
    have = np.all(np.isfinite(q), axis=1)
    if valid is not None:
        have &= np.asarray(valid, dtype=bool).reshape(-1)
    out = np.full((inst.size, 4), np.nan)
    ok = np.zeros(inst.size, dtype=bool)
    if not t.size or not inst.size:
        return out, ok
    i = np.searchsorted(t, inst, side='left')  # t[i - 1] < instant <= t[i]
    hi = np.minimum(i, t.size - 1)
    exact = (i < t.size) & (t[hi] == inst) & have[hi]
    out[exact] = q[hi[exact]]
    lo = np.maximum(i - 1, 0)
    between = (~exact & (i > 0) & (i < t.size) & (t[hi] != inst) & have[lo] & have[hi])
    if between.any():
        a, b = lo[between], hi[between]
        s = (inst[between] - t[a]) / (t[b] - t[a]).astype(float)
        out[between] = frames.quat_slerp(q[a], q[b], s)
    ok = exact | between
    return out, ok


def launcher_euler_deg(q_enu_flu: np.ndarray) -> tuple[float, float, float]:
    """
    Return a body attitude as the estimator's launcher angles (the paper's NED/FRD ZYX Euler).

    ``init_roll_deg``, ``init_pitch_deg``, ``init_yaw_deg`` of
    :class:`auv_attitude.core.estimation.estimators.EstimatorParams` are the paper's roll, pitch
    (nose up)
    and yaw (clockwise from north); this converts a ROS attitude into them.

    :param q_enu_flu: (4,) xyzw body FLU -> world ENU.
    :return: (roll, pitch, yaw) deg.
    """
    q_ned_frd = frames.q_enu_flu_to_ned_frd(np.asarray(q_enu_flu, dtype=float))
    roll, pitch, yaw = np.degrees(frames.quat_to_euler(q_ned_frd))
    return float(roll), float(pitch), float(yaw)
