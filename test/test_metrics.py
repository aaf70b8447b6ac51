# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the shared error statistics."""

from auv_attitude.core import frames
from auv_attitude.core.analysis import metrics
import numpy as np
import pytest


def test_errors_are_wrapped():
    est = np.radians([[179.0, 1.0, 0.0]])
    true = np.radians([[-179.0, -1.0, 0.0]])
    np.testing.assert_allclose(metrics.euler_error_deg(est, true), [[-2.0, 2.0, 0.0]], atol=1e-9)


def test_rms_over_runs_and_samples_and_phases():
    t = np.arange(0, 10, 0.5)
    err = np.zeros((2, t.size, 2))
    err[0, :, 0] = 1.0
    err[1, :, 0] = 3.0
    err[:, t >= 6.0, 1] = 2.0
    table = metrics.rms_table(t, err)
    assert table['roll']['rms'] == pytest.approx(np.sqrt(5.0))
    assert table['roll']['run_rms_mean'] == pytest.approx(2.0)
    assert table['roll']['run_rms_std'] == pytest.approx(1.0)
    assert table['pitch']['phases']['transient'] == 0.0
    assert table['pitch']['phases']['steady'] == pytest.approx(2.0)
    assert table['pitch']['rms'] == pytest.approx(2.0 * np.sqrt(8 / 20))


def test_missing_estimates_are_ignored_not_zero():
    err = np.array([[[1.0, 1.0], [np.nan, np.nan], [1.0, 1.0]]])
    assert metrics.rms_table(np.arange(3.0), err)['roll']['rms'] == 1.0


def test_tilt_error_is_blind_to_yaw_and_equals_the_tilt():
    q_true = frames.euler_to_quat(np.radians([10.0, 0.0, 30.0]))
    q_yaw = frames.euler_to_quat(np.radians([10.0, 0.0, 100.0]))
    q_tilt = frames.euler_to_quat(np.radians([13.0, 0.0, 30.0]))
    assert metrics.tilt_error_deg(q_yaw, q_true) == pytest.approx(0.0, abs=1e-6)
    assert metrics.tilt_error_deg(q_tilt, q_true) == pytest.approx(3.0, abs=1e-6)
