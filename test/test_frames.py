# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of frames.py against scipy Rotation and the REP 103 sign rules."""

from __future__ import annotations

import math

from auv_attitude.core import frames
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

G0 = 9.80665
C = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
D = np.diag([1.0, -1.0, -1.0])


@pytest.fixture
def rng() -> np.random.Generator:
    """Return a seeded generator."""
    return np.random.default_rng(12345)


def random_quats(rng: np.random.Generator, n: int = 1000) -> np.ndarray:
    """Return n uniformly random unit quaternions, xyzw."""
    return Rotation.random(n, random_state=rng).as_quat()


def random_euler(rng: np.random.Generator, n: int = 1000) -> np.ndarray:
    """Return ZYX Euler angles with pitch inside (-pi/2, pi/2), roll and yaw in [-pi, pi)."""
    return np.stack([rng.uniform(-math.pi, math.pi, n),
                     rng.uniform(-0.49 * math.pi, 0.49 * math.pi, n),
                     rng.uniform(-math.pi, math.pi, n)], axis=-1)


def same_rotation(q1: np.ndarray, q2: np.ndarray, atol: float = 1e-12) -> None:
    """Assert two quaternion stacks are the same rotations (q and -q are equal)."""
    dots = np.abs(np.sum(np.asarray(q1) * np.asarray(q2), axis=-1))
    np.testing.assert_allclose(dots, 1.0, atol=atol)


# --- quaternion and Euler against scipy ------------------------------------------------------


def test_euler_to_quat_matches_scipy(rng):
    """Check ZYX Euler -> quaternion against scipy intrinsic ZYX."""
    e = random_euler(rng)
    q = frames.euler_to_quat(e)
    q_ref = Rotation.from_euler('ZYX', e[:, ::-1]).as_quat()
    same_rotation(q, q_ref)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)


def test_quat_to_euler_matches_scipy(rng):
    """Check quaternion -> ZYX Euler against scipy and the output ranges."""
    q = random_quats(rng)
    e = frames.quat_to_euler(q)
    e_ref = Rotation.from_quat(q).as_euler('ZYX')[:, ::-1]
    np.testing.assert_allclose(frames.wrap_angle(e - e_ref), 0.0, atol=1e-9)
    assert np.all(np.abs(e[:, 1]) <= math.pi / 2)
    assert np.all(np.abs(e[:, [0, 2]]) <= math.pi)


def test_euler_round_trip_including_roll_past_90_deg(rng):
    """Round-trip Euler angles, including roll beyond +-90 deg."""
    e = random_euler(rng)
    back = frames.quat_to_euler(frames.euler_to_quat(e))
    np.testing.assert_allclose(frames.wrap_angle(back - e), 0.0, atol=1e-9)
    for roll_deg in (95.0, 110.0, -110.0, 170.0, -179.0):
        e1 = np.radians([roll_deg, 10.0, 30.0])
        back = frames.quat_to_euler(frames.euler_to_quat(e1))
        np.testing.assert_allclose(back, e1, atol=1e-12)


def test_quat_to_matrix_matches_scipy(rng):
    """Check the rotation matrix against scipy."""
    q = random_quats(rng)
    np.testing.assert_allclose(frames.quat_to_matrix(q), Rotation.from_quat(q).as_matrix(),
                               atol=1e-12)


def test_quat_rotate_and_inverse_match_scipy(rng):
    """Check rotate, inverse rotate and the matrix product agree with scipy."""
    q = random_quats(rng)
    v = rng.normal(size=(len(q), 3))
    r = Rotation.from_quat(q)
    np.testing.assert_allclose(frames.quat_rotate(q, v), r.apply(v), atol=1e-12)
    np.testing.assert_allclose(frames.quat_rotate_inverse(q, v), r.inv().apply(v), atol=1e-12)
    np.testing.assert_allclose(frames.quat_rotate_inverse(q, frames.quat_rotate(q, v)), v,
                               atol=1e-12)
    np.testing.assert_allclose(frames.quat_rotate(q, v),
                               np.einsum('nij,nj->ni', frames.quat_to_matrix(q), v), atol=1e-12)


def test_quat_multiply_conjugate_normalize_match_scipy(rng):
    """Check product order, conjugate and w >= 0 normalisation."""
    a, b = random_quats(rng), random_quats(rng)
    same_rotation(frames.quat_multiply(a, b),
                  (Rotation.from_quat(a) * Rotation.from_quat(b)).as_quat())
    same_rotation(frames.quat_conjugate(a), Rotation.from_quat(a).inv().as_quat())
    n = frames.quat_normalize(-3.0 * a)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-14)
    assert np.all(n[:, 3] >= 0.0)
    same_rotation(n, a)


def test_batch_shapes(rng):
    """Check that any leading batch shape is kept."""
    q = random_quats(rng, 24).reshape(2, 3, 4, 4)
    v = rng.normal(size=(2, 3, 4, 3))
    assert frames.quat_rotate(q, v).shape == (2, 3, 4, 3)
    assert frames.quat_to_matrix(q).shape == (2, 3, 4, 3, 3)
    assert frames.quat_to_euler(q).shape == (2, 3, 4, 3)
    assert frames.q_ned_frd_to_enu_flu(q).shape == (2, 3, 4, 4)


