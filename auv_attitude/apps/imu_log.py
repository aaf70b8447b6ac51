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
  movement mask, when the file has one (see :data:`auv_attitude.ros.graph.TRUTH_MOVEMENT`);
* ``/imu/mag`` (sensor_msgs/MagneticField, tesla) at each sample that has a magnetometer
  reading, when the file has a magnetometer: the IMU sample's stamp and ``frame_id``,
  covariance unknown (all zero).  BROAD's ``imu_mag`` (uT) is converted to tesla.  Read back
  (:func:`read_bag`), a bag's ``/imu/mag`` is paired to the IMU stamps by the estimator's rule
  (:func:`auv_attitude.core.estimation.mag_input.pair`).

Bag time = header stamp.  Frames: the IMU's axes are taken as the body frame (BROAD's read +g on
the up axis at rest, as ROS's FLU does), the truth is sensor -> ENU world.  Every value is written
as read (float64 in, float64 in the CDR message): the bag equals the file bit for bit.

**CSV format.**  One header line naming the columns (any order, comma-separated), then one row
per sample (``nan`` or an empty cell allowed only in the optional truth, position and
magnetometer columns):

=====================================  ========================================================
column                                 content
=====================================  ========================================================
``time``                               s, strictly increasing, >= 0
``gyro_x``, ``gyro_y``, ``gyro_z``     rad/s, body (FLU: x forward, y left, z up)
``accel_x``, ``accel_y``, ``accel_z``  m/s^2, specific force (+g on z when level at rest)
``q_w``, ``q_x``, ``q_y``, ``q_z``     optional: truth, unit quaternion body -> ENU world
``pos_x``, ``pos_y``, ``pos_z``        optional: truth position, m, ENU (needs the quaternion)
``movement``                           optional: 1 for the samples to score, 0 for the rest
``mag_x``, ``mag_y``, ``mag_z``        optional: magnetic field, T, the IMU's axes; a row
                                       without a reading leaves the three cells empty
=====================================  ========================================================

**Sparse truth.**  The truth columns may be filled on some rows only, e.g. a reference INS at
1 Hz beside a 100 Hz IMU: one row in 100 carries the quaternion, the others leave its four cells
empty (``...,9.81,,,,``) or ``nan``.  Every row is an IMU sample; the bag gets a pose at the rows
with truth only (``auv-attitude realdata`` scores such a log at those instants).

A bad file is refused with one :class:`LogError` line naming the file and the problem; nothing
is written then, and an existing output is never replaced.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math
import os
from pathlib import Path
import re
import shutil
import stat

from auv_attitude import bags
from auv_attitude.bags import clip
from auv_attitude.core.estimation import input_guard, mag_input
from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import LaunchSimParams
import numpy as np

#: BROAD's datasets (Laidig et al. 2021): required and optional.
BROAD_GYRO, BROAD_ACCEL = 'imu_gyr', 'imu_acc'
BROAD_QUAT, BROAD_POS, BROAD_MOVEMENT = 'opt_quat', 'opt_pos', 'movement'
BROAD_RATE = 'sampling_rate'
#: BROAD's magnetometer (uT), and its factor to tesla.
BROAD_MAG, BROAD_MAG_TO_T = 'imu_mag', 1e-6
#: CSV columns (see the module docstring).
CSV_TIME = 'time'
CSV_GYRO = ('gyro_x', 'gyro_y', 'gyro_z')
CSV_ACCEL = ('accel_x', 'accel_y', 'accel_z')
CSV_QUAT = ('q_w', 'q_x', 'q_y', 'q_z')
CSV_POS = ('pos_x', 'pos_y', 'pos_z')
CSV_MOVEMENT = 'movement'
CSV_MAG = ('mag_x', 'mag_y', 'mag_z')
HDF5_SUFFIXES = ('.hdf5', '.h5')
#: Tolerated |norm - 1| of a truth quaternion (they are stored, not renormalised).
QUAT_NORM_TOLERANCE = 1e-3
#: Samples read and written at a time: import's memory does not grow with the file.
CHUNK_ROWS = 65536
#: Most samples one import takes (48 h at BROAD's 285.7 Hz); longer logs go in pieces.
MAX_SAMPLES = 50_000_000
#: Longest CSV line read, bytes (a row of this format is a few hundred).
MAX_LINE_BYTES = 65536
#: Latest time a sample may have, s: builtin_interfaces/Time holds int32 seconds.
MAX_TIME_S = 2 ** 31 - 1
#: Most values an HDF5 dataset may declare per byte of its file (a bomb declares millions).
MAX_PACKING = 64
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
    None; ``mag_flu`` (N, 3) T, the magnetometer reading in the IMU (FLU) frame, raw (no
    calibration), NaN rows where no reading belongs to the sample, or None (no magnetometer);
    ``rate_hz`` the declared rate or None; ``source`` where it was read.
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
    mag_flu: np.ndarray | None = None

    def __len__(self) -> int:
        """Return the number of samples."""
        return len(self.t_ns)

    @property
    def truth_missing(self) -> int:
        """Return how many samples have no finite truth quaternion (0 without truth)."""
        if self.q_enu_flu is None:
            return 0
        return int((~np.all(np.isfinite(self.q_enu_flu), axis=1)).sum())

    def take(self, keep: np.ndarray) -> ImuLog:
        """Return the samples where ``keep`` (a bool mask) is True."""
        def cut(a):
            return None if a is None else a[keep]
        return dataclasses.replace(self, t_ns=self.t_ns[keep], omega_flu=self.omega_flu[keep],
                                   f_flu=self.f_flu[keep], q_enu_flu=cut(self.q_enu_flu),
                                   p_enu=cut(self.p_enu), movement=cut(self.movement),
                                   mag_flu=cut(self.mag_flu))

    @staticmethod
    def concatenate(parts: list) -> ImuLog:
        """Return the chunks of one recording as one log (the first chunk's source, rate, info)."""
        def join(name):
            arrays = [getattr(p, name) for p in parts]
            return None if arrays[0] is None else np.concatenate(arrays)
        return dataclasses.replace(parts[0], **{name: join(name) for name in (
            't_ns', 'omega_flu', 'f_flu', 'q_enu_flu', 'p_enu', 'movement', 'mag_flu')})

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

        return self.take(keep)


