# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of :mod:`auv_attitude.core.files`: atomic writes and the JSON conversion.

A write that fails at any point (the content's own writer raising halfway, the rename refused,
a value that cannot be converted) must leave the old file as it was and no temporary file
beside it; a write that succeeds must have flushed the new content to the disk before the
rename.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path

from auv_attitude.core import files
import numpy as np
import pytest

OLD = b'the old content\n'


@pytest.fixture
def old_file(tmp_path):
    """Return a file holding :data:`OLD`, alone in its folder."""
    path = tmp_path / 'out.json'
    path.write_bytes(OLD)
    return path


def _left(folder: Path) -> list[str]:
    """Return the names in a folder, hidden ones included."""
    return sorted(p.name for p in folder.iterdir())


def test_bytes_and_text_are_written_as_given(tmp_path):
    """Check bytes verbatim, text as UTF-8 with its newlines untranslated, the path returned."""
    raw = bytes(range(256))
    assert files.write_atomic(tmp_path / 'a.bin', raw) == tmp_path / 'a.bin'
    assert (tmp_path / 'a.bin').read_bytes() == raw
    files.write_atomic(str(tmp_path / 'b.txt'), 'été\r\nline 2\n')
    assert (tmp_path / 'b.txt').read_bytes() == 'été\r\nline 2\n'.encode('utf-8')
    files.write_atomic(tmp_path / 'c.npz', lambda fh: np.savez(fh, x=np.arange(3)))
    with np.load(tmp_path / 'c.npz') as z:
        assert z['x'].tolist() == [0, 1, 2]
    assert _left(tmp_path) == ['a.bin', 'b.txt', 'c.npz']


def test_an_existing_file_is_replaced_and_gets_the_mode_of_a_new_file(old_file, tmp_path):
    """Check the replacement, and the mode: 0o666 less the umask, as open(path, 'w') makes."""
    files.write_atomic(old_file, b'new')
    assert old_file.read_bytes() == b'new'
    (tmp_path / 'plain').write_bytes(b'')
    assert old_file.stat().st_mode == (tmp_path / 'plain').stat().st_mode


def test_a_writer_failing_halfway_leaves_the_old_file_and_no_temporary(old_file):
    """Check a content function that writes part of its content and raises."""
    def half(fh):
        fh.write(b'{"partial": ')
        raise ValueError('cannot serialise this')

    with pytest.raises(ValueError, match='cannot serialise'):
        files.write_atomic(old_file, half)
    assert old_file.read_bytes() == OLD
    assert _left(old_file.parent) == ['out.json']


def test_an_interrupt_while_writing_removes_the_temporary_too(old_file):
    """Check a KeyboardInterrupt (not an Exception) inside the write."""
    def interrupted(fh):
        fh.write(b'x' * 1000)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        files.write_atomic(old_file, interrupted)
    assert old_file.read_bytes() == OLD
    assert _left(old_file.parent) == ['out.json']


def test_a_refused_rename_leaves_the_old_file_and_no_temporary(old_file, monkeypatch):
    """Check os.replace raising (the content was written in full to the temporary file)."""
    seen = []

    def refuse(src, dst):
        seen.append((Path(src), Path(src).read_bytes()))
        raise PermissionError(13, 'Permission denied')

    monkeypatch.setattr(files.os, 'replace', refuse)
    with pytest.raises(PermissionError):
        files.write_json(old_file, {'a': 1})
    assert seen and seen[0][1] == b'{\n  "a": 1\n}\n'
    assert old_file.read_bytes() == OLD
    assert _left(old_file.parent) == ['out.json']


def test_the_temporary_is_beside_the_target_and_on_disk_before_the_rename(old_file,
                                                                          monkeypatch):
    """Check the temporary's folder and that fsync of its content precedes the rename."""
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append(('fsync', os.fstat(fd).st_size))
        real_fsync(fd)

    def replace(src, dst):
        events.append(('replace', Path(src).parent, Path(src).name, Path(dst)))
        real_replace(src, dst)

    monkeypatch.setattr(files.os, 'fsync', fsync)
    monkeypatch.setattr(files.os, 'replace', replace)
    files.write_atomic(old_file, b'12345')
    kinds = [e[0] for e in events]
    assert 'replace' in kinds and ('fsync', 5) in events
    assert events.index(('fsync', 5)) < kinds.index('replace')
    _, folder, name, dst = events[kinds.index('replace')]
    assert folder == old_file.parent and dst == old_file
    assert name.startswith('.out.json.') and name.endswith('.tmp')
    assert old_file.read_bytes() == b'12345'


