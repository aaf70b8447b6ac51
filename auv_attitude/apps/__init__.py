# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""What the auv-attitude command runs: the ROS graph, replay, import, real-data scoring, sweeps."""