def _check(log: ImuLog, *, offset: int = 0, previous_ns: int | None = None,
           finite: bool = True) -> ImuLog:
    """
    Check shapes and values of a log (or of one chunk of it); raise LogError on the first problem.

    :param log: the log or chunk.
    :param offset: index of the chunk's first sample in the whole recording (for messages).
    :param previous_ns: stamp of the sample before the chunk (None: the chunk is the start).
    :param finite: refuse non-finite gyro and accelerometer values (False: keep them, for a
        reader that counts and skips them).
    :return: the log.
    """
    n = len(log.t_ns)
    src = log.source
    if n == 0 and previous_ns is None and not offset:
        raise LogError(f'{src}: no samples')
    for name, arr, width in (('gyro', log.omega_flu, 3), ('accel', log.f_flu, 3),
                             ('truth quaternion', log.q_enu_flu, 4),
                             ('position', log.p_enu, 3), ('magnetometer', log.mag_flu, 3)):
        if arr is not None and arr.shape != (n, width):
            raise LogError(f'{src}: {name} has shape {arr.shape}, expected ({n}, {width})')
    if log.movement is not None and log.movement.shape != (n,):
        raise LogError(f'{src}: movement has shape {log.movement.shape}, expected ({n},)')
    for name, arr in (('gyro', log.omega_flu), ('accel', log.f_flu)) if finite else ():
        bad = ~np.all(np.isfinite(arr), axis=1)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise LogError(f'{src}: {int(bad.sum())} non-finite {name} samples, the first at '
                           f'sample {offset + k} ({arr[k].tolist()})')
    if n and previous_ns is None and log.t_ns[0] < 0:
        raise LogError(f'{src}: the first time is negative ({log.t_ns[0] / 1e9:g} s); times '
                       'must be >= 0')
    t = log.t_ns if previous_ns is None else np.concatenate(
        [np.array([previous_ns], dtype=np.int64), log.t_ns])
    back = np.flatnonzero(np.diff(t) <= 0)
    if len(back):
        k = int(back[0])
        first = offset - (previous_ns is not None)
        raise LogError(f'{src}: time does not increase at sample {first + k + 1} '
                       f'({t[k] / 1e9:.9f} s -> {t[k + 1] / 1e9:.9f} s)')
    if log.q_enu_flu is not None:
        q = log.q_enu_flu
        finite = np.all(np.isfinite(q), axis=1)
        norm = np.linalg.norm(q[finite], axis=1)
        bad = np.abs(norm - 1.0) > QUAT_NORM_TOLERANCE
        if bad.any():
            k = int(np.flatnonzero(finite)[np.flatnonzero(bad)[0]])
            raise LogError(f'{src}: truth quaternion of sample {offset + k} has norm '
                           f'{np.linalg.norm(q[k]):.6f}, expected a unit quaternion')
    return log


def _wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(q[:, [1, 2, 3, 0]])


def stamps_ns(seconds: np.ndarray, source, offset: int = 0) -> np.ndarray:
    """
    Return times in s as int64 ns stamps, refusing what a ROS stamp cannot hold.

    :param seconds: (N,) times, s.
    :param source: the file, for the message.
    :param offset: index of the first time in the recording (for the message).
    :return: (N,) int64 ns.
    :raises LogError: a non-finite time, or one outside [0, :data:`MAX_TIME_S`] (the
        ``int32`` seconds of builtin_interfaces/Time; 1e10 s would wrap around).
    """
    seconds = np.asarray(seconds, dtype=float)
    bad = ~np.isfinite(seconds)
    if bad.any():
        k = offset + int(np.flatnonzero(bad)[0])
        raise LogError(f'{source}: non-finite time at sample {k}')
    out = (seconds < 0.0) | (seconds > MAX_TIME_S)
    if out.any():
        k = int(np.flatnonzero(out)[0])
        what = 'negative' if seconds[k] < 0 else f'beyond {MAX_TIME_S} s'
        raise LogError(f'{source}: the time of sample {offset + k} is {what} '
                       f'({seconds[k]:g} s); times must lie in [0, {MAX_TIME_S}] s, what a '
                       'ROS stamp holds (int32 seconds)')
    return np.round(seconds * convert.NS_PER_S).astype(np.int64)


