# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Write one rosbag2 bag crash-safely: :class:`BagWriter`.

The rosbag2 layer is rosbags' public ``Writer`` (``open``, ``add_connection``, ``write``,
``set_custom_data``, ``close``, ``abort``); the storage file is written by the flushable
storage writers of :mod:`auv_attitude.bags.storage`.  See :mod:`auv_attitude.bags` for the
layout on disk and what survives a kill.
"""

from __future__ import annotations

import contextlib
import datetime
import os
from pathlib import Path
import shutil
import sqlite3
import time

from auv_attitude.bags.common import (BagError, check_type, clip, INCOMPLETE_FILE,
                                      KEY_COMPLETE, KEY_REASON, METADATA_VERSION, parse_qos,
                                      PARTIAL_SUFFIX, serialize, STORAGES, TYPESTORE)
from auv_attitude.bags.storage import McapStorage, PLUGINS, RosbagsWriter, Sqlite3Storage
from auv_attitude.core.files import write_atomic


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def _now_utc() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')


def _why(err: BaseException) -> str:
    """Return the cause of a storage error in a few words, e.g. ``'File too large'``."""
    seen = err
    while seen is not None:
        if isinstance(seen, OSError) and seen.strerror:
            return seen.strerror
        if isinstance(seen, sqlite3.Error) and getattr(seen, 'sqlite_errorname', None):
            return f'{seen} ({seen.sqlite_errorname})'  # sqlite names the kind, not errno
        seen = seen.__cause__ or seen.__context__
    return clip(str(err) or type(err).__name__)


#: The distribution whose message definitions the bags carry (metadata ``ros_distro``).
ROS_DISTRO = 'jazzy'


def _set_distro(metadata: Path) -> None:
    """Write ``ros_distro: jazzy`` into a closed bag's metadata (rosbags writes its own name)."""
    text = metadata.read_text()
    fixed = text.replace('ros_distro: rosbags\n', f'ros_distro: {ROS_DISTRO}\n')
    if fixed != text:
        write_atomic(metadata, fixed)
    else:
        with open(metadata, 'rb') as fh:
            os.fsync(fh.fileno())


