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

"""Tests of the per-sample input checks shared by the estimator node and the replay."""

from auv_attitude.core.input_guard import GuardParams, InputGuard, RESET, SKIP, USE
import numpy as np

F = np.array([0.0, 0.0, 9.8])
W = np.zeros(3)
MS = 1_000_000


def test_normal_stream_is_used_with_dt_from_stamps():
    g = InputGuard(GuardParams())
    assert g.check(0, F, W) == (USE, None)
    action, dt = g.check(10 * MS, F, W)
    assert action == USE and dt == 0.01
    action, dt = g.check(15 * MS, F, W)
    assert action == USE and abs(dt - 0.005) < 1e-15
    assert g.counts['accepted'] == 3


def test_bad_values_are_skipped_and_counted_without_touching_the_clock():
    g = InputGuard(GuardParams())
    g.check(0, F, W)
    assert g.check(10 * MS, np.array([np.nan, 0, 9.8]), W) == (SKIP, None)
    assert g.check(20 * MS, F, np.array([0, np.inf, 0])) == (SKIP, None)
    assert g.check(30 * MS, np.zeros(3), W) == (SKIP, None)
    action, dt = g.check(40 * MS, F, W)
    assert action == USE and abs(dt - 0.04) < 1e-12
    assert g.counts['nonfinite'] == 2 and g.counts['zero_norm'] == 1


def test_repeated_and_slightly_backwards_stamps_are_skipped():
    g = InputGuard(GuardParams(reset_jump=1.0))
    g.check(1000 * MS, F, W)
    assert g.check(1000 * MS, F, W) == (SKIP, None)
    assert g.check(990 * MS, F, W) == (SKIP, None)
    assert g.counts['duplicate'] == 1 and g.counts['backwards'] == 1
    assert g.check(1010 * MS, F, W)[0] == USE


def test_a_large_backwards_jump_is_a_restart_and_a_long_gap_resets():
    g = InputGuard(GuardParams(reset_jump=1.0, max_gap=0.5))
    g.check(5000 * MS, F, W)
    assert g.check(0, F, W) == (RESET, None)
    assert g.check(10 * MS, F, W)[0] == USE
    assert g.check(900 * MS, F, W) == (RESET, None)
    assert g.counts['restart'] == 1 and g.counts['gap'] == 1 and g.counts['resets'] == 2
