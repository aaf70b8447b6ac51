# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude realdata``: every method scored on real recordings the BROAD way, beside peers.

For each recording (a BROAD HDF5 trial, a CSV or a bag made by ``auv-attitude import``; see
:mod:`auv_attitude.apps.imu_log`) every method of
:data:`auv_attitude.core.estimation.estimators.METHODS` runs
through :class:`auv_attitude.core.estimation.stream.StreamEstimator`, one sample at a time, as
``auv-attitude replay`` runs it (the shipped ``attitude_estimator.yaml`` plus the overrides given),
twice:

* ``accel_window``: ``init_mode=accel_window``, the documented way to replay a recording that
  starts at rest;
* ``true start``: ``init_mode=launcher`` with the launcher attitude set to the truth of the first
  sample that has one (the most favourable start the package offers).

Beside them, public filters that start on their own from the first samples, when installed
(optional dependencies; a missing one is named and skipped): VQF (``vqf``, online 6D with its
defaults, and its offline variant), Madgwick (``ahrs``, gain 0.033) and Mahony (``ahrs``,
defaults), and x-io Fusion (``imufusion``, with its gyroscope offset correction).  All estimates
are sensor -> a z-up world frame; BROAD's inclination error is blind to heading, so each filter's
own heading reference does not matter for the 6D rows.  Scores:
:func:`auv_attitude.core.analysis.broad_metrics.score`
(inclination RMSE over the scored truth instants, heading RMSE beside it).

**9D.**  A recording with a magnetometer (``ImuLog.mag_flu``, tesla, body FLU, NaN rows where no
magnetometer sample belongs to the IMU sample), corrected by the estimator file's
``mag_bias_x/y/z`` and ``mag_soft_iron`` as the node corrects it (:func:`calibrated`; none by
default), gets a second run of each method and start with
``use_mag: true`` (the magnetometer-aided heading, labelled ``<method> 9D (<start>)``), and the
peers' 9D estimates: VQF 9D (online, defaults, and offline), Madgwick MARG (``ahrs``, the same
gain) and Fusion with the magnetometer (its magnetic rejection at x-io's example value,
:data:`FUSION_MAG_REJECTION_DEG`).  Their heading is scored with no alignment: every 9D
estimate is taken in ENU with north from the magnetic field (the package's own output frame
with ``mag_declination_deg: 0``; VQF's earth frame; Madgwick's and Fusion's NWU turned by
+90 deg about up), and BROAD's truth is ENU with north from the magnetic field.  Magnetometer
rows without a sample (a magnetometer slower than the IMU) are given to online VQF and ahrs as
a zero vector, which they skip; offline VQF does not skip a zero row, and Fusion's update
without magnetometer resets its heading while it initialises (on a simulated field on one
sample in four they ended 10.5 and 60 deg off), so these two get the last reading held.  The
tables give 9D rows' heading and total error (``2·acos|d_w|``) beside their inclination.

