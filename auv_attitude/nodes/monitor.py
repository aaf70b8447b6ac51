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
A watcher node for ``auv-attitude run``: counts and checks what ``launch_sim`` publishes.

It subscribes RELIABLE/KEEP_ALL (so it can account for every message), checks that stamps
increase, that the raw IMU, the true IMU and the truth pose carry identical stamps, and records
frames and covariances for the summary.
"""

from __future__ import annotations

import dataclasses
import time

from auv_attitude import convert
from geometry_msgs.msg import PoseStamped
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Header

TOPICS = (('imu/data_raw', Imu), ('imu/data_true', Imu), ('ground_truth/pose', PoseStamped),
          ('/clock', Clock))


@dataclasses.dataclass
class TopicStats:
    """What arrived on one topic."""

    type_name: str
    count: int = 0
    stamps: list = dataclasses.field(default_factory=list)
    last: object = None


@dataclasses.dataclass
class LaunchSummary:
    """Everything ``auv-attitude run`` reports about one simulated launch."""

    topics: dict
    finished_stamp_ns: int | None
    wall_s: float

    def render(self) -> str:
        """Return the summary as a text table."""
        lines = [f'{"topic":<20} {"type":<28} {"messages":>8} {"first [s]":>10} '
                 f'{"last [s]":>9} {"rate [Hz]":>9} {"stamps":>9}']
        for name, st in self.topics.items():
            s = np.asarray(st.stamps, dtype=np.int64)
            ok = 'increase' if s.size < 2 or np.all(np.diff(s) > 0) else 'NOT MONO'
            rate = (s.size - 1) / ((s[-1] - s[0]) / 1e9) if s.size > 1 else float('nan')
            first = s[0] / 1e9 if s.size else float('nan')
            last = s[-1] / 1e9 if s.size else float('nan')
            lines.append(f'{name:<20} {st.type_name:<28} {st.count:>8d} {first:>10.3f} '
                         f'{last:>9.3f} {rate:>9.1f} {ok:>9}')
        raw = self.topics['imu/data_raw']
        same = all(self.topics[n].stamps == raw.stamps
                   for n in ('imu/data_true', 'ground_truth/pose'))
        lines.append(f'stamps of imu/data_raw, imu/data_true, ground_truth/pose identical: '
                     f'{"yes" if same else "NO"}')
        if raw.last is not None:
            m = raw.last
            _, f, w = convert.imu_arrays(m)
            acc_sd = np.sqrt(np.asarray(m.linear_acceleration_covariance)[[0, 4, 8]])
            gyr_sd = np.sqrt(np.asarray(m.angular_velocity_covariance)[[0, 4, 8]])
            lines.append(f'imu/data_raw frame_id {m.header.frame_id!r}; last sample: '
                         f'f_flu = ({f[0]:+.3f}, {f[1]:+.3f}, {f[2]:+.3f}) m/s^2, '
                         f'|f| = {np.linalg.norm(f):.4f} m/s^2, '
                         f'omega_flu = ({w[0]:+.4f}, {w[1]:+.4f}, {w[2]:+.4f}) rad/s')
            lines.append(f'  per-sample stddev: accel {acc_sd[0]:.4g} m/s^2, gyro '
                         f'{gyr_sd[0]:.4g} rad/s; orientation_covariance[0] = '
                         f'{m.orientation_covariance[0]:g} (not reported)')
        truth = self.topics['ground_truth/pose']
        if truth.stamps:
            lines.append(f'ground_truth/pose frame_id {truth.last.header.frame_id!r}; '
                         f'launch_sim/finished at {self.finished_stamp_ns / 1e9:.3f} s; '
                         f'received in {self.wall_s:.1f} s wall')
        return '\n'.join(lines)


def watch_launch(group, *, timeout: float) -> LaunchSummary | None:
    """
    Watch the topics of a running ``launch_sim`` process until it has finished.

    :param group: the :class:`auv_attitude.runner.ProcessGroup` holding ``launch_sim``.
    :param timeout: give up after this many seconds of wall time.
    :return: the summary, or None when launch_sim failed or the time ran out.
    """
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('launch_monitor', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    stats = {}
    finished = []
    qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL,
                     depth=1000)

    def make_cb(st):
        def cb(msg):
            st.count += 1
            stamp = msg.clock if isinstance(msg, Clock) else msg.header.stamp
            st.stamps.append(convert.stamp_to_ns(stamp))
            st.last = msg
        return cb

    for name, msg_type in TOPICS:
        st = stats[name] = TopicStats(type_name=f'{msg_type.__module__.split(".")[0]}/msg/'
                                      f'{msg_type.__name__}')
        node.create_subscription(msg_type, name, make_cb(st), qos)
    node.create_subscription(
        Header, 'launch_sim/finished', lambda m: finished.append(convert.stamp_to_ns(m.stamp)),
        QoSProfile(reliability=ReliabilityPolicy.RELIABLE, depth=1,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL))
    start = time.monotonic()
    try:
        quiet_since = None
        last_total = -1
        while time.monotonic() - start < timeout:
            executor.spin_once(timeout_sec=0.05)
            if group.failed():
                return None
            exited = [p for p in group.procs.values() if p.poll() is not None]
            if exited and not finished and time.monotonic() - start > 2.0:
                # launch_sim ended without sending its end marker: the run is incomplete.
                executor.spin_once(timeout_sec=0.5)
                if not finished:
                    return None
            total = sum(s.count for s in stats.values())
            if finished:
                if total != last_total:
                    quiet_since = time.monotonic()
                    last_total = total
                elif time.monotonic() - quiet_since > 0.5:
                    return LaunchSummary(stats, finished[0], time.monotonic() - start)
        return None
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
