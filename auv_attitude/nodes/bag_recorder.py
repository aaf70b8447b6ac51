# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``bag_recorder`` node: record topics into a rosbag2 bag and say whether anything was lost.

A thin node over :class:`auv_attitude.bags.BagWriter`: raw subscriptions (the CDR bytes as
received, never deserialised) written with the receive time on the node's clock, as
``ros2 bag record`` does (mcap by default, sqlite3 as an option).

Topics (parameter ``topics``, names resolved in the node's namespace and remaps):

* ``'/imu/data_raw:sensor_msgs/msg/Imu'`` (type given): subscribed when the node starts, so
  nothing published after the start line is missed;
* ``'/name'`` (no type): subscribed once the graph shows the topic with one type;
* ``all_topics``: also every other topic the graph shows (polled every ``discovery_period``),
  like ``ros2 bag record -a``; hidden topics and types that are not in the Jazzy typestore are
  skipped with a warning.

QoS: data topics are subscribed RELIABLE + KEEP_ALL (lossless behind the package's reliable
publishers; a reliable subscription cannot match a best-effort publisher, which is reported as an
incompatible-QoS loss).  Topics in ``latched_topics`` (default ``launch_sim/finished``) are
subscribed TRANSIENT_LOCAL, so a marker published before the recorder joined still arrives.  A
discovered topic gets what its publishers offer: reliable only if all offer reliable, transient
local only if all offer it (as rosbag2 does).  The bag records, per topic, the publishers'
offered reliability and durability, so ``ros2 bag play`` offers the same.  ``/diagnostics``
(diagnostic_msgs/DiagnosticArray) carries the counts every ``diagnostics_period``.

Counting: every topic's received count (= written count).  The end marker (``marker_topic``,
default ``launch_sim/finished``, std_msgs/Header with ``frame_id`` ``samples=<N>``) is always
listened to (recorded when it is one of the recorded topics); once it has come, each topic of
``expected_from_marker`` must hold exactly N messages.  At close ``custom_data`` gets
``auv_attitude.received`` (JSON topic -> count), ``auv_attitude.marker_samples`` (N or ''),
``auv_attitude.missing`` (JSON topic -> messages missing, negative for extra ones),
``auv_attitude.complete`` ('true' only if the marker came, no count differs, and no
incompatible QoS, lost-message event or write error was seen) and ``auv_attitude.reason``
('stopped before launch_sim/finished', 'missing 3 messages on /imu/data_raw', ...).  With
``marker_topic: ''`` no marker is needed.

Shutdown: Ctrl-C (SIGINT), SIGTERM and an external shutdown close the bag in ``destroy_node``
(a signal stops the spin between two callbacks, :func:`spin_until_stopped`, so no message taken
from the middleware and no write into the file is cut short),
marked complete or not by the rule above, and print one line with the final path and counts;
the exit code is 1 if the bag could not be closed.  After SIGKILL the ``<output>.partial``
directory remains, with ``INCOMPLETE.txt``; what was flushed (every ``flush_period``) is
readable with ``bags.read_raw(..., allow_incomplete=True)`` (``auv-attitude replay
--allow-incomplete``), and ``auv-attitude recover`` copies it into a finished bag.

Write failure: a storage error (a full disk, a file-size limit, an I/O error) ends the recording
at once.  The bag writer closes the bag as far as the file system allows (what was written
whole, marked incomplete with ``write failed: <cause>``, readable by rosbags and mcap readers)
and the recorder logs one error line; it keeps counting what it receives (the end marker and the
counts still say when the run is over) but writes nothing more, and at the stop it prints
``bag_recorder: FAILED: write failed: <cause>; ...`` and exits with 1.

