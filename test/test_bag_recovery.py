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
Tests of reading killed recordings (:mod:`auv_attitude.bags.recovery`) and of flushing.

A killed mcap recording has no summary and no footer and may end inside a record; it is read
with the ``mcap`` package.  Messages are built with the bags' own typestore helpers, so no
rclpy is needed.
"""

import hashlib
import os
from pathlib import Path
import signal
import subprocess
import sys

from auv_attitude import bags
from mcap.writer import CompressionType, Writer
import pytest

ROOT = Path(__file__).resolve().parents[1]
HEADER = 'std_msgs/msg/Header'


def header(k: int) -> bytes:
    """Return the CDR bytes of a distinct std_msgs/Header for message k."""
    time_cls = bags.message_class('builtin_interfaces/msg/Time')
    msg = bags.message_class(HEADER)(stamp=time_cls(sec=k, nanosec=7), frame_id=f'm{k:04d}')
    return bags.serialize(msg, HEADER)


CHILD = r"""
import sys, time
from auv_attitude import bags
sys.path.insert(0, sys.argv[4])
from test_bag_recovery import header
w = bags.BagWriter(sys.argv[1], storage=sys.argv[2], flush_every=10, flush_period=3600.0)
w.add_topic('/marker', 'std_msgs/msg/Header')
for k in range(int(sys.argv[3])):
    w.write('/marker', 5000 + k, header(k))
print('written', flush=True)
time.sleep(120)
"""


def run_and_kill(script: str, *args: str) -> None:
    """Run a Python script in a child process until it prints 'written', then SIGKILL it."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    proc = subprocess.Popen([sys.executable, '-c', script, *args], stdout=subprocess.PIPE,
                            text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == 'written'
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL


def killed(tmp_path: Path, storage: str, n: int) -> Path:
    """Write n messages in a child process, SIGKILL it; return the ``.partial`` directory."""
    path = tmp_path / 'run'
    run_and_kill(CHILD, str(path), storage, str(n), str(ROOT / 'test'))
    return path.with_name('run' + bags.PARTIAL_SUFFIX)


