# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Write and read rosbag2 bags with rosbags; the only module of the package that imports rosbags.

**Format.**  A bag is a rosbag2 directory as ROS 2 Jazzy writes it: ``metadata.yaml``
(rosbag2 metadata version 9) next to one storage file, ``<name>.mcap`` (the Jazzy default) or
``<name>.db3`` (sqlite3).  Every topic carries its message definition and its
``type_description_hash`` (RIHS01) from rosbags' ``Stores.ROS2_JAZZY`` typestore (the same
hashes Jazzy's rclpy advertises), serialization ``cdr`` and ``offered_qos_profiles``, so
``ros2 bag info`` / ``ros2 bag play`` and other rosbag2 tools read the bags.  Messages are the
CDR bytes exactly as rclpy serialises them; this module never re-encodes a recorded message.

**Timestamps.**  The time given to :meth:`BagWriter.write` is the *bag time* (int ns) and bags
are ordered by it.  As ``ros2 bag record`` does, the recorder node writes the *receive* time on
its own clock (ROS time: system time, or ``/clock`` with ``use_sim_time``).  The measurement time
is the ``header.stamp`` inside the message, which is never touched; the evaluator aligns on it.
:class:`BagInfo` ``start_ns`` / ``end_ns`` are the first and last bag times (0 and 0 for a bag
without messages).

**Nothing is lost silently.**  :class:`BagWriter` writes into ``<path>.partial/`` with a
human-readable ``INCOMPLETE.txt`` inside; only :meth:`BagWriter.close` writes
``metadata.yaml`` and renames the directory to ``<path>`` (an atomic rename).  So:

* a bag closed with ``complete=True`` has ``custom_data`` ``auv_attitude.complete: 'true'``;
* a bag closed with ``complete=False`` (Ctrl-C before the end of the run, messages missing,
  an exception inside ``with``) is a valid rosbag2 bag marked ``auv_attitude.complete:
  'false'`` with ``auv_attitude.reason``, and keeps an ``INCOMPLETE.txt`` saying why;
* a writer that was killed (SIGKILL, power loss) leaves ``<path>.partial/`` without
  ``metadata.yaml``.  The writer flushes to the operating system every ``flush_period``
  seconds or ``flush_every`` messages (mcap: the pending chunk is closed and written; sqlite3:
  the transaction is committed), and on :meth:`BagWriter.flush`; everything written before the
  last flush survives a kill of the process.  :func:`read_raw` with ``allow_incomplete=True``
  reads it (the mcap records are parsed sequentially, a partly written last record is
  dropped; the sqlite3 database is read from a copy, so its journal rolls back there).

