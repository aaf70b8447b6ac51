# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0
"""
The CPU of one periodic wake-up: an rclpy timer on the executor against a sleeping thread.

Why the estimator's ``low_cpu`` input mode (:mod:`auv_attitude.ros.periodic`) wakes in a
thread of its own rather than on an rclpy timer: both wake every ``--period`` for
``--seconds`` and do nothing else; the figure is the process's CPU time per wake-up.  The
timer runs on a SingleThreadedExecutor with a node whose wait set holds what the estimator's
holds (rclpy's parameter services, a 1 s timer, an Imu subscription); the thread calls
``time.sleep`` as the input thread does.  Usage::

    python -m auv_attitude.bench.wakeups --period 0.002 --seconds 5
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time


def timer_wakeups(period: float, seconds: float) -> tuple[int, float]:
    """
    Wake on an rclpy timer of a node whose wait set is the estimator's.

    The node has rclpy's parameter services, a 1 s timer (the estimator's diagnostics) and an
    Imu subscription in a namespace of its own, where no message comes.

    :param period: timer period, s.
    :param seconds: how long, s.
    :return: (wake-ups, process CPU seconds).
    """
    from auv_attitude.ros import graph
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Imu

    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('wakeups', namespace=f'/wakeups_{os.getpid()}',
                                 context=context)
        node.create_subscription(Imu, graph.ESTIMATOR_INPUT.name, lambda _: None, 5)
        node.create_timer(1.0, lambda: None)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        ticks = [0]

        def tick():
            ticks[0] += 1
        node.create_timer(period, tick)
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        start, cpu0, ticks[0] = time.monotonic(), time.process_time(), 0
        while time.monotonic() - start < seconds:
            executor.spin_once(timeout_sec=0.1)
        cpu = time.process_time() - cpu0
        executor.shutdown()
        node.destroy_node()
        return ticks[0], cpu
    finally:
        rclpy.try_shutdown(context=context)


def thread_wakeups(period: float, seconds: float) -> tuple[int, float]:
    """
    Wake in a thread that sleeps to an absolute schedule, as the low_cpu input thread does.

    :param period: period, s.
    :param seconds: how long, s.
    :return: (wake-ups, process CPU seconds).
    """
    count = [0]

    def run():
        due = start = time.monotonic()
        while due - start < seconds:
            due += period
            delay = due - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            count[0] += 1
    cpu0 = time.process_time()
    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    return count[0], time.process_time() - cpu0


def main(argv: list[str] | None = None) -> int:
    """Measure both and print the CPU per wake-up and the share of a core."""
    p = argparse.ArgumentParser(prog='python -m auv_attitude.bench.wakeups',
                                description=__doc__.strip().splitlines()[0])
    p.add_argument('--period', type=float, default=0.002, help='wake-up period, s')
    p.add_argument('--seconds', type=float, default=5.0, help='measured time per kind, s')
    args = p.parse_args(argv)
    for name, fn in (('rclpy timer', timer_wakeups), ('sleeping thread', thread_wakeups)):
        ticks, cpu = fn(args.period, args.seconds)
        print(f'{name:>16}: {ticks} wake-ups in {args.seconds:g} s, '
              f'{cpu / max(ticks, 1) * 1e6:.1f} us of CPU each, {cpu / args.seconds:.3f} core',
              flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
