# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Copy an incomplete recording into a finished bag that every rosbag2 reader opens.

A killed recorder (SIGKILL, power loss) leaves ``<name>.partial/`` without ``metadata.yaml``
and an mcap file without summary or footer, which rosbags' ``Reader`` and the ``mcap`` package's
seeking reader cannot open (only :func:`~auv_attitude.bags.read_raw` with ``allow_incomplete``
reads it, through :mod:`auv_attitude.bags.recovery`).  The recording itself is never changed:
:func:`recover_bag` writes what it holds into a new bag, closed by
:class:`~auv_attitude.bags.BagWriter` and marked incomplete (``auv_attitude.complete: false``,
the reason saying where it was recovered from and what was dropped).  Each topic keeps the
publishers' offered QoS profiles that the recording holds (reliability and durability, as
:func:`~auv_attitude.bags.parse_qos` writes them), so a transient-local topic stays one.
"""

from __future__ import annotations

from pathlib import Path
import shutil

from auv_attitude.bags.common import (BagError, BagInfo, clip, KEY_COMPLETE, KEY_REASON,
                                      KEY_RECOVERY)
from auv_attitude.bags.reader import bag_info, read_raw
from auv_attitude.bags.writer import BagWriter


def recover_bag(source, out, *, storage: str | None = None) -> BagInfo:
    """
    Write every message an incomplete (or any) bag holds into a new, finished bag.

    :param source: the recording: a ``.partial`` directory, a bag marked incomplete, or any bag.
    :param out: the new bag directory (must not exist).
    :param storage: ``'mcap'`` or ``'sqlite3'`` (default: the recording's).
    :return: the new bag's description (as :func:`bag_info` reads it back).
    :raises BagError: an unreadable recording, an existing output, or an output that cannot
        be written (what was made of it is removed).
    """
    info = bag_info(source, allow_incomplete=True)
    writer = BagWriter(out, storage=storage or info.storage)
    reason = info.custom.get(KEY_REASON, '') or ('complete' if info.complete else 'incomplete')
    note = info.custom.get(KEY_RECOVERY, '')
    try:
        with writer:
            for topic, ti in sorted(info.topics.items()):
                writer.add_topic(topic, ti.msgtype, qos=info.qos.get(topic, ''))
            for topic, _, t_ns, raw in read_raw(info.path, allow_incomplete=True):
                writer.write(topic, t_ns, raw)
            for key, value in info.custom.items():
                if key not in (KEY_COMPLETE, KEY_REASON):
                    writer.set_info(key, value)
            writer.set_info('auv_attitude.recovered_from', str(Path(info.path).absolute()))
            writer.close(complete=False, reason=f'recovered from {info.path}: '
                         + (note or reason))
    except BaseException as err:
        for made in (writer.path, writer.partial):  # neither existed: BagWriter refuses that
            if made.is_dir():
                shutil.rmtree(made, ignore_errors=True)
        if isinstance(err, BagError):
            # The writer's own message says where it closed the bag; that copy is gone now.
            why = writer.failure or clip(str(err), 160)
            raise BagError(f'recover {info.path} -> {writer.path} failed ({why}); the partial '
                           f'copy was removed, so nothing is left at {writer.path}; the '
                           'recording is unchanged') from err
        raise
    return bag_info(writer.path, allow_incomplete=True)
