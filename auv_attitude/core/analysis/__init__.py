# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Scoring and studies: error metrics, evaluation by stamp, Monte Carlo, sweeps, gain design."""
