# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
What every estimator shares: its declaration, the common parameters, state and output.

An estimator is one module of :mod:`auv_attitude.core.estimation.methods` that declares itself
with an :class:`Estimator`: its name, a frozen dataclass of its own parameters (made with
:func:`auv_attitude.core.params.param`, so each carries its unit, range, source and
description), the names and lengths of its own state slots, and three compiled functions of one
run and one sample (``reset``, ``update``, ``initialise``).  Everything else is derived from the
declaration: the parameter vector and the state row of the kernel, the node's parameters and
which of them may change at run time, the YAML validation, the ``imu/gyro_bias`` topic, the
orientation covariance model, and the parameter table of the docs.
:mod:`auv_attitude.core.estimation.registry` lists the estimators and dispatches to them.

The kernel's flat arrays (one run):

- parameters ``p``: :data:`COMMON_PARAMS` (the fields of :class:`CommonParams`, then the
  :data:`LAYOUT_FIELDS` the kernel derives from the declaration), then the method's own fields
  from :data:`N_COMMON_PARAMS` on (:func:`param_index`);
- state ``s``: :data:`COMMON_STATE`, then the method's own slots from :data:`N_COMMON_STATE`
  on (:func:`state_index`);
- output ``out``: :data:`OUTPUT_SLOTS`, the same for every method.

Frames and units: body FRD, world NED, quaternions xyzw (``q_ned_frd``), angles rad, rates
rad/s, specific force m/s^2 (a level vehicle at rest reads (0, 0, -g)), times s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable

from auv_attitude.core.compiled import inline
from auv_attitude.core.frames import clip, eulerq, qeuler, qintegrate, wrap
from auv_attitude.core.params import param

STANDARD_GRAVITY = 9.80665  # m/s^2

INIT_MODES = ('launcher', 'accel_window')
GYRO_INTEGRATIONS = ('quaternion', 'euler')
RATE_INTERPOLATIONS = ('trapezoid', 'hold')
#: How the orientation covariance of :mod:`auv_attitude.core.estimation.attitude_covariance`
#: is made for a method: an error model of the sensor blended by the accelerometer weight
#: (the estimate is fused each sample), the same blended at the output only (the gyro attitude
#: integrated on its own), the gyro's alone (no accelerometer), or the method's own Kalman
#: covariance (its ``cov`` state slot, attitude block first).
COVARIANCE_KINDS = ('fused', 'output_blend', 'gyro_only', 'kalman')

#: The heading stage's state per sample: no measurement (use_mag off, or none yet), heading
#: corrected by the field, field disturbed (heading coasting on the gyro).
MAG_STATES = ('none', 'corrected', 'disturbed')
MAG_NONE, MAG_CORRECTED, MAG_DISTURBED = 0, 1, 2

# Maneuver classes reported per sample.
MANEUVER_INIT = 0  # initialising, no estimate
MANEUVER_HIGH = 1  # high maneuver: gyro only
MANEUVER_BLEND = 2  # transition: blending
MANEUVER_STABLE = 3  # stable: accelerometer trusted

COS_MIN = 1e-6  # |cos(pitch)| floor in the Euler-rate relation (singular at 90 deg)
PITCH_MAX = 0.5 * math.pi - 1e-6  # rad, Euler-integration pitch clip
SIG_CLIP = 60.0  # exp() argument clip of the sigmoid
F_MIN = 0.1  # fraction of g below which a specific force reading carries no tilt

#: Where the default sensor figures come from (docs/SENSORS.md, profile ``default``).
_DEFAULT = 'default profile (docs/SENSORS.md)'


