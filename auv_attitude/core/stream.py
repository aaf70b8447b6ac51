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
One estimator fed one IMU sample at a time: what the live node and the offline replay both run.

It joins the input guard (:mod:`auv_attitude.core.input_guard`) and the estimator step
(:mod:`auv_attitude.core.estimators`) with the reset rules, in the ROS frames of the samples
(FLU body, ENU world).  Because the node and ``auv-attitude replay --offline`` call this same
class on the same samples in the same order, they produce the same estimates bit for bit.

Reset rules: a restarted stream (a large backwards jump of the stamps) starts over from the
launcher attitude, as at power-on; a gap longer than ``max_gap`` re-initialises from a stable
accelerometer window, because the attitude moved while nobody watched.
"""

from __future__ import annotations

import dataclasses
import math

from auv_attitude.core import estimators, scalar_step
from auv_attitude.core.input_guard import GuardParams, InputGuard, RESET, SKIP
import numpy as np


@dataclasses.dataclass(frozen=True)
class StreamResult:
    """
    What one accepted sample produced.

    ``q_enu_flu`` (4,) xyzw body FLU in world ENU (identity while not ``valid``);
    ``euler_enu`` (3,) REP 103 roll, pitch, yaw rad; ``w_accel``, ``w_gyro`` fusion weights;
    ``maneuver`` state (0 initialising, 1 high maneuver, 2 blending, 3 stable);
    ``reset`` None, 'restart' or 'gap' when this sample re-initialised the estimator.
    """

    q_enu_flu: np.ndarray
    euler_enu: np.ndarray
    valid: bool
    w_accel: float
    w_gyro: float
    maneuver: int
    reset: str | None


class StreamEstimator:
    """Run one estimator on a stream of samples, rejecting and counting bad ones."""

    def __init__(self, params: estimators.EstimatorParams, guard: GuardParams):
        """
        Start at the launcher attitude (or as ``params.init_mode`` says).

        :param params: estimator parameters.
        :param guard: input-check thresholds.
        """
        self.params = params
        self.active = params
        self.guard = InputGuard(guard)
        self._state = scalar_step.init_scalar(params)
        self.produced = 0

    @property
    def state(self) -> estimators.State:
        """Return the filter state as an R = 1 :class:`estimators.State` (kept in floats)."""
        return self._state.to_state()

    @state.setter
    def state(self, state: estimators.State) -> None:
        self._state = scalar_step.Scalar.from_state(state)

    @property
    def counts(self) -> dict:
        """Return the input counters (accepted, each rejection, resets)."""
        return self.guard.counts

    def rejects(self) -> dict:
        """Return the non-zero rejection and reset counters."""
        return {k: v for k, v in self.guard.counts.items() if k != 'accepted' and v}

    def set_params(self, params: estimators.EstimatorParams) -> None:
        """
        Use new (validated) parameters from the next sample on, keeping the filter state.

        :param params: the new parameters; the initialisation mode of the current track stays.
        """
        self.params = params
        self.active = dataclasses.replace(params, init_mode=self.active.init_mode)

    def count_unreadable(self) -> None:
        """Count a sample that could not even be read (a malformed message)."""
        self.guard.counts['nonfinite'] += 1

    def process(self, t_ns: int, f_flu: np.ndarray, omega_flu: np.ndarray) -> StreamResult | None:
        """
        Feed one sample.

        :param t_ns: measurement stamp, ns.
        :param f_flu: (3,) specific force, m/s^2, FLU body.
        :param omega_flu: (3,) body rate, rad/s, FLU body.
        :return: the estimate at this stamp, or None when the sample was rejected (counted).
        """
        action, dt = self.guard.check(t_ns, f_flu, omega_flu)
        if action == SKIP:
            return None
        reset = None
        if action == RESET:
            reset = self.guard.last_reset_reason
            self.active = (self.params if reset == 'restart'
                           else dataclasses.replace(self.params, init_mode='accel_window'))
            self._state = scalar_step.init_scalar(self.active)
        # estimators.step for one run, in floats (the same arithmetic, ~12x faster at R = 1);
        # FLU -> FRD is (x, -y, -z).
        self._state, out = scalar_step.step_one(
            self.active, self._state, (float(f_flu[0]), -float(f_flu[1]), -float(f_flu[2])),
            (float(omega_flu[0]), -float(omega_flu[1]), -float(omega_flu[2])),
            0.0 if dt is None else dt)
        q = scalar_step.q_ned_frd_to_enu_flu(out.q_ned_frd)
        valid, w_accel, w_gyro, maneuver = out.valid, out.w_accel, out.w_gyro, out.maneuver
        if not all(map(math.isfinite, q + (w_accel, w_gyro))):
            # Defence in depth: the core never produces this; if it did, start over and
            # report no estimate (no NaN may reach a message).
            self.guard.counts['resets'] += 1
            self._state = scalar_step.init_scalar(self.active)
            valid, w_accel, w_gyro = False, 0.0, 1.0
            maneuver = estimators.MANEUVER_INIT
        if not valid:
            q = (0.0, 0.0, 0.0, 1.0)
        self.produced += 1
        return StreamResult(q_enu_flu=np.array(q),
                            euler_enu=np.array(scalar_step.quat_to_euler(q)), valid=valid,
                            w_accel=w_accel, w_gyro=w_gyro, maneuver=maneuver, reset=reset)