Parameters (:class:`~auv_attitude.ros.node_params.RecorderParams`, all read-only, documented
with their defaults in ``config/bag_recorder.yaml``): ``output`` (required), ``overwrite``,
``storage``, ``topics``, ``all_topics``, ``discovery_period``, ``marker_topic``,
``expected_from_marker``, ``latched_topics``, ``diagnostics_period``, ``flush_period``.
"""

from __future__ import annotations

import dataclasses
import json
import signal
import sys
import time

from auv_attitude import bags
from auv_attitude.core.params import ConfigError, from_mapping
from auv_attitude.ros import graph
from auv_attitude.ros.declare import declare_dataclass, NamedRefusals, refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.node_params import RecorderParams
from auv_attitude.ros.qos import lossless_qos
from auv_attitude.ros.queued import take_queued
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import Header


def _qos_words(profile) -> str:
    rel = 'best_effort' if profile.reliability == ReliabilityPolicy.BEST_EFFORT else 'reliable'
    dur = ('transient_local' if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
           else 'volatile')
    return f'{rel}/{dur}'


@dataclasses.dataclass
class _Topic:
    name: str
    msgtype: str
    qos: QoSProfile
    sub: object = None
    received: int = 0
    in_bag: bool = False
    record: bool = True


#: Longest time spent recording the still-queued messages at a stop, s (within the runner's
#: 10 s SIGINT grace).
DRAIN_LIMIT_S = 6.0


class BagRecorder(NamedRefusals, Node):
    """Record topics into a rosbag2 bag, counting against the end marker."""

    def __init__(self, **kwargs):
        super().__init__('bag_recorder', **kwargs)
        self.writer = None
        self.close_error = None
        self.final_path = None
        p = self.params = from_mapping(RecorderParams,
                                       declare_dataclass(self, RecorderParams, prefix=''))
        refuse_undeclared(self)
        if not p.output:
            raise ConfigError("parameter 'output': the bag path to write is required")
        self.topics: dict[str, _Topic] = {}
        self.pending: list[str] = []          # names waiting for their type
        self.skipped: set[str] = set()        # discovered but not recordable (warned once)
        self.problems: dict[str, str] = {}    # key -> sentence, each makes the bag incomplete
        self.marker_samples = None
        self.marker_seen = False
        self.all_received_logged = False
        self.latched = {self._resolve(t, 'latched_topics') for t in p.latched_topics}
        self.marker = self._resolve(p.marker_topic, 'marker_topic') if p.marker_topic else ''
        self.expected = tuple(dict.fromkeys(self._resolve(t, 'expected_from_marker')
                                            for t in p.expected_from_marker))
        given = []
        for entry in p.topics:
            name, _, msgtype = entry.partition(':')
            name = self._resolve(name.strip(), 'topics')
            msgtype = msgtype.strip()
            if msgtype:
                try:
                    bags.type_hash(msgtype)
                except bags.BagError as err:
                    raise ConfigError(f"parameter 'topics', entry {entry!r}: {err}") from err
                graph.message_class(msgtype)
                given.append((name, msgtype))
            elif name not in self.pending:
                self.pending.append(name)
        if self.marker and self.marker not in {n for n, _ in given}:
            self.pending = [n for n in self.pending if n != self.marker]
            given.append((self.marker, graph.END_MARKER.msgtype))
            record_marker = self.marker in {self._resolve(e.partition(':')[0].strip(), 'topics')
                                            for e in p.topics} or p.all_topics
        else:
            record_marker = True
        listed = {n for n, _ in given} | set(self.pending)
        unknown = [n for n in self.expected if n not in listed]
        if self.marker and unknown and not p.all_topics:
            raise ConfigError(f"parameter 'expected_from_marker': {', '.join(unknown)} "
                              "not in 'topics', so never recorded (add them to topics, change "
                              "expected_from_marker, or set marker_topic to '')")
        self.lost: dict[str, int] = {}
        for name, msgtype in given:
            self._subscribe(name, msgtype, self._qos_for(name, None),
                            record=record_marker if name == self.marker else True)
        # Last, so that a refused configuration leaves no .partial directory behind.
        try:
            self.writer = bags.BagWriter(p.output, storage=p.storage, overwrite=p.overwrite,
                                         flush_period=p.flush_period)
        except bags.BagError as err:
            raise ConfigError(f"parameter 'output': {err}") from err
        self.pub_diag = self.create_publisher(DiagnosticArray, graph.DIAGNOSTICS.name, 10)
        self.create_timer(p.diagnostics_period, self._publish_diagnostics)
        self.create_timer(p.flush_period, self._flush)
        self.create_timer(p.discovery_period, self._discover)
        subs = ', '.join(f'{t.name} [{t.msgtype}, {_qos_words(t.qos)}]'
                         + ('' if t.record else ' (counted, not recorded)')
                         for t in self.topics.values())
        self.get_logger().info(
            f'bag_recorder: recording into {self.writer.partial} ({p.storage}); subscribed '
            f'{subs or "nothing yet"}; waiting for {", ".join(self.pending) or "no other topic"}'
            f'; all_topics={p.all_topics}; end marker {self.marker or "none"}, expected on '
            f'{", ".join(self.expected) or "no topic"}')

    # -- subscriptions

    def _resolve(self, name: str, parameter: str) -> str:
        """Return the fully qualified name of a topic (namespace, remaps)."""
        try:
            return self.resolve_topic_name(name)
        except Exception as err:  # rclpy raises its own kinds for invalid names
            raise ConfigError(f'parameter {parameter!r}: {name!r} is not a valid topic name '
                              f'({err})') from err

    def _qos_for(self, name: str, publishers) -> QoSProfile:
        """Return the subscription QoS of a topic (see the module docstring)."""
        reliable, durable = True, name in self.latched
        if publishers:
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           for i in publishers)
            durable = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for i in publishers)
        return lossless_qos(reliable=reliable, transient_local=durable)

    def _subscribe(self, name: str, msgtype: str, qos: QoSProfile, *, record: bool) -> None:
        topic = self.topics[name] = _Topic(name=name, msgtype=msgtype, qos=qos, record=record)
        events = SubscriptionEventCallbacks(
            incompatible_qos=lambda status, n=name: self._on_incompatible(n, status),
            message_lost=lambda status, n=name: self._on_lost(n, status))
        topic.sub = self.create_subscription(
            graph.message_class(msgtype), name, lambda raw, t=topic: self._on_message(t, raw), qos,
            event_callbacks=events, raw=True)

    def _on_incompatible(self, name: str, status) -> None:
        self.problems[f'qos:{name}'] = (f'a publisher of {name} has a QoS incompatible with the '
                                        'recorder (its messages are not recorded)')
        self.get_logger().warning(
            f'{name}: incompatible QoS with a publisher (policy {status.last_policy_kind}); '
            'its messages are not recorded', throttle_duration_sec=5.0)

    def _on_lost(self, name: str, status) -> None:
        lost = self.lost[name] = self.lost.get(name, 0) + int(status.total_count_change)
        self.problems[f'lost:{name}'] = f'{lost} messages on {name} lost by the middleware'
        self.get_logger().warning(f'{name}: the middleware lost {lost} messages',
                                  throttle_duration_sec=5.0)

    def _on_message(self, topic: _Topic, raw: bytes) -> None:
        t_ns = self.get_clock().now().nanoseconds
        topic.received += 1
        if topic.name == self.marker:
            self._on_marker(raw)
        if topic.record and self.writer is not None and not self.writer.closed:
            try:
                if not topic.in_bag:
                    self._add_to_bag(topic)
                self.writer.write(topic.name, t_ns, raw)
            except bags.BagError as err:
                self._write_error(err)
        if self.marker_seen and not self.all_received_logged and self._missing() == {}:
            self.all_received_logged = True
            self.get_logger().info(
                f'bag_recorder: end marker seen and all {self.marker_samples} messages '
                f'received on {", ".join(self.expected) or "no expected topic"}')

    def _add_to_bag(self, topic: _Topic) -> None:
        try:
            pubs = self.get_publishers_info_by_topic(topic.name)
        except _rclpy.RCLError:
            # The context is already shut down (the drain at Ctrl-C): the graph cannot be
            # read any more, so the topic is recorded with the QoS it was subscribed with.
            pubs = []
        qos = ','.join(_qos_words(i.qos_profile) for i in pubs) if pubs else _qos_words(topic.qos)
        self.writer.add_topic(topic.name, topic.msgtype, qos=qos)
        topic.in_bag = True

    def _on_marker(self, raw: bytes) -> None:
        try:
            n = graph.finished_samples(deserialize_message(raw, Header))
        except Exception as err:  # rclpy raises bare errors on bad bytes
            n = None
            self.get_logger().warning(f'{self.marker}: unreadable end marker ({err})')
        if n is None:
            self.problems['marker'] = f'the end marker on {self.marker} has no sample count'
            self.get_logger().warning(self.problems['marker'], throttle_duration_sec=5.0)
            return
        if self.marker_seen and n != self.marker_samples:
            self.get_logger().warning(f'{self.marker}: a second end marker announces {n} '
                                      f'samples (was {self.marker_samples}); using {n}')
        self.problems.pop('marker', None)
        self.marker_seen, self.marker_samples = True, n
        self.get_logger().info(f'bag_recorder: end marker: {n} samples on each data topic')

    def _discover(self) -> None:
        """Subscribe to awaited and (all_topics) new topics; check the publishers' types."""
        known = dict(self.get_topic_names_and_types())
        names = list(self.pending)
        if self.params.all_topics:
            names += [n for n in known if n not in self.topics and n not in names]
        for name in names:
            types = known.get(name)
            if not types or name in self.topics or name in self.skipped:
                continue
            why = None
            if len(types) != 1:
                why = f'it has several types ({", ".join(types)})'
            elif any(part.startswith('_') for part in name.split('/')):
                why = 'it is a hidden topic'
            else:
                try:
                    bags.type_hash(types[0])
                    graph.message_class(types[0])
                except (bags.BagError, ConfigError) as err:
                    why = str(err)
            if why is not None:
                if name in self.pending:
                    self.problems[f'type:{name}'] = f'{name} cannot be recorded: {why}'
                self.skipped.add(name)
                self.get_logger().warning(f'{name} is not recorded: {why}')
                continue
            pubs = self.get_publishers_info_by_topic(name)
            if not pubs:
                continue  # only subscribers so far: wait for a publisher's QoS
            self._subscribe(name, types[0], self._qos_for(name, pubs), record=True)
            if name in self.pending:
                self.pending.remove(name)
            self.get_logger().info(f'bag_recorder: recording {name} [{types[0]}, '
                                   f'{_qos_words(self.topics[name].qos)}]')
        for topic in self.topics.values():
            expected_hash = bags.type_hash(topic.msgtype)
            for info in self.get_publishers_info_by_topic(topic.name):
                got = str(info.topic_type_hash)
                if info.topic_type != topic.msgtype or (got.startswith('RIHS01_')
                                                        and got != expected_hash):
                    key = f'hash:{topic.name}'
                    if key not in self.problems:
                        self.problems[key] = (f'a publisher of {topic.name} uses another '
                                              f'definition of {topic.msgtype} ({got})')
                        self.get_logger().warning(self.problems[key])

    # -- state

    def _missing(self) -> dict[str, int]:
        """Return expected topic -> messages missing (negative: extra), once the marker came."""
        if not self.marker_seen:
            return {}
        out = {}
        for name in self.expected:
            got = self.topics[name].received if name in self.topics else 0
            if got != self.marker_samples:
                out[name] = self.marker_samples - got
        return out

    def status(self) -> tuple[bool, str]:
        """
        Return whether the recording is complete so far, and why not.

        :return: (complete, reason); the reason is '' when complete.
        """
        reasons = []
        if self.marker and not self.marker_seen:
            reasons.append(f'stopped before {self.marker.lstrip("/")}')
        for name, n in self._missing().items():
            reasons.append(f'missing {n} messages on {name}' if n > 0
                           else f'{-n} more messages than announced on {name}')
        reasons += [self.problems[k] for k in sorted(self.problems)]
        reasons += [f'{n} was never discovered' for n in self.pending]
        return not reasons, '; '.join(reasons)

    def counts(self) -> dict[str, int]:
        """Return topic -> messages received (the marker included)."""
        return {t.name: t.received for t in self.topics.values()}

    def _flush(self) -> None:
        if self.writer is not None and not self.writer.closed:
            try:
                self.writer.flush()
            except bags.BagError as err:
                self._write_error(err)

    def _write_error(self, err: bags.BagError) -> None:
        """
        Record a failed write: a storage error ends the recording at once, with one line.

        The bag writer has then closed the bag as far as it could (marked incomplete with
        ``write failed: <cause>``); the recorder keeps counting what it receives, writes
        nothing more, and exits with 1 at the stop.
        """
        if self.writer is not None and self.writer.failure:
            self.problems['write'] = self.writer.failure
            self.get_logger().error(f'bag_recorder: {err}; still counting, not recording')
        else:
            self.problems['write'] = f'writing failed ({err})'
            self.get_logger().error(str(err), throttle_duration_sec=5.0)

    def _publish_diagnostics(self) -> None:
        complete, reason = self.status()
        status = DiagnosticStatus()
        status.name = f'{self.get_name()}: bag recorder'
        status.hardware_id = str(self.params.output)
        if 'write' in self.problems:
            status.level, status.message = DiagnosticStatus.ERROR, self.problems['write']
        elif complete:
            status.level, status.message = DiagnosticStatus.OK, 'complete'
        elif self.marker_seen or any(not k.startswith('type:') for k in self.problems):
            status.level, status.message = DiagnosticStatus.WARN, reason
        else:
            status.level, status.message = DiagnosticStatus.OK, 'recording'
        values = {'bag': str(self.writer.location if self.writer else ''),
                  'marker_samples': '' if self.marker_samples is None else self.marker_samples,
                  **self.counts()}
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [status]
        self.pub_diag.publish(arr)

    # -- close

    def drain(self, limit_s: float = DRAIN_LIMIT_S) -> int:
        """
        Record what is still queued on every subscription (at a stop request, before closing).

        A recorder that fell behind its publishers (a long as-fast-as-possible run) has
        messages in its middleware queues that the publishers already count as delivered;
        they are taken and written here, so the bag holds them.  Taking still works after
        the context has been shut down by Ctrl-C.

        :param limit_s: stop after this long (what is left is then counted as missing).
        :return: the number of messages taken.
        """
        taken = 0
        deadline = time.monotonic() + limit_s
        more = True
        while more and time.monotonic() < deadline:
            more = False
            for topic in list(self.topics.values()):
                raw = None if topic.sub is None else take_queued(topic.sub)
                if raw is not None:
                    self._on_message(topic, raw)
                    taken += 1
                    more = True
        return taken

    def close_bag(self):
        """
        Close the bag, complete or marked incomplete, and print one summary line.

        :return: the final bag path, or None when there was no bag or closing failed.
        """
        if self.writer is None or (self.writer.closed and not self.writer.failure):
            return self.final_path
        try:
            drained = self.drain()
        except Exception as err:  # whatever failed, the bag must still be closed
            drained = 0
            self.problems['drain'] = f'the queues could not be drained at the stop ({err})'
            print(f'bag_recorder: {self.problems["drain"]}', file=sys.stderr, flush=True)
        writer, self.writer = self.writer, None
        complete, reason = self.status()
        counts = self.counts()
        if writer.failure:  # closed by the bag writer when the storage failed
            self.close_error = writer.failure
            kept = sum(writer.counts.values())
            print(f'bag_recorder: FAILED: {writer.failure}; recording stopped there: '
                  f'{writer.location} (marked incomplete) keeps {kept} of the '
                  f'{sum(counts.values())} messages received', file=sys.stderr, flush=True)
            return None
        try:
            for topic in self.topics.values():
                if topic.record and not topic.in_bag:
                    writer.add_topic(topic.name, topic.msgtype, qos=_qos_words(topic.qos))
                    topic.in_bag = True
            writer.set_info('auv_attitude.recorder', 'bag_recorder')
            writer.set_info('auv_attitude.received', json.dumps(counts, sort_keys=True))
            writer.set_info('auv_attitude.marker_topic', self.marker)
            writer.set_info('auv_attitude.marker_samples',
                            '' if self.marker_samples is None else str(self.marker_samples))
            writer.set_info('auv_attitude.missing', json.dumps(self._missing(), sort_keys=True))
            self.final_path = writer.close(complete=complete, reason=reason)
        except bags.BagError as err:
            self.close_error = str(err)
            print(f'bag_recorder: FAILED to close the bag: {err}', file=sys.stderr, flush=True)
            return None
        state = 'complete' if complete else f'INCOMPLETE ({reason})'
        print(f'bag_recorder: closed {self.final_path} [{state}]: '
              + ', '.join(f'{k} {v}' for k, v in sorted(counts.items()))
              + f'; {drained} of them were still queued at the stop', flush=True)
        return self.final_path

    def destroy_node(self):
        """Close the bag (in every shutdown path), then destroy the node."""
        self.close_bag()
        return super().destroy_node()


