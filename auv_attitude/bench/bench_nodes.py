# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Node benchmarks: throughput, latency, CPU per message and memory, against a bare relay.

Each case runs three processes (:class:`auv_attitude.apps.runner.ProcessGroup`), in a namespace of
their own so other ROS processes on the machine cannot cross the streams:

* a paced **publisher** (``python -m auv_attitude.bench.bench_nodes publisher``) that sends
  sensor_msgs/Imu on ``imu/data_raw`` (RELIABLE, KEEP_LAST 1000) at a target rate: gravity plus
  1 mg of noise, small body rates plus 0.25 deg/s of noise, so the estimator does real work.
  ``header.stamp`` is the wall time (``time.time_ns``) just before the publish: it is the
  measurement time for the estimator and, since the node copies the input header into
  ``imu/data``, it is also the send time the receiver subtracts to get the latency;
* the **node under test**: ``attitude_estimator`` (shipped ``config/attitude_estimator.yaml``,
  ``node.reliability:=reliable``, ``node.depth:=1000``, ``method`` selectable) or
  ``imu_relay`` (:mod:`auv_attitude.bench.imu_relay`, the same QoS): ``relay`` is the plain
  relay (``node.max_batch:=1``, one message per callback), the rclpy ceiling the ratios are
  taken against; ``relay_batched`` (``--batched-relay``) is the relay with the estimator's
  batched taking (:mod:`auv_attitude.ros.queued`), the ceiling of that design;
  ``<method>:low_cpu`` (``--input-modes low_latency,low_cpu``) is the estimator with
  ``node.input_mode:=low_cpu`` (:mod:`auv_attitude.ros.periodic`; ``--period`` sets
  ``node.period``), beside the default low-latency mode;
* a **receiver** (``python -m auv_attitude.bench.bench_nodes receiver``) that records the stamp and
  the arrival wall time of every ``imu/data`` message.  The estimator builds and publishes
  only the outputs that have a subscriber; with ``--listen-all`` the receiver also subscribes
  (raw, counting only) to ``attitude/weights``, ``attitude/rpy`` and ``attitude/pose``, so the
  estimator pays for all four outputs.

Before the measured stream the publisher sends warm-up messages (``frame_id`` ``bench_warmup``)
until the receiver has seen one come through the node (it answers on ``bench/ready``), so
discovery and first-call costs stay out of the figures; the stream ends with a marker on
``bench/done`` (``frame_id`` ``samples=N``).  The driver samples the node's CPU time
(utime + stime of ``/proc/<pid>/stat``, all threads) and resident memory (``/proc/<pid>/statm``)
every 0.1 s.

A rate is *sustained* when nothing was lost or duplicated, the publisher kept its pace
(>= 95 % of the target) and the node kept up: the median latency of the last 10 % of the
stream stays under ``--max-lag-ms`` (a node slower than the input fills its 1000-message queue
first, so a short stream can be lossless and still not sustainable; the growing latency shows
it).  With ``--repeats``, a rate counts as sustained when most of its repeats sustained it.
These are benchmarks: they report, nothing asserts a wall-clock figure.  Relay and
estimator run alternately at each rate of one sweep, because the machine is shared and noisy:
compare the ratios, not absolute numbers of different runs.

Usage (from the checkout)::

    .venv/bin/python -m auv_attitude.bench.bench_nodes --rates 250,500,1000,1500,2000,3000
        --seconds 4 --methods weighted --long 1000000 --json runs/bench_nodes.json

