# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of the 6-DOF launch simulation: the paper's Figs. 2-4 story and physics sanity checks.

The default scenario is simulated once per module; the sanity checks use short, specially
configured runs (forces switched off, symmetric set-ups) with analytic answers.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.core.simulation import vehicle, vehicle_model
import numpy as np
import pytest

DEG = np.pi / 180.0
G = vehicle.VehicleParams().gravity
CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'launch_sim.yaml'


@pytest.fixture(scope='module')
def default_run():
    """Simulate the default scenario once (one run, 100 Hz)."""
    return vehicle.simulate(vehicle.VehicleParams(), vehicle.ScenarioParams(),
                            vehicle.AutopilotParams(), rate_hz=100.0)


def _window(traj, t0, t1):
    return (traj.t >= t0 - 1e-9) & (traj.t <= t1 + 1e-9)


def _last_violation(traj, bad):
    """Return the first time after which ``bad`` (S,) never holds again (0 if never)."""
    idx = np.flatnonzero(bad)
    return 0.0 if idx.size == 0 else traj.t[min(idx[-1] + 1, traj.t.size - 1)]


def _quiet_vehicle(**changes):
    """Return a vehicle with every hydrodynamic and propulsive force switched off."""
    base = {'axial_drag_coefficient': 0.0, 'hull_lift_slope': 0.0,
            'crossflow_drag_coefficient': 0.0, 'roll_linear_damping': 0.0,
            'roll_quadratic_damping': 0.0, 'cover_drag_coefficient': 0.0, 'prop_max_rps': 0.0}
    base.update(changes)
    return vehicle.VehicleParams(**base)


def _quiet_scenario(**changes):
    """Return a scenario without motor, cover impulse, fins or autopilot."""
    base = {'launch_speed': 0.0, 'tipoff_pitch_rate_dps': 0.0, 'tipoff_yaw_rate_dps': 0.0,
            'motor_start_time': 1000.0, 'cover_impulse_pitch': 0.0, 'cover_impulse_yaw': 0.0,
            'fin_deploy_time': 1000.0, 'autopilot_enable_time': 1000.0, 'duration': 2.0}
    base.update(changes)
    return vehicle.ScenarioParams(**base)


# --- The paper's story (Figs. 2-4) -----------------------------------------------------------

def test_time_base_and_shapes(default_run):
    """Check the sample times (inclusive of the end), array shapes and events."""
    tr = default_run
    assert tr.t.shape == (2001,) and tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(20.0)
    assert np.allclose(np.diff(tr.t), 0.01)
    for name, shape in (('q_ned_frd', (1, 2001, 4)), ('euler', (1, 2001, 3)),
                        ('v_frd', (1, 2001, 3)), ('omega_frd', (1, 2001, 3)),
                        ('omega_dot_frd', (1, 2001, 3)), ('f_frd', (1, 2001, 3)),
                        ('p_ned', (1, 2001, 3)), ('rps', (1, 2001)), ('fins', (1, 2001, 4))):
        assert getattr(tr, name).shape == shape, name
    assert np.allclose(np.linalg.norm(tr.q_ned_frd, axis=-1), 1.0, atol=1e-12)
    assert tr.events['cover_separation'][0] == pytest.approx(1.0)
    assert tr.events['autopilot_enable'][0] == pytest.approx(2.0)


def test_the_data_start_after_ejection_with_drag_deceleration(default_run):
    """Check that f_x starts negative: drag at tube exit, the ejection is not recorded."""
    tr = default_run
    f = tr.f_frd[0]
    assert tr.v_frd[0, 0, 0] == pytest.approx(10.0)
    assert tr.rps[0, 0] == 0.0
    # Tube exit at speed, motor off: drag only, about -0.5 g along x.
    assert -7.0 < f[0, 0] < -3.0
    assert np.all(f[_window(tr, 0.0, 0.6), 0] < -1.0)
    # The rest of f is gravity (plus a small tip-off transport term).
    assert f[0, 2] == pytest.approx(-G, abs=0.5)


