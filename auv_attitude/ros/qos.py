# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The QoS profiles of the graph, chosen once and written down here.

* IMU input (:func:`input_qos`): sensor data (best effort, depth 5) by default, as imu_tools
  does; ``node.reliability: reliable`` and a larger ``node.depth`` make it lossless behind a
  reliable publisher (replay, the pipeline).
* Estimator and relay outputs (:func:`output_qos`): reliable, depth ``max(100, node.depth)``.
  Reliable publishers serve reliable and best-effort subscribers alike (a best-effort
  publisher cannot feed a reliable subscriber), and the depth lets a reliable subscriber that
  falls behind during a burst (a recorder) lose nothing the input kept.
* Source data (:func:`source_qos`): reliable; KEEP_ALL as fast as possible (lossless for
  subscribers that keep up: the source waits for their acknowledgements), else KEEP_LAST with
  one second of samples.
* The end marker (:func:`latched_qos`): reliable, transient local, depth 1, so a subscriber
  that joins late still gets it.
* Lossless subscriptions (:func:`lossless_qos`): reliable, KEEP_ALL (the evaluator, the
  recorder); they cannot match a best-effort publisher.
"""

from __future__ import annotations

import math

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Smallest depth of the output publishers.
MIN_PUBLISHER_DEPTH = 100


def input_qos(p) -> QoSProfile:
    """
    Return the QoS of the ``imu/data_raw`` subscription.

    :param p: the node's :class:`~auv_attitude.ros.node_params.InputParams`.
    """
    return QoSProfile(reliability=(ReliabilityPolicy.RELIABLE if p.reliability == 'reliable'
                                   else ReliabilityPolicy.BEST_EFFORT),
                      history=HistoryPolicy.KEEP_LAST, depth=p.depth)


def output_qos(p) -> QoSProfile:
    """
    Return the QoS of the output publishers: reliable, depth ``max(100, depth)``.

    :param p: the node's :class:`~auv_attitude.ros.node_params.InputParams`.
    """
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=max(MIN_PUBLISHER_DEPTH, p.depth))


def source_qos(rate_hz: float, real_time_factor: float) -> QoSProfile:
    """
    Return the QoS of a source's data publishers.

    :param rate_hz: sample rate, Hz.
    :param real_time_factor: simulated seconds per wall second (0: as fast as possible).
    """
    fast = real_time_factor == 0.0
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_ALL if fast else HistoryPolicy.KEEP_LAST,
                      depth=max(10, int(math.ceil(rate_hz))))


def latched_qos() -> QoSProfile:
    """Return the QoS of the end marker (publisher and subscriptions)."""
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def lossless_qos(*, reliable: bool = True, transient_local: bool = False) -> QoSProfile:
    """
    Return a KEEP_ALL subscription QoS (depth 1000 as the resource hint).

    :param reliable: reliable (lossless) or best effort (to match a best-effort publisher).
    :param transient_local: also receive what was published before the subscription.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                    else DurabilityPolicy.VOLATILE))
