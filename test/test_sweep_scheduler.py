# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``sweep --scheduler`` against real peers, and sweeps too large to start.

Issue 22 item 6, issue 23 items 2 and 5. Real ``dask scheduler`` and ``dask worker`` processes,
started from this interpreter's venv as docs/SWEEP.md says; a cluster that cannot import the
package (an import hook refuses it, as in a venv without the package), a peer that accepts TCP
and says nothing, one that answers HTTP, an address that does not parse. Each is one line and
exit code 2, in bounded time, and leaves nothing in ``--out``.
"""

import contextlib
import http.server
import json
import os
from pathlib import Path
import socket
import subprocess
import sys
import threading
import time

import distributed
import pytest

ROOT = Path(__file__).resolve().parents[1]
DASK = str(Path(sys.executable).with_name('dask'))
SMALL = ['--axis', 'gyro_bias=1,2', '--runs', '3', '--duration', '1', '--no-plots']
#: Run the dask CLI with the package made unimportable (a venv without it).
BLOCKED = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] == 'auv_attitude':
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
sys.meta_path.insert(0, Block())
sys.argv = ['dask'] + sys.argv[1:]
from dask.cli import run_cli
run_cli()
"""


def _env(pythonpath: bool):
    env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
    if pythonpath:
        env['PYTHONPATH'] = os.pathsep.join(
            [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def sweep(out, *extra, timeout=600):
    """Run ``auv-attitude sweep`` from this checkout; return the completed process."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'sweep', '--out', str(out),
                           *SMALL, *extra], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=_env(True))


@contextlib.contextmanager
def cluster(tmp_path, *, importable: bool, workers: int = 2):
    """Start ``dask scheduler`` and ``dask worker`` processes; yield the scheduler address."""
    port = _free_port()
    address = f'tcp://127.0.0.1:{port}'
    head = [DASK] if importable else [sys.executable, '-c', BLOCKED]
    procs = []
    logs = []
    try:
        for argv in ([*head, 'scheduler', '--host', '127.0.0.1', '--port', str(port),
                      '--dashboard-address', ':0', '--no-show'],
                     [*head, 'worker', address, '--nworkers', str(workers), '--nthreads', '1',
                      '--no-dashboard']):
            log = open(tmp_path / f'dask-{len(procs)}.log', 'w')
            logs.append(log)
            procs.append(subprocess.Popen(argv, cwd=tmp_path, stdout=log, stderr=log,
                                          env=_env(importable)))
            if len(procs) == 1:
                _wait_port(port)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        for log in logs:
            log.close()


def _wait_port(port: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError), socket.create_connection(('127.0.0.1', port), 1):
            return
        time.sleep(0.2)
    raise AssertionError(f'no scheduler on port {port}')


def _one_line_refusal(done, out, *needles):
    assert done.returncode == 2, done.stdout + done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in done.stderr, done.stderr
    assert all(n in lines[0] for n in needles), lines[0]
    assert not Path(out).exists(), sorted(p.name for p in Path(out).iterdir())


def test_a_cluster_that_cannot_import_the_package_is_one_line(tmp_path):
    """Check a scheduler and workers without auv_attitude: one line, nothing left in --out."""
    with cluster(tmp_path, importable=False) as address:
        done = sweep(tmp_path / 'out', '--scheduler', address)
    _one_line_refusal(done, tmp_path / 'out', 'cannot import auv_attitude',
                      "No module named 'auv_attitude'", 'docs/SWEEP.md')


def test_the_documented_cluster_runs_a_sweep(tmp_path):
    """Check the commands of docs/SWEEP.md: a scheduler and two workers that import it."""
    with cluster(tmp_path, importable=True) as address:
        with distributed.Client(address, timeout=60) as client:  # both workers registered
            client.wait_for_workers(2, timeout=300)
        done = sweep(tmp_path / 'out', '--scheduler', address)
    assert done.returncode == 0, done.stderr
    manifest = json.loads((tmp_path / 'out' / 'sweep.json').read_text())
    assert manifest['last_run']['computed'] == 2 and manifest['last_run']['workers'] == 2
    assert len(list((tmp_path / 'out' / 'cells').glob('*.json'))) == 2
    docs = (ROOT / 'docs' / 'SWEEP.md').read_text()
    assert 'dask scheduler --host 127.0.0.1 --port 8786' in docs
    assert 'dask worker tcp://127.0.0.1:8786 --nworkers 2 --nthreads 1' in docs


def test_a_silent_peer_and_an_http_peer_are_one_line_in_bounded_time(tmp_path):
    """Check a peer that accepts TCP and says nothing (hung 531 s) and an HTTP server."""
    silent = socket.socket()
    silent.bind(('127.0.0.1', 0))
    silent.listen(8)
    held = []
    stop = threading.Event()

    def accept():
        silent.settimeout(0.2)
        while not stop.is_set():
            with contextlib.suppress(OSError):
                held.append(silent.accept()[0])
    threading.Thread(target=accept, daemon=True).start()
    httpd = http.server.ThreadingHTTPServer(('127.0.0.1', 0), http.server.BaseHTTPRequestHandler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    try:
        t0 = time.monotonic()
        done = sweep(tmp_path / 'a', '--scheduler', f'tcp://127.0.0.1:{silent.getsockname()[1]}')
        _one_line_refusal(done, tmp_path / 'a', 'did not complete a Dask handshake within 10 s')
        assert time.monotonic() - t0 < 90.0
        done = sweep(tmp_path / 'b', '--scheduler', f'tcp://127.0.0.1:{httpd.server_port}')
        _one_line_refusal(done, tmp_path / 'b', '--scheduler tcp://127.0.0.1:')
        assert 'EiB' not in done.stderr
    finally:
        stop.set()
        httpd.shutdown()
        silent.close()
        for c in held:
            c.close()


@pytest.mark.parametrize('address, needle', [
    ('tcp://[::1', 'is not an address Dask can parse'),
    ('http://127.0.0.1:8786', "scheme 'http'"),
    ('tcp://127.0.0.1:99999', 'is not an address Dask can parse'),
])
def test_an_address_that_does_not_parse_is_said_so(tmp_path, address, needle):
    """Check that an unparsable address is not reported as 'cannot connect within 10 s'."""
    done = sweep(tmp_path / 'out', '--scheduler', address, timeout=120)
    _one_line_refusal(done, tmp_path / 'out', needle)
    assert 'cannot connect' not in done.stderr


@pytest.mark.parametrize('axes, needle', [
    (['--axis', 'gyro_bias=lin:0:1:1000000000'], 'COUNT 1000000000 is more than the 1000'),
    (['--axis', 'gyro_bias=lin:0.1:1:1000', '--axis', 'gyro_noise=lin:0.1:1:1000'],
     'the sweep has 1000000 cells, more than the 10000'),
    (['--axis', 'gyro_bias=lin:0.1:1:100', '--axis', 'gyro_noise=lin:0.1:1:100', '--runs',
      '500', '--duration', '20'], 'the sweep would take at least 10.4 h'),
])
def test_a_sweep_too_large_is_refused_before_any_work(tmp_path, axes, needle):
    """Check the bounds: values per axis, cells, and the estimated time (--max-hours)."""
    argv = [sys.executable, '-m', 'auv_attitude.cli', 'sweep', '--out', str(tmp_path / 'out'),
            '--workers', '2', *axes]
    t0 = time.monotonic()
    done = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env=_env(True))
    _one_line_refusal(done, tmp_path / 'out', needle)
    assert time.monotonic() - t0 < 60.0
