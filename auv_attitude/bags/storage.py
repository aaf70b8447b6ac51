# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The storage files of a bag, written so that they can be flushed while recording.

rosbags' :class:`rosbags.rosbag2.Writer` writes the rosbag2 layer (connections, message
definitions and RIHS01 hashes, serialised QoS, ``metadata.yaml``); the storage file underneath
it is written by a *storage writer*, an object with the methods of rosbags' ``StorageWriter``
protocol (``path``, ``add_msgtype``, ``add_connection``, ``write``, ``close``, ``abort``) that
``Writer`` picks from its ``STORAGE_PLUGINS`` mapping.  rosbags' own storage writers keep the
messages in memory until a chunk is full (mcap) or until ``close`` (sqlite3, one transaction),
and they have no flush, so a killed recorder would lose everything not yet written.  The two
writers here add :meth:`~McapStorage.flush`:

* :class:`McapStorage` writes the mcap file with the ``mcap`` package's ``Writer`` (profile
  ``ros2``, uncompressed chunks, ``offered_qos_profiles`` channel metadata, the ``rosbag2``
  metadata record), whose ``flush`` closes the pending chunk and writes it out;
* :class:`Sqlite3Storage` writes the rosbag2 sqlite3 tables (schema version 4) with the
  sqlite3 standard library; ``flush`` commits the open transaction.

Both name the storage file after the final bag (``<name>.mcap`` inside ``<name>.partial/``),
so renaming the directory at close leaves ``metadata.yaml`` right.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
import sqlite3
from typing import BinaryIO

from auv_attitude.bags.common import EXTENSIONS, final_name
from auv_attitude.bags.recovery import finish_mcap
from mcap.writer import CompressionType, Writer as McapWriter
from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinitionFormat
from rosbags.rosbag2 import CompressionMode, StoragePlugin, Writer, WriterError

#: Messages are gathered into chunks of at most this many bytes between flushes.
CHUNK_SIZE = 2 ** 20

#: What a storage writer's ``salvage`` returns: ({topic: messages the file holds}, first and
#: last bag time of them, ns; 0 and 0 without messages).
Salvaged = tuple[dict[str, int], int, int]


def _summed(rows) -> Salvaged:
    """Return :data:`Salvaged` from (topic, count, first time, last time) rows."""
    counts: dict[str, int] = {}
    start, end = None, None
    for topic, count, t0, t1 in rows:
        counts[topic] = counts.get(topic, 0) + int(count)
        if count:
            start = t0 if start is None else min(start, t0)
            end = t1 if end is None else max(end, t1)
    return counts, start or 0, end or 0


# The tables of a rosbag2 sqlite3 bag, schema version 4 (message definitions and type hashes),
# as rosbags' reader and ``ros2 bag`` read them.
_SQLITE_SCHEMA = """
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
                      metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
                    type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
                                 encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL,
                                 type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                      timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema(schema_version, ros_distro) VALUES (4, 'jazzy');
"""


def _storage_file(directory: Path, compression: CompressionMode, storage: str) -> Path:
    """Return ``<directory>/<bag name>.<ext>``, refusing compression and an existing file."""
    if compression != CompressionMode.NONE:
        raise WriterError(f'bag {directory}: compressed {storage} bags are not written here')
    path = directory / f'{final_name(directory)}{EXTENSIONS[storage]}'
    if path.exists():
        raise WriterError(f'{path} exists already, not overwriting')
    return path


def _encoding(connection: Connection) -> str:
    return 'ros2idl' if connection.msgdef.format == MessageDefinitionFormat.IDL else 'ros2msg'


def _serialization(connection: Connection) -> str:
    ext = connection.ext
    return ext.serialization_format if isinstance(ext, ConnectionExtRosbag2) else 'cdr'


