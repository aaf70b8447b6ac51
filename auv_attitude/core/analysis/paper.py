# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The published numbers of the paper this package reproduces (Hyun et al. 2024, see README.md).

Printed beside our own figures for comparison only; nothing in the package is tuned to them.
The paper's Table 1 (the IMU error specification) is not repeated here: it is the defaults of
:class:`auv_attitude.core.simulation.imu_model.ImuSpec`.
"""

from __future__ import annotations

#: The paper's Table 2, RMS attitude error in deg over 500 runs, 0-20 s.
PAPER_TABLE2 = {
    'gyro': {'roll': 1.8132, 'pitch': 5.9502},
    'accel': {'roll': 1.5272, 'pitch': 9.4456},
    'weighted': {'roll': 0.4411, 'pitch': 0.7421},
}
#: Column names of the paper's Table 2 for the methods it has.
PAPER_NAMES = {'gyro': 'Gyroscope', 'accel': 'Accelerometer', 'weighted': 'Proposed scheme'}
