# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Compile every compiled function of the core once, into numba's on-disk cache.

The first call in a fresh checkout or install compiles for tens of seconds; afterwards each
process loads the cached machine code in a fraction of a second.  The Makefile, the test session
and a sweep's workers call :func:`warm`, so that the processes a run starts do not all compile at
once.  ``python -m auv_attitude.core`` runs it.
"""

from __future__ import annotations

from auv_attitude.core.estimation import stream
from auv_attitude.core.simulation import dataset


def warm() -> float:
    """
    Compile (or load) the estimators' per-message path and the simulation.

    :return: seconds it took.
    """
    return stream.warm() + dataset.warm()