@dataclasses.dataclass(frozen=True)
class CommonParams:
    """
    The parameters every estimator reads: gravity, start, rest detector, the sensor.

    The ``sensor_*`` fields describe the IMU in physical units, from a datasheet or a
    calibration (a profile of ``config/sensors/``, docs/SENSORS.md); ``improved`` takes its
    noise, bias and misalignment priors from them, and the orientation covariance model of
    the other methods its error model.  The defaults are a profile safe from consumer MEMS to
    FOG grade.
    """

    gravity: float = param(
        STANDARD_GRAVITY, unit='m/s^2', low=9.7, high=9.9, source='standard gravity',
        description='magnitude of gravity used by the norm tests')
    gyro_integration: str = param(
        'quaternion', unit='', choices=GYRO_INTEGRATIONS, source='design',
        description='gyro propagation of accel/gyro/complementary/weighted: quaternion '
                    '(exact exp map) or euler (forward Euler on eq. 6)')
    rate_interpolation: str = param(
        'hold', unit='', choices=RATE_INTERPOLATIONS,
        source='exact for a gyro whose sample is the mean rate over the interval ending at '
               "it (a MEMS gyro's, launch_sim's imu.gyro_sampling); trapezoid suits point "
               'samples',
        description='rate over a sample interval: trapezoid (mean of the previous and the '
                    'current sample) or hold (current sample only)')
    init_mode: str = param(
        'launcher', unit='', choices=INIT_MODES, source='design',
        description='initial attitude: launcher (init_*_deg at the first sample) or '
                    'accel_window (first stable accelerometer window)')
    init_roll_deg: float = param(
        0.0, unit='deg', low=-180.0, high=180.0, source='launch_sim scenario.tube_roll_deg',
        description='launcher (tube) roll at IMU power-on')
    init_pitch_deg: float = param(
        0.0, unit='deg', low=-89.0, high=89.0, source='launch_sim scenario.tube_pitch_deg',
        description='launcher (tube) pitch at IMU power-on, nose up positive')
    init_yaw_deg: float = param(
        0.0, unit='deg', low=-180.0, high=180.0, source='launch_sim scenario.tube_yaw_deg',
        description='launcher (tube) yaw at IMU power-on; also the yaw of accel_window')
    init_window: float = param(
        0.5, unit='s', low=0.0, high=60.0, source='design',
        description='accel_window: stable time needed before the first estimate')
    init_norm_threshold: float = param(
        0.01, unit='', low=0.0, high=1.0, source='design',
        description='accel_window: max |norm(low-passed f) - g| / g of a stable sample')
    init_rate_threshold: float = param(
        0.05, unit='rad/s', low=0.0, high=10.0, source='design',
        description='accel_window: max norm(low-passed omega) of a stable sample')
    maneuver_gyro_below: float = param(
        0.1, unit='', low=0.0, high=1.0, source='design',
        description='accel weight below which the sample is classed high maneuver')
    maneuver_accel_above: float = param(
        0.9, unit='', low=0.0, high=1.0, source='design',
        description='accel weight above which the sample is classed stable')
    init_attitude_sigma: float = param(
        0.0035, unit='rad', low=1e-6, high=3.0, source='design: launcher attitude to 0.2 deg',
        description='launcher: 1-sigma of the launcher attitude at the first sample '
                    '(improved, and the orientation covariance)')
    sensor_gyro_noise_density: float = param(
        2.6e-4, unit='rad/s/sqrt(Hz)', low=0.0, high=1.0,
        source=_DEFAULT + ': 0.015 deg/s/sqrt(Hz), the worst of consumer MEMS gyros',
        description='sensor: gyro white noise, the angle random walk (Allan deviation at '
                    '1 s; a sample of interval dt has sigma = this / sqrt(dt))')
    sensor_gyro_bias_instability: float = param(
        1.5e-4, unit='rad/s', low=0.0, high=1.0, source=_DEFAULT + ': 30 deg/h',
        description='sensor: gyro bias instability, 1-sigma of the wandering part of the bias '
                    '(the Allan floor)')
    sensor_gyro_bias_time: float = param(
        100.0, unit='s', low=0.1, high=1e6, source=_DEFAULT + ': 100 s',
        description='sensor: correlation time of the bias instability')
    sensor_gyro_turn_on_bias: float = param(
        0.035, unit='rad/s', low=0.0, high=1.0, source=_DEFAULT + ': 2 deg/s',
        description='sensor: 1-sigma gyro bias at power-on, per axis')
    sensor_gyro_scale_factor: float = param(
        0.01, unit='', low=0.0, high=0.5, source=_DEFAULT + ': 1 %',
        description='sensor: 1-sigma gyro scale-factor error per axis')
    sensor_gyro_misalignment: float = param(
        0.0, unit='rad', low=0.0, high=0.5, source=_DEFAULT + ': not described (0)',
        description='sensor: 1-sigma of each of the six constant gyro cross-axis '
                    '(misalignment) terms of the unit (0: not described, not estimated)')
    sensor_gyro_rate_error: float = param(
        0.01, unit='', low=0.0, high=0.5,
        source=_DEFAULT + ': 1 %, the cross-axis sensitivity of consumer MEMS gyros',
        description='sensor: 1-sigma of the rate-proportional gyro error that the scale '
                    'factor and a described misalignment leave (nonlinearity, g-sensitivity, '
                    'filter lag, an undescribed misalignment), per unit rate')
    sensor_accel_noise_density: float = param(
        2e-3, unit='m/s^2/sqrt(Hz)', low=0.0, high=10.0,
        source=_DEFAULT + ': 200 ug/sqrt(Hz), the worst of consumer MEMS accelerometers',
        description='sensor: accelerometer white noise, the velocity random walk (a sample of '
                    'interval dt has sigma = this / sqrt(dt))')
    sensor_accel_bias: float = param(
        0.0, unit='m/s^2', low=0.0, high=10.0,
        source=_DEFAULT + ': not described (0)',
        description='sensor: 1-sigma accelerometer turn-on bias per axis (0: not described)')
    sensor_accel_misalignment: float = param(
        0.0, unit='rad', low=0.0, high=0.5, source=_DEFAULT + ': not described (0)',
        description='sensor: 1-sigma accelerometer misalignment against the gyro axes, each '
                    'rotation component (0: not described)')
    use_mag: bool = param(
        False, unit='', source="imu_tools' use_mag",
        description="heading from the magnetometer (imu/mag): every method's yaw corrected "
                    'by the horizontal field, never its tilt (docs/HEADING.md)')
    mag_declination_deg: float = param(
        0.0, unit='deg', low=-180.0, high=180.0,
        source='the place: a magnetic model or a chart (0: magnetic north)',
        description='magnetic declination, east positive: added to the magnetic heading for '
                    'true north')
    sensor_mag_noise: float = param(
        1.0e-6, unit='T', low=0.0, high=1e-3,
        source=_DEFAULT + ': 1 uT, the worst of consumer MEMS magnetometers at 100 Hz',
        description='sensor: 1-sigma white noise of one magnetometer sample, per axis')
    sensor_mag_rate: float = param(
        100.0, unit='Hz', low=0.1, high=1e5,
        source=_DEFAULT + ': the output rate of consumer MEMS magnetometers',
        description="sensor: the magnetometer's own output rate: samples given faster "
                    '(repeated or interpolated to the IMU rate) carry no new noise and are '
                    'weighted so')
    sensor_mag_delay: float = param(
        0.01, unit='s', low=0.0, high=1.0,
        source=(_DEFAULT + ': one interval of a 100 Hz magnetometer (its sample is that old '
                'when the IMU sample beside it is taken)'),
        description='sensor: age of a magnetometer sample against the gyro sample it is paired '
                    'with; the field is turned forward by the rate over it, and a turn makes the '
                    'heading measurement that much less certain (rate times this)')
    mag_field_error: float = param(
        0.01, unit='', low=0.0, high=1.0,
        source='what an ellipsoid calibration leaves of the iron and a quiet place adds: '
               'about 1 % of the field (docs/HEADING.md)',
        description='1-sigma error of a calibrated field in an undisturbed place, a fraction '
                    'of its norm, correlated over mag_error_time (seen against the horizontal '
                    'field: 1.7 deg of heading at a dip of 70 deg)')
    mag_error_time: float = param(
        10.0, unit='s', low=0.01, high=1e5,
        source='docs/HEADING.md: about the time a manoeuvring platform takes to turn a '
               'radian, which changes the iron residual it sees',
        description='correlation time of mag_field_error')
    mag_reference_norm: float = param(
        0.0, unit='T', low=0.0, high=1e-3,
        source='the place: a magnetic model (0: learned from a steady field)',
        description='total intensity of the undisturbed field (0: learn it, and the dip, '
                    'from the first mag_reference_time of steady field)')
    mag_reference_dip_deg: float = param(
        0.0, unit='deg', low=-90.0, high=90.0, source='the place: a magnetic model',
        description='inclination (dip) of the undisturbed field, down positive (read only '
                    'when mag_reference_norm > 0)')
    mag_norm_tolerance: float = param(
        0.1, unit='', low=0.0, high=10.0, source='VQF magNormTh',
        description='a field whose norm differs from the reference by more than this '
                    'fraction is disturbed')
    mag_dip_tolerance_deg: float = param(
        10.0, unit='deg', low=0.0, high=180.0, source='VQF magDipTh',
        description='a field whose dip differs from the reference by more than this is '
                    'disturbed')
    mag_reference_time: float = param(
        5.0, unit='s', low=0.0, high=600.0, source='VQF magNewFirstTime',
        description='time of a steady field (norm and dip within the tolerances) that makes '
                    'it the reference; four times this for a new field to replace a reference')
    mag_innovation_gate: float = param(
        5.0, unit='sigma', low=1.0, high=1e6, source='design, as improved_innovation_gate',
        description='heading innovation beyond which a field that passed the norm and dip '
                    'tests is still taken as disturbed')
    mag_reacquire_time: float = param(
        20.0, unit='s', low=0.0, high=600.0, source='VQF magNewTime',
        description='time of steady, reference-like field rejected by the innovation gate '
                    'alone, after which it is taken (the heading, not the field, was wrong)')
    gyro_bias_limit: float = param(
        0.035, unit='rad/s', low=0.0, high=1.0, source='VQF biasClip (2 deg/s)',
        description='largest gyro bias: the rest detector requires the low-passed rate below '
                    'it, and improved clips its bias estimate to it')
    rest_tau: float = param(
        0.5, unit='s', low=1e-3, high=60.0, source='VQF restFilterTau',
        description='rest detector: low-pass time constant of gyro and accelerometer')
    rest_min_time: float = param(
        1.5, unit='s', low=0.0, high=600.0, source='VQF restMinT',
        description='rest detector: time within the thresholds before rest is declared')
    rest_gyro_threshold: float = param(
        0.035, unit='rad/s', low=1e-6, high=10.0, source='VQF restThGyr (2 deg/s)',
        description='rest detector: max deviation of a gyro sample from its low-pass')
    rest_accel_threshold: float = param(
        0.5, unit='m/s^2', low=1e-6, high=100.0, source='VQF restThAcc',
        description='rest detector: max deviation of an accelerometer sample from its low-pass')
    covariance_disturbance_time: float = param(
        1.0, unit='s', low=1e-3, high=100.0, source='design',
        description='orientation covariance of the methods without a Kalman filter: '
                    'correlation time of sustained non-gravitational acceleration')
    covariance_lever_arm: float = param(
        0.1, unit='m', low=0.0, high=10.0, source='design',
        description='orientation covariance of the methods without a Kalman filter: distance '
                    'from the rotation centre (centripetal and angular acceleration)')


