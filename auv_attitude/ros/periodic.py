# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0
"""
The estimator's ``low_cpu`` input mode: wake on a period and handle what is queued, as bytes.

With ``node.input_mode: low_cpu`` the ``imu/data_raw`` subscription is raw (serialised CDR
bytes) and the executor never waits on it (:class:`NotWaited`): a thread of its own wakes
every ``node.period``, takes whatever is queued (:func:`auv_attitude.ros.queued.take_queued`,
up to ``node.max_batch`` at a time, until the queue is empty), reads each message with
:func:`auv_attitude.ros.cdr.decode_imu`, runs the node's estimator on it, and publishes the
outputs that have a subscriber as CDR bytes (:func:`auv_attitude.ros.cdr.estimate_bytes`).
The values come from :func:`auv_attitude.ros.estimates.estimate_values`, as the messages of
the ``low_latency`` mode do, so both modes publish the same messages for the same input.

Where the CPU goes (``docs/BENCHMARKS.md`` has the figures): one rclpy executor wake-up costs
far more than estimating a sample (the wait set is rebuilt, every timer, service and event of
the node checked), and so does turning a message into a Python object and back.  A thread
that sleeps between periods wakes for a fraction of that, and the bytes path skips both
conversions.  The price is latency: a message waits for the next wake-up, half a period on
average.  The queue (``node.depth``) must hold the messages of one period at the input rate, or
the oldest are dropped (counted under ``missing``, and a wake-up that finds the queue full
warns, throttled).

A message :func:`~auv_attitude.ros.cdr.decode_imu` leaves alone (big-endian, an unusual
``frame_id``) is deserialised by rclpy and handled as in the ``low_latency`` mode; one that
rclpy cannot deserialise either is counted as unreadable (``nonfinite``) and warned about.
(In the ``low_latency`` mode rmw_fastrtps_cpp drops such a message before the node sees it,
uncounted.)  The thread holds the node's lock while it handles a batch, so parameter changes,
``/diagnostics`` and the closing report, which the executor runs, see consistent counters.
An exception in the thread is raised again in the executor, as a callback's would be.
"""

from __future__ import annotations

import threading
import time

from auv_attitude.ros import cdr
from auv_attitude.ros.estimates import estimate_values, TF
from auv_attitude.ros.queued import take_queued
from rclpy.callback_groups import CallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu


class NotWaited(CallbackGroup):
    """A callback group whose entities the executor never waits on nor runs (taken by hand)."""

    def can_execute(self, entity) -> bool:
        """Return False: the executor leaves the entity out of its wait set."""
        return False

    def beginning_execution(self, entity) -> bool:
        """Return False: nothing of this group is run by an executor."""
        return False

    def ending_execution(self, entity) -> None:
        """Do nothing (nothing began)."""


def _never_called(_msg) -> None:
    raise AssertionError('a NotWaited subscription has no callback')


class PeriodicInput:
    """
    The raw ``imu/data_raw`` subscription of a node and the thread that handles it.

    The node provides ``lock`` (held while a batch is handled), ``listened()``, ``pubs``
    {relative topic: publisher}, ``node_params``, ``boundary`` (its
    :class:`~auv_attitude.ros.boundary.EstimatorBoundary`), ``stream``,
    ``estimate(t_ns, f_flu, omega_flu)`` (the
    StreamResult or None, counted and warned about), ``handle_message(msg, topics)`` (the
    ``low_latency`` handling of a deserialised message) and ``unreadable(err)``.
    """

    def __init__(self, node, topic: str, qos, *, period: float, max_batch: int):
        """
        Subscribe (raw, never waited on) and start the thread.

        :param node: the estimator node (see the class docstring).
        :param topic: the input topic.
        :param qos: its QoS profile.
        :param period: wake-up period, s.
        :param max_batch: most messages taken before they are handled.
        """
        self.node = node
        self.period = float(period)
        self.max_batch = int(max_batch)
        self.sub = node.create_subscription(Imu, topic, _never_called, qos,
                                            callback_group=NotWaited(), raw=True)
        #: Wake-ups and messages taken so far (what the tests look at).
        self.wakeups = 0
        self.taken = 0
        self._frame_tails: dict = {}
        self._error: BaseException | None = None
        self._raise = node.create_guard_condition(self._raise_error)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name='imu_input', daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the thread and wait for it, at most a period (what is queued is not handled)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join()

    def _run(self) -> None:
        due = time.monotonic()
        try:
            while True:
                due += self.period
                delay = due - time.monotonic()
                if delay < -self.period:  # late by more than a period: no burst to catch up
                    due -= delay
                if delay > 0.0:
                    time.sleep(delay)  # its cost: auv_attitude/bench/wakeups.py
                if self._stop.is_set():
                    return
                self.wakeups += 1
                self.take_and_handle()
        except Exception as err:  # raised again in the executor
            if self._stop.is_set() or not self.node.context.ok():
                return  # shutting down: the handles go away under the thread
            self._error = err
            self._raise.trigger()

    def _raise_error(self) -> None:
        if self._error is not None:
            raise self._error

    def take_and_handle(self) -> int:
        """
        Take and handle what is queued, ``max_batch`` messages at a time, until it is empty.

        :return: the number of messages handled.
        """
        handled = 0
        while True:
            batch = []
            while len(batch) < self.max_batch:
                raw = take_queued(self.sub)
                if raw is None:
                    break
                batch.append(raw)
            if batch:
                self.taken += len(batch)
                with self.node.lock:
                    self.handle_batch(batch)
                handled += len(batch)
            if len(batch) < self.max_batch:
                break
        depth = self.node.node_params.depth
        if handled >= depth:
            self.node.get_logger().warning(
                f'the input queue was full at a wake-up ({handled} messages, node.depth '
                f'{depth}): older messages may have been dropped (counted under missing); '
                'raise node.depth or lower node.period', throttle_duration_sec=5.0)
        return handled

    def handle_batch(self, batch: list) -> None:
        """
        Estimate and publish each serialised Imu of ``batch``, in order.

        :param batch: CDR bytes of sensor_msgs/Imu messages.
        """
        node = self.node
        topics = node.listened()  # once per batch, as the low_latency mode
        pubs = node.pubs
        out = node.boundary.out
        # The bytes path keeps the input's frame and vectors: a mount, a base_frame or a /tf
        # subscriber (a TFMessage has no CDR writer here) take rclpy's messages instead, and
        # so does a frame_id longer than the outputs take (decode_imu leaves it to rclpy).
        as_bytes = out.q_mount is None and not out.base_frame and TF not in topics
        for raw in batch:
            msg = cdr.decode_imu(raw) if as_bytes else None
            if msg is None:
                self._deserialised(raw, topics)
                continue
            res = node.estimate(msg.t_ns, msg.f_flu, msg.omega_flu)
            if res is None:
                continue
            values = estimate_values(res, out, node.boundary.covariance(res, topics), topics,
                                     msg.covariances(), None, msg.omega_flu)
            for name, data in cdr.estimate_bytes(msg, values, self._frame_tails).items():
                pubs[name].publish(data)

    def _deserialised(self, raw: bytes, topics: frozenset) -> None:
        """Handle a message the CDR reader leaves alone as the low_latency mode would."""
        try:
            msg = deserialize_message(raw, Imu)
        except (_rclpy.RMWError, _rclpy.RCLError, ValueError, TypeError) as err:
            self.node.unreadable(err)
            return
        self.node.handle_message(msg, topics)