def test_quat_from_rotvec_matches_scipy_including_tiny_angles(rng):
    """Check the rotation-vector map, with its small-angle branch."""
    rv = rng.normal(size=(500, 3)) * rng.uniform(0.0, 3.0, (500, 1))
    rv = np.concatenate([rv, np.zeros((1, 3)), [[1e-14, 0.0, 0.0]], [[0.0, 3e-9, 1e-9]]])
    q = frames.quat_from_rotvec(rv)
    np.testing.assert_allclose(q, Rotation.from_rotvec(rv).as_quat(), atol=1e-14)


# --- body-rate integration -------------------------------------------------------------------


def test_quat_integrate_body_rate_single_step_is_exact(rng):
    """Check one step against q * exp(omega dt), scalar and per-row dt."""
    q0 = random_quats(rng, 200)
    omega = rng.normal(0.0, 3.0, (200, 3))
    dt = 0.37
    q1 = frames.quat_integrate_body_rate(q0, omega, dt)
    ref = (Rotation.from_quat(q0) * Rotation.from_rotvec(omega * dt)).as_quat()
    same_rotation(q1, ref)
    # dt as an array, one per attitude
    dts = rng.uniform(0.0, 0.5, 200)
    q1 = frames.quat_integrate_body_rate(q0, omega, dts)
    same_rotation(q1, (Rotation.from_quat(q0) * Rotation.from_rotvec(omega * dts[:, None]))
                  .as_quat())


def test_quat_integrate_constant_rate_many_steps_is_exact():
    """Check that many steps at a constant rate equal one rotation."""
    omega = np.array([2.7, -0.4, 0.9])  # rad/s, body
    dt, steps = 0.01, 2000
    q0 = frames.euler_to_quat(np.radians([5.0, -3.0, 40.0]))
    q = q0
    for _ in range(steps):
        q = frames.quat_integrate_body_rate(q, omega, dt)
    ref = (Rotation.from_quat(q0) * Rotation.from_rotvec(omega * dt * steps)).as_quat()
    same_rotation(q, ref, atol=1e-10)


def test_body_rate_is_body_frame():
    """Check the rate is applied in body axes (right-multiplied)."""
    # Yawed 90 deg (heading east in NED): a body pitch rate rotates about world -x (north).
    q0 = frames.euler_to_quat([0.0, 0.0, math.pi / 2])
    q1 = frames.quat_integrate_body_rate(q0, [0.0, 0.1, 0.0], 1.0)
    np.testing.assert_allclose(frames.quat_to_euler(q1), [0.0, 0.1, math.pi / 2], atol=1e-12)


# --- angle wrapping --------------------------------------------------------------------------


