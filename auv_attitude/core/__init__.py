# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Pure numerical core: numpy/scipy only, no rclpy, no message types."""
