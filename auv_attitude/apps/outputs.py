# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The output paths of the ``auv-attitude`` commands, checked before any work starts.

Every command that writes gives its outputs (``--out``, ``--json``, ``--plots``, ``--export``,
``--runs-dir``) and its inputs (bags, recordings, parameter files) to these checks before it
reads or computes anything.  Each refusal is one :class:`OutputError` sentence naming the
option and the path:

* an output that *is* an input, *holds* one (``--force`` would delete it) or lies *inside*
  one (symbolic links are followed, so a link to an input is that input);
* an output under something that is not a folder (``FILE/sub``), or where nothing can be
  created (``/proc/x``, a read-only folder: a probe folder is made in the nearest existing
  folder and removed at once, so the answer is the file system's, also for root);
* a folder output that is a file, a file output that is a folder (``--force`` never replaces
  a folder by a file, nor a file by a folder);
* an existing output without ``--force``; and with ``--force``, a folder that is not an
  earlier output of the same command (it holds other entries): ``--force`` replaces what the
  command wrote, never a folder of the user's.

Nothing is created or changed by a check, except the probe folder for the instant of the probe.
"""

from __future__ import annotations

import os
from pathlib import Path
import tempfile
from typing import Iterable


class OutputError(ValueError):
    """An output path is refused; the message is one sentence naming the option and the path."""


def _real(path) -> Path:
    """Return the absolute path with every symbolic link resolved (the path need not exist)."""
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


def input_paths(*paths) -> list[Path]:
    """
    Return the paths a command reads, for :func:`check_output` (None entries are dropped).

    A bag's storage file (``.mcap`` / ``.db3``) stands for its bag folder (the folder beside
    ``metadata.yaml``, or a killed recording's ``.partial``), which is protected too.

    :param paths: input files and folders, or None.
    :return: the paths.
    """
    out = []
    for p in paths:
        if p is None:
            continue
        p = Path(p)
        out.append(p)
        if p.suffix in ('.mcap', '.db3') and ((p.parent / 'metadata.yaml').exists()
                                              or p.parent.name.endswith('.partial')):
            out.append(p.parent)
    return out


def check_not_an_input(option: str, path, inputs: Iterable) -> None:
    """
    Refuse an output that is an input, holds one, or lies inside one.

    :param option: the option, e.g. ``'--out'``.
    :param path: the output path.
    :param inputs: the paths the command reads.
    :raises OutputError: naming the option, the output and the input.
    """
    out = _real(path)
    for given in inputs:
        inp = _real(given)
        if out == inp:
            raise OutputError(f'{option} {path} is the input {given}; choose another {option} '
                              '(an input is never overwritten)')
        if out in inp.parents:
            raise OutputError(f'{option} {path} holds the input {given}; choose another '
                              f'{option} (an input is never deleted or overwritten)')
        if inp in out.parents:
            raise OutputError(f'{option} {path} is inside the input {given}; choose a path '
                              'outside it (an input is never changed)')


def _nearest_existing(path: Path) -> Path:
    """Return the nearest ancestor of ``path`` (absolute) that exists."""
    for parent in path.parents:
        if os.path.lexists(parent):
            return parent
    return Path(path.anchor)


def check_creatable(option: str, path, *, inside: bool = False) -> None:
    """
    Refuse a path under a non-folder, or in a place where nothing can be created.

    :param option: the option, e.g. ``'--json'``.
    :param path: the output path (it need not exist, nor its parents).
    :param inside: the path is an existing folder that the command writes into (probe it,
        not its parent).
    :raises OutputError: naming the option, the path and the place.
    """
    absolute = Path(os.path.abspath(os.fspath(path)))
    base = absolute if inside else _nearest_existing(absolute)
    if not base.is_dir():
        raise OutputError(f'{option} {path}: {base} is not a folder, so nothing can be '
                          'created under it')
    try:
        probe = tempfile.mkdtemp(prefix='.auv-attitude-probe-', dir=base)
    except OSError as err:
        raise OutputError(f'{option} {path}: nothing can be created in {base} '
                          f'({err.strerror or type(err).__name__})') from err
    os.rmdir(probe)


def check_output(option: str, path, *, kind: str, inputs: Iterable = (),
                 force: bool = False, replaceable: Iterable[str] | None = None,
                 may_exist: bool = False) -> Path:
    """
    Check one output path of a command (see the module docstring for what is refused).

    :param option: the option, e.g. ``'--out'``.
    :param path: the output path.
    :param kind: ``'folder'`` or ``'file'``.
    :param inputs: the paths the command reads (see :func:`input_paths`).
    :param force: the command was told to replace an existing output.
    :param replaceable: for a folder replaced with ``force``: the entry names the command
        writes in it; a folder holding anything else is refused.  None: any folder content
        (the command only adds or replaces its own files in it).
    :param may_exist: an existing folder is written into as it is (``--runs-dir``, an empty
        ``--plots`` folder), no ``force`` needed.
    :return: the path, as given.
    :raises OutputError: naming the option and the path.
    """
    if kind not in ('folder', 'file'):
        raise ValueError(f'kind {kind!r}: expected folder or file')
    path = Path(path)
    check_not_an_input(option, path, inputs)
    exists = os.path.lexists(path)
    if exists and kind == 'folder' and not path.is_dir():
        raise OutputError(f'{option} {path} exists and is not a folder')
    if exists and kind == 'file' and path.is_dir():
        raise OutputError(f'{option} {path} is a folder; name a file (a folder is never '
                          'replaced by a file)')
    if exists and not may_exist:
        if not force:
            raise OutputError(f'{option} {path} already exists; choose another {option} or '
                              'pass --force to replace it')
        if kind == 'folder' and replaceable is not None and not path.is_symlink():
            allowed = set(replaceable)
            try:
                other = sorted(e for e in os.listdir(path) if e not in allowed)
            except OSError as err:
                raise OutputError(f'{option} {path} cannot be listed ({err.strerror})') from err
            if other:
                shown = ', '.join(other[:3]) + (f' and {len(other) - 3} more'
                                                if len(other) > 3 else '')
                raise OutputError(f'{option} {path} holds {shown}, which this command did not '
                                  'write; --force replaces only an earlier output (move them '
                                  f'away or choose another {option})')
    check_creatable(option, path, inside=exists and may_exist)
    return path