class _Finished:
    """Stands for a storage writer that :meth:`BagWriter._salvage` has closed already."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def close(self, version: int, metadata: str) -> None:
        """Do nothing: the storage file is finished as far as it could be."""


class BagWriter:
    """
    Write one rosbag2 bag, crash-safely (a context manager).

    The bag is written into ``<path>.partial/``; :meth:`close` finalises it and renames it to
    ``<path>``.  Leaving a ``with`` block by an exception (KeyboardInterrupt included) closes
    the bag as incomplete, with the exception as the reason.

    A storage error (a full disk, a file-size limit, an I/O error) while writing, flushing or
    closing ends the recording at once: the bag is closed as far as the file system allows
    (:meth:`_salvage`: the storage file cut back to what was written whole and finished so
    that rosbags and mcap readers open it, ``metadata.yaml`` with the real counts, marked
    incomplete with the reason ``write failed: <cause>``, renamed to ``<path>``), and one
    :class:`BagError` says so; every later call raises it again (:attr:`failure`).
    """

    def __init__(self, path, *, storage: str = 'mcap', overwrite: bool = False,
                 flush_every: int = 1000, flush_period: float = 0.5):
        """
        Create ``<path>.partial/`` and open the storage file in it.

        :param path: the final bag directory (must not end in ``.partial``).
        :param storage: ``'mcap'`` (default, as Jazzy) or ``'sqlite3'``.
        :param overwrite: replace an existing bag (at :meth:`close`) and a stale
            ``<path>.partial`` (now); otherwise both are refused.
        :param flush_every: flush after this many messages (>= 1).
        :param flush_period: flush when a message arrives this long after the last flush, s.
        :raises BagError: existing path, unknown storage, or the directory cannot be created.
        """
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
        if self.path.name.endswith(PARTIAL_SUFFIX) or not self.path.name:
            raise BagError(f'bag {self.path}: the name must not end in {PARTIAL_SUFFIX!r} '
                           '(that suffix marks an unfinished recording)')
        if storage not in STORAGES:
            raise BagError(f'bag {self.path}: unknown storage {storage!r}; expected one of '
                           f'{", ".join(STORAGES)}')
        if flush_every < 1 or not flush_period > 0.0:
            raise BagError(f'bag {self.path}: flush_every must be >= 1 and flush_period > 0')
        if (self.path.exists() or self.path.is_symlink()) and not overwrite:
            raise BagError(f'bag {self.path} already exists; choose another output path or '
                           'allow overwriting it')
        if self.partial.exists():
            if not overwrite:
                raise BagError(f'bag {self.path}: {self.partial} already exists (a recording '
                               'that was killed, or one still running); move it away or '
                               'allow overwriting (it is readable as an incomplete bag)')
            _remove(self.partial)
        self.storage = storage
        self.overwrite = overwrite
        self.flush_every = int(flush_every)
        self.flush_period = float(flush_period)
        self.counts: dict[str, int] = {}
        self.types: dict[str, str] = {}
        self._connections = {}
        self._info: dict[str, str] = {}
        self._closed = False
        self._error = None
        self._failure = ''
        self._where = self.partial
        self._unflushed = 0
        self._last_flush = time.monotonic()
        self._writer = RosbagsWriter(self.partial, version=METADATA_VERSION,
                                     storage_plugin=PLUGINS[storage])
        try:
            self._writer.open()
        except Exception as err:  # OSError or rosbags WriterError
            raise BagError(f'bag {self.path}: cannot create {self.partial}: {err}') from err
        # The storage writer that open() made from RosbagsWriter.STORAGE_PLUGINS.
        self._storage: McapStorage | Sqlite3Storage = self._writer.storage
        self._started = _now_utc()
        try:
            self._write_note('being recorded, or its recorder was killed while recording')
        except OSError as err:
            with contextlib.suppress(Exception):
                self._writer.abort()
            raise BagError(f'bag {self.path}: cannot write {INCOMPLETE_FILE} in '
                           f'{self.partial}: {_why(err)}') from err

    # -- helpers

    def _write_note(self, state: str, reason: str = '') -> None:
        directory = self._where
        finished = (directory / 'metadata.yaml').is_file()
        lines = [
            f'This rosbag2 bag is {state}.',
            '',
            f'bag:      {self.path.absolute()}',
            f'storage:  {self.storage}',
            f'started:  {self._started} (UTC) by process {os.getpid()}',
        ]
        if reason:
            lines.append(f'reason:   {reason}')
        if finished:
            lines += ['', 'metadata.yaml is complete and custom_data says '
                      f'{KEY_COMPLETE}: false; read it with',
                      f'  auv-attitude replay {directory.absolute()} --allow-incomplete',
                      f"  auv_attitude.bags.read_raw('{directory.absolute()}', "
                      'allow_incomplete=True)']
        else:
            lines += [
                '',
                f'While the directory name ends in {PARTIAL_SUFFIX!r} the bag was not closed:',
                'metadata.yaml is missing and the storage file has no index.  If no process is',
                'writing it any more, the recording was killed.  Everything written up to the',
                f'last flush (at most {self.flush_period:g} s or {self.flush_every} messages '
                'before the end) is readable with',
                f'  auv-attitude replay {directory.absolute()} --allow-incomplete',
                f"  auv_attitude.bags.read_raw('{directory.absolute()}', "
                'allow_incomplete=True)',
                'and `auv-attitude recover` copies it into a finished bag that every rosbag2',
                'reader opens.',
            ]
        write_atomic(directory / INCOMPLETE_FILE, '\n'.join(lines) + '\n')

    def _fail(self, doing: str, err: BaseException) -> BagError:
        """
        End the recording after a storage error: salvage the bag, remember one error.

        :param doing: what failed, e.g. ``'writing to /imu/data_raw'``.
        :param err: the storage error.
        :return: the :class:`BagError` to raise (also raised by every later call).
        """
        why = _why(err)
        self._failure = f'write failed: {why}'
        try:
            kept = self._salvage(self._failure)
            outcome = (f'the bag is closed, marked incomplete, at {self._where} with the '
                       f'{kept} messages written before')
        except Exception as second:  # the file system refuses even the salvage
            outcome = (f'what was flushed stays in {self._where} ({_why(second)}); read it '
                       'as a killed recording')
        self._closed = True
        self._error = BagError(f'bag {self.path}: {doing} failed ({why}); recording stopped: '
                               f'{outcome}')
        return self._error

    def _salvage(self, reason: str) -> int:
        """
        Close the bag as far as possible after a storage error (see the class docstring).

        :param reason: the incomplete reason written into ``custom_data``.
        :return: the number of messages the bag keeps.
        :raises Exception: whatever the file system refuses (the bag then stays
            ``.partial``, readable as a killed recording).
        """
        storage = self._writer.storage
        if storage is None:  # rosbags' close() got as far as closing the storage
            storage = self._storage
            self._writer.storage = storage
        counts, start, end = storage.salvage()
        self.counts = {topic: counts.get(topic, 0) for topic in self.types}
        writer = self._writer
        writer.counts = {c.id: counts.get(c.topic, 0) for c in writer.connections}
        writer.min_timestamp, writer.max_timestamp = (start, end) if sum(counts.values()) \
            else (2 ** 63 - 1, 0)
        for key, value in self._info.items():
            writer.set_custom_data(key, value)
        writer.set_custom_data(KEY_COMPLETE, 'false')
        writer.set_custom_data(KEY_REASON, reason)
        writer.storage = _Finished(storage.path)
        try:
            writer.close()  # metadata.yaml, with the counts of what the file holds
            _set_distro(self.partial / 'metadata.yaml')
            if not (self.path.exists() or self.path.is_symlink()):  # never over another bag
                os.rename(self.partial, self.path)
                self._where = self.path
        finally:
            with contextlib.suppress(OSError):
                self._write_note('closed after a write failure and marked incomplete', reason)
        return sum(counts.values())

    def _check_open(self) -> None:
        if self._error is not None:
            raise self._error
        if self._closed:
            raise BagError(f'bag {self.path} is already closed')

    # -- public API

    def add_topic(self, topic: str, msgtype: str, *, qos: str = '') -> None:
        """
        Add a topic (a rosbag2 connection) with its Jazzy type definition and hash.

        A topic is added once: adding it again is refused, so two streams never merge into one
        topic unnoticed.

        :param topic: fully qualified name, e.g. ``'/imu/data_raw'``.
        :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
        :param qos: offered QoS of the publishers, see :func:`parse_qos`.
        :raises BagError: unknown type, relative name, a topic added before, or a closed bag.
        """
        self._check_open()
        if not topic.startswith('/'):
            raise BagError(f'bag {self.path}: topic {topic!r} must be fully qualified '
                           '(start with /)')
        check_type(msgtype, f'bag {self.path}, topic {topic}: ')
        if topic in self.types:
            raise BagError(f'bag {self.path}: topic {topic} was already added (as '
                           f'{self.types[topic]}); a topic is added once')
        profiles = parse_qos(qos)
        try:
            conn = self._writer.add_connection(topic, msgtype, typestore=TYPESTORE,
                                               offered_qos_profiles=profiles)
        except Exception as err:  # rosbags WriterError, sqlite3 errors
            raise BagError(f'bag {self.path}: cannot add topic {topic}: {err}') from err
        self._connections[topic] = conn
        self.types[topic] = msgtype
        self.counts[topic] = 0

    def write(self, topic: str, t_ns: int, raw: bytes) -> None:
        """
        Write one serialised message.

        :param topic: a topic added with :meth:`add_topic`.
        :param t_ns: bag time (receive time), int ns >= 0.
        :param raw: CDR bytes, as rclpy serialises (``raw=True`` subscriptions).
        :raises BagError: unknown topic, bad time, closed bag or a storage error.
        """
        self._check_open()
        conn = self._connections.get(topic)
        if conn is None:
            raise BagError(f'bag {self.path}: topic {topic!r} was not added')
        if isinstance(t_ns, bool) or int(t_ns) != t_ns or t_ns < 0:
            raise BagError(f'bag {self.path}: bag time {t_ns!r} must be a non-negative int, ns')
        try:
            self._writer.write(conn, int(t_ns), raw)
        except Exception as err:  # OSError, sqlite3 errors, WriterError
            raise self._fail(f'writing to {topic}', err) from err
        self.counts[topic] += 1
        self._unflushed += 1
        if (self._unflushed >= self.flush_every
                or time.monotonic() - self._last_flush >= self.flush_period):
            self.flush()

    def write_msg(self, topic: str, t_ns: int, msg) -> None:
        """
        Serialise and write a rosbags typestore message.

        :param topic: a topic added with :meth:`add_topic`.
        :param t_ns: bag time, int ns >= 0.
        :param msg: message object of the topic's type (see :func:`message_class`).
        :raises BagError: as :meth:`write`, or a message that does not fit the type.
        """
        self._check_open()
        if topic not in self.types:
            raise BagError(f'bag {self.path}: topic {topic!r} was not added')
        self.write(topic, t_ns, serialize(msg, self.types[topic]))

    def set_info(self, key: str, value: str) -> None:
        """
        Set a ``custom_data`` entry of the metadata (written at :meth:`close`).

        :param key: e.g. ``'auv_attitude.samples'``; the completeness keys are reserved.
        :param value: a string.
        :raises BagError: reserved key, non-string value, closed bag.
        """
        self._check_open()
        if key in (KEY_COMPLETE, KEY_REASON):
            raise BagError(f'bag {self.path}: {key!r} is set by close()')
        if not isinstance(key, str) or not isinstance(value, str):
            raise BagError(f'bag {self.path}: custom_data {key!r} needs a string key and value, '
                           f'got {value!r}')
        self._info[key] = value

    def flush(self) -> None:
        """
        Hand everything written so far to the operating system (survives a killed process).

        :raises BagError: on a storage error.
        """
        self._check_open()
        if self._unflushed:
            try:
                self._storage.flush()
            except Exception as err:  # OSError, sqlite3 errors
                raise self._fail(f'flushing {self.partial}', err) from err
        self._unflushed = 0
        self._last_flush = time.monotonic()

    @property
    def closed(self) -> bool:
        """Return True once the bag is closed: by :meth:`close`, or after a storage error."""
        return self._closed

    @property
    def failure(self) -> str:
        """Return ``'write failed: <cause>'`` after a storage error, else ``''``."""
        return self._failure

    @property
    def location(self) -> Path:
        """Return where the bag is: ``<path>.partial`` until it is closed and renamed."""
        return self._where

    def close(self, *, complete: bool = True, reason: str = '') -> Path:
        """
        Finalise the bag and rename ``<path>.partial`` to ``<path>``.

        ``custom_data`` gets ``auv_attitude.complete`` (``'true'``/``'false'``) and
        ``auv_attitude.reason``.  An incomplete bag keeps an ``INCOMPLETE.txt`` with the
        reason.  Closing again returns the path and does nothing else.

        :param complete: whether the recording holds everything it should.
        :param reason: why it is incomplete (a default is used when empty).
        :return: the final bag directory.
        :raises BagError: when finishing the storage or the rename fails (the ``.partial``
            directory is then left, marked incomplete).
        """
        if self._error is not None:
            raise self._error
        if self._closed:
            return self.path
        if not complete and not reason:
            reason = 'closed as incomplete by the writer'
        for key, value in self._info.items():
            self._writer.set_custom_data(key, value)
        self._writer.set_custom_data(KEY_COMPLETE, 'true' if complete else 'false')
        self._writer.set_custom_data(KEY_REASON, reason)
        try:
            self._writer.close()
            _set_distro(self.partial / 'metadata.yaml')
            with open(self._storage.path, 'rb') as fh:
                os.fsync(fh.fileno())
        except Exception as err:  # OSError, sqlite3 errors, WriterError
            raise self._fail(f'finishing {self.partial}', err) from err
        try:
            if complete:
                (self.partial / INCOMPLETE_FILE).unlink()
            if self.path.exists() or self.path.is_symlink():
                old = self.path.with_name(f'{self.path.name}.replaced-{os.getpid()}')
                _remove(old)
                os.rename(self.path, old)
                os.rename(self.partial, self.path)
                _remove(old)
            else:
                os.rename(self.partial, self.path)
        except OSError as err:
            raise BagError(f'bag {self.path}: renaming {self.partial} failed: {err}') from err
        self._closed = True
        self._where = self.path
        if not complete:
            self._write_note('closed but marked incomplete', reason)
        return self.path

    def __enter__(self) -> BagWriter:
        """Return the writer (it is already open)."""
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """Close the bag; as incomplete when an exception leaves the block."""
        if self._error is not None and exc_type is None:
            raise self._error  # a storage error that the block caught must not pass unseen
        if self._closed:
            return False
        if exc_type is None:
            self.close()
        else:
            text = f'{exc_type.__name__}: {exc}' if str(exc) else exc_type.__name__
            self.close(complete=False, reason=f'interrupted by {text}')
        return False
