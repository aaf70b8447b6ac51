# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""BROAD's error metric on analytic cases: heading, tilt, both, and the movement-sample score."""

import math

from auv_attitude.core import frames
from auv_attitude.core.analysis import broad_metrics
import numpy as np
import pytest


def _axis_angle(axis, deg):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return frames.quat_from_rotvec(axis * math.radians(deg))


def _random_quats(n, seed):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_a_pure_heading_error_has_no_inclination():
    """Check that a rotation about the world vertical gives 0 inclination and its heading."""
    q_o = _random_quats(50, 1)
    q_e = frames.quat_multiply(_axis_angle([0, 0, 1], 37.0), q_o)
    inc, head = broad_metrics.inclination_heading_deg(q_e, q_o)
    np.testing.assert_allclose(inc, 0.0, atol=1e-5)
    np.testing.assert_allclose(head, 37.0, atol=1e-9)


@pytest.mark.parametrize('axis', [[1, 0, 0], [0, 1, 0], [1, -2, 0]])
def test_a_known_tilt_gives_that_inclination(axis):
    """Check that a rotation about a horizontal world axis is all inclination."""
    q_o = _random_quats(50, 2)
    q_e = frames.quat_multiply(_axis_angle(axis, 12.5), q_o)
    inc, head = broad_metrics.inclination_heading_deg(q_e, q_o)
    np.testing.assert_allclose(inc, 12.5, atol=1e-9)
    np.testing.assert_allclose(head, 0.0, atol=1e-9)


def test_a_heading_offset_leaves_the_inclination_unchanged():
    """Check tilt then heading: the inclination is the tilt whatever the heading offset."""
    q_o = _random_quats(50, 3)
    tilted = frames.quat_multiply(_axis_angle([0, 1, 0], 5.0), q_o)
    for yaw in (0.0, 90.0, 179.0):
        q_e = frames.quat_multiply(_axis_angle([0, 0, 1], yaw), tilted)
        inc, _ = broad_metrics.inclination_heading_deg(q_e, q_o)
        np.testing.assert_allclose(inc, 5.0, atol=1e-6)


def test_the_metric_is_blind_to_the_quaternion_sign():
    """Check that q and -q (the same rotation) score alike."""
    q_o = _random_quats(20, 4)
    q_e = _random_quats(20, 5)
    a = broad_metrics.inclination_heading_deg(q_e, q_o)
    b = broad_metrics.inclination_heading_deg(-q_e, q_o)
    np.testing.assert_allclose(a, b, atol=1e-9)
    assert np.all(a[0] > 0.0) and np.all(a[0] <= 180.0)


def test_the_body_frame_error_is_not_the_world_frame_error():
    """Check the error is taken in the world frame: a body-z error of a tilted body tilts."""
    q_o = _axis_angle([1, 0, 0], 90.0)  # body z now horizontal
    q_e = frames.quat_multiply(q_o, _axis_angle([0, 0, 1], 10.0))  # rotation about body z
    inc, head = broad_metrics.inclination_heading_deg(q_e, q_o)
    assert inc == pytest.approx(10.0, abs=1e-9) and head == pytest.approx(0.0, abs=1e-9)


def test_score_counts_the_movement_samples_truth_and_missing_estimates():
    """Check the RMS over the scored samples and each count."""
    n = 10
    q_o = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    tilt = np.array([0, 0, 3, 4, 100, 3, 4, 3, 4, 100], dtype=float)
    q_e = np.stack([_axis_angle([1, 0, 0], d) for d in tilt])
    movement = np.array([0, 0, 1, 1, 1, 1, 1, 1, 1, 0], dtype=bool)
    q_o[4] = np.nan            # a movement sample without truth (markers lost)
    valid = np.ones(n, dtype=bool)
    valid[[5, 6]] = False      # movement samples without estimate
    s = broad_metrics.score(q_e, q_o, movement, valid)
    assert s['samples'] == 4 and s['movement'] == 7
    assert s['no_truth'] == 1 and s['missing'] == 2
    assert s['inclination_rmse_deg'] == pytest.approx(math.sqrt((9 + 16 + 9 + 16) / 4))
    assert s['inclination_max_deg'] == pytest.approx(4.0)
    assert s['heading_rmse_deg'] == pytest.approx(0.0, abs=1e-9)
    empty = broad_metrics.score(q_e, q_o, movement, np.zeros(n, dtype=bool))
    assert empty['samples'] == 0 and math.isnan(empty['inclination_rmse_deg'])
    with pytest.raises(ValueError, match='same number'):
        broad_metrics.score(q_e, q_o[:5], movement)


def test_launcher_angles_are_the_papers_euler_of_the_ros_attitude():
    """Check the conversion ENU/FLU -> the paper's NED/FRD roll, pitch, yaw round trips."""
    euler = np.radians([10.0, -20.0, 30.0])
    q_enu_flu = frames.q_ned_frd_to_enu_flu(frames.euler_to_quat(euler))
    np.testing.assert_allclose(broad_metrics.launcher_euler_deg(q_enu_flu),
                               [10.0, -20.0, 30.0], atol=1e-9)
    # Level, nose north in NED is yaw 0; in ENU/FLU that is a +90 deg rotation about up.
    north = _axis_angle([0, 0, 1], 90.0)
    np.testing.assert_allclose(broad_metrics.launcher_euler_deg(north), [0.0, 0.0, 0.0],
                               atol=1e-9)
