# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Files written whole or not at all, and the one conversion of results to JSON.

:func:`write_atomic` writes into a temporary file in the target's folder, flushes it to the
disk and renames it over the target, so a reader sees the old file or the new one, never a
part; on any failure the temporary file is removed and the old file is left as it was.
:func:`jsonable` turns results (dataclasses, mappings, sequences, numpy scalars and arrays)
into plain JSON values; :func:`write_json` writes them atomically.  Every file of the package
that is replaced while others may read it (reports, Monte Carlo and sweep outputs, figures,
bag metadata, benchmark results) goes through here.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
import secrets
from typing import Any, BinaryIO, Callable, Mapping

import numpy as np


def _temporary(path: Path) -> tuple[Path, int]:
    """Create a new temporary file beside ``path``; return it and its open descriptor."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, 'O_CLOEXEC', 0)
    while True:
        tmp = path.with_name(f'.{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp')
        try:
            # 0o666 less the umask: the same mode as a file that open(path, 'w') creates.
            return tmp, os.open(tmp, flags, 0o666)
        except FileExistsError:
            continue


def _sync_folder(folder: Path) -> None:
    """Flush a folder's entries (the rename) to the disk, where the system allows it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path: str | Path, data: str | bytes | Callable[[BinaryIO], Any], *,
                 parents: bool = False) -> Path:
    """
    Write a file atomically: a temporary file in the same folder, fsync'd, renamed over it.

    :param path: the file; an existing one is replaced only once the new content is on disk.
    :param data: the content: text (written as UTF-8, newlines as given), bytes, or a function
        that writes the content into the open binary file (e.g. ``lambda fh: np.savez(fh,
        **arrays)``), so that a large content is not held in memory twice.
    :param parents: create missing parent folders first (else a missing folder is an error).
    :return: the path written.
    :raises OSError: when the file cannot be written; whatever ``data`` raises.  The old file
        is then untouched and no temporary file is left.
    """
    path = Path(path)
    if parents:
        path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode('utf-8')
    tmp, fd = _temporary(path)
    try:
        with open(fd, 'wb') as fh:
            if callable(data):
                data(fh)
            else:
                fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    _sync_folder(path.parent)
    return path


def jsonable(obj: Any, *, nan_as_null: bool = True) -> Any:
    """
    Return ``obj`` as plain JSON values: dict, list, str, int, float, bool and None.

    Dataclass instances become {field: value}, mappings {str(key): value}, lists and tuples
    and numpy arrays lists, numpy scalars Python numbers, paths their text; any other object
    its ``str``.

    :param obj: the value, nested as deep as it is.
    :param nan_as_null: write non-finite floats (NaN, +-inf) as None, so that the text is
        strict JSON; else keep them (Python's json writes them as NaN and Infinity).
    :return: the converted value (a new container; ``obj`` is not changed).
    """
    if isinstance(obj, str) or obj is None:
        return obj
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return None if nan_as_null and not math.isfinite(value) else value
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name), nan_as_null=nan_as_null)
                for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v, nan_as_null=nan_as_null) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, nan_as_null=nan_as_null) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), nan_as_null=nan_as_null)
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return str(obj)


def write_json(path: str | Path, obj: Any, *, indent: int = 2, nan_as_null: bool = True,
               parents: bool = False) -> Path:
    """
    Write :func:`jsonable` of ``obj`` as indented JSON and a newline, atomically.

    :param path: the file.
    :param obj: the value (see :func:`jsonable`).
    :param indent: spaces per level.
    :param nan_as_null: non-finite floats as null (strict JSON); else as NaN and Infinity.
    :param parents: create missing parent folders first.
    :return: the path written.
    """
    text = json.dumps(jsonable(obj, nan_as_null=nan_as_null), indent=indent,
                      allow_nan=not nan_as_null) + '\n'
    return write_atomic(path, text, parents=parents)