#: Common parameters that may change while a node runs (besides every method's own).
COMMON_TUNABLE = ('maneuver_gyro_below', 'maneuver_accel_above', 'init_attitude_sigma',
                  'covariance_disturbance_time', 'covariance_lever_arm', 'gyro_bias_limit'
                  ) + tuple(f.name for f in dataclasses.fields(CommonParams)
                            if f.name.startswith(('sensor_', 'mag_')))
#: The IMU's figures (a profile sets them, :func:`auv_attitude.core.estimation.estimators.
#: load_profile`); the magnetometer's (``sensor_mag_*``, docs/HEADING.md) are set beside
#: ``use_mag``.
SENSOR_FIELDS = tuple(f.name for f in dataclasses.fields(CommonParams)
                      if f.name.startswith('sensor_') and not f.name.startswith('sensor_mag_'))

#: What the kernel derives from the declaration into the parameter vector, after the common
#: fields: the method's code, where its state keeps the gyro bias and the Kalman covariance
#: (-1: none), and the covariance kind (:data:`COVARIANCE_KINDS`).
LAYOUT_FIELDS = ('method', 'bias_slot', 'cov_slot', 'covariance_kind')

COMMON_PARAMS = tuple(f.name for f in dataclasses.fields(CommonParams)) + LAYOUT_FIELDS
N_COMMON_PARAMS = len(COMMON_PARAMS)
_PI = {name: i for i, name in enumerate(COMMON_PARAMS)}
P_G, P_GYRO_INT, P_RATE_INTERP = _PI['gravity'], _PI['gyro_integration'], _PI['rate_interpolation']
P_INIT_MODE, P_INIT_WINDOW = _PI['init_mode'], _PI['init_window']
P_INIT_ROLL, P_INIT_PITCH, P_INIT_YAW = (_PI['init_roll_deg'], _PI['init_pitch_deg'],
                                         _PI['init_yaw_deg'])
