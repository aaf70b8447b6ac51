# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Write and read rosbag2 bags with rosbags; the only package of auv_attitude that imports rosbags.

The package is split by job: :mod:`~auv_attitude.bags.writer` (:class:`BagWriter`, over the
flushable storage writers of :mod:`~auv_attitude.bags.storage`),
:mod:`~auv_attitude.bags.reader` (:func:`bag_info`, :func:`read_raw`: checking and reading),
:mod:`~auv_attitude.bags.recovery` (killed recordings), :mod:`~auv_attitude.bags.repair`
(:func:`recover_bag`: an incomplete recording copied into a finished bag) and
:mod:`~auv_attitude.bags.common` (errors, results, the message helpers).  Import the names from
here.

**Format.**  A bag is a rosbag2 directory as ROS 2 Jazzy writes it: ``metadata.yaml``
(rosbag2 metadata version 9) next to one storage file, ``<name>.mcap`` (the Jazzy default) or
``<name>.db3`` (sqlite3).  Every topic carries its message definition and its
``type_description_hash`` (RIHS01) from rosbags' ``Stores.ROS2_JAZZY`` typestore (the same
hashes Jazzy's rclpy advertises), serialization ``cdr`` and ``offered_qos_profiles``, so
``ros2 bag info`` / ``ros2 bag play`` and other rosbag2 tools read the bags.  Messages are the
CDR bytes exactly as rclpy serialises them; this package never re-encodes a recorded message.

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
  reads it (the mcap records are read in order with the ``mcap`` package, a record cut by the
  kill is dropped; the sqlite3 database is read from a copy, so its journal rolls back there),
  and :func:`bag_info` says under ``custom['auv_attitude.recovery']`` how many messages were
  recovered and how many bytes dropped.  rosbags' ``Reader`` and the ``mcap`` reader cannot
  open such a directory (no metadata, no footer); :func:`recover_bag` (``auv-attitude
  recover``) copies it into a finished bag, marked incomplete, that they open;
* a storage error while recording (a full disk, a file-size limit) stops the writer at once:
  the storage file is cut back to its last whole record and finished (mcap: a footer without
  summary, which every mcap reader reads in order; sqlite3: the open transaction rolled back),
  ``metadata.yaml`` gets the counts of what the file holds and ``auv_attitude.reason: write
  failed: <cause>``, and the directory is renamed to ``<path>``: a valid bag, marked
  incomplete, that rosbags and mcap readers open.  If even that is refused, ``<path>.partial``
  stays, readable as a killed recording.

A refusal of an incomplete bag is an :class:`IncompleteBagError`; its message names the Python
call that reads the bag anyway, :meth:`IncompleteBagError.hint` the command-line option.

:func:`bag_info` refuses, with a :class:`BagError` naming the bag and the problem, a missing
path, an empty file, a ``.partial`` directory, a missing or malformed ``metadata.yaml``, an
unknown storage, a truncated or corrupt storage file, a message type that is not in the Jazzy
typestore (or whose hash differs from Jazzy's), metadata that disagrees with the storage file,
and (unless ``allow_incomplete``) a bag marked incomplete.  It reads the whole bag to check it
(linear in its size).  Bags without the ``auv_attitude.complete`` key (recorded by other tools)
count as complete.
"""

from __future__ import annotations

from auv_attitude.bags.common import (BagError, BagInfo, clip, deserialize, INCOMPLETE_FILE,
                                      IncompleteBagError, KEY_COMPLETE, KEY_REASON,
                                      KEY_RECOVERY, message_class, METADATA_VERSION, parse_qos,
                                      PARTIAL_SUFFIX, qos_words, serialize, STORAGES, tf_message,
                                      TopicInfo, type_hash)
from auv_attitude.bags.reader import bag_info, read_raw, reading_progress
from auv_attitude.bags.repair import recover_bag
from auv_attitude.bags.writer import BagWriter

__all__ = ['BagError', 'BagInfo', 'BagWriter', 'INCOMPLETE_FILE', 'IncompleteBagError',
           'KEY_COMPLETE', 'KEY_REASON', 'KEY_RECOVERY', 'METADATA_VERSION', 'PARTIAL_SUFFIX',
           'STORAGES', 'TopicInfo', 'bag_info', 'clip', 'deserialize', 'message_class',
           'parse_qos', 'qos_words', 'read_raw', 'reading_progress', 'recover_bag', 'serialize',
           'tf_message', 'type_hash']