def _file_kind(path: Path) -> None:
    """Refuse what is not a regular file (a FIFO, a device, a socket) before opening it."""
    try:
        mode = path.stat().st_mode
    except OSError as err:
        raise LogError(f'{path}: cannot read: {err.strerror}') from None
    if not stat.S_ISREG(mode):
        kind = ('a FIFO (named pipe)' if stat.S_ISFIFO(mode) else 'a socket'
                if stat.S_ISSOCK(mode) else 'a device' if stat.S_ISCHR(mode) or
                stat.S_ISBLK(mode) else 'a folder' if stat.S_ISDIR(mode) else 'not a file')
        raise LogError(f'{path} is {kind}, not a regular file; save the log to a file and '
                       'import that')


class LogReader:
    """
    A recording read in chunks of at most :data:`CHUNK_ROWS` samples (bounded memory).

    Iterating yields :class:`ImuLog` chunks, each checked (and checked against the chunk
    before it), in order; the attributes say what every chunk holds: ``has_truth``,
    ``has_position``, ``has_movement``, ``has_mag``, ``rate_hz``, ``info``, ``total`` (samples,
    None when
    not known before reading: a CSV) and :meth:`done` (how far the reading got, for progress).
    """

    def __init__(self, source: Path, *, chunks, has_truth: bool, has_position: bool = False,
                 has_movement: bool = False, rate_hz: float | None = None, info: str = '',
                 total: int | None = None, size=None, has_mag: bool = False) -> None:
        """
        Describe a recording whose chunks ``chunks()`` yields (unchecked).

        :param source: the file.
        :param chunks: a callable returning an iterator of unchecked :class:`ImuLog` chunks.
        :param has_truth: chunks carry ``q_enu_flu``.
        :param has_position: chunks carry ``p_enu``.
        :param has_movement: chunks carry ``movement``.
        :param has_mag: chunks carry ``mag_flu``.
        :param rate_hz: the declared rate, or None.
        :param info: what the file is, for the bag's custom data.
        :param total: the number of samples, when known before reading.
        :param size: a callable giving (done, total) bytes read so far, for a CSV.
        """
        self.source, self._chunks = source, chunks
        self.has_truth, self.has_position, self.has_movement = (has_truth, has_position,
                                                                has_movement)
        self.has_mag = has_mag
        self.rate_hz, self.info, self.total, self._size = rate_hz, info, total, size
        self.samples = 0
        self.window_s: tuple[float | None, float | None] = (None, None)
        self.finite = True

    @classmethod
    def of(cls, log: ImuLog) -> LogReader:
        """Return a reader of a log already in memory (one chunk)."""
        return cls(log.source, chunks=lambda: iter([log]), has_truth=log.q_enu_flu is not None,
                   has_position=log.p_enu is not None, has_movement=log.movement is not None,
                   has_mag=log.mag_flu is not None, info=log.info, total=len(log))

    def window(self, start_s: float | None = None, end_s: float | None = None) -> LogReader:
        """
        Keep the samples with ``start_s <= t < end_s`` (stamps kept as they are).

        :param start_s: first time, s (None: from the first sample).
        :param end_s: end time, s, exclusive (None: to the last sample).
        :return: this reader; iterating raises LogError when the window holds no sample.
        """
        self.window_s = (start_s, end_s)
        return self

    def keep_nonfinite(self) -> LogReader:
        """Keep samples with non-finite gyro or accelerometer values (else refused): self."""
        self.finite = False
        return self

    def progress(self) -> tuple[int, int, str]:
        """Return (done, total, unit) of the reading so far, for a progress line."""
        if self._size is not None:
            done, total = self._size()
            return done, total, 'bytes'
        return self.samples, self.total or 0, 'samples'

    def __iter__(self):
        """Yield the checked chunks, in order."""
        previous, offset, kept, first, last = None, 0, 0, None, None
        start_s, end_s = self.window_s
        lo = None if start_s is None else int(round(start_s * convert.NS_PER_S))
        hi = None if end_s is None else int(round(end_s * convert.NS_PER_S))
        for chunk in self._chunks():
            _check(chunk, offset=offset, previous_ns=previous, finite=self.finite)
            n = len(chunk)
            if not n:
                continue
            first = chunk.t_ns[0] if first is None else first
            last = chunk.t_ns[-1]
            previous = int(chunk.t_ns[-1])
            offset += n
            self.samples = offset
            if offset > MAX_SAMPLES:
                raise LogError(f'{self.source}: more than {MAX_SAMPLES} samples; import it in '
                               'pieces with --start/--end')
            if lo is not None or hi is not None:
                keep = np.ones(n, dtype=bool)
                if lo is not None:
                    keep &= chunk.t_ns >= lo
                if hi is not None:
                    keep &= chunk.t_ns < hi
                if not keep.all():
                    chunk = chunk.take(keep)
            kept += len(chunk)
            if len(chunk):
                yield chunk
        if not offset:
            raise LogError(f'{self.source}: no samples')
        if not kept:
            raise LogError(f'{self.source}: no sample in the window {start_s} .. {end_s} s '
                           f'(the recording spans {first / 1e9:g} .. {last / 1e9:g} s)')

    def read(self) -> ImuLog:
        """
        Return the whole recording (the window applied) as one log, in memory.

        :raises LogError: a bad file, or one whose arrays do not fit in the memory available.
        """
        parts = list(self)
        log = parts[0] if len(parts) == 1 else ImuLog.concatenate(parts)
        return dataclasses.replace(log, rate_hz=self.rate_hz, info=self.info)


