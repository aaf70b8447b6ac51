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
The ``attitude_estimator`` node: launch-phase attitude from a raw IMU topic.

Subscribes ``imu/data_raw`` (sensor_msgs/Imu, FLU body, REP 145) and runs one estimator of
:mod:`auv_attitude.core.estimators` (parameter ``method``) sample by sample, with dt from the
header stamps.  Publishes, with the input's stamp:

* ``imu/data`` (sensor_msgs/Imu): the input message with ``orientation`` (body FLU in the
  world ENU, xyzw) and ``orientation_covariance`` filled (diagonal, rad^2, about the world
  axes; yaw has a large variance because nothing observes it).  While there is no estimate
  (initialising from an accelerometer window) ``orientation_covariance[0] = -1``.
* ``attitude/rpy`` (geometry_msgs/Vector3Stamped): roll, pitch, yaw in rad, REP 103
  (roll about x forward, pitch about y left, yaw about z up from east).
* ``attitude/weights`` (geometry_msgs/Vector3Stamped): x = W_accel, y = W_gyro
  (x + y = 1), z = maneuver state (0 initialising, 1 high maneuver, 2 blending, 3 stable).
* ``attitude/pose`` (geometry_msgs/PoseStamped): the orientation as a pose at the origin, so
  trajectory tools read the estimate.
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): counters of accepted and rejected
  samples (see :mod:`auv_attitude.core.input_guard`), resets, method and state.

Bad input never reaches the output as NaN: the guard skips non-finite, zero-norm, repeated
and slightly backwards samples, resets on a restarted stream (large backwards jump: the
launcher attitude again) and on a long gap (re-initialised from a stable accelerometer
window, since the attitude moved unobserved); every case is counted and warned about
(throttled).