class McapStorage:
    """An mcap storage writer for rosbags' ``Writer`` that can flush."""

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        """
        Create ``<path>/<bag name>.mcap`` and write its header.

        :param path: the bag directory (``<name>.partial``).
        :param compression: rosbags' compression mode; only none is supported.
        :raises WriterError: on a compression mode, or an existing file.
        """
        self.path = _storage_file(path, compression, 'mcap')
        self._file: BinaryIO = open(self.path, 'xb')
        self._mcap = McapWriter(self._file, chunk_size=CHUNK_SIZE,
                                compression=CompressionType.NONE)
        self._mcap.start(profile='ros2')
        self._file.flush()  # the header is on disk: a kill leaves an mcap file, not 0 bytes
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, int] = {}

    def add_msgtype(self, connection: Connection) -> None:
        """
        Add the schema (message definition) of a connection's type.

        :param connection: the rosbags connection.
        """
        self._schemas[connection.msgtype] = self._mcap.register_schema(
            connection.msgtype, _encoding(connection), connection.msgdef.data.encode())

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        """
        Add a channel.

        :param connection: the rosbags connection (its type was added).
        :param offered_qos_profiles: the QoS profiles, serialised as rosbag2 does.
        """
        self._channels[connection.id] = self._mcap.register_channel(
            connection.topic, _serialization(connection), self._schemas[connection.msgtype],
            {'offered_qos_profiles': offered_qos_profiles})

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        """
        Write one message (into the pending chunk).

        :param connection: the connection.
        :param timestamp: bag time, ns (log and publish time of the mcap message).
        :param data: the serialised message.
        """
        self._mcap.add_message(self._channels[connection.id], timestamp, bytes(data),
                               timestamp)

    def flush(self) -> None:
        """Write the pending chunk and its message index out to the operating system."""
        self._mcap.flush()

    def close(self, version: int, metadata: str) -> None:
        """
        Write the pending chunk, the ``rosbag2`` metadata record, the summary and the footer.

        :param version: rosbag2 metadata version (it is inside ``metadata``).
        :param metadata: ``metadata.yaml``'s bag information, serialised by rosbags.
        """
        del version
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': metadata})
        self._mcap.finish()
        self._file.close()

    def abort(self) -> None:
        """Close the file as it is (readable as a killed recording)."""
        self._file.close()

    def salvage(self) -> Salvaged:
        """
        After a write error: close the file as it is, then finish it so readers open it.

        What the failed write left unwritten is dropped; the record it cut is removed and a
        footer without summary is appended (:func:`~auv_attitude.bags.recovery.finish_mcap`).

        :return: what the file holds now.
        :raises BagError: when the file cannot be finished (see ``finish_mcap``).
        """
        with contextlib.suppress(OSError, ValueError):  # the failed write's bytes, again
            self._file.close()
        _, channels, messages = finish_mcap(self.path)
        rows = {}
        for cid, t, _ in messages:
            topic = channels.get(cid, ('', ''))[0]
            n, t0, t1 = rows.get(topic, (0, t, t))
            rows[topic] = (n + 1, min(t0, t), max(t1, t))
        return _summed((topic, *row) for topic, row in rows.items())


class Sqlite3Storage:
    """An sqlite3 storage writer for rosbags' ``Writer`` that can flush."""

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        """
        Create ``<path>/<bag name>.db3`` with the rosbag2 tables (committed).

        :param path: the bag directory (``<name>.partial``).
        :param compression: rosbags' compression mode; only none is supported.
        :raises WriterError: on a compression mode, or an existing file.
        """
        self.path = _storage_file(path, compression, 'sqlite3')
        self._conn = sqlite3.connect(f'file:{self.path}', uri=True)
        self._conn.executescript(_SQLITE_SCHEMA)

    def add_msgtype(self, connection: Connection) -> None:
        """
        Add the message definition of a connection's type.

        :param connection: the rosbags connection.
        """
        self._conn.execute(
            'INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, '
            'type_description_hash) VALUES(?, ?, ?, ?)',
            (connection.msgtype, _encoding(connection), connection.msgdef.data,
             connection.digest))

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        """
        Add a topic.

        :param connection: the rosbags connection.
        :param offered_qos_profiles: the QoS profiles, serialised as rosbag2 does.
        """
        self._conn.execute('INSERT INTO topics VALUES(?, ?, ?, ?, ?, ?)',
                           (connection.id, connection.topic, connection.msgtype,
                            _serialization(connection), offered_qos_profiles,
                            connection.digest))
        self._conn.commit()  # a topic is in the file from now on, even if a later write fails

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        """
        Insert one message (in the open transaction).

        :param connection: the connection.
        :param timestamp: bag time, ns.
        :param data: the serialised message.
        """
        self._conn.execute('INSERT INTO messages (topic_id, timestamp, data) VALUES(?, ?, ?)',
                           (connection.id, timestamp, bytes(data)))

    def flush(self) -> None:
        """Commit the open transaction."""
        self._conn.commit()

    def close(self, version: int, metadata: str) -> None:
        """
        Store the serialised metadata, commit and close.

        :param version: rosbag2 metadata version.
        :param metadata: ``metadata.yaml``'s bag information, serialised by rosbags.
        """
        self._conn.execute('INSERT INTO metadata(metadata_version, metadata) VALUES(?, ?)',
                           (version, metadata))
        self._conn.commit()
        self._conn.close()

    def abort(self) -> None:
        """Roll the open transaction back and close (what was committed stays)."""
        try:
            self._conn.rollback()
        finally:
            self._conn.close()

    def salvage(self) -> Salvaged:
        """
        After a write error: roll the open transaction back, close, count what was committed.

        :return: what the database holds (its committed transactions).
        """
        with contextlib.suppress(sqlite3.Error):
            self.abort()
        conn = sqlite3.connect(f'file:{self.path}?mode=ro', uri=True)
        try:
            return _summed(conn.execute(
                'SELECT topics.name, COUNT(messages.id), MIN(messages.timestamp), '
                'MAX(messages.timestamp) FROM messages JOIN topics ON messages.topic_id = '
                'topics.id GROUP BY topics.name'))
        finally:
            conn.close()


class RosbagsWriter(Writer):
    """rosbags' rosbag2 ``Writer`` with the storage writers above."""

    STORAGE_PLUGINS = {StoragePlugin.MCAP: McapStorage, StoragePlugin.SQLITE3: Sqlite3Storage}


#: rosbags' storage plugin of each storage name.
PLUGINS = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