def _broad_rate(path: Path, fh) -> float:
    """Return BROAD's ``sampling_rate`` attribute as a positive finite number, Hz."""
    if BROAD_RATE not in fh.attrs:
        raise LogError(f'{path}: missing attribute {BROAD_RATE!r} (Hz)')
    value = fh.attrs[BROAD_RATE]
    try:
        arr = np.asarray(value).reshape(-1)
        item = arr[0] if arr.size == 1 else None
        if isinstance(item, bytes):
            item = item.decode('utf-8', 'replace')
        rate = float(item) if item is not None and not isinstance(item, np.bool_) else None
    except (TypeError, ValueError, OverflowError):
        rate = None
    if rate is None or not math.isfinite(rate) or rate <= 0.0:
        raise LogError(f'{path}: {BROAD_RATE} is {clip(repr(value), 60)}, expected one '
                       'positive number (Hz)')
    return rate


def _broad_dataset(path: Path, fh, name: str, width: int | None, rows: int | None):
    """Return the h5py dataset ``name`` after checking its shape and type (None: absent)."""
    if name not in fh:
        return None
    ds = fh[name]
    import h5py
    if not isinstance(ds, h5py.Dataset):
        raise LogError(f'{path}: {name} is not a dataset')
    want = (rows if rows is not None else 'N',) + ((width,) if width else ())
    if ds.ndim != len(want) or (width and ds.shape[1] != width):
        label = {BROAD_GYRO: 'gyro', BROAD_ACCEL: 'accel'}.get(name, name)
        raise LogError(f'{path}: {label} has shape {ds.shape}, expected '
                       f'({", ".join(map(str, want))})')
    if rows is not None and ds.shape[0] != rows:
        raise LogError(f'{path}: {name} has {ds.shape[0]} rows, {BROAD_GYRO} {rows}')
    if ds.dtype.kind not in 'fiub':
        raise LogError(f'{path}: dataset {name} cannot be read as numbers (type {ds.dtype})')
    return ds


def open_broad(path) -> LogReader:
    """
    Open a BROAD trial (HDF5) for reading in chunks.

    The declared sizes are checked before anything is read: the shapes, the number of rows
    (at most :data:`MAX_SAMPLES`) and the bytes a dataset says it holds against what the file
    can hold (a 2 KB file that declares 3e8 rows is refused, not allocated).

    :param path: the ``.hdf5`` file (datasets ``imu_gyr``, ``imu_acc``, attribute
        ``sampling_rate``; optional ``opt_quat`` w,x,y,z sensor -> ENU, ``opt_pos``,
        ``movement``, ``imu_mag`` uT in the IMU's axes, read as tesla).
    :return: the reader; stamps ``k / sampling_rate`` from 0, rounded to ns.
    :raises LogError: unreadable file, missing dataset or attribute, wrong shape or size.
    """
    import h5py
    path = Path(path)
    _file_kind(path)
    try:
        fh = h5py.File(path, 'r')
    except (OSError, ValueError) as err:
        raise LogError(f'{path}: not a readable HDF5 file ({clip(str(err), 120)})') from err
    with fh:
        missing = [k for k in (BROAD_GYRO, BROAD_ACCEL) if k not in fh]
        if missing:
            raise LogError(f'{path}: missing dataset {", ".join(missing)} (a BROAD trial '
                           f'has {BROAD_GYRO}, {BROAD_ACCEL}, {BROAD_QUAT}, {BROAD_MOVEMENT})')
        rate = _broad_rate(path, fh)
        gyro = _broad_dataset(path, fh, BROAD_GYRO, 3, None)
        n = gyro.shape[0]
        if n > MAX_SAMPLES:
            raise LogError(f'{path}: {BROAD_GYRO} declares {n} samples, more than the '
                           f'{MAX_SAMPLES} import takes')
        datasets = {BROAD_GYRO: gyro}
        for name, width in ((BROAD_ACCEL, 3), (BROAD_QUAT, 4), (BROAD_POS, 3),
                            (BROAD_MOVEMENT, None), (BROAD_MAG, 3)):
            datasets[name] = _broad_dataset(path, fh, name, width, n)
        size = path.stat().st_size
        for name, ds in datasets.items():
            if ds is None:
                continue
            stored = ds.id.get_storage_size()
            # Compression never packs numbers below a byte per sample here, so a file much
            # smaller than its data is a bomb, not a trial (checked before any read).
            if ds.size and (stored > size or ds.size > max(size, stored) * MAX_PACKING):
                raise LogError(f'{path}: dataset {name} declares {ds.shape} values '
                               f'({ds.nbytes} bytes) in a file of {size} bytes; the file is '
                               'damaged or not a recording')
        info = fh.attrs.get('info', '')
        info = info.decode('utf-8', 'replace') if isinstance(info, bytes) else str(info)
    trial = next((line.split(':', 1)[1].strip() for line in info.splitlines()
                  if line.startswith('Trial:')), '')

    def chunks():
        with h5py.File(path, 'r') as h5:
            for lo in range(0, n, CHUNK_ROWS):
                hi = min(n, lo + CHUNK_ROWS)

                def part(name, dtype=float):
                    if datasets[name] is None:
                        return None
                    try:
                        return np.asarray(h5[name][lo:hi], dtype=dtype)
                    except (TypeError, ValueError, OSError) as err:
                        raise LogError(f'{path}: dataset {name} cannot be read as numbers: '
                                       f'{clip(str(err), 120)}') from err
                quat, mag = part(BROAD_QUAT), part(BROAD_MAG)
                yield ImuLog(source=path,
                             t_ns=np.round(np.arange(lo, hi) * (convert.NS_PER_S / rate)
                                           ).astype(np.int64),
                             omega_flu=part(BROAD_GYRO), f_flu=part(BROAD_ACCEL),
                             q_enu_flu=None if quat is None else _wxyz_to_xyzw(quat),
                             p_enu=part(BROAD_POS), movement=part(BROAD_MOVEMENT, bool),
                             rate_hz=rate,
                             mag_flu=None if mag is None else mag * BROAD_MAG_TO_T)
    return LogReader(path, chunks=chunks, has_truth=datasets[BROAD_QUAT] is not None,
                     has_position=datasets[BROAD_POS] is not None,
                     has_movement=datasets[BROAD_MOVEMENT] is not None,
                     has_mag=datasets[BROAD_MAG] is not None, rate_hz=rate,
                     info=f'BROAD trial {trial}' if trial else 'BROAD', total=n)