def test_the_propeller_accelerates_the_vehicle_until_about_2_s(default_run):
    """Check that thrust gives f_x > 0 up to about 2 s, then cruise."""
    tr = default_run
    f = tr.f_frd[0]
    u = tr.v_frd[0, :, 0]
    assert np.all(f[_window(tr, 0.9, 0.98), 0] > 0.0)
    assert np.all(f[_window(tr, 1.2, 2.2), 0] > 0.5)
    assert u[_window(tr, 1.1, 1.1)][0] < 7.0 < 10.0 < u[_window(tr, 3.0, 3.0)][0]
    # Then the acceleration fades into cruise at about 10.7 m/s.
    assert np.all(np.abs(tr.v_dot_frd[0, _window(tr, 6.0, 20.0), 0]) < 0.03)
    assert 10.0 < u[-1] < 11.5
    assert tr.rps[0, -1] == pytest.approx(vehicle.VehicleParams().prop_max_rps, rel=1e-6)


def test_tail_cover_separation_gives_a_brief_sharp_deceleration(default_run):
    """Check the sharp, brief negative dip of f_x at cover separation near 1 s."""
    tr = default_run
    fx = tr.f_frd[0, :, 0]
    near = _window(tr, 0.9, 1.3)
    i = np.argmin(np.where(near, fx, np.inf))
    assert 1.0 - 1e-9 <= tr.t[i] <= 1.1
    assert fx[i] < -8.0
    # Brief: strongly negative for less than about a tenth of a second, positive around it.
    assert np.count_nonzero(fx[near] < -5.0) * 0.01 <= 0.1
    assert fx[_window(tr, 0.97, 0.97)][0] > 0.0 and fx[_window(tr, 1.15, 1.15)][0] > 0.0


def test_propeller_torque_rolls_past_100_deg_then_the_autopilot_recovers(default_run):
    """Check the roll transient above 100 deg and |roll| < 5 deg from 5 s."""
    tr = default_run
    roll = tr.euler[0, :, 0] / DEG
    i = np.argmax(np.abs(roll))
    assert abs(roll[i]) > 100.0
    assert 1.5 < tr.t[i] < 3.0
    # Positive roll, so f_y reads about -g at the peak (paper Fig. 3).
    assert roll[i] > 0.0 and tr.f_frd[0, i, 1] < -0.8 * G
    assert np.all(np.abs(roll[tr.t >= 5.0]) < 5.0)
    # Without fins or autopilot the roll rate is large (paper Fig. 4, p).
    assert np.abs(tr.omega_frd[0, :, 0]).max() > 100.0 * DEG


def test_pitch_and_yaw_wobble_then_settle(default_run):
    """Check a few degrees of pitch/yaw wobble that settles after 4-5 s."""
    tr = default_run
    early, late = tr.t < 5.0, tr.t >= 5.0
    for axis in (1, 2):
        angle = tr.euler[0, :, axis] / DEG
        assert 1.0 < np.abs(angle[early]).max() < 10.0, axis
        assert np.abs(angle[late]).max() < 0.5, axis


def test_steady_cruise_passes_the_papers_gates(default_run):
    """Check the paper's stabilisation gates: |f| - g within 0.3 %, |omega| < 0.1 rad/s."""
    tr = default_run
    f_norm_err = np.abs(np.linalg.norm(tr.f_frd[0], axis=-1) - G) / G
    w_norm = np.linalg.norm(tr.omega_frd[0], axis=-1)
    # The transient fails both gates ...
    assert f_norm_err[tr.t < 4.0].max() > 0.1
    assert w_norm[tr.t < 4.0].max() > 1.0
    # ... and cruise passes them: |f| = g within 0.3 % after about 6 s, |omega| < 0.1 rad/s.
    assert 3.5 < _last_violation(tr, w_norm >= 0.1) < 5.0
    assert 4.5 < _last_violation(tr, f_norm_err >= 0.003) < 6.5
    assert f_norm_err[tr.t >= 7.0].max() < 0.002
    assert w_norm[tr.t >= 6.0].max() < 0.02
    assert np.abs(tr.euler[0, tr.t >= 8.0, 0]).max() < 1.0 * DEG