**What is scored.**  Every estimate is taken at the truth instants
(:func:`auv_attitude.core.analysis.broad_metrics.estimates_at`: the estimate of the sample at
the instant, slerped between the two samples around an instant between them).  A recording with
BROAD's movement mask is scored on its movement samples with truth, as BROAD does.  One without
a mask (a CSV or a bag without ``movement``) is scored on every truth instant from
``score_from_s`` after its first sample on (:data:`SCORE_FROM_S` by default, to let the filters
converge), whether the truth is on every sample (optical truth) or sparse: a CSV whose truth
columns are filled on some rows only (e.g. a reference INS at 1 Hz beside a 100 Hz IMU, one row
in 100; the other rows' truth cells empty or ``nan``).  A truth row with some but not all of
its four cells filled is skipped and counted (``truth_incomplete``).

Output in ``--out``: ``results.json`` (every score and count), ``results.md`` (the tables),
``<trial>_inclination.png`` (a bar chart per trial) and, for a trial with 9D estimates,
``<trial>_heading.png`` (their heading RMSE).
"""

from __future__ import annotations

import dataclasses
import datetime
import importlib
import json
import math
from pathlib import Path
import subprocess
from typing import Callable

from auv_attitude.apps.imu_log import ImuLog, read_log
from auv_attitude.core.analysis import broad_metrics
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.core.params import from_mapping, load_parameter_file
import numpy as np

#: The two starts of the package's methods.
MODE_ACCEL_WINDOW = 'accel_window'
MODE_TRUE_START = 'true start'
MODES = (MODE_ACCEL_WINDOW, MODE_TRUE_START)

#: Extra rows: (method, start, overrides, label).  ``trapezoid`` reads each gyro sample as the
#: rate at its instant (the mean of two samples over the interval), the shipped ``hold`` as
#: the mean over the interval that ends at it, which is what a MEMS gyro delivers.
EXTRA_ROWS = (('improved', MODE_ACCEL_WINDOW, {'rate_interpolation': 'trapezoid'},
               'improved (accel_window, rate_interpolation trapezoid)'),)
#: Madgwick's gain in the comparison (BROAD's README figures use it).
MADGWICK_GAIN = 0.033
#: Fusion settings: the values of x-io's advanced example (gain 0.5, acceleration rejection
#: 10 deg, rejection timeout 5 s, given to imufusion in samples), a gyroscope range of
#: 2000 deg/s.
FUSION_GAIN = 0.5
FUSION_ACCEL_REJECTION_DEG = 10.0
FUSION_REJECTION_TIMEOUT_S = 5.0
FUSION_GYRO_RANGE_DPS = 2000.0
#: Fusion's magnetic rejection in the 9D row, deg: x-io's advanced example value (imufusion's
#: own default, 0, turns the rejection off).
FUSION_MAG_REJECTION_DEG = 10.0
#: Madgwick's and Fusion's world frame is NWU (x north, y west, z up); this turns it into ENU
#: (+90 deg about up: q_enu = Q_NWU_TO_ENU * q_nwu), xyzw.
Q_NWU_TO_ENU = np.array([0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)])
STANDARD_GRAVITY = 9.80665
SCORE_FROM_S = broad_metrics.SCORE_FROM_S


@dataclasses.dataclass(frozen=True)
class Peer:
    """
    A public filter: its label, the module it needs and a function log -> q (N, 4) xyzw.

    ``mag``: a 9D filter (uses ``log.mag_flu``; run only on a recording with a magnetometer,
    its estimate in ENU with north from the field).
    """

    label: str
    module: str
    run: Callable[[ImuLog], np.ndarray]
    mag: bool = False


def magnetometer(log: ImuLog) -> np.ndarray | None:
    """
    Return a recording's magnetometer, (N, 3) tesla FLU with NaN rows, or None without one.

    :param log: the recording.
    :return: the readings when at least one row is finite, else None.
    """
    if log.mag_flu is None:
        return None
    mag = np.asarray(log.mag_flu, dtype=float)
    return mag if np.all(np.isfinite(mag), axis=1).any() else None


def _mag_or_zero(log: ImuLog, scale: float) -> np.ndarray:
    """Return the magnetometer times ``scale``, zero rows where it has no sample."""
    mag = magnetometer(log) * scale
    mag[~np.all(np.isfinite(mag), axis=1)] = 0.0
    return np.ascontiguousarray(mag)


def _mag_held(log: ImuLog, scale: float) -> np.ndarray:
    """Return the magnetometer times ``scale``, each row without a sample the last reading."""
    mag = magnetometer(log) * scale
    have = np.all(np.isfinite(mag), axis=1)
    last = np.maximum.accumulate(np.where(have, np.arange(len(mag)), -1))
    last[last < 0] = np.flatnonzero(have)[0]  # before the first reading: the first
    return np.ascontiguousarray(mag[last])


def _nwu_to_enu(q_xyzw: np.ndarray) -> np.ndarray:
    from auv_attitude.core import frames
    return frames.quat_multiply(np.broadcast_to(Q_NWU_TO_ENU, q_xyzw.shape), q_xyzw)


def _rate(log: ImuLog) -> float:
    if log.rate_hz:
        return float(log.rate_hz)
    return 1e9 / float(np.median(np.diff(log.t_ns)))


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    q = np.asarray(q_wxyz, dtype=float)
    return np.ascontiguousarray(q[:, [1, 2, 3, 0]])


def _vqf_online(log: ImuLog) -> np.ndarray:
    import vqf
    f = vqf.VQF(1.0 / _rate(log))
    out = f.updateBatch(np.ascontiguousarray(log.omega_flu), np.ascontiguousarray(log.f_flu))
    return _xyzw(out['quat6D'])


def _vqf_offline(log: ImuLog) -> np.ndarray:
    import vqf
    out = vqf.offlineVQF(np.ascontiguousarray(log.omega_flu), np.ascontiguousarray(log.f_flu),
                         None, 1.0 / _rate(log))
    return _xyzw(out['quat6D'])


def _vqf_online_9d(log: ImuLog) -> np.ndarray:
    import vqf
    f = vqf.VQF(1.0 / _rate(log))
    out = f.updateBatch(np.ascontiguousarray(log.omega_flu), np.ascontiguousarray(log.f_flu),
                        _mag_or_zero(log, 1e6))
    return _xyzw(out['quat9D'])


def _vqf_offline_9d(log: ImuLog) -> np.ndarray:
    import vqf
    out = vqf.offlineVQF(np.ascontiguousarray(log.omega_flu), np.ascontiguousarray(log.f_flu),
                         _mag_held(log, 1e6), 1.0 / _rate(log))
    return _xyzw(out['quat9D'])


def _madgwick(log: ImuLog) -> np.ndarray:
    from ahrs.filters import Madgwick
    f = Madgwick(gyr=log.omega_flu, acc=log.f_flu, frequency=_rate(log), gain=MADGWICK_GAIN)
    return _xyzw(f.Q)


def _madgwick_marg(log: ImuLog) -> np.ndarray:
    from ahrs.filters import Madgwick
    f = Madgwick(gyr=log.omega_flu, acc=log.f_flu, mag=_mag_or_zero(log, 1e9),  # ahrs: nT
                 frequency=_rate(log), gain=MADGWICK_GAIN)
    return _nwu_to_enu(_xyzw(f.Q))


def _mahony(log: ImuLog) -> np.ndarray:
    from ahrs.filters import Mahony
    f = Mahony(gyr=log.omega_flu, acc=log.f_flu, frequency=_rate(log))
    return _xyzw(f.Q)


def _fusion(log: ImuLog, *, use_mag: bool = False) -> np.ndarray:
    import imufusion
    rate = _rate(log)
    ahrs = imufusion.Ahrs()
    # Fusion's NWU (its default), set explicitly: the constructor of imufusion's settings does
    # not take its convention keyword (the attribute keeps 0, NWU), the attribute does.
    settings = imufusion.AhrsSettings(
        sample_rate=rate, gain=FUSION_GAIN, gyroscope_range=FUSION_GYRO_RANGE_DPS,
        acceleration_rejection=FUSION_ACCEL_REJECTION_DEG,
        magnetic_rejection=FUSION_MAG_REJECTION_DEG if use_mag else 0.0,
        rejection_timeout=round(FUSION_REJECTION_TIMEOUT_S * rate))
    settings.convention = imufusion.CONVENTION_NWU
    ahrs.set_settings(settings)
    bias = imufusion.Bias()
    bias.set_settings(imufusion.BiasSettings(sample_rate=rate))
    gyro_dps = np.degrees(log.omega_flu)
    accel_g = log.f_flu / STANDARD_GRAVITY
    mag_ut = _mag_held(log, 1e6) if use_mag else None
    q = np.empty((len(log), 4))
    for k in range(len(log)):
        if use_mag:
            ahrs.update(bias.update(gyro_dps[k]), accel_g[k], mag_ut[k])
        else:
            ahrs.update_no_magnetometer(bias.update(gyro_dps[k]), accel_g[k])
        q[k] = ahrs.get_quaternion()
    return _nwu_to_enu(_xyzw(q))


def _fusion_mag(log: ImuLog) -> np.ndarray:
    return _fusion(log, use_mag=True)


PEERS = (
    Peer('VQF', 'vqf', _vqf_online),
    Peer('VQF offline', 'vqf', _vqf_offline),
    Peer(f'Madgwick (ahrs, gain {MADGWICK_GAIN:g})', 'ahrs', _madgwick),
    Peer('Mahony (ahrs)', 'ahrs', _mahony),
    Peer('Fusion (imufusion)', 'imufusion', _fusion),
    Peer('VQF 9D', 'vqf', _vqf_online_9d, mag=True),
    Peer('VQF offline 9D', 'vqf', _vqf_offline_9d, mag=True),
    Peer(f'Madgwick MARG (ahrs, gain {MADGWICK_GAIN:g}) 9D', 'ahrs', _madgwick_marg, mag=True),
    Peer(f'Fusion (imufusion, magnetic rejection {FUSION_MAG_REJECTION_DEG:g} deg) 9D',
         'imufusion', _fusion_mag, mag=True),
)


def missing_peers() -> list[str]:
    """Return the modules of :data:`PEERS` that cannot be imported."""
    out = []
    for module in sorted({p.module for p in PEERS}):
        try:
            importlib.import_module(module)
        except ImportError:
            out.append(module)
    return out


def _flat_config(overrides: dict | None, config: Path | None) -> dict:
    """Return the flat parameters of the estimator file (default: the shipped one), overridden."""
    from auv_attitude.apps.runner import config_file
    flat = load_parameter_file(config or config_file('attitude_estimator.yaml'),
                               'attitude_estimator')
    flat.update(overrides or {})
    return flat


def calibrated(log: ImuLog, *, overrides: dict | None = None,
               config: Path | None = None) -> ImuLog:
    """
    Return the recording with its magnetometer corrected as the node corrects it.

    The estimator file's (and the overrides') ``mag_bias_x/y/z`` and ``mag_soft_iron``
    (:class:`auv_attitude.core.estimation.mag_input.MagInputParams`; identity by default) are
    applied to every reading (:func:`auv_attitude.core.estimation.mag_input.correct`); rows
    without a reading stay NaN.  A recording without magnetometer is returned as it is.

    :param log: the recording (``mag_flu`` raw, as read).
    :param overrides: flat parameter overrides.
    :param config: attitude_estimator parameter file (default: the shipped one).
    :return: the recording, ``mag_flu`` calibrated.
    """
    if magnetometer(log) is None:
        return log
    from auv_attitude.core.estimation.mag_input import correct
    from auv_attitude.ros.node_params import mag_file_params
    cal = mag_file_params(_flat_config(overrides, config))
    return dataclasses.replace(log, mag_flu=correct(log.mag_flu, cal.hard_iron, cal.soft_iron))


def estimator_config(method: str, *, mode: str, log: ImuLog, overrides: dict | None = None,
                     config: Path | None = None) -> tuple[estimators.EstimatorParams,
                                                          GuardParams]:
    """
    Return the parameters ``replay`` would use for a method and start.

    :param method: one of :data:`estimators.METHODS`.
    :param mode: one of :data:`MODES`.
    :param log: the recording (its first finite truth sets the ``true start``).
    :param overrides: flat parameter overrides (as ``replay -p``), applied before the mode's.
    :param config: attitude_estimator parameter file (default: the shipped one).
    :return: (estimator parameters, input-guard parameters).
    :raises ValueError: ``true start`` on a recording without truth.
    """
    flat = _flat_config(overrides, config)
    flat['method'] = method
    if mode == MODE_ACCEL_WINDOW:
        flat['init_mode'] = 'accel_window'
    elif mode == MODE_TRUE_START:
        q = log.q_enu_flu
        finite = np.flatnonzero(np.all(np.isfinite(q), axis=1)) if q is not None else []
        if not len(finite):
            raise ValueError(f'{log.source}: no truth, so no true start')
        roll, pitch, yaw = broad_metrics.launcher_euler_deg(q[finite[0]])
        flat.update({'init_mode': 'launcher', 'init_roll_deg': roll, 'init_pitch_deg': pitch,
                     'init_yaw_deg': yaw})
    else:
        raise ValueError(f'mode {mode!r}: expected one of {", ".join(MODES)}')
    from auv_attitude.ros.boundary import start_params
    from auv_attitude.ros.node_params import estimator_file_params
    params, frames = estimator_file_params(flat)
    # The start-up yaw as replay (and the node) set it: with start_yaw auto, accel_window
    # starts at yaw 0 in world_frame (ENU: facing east), not at init_yaw_deg (NED: north),
    # which put every heading 90 deg off replay's.
    return (start_params(params, frames), from_mapping(GuardParams, flat, prefix='input.'))


def run_package(log: ImuLog, params: estimators.EstimatorParams,
                guard: GuardParams) -> tuple[np.ndarray, np.ndarray]:
    """
    Run one method over a recording sample by sample, as ``auv-attitude replay`` does.

    With ``params.use_mag`` each sample takes the recording's magnetometer row (None where it
    has none, or where the recording has no magnetometer).

    :param log: the recording.
    :param params: estimator parameters.
    :param guard: input-check thresholds.
    :return: (q_enu_flu (N, 4) xyzw, NaN where no estimate; valid (N,) bool).
    """
    stream = StreamEstimator(params, guard)
    n = len(log)
    q = np.full((n, 4), np.nan)
    valid = np.zeros(n, dtype=bool)
    t, f, w = log.t_ns.tolist(), log.f_flu, log.omega_flu
    mag = magnetometer(log) if params.use_mag else None
    if mag is None:
        fields = [None] * n
    else:  # a row without a magnetometer sample is None, as the stream takes it
        fields = [row if ok else None for row, ok in zip(mag, np.all(np.isfinite(mag), axis=1))]
    for k in range(n):
        res = stream.process(t[k], f[k], w[k], mag_flu=fields[k])
        if res is not None and res.valid:
            q[k] = res.q_enu_flu
            valid[k] = True
    return q, valid


def trial_name(path) -> str:
    """Return the name of a recording: its file or bag directory name without suffix."""
    path = Path(path)
    return path.stem if path.suffix.lower() in ('.hdf5', '.h5', '.csv', '.mcap', '.db3') else (
        path.name)


def scored_samples(log: ImuLog, score_from_s: float | None = None) -> tuple[np.ndarray, str]:
    """
    Return the samples a recording is scored on, and a sentence saying which.

    :param log: the recording.
    :param score_from_s: score from this many seconds after the first sample on (None: from
        the start with a movement mask, :data:`SCORE_FROM_S` without one).
    :return: ((N,) bool, the movement mask and/or the time limit; a sentence).
    """
    t_rel = (log.t_ns - log.t_ns[0]) / 1e9
    if log.movement is not None:
        keep = log.movement.copy()
        what = "BROAD's movement samples"
        if score_from_s is not None:
            keep &= t_rel >= score_from_s
            what += f' at t >= {score_from_s:g} s after the first sample'
        return keep, what
    start = SCORE_FROM_S if score_from_s is None else score_from_s
    return t_rel >= start, (f'every truth instant at t >= {start:g} s after the first sample '
                            '(no movement mask)')


def score_recording(path, *, methods=estimators.METHODS, overrides: dict | None = None,
                    config: Path | None = None, peers: bool = True,
                    progress: Callable[[str], None] | None = None,
                    score_from_s: float | None = None) -> dict:
    """
    Score every method (both starts) and the installed peers on one recording.

    :param path: BROAD HDF5, CSV or bag (see :func:`auv_attitude.apps.imu_log.read_log`).
    :param methods: the package's methods to run.
    :param overrides: estimator parameter overrides (flat names).
    :param config: attitude_estimator parameter file.
    :param peers: also run the public filters.
    :param progress: called with a line of text per estimator.
    :param score_from_s: see :func:`scored_samples`.
    :return: {'trial', 'source', 'info', 'samples', 'rate_hz', 'movement' (samples selected),
        'movement_mask', 'truth_missing', 'truth_instants', 'truth_incomplete',
        'scored_instants', 'score_from_s', 'scored' (the sentence of :func:`scored_samples`),
        'mag_samples' (IMU samples with a magnetometer reading), 'nine_d' (the labels of the
        9D estimates), 'scores': {label: broad_metrics.score(...)}}; a score's 'samples' counts
        the truth instants it was scored on.
    :raises auv_attitude.apps.imu_log.LogError: a bad recording.
    :raises ValueError: a recording without truth, or whose scored span holds no truth.
    """
    log = calibrated(read_log(path), overrides=overrides, config=config)
    if log.q_enu_flu is None:
        raise ValueError(f'{path}: no truth quaternion: nothing to score against')
    finite = np.isfinite(log.q_enu_flu)
    complete = finite.all(axis=1)
    incomplete = int((finite.any(axis=1) & ~complete).sum())
    if not complete.any():
        raise ValueError(f'{path}: no sample has a complete truth quaternion'
                         + (f' ({incomplete} rows have only some of q_w, q_x, q_y, q_z)'
                            if incomplete else ' (the truth columns are empty)')
                         + ': nothing to score against')
    movement, scored = scored_samples(log, score_from_s)
    if not (movement & complete).any():
        raise ValueError(f'{path}: no truth instant among the scored samples ({scored}; the '
                         f'{int(complete.sum())} truth instants span '
                         f'{(log.t_ns[complete][0] - log.t_ns[0]) / 1e9:g} .. '
                         f'{(log.t_ns[complete][-1] - log.t_ns[0]) / 1e9:g} s)')
    instants = np.flatnonzero(complete)

    def at_truth(q, valid=None):
        """Return the estimates at the truth instants, as (N, 4) and (N,) per sample."""
        q_at, ok = broad_metrics.estimates_at(log.t_ns, q, valid, log.t_ns[instants])
        q_all = np.full((len(log), 4), np.nan)
        ok_all = np.zeros(len(log), dtype=bool)
        q_all[instants], ok_all[instants] = q_at, ok
        return q_all, ok_all
    say = progress or (lambda text: None)
    rows = [(method, mode, {}, f'{method} ({mode})') for mode in MODES for method in methods]
    rows += [row for row in EXTRA_ROWS if row[0] in methods]
    mag = magnetometer(log)
    if mag is not None:
        rows += [(method, mode, {'use_mag': True}, f'{method} 9D ({mode})')
                 for mode in MODES for method in methods]
    scores = {}
    for method, mode, extra, label in rows:
        params, guard = estimator_config(method, mode=mode, log=log,
                                         overrides={**extra, **(overrides or {})},
                                         config=config)
        q, valid = at_truth(*run_package(log, params, guard))
        scores[label] = broad_metrics.score(q, log.q_enu_flu, movement, valid)
        say(f'{trial_name(path)}: {label}: {_fmt(scores[label])}')
    if peers:
        gone = set(missing_peers())
        for peer in PEERS:
            if peer.module in gone or (peer.mag and mag is None):
                continue
            q, valid = at_truth(peer.run(log))
            scores[peer.label] = broad_metrics.score(q, log.q_enu_flu, movement, valid)
            say(f'{trial_name(path)}: {peer.label}: {_fmt(scores[peer.label])}')
    nine_d = [label for _, _, extra, label in rows if extra.get('use_mag')]
    nine_d += [p.label for p in PEERS if p.mag and p.label in scores]
    return {'trial': trial_name(path), 'source': str(path), 'info': log.info,
            'samples': len(log), 'rate_hz': _rate(log),
            'mag_samples': 0 if mag is None else int(np.all(np.isfinite(mag), axis=1).sum()),
            'nine_d': nine_d,
            'movement': int(movement.sum()), 'movement_mask': log.movement is not None,
            'truth_missing': log.truth_missing, 'truth_instants': int(complete.sum()),
            'truth_incomplete': incomplete, 'scored_instants': int((movement & complete).sum()),
            'score_from_s': score_from_s if log.movement is not None or score_from_s is not None
            else SCORE_FROM_S, 'scored': scored, 'scores': scores}


def _fmt(s: dict) -> str:
    if not s['samples']:
        return 'no estimate at the scored truth instants'
    text = (f'inclination {s["inclination_rmse_deg"]:.2f} deg, heading '
            f'{s["heading_rmse_deg"]:.2f} deg, total {s["total_rmse_deg"]:.2f} deg')
    if s['missing']:
        text += (f' ({s["missing"]} of {s["movement"] - s["no_truth"]} truth instants without '
                 'estimate)')
    return text


def _cell(s: dict, key: str) -> str:
    if not s['samples']:
        return 'n/a'
    value = f'{s[key]:.2f}'
    return value + '*' if s['missing'] else value


def labels_of(results: list) -> list[str]:
    """Return the estimator labels of a set of results, in first-seen order."""
    seen = {}
    for r in results:
        for label in r['scores']:
            seen.setdefault(label, None)
    return list(seen)


def mean_score(results: list, label: str, key: str) -> float:
    """
    Return the mean of one score over the trials (NaN if any trial lacks it).

    :param results: as returned by :func:`score_recording`.
    :param label: an estimator label.
    :param key: e.g. ``'inclination_rmse_deg'``.
    :return: the mean, deg.
    """
    values = [r['scores'].get(label, {}).get(key, math.nan) for r in results]
    return float(np.mean(values)) if values else math.nan


def format_markdown(results: list, *, missing: list | None = None,
                    command: str = '', commit: str = '') -> str:
    """
    Return the tables as Markdown.

    The tables: the inclination RMSE of every estimate; with 9D estimates their heading RMSE
    and total error RMSE; the 6D estimates' heading RMSE (for reference).

    :param results: as returned by :func:`score_recording`.
    :param missing: peer modules that were not installed.
    :param command: the command that made them.
    :param commit: the commit they were measured at.
    :return: Markdown text.
    """
    lines = []
    if command:
        lines += [f'Command: `{command}`', '']
    if commit:
        lines += [f'Measured at commit `{commit}`.', '']
    names = [r['trial'] for r in results]
    labels = labels_of(results)
    nine_d = {label for r in results for label in r.get('nine_d', ())}
    tables = [('inclination_rmse_deg', 'Inclination RMSE over the scored truth instants (see '
               "Scored below), deg (BROAD's score)", labels)]
    if nine_d:
        rows_9d = [label for label in labels if label in nine_d]
        tables += [('heading_rmse_deg', '9D (with the magnetometer): heading RMSE over the '
                    'scored truth instants, deg (2 atan(|d_z / d_w|); the truth is ENU with '
                    'north from the magnetic field, so no alignment)', rows_9d),
                   ('total_rmse_deg', '9D: total error RMSE (the angle of the whole error '
                    'rotation, 2 acos|d_w|), deg', rows_9d)]
    tables.append(('heading_rmse_deg', 'Heading RMSE of the 6D estimates over the scored '
                   'truth instants, deg (without a magnetometer heading is unobservable; for '
                   'reference)', [label for label in labels if label not in nine_d]))
    for key, title, rows in tables:
        lines += [f'{title}:', '', '| estimator | ' + ' | '.join(names) + ' | mean |',
                  '|---|' + '---|' * (len(names) + 1)]
        for label in rows:
            cells = [_cell(r['scores'][label], key) if label in r['scores'] else '-'
                     for r in results]
            mean = mean_score(results, label, key)
            lines.append(f'| {label} | ' + ' | '.join(cells) +
                         f' | {"n/a" if math.isnan(mean) else f"{mean:.2f}"} |')
        lines.append('')
    starred = [(r['trial'], label, s) for r in results for label, s in r['scores'].items()
               if s['missing'] and s['samples']]
    if any(not s['samples'] for r in results for s in r['scores'].values()):
        lines += ['`n/a`: no scored truth instant had an estimate (the method never '
                  'initialised).', '']
    if starred:
        lines.append('`*`: some scored truth instants had no estimate (rejected input or not '
                     'initialised):')
        for trial, label, s in starred:
            lines.append(f'- {trial}, {label}: {s["missing"]} of '
                         f'{s["movement"] - s["no_truth"]} truth instants without estimate')
        lines.append('')
    lines.append('Scored: every estimate taken at the truth instants (slerped between the two '
                 'samples around an instant between samples); ' + '; '.join(
                     f'{r["trial"]}: {r["scored"]}, {r["scored_instants"]} of '
                     f'{r["truth_instants"]} truth instants' for r in results) + '.')
    lines.append('')
    lines.append('Samples: ' + '; '.join(
        f'{r["trial"]} {r["samples"]} at {r["rate_hz"]:.3f} Hz, {r["movement"]} selected, '
        f'{r["truth_missing"]} without truth'
        + (f', {r["mag_samples"]} with a magnetometer reading' if r.get('mag_samples') else '')
        + (f' ({r["truth_incomplete"]} truth rows incomplete, skipped)'
           if r.get('truth_incomplete') else '') for r in results) + '.')
    if missing:
        lines += ['', f'Peers not installed (skipped): {", ".join(missing)}.']
    return '\n'.join(lines) + '\n'


def figure_trial(result: dict, path: Path, *, heading: bool = False) -> Path:
    """
    Write a bar chart of one trial's inclination RMSE per estimator (or the 9D heading RMSE).

    :param result: one entry of :func:`score_recording`.
    :param path: the PNG to write.
    :param heading: chart the heading RMSE of the 9D estimates instead.
    :return: the path.
    """
    from auv_attitude.report import plots
    plt = plots.plt
    key, what = (('heading_rmse_deg', 'heading') if heading
                 else ('inclination_rmse_deg', 'inclination'))
    labels = [k for k in result['scores'] if not heading or k in result.get('nine_d', ())]
    inc = [result['scores'][k][key] for k in labels]
    colors = ['tab:blue' if k.endswith(f'({MODE_ACCEL_WINDOW})') else 'tab:cyan'
              if k.endswith(f'({MODE_TRUE_START})') else 'tab:gray' for k in labels]
    fig, ax = plt.subplots(figsize=(8.0, 0.35 * len(labels) + 1.5))
    y = np.arange(len(labels))
    ax.barh(y, [0.0 if math.isnan(v) else v for v in inc], color=colors)
    ax.set_yticks(y, labels, fontsize=8)
    ax.invert_yaxis()
    finite = [v for v in inc if v > 0 and not math.isnan(v)]
    if finite and max(finite) / min(finite) > 20.0:
        ax.set_xscale('log')
    left = ax.get_xlim()[0]
    for yi, v in zip(y, inc):
        ax.text(left if math.isnan(v) else v, yi,
                ' n/a: no estimate' if math.isnan(v) else f' {v:.2f}', va='center',
                fontsize=8)
    ax.set_xlabel(f'{what} RMSE over the scored truth instants, deg')
    ax.set_title(f'{result["trial"]}: BROAD {what} error' + (' (9D estimates)' if heading else '')
                 + '\n(blue: accel_window, cyan: true start, gray: public filters)', fontsize=9)
    ax.grid(axis='x', alpha=0.4)
    fig.tight_layout()
    return plots.save_figure(fig, path)


def git_commit(where: Path | None = None) -> str:
    """Return the checkout's commit (with ``-dirty`` when it has changes), or ''."""
    where = where or Path(__file__).resolve().parents[2]
    try:
        return subprocess.run(['git', 'describe', '--always', '--dirty', '--abbrev=12'],
                              cwd=where, capture_output=True, text=True, check=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ''


def write_outputs(results: list, out: Path, *, command: str = '',
                  missing: list | None = None, plots: bool = True) -> list[Path]:
    """
    Write ``results.json``, ``results.md`` and a bar chart per trial into ``out``.

    :param results: as returned by :func:`score_recording`.
    :param out: the folder (created; it must not exist).
    :param command: the command line, written beside the numbers.
    :param missing: peer modules that were not installed.
    :param plots: write the PNGs.
    :return: the files written.
    """
    out = Path(out)
    out.mkdir(parents=True)
    commit = git_commit()
    doc = {'command': command, 'commit': commit,
           'date': datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds'),
           'metric': 'BROAD inclination/heading/total error of d = q_e * q_o^-1 (world frame), '
                     'RMS over the scored truth instants (each trial says which), deg',
           'missing_peers': missing or [], 'trials': results}
    written = [out / 'results.json', out / 'results.md']
    written[0].write_text(json.dumps(doc, indent=2, allow_nan=True) + '\n', encoding='utf-8')
    written[1].write_text(format_markdown(results, missing=missing, command=command,
                                          commit=commit), encoding='utf-8')
    if plots:
        for r in results:
            written.append(figure_trial(r, out / f'{r["trial"]}_inclination.png'))
            if r.get('nine_d'):
                written.append(figure_trial(r, out / f'{r["trial"]}_heading.png', heading=True))
    return written
