# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Node benchmarks: the driver (:mod:`~auv_attitude.bench.bench_nodes`) and the bare relay.

The driver's parts are the modules publisher, receiver, cases, procfs, stats and report;
before_after times two source trees, covariance_check and wakeups measure one question each.
Not part of the installed product: run from a checkout with ``python -m``.
"""
