# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``attitude_evaluator`` node: scores attitude estimates against the ground truth.

Subscribes (relative names, so a namespace or a remap moves them):

* each of ``estimate_topics`` (default ``imu/data``): sensor_msgs/Imu (``estimate_type: imu``;
  the orientation, body FLU in world ENU; ``orientation_covariance[0] == -1`` means the
  estimator had no estimate for that stamp, counted as ``no_estimate``) or
  geometry_msgs/PoseStamped (``estimate_type: pose``);
* ``truth_topic`` (default ``ground_truth/pose``, geometry_msgs/PoseStamped, ENU/FLU);
* ``finished_topic`` (default ``launch_sim/finished``, std_msgs/Header): the simulator's end
  marker; its ``frame_id`` ``samples=N`` is the number of truth messages and of estimate
  messages per Imu stream (one ``imu/data`` per raw sample) the run should have produced.

Estimates are matched to the truth on ``header.stamp`` (never on arrival time), exactly or,
with ``match_tolerance`` > 0, by interpolating between the two truth samples around the stamp,
and scored by :mod:`auv_attitude.core.analysis.evaluation` (the paper's roll phi and pitch theta,
wrapped errors, tilt error, RMS overall and per phase: the Monte Carlo's metric code; beside them
the heading error, BROAD's ``2·atan(|d_z / d_w|)`` of ``d = q_est ⊗ q_true⁻¹``, the score of an
estimator with a magnetometer, and the gyro-propagated yaw's error without one).

Publishes, every ``rms_period`` seconds (steady clock, so it runs on with a stopped sim clock):

* ``evaluation/<name>/rms`` (geometry_msgs/Vector3Stamped): running RMS so far of the stream
  ``<name>``, x = roll, y = pitch, z = tilt error, deg; stamp = the last scored estimate.
  Nothing is published before the first scored sample (never NaN).
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): message counts per stream and the running
  RMS (``rms_roll_deg``, ``rms_pitch_deg``, ``rms_tilt_deg``, ``rms_heading_deg``).

Service ``~/write_report`` (std_srvs/Trigger): end the run now and write the report (any time;
once the report exists it is rewritten with the current late counts).

End of run: on the end marker the node waits until every stream has its N messages, or until
``drain_timeout`` seconds pass with nothing new, then writes the report to ``report_dir``
(``report.json``, ``report.md``, PNGs; see :mod:`auv_attitude.report.evaluation_report`) and logs
the table.  A
report is also written on the service call and on shutdown (Ctrl-C included) if none was.
Messages that arrive after the report are counted as ``late`` (a warning), not scored; at
shutdown the report is rewritten so the late count is in it.  Lost, unmatched and late
messages are in the report's counts and in a WARN line.  An estimate with a non-finite or zero
quaternion is counted as ``invalid`` and never used.

QoS: estimates and truth RELIABLE, KEEP_ALL (lossless behind the package's reliable
publishers; a best-effort publisher does not match); the end marker RELIABLE,
TRANSIENT_LOCAL, depth 1 (a late-joining evaluator still gets it).

