# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The node benchmark's receiver: the process that records every ``imu/data`` message of a case.

``python -m auv_attitude.bench.bench_nodes receiver`` runs :func:`run_receiver`: it records
the stamp and the arrival wall time of every message the node under test publishes on
``imu/data``, reading the header straight from the CDR bytes (:func:`cdr_header`) and taking
a backlog in batches, so the harness takes as little of the machine as it can from the node.
With ``listen_all`` it also subscribes (raw, counting only) to :data:`OTHER_OUTPUTS`, so the
estimator builds and publishes all its outputs.

:func:`cdr_header` is not :func:`auv_attitude.ros.cdr.decode_imu`: that one reads and checks
the whole Imu (its 37 doubles; a little-endian message only, else None for rclpy's
deserialiser) and gives no ``frame_id`` apart, about four times the cost per message here;
this one reads the stamp and the ``frame_id`` of either byte order, nothing else.
"""

from __future__ import annotations

import array
from pathlib import Path
import struct
import time

from auv_attitude.bench.publisher import WARMUP_FRAME
from auv_attitude.core.files import write_atomic
from auv_attitude.ros import graph
from auv_attitude.ros.qos import latched_qos
import numpy as np

#: The estimator outputs besides imu/data that ``--listen-all`` subscribes to.
OTHER_OUTPUTS = tuple(t for t in graph.ESTIMATOR_OUTPUTS if t != graph.ESTIMATE_IMU)


def cdr_header(raw: bytes) -> tuple[int, bytes]:
    """
    Read the std_msgs/Header at the start of a serialised message, without deserialising it.

    :param raw: the CDR bytes of a message whose first field is a Header (sensor_msgs/Imu).
    :return: (stamp in ns, frame_id as bytes).
    """
    order = '<' if raw[1] == 1 else '>'  # encapsulation 00 01: little-endian CDR, 00 00: big
    sec, nanosec, size = struct.unpack_from(order + 'iII', raw, 4)
    return sec * 1_000_000_000 + nanosec, raw[16:16 + size - 1]  # size counts the final NUL


def run_receiver(*, out: Path, expect: int, namespace: str = '', quiet: float = 1.0,
                 timeout: float = 3600.0, listen_all: bool = False) -> int:
    """
    Record every ``imu/data`` message of the stream (the receiver process of a case).

    The subscription is raw, read by :func:`cdr_header`, and takes a backlog in batches (as
    the nodes do), so the harness takes as little of the machine as it can from the node
    under test.

    Answers the first warm-up message on ``bench/ready``; ends when the ``bench/done`` marker
    has come and either ``expect`` stream messages arrived or nothing came for ``quiet``
    seconds (or after ``timeout``).  Writes ``out`` (npz): ``stamps`` and ``recv`` (int64 ns,
    arrival order), ``warmup`` (count), ``done_samples`` (-1 without a marker), ``timed_out``,
    ``other_counts`` (messages per topic of :data:`OTHER_OUTPUTS`, warm-up included).

    :param out: npz file to write.
    :param expect: number of stream messages the publisher will send.
    :param namespace: ROS namespace of the case.
    :param quiet: seconds without a message after the marker that end the recording.
    :param timeout: seconds after which the recording ends regardless.
    :param listen_all: also subscribe to :data:`OTHER_OUTPUTS` (raw, counting only).
    :return: exit code.
    """
    from auv_attitude.ros.queued import handle_queued
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Header

    rclpy.init()
    node = rclpy.create_node('bench_receiver', namespace=namespace or None)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    stamps = array.array('q')
    recv = array.array('q')
    warmup = [0]
    done = []
    last_rx = [time.monotonic()]
    ready_pub = node.create_publisher(Header, 'bench/ready', latched_qos())
    clock = time.time_ns
    add_stamp, add_recv = stamps.append, recv.append

    warmup_frame = WARMUP_FRAME.encode()

    def on_raw(raw):
        now = clock()
        stamp, frame = cdr_header(raw)
        if frame == warmup_frame:
            if warmup[0] == 0:
                ready_pub.publish(Header(frame_id='ready'))
            warmup[0] += 1
            return
        add_stamp(stamp)
        add_recv(now)
        last_rx[0] = time.monotonic()

    def on_imu(raw):
        handle_queued(sub, raw, on_raw, 1000)

    sub = node.create_subscription(Imu, graph.ESTIMATE_IMU.name, on_imu, QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10000),
        raw=True)
    node.create_subscription(Header, 'bench/done', done.append, latched_qos())
    other_counts = [0] * len(OTHER_OUTPUTS)
    if listen_all:
        for i, topic in enumerate(OTHER_OUTPUTS):
            def count(_, i=i):
                other_counts[i] += 1
            node.create_subscription(topic.msg_class(), topic.name, count, QoSProfile(
                reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                depth=10000), raw=True)
    timed_out = True
    try:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
            if done and (len(stamps) >= expect or time.monotonic() - last_rx[0] > quiet):
                timed_out = False
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    done_samples = graph.finished_samples(done[0]) if done else None
    write_atomic(out, lambda fh: np.savez(
        fh, stamps=np.frombuffer(stamps, dtype=np.int64),
        recv=np.frombuffer(recv, dtype=np.int64), warmup=warmup[0],
        done_samples=-1 if done_samples is None else done_samples, timed_out=timed_out,
        other_counts=np.asarray(other_counts, dtype=np.int64)))
    return 0
