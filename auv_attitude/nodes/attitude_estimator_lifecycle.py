# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``attitude_estimator_lifecycle`` executable: the estimator as a managed (lifecycle) node.

:class:`auv_attitude.nodes.attitude_estimator.ManagedAttitudeEstimator` (node name
``attitude_estimator``, the same parameters, topics and ``~/reset``): it waits unconfigured
for ``configure`` and ``activate`` (``ros2 lifecycle set /attitude_estimator configure``, or a
lifecycle manager), and ends after ``shutdown``.
"""

import sys

from auv_attitude.nodes.attitude_estimator import lifecycle_main as main

__all__ = ['main']

if __name__ == '__main__':
    sys.exit(main())
