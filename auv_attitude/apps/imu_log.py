# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Real IMU recordings: read from a BROAD HDF5 file, a CSV or a bag; written as a rosbag2 bag.

This is ``auv-attitude import``: a user's own log (or a trial of BROAD, Laidig et al. 2021)
becomes a bag that ``auv-attitude replay`` reads, with

* ``/imu/data_raw`` (sensor_msgs/Imu) per sample: stamp = the sample's time, ``frame_id`` the
  IMU frame of the package's other IMU messages, orientation not reported
  (``orientation_covariance[0] = -1``), covariances diagonal when a noise is given, else all
  zero (unknown, as sensor_msgs/Imu says);
* ``/ground_truth/pose`` (geometry_msgs/PoseStamped) per sample with a finite truth
  quaternion (samples whose truth is NaN, e.g. where BROAD's markers were lost, get no pose;
  they are counted and reported);
* ``/ground_truth/movement`` (std_msgs/Header) at the first sample and at each change of the
  movement mask, when the file has one (see :data:`auv_attitude.ros.graph.TRUTH_MOVEMENT`).

Bag time = header stamp.  Frames: the IMU's axes are taken as the body frame (BROAD's read +g on
the up axis at rest, as ROS's FLU does), the truth is sensor -> ENU world.  Every value is written
as read (float64 in, float64 in the CDR message): the bag equals the file bit for bit.

**CSV format.**  One header line naming the columns (any order, comma-separated), then one row
per sample (``nan`` allowed only in the optional truth and position columns):

=====================================  ========================================================
column                                 content
=====================================  ========================================================
``time``                               s, strictly increasing, >= 0
``gyro_x``, ``gyro_y``, ``gyro_z``     rad/s, body (FLU: x forward, y left, z up)
``accel_x``, ``accel_y``, ``accel_z``  m/s^2, specific force (+g on z when level at rest)
``q_w``, ``q_x``, ``q_y``, ``q_z``     optional: truth, unit quaternion body -> ENU world
``pos_x``, ``pos_y``, ``pos_z``        optional: truth position, m, ENU (needs the quaternion)
``movement``                           optional: 1 for the samples to score, 0 for the rest
=====================================  ========================================================

A bad file is refused with one :class:`LogError` line naming the file and the problem; nothing
is written then, and an existing output is never replaced.
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path
import shutil

from auv_attitude import bags
from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import LaunchSimParams
import numpy as np

#: BROAD's datasets (Laidig et al. 2021): required and optional.
BROAD_GYRO, BROAD_ACCEL = 'imu_gyr', 'imu_acc'
BROAD_QUAT, BROAD_POS, BROAD_MOVEMENT = 'opt_quat', 'opt_pos', 'movement'
BROAD_RATE = 'sampling_rate'
#: CSV columns (see the module docstring).
CSV_TIME = 'time'
CSV_GYRO = ('gyro_x', 'gyro_y', 'gyro_z')
CSV_ACCEL = ('accel_x', 'accel_y', 'accel_z')
CSV_QUAT = ('q_w', 'q_x', 'q_y', 'q_z')
CSV_POS = ('pos_x', 'pos_y', 'pos_z')
CSV_MOVEMENT = 'movement'
HDF5_SUFFIXES = ('.hdf5', '.h5')
#: Tolerated |norm - 1| of a truth quaternion (they are stored, not renormalised).
QUAT_NORM_TOLERANCE = 1e-3
_DEFAULTS = LaunchSimParams()


class LogError(ValueError):
    """A recording that cannot be read or written: one line naming the file and the problem."""