:func:`bag_info` refuses, with a :class:`BagError` naming the bag and the problem, a missing
path, an empty file, a ``.partial`` directory, a missing or malformed ``metadata.yaml``, an
unknown storage, a truncated or corrupt storage file, a message type that is not in the Jazzy
typestore (or whose hash differs from Jazzy's), metadata that disagrees with the storage file,
and (unless ``allow_incomplete``) a bag marked incomplete.  It reads the whole bag to check it
(linear in its size).  Bags without the ``auv_attitude.complete`` key (recorded by other tools)
count as complete.
"""

from __future__ import annotations

import dataclasses
import datetime
import os
from pathlib import Path
import shutil
import sqlite3
import struct
import tempfile
import time
from typing import Iterable, Iterator

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability
from rosbags.interfaces import QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer
from rosbags.typesys import get_typestore, Stores
import yaml

__all__ = ['BagError', 'BagInfo', 'BagWriter', 'PARTIAL_SUFFIX', 'STORAGES', 'TopicInfo',
           'bag_info', 'deserialize', 'message_class', 'parse_qos', 'read_raw', 'serialize',
           'type_hash']

#: Storage plugins, the first is the default (as on Jazzy).
STORAGES = ('mcap', 'sqlite3')
#: Suffix of a bag directory that is being written, or whose writer was killed.
PARTIAL_SUFFIX = '.partial'
#: The human-readable note inside a bag that is not (known to be) complete.
INCOMPLETE_FILE = 'INCOMPLETE.txt'
#: ``custom_data`` keys written by :meth:`BagWriter.close`.
KEY_COMPLETE = 'auv_attitude.complete'
KEY_REASON = 'auv_attitude.reason'
#: rosbag2 metadata version written (Jazzy).
METADATA_VERSION = 9

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_PLUGINS = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
_EXTENSIONS = {'mcap': '.mcap', 'sqlite3': '.db3'}
_MCAP_MAGIC = b'\x89MCAP0\r\n'
# rmw's "infinite" duration, as rosbag2 records the QoS of discovered publishers.
_INFINITE = QosTime(9223372036, 854775807)
_RELIABILITY = {'reliable': QosReliability.RELIABLE, 'best_effort': QosReliability.BEST_EFFORT}
_DURABILITY = {'volatile': QosDurability.VOLATILE,
               'transient_local': QosDurability.TRANSIENT_LOCAL}
_QOS_ALIASES = {'reliable': 'reliable/volatile', 'best_effort': 'best_effort/volatile',
                'transient_local': 'reliable/transient_local'}


class BagError(RuntimeError):
    """A bag cannot be written or read; the message names the bag and the problem."""


@dataclasses.dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    msgtype: str  #: e.g. ``'sensor_msgs/msg/Imu'``
    count: int    #: messages in the bag


@dataclasses.dataclass(frozen=True)
class BagInfo:
    """What :func:`bag_info` found in a bag."""

    path: Path                   #: the bag directory
    storage: str                 #: ``'mcap'`` or ``'sqlite3'``
    topics: dict[str, TopicInfo]  #: by fully qualified topic name
    start_ns: int                #: bag time of the first message, ns (0 without messages)
    end_ns: int                  #: bag time of the last message, ns (0 without messages)
    custom: dict[str, str]       #: metadata ``custom_data``
    complete: bool               #: False when the recording is marked or known incomplete

    @property
    def message_count(self) -> int:
        """Return the number of messages on all topics."""
        return sum(t.count for t in self.topics.values())


# --------------------------------------------------------------------------- types


def _check_type(msgtype: str, what: str = '') -> None:
    if msgtype not in _TYPESTORE.fielddefs:
        raise BagError(f'{what}message type {msgtype!r} is not in the ROS 2 Jazzy typestore of '
                       'rosbags (expected a name like sensor_msgs/msg/Imu)')


def message_class(msgtype: str):
    """
    Return the rosbags typestore class of a message type, for building messages.

    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: the class (fields as in the .msg definition, numpy arrays for float arrays).
    :raises BagError: when the type is not in the Jazzy typestore.
    """
    _check_type(msgtype)
    return _TYPESTORE.types[msgtype]


def type_hash(msgtype: str) -> str:
    """
    Return the RIHS01 type description hash of a Jazzy message type.

    It equals ``rclpy`` ``TopicEndpointInfo.topic_type_hash`` for the same type on Jazzy.

    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: ``'RIHS01_<64 hex digits>'``.
    :raises BagError: when the type is not in the Jazzy typestore.
    """
    _check_type(msgtype)
    return _TYPESTORE.hash_rihs01(msgtype)


def deserialize(raw: bytes, msgtype: str):
    """
    Decode CDR bytes into a rosbags typestore message.

    :param raw: CDR bytes (as rclpy serialises and bags store).
    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: the message object.
    :raises BagError: unknown type, or bytes that are not a message of that type.
    """
    _check_type(msgtype)
    try:
        return _TYPESTORE.deserialize_cdr(bytes(raw), msgtype)
    except Exception as err:  # rosbags raises several kinds on bad bytes
        raise BagError(f'cannot decode {len(raw)} bytes as {msgtype}: {err}') from err


def serialize(msg, msgtype: str) -> bytes:
    """
    Encode a rosbags typestore message as CDR bytes (as rclpy does, up to alignment padding).

    :param msg: a message object of :func:`message_class` ``(msgtype)``.
    :param msgtype: e.g. ``'sensor_msgs/msg/Imu'``.
    :return: CDR bytes.
    :raises BagError: unknown type, or a message that does not fit the type.
    """
    _check_type(msgtype)
    try:
        return bytes(_TYPESTORE.serialize_cdr(msg, msgtype))
    except Exception as err:  # rosbags raises several kinds on a bad message
        raise BagError(f'cannot encode {type(msg).__name__} as {msgtype}: {err}') from err


def parse_qos(qos: str) -> list[Qos]:
    """
    Turn a compact QoS description into rosbag2 ``offered_qos_profiles``.

    ``qos`` lists one profile per publisher, comma separated, each ``reliability/durability``
    with ``reliable`` or ``best_effort`` and ``volatile`` or ``transient_local``; the
    shorthands ``reliable``, ``best_effort`` and ``transient_local`` (reliable) are accepted;
    ``''`` records no profile.  History, depth and the durations are recorded as rosbag2
    records discovered publishers (history unknown, depth 0, infinite durations, automatic
    liveliness): only reliability and durability matter to ``ros2 bag play``.

    :param qos: e.g. ``'reliable/volatile'`` or ``'reliable/transient_local'``.
    :return: the profiles.
    :raises BagError: on a word it does not know.
    """
    out = []
    for item in (x.strip() for x in qos.split(',')):
        if not item:
            continue
        rel, _, dur = _QOS_ALIASES.get(item, item).partition('/')
        if rel not in _RELIABILITY or dur not in _DURABILITY:
            raise BagError(f'QoS {item!r} not understood: expected reliable|best_effort/'
                           'volatile|transient_local, comma separated')
        out.append(Qos(QosHistory.UNKNOWN, 0, _RELIABILITY[rel], _DURABILITY[dur], _INFINITE,
                       _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False))
    return out


# --------------------------------------------------------------------------- writing


def _final_name(directory: Path) -> str:
    name = directory.name
    return name[:-len(PARTIAL_SUFFIX)] if name.endswith(PARTIAL_SUFFIX) else name


class _McapStorage(McapWriter):
    """rosbags' mcap writer, named after the final bag and able to flush."""

    def __init__(self, path: Path, compression) -> None:
        super().__init__(path, compression)
        final = path / f'{_final_name(path)}.mcap'
        os.replace(self.path, final)  # the open file follows the rename (POSIX)
        self.path = final

    def close_chunk(self) -> None:
        if not self.chunk.msgs:  # only schema/channel records: no times rather than max/0
            self.chunk.message_start_time = self.chunk.message_end_time = 0
        super().close_chunk()

    def close(self, version: int, metadata: str) -> None:
        if not any(self.channel_stats.values()):
            self.message_start_time = 0
        super().close(version, metadata)

    def flush(self) -> None:
        if self.chunk.msgs:
            self.close_chunk()
        self.bio.flush()


class _Sqlite3Storage(Sqlite3Writer):
    """rosbags' sqlite3 writer, named after the final bag and able to flush."""

    def __init__(self, path: Path, compression) -> None:
        super().__init__(path, compression)  # creates the tables (committed)
        self.conn.close()
        final = path / f'{_final_name(path)}.db3'
        os.replace(self.path, final)
        self.path = final
        self.conn = sqlite3.connect(f'file:{final}', uri=True)
        self.cursor = self.conn.cursor()

    def flush(self) -> None:
        self.conn.commit()


class _Writer(Writer):
    STORAGE_PLUGINS = {StoragePlugin.SQLITE3: _Sqlite3Storage, StoragePlugin.MCAP: _McapStorage}


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def _now_utc() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')


class BagWriter:
    """
    Write one rosbag2 bag, crash-safely (a context manager).

    The bag is written into ``<path>.partial/``; :meth:`close` finalises it and renames it to
    ``<path>``.  Leaving a ``with`` block by an exception (KeyboardInterrupt included) closes
    the bag as incomplete, with the exception as the reason.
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
                               'that was killed, or one still running); read it with '
                               'read_raw(..., allow_incomplete=True), move it away, or allow '
                               'overwriting')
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
        self._unflushed = 0
        self._last_flush = time.monotonic()
        self._writer = _Writer(self.partial, version=METADATA_VERSION,
                               storage_plugin=_PLUGINS[storage])
        try:
            self._writer.open()
        except Exception as err:  # OSError or rosbags WriterError
            raise BagError(f'bag {self.path}: cannot create {self.partial}: {err}') from err
        self._started = _now_utc()
        self._write_note('being recorded, or its recorder was killed while recording')

    # -- helpers

    def _write_note(self, state: str, reason: str = '') -> None:
        directory = self.path if self._closed else self.partial
        lines = [
            f'This rosbag2 bag is {state}.',
            '',
            f'bag:      {self.path.absolute()}',
            f'storage:  {self.storage}',
            f'started:  {self._started} (UTC) by process {os.getpid()}',
        ]
        if reason:
            lines.append(f'reason:   {reason}')
        if self._closed:
            lines += ['', 'metadata.yaml is complete and custom_data says '
                      f'{KEY_COMPLETE}: false; read it with',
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
                f"  auv_attitude.bags.read_raw('{directory.absolute()}', "
                'allow_incomplete=True)',
            ]
        tmp = directory / (INCOMPLETE_FILE + '.tmp')
        tmp.write_text('\n'.join(lines) + '\n', encoding='utf-8')
        os.replace(tmp, directory / INCOMPLETE_FILE)

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(f'bag {self.path} is already closed')
        if self._error is not None:
            raise self._error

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
        _check_type(msgtype, f'bag {self.path}, topic {topic}: ')
        if topic in self.types:
            raise BagError(f'bag {self.path}: topic {topic} was already added (as '
                           f'{self.types[topic]}); a topic is added once')
        profiles = parse_qos(qos)
        try:
            conn = self._writer.add_connection(topic, msgtype, typestore=_TYPESTORE,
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
            raise BagError(f'bag {self.path}: cannot write to {topic}: {err}') from err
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
                self._writer.storage.flush()
            except Exception as err:  # OSError, sqlite3 errors
                raise BagError(f'bag {self.path}: cannot flush {self.partial}: {err}') from err
        self._unflushed = 0
        self._last_flush = time.monotonic()

    @property
    def closed(self) -> bool:
        """Return whether :meth:`close` has run."""
        return self._closed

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
        if self._closed:
            return self.path
        if self._error is not None:
            raise self._error
        if not complete and not reason:
            reason = 'closed as incomplete by the writer'
        for key, value in self._info.items():
            self._writer.set_custom_data(key, value)
        self._writer.set_custom_data(KEY_COMPLETE, 'true' if complete else 'false')
        self._writer.set_custom_data(KEY_REASON, reason)
        try:
            self._writer.close()
            storage_file = next(self.partial.glob('*' + _EXTENSIONS[self.storage]))
            for f in (storage_file, self.partial / 'metadata.yaml'):
                with open(f, 'rb') as fh:
                    os.fsync(fh.fileno())
        except Exception as err:  # OSError, sqlite3 errors, WriterError
            self._writer.abort()
            self._error = BagError(f'bag {self.path}: finishing {self.partial} failed: {err}')
            raise self._error from err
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
        if not complete:
            self._write_note('closed but marked incomplete', reason)
        return self.path

    def __enter__(self) -> BagWriter:
        """Return the writer (it is already open)."""
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """Close the bag; as incomplete when an exception leaves the block."""
        if self._closed:
            return False
        if exc_type is None:
            self.close()
        else:
            text = f'{exc_type.__name__}: {exc}' if str(exc) else exc_type.__name__
            self.close(complete=False, reason=f'interrupted by {text}')
        return False


# --------------------------------------------------------------------------- reading


@dataclasses.dataclass(frozen=True)
class _Bag:
    """A located and validated bag, for reading."""

    info: BagInfo
    partial: bool
    storage_file: Path


def _locate(path) -> Path:
    """Return the bag directory for a bag directory or its storage file."""
    p = Path(path)
    if not p.exists():
        partial = p.with_name(p.name + PARTIAL_SUFFIX)
        if partial.is_dir():
            raise BagError(f'bag {p} does not exist, but {partial} does: that recording was '
                           'killed before it was closed (or is still running); read what was '
                           f"written with read_raw('{partial}', allow_incomplete=True)")
        raise BagError(f'bag {p} does not exist')
    if p.is_file():
        if p.stat().st_size == 0:
            raise BagError(f'bag {p} is an empty file (0 bytes): nothing was recorded in it')
        if p.suffix not in _EXTENSIONS.values():
            raise BagError(f'bag {p} is not a rosbag2 bag: expected a bag directory or its '
                           '.mcap / .db3 file')
        return p.parent
    return p


def _read_metadata(directory: Path) -> dict:
    meta_path = directory / 'metadata.yaml'
    if not meta_path.is_file():
        note = directory / INCOMPLETE_FILE
        hint = f' ({INCOMPLETE_FILE} says: {_first_line(note)})' if note.is_file() else ''
        raise BagError(f'bag {directory}: metadata.yaml is missing, so this is not a finished '
                       f'rosbag2 bag{hint}')
    if meta_path.stat().st_size == 0:
        raise BagError(f'bag {directory}: metadata.yaml is an empty file (0 bytes)')
    try:
        tree = yaml.safe_load(meta_path.read_text(encoding='utf-8'))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise BagError(f'bag {directory}: metadata.yaml cannot be parsed: '
                       f'{str(err).splitlines()[0]}') from err
    info = tree.get('rosbag2_bagfile_information') if isinstance(tree, dict) else None
    if not isinstance(info, dict):
        raise BagError(f'bag {directory}: metadata.yaml is not rosbag2 metadata (no '
                       'rosbag2_bagfile_information mapping)')
    return info


def _first_line(path: Path) -> str:
    try:
        return path.read_text(encoding='utf-8', errors='replace').splitlines()[0]
    except (OSError, IndexError):
        return ''


def _check_metadata(directory: Path, meta: dict) -> tuple[str, list[Path], dict[str, tuple]]:
    """Check the fields rosbag2 needs; return storage, files and {topic: (type, count)}."""
    def bad(what: str) -> BagError:
        return BagError(f'bag {directory}: metadata.yaml is not valid rosbag2 metadata: {what}')

    version = meta.get('version')
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= 9:
        raise bad(f'version {version!r} (expected 1 to 9)')
    storage = meta.get('storage_identifier')
    if storage not in STORAGES:
        raise BagError(f'bag {directory}: unknown storage {storage!r} in metadata.yaml; '
                       f'expected one of {", ".join(STORAGES)}')
    rel = meta.get('relative_file_paths')
    if not isinstance(rel, list) or not rel or not all(isinstance(x, str) for x in rel):
        raise bad('relative_file_paths must list the storage files')
    files = [directory / Path(x).name for x in rel]
    for f in files:
        if not f.is_file():
            raise BagError(f'bag {directory}: storage file {f.name} named in metadata.yaml is '
                           'missing')
        if f.stat().st_size == 0:
            raise BagError(f'bag {directory}: storage file {f.name} is empty (0 bytes)')
        if storage == 'sqlite3':
            _check_sqlite_size(directory, f)
    if meta.get('compression_mode') not in (None, '', 'none', 'NONE'):
        raise BagError(f'bag {directory}: compression mode {meta.get("compression_mode")!r} '
                       'is not supported (record without --compression-mode)')
    topics_meta = meta.get('topics_with_message_count')
    if not isinstance(topics_meta, list):
        raise bad('topics_with_message_count must be a list')
    topics = {}
    for entry in topics_meta:
        try:
            tm = entry['topic_metadata']
            name, msgtype, fmt = tm['name'], tm['type'], tm['serialization_format']
            count = entry['message_count']
        except (KeyError, TypeError) as err:
            raise bad(f'a topic entry lacks {err}') from err
        if not isinstance(name, str) or not isinstance(msgtype, str) or \
                isinstance(count, bool) or not isinstance(count, int):
            raise bad(f'topic entry {entry!r} has wrong field types')
        if fmt != 'cdr':
            raise BagError(f'bag {directory}: topic {name} is serialised as {fmt!r}, not cdr')
        _check_type(msgtype, f'bag {directory}, topic {name}: ')
        digest = tm.get('type_description_hash') or ''
        if digest and digest != _TYPESTORE.hash_rihs01(msgtype):
            raise BagError(f'bag {directory}: topic {name} has a {msgtype} definition that '
                           f"differs from ROS 2 Jazzy's (type hash {digest} != "
                           f'{_TYPESTORE.hash_rihs01(msgtype)})')
        topics[name] = (msgtype, count)
    custom = meta.get('custom_data') or {}
    if not isinstance(custom, dict):
        raise bad('custom_data must be a mapping')
    return storage, files, topics


def _check_sqlite_size(directory: Path, path: Path) -> None:
    """Refuse a database file shorter than its header says (sqlite reads it silently)."""
    with open(path, 'rb') as fh:
        head = fh.read(100)
    if len(head) < 100 or not head.startswith(b'SQLite format 3\x00'):
        raise BagError(f'bag {directory}: {path.name} is not an sqlite3 database (truncated or '
                       'corrupt header)')
    (page_size,) = struct.unpack_from('>H', head, 16)
    page_size = 65536 if page_size == 1 else page_size
    change, pages, valid_for = struct.unpack_from('>I', head, 24) + \
        struct.unpack_from('>I', head, 28) + struct.unpack_from('>I', head, 92)
    size = path.stat().st_size
    if size % page_size or (change == valid_for and size < pages * page_size):
        raise BagError(f'bag {directory}: the sqlite3 file {path.name} is truncated ({size} '
                       f'bytes, expected {pages * page_size})')


def _open_complete(directory: Path, allow_incomplete: bool) -> _Bag:
    meta = _read_metadata(directory)
    storage, files, topics = _check_metadata(directory, meta)
    custom = {str(k): str(v) for k, v in (meta.get('custom_data') or {}).items()}
    # The storage file on its own: its types must be those of metadata.yaml.
    counts = dict.fromkeys(topics, 0)
    start, end = None, None
    try:
        for f in files:
            with Reader(f) as reader:
                for conn in reader.connections:
                    if conn.topic in topics and topics[conn.topic][0] != conn.msgtype:
                        raise BagError(f'bag {directory}: metadata.yaml says {conn.topic} is '
                                       f'{topics[conn.topic][0]} but {f.name} stores '
                                       f'{conn.msgtype}')
        with Reader(directory) as reader:
            for conn, t, _ in reader.messages():
                counts[conn.topic] = counts.get(conn.topic, 0) + 1
                start = t if start is None else min(start, t)
                end = t if end is None else max(end, t)
    except BagError:
        raise
    except Exception as err:  # ReaderError, apsw errors, struct/OS errors
        raise BagError(f'bag {directory}: the {storage} file is truncated or corrupt '
                       f'({type(err).__name__}: {err})') from err
    for name, (msgtype, expected) in topics.items():
        if counts.get(name, 0) != expected:
            raise BagError(f'bag {directory}: metadata.yaml says {expected} messages on {name} '
                           f'but the {storage} file holds {counts.get(name, 0)}: the bag is '
                           'corrupt or its metadata was edited')
    flag = custom.get(KEY_COMPLETE, 'true')
    complete = flag == 'true'
    if not complete and not allow_incomplete:
        raise BagError(f'bag {directory} is marked incomplete by its recorder: '
                       f'{custom.get(KEY_REASON) or "no reason given"}; pass '
                       'allow_incomplete=True to read it anyway')
    info = BagInfo(path=directory, storage=storage,
                   topics={n: TopicInfo(msgtype=m, count=counts[n])
                           for n, (m, _) in topics.items()},
                   start_ns=start or 0, end_ns=end or 0, custom=custom, complete=complete)
    return _Bag(info=info, partial=False, storage_file=files[0])


# -- killed recordings (.partial)


def _scan_mcap(path: Path) -> tuple[dict[int, tuple[str, str]], list[tuple[int, int, bytes]],
                                    bool]:
    """
    Parse an mcap file record by record, without its summary (a killed writer has none).

    :param path: the .mcap file.
    :return: (channels {id: (topic, msgtype)}, messages [(channel id, log time ns, data)] in
        file order, whether the file ends inside a record).
    :raises BagError: not an mcap file, or a compressed chunk.
    """
    data = path.read_bytes()
    if not data.startswith(_MCAP_MAGIC):
        raise BagError(f'bag {path.parent}: {path.name} is not an mcap file (bad magic)')
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    messages: list[tuple[int, int, bytes]] = []

    def string(buf: bytes, pos: int) -> tuple[str, int]:
        (n,) = struct.unpack_from('<I', buf, pos)
        return buf[pos + 4:pos + 4 + n].decode('utf-8'), pos + 4 + n

    def records(buf: bytes, pos: int, end: int, nested: bool) -> bool:
        """Parse records in buf[pos:end]; return True when cut inside a record."""
        while pos < end:
            if end - pos < 9:
                return True
            op, length = struct.unpack_from('<BQ', buf, pos)
            body = pos + 9
            if body + length > end:
                return True
            if op in (0x02, 0x0F) and not nested:  # footer or data end: the summary follows
                return False
            if op == 0x03:
                (sid,) = struct.unpack_from('<H', buf, body)
                schemas[sid], _ = string(buf, body + 2)
            elif op == 0x04:
                cid, sid = struct.unpack_from('<HH', buf, body)
                topic, _ = string(buf, body + 4)
                channels[cid] = (topic, schemas.get(sid, ''))
            elif op == 0x05:
                cid, _, log_time, _ = struct.unpack_from('<HIQQ', buf, body)
                messages.append((cid, log_time, bytes(buf[body + 22:body + length])))
            elif op == 0x06 and not nested:
                (usize,) = struct.unpack_from('<Q', buf, body + 16)
                compression, pos2 = string(buf, body + 28)
                (csize,) = struct.unpack_from('<Q', buf, pos2)
                if compression:
                    raise BagError(f'bag {path.parent}: {path.name} has {compression!r} '
                                   'compressed chunks, which a killed recording cannot be '
                                   'recovered from here')
                records(buf, pos2 + 8, pos2 + 8 + csize, True)
            pos = body + length
        return False

    truncated = records(data, len(_MCAP_MAGIC), len(data), False)
    return channels, messages, truncated


def _read_sqlite_partial(path: Path) -> tuple[dict[int, tuple[str, str]],
                                              list[tuple[int, int, bytes]]]:
    """Read the committed content of a killed sqlite3 recording (from a copy)."""
    with tempfile.TemporaryDirectory(prefix='auv_attitude_bag_') as tmp:
        copy = Path(tmp) / path.name
        shutil.copyfile(path, copy)
        journal = path.with_name(path.name + '-journal')
        if journal.is_file():
            shutil.copyfile(journal, copy.with_name(copy.name + '-journal'))
        conn = sqlite3.connect(f'file:{copy}', uri=True)
        try:
            channels = {int(i): (n, t) for i, n, t in
                        conn.execute('SELECT id, name, type FROM topics ORDER BY id')}
            messages = [(int(c), int(t), bytes(d)) for c, t, d in conn.execute(
                'SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id')]
        finally:
            conn.close()
    return channels, messages


def _open_partial(directory: Path, allow_incomplete: bool):
    note = _first_line(directory / INCOMPLETE_FILE)
    if not allow_incomplete:
        raise BagError(f'bag {directory} is incomplete: its directory ends in '
                       f'{PARTIAL_SUFFIX!r}, so the recording was killed (or is still running) '
                       f"before it was closed; read_raw('{directory}', allow_incomplete=True) "
                       'reads what was written')
    files = sorted(directory.glob('*.mcap')) + sorted(directory.glob('*.db3'))
    if not files:
        raise BagError(f'bag {directory} is incomplete and holds no .mcap or .db3 file')
    storage_file = files[0]
    if storage_file.stat().st_size == 0:
        raise BagError(f'bag {directory}: storage file {storage_file.name} is empty (0 bytes)')
    try:
        if storage_file.suffix == '.mcap':
            storage = 'mcap'
            channels, messages, _ = _scan_mcap(storage_file)
        else:
            storage = 'sqlite3'
            channels, messages = _read_sqlite_partial(storage_file)
    except BagError:
        raise
    except Exception as err:  # struct, sqlite3, OS and decode errors
        raise BagError(f'bag {directory}: the {storage_file.suffix[1:]} file of this killed '
                       f'recording is unreadable ({type(err).__name__}: {err})') from err
    messages = [m for m in messages if m[0] in channels]
    messages.sort(key=lambda m: m[1])  # stable: file order within equal times
    counts = dict.fromkeys(channels, 0)
    for cid, _, _ in messages:
        counts[cid] += 1
    topics = {}
    for cid, (topic, msgtype) in channels.items():
        _check_type(msgtype, f'bag {directory}, topic {topic}: ')
        prev = topics.get(topic)
        topics[topic] = TopicInfo(msgtype, counts[cid] + (prev.count if prev else 0))
    reason = 'killed while recording (the directory is still ' \
             f'{PARTIAL_SUFFIX!r}); holds what was flushed before'
    info = BagInfo(path=directory, storage=storage, topics=topics,
                   start_ns=messages[0][1] if messages else 0,
                   end_ns=messages[-1][1] if messages else 0,
                   custom={KEY_COMPLETE: 'false', KEY_REASON: reason, 'auv_attitude.note': note},
                   complete=False)
    return _Bag(info=info, partial=True, storage_file=storage_file), channels, messages


def _open(path, allow_incomplete: bool):
    directory = _locate(path)
    if directory.name.endswith(PARTIAL_SUFFIX) and not (directory / 'metadata.yaml').is_file():
        return _open_partial(directory, allow_incomplete)
    if directory.name.endswith(PARTIAL_SUFFIX) and not allow_incomplete:
        raise BagError(f'bag {directory} is incomplete: its writer finished but was killed '
                       'before renaming it; rename it without the suffix, or pass '
                       'allow_incomplete=True')
    return _open_complete(directory, allow_incomplete), None, None


def bag_info(path, *, allow_incomplete: bool = False) -> BagInfo:
    """
    Check a bag and describe it.

    :param path: the bag directory, or its .mcap / .db3 file.
    :param allow_incomplete: accept a bag marked incomplete and a killed ``.partial`` one.
    :return: the bag's topics (type, counts read from the storage), times, custom data and
        completeness.
    :raises BagError: a clear sentence naming the bag and the problem (see the module doc).
    """
    bag, _, _ = _open(path, allow_incomplete)
    return bag.info


def read_raw(path, topics: Iterable[str] | None = None, *,
             allow_incomplete: bool = False) -> Iterator[tuple[str, str, int, bytes]]:
    """
    Read the serialised messages of a bag in bag-time order.

    The bag is checked (:func:`bag_info`) before this returns; errors while iterating (a
    storage file damaged meanwhile) raise :class:`BagError` too.

    :param path: the bag directory, or its .mcap / .db3 file.
    :param topics: topic names to read (a missing leading / is added); None reads all.
    :param allow_incomplete: read a bag marked incomplete, or a killed ``.partial`` one
        (every message flushed before the kill; a partly written last record is dropped).
    :return: iterator of ``(topic, msgtype, t_ns, raw)``, raw being CDR bytes.
    :raises BagError: as :func:`bag_info`, or a requested topic the bag does not have.
    """
    bag, channels, messages = _open(path, allow_incomplete)
    info = bag.info
    wanted = None
    if topics is not None:
        wanted = {t if t.startswith('/') else '/' + t for t in topics}
        missing = sorted(wanted - set(info.topics))
        if missing:
            raise BagError(f'bag {info.path} has no topic {", ".join(missing)}; it has '
                           f'{", ".join(sorted(info.topics)) or "none"}')
    if bag.partial:
        return ((channels[cid][0], channels[cid][1], t, data) for cid, t, data in messages
                if wanted is None or channels[cid][0] in wanted)
    return _iter_complete(info, wanted)


def _iter_complete(info: BagInfo, wanted: set[str] | None):
    try:
        with Reader(info.path) as reader:
            conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
            if not conns:
                return
            for conn, t, data in reader.messages(connections=conns):
                yield conn.topic, conn.msgtype, t, bytes(data)
    except BagError:
        raise
    except Exception as err:  # ReaderError, apsw errors, struct/OS errors
        raise BagError(f'bag {info.path}: reading the {info.storage} file failed; it is '
                       f'truncated or corrupt ({type(err).__name__}: {err})') from err
