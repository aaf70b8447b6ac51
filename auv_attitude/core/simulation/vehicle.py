# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
6-DOF launch-phase dynamics of a tube-launched decoy AUV, with events and autopilot.

The model follows Fossen's REMUS 100 / torpedo structure (Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, and ``remus100.m`` of his MSS toolbox)::

    M nu_dot + C_RB(nu) nu + C_A(nu) nu + D(nu) nu + g(q) = tau_prop + tau_fins + tau_cover

Frames and units: world NED, body FRD with its origin CO at the centre of buoyancy, the centre
of gravity ``z_g`` below it; state in SI; attitude the xyzw quaternion ``q_ned_frd``
(body-to-world).  Terms:

- rigid body about CO (parallel-axis inertia, CG offset coupling) and diagonal added mass
  (Lamb's k-factors); the added-mass Coriolis forces are kept, the destabilising Munk moment is
  scaled by ``munk_moment_scale`` (0, as Fossen zeroes it, by default);
- axial quadratic drag, linear hull lift at CO, strip-theory cross-flow drag (which also damps
  pitch and yaw rates), linear plus quadratic roll damping;
- four cruciform fins with lift from the LOCAL inflow ``v + omega x r_fin`` (so the fins damp
  p, q and r), a lift cap at the stall angle, induced drag, first-order actuator lag with angle
  and rate limits; the fins are stowed (no force) until deployment;
- a propeller (linearised Wageningen K_T, K_Q with the windmilling branch clamped) with a
  first-order spin-up lag; the hull takes the reaction of the motor torque (hydrodynamic torque
  plus rotor spin-up) and the rotor's gyroscopic moment;
- the tail cover, a drogue-like drag and a moment impulse during its separation window;
- neutral (or configurable) buoyancy with the CG below CB giving the roll/pitch pendulum.

The roll, pitch and yaw autopilot (pole placement as in MSS, propeller-torque feed-forward,
conditional-integration anti-windup, pitch/yaw commands de-rotated by roll) is switched on at
``ScenarioParams.autopilot_enable_time``; before that the fins are held at zero.

The integration is compiled by numba (on-disk cache; ``NUMBA_DISABLE_JIT=1`` runs the same
source as plain Python): :func:`_fly` advances each run with fixed-step RK4 in scalar
arithmetic, one run after the other (the runs are independent), and writes the outputs with a
leading run axis ``(R, S, ...)``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, from_mapping, param, validate
import numba
import numpy as np

DEG = math.pi / 180.0  # rad per degree
TWO_PI = 2.0 * math.pi

_ASSUMED = 'assumed'
_REMUS = 'Fossen remus100 (MSS toolbox)'
_LAMB = "Lamb's k-factors (prolate spheroid)"
_PRESTERO = 'Prestero REMUS (MIT thesis 2001)'

# Fin roll positions: fin i sits at angle gamma_i = i * 90 deg about +x, measured from the top
# (-z); its radial unit vector is (0, sin g, -cos g) and its lift normal (0, cos g, sin g), so
# the fins are 0 = top, 1 = starboard, 2 = bottom, 3 = port.
_FIN_GAMMA = np.arange(4) * (0.5 * math.pi)
_FIN_COS = np.round(np.cos(_FIN_GAMMA), 12)
_FIN_SIN = np.round(np.sin(_FIN_GAMMA), 12)

# Order of the Monte Carlo draws (columns of one standard-normal (R, 8) matrix).
_DRAWS = ('launch_speed', 'tipoff_roll_rate', 'tipoff_pitch_rate', 'tipoff_yaw_rate',
          'cover_time', 'prop_torque_scale', 'cover_impulse_pitch', 'cover_impulse_yaw')


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """
    Hull, mass, hydrodynamic, fin and propeller parameters of the decoy (SI units).

    Defaults: an assumed 2.5 m x 0.25 m decoy, with Fossen's REMUS 100 structure and
    propeller coefficients.  Hydrodynamic coefficients use Fossen's sign convention (damping
    and added-mass derivatives are negative).
    """

    length: float = param(2.5, unit='m', low=0.5, high=10.0, source=_ASSUMED + ': scenario sizing',
                          description='hull length L')
    diameter: float = param(0.25, unit='m', low=0.05, high=1.0,
                            source=_ASSUMED + ': scenario sizing', description='hull diameter D')
    mass: float = param(100.0, unit='kg', low=1.0, high=5000.0,
                        source=_ASSUMED + ' near-neutral, rho*0.8*pi*D^2*L/4',
                        description='vehicle mass m')
    buoyancy_ratio: float = param(1.0, unit='', low=0.9, high=1.1,
                                  source=_ASSUMED + ' W = B (neutral)',
                                  description='buoyancy over weight B/W')
    z_g: float = param(0.01, unit='m', low=0.0, high=0.1, source=_ASSUMED + ' REMUS 0.02',
                       description='centre of gravity below the body origin (centre of '
                                   'buoyancy), FRD z')
    ixx: float = param(0.78, unit='kg m^2', low=1e-3, high=1e3,
                       source=_ASSUMED + ' solid cylinder 0.5*m*r^2',
                       description='roll inertia about the CG')
    iyy: float = param(42.0, unit='kg m^2', low=1e-3, high=1e5,
                       source=_ASSUMED + ' 0.8*m*(3r^2+L^2)/12',
                       description='pitch inertia about the CG')
    izz: float = param(42.0, unit='kg m^2', low=1e-3, high=1e5,
                       source=_ASSUMED + ' 0.8*m*(3r^2+L^2)/12',
                       description='yaw inertia about the CG')
    x_udot: float = param(-2.1, unit='kg', low=-1e4, high=0.0,
                          source=_LAMB + ' k1 = 0.0207 at L/D = 10',
                          description='surge added mass X_udot')
    y_vdot: float = param(-96.0, unit='kg', low=-1e5, high=0.0,
                          source=_LAMB + ' k2 = 0.960',
                          description='sway and heave added mass Y_vdot = Z_wdot')
    m_qdot: float = param(-28.0, unit='kg m^2', low=-1e5, high=0.0,
                          source=_LAMB + " k' = 0.8835",
                          description='pitch and yaw added inertia M_qdot = N_rdot')
    k_pdot: float = param(-0.23, unit='kg m^2', low=-1e3, high=0.0,
                          source=_REMUS + ' r44 = 0.3 * Ixx',
                          description='roll added inertia K_pdot')
    munk_moment_scale: float = param(0.0, unit='', low=0.0, high=1.0,
                                     source=_REMUS + ' zeroes the Munk moment',
                                     description='fraction of the added-mass Munk moment kept')
    axial_drag_coefficient: float = param(0.2, unit='', low=0.0, high=2.0,
                                          source=_PRESTERO + ' cdu = 0.2 (range 0.1-0.42)',
                                          description='axial drag coefficient on the frontal '
                                                      'area pi*D^2/4')
    hull_lift_slope: float = param(0.224, unit='1/rad', low=0.0, high=5.0,
                                   source=_REMUS + ' CL_alpha = pi*AR/(1+sqrt(1+(AR/2)^2)), '
                                                   'AR = D^2/S',
                                   description='hull lift slope on S = 0.7*L*D, acting at CO')
    crossflow_drag_coefficient: float = param(1.1, unit='', low=0.0, high=3.0,
                                              source=_REMUS + ' Hoerner 2-D cylinder',
                                              description='strip-theory cross-flow drag '
                                                          'coefficient on D per unit length')
    crossflow_strips: int = param(20, unit='', low=2, high=200, source=_REMUS,
                                  description='number of strips of the cross-flow integral')
    roll_linear_damping: float = param(-0.5, unit='N m s', low=-100.0, high=0.0,
                                       source=_ASSUMED + ' bare hull, low so the unfinned '
                                                         'roll passes 100 deg (paper Fig. 2);'
                                                         ' Fossen zeta = 0.3 would give -1.9',
                                       description='linear roll damping K_p of the bare hull')
    roll_quadratic_damping: float = param(-0.3, unit='N m s^2', low=-100.0, high=0.0,
                                          source=_ASSUMED + ' Prestero REMUS -0.13',
                                          description='quadratic roll damping K_p|p|')
    fin_area: float = param(0.008, unit='m^2', low=0.0, high=1.0, source=_ASSUMED,
                            description='planform area of one fin')
    fin_lift_slope: float = param(3.0, unit='1/rad', low=0.0, high=10.0,
                                  source='after ' + _PRESTERO + ' 3.12',
                                  description='fin lift-curve slope CL_alpha')
    fin_radius: float = param(0.17, unit='m', low=0.0, high=1.0, source=_ASSUMED,
                              description='radial distance of the fin centre of pressure')
    fin_x: float = param(-1.15, unit='m', low=-10.0, high=0.0, source=_ASSUMED,
                         description='axial position of the fins, FRD x from CO')
    fin_max_angle_deg: float = param(15.0, unit='deg', low=1.0, high=45.0, source=_REMUS,
                                     description='fin deflection limit')
    fin_max_rate_deg: float = param(100.0, unit='deg/s', low=1.0, high=2000.0, source=_ASSUMED,
                                    description='fin deflection rate limit')
    fin_time_constant: float = param(0.1, unit='s', low=1e-3, high=2.0, source=_REMUS,
                                     description='fin actuator first-order time constant')
    fin_stall_angle_deg: float = param(20.0, unit='deg', low=1.0, high=60.0,
                                       source='assumed, typical low-AR fin',
                                       description='effective angle of attack at which the '
                                                   'fin lift is capped')
    prop_diameter: float = param(0.18, unit='m', low=0.01, high=2.0,
                                 source=_ASSUMED + ' REMUS 0.14 scaled',
                                 description='propeller diameter D_p')
    prop_kt0: float = param(0.4566, unit='', low=0.0, high=2.0,
                            source=_REMUS + ' Wageningen B3-0.718, P/D = 1',
                            description='thrust coefficient K_T at J = 0')
    prop_kq0: float = param(0.0700, unit='', low=0.0, high=1.0,
                            source=_REMUS + ' Wageningen B3-0.718, P/D = 1',
                            description='torque coefficient K_Q at J = 0')
    prop_kt_jmax: float = param(0.1798, unit='', low=-1.0, high=2.0, source=_REMUS,
                                description='thrust coefficient K_T at J = J_max')
    prop_kq_jmax: float = param(0.0312, unit='', low=-1.0, high=1.0, source=_REMUS,
                                description='torque coefficient K_Q at J = J_max')
    prop_jmax: float = param(0.6632, unit='', low=0.01, high=3.0, source=_REMUS,
                             description='advance ratio of the second linearisation point')
    prop_kt_min: float = param(-0.05, unit='', low=-1.0, high=0.0,
                               source='assumed: bounded windmilling drag',
                               description='lower clamp of K_T (windmilling at high J)')
    prop_kq_min: float = param(-0.01, unit='', low=-1.0, high=0.0,
                               source='assumed: bounded windmilling torque',
                               description='lower clamp of K_Q (windmilling at high J)')
    prop_wake_fraction: float = param(0.056, unit='', low=0.0, high=0.9,
                                      source=_REMUS + ' V_a = 0.944 U',
                                      description='wake fraction w, V_a = (1 - w) u')
    prop_thrust_deduction: float = param(0.1, unit='', low=0.0, high=0.9, source=_REMUS,
                                         description='thrust deduction t, X = (1 - t) T')
    prop_max_rps: float = param(70.0, unit='rev/s', low=0.0, high=500.0,
                                source=_ASSUMED + ' 4200 rpm, about 10 kW',
                                description='commanded propeller speed after motor start')
    prop_time_constant: float = param(0.5, unit='s', low=0.01, high=10.0,
                                      source=_ASSUMED + ' REMUS 1.0 s, torpedo 0.1 s',
                                      description='spin-up lag T_n, n_dot = (n_cmd - n) / T_n')
    prop_rotor_inertia: float = param(4e-3, unit='kg m^2', low=0.0, high=1.0, source=_ASSUMED,
                                      description='rotor (motor + propeller) inertia about x')
    prop_handedness: int = param(-1, unit='', low=-1, high=1,
                                 source='assumed; -1 spins about -x so the hull rolls '
                                        'positive and f_y reads about -g, as paper Fig. 3',
                                 description='propeller spin direction s_prop (+1 about +x, '
                                             '-1 about -x)')
    cover_drag_coefficient: float = param(1.2, unit='', low=0.0, high=5.0,
                                          source=_ASSUMED + ' disk/cup-like drogue; sets the '
                                                            'paper Fig. 3 dip near 1 s',
                                          description='tail-cover drag coefficient while it '
                                                      'separates')
    cover_area: float = param(0.0491, unit='m^2', low=0.0, high=2.0,
                              source=_ASSUMED + ' the frontal area pi*D^2/4',
                              description='reference area of the tail-cover drag')
    water_density: float = param(1025.0, unit='kg/m^3', low=990.0, high=1050.0,
                                 source='sea water', description='water density rho')
    gravity: float = param(9.80665, unit='m/s^2', low=9.7, high=9.9,
                           source='standard gravity (same g as the IMU model)',
                           description='gravitational acceleration g')

    def __post_init__(self) -> None:
        """Validate ranges and the propeller handedness."""
        validate(self, prefix='vehicle.')
        if self.prop_handedness not in (-1, 1):
            raise ConfigError(f"parameter 'vehicle.prop_handedness': expected +1 or -1, "
                              f'got {self.prop_handedness!r}')


@dataclasses.dataclass(frozen=True)
class ScenarioParams:
    """
    Launch scenario: tube exit state, event times, duration, step and Monte Carlo dispersions.

    Time 0 is the tube exit, which is also IMU power-on: the ejection impulse is never in the
    data.  Dispersions are 1-sigma normal and apply only when ``simulate(disperse=True)``.
    """

    launch_speed: float = param(10.0, unit='m/s', low=0.0, high=30.0,
                                source=_ASSUMED + ' u0 = 10 m/s (tune over 6-15)',
                                description='forward speed at tube exit (body x)')
    launch_depth: float = param(20.0, unit='m', low=0.0, high=1000.0, source='assumed',
                                description='depth of the tube exit (NED z)')
    tube_roll_deg: float = param(0.0, unit='deg', low=-180.0, high=180.0, source='assumed',
                                 description='roll at tube exit')
    tube_pitch_deg: float = param(0.0, unit='deg', low=-60.0, high=60.0,
                                  source='assumed, horizontal tube',
                                  description='pitch (elevation) at tube exit')
    tube_yaw_deg: float = param(0.0, unit='deg', low=-180.0, high=180.0, source='assumed',
                                description='yaw (heading) at tube exit')
    tipoff_roll_rate_dps: float = param(0.0, unit='deg/s', low=-360.0, high=360.0,
                                        source=_ASSUMED + ' p0 = 0',
                                        description='roll rate at tube exit')
    tipoff_pitch_rate_dps: float = param(3.0, unit='deg/s', low=-360.0, high=360.0,
                                         source=_ASSUMED + ' 1-sigma 3 deg/s; a nominal tip-off'
                                                           ' gives the pitch wobble',
                                         description='pitch rate at tube exit')
    tipoff_yaw_rate_dps: float = param(-3.0, unit='deg/s', low=-360.0, high=360.0,
                                       source=_ASSUMED + ' 1-sigma 3 deg/s; a nominal tip-off '
                                                         'gives the yaw wobble',
                                       description='yaw rate at tube exit')
    motor_start_time: float = param(0.3, unit='s', low=0.0, high=1000.0, source=_ASSUMED,
                                    description='time the motor is commanded to full speed')
    cover_separation_time: float = param(1.0, unit='s', low=0.0, high=1000.0,
                                         source=_ASSUMED + ' paper: about 1 s',
                                         description='start of the tail-cover separation')
    cover_separation_duration: float = param(0.08, unit='s', low=0.0, high=1.0,
                                             source=_ASSUMED,
                                             description='time the separating cover drags')
    cover_impulse_pitch: float = param(1.0, unit='N m s', low=-100.0, high=100.0,
                                       source=_ASSUMED + ' 1-3 N m s',
                                       description='pitch moment impulse of the separation')
    cover_impulse_yaw: float = param(-1.0, unit='N m s', low=-100.0, high=100.0,
                                     source=_ASSUMED + ' 1-3 N m s',
                                     description='yaw moment impulse of the separation')
    fin_deploy_time: float = param(1.0, unit='s', low=0.0, high=1000.0,
                                   source=_ASSUMED + ' at cover separation; no fin damping '
                                                     'before it (the roll transient)',
                                   description='time the fins deploy (stowed: no force)')
    autopilot_enable_time: float = param(2.0, unit='s', low=0.0, high=1000.0,
                                         source=_ASSUMED + ' late roll control gives the '
                                                           '>100 deg roll of paper Fig. 2',
                                         description='time the autopilot takes the fins')
    duration: float = param(20.0, unit='s', low=0.01, high=3600.0,
                            source='paper: 20 s after launch',
                            description='simulated time from tube exit')
    dt: float = param(0.001, unit='s', low=1e-5, high=0.05,
                      source='design: RK4 at 1 ms',
                      description='fixed RK4 step of the dynamics')
    sigma_launch_speed: float = param(0.5, unit='m/s', low=0.0, high=10.0, source='assumed',
                                      description='1-sigma dispersion of the launch speed')
    sigma_tipoff_rate_dps: float = param(3.0, unit='deg/s', low=0.0, high=100.0,
                                         source=_ASSUMED + ' N(0, 3 deg/s)',
                                         description='1-sigma dispersion of each tip-off rate')
    sigma_cover_time: float = param(0.05, unit='s', low=0.0, high=1.0,
                                    source=_ASSUMED + ' t_sep 1.0 +- 0.05 s',
                                    description='1-sigma dispersion of the cover separation '
                                                'time')
    sigma_prop_torque_scale: float = param(0.1, unit='', low=0.0, high=0.5, source='assumed',
                                           description='1-sigma relative dispersion of the '
                                                       'propeller torque (not known to the '
                                                       'autopilot feed-forward)')
    sigma_cover_impulse: float = param(1.0, unit='N m s', low=0.0, high=100.0,
                                       source=_ASSUMED + ' N(0, (1-3 N m s)^2)',
                                       description='1-sigma dispersion of each cover moment '
                                                   'impulse')

    def __post_init__(self) -> None:
        """Validate ranges."""
        validate(self, prefix='scenario.')


@dataclasses.dataclass(frozen=True)
class AutopilotParams:
    """
    Roll, pitch and yaw autopilot, designed by pole placement as in MSS ``SIMremus100``.

    Per axis with total inertia M (rigid body plus added mass): ``Kp = M w^2``,
    ``Kd = 2 zeta w M``, ``Ki = Kp w / integral_ratio``; gains are moments per rad, turned into
    fin angles by the fin moment per rad at the current speed (gain scheduling on u^2).  The
    natural fin damping adds to Kd.
    """

    roll_omega: float = param(6.0, unit='rad/s', low=0.1, high=50.0,
                              source='assumed: brings roll back within about 3 s of enable',
                              description='roll loop natural frequency w')
    roll_zeta: float = param(0.9, unit='', low=0.1, high=3.0, source=_ASSUMED + ': roll autopilot',
                             description='roll loop damping ratio')
    pitch_omega: float = param(4.0, unit='rad/s', low=0.05, high=20.0,
                               source='assumed: above 0.8-1.5 rad/s because the '
                                      'fin damping over-damps the loop; settles by 4-5 s',
                               description='pitch loop natural frequency w')
    pitch_zeta: float = param(0.8, unit='', low=0.1, high=3.0, source='MSS SIMremus100',
                              description='pitch loop damping ratio')
    yaw_omega: float = param(4.0, unit='rad/s', low=0.05, high=20.0,
                             source='assumed, as pitch',
                             description='yaw loop natural frequency w')
    yaw_zeta: float = param(0.8, unit='', low=0.1, high=3.0, source='MSS SIMremus100',
                            description='yaw loop damping ratio')
    integral_ratio: float = param(10.0, unit='', low=1.0, high=1000.0, source='MSS SIMremus100',
                                  description='Ki = Kp * w / integral_ratio')
    roll_integral_enable_deg: float = param(15.0, unit='deg', low=0.0, high=180.0,
                                            source=_ASSUMED + ': roll autopilot',
                                            description='integrate roll only while its error '
                                                        'is smaller (anti-windup)')
    pitch_yaw_integral_enable_deg: float = param(1.0, unit='deg', low=0.0, high=180.0,
                                                 source='assumed: no steady pitch/yaw load at '
                                                        'neutral buoyancy; keeps the transient '
                                                        'out of the integrators',
                                                 description='integrate pitch and yaw only '
                                                             'while their error is smaller')
    integral_limit: float = param(0.2, unit='rad s', low=0.0, high=10.0, source='assumed',
                                  description='clamp of each integrator state (anti-windup)')
    torque_feedforward_gain: float = param(1.0, unit='', low=0.0, high=2.0, source=_ASSUMED,
                                           description='gain of the model-based propeller '
                                                       'reaction-torque feed-forward')
    hold_tube_attitude: bool = param(True, unit='',
                                     source='assumed: hold the tube pitch and yaw',
                                     description='pitch and yaw references: the tube attitude '
                                                 '(true) or level at the tube yaw (false)')
    rate_hz: float = param(200.0, unit='Hz', low=1.0, high=10000.0,
                           source='assumed, typical digital autopilot loop',
                           description='autopilot update rate (commands held in between); '
                                       '1 / (rate_hz * scenario.dt) must be an integer')
    min_schedule_speed: float = param(2.0, unit='m/s', low=0.1, high=30.0, source='assumed',
                                      description='lowest speed used in the u^2 gain '
                                                  'scheduling')

    def __post_init__(self) -> None:
        """Validate ranges."""
        validate(self, prefix='autopilot.')


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """
    True motion of R launches sampled at the IMU rate, NED/FRD, SI units.

    ``t`` (S,) s from IMU power-on (tube exit) with ``t[k] = k / rate_hz`` for k = 0..K
    INCLUSIVE of ``duration`` (S = duration * rate_hz + 1).  Per run and sample:
    ``q_ned_frd`` (R, S, 4) xyzw; ``euler`` (R, S, 3) roll, pitch, yaw rad (ZYX);
    ``v_frd`` and ``v_dot_frd`` (R, S, 3) body velocity m/s and its derivative m/s^2;
    ``omega_frd`` (R, S, 3) rad/s and ``omega_dot_frd`` (R, S, 3) rad/s^2; ``f_frd``
    (R, S, 3) true specific force at the body origin m/s^2, ``v_dot + omega x v - R^T g``
    (a level vehicle at rest reads (0, 0, -g)); ``p_ned`` (R, S, 3) m; ``rps`` (R, S)
    propeller rev/s; ``fins`` (R, S, 4) fin angles rad (top, starboard, bottom, port);
    ``events`` name -> (R,) event times s (motor_start, cover_separation, cover_released,
    fin_deploy, autopilot_enable); ``launch`` name -> (R,) per-run launch values actually
    flown, SI (launch_speed m/s, tipoff_roll/pitch/yaw_rate rad/s, cover_time s,
    prop_torque_scale, cover_impulse_pitch/yaw N m s); ``gravity`` m/s^2 used for ``f_frd``.
    """

    t: np.ndarray
    q_ned_frd: np.ndarray
    euler: np.ndarray
    v_frd: np.ndarray
    v_dot_frd: np.ndarray
    omega_frd: np.ndarray
    omega_dot_frd: np.ndarray
    f_frd: np.ndarray
    p_ned: np.ndarray
    rps: np.ndarray
    fins: np.ndarray
    events: dict
    launch: dict
    rate_hz: float
    gravity: float

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.q_ned_frd.shape[0])


