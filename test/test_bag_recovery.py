# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of killed recordings, flushing, failing storage, and recovery into finished bags.

Killed recordings are read by :mod:`auv_attitude.bags.recovery`; a storage that fails while
recording and the copy of an incomplete recording into a finished bag are tested here too.

A killed mcap recording has no summary and no footer and may end inside a record; it is read
with the ``mcap`` package.  A write failure is made real: the writer runs in a child process
under a file-size limit (``RLIMIT_FSIZE``, SIGXFSZ ignored, so the write returns EFBIG).  The
results are opened with rosbags' ``Reader`` and the ``mcap`` package's seeking reader, not only
with this package.  Messages are built with the bags' own typestore helpers, so no rclpy is
needed.
"""

import hashlib
import os
from pathlib import Path
import resource
import shutil
import signal
import subprocess
import sys

from auv_attitude import bags
from auv_attitude.bags.recovery import finish_mcap
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
import pytest
from rosbags.rosbag2 import Reader

ROOT = Path(__file__).resolve().parents[1]
HEADER = 'std_msgs/msg/Header'


def header(k: int) -> bytes:
    """Return the CDR bytes of a distinct std_msgs/Header for message k."""
    time_cls = bags.message_class('builtin_interfaces/msg/Time')
    msg = bags.message_class(HEADER)(stamp=time_cls(sec=k, nanosec=7), frame_id=f'm{k:04d}')
    return bags.serialize(msg, HEADER)


CHILD = r"""
from auv_attitude import bags
import sys, time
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


def rosbags_count(path: Path) -> int:
    """Return the number of messages rosbags' own Reader reads from a bag directory."""
    with Reader(path) as reader:
        return sum(1 for _ in reader.messages())


def mcap_count(path: Path) -> int:
    """Return the number of messages the mcap package's reader (seeking) reads from a file."""
    with open(path, 'rb') as fh:
        return sum(1 for _ in make_reader(fh).iter_messages())


def file_size_limit(nbytes: int):
    """Return a preexec_fn: files may grow to nbytes; a longer write returns EFBIG."""
    def limit() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


FAILING_CHILD = r"""
from auv_attitude import bags
import sys
sys.path.insert(0, sys.argv[3])
from test_bag_recovery import header
w = bags.BagWriter(sys.argv[1], storage=sys.argv[2], flush_every=10, flush_period=3600.0)
w.add_topic('/marker', 'std_msgs/msg/Header')
w.add_topic('/quiet', 'std_msgs/msg/Header')
errors = []
for k in range(100000):
    try:
        w.write('/marker', 5000 + k, header(k))
    except bags.BagError as err:
        errors.append(err)
        if len(errors) == 3:
            break
print(len(errors), len({id(e) for e in errors}), w.closed, w.failure, sep='|')
print(errors[0])
"""


@pytest.mark.parametrize('storage', bags.STORAGES)
def test_a_write_failure_closes_the_bag_at_once_readable_by_every_reader(tmp_path, storage):
    """Check a file-size limit: one error, the bag closed as incomplete, and rosbags reads it."""
    path = tmp_path / 'run'
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    proc = subprocess.run([sys.executable, '-c', FAILING_CHILD, str(path), storage,
                           str(ROOT / 'test')], capture_output=True, text=True, env=env,
                          timeout=120, preexec_fn=file_size_limit(64 * 1024))
    assert proc.returncode == 0 and proc.stderr == '', proc.stderr  # no traceback at all
    summary, message = proc.stdout.splitlines()
    count, distinct, closed, failure = summary.split('|')
    cause = 'File too large' if storage == 'mcap' else 'disk I/O error'
    # One error, raised again by every later write; the writer is closed by it.
    assert (count, distinct, closed) == ('3', '1', 'True')
    assert failure.startswith(f'write failed: {cause}')
    assert f'({cause}' in message and 'recording stopped' in message
    assert f'closed, marked incomplete, at {path} ' in message
    # Renamed to its final name, marked incomplete with the real reason (not "killed").
    assert path.is_dir() and not path.with_name('run' + bags.PARTIAL_SUFFIX).exists()
    note = (path / bags.INCOMPLETE_FILE).read_text()
    assert 'write failure' in note and failure in note and 'killed' not in note
    with pytest.raises(bags.IncompleteBagError, match=f'marked incomplete.*{cause}'):
        bags.bag_info(path)
    info = bags.bag_info(path, allow_incomplete=True)  # metadata.yaml agrees with the file
    assert info.custom[bags.KEY_REASON] == failure and not info.complete
    n = info.topics['/marker'].count
    assert n > 0 and n % 10 == 0  # whole flushes only
    assert info.topics['/quiet'] == bags.TopicInfo(HEADER, 0)
    got = [raw for _, _, _, raw in bags.read_raw(path, allow_incomplete=True)]
    assert got == [header(k) for k in range(n)]
    assert f'the {n} messages written before' in message
    # Other readers open it too: rosbags' Reader, and mcap's seeking reader on the file.
    assert rosbags_count(path) == n
    if storage == 'mcap':
        assert mcap_count(path / 'run.mcap') == n


