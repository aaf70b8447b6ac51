# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Progress of the long offline phases (``replay``, ``import``): a line every few seconds.

The commands print the lines on stderr (``[replay   12.3 s] estimator: 3840/8572 IMU messages
[#########...........], ETA 9 s``), as ``sweep`` prints one per cell; stdout keeps only the
results.
"""

from __future__ import annotations

import time
from typing import Callable


#: Seconds between two progress lines of a long phase.
PROGRESS_PERIOD_S = 5.0


class Ticker:
    """Say ``<what>: k/N <unit> [bar], ETA s`` at most every :data:`PROGRESS_PERIOD_S`."""

    def __init__(self, say: Callable[[str], None] | None, what: str, total: int,
                 unit: str = 'messages', period: float = PROGRESS_PERIOD_S) -> None:
        """
        Start timing one phase.

        :param say: receives each line (None: silent).
        :param what: the phase, e.g. ``'estimator'``.
        :param total: the count at the end of the phase.
        :param unit: what is counted.
        :param period: seconds between two lines.
        """
        self.say, self.what, self.total, self.unit = say, what, max(int(total), 1), unit
        self.period = period
        self.last = time.monotonic()
        self.last_done = 0

    def __call__(self, done: int) -> None:
        """Report ``done`` of the total when the period has passed since the last line."""
        if self.say is None:
            return
        now = time.monotonic()
        if now - self.last < self.period:
            return
        rate = (done - self.last_done) / (now - self.last)  # over the last period
        self.last, self.last_done = now, done
        left = (self.total - done) / rate if rate > 0 else float('inf')
        k = round(20 * done / self.total)
        self.say(f'{self.what}: {done}/{self.total} {self.unit} [{"#" * k}{"." * (20 - k)}], '
                 f'ETA {left:.0f} s')
