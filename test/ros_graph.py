# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""A node under test and a probe node on a private rclpy context; a simulated IMU stream."""

import contextlib
import dataclasses
from pathlib import Path

from auv_attitude.core import frames
from auv_attitude.core.params import load_parameter_file
from auv_attitude.core.simulation.dataset import LaunchConfig, make_launch_data
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def simulated_stream(duration: float = 3.0, seed: int = 11):
    """Return the first seconds of one simulated launch: stamps (ns), f and omega in FLU."""
    flat = load_parameter_file(CONFIG / 'launch_sim.yaml', 'launch_sim')
    config = LaunchConfig.from_flat(flat)
    config = dataclasses.replace(config, scenario=dataclasses.replace(config.scenario,
                                                                      duration=duration))
    data = make_launch_data(config, rate_hz=100.0, runs=1, seed=seed)
    t_ns = np.round(data.t * 1e9).astype(np.int64)
    return t_ns, frames.frd_to_flu(data.f_meas[0]), frames.frd_to_flu(data.omega_meas[0])


@contextlib.contextmanager
def private_graph(make_node):
    """
    Yield (node, probe, executor): ``make_node(context)``, a node 'probe', both in the executor.

    Whatever happens in the block, the executor is shut down, both nodes are destroyed and the
    context is shut down.

    :param make_node: builds the node under test on the given context.
    """
    context = rclpy.context.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    node = probe = None
    try:
        node = make_node(context)
        probe = rclpy.create_node('probe', context=context)
        executor.add_node(node)
        executor.add_node(probe)
        yield node, probe, executor
    finally:
        executor.shutdown()
        for n in (node, probe):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown(context=context)
