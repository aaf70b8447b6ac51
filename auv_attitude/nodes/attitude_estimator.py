# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``attitude_estimator`` node: launch-phase attitude from a raw IMU topic.

Subscribes ``imu/data_raw`` (sensor_msgs/Imu, FLU, REP 145) and, with ``use_mag``,
``imu/mag`` (sensor_msgs/MagneticField, tesla, the IMU's frame), and runs one estimator of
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

The magnetometer (``use_mag: true``; :mod:`auv_attitude.core.estimation.mag_input`): each
``imu/mag`` message is checked (non-finite, zero, saturated at ``mag_range``, repeated or
backwards stamps: rejected; above 1 mT: flagged), corrected (``mag_bias_x/y/z``,
``mag_soft_iron``) and held; each IMU sample takes the newest unused one stamped at or before
it, no older than ``mag_max_age``.  What is queued on ``imu/mag`` is taken before each IMU
sample that the samples held do not reach, so a node catching up on a backlog pairs by stamp,
not by arrival (``low_cpu``: only then, by the input thread).  The counters are in
the diagnostics and the closing line as ``mag_<name>``.  Without ``use_mag`` nothing is
subscribed on ``imu/mag``.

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

The start fits a robot by default: ``init_mode: accel_window`` (the first stable accelerometer
window; :data:`auv_attitude.ros.node_params.ESTIMATOR_NODE_DEFAULTS`), as imu_tools starts;
a simulated launch passes ``init_mode: launcher`` (the tube attitude is known).  ``~/reset``
(std_srvs/srv/Trigger) re-initialises the filter as at start, counted (``reset_requests``)
and logged.  ``/tf`` is ``fixed_frame`` -> the input's ``frame_id``, as imu_filter_madgwick
publishes it, or the inverse with ``reverse_tf``.  imu_tools' switches that ask for what this
node does (``stateless: false``, ...,
:class:`auv_attitude.ros.node_params.ImuToolsParams`, ``do_bias_estimation`` as the method
does) are declared and accepted, any other value refused with the reason.  Every publisher
and the input subscription take rclpy's ``qos_overrides.<topic>.<publisher|subscription>.
<history|depth|reliability>`` parameters (:func:`auv_attitude.ros.qos.overridable`).

Two executables: ``attitude_estimator`` (:class:`AttitudeEstimator`, a plain node that starts
at once) and ``attitude_estimator_lifecycle`` (:class:`ManagedAttitudeEstimator`, a managed
node for stacks that bring nodes up in order, as Nav2's lifecycle manager does): parameters are
declared and checked at construction; ``configure`` builds the estimator, its publishers,
``~/reset`` and the diagnostics (no subscription yet); ``activate`` subscribes (after
``node.wait_for``) and enables publishing; ``deactivate`` unsubscribes and stops publishing;
``cleanup`` destroys what ``configure`` built; ``shutdown`` ends the process.

The messages are built by :mod:`auv_attitude.ros.estimates` (the offline replay uses the same
builder).  QoS (:mod:`auv_attitude.ros.qos`) and batches (:mod:`auv_attitude.ros.queued`): the
subscription is best effort, as imu_tools, with a depth of 100 by default;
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

import math
import sys
import threading

from auv_attitude.core.estimation import estimators, stream
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.estimation.mag_input import IDENTITY9, MagInputParams
from auv_attitude.core.estimation.topic_status import TopicStatus
from auv_attitude.core.params import ConfigError, from_mapping
from auv_attitude.ros import graph
from auv_attitude.ros.boundary import EstimatorBoundary
from auv_attitude.ros.declare import declare_dataclass, descriptor, NamedRefusals
from auv_attitude.ros.declare import refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.estimates import TF
from auv_attitude.ros.node_params import check_frames, check_imu_tools, DO_BIAS_ESTIMATION
from auv_attitude.ros.node_params import ESTIMATOR_NODE_DEFAULTS, EstimatorNodeParams
from auv_attitude.ros.node_params import FrameParams, IMU_TOOLS_ONLY, ImuToolsParams
from auv_attitude.ros.periodic import NotWaited, PeriodicInput
from auv_attitude.ros.qos import input_qos, output_qos, overridable
from auv_attitude.ros.queued import handle_queued, take_queued
from auv_attitude.ros.waits import parse_wait_for, SubscriberWait
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.node import Node
from sensor_msgs.msg import Imu, MagneticField
from std_srvs.srv import Trigger

#: What the node's DiagnosticStatus is about (after its fully qualified name).
STATUS_WHAT = 'attitude estimator'
#: The re-initialisation service (private name: ``/<namespace>/attitude_estimator/reset``).
RESET_SERVICE = '~/reset'


class EstimatorNode(NamedRefusals):
    """
    The estimator's node logic, over rclpy's Node or LifecycleNode (the module docstring).

    :meth:`_declare` declares and checks every parameter (construction), :meth:`_build`
    creates the estimator and what it publishes, :meth:`_start_input` subscribes once the
    outputs in ``node.wait_for`` are matched, :meth:`_stop_input` and :meth:`_teardown` undo
    them.
    """

    boundary: EstimatorBoundary | None = None
    sub = None
    mag_sub = None
    input = None  # noqa: A003 (the low_cpu PeriodicInput; rclpy's Node has no such name)

    def _publisher(self, msg_type, topic: str, qos):
        """Create a publisher (a managed node's is a lifecycle publisher)."""
        return self.create_publisher(msg_type, topic, qos)

    def _destroy_publisher(self, pub) -> None:
        self.destroy_publisher(pub)

    def _declare(self) -> None:
        """Declare the parameters, check them, refuse the undeclared ones (at construction)."""
        flat = declare_dataclass(self, estimators.EstimatorParams, prefix='',
                                 tunable=estimators.TUNABLE, defaults=ESTIMATOR_NODE_DEFAULTS)
        node_flat = declare_dataclass(self, EstimatorNodeParams, prefix='node.')
        guard_flat = declare_dataclass(self, GuardParams, prefix='input.')
        sensor_flat = declare_dataclass(self, SensorRange, prefix='imu.')
        frames_flat = declare_dataclass(self, FrameParams, prefix='')
        tools = declare_dataclass(self, ImuToolsParams, prefix='')
        mag_flat = declare_dataclass(self, MagInputParams, prefix='')
        self.est_flat = dict(flat)
        self._params = estimators.load_estimator_params(flat)
        bias = self._params.method in estimators.BIAS_METHODS
        tools[DO_BIAS_ESTIMATION] = self.declare_parameter(
            DO_BIAS_ESTIMATION, bias, descriptor(
                DO_BIAS_ESTIMATION, {'description': "imu_complementary_filter's bias "
                                     'estimation: what the method does (true for '
                                     + ', '.join(estimators.BIAS_METHODS) + '), no other '
                                     'value', 'unit': ''}, bias, read_only=True)).value
        check_imu_tools(tools, self._params.method)
        self.node_params = np_ = from_mapping(EstimatorNodeParams, node_flat, prefix='node.')
        self._guard = from_mapping(GuardParams, guard_flat, prefix='input.')
        self._sensor = from_mapping(SensorRange, sensor_flat, prefix='imu.')
        self.frames = from_mapping(FrameParams, frames_flat, prefix='')
        check_frames(self.frames)
        self._mag = from_mapping(MagInputParams, mag_flat)
        if self._params.use_mag:
            self._mag_qos = overridable(self, graph.IMU_MAG.name, 'subscription',
                                        input_qos(np_))
        # QoS: rclpy's qos_overrides parameters, declared now (the subscription comes later).
        self._input_qos = overridable(self, graph.ESTIMATOR_INPUT.name, 'subscription',
                                      input_qos(np_))
        self._output_qos = {t.name: overridable(self, t.name, 'publisher', output_qos(np_))
                            for t in graph.ESTIMATOR_OUTPUTS}
        self.tf_message = None
        if self.frames.publish_tf:
            try:
                self.tf_message = graph.TF.msg_class()
            except ConfigError:
                pass  # said once the parameters are all accepted
            else:
                self._tf_qos = overridable(self, graph.TF.name, 'publisher',
                                           output_qos(np_))
        refuse_undeclared(self, IMU_TOOLS_ONLY)
        if self.frames.publish_tf and self.tf_message is None:
            self.get_logger().warning(
                'publish_tf: tf2_msgs is not importable (a ROS 2 install has it, the PyPI '
                'wheels do not), so /tf is not published; publish_tf:=false silences this')
        #: Held while the low_cpu input thread handles a batch (see auv_attitude.ros.periodic).
        self.lock = threading.Lock()
        self.reset_requests = 0
        self._units_said = False  # the input's unit warnings were logged
        self._mag_units_said = False
        self.estimated = 0  # estimates made (published to the outputs that have subscribers)
        self.batch_now_ns = 0  # the node clock when the batch being handled had arrived
        self.last_result = None
        self.pubs = {}
        self.pub_tf = None
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _build(self) -> None:
        """Create the estimator, its publishers, ``~/reset`` and the diagnostics; warm it."""
        np_ = self.node_params
        self.boundary = EstimatorBoundary(self._params, self._guard, self._sensor, self.frames,
                                          self._mag)
        self.input_status = TopicStatus(np_.rate_tolerance, np_.min_stamp_delay,
                                        np_.max_stamp_delay)
        self.pubs = {t.name: self._publisher(t.msg_class(), t.name, self._output_qos[t.name])
                     for t in graph.ESTIMATOR_OUTPUTS}
        if self.tf_message is not None:
            self.pub_tf = self._publisher(self.tf_message, graph.TF.name, self._tf_qos)
        # Ready before subscribing: a cold numba cache compiles here, not on the first message
        # (which a best-effort subscription would lose the stream behind).
        warm_s = self.boundary.warm()
        self.pub_diag = self._publisher(DiagnosticArray, graph.DIAGNOSTICS.name, 10)
        self._diag_timer = self.create_timer(np_.diagnostics_period, self._publish_diagnostics)
        self._reset_service = self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        p, f, guard, sensor = self.params, self.frames, self._guard, self._sensor
        tf_ends = (f'{f.fixed_frame} -> <input frame_id>' if not f.reverse_tf
                   else f'<input frame_id> -> {f.fixed_frame}')
        self.get_logger().info(
            f'attitude_estimator: method={p.method}, init_mode={p.init_mode}, '
            f'gyro_integration={p.gyro_integration}, launcher attitude '
            f'({p.init_roll_deg:g}, {p.init_pitch_deg:g}, {p.init_yaw_deg:g}) deg, '
            f'input QoS {self._input_qos.reliability.name.lower()}/{self._input_qos.depth}, '
            f'node.max_batch {np_.max_batch}, input mode {np_.input_mode}'
            f'{f" (period {np_.period * 1e3:g} ms)" if np_.input_mode == "low_cpu" else ""}, '
            f'max_gap {guard.max_gap:g} s, expected rate '
            f'{f"{guard.expected_rate:g} Hz" if guard.expected_rate else "learned"}, ranges '
            f'{sensor.gyro_range:g} deg/s, {sensor.accel_range:g} g; world_frame '
            f'{f.world_frame}, start yaw {p.init_yaw_deg:g} deg from north, outputs in '
            f'{f.base_frame or "<input frame_id>"}, tf {tf_ends} '
            f'{"on" if self.pub_tf is not None else "off"}, angular_velocity '
            f'{"bias-corrected" if self.boundary.out.corrected_rate else "as input"}; '
            f'{self._mag_line()}; '
            f'estimator ready in {warm_s:.2f} s '
            f'({"numba" if stream.compiled_path_is_numba() else "ahead-of-time compiled"})')

    def _mag_line(self) -> str:
        """Return the start line's part about the magnetometer input."""
        if self.boundary.mag is None:
            return f'no magnetometer ({graph.IMU_MAG.name} not subscribed, use_mag false)'
        m = self._mag
        iron = ('none' if not m.hard_iron.any() and m.mag_soft_iron == IDENTITY9 else
                f'hard iron {m.hard_iron.tolist()} T, soft iron {list(m.mag_soft_iron)}')
        return (f'magnetometer on {graph.IMU_MAG.name} ({self._mag_qos.reliability.name.lower()}'
                f'/{self._mag_qos.depth}): iron correction {iron}, max age '
                f'{m.mag_max_age:g} s, range {m.mag_range:g} T')

    def _start_input(self) -> None:
        """Subscribe to the input once every output in ``node.wait_for`` is matched."""
        np_ = self.node_params
        self._wait = SubscriberWait(parse_wait_for(np_.wait_for, self.pubs), np_.wait_timeout)
        self._wait_timer = self.create_timer(0.02, self._subscribe_when_matched)
        self._subscribe_when_matched()

    def _subscribe_when_matched(self) -> None:
        """Create the input subscription once every output in ``node.wait_for`` is matched."""
        if self.sub is not None or not self._wait.ready(self.get_logger(), 'subscribing'):
            return
        self._wait_timer.cancel()
        np_ = self.node_params
        if self.boundary.mag is not None:
            # low_cpu: taken only by the input thread, before each IMU sample (never waited on)
            low_cpu = np_.input_mode == 'low_cpu'
            self.mag_sub = self.create_subscription(
                MagneticField, graph.IMU_MAG.name, self._on_mag, self._mag_qos,
                callback_group=NotWaited() if low_cpu else None)
        if np_.input_mode == 'low_cpu':
            self.input = PeriodicInput(self, graph.ESTIMATOR_INPUT.name, self._input_qos,
                                       period=np_.period, max_batch=np_.max_batch)
            self.sub = self.input.sub
            return
        self.sub = self.create_subscription(Imu, graph.ESTIMATOR_INPUT.name, self._on_imu,
                                            self._input_qos)

    def _stop_input(self) -> None:
        """Unsubscribe (and stop the low_cpu thread); the estimator keeps its state."""
        timer = getattr(self, '_wait_timer', None)
        if timer is not None:
            self.destroy_timer(timer)
            self._wait_timer = None
        if self.input is not None:
            self.input.stop()
            self.input = None
        if self.sub is not None:
            with self.lock:
                self.destroy_subscription(self.sub)
                self.sub = None
        if self.mag_sub is not None:
            with self.lock:
                self.destroy_subscription(self.mag_sub)
                self.mag_sub = None

    def _teardown(self) -> None:
        """Destroy what :meth:`_build` created (the parameters stay)."""
        self._stop_input()
        if self.boundary is None:
            return
        for pub in list(self.pubs.values()) + [self.pub_tf, self.pub_diag]:
            if pub is not None:
                self._destroy_publisher(pub)
        self.pubs, self.pub_tf = {}, None
        self.destroy_timer(self._diag_timer)
        self.destroy_service(self._reset_service)
        self.boundary = None

    @property
    def stream(self):
        """Return the estimator's :class:`~auv_attitude.core.estimation.stream.StreamEstimator`."""
        return self.boundary.stream

    @property
    def params(self) -> estimators.EstimatorParams:
        """Return the estimator parameters in use."""
        return self.stream.params if self.boundary is not None else self._params

    def _on_reset(self, request, response):
        """Re-initialise the estimator as at start (``~/reset``); count and log it."""
        with self.lock:
            self.boundary.restart()
            self.reset_requests += 1
            n = self.reset_requests
        start = ('the launcher attitude' if self.params.init_mode == 'launcher'
                 else 'the next stable accelerometer window')
        response.success = True
        response.message = (f'estimator re-initialised: it starts again from {start} '
                            f'(reset request {n})')
        self.get_logger().info(response.message)
        return response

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
            self._params = new
            if self.boundary is not None:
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

    def _on_mag(self, msg: MagneticField) -> None:
        """Take one magnetometer message and what else is queued (checked, held for pairing)."""
        with self.lock:
            handle_queued(self.mag_sub, msg, self._add_mag, self.node_params.max_batch)

    def _add_mag(self, msg: MagneticField) -> None:
        if not self.boundary.add_mag(msg):
            self.get_logger().warning(
                f'skipped a magnetometer sample ({graph.IMU_MAG.name}); counters '
                f'{self.boundary.mag.rejects()}', throttle_duration_sec=5.0)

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
        if self.boundary.frame_note is not None:
            self.get_logger().warning(f'{self.boundary.frame_note}; counters '
                                      f'{self.boundary.frame_counts}',
                                      throttle_duration_sec=5.0)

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
        if self.mag_sub is not None and not self.boundary.mag.pairer.holds(t_ns):
            # What is queued on imu/mag first: a node catching up on a backlog of IMU
            # messages pairs by stamp, not by arrival.
            while (msg := take_queued(self.mag_sub)) is not None:
                self._add_mag(msg)
        res = self.boundary.process(t_ns, f_flu, w_flu)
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
        report = self.boundary.input_report()
        units = self.stream.guard.unit_warnings
        if units and not self._units_said:
            self._units_said = True
            for text in units:
                self.get_logger().warning(f'input {graph.ESTIMATOR_INPUT.name}: {text}; '
                                          'sensor_msgs/Imu is in m/s^2 and rad/s (REP 145)')
        mag = self.boundary.mag
        mag_rejects = mag.rejects() if mag is not None else {}
        mag_units = mag.guard.unit_warnings if mag is not None else []
        if mag_units and not self._mag_units_said:
            self._mag_units_said = True
            for text in mag_units:
                self.get_logger().warning(f'input {graph.IMU_MAG.name}: {text}; '
                                          'sensor_msgs/MagneticField is in tesla')
        problems = ((['input samples rejected'] if rejects else [])
                    + (['input samples missing'] if report['missing'] else [])
                    + (['input units suspect'] if units else [])
                    + (['magnetometer samples rejected'] if mag_rejects else [])
                    + (['magnetometer units suspect'] if mag_units else []))
        if report['accepted'] == 0:
            status.level, status.message = DiagnosticStatus.WARN, 'no IMU sample yet'
        elif problems:
            status.level, status.message = DiagnosticStatus.WARN, ', '.join(problems)
        else:
            status.level, status.message = DiagnosticStatus.OK, 'ok'
        if report['expected_rate'] is None:
            report['expected_rate'] = 'learning'
        values = {'method': self.params.method, 'estimated': self.estimated, **report,
                  'reset_requests': self.reset_requests, **self.boundary.frame_counts,
                  'suspect_units': len(units)}
        if mag is not None:
            values['mag_suspect_units'] = len(mag_units)
        if self.last_result is not None:
            values.update({'valid': self.last_result.valid,
                           'maneuver': self.last_result.maneuver,
                           'w_accel': f'{self.last_result.w_accel:.4f}'})
            if mag is not None:  # the heading stage's state and its 1-sigma
                values.update({'mag_state': self.last_result.mag_state,
                               'heading_sigma_deg':
                                   f'{math.degrees(self.last_result.heading_sigma):.3f}'})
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
        if self.boundary is None:
            return f'attitude_estimator: not configured ({self._params.method})'
        valid = None if self.last_result is None else self.last_result.valid
        extra = {k: v for k, v in {'reset_requests': self.reset_requests,
                                   **self.boundary.frame_counts,
                                   'suspect_units': len(self.stream.guard.unit_warnings)}.items()
                 if v}
        mag = self.boundary.mag
        if mag is not None:
            extra.update({'mag_suspect_units': len(mag.guard.unit_warnings)} if
                         mag.guard.unit_warnings else {})
        return (f'attitude_estimator: {self.estimated} estimates ({self.params.method}), last '
                f'valid={valid}; input {self.stream.input_report()}'
                + ('' if mag is None else f'; magnetometer {mag.counts}')
                + (f'; {extra}' if extra else ''))

    def destroy_node(self):
        """Log the closing report (the input counters, missing samples), then destroy."""
        if not getattr(self, '_reported', False) and hasattr(self, 'lock'):
            self._reported = True
            if getattr(self, 'input', None) is not None:
                self.input.stop()
            if self.context.ok():
                self.get_logger().info(self.summary())
            else:  # after Ctrl-C: /rosout is gone, and rclpy would say so on every line
                print(self.summary(), file=sys.stderr, flush=True)
        return super().destroy_node()


class AttitudeEstimator(EstimatorNode, Node):
    """Run one launch-phase estimator on an IMU topic (starts at once)."""

    def __init__(self, **kwargs):
        super().__init__('attitude_estimator', **kwargs)
        self._declare()
        self._build()
        self._start_input()


class ManagedAttitudeEstimator(EstimatorNode, LifecycleNode):
    """The estimator as a managed (lifecycle) node: see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('attitude_estimator', **kwargs)
        self._declare()
        #: Set once the node has gone through ``shutdown`` (the process then ends).
        self.finished = False

    def _publisher(self, msg_type, topic: str, qos):
        return self.create_lifecycle_publisher(msg_type, topic, qos)

    def _destroy_publisher(self, pub) -> None:
        self.destroy_lifecycle_publisher(pub)

    def on_configure(self, state) -> TransitionCallbackReturn:
        """Build the estimator and its publishers (no subscription until activated)."""
        try:
            self._build()
        except ConfigError as err:
            self.get_logger().error(f'configure failed: {err}')
            self.boundary = None
            return TransitionCallbackReturn.FAILURE
        return super().on_configure(state)

    def on_activate(self, state) -> TransitionCallbackReturn:
        """Enable the publishers, then subscribe (after ``node.wait_for``)."""
        result = super().on_activate(state)
        self._start_input()
        self.get_logger().info('attitude_estimator: active')
        return result

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        """Unsubscribe and stop publishing; the estimator keeps its state."""
        self._stop_input()
        self.get_logger().info('attitude_estimator: inactive (not subscribed, not publishing)')
        return super().on_deactivate(state)

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        """Log the closing report, destroy what configure built (its counters go with it)."""
        self.get_logger().info(self.summary())
        self._teardown()
        return super().on_cleanup(state)

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        """Destroy everything; the process then ends."""
        if self.boundary is not None:
            self.get_logger().info(self.summary())
        self._reported = True
        self._teardown()
        self.finished = True
        return super().on_shutdown(state)

    def on_error(self, state) -> TransitionCallbackReturn:
        """Go back to unconfigured after an error in a transition."""
        self._teardown()
        return TransitionCallbackReturn.SUCCESS


def spin_until_finished(node: ManagedAttitudeEstimator) -> None:
    """Spin a managed estimator until its ``shutdown`` transition (or Ctrl-C)."""
    while node.context.ok() and not node.finished:
        rclpy.spin_once(node, timeout_sec=0.1)


def main(args=None) -> int:
    """Run the node until Ctrl-C or an external shutdown."""
    return run_node('attitude_estimator', AttitudeEstimator, args=args)


def lifecycle_main(args=None) -> int:
    """Run the managed node until its shutdown transition, Ctrl-C or an external shutdown."""
    return run_node('attitude_estimator', ManagedAttitudeEstimator, spin=spin_until_finished,
                    args=args)


if __name__ == '__main__':
    sys.exit(main())