def read_broad(path) -> ImuLog:
    """Read a whole BROAD trial (HDF5) into memory (see :func:`open_broad`)."""
    return open_broad(path).read()


def _csv_lines(fh, path: Path, state: dict):
    """Yield (line number, text) of a CSV file opened in binary, refusing over-long lines."""
    number = 0
    while True:
        raw = fh.readline(MAX_LINE_BYTES + 1)
        if not raw:
            return
        number += 1
        state['bytes'] += len(raw)
        if len(raw) > MAX_LINE_BYTES and not raw.endswith(b'\n'):
            raise LogError(f'{path}: line {number} is longer than {MAX_LINE_BYTES} bytes; a '
                           'row of this format is a few hundred')
        try:
            text = raw.decode('utf-8-sig' if number == 1 else 'utf-8')
        except UnicodeDecodeError as err:
            raise LogError(f'{path}: line {number} is not UTF-8 text ({err.reason} at byte '
                           f'{err.start})') from None
        if text.strip():
            yield number, text


_EMPTY_CELL = re.compile(r'(?:^|,)[ \t]*(?:,|$)')


def _fill_empty(text: str) -> str:
    """Return a CSV row with each empty cell read as ``nan`` (what a sparse truth column has)."""
    if not _EMPTY_CELL.search(text.rstrip('\r\n')):
        return text
    return ','.join(c if c.strip() else 'nan' for c in text.rstrip('\r\n').split(','))


def _csv_fields(text: str, path: Path, number: int) -> list[str]:
    try:
        return [c.strip() for c in next(csv.reader([text]), [])]
    except csv.Error as err:
        raise LogError(f'{path}: line {number}: {err}') from None


