# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The kernel's batch loop with the runs spread over numba's threads.

A module of its own because its ``numba.prange`` needs numba imported: the rest of the
estimation code imports numba only when it first runs compiled
(:mod:`auv_attitude.core.compiled`), and a node that runs ahead-of-time code never does.
"""

from __future__ import annotations

import math

from auv_attitude.core.compiled import parallel
from auv_attitude.core.estimation.kernel import step
import numba


@parallel
def run_batch_parallel(p, s, f, w, m, dts, valid, out):
    """
    Run ``kernel.step`` as ``kernel.run_batch`` does, the runs spread over numba's threads.

    The runs are independent and each is the same sequence of steps, so the outputs are those
    of ``kernel.run_batch`` to the bit, whatever the number of threads.  Same arguments.
    """
    runs, samples = f.shape[0], f.shape[1]
    has_m = m.shape[1] == samples
    for r in numba.prange(runs):
        sr = s[r]
        for k in range(samples):
            if has_m:
                mx, my, mz = m[r, k, 0], m[r, k, 1], m[r, k, 2]
            else:
                mx = my = mz = math.nan
            step(p, sr, f[r, k, 0], f[r, k, 1], f[r, k, 2], w[r, k, 0], w[r, k, 1],
                 w[r, k, 2], mx, my, mz, dts[r, k], valid[r, k], out[r, k])
