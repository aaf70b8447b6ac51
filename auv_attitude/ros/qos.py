# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The QoS profiles of the graph, chosen once and written down here.

* IMU input (:func:`input_qos`): best effort, as imu_tools, with a depth of 100 (1 s at 100 Hz of
  history for a held-up node) by default; ``node.reliability: reliable`` and a larger
  ``node.depth`` make it lossless behind a
  reliable publisher (replay, the pipeline).
* Estimator and relay outputs (:func:`output_qos`): reliable, depth ``max(100, node.depth)``.
  Reliable publishers serve reliable and best-effort subscribers alike (a best-effort
  publisher cannot feed a reliable subscriber), and the depth lets a reliable subscriber that
  falls behind during a burst (a recorder) lose nothing the input kept.
* Source data (:func:`source_qos`): reliable; KEEP_ALL as fast as possible (lossless for
  subscribers that keep up: the source waits for their acknowledgements), else KEEP_LAST with
  one second of samples.
* The end marker (:func:`latched_qos`): reliable, transient local, depth 1, so a subscriber
  that joins late still gets it.
* Lossless subscriptions (:func:`lossless_qos`): reliable, KEEP_ALL (the evaluator, the
  recorder); they cannot match a best-effort publisher.

Each of these is the default of rclpy's ``qos_overrides`` parameters
(:func:`overridable`): ``qos_overrides.<topic>.<publisher|subscription>.<history|depth|
reliability>``, ``<topic>`` the fully qualified name (after namespace and remaps), read-only,
as ``rclpy.qos_overriding_options.QoSOverridingOptions.with_default_policies`` declares them;
``-p qos_overrides./imu/data_raw.subscription.reliability:=reliable`` changes the estimator's
input as it would any ROS node's.
"""

from __future__ import annotations

import math

from auv_attitude.core.params import ConfigError, shown
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

#: Smallest depth of the output publishers.
MIN_PUBLISHER_DEPTH = 100


def input_qos(p) -> QoSProfile:
    """
    Return the QoS of the ``imu/data_raw`` subscription.

    :param p: the node's :class:`~auv_attitude.ros.node_params.InputParams`.
    """
    return QoSProfile(reliability=(ReliabilityPolicy.RELIABLE if p.reliability == 'reliable'
                                   else ReliabilityPolicy.BEST_EFFORT),
                      history=HistoryPolicy.KEEP_LAST, depth=p.depth)


def output_qos(p) -> QoSProfile:
    """
    Return the QoS of the output publishers: reliable, depth ``max(100, depth)``.

    :param p: the node's :class:`~auv_attitude.ros.node_params.InputParams`.
    """
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=max(MIN_PUBLISHER_DEPTH, p.depth))


def source_qos(rate_hz: float, real_time_factor: float) -> QoSProfile:
    """
    Return the QoS of a source's data publishers.

    :param rate_hz: sample rate, Hz.
    :param real_time_factor: simulated seconds per wall second (0: as fast as possible).
    """
    fast = real_time_factor == 0.0
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_ALL if fast else HistoryPolicy.KEEP_LAST,
                      depth=max(10, int(math.ceil(rate_hz))))


def latched_qos() -> QoSProfile:
    """Return the QoS of the end marker (publisher and subscriptions)."""
    return QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                      depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def lossless_qos(*, reliable: bool = True, transient_local: bool = False) -> QoSProfile:
    """
    Return a KEEP_ALL subscription QoS (depth 1000 as the resource hint).

    :param reliable: reliable (lossless) or best effort (to match a best-effort publisher).
    :param transient_local: also receive what was published before the subscription.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if transient_local
                    else DurabilityPolicy.VOLATILE))


#: The policies ``qos_overrides`` may change (rclpy's ``with_default_policies``).
OVERRIDABLE = {'history': HistoryPolicy, 'depth': int, 'reliability': ReliabilityPolicy}


def overridable(node, topic: str, entity: str, qos: QoSProfile) -> QoSProfile:
    """
    Declare the ``qos_overrides`` parameters of one publisher or subscription, and apply them.

    The names, types and read-only descriptors are rclpy's own (``_declare_qos_parameters``),
    so passing ``QoSOverridingOptions.with_default_policies()`` to ``create_publisher`` /
    ``create_subscription`` later would find them declared.  Declaring them here, when the
    node starts, lets a subscription created later (the estimator subscribes once its outputs
    are matched) take an override the node already checked.

    :param node: the node.
    :param topic: the topic name as the node gives it (relative names resolve in the node's
        namespace and through its remaps).
    :param entity: ``'publisher'`` or ``'subscription'``.
    :param qos: the default profile (changed in place).
    :return: ``qos``, overridden.
    :raises ConfigError: an override that names no policy value, naming the parameter.
    """
    prefix = f'qos_overrides.{node.resolve_topic_name(topic)}.{entity}.'
    for policy, kind in OVERRIDABLE.items():
        current = getattr(qos, policy)
        name = prefix + policy
        desc = ParameterDescriptor(
            name=name, read_only=True,
            description=f'QoS {policy} of the {entity} on {topic} (rclpy qos_overrides; '
                        + ('messages' if kind is int else ', '.join(
                            v.name.lower() for v in kind if v.name != 'UNKNOWN')) + ')')
        default = current if kind is int else current.name.lower()
        value = (node.get_parameter(name).value if node.has_parameter(name)  # two entities
                 else node.declare_parameter(name, default, desc).value)  # on one topic
        if kind is int:
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f'parameter {name!r}: expected a depth >= 0, got '
                                  f'{shown(value)}')
            qos.depth = value
            continue
        try:
            setattr(qos, policy, kind[str(value).upper()])
        except KeyError:
            raise ConfigError(f'parameter {name!r}: expected one of '
                              + ', '.join(v.name.lower() for v in kind if v.name != 'UNKNOWN')
                              + f', got {shown(value)}') from None
    return qos
