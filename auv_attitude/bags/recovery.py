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
from pathlib import Path
import shutil
import sqlite3
import struct
import tempfile

from auv_attitude.bags.common import (BagError, BagInfo, check_type, first_line,
                                      INCOMPLETE_FILE, KEY_COMPLETE, KEY_REASON, KEY_RECOVERY,
                                      PARTIAL_SUFFIX, TopicInfo)
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, DataEnd, Footer, Message, Schema
from mcap.stream_reader import StreamReader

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


def _read_mcap(path: Path) -> tuple[dict[int, tuple[str, str]], list[_Raw], int]:
    """
    Read the channels and messages of an mcap file without using its summary.

    :param path: the .mcap file.
    :return: (channels {id: (topic, msgtype)}, messages, bytes dropped at the end: the part
        of a record cut by the end of the file, 0 when the file ends after a whole record).
    :raises BagError: not an mcap file, or records that are corrupt (not merely cut).
    """
    size = path.stat().st_size
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    messages: list[_Raw] = []
    with open(path, 'rb') as fh:
        src = _CountingReader(fh)
        whole = 0  # offset just after the last record read whole
        try:
            for record in StreamReader(src).records:
                if src.short:  # read up to the end of the file (StreamReader raises there too)
                    break
                whole = src.pos
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, schemas.get(record.schema_id, ''))
                elif isinstance(record, Message):
                    messages.append((record.channel_id, record.log_time, bytes(record.data)))
                elif isinstance(record, (DataEnd, Footer)):  # the summary follows: not killed
                    return channels, messages, 0
        except (EndOfFile, McapError, struct.error, UnicodeDecodeError, ValueError) as err:
            if isinstance(err, EndOfFile) or src.short:
                pass  # the end of the file cut a record
            elif src.pos <= 8:
                raise BagError(f'bag {path.parent}: {path.name} is not an mcap file '
                               f'({type(err).__name__}: {err})') from err
            else:
                raise BagError(f'bag {path.parent}: {path.name} of this killed recording is '
                               f'corrupt after byte {whole} ({type(err).__name__}: {err})'
                               ) from err
    if whole < 8:
        raise BagError(f'bag {path.parent}: {path.name} is not an mcap file (it has no '
                       'complete mcap header)')
    return channels, messages, size - whole


def _read_sqlite(path: Path) -> tuple[dict[int, tuple[str, str]], list[_Raw]]:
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
        if storage_file.suffix == '.mcap':
            storage = 'mcap'
            channels, messages, dropped = _read_mcap(storage_file)
        else:
            storage = 'sqlite3'
            channels, messages = _read_sqlite(storage_file)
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
                   complete=False)
    return Recovered(info=info, messages=[(channels[c][0], channels[c][1], t, data)
                                          for c, t, data in messages])
