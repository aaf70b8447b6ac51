# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Thin rclpy nodes: parameters, topics and message conversion at the boundary."""