Parameters: ``estimate_topics`` (string array), ``names`` (string array, optional, one per
topic; default derived from the topic: ``/weighted/imu/data`` -> ``weighted``) and the fields
of :class:`~auv_attitude.ros.node_params.EvaluatorParams`.
"""

from __future__ import annotations

import datetime
import math
from pathlib import Path
import re
import sys
import time

from auv_attitude.core.analysis import broad_metrics, evaluation
from auv_attitude.core.params import ConfigError, from_mapping
from auv_attitude.report import evaluation_report as report
from auv_attitude.ros import convert, graph
from auv_attitude.ros.declare import declare_dataclass, NamedRefusals, refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.node_params import EvaluatorParams
from auv_attitude.ros.qos import latched_qos, lossless_qos, overridable
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Vector3Stamped
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
from std_srvs.srv import Trigger

#: Topic suffixes dropped when a stream's name is derived from its topic.
_SUFFIX = {'imu': tuple(graph.ESTIMATE_IMU.name.split('/')),
           'pose': tuple(graph.ESTIMATE_POSE.name.split('/'))}
_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
#: Period of the end-of-run check, s (steady clock).
DRAIN_CHECK_PERIOD = 0.05


def stream_name(topic: str, estimate_type: str) -> str:
    """
    Derive a stream name from its topic.

    :param topic: e.g. ``'/weighted/imu/data'``.
    :param estimate_type: 'imu' or 'pose' (its usual topic suffix is dropped).
    :return: e.g. ``'weighted'``; ``'imu_data'`` for ``'imu/data'``.
    """
    parts = [p for p in topic.split('/') if p and p != '~']
    suffix = list(_SUFFIX.get(estimate_type, ()))
    if len(parts) > len(suffix) and parts[-len(suffix):] == suffix:
        parts = parts[:-len(suffix)]
    name = re.sub(r'[^A-Za-z0-9_]', '_', '_'.join(parts))
    return name if _NAME.match(name) else f'e_{name}'


class _Stream:
    """What arrived on one estimate topic."""

    def __init__(self, name: str, topic: str, is_imu: bool):
        self.name, self.topic, self.is_imu = name, topic, is_imu
        self.t: list[int] = []
        self.q: list[tuple] = []
        self.valid: list[bool] = []
        self.stamps: set[int] = set()
        self.last_stamp: int | None = None
        self.no_estimate = 0
        self.invalid = 0
        self.late = 0
        self.pending_t: list[int] = []
        self.pending_q: list[tuple] = []
        self.running = evaluation.RunningRms()
        self.last_scored: int | None = None
        self.pub_rms = None


class AttitudeEvaluator(NamedRefusals, Node):
    """Match estimate streams to the ground truth on the stamps and report the errors."""

    def __init__(self, **kwargs):
        super().__init__('attitude_evaluator', **kwargs)
        flat = declare_dataclass(self, EvaluatorParams, prefix='')
        self.params = p = from_mapping(EvaluatorParams, flat)
        topics = list(p.estimate_topics)
        names = list(p.names) or [stream_name(t, p.estimate_type) for t in topics]
        self._check_streams(topics, names)
        # rclpy's qos_overrides of the data subscriptions, declared before the refusal of
        # undeclared parameters
        data_qos = {t: overridable(self, t, 'subscription', lossless_qos())
                    for t in topics + [p.truth_topic]}
        refuse_undeclared(self)
        self.tolerance_ns = int(round(p.match_tolerance * 1e9))
        is_imu = p.estimate_type == 'imu'
        self.streams = [_Stream(n, t, is_imu) for n, t in zip(names, topics)]
        self.truth_t: list[int] = []
        self.truth_q: list[tuple] = []
        self.truth_stamps: set[int] = set()
        self.truth_late = 0
        self._truth_sorted = None
        self.expected: int | None = None
        self.finished_stamp: int | None = None
        self.marker_seen = False
        self.draining = False
        self.drain_start = 0.0
        self.last_activity = time.monotonic()
        self.final = False
        self.final_reason = ''
        self.done = False
        self.report_paths: dict = {}
        self.evaluations: list = []
        self._wrote_files = False
        self._written_state = None
        self._destroyed = False

        msg_type = Imu if is_imu else PoseStamped
        for s in self.streams:
            self.create_subscription(msg_type, s.topic,
                                     lambda msg, s=s: self._on_estimate(s, msg),
                                     data_qos[s.topic])
            s.pub_rms = self.create_publisher(Vector3Stamped,
                                              graph.evaluation_rms(s.name).name, 10)
        self.create_subscription(PoseStamped, p.truth_topic, self._on_truth,
                                 data_qos[p.truth_topic])
        self.create_subscription(Header, p.finished_topic, self._on_finished, latched_qos())
        self.pub_diag = self.create_publisher(DiagnosticArray, graph.DIAGNOSTICS.name, 10)
        self.create_service(Trigger, '~/write_report', self._on_write_report)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(p.rms_period, self._on_rms_timer, clock=steady)
        self.create_timer(DRAIN_CHECK_PERIOD, self._on_drain_timer, clock=steady)
        self.get_logger().info(
            f'attitude_evaluator: {len(self.streams)} {p.estimate_type} stream(s) '
            + ', '.join(f'{s.name}={s.topic}' for s in self.streams)
            + f'; truth {p.truth_topic}, end marker {p.finished_topic}; match '
            + (f'within {p.match_tolerance:g} s (slerp)' if self.tolerance_ns else 'exact')
            + f'; time origin {p.time_origin}; report_dir '
            + (repr(p.report_dir) if p.report_dir else "'' (no files)")
            + f', plots={p.plots}, overwrite={p.overwrite}; rms_period {p.rms_period:g} s, '
            f'drain_timeout {p.drain_timeout:g} s, exit_after_report={p.exit_after_report}')

    @staticmethod
    def _check_streams(topics: list[str], names: list[str]) -> None:
        if not topics:
            raise ConfigError("parameter 'estimate_topics': expected at least one topic")
        if len(names) != len(topics):
            raise ConfigError(f"parameter 'names': expected {len(topics)} names (one per "
                              f'estimate topic), got {len(names)}')
        for n in names:
            if not _NAME.match(n):
                raise ConfigError(f"parameter 'names': {n!r} is not a valid name (a letter, "
                                  'then letters, digits or _)')
        if len(set(names)) != len(names):
            raise ConfigError(f"parameter 'names': names must be unique, got {names}")

    # --- input ---------------------------------------------------------------------------

    def _on_estimate(self, s: _Stream, msg) -> None:
        self.last_activity = time.monotonic()
        if self.final:
            s.late += 1
            self.get_logger().warning(
                f'{s.name}: estimate arrived after the report was written ({s.late} late so '
                'far); counted as late, not scored', throttle_duration_sec=5.0)
            return
        t_ns = convert.stamp_to_ns(msg.header.stamp)
        if s.is_imu:
            o = msg.orientation
            valid = float(msg.orientation_covariance[0]) != -1.0
        else:
            o = msg.pose.orientation
            valid = True
        q = (float(o.x), float(o.y), float(o.z), float(o.w))
        s.t.append(t_ns)
        s.q.append(q)
        s.valid.append(valid)
        s.stamps.add(t_ns)
        s.last_stamp = t_ns if s.last_stamp is None else max(s.last_stamp, t_ns)
        if not valid:
            s.no_estimate += 1
        elif not _quat_ok(q):
            s.invalid += 1
            self.get_logger().warning(
                f'{s.name}: estimate with a non-finite or zero quaternion at stamp '
                f'{t_ns / 1e9:.6f} s ({s.invalid} so far); counted as invalid, not used',
                throttle_duration_sec=5.0)
        else:
            s.pending_t.append(t_ns)
            s.pending_q.append(q)

    def _on_truth(self, msg: PoseStamped) -> None:
        self.last_activity = time.monotonic()
        if self.final:
            self.truth_late += 1
            self.get_logger().warning(
                f'ground truth arrived after the report was written ({self.truth_late} late '
                'so far); not used', throttle_duration_sec=5.0)
            return
        t_ns, q = convert.pose_arrays(msg)
        self.truth_t.append(t_ns)
        self.truth_q.append(tuple(float(v) for v in q))
        self.truth_stamps.add(t_ns)
        self._truth_sorted = None

    def _on_finished(self, msg: Header) -> None:
        if self.marker_seen:
            return
        self.marker_seen = True
        self.expected = graph.finished_samples(msg)
        self.finished_stamp = convert.stamp_to_ns(msg.stamp)
        self.get_logger().info(
            f'end marker: last stamp {self.finished_stamp / 1e9:.6f} s, '
            f'{"unknown number of" if self.expected is None else self.expected} samples')
        if self.final:
            self._write(f'{self.final_reason}; rewritten with the counts of the end marker')
            return
        self.draining = True
        self.drain_start = time.monotonic()

    # --- running RMS, diagnostics, end of run ----------------------------------------------

    def _truth_arrays(self):
        if self._truth_sorted is None:
            self._truth_sorted = evaluation.sort_truth(
                np.asarray(self.truth_t, dtype=np.int64),
                np.asarray(self.truth_q, dtype=float).reshape(-1, 4))[:2]
        return self._truth_sorted

    def _update_running(self) -> None:
        """Score the estimates whose truth has arrived since the last update."""
        if not self.truth_t or not any(s.pending_t for s in self.streams):
            return
        t_truth, q_truth = self._truth_arrays()
        if t_truth.size == 0:
            return
        for s in self.streams:
            if not s.pending_t:
                continue
            pt = np.asarray(s.pending_t, dtype=np.int64)
            pq = np.asarray(s.pending_q, dtype=float)
            q_true, matched = evaluation.match_truth(pt, t_truth, q_truth,
                                                     tolerance_ns=self.tolerance_ns)
            if np.any(matched):
                _, _, err, tilt = evaluation.attitude_errors(pq[matched], q_true[matched])
                heading = broad_metrics.errors_deg(pq[matched], q_true[matched])[1]
                s.running.add(err[:, 0], err[:, 1], tilt, heading)
                s.last_scored = max(int(np.max(pt[matched])),
                                    s.last_scored if s.last_scored is not None else 0)
            # Keep what the truth may still reach; the rest stays unmatched (the report
            # counts it).
            keep = ~matched & (pt > t_truth[-1])
            s.pending_t = pt[keep].tolist()
            s.pending_q = [tuple(v) for v in pq[keep]]

    def _on_rms_timer(self) -> None:
        if not self.final:
            self._update_running()
        for s in self.streams:
            if s.running.count == 0 or s.last_scored is None:
                continue
            values = s.running.value
            if not all(math.isfinite(v) for v in values):
                continue
            msg = Vector3Stamped()
            convert.set_stamp(msg.header.stamp, s.last_scored)
            convert.set_vector3(msg.vector, values)
            s.pub_rms.publish(msg)
        self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        final = {e.name: e.counts for e in self.evaluations} if self.final else {}
        for s in self.streams:
            status = DiagnosticStatus()
            status.name = f'{self.get_fully_qualified_name()}: evaluation {s.name}'
            status.hardware_id = s.topic
            values = {'received': len(s.t), 'scored_so_far': s.running.count,
                      'no_estimate': s.no_estimate, 'invalid': s.invalid,
                      'duplicates': len(s.t) - len(s.stamps), 'late': s.late,
                      'truth_received': len(self.truth_t), 'truth_late': self.truth_late,
                      'expected': '?' if self.expected is None else self.expected}
            if s.running.count:
                r, p, t = s.running.value
                values.update({'rms_roll_deg': f'{r:.4f}', 'rms_pitch_deg': f'{p:.4f}',
                               'rms_tilt_deg': f'{t:.4f}'})
                if s.running.heading_count:
                    values['rms_heading_deg'] = f'{s.running.heading:.4f}'
            found = []
            if s.name in final:
                values.update({f'report_{k}': v for k, v in final[s.name].items()})
                found = evaluation.problems(final[s.name])
            elif s.invalid or s.late or len(s.t) != len(s.stamps):
                found = ['invalid, repeated or late estimates']
            if not s.t:
                status.level, status.message = DiagnosticStatus.WARN, 'no estimate yet'
            elif found:
                status.level, status.message = DiagnosticStatus.WARN, '; '.join(found)
            else:
                status.level = DiagnosticStatus.OK
                status.message = 'report written' if self.final else 'ok'
            status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
            arr.status.append(status)
        self.pub_diag.publish(arr)

    def _stream_complete(self, s: _Stream) -> bool:
        if s.is_imu:
            return len(s.stamps) >= self.expected
        # A pose stream carries only valid estimates: complete once it reached the last stamp.
        return s.last_stamp is not None and s.last_stamp >= self.finished_stamp

    def _on_drain_timer(self) -> None:
        if not self.draining or self.final:
            return
        complete = (self.expected is not None and len(self.truth_stamps) >= self.expected
                    and all(self._stream_complete(s) for s in self.streams))
        quiet = time.monotonic() - max(self.drain_start, self.last_activity)
        if complete:
            self._finalize('end of run (every message arrived)')
        elif quiet >= self.params.drain_timeout:
            self._finalize(f'end of run (nothing new for {self.params.drain_timeout:g} s '
                           'after the end marker)')

    # --- the report ------------------------------------------------------------------------

    def evaluate(self) -> list:
        """
        Score every stream on what has arrived (the core's evaluate).

        :return: one :class:`auv_attitude.core.analysis.evaluation.Evaluation` per stream.
        """
        t_truth = np.asarray(self.truth_t, dtype=np.int64)
        q_truth = np.asarray(self.truth_q, dtype=float).reshape(-1, 4)
        origin = 0 if self.params.time_origin == 'zero' else None
        return [evaluation.evaluate(
            s.name, np.asarray(s.t, dtype=np.int64),
            np.asarray(s.q, dtype=float).reshape(-1, 4), np.asarray(s.valid, dtype=bool),
            t_truth, q_truth, tolerance_ns=self.tolerance_ns, origin_ns=origin,
            expected=self.expected, late=s.late, truth_late=self.truth_late,
            expected_estimates=s.is_imu) for s in self.streams]

    def _meta(self, reason: str) -> dict:
        p = self.params
        return {
            'node': self.get_fully_qualified_name(),
            'reason': reason,
            'written_utc': datetime.datetime.now(datetime.timezone.utc).isoformat(
                timespec='seconds'),
            'estimate_type': p.estimate_type,
            'estimate_topics': {s.name: s.topic for s in self.streams},
            'truth_topic': p.truth_topic,
            'finished_topic': p.finished_topic,
            'end_marker': self.marker_seen,
            'finished_stamp_s': (None if self.finished_stamp is None
                                 else self.finished_stamp / 1e9),
            'expected_per_stream': self.expected,
            'match_tolerance_s': p.match_tolerance,
            'time_origin': p.time_origin,
            'convention': ('paper: NED/FRD Euler ZYX roll phi, pitch theta; wrapped errors, '
                           "deg; heading: BROAD's 2 atan(|d_z / d_w|) of d = q_est q_true^-1, "
                           'deg'),
        }

    def _state(self) -> tuple:
        return (tuple(s.late for s in self.streams), self.truth_late, self.expected)

    def _finalize(self, reason: str) -> tuple[bool, str]:
        """End the run: stop scoring, write the report; later messages are late."""
        self.final = True
        self.final_reason = reason
        self.draining = False
        result = self._write(reason)
        if self.params.exit_after_report:
            self.done = True
        return result

    def _write(self, reason: str) -> tuple[bool, str]:
        """Evaluate, write the report files (if report_dir), log the table and any warning."""
        log = self.get_logger()
        self.evaluations = evals = self.evaluate()
        self._written_state = self._state()
        table = report.format_table(evals)
        where = "report_dir '' (no files)"
        ok = True
        if self.params.report_dir:
            try:
                self.report_paths = report.write_report(
                    Path(self.params.report_dir), evals, meta=self._meta(reason),
                    plots=self.params.plots,
                    overwrite=self.params.overwrite or self._wrote_files)
                self._wrote_files = True
                where = str(self.report_paths['json'])
            except (OSError, ValueError) as err:
                ok = False
                where = f'NOT WRITTEN: {err}'
                log.error(f'evaluation report not written: {err}')
        log.info(f'evaluation report ({reason}): {where}\n{table}')
        for line in report.warnings_of(evals, self._meta(reason)):
            log.warning(line)
        return ok, where

    def _on_write_report(self, request, response):
        if self.final:
            ok, where = self._write(f'{self.final_reason}; rewritten on request')
        else:
            ok, where = self._finalize('write_report service call')
        response.success = ok
        response.message = where
        return response

    def destroy_node(self) -> None:
        """Write the report if it was not yet (or rewrite it with late messages), then destroy."""
        if not self._destroyed:
            self._destroyed = True
            try:
                if not self.final:
                    self._finalize('shutdown before the end of the run')
                elif self._state() != self._written_state:
                    self._write(f'{self.final_reason}; rewritten at shutdown with the late '
                                'messages')
            except Exception as err:  # the report must never stop the shutdown
                self.get_logger().error(f'evaluation report failed at shutdown: {err!r}')
        super().destroy_node()


def _quat_ok(q: tuple) -> bool:
    return all(math.isfinite(v) for v in q) and sum(v * v for v in q) > 1e-18


def spin_until_done(node: AttitudeEvaluator) -> None:
    """Spin until the report is written (with exit_after_report) or the context ends."""
    while rclpy.ok(context=node.context) and not node.done:
        rclpy.spin_once(node, timeout_sec=0.1)


def main(args=None) -> int:
    """Run the node until its report is written (exit_after_report), Ctrl-C or shutdown."""
    return run_node('attitude_evaluator', AttitudeEvaluator, spin=spin_until_done, args=args)


if __name__ == '__main__':
    sys.exit(main())
