# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Check and read rosbag2 bags with rosbags' ``Reader``: :func:`bag_info` and :func:`read_raw`.

A finished bag is checked field by field (``metadata.yaml`` against what rosbag2 needs, and
against the storage file, which is read whole); a killed recording (``<name>.partial``
without ``metadata.yaml``) is read by :mod:`auv_attitude.bags.recovery`.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
from pathlib import Path
import struct
from typing import Iterable, Iterator

from auv_attitude.bags.common import (BagError, BagInfo, check_type, clip, EXTENSIONS,
                                      first_line, INCOMPLETE_FILE, IncompleteBagError,
                                      KEY_COMPLETE, KEY_REASON, PARTIAL_SUFFIX, qos_words,
                                      STORAGES, TopicInfo, TYPESTORE)
from auv_attitude.bags.recovery import check_chunks, recover
from rosbags.rosbag2 import Reader
import yaml

#: (topic, msgtype, bag time ns, CDR bytes), what :func:`read_raw` yields.
RawMessage = tuple[str, str, int, bytes]
#: Called with (what, messages so far, messages in the bag) every few thousand messages while
#: a bag is checked or read; set with :func:`reading_progress` (None: silent).
_PROGRESS: contextvars.ContextVar = contextvars.ContextVar('bag_reading_progress', default=None)
_PROGRESS_EVERY = 4096


@contextlib.contextmanager
def reading_progress(callback):
    """
    Report the progress of every bag check and read in this context.

    :param callback: called as ``callback(what, done, total)`` every few thousand messages;
        ``what`` is ``'checking'`` or ``'reading'``.
    :return: a context manager.
    """
    token = _PROGRESS.set(callback)
    try:
        yield
    finally:
        _PROGRESS.reset(token)


def _locate(path) -> Path:
    """Return the bag directory for a bag directory or its storage file."""
    p = Path(path)
    try:
        p.stat()
    except OSError as err:
        if p.is_symlink():  # a loop (ELOOP) or a link to nothing
            raise BagError(f'bag {p} is a symbolic link that does not resolve '
                           f'({err.strerror or type(err).__name__}: it points to '
                           f'{clip(repr(os.readlink(p)), 100)})') from None
    if not p.exists():
        partial = p.with_name(p.name + PARTIAL_SUFFIX)
        if partial.is_dir():
            raise IncompleteBagError(f'bag {p} does not exist, but {partial} does: that '
                                     'recording was killed before it was closed (or is still '
                                     'running)', path=p, read=partial)
        raise BagError(f'bag {p} does not exist')
    if p.is_file():
        if p.stat().st_size == 0:
            raise BagError(f'bag {p} is an empty file (0 bytes): nothing was recorded in it')
        if p.suffix not in EXTENSIONS.values():
            raise BagError(f'bag {p} is not a rosbag2 bag: expected a bag directory or its '
                           '.mcap / .db3 file')
        return p.parent
    return p


def _read_metadata(directory: Path) -> dict:
    meta_path = directory / 'metadata.yaml'
    if not meta_path.is_file():
        note = directory / INCOMPLETE_FILE
        hint = f' ({INCOMPLETE_FILE} says: {first_line(note)})' if note.is_file() else ''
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


def _check_metadata(directory: Path, meta: dict) -> tuple[str, list[Path], dict[str, tuple]]:
    """Check the fields rosbag2 needs; return storage, files and {topic: (type, count)}."""
    def bad(what: str) -> BagError:
        return BagError(f'bag {directory}: metadata.yaml is not valid rosbag2 metadata: {what}')

    version = meta.get('version')
    if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= 9:
        raise bad(f'version {clip(repr(version), 60)} (expected 1 to 9)')
    storage = meta.get('storage_identifier')
    if storage not in STORAGES:
        raise BagError(f'bag {directory}: unknown storage {clip(repr(storage), 60)} in '
                       f'metadata.yaml; expected one of {", ".join(STORAGES)}')
    rel = meta.get('relative_file_paths')
    if not isinstance(rel, list) or not rel or not all(isinstance(x, str) for x in rel):
        raise bad('relative_file_paths must list the storage files')
    files = [directory / Path(x).name for x in rel]
    for f in files:
        if not f.is_file():
            raise BagError(f'bag {directory}: storage file {clip(f.name, 100)} named in '
                           'metadata.yaml is missing')
        if f.stat().st_size == 0:
            raise BagError(f'bag {directory}: storage file {f.name} is empty (0 bytes)')
        if storage == 'sqlite3':
            _check_sqlite_size(directory, f)
        else:
            check_chunks(f)  # declared sizes, before rosbags decompresses a chunk
    if meta.get('compression_mode') not in (None, '', 'none', 'NONE'):
        raise BagError(f'bag {directory}: compression mode '
                       f'{clip(repr(meta.get("compression_mode")), 60)} is not supported '
                       '(record without --compression-mode)')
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
            raise bad(f'topic entry {clip(repr(entry), 100)} has wrong field types')
        if fmt != 'cdr':
            raise BagError(f'bag {directory}: topic {clip(name, 100)} is serialised as '
                           f'{clip(repr(fmt), 60)}, not cdr')
        check_type(msgtype, f'bag {directory}, topic {clip(name, 100)}: ')
        digest = tm.get('type_description_hash') or ''
        if digest and digest != TYPESTORE.hash_rihs01(msgtype):
            raise BagError(f'bag {directory}: topic {name} has a {msgtype} definition that '
                           f"differs from ROS 2 Jazzy's (type hash {clip(digest, 80)} != "
                           f'{TYPESTORE.hash_rihs01(msgtype)})')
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


