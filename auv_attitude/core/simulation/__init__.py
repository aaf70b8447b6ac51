# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The launch simulation: vehicle dynamics, autopilot, the IMU error model, launch data sets."""