def test_specific_force_uses_the_model_derivatives(default_run):
    """Check f = v_dot + omega x v - R^T g with the model derivatives."""
    tr = default_run
    q, v, w = tr.q_ned_frd[0], tr.v_frd[0], tr.omega_frd[0]
    g_frd = np.einsum('sji,j->si', frames.quat_to_matrix(q), np.array([0.0, 0.0, G]))
    f = tr.v_dot_frd[0] + np.cross(w, v) - g_frd
    assert np.allclose(tr.f_frd[0], f, atol=1e-12)
    # The stored derivatives agree with central differences where the motion is smooth.
    smooth = _window(tr, 3.0, 19.9)
    dv = np.gradient(v, tr.t, axis=0)
    dw = np.gradient(w, tr.t, axis=0)
    assert np.abs(dv[smooth] - tr.v_dot_frd[0, smooth]).max() < 5e-3
    assert np.abs(dw[smooth] - tr.omega_dot_frd[0, smooth]).max() < 5e-2
    assert np.abs(tr.omega_dot_frd[0, :, 0]).max() > 5.0  # a real roll acceleration


def test_decimation_does_not_change_the_dynamics():
    """Check that the IMU rate only decimates, the dynamics are identical."""
    sc = vehicle.ScenarioParams(duration=2.5)
    args = (vehicle.VehicleParams(), sc, vehicle.AutopilotParams())
    a = vehicle.simulate(*args, rate_hz=100.0)
    b = vehicle.simulate(*args, rate_hz=200.0)
    assert b.t.size == 501 and np.allclose(b.t[::2], a.t)
    assert np.allclose(b.f_frd[:, ::2], a.f_frd, rtol=0.0, atol=1e-12)
    assert np.allclose(b.q_ned_frd[:, ::2], a.q_ned_frd, rtol=0.0, atol=1e-12)


# --- Physics sanity ---------------------------------------------------------------------------

def test_at_rest_level_and_neutral_nothing_moves_and_f_is_minus_g():
    """Check a level, neutral vehicle at rest: nothing moves and f = (0, 0, -g)."""
    tr = vehicle.simulate(vehicle.VehicleParams(), _quiet_scenario(), vehicle.AutopilotParams())
    assert np.allclose(tr.f_frd, [0.0, 0.0, -G], atol=1e-12)
    assert np.allclose(tr.v_frd, 0.0, atol=1e-15) and np.allclose(tr.omega_frd, 0.0, atol=1e-15)
    assert np.allclose(tr.euler, 0.0, atol=1e-15)
    assert np.allclose(tr.p_ned, [0.0, 0.0, 20.0], atol=1e-12)


def test_a_tilted_vehicle_at_rest_reads_the_tilted_gravity():
    """Check f = (g s_theta, -g c_theta s_phi, -g c_theta c_phi) at rest."""
    vp = vehicle.VehicleParams(z_g=0.0)  # no pendulum: any attitude is an equilibrium
    sc = _quiet_scenario(tube_roll_deg=30.0, tube_pitch_deg=20.0, tube_yaw_deg=-70.0)
    tr = vehicle.simulate(vp, sc, vehicle.AutopilotParams())
    phi, theta = 30.0 * DEG, 20.0 * DEG
    expected = G * np.array([np.sin(theta), -np.cos(theta) * np.sin(phi),
                             -np.cos(theta) * np.cos(phi)])
    assert np.allclose(tr.f_frd, expected, atol=1e-12)
    assert np.allclose(tr.euler[0, -1], [phi, theta, -70.0 * DEG], atol=1e-12)


def test_a_constant_body_rate_integrates_the_quaternion_exactly():
    """Check the attitude against q0 * exp(omega t) for a constant rate."""
    # Isotropic inertia and no forces: any constant rate is a solution of Euler's equations.
    vp = _quiet_vehicle(z_g=0.0, ixx=42.0, iyy=42.0, izz=42.0, k_pdot=-28.0)
    rate = np.array([30.0, -20.0, 45.0])
    sc = _quiet_scenario(tipoff_roll_rate_dps=rate[0], tipoff_pitch_rate_dps=rate[1],
                         tipoff_yaw_rate_dps=rate[2], tube_pitch_deg=10.0, tube_yaw_deg=50.0)
    tr = vehicle.simulate(vp, sc, vehicle.AutopilotParams())
    assert np.allclose(tr.omega_frd, rate * DEG, rtol=0.0, atol=1e-13)
    q0 = frames.euler_to_quat(np.array([0.0, 10.0, 50.0]) * DEG)
    exact = frames.quat_multiply(q0, frames.quat_from_rotvec(tr.t[:, None] * rate * DEG))
    assert np.abs(tr.q_ned_frd[0] - exact).max() < 1e-11


