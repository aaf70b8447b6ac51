# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Start the package's nodes as separate processes and always take them down again.

``ros2 launch`` is not available where ROS comes from PyPI, so multi-node runs go through this
small supervisor: each node runs in its own process group with its output in a log file; when
any node fails, on Ctrl-C, or when the run ends, every process gets SIGINT (the ROS shutdown
path), then SIGTERM, then SIGKILL, so no orphan is left behind.
"""

from __future__ import annotations

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

PACKAGE = 'auv_attitude'


def node_command(executable: str) -> list[str]:
    """
    Return the command that starts one of the package's executables.

    When this code runs from an installed, sourced workspace, that is the executable where
    ``ros2 run`` finds it (ament index, then ``lib/auv_attitude/<exe>``); when it runs from a
    checkout, the module of the same checkout with the current interpreter, so a stale install
    is never mixed with newer sources.

    :param executable: e.g. ``'launch_sim'``.
    :return: argv.
    """
    here = Path(__file__).resolve()
    try:
        from ament_index_python.packages import get_package_prefix
        prefix = Path(get_package_prefix(PACKAGE)).resolve()
        exe = prefix / 'lib' / PACKAGE / executable
        if prefix in here.parents and exe.is_file() and os.access(exe, os.X_OK):
            return [str(exe)]
    except (ImportError, LookupError, OSError):
        pass
    return [sys.executable, '-m', f'{PACKAGE}.nodes.{executable}']


def config_file(name: str) -> Path:
    """
    Return the path of a shipped configuration file (the checkout's first, else installed share/).

    :param name: file name, e.g. ``'launch_sim.yaml'``.
    :return: the path.
    """
    local = Path(__file__).resolve().parents[2] / 'config' / name
    if local.is_file():
        return local
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory(PACKAGE)) / 'config' / name


class ProcessGroup:
    """A set of node processes that live and die together (a context manager)."""

    def __init__(self, log_dir: Path):
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.procs: dict[str, subprocess.Popen] = {}
        self._logs = {}

    def start(self, name: str, argv: list[str]) -> subprocess.Popen:
        """
        Start one process in its own session, output to ``<log_dir>/<name>.log``.

        :param name: unique name of the process.
        :param argv: command (never passed through a shell).
        :return: the process.
        """
        log = open(self.log_dir / f'{name}.log', 'wb')
        self._logs[name] = log
        env = dict(os.environ, PYTHONUNBUFFERED='1')
        proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, env=env,
                                stdin=subprocess.DEVNULL, start_new_session=True)
        self.procs[name] = proc
        return proc

    def failed(self) -> list[tuple[str, int]]:
        """Return the processes that have exited with a non-zero code."""
        return [(n, p.returncode) for n, p in self.procs.items()
                if p.poll() is not None and p.returncode != 0]

    def log_tail(self, name: str, lines: int = 15) -> str:
        """Return the last lines of a process's log."""
        path = self.log_dir / f'{name}.log'
        try:
            return '\n'.join(path.read_text(errors='replace').splitlines()[-lines:])
        except OSError:
            return ''

    def wait(self, name: str, timeout: float) -> int | None:
        """Wait for one process to exit; return its code, or None on time-out."""
        try:
            return self.procs[name].wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self, *names: str, grace: float = 10.0) -> None:
        """
        Stop the named processes (all if none named): SIGINT, then SIGTERM, then SIGKILL.

        :param names: processes to stop.
        :param grace: seconds a process has after SIGINT to end by itself.
        """
        procs = [self.procs[n] for n in names] if names else list(self.procs.values())
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            alive = [p for p in procs if p.poll() is None]
            if not alive:
                break
            for p in alive:
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            while time.monotonic() < deadline and any(p.poll() is None for p in alive):
                time.sleep(0.05)

    def stop_all(self, grace: float = 5.0) -> None:
        """Stop every process still running and close the logs."""
        self.stop(grace=grace)
        for log in self._logs.values():
            log.close()

    def __enter__(self) -> 'ProcessGroup':
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()