def load_config(flat: Mapping[str, Any]) -> tuple[VehicleParams, ScenarioParams,
                                                  AutopilotParams]:
    """
    Build the vehicle, scenario and autopilot configuration from flat dotted names.

    :param flat: e.g. ``{'vehicle.mass': 100.0, 'scenario.duration': 20.0}``; names outside
        ``vehicle.``, ``scenario.`` and ``autopilot.`` are ignored.
    :return: (vehicle, scenario, autopilot).
    :raises ConfigError: naming the offending parameter.
    """
    return (from_mapping(VehicleParams, flat, prefix='vehicle.'),
            from_mapping(ScenarioParams, flat, prefix='scenario.'),
            from_mapping(AutopilotParams, flat, prefix='autopilot.'))


def mass_matrix(vehicle: VehicleParams) -> np.ndarray:
    """
    Return the 6x6 rigid-body plus added-mass matrix about the body origin CO.

    :param vehicle: vehicle parameters.
    :return: (6, 6) kg, kg m, kg m^2, ordered (u, v, w, p, q, r), FRD.
    """
    m, zg = vehicle.mass, vehicle.z_g
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    # -m S(r_g) and m S(r_g) with r_g = (0, 0, z_g).
    mrb[0, 4] = mrb[4, 0] = m * zg
    mrb[1, 3] = mrb[3, 1] = -m * zg
    mrb[3:, 3:] = np.diag([vehicle.ixx + m * zg * zg, vehicle.iyy + m * zg * zg, vehicle.izz])
    added = -np.array([vehicle.x_udot, vehicle.y_vdot, vehicle.y_vdot,
                       vehicle.k_pdot, vehicle.m_qdot, vehicle.m_qdot])
    return mrb + np.diag(added)


