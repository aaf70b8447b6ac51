# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Watch the graph from outside the nodes: which node has which endpoint, what they report.

:class:`GraphProbe` is one rclpy node of its own, on a private context that installs no signal
handler (Ctrl-C stays the caller's ``KeyboardInterrupt``).  The pipeline uses it to decide that
the graph is up from the graph itself (every expected publisher and subscription present, by
node), never from a node's log text, and to see each estimator's final diagnostics go out
before the recorder is stopped.
"""

from __future__ import annotations

import dataclasses
import time

from auv_attitude.ros import graph
from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions


@dataclasses.dataclass(frozen=True)
class Endpoint:
    """A publisher or subscription that one node must have on one topic."""

    node: str   #: fully qualified node name, e.g. ``'/weighted/attitude_estimator'``
    topic: str  #: fully qualified topic name
    kind: str   #: ``'publisher'`` or ``'subscription'``

    def __str__(self) -> str:
        """Return e.g. ``'subscription of /bag_recorder on /clock'``."""
        return f'{self.kind} of {self.node} on {self.topic}'


class GraphProbe:
    """A private rclpy node that reads the graph and collects ``/diagnostics``."""

    def __init__(self, name: str = 'auv_attitude_probe'):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        #: Fully qualified node name -> monotonic time its latest DiagnosticStatus arrived
        #: (statuses named by :func:`auv_attitude.ros.graph.status_name`).
        self.status_seen: dict[str, float] = {}
        self.node.create_subscription(DiagnosticArray, graph.DIAGNOSTICS.name,
                                      self._on_diagnostics, 100)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        now = time.monotonic()
        for status in msg.status:
            self.status_seen[graph.status_node(status.name)] = now

    def has(self, endpoint: Endpoint) -> bool:
        """Return whether the graph shows ``endpoint`` now."""
        infos = (self.node.get_publishers_info_by_topic(endpoint.topic)
                 if endpoint.kind == 'publisher'
                 else self.node.get_subscriptions_info_by_topic(endpoint.topic))
        return any(_full_name(i.node_namespace, i.node_name) == endpoint.node for i in infos)

    def missing(self, endpoints) -> list[Endpoint]:
        """Return the endpoints the graph does not show yet, in the given order."""
        return [e for e in endpoints if not self.has(e)]

    def spin(self, seconds: float) -> None:
        """Handle what arrived (the diagnostics) for about ``seconds``."""
        self.executor.spin_once(timeout_sec=seconds)

    def close(self) -> None:
        """Shut the executor down, destroy the node and the context."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def __enter__(self) -> 'GraphProbe':
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _full_name(namespace: str, name: str) -> str:
    return f'{namespace.rstrip("/")}/{name}'
