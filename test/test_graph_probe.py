# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The pipeline's start-up by the graph: the probe sees endpoints by node, the wait names the missing.

In process, on a private ROS domain (test/conftest.py): a node under test with one publisher and
one subscription, and the probe of :mod:`auv_attitude.ros.probe` looking at it from outside.
"""

from pathlib import Path
import sys
import time

from auv_attitude.apps import pipeline
from auv_attitude.apps.runner import ProcessGroup
from auv_attitude.ros import graph
from auv_attitude.ros.probe import Endpoint, GraphProbe
import pytest
import rclpy
from std_msgs.msg import Header

pytestmark = pytest.mark.ros


def _wait(probe: GraphProbe, endpoints, timeout: float = 10.0) -> list:
    deadline = time.monotonic() + timeout
    while probe.missing(endpoints) and time.monotonic() < deadline:
        probe.spin(0.05)
    return probe.missing(endpoints)


def test_the_probe_sees_each_endpoint_of_a_node_by_name():
    """Check has/missing on a node in another context: kind, node and topic must all match."""
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('talker', namespace='/ns', context=context)
    try:
        node.create_publisher(Header, 'probe_test/out', 10)
        node.create_subscription(Header, '/probe_test/in', lambda _: None, 10)
        with GraphProbe() as probe:
            there = [Endpoint('/ns/talker', '/ns/probe_test/out', 'publisher'),
                     Endpoint('/ns/talker', '/probe_test/in', 'subscription')]
            assert _wait(probe, there) == []
            absent = [Endpoint('/ns/talker', '/ns/probe_test/out', 'subscription'),
                      Endpoint('/other/talker', '/ns/probe_test/out', 'publisher'),
                      Endpoint('/ns/talker', '/probe_test/nothing', 'publisher')]
            assert probe.missing(absent) == absent
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_the_expected_endpoints_cover_every_process_of_a_run():
    """Check what the pipeline waits for: recorder and evaluator inputs, estimator outputs."""
    expected = pipeline._expected_endpoints(('gyro', 'weighted'), ['/clock', '/gyro/imu/data'],
                                            ['/gyro/imu/data', '/weighted/imu/data'])
    assert set(expected) == {'bag_recorder', 'attitude_evaluator', 'estimator_gyro',
                             'estimator_weighted'}
    assert Endpoint('/bag_recorder', '/clock', 'subscription') in expected['bag_recorder']
    weighted = expected['estimator_weighted']
    assert [e.topic for e in weighted if e.kind == 'publisher'] == [
        t.absolute('weighted') for t in graph.ESTIMATOR_OUTPUTS]
    assert weighted[-1] == Endpoint('/weighted/attitude_estimator', '/imu/data_raw',
                                    'subscription')


def test_an_endpoint_that_never_appears_is_named_after_the_deadline(tmp_path: Path):
    """Check the start-up wait: a live process whose endpoint never shows fails with its name."""
    with ProcessGroup(tmp_path) as group, GraphProbe() as probe:
        group.start('estimator_weighted', [sys.executable, '-c', 'import time; time.sleep(30)'])
        expected = {'estimator_weighted': [
            Endpoint('/weighted/attitude_estimator', '/weighted/imu/data', 'publisher'),
            Endpoint('/weighted/attitude_estimator', '/imu/data_raw', 'subscription')]}
        start = time.monotonic()
        name, why = pipeline._wait_in_graph(group, probe, expected, timeout=1.0)
        assert 1.0 <= time.monotonic() - start < 10.0
    assert name == 'estimator_weighted'
    assert why == ('did not start: after 1 s the graph shows no publisher of '
                   '/weighted/attitude_estimator on /weighted/imu/data (and 1 more endpoints '
                   'missing)')


def test_a_process_that_exits_at_start_is_named_at_once(tmp_path: Path):
    """Check the start-up wait: an exited process ends the wait without the deadline."""
    with ProcessGroup(tmp_path) as group, GraphProbe() as probe:
        group.start('bag_recorder', [sys.executable, '-c', 'raise SystemExit(2)'])
        group.wait('bag_recorder', timeout=30.0)
        start = time.monotonic()
        got = pipeline._wait_in_graph(
            group, probe, {'bag_recorder': [Endpoint('/bag_recorder', '/clock',
                                                     'subscription')]}, timeout=60.0)
        assert time.monotonic() - start < 5.0
    assert got == ('bag_recorder', 'did not start')