def autopilot_gains(vehicle: VehicleParams, autopilot: AutopilotParams) -> np.ndarray:
    """
    Return the PID gains of the roll, pitch and yaw loops.

    :param vehicle: vehicle parameters (for the inertias).
    :param autopilot: autopilot parameters.
    :return: (3, 3) rows roll, pitch, yaw; columns Kp N m/rad, Kd N m s/rad, Ki N m/(rad s).
    """
    inertia = np.diag(mass_matrix(vehicle))[3:]
    omega = np.array([autopilot.roll_omega, autopilot.pitch_omega, autopilot.yaw_omega])
    zeta = np.array([autopilot.roll_zeta, autopilot.pitch_zeta, autopilot.yaw_zeta])
    kp = inertia * omega ** 2
    kd = 2.0 * zeta * omega * inertia
    ki = kp * omega / autopilot.integral_ratio
    return np.stack([kp, kd, ki], axis=-1)


# Names of the first ten state rows, for the term table of _Plant.
_Z = ('u', 'v', 'w', 'p', 'q', 'r', 'ex', 'ey', 'ez', 'ew')
_ZI = {name: i for i, name in enumerate(_Z)}
# Generalised-force rows.
_X, _Y, _ZF, _K, _M, _N = range(6)
# Feature rows (see _Plant): products z_a z_b of the first ten states, then the rest.
_F_SQ = 100       # nu_i |nu_i|, 6 rows
_F_LIN = 106      # nu_i, 6 rows
_F_THRUST = 112   # propeller thrust T, N
_F_TORQUE = 113   # motor torque on the rotor (hydrodynamic + spin-up), N m
_F_GYRO = 114     # n q, n r (rotor gyroscopic moment), 2 rows
_F_COVER = 116    # cover drag coefficient * u|u|, N
_F_COVER_M = 117  # cover moment (pitch, yaw), N m, 2 rows
_F_CROSS = 119    # cross-flow sums: sum(v_s |.|), sum(x v_s |.|), sum(w_s |.|), sum(x w_s |.|)
_F_FIN = 123      # |u| e_i per fin (lift / kf), 4 rows
_F_FIN_SQ = 127   # e_i^2 per fin (induced drag / kf), 4 rows
_NF = 131