(one command line; docs/BENCHMARKS.md has the figures and the commands behind them).
"""

from __future__ import annotations

import argparse
import array
import dataclasses
import json
import math
import os
from pathlib import Path
import shlex
import struct
import subprocess
import sys
import tempfile
import time

from auv_attitude.apps.runner import config_file, node_command, ProcessGroup
from auv_attitude.core.estimation.estimators import METHODS, STANDARD_GRAVITY as G
from auv_attitude.core.files import write_atomic, write_json
from auv_attitude.ros import convert, graph
from auv_attitude.ros.node_params import INPUT_MODES
from auv_attitude.ros.qos import latched_qos
import numpy as np

RELAY = 'relay'
RELAY_BATCHED = 'relay_batched'
#: The relays: node name -> extra ROS arguments.
RELAYS = {RELAY: ['-p', 'node.max_batch:=1'], RELAY_BATCHED: []}
#: The estimator outputs besides imu/data that ``--listen-all`` subscribes to.
OTHER_OUTPUTS = tuple(t for t in graph.ESTIMATOR_OUTPUTS if t != graph.ESTIMATE_IMU)
FRAME = 'imu_link'
WARMUP_FRAME = 'bench_warmup'
DEFAULT_RATES = (250.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0)
#: Subscription depth of the node under test (both nodes), messages.
NODE_DEPTH = 1000
#: Accelerometer and gyro white noise of the synthetic stream (Table 1: 1 mg, 0.25 deg/s).
ACCEL_NOISE = 1e-3 * G
GYRO_NOISE = math.radians(0.25)
SAMPLE_PERIOD = 0.1


# ---------------------------------------------------------------------------------------------
# Pure helpers (no rclpy)


def imu_signal(start: int, count: int, rate_hz: float,
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """
    Return a block of a level, gently rocking IMU: gravity plus noise, small rates.

    :param start: index of the first sample (sets the phase of the slow rocking).
    :param count: number of samples.
    :param rate_hz: sample rate, Hz.
    :param rng: noise source.
    :return: (f_flu (count, 3) m/s^2 with +g on z, omega_flu (count, 3) rad/s), FLU body.
    """
    t = (start + np.arange(count)) / float(rate_hz)
    f = np.zeros((count, 3))
    f[:, 2] = G
    f += rng.normal(0.0, ACCEL_NOISE, (count, 3))
    w = rng.normal(0.0, GYRO_NOISE, (count, 3))
    w[:, 0] += 0.02 * np.sin(2.0 * math.pi * 0.5 * t)
    w[:, 1] += 0.01 * np.cos(2.0 * math.pi * 0.3 * t)
    return f, w


def stream_stats(sent: int, stamps_ns, recv_ns, *, tail_fraction: float = 0.1) -> dict:
    """
    Count losses and duplicates of one stream and summarise its latency.

    Messages are identified by their stamp (the publisher makes every stamp unique).

    :param sent: number of messages the publisher sent.
    :param stamps_ns: (M,) int stamps of the received messages, in arrival order, ns.
    :param recv_ns: (M,) int arrival wall times, ns (same clock as the stamps).
    :param tail_fraction: share of the stream, at its end, whose median latency is the lag.
    :return: dict with received, unique, lost, duplicates, out_of_order, loss_fraction and
        latency_{p50,p99,max}_ms, tail_lag_ms (NaN when nothing arrived).
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    recv = np.asarray(recv_ns, dtype=np.int64)
    if stamps.shape != recv.shape:
        raise ValueError('stamps_ns and recv_ns must have the same length')
    received = int(stamps.size)
    unique = int(np.unique(stamps).size)
    lost = max(int(sent) - unique, 0)
    out = {'sent': int(sent), 'received': received, 'unique': unique, 'lost': lost,
           'duplicates': received - unique,
           'out_of_order': int(np.count_nonzero(np.diff(stamps) < 0)) if received > 1 else 0,
           'loss_fraction': lost / sent if sent > 0 else 0.0}
    nan = float('nan')
    if received == 0:
        out.update(latency_p50_ms=nan, latency_p99_ms=nan, latency_max_ms=nan,
                   tail_lag_ms=nan)
        return out
    lat_ms = (recv - stamps) / 1e6
    tail = lat_ms[-max(1, int(round(received * tail_fraction))):]
    out.update(latency_p50_ms=float(np.median(lat_ms)),
               latency_p99_ms=float(np.percentile(lat_ms, 99)),
               latency_max_ms=float(lat_ms.max()), tail_lag_ms=float(np.median(tail)))
    return out


def proc_sample(pid: int) -> tuple[float, int]:
    """
    Read the CPU time and resident memory of a process (Linux ``/proc``).

    :param pid: process id.
    :return: (utime + stime of all its threads, s; resident set size, bytes).
    """
    with open(f'/proc/{pid}/stat', 'rb') as fh:
        stat = fh.read().decode()
    fields = stat[stat.rindex(')') + 2:].split()
    ticks = os.sysconf('SC_CLK_TCK')
    cpu = (int(fields[11]) + int(fields[12])) / ticks
    with open(f'/proc/{pid}/statm', 'rb') as fh:
        rss_pages = int(fh.read().split()[1])
    return cpu, rss_pages * os.sysconf('SC_PAGE_SIZE')


def rss_profile(t_s, rss_bytes, *, t_start: float, t_end: float, rate_hz: float,
                skip_fraction: float = 0.1) -> dict:
    """
    Summarise resident memory over a stream: start, middle, end and the growth per message.

    :param t_s: (K,) sample wall times, s.
    :param rss_bytes: (K,) resident set sizes, bytes.
    :param t_start: wall time of the first message, s.
    :param t_end: wall time of the last message, s.
    :param rate_hz: message rate, Hz (converts time into messages handled).
    :param skip_fraction: share of the stream at its start left out of the slope (warm-up).
    :return: dict with rss_{start,middle,end}_mb and slope_kb_per_100k (least squares over
        the stream after the skipped part; NaN with fewer than 3 samples).
    """
    t = np.asarray(t_s, dtype=float)
    rss = np.asarray(rss_bytes, dtype=float)
    inside = (t >= t_start) & (t <= t_end)
    t_in, rss_in = t[inside], rss[inside]
    nan = float('nan')
    if t_in.size == 0:
        return {'rss_start_mb': nan, 'rss_middle_mb': nan, 'rss_end_mb': nan,
                'slope_kb_per_100k': nan, 'rss_samples': 0}

    def at(when: float) -> float:
        return float(rss_in[np.argmin(np.abs(t_in - when))]) / 2 ** 20

    fit = t_in >= t_start + skip_fraction * (t_end - t_start)
    slope = nan
    if np.count_nonzero(fit) >= 3:
        msgs = (t_in[fit] - t_start) * rate_hz
        if np.ptp(msgs) > 0:
            slope = float(np.polyfit(msgs, rss_in[fit], 1)[0]) * 1e5 / 1024.0
    return {'rss_start_mb': at(t_start), 'rss_middle_mb': at(0.5 * (t_start + t_end)),
            'rss_end_mb': at(t_end), 'slope_kb_per_100k': slope,
            'rss_samples': int(t_in.size)}


