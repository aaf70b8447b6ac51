# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``bag_player`` node: publish a recorded IMU stream into the ROS graph as if it were live.

It reads the bag's IMU topic (``imu_topic``) and, when present, its ground truth
(``truth_topic``), and publishes them on ``imu/data_raw`` and ``ground_truth/pose`` (relative
names: remap or namespace them) paced by the IMU's header stamps (measurement time) at
``real_time_factor`` (1: the recorded pace; 0: as fast as possible, lossless for reliable
subscribers that keep up), with ``/clock`` following the stamps.  At the end it sends the same
end marker as ``launch_sim`` (:data:`auv_attitude.ros.graph.END_MARKER`, ``samples=<N>``
with N the number of IMU messages), so an ``attitude_evaluator`` and a ``bag_recorder`` close
the run as they do for a simulated launch.  The messages are published as recorded (the CDR
bytes of the bag).

A bag that is missing, corrupt or truncated, lacks the IMU topic or carries it with another type
stops the node at start with exit code 2 and one message naming the problem.
"""

from __future__ import annotations

import sys

from auv_attitude import bags
from auv_attitude.core.params import ConfigError, from_mapping
from auv_attitude.ros import convert, graph
from auv_attitude.ros.declare import declare_dataclass, refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.node_params import BagPlayerParams, PacingParams
from auv_attitude.ros.pacing import PacedPublisher, spin_until_done
from auv_attitude.ros.qos import source_qos
from auv_attitude.ros.recording import load_recording
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu


class BagPlayer(PacedPublisher):
    """Publish one bag's IMU stream, then stop."""

    def __init__(self, **kwargs):
        super().__init__('bag_player', **kwargs)
        flat = declare_dataclass(self, BagPlayerParams, prefix='')
        flat.update(declare_dataclass(self, PacingParams, prefix=''))
        refuse_undeclared(self)
        p = self.params = from_mapping(BagPlayerParams, flat, strict=False)
        self.pacing = from_mapping(PacingParams, flat, strict=False)
        if not p.bag:
            raise ConfigError("parameter 'bag': the path of the bag to play is required")
        try:
            rec = load_recording(p.bag, imu_topic=p.imu_topic,
                                 truth_topic=p.truth_topic or None,
                                 allow_incomplete=p.allow_incomplete)
        except bags.IncompleteBagError as err:
            raise ConfigError(f"parameter 'bag': {err.hint('-p allow_incomplete:=true')}"
                              ) from err
        except bags.BagError as err:
            raise ConfigError(f"parameter 'bag': {err}") from err
        self.imu = rec.imu
        # Truth messages go out just before the first IMU sample not older than them.
        self.truth_at = {}
        k = 0
        for stamp, _, raw in rec.truth:
            while k < len(rec.imu) - 1 and rec.imu[k][0] < stamp:
                k += 1
            self.truth_at.setdefault(k, []).append(raw)
        rate = ((len(rec.imu) - 1) * 1e9 / (rec.imu[-1][0] - rec.imu[0][0])
                if len(rec.imu) > 1 and rec.imu[-1][0] > rec.imu[0][0] else 100.0)
        qos = source_qos(rate, self.pacing.real_time_factor)
        self.pub_imu = self.create_publisher(Imu, graph.IMU_RAW.name, qos)
        self.pub_truth = self.create_publisher(PoseStamped, graph.TRUTH_POSE.name, qos)
        self.pub_clock = self.create_publisher(Clock, graph.CLOCK.name, qos)
        self.get_logger().info(
            f'bag_player: {rec.info.path}: {len(rec.imu)} samples of {p.imu_topic} '
            f'({rate:.1f} Hz), truth {rec.truth_topic or "none"} ({len(rec.truth)}), '
            f'real_time_factor={self.pacing.real_time_factor:g}, clock={p.publish_clock}')
        pubs = dict(zip((t.name for t in graph.PLAYER_DATA),
                        (self.pub_imu, self.pub_truth, self.pub_clock)))
        self.start_pacing(t_ns=[s for s, _, _ in rec.imu], pacing=self.pacing, publishers=pubs)

    def publish_sample(self, k: int) -> None:
        """Publish IMU sample ``k``, the truth due before it, and the clock."""
        if self.params.publish_clock:
            clock = Clock()
            convert.set_stamp(clock.clock, max(0, int(self.imu[k][0])))
            self.send(self.pub_clock, clock)
        for raw in self.truth_at.get(k, ()):
            self.send(self.pub_truth, raw)
        self.send(self.pub_imu, self.imu[k][2])


def main(args=None) -> int:
    """Play the bag to its end, or until Ctrl-C or an external shutdown."""
    return run_node('bag_player', BagPlayer, spin=spin_until_done, args=args)


if __name__ == '__main__':
    sys.exit(main())
