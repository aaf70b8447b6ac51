# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``attitude_estimator`` node: launch-phase attitude from a raw IMU topic.

Subscribes ``imu/data_raw`` (sensor_msgs/Imu, FLU, REP 145) and runs one estimator of
:mod:`auv_attitude.core.estimation.estimators` (parameter ``method``) sample by sample, with dt
from the
header stamps (or ``constant_dt``), through :class:`auv_attitude.ros.boundary.EstimatorBoundary`
(the offline replay runs the same): the IMU turned into the body frame (``mount_rpy_deg``),
the start-up yaw (``start_yaw``), the outputs in ``world_frame``.  Publishes, with the input's
stamp, what :mod:`auv_attitude.ros.estimates` builds: ``imu/data``, ``attitude/rpy``,
``attitude/weights``, ``attitude/pose``, ``imu/gyro_bias`` (``improved``) and, with
``publish_tf`` where tf2_msgs is importable, ``/tf`` (without tf2_msgs: one warning at start).

``/diagnostics`` (diagnostic_msgs/DiagnosticArray) carries two statuses named by the node's
fully qualified name: ``attitude estimator``, the counters of accepted and rejected samples
(see :mod:`auv_attitude.core.estimation.input_guard`), resets, the samples ``missing`` from the
stamps
against the ``expected_rate``, method and state; and ``<input topic> topic status``, the
input rate and stamp-delay checks of :mod:`auv_attitude.core.estimation.topic_status`
(``node.rate_tolerance``, ``node.min_stamp_delay``, ``node.max_stamp_delay``).  The counters
are logged once more when the node ends.

Bad input never reaches the output as NaN: the guard skips non-finite samples and samples
beyond the sensor's full scale (``imu.gyro_range``, ``imu.accel_range``), zero-norm, repeated
and slightly backwards samples, resets on a restarted stream (large backwards jump: the
launcher attitude again), and on a long gap either goes on (bridged: the sensor is at rest
after it and agrees with the estimate) or re-initialises from a stable accelerometer window
(the attitude moved unobserved; see :mod:`auv_attitude.core.estimation.stream`); every case is
counted
and warned about (throttled).  Every parameter override must name a declared parameter
(:func:`auv_attitude.ros.declare.refuse_undeclared`).

Only the outputs that have a subscriber are built and published (checked once per batch), so
a vehicle that listens to ``imu/data`` alone does not pay for the other three.

The messages are built by :mod:`auv_attitude.ros.estimates` (the offline replay uses the same
builder).  QoS (:mod:`auv_attitude.ros.qos`) and batches (:mod:`auv_attitude.ros.queued`): the
subscription is sensor-data (best effort, depth 5) by default, as imu_tools does;
``node.reliability: reliable`` and a larger ``node.depth`` make it lossless behind a reliable
publisher (replay, the pipeline).  Publishers are reliable with a depth of
``max(100, node.depth)``.  Each callback also handles what else is already queued, up to
``node.max_batch`` messages, so a node that falls behind catches up instead of paying one
executor wake-up per message.

