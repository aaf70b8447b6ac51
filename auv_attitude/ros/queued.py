# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Take what is already queued on a subscription, in batches.

:func:`take_queued` and :func:`handle_queued` work on any subscription: the estimator, the
benchmark's relay and receiver take their IMU backlog with them, the recorder drains its
queues at a stop.

**Batches.** With rclpy's executors, every callback costs one wake-up: the wait set is
rebuilt and every timer, service and QoS event of the node is checked, which costs more than
estimating one sample.  :func:`handle_queued` therefore handles, after the message the
executor took, whatever else is already queued on the subscription (up to ``max_batch``), so a
node that falls behind (a burst, a neighbour taking the core) catches up at a lower cost per
message instead of dropping at its queue.  ``max_batch: 1`` is the plain one-message-per-
callback behaviour.  Order and content are unchanged; only the wake-ups are fewer.
"""

from __future__ import annotations

from typing import Callable

from rclpy.exceptions import InvalidHandle


def take_queued(sub):
    """Take one more queued message of ``sub`` (bytes if it is raw), or None when it is empty."""
    try:
        with sub.handle:
            taken = sub.handle.take_message(sub.msg_type, sub.raw)
    except InvalidHandle:  # the node is being destroyed
        return None
    return None if taken is None else taken[0]


def handle_queued(sub, first, handle: Callable, max_batch: int) -> int:
    """
    Handle ``first`` (the message the executor took), then up to ``max_batch - 1`` more.

    :param sub: the rclpy Subscription ``first`` came from.
    :param first: the message given to the callback.
    :param handle: called with each message, in arrival order.
    :param max_batch: most messages handled in this call.
    :return: the number of messages handled.
    """
    handle(first)
    count = 1
    while count < max_batch:
        msg = take_queued(sub)
        if msg is None:
            break
        handle(msg)
        count += 1
    return count
