# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The launch simulation's configuration: vehicle, scenario and autopilot parameters.

Three frozen dataclasses of :func:`auv_attitude.core.params.param` fields (each with its unit,
range, source and description, validated on construction) and :func:`load_config`, which builds
them from flat dotted names (``vehicle.mass``, ``scenario.duration``, ``autopilot.roll_omega``)
as the ``launch_sim`` node and config/launch_sim.yaml spell them.  The model that uses them is
:mod:`auv_attitude.core.simulation.vehicle_model`.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from auv_attitude.core.params import ConfigError, from_mapping, param, validate

_ASSUMED = 'assumed'
_REMUS = 'Fossen remus100 (MSS toolbox)'
_LAMB = "Lamb's k-factors (prolate spheroid)"
_PRESTERO = 'Prestero REMUS (MIT thesis 2001)'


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