# Scalar coefficients of the compiled step (_Plant.coef), by index.
_COEF = ('wake1', 't0', 't1', 'tmin', 'q0', 'q1', 'qmin', 'inv_tn', 'spin_h', 'tan_stall',
         'inv_tf', 'fin_rate', 'fin_max', 'kf', 'rf', 'xf', 's_prop', 'n_max', 'cover')
(_C_WAKE1, _C_T0, _C_T1, _C_TMIN, _C_Q0, _C_Q1, _C_QMIN, _C_INV_TN, _C_SPIN_H, _C_TAN_STALL,
 _C_INV_TF, _C_FIN_RATE, _C_FIN_MAX, _C_KF, _C_RF, _C_XF, _C_S_PROP, _C_N_MAX,
 _C_COVER) = range(len(_COEF))
# Autopilot vector: Kp, Kd, Ki (roll, pitch, yaw), integral enable rad (3), feed-forward gain,
# integral limit, lowest scheduling speed, pitch and yaw references rad, update period s.
_G_KP, _G_KD, _G_KI, _G_I_ENABLE = 0, 3, 6, 9
_G_FF, _G_I_LIMIT, _G_U_MIN, _G_THETA_REF, _G_PSI_REF, _G_DT = range(12, 18)
_N_G = 18
# Scenario vector: step s, launch depth m, motor start, fin deployment and autopilot times s.
_SC_DT, _SC_DEPTH, _SC_MOTOR, _SC_FINS, _SC_AUTOPILOT = range(5)
_N_SC = 5


