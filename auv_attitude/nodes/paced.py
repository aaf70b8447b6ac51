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
Publish a prepared sequence of stamped samples at a paced or an as-fast-as-possible rate.

The common engine of ``launch_sim`` (a simulated launch) and ``bag_player`` (a recorded one):
wait for subscribers, publish sample ``k`` when ``stamp_k - stamp_0`` of simulated time has
passed at ``real_time_factor`` (0: as fast as possible, in blocks), then wait for every
reliable subscriber to acknowledge everything and send the end marker ``launch_sim/finished``
(std_msgs/Header, transient local: ``stamp`` = last sample, ``frame_id`` = ``samples=<N>``).
"""

from __future__ import annotations

import math
import time

from auv_attitude import convert
from auv_attitude.core.params import ConfigError
import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header


class PacedPublisher(Node):
    """
    Base class: subclasses fill ``t_ns`` and implement ``publish_sample``.

    Subclasses call :meth:`start_pacing` at the end of their ``__init__`` once their
    publishers exist (create them with :meth:`data_qos`).
    """

    def data_qos(self, rate_hz: float, real_time_factor: float) -> QoSProfile:
        """
        Return the QoS of the data publishers.

        RELIABLE always; KEEP_ALL in the as-fast-as-possible mode (lossless for subscribers that
        keep up, because the end waits for their acknowledgements), else KEEP_LAST with one
        second of samples.

        :param rate_hz: sample rate, Hz.
        :param real_time_factor: simulated seconds per wall second (0: as fast as possible).
        """
        fast = real_time_factor == 0.0
        return QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                          history=HistoryPolicy.KEEP_ALL if fast else HistoryPolicy.KEEP_LAST,
                          depth=max(10, int(math.ceil(rate_hz))))

    def start_pacing(self, *, t_ns: np.ndarray, real_time_factor: float, wait: dict,
                     wait_timeout: float, block_size: int, data_publishers: list) -> None:
        """
        Start publishing from a timer.

        :param t_ns: (N,) stamps of the samples, ns, increasing.
        :param real_time_factor: simulated seconds per wall second (0: as fast as possible).
        :param wait: {publisher: n}: start when each publisher has matched at least n
            subscriptions (so no subscriber misses the first samples).
        :param wait_timeout: start anyway after this many seconds (with a warning).
        :param block_size: samples per timer tick in the as-fast-as-possible mode.
        :param data_publishers: publishers whose acknowledgements are awaited at the end.
        """
        self.t_ns = np.asarray(t_ns, dtype=np.int64)
        self.n_samples = int(self.t_ns.size)
        self._rtf = real_time_factor
        self._wait = dict(wait)
        self._wait_timeout = wait_timeout
        self._block = block_size
        self._data_pubs = data_publishers
        latched = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, depth=1,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_finished = self.create_publisher(Header, 'launch_sim/finished', latched)
        self.next_index = 0
        self.published = 0
        self.done = False
        self.start_wall = None
        self.wait_start = time.monotonic()
        self.timer = self.create_timer(0.0 if real_time_factor == 0.0 else 0.002, self._tick)

    def publish_sample(self, k: int) -> None:
        """Publish sample ``k`` on every data topic (implemented by subclasses)."""
        raise NotImplementedError

    def finished_text(self, wall_s: float) -> str:
        """Return the INFO line logged at the end (subclasses may add to it)."""
        return f'{self.get_name()} finished: {self.published} samples in {wall_s:.2f} s wall'

    def _ready(self) -> bool:
        short = {pub.topic_name: (pub.get_subscription_count(), n)
                 for pub, n in self._wait.items() if pub.get_subscription_count() < n}
        if not short:
            return True
        if time.monotonic() - self.wait_start > self._wait_timeout:
            self.get_logger().warning(
                'subscribers after ' + f'{self._wait_timeout:g} s: ' + ', '.join(
                    f'{t} {have} of {n}' for t, (have, n) in short.items())
                + '; starting anyway')
            return True
        return False

    def _tick(self) -> None:
        if self.done:
            return
        if self.start_wall is None:
            if not self._ready():
                return
            self.start_wall = time.monotonic()
        if self._rtf == 0.0:
            end = min(self.n_samples, self.next_index + self._block)
        else:
            sim_ns = self.t_ns[0] + (time.monotonic() - self.start_wall) * self._rtf * 1e9
            end = int(np.searchsorted(self.t_ns, sim_ns, side='right'))
        for k in range(self.next_index, end):
            self.publish_sample(k)
            self.published += 1
        self.next_index = max(self.next_index, end)
        if self.next_index >= self.n_samples:
            self._finish()

    def _finish(self) -> None:
        self.done = True
        for pub in self._data_pubs:
            if not pub.wait_for_all_acked(Duration(seconds=30.0)):
                self.get_logger().warning(
                    f'{pub.topic_name}: not every subscriber acknowledged every sample')
        msg = Header()
        convert.set_stamp(msg.stamp, int(self.t_ns[-1]) if self.n_samples else 0)
        msg.frame_id = convert.finished_frame_id(self.published)
        self.pub_finished.publish(msg)
        self.get_logger().info(self.finished_text(time.monotonic() - self.start_wall))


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


def spin_until_done(node: PacedPublisher) -> None:
    """Spin until the node has published everything, then let late joiners fetch the marker."""
    while rclpy.ok() and not node.done:
        rclpy.spin_once(node, timeout_sec=0.1)
    end = time.monotonic() + 0.5
    while node.done and rclpy.ok() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
