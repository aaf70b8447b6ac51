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


def test_heading_then_tilt_splits_into_the_two_and_the_total_joins_them():
    """Check a heading error then a tilt: each found, the total is the whole rotation's angle."""
    q_o = _random_quats(40, 6)
    for head_deg, tilt_deg in ((0.0, 0.0), (3.0, 0.0), (0.0, 7.0), (25.0, 10.0), (170.0, 40.0)):
        err = frames.quat_multiply(_axis_angle([1, 1, 0], tilt_deg),
                                   _axis_angle([0, 0, 1], head_deg))
        q_e = frames.quat_multiply(err, q_o)
        inc, head, total = broad_metrics.errors_deg(q_e, q_o)
        np.testing.assert_allclose(inc, tilt_deg, atol=1e-5)
        np.testing.assert_allclose(head, head_deg, atol=1e-5)
        # the angle of the error rotation, independently of the split
        angle = math.degrees(2.0 * math.acos(min(1.0, abs(float(err[3])))))
        np.testing.assert_allclose(total, angle, atol=1e-5)
        np.testing.assert_allclose(np.cos(np.radians(total) / 2),
                                   np.cos(np.radians(inc) / 2) * np.cos(np.radians(head) / 2),
                                   atol=1e-9)


def test_nan_gives_nan_errors_and_is_not_scored():
    """Check that a NaN estimate gives NaN errors, and score leaves it out (counted missing)."""
    q_o = _random_quats(4, 7)
    q_e = frames.quat_multiply(_axis_angle([0, 0, 1], 2.0), q_o)
    q_e[1] = np.nan
    inc, head, total = broad_metrics.errors_deg(q_e, q_o)
    assert np.isnan([inc[1], head[1], total[1]]).all()
    assert np.isfinite(np.delete(np.stack([inc, head, total]), 1, axis=1)).all()
    s = broad_metrics.score(q_e, q_o, np.ones(4, dtype=bool))
    assert s['samples'] == 3 and s['missing'] == 1
    assert s['heading_rmse_deg'] == pytest.approx(2.0, abs=1e-6)
    assert s['total_rmse_deg'] == pytest.approx(2.0, abs=1e-6)
    assert s['heading_max_deg'] == pytest.approx(2.0, abs=1e-6)


def test_score_gives_the_heading_and_total_rms_of_a_9d_estimate():
    """Check the heading and total RMS over the movement samples only."""
    n = 6
    q_o = _random_quats(n, 8)
    heading = np.array([50.0, 1.0, 2.0, 2.0, 4.0, 50.0])
    q_e = np.stack([frames.quat_multiply(
        frames.quat_multiply(_axis_angle([0, 1, 0], 3.0), _axis_angle([0, 0, 1], h)), q)
        for h, q in zip(heading, q_o)])
    movement = np.array([0, 1, 1, 1, 1, 0], dtype=bool)
    s = broad_metrics.score(q_e, q_o, movement)
    assert s['heading_rmse_deg'] == pytest.approx(math.sqrt((1 + 4 + 4 + 16) / 4), abs=1e-6)
    assert s['inclination_rmse_deg'] == pytest.approx(3.0, abs=1e-6)
    half_tilt = math.radians(3.0) / 2
    total = [math.degrees(2 * math.acos(math.cos(half_tilt) * math.cos(math.radians(h) / 2)))
             for h in heading[1:5]]
    assert s['total_rmse_deg'] == pytest.approx(math.sqrt(np.mean(np.square(total))), abs=1e-6)
    assert s['heading_max_deg'] == pytest.approx(4.0, abs=1e-6)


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
