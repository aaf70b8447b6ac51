# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
What to do with each incoming IMU sample: use it, skip it, or reset the filter.

Pure bookkeeping shared by the live node and the offline replay, so both treat bad input the
same way and count it the same way.  The rules (each counted under its own name):

==================  ==========================================================  =========
case                condition                                                   action
==================  ==========================================================  =========
``nonfinite``       any NaN or Inf in the specific force or the body rate, or    skip
                    a norm beyond the double range (a value above ~1e154)
``zero_norm``       specific-force norm below ``min_accel_norm`` (a dead sensor)   skip
``duplicate``       stamp equal to the previous accepted stamp                     skip
``backwards``       stamp earlier than the previous one by up to ``reset_jump``      skip
``restart``         stamp earlier by more than ``reset_jump`` (a bag restarted)      reset
``gap``             stamp later by more than ``max_gap``                             reset
==================  ==========================================================  =========

A reset re-initialises the estimator exactly as at start-up and uses the sample as the first
one of the new track; the first sample after start-up or a reset has no dt and only
initialises.  Nothing is ever averaged, interpolated or invented.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core.params import param
import numpy as np

USE, SKIP, RESET = 'use', 'skip', 'reset'
COUNTERS = ('accepted', 'nonfinite', 'zero_norm', 'duplicate', 'backwards', 'restart', 'gap',
            'resets')


@dataclasses.dataclass(frozen=True)
class GuardParams:
    """Thresholds of the input checks."""

    max_gap: float = param(0.5, unit='s', low=1e-3, high=3600.0,
                           description='A stamp gap longer than this resets the estimator')
    reset_jump: float = param(1.0, unit='s', low=0.0, high=3600.0,
                              description='A stamp jump backwards larger than this resets the '
                                          'estimator (a restarted bag); smaller ones are skipped')
    min_accel_norm: float = param(0.1, unit='m/s^2', low=0.0, high=100.0,
                                  description='Specific-force norms below this are rejected as '
                                              'a dead accelerometer')


class InputGuard:
    """Classify samples by their stamps and values, keep the counters."""

    def __init__(self, params: GuardParams):
        self.params = params
        self.last_ns: int | None = None
        self.counts = dict.fromkeys(COUNTERS, 0)
        #: Why the last RESET happened: 'restart' or 'gap'.
        self.last_reset_reason: str | None = None

    def check(self, t_ns: int, f: np.ndarray, omega: np.ndarray) -> tuple[str, float | None]:
        """
        Classify one sample.

        :param t_ns: measurement stamp, ns.
        :param f: (3,) specific force, m/s^2 (any body frame).
        :param omega: (3,) body rate, rad/s.
        :return: (action, dt) with action USE (dt in s, or None for the first sample of a
            track), SKIP (dt None) or RESET (dt None: the sample starts a new track).
        """
        p = self.params
        # Plain floats: this runs once per live sample, where numpy's call overhead on
        # 3-element arrays costs more than the arithmetic.  A float product that overflows
        # is inf, as numpy's.
        fx, fy, fz = float(f[0]), float(f[1]), float(f[2])
        wx, wy, wz = float(omega[0]), float(omega[1]), float(omega[2])
        if not all(map(math.isfinite, (fx, fy, fz, wx, wy, wz))):
            self.counts['nonfinite'] += 1
            return SKIP, None
        f_norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        w_norm = math.sqrt(wx * wx + wy * wy + wz * wz)
        if not (math.isfinite(f_norm) and math.isfinite(w_norm)):
            # Finite values whose squared norm overflows: no sensor reads them, and the
            # estimator's norm tests would turn them into NaN that poisons its state.
            self.counts['nonfinite'] += 1
            return SKIP, None
        if f_norm < p.min_accel_norm:
            self.counts['zero_norm'] += 1
            return SKIP, None
        if self.last_ns is None:
            self.last_ns = t_ns
            self.counts['accepted'] += 1
            return USE, None
        dt = (t_ns - self.last_ns) * 1e-9
        if dt == 0.0:
            self.counts['duplicate'] += 1
            return SKIP, None
        if dt < 0.0:
            if -dt <= p.reset_jump:
                self.counts['backwards'] += 1
                return SKIP, None
            return self._reset('restart', t_ns)
        if dt > p.max_gap:
            return self._reset('gap', t_ns)
        self.last_ns = t_ns
        self.counts['accepted'] += 1
        return USE, dt

    def _reset(self, reason: str, t_ns: int) -> tuple[str, None]:
        self.counts[reason] += 1
        self.counts['resets'] += 1
        self.last_reset_reason = reason
        self.counts['accepted'] += 1
        self.last_ns = t_ns
        return RESET, None