P_INIT_NORM, P_INIT_RATE = _PI['init_norm_threshold'], _PI['init_rate_threshold']
P_GYRO_BELOW, P_ACCEL_ABOVE = _PI['maneuver_gyro_below'], _PI['maneuver_accel_above']
P_ISIG = _PI['init_attitude_sigma']
P_GN, P_BI, P_BT = (_PI['sensor_gyro_noise_density'], _PI['sensor_gyro_bias_instability'],
                    _PI['sensor_gyro_bias_time'])
P_B0, P_SF, P_GMIS = (_PI['sensor_gyro_turn_on_bias'], _PI['sensor_gyro_scale_factor'],
                      _PI['sensor_gyro_misalignment'])
P_GRE = _PI['sensor_gyro_rate_error']
P_AN, P_AB, P_MIS = (_PI['sensor_accel_noise_density'], _PI['sensor_accel_bias'],
                     _PI['sensor_accel_misalignment'])
P_TDIST, P_LEVER = _PI['covariance_disturbance_time'], _PI['covariance_lever_arm']
P_BIAS_LIMIT = _PI['gyro_bias_limit']
P_R_TAU, P_R_MIN = _PI['rest_tau'], _PI['rest_min_time']
P_R_GYRO, P_R_ACCEL = _PI['rest_gyro_threshold'], _PI['rest_accel_threshold']
P_USE_MAG, P_DECL, P_MN = _PI['use_mag'], _PI['mag_declination_deg'], _PI['sensor_mag_noise']
P_MDELAY, P_MRATE = _PI['sensor_mag_delay'], _PI['sensor_mag_rate']
P_MFE, P_MET = _PI['mag_field_error'], _PI['mag_error_time']
P_MRN, P_MRD = _PI['mag_reference_norm'], _PI['mag_reference_dip_deg']
P_MNT, P_MDT, P_MRT = (_PI['mag_norm_tolerance'], _PI['mag_dip_tolerance_deg'],
                       _PI['mag_reference_time'])
