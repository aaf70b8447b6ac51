# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Input-rate and stamp-delay checks in the shape ``diagnostic_updater`` users read (no ROS).

:class:`TopicStatus` is the pair of checks diagnostic_updater's ``TopicDiagnostic`` makes of
a topic (its ``FrequencyStatus`` and ``TimeStampStatus``): the same summary messages and
value names, the same rule that the worst level wins and the messages are joined with '; '.

* Rate: the events of the last ``window`` reports (diagnostics periods) over their duration,
  against the expected rate; WARN outside ``expected * (1 +- tolerance)``, ERROR when nothing
  arrived in the window.
* Stamps: the delay of each sample, the node clock's time at arrival minus the header stamp,
  over the last report; ERROR when one was later than ``max_delay`` or earlier than
  ``min_delay`` (stamped in the future), or stamped zero; WARN when no sample came.
"""

from __future__ import annotations

import collections
import math

#: DiagnosticStatus levels (diagnostic_msgs: OK 0, WARN 1, ERROR 2).
OK, WARN, ERROR = 0, 1, 2


class TopicStatus:
    """Rate and stamp checks of one input topic (see the module docstring)."""

    def __init__(self, rate_tolerance: float, min_delay: float, max_delay: float,
                 window: int = 5):
        """
        Start with no events.

        :param rate_tolerance: fraction of the expected rate; 0 turns the rate check off.
        :param min_delay: s, most negative delay accepted (a stamp in the future).
        :param max_delay: s, largest delay accepted; 0 turns the stamp check off.
        :param window: reports the rate is measured over (diagnostic_updater's window_size).
        """
        self.rate_tolerance = float(rate_tolerance)
        self.min_delay, self.max_delay = float(min_delay), float(max_delay)
        self.count = 0
        self._history = collections.deque(maxlen=window + 1)  # (time ns, count)
        self._early = math.inf
        self._late = -math.inf
        self._zero = False
        self.late_reports = self.early_reports = self.zero_reports = 0

    def tick(self, now_ns: int, stamp_ns: int) -> None:
        """
        Count one sample.

        :param now_ns: the node clock when it was taken, ns.
        :param stamp_ns: its header stamp, ns.
        """
        self.count += 1
        if stamp_ns == 0:
            self._zero = True
            return
        delay = (now_ns - stamp_ns) * 1e-9
        if delay < self._early:
            self._early = delay
        if delay > self._late:
            self._late = delay

    def report(self, now_ns: int, expected_rate: float | None) -> tuple[int, str, list]:
        """
        Close a report period and give its status.

        :param now_ns: the node clock now, ns.
        :param expected_rate: Hz, or None while it is being learned (no rate check).
        :return: (level, message, [(key, value str)]), diagnostic_updater's names.
        """
        self._history.append((now_ns, self.count))
        levels, messages, values = [], [], []
        if self.rate_tolerance > 0.0:
            t0, c0 = self._history[0]
            events, duration = self.count - c0, (now_ns - t0) * 1e-9
            rate = events / duration if duration > 0.0 else 0.0
            values += [('Events in window', str(events)),
                       ('Events since startup', str(self.count)),
                       ('Duration of window (s)', f'{duration:.6f}'),
                       ('Actual frequency (Hz)', f'{rate:.6f}')]
            if expected_rate is None:
                values.append(('Target frequency (Hz)', 'learning'))
            else:
                values += [('Target frequency (Hz)', f'{expected_rate:.6f}'),
                           ('Tolerance (%)', f'{100.0 * self.rate_tolerance:g}')]
            if len(self._history) < 2:
                pass  # the first report has no window yet
            elif events == 0:
                levels.append(ERROR)
                messages.append('No events recorded.')
            elif expected_rate is not None and rate < expected_rate * (1 - self.rate_tolerance):
                levels.append(WARN)
                messages.append('Frequency too low.')
            elif expected_rate is not None and rate > expected_rate * (1 + self.rate_tolerance):
                levels.append(WARN)
                messages.append('Frequency too high.')
        if self.max_delay > 0.0:
            seen = self._late != -math.inf
            if not seen and not self._zero:
                levels.append(WARN)
                messages.append('No data since last update.')
            if seen and self._early < self.min_delay:
                self.early_reports += 1
                levels.append(ERROR)
                messages.append('Timestamps too far in future seen.')
            if seen and self._late > self.max_delay:
                self.late_reports += 1
                levels.append(ERROR)
                messages.append('Timestamps too late.')
            if self._zero:
                self.zero_reports += 1
                levels.append(ERROR)
                messages.append('Zero timestamp seen.')
            if seen:
                values += [('Earliest timestamp delay:', f'{self._early:.6f}'),
                           ('Latest timestamp delay:', f'{self._late:.6f}')]
            values += [('Earliest acceptable timestamp delay:', f'{self.min_delay:.6f}'),
                       ('Latest acceptable timestamp delay:', f'{self.max_delay:.6f}'),
                       ('Late diagnostic update count:', str(self.late_reports)),
                       ('Early diagnostic update count:', str(self.early_reports)),
                       ('Zero seen diagnostic update count:', str(self.zero_reports))]
            self._early, self._late, self._zero = math.inf, -math.inf, False
        if not levels:
            return OK, ('Desired frequency met' if self.rate_tolerance > 0.0
                        else 'Timestamps are reasonable.'), values
        return max(levels), '; '.join(messages), values
