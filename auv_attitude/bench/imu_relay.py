# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The bare relay: the rclpy ceiling that the estimator's throughput is measured against.

Subscribes ``imu/data_raw`` (sensor_msgs/Imu) and republishes every message, unchanged, on
``imu/data`` (sensor_msgs/Imu).  Nothing else: no conversion, no estimator, no extra topic.
:mod:`auv_attitude.bench.bench_nodes` runs it (``python -m auv_attitude.bench.imu_relay``) in
place of ``attitude_estimator`` so that the benchmark separates what rclpy and the middleware
cost on this machine from what the estimator adds.  It is a benchmark tool, not an installed
node of the package.

QoS and batches: the same as ``attitude_estimator``'s, from the same code
(:mod:`auv_attitude.ros.qos`, :mod:`auv_attitude.ros.queued`), so the comparison is fair.
The subscription is sensor-data (best effort, depth 5) by default;
``node.reliability: reliable`` and a larger ``node.depth`` make it lossless behind a reliable
publisher.  The publisher is reliable with a
depth of ``max(100, node.depth)``.

Parameters (read-only): ``node.reliability`` (best_effort | reliable), ``node.depth``
(messages) and ``node.max_batch`` (messages per wake-up; ``1`` makes it the plain
one-callback-per-message relay), with the same meaning and defaults as the estimator's.
"""

from __future__ import annotations

import sys

from auv_attitude.core.params import from_mapping
from auv_attitude.ros import graph
from auv_attitude.ros.declare import declare_dataclass, NamedRefusals, refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.node_params import InputParams
from auv_attitude.ros.qos import input_qos, output_qos
from auv_attitude.ros.queued import handle_queued
from rclpy.node import Node
from sensor_msgs.msg import Imu


class ImuRelay(NamedRefusals, Node):
    """Republish every imu/data_raw message on imu/data, unchanged."""

    def __init__(self, **kwargs):
        super().__init__('imu_relay', **kwargs)
        flat = declare_dataclass(self, InputParams, prefix='node.')
        refuse_undeclared(self)
        self.node_params = np_ = from_mapping(InputParams, flat, prefix='node.')
        out_qos = output_qos(np_)
        self.pub = self.create_publisher(Imu, graph.ESTIMATE_IMU.name, out_qos)
        self.sub = self.create_subscription(Imu, graph.ESTIMATOR_INPUT.name, self._on_imu,
                                            input_qos(np_))
        self.get_logger().info(
            f'imu_relay: {self.sub.topic_name} -> {self.pub.topic_name}, input QoS '
            f'{np_.reliability}/{np_.depth}, '
            f'output reliable/{out_qos.depth}, node.max_batch {np_.max_batch}')

    def _on_imu(self, msg: Imu) -> None:
        handle_queued(self.sub, msg, self.pub.publish, self.node_params.max_batch)


def main(args=None) -> int:
    """Run the relay until Ctrl-C or an external shutdown."""
    return run_node('imu_relay', ImuRelay, args=args)


if __name__ == '__main__':
    sys.exit(main())