P_MGATE, P_MREACQ = _PI['mag_innovation_gate'], _PI['mag_reacquire_time']
P_METHOD, P_BIAS_SLOT, P_COV_SLOT, P_COV_KIND = (_PI['method'], _PI['bias_slot'],
                                                 _PI['cov_slot'], _PI['covariance_kind'])


def slots(fields: tuple[tuple[str, int], ...], start: int = 0) -> dict[str, slice]:
    """Return consecutive slices from ``start`` for (name, length) fields."""
    out = {}
    for name, length in fields:
        out[name] = slice(start, start + length)
        start += length
    return out


#: State row of one run, shared by every method: q_ned_frd (xyzw) and euler (roll, pitch, yaw
#: rad) the estimate; omega_last (rad/s FRD) the last good rate and has_omega (0/1);
#: initialised (0/1); the accel_window accumulator: init_time (s), init_sum (m/s^2),
#: init_count, init_gyro_sum (rad/s); the rest detector: rest_gyro_lp (rad/s) and
#: rest_accel_lp (m/s^2) low-passed raw samples, rest_time (s).
COMMON_STATE = (('q_ned_frd', 4), ('euler', 3), ('omega_last', 3), ('has_omega', 1),
                ('initialised', 1), ('init_time', 1), ('init_sum', 3), ('init_count', 1),
                ('init_gyro_sum', 3), ('rest_gyro_lp', 3), ('rest_accel_lp', 3),
                ('rest_time', 1)) + (
    # The heading stage (core/estimation/heading.py): heading the correction about the world
    # vertical and the magnetometer's correlated heading error (rad), heading_bias (rad/s FRD)
    # the gyro bias the method's yaw still carries, heading_cov their covariance (5 x 5,
    # row-major), mag_ref the reference
    # field's norm (the readings' unit, 0: none yet) and dip (rad), mag_cand a steady field's
    # running norm, dip and time (s), mag_track acquired (0/1), the last state code, time
    # since the last measurement (s), time rejected by the innovation alone (s).
    ('heading', 2), ('heading_bias', 3), ('heading_cov', 25), ('mag_ref', 2),
    ('mag_cand', 3), ('mag_track', 4))
