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

"""A node under test and a probe node on a fresh private rclpy context, torn down after."""

import contextlib

import rclpy
from rclpy.executors import SingleThreadedExecutor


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