def _energy(vp, sc):
    """Return the kinetic and potential energy (S,) J of a one-run simulation."""
    tr = vehicle.simulate(vp, sc, vehicle.AutopilotParams())
    nu = np.concatenate([tr.v_frd[0], tr.omega_frd[0]], axis=-1)
    kinetic = 0.5 * np.einsum('si,ij,sj->s', nu, vehicle_model.mass_matrix(vp), nu)
    r22 = frames.quat_to_matrix(tr.q_ned_frd[0])[:, 2, 2]
    return kinetic, -vp.mass * vp.gravity * vp.z_g * r22


def test_energy_is_conserved_without_dissipation():
    """Check that the Coriolis and restoring terms conserve energy."""
    # Full added-mass Coriolis (Munk moment kept) is workless; so is the rigid-body part with
    # its CG offset.  The CG pendulum exchanges kinetic and potential energy.
    sc = _quiet_scenario(launch_speed=0.5, tipoff_roll_rate_dps=90.0,
                         tipoff_pitch_rate_dps=10.0, tipoff_yaw_rate_dps=-15.0,
                         tube_roll_deg=20.0, duration=3.0)
    kinetic, potential = _energy(_quiet_vehicle(munk_moment_scale=1.0, z_g=0.02), sc)
    assert np.ptp(kinetic) > 0.1 * kinetic.max()  # energy really moves around
    assert np.ptp(kinetic + potential) < 1e-9 * kinetic.max()
    # Fossen's zeroed Munk moment is not energy conserving (the reason he warns about it).
    kinetic, potential = _energy(_quiet_vehicle(munk_moment_scale=0.0, z_g=0.02), sc)
    assert np.ptp(kinetic + potential) > 1e-3 * kinetic.max()


def test_mirror_symmetry_of_the_propeller_handedness():
    """Mirror about the x-z plane: phi, psi, p, r, f_y change sign; theta, q, f_x, f_z do not."""
    sc = vehicle.ScenarioParams(duration=3.0)
    ap = vehicle.AutopilotParams()
    vp = vehicle.VehicleParams()
    a = vehicle.simulate(vp, sc, ap)
    b = vehicle.simulate(dataclasses.replace(vp, prop_handedness=-vp.prop_handedness),
                         dataclasses.replace(sc, tipoff_yaw_rate_dps=-sc.tipoff_yaw_rate_dps,
                                             cover_impulse_yaw=-sc.cover_impulse_yaw), ap)
    flip = np.array([-1.0, 1.0, -1.0])
    assert np.allclose(b.euler, a.euler * flip, atol=1e-9)
    assert np.allclose(b.omega_frd, a.omega_frd * flip, atol=1e-9)
    assert np.allclose(b.f_frd, a.f_frd * np.array([1.0, -1.0, 1.0]), atol=1e-8)
    assert np.abs(a.euler[0, :, 0]).max() > 1.0  # the test is not trivially symmetric


def test_the_heading_of_the_tube_does_not_change_the_body_motion():
    """Check invariance to a rotation about the vertical."""
    sc = vehicle.ScenarioParams(duration=3.0)
    args = (vehicle.VehicleParams(), vehicle.AutopilotParams())
    a = vehicle.simulate(args[0], sc, args[1])
    b = vehicle.simulate(args[0], dataclasses.replace(sc, tube_yaw_deg=140.0), args[1])
    assert np.allclose(b.f_frd, a.f_frd, atol=1e-9)
    assert np.allclose(b.omega_frd, a.omega_frd, atol=1e-9)
    assert np.allclose(b.euler[..., :2], a.euler[..., :2], atol=1e-9)
    assert np.allclose(frames.wrap_angle(b.euler[..., 2] - a.euler[..., 2] - 140.0 * DEG), 0.0,
                       atol=1e-9)


