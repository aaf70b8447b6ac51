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
How the nodes take ``imu/data_raw``: the input QoS, the output QoS, and batched taking.

:func:`take_queued` and :func:`handle_queued` work on any subscription (the recorder and the
benchmark's receiver use them too).

``attitude_estimator`` and the benchmark's ``imu_relay`` share these so that the relay stays
a fair ceiling: the same subscription, the same publishers, the same way of catching up.

**Batches.** With rclpy's executors, every callback costs one wake-up: the wait set is
rebuilt and every timer, service and QoS event of the node is checked, which costs more than
estimating one sample.  :func:`handle_queued` therefore handles, after the message the
executor took, whatever else is already queued on the subscription (up to ``max_batch``), so a
node that falls behind (a burst, a neighbour taking the core) catches up at a lower cost per
message instead of dropping at its queue.  ``max_batch: 1`` is the plain one-message-per-
callback behaviour.  Order and content are unchanged; only the wake-ups are fewer.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from auv_attitude.core.params import param
from rclpy.exceptions import InvalidHandle
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Smallest depth of the output publishers.
MIN_PUBLISHER_DEPTH = 100


@dataclasses.dataclass(frozen=True)
class InputParams:
    """The input subscription's parameters (prefix ``node.``), shared by the IMU nodes."""

    reliability: str = param('best_effort', unit='', choices=('best_effort', 'reliable'),
                             description='QoS reliability of the imu/data_raw subscription: '
                                         'best_effort (sensor data) or reliable')
    depth: int = param(5, unit='messages', low=1, high=100000,
                       description='QoS depth of the imu/data_raw subscription')
    max_batch: int = param(
        100, unit='messages', low=1, high=100000,
        description='Most queued imu/data_raw messages handled in one executor wake-up '
                    '(1 = one message per wake-up, as a plain rclpy callback)')


def input_qos(p: InputParams) -> QoSProfile:
    """Return the QoS of the ``imu/data_raw`` subscription."""
    return QoSProfile(reliability=(ReliabilityPolicy.RELIABLE if p.reliability == 'reliable'
                                   else ReliabilityPolicy.BEST_EFFORT),
                      history=HistoryPolicy.KEEP_LAST, depth=p.depth)


def output_qos(p: InputParams) -> QoSProfile:
    """
    Return the QoS of the output publishers: reliable, depth ``max(100, depth)``.

    Reliable publishers serve reliable and best-effort subscribers alike, and the depth lets
    a reliable subscriber that falls behind during a burst (a recorder) lose nothing the input
    kept.
    """
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=max(MIN_PUBLISHER_DEPTH, p.depth))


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