@dataclasses.dataclass
class ImuLog:
    """
    One recording, sample by sample, in ROS frames.

    ``t_ns`` (N,) int64 stamps, ns, strictly increasing; ``omega_flu`` (N, 3) rad/s and
    ``f_flu`` (N, 3) m/s^2 in the IMU (body) frame; ``q_enu_flu`` (N, 4) xyzw truth body -> ENU,
    NaN rows where it is missing, or None; ``p_enu`` (N, 3) m or None; ``movement`` (N,) bool or
    None; ``rate_hz`` the declared rate or None; ``source`` where it was read.
    """

    source: Path
    t_ns: np.ndarray
    omega_flu: np.ndarray
    f_flu: np.ndarray
    q_enu_flu: np.ndarray | None = None
    p_enu: np.ndarray | None = None
    movement: np.ndarray | None = None
    rate_hz: float | None = None
    info: str = ''

    def __len__(self) -> int:
        """Return the number of samples."""
        return len(self.t_ns)

    @property
    def truth_missing(self) -> int:
        """Return how many samples have no finite truth quaternion (0 without truth)."""
        if self.q_enu_flu is None:
            return 0
        return int((~np.all(np.isfinite(self.q_enu_flu), axis=1)).sum())

    def window(self, start_s: float | None = None, end_s: float | None = None) -> ImuLog:
        """
        Return the samples with ``start_s <= t < end_s`` (stamps kept as they are).

        :param start_s: first time, s (None: from the first sample).
        :param end_s: end time, s, exclusive (None: to the last sample).
        :return: a new log.
        :raises LogError: when the window holds no sample.
        """
        t = self.t_ns
        keep = np.ones(len(t), dtype=bool)
        if start_s is not None:
            keep &= t >= int(round(start_s * convert.NS_PER_S))
        if end_s is not None:
            keep &= t < int(round(end_s * convert.NS_PER_S))
        if not keep.any():
            raise LogError(f'{self.source}: no sample in the window {start_s} .. {end_s} s '
                           f'(the recording spans {t[0] / 1e9:g} .. {t[-1] / 1e9:g} s)')

        def cut(a):
            return None if a is None else a[keep]
        return dataclasses.replace(self, t_ns=t[keep], omega_flu=self.omega_flu[keep],
                                   f_flu=self.f_flu[keep], q_enu_flu=cut(self.q_enu_flu),
                                   p_enu=cut(self.p_enu), movement=cut(self.movement))


def _check(log: ImuLog) -> ImuLog:
    """Check shapes and values of a log; raise LogError naming the first problem."""
    n = len(log.t_ns)
    src = log.source
    if n == 0:
        raise LogError(f'{src}: no samples')
    for name, arr, width in (('gyro', log.omega_flu, 3), ('accel', log.f_flu, 3),
                             ('truth quaternion', log.q_enu_flu, 4),
                             ('position', log.p_enu, 3)):
        if arr is not None and arr.shape != (n, width):
            raise LogError(f'{src}: {name} has shape {arr.shape}, expected ({n}, {width})')
    if log.movement is not None and log.movement.shape != (n,):
        raise LogError(f'{src}: movement has shape {log.movement.shape}, expected ({n},)')
    for name, arr in (('gyro', log.omega_flu), ('accel', log.f_flu)):
        bad = ~np.all(np.isfinite(arr), axis=1)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise LogError(f'{src}: {int(bad.sum())} non-finite {name} samples, the first at '
                           f'sample {k} ({arr[k].tolist()})')
    if log.t_ns[0] < 0:
        raise LogError(f'{src}: the first time is negative ({log.t_ns[0] / 1e9:g} s); times '
                       'must be >= 0')
    back = np.flatnonzero(np.diff(log.t_ns) <= 0)
    if len(back):
        k = int(back[0])
        raise LogError(f'{src}: time does not increase at sample {k + 1} '
                       f'({log.t_ns[k] / 1e9:.9f} s -> {log.t_ns[k + 1] / 1e9:.9f} s)')
    if log.q_enu_flu is not None:
        q = log.q_enu_flu
        finite = np.all(np.isfinite(q), axis=1)
        norm = np.linalg.norm(q[finite], axis=1)
        bad = np.abs(norm - 1.0) > QUAT_NORM_TOLERANCE
        if bad.any():
            k = int(np.flatnonzero(finite)[np.flatnonzero(bad)[0]])
            raise LogError(f'{src}: truth quaternion of sample {k} has norm '
                           f'{np.linalg.norm(q[k]):.6f}, expected a unit quaternion')
    return log


def _wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(q[:, [1, 2, 3, 0]])