def digest(directory: Path) -> dict:
    """Return the sha256 of every file below a directory, by relative path."""
    return {str(p.relative_to(directory)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(directory.rglob('*')) if p.is_file()}


@pytest.mark.parametrize('storage', bags.STORAGES)
def test_a_killed_recording_is_recovered_counted_and_left_untouched(tmp_path, storage):
    """Check the flushed messages come back byte for byte, and the files are not changed."""
    partial = killed(tmp_path, storage, 47)
    assert not (partial / 'metadata.yaml').exists()
    before = digest(partial)
    info = bags.bag_info(partial, allow_incomplete=True)
    got = list(bags.read_raw(partial, allow_incomplete=True))
    assert digest(partial) == before  # read, never repaired in place
    assert sorted(os.listdir(tmp_path)) == ['run.partial']
    # Flushed every 10 messages: 40 of the 47 are on disk.
    assert got == [('/marker', HEADER, 5000 + k, header(k)) for k in range(40)]
    assert info.topics == {'/marker': bags.TopicInfo(HEADER, 40)}
    assert (info.start_ns, info.end_ns, info.complete) == (5000, 5039, False)
    assert info.custom[bags.KEY_COMPLETE] == 'false'
    assert 'killed while recording' in info.custom[bags.KEY_REASON]
    name = 'run.mcap' if storage == 'mcap' else 'the committed transactions of run.db3'
    assert info.custom[bags.KEY_RECOVERY].startswith(f'40 messages recovered from {name}; ')
    if storage == 'mcap':  # killed between records: nothing to drop
        assert info.custom[bags.KEY_RECOVERY].endswith('the file ends after a whole record')


def test_every_cut_of_a_killed_mcap_loses_only_the_record_it_cuts(tmp_path):
    """Cut the file after every byte: a prefix of whole chunks remains, and it is said so."""
    partial = killed(tmp_path, 'mcap', 30)
    storage_file = partial / 'run.mcap'
    data = storage_file.read_bytes()
    full = list(bags.read_raw(partial, allow_incomplete=True))
    assert len(full) == 30
    seen, refused, kept = set(), [], []
    for keep in range(len(data) - 1, 0, -1):
        storage_file.write_bytes(data[:keep])
        try:
            info = bags.bag_info(partial, allow_incomplete=True)
        except bags.BagError as err:  # cut inside the mcap header record
            assert 'run.mcap is not an mcap file' in str(err)
            refused.append(keep)
            continue
        kept.append(keep)
        got = list(bags.read_raw(partial, allow_incomplete=True))
        # Whole messages only, in order; a flush writes 10 messages in one chunk.
        assert got == full[:len(got)] and len(got) % 10 == 0
        assert info.message_count == len(got)  # no topic at all when the first chunk is cut
        note = info.custom[bags.KEY_RECOVERY]
        assert note.startswith(f'{len(got)} messages recovered from run.mcap; ')
        dropped = note.split('the last ')[1].split(' bytes')[0] if 'dropped' in note else '0'
        assert 0 <= int(dropped) <= keep and (int(dropped) > 0) == ('dropped' in note)
        seen.add((len(got), 'dropped' in note))
    # Cuts inside the last chunk, inside its message index and between records all occur.
    assert {(0, True), (10, True), (20, True), (30, True), (30, False)} <= seen
    # Only a file cut before the end of its header (magic and header record) is refused.
    assert refused and max(refused) < min(kept) < 100


@pytest.mark.parametrize('chunked', [True, False], ids=['zstd-chunks', 'no-chunks'])
def test_an_mcap_from_another_writer_without_summary_is_recovered(tmp_path, chunked):
    """Check zstd chunks, or messages outside chunks, of a file that was never finished."""
    partial = tmp_path / 'other.partial'
    partial.mkdir()
    storage_file = partial / 'other.mcap'
    with open(storage_file, 'wb') as fh:
        writer = Writer(fh, compression=CompressionType.ZSTD, use_chunking=chunked)
        writer.start(profile='ros2')
        schema = writer.register_schema(HEADER, 'ros2msg', b'')
        channel = writer.register_channel('/h', 'cdr', schema)
        for k in range(12):
            writer.add_message(channel, 100 + k, header(k), 100 + k)
            if k == 4:
                writer.flush()  # one chunk of 5 messages, then the "kill": no finish()
        fh.flush()
    if not chunked:  # every message is on disk: cut the last one in the middle
        storage_file.write_bytes(storage_file.read_bytes()[:-10])
    before = storage_file.read_bytes()
    info = bags.bag_info(partial, allow_incomplete=True)
    got = [raw for _, _, _, raw in bags.read_raw(partial, allow_incomplete=True)]
    assert storage_file.read_bytes() == before
    n = 5 if chunked else 11
    assert info.topics == {'/h': bags.TopicInfo(HEADER, n)}
    assert got == [header(k) for k in range(n)]
    assert ('dropped' in info.custom[bags.KEY_RECOVERY]) == (not chunked)


def test_a_partial_storage_file_that_is_not_mcap_is_refused(tmp_path):
    """Check a clear error, not a traceback or an empty bag, for a file that is not mcap."""
    partial = tmp_path / 'x.partial'
    partial.mkdir()
    (partial / 'x.mcap').write_bytes(b'this is not an mcap file at all')
    with pytest.raises(bags.BagError, match=r'x\.mcap is not an mcap file'):
        bags.bag_info(partial, allow_incomplete=True)
    (partial / 'x.mcap').write_bytes(b'\x89MC')
    with pytest.raises(bags.BagError, match=r'x\.mcap is not an mcap file'):
        bags.read_raw(partial, allow_incomplete=True)


@pytest.mark.parametrize('storage', bags.STORAGES)
def test_flush_makes_what_was_written_readable_while_recording(tmp_path, storage):
    """Check flush_every and flush(): a reader sees each flushed message, no more."""
    path = tmp_path / 'live'
    with bags.BagWriter(path, storage=storage, flush_every=10, flush_period=3600.0) as w:
        w.add_topic('/marker', HEADER)
        for k in range(25):
            w.write('/marker', 10 + k, header(k))
        assert bags.bag_info(w.partial, allow_incomplete=True).topics['/marker'].count == 20
        w.flush()
        got = list(bags.read_raw(w.partial, allow_incomplete=True))
        assert [raw for _, _, _, raw in got] == [header(k) for k in range(25)]
    info = bags.bag_info(path)
    assert info.complete and info.topics['/marker'].count == 25