def _open_complete(directory: Path, allow_incomplete: bool) -> BagInfo:
    meta = _read_metadata(directory)
    storage, files, topics = _check_metadata(directory, meta)
    custom = {str(k): str(v) for k, v in (meta.get('custom_data') or {}).items()}
    # The storage file on its own: its types must be those of metadata.yaml.
    counts = dict.fromkeys(topics, 0)
    start, end = None, None
    qos = dict.fromkeys(topics, '')
    try:
        for f in files:
            with Reader(f) as reader:
                for conn in reader.connections:
                    if conn.topic in qos and not qos[conn.topic]:
                        qos[conn.topic] = qos_words(
                            getattr(conn.ext, 'offered_qos_profiles', None))
                    if conn.topic in topics and topics[conn.topic][0] != conn.msgtype:
                        raise BagError(f'bag {directory}: metadata.yaml says {conn.topic} is '
                                       f'{topics[conn.topic][0]} but {f.name} stores '
                                       f'{conn.msgtype}')
        tell = _PROGRESS.get()
        total = sum(c for _, c in topics.values())
        with Reader(directory) as reader:
            for k, (conn, t, _) in enumerate(reader.messages()):
                if tell is not None and not k % _PROGRESS_EVERY:
                    tell('checking', k, total)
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
        raise IncompleteBagError(f'bag {directory} is marked incomplete by its recorder: '
                                 f'{clip(custom.get(KEY_REASON) or "no reason given")}',
                                 path=directory)
    info = BagInfo(path=directory, storage=storage,
                   topics={n: TopicInfo(msgtype=m, count=counts[n])
                           for n, (m, _) in topics.items()},
                   start_ns=start or 0, end_ns=end or 0, custom=custom, complete=complete,
                   qos=qos)
    return info


def _open(path, allow_incomplete: bool) -> tuple[BagInfo, list[RawMessage] | None]:
    """Return a checked bag's description, and the messages of a killed recording."""
    directory = _locate(path)
    if directory.name.endswith(PARTIAL_SUFFIX) and not (directory / 'metadata.yaml').is_file():
        if not allow_incomplete:
            raise IncompleteBagError(f'bag {directory} is incomplete: its directory ends in '
                                     f'{PARTIAL_SUFFIX!r}, so the recording was killed (or is '
                                     'still running) before it was closed', path=directory)
        recovered = recover(directory)
        return recovered.info, recovered.messages
    if directory.name.endswith(PARTIAL_SUFFIX) and not allow_incomplete:
        meta = _read_metadata(directory)
        reason = str((meta.get('custom_data') or {}).get(KEY_REASON, '')) \
            if isinstance(meta.get('custom_data'), dict) else ''
        why = (f'its writer closed it ({clip(reason)}) but did not rename it' if reason else
               'its writer finished but was killed before renaming it')
        raise IncompleteBagError(f'bag {directory} is incomplete: {why}', path=directory)
    return _open_complete(directory, allow_incomplete), None


def bag_info(path, *, allow_incomplete: bool = False) -> BagInfo:
    """
    Check a bag and describe it.

    :param path: the bag directory, or its .mcap / .db3 file.
    :param allow_incomplete: accept a bag marked incomplete and a killed ``.partial`` one.
    :return: the bag's topics (type, counts read from the storage), times, custom data and
        completeness.
    :raises BagError: a clear sentence naming the bag and the problem (see the module doc).
    """
    info, _ = _open(path, allow_incomplete)
    return info


def read_raw(path, topics: Iterable[str] | None = None, *,
             allow_incomplete: bool = False) -> Iterator[RawMessage]:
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
    info, messages = _open(path, allow_incomplete)
    wanted = None
    if topics is not None:
        wanted = {t if t.startswith('/') else '/' + t for t in topics}
        missing = sorted(wanted - set(info.topics))
        if missing:
            raise BagError(f'bag {info.path} has no topic {clip(", ".join(missing))}; it has '
                           f'{clip(", ".join(sorted(info.topics)) or "none", 400)}')
    if messages is not None:
        return (m for m in messages if wanted is None or m[0] in wanted)
    return _iter_complete(info, wanted)


def _iter_complete(info: BagInfo, wanted: set[str] | None) -> Iterator[RawMessage]:
    try:
        with Reader(info.path) as reader:
            conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
            if not conns:
                return
            tell = _PROGRESS.get()
            total = sum(info.topics[c.topic].count for c in conns if c.topic in info.topics)
            for k, (conn, t, data) in enumerate(reader.messages(connections=conns)):
                if tell is not None and not k % _PROGRESS_EVERY:
                    tell('reading', k, total)
                yield conn.topic, conn.msgtype, t, bytes(data)
    except BagError:
        raise
    except Exception as err:  # ReaderError, apsw errors, struct/OS errors
        raise BagError(f'bag {info.path}: reading the {info.storage} file failed; it is '
                       f'truncated or corrupt ({type(err).__name__}: {err})') from err