def spin_until_stopped(node: Node, period: float = 0.1) -> None:
    """
    Spin ``node`` until SIGINT or SIGTERM, stopping between callbacks, never inside one.

    rclpy's own handler raises ``KeyboardInterrupt`` wherever the recorder happens to be: after
    the executor took a message and before its callback ran (the message is lost, a hole in
    the bag), or inside a write of the mcap file (the bag is closed around a cut record).  The
    busier the machine, the likelier.  Here a signal only sets a flag; the loop ends at the next
    callback boundary and the bag is closed from ``destroy_node`` while the context is valid.
    The handlers stay installed, so a second signal does not cut the closing short either
    (SIGKILL still ends the process; the flushed part of the bag survives it).

    :param node: the recorder.
    :param period: longest wait for work before the flag is looked at again, s.
    """
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.append(signum))
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop and node.context.ok():
            executor.spin_once(timeout_sec=period)
    finally:
        executor.remove_node(node)
        executor.shutdown(timeout_sec=0.0)


def main(args=None) -> int:
    """Record until Ctrl-C or an external shutdown; exit 1 if the bag failed or did not close."""
    nodes = []

    def factory() -> BagRecorder:
        node = BagRecorder()
        nodes.append(node)
        return node

    rc = run_node('bag_recorder', factory, spin=spin_until_stopped, args=args)
    if rc == 0 and nodes and nodes[0].close_error:
        return 1
    return rc


if __name__ == '__main__':
    sys.exit(main())