class _Plant:
    """
    Precomputed coefficients of the state derivative :func:`_deriv` (state (NX,) of one run).

    The generalised force is linear in a feature vector: the products ``z_a z_b`` of velocity,
    rate and quaternion components (Coriolis, hull lift, restoring and quaternion kinematics
    are all bilinear in them), ``nu |nu|``, ``nu`` and a few nonlinear rows (propeller,
    cover, cross-flow strips, fins).  The term table in ``__init__`` writes each physical term
    once; the derivative is then one product ``A @ features`` with
    ``A = [M^-1 C; kinematics]`` (``a_mat``), taken over its non-zero entries (``products``,
    with the cross-flow sums and the fin inflow); ``coef`` holds the scalar coefficients.
    """

    NX = 15  # u v w p q r | qx qy qz qw | n | fin0..fin3

    def __init__(self, vp: VehicleParams) -> None:
        rho = vp.water_density
        weight = vp.mass * vp.gravity
        wb = weight * (1.0 - vp.buoyancy_ratio)  # net weight W - B
        zgw = vp.z_g * weight
        mzg = vp.mass * vp.z_g
        mmat = mass_matrix(vp)
        a_lin = -np.array([vp.x_udot, vp.y_vdot, vp.y_vdot])
        m11, m22, m33 = vp.mass + a_lin
        i44, i55, i66 = np.diag(mmat)[3:]
        frontal = 0.25 * math.pi * vp.diameter ** 2
        cl_hull = 0.5 * rho * 0.7 * vp.length * vp.diameter * vp.hull_lift_slope
        ns = vp.crossflow_strips
        dx = vp.length / ns
        xs = -0.5 * vp.length + dx * (np.arange(ns) + 0.5)
        cf = -0.5 * rho * vp.crossflow_drag_coefficient * vp.diameter * dx
        kf = 0.5 * rho * vp.fin_area * vp.fin_lift_slope
        rf, xf = vp.fin_radius, vp.fin_x
        s_prop = float(vp.prop_handedness)
        spin_h = TWO_PI * vp.prop_rotor_inertia  # rotor angular momentum per rev/s

        c = np.zeros((6, _NF))

        def quad(row: int, a: str, b: str, coef: float) -> None:
            i, j = sorted((_ZI[a], _ZI[b]))
            c[row, 10 * i + j] += coef

        # Axial drag, hull lift at CO, roll damping.
        c[_X, _F_SQ + 0] = -0.5 * rho * vp.axial_drag_coefficient * frontal
        quad(_Y, 'u', 'v', -cl_hull)
        quad(_ZF, 'u', 'w', -cl_hull)
        c[_K, _F_LIN + 3] = vp.roll_linear_damping
        c[_K, _F_SQ + 3] = vp.roll_quadratic_damping
        # Gravity direction in body axes g_b = R^T (0, 0, 1) for a unit quaternion:
        # (2(xz - yw), 2(yz + xw), w^2 + z^2 - x^2 - y^2).  Net weight at CO, weight moment
        # r_g x W g_b = z_g W (-g_by, g_bx, 0).
        g_b = ((('ex', 'ez', 2.0), ('ey', 'ew', -2.0)),
               (('ey', 'ez', 2.0), ('ex', 'ew', 2.0)),
               (('ew', 'ew', 1.0), ('ez', 'ez', 1.0), ('ex', 'ex', -1.0), ('ey', 'ey', -1.0)))
        for axis, terms in enumerate(g_b):
            for a, b, k in terms:
                quad(_X + axis, a, b, wb * k)
        for a, b, k in g_b[1]:
            quad(_K, a, b, -zgw * k)
        for a, b, k in g_b[0]:
            quad(_M, a, b, zgw * k)
        # Rigid-body plus added-mass Coriolis: -omega x ((m + A) v) and -omega x (I omega),
        # CG offset: -m omega x (omega x r_g) and -m r_g x (omega x v), Munk moment -(v x A v).
        quad(_X, 'q', 'w', -m33)
        quad(_X, 'r', 'v', m22)
        quad(_Y, 'r', 'u', -m11)
        quad(_Y, 'p', 'w', m33)
        quad(_ZF, 'p', 'v', -m22)
        quad(_ZF, 'q', 'u', m11)
        quad(_K, 'q', 'r', i55 - i66)
        quad(_M, 'r', 'p', i66 - i44)
        quad(_N, 'p', 'q', i44 - i55)
        quad(_X, 'p', 'r', -mzg)
        quad(_Y, 'q', 'r', -mzg)
        quad(_ZF, 'p', 'p', mzg)
        quad(_ZF, 'q', 'q', mzg)
        quad(_K, 'r', 'u', mzg)
        quad(_K, 'p', 'w', -mzg)
        quad(_M, 'q', 'w', -mzg)
        quad(_M, 'r', 'v', mzg)
        quad(_M, 'u', 'w', -vp.munk_moment_scale * (a_lin[0] - a_lin[2]))
        quad(_N, 'u', 'v', -vp.munk_moment_scale * (a_lin[1] - a_lin[0]))
        # Propeller thrust, reaction of the motor torque, rotor gyroscopic moment -omega x h.
        c[_X, _F_THRUST] = 1.0 - vp.prop_thrust_deduction
        c[_K, _F_TORQUE] = -s_prop
        c[_M, _F_GYRO + 1] = -s_prop * spin_h
        c[_N, _F_GYRO + 0] = s_prop * spin_h
        # Tail cover.
        c[_X, _F_COVER] = 1.0
        c[_M, _F_COVER_M] = 1.0
        c[_N, _F_COVER_M + 1] = 1.0
        # Cross-flow strips: force cf * (v_s, w_s) |.|, moment (0, -x F_z, x F_y).
        c[_Y, _F_CROSS + 0] = cf
        c[_N, _F_CROSS + 1] = cf
        c[_ZF, _F_CROSS + 2] = cf
        c[_M, _F_CROSS + 3] = -cf
        # Fins: lift kf |u| e_i along the normal (0, cos g, sin g) at (x_f, r_f radial):
        # moment (r_f F, -x_f sin g F, x_f cos g F); induced drag -kf e_i^2.
        for i in range(4):
            c[_Y, _F_FIN + i] = kf * _FIN_COS[i]
            c[_ZF, _F_FIN + i] = kf * _FIN_SIN[i]
            c[_K, _F_FIN + i] = kf * rf
            c[_M, _F_FIN + i] = -xf * kf * _FIN_SIN[i]
            c[_N, _F_FIN + i] = xf * kf * _FIN_COS[i]
            c[_X, _F_FIN_SQ + i] = -kf
        self.gen_force = c
        # Quaternion kinematics q_dot = 0.5 q (x) (omega, 0), bilinear in omega and q.
        kin = np.zeros((4, _NF))
        rows = ((('ew', 'p', 1), ('ey', 'r', 1), ('ez', 'q', -1)),
                (('ew', 'q', 1), ('ex', 'r', -1), ('ez', 'p', 1)),
                (('ew', 'r', 1), ('ex', 'q', 1), ('ey', 'p', -1)),
                (('ex', 'p', -1), ('ey', 'q', -1), ('ez', 'r', -1)))
        for row, terms in enumerate(rows):
            for a, b, k in terms:
                i, j = sorted((_ZI[a], _ZI[b]))
                kin[row, 10 * i + j] += 0.5 * k
        minv = np.linalg.inv(mmat)
        a_mat = np.concatenate([minv @ c, kin])  # (10, NF)
        # Cross-flow: local (v + x r, w - x q) per strip; sums [1, x] per component.
        xs2 = np.stack([xs, -xs])  # (2, Ns)
        cross = np.zeros((4, 2 * ns))
        cross[0, :ns], cross[1, :ns] = 1.0, xs
        cross[2, ns:], cross[3, ns:] = 1.0, xs
        # Fin local normal inflow w_n = cos g (v + x_f r) + sin g (w - x_f q) + r_f p.
        wn = np.zeros((4, 6))
        wn[:, 1] = _FIN_COS
        wn[:, 5] = xf * _FIN_COS
        wn[:, 2] = _FIN_SIN
        wn[:, 4] = -xf * _FIN_SIN
        wn[:, 3] = rf
        d = vp.prop_diameter
        coef = np.empty(len(_COEF))
        coef[_C_WAKE1] = 1.0 - vp.prop_wake_fraction
        coef[_C_T0] = rho * d ** 4 * vp.prop_kt0
        coef[_C_T1] = rho * d ** 3 * (vp.prop_kt_jmax - vp.prop_kt0) / vp.prop_jmax
        coef[_C_TMIN] = rho * d ** 4 * vp.prop_kt_min
        coef[_C_Q0] = rho * d ** 5 * vp.prop_kq0
        coef[_C_Q1] = rho * d ** 4 * (vp.prop_kq_jmax - vp.prop_kq0) / vp.prop_jmax
        coef[_C_QMIN] = rho * d ** 5 * vp.prop_kq_min
        coef[_C_INV_TN] = 1.0 / vp.prop_time_constant
        coef[_C_SPIN_H] = spin_h
        coef[_C_TAN_STALL] = math.tan(vp.fin_stall_angle_deg * DEG)
        coef[_C_INV_TF] = 1.0 / vp.fin_time_constant
        coef[_C_FIN_RATE] = vp.fin_max_rate_deg * DEG
        coef[_C_FIN_MAX] = vp.fin_max_angle_deg * DEG
        coef[_C_KF], coef[_C_RF], coef[_C_XF] = kf, rf, xf
        coef[_C_S_PROP] = s_prop
        coef[_C_N_MAX] = vp.prop_max_rps
        coef[_C_COVER] = -0.5 * rho * vp.cover_drag_coefficient * vp.cover_area
        self.coef = coef
        self.a_mat = a_mat
        # The three products of the step in compressed sparse rows, summed in column order.
        self.products = _csr(a_mat) + _csr(cross) + _csr(wn)
        self.xs2 = xs2
        self.fin_sin = _FIN_SIN.copy()
        self.fin_cos = _FIN_COS.copy()