QoS: the subscription is sensor-data (best effort, depth 5) by default, as imu_tools does;
``node.reliability: reliable`` and a larger ``node.depth`` make it lossless behind a reliable
publisher (replay, the pipeline).  Publishers are reliable with a depth of 100: they serve
reliable and best-effort subscribers alike.
"""

from __future__ import annotations

import dataclasses
import math
import sys

from auv_attitude import convert
from auv_attitude.core import estimators, frames
from auv_attitude.core.input_guard import GuardParams, InputGuard, RESET, SKIP
from auv_attitude.core.params import ConfigError, from_mapping, param
from auv_attitude.nodes.entry import run_node
from auv_attitude.nodes.ros_params import declare_dataclass
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

#: Estimator parameters that may change while the node runs (gains, thresholds).
TUNABLE_PREFIXES = ('cf_', 'weighted_', 'improved_', 'maneuver_')


@dataclasses.dataclass(frozen=True)
class NodeParams:
    """Parameters of the node itself (prefix ``node.``)."""

    reliability: str = param('best_effort', unit='',
                             description='QoS reliability of the imu/data_raw subscription: '
                                         'best_effort (sensor data) or reliable')
    depth: int = param(5, unit='messages', low=1, high=100000,
                       description='QoS depth of the imu/data_raw subscription')
    world_frame_id: str = param('odom', unit='', description='frame_id of attitude/pose (ENU)')
    roll_pitch_stddev: float = param(
        0.01, unit='rad', low=0.0, high=math.pi,
        description='Standard deviation reported for roll and pitch in orientation_covariance')
    yaw_stddev: float = param(
        1.0, unit='rad', low=0.0, high=10.0,
        description='Standard deviation reported for yaw (unobservable without a heading aid)')
    diagnostics_period: float = param(1.0, unit='s', low=0.05, high=60.0,
                                      description='Period of the /diagnostics messages')


class AttitudeEstimator(Node):
    """Run one launch-phase estimator on an IMU topic."""

    def __init__(self, **kwargs):
        super().__init__('attitude_estimator', **kwargs)
        flat = declare_dataclass(self, estimators.EstimatorParams, prefix='',
                                 tunable=TUNABLE_PREFIXES)
        self.est_flat = dict(flat)
        self.params = estimators.load_estimator_params(flat)
        node_flat = declare_dataclass(self, NodeParams, prefix='node.')
        self.node_params = from_mapping(NodeParams, node_flat, prefix='node.')
        if self.node_params.reliability not in ('best_effort', 'reliable'):
            raise ConfigError("parameter 'node.reliability': expected best_effort or reliable, "
                              f'got {self.node_params.reliability!r}')
        guard_flat = declare_dataclass(self, GuardParams, prefix='input.')
        self.guard = InputGuard(from_mapping(GuardParams, guard_flat, prefix='input.'))
        self.active = self.params
        self.state = estimators.init_state(self.active, 1)
        self.first = True
        self.published = 0
        self.last_output = None
        self.add_on_set_parameters_callback(self._on_set_parameters)

        np_ = self.node_params
        sub_qos = QoSProfile(
            reliability=(ReliabilityPolicy.RELIABLE if np_.reliability == 'reliable'
                         else ReliabilityPolicy.BEST_EFFORT),
            history=HistoryPolicy.KEEP_LAST, depth=np_.depth)
        self.sub = self.create_subscription(Imu, 'imu/data_raw', self._on_imu, sub_qos)
        pub_qos = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST, depth=100)
        self.pub_imu = self.create_publisher(Imu, 'imu/data', pub_qos)
        self.pub_rpy = self.create_publisher(Vector3Stamped, 'attitude/rpy', pub_qos)
        self.pub_weights = self.create_publisher(Vector3Stamped, 'attitude/weights', pub_qos)
        self.pub_pose = self.create_publisher(PoseStamped, 'attitude/pose', pub_qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(np_.diagnostics_period, self._publish_diagnostics)
        p = self.params
        self.get_logger().info(
            f'attitude_estimator: method={p.method}, init_mode={p.init_mode}, '
            f'gyro_integration={p.gyro_integration}, launcher attitude '
            f'({p.init_roll_deg:g}, {p.init_pitch_deg:g}, {p.init_yaw_deg:g}) deg, '
            f'input QoS {np_.reliability}/{np_.depth}, max_gap {self.guard.params.max_gap:g} s')

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validate new gains with the core's rules; keep the old values on refusal."""
        flat = dict(self.est_flat)
        for p in params:
            if p.name in flat:
                flat[p.name] = p.value
        try:
            new = estimators.load_estimator_params(flat)
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        self.est_flat = flat
        self.params = new
        self.active = dataclasses.replace(new, init_mode=self.active.init_mode)
        self.get_logger().info('estimator parameters updated: ' +
                               ', '.join(f'{p.name}={p.value}' for p in params))
        return SetParametersResult(successful=True)

    def _on_imu(self, msg: Imu) -> None:
        try:
            t_ns, f_flu, w_flu = convert.imu_arrays(msg)
        except (AttributeError, TypeError, ValueError) as err:
            self.guard.counts['nonfinite'] += 1
            self.get_logger().warning(f'unreadable Imu message: {err}',
                                      throttle_duration_sec=5.0)
            return
        action, dt = self.guard.check(t_ns, f_flu, w_flu)
        if action == SKIP:
            self.get_logger().warning(
                f'skipped an IMU sample (stamp {t_ns / 1e9:.6f} s); counters {self._rejects()}',
                throttle_duration_sec=5.0)
            return
        if action == RESET:
            restart = self.guard.last_reset_reason == 'restart'
            self.active = (self.params if restart
                           else dataclasses.replace(self.params, init_mode='accel_window'))
            self.state = estimators.init_state(self.active, 1)
            self.get_logger().warning(
                f'estimator reset at stamp {t_ns / 1e9:.6f} s ('
                f'{"stream restarted" if restart else "gap in the stamps"}); '
                f'counters {self._rejects()}', throttle_duration_sec=1.0)
        self.state, out = estimators.step(
            self.active, self.state, frames.flu_to_frd(f_flu)[None],
            frames.flu_to_frd(w_flu)[None], 0.0 if dt is None else dt)
        self._publish(msg, out)

    def _rejects(self) -> dict:
        return {k: v for k, v in self.guard.counts.items() if k != 'accepted' and v}

    def _publish(self, msg: Imu, out) -> None:
        q = frames.q_ned_frd_to_enu_flu(out.q_ned_frd[0])
        valid = bool(out.valid[0]) and bool(np.all(np.isfinite(q)))
        if not np.all(np.isfinite(q)):
            # Defence in depth: the core never produces this; if it did, start over.
            self.guard.counts['resets'] += 1
            self.state = estimators.init_state(self.active, 1)
        np_ = self.node_params
        msg.orientation_covariance = np.zeros(9)
        if valid:
            convert.set_quaternion(msg.orientation, q)
            msg.orientation_covariance[[0, 4, 8]] = [np_.roll_pitch_stddev ** 2,
                                                     np_.roll_pitch_stddev ** 2,
                                                     np_.yaw_stddev ** 2]
        else:
            convert.set_quaternion(msg.orientation, (0.0, 0.0, 0.0, 1.0))
            msg.orientation_covariance[0] = -1.0
        self.pub_imu.publish(msg)
        stamp_ns = convert.stamp_to_ns(msg.header.stamp)
        weights = Vector3Stamped()
        weights.header = msg.header
        convert.set_vector3(weights.vector, (out.w_accel[0], out.w_gyro[0], out.maneuver[0]))
        self.pub_weights.publish(weights)
        if valid:
            rpy = Vector3Stamped()
            rpy.header = msg.header
            convert.set_vector3(rpy.vector, frames.quat_to_euler(q))
            self.pub_rpy.publish(rpy)
            pose = PoseStamped()
            convert.fill_pose(pose, t_ns=stamp_ns, frame_id=np_.world_frame_id, q_enu_flu=q,
                              p_enu=(0.0, 0.0, 0.0))
            self.pub_pose.publish(pose)
        self.published += 1
        self.last_output = out

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus()
        status.name = f'{self.get_name()}: attitude estimator'
        status.hardware_id = self.params.method
        rejects = self._rejects()
        if self.guard.counts['accepted'] == 0:
            status.level, status.message = DiagnosticStatus.WARN, 'no IMU sample yet'
        elif rejects:
            status.level, status.message = DiagnosticStatus.WARN, 'input samples rejected'
        else:
            status.level, status.message = DiagnosticStatus.OK, 'ok'
        values = {'method': self.params.method, 'published': self.published,
                  **self.guard.counts}
        if self.last_output is not None:
            values.update({'valid': bool(self.last_output.valid[0]),
                           'maneuver': int(self.last_output.maneuver[0]),
                           'w_accel': f'{float(self.last_output.w_accel[0]):.4f}'})
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [status]
        self.pub_diag.publish(arr)


def main(args=None) -> int:
    """Run the node until Ctrl-C or an external shutdown."""
    return run_node('attitude_estimator', AttitudeEstimator, args=args)


if __name__ == '__main__':
    sys.exit(main())