COMMON_SLOTS = slots(COMMON_STATE)
N_COMMON_STATE = max(s.stop for s in COMMON_SLOTS.values())
_S = {name: slot.start for name, slot in COMMON_SLOTS.items()}
S_Q, S_E, S_WLAST, S_HASW = _S['q_ned_frd'], _S['euler'], _S['omega_last'], _S['has_omega']
S_INIT, S_ITIME, S_ISUM, S_ICOUNT = (_S['initialised'], _S['init_time'], _S['init_sum'],
                                     _S['init_count'])
S_IGSUM = _S['init_gyro_sum']
S_RGLP, S_RALP, S_RTIME = _S['rest_gyro_lp'], _S['rest_accel_lp'], _S['rest_time']
S_HD, S_HB, S_HP = _S['heading'], _S['heading_bias'], _S['heading_cov']
S_MREF, S_MCAND, S_MTRK = _S['mag_ref'], _S['mag_cand'], _S['mag_track']

#: Output row of one sample: euler (rad; yaw gyro-propagated), q_ned_frd (xyzw), euler_accel
#: (accelerometer roll, pitch rad), w_accel, w_gyro (sum 1), maneuver (class code), valid
#: (0/1), norm_error (|norm(f) - g| / g), bias (rad/s FRD; zeros for a method without one),
#: mag_state (:data:`MAG_STATES`' index) and heading_sigma (rad, 1-sigma of the heading).
OUTPUT_SLOTS = slots((('euler', 3), ('q_ned_frd', 4), ('euler_accel', 2), ('w_accel', 1),
                      ('w_gyro', 1), ('maneuver', 1), ('valid', 1), ('norm_error', 1),
                      ('bias', 3), ('mag_state', 1), ('heading_sigma', 1)))
N_OUT = max(s.stop for s in OUTPUT_SLOTS.values())
_O = {name: slot.start for name, slot in OUTPUT_SLOTS.items()}
O_E, O_Q, O_TILT = _O['euler'], _O['q_ned_frd'], _O['euler_accel']
O_WACC, O_WGYRO, O_MAN = _O['w_accel'], _O['w_gyro'], _O['maneuver']
O_VALID, O_NERR, O_BIAS = _O['valid'], _O['norm_error'], _O['bias']
O_MAGS, O_HSIG = _O['mag_state'], _O['heading_sigma']


def param_index(params: type) -> dict[str, int]:
    """Return {field: index in the parameter vector} of a method's own parameter class."""
    return {f.name: N_COMMON_PARAMS + i for i, f in enumerate(dataclasses.fields(params))}


def state_index(state: tuple[tuple[str, int], ...]) -> dict[str, int]:
    """Return {slot: first index in the state row} of a method's own state slots."""
    return {name: slot.start for name, slot in slots(state, N_COMMON_STATE).items()}