def read_broad(path) -> ImuLog:
    """
    Read a BROAD trial (HDF5).

    :param path: the ``.hdf5`` file (datasets ``imu_gyr``, ``imu_acc``, attribute
        ``sampling_rate``; optional ``opt_quat`` w,x,y,z sensor -> ENU, ``opt_pos``,
        ``movement``).
    :return: the log; stamps ``k / sampling_rate`` from 0, rounded to ns.
    :raises LogError: unreadable file, missing dataset or attribute, wrong shape, bad values.
    """
    import h5py
    path = Path(path)
    try:
        fh = h5py.File(path, 'r')
    except (OSError, ValueError) as err:
        raise LogError(f'{path}: not a readable HDF5 file ({err})') from err
    with fh:
        missing = [k for k in (BROAD_GYRO, BROAD_ACCEL) if k not in fh]
        if missing:
            raise LogError(f'{path}: missing dataset {", ".join(missing)} (a BROAD trial '
                           f'has {BROAD_GYRO}, {BROAD_ACCEL}, {BROAD_QUAT}, {BROAD_MOVEMENT})')
        if BROAD_RATE not in fh.attrs:
            raise LogError(f'{path}: missing attribute {BROAD_RATE!r} (Hz)')
        rate = float(np.asarray(fh.attrs[BROAD_RATE]).reshape(-1)[0])
        if not np.isfinite(rate) or rate <= 0.0:
            raise LogError(f'{path}: {BROAD_RATE} is {rate!r}, expected a positive rate in Hz')

        def load(name, dtype=float):
            if name not in fh:
                return None
            try:
                return np.asarray(fh[name][()], dtype=dtype)
            except (TypeError, ValueError) as err:
                raise LogError(f'{path}: dataset {name} cannot be read as numbers: '
                               f'{err}') from err
        gyro, accel = load(BROAD_GYRO), load(BROAD_ACCEL)
        quat, pos = load(BROAD_QUAT), load(BROAD_POS)
        movement = load(BROAD_MOVEMENT, dtype=bool)
        info = str(fh.attrs.get('info', ''))
    n = len(gyro)
    if quat is not None and (quat.ndim != 2 or quat.shape[1] != 4):
        raise LogError(f'{path}: {BROAD_QUAT} has shape {quat.shape}, expected ({n}, 4)')
    t_ns = np.round(np.arange(n) * (convert.NS_PER_S / rate)).astype(np.int64)
    trial = next((line.split(':', 1)[1].strip() for line in info.splitlines()
                  if line.startswith('Trial:')), '')
    return _check(ImuLog(source=path, t_ns=t_ns, omega_flu=gyro, f_flu=accel,
                         q_enu_flu=None if quat is None else _wxyz_to_xyzw(quat),
                         p_enu=pos, movement=movement, rate_hz=rate,
                         info=f'BROAD trial {trial}' if trial else 'BROAD'))


def read_csv(path) -> ImuLog:
    """
    Read a CSV log in the documented format (see the module docstring).

    :param path: the ``.csv`` file.
    :return: the log; stamps = ``time`` rounded to ns.
    :raises LogError: unreadable file, missing or unknown columns, bad numbers, time not
        strictly increasing, non-finite IMU values.
    """
    path = Path(path)
    try:
        with open(path, newline='', encoding='utf-8') as fh:
            header = [c.strip() for c in next(csv.reader(fh), [])]
    except (OSError, UnicodeDecodeError) as err:
        raise LogError(f'{path}: cannot read: {err}') from err
    known = (CSV_TIME,) + CSV_GYRO + CSV_ACCEL + CSV_QUAT + CSV_POS + (CSV_MOVEMENT,)
    required = (CSV_TIME,) + CSV_GYRO + CSV_ACCEL
    missing = [c for c in required if c not in header]
    if missing:
        raise LogError(f'{path}: missing column {", ".join(missing)}; the header must name '
                       f'{", ".join(required)} (optional {", ".join(known[len(required):])})')
    unknown = [c for c in header if c not in known]
    dup = sorted({c for c in header if header.count(c) > 1})
    if unknown or dup:
        raise LogError(f'{path}: {"unknown" if unknown else "repeated"} column '
                       f'{", ".join(unknown or dup)}; known columns: {", ".join(known)}')
    for group in (CSV_QUAT, CSV_POS):
        have = [c for c in group if c in header]
        if have and len(have) != len(group):
            raise LogError(f'{path}: columns {", ".join(have)} without '
                           f'{", ".join(c for c in group if c not in have)}')
    if CSV_POS[0] in header and CSV_QUAT[0] not in header:
        raise LogError(f'{path}: a position needs the truth quaternion ({", ".join(CSV_QUAT)})')
    try:
        data = np.loadtxt(path, delimiter=',', skiprows=1, ndmin=2, dtype=float,
                          encoding='utf-8')
    except ValueError as err:
        raise LogError(f'{path}: {str(err).splitlines()[0]}') from err
    if data.size == 0:
        raise LogError(f'{path}: no samples after the header')
    if data.shape[1] != len(header):
        raise LogError(f'{path}: rows have {data.shape[1]} values, the header names '
                       f'{len(header)} columns')

    def cols(names):
        return np.ascontiguousarray(data[:, [header.index(c) for c in names]])
    t = data[:, header.index(CSV_TIME)]
    if not np.all(np.isfinite(t)):
        k = int(np.flatnonzero(~np.isfinite(t))[0])
        raise LogError(f'{path}: non-finite time at sample {k}')
    movement = None
    if CSV_MOVEMENT in header:
        m = data[:, header.index(CSV_MOVEMENT)]
        if not np.all((m == 0.0) | (m == 1.0)):
            k = int(np.flatnonzero((m != 0.0) & (m != 1.0))[0])
            raise LogError(f'{path}: movement of sample {k} is {m[k]!r}, expected 0 or 1')
        movement = m == 1.0
    has_q = CSV_QUAT[0] in header
    return _check(ImuLog(
        source=path, t_ns=np.round(t * convert.NS_PER_S).astype(np.int64),
        omega_flu=cols(CSV_GYRO), f_flu=cols(CSV_ACCEL),
        q_enu_flu=_wxyz_to_xyzw(cols(CSV_QUAT)) if has_q else None,
        p_enu=cols(CSV_POS) if CSV_POS[0] in header else None, movement=movement,
        info='CSV'))