def test_a_missing_folder_is_an_error_unless_parents_is_asked(tmp_path):
    """Check parents=False refuses a missing folder (and creates nothing), parents=True."""
    target = tmp_path / 'a' / 'b' / 'out.txt'
    with pytest.raises(FileNotFoundError):
        files.write_atomic(target, 'x')
    assert not (tmp_path / 'a').exists()
    files.write_atomic(target, 'x', parents=True)
    assert target.read_text() == 'x'


def test_write_json_with_a_value_it_cannot_convert_leaves_the_old_file(old_file):
    """Check a value that cannot be converted (a list holding itself): nothing is written."""
    loop = []
    loop.append(loop)
    with pytest.raises(RecursionError):
        files.write_json(old_file, {'loop': loop})
    assert old_file.read_bytes() == OLD
    assert _left(old_file.parent) == ['out.json']


def test_write_json_text_nan_as_null_or_kept(tmp_path):
    """Check the text: indent, trailing newline, NaN as null (strict) or as NaN."""
    obj = {'x': math.nan, 'y': (1, np.float64(2.5)), 'z': -math.inf}
    path = files.write_json(tmp_path / 'a.json', obj)
    assert path.read_text() == ('{\n  "x": null,\n  "y": [\n    1,\n    2.5\n  ],\n'
                                '  "z": null\n}\n')
    files.write_json(tmp_path / 'b.json', obj, indent=1, nan_as_null=False)
    assert (tmp_path / 'b.json').read_text() == (
        '{\n "x": NaN,\n "y": [\n  1,\n  2.5\n ],\n "z": -Infinity\n}\n')
    assert json.loads((tmp_path / 'a.json').read_text())['y'] == [1, 2.5]


@dataclasses.dataclass(frozen=True)
class _Inner:
    v: float
    name: str = 'i'


@dataclasses.dataclass
class _Outer:
    inner: _Inner
    values: tuple
    table: dict


def test_jsonable_converts_every_supported_type():
    """Check each type: its JSON value and its Python type (bool is not an int, ...)."""
    cases = [
        (None, None), ('s', 's'), (True, True), (np.bool_(False), False),
        (3, 3), (np.int64(-4), -4), (np.uint8(200), 200),
        (1.5, 1.5), (np.float64(0.25), 0.25), (np.float32(0.1), float(np.float32(0.1))),
        ((1, 'a'), [1, 'a']), ([1, (2, 3)], [1, [2, 3]]),
        (np.array([[1, 2], [3, 4]]), [[1, 2], [3, 4]]), (np.array(7.0), 7.0),
        ({'a': 1, 2: 'b', 1.5: None}, {'a': 1, '2': 'b', '1.5': None}),
        (Path('/x/y'), '/x/y'), (complex(1, 2), '(1+2j)'),
    ]
    for value, expected in cases:
        got = files.jsonable(value)
        assert got == expected and type(got) is type(expected), (value, got)
    outer = _Outer(_Inner(np.float64(2.0)), (np.int32(1), 'z'), {'k': np.array([0.5])})
    assert files.jsonable(outer) == {'inner': {'v': 2.0, 'name': 'i'}, 'values': [1, 'z'],
                                     'table': {'k': [0.5]}}
    assert files.jsonable(_Inner) == str(_Inner)  # a dataclass type is not an instance
    json.dumps(files.jsonable(outer), allow_nan=False)


def test_jsonable_non_finite_floats_and_the_input_unchanged():
    """Check NaN and infinities: None by default, kept with nan_as_null=False; no mutation."""
    obj = {'a': [math.nan, np.float32('inf'), np.array([1.0, -np.inf])], 'b': (math.nan,)}
    assert files.jsonable(obj) == {'a': [None, None, [1.0, None]], 'b': [None]}
    kept = files.jsonable(obj, nan_as_null=False)
    assert math.isnan(kept['a'][0]) and kept['a'][1] == math.inf
    assert kept['a'][2] == [1.0, -math.inf] and math.isnan(kept['b'][0])
    assert isinstance(obj['a'][2], np.ndarray) and isinstance(obj['b'], tuple)