# --- Batching and Monte Carlo -----------------------------------------------------------------

def test_a_batch_equals_the_single_runs():
    """Check that dispersed runs in one batch equal the same runs flown alone."""
    vp, ap = vehicle.VehicleParams(), vehicle.AutopilotParams()
    sc = vehicle.ScenarioParams(duration=2.5, sigma_prop_torque_scale=0.0)
    batch = vehicle.simulate(vp, sc, ap, runs=3, rng=np.random.default_rng(11), disperse=True)
    assert batch.runs == 3
    launch = batch.launch
    assert np.ptp(launch['launch_speed']) > 0.0
    for i in range(3):
        sc_i = dataclasses.replace(
            sc, launch_speed=float(launch['launch_speed'][i]),
            tipoff_roll_rate_dps=float(launch['tipoff_roll_rate'][i] / DEG),
            tipoff_pitch_rate_dps=float(launch['tipoff_pitch_rate'][i] / DEG),
            tipoff_yaw_rate_dps=float(launch['tipoff_yaw_rate'][i] / DEG),
            cover_separation_time=float(launch['cover_time'][i]),
            cover_impulse_pitch=float(launch['cover_impulse_pitch'][i]),
            cover_impulse_yaw=float(launch['cover_impulse_yaw'][i]))
        single = vehicle.simulate(vp, sc_i, ap)
        for name in ('q_ned_frd', 'v_frd', 'omega_frd', 'f_frd', 'p_ned', 'fins'):
            assert np.allclose(getattr(batch, name)[i], getattr(single, name)[0],
                               rtol=1e-9, atol=1e-9), (i, name)


def test_identical_runs_in_a_batch_are_identical():
    """Check that undispersed runs in a batch equal a single run."""
    sc = vehicle.ScenarioParams(duration=2.0)
    args = (vehicle.VehicleParams(), sc, vehicle.AutopilotParams())
    one = vehicle.simulate(*args)
    many = vehicle.simulate(*args, runs=4, rng=np.random.default_rng(0), disperse=False)
    assert many.f_frd.shape == (4,) + one.f_frd.shape[1:]
    assert np.allclose(many.f_frd, one.f_frd, rtol=0.0, atol=1e-12)
    assert np.allclose(many.q_ned_frd, one.q_ned_frd, rtol=0.0, atol=1e-12)


def test_each_run_of_a_batch_is_flown_alone_to_the_bit():
    """Check: a run's samples do not depend on the other runs of its batch."""
    vp, ap = vehicle.VehicleParams(), vehicle.AutopilotParams()
    sc = vehicle.ScenarioParams(duration=2.0)
    batch = vehicle.simulate(vp, sc, ap, runs=3, rng=np.random.default_rng(4), disperse=True)
    alone = vehicle.simulate(vp, sc, ap, runs=1, rng=np.random.default_rng(4), disperse=True)
    assert not np.array_equal(batch.q_ned_frd[0], batch.q_ned_frd[1])
    for name in ('q_ned_frd', 'v_frd', 'omega_frd', 'v_dot_frd', 'f_frd', 'p_ned', 'fins'):
        assert getattr(batch, name)[0].tobytes() == getattr(alone, name)[0].tobytes(), name


def test_dispersions_are_reproducible_and_change_the_trajectory():
    """Check seeded dispersions: same seed identical, and they change the motion."""
    sc = vehicle.ScenarioParams(duration=3.0)
    args = (vehicle.VehicleParams(), sc, vehicle.AutopilotParams())
    a = vehicle.simulate(*args, runs=4, rng=np.random.default_rng(42), disperse=True)
    b = vehicle.simulate(*args, runs=4, rng=np.random.default_rng(42), disperse=True)
    c = vehicle.simulate(*args, runs=4, rng=np.random.default_rng(43), disperse=True)
    nominal = vehicle.simulate(*args)
    for name in ('q_ned_frd', 'f_frd', 'omega_frd', 'omega_dot_frd', 'p_ned'):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.events['cover_separation'], b.events['cover_separation'])
    assert not np.allclose(a.f_frd, c.f_frd)
    assert np.abs(a.euler - nominal.euler).max() > 1.0 * DEG
    assert np.ptp(a.euler[:, :, 0].max(axis=1)) > 1.0 * DEG  # runs differ from each other
    assert np.ptp(a.events['cover_separation']) > 0.0


