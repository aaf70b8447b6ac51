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
The ``imu_relay`` node: the rclpy ceiling that the estimator's throughput is measured against.

Subscribes ``imu/data_raw`` (sensor_msgs/Imu) and republishes every message, unchanged, on
``imu/data`` (sensor_msgs/Imu).  Nothing else: no conversion, no estimator, no extra topic.
:mod:`auv_attitude.bench_nodes` runs it in place of ``attitude_estimator`` so that the
benchmark separates what rclpy and the middleware cost on this machine from what the
estimator adds.

QoS: the same choices as ``attitude_estimator`` so the comparison is fair.  The subscription
is sensor-data (best effort, depth 5) by default; ``node.reliability: reliable`` and a larger
``node.depth`` make it lossless behind a reliable publisher.  The publisher is reliable with a
depth of ``max(100, node.depth)``.

Parameters (read-only): ``node.reliability`` (best_effort | reliable) and ``node.depth``
(messages), with the same meaning and defaults as the estimator's.
"""

from __future__ import annotations

import dataclasses
import sys

from auv_attitude.core.params import from_mapping, param
from auv_attitude.nodes.entry import run_node
from auv_attitude.nodes.ros_params import declare_dataclass
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

#: Smallest depth of the imu/data publisher (as attitude_estimator's publishers).
MIN_PUBLISHER_DEPTH = 100


@dataclasses.dataclass(frozen=True)
class RelayParams:
    """Parameters of the relay (prefix ``node.``), mirroring attitude_estimator's QoS ones."""

    reliability: str = param('best_effort', unit='', choices=('best_effort', 'reliable'),
                             description='QoS reliability of the imu/data_raw subscription: '
                                         'best_effort (sensor data) or reliable')
    depth: int = param(5, unit='messages', low=1, high=100000,
                       description='QoS depth of the imu/data_raw subscription')


class ImuRelay(Node):
    """Republish every imu/data_raw message on imu/data, unchanged."""

    def __init__(self, **kwargs):
        super().__init__('imu_relay', **kwargs)
        flat = declare_dataclass(self, RelayParams, prefix='node.')
        self.node_params = from_mapping(RelayParams, flat, prefix='node.')
        np_ = self.node_params
        sub_qos = QoSProfile(
            reliability=(ReliabilityPolicy.RELIABLE if np_.reliability == 'reliable'
                         else ReliabilityPolicy.BEST_EFFORT),
            history=HistoryPolicy.KEEP_LAST, depth=np_.depth)
        pub_depth = max(MIN_PUBLISHER_DEPTH, np_.depth)
        self.pub = self.create_publisher(
            Imu, 'imu/data', QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                                        history=HistoryPolicy.KEEP_LAST, depth=pub_depth))
        self.sub = self.create_subscription(Imu, 'imu/data_raw', self._on_imu, sub_qos)
        self.get_logger().info(
            f'imu_relay: imu/data_raw -> imu/data, input QoS {np_.reliability}/{np_.depth}, '
            f'output reliable/{pub_depth}')

    def _on_imu(self, msg: Imu) -> None:
        self.pub.publish(msg)


def main(args=None) -> int:
    """Run the relay until Ctrl-C or an external shutdown."""
    return run_node('imu_relay', ImuRelay, args=args)


if __name__ == '__main__':
    sys.exit(main())