def test_wrap_angle_range_and_values(rng):
    """Check wrap_angle maps into [-pi, pi) and keeps the angle."""
    a = rng.uniform(-50.0, 50.0, 10000)
    w = frames.wrap_angle(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    cases = {0.0: 0.0, 1.0: 1.0, -1.0: -1.0, 2 * math.pi: 0.0, math.pi: -math.pi,
             -math.pi: -math.pi, 3 * math.pi / 2: -math.pi / 2, -3 * math.pi / 2: math.pi / 2,
             7.0: 7.0 - 2 * math.pi}
    for x, expected in cases.items():
        assert float(frames.wrap_angle(x)) == pytest.approx(expected, abs=1e-12), x
    assert frames.wrap_angle(np.zeros((2, 3))).shape == (2, 3)


# --- NED/FRD <-> ENU/FLU and REP 103 ---------------------------------------------------------


def test_vector_conversions_and_inverses(rng):
    """Check FRD->FLU and NED->ENU against D and C, and their inverses."""
    v = rng.normal(size=(100, 3))
    np.testing.assert_allclose(frames.frd_to_flu(v), v @ D.T)
    np.testing.assert_allclose(frames.ned_to_enu(v), v @ C.T)
    np.testing.assert_allclose(frames.flu_to_frd(frames.frd_to_flu(v)), v)
    np.testing.assert_allclose(frames.enu_to_ned(frames.ned_to_enu(v)), v)
    np.testing.assert_allclose(frames.ned_to_enu([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    np.testing.assert_allclose(frames.frd_to_flu([1.0, 2.0, 3.0]), [1.0, -2.0, -3.0])
    before = v.copy()
    frames.frd_to_flu(v)
    np.testing.assert_array_equal(v, before)  # input not modified


def test_constant_quaternions_match_matrices():
    """Check Q_ENU_NED and Q_FRD_FLU are the matrices C and D."""
    np.testing.assert_allclose(frames.quat_to_matrix(frames.Q_ENU_NED), C, atol=1e-15)
    np.testing.assert_allclose(frames.quat_to_matrix(frames.Q_FRD_FLU), D, atol=1e-15)


def test_attitude_conversion_matches_c_r_d(rng):
    """Check R_enu_flu = C R_ned_frd D and the inverse conversion."""
    q_ned_frd = random_quats(rng)
    q_enu_flu = frames.q_ned_frd_to_enu_flu(q_ned_frd)
    r = frames.quat_to_matrix(q_ned_frd)
    np.testing.assert_allclose(frames.quat_to_matrix(q_enu_flu), C @ r @ D, atol=1e-12)
    assert np.all(q_enu_flu[:, 3] >= 0.0)
    same_rotation(frames.q_enu_flu_to_ned_frd(q_enu_flu), q_ned_frd)
    # Consistency: converting the body vector then rotating = rotating then converting the world.
    v_frd = rng.normal(size=(len(q_ned_frd), 3))
    np.testing.assert_allclose(
        frames.quat_rotate(q_enu_flu, frames.frd_to_flu(v_frd)),
        frames.ned_to_enu(frames.quat_rotate(q_ned_frd, v_frd)), atol=1e-12)


def test_euler_relations_ned_frd_to_enu_flu(rng):
    """Check roll_flu = phi, pitch_flu = -theta, yaw_enu = pi/2 - psi."""
    e = random_euler(rng)
    e_ros = frames.quat_to_euler(frames.q_ned_frd_to_enu_flu(frames.euler_to_quat(e)))
    np.testing.assert_allclose(frames.wrap_angle(e_ros[:, 0] - e[:, 0]), 0.0, atol=1e-9)
    np.testing.assert_allclose(e_ros[:, 1], -e[:, 1], atol=1e-9)
    np.testing.assert_allclose(frames.wrap_angle(e_ros[:, 2] - (math.pi / 2 - e[:, 2])), 0.0,
                               atol=1e-9)


def test_rep103_level_at_rest_reads_plus_g_on_z():
    """Check a level vehicle at rest reads +g on FLU z."""
    f_frd = np.array([0.0, 0.0, -G0])
    np.testing.assert_allclose(frames.frd_to_flu(f_frd), [0.0, 0.0, G0])
    # and from the physics: f = R^T (a - g) with g_ned = (0, 0, +g), a = 0
    q = frames.euler_to_quat([0.0, 0.0, 0.3])
    f_body = frames.quat_rotate_inverse(q, [0.0, 0.0, -G0])
    np.testing.assert_allclose(frames.frd_to_flu(f_body), [0.0, 0.0, G0], atol=1e-12)


def test_rep103_north_heading_is_ros_yaw_plus_90_deg():
    """Check heading north is ROS yaw +pi/2 and east is 0."""
    q_enu_flu = frames.q_ned_frd_to_enu_flu(frames.euler_to_quat([0.0, 0.0, 0.0]))
    np.testing.assert_allclose(frames.quat_to_euler(q_enu_flu), [0.0, 0.0, math.pi / 2],
                               atol=1e-12)
    # heading east (psi = 90 deg) is ROS yaw 0: body x along ENU x
    q_enu_flu = frames.q_ned_frd_to_enu_flu(frames.euler_to_quat([0.0, 0.0, math.pi / 2]))
    np.testing.assert_allclose(frames.quat_rotate(q_enu_flu, [1.0, 0.0, 0.0]), [1.0, 0.0, 0.0],
                               atol=1e-12)


def test_rep103_nose_up_is_negative_ros_pitch_and_roll_is_kept():
    """Check nose-up pitch is negative ROS pitch and roll keeps its sign."""
    theta = math.radians(20.0)
    e_ros = frames.quat_to_euler(frames.q_ned_frd_to_enu_flu(
        frames.euler_to_quat([0.0, theta, 0.0])))
    assert e_ros[1] == pytest.approx(-theta)
    q_enu_flu = frames.q_ned_frd_to_enu_flu(frames.euler_to_quat([0.0, theta, 0.0]))
    nose = frames.quat_rotate(q_enu_flu, [1.0, 0.0, 0.0])
    assert nose[2] > 0.0  # nose up in ENU
    phi = math.radians(30.0)  # starboard down
    e_ros = frames.quat_to_euler(frames.q_ned_frd_to_enu_flu(
        frames.euler_to_quat([phi, 0.0, 0.0])))
    assert e_ros[0] == pytest.approx(phi)
    q_enu_flu = frames.q_ned_frd_to_enu_flu(frames.euler_to_quat([phi, 0.0, 0.0]))
    left = frames.quat_rotate(q_enu_flu, [0.0, 1.0, 0.0])
    assert left[2] > 0.0  # port side up


def test_rep145_rolled_and_pitched_gravity_signs():
    """Check the REP 145 gravity signs when rolled or pitched by 90 deg."""
    # Roll phi = +90 deg (starboard down, left up) reads +g on FLU y; nose-down 90 deg -g on x.
    for euler_ned, expected_flu in (([math.pi / 2, 0.0, 0.0], [0.0, G0, 0.0]),
                                    ([0.0, -math.pi / 2, 0.0], [-G0, 0.0, 0.0])):
        q = frames.euler_to_quat(euler_ned)
        f_frd = frames.quat_rotate_inverse(q, [0.0, 0.0, -G0])
        np.testing.assert_allclose(frames.frd_to_flu(f_frd), expected_flu, atol=1e-12)