def open_csv(path) -> LogReader:
    """
    Open a CSV log in the documented format (module docstring) for reading in chunks.

    The file is opened once and read line by line (a FIFO or a device is refused, a line longer
    than :data:`MAX_LINE_BYTES` too); a UTF-8 byte-order mark is skipped and a quoted number is
    read as the number.

    :param path: the ``.csv`` file.
    :return: the reader; stamps = ``time`` rounded to ns.
    :raises LogError: unreadable file, missing or unknown columns (checked at once); bad
        numbers, time not strictly increasing, non-finite IMU values (when iterating).
    """
    path = Path(path)
    _file_kind(path)
    try:
        fh = open(path, 'rb')
    except OSError as err:
        raise LogError(f'{path}: cannot read: {err.strerror}') from err
    size = os.fstat(fh.fileno()).st_size
    state = {'bytes': 0}
    lines = _csv_lines(fh, path, state)
    try:
        number, text = next(lines, (0, ''))
    except LogError:
        fh.close()
        raise
    header = _csv_fields(text, path, number)
    known = (CSV_TIME,) + CSV_GYRO + CSV_ACCEL + CSV_QUAT + CSV_POS + (CSV_MOVEMENT,) + CSV_MAG
    required = (CSV_TIME,) + CSV_GYRO + CSV_ACCEL
    problem = None
    missing = [c for c in required if c not in header]
    unknown = [c for c in header if c not in known]
    dup = sorted({c for c in header if header.count(c) > 1})
    if missing:
        problem = (f'missing column {clip(", ".join(missing), 120)}; the header must name '
                   f'{", ".join(required)} (optional {", ".join(known[len(required):])})')
    elif unknown or dup:
        problem = (f'{"unknown" if unknown else "repeated"} column '
                   f'{clip(", ".join(unknown or dup), 120)}; known columns: {", ".join(known)}')
    else:
        for group in (CSV_QUAT, CSV_POS, CSV_MAG):
            have = [c for c in group if c in header]
            if have and len(have) != len(group):
                problem = (f'columns {", ".join(have)} without '
                           f'{", ".join(c for c in group if c not in have)}')
        if problem is None and CSV_POS[0] in header and CSV_QUAT[0] not in header:
            problem = f'a position needs the truth quaternion ({", ".join(CSV_QUAT)})'
    if problem is not None:
        fh.close()
        raise LogError(f'{path}: {problem}')
    has_q, has_p, has_m = CSV_QUAT[0] in header, CSV_POS[0] in header, CSV_MAG[0] in header
    index = {c: header.index(c) for c in header}

    def chunks():
        offset = 0
        with fh:
            while True:
                block = list(itertools.islice(lines, CHUNK_ROWS))
                if not block:
                    return
                try:
                    data = np.loadtxt([_fill_empty(text) for _, text in block], delimiter=',',
                                      quotechar='"', ndmin=2, dtype=float)
                except ValueError as err:
                    raise LogError(f'{path}: {_loadtxt_problem(err, block)}') from None
                if data.shape[1] != len(header):
                    raise LogError(f'{path}: rows have {data.shape[1]} values, the header '
                                   f'names {len(header)} columns')

                def cols(names):
                    return np.ascontiguousarray(data[:, [index[c] for c in names]])
                movement = None
                if CSV_MOVEMENT in index:
                    m = data[:, index[CSV_MOVEMENT]]
                    if not np.all((m == 0.0) | (m == 1.0)):
                        k = int(np.flatnonzero((m != 0.0) & (m != 1.0))[0])
                        raise LogError(f'{path}: movement of sample {offset + k} is {m[k]!r}, '
                                       'expected 0 or 1')
                    movement = m == 1.0
                yield ImuLog(source=path,
                             t_ns=stamps_ns(data[:, index[CSV_TIME]], path, offset),
                             omega_flu=cols(CSV_GYRO), f_flu=cols(CSV_ACCEL),
                             q_enu_flu=_wxyz_to_xyzw(cols(CSV_QUAT)) if has_q else None,
                             p_enu=cols(CSV_POS) if has_p else None, movement=movement,
                             mag_flu=cols(CSV_MAG) if has_m else None)
                offset += len(data)
    return LogReader(path, chunks=chunks, has_truth=has_q, has_position=has_p,
                     has_movement=CSV_MOVEMENT in index, has_mag=has_m, info='CSV',
                     size=lambda: (state['bytes'], size))


def _loadtxt_problem(err: ValueError, block) -> str:
    """Return numpy's complaint about a chunk of rows, with the file's line number."""
    text = str(err).splitlines()[0]
    found = re.search(r'at row (\d+)', text)
    if found and int(found.group(1)) < len(block):
        number = block[int(found.group(1))][0]
        text = re.sub(r'at row \d+, ', '', text).rstrip('.')
        return f'line {number}: {clip(text, 160)}'
    return clip(text, 200)


def read_csv(path) -> ImuLog:
    """Read a whole CSV log into memory (see :func:`open_csv`)."""
    return open_csv(path).read()


def open_log(path, *, imu_topic: str = graph.IMU_RAW.absolute(),
             finite: bool = True) -> LogReader:
    """
    Open a recording by its suffix: ``.hdf5``/``.h5`` BROAD, ``.csv``, else a bag.

    :param path: the file (or bag directory).
    :param imu_topic: a bag's sensor_msgs/Imu topic.
    :param finite: refuse non-finite gyro and accelerometer values (False: keep them).
    :return: the reader (a bag is read whole: it is checked whole anyway).
    :raises LogError: a missing path or a bad file.
    """
    path = Path(path)
    if not os.path.lexists(path):
        raise LogError(f'{path}: no such file or directory')
    if path.suffix.lower() in HDF5_SUFFIXES:
        reader = open_broad(path)
    elif path.suffix.lower() == '.csv':
        reader = open_csv(path)
    else:
        reader = LogReader.of(read_bag(path, imu_topic=imu_topic, finite=finite))
    return reader if finite else reader.keep_nonfinite()


def read_log(path, *, imu_topic: str = graph.IMU_RAW.absolute(), finite: bool = True) -> ImuLog:
    """
    Read a recording by its suffix: ``.hdf5``/``.h5`` BROAD, ``.csv``, else a bag.

    :param path: the file (or bag directory).
    :param imu_topic: a bag's sensor_msgs/Imu topic.
    :param finite: refuse non-finite gyro and accelerometer values (False: keep them).
    :return: the log.
    :raises LogError: a missing path or a bad file.
    """
    return open_log(path, imu_topic=imu_topic, finite=finite).read()


