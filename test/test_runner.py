# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The process supervisor and the CLI's file handling: no shell, no orphans, no overwrite."""

import os
from pathlib import Path
import subprocess
import sys
import time

from auv_attitude.apps.runner import ProcessGroup
import pytest

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = 'x; touch PWNED && echo $(id) `id` > PWNED2'


def test_arguments_reach_the_process_literally_never_through_a_shell(tmp_path):
    """Check that shell metacharacters in an argument are passed as they are."""
    with ProcessGroup(tmp_path / 'logs') as group:
        group.start('echo', [sys.executable, '-c', 'import sys; print(repr(sys.argv[1]))',
                             HOSTILE])
        assert group.wait('echo', timeout=30) == 0
    assert repr(HOSTILE) in (tmp_path / 'logs' / 'echo.log').read_text()
    assert not list(Path.cwd().glob('PWNED*')) and not list(tmp_path.glob('PWNED*'))


def test_stop_escalates_and_leaves_no_orphan(tmp_path):
    """Check SIGINT, SIGTERM, SIGKILL on a process ignoring the first two, and its child."""
    script = ('import signal, subprocess, sys, time\n'
              'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
              'signal.signal(signal.SIGTERM, signal.SIG_IGN)\n'
              'child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])\n'
              'print(child.pid, flush=True)\n'
              'time.sleep(600)\n')
    group = ProcessGroup(tmp_path / 'logs')
    proc = group.start('stubborn', [sys.executable, '-c', script])
    log = tmp_path / 'logs' / 'stubborn.log'
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not log.read_text().strip():
        time.sleep(0.05)
    child = int(log.read_text().split()[0])
    start = time.monotonic()
    group.stop_all(grace=0.5)
    assert proc.poll() == -9  # it took SIGKILL
    assert time.monotonic() - start < 20
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and Path(f'/proc/{child}').exists():
        state = Path(f'/proc/{child}/stat').read_text().split()[2]
        if state == 'Z':
            break
        time.sleep(0.05)
    assert not Path(f'/proc/{child}').exists() or \
        Path(f'/proc/{child}/stat').read_text().split()[2] == 'Z', 'child left running'


def _cli(*args):
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_run_refuses_an_existing_run_folder(tmp_path):
    """Check that `auv-attitude run` never reuses an existing run folder."""
    (tmp_path / 'taken').mkdir()
    (tmp_path / 'taken' / 'keep.txt').write_text('mine')
    result = _cli('run', '--runs-dir', tmp_path, '--name', 'taken')
    assert result.returncode != 0 and 'exists' in result.stderr
    assert (tmp_path / 'taken' / 'keep.txt').read_text() == 'mine'
    assert sorted(p.name for p in (tmp_path / 'taken').iterdir()) == ['keep.txt']


@pytest.mark.parametrize('args, words', [
    (['--methods', 'weighted,nope'], '--methods'),
    (['--methods', 'weighted,weighted'], '--methods'),
    (['--duration', '-3'], 'scenario.duration'),
])
def test_run_refuses_bad_arguments_before_starting_anything(tmp_path, args, words):
    """Check that a bad argument stops `run` with exit code 2 before any folder or process."""
    result = _cli('run', '--runs-dir', tmp_path, '--name', 'r', *args)
    assert result.returncode == 2, result.stderr
    assert words in result.stderr and 'Traceback' not in result.stderr
    assert not (tmp_path / 'r').exists()


def test_a_hostile_output_name_is_just_a_name(tmp_path):
    """Check that a replay output named with shell syntax is created literally."""
    out = tmp_path / HOSTILE
    result = _cli('replay', ROOT / 'bags' / 'launch_seed1_all_3s', '--method', 'gyro',
                  '--out', out, '--no-plots')
    assert result.returncode == 0, result.stderr
    assert (out / 'bag' / 'metadata.yaml').is_file()
    assert not list(tmp_path.glob('PWNED*')) and not list(ROOT.glob('PWNED*'))
    assert os.listdir(tmp_path) == [HOSTILE]
