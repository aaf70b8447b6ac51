# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Shared test set-up: every test session talks on its own ROS domain; a private rclpy context.

Node and pipeline tests publish real topics; two test sessions on one machine (or a test
session next to a robot's graph) would otherwise hear each other.  An explicit
``ROS_DOMAIN_ID`` in the environment is the base; without one the session draws it.  With
pytest-xdist (``make test`` runs ``-n``), worker ``gwK`` talks on the base + K, so parallel
workers never hear each other either.
"""

import os
import random

import pytest

#: The session's base domain, drawn (or taken from ROS_DOMAIN_ID) once in the controller and
#: inherited by the xdist workers.
_BASE = 'AUV_ATTITUDE_TEST_DOMAIN_BASE'
if _BASE not in os.environ:
    os.environ[_BASE] = os.environ.get('ROS_DOMAIN_ID') or str(
        random.Random(os.getpid()).randint(1, 100))
_worker = os.environ.get('PYTEST_XDIST_WORKER', '')
os.environ['ROS_DOMAIN_ID'] = str(int(os.environ[_BASE]) +
                                  (int(_worker[2:]) + 1 if _worker.startswith('gw') else 0))


def pytest_sessionstart(session):
    """Compile the core's code once, before tests start node processes that load it."""
    from auv_attitude.core.analysis.warm import warm
    warm()


@pytest.fixture(scope='module')
def context():
    """Yield a private rclpy context, shared by the tests of one module."""
    import rclpy
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)