def read_bag(path, *, imu_topic: str = graph.IMU_RAW.absolute(), finite: bool = True) -> ImuLog:
    """
    Read a bag made by :func:`write_bag` (or any bag with ``/imu/data_raw``).

    Truth poses are matched to the IMU samples by equal stamps (NaN where a sample has none);
    the movement mask is rebuilt from ``/ground_truth/movement`` when present; ``/imu/mag``
    (sensor_msgs/MagneticField) is paired to the IMU stamps by the estimator's rule
    (:func:`auv_attitude.core.estimation.mag_input.pair`, the default ``mag_max_age``), NaN
    rows where a sample gets none.

    :param path: bag directory or storage file.
    :param imu_topic: the sensor_msgs/Imu topic.
    :param finite: refuse non-finite gyro and accelerometer values (False: keep them).
    :return: the log.
    :raises LogError: a bad bag (the bag layer's message).
    """
    from auv_attitude.ros.recording import load_recording, mag_arrays, truth_arrays
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Header
    try:
        rec = load_recording(path, imu_topic=imu_topic)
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
        mag = None
        if rec.mag_topic is not None:
            t_mag, m = mag_arrays(rec)
            back = np.flatnonzero(np.diff(t_mag) <= 0)
            if len(back):
                k = int(back[0]) + 1
                raise LogError(f'{path}: {rec.mag_topic} stamps do not increase at message '
                               f'{k + 1} ({t_mag[k - 1] / 1e9:.9f} s -> {t_mag[k] / 1e9:.9f} s)')
            mag = mag_input.pair(t_ns, t_mag, m, mag_input.MagInputParams().mag_max_age)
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
                         movement=movement, mag_flu=mag,
                         info=rec.info.custom.get('auv_attitude.import.info', '')),
                  finite=finite)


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


#: Offered QoS written for the imported topics (what the package's own sources offer): the
#: samples reliable, the movement state transient local, as it holds until the next change.
IMPORT_QOS = {'imu': 'reliable', 'pose': 'reliable', 'movement': 'transient_local'}
#: Units a log's sensors may be given in, and their factor to SI (rad/s, m/s^2).
GYRO_UNITS = {'rad/s': 1.0, 'deg/s': math.pi / 180.0}
ACCEL_UNITS = {'m/s^2': 1.0, 'g': 9.80665}


#: The option that reads a log in the unit :func:`input_guard.unit_suspicions` suspects.
UNIT_OPTIONS = {input_guard.ACCEL_IN_G: '; pass --accel-unit g if it is',
                input_guard.ACCEL_IN_COUNTS: '',
                input_guard.GYRO_IN_DEG_S: ', pass --gyro-unit deg/s if it is'}


def unit_warnings(log: ImuLog) -> list[str]:
    """
    Return a warning per sensor whose values look like another unit than the format's.

    The rules are the estimator input's (:func:`input_guard.unit_suspicions`,
    :func:`mag_input.unit_suspicions` for the magnetometer, which the format takes in tesla);
    each IMU warning names the import option that reads the log in the suspected unit.

    :param log: the first samples of a recording (the first chunk is enough).
    :return: one sentence per suspect sensor, naming the likely unit and the option.
    """
    out = [text + UNIT_OPTIONS[kind] for kind, text in input_guard.unit_suspicions(
        np.linalg.norm(log.f_flu, axis=1), np.linalg.norm(log.omega_flu, axis=1))]
    if log.mag_flu is not None:
        norms = np.linalg.norm(log.mag_flu, axis=1)
        out += [text + "; import reads a CSV's mag_x, mag_y, mag_z in tesla" for _, text in
                mag_input.unit_suspicions(norms[np.isfinite(norms)])]
    return out


