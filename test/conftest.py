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

"""
Shared test set-up: every test session talks on its own ROS domain; a private rclpy context.

Node and pipeline tests publish real topics; two test sessions on one machine (or a test
session next to a robot's graph) would otherwise hear each other.  An explicit
``ROS_DOMAIN_ID`` in the environment is kept.
"""

import os
import random

import pytest

os.environ.setdefault('ROS_DOMAIN_ID', str(random.Random(os.getpid()).randint(1, 100)))


def pytest_sessionstart(session):
    """Compile the estimator kernel once, before tests start node processes that load it."""
    from auv_attitude.core import estimators
    estimators.warm_kernel()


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
