# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Publish a prepared sequence of stamped samples at a paced or an as-fast-as-possible rate.

The common engine of ``launch_sim`` (a simulated launch) and ``bag_player`` (a recorded one):
wait for subscribers, publish sample ``k`` when ``stamp_k - stamp_0`` of simulated time has
passed at ``real_time_factor`` (0: as fast as possible, in blocks), then wait for every
reliable subscriber to acknowledge everything and send the end marker
(:data:`auv_attitude.ros.graph.END_MARKER`, std_msgs/Header, transient local: ``stamp`` =
last sample, ``frame_id`` = ``samples=<N>``).
"""

from __future__ import annotations

import time

from auv_attitude.ros import convert, graph, qos
from auv_attitude.ros.declare import NamedRefusals
from auv_attitude.ros.node_params import PacingParams
from auv_attitude.ros.waits import parse_wait_for, SubscriberWait
import numpy as np
import rclpy
from rclpy.duration import Duration
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from std_msgs.msg import Header

#: As fast as possible: longest wait for a reliable subscriber to make room, s (then fail).
STALL_TIMEOUT_S = 30.0


class PacedPublisher(NamedRefusals, Node):
    """
    Base class: subclasses implement ``publish_sample``.

    Subclasses declare :class:`~auv_attitude.ros.node_params.PacingParams` with their own
    parameters and call :meth:`start_pacing` at the end of their ``__init__`` once their
    publishers exist (created with :func:`auv_attitude.ros.qos.source_qos`).
    """

    def start_pacing(self, *, t_ns: np.ndarray, pacing: PacingParams,
                     publishers: dict) -> None:
        """
        Start publishing from a timer.

        :param t_ns: (N,) stamps of the samples, ns, increasing.
        :param pacing: rate and start conditions (``wait_for_subscribers`` counts the
            subscribers of ``imu/data_raw``).
        :param publishers: {relative topic: publisher} of the data topics; their
            acknowledgements are awaited at the end.
        """
        self.t_ns = np.asarray(t_ns, dtype=np.int64)
        self.n_samples = int(self.t_ns.size)
        self.pacing = pacing
        wait = parse_wait_for(pacing.wait_for, publishers)
        raw = publishers[graph.IMU_RAW.name]
        wait[raw] = max(wait.get(raw, 0), pacing.wait_for_subscribers)
        self._wait = SubscriberWait(wait, pacing.wait_timeout)
        self._data_pubs = list(publishers.values())
        self.pub_finished = self.create_publisher(Header, graph.END_MARKER.name,
                                                  qos.latched_qos())
        self.next_index = 0
        self.published = 0
        self.stalls = 0
        self.done = False
        self.start_wall = None
        rtf = pacing.real_time_factor
        self.timer = self.create_timer(0.0 if rtf == 0.0 else 0.002, self._tick)

    def publish_sample(self, k: int) -> None:
        """Publish sample ``k`` on every data topic with :meth:`send` (by subclasses)."""
        raise NotImplementedError

    def send(self, pub, msg) -> None:
        """
        Publish one message; while a reliable subscriber is too far behind, wait and retry.

        A KEEP_ALL writer (the as-fast-as-possible mode) holds only so many samples that a
        reliable subscriber has not acknowledged (Fast DDS documents a default resource limit
        of 400 samples per instance; rmw_fastrtps may set its own).  Past that, ``publish``
        does not block for good: it fails after the writer's blocking time (100 ms by default)
        with "cannot publish data".
        That is back-pressure, not an error: the message is sent again every 5 ms until there
        is room, for up to :data:`STALL_TIMEOUT_S`.  Each such wait is counted
        (``self.stalls``) and reported at the end.

        :param pub: one of the node's publishers.
        :param msg: the message (or its CDR bytes).
        :raises RuntimeError: naming the topic when no room came within the time-out.
        """
        deadline = None
        while True:
            try:
                pub.publish(msg)
                return
            except _rclpy.RCLError as err:
                if 'cannot publish data' not in str(err):
                    raise
                now = time.monotonic()
                if deadline is None:
                    deadline = now + STALL_TIMEOUT_S
                    self.stalls += 1
                elif now > deadline:
                    raise RuntimeError(
                        f'{pub.topic_name}: a reliable subscriber took nothing for '
                        f'{STALL_TIMEOUT_S:g} s ({err})') from err
                time.sleep(0.005)

    def finished_text(self, wall_s: float) -> str:
        """Return the INFO line logged at the end (subclasses may add to it)."""
        return f'{self.get_name()} finished: {self.published} samples in {wall_s:.2f} s wall'

    def _tick(self) -> None:
        if self.done:
            return
        p = self.pacing
        if self.start_wall is None:
            if not self._wait.ready(self.get_logger(), 'starting'):
                return
            self.start_wall = time.monotonic()
        if p.real_time_factor == 0.0:
            end = min(self.n_samples, self.next_index + p.block_size)
        else:
            sim_ns = (self.t_ns[0]
                      + (time.monotonic() - self.start_wall) * p.real_time_factor * 1e9)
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
        msg.frame_id = graph.finished_frame_id(self.published)
        self.pub_finished.publish(msg)
        self.get_logger().info(self.finished_text(time.monotonic() - self.start_wall) + (
            f'; {self.stalls} publishes waited for a reliable subscriber to catch up'
            if self.stalls else ''))


def spin_until_done(node: PacedPublisher) -> None:
    """Spin until the node has published everything, then let late joiners fetch the marker."""
    while rclpy.ok() and not node.done:
        rclpy.spin_once(node, timeout_sec=0.1)
    end = time.monotonic() + 0.5
    while node.done and rclpy.ok() and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
