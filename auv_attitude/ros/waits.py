# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Wait until a node's publishers have matched enough subscriptions, or a time-out passes.

The sources wait so before their first sample, the estimator before it subscribes to its
input, so that no subscriber misses a message.  The conditions are read from a ``wait_for``
parameter (entries ``'<topic>=<n>'``, :func:`parse_wait_for`).
"""

from __future__ import annotations

import time

from auv_attitude.core.params import ConfigError


class SubscriberWait:
    """Wait until publishers have matched enough subscriptions, or a time-out passes."""

    def __init__(self, wait: dict, timeout: float):
        """
        Start waiting now.

        :param wait: {publisher: minimum matched subscriptions}.
        :param timeout: after this many seconds :meth:`ready` gives up waiting (with a warning).
        """
        self.wait = dict(wait)
        self.timeout = timeout
        self.start = time.monotonic()

    def ready(self, logger, what: str) -> bool:
        """
        Return whether to go on: every publisher is matched, or the time is up.

        :param logger: node logger, for the warning on a time-out.
        :param what: what happens anyway on a time-out, for the warning.
        """
        short = {pub.topic_name: (pub.get_subscription_count(), n)
                 for pub, n in self.wait.items() if pub.get_subscription_count() < n}
        if not short:
            return True
        if time.monotonic() - self.start < self.timeout:
            return False
        logger.warning(f'after {self.timeout:g} s, matched subscribers: ' + ', '.join(
            f'{t} {have} of {n}' for t, (have, n) in short.items()) + f'; {what} anyway')
        return True


def parse_wait_for(entries, publishers: dict) -> dict:
    """
    Read a ``wait_for`` parameter: entries ``'<topic>=<n>'`` naming the node's data topics.

    :param entries: the parameter value (list of strings).
    :param publishers: {relative topic name: publisher} of the node.
    :return: {publisher: n}.
    :raises ConfigError: on an unknown topic or a malformed entry.
    """
    out = {}
    for entry in entries:
        topic, sep, n = str(entry).partition('=')
        if not sep or not n.strip().isdigit() or topic.strip() not in publishers:
            raise ConfigError(f"parameter 'wait_for': {entry!r} is not <topic>=<count> with "
                              f'a topic among {", ".join(publishers)}')
        out[publishers[topic.strip()]] = int(n)
    return out