def _csr(mat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return a matrix in compressed sparse rows: row starts, column indices, values.

    :param mat: (m, n) float64.
    :return: (m + 1,) int64 row pointers, (nnz,) int64 columns, (nnz,) float64 values.
    """
    rows, cols = np.nonzero(mat)
    ptr = np.searchsorted(rows, np.arange(mat.shape[0] + 1)).astype(np.int64)
    return ptr, cols.astype(np.int64), np.ascontiguousarray(mat[rows, cols], dtype=float)


# --- the compiled integration: one run at a time, scalar arithmetic ---------------------------

_jit = numba.njit(cache=True, nogil=True)


@_jit
def _csr_dot(ptr, col, val, v, out, o0):
    """Write ``out[o0 + i] = sum_k val[k] * v[col[k]]`` over row i of a CSR matrix."""
    for i in range(ptr.size - 1):
        acc = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            acc += val[k] * v[col[k]]
        out[o0 + i] = acc


@_jit
def _prop_torque(c, n, u):
    """Return the hydrodynamic propeller torque N m (before any dispersion scale)."""
    nn = n * abs(n)
    q = c[_C_Q0] * nn + c[_C_Q1] * c[_C_WAKE1] * u * abs(n)
    return max(q, c[_C_QMIN] * nn)


@_jit
def _deriv(c, prod, xs2, x, n_cmd, fin_on, cover_coef, cover_m0, cover_m1, torque_scale,
           fin_cmd, feat, scratch, dx):
    """
    Write the state derivative of one run into ``dx``.

    :param c: (len(_COEF),) plant coefficients.
    :param prod: the three CSR products of :class:`_Plant` (A, cross-flow sums, fin inflow).
    :param xs2: (2, Ns) strip positions x and -x, m.
    :param x: (NX,) state: body velocity m/s and rate rad/s (FRD), q_ned_frd xyzw,
        propeller rev/s, fin angles rad.
    :param n_cmd: commanded propeller speed rev/s; ``fin_on`` fins deployed; ``cover_coef``
        cover drag coefficient; ``cover_m0``, ``cover_m1`` cover moment N m (pitch, yaw);
        ``torque_scale`` propeller torque dispersion; ``fin_cmd`` (4,) rad; all held over
        the step.
    :param feat: (NF,) feature work vector; ``scratch`` (2 Ns,) work vector.
    :param dx: (NX,) written with the derivative.
    """
    a_ptr, a_col, a_val, s_ptr, s_col, s_val, f_ptr, f_col, f_val = prod
    for i in range(10):
        for j in range(10):
            feat[10 * i + j] = x[i] * x[j]
    for i in range(6):
        feat[_F_SQ + i] = x[i] * abs(x[i])
        feat[_F_LIN + i] = x[i]
    u = x[0]
    uabs = abs(u)
    # Propeller (Fossen's linearised K_T(J), K_Q(J) written with n and V_a, clamped).
    n = x[10]
    nabs = abs(n)
    nn = n * nabs
    va_n = (c[_C_WAKE1] * nabs) * u
    feat[_F_THRUST] = max(c[_C_T0] * nn + c[_C_T1] * va_n, c[_C_TMIN] * nn)
    n_dot = (n_cmd - n) * c[_C_INV_TN]
    feat[_F_TORQUE] = (max(c[_C_Q0] * nn + c[_C_Q1] * va_n, c[_C_QMIN] * nn) * torque_scale
                       + c[_C_SPIN_H] * n_dot)
    feat[_F_GYRO] = n * x[4]
    feat[_F_GYRO + 1] = n * x[5]
    # Tail cover.
    feat[_F_COVER] = cover_coef * feat[_F_SQ]
    feat[_F_COVER_M] = cover_m0
    feat[_F_COVER_M + 1] = cover_m1
    # Cross-flow strips: local (v + x r, w - x q) times the local cross-flow speed.
    ns = xs2.shape[1]
    for k in range(ns):
        vw0 = x[1] + xs2[0, k] * x[5]
        vw1 = x[2] + xs2[1, k] * x[4]
        speed = math.sqrt(vw0 * vw0 + vw1 * vw1)
        scratch[k] = vw0 * speed
        scratch[ns + k] = vw1 * speed
    _csr_dot(s_ptr, s_col, s_val, scratch, feat, _F_CROSS)
    # Fins (stowed: no force).
    if fin_on:
        cap = c[_C_TAN_STALL] * uabs
        _csr_dot(f_ptr, f_col, f_val, x, scratch, 0)
        for i in range(4):
            e = min(max(u * x[11 + i] - scratch[i], -cap), cap)
            feat[_F_FIN + i] = uabs * e
            feat[_F_FIN_SQ + i] = e * e
    else:
        for i in range(_F_FIN, _NF):
            feat[i] = 0.0
    _csr_dot(a_ptr, a_col, a_val, feat, dx, 0)
    dx[10] = n_dot
    rate = c[_C_FIN_RATE]
    for i in range(4):
        dx[11 + i] = min(max((fin_cmd[i] - x[11 + i]) * c[_C_INV_TF], -rate), rate)


@_jit
def _wrap(a):
    """Wrap an angle to [-pi, pi) (as :func:`auv_attitude.core.frames.wrap_angle`)."""
    return (a + math.pi) % TWO_PI - math.pi


@_jit
def _autopilot(c, g, fin_sin, fin_cos, x, integ, fin_cmd):
    """
    Write the fin commands of one run into ``fin_cmd`` and advance its integrators.

    Roll/pitch/yaw PID on the true state with propeller-torque feed-forward, pitch and yaw
    de-rotated by roll, conditional-integration anti-windup, fin mixing and limits.

    :param c: plant coefficients; ``g`` (len(_AP),) autopilot gains and limits.
    :param fin_sin: (4,) sin of the fin roll positions; ``fin_cos`` (4,) their cos.
    :param x: (NX,) state at the start of the step.
    :param integ: (3,) integrator states rad s, updated.
    :param fin_cmd: (4,) written with the fin angle commands rad, within the fin limit.
    """
    u, p, q, r = x[0], x[3], x[4], x[5]
    ex, ey, ez, ew = x[6], x[7], x[8], x[9]
    phi = math.atan2(2.0 * (ew * ex + ey * ez), 1.0 - 2.0 * (ex * ex + ey * ey))
    err0 = _wrap(phi)
    err1 = math.asin(min(max(2.0 * (ew * ey - ez * ex), -1.0), 1.0))
    err1 -= g[_G_THETA_REF]
    err2 = _wrap(math.atan2(2.0 * (ew * ez + ex * ey), 1.0 - 2.0 * (ey * ey + ez * ez))
                 - g[_G_PSI_REF])
    cphi, sphi = math.cos(phi), math.sin(phi)
    # Rates about the roll axis and the de-rotated (level-frame) pitch and yaw axes.
    err = (err0, err1, err2)
    rate = (p, q * cphi - r * sphi, q * sphi + r * cphi)
    tau0 = -(g[_G_KP] * err0 + g[_G_KD] * rate[0] + g[_G_KI] * integ[0])
    tau1 = -(g[_G_KP + 1] * err1 + g[_G_KD + 1] * rate[1] + g[_G_KI + 1] * integ[1])
    tau2 = -(g[_G_KP + 2] * err2 + g[_G_KD + 2] * rate[2] + g[_G_KI + 2] * integ[2])
    tau0 += g[_G_FF] * c[_C_S_PROP] * _prop_torque(c, x[10], u)
    # Moments per rad of the virtual aileron, elevator and rudder at this speed.
    us = max(u, g[_G_U_MIN])
    per_rad = c[_C_KF] * (us * us)
    d_a = tau0 / (4.0 * c[_C_RF] * per_rad)
    d_e = (cphi * tau1 + sphi * tau2) / (-2.0 * c[_C_XF] * per_rad)
    d_r = (cphi * tau2 - sphi * tau1) / (2.0 * c[_C_XF] * per_rad)
    lim = c[_C_FIN_MAX]
    free = True
    for i in range(4):
        cmd = d_a + fin_sin[i] * d_e + fin_cos[i] * d_r
        fin_cmd[i] = min(max(cmd, -lim), lim)
        free = free and fin_cmd[i] == cmd
    # Conditional integration: only small errors, and not while any fin saturates.
    for i in range(3):
        if abs(err[i]) < g[_G_I_ENABLE + i] and free:
            integ[i] += err[i] * g[_G_DT]
        integ[i] = min(max(integ[i], -g[_G_I_LIMIT]), g[_G_I_LIMIT])


@_jit
def _to_ned(x, out):
    """Write the body velocity of the state ``x`` rotated into NED (m/s) into ``out`` (3,)."""
    u, v, w, ex, ey, ez, ew = x[0], x[1], x[2], x[6], x[7], x[8], x[9]
    tx = 2.0 * (ey * w - ez * v)
    ty = 2.0 * (ez * u - ex * w)
    tz = 2.0 * (ex * v - ey * u)
    out[0] = u + ew * tx + ey * tz - ez * ty
    out[1] = v + ew * ty + ez * tx - ex * tz
    out[2] = w + ew * tz + ex * ty - ey * tx


@_jit
def _fly(c, g, prod, xs2, fin_sin, fin_cos, sc, steps, per, ap_per, x0, t_cover, t_cover_end,
         cover_moment, torque_scale, states, derivs, p_ned):
    """
    Integrate every run with fixed-step RK4 and write the samples, in place.

    :param c: plant coefficients; ``g`` autopilot gains; ``prod``, ``xs2``, ``fin_sin``,
        ``fin_cos`` as :func:`_deriv` and :func:`_autopilot` take them.
    :param sc: (len(_SC),) scenario times and step.
    :param steps: dynamics steps; ``per`` steps per sample; ``ap_per`` steps per autopilot
        update.
    :param x0: (R, NX) initial states.
    :param t_cover: (R,) start and ``t_cover_end`` (R,) end of the cover separation, s.
    :param cover_moment: (R, 2) cover moment N m (pitch, yaw); ``torque_scale`` (R,).
    :param states: (R, S, NX) written with the state at each sample.
    :param derivs: (R, S, 6) written with the velocity and rate derivatives at each sample.
    :param p_ned: (R, S, 3) written with the position m, NED (trapezoidal rule).
    """
    nx = x0.shape[1]
    dt = sc[_SC_DT]
    half = 0.5 * dt
    # A tiny tolerance so that event times on the step grid switch on that step.
    eps = 1e-9 * dt
    k1, k2, k3, k4 = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
    xt = np.empty(nx)
    feat = np.zeros(_NF)
    scratch = np.empty(2 * xs2.shape[1])
    fin_cmd = np.empty(4)
    integ = np.empty(3)
    pos = np.empty(3)
    vel = np.empty(3)
    vel_next = np.empty(3)
    for run in range(x0.shape[0]):
        x = x0[run].copy()
        fin_cmd[:] = 0.0
        integ[:] = 0.0
        pos[0], pos[1], pos[2] = 0.0, 0.0, sc[_SC_DEPTH]
        _to_ned(x, vel)
        for k in range(steps + 1):
            t = k * dt + eps
            n_cmd = c[_C_N_MAX] if t >= sc[_SC_MOTOR] else 0.0
            fin_on = t >= sc[_SC_FINS]
            cover_coef, cm0, cm1 = 0.0, 0.0, 0.0
            if t >= t_cover[run] and t < t_cover_end[run]:
                cover_coef = c[_C_COVER]
                cm0, cm1 = cover_moment[run, 0], cover_moment[run, 1]
            if k % ap_per == 0 and t >= sc[_SC_AUTOPILOT]:
                _autopilot(c, g, fin_sin, fin_cos, x, integ, fin_cmd)
            ts = torque_scale[run]
            _deriv(c, prod, xs2, x, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k1)
            if k % per == 0:
                j = k // per
                states[run, j, :] = x
                derivs[run, j, :] = k1[:6]
                p_ned[run, j, :] = pos
            if k == steps:
                break
            for i in range(nx):
                xt[i] = x[i] + half * k1[i]
            _deriv(c, prod, xs2, xt, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k2)
            for i in range(nx):
                xt[i] = x[i] + half * k2[i]
            _deriv(c, prod, xs2, xt, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k3)
            for i in range(nx):
                xt[i] = x[i] + dt * k3[i]
            _deriv(c, prod, xs2, xt, n_cmd, fin_on, cover_coef, cm0, cm1, ts, fin_cmd, feat,
                   scratch, k4)
            for i in range(nx):
                x[i] = x[i] + (dt / 6.0) * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
            norm = math.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
            for i in range(6, 10):
                x[i] /= norm
            _to_ned(x, vel_next)
            for i in range(3):
                pos[i] = pos[i] + half * (vel[i] + vel_next[i])
                vel[i] = vel_next[i]


def _autopilot_vector(vp: VehicleParams, ap: AutopilotParams, ref: tuple[float, float],
                      dt: float) -> np.ndarray:
    """
    Return the autopilot vector of :func:`_autopilot` (layout ``_G_*``).

    :param vp: vehicle parameters (for the gains).
    :param ap: autopilot parameters.
    :param ref: pitch and yaw references, rad.
    :param dt: autopilot update period, s.
    :return: (_N_G,) float64.
    """
    g = np.empty(_N_G)
    gains = autopilot_gains(vp, ap)
    g[_G_KP:_G_KP + 3], g[_G_KD:_G_KD + 3], g[_G_KI:_G_KI + 3] = gains.T
    g[_G_I_ENABLE:_G_I_ENABLE + 3] = np.array([ap.roll_integral_enable_deg,
                                               ap.pitch_yaw_integral_enable_deg,
                                               ap.pitch_yaw_integral_enable_deg]) * DEG
    g[_G_FF], g[_G_I_LIMIT] = ap.torque_feedforward_gain, ap.integral_limit
    g[_G_U_MIN], (g[_G_THETA_REF], g[_G_PSI_REF]), g[_G_DT] = ap.min_schedule_speed, ref, dt
    return g


def _steps_per_period(name: str, rate_hz: Any, dt: float) -> int:
    """
    Return the number of dynamics steps in one period of a rate.

    :param name: parameter name for the error message.
    :param rate_hz: rate, Hz.
    :param dt: dynamics step, s.
    :return: integer k with 1 / rate_hz = k * dt.
    :raises ConfigError: naming the parameter when the rate is not 1 / (k * dt).
    """
    if isinstance(rate_hz, bool) or not isinstance(rate_hz, (int, float)) or not (
            math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ConfigError(f'parameter {name!r}: expected a positive rate in Hz, '
                          f'got {rate_hz!r}')
    ratio = 1.0 / (rate_hz * dt)
    per = int(round(ratio))
    if per < 1 or abs(ratio - per) > 1e-9 * ratio:
        raise ConfigError(f'parameter {name!r}: {rate_hz!r} Hz is not 1 / (k * dt) for an '
                          f'integer k with scenario.dt = {dt!r} s')
    return per


def _sample_count(scenario: ScenarioParams, rate_hz: float) -> int:
    """
    Return the number of sample intervals K in the duration.

    :param scenario: scenario parameters.
    :param rate_hz: IMU sample rate, Hz (already checked).
    :return: K = duration * rate_hz.
    :raises ConfigError: naming rate_hz when the duration is not a whole number of samples.
    """
    samples = scenario.duration * rate_hz
    count = int(round(samples))
    if count < 1 or abs(samples - count) > 1e-6:
        raise ConfigError(f"parameter 'rate_hz': scenario.duration = {scenario.duration!r} s "
                          f'is not a whole number of samples at {rate_hz!r} Hz')
    return count


def sample_count(scenario: ScenarioParams, rate_hz: Any) -> int:
    """
    Check an IMU rate against the scenario and return the number of samples of one launch.

    The same checks as :func:`simulate` makes, without simulating: callers can refuse a bad
    rate (or size their memory) before any work.

    :param scenario: scenario parameters (duration, dynamics step).
    :param rate_hz: IMU sample rate, Hz.
    :return: S = duration * rate_hz + 1 samples (both ends included).
    :raises ConfigError: naming rate_hz when it is not 1 / (k * dt) or does not divide the
        duration.
    """
    _steps_per_period('rate_hz', rate_hz, scenario.dt)
    return _sample_count(scenario, rate_hz) + 1


def _initial_conditions(scenario: ScenarioParams, runs: int, rng: np.random.Generator | None,
                        disperse: bool) -> dict[str, np.ndarray]:
    """
    Return the per-run launch values, dispersed or nominal.

    :param scenario: scenario parameters.
    :param runs: number of runs R.
    :param rng: random generator (used only when disperse).
    :param disperse: draw the Monte Carlo dispersions.
    :return: name -> (R,) values (SI: m/s, rad/s, s, scale, N m s).
    """
    sc = scenario
    nominal = np.array([sc.launch_speed, sc.tipoff_roll_rate_dps * DEG,
                        sc.tipoff_pitch_rate_dps * DEG, sc.tipoff_yaw_rate_dps * DEG,
                        sc.cover_separation_time, 1.0, sc.cover_impulse_pitch,
                        sc.cover_impulse_yaw])
    values = np.broadcast_to(nominal, (runs, len(_DRAWS))).copy()
    if disperse:
        if rng is None:
            raise ConfigError('simulate(disperse=True) needs an explicit rng')
        sigma = np.array([sc.sigma_launch_speed] + [sc.sigma_tipoff_rate_dps * DEG] * 3
                         + [sc.sigma_cover_time, sc.sigma_prop_torque_scale]
                         + [sc.sigma_cover_impulse] * 2)
        values += sigma * rng.standard_normal((runs, len(_DRAWS)))
        values[:, 0] = np.maximum(values[:, 0], 0.0)
        values[:, 4] = np.maximum(values[:, 4], 0.0)
        values[:, 5] = np.maximum(values[:, 5], 0.0)
    return {name: values[:, i].copy() for i, name in enumerate(_DRAWS)}


def simulate(vehicle: VehicleParams, scenario: ScenarioParams, autopilot: AutopilotParams, *,
             rate_hz: float = 100.0, runs: int = 1, rng: np.random.Generator | None = None,
             disperse: bool = False) -> Trajectory:
    """
    Simulate R launches at once with fixed-step RK4 and sample them at the IMU rate.

    Inputs (motor command, fin deployment, cover drag, autopilot fin commands) are evaluated at
    the start of each step and held over it; the autopilot updates at ``autopilot.rate_hz``
    on the true state (ideal attitude, as paper Fig. 2) and its commands are held in between.
    The quaternion is renormalised after every step; the position is integrated with the
    trapezoidal rule.  ``v_dot`` and ``omega_dot`` are the model derivatives at each sample
    (not finite differences), so ``f_frd`` is exact.  A zero cover-separation duration means
    no cover event.

    :param vehicle: vehicle parameters.
    :param scenario: scenario parameters (duration, step, events, dispersions).
    :param autopilot: autopilot parameters.
    :param rate_hz: IMU sample rate, Hz; ``1 / (rate_hz * dt)`` must be an integer and
        ``duration * rate_hz`` a whole number.
    :param runs: number of runs R (>= 1).
    :param rng: random generator for the dispersions (required when ``disperse``).
    :param disperse: draw launch speed, tip-off rates, cover time and impulse and propeller
        torque scale per run from the scenario's sigmas (else all runs are nominal).
    :return: the sampled trajectory, leading axis = run.
    :raises ConfigError: for an incompatible rate_hz or autopilot.rate_hz, a bad run count or
        a missing rng.
    """
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ConfigError(f"parameter 'runs': expected an integer >= 1, got {runs!r}")
    runs = int(runs)
    dt = scenario.dt
    per = _steps_per_period('rate_hz', rate_hz, dt)
    count = _sample_count(scenario, rate_hz)
    ap_per = _steps_per_period('autopilot.rate_hz', autopilot.rate_hz, dt)
    steps = per * count
    plant = _Plant(vehicle)
    init = _initial_conditions(scenario, runs, rng, disperse)

    tube = np.array([scenario.tube_roll_deg, scenario.tube_pitch_deg, scenario.tube_yaw_deg])
    q0 = frames.euler_to_quat(tube * DEG)
    x0 = np.zeros((runs, _Plant.NX))
    x0[:, 0] = init['launch_speed']
    x0[:, 3] = init['tipoff_roll_rate']
    x0[:, 4] = init['tipoff_pitch_rate']
    x0[:, 5] = init['tipoff_yaw_rate']
    x0[:, 6:10] = q0
    theta_ref = tube[1] * DEG if autopilot.hold_tube_attitude else 0.0
    gains = _autopilot_vector(vehicle, autopilot, (theta_ref, tube[2] * DEG), ap_per * dt)
    sc = np.empty(_N_SC)
    sc[_SC_DT], sc[_SC_DEPTH] = dt, scenario.launch_depth
    sc[_SC_MOTOR], sc[_SC_FINS] = scenario.motor_start_time, scenario.fin_deploy_time
    sc[_SC_AUTOPILOT] = scenario.autopilot_enable_time

    t_cover = init['cover_time']
    t_cover_end = t_cover + scenario.cover_separation_duration
    cover_len = max(scenario.cover_separation_duration, dt)
    cover_moment = np.stack([init['cover_impulse_pitch'], init['cover_impulse_yaw']],
                            axis=-1) / cover_len

    n_s = count + 1
    states = np.empty((runs, n_s, _Plant.NX))
    derivs = np.empty((runs, n_s, 6))
    p_ned = np.empty((runs, n_s, 3))
    _fly(plant.coef, gains, plant.products, plant.xs2, plant.fin_sin, plant.fin_cos, sc, steps,
         per, ap_per, x0, t_cover, t_cover_end, cover_moment, init['prop_torque_scale'],
         states, derivs, p_ned)

    q_ned_frd = states[..., 6:10] / np.linalg.norm(states[..., 6:10], axis=-1, keepdims=True)
    v_frd = states[..., 0:3]
    omega = states[..., 3:6]
    v_dot = derivs[..., 0:3]
    g_frd = frames.quat_rotate_inverse(q_ned_frd, np.array([0.0, 0.0, vehicle.gravity]))
    f_frd = v_dot + np.cross(omega, v_frd) - g_frd
    events = {
        'motor_start': np.full(runs, scenario.motor_start_time),
        'cover_separation': t_cover.copy(),
        'cover_released': t_cover_end.copy(),
        'fin_deploy': np.full(runs, scenario.fin_deploy_time),
        'autopilot_enable': np.full(runs, scenario.autopilot_enable_time),
    }
    return Trajectory(
        t=np.arange(n_s) / float(rate_hz), q_ned_frd=q_ned_frd,
        euler=frames.quat_to_euler(q_ned_frd), v_frd=np.ascontiguousarray(v_frd),
        v_dot_frd=np.ascontiguousarray(v_dot), omega_frd=np.ascontiguousarray(omega),
        omega_dot_frd=np.ascontiguousarray(derivs[..., 3:6]), f_frd=f_frd,
        p_ned=p_ned, rps=np.ascontiguousarray(states[..., 10]),
        fins=np.ascontiguousarray(states[..., 11:15]), events=events, launch=init,
        rate_hz=float(rate_hz), gravity=vehicle.gravity)
