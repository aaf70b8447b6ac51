# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The node benchmark's sampling of processes from Linux ``/proc``: CPU time, memory, load.

:func:`proc_sample` reads one process's CPU time (utime + stime of all its threads,
``/proc/<pid>/stat``) and resident memory (``/proc/<pid>/statm``); the driver
(:func:`auv_attitude.bench.cases.run_case`) calls it every
:data:`~auv_attitude.bench.cases.SAMPLE_PERIOD` on the node under test, and :func:`cpu_of` on
the publisher and the receiver.
"""

from __future__ import annotations

import os
from pathlib import Path


def proc_sample(pid: int) -> tuple[float, int]:
    """
    Read the CPU time and resident memory of a process (Linux ``/proc``).

    :param pid: process id.
    :return: (utime + stime of all its threads, s; resident set size, bytes).
    """
    with open(f'/proc/{pid}/stat', 'rb') as fh:
        stat = fh.read().decode()
    fields = stat[stat.rindex(')') + 2:].split()
    ticks = os.sysconf('SC_CLK_TCK')
    cpu = (int(fields[11]) + int(fields[12])) / ticks
    with open(f'/proc/{pid}/statm', 'rb') as fh:
        rss_pages = int(fh.read().split()[1])
    return cpu, rss_pages * os.sysconf('SC_PAGE_SIZE')


def cpu_of(*pids: int) -> tuple[float, ...]:
    """Return the CPU time of each process, s (NaN for one that cannot be read)."""
    out = []
    for pid in pids:
        try:
            out.append(proc_sample(pid)[0])
        except (OSError, ValueError, IndexError):
            out.append(float('nan'))
    return tuple(out)


def loadavg() -> str:
    """Return the machine's 1, 5 and 15 min load averages as text ('' when unreadable)."""
    try:
        return ' '.join(Path('/proc/loadavg').read_text().split()[:3])
    except OSError:
        return ''