def write_bag(log, out, *, storage: str = 'mcap', frame_id: str = _DEFAULTS.frame_id,
              world_frame_id: str = _DEFAULTS.world_frame_id, gyro_stddev: float = 0.0,
              accel_stddev: float = 0.0, gyro_unit: str = 'rad/s', accel_unit: str = 'm/s^2',
              say=None) -> dict:
    """
    Write a log as a rosbag2 bag (see the module docstring for the topics), chunk by chunk.

    :param log: the recording: an :class:`ImuLog`, or a :class:`LogReader` (read and written
        in chunks: memory does not grow with the file).
    :param out: the bag directory to create; it must not exist.
    :param storage: 'mcap' or 'sqlite3'.
    :param frame_id: ``frame_id`` of the IMU messages (the package's IMU frame by default).
    :param world_frame_id: ``frame_id`` of the truth poses (ENU world).
    :param gyro_stddev: per-sample gyro noise, rad/s, written as the covariance diagonal
        (0: unknown, all-zero covariance).
    :param accel_stddev: per-sample accelerometer noise, m/s^2 (0: unknown).
    :param gyro_unit: the unit of the log's gyro (:data:`GYRO_UNITS`), converted to rad/s.
    :param accel_unit: the unit of the log's accelerometer (:data:`ACCEL_UNITS`).
    :param say: receives progress lines and the unit warnings (None: silent).
    :return: {'bag': path, 'imu': samples, 'poses': poses written, 'truth_skipped': samples
        without finite truth, 'movement_changes': movement messages, 'mag': magnetometer
        messages (the samples with a reading), 'warnings': the unit
        warnings (also in the bag's custom data ``auv_attitude.import.warnings``)}.
    :raises LogError: an existing output, a bad noise or unit, a bad sample (found while
        writing), or a write error (nothing is left).
    """
    from auv_attitude.apps.progress import Ticker
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import Imu, MagneticField
    from std_msgs.msg import Header
    out = Path(out)
    partial = out.with_name(out.name + bags.PARTIAL_SUFFIX)
    for p in (out, partial):
        if p.exists() or p.is_symlink():
            raise LogError(f'{p} exists; choose another --out (nothing was written)')
    if not (gyro_stddev >= 0.0 and accel_stddev >= 0.0):
        raise LogError(f'noise stddevs must be >= 0, got gyro {gyro_stddev!r}, '
                       f'accel {accel_stddev!r}')
    if gyro_unit not in GYRO_UNITS or accel_unit not in ACCEL_UNITS:
        raise LogError(f'units {gyro_unit!r}, {accel_unit!r}: expected gyro one of '
                       f'{", ".join(GYRO_UNITS)} and accel one of {", ".join(ACCEL_UNITS)}')
    if isinstance(log, ImuLog):
        reader = LogReader.of(_check(log))
    else:
        reader = log
    gyro_factor, accel_factor = GYRO_UNITS[gyro_unit], ACCEL_UNITS[accel_unit]
    tell = say or (lambda text: None)
    imu_topic, pose_topic = graph.IMU_RAW.absolute(), graph.TRUTH_POSE.absolute()
    move_topic, mag_topic = graph.TRUTH_MOVEMENT.absolute(), graph.IMU_MAG.absolute()
    gyro_var, accel_var = np.full(3, gyro_stddev ** 2), np.full(3, accel_stddev ** 2)
    counts = {'imu': 0, 'poses': 0, 'truth_skipped': 0, 'movement_changes': 0, 'mag': 0,
              'warnings': []}
    try:
        writer = bags.BagWriter(out, storage=storage)
    except bags.BagError as err:
        raise LogError(str(err)) from err
    try:
        with writer:
            writer.add_topic(imu_topic, graph.IMU_RAW.msgtype, qos=IMPORT_QOS['imu'])
            if reader.has_truth:
                writer.add_topic(pose_topic, graph.TRUTH_POSE.msgtype, qos=IMPORT_QOS['pose'])
            if reader.has_movement:
                writer.add_topic(move_topic, graph.TRUTH_MOVEMENT.msgtype,
                                 qos=IMPORT_QOS['movement'])
            if reader.has_mag:
                writer.add_topic(mag_topic, graph.IMU_MAG.msgtype, qos=IMPORT_QOS['imu'])
            imu, pose, header, field = Imu(), PoseStamped(), Header(), MagneticField()
            state = None
            zero = np.zeros(3)
            done, total, unit = reader.progress()
            tick = Ticker(say, 'import', total, unit)
            for chunk in reader:
                if not counts['imu']:
                    counts['warnings'] = unit_warnings(dataclasses.replace(
                        chunk, omega_flu=chunk.omega_flu * gyro_factor,
                        f_flu=chunk.f_flu * accel_factor))
                    for text in counts['warnings']:
                        tell(f'warning: {text}')
                omega = chunk.omega_flu * gyro_factor if gyro_factor != 1.0 else chunk.omega_flu
                force = chunk.f_flu * accel_factor if accel_factor != 1.0 else chunk.f_flu
                q, pos, mag = chunk.q_enu_flu, chunk.p_enu, chunk.mag_flu
                has_q = None if q is None else np.all(np.isfinite(q), axis=1)
                # A row with any value is a reading (NaN in it included: the guard counts it).
                has_m = None if mag is None else np.any(np.isfinite(mag), axis=1)
                counts['truth_skipped'] += chunk.truth_missing
                for k in range(len(chunk)):
                    t = int(chunk.t_ns[k])
                    if mag is not None and has_m[k]:  # before its IMU sample, at its stamp
                        convert.fill_mag(field, t_ns=t, frame_id=frame_id, m_flu=mag[k])
                        writer.write(mag_topic, t, serialize_message(field))
                        counts['mag'] += 1
                    convert.fill_imu(imu, t_ns=t, frame_id=frame_id, f_flu=force[k],
                                     omega_flu=omega[k], accel_var=accel_var,
                                     gyro_var=gyro_var)
                    writer.write(imu_topic, t, serialize_message(imu))
                    counts['imu'] += 1
                    if q is not None and has_q[k]:
                        convert.fill_pose(pose, t_ns=t, frame_id=world_frame_id, q_enu_flu=q[k],
                                          p_enu=zero if pos is None or not np.all(
                                              np.isfinite(pos[k])) else pos[k])
                        writer.write(pose_topic, t, serialize_message(pose))
                        counts['poses'] += 1
                    if chunk.movement is not None and bool(chunk.movement[k]) is not state:
                        state = bool(chunk.movement[k])
                        convert.set_stamp(header.stamp, t)
                        header.frame_id = graph.MOVEMENT_STATES[int(state)]
                        writer.write(move_topic, t, serialize_message(header))
                        counts['movement_changes'] += 1
                tick(reader.progress()[0])
            writer.set_info('auv_attitude.import.source', reader.source.name)
            writer.set_info('auv_attitude.import.info', reader.info)
            writer.set_info('auv_attitude.import.truth_skipped', str(counts['truth_skipped']))
            writer.set_info('auv_attitude.import.units', f'gyro {gyro_unit}, accel {accel_unit}')
            writer.set_info('auv_attitude.import.warnings', str(len(counts['warnings'])))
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
