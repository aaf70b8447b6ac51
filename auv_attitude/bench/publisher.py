# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The node benchmark's paced publisher: the process that sends the Imu stream of a case.

``python -m auv_attitude.bench.bench_nodes publisher`` runs :func:`run_publisher`: warm-up
messages (``frame_id`` :data:`WARMUP_FRAME`) until the receiver answers on ``bench/ready``,
then the measured stream on ``imu/data_raw`` (RELIABLE, KEEP_LAST 1000) on an absolute
schedule, gravity plus 1 mg of noise and small body rates plus 0.25 deg/s of noise
(:func:`imu_signal`), so the estimator does real work.  ``header.stamp`` is the wall time
(``time.time_ns``) just before the publish: the measurement time for the estimator and the
send time the receiver subtracts to get the latency.  The stream ends with the marker on
``bench/done``; the publisher's own figures (sent, pace, late messages) go to a JSON file.
"""

from __future__ import annotations

import math
from pathlib import Path
import sys
import time

from auv_attitude.bench.report import write_json
from auv_attitude.core.estimation.estimators import STANDARD_GRAVITY as G
from auv_attitude.ros import convert, graph
from auv_attitude.ros.qos import latched_qos
import numpy as np

#: ``frame_id`` of the measured stream.
FRAME = 'imu_link'
#: ``frame_id`` of the warm-up messages (the receiver answers the first, counts the rest).
WARMUP_FRAME = 'bench_warmup'
#: Accelerometer and gyro white noise of the synthetic stream (Table 1: 1 mg, 0.25 deg/s).
ACCEL_NOISE = 1e-3 * G
GYRO_NOISE = math.radians(0.25)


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
        write_json(out, {'sent': samples, 'rate_target_hz': rate_hz,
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
