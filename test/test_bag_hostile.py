# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``recover`` (and every bag reader) on hostile recordings (issue 23, items 3 and 8).

A decompression bomb (an mcap chunk that claims far more than it holds), a self-referencing
symbolic link, an sqlite3 recording whose topic has no name, a recover that fails half-way:
each is one line and exit code 2, before memory or time is spent, and says what is left.
"""

import os
from pathlib import Path
import resource
import sqlite3
import struct
import subprocess
import sys
import time

from auv_attitude import bags
from auv_attitude.bags import recovery
import pytest

ROOT = Path(__file__).resolve().parents[1]
SQLITE_BAG = ROOT / 'bags' / 'launch_seed1_all_3s'


def cli(*args, timeout=120, limit_as=None, limit_fsize=None):
    """Run ``auv-attitude`` (optionally under an address-space or file-size limit)."""
    def limits():
        if limit_as:
            resource.setrlimit(resource.RLIMIT_AS, (limit_as, limit_as))
        if limit_fsize:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_fsize, limit_fsize))
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          preexec_fn=limits if (limit_as or limit_fsize) else None)


def _record(opcode: int, body: bytes) -> bytes:
    return bytes([opcode]) + struct.pack('<Q', len(body)) + body


def _string(text: str) -> bytes:
    raw = text.encode()
    return struct.pack('<I', len(raw)) + raw


def _bomb(path: Path, claimed: int, compression: str = 'zstd') -> Path:
    """Write a killed-recording mcap: a header, then one chunk that claims ``claimed`` bytes."""
    import zstandard
    inner = b'\0' * 4096
    records = zstandard.ZstdCompressor().compress(inner) if compression == 'zstd' else inner
    chunk = (struct.pack('<QQQI', 0, 0, claimed, 0) + _string(compression)
             + struct.pack('<Q', len(records)) + records)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b'\x89MCAP0\r\n' + _record(0x01, _string('ros2') + _string('bomb'))
                     + _record(0x06, chunk))
    return path


@pytest.mark.parametrize('claimed, compression', [(2 * 2 ** 30, 'zstd'), (2 ** 62, 'zstd'),
                                                  (10 * 4096, '')])
def test_a_decompression_bomb_is_refused_before_decompressing(tmp_path, claimed, compression):
    """Check a .partial whose one chunk claims 2 GiB (it pushed memory past 2.2 GiB)."""
    partial = tmp_path / 'rec.partial'
    _bomb(partial / 'rec.mcap', claimed, compression)
    assert (partial / 'rec.mcap').stat().st_size < 70_000
    t0 = time.monotonic()
    done = cli('recover', partial, '--out', tmp_path / 'out', limit_as=3 * 2 ** 30)
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert f'declares {claimed} uncompressed bytes' in line and 'refused before' in line, line
    assert time.monotonic() - t0 < 60.0
    assert not (tmp_path / 'out').exists()
    with pytest.raises(bags.BagError, match='decompression bomb'):
        recovery.check_chunks(partial / 'rec.mcap')


def test_a_real_compressed_chunk_passes_the_bound(tmp_path):
    """Check that an honest zstd chunk (as other mcap writers make them) is within the bound."""
    from mcap.writer import CompressionType, Writer
    path = tmp_path / 'ok.mcap'
    with open(path, 'wb') as fh:
        w = Writer(fh, compression=CompressionType.ZSTD)
        w.start('ros2', 'test')
        sid = w.register_schema('std_msgs/msg/Header', 'ros2msg', b'')
        cid = w.register_channel('/x', 'cdr', sid)
        for k in range(2000):
            w.add_message(cid, k, bytes(64), k)
        w.finish()
    recovery.check_chunks(path)  # no error


def test_a_self_referencing_symlink_is_one_line(tmp_path):
    """Check ``recover loop`` where loop -> loop (ELOOP was a traceback)."""
    os.symlink('loop', tmp_path / 'loop')
    done = cli('recover', tmp_path / 'loop', '--out', tmp_path / 'out')
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert 'is a symbolic link that does not resolve' in line and 'symbolic links' in line


def _null_topic_name(db: Path) -> None:
    conn = sqlite3.connect(db)
    sql = conn.execute("SELECT sql FROM sqlite_master WHERE name='topics'").fetchone()[0]
    conn.execute('ALTER TABLE topics RENAME TO topics_old')
    conn.execute(sql.replace('NOT NULL', ''))
    conn.execute('INSERT INTO topics SELECT * FROM topics_old')
    conn.execute('DROP TABLE topics_old')
    conn.execute('UPDATE topics SET name = NULL WHERE id = 1')
    conn.commit()
    conn.close()


def test_an_sqlite3_recording_with_a_null_topic_name_is_one_line(tmp_path):
    """Check a killed sqlite3 recording (and a finished bag) whose topic name is NULL."""
    partial = tmp_path / 'rec.partial'
    partial.mkdir()
    db = partial / 'rec.db3'
    db.write_bytes((SQLITE_BAG / 'bag.db3').read_bytes())
    _null_topic_name(db)
    done = cli('recover', partial, '--out', tmp_path / 'out')
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert 'topic 1 of rec.db3 has no name (NULL or empty)' in line
    finished = tmp_path / 'bag'
    finished.mkdir()
    for f in SQLITE_BAG.iterdir():
        (finished / f.name).write_bytes(f.read_bytes())
    _null_topic_name(finished / 'bag.db3')
    done = cli('recover', finished, '--out', tmp_path / 'out2')
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not (tmp_path / 'out').exists() and not (tmp_path / 'out2').exists()


def test_a_failed_recover_into_sqlite3_names_no_path_it_removed(tmp_path):
    """Check recover under a file-size limit: the line says the copy was removed (it named it)."""
    out = tmp_path / 'out'
    done = cli('recover', SQLITE_BAG, '--out', out, '--storage', 'sqlite3',
               limit_fsize=200 * 1024)
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.strip().splitlines()
    assert 'the partial copy was removed, so nothing is left at' in line, line
    assert 'the bag is closed' not in line
    assert not out.exists() and not out.with_name('out.partial').exists()