Input modes (``node.input_mode``): ``low_latency`` (the default) handles each message when it
arrives, as above; ``low_cpu`` (:mod:`auv_attitude.ros.periodic`) wakes every ``node.period``
(2 ms) in a thread of its own and handles what is queued as CDR bytes, for a fraction of the
CPU and half a period more latency on average (``docs/BENCHMARKS.md``).  Both publish the same
messages for the same input, and count, warn and report alike; ``node.depth`` must hold one
period of input.
"""

from __future__ import annotations

import sys
import threading

from auv_attitude.core.estimation import estimators, stream
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.estimation.topic_status import TopicStatus
from auv_attitude.core.params import ConfigError, from_mapping
from auv_attitude.ros import graph
from auv_attitude.ros.boundary import EstimatorBoundary
from auv_attitude.ros.declare import declare_dataclass, NamedRefusals, refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.estimates import TF
from auv_attitude.ros.node_params import EstimatorNodeParams, FrameParams, IMU_TOOLS_ONLY
from auv_attitude.ros.periodic import PeriodicInput
from auv_attitude.ros.qos import input_qos, output_qos
from auv_attitude.ros.queued import handle_queued
from auv_attitude.ros.waits import parse_wait_for, SubscriberWait
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import Imu

#: What the node's DiagnosticStatus is about (after its fully qualified name).
STATUS_WHAT = 'attitude estimator'


class AttitudeEstimator(NamedRefusals, Node):
    """Run one launch-phase estimator on an IMU topic."""

    def __init__(self, **kwargs):
        super().__init__('attitude_estimator', **kwargs)
        flat = declare_dataclass(self, estimators.EstimatorParams, prefix='',
                                 tunable=estimators.TUNABLE)
        node_flat = declare_dataclass(self, EstimatorNodeParams, prefix='node.')
        guard_flat = declare_dataclass(self, GuardParams, prefix='input.')
        sensor_flat = declare_dataclass(self, SensorRange, prefix='imu.')
        frames_flat = declare_dataclass(self, FrameParams, prefix='')
        refuse_undeclared(self, IMU_TOOLS_ONLY)
        self.est_flat = dict(flat)
        params = estimators.load_estimator_params(flat)
        self.node_params = from_mapping(EstimatorNodeParams, node_flat, prefix='node.')
        guard = from_mapping(GuardParams, guard_flat, prefix='input.')
        sensor = from_mapping(SensorRange, sensor_flat, prefix='imu.')
        self.frames = from_mapping(FrameParams, frames_flat, prefix='')
        self.boundary = EstimatorBoundary(params, guard, sensor, self.frames)
        self.stream = self.boundary.stream
        np_ = self.node_params
        self.input_status = TopicStatus(np_.rate_tolerance, np_.min_stamp_delay,
                                        np_.max_stamp_delay)
        self.estimated = 0  # estimates made (published to the outputs that have subscribers)
        self.batch_now_ns = 0  # the node clock when the batch being handled had arrived
        self.last_result = None
        #: Held while the low_cpu input thread handles a batch (see auv_attitude.ros.periodic).
        self.lock = threading.Lock()
        self.input = None
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.pubs = {t.name: self.create_publisher(t.msg_class(), t.name, output_qos(np_))
                     for t in graph.ESTIMATOR_OUTPUTS}
        self.tf_message = self.pub_tf = None
        if self.frames.publish_tf:
            try:
                self.tf_message = graph.TF.msg_class()
            except ConfigError:
                self.get_logger().warning(
                    'publish_tf: tf2_msgs is not importable (a ROS 2 install has it, the PyPI '
                    'wheels do not), so /tf is not published; publish_tf:=false silences this')
            else:
                self.pub_tf = self.create_publisher(self.tf_message, graph.TF.name, 100)
        self.sub = None
        # Ready before subscribing: a cold numba cache compiles here, not on the first message
        # (which a best-effort subscription would lose the stream behind).
        warm_s = self.boundary.warm()
        self._wait = SubscriberWait(parse_wait_for(np_.wait_for, self.pubs), np_.wait_timeout)
        self._wait_timer = self.create_timer(0.02, self._subscribe_when_matched)
        self._subscribe_when_matched()
        self.pub_diag = self.create_publisher(DiagnosticArray, graph.DIAGNOSTICS.name, 10)
        self.create_timer(np_.diagnostics_period, self._publish_diagnostics)
        p = params
        self.get_logger().info(
            f'attitude_estimator: method={p.method}, init_mode={p.init_mode}, '
            f'gyro_integration={p.gyro_integration}, launcher attitude '
            f'({p.init_roll_deg:g}, {p.init_pitch_deg:g}, {p.init_yaw_deg:g}) deg, '
            f'input QoS {np_.reliability}/{np_.depth}, node.max_batch {np_.max_batch}, '
            f'input mode {np_.input_mode}'
            f'{f" (period {np_.period * 1e3:g} ms)" if np_.input_mode == "low_cpu" else ""}, '
            f'max_gap {guard.max_gap:g} s, expected rate '
            f'{f"{guard.expected_rate:g} Hz" if guard.expected_rate else "learned"}, ranges '
            f'{sensor.gyro_range:g} deg/s, {sensor.accel_range:g} g; world_frame '
            f'{self.frames.world_frame}, start yaw {self.params.init_yaw_deg:g} deg from north, '
            f'tf {self.frames.fixed_frame} -> '
            f'{self.frames.base_frame or "<input frame_id>"} '
            f'{"on" if self.pub_tf is not None else "off"}; estimator ready in {warm_s:.2f} s '
            f'({"numba" if stream.compiled_path_is_numba() else "ahead-of-time compiled"})')

    def _subscribe_when_matched(self) -> None:
        """Create the input subscription once every output in ``node.wait_for`` is matched."""
        if self.sub is not None or not self._wait.ready(self.get_logger(), 'subscribing'):
            return
        self._wait_timer.cancel()
        np_ = self.node_params
        if np_.input_mode == 'low_cpu':
            self.input = PeriodicInput(self, graph.ESTIMATOR_INPUT.name, input_qos(np_),
                                       period=np_.period, max_batch=np_.max_batch)
            self.sub = self.input.sub
            return
        self.sub = self.create_subscription(Imu, graph.ESTIMATOR_INPUT.name, self._on_imu,
                                            input_qos(np_))

    @property
    def params(self) -> estimators.EstimatorParams:
        """Return the estimator parameters in use."""
        return self.stream.params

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
        with self.lock:
            self.boundary.set_params(new)
        self.get_logger().info('estimator parameters updated: ' +
                               ', '.join(f'{p.name}={p.value}' for p in params))
        return SetParametersResult(successful=True)

    def listened(self) -> frozenset:
        """
        Return the outputs that have a subscriber now (only those are built).

        Both input modes call it once per batch, when every message of the batch has arrived:
        it also notes the node clock then, the arrival time of the stamp-delay check.
        """
        self.batch_now_ns = self.get_clock().now().nanoseconds
        topics = [name for name, pub in self.pubs.items() if pub.get_subscription_count() > 0]
        if self.pub_tf is not None and self.pub_tf.get_subscription_count() > 0:
            topics.append(TF)
        return frozenset(topics)

    def _on_imu(self, msg: Imu) -> None:
        """Handle the message the executor took and what else is queued (node.max_batch)."""
        topics = self.listened()  # once per batch
        handle_queued(self.sub, msg, lambda m: self.handle_message(m, topics),
                      self.node_params.max_batch)

    def handle_message(self, msg: Imu, topics: frozenset) -> None:
        """Estimate one input message and publish its outputs (those in ``topics``)."""
        try:
            t_ns, f_flu, w_flu = self.boundary.read(msg)
        except (AttributeError, TypeError, ValueError, OverflowError) as err:
            self.unreadable(err)
            return
        res = self.estimate(t_ns, f_flu, w_flu)
        if res is not None:
            for name, out in self.boundary.messages(msg, res, topics).items():
                self.publish(name, out)

    def publish(self, name: str, out) -> None:
        """Publish one output message (``/tf``: wrapped in a tf2_msgs/TFMessage)."""
        if name == TF:
            self.pub_tf.publish(self.tf_message(transforms=[out]))
        else:
            self.pubs[name].publish(out)

    def unreadable(self, err: Exception) -> None:
        """Count and warn about an input message that could not be read."""
        self.stream.count_unreadable()
        self.get_logger().warning(f'unreadable Imu message: {err}', throttle_duration_sec=5.0)

    def estimate(self, t_ns: int, f_flu, w_flu):
        """
        Feed one sample to the estimator, warning about skips, resets and bridged gaps.

        :return: the StreamResult, or None when the sample was skipped (counted).
        """
        self.input_status.tick(self.batch_now_ns, t_ns)
        res = self.stream.process(t_ns, f_flu, w_flu)
        if res is None:
            self.get_logger().warning(
                f'skipped an IMU sample (stamp {t_ns / 1e9:.6f} s); counters '
                f'{self.stream.rejects()}', throttle_duration_sec=5.0)
            return None
        if res.reset is not None:
            self.get_logger().warning(
                f'estimator reset at stamp {t_ns / 1e9:.6f} s ('
                f'{"stream restarted" if res.reset == "restart" else "gap in the stamps"}); '
                f'counters {self.stream.rejects()}', throttle_duration_sec=1.0)
        elif res.bridged:
            self.get_logger().warning(
                f'gap of {self.stream.guard.last_gap:.3f} s bridged at stamp {t_ns / 1e9:.6f} s '
                '(at rest after it, the accelerometer agrees with the estimate); counters '
                f'{self.stream.rejects()}, missing {self.stream.missing}',
                throttle_duration_sec=1.0)
        self.estimated += 1
        self.last_result = res
        return res

    def _publish_diagnostics(self) -> None:
        with self.lock:
            self._publish_diagnostics_locked()

    def _publish_diagnostics_locked(self) -> None:
        status = DiagnosticStatus()
        status.name = graph.status_name(self.get_fully_qualified_name(), STATUS_WHAT)
        status.hardware_id = self.params.method
        rejects = self.stream.rejects()
        report = self.stream.input_report()
        if report['accepted'] == 0:
            status.level, status.message = DiagnosticStatus.WARN, 'no IMU sample yet'
        elif rejects or report['missing']:
            status.level = DiagnosticStatus.WARN
            status.message = ', '.join(
                (['input samples rejected'] if rejects else [])
                + (['input samples missing'] if report['missing'] else []))
        else:
            status.level, status.message = DiagnosticStatus.OK, 'ok'
        if report['expected_rate'] is None:
            report['expected_rate'] = 'learning'
        values = {'method': self.params.method, 'estimated': self.estimated, **report}
        if self.last_result is not None:
            values.update({'valid': self.last_result.valid,
                           'maneuver': self.last_result.maneuver,
                           'w_accel': f'{self.last_result.w_accel:.4f}'})
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        now = self.get_clock().now()
        level, message, values = self.input_status.report(now.nanoseconds,
                                                          self.stream.guard.expected_rate())
        topic = DiagnosticStatus(
            name=graph.status_name(self.get_fully_qualified_name(),
                                   f'{self.sub.topic_name if self.sub else "input"} '
                                   'topic status'),
            hardware_id=self.params.method, level=bytes([level]), message=message,
            values=[KeyValue(key=k, value=v) for k, v in values])
        arr = DiagnosticArray()
        arr.header.stamp = now.to_msg()
        arr.status = [status, topic]
        self.pub_diag.publish(arr)

    def summary(self) -> str:
        """Return the node's closing report: what was estimated and the input counters."""
        with self.lock:
            return self._summary_locked()

    def _summary_locked(self) -> str:
        valid = None if self.last_result is None else self.last_result.valid
        return (f'attitude_estimator: {self.estimated} estimates ({self.params.method}), last '
                f'valid={valid}; input {self.stream.input_report()}')

    def destroy_node(self):
        """Log the closing report (the input counters, missing samples), then destroy."""
        if not getattr(self, '_reported', False):
            self._reported = True
            if getattr(self, 'input', None) is not None:
                self.input.stop()
            if self.context.ok():
                self.get_logger().info(self.summary())
            else:  # after Ctrl-C: /rosout is gone, and rclpy would say so on every line
                print(self.summary(), file=sys.stderr, flush=True)
        return super().destroy_node()


def main(args=None) -> int:
    """Run the node until Ctrl-C or an external shutdown."""
    return run_node('attitude_estimator', AttitudeEstimator, args=args)


if __name__ == '__main__':
    sys.exit(main())
