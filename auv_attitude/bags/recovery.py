# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Recover what a killed recording wrote: a ``<name>.partial`` directory without ``metadata.yaml``.

mcap: a killed writer leaves a file without summary and footer, possibly cut inside its last
record.  It is read from the start with the ``mcap`` package's ``StreamReader`` (it needs no
summary).  Every record read whole is kept; a record cut by the kill is dropped (for a chunk:
all the messages of that chunk, one flush of :class:`~auv_attitude.bags.BagWriter`), and
:func:`recover` says how many messages it found and how many bytes it dropped.  Chunks may be
compressed (zstd, lz4), as other mcap writers make them.

sqlite3: the database is read from a copy (with its rollback journal, if any), so the
transaction that was open at the kill rolls back there and the committed messages remain; the
files of the recording are not changed.
"""

from __future__ import annotations

import dataclasses
import errno
import os
from pathlib import Path
import shutil
import sqlite3
import struct
import tempfile

from auv_attitude.bags.common import (BagError, BagInfo, check_type, first_line,
                                      INCOMPLETE_FILE, KEY_COMPLETE, KEY_REASON, KEY_RECOVERY,
                                      PARTIAL_SUFFIX, qos_words_of_text, TopicInfo)
from mcap.data_stream import RecordBuilder
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, DataEnd, Footer, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC

#: (channel id, bag time ns, CDR bytes), in file order.
_Raw = tuple[int, int, bytes]


@dataclasses.dataclass(frozen=True)
class Recovered:
    """What :func:`recover` read from a killed recording."""

    info: BagInfo                                  #: as :func:`bag_info` describes it
    messages: list[tuple[str, str, int, bytes]]    #: (topic, msgtype, t_ns, raw), time order


class _CountingReader:
    """A binary file for ``StreamReader`` that counts bytes and notices a read cut by EOF."""

    def __init__(self, fh) -> None:
        self._fh = fh
        self.pos = 0        #: bytes read so far
        self.short = False  #: whether a read got fewer bytes than asked (the end of the file)

    def read(self, size: int = -1) -> bytes:
        data = self._fh.read(size)
        self.pos += len(data)
        if size > 0 and len(data) < size:
            self.short = True
        return data


#: Largest uncompressed size an mcap chunk may declare, bytes (writers make chunks of about
#: 1 MiB; ours flush every 0.5 s).
MAX_CHUNK_BYTES = 256 * 2 ** 20
#: Largest ratio of a chunk's declared uncompressed size to its compressed records.
MAX_CHUNK_RATIO = 200
_CHUNK_OPCODE = 0x06


def check_chunks(path: Path) -> None:
    """
    Refuse an mcap file whose chunks declare more than they can hold, before any is read.

    The top-level records are walked by their length fields (the bodies are skipped, not
    read); each Chunk's ``uncompressed_size`` must be at most :data:`MAX_CHUNK_BYTES`, at most
    :data:`MAX_CHUNK_RATIO` times its compressed records, and equal to them when the chunk is
    not compressed.  A decompression bomb (a few KB that claim GiB) is refused in one line
    before anything is allocated or decompressed.  A record cut by the end of the file ends the
    walk (a killed recording).

    :param path: the .mcap file.
    :raises BagError: naming the chunk's offset and what it declares.
    """
    size = path.stat().st_size
    with open(path, 'rb') as fh:
        fh.seek(8)  # the magic
        pos = 8
        while pos + 9 <= size:
            head = fh.read(9)
            if len(head) < 9:
                return
            opcode, length = head[0], struct.unpack_from('<Q', head, 1)[0]
            body = pos + 9
            if length > size - body:
                return  # cut by the end of the file (or corrupt: the reader says which)
            if opcode == _CHUNK_OPCODE and length >= 36:
                fixed = fh.read(32)
                declared = struct.unpack_from('<Q', fixed, 16)[0]
                name_len = struct.unpack_from('<I', fixed, 28)[0]
                if name_len > 64 or 32 + name_len + 8 > length:
                    raise BagError(f'bag {path.parent}: {path.name}: the chunk at byte {pos} '
                                   'is corrupt (its compression name does not fit)')
                compression = fh.read(name_len).decode('utf-8', 'replace')
                stored = struct.unpack('<Q', fh.read(8))[0]
                limit = (stored if not compression else
                         min(MAX_CHUNK_BYTES, MAX_CHUNK_RATIO * max(stored, 1)))
                if declared > limit or (compression and declared > MAX_CHUNK_BYTES):
                    raise BagError(
                        f'bag {path.parent}: {path.name}: the chunk at byte {pos} declares '
                        f'{declared} uncompressed bytes from {stored} '
                        f'{compression or "uncompressed"} bytes (at most {limit} are taken, '
                        f'{MAX_CHUNK_RATIO}x and {MAX_CHUNK_BYTES // 2 ** 20} MiB); refused '
                        'before decompressing (a damaged file or a decompression bomb)')
            pos = body + length
            fh.seek(pos)


def _scan_mcap(path: Path, *, keep: bool = True, qos: dict | None = None
               ) -> tuple[dict[int, tuple[str, str]], list[_Raw], list[int], bool]:
    """
    Read the channels and messages of an mcap file from its start, without its summary.

    :param path: the .mcap file.
    :param keep: keep the message bytes (else each message is ``(channel, time, b'')``).
    :param qos: filled with {channel id: offered QoS words} when given.
    :return: (channels {id: (topic, msgtype)}, messages, the offsets just after each record
        read whole (the header's first), whether the data section was closed: a DataEnd or
        Footer record was read).
    :raises BagError: not an mcap file, or records that are corrupt (not merely cut).
    """
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    messages: list[_Raw] = []
    ends: list[int] = []
    check_chunks(path)  # before the reader decompresses anything
    with open(path, 'rb') as fh:
        src = _CountingReader(fh)
        try:
            for record in StreamReader(src).records:
                if src.short:  # read up to the end of the file (StreamReader raises there too)
                    break
                if not ends or ends[-1] != src.pos:
                    ends.append(src.pos)
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ''))
                    if qos is not None:
                        qos[record.id] = qos_words_of_text(
                            (record.metadata or {}).get('offered_qos_profiles', ''))
                elif isinstance(record, Message):
                    messages.append((record.channel_id, record.log_time,
                                     bytes(record.data) if keep else b''))
                elif isinstance(record, (DataEnd, Footer)):  # the summary follows: not killed
                    return channels, messages, ends, True
        except (EndOfFile, McapError, struct.error, UnicodeDecodeError, ValueError) as err:
            whole = ends[-1] if ends else 0
            if isinstance(err, EndOfFile) or src.short:
                pass  # the end of the file cut a record
            elif src.pos <= 8:
                raise BagError(f'bag {path.parent}: {path.name} is not an mcap file '
                               f'({type(err).__name__}: {err})') from err
            else:
                raise BagError(f'bag {path.parent}: {path.name} of this killed recording is '
                               f'corrupt after byte {whole} ({type(err).__name__}: {err})'
                               ) from err
    if not ends or ends[0] < 8:
        raise BagError(f'bag {path.parent}: {path.name} is not an mcap file (it has no '
                       'complete mcap header)')
    return channels, messages, ends, False


def _read_mcap(path: Path, qos: dict | None = None
               ) -> tuple[dict[int, tuple[str, str]], list[_Raw], int]:
    """
    Read the channels and messages of an mcap file without using its summary.

    :param path: the .mcap file.
    :param qos: filled with {channel id: offered QoS words} when given.
    :return: (channels {id: (topic, msgtype)}, messages, bytes dropped at the end: the part
        of a record cut by the end of the file, 0 when the file ends after a whole record or
        its data section was closed).
    :raises BagError: not an mcap file, or records that are corrupt (not merely cut).
    """
    size = path.stat().st_size
    channels, messages, ends, closed = _scan_mcap(path, qos=qos)
    return channels, messages, 0 if closed else size - ends[-1]


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _has_footer(path: Path) -> bool:
    """Return whether an mcap file ends with a Footer record and the closing magic."""
    size = path.stat().st_size
    if size < 8 + 37:
        return False
    with open(path, 'rb') as fh:
        fh.seek(size - 37)
        tail = fh.read(37)
    return tail[:9] == b'\x02\x14' + bytes(7) and tail[-8:] == MCAP0_MAGIC


#: What :func:`finish_mcap` appends: DataEnd and a Footer without summary (no CRCs), and the
#: closing magic; a reader that finds no summary reads the records in order.
_TAIL = DataEnd(data_section_crc=0), Footer(summary_start=0, summary_offset_start=0,
                                            summary_crc=0)


def finish_mcap(path: Path) -> tuple[int, dict[int, tuple[str, str]], list[_Raw]]:
    """
    Close an unfinished mcap file in place so that every mcap reader opens it.

    The part of a record cut by the end of the file is removed, and a DataEnd record, a
    Footer without summary and the closing magic are appended: seeking readers (rosbags'
    ``Reader``, ``mcap.reader.make_reader``) then read the records in order.  When the file
    system refuses the few bytes of the tail (a full disk, a file-size limit), whole records
    are dropped from the end until it fits.

    :param path: the .mcap file of a killed or failed writer (nothing else may write it).
    :return: (bytes of records dropped: the cut one and any dropped to make room, the
        channels and the messages the file holds now, without their bytes).
    :raises BagError: not an mcap file, corrupt records, or the tail cannot be written even
        after the header alone.
    """
    size = path.stat().st_size
    channels, messages, ends, closed = _scan_mcap(path, keep=False)
    if closed:
        if _has_footer(path):
            return 0, channels, messages
        ends = ends[:-1]  # a summary cut short: the DataEnd and all after it are written anew
    builder = RecordBuilder()
    for record in _TAIL:
        record.write(builder)
    tail = builder.end() + MCAP0_MAGIC
    fd = os.open(path, os.O_WRONLY)
    error = None
    try:
        for end in reversed(ends):
            try:
                os.ftruncate(fd, end)
                os.lseek(fd, end, os.SEEK_SET)
                _write_all(fd, tail)
                os.fsync(fd)
            except OSError as err:
                if err.errno not in (errno.EFBIG, errno.ENOSPC, errno.EDQUOT):
                    raise
                error = err
                continue
            break
        else:
            os.ftruncate(fd, ends[-1])
            raise BagError(f'bag {path.parent}: {path.name} cannot be closed: even the '
                           f'{len(tail)} bytes of its tail cannot be written '
                           f'({error.strerror})')
    finally:
        os.close(fd)
    channels, messages, _, _ = _scan_mcap(path, keep=False)
    return size - end, channels, messages


def _read_sqlite(path: Path, qos: dict | None = None
                 ) -> tuple[dict[int, tuple[str, str]], list[_Raw]]:
    """
    Read the committed content of a killed sqlite3 recording (from a copy).

    :param path: the .db3 file.
    :param qos: filled with {topic id: offered QoS words} when given.
    :return: (channels {id: (topic, msgtype)}, messages).
    :raises BagError: a topic row without a name or a type (NULL).
    """
    with tempfile.TemporaryDirectory(prefix='auv_attitude_bag_') as tmp:
        copy = Path(tmp) / path.name
        shutil.copyfile(path, copy)
        journal = path.with_name(path.name + '-journal')
        if journal.is_file():
            shutil.copyfile(journal, copy.with_name(copy.name + '-journal'))
        conn = sqlite3.connect(f'file:{copy}', uri=True)
        try:
            rows = conn.execute('SELECT id, name, type, offered_qos_profiles FROM topics '
                                'ORDER BY id').fetchall()
            for i, n, t, _ in rows:
                if not isinstance(n, str) or not n or not isinstance(t, str) or not t:
                    raise BagError(f'bag {path.parent}: topic {i!r} of {path.name} has no '
                                   f'{"name" if not isinstance(n, str) or not n else "type"} '
                                   '(NULL or empty): the database is damaged')
            channels = {int(i): (n, t) for i, n, t, _ in rows}
            if qos is not None:
                qos.update({int(i): qos_words_of_text(text) for i, _, _, text in rows})
            messages = [(int(c), int(t), bytes(d)) for c, t, d in conn.execute(
                'SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id')]
        finally:
            conn.close()
    return channels, messages


def recover(directory: Path) -> Recovered:
    """
    Read every message a killed recording flushed, and describe what was found.

    :param directory: a ``<name>.partial`` bag directory without ``metadata.yaml``.
    :return: the bag's description (``complete`` False, ``custom`` saying that it was killed
        and, under ``auv_attitude.recovery``, how many messages were recovered and how many
        bytes were dropped) and its messages in bag-time order.
    :raises BagError: no or an empty storage file, an unreadable or corrupt one, or a message
        type that is not in the Jazzy typestore.
    """
    files = sorted(directory.glob('*.mcap')) + sorted(directory.glob('*.db3'))
    if not files:
        raise BagError(f'bag {directory} is incomplete and holds no .mcap or .db3 file')
    storage_file = files[0]
    if storage_file.stat().st_size == 0:
        raise BagError(f'bag {directory}: storage file {storage_file.name} is empty (0 bytes)')
    try:
        qos: dict[int, str] = {}
        if storage_file.suffix == '.mcap':
            storage = 'mcap'
            channels, messages, dropped = _read_mcap(storage_file, qos)
        else:
            storage = 'sqlite3'
            channels, messages = _read_sqlite(storage_file, qos)
            dropped = 0
    except BagError:
        raise
    except Exception as err:  # sqlite3, OS and decode errors
        raise BagError(f'bag {directory}: the {storage_file.suffix[1:]} file of this killed '
                       f'recording is unreadable ({type(err).__name__}: {err})') from err
    messages = [m for m in messages if m[0] in channels]
    messages.sort(key=lambda m: m[1])  # stable: file order within equal times
    counts = dict.fromkeys(channels, 0)
    for cid, _, _ in messages:
        counts[cid] += 1
    topics: dict[str, TopicInfo] = {}
    for cid, (topic, msgtype) in channels.items():
        check_type(msgtype, f'bag {directory}, topic {topic}: ')
        prev = topics.get(topic)
        topics[topic] = TopicInfo(msgtype, counts[cid] + (prev.count if prev else 0))
    reason = 'killed while recording (the directory is still ' \
             f'{PARTIAL_SUFFIX!r}); holds what was flushed before'
    if storage == 'mcap':
        end = (f'the last {dropped} bytes, a record cut by the kill, were dropped' if dropped
               else 'the file ends after a whole record')
        recovery = f'{len(messages)} messages recovered from {storage_file.name}; {end}'
    else:
        recovery = (f'{len(messages)} messages recovered from the committed transactions of '
                    f'{storage_file.name}; an uncommitted one was rolled back (in a copy)')
    info = BagInfo(path=directory, storage=storage, topics=topics,
                   start_ns=messages[0][1] if messages else 0,
                   end_ns=messages[-1][1] if messages else 0,
                   custom={KEY_COMPLETE: 'false', KEY_REASON: reason, KEY_RECOVERY: recovery,
                           'auv_attitude.note': first_line(directory / INCOMPLETE_FILE)},
                   complete=False,
                   qos={topic: qos.get(cid, '') for cid, (topic, _) in channels.items()})
    return Recovered(info=info, messages=[(channels[c][0], channels[c][1], t, data)
                                          for c, t, data in messages])