def read_log(path) -> ImuLog:
    """
    Read a recording by its suffix: ``.hdf5``/``.h5`` BROAD, ``.csv``, else a bag.

    :param path: the file (or bag directory).
    :return: the log.
    :raises LogError: a missing path or a bad file.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f'{path}: no such file or directory')
    if path.suffix.lower() in HDF5_SUFFIXES:
        return read_broad(path)
    if path.suffix.lower() == '.csv':
        return read_csv(path)
    return read_bag(path)


def read_bag(path) -> ImuLog:
    """
    Read a bag made by :func:`write_bag` (or any bag with ``/imu/data_raw``).

    Truth poses are matched to the IMU samples by equal stamps (NaN where a sample has none);
    the movement mask is rebuilt from ``/ground_truth/movement`` when present.

    :param path: bag directory or storage file.
    :return: the log.
    :raises LogError: a bad bag (the bag layer's message).
    """
    from auv_attitude.ros.recording import load_recording, truth_arrays
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Header
    try:
        rec = load_recording(path)
        n = len(rec.imu)
        t_ns = np.empty(n, dtype=np.int64)
        f, w = np.empty((n, 3)), np.empty((n, 3))
        for k, (_, _, raw) in enumerate(rec.imu):
            t_ns[k], f[k], w[k] = convert.imu_arrays(deserialize_message(raw, Imu))
        quat = None
        if rec.truth_topic is not None:
            t_truth, q_truth = truth_arrays(rec)
            quat = np.full((n, 4), np.nan)
            idx = np.searchsorted(t_ns, t_truth)
            ok = (idx < n) & (t_ns[np.minimum(idx, n - 1)] == t_truth)
            quat[idx[ok]] = q_truth[ok]
        movement = None
        topic = graph.TRUTH_MOVEMENT.absolute()
        if topic in rec.info.topics:
            changes = [deserialize_message(raw, Header)
                       for _, _, _, raw in bags.read_raw(rec.info.path, [topic])]
            movement = movement_mask(t_ns, [convert.stamp_to_ns(h.stamp) for h in changes],
                                     [h.frame_id for h in changes])
    except bags.IncompleteBagError as err:  # only finished bags are scored
        raise LogError(f'{err.what}; score a finished bag (`auv-attitude recover` copies '
                       'it into one, marked incomplete) or replay it with --allow-incomplete'
                       ) from err
    except bags.BagError as err:
        raise LogError(str(err)) from err
    order = np.argsort(t_ns, kind='stable')
    if np.any(order != np.arange(n)):
        raise LogError(f'{path}: IMU stamps are not in bag order')
    return _check(ImuLog(source=Path(path), t_ns=t_ns, omega_flu=w, f_flu=f, q_enu_flu=quat,
                         movement=movement, info=rec.info.custom.get('auv_attitude.import.info',
                                                                     '')))


def movement_mask(t_ns: np.ndarray, change_ns, states) -> np.ndarray:
    """
    Rebuild a per-sample movement mask from its changes (``/ground_truth/movement``).

    :param t_ns: (N,) sample stamps, ns, increasing.
    :param change_ns: stamps of the changes, ns, increasing.
    :param states: the ``frame_id`` of each change, one of ``graph.MOVEMENT_STATES``.
    :return: (N,) bool; samples before the first change are not movement.
    :raises LogError: an unknown state.
    """
    rest, moving = graph.MOVEMENT_STATES
    bad = [s for s in states if s not in (rest, moving)]
    if bad:
        raise LogError(f'movement state {bad[0]!r}: expected {rest!r} or {moving!r}')
    flags = np.array([s == moving for s in states] + [False])
    idx = np.searchsorted(np.asarray(change_ns, dtype=np.int64), t_ns, side='right') - 1
    return flags[idx]  # idx -1 picks the trailing False


def write_bag(log: ImuLog, out, *, storage: str = 'mcap', frame_id: str = _DEFAULTS.frame_id,
              world_frame_id: str = _DEFAULTS.world_frame_id, gyro_stddev: float = 0.0,
              accel_stddev: float = 0.0) -> dict:
    """
    Write a log as a rosbag2 bag (see the module docstring for the topics).

    :param log: the recording.
    :param out: the bag directory to create; it must not exist.
    :param storage: 'mcap' or 'sqlite3'.
    :param frame_id: ``frame_id`` of the IMU messages (the package's IMU frame by default).
    :param world_frame_id: ``frame_id`` of the truth poses (ENU world).
    :param gyro_stddev: per-sample gyro noise, rad/s, written as the covariance diagonal
        (0: unknown, all-zero covariance).
    :param accel_stddev: per-sample accelerometer noise, m/s^2 (0: unknown).
    :return: {'bag': path, 'imu': samples, 'poses': poses written, 'truth_skipped': samples
        without finite truth, 'movement_changes': movement messages}.
    :raises LogError: an existing output, a bad noise, or a write error (nothing is left).
    """
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Header
    out = Path(out)
    partial = out.with_name(out.name + bags.PARTIAL_SUFFIX)
    for p in (out, partial):
        if p.exists() or p.is_symlink():
            raise LogError(f'{p} exists; choose another --out (nothing was written)')
    if not (gyro_stddev >= 0.0 and accel_stddev >= 0.0):
        raise LogError(f'noise stddevs must be >= 0, got gyro {gyro_stddev!r}, '
                       f'accel {accel_stddev!r}')
    _check(log)
    imu_topic, pose_topic = graph.IMU_RAW.absolute(), graph.TRUTH_POSE.absolute()
    move_topic = graph.TRUTH_MOVEMENT.absolute()
    gyro_var, accel_var = np.full(3, gyro_stddev ** 2), np.full(3, accel_stddev ** 2)
    q = log.q_enu_flu
    has_q = None if q is None else np.all(np.isfinite(q), axis=1)
    pos = log.p_enu if log.p_enu is not None else None
    counts = {'imu': 0, 'poses': 0, 'truth_skipped': log.truth_missing, 'movement_changes': 0}
    try:
        writer = bags.BagWriter(out, storage=storage)
    except bags.BagError as err:
        raise LogError(str(err)) from err
    try:
        with writer:
            writer.add_topic(imu_topic, graph.IMU_RAW.msgtype)
            if q is not None:
                writer.add_topic(pose_topic, graph.TRUTH_POSE.msgtype)
            if log.movement is not None:
                writer.add_topic(move_topic, graph.TRUTH_MOVEMENT.msgtype)
            imu, pose, header = Imu(), PoseStamped(), Header()
            state = None
            zero = np.zeros(3)
            for k in range(len(log)):
                t = int(log.t_ns[k])
                convert.fill_imu(imu, t_ns=t, frame_id=frame_id, f_flu=log.f_flu[k],
                                 omega_flu=log.omega_flu[k], accel_var=accel_var,
                                 gyro_var=gyro_var)
                writer.write(imu_topic, t, serialize_message(imu))
                counts['imu'] += 1
                if q is not None and has_q[k]:
                    convert.fill_pose(pose, t_ns=t, frame_id=world_frame_id, q_enu_flu=q[k],
                                      p_enu=zero if pos is None or not np.all(
                                          np.isfinite(pos[k])) else pos[k])
                    writer.write(pose_topic, t, serialize_message(pose))
                    counts['poses'] += 1
                if log.movement is not None and bool(log.movement[k]) is not state:
                    state = bool(log.movement[k])
                    convert.set_stamp(header.stamp, t)
                    header.frame_id = graph.MOVEMENT_STATES[int(state)]
                    writer.write(move_topic, t, serialize_message(header))
                    counts['movement_changes'] += 1
            writer.set_info('auv_attitude.import.source', log.source.name)
            writer.set_info('auv_attitude.import.info', log.info)
            writer.set_info('auv_attitude.import.truth_skipped', str(counts['truth_skipped']))
    except BaseException as err:
        # Only what this call created is removed: out and its .partial did not exist before.
        for p in (out, partial):
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
        if isinstance(err, bags.BagError):
            raise LogError(str(err)) from err
        raise
    counts['bag'] = out
    return counts