# --- Configuration ----------------------------------------------------------------------------

def test_bad_parameters_raise_config_error_naming_them():
    """Check that bad values raise ConfigError naming the parameter."""
    with pytest.raises(ConfigError, match="'vehicle.mass'"):
        vehicle.VehicleParams(mass=-1.0)
    with pytest.raises(ConfigError, match="'vehicle.mass'"):
        vehicle.load_config({'vehicle.mass': -1.0})
    with pytest.raises(ConfigError, match="'vehicle.prop_handedness'"):
        vehicle.VehicleParams(prop_handedness=0)
    with pytest.raises(ConfigError, match="'scenario.dt'"):
        vehicle.ScenarioParams(dt=0.0)
    with pytest.raises(ConfigError, match="unknown parameter 'autopilot.gain'"):
        vehicle.load_config({'autopilot.gain': 1.0})
    args = (vehicle.VehicleParams(), vehicle.ScenarioParams(duration=1.0),
            vehicle.AutopilotParams())
    with pytest.raises(ConfigError, match="'rate_hz'"):
        vehicle.simulate(*args, rate_hz=300.0)  # 1 / (300 * 0.001) is not an integer
    with pytest.raises(ConfigError, match="'rate_hz'"):
        vehicle.simulate(*args, rate_hz=-100.0)
    with pytest.raises(ConfigError, match="'rate_hz'"):
        vehicle.simulate(args[0], vehicle.ScenarioParams(duration=1.005), args[2])
    with pytest.raises(ConfigError, match="'autopilot.rate_hz'"):
        vehicle.simulate(args[0], args[1], vehicle.AutopilotParams(rate_hz=300.0))
    with pytest.raises(ConfigError, match="'runs'"):
        vehicle.simulate(*args, runs=0)
    with pytest.raises(ConfigError, match='rng'):
        vehicle.simulate(*args, runs=2, disperse=True)


def test_the_parameter_file_holds_the_defaults():
    """Check that config/launch_sim.yaml holds exactly the dataclass defaults."""
    flat = load_parameter_file(CONFIG, 'launch_sim')
    veh, scen, ap = vehicle.load_config(flat)
    assert veh == vehicle.VehicleParams()
    assert scen == vehicle.ScenarioParams()
    assert ap == vehicle.AutopilotParams()
    for cls, prefix in ((vehicle.VehicleParams, 'vehicle.'),
                        (vehicle.ScenarioParams, 'scenario.'),
                        (vehicle.AutopilotParams, 'autopilot.')):
        names = {f.name for f in dataclasses.fields(cls)}
        in_file = {k[len(prefix):] for k in flat if k.startswith(prefix)}
        assert in_file == names, prefix
        for f in dataclasses.fields(cls):
            assert f.metadata['unit'] is not None and f.metadata['source'], prefix + f.name


def test_autopilot_gains_follow_the_pole_placement_rule():
    """Check Kp = M w^2, Kd = 2 zeta w M, Ki = Kp w / ratio."""
    vp, ap = vehicle.VehicleParams(), vehicle.AutopilotParams()
    gains = vehicle_model.autopilot_gains(vp, ap)
    m44 = vp.ixx + vp.mass * vp.z_g ** 2 - vp.k_pdot
    assert gains[0, 0] == pytest.approx(m44 * ap.roll_omega ** 2)
    assert gains[0, 1] == pytest.approx(2.0 * ap.roll_zeta * ap.roll_omega * m44)
    assert gains[0, 2] == pytest.approx(gains[0, 0] * ap.roll_omega / ap.integral_ratio)
    m55 = vp.iyy + vp.mass * vp.z_g ** 2 - vp.m_qdot
    assert gains[1, 0] == pytest.approx(m55 * ap.pitch_omega ** 2)
