# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Figures and reports (Markdown, JSON, PNG) of evaluations, Monte Carlo runs, sweeps; no ROS."""