def _interp(t_s, values, when: float) -> float:
    return float(np.interp(when, np.asarray(t_s, dtype=float), np.asarray(values, dtype=float)))


def _write_json(path: Path, data: dict) -> None:
    write_json(path, data, indent=1, nan_as_null=False, parents=True)


# ---------------------------------------------------------------------------------------------
# The publisher and receiver processes


def run_publisher(*, rate_hz: float, samples: int, out: Path, namespace: str = '',
                  seed: int = 0, startup_timeout: float = 60.0, linger: float = 120.0) -> int:
    """
    Publish a paced Imu stream on ``imu/data_raw`` (the publisher process of a case).

    Warm-up messages go out at 100 Hz until the receiver answers on ``bench/ready``, and for
    0.3 s more; then ``samples`` messages at ``rate_hz`` on an absolute schedule (a late
    message is sent at once, so the mean rate holds); then a JSON summary is written to ``out``
    and the ``bench/done`` marker published.  The process stays up (the reliable writer must
    outlive the delivery) until it is interrupted or ``linger`` seconds pass.

    :param rate_hz: target rate, Hz.
    :param samples: number of measured messages.
    :param out: JSON file: sent, t_first_ns, t_last_ns, rate_hz achieved, late counts.
    :param namespace: ROS namespace of the case.
    :param seed: seed of the signal noise.
    :param startup_timeout: give up (exit code 1) when nobody answers within this, s.
    :param linger: seconds to stay up after the stream.
    :return: exit code.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu
    from std_msgs.msg import Header

    rclpy.init()
    node = rclpy.create_node('bench_publisher', namespace=namespace or None)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    ready = []
    node.create_subscription(Header, 'bench/ready', ready.append, latched_qos())
    pub = node.create_publisher(Imu, graph.IMU_RAW.name, QoSProfile(
        reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000))
    done_pub = node.create_publisher(Header, 'bench/done', latched_qos())
    msg = Imu()
    msg.orientation_covariance[0] = -1.0
    for cov, var in ((msg.linear_acceleration_covariance, ACCEL_NOISE ** 2),
                     (msg.angular_velocity_covariance, GYRO_NOISE ** 2)):
        cov[0] = cov[4] = cov[8] = var
    stamp, acc, gyr = msg.header.stamp, msg.linear_acceleration, msg.angular_velocity
    rc = 0
    try:
        msg.header.frame_id = WARMUP_FRAME
        acc.z = G
        give_up = time.monotonic() + startup_timeout
        ready_at = None
        last_ns = 0
        while ready_at is None or time.monotonic() < ready_at + 0.3:
            if time.monotonic() > give_up:
                print('bench publisher: no answer from the receiver', file=sys.stderr)
                return 1
            last_ns = max(time.time_ns(), last_ns + 1)
            stamp.sec, stamp.nanosec = divmod(last_ns, 1_000_000_000)
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.01)
            if ready and ready_at is None:
                ready_at = time.monotonic()

        msg.header.frame_id = FRAME
        rng = np.random.default_rng(seed)
        period = 1.0 / rate_hz
        late = 0
        late_max = 0.0
        block = 4096
        t0 = time.monotonic() + 0.001
        first_ns = None
        for start in range(0, samples, block):
            f, w = imu_signal(start, min(block, samples - start), rate_hz, rng)
            for k, (fk, wk) in enumerate(zip(f.tolist(), w.tolist())):
                due = t0 + (start + k) * period
                wait = due - time.monotonic()
                if wait > 0.0:
                    time.sleep(wait)
                elif -wait > period:
                    late += 1
                    late_max = max(late_max, -wait)
                acc.x, acc.y, acc.z = fk
                gyr.x, gyr.y, gyr.z = wk
                last_ns = max(time.time_ns(), last_ns + 1)
                stamp.sec, stamp.nanosec = divmod(last_ns, 1_000_000_000)
                pub.publish(msg)
                if first_ns is None:
                    first_ns = last_ns
        span = (last_ns - first_ns) / 1e9 if samples > 1 else 0.0
        _write_json(out, {'sent': samples, 'rate_target_hz': rate_hz,
                          'rate_hz': (samples - 1) / span if span > 0 else float('nan'),
                          't_first_ns': first_ns, 't_last_ns': last_ns,
                          'late_by_a_period': late, 'late_max_ms': late_max * 1e3})
        marker = Header()
        convert.set_stamp(marker.stamp, last_ns)
        marker.frame_id = graph.finished_frame_id(samples)
        done_pub.publish(marker)
        end = time.monotonic() + linger
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return rc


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


# ---------------------------------------------------------------------------------------------
# The driver


@dataclasses.dataclass
class CaseResult:
    """
    Everything measured in one case (one node at one rate).

    Latencies in ms from the publish to the arrival at the receiver; ``cpu_us_per_msg`` is the
    node process's CPU time over the stream (first send to last arrival) per message it handled;
    ``cpu_util`` the same CPU time over that wall time (1.0 = one core); ``other_received``
    the messages that came on :data:`OTHER_OUTPUTS` (with ``listen_all``).
    """

    node: str
    rate_hz: float
    samples: int
    repeat: int = 0
    sent: int = 0
    received: int = 0
    unique: int = 0
    lost: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    loss_fraction: float = float('nan')
    latency_p50_ms: float = float('nan')
    latency_p99_ms: float = float('nan')
    latency_max_ms: float = float('nan')
    tail_lag_ms: float = float('nan')
    pub_rate_hz: float = float('nan')
    pub_late: int = 0
    cpu_s: float = float('nan')
    cpu_us_per_msg: float = float('nan')
    cpu_util: float = float('nan')
    rss_start_mb: float = float('nan')
    rss_middle_mb: float = float('nan')
    rss_end_mb: float = float('nan')
    slope_kb_per_100k: float = float('nan')
    pub_cpu_util: float = float('nan')
    rx_cpu_util: float = float('nan')
    other_received: int = 0
    loadavg: str = ''
    sustained: bool = False
    error: str | None = None
    trace: dict | None = None


def node_name(method: str, input_mode: str = INPUT_MODES[0]) -> str:
    """
    Return the name of an estimator case: the method, with ``:<input mode>`` unless the default.

    :param method: estimator method, or ``'<method>+<variant>'``.
    :param input_mode: the node's ``node.input_mode``.
    :return: e.g. ``'improved'`` or ``'improved:low_cpu'``.
    """
    return method if input_mode == INPUT_MODES[0] else f'{method}:{input_mode}'


def node_argv(node: str, *, namespace: str, depth: int = NODE_DEPTH,
              variants: dict[str, list[str]] | None = None,
              period: float | None = None) -> list[str]:
    """
    Return the command of the node under test.

    :param node: ``'relay'``, ``'relay_batched'``, an estimator method (``'weighted'`` ...), or
        ``'<method>+<variant>'``: the method run by the command of that variant; either
        followed by ``':<input mode>'`` for another ``node.input_mode`` (:func:`node_name`).
    :param namespace: ROS namespace of the case.
    :param depth: subscription depth (``node.depth``), messages.
    :param variants: {variant name: argv prefix} of candidate builds of the estimator (for
        before/after comparisons in one run); the ROS arguments are appended.
    :param period: ``node.period`` of a low_cpu case, s (None: the shipped default).
    :return: argv.
    """
    qos = ['-p', 'node.reliability:=reliable', '-p', f'node.depth:={int(depth)}',
           '-r', f'__ns:={namespace}']
    if node in RELAYS:
        return ([sys.executable, '-m', 'auv_attitude.bench.imu_relay', '--ros-args'] + qos
                + RELAYS[node])
    node, _, mode = node.partition(':')
    if mode and mode not in INPUT_MODES:
        raise ValueError(f'unknown input mode {mode!r}: {", ".join(INPUT_MODES)}')
    if mode and mode != INPUT_MODES[0]:
        qos += ['-p', f'node.input_mode:={mode}']
        if period is not None:
            qos += ['-p', f'node.period:={float(period)!r}']
    method, _, variant = node.partition('+')
    if method not in METHODS:
        raise ValueError(f'unknown node {node!r}: {", ".join(RELAYS)} or one of '
                         f'{", ".join(METHODS)}')
    if variant:
        if variant not in (variants or {}):
            raise ValueError(f'unknown variant {variant!r} of node {node!r}')
        prefix = list(variants[variant])
    else:
        prefix = node_command('attitude_estimator')
    return prefix + [
        '--ros-args', '--params-file', str(config_file('attitude_estimator.yaml')),
        '-p', f'method:={method}'] + qos


def _self_command(role: str, *args: str) -> list[str]:
    return [sys.executable, '-m', 'auv_attitude.bench.bench_nodes', role, *args]


def _loadavg() -> str:
    try:
        return ' '.join(Path('/proc/loadavg').read_text().split()[:3])
    except OSError:
        return ''


def run_case(node: str, rate_hz: float, samples: int, *, log_dir: Path,
             max_lag_ms: float = 50.0, seed: int = 0, timeout: float | None = None,
             keep_samples: bool = False, listen_all: bool = False,
             variants: dict[str, list[str]] | None = None,
             period: float | None = None) -> CaseResult:
    """
    Run one case: publisher -> node -> receiver, with the node's CPU and memory sampled.

    :param node: ``'relay'``, an estimator method or ``'<method>+<variant>'``.
    :param rate_hz: publish rate, Hz.
    :param samples: measured messages.
    :param log_dir: folder for the process logs and the intermediate files of this case.
    :param max_lag_ms: tail latency above which the node did not keep up, ms.
    :param seed: seed of the signal noise.
    :param timeout: wall-time limit of the case, s (default: 60 s + 3 x the stream).
    :param keep_samples: also attach the CPU/RSS samples (``result.trace``, at most 2000).
    :param listen_all: the receiver also subscribes to :data:`OTHER_OUTPUTS`.
    :param variants: see :func:`node_argv`.
    :param period: see :func:`node_argv`.
    :return: the result; ``error`` set when a process failed or the case timed out.
    """
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    result = CaseResult(node=node, rate_hz=float(rate_hz), samples=int(samples))
    tag = node.replace('+', '_').replace(':', '_')
    namespace = f'/bench_{os.getpid()}_{tag}_{int(rate_hz)}_{int(time.time() * 1e3) % 10 ** 7}'
    pub_out, rx_out = log_dir / 'publisher.json', log_dir / 'receiver.npz'
    for stale in (pub_out, rx_out):
        stale.unlink(missing_ok=True)
    if timeout is None:
        timeout = 60.0 + 3.0 * samples / rate_hz
    trace_t, trace_cpu, trace_rss, others = [], [], [], []
    load_before = _loadavg()
    with ProcessGroup(log_dir) as group:
        proc = group.start('node', node_argv(node, namespace=namespace, variants=variants,
                                             period=period))
        group.start('receiver', _self_command(
            'receiver', '--expect', str(samples), '--out', str(rx_out), '--namespace', namespace,
            *(['--listen-all'] if listen_all else [])))
        group.start('publisher', _self_command(
            'publisher', '--rate', repr(float(rate_hz)), '--samples', str(samples),
            '--out', str(pub_out), '--namespace', namespace, '--seed', str(seed)))
        deadline = time.monotonic() + timeout
        receiver = group.procs['receiver']
        while receiver.poll() is None:
            try:
                cpu, rss = proc_sample(proc.pid)
            except (OSError, ValueError, IndexError):
                break
            trace_t.append(time.time())
            trace_cpu.append(cpu)
            trace_rss.append(rss)
            others.append(_cpu_of(group.procs['publisher'].pid, receiver.pid))
            failed = group.failed()
            if failed:
                result.error = ', '.join(f'{n} exited with {rc}' for n, rc in failed)
                break
            if proc.poll() is not None:
                result.error = f'node exited with {proc.returncode}'
                break
            if time.monotonic() > deadline:
                result.error = f'timed out after {timeout:.0f} s'
                break
            time.sleep(SAMPLE_PERIOD)
        if result.error is None and receiver.returncode not in (0, None):
            result.error = f'receiver exited with {receiver.returncode}'
    result.loadavg = f'{load_before} -> {_loadavg()}'
    if result.error is None and not (pub_out.is_file() and rx_out.is_file()):
        result.error = 'the publisher or the receiver wrote no result'
    if result.error is not None:
        tails = '\n'.join(f'--- {n}.log\n{group.log_tail(n)}' for n in group.procs)
        result.error += '\n' + tails
        return result
    pub = json.loads(pub_out.read_text())
    with np.load(rx_out) as rx:
        stamps, recv = rx['stamps'], rx['recv']
        result.other_received = int(rx['other_counts'].sum())
    stats = stream_stats(pub['sent'], stamps, recv)
    for key, value in stats.items():
        if hasattr(result, key):
            setattr(result, key, value)
    result.pub_rate_hz = float(pub['rate_hz'])
    result.pub_late = int(pub['late_by_a_period'])
    t_first = pub['t_first_ns'] / 1e9
    t_last = max(pub['t_last_ns'], int(recv.max()) if recv.size else 0) / 1e9
    if len(trace_t) >= 2 and trace_t[0] <= t_first and trace_t[-1] >= t_last:
        cpu_s = _interp(trace_t, trace_cpu, t_last) - _interp(trace_t, trace_cpu, t_first)
        result.cpu_s = cpu_s
        handled = max(result.unique, 1)
        result.cpu_us_per_msg = cpu_s / handled * 1e6
        result.cpu_util = cpu_s / max(t_last - t_first, 1e-9)
        for i, key in enumerate(('pub_cpu_util', 'rx_cpu_util')):
            series = [o[i] for o in others]
            if all(math.isfinite(v) for v in series):
                setattr(result, key, (_interp(trace_t, series, t_last)
                                      - _interp(trace_t, series, t_first))
                        / max(t_last - t_first, 1e-9))
    mem = rss_profile(trace_t, trace_rss, t_start=t_first, t_end=pub['t_last_ns'] / 1e9,
                      rate_hz=rate_hz)
    for key in ('rss_start_mb', 'rss_middle_mb', 'rss_end_mb', 'slope_kb_per_100k'):
        setattr(result, key, mem[key])
    result.sustained = bool(result.lost == 0 and result.duplicates == 0
                            and result.unique == result.sent
                            and result.pub_rate_hz >= 0.95 * rate_hz
                            and result.tail_lag_ms <= max_lag_ms)
    if keep_samples:
        keep = np.unique(np.linspace(0, len(trace_t) - 1, min(len(trace_t), 2000)).astype(int))
        result.trace = {'t_s': [trace_t[i] - t_first for i in keep],
                        'cpu_s': [trace_cpu[i] for i in keep],
                        'rss_mb': [trace_rss[i] / 2 ** 20 for i in keep]}
    return result


def _cpu_of(*pids: int) -> tuple[float, ...]:
    out = []
    for pid in pids:
        try:
            out.append(proc_sample(pid)[0])
        except (OSError, ValueError, IndexError):
            out.append(float('nan'))
    return tuple(out)


def run_sweep(rates, seconds: float, methods, *, log_dir: Path, max_lag_ms: float = 50.0,
              repeats: int = 1, progress=None, batched_relay: bool = False,
              listen_all: bool = False,
              variants: dict[str, list[str]] | None = None,
              input_modes=(INPUT_MODES[0],), period: float | None = None) -> list[CaseResult]:
    """
    Run the relay and each estimator method at every rate, alternately (one run, side by side).

    The order within a rate alternates (relay first, then last) so a slow drift of the
    machine's load does not favour one node.

    :param rates: publish rates, Hz.
    :param seconds: length of each stream, s.
    :param methods: estimator methods, e.g. ``['weighted']``; each is also run by every
        variant (``'weighted+<variant>'``).
    :param log_dir: folder for the logs (one sub-folder per case).
    :param max_lag_ms: see :func:`run_case`.
    :param repeats: cases per node and rate.
    :param progress: optional callable taking one line of text.
    :param batched_relay: also run ``relay_batched``.
    :param listen_all: see :func:`run_case`.
    :param variants: see :func:`node_argv`.
    :param input_modes: the ``node.input_mode`` values each method (and variant) runs in.
    :param period: see :func:`node_argv`.
    :return: one result per case, in the order run.
    """
    results = []
    nodes = [RELAY] + ([RELAY_BATCHED] if batched_relay else [])
    for m in methods:
        nodes += [node_name(name, mode) for name in [m] + [f'{m}+{v}' for v in (variants or {})]
                  for mode in input_modes]
    for i, rate in enumerate(rates):
        for rep in range(repeats):
            order = nodes if (i + rep) % 2 == 0 else nodes[::-1]
            for node in order:
                samples = max(2, int(round(rate * seconds)))
                res = run_case(node, rate, samples, max_lag_ms=max_lag_ms, variants=variants,
                               listen_all=listen_all, period=period,
                               log_dir=Path(log_dir) / f'{node}_{int(rate)}Hz_{rep}')
                res.repeat = rep
                results.append(res)
                if progress is not None:
                    progress(_case_line(res))
    return results


def _case_line(r: CaseResult) -> str:
    if r.error:
        return f'{r.node:>16} {r.rate_hz:7.0f} Hz  ERROR {r.error.splitlines()[0]}'
    return (f'{r.node:>16} {r.rate_hz:7.0f} Hz  sent {r.sent:7d} lost {r.lost:6d} '
            f'dup {r.duplicates:4d}  p50 {r.latency_p50_ms:7.2f} ms  p99 '
            f'{r.latency_p99_ms:8.2f} ms  lag {r.tail_lag_ms:8.2f} ms  '
            f'cpu {r.cpu_us_per_msg:6.1f} us/msg  {"ok" if r.sustained else "NOT sustained"}')


def _best_rate(cases: list[CaseResult], node: str) -> float:
    # With repeats, a rate counts when most of its repeats sustained it: one lucky repeat
    # is not a rate the node sustains, one unlucky one (a neighbour's burst) does not undo it.
    votes = {}
    for c in cases:
        if c.node == node:
            votes.setdefault(c.rate_hz, []).append(c.sustained)
    ok = [rate for rate, v in votes.items() if 2 * sum(v) > len(v)]
    return max(ok) if ok else 0.0


def summarize(cases: list[CaseResult]) -> dict:
    """
    Reduce a sweep to the figures of the issue: highest sustained rate, ratios, added latency.

    :param cases: results of :func:`run_sweep`.
    :return: dict with, per node, the highest sustained rate (Hz; with repeats, a rate that
        most of its repeats sustained); per other node the ratio of its rate to the plain
        relay's (and to ``relay_batched``'s when it ran), and per rate the added median and
        p99 latency (ms) and the CPU-per-message ratio (the median over repeats of the paired
        differences and ratios).
    """
    nodes = list(dict.fromkeys(c.node for c in cases))
    best = {n: _best_rate(cases, n) for n in nodes}
    out = {'highest_sustained_hz': best, 'methods': {}}
    relay = {(c.rate_hz, c.repeat): c for c in cases if c.node == RELAY and not c.error}
    for node in nodes:
        if node == RELAY:
            continue
        pairs = {}
        for c in cases:
            r = relay.get((c.rate_hz, c.repeat))
            if c.node == node and not c.error and r is not None:
                pairs.setdefault(c.rate_hz, []).append((c, r))
        per_rate = {}
        for rate, group in sorted(pairs.items()):
            def med(fn):
                return float(np.median([fn(c, r) for c, r in group]))
            per_rate[f'{rate:g}'] = {
                'repeats': len(group),
                'both_sustained': sum(bool(c.sustained and r.sustained) for c, r in group),
                'added_p50_ms': med(lambda c, r: c.latency_p50_ms - r.latency_p50_ms),
                'added_p99_ms': med(lambda c, r: c.latency_p99_ms - r.latency_p99_ms),
                'cpu_ratio': med(lambda c, r: c.cpu_us_per_msg / r.cpu_us_per_msg),
                'added_cpu_us_per_msg': med(lambda c, r: c.cpu_us_per_msg - r.cpu_us_per_msg)}
        out['methods'][node] = {
            'rate_ratio': (best[node] / best[RELAY]) if best.get(RELAY) else float('nan'),
            'per_rate': per_rate}
        if best.get(RELAY_BATCHED) and node != RELAY_BATCHED:
            out['methods'][node]['rate_ratio_batched_relay'] = best[node] / best[RELAY_BATCHED]
    return out


def format_table(cases: list[CaseResult], summary: dict | None = None) -> str:
    """
    Return the sweep as a text table, then the summary lines.

    :param cases: results of :func:`run_sweep`.
    :param summary: the output of :func:`summarize` (computed when None).
    :return: the text.
    """
    summary = summary or summarize(cases)
    head = (f'{"node":>16} {"rate":>6} {"rep":>3} {"pub Hz":>7} {"sent":>7} {"lost":>6} '
            f'{"dup":>4} {"p50 ms":>7} {"p99 ms":>8} {"lag ms":>8} {"cpu us":>7} {"cpu":>5} '
            f'{"rss MB":>7}  verdict')
    lines = [head, '-' * len(head)]
    for c in cases:
        if c.error:
            lines.append(f'{c.node:>16} {c.rate_hz:6.0f}  ERROR {c.error.splitlines()[0]}')
            continue
        lines.append(
            f'{c.node:>16} {c.rate_hz:6.0f} {c.repeat:3d} {c.pub_rate_hz:7.0f} {c.sent:7d} '
            f'{c.lost:6d} '
            f'{c.duplicates:4d} {c.latency_p50_ms:7.2f} {c.latency_p99_ms:8.2f} '
            f'{c.tail_lag_ms:8.2f} {c.cpu_us_per_msg:7.1f} {c.cpu_util:5.2f} '
            f'{c.rss_end_mb:7.1f}  {"sustained" if c.sustained else "NOT sustained"}')
    best = summary['highest_sustained_hz']
    lines.append('')
    lines.append('highest sustained rate: ' + ', '.join(f'{n} {r:g} Hz' for n, r in best.items()))
    for node, m in summary['methods'].items():
        lines.append(f'{node} / relay: rate ratio {m["rate_ratio"]:.2f}' + (
            f'; / relay_batched: {m["rate_ratio_batched_relay"]:.2f}'
            if 'rate_ratio_batched_relay' in m else ''))
        for rate, v in m['per_rate'].items():
            lines.append(f'  {rate:>6} Hz: added latency p50 {v["added_p50_ms"]:+.3f} ms, '
                         f'p99 {v["added_p99_ms"]:+.3f} ms; CPU per message x'
                         f'{v["cpu_ratio"]:.2f} ({v["added_cpu_us_per_msg"]:+.1f} us); both '
                         f'sustained in {v["both_sustained"]} of {v["repeats"]}')
    return '\n'.join(lines)


def format_long(long: list[CaseResult]) -> str:
    """
    Return the long-stream results as text.

    :param long: results of the long cases.
    :return: the text.
    """
    lines = [f'{"node":>16} {"rate":>6} {"sent":>8} {"lost":>6} {"p50 ms":>7} {"p99 ms":>8} '
             f'{"cpu us":>7} {"RSS start":>9} {"middle":>7} {"end":>7} {"kB/100k":>8}']
    for c in long:
        if c.error:
            lines.append(f'{c.node:>16} {c.rate_hz:6.0f}  ERROR {c.error.splitlines()[0]}')
            continue
        lines.append(f'{c.node:>16} {c.rate_hz:6.0f} {c.sent:8d} {c.lost:6d} '
                     f'{c.latency_p50_ms:7.2f} {c.latency_p99_ms:8.2f} {c.cpu_us_per_msg:7.1f} '
                     f'{c.rss_start_mb:9.1f} {c.rss_middle_mb:7.1f} {c.rss_end_mb:7.1f} '
                     f'{c.slope_kb_per_100k:8.1f}')
    return '\n'.join(lines)


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(',') if v.strip()]


def _names(text: str) -> list[str]:
    names = [v.strip() for v in text.split(',') if v.strip()]
    for n in names:
        if n not in METHODS:
            raise argparse.ArgumentTypeError(f'unknown method {n!r}: {", ".join(METHODS)}')
    return names


def _modes(text: str) -> list[str]:
    modes = [v.strip() for v in text.split(',') if v.strip()]
    for m in modes:
        if m not in INPUT_MODES:
            raise argparse.ArgumentTypeError(f'unknown input mode {m!r}: {", ".join(INPUT_MODES)}')
    return modes


def _bench_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='python -m auv_attitude.bench.bench_nodes',
        description='Node benchmarks against a bare relay: throughput, latency, CPU, memory. '
                    '(Internal roles: "publisher ..." and "receiver ...".)')
    p.add_argument('--rates', type=_floats, default=list(DEFAULT_RATES),
                   help='comma-separated publish rates, Hz (default 250,...,3000)')
    p.add_argument('--seconds', type=float, default=4.0, help='stream length per case, s')
    p.add_argument('--methods', type=_names, default=['weighted'],
                   help='comma-separated estimator methods (the relay always runs too)')
    p.add_argument('--input-modes', type=_modes, default=[INPUT_MODES[0]],
                   help='comma-separated node.input_mode values each method runs in '
                        f'({", ".join(INPUT_MODES)}; default {INPUT_MODES[0]}); a method in a '
                        'mode other than the default is named <method>:<mode>')
    p.add_argument('--period', type=float, default=None,
                   help='node.period of the low_cpu cases, s (default: the shipped one)')
    p.add_argument('--repeats', type=int, default=1, help='cases per node and rate')
    p.add_argument('--long', type=int, default=0, metavar='N',
                   help='also stream N samples to each node for CPU and memory (0: skip)')
    p.add_argument('--long-rate', type=float, default=None,
                   help='rate of the long stream, Hz (default: the lowest highest-sustained '
                        'rate of the sweep, at most 2000)')
    p.add_argument('--long-nodes', type=str, default=None,
                   help='comma-separated nodes of the long stream (default: relay and methods)')
    p.add_argument('--max-lag-ms', type=float, default=50.0,
                   help='tail latency above which a node did not keep up, ms')
    p.add_argument('--variant', action='append', default=[], metavar='NAME=COMMAND',
                   help='also run each method with this command instead of the shipped '
                        'attitude_estimator (a candidate build, for before/after in one run). '
                        'For another checkout use "env -C DIR PYTHONPATH=DIR python -m ...": '
                        'python -m puts the current directory first on sys.path')
    p.add_argument('--batched-relay', action='store_true',
                   help='also run relay_batched, the relay with batched taking (node.max_batch)')
    p.add_argument('--listen-all', action='store_true',
                   help='the receiver also subscribes to attitude/weights, rpy and pose, so the '
                        'estimator builds and publishes all four outputs')
    p.add_argument('--log-dir', type=Path, help='keep the process logs here (default: temp)')
    p.add_argument('--json', type=Path, help='also write every figure as JSON here')
    return p


def _role(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog=f'python -m auv_attitude.bench.bench_nodes {argv[0]}')
    p.add_argument('--out', type=Path, required=True)
    p.add_argument('--namespace', default='')
    if argv[0] == 'publisher':
        p.add_argument('--rate', type=float, required=True)
        p.add_argument('--samples', type=int, required=True)
        p.add_argument('--seed', type=int, default=0)
        a = p.parse_args(argv[1:])
        return run_publisher(rate_hz=a.rate, samples=a.samples, out=a.out,
                             namespace=a.namespace, seed=a.seed)
    p.add_argument('--expect', type=int, required=True)
    p.add_argument('--listen-all', action='store_true')
    a = p.parse_args(argv[1:])
    return run_receiver(out=a.out, expect=a.expect, namespace=a.namespace,
                        listen_all=a.listen_all)


def _machine() -> dict:
    root = Path(__file__).resolve().parents[2]
    info = {'cpus': os.cpu_count(), 'loadavg': _loadavg(), 'python': sys.version.split()[0],
            'rmw': os.environ.get('RMW_IMPLEMENTATION', 'default (rmw_fastrtps_cpp)')}
    try:
        info['git'] = subprocess.run(['git', '-C', str(root), 'describe', '--always', '--dirty'],
                                     capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return info


def _variants(specs: list[str]) -> dict[str, list[str]]:
    out = {}
    for spec in specs:
        name, sep, command = spec.partition('=')
        if not sep or not name.isidentifier() or not command.strip():
            raise SystemExit(f'bench_nodes: --variant expects NAME=COMMAND, got {spec!r}')
        out[name] = shlex.split(command)
    return out


def main(argv: list[str] | None = None) -> int:
    """
    Run the benchmark (or, with a first argument ``publisher``/``receiver``, one role).

    :param argv: command-line arguments (default ``sys.argv[1:]``).
    :return: exit code: 0, or 1 when a case failed to run.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ('publisher', 'receiver'):
        return _role(argv)
    args = _bench_parser().parse_args(argv)
    variants = _variants(args.variant)

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory(prefix='bench_nodes_') as tmp:
        log_dir = args.log_dir or Path(tmp)
        if args.rates:
            say(f'bench_nodes: rates {", ".join(f"{r:g}" for r in args.rates)} Hz, '
                f'{args.seconds:g} s each, relay and {", ".join(args.methods)}; logs in {log_dir}')
        start = time.monotonic()
        cases = run_sweep(args.rates, args.seconds, args.methods, log_dir=log_dir / 'sweep',
                          max_lag_ms=args.max_lag_ms, repeats=args.repeats, progress=say,
                          batched_relay=args.batched_relay, listen_all=args.listen_all,
                          variants=variants, input_modes=args.input_modes, period=args.period)
        summary = summarize(cases)
        if cases:
            print(format_table(cases, summary), flush=True)
        long = []
        if args.long > 0:
            best = [r for r in summary['highest_sustained_hz'].values() if r > 0]
            rate = args.long_rate or min([2000.0] + best)
            nodes = (args.long_nodes.split(',') if args.long_nodes
                     else [RELAY] + [node_name(m, mode) for m in args.methods
                                     for mode in args.input_modes])
            for node in nodes:
                say(f'bench_nodes: long stream, {node}, {args.long} samples at {rate:g} Hz '
                    f'(~{args.long / rate / 60:.1f} min)')
                res = run_case(node, rate, args.long, max_lag_ms=args.max_lag_ms,
                               log_dir=log_dir / f'long_{node}', keep_samples=True,
                               listen_all=args.listen_all, variants=variants,
                               period=args.period)
                long.append(res)
                say(_case_line(res))
            print('\nlong stream (CPU per message, resident memory)\n' + format_long(long),
                  flush=True)
        if args.json is not None:
            _write_json(args.json, {
                'machine': _machine(), 'wall_s': time.monotonic() - start,
                'config': {'rates': args.rates, 'seconds': args.seconds,
                           'methods': args.methods, 'repeats': args.repeats,
                           'max_lag_ms': args.max_lag_ms, 'node_depth': NODE_DEPTH,
                           'long': args.long, 'variants': variants,
                           'input_modes': args.input_modes, 'period': args.period,
                           'batched_relay': args.batched_relay,
                           'listen_all': args.listen_all},
                'cases': [dataclasses.asdict(c) for c in cases], 'summary': summary,
                'long': [dataclasses.asdict(c) for c in long]})
            say(f'bench_nodes: wrote {args.json}')
    failed = [c for c in cases + long if c.error]
    for c in failed:
        say(f'bench_nodes: {c.node} at {c.rate_hz:g} Hz failed: {c.error}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