@dataclasses.dataclass(frozen=True)
class Estimator:
    """
    The declaration of one estimator, from which everything per method is derived.

    :param name: the ``method`` value (a short lower-case word).
    :param summary: one sentence: what it does (the docs' table and the CLI help).
    :param params: a frozen dataclass of its own parameters (fields made with ``param``, with
        names no other estimator uses, as they share one flat parameter file); all of them may
        change at run time.
    :param state: (slot, length) of its own state, after the common state.
    :param reset: compiled ``reset(p, s)``: its state before the first sample (the common
        state, with the start attitude, is already written).
    :param update: compiled ``update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz,
        dt, norm_error, rate, t_roll, t_pitch, rest) -> (x, y, z, w, roll, pitch, yaw,
        w_accel)``: one sample; see :func:`auv_attitude.core.estimation.kernel.step` for what
        each input is.
    :param initialise: compiled ``initialise(p, s, ready, dt)``: called on each sample of an
        ``accel_window`` start before the first estimate (the common state holds the start
        attitude and the window's sums); ``ready`` on the one that ends the window.
    :param bias: the state slot of its gyro-bias estimate (rad/s FRD), published on
        ``imu/gyro_bias``, or None.
    :param covariance: one of :data:`COVARIANCE_KINDS`, or a function of the parameters that
        returns one (for a method whose kind depends on a choice).
    """

    name: str
    summary: str
    params: type
    state: tuple[tuple[str, int], ...]
    reset: Any
    update: Any
    initialise: Any
    bias: str | None = None
    covariance: str | Callable[[Any], str] = 'fused'

    def covariance_kind(self, params: Any) -> str:
        """Return the covariance kind for these (complete) estimator parameters."""
        kind = self.covariance(params) if callable(self.covariance) else self.covariance
        if kind not in COVARIANCE_KINDS:
            raise ValueError(f'{self.name}: covariance kind {kind!r} is not one of '
                             f'{", ".join(COVARIANCE_KINDS)}')
        return kind

    @property
    def state_slots(self) -> dict[str, slice]:
        """Return every slot of this method's state row: the common ones, then its own."""
        return {**COMMON_SLOTS, **slots(self.state, N_COMMON_STATE)}

    @property
    def state_size(self) -> int:
        """Return the length of this method's state row."""
        return N_COMMON_STATE + sum(n for _, n in self.state)


@inline
def accel_tilt(fx, fy, fz):
    """Return roll, pitch (rad) from a specific force (FRD), eq. (5) with atan2."""
    return math.atan2(-fy, -fz), math.atan2(fx, math.sqrt(fy * fy + fz * fz))


@inline
def euler_rates(roll, pitch, wx, wy, wz):
    """Return ZYX Euler-angle rates of a body rate (FRD), eq. (6), |cos(pitch)| floored."""
    sp, cp = math.sin(roll), math.cos(roll)
    st, ct = math.sin(pitch), math.cos(pitch)
    if abs(ct) < COS_MIN:
        ct = math.copysign(COS_MIN, ct)
    a = wy * sp + wz * cp
    return wx + a * st / ct, wy * cp - wz * sp, a / ct


@inline
def propagate(p, s, iq, ie, ix, iy, iz, dt):
    """
    Return the gyro prediction (q xyzw, roll, pitch, yaw) of the attitude at s[iq], s[ie].

    ``gyro_integration``: the exact quaternion exp map, or forward Euler on eq. (6).
    """
    if int(p[P_GYRO_INT]) == 0:
        x, y, z, w = qintegrate(s[iq], s[iq + 1], s[iq + 2], s[iq + 3], ix, iy, iz, dt)
        roll, pitch, yaw = qeuler(x, y, z, w)
    else:
        dr, dp, dy = euler_rates(s[ie], s[ie + 1], ix, iy, iz)
        roll = wrap(s[ie] + dt * dr)
        pitch = clip(s[ie + 1] + dt * dp, -PITCH_MAX, PITCH_MAX)
        yaw = wrap(s[ie + 2] + dt * dy)
        x, y, z, w = eulerq(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw


@inline
def tilt_output(roll, pitch, yaw):
    """Return (q, roll, pitch, yaw) of a roll and pitch blended on Euler angles, wrapped."""
    roll = wrap(roll)
    pitch = clip(pitch, -PITCH_MAX, PITCH_MAX)
    x, y, z, w = eulerq(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw


@inline
def no_reset(p, s):
    """Keep the state: the ``reset`` of a method without state of its own."""
    return None


@inline
def no_initialise(p, s, ready, dt):
    """Keep the state: the ``initialise`` of a method without state of its own."""
    return None