def test_a_killed_recording_is_recovered_into_a_bag_every_reader_opens(tmp_path):
    """Check recover_bag: rosbags and mcap cannot open the .partial; they open the copy."""
    partial = killed(tmp_path, 'mcap', 47)
    before = digest(partial)
    with pytest.raises(Exception):
        rosbags_count(partial)  # no metadata.yaml
    with pytest.raises(Exception):
        mcap_count(partial / 'run.mcap')  # no footer
    info = bags.recover_bag(partial, tmp_path / 'fixed')
    assert digest(partial) == before  # the recording is not changed
    assert info.path == tmp_path / 'fixed' and not info.complete
    assert info.topics == {'/marker': bags.TopicInfo(HEADER, 40)}
    reason = info.custom[bags.KEY_REASON]
    assert reason.startswith(f'recovered from {partial}: 40 messages recovered from run.mcap')
    assert rosbags_count(tmp_path / 'fixed') == 40
    assert mcap_count(tmp_path / 'fixed' / 'fixed.mcap') == 40
    got = list(bags.read_raw(tmp_path / 'fixed', allow_incomplete=True))
    assert got == list(bags.read_raw(partial, allow_incomplete=True))
    with pytest.raises(bags.BagError, match='already exists'):
        bags.recover_bag(partial, tmp_path / 'fixed')


def test_finish_mcap_makes_any_cut_of_a_killed_file_readable_by_every_reader(tmp_path):
    """Cut a killed file at many places; finished, each opens in rosbags and mcap alike."""
    partial = killed(tmp_path, 'mcap', 30)
    data = (partial / 'run.mcap').read_bytes()
    cut = tmp_path / 'cut.partial'
    cut.mkdir()
    for keep in range(len(data), 60, -97):
        (cut / 'cut.mcap').write_bytes(data[:keep])
        expected = list(bags.read_raw(cut, allow_incomplete=True))
        finish_mcap(cut / 'cut.mcap')
        assert mcap_count(cut / 'cut.mcap') == len(expected), keep
        assert list(bags.read_raw(cut, allow_incomplete=True)) == expected, keep
        fixed = tmp_path / f'fixed{keep}'
        shutil.rmtree(fixed, ignore_errors=True)
        info = bags.recover_bag(cut, fixed)
        assert rosbags_count(fixed) == info.message_count == len(expected)


def test_finish_mcap_drops_whole_records_when_the_tail_does_not_fit(tmp_path):
    """Check a file that may not grow at all: the last chunk makes room for the footer."""
    partial = killed(tmp_path, 'mcap', 30)
    storage_file = partial / 'run.mcap'
    size = storage_file.stat().st_size  # ends after a whole record (killed between flushes)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    proc = subprocess.run(
        [sys.executable, '-c', 'import sys; from pathlib import Path; '
         'from auv_attitude.bags.recovery import finish_mcap; '
         'dropped, _, messages = finish_mcap(Path(sys.argv[1])); '
         'print(dropped, len(messages))', str(storage_file)],
        capture_output=True, text=True, env=env, timeout=120,
        preexec_fn=file_size_limit(size))
    assert proc.returncode == 0, proc.stderr
    dropped, kept = map(int, proc.stdout.split())
    # Whole records gave way at the end: the last message index (or more); the chunks stay.
    assert 0 < dropped and kept in (30, 20)
    assert storage_file.stat().st_size <= size
    assert mcap_count(storage_file) == kept
