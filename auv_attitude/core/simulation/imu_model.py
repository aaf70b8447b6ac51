# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Accelerometer and gyro error model (paper section 3, eqs. (2)-(3), Table 1).

Per run the constant errors are drawn once; the random-noise term is added::

    y = (I + S + M) x + b + n

with ``x`` the true specific force (m/s^2) or body rate (rad/s) in FRD body
axes at the IMU, ``S = diag(s)`` the scale-factor error, ``M`` the
misalignment / cross-axis matrix (zero diagonal, six independent off-diagonal
terms), ``b`` the turn-on bias and ``n`` Table 1's "random noise", read per
sensor as ``ImuSpec.gyro_noise_reading`` / ``accel_noise_reading`` says:
'per_sample' (white, ``n ~ N(0, sigma^2)`` drawn anew at every sample) or
'per_run' (one ``N(0, sigma^2)`` offset per axis drawn once per run and held
for the whole run, what ``0.25*randn(3,1)`` written outside the time loop
gives).  The paper (Hyun et al. 2024) does not say which; docs/IMU_MODEL.md
section 3 gives the reasons for the default.

The datasheet figures are kept in the datasheet's own units in :class:`ImuSpec`
and converted to SI once, in :func:`spec_si`.  Arrays carry a leading run axis
``R`` and a sample axis ``S``: ``(R, S, 3)``.  Random generators are always
passed in explicitly.  The per-sample loop of :func:`measure_counted` is compiled
by numba (on-disk cache).  See ``docs/IMU_MODEL.md`` for the conventions and the
error budget.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, NamedTuple

from auv_attitude.core import frames
from auv_attitude.core.compiled import jit
from auv_attitude.core.params import ConfigError, from_mapping, param, validate
import numpy as np

STANDARD_GRAVITY = 9.80665  # m/s^2, the conventional value of 1 g
DEG = math.pi / 180.0  # rad per degree

SPEC_IS_CHOICES = ('sigma', 'max')
NOISE_IS_CHOICES = ('per_sample', 'density')
GYRO_SAMPLING_CHOICES = ('interval_mean', 'point')
NOISE_READING_CHOICES = ('per_sample', 'per_run')

_TABLE1 = 'paper Table 1'


@dataclasses.dataclass(frozen=True)
class ImuSpec:
    """
    Datasheet description of the IMU, in the datasheet's units.

    ``spec_is`` says how bias, scale factor and misalignment figures are read
    ('sigma': 1-sigma of a zero-mean normal; 'max': bound of a uniform
    distribution in [-value, +value]).  ``noise_is`` says how the noise figures
    are read ('per_sample': 1-sigma of each sample, independent of the rate;
    'density': one-sided amplitude spectral density per sqrt(Hz), so that
    sigma_sample = density * sqrt(rate / 2) behind an ideal anti-alias filter
    at the Nyquist frequency).  ``gyro_noise_reading`` and ``accel_noise_reading``
    say whether the noise is white ('per_sample') or one constant offset per run
    ('per_run', the default: the reading that reproduces the paper, see
    docs/IMU_MODEL.md section 3; then the figure is the 1-sigma of that offset
    and ``noise_is`` must be 'per_sample').
    """

    accel_bias: float = param(
        0.1, unit='mg', low=0.0, high=100.0, source=_TABLE1,
        description='accelerometer turn-on bias per axis, drawn once per run')
    accel_scale_factor: float = param(
        300.0, unit='ppm', low=0.0, high=1.0e5, source=_TABLE1,
        description='accelerometer scale-factor error per axis, drawn once per run')
    accel_misalignment: float = param(
        10.0, unit='mrad', low=0.0, high=100.0, source=_TABLE1,
        description='accelerometer misalignment, each of the six off-diagonal terms')
    accel_noise: float = param(
        1.0, unit='mg (per sample) or mg/sqrt(Hz) (density)', low=0.0, high=100.0,
        source=_TABLE1 + ' (random noise, 1-sigma)',
        description='accelerometer random noise per axis, 1-sigma, read as noise_is and '
                    'accel_noise_reading say')
    gyro_bias: float = param(
        80.0, unit='deg/h', low=0.0, high=36000.0, source=_TABLE1,
        description='gyro turn-on bias per axis, drawn once per run')
    gyro_scale_factor: float = param(
        5000.0, unit='ppm', low=0.0, high=1.0e5, source=_TABLE1,
        description='gyro scale-factor error per axis, drawn once per run')
    gyro_misalignment: float = param(
        1.0, unit='deg', low=0.0, high=10.0, source=_TABLE1,
        description='gyro misalignment, each of the six off-diagonal terms')
    gyro_noise: float = param(
        0.25, unit='deg/s (per sample) or deg/s/sqrt(Hz) (density)', low=0.0, high=10.0,
        source=_TABLE1 + ' (random noise, 1-sigma)',
        description='gyro random noise per axis, 1-sigma, read as noise_is and '
                    'gyro_noise_reading say')
    spec_is: str = param(
        'sigma', unit='', choices=SPEC_IS_CHOICES,
        source='design choice; the paper does not say (docs/IMU_MODEL.md section 3)',
        description="'sigma': bias, SF and misalignment figures are 1-sigma of a normal; "
                    "'max': they bound a uniform distribution in [-value, value]")
    noise_is: str = param(
        'per_sample', unit='', choices=NOISE_IS_CHOICES,
        source='design choice; the paper gives a plain 1 mg / 0.25 deg/s',
        description="'per_sample': noise figures are the 1-sigma of one sample at any rate; "
                    "'density': one-sided density, sigma_sample = density*sqrt(rate/2)")
    gyro_noise_reading: str = param(
        'per_run', unit='', choices=NOISE_READING_CHOICES,
        source=_TABLE1 + ' does not say; docs/IMU_MODEL.md section 3',
        description="gyro random noise: 'per_sample' white noise drawn at every sample, or "
                    "'per_run' one N(0, gyro_noise^2) offset per axis held for the whole run")
    accel_noise_reading: str = param(
        'per_run', unit='', choices=NOISE_READING_CHOICES,
        source=_TABLE1 + ' does not say; docs/IMU_MODEL.md section 3',
        description="accelerometer random noise: 'per_sample' white noise drawn at every "
                    "sample, or 'per_run' one N(0, accel_noise^2) offset per axis per run")
    gyro_sampling: str = param(
        'interval_mean', unit='', choices=GYRO_SAMPLING_CHOICES,
        source='a MEMS gyro integrates (filters) its rate between two output samples',
        description="what one gyro sample is: 'interval_mean' the mean rate over the interval "
                    "that ends at it (the rotation between two samples over dt), or 'point' "
                    'the rate at the sample instant')
    r_imu: tuple = param(
        (0.0, 0.0, 0.05), unit='m', low=-5.0, high=5.0, length=3,
        source='assumed (5 cm, docs/IMU_MODEL.md section 5); paper: IMU near the CG',
        description='IMU position from the body origin, FRD body axes (x fwd, y stbd, z down)')
    g: float = param(
        STANDARD_GRAVITY, unit='m/s^2', low=9.7, high=9.9, source='standard gravity',
        description='value of 1 g used to convert the mg and g figures to m/s^2')
    clip_to_range: bool = param(
        True, unit='', source='typical MEMS IMU (e.g. +-2000 deg/s, +-16 g full scale)',
        description='saturate each measured axis at the sensor full-scale range')
    gyro_range: float = param(
        2000.0, unit='deg/s', low=1.0, high=1.0e5,
        source='typical MEMS full scale; launch peak roll rate is about 154 deg/s',
        description='gyro full-scale range per axis (+-value)')
    accel_range: float = param(
        16.0, unit='g', low=0.1, high=1000.0,
        source='typical MEMS full scale; launch peak specific force is about 1.4 g',
        description='accelerometer full-scale range per axis (+-value)')

    def __post_init__(self) -> None:
        """Validate every field against its declared type, range, length and choices."""
        validate(self)
        if self.noise_is == 'density':
            for name in ('gyro_noise_reading', 'accel_noise_reading'):
                if getattr(self, name) == 'per_run':
                    raise ConfigError(
                        f"parameter {name!r}: 'per_run' reads the noise figure as the 1-sigma "
                        'of a constant offset, which has no spectral density; use it with '
                        'noise_is per_sample')


def load_imu_spec(flat: Mapping[str, Any], *, prefix: str = 'imu.') -> ImuSpec:
    """
    Build an :class:`ImuSpec` from flat dotted parameter names.

    :param flat: flat mapping, e.g. from ``params.load_parameter_file``
        (``{'imu.gyro_bias': 80.0, ...}``); names outside ``prefix`` are ignored.
    :param prefix: prefix of the IMU parameters.
    :return: the validated spec; missing names keep their defaults.
    :raises ConfigError: naming the offending parameter.
    """
    return from_mapping(ImuSpec, flat, prefix=prefix)


class SiSpec(NamedTuple):
    """The magnitudes of an :class:`ImuSpec` in SI units (still 'sigma' or 'max' figures)."""

    accel_bias: float          # m/s^2
    accel_scale_factor: float  # dimensionless
    accel_misalignment: float  # rad
    accel_noise: float         # m/s^2 per sample, or m/s^2/sqrt(Hz) when noise_is='density'
    gyro_bias: float           # rad/s
    gyro_scale_factor: float   # dimensionless
    gyro_misalignment: float   # rad
    gyro_noise: float          # rad/s per sample, or rad/s/sqrt(Hz) when noise_is='density'
    accel_range: float         # m/s^2
    gyro_range: float          # rad/s


def spec_si(spec: ImuSpec) -> SiSpec:
    """
    Convert the datasheet figures to SI, once.

    mg -> m/s^2 with ``spec.g``; ppm -> 1e-6; mrad -> 1e-3 rad; deg/h -> rad/s;
    deg, deg/s -> rad, rad/s; g -> m/s^2.

    :param spec: the IMU spec.
    :return: the same magnitudes in SI units.
    """
    mg = 1.0e-3 * spec.g
    return SiSpec(
        accel_bias=spec.accel_bias * mg,
        accel_scale_factor=spec.accel_scale_factor * 1.0e-6,
        accel_misalignment=spec.accel_misalignment * 1.0e-3,
        accel_noise=spec.accel_noise * mg,
        gyro_bias=spec.gyro_bias * DEG / 3600.0,
        gyro_scale_factor=spec.gyro_scale_factor * 1.0e-6,
        gyro_misalignment=spec.gyro_misalignment * DEG,
        gyro_noise=spec.gyro_noise * DEG,
        accel_range=spec.accel_range * spec.g,
        gyro_range=spec.gyro_range * DEG,
    )


def _check_rate(rate_hz: float) -> float:
    rate = float(rate_hz)
    if not math.isfinite(rate) or rate <= 0.0:
        raise ValueError(f'rate_hz must be a positive finite number, got {rate_hz!r}')
    return rate


def noise_sigma(spec: ImuSpec, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the per-sample 1-sigma of the random-noise term at a given sample rate.

    'per_sample': the figure itself (the rate is checked but does not change it).
    'density': ``density * sqrt(rate_hz / 2)`` (one-sided density, ideal
    anti-alias filter with bandwidth rate/2).  Under the 'per_run' reading this
    is the 1-sigma of the per-run offset (the spread of one sample over runs);
    :func:`white_noise_sigma` gives the white part only.

    :param spec: the IMU spec.
    :param rate_hz: IMU sample rate, Hz.
    :return: ``(accel_sigma (3,) m/s^2, gyro_sigma (3,) rad/s)``, per axis.
    """
    rate = _check_rate(rate_hz)
    si = spec_si(spec)
    factor = 1.0 if spec.noise_is == 'per_sample' else math.sqrt(rate / 2.0)
    return (np.full(3, si.accel_noise * factor), np.full(3, si.gyro_noise * factor))


def white_noise_sigma(spec: ImuSpec, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the 1-sigma of the sample-to-sample (white) noise at a given sample rate.

    As :func:`noise_sigma` for a sensor read 'per_sample'; zero for a sensor read
    'per_run' (its random noise is a constant offset, no white noise is left).

    :param spec: the IMU spec.
    :param rate_hz: IMU sample rate, Hz.
    :return: ``(accel_sigma (3,) m/s^2, gyro_sigma (3,) rad/s)``, per axis.
    """
    accel_sigma, gyro_sigma = noise_sigma(spec, rate_hz)
    if spec.accel_noise_reading == 'per_run':
        accel_sigma = np.zeros(3)
    if spec.gyro_noise_reading == 'per_run':
        gyro_sigma = np.zeros(3)
    return accel_sigma, gyro_sigma


def noise_covariance(spec: ImuSpec, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the variances of the random-noise term for the sensor_msgs/Imu covariance diagonals.

    ``noise_sigma ** 2`` under either reading: for a consumer that does not know
    the run's draw, a 'per_run' offset is an error of that variance on every
    sample, as white noise is (docs/IMU_MODEL.md section 4).  The diagonal is
    the same in FRD and FLU (the axis flips only change the signs of
    off-diagonal terms, which are zero here).  The turn-on biases (under 1 % of
    these variances at Table 1) and the scale-factor and misalignment errors
    (proportional to the motion) are not included.

    :param spec: the IMU spec.
    :param rate_hz: IMU sample rate, Hz.
    :return: ``(accel_var (3,) (m/s^2)^2, gyro_var (3,) (rad/s)^2)``.
    """
    accel_sigma, gyro_sigma = noise_sigma(spec, rate_hz)
    return accel_sigma ** 2, gyro_sigma ** 2


def random_walk(spec: ImuSpec, rate_hz: float) -> tuple[float, float]:
    """
    Return the velocity and angle random walk implied by the noise at a rate.

    ``VRW = sigma_a * sqrt(dt)`` and ``ARW = sigma_g * sqrt(dt)``: the 1-sigma
    growth of the integrated noise, per sqrt(s).  With 'per_sample' noise these
    depend on the rate; with 'density' they do not (density / sqrt(2)).  A sensor
    read 'per_run' has no white noise and so no random walk (0): its offset
    integrates to a ramp, like a bias.

    :param spec: the IMU spec.
    :param rate_hz: IMU sample rate, Hz.
    :return: ``(vrw m/s/sqrt(s), arw rad/sqrt(s))``.
    """
    accel_sigma, gyro_sigma = white_noise_sigma(spec, rate_hz)
    root_dt = math.sqrt(1.0 / _check_rate(rate_hz))
    return float(accel_sigma[0] * root_dt), float(gyro_sigma[0] * root_dt)


@dataclasses.dataclass(frozen=True)
class ImuErrors:
    """
    Sensor errors of R Monte Carlo runs, SI units, FRD body axes.

    :param accel_bias: (R, 3) m/s^2.
    :param accel_scale: (R, 3) scale-factor errors, dimensionless (diagonal of S).
    :param accel_misalignment: (R, 3, 3) rad, zero diagonal.
    :param accel_noise_sigma: (3,) m/s^2, 1-sigma of the random noise of one sample.
    :param gyro_bias: (R, 3) rad/s.
    :param gyro_scale: (R, 3) dimensionless.
    :param gyro_misalignment: (R, 3, 3) rad, zero diagonal.
    :param gyro_noise_sigma: (3,) rad/s, 1-sigma of the random noise of one sample.
    :param rate_hz: sample rate the noise sigmas were computed for, Hz, or None
        (per-sample noise drawn without a rate: valid at any rate).
    :param accel_noise_reading: 'per_sample' (white) or 'per_run' (one offset per run).
    :param gyro_noise_reading: 'per_sample' (white) or 'per_run' (one offset per run).
    """

    accel_bias: np.ndarray
    accel_scale: np.ndarray
    accel_misalignment: np.ndarray
    accel_noise_sigma: np.ndarray
    gyro_bias: np.ndarray
    gyro_scale: np.ndarray
    gyro_misalignment: np.ndarray
    gyro_noise_sigma: np.ndarray
    rate_hz: float | None
    accel_noise_reading: str = 'per_sample'
    gyro_noise_reading: str = 'per_sample'

    @property
    def runs(self) -> int:
        """Return the number of runs R."""
        return int(self.accel_bias.shape[0])

    def accel_matrix(self) -> np.ndarray:
        """
        Return the accelerometer error matrix ``S + M`` (without I).

        :return: (R, 3, 3).
        """
        return _error_matrix(self.accel_scale, self.accel_misalignment)

    def gyro_matrix(self) -> np.ndarray:
        """
        Return the gyro error matrix ``S + M`` (without I).

        :return: (R, 3, 3).
        """
        return _error_matrix(self.gyro_scale, self.gyro_misalignment)


def _error_matrix(scale: np.ndarray, misalignment: np.ndarray) -> np.ndarray:
    out = np.array(misalignment, dtype=float, copy=True)
    idx = np.arange(3)
    out[:, idx, idx] += scale
    return out


_OFF_DIAGONAL = (np.array([0, 0, 1, 1, 2, 2]), np.array([1, 2, 0, 2, 0, 1]))


def _misalignment(draws: np.ndarray) -> np.ndarray:
    out = np.zeros((draws.shape[0], 3, 3))
    out[:, _OFF_DIAGONAL[0], _OFF_DIAGONAL[1]] = draws
    return out


def draw_errors(spec: ImuSpec, runs: int, rng: np.random.Generator, *,
                rate_hz: float | None = None) -> ImuErrors:
    """
    Draw the constant sensor errors of ``runs`` Monte Carlo runs.

    One block of ``(runs, 24)`` unit draws is taken from ``rng``, in this column
    order: accel bias xyz, accel SF xyz, accel misalignment (xy, xz, yx, yz, zx,
    zy), gyro bias, gyro SF, gyro misalignment.  Each row is one run, so the
    first k runs of a draw are the same for any ``runs >= k`` with the same
    seed.  'sigma' draws standard normals; 'max' draws uniforms in [-1, 1)
    (std = value / sqrt(3)).  Both are scaled by the SI figures.  The random
    noise is not drawn here but in :func:`measure_counted`, under either reading.

    :param spec: the IMU spec.
    :param runs: number of runs R >= 1.
    :param rng: seeded numpy Generator (consumed: 24 * R values).
    :param rate_hz: IMU sample rate, Hz.  Required when ``spec.noise_is`` is
        'density' (it sets the per-sample sigma); with 'per_sample' noise it is
        only checked and recorded.
    :return: the errors, SI, FRD body axes.
    :raises ValueError: on a bad run count or rate, or a missing rate for 'density'.
    """
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ValueError(f'runs must be a positive integer, got {runs!r}')
    si = spec_si(spec)
    if spec.spec_is == 'sigma':
        unit = rng.standard_normal((int(runs), 24))
    else:
        unit = rng.uniform(-1.0, 1.0, size=(int(runs), 24))
    if rate_hz is None:
        if spec.noise_is == 'density':
            raise ValueError("rate_hz is required when noise_is is 'density'")
        accel_sigma, gyro_sigma = noise_sigma(spec, 1.0)  # per-sample: rate-independent
    else:
        rate_hz = _check_rate(rate_hz)
        accel_sigma, gyro_sigma = noise_sigma(spec, rate_hz)
    return ImuErrors(
        accel_bias=si.accel_bias * unit[:, 0:3],
        accel_scale=si.accel_scale_factor * unit[:, 3:6],
        accel_misalignment=_misalignment(si.accel_misalignment * unit[:, 6:12]),
        accel_noise_sigma=accel_sigma,
        gyro_bias=si.gyro_bias * unit[:, 12:15],
        gyro_scale=si.gyro_scale_factor * unit[:, 15:18],
        gyro_misalignment=_misalignment(si.gyro_misalignment * unit[:, 18:24]),
        gyro_noise_sigma=gyro_sigma,
        rate_hz=rate_hz,
        accel_noise_reading=spec.accel_noise_reading,
        gyro_noise_reading=spec.gyro_noise_reading,
    )


def sampled_rate(q_ned_frd: np.ndarray, omega_frd: np.ndarray, rate_hz: float,
                 sampling: str) -> np.ndarray:
    """
    Return the true body rate as a gyro sampling it reads it.

    :param q_ned_frd: (R, S, 4) xyzw true attitude at the samples.
    :param omega_frd: (R, S, 3) true body rate at the samples, rad/s, FRD.
    :param rate_hz: sample rate, Hz.
    :param sampling: 'point' (the rate at the instant) or 'interval_mean' (the rotation from
        the previous sample to this one over the interval, ``Log(q[k-1]^-1 q[k]) * rate``;
        the first sample, which has no interval, reads its instant rate).
    :return: (R, S, 3) rad/s, FRD.
    """
    if sampling == 'point':
        return omega_frd
    if sampling != 'interval_mean':
        raise ValueError(f'gyro sampling {sampling!r}: expected one of '
                         f'{", ".join(GYRO_SAMPLING_CHOICES)}')
    d = frames.quat_multiply(frames.quat_conjugate(q_ned_frd[:, :-1]), q_ned_frd[:, 1:])
    d = np.where(d[..., 3:4] < 0.0, -d, d)  # the short way round
    v = d[..., :3]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, d[..., 3:4])
    with np.errstate(invalid='ignore', divide='ignore'):
        axis = np.where(s > 0.0, v / s, 0.0)
    out = np.empty(np.broadcast_shapes(q_ned_frd.shape[:-1] + (3,), omega_frd.shape))
    out[...] = omega_frd
    out[:, 1:] = axis * angle * float(rate_hz)
    return out


def lever_arm_specific_force(f_origin_frd: np.ndarray, omega_frd: np.ndarray,
                             omega_dot_frd: np.ndarray, r_imu_frd: np.ndarray) -> np.ndarray:
    """
    Move a specific force from the body origin to the IMU position.

    ``f_imu = f_origin + omega_dot x r + omega x (omega x r)`` (rigid body).

    :param f_origin_frd: (R, S, 3) specific force at the body origin, m/s^2, FRD.
    :param omega_frd: (R, S, 3) body rate, rad/s, FRD.
    :param omega_dot_frd: (R, S, 3) body angular acceleration, rad/s^2, FRD.
    :param r_imu_frd: (3,) (or broadcastable) IMU position from the origin, m, FRD.
    :return: (R, S, 3) specific force at the IMU, m/s^2, FRD.
    """
    f = np.asarray(f_origin_frd, dtype=float)
    w = np.asarray(omega_frd, dtype=float)
    w_dot = np.asarray(omega_dot_frd, dtype=float)
    r = np.broadcast_to(np.asarray(r_imu_frd, dtype=float), w.shape)
    return f + np.cross(w_dot, r) + np.cross(w, np.cross(w, r))


class Measurement(NamedTuple):
    """Measured IMU samples and how many were clipped."""

    f_meas_frd: np.ndarray      # (R, S, 3) m/s^2, FRD
    omega_meas_frd: np.ndarray  # (R, S, 3) rad/s, FRD
    accel_clipped: np.ndarray   # (R,) samples with any accel axis at full scale
    gyro_clipped: np.ndarray    # (R,) samples with any gyro axis at full scale


def measure_counted(spec: ImuSpec, errors: ImuErrors, f_true_frd: np.ndarray,
                    omega_true_frd: np.ndarray, rng: np.random.Generator) -> Measurement:
    """
    Apply the error model to true IMU signals and count the clipped samples.

    ``y = x + (S + M) x + b + sigma * z``, then (if ``spec.clip_to_range``)
    each axis is saturated at the full-scale range.  The unit normals ``z`` are
    drawn from ``rng`` as one ``(R, S, 3)`` block for the accelerometer, then one
    for the gyro, under either reading: 'per_sample' uses every sample's ``z``
    (white noise); 'per_run' holds the first sample's ``z`` of each run for the
    whole run (a constant N(0, sigma^2) offset per axis).  So the stream is
    consumed the same way under both readings: one sensor's reading changes
    neither the other sensor's noise nor any other error, and 'per_sample' is
    what it always was, bit for bit.

    :param spec: the IMU spec (for the range clip).
    :param errors: the per-run errors, from :func:`draw_errors`.
    :param f_true_frd: (R, S, 3) or (1, S, 3) true specific force at the IMU,
        m/s^2, FRD (see :func:`lever_arm_specific_force`).
    :param omega_true_frd: (R, S, 3) or (1, S, 3) true body rate, rad/s, FRD.
    :param rng: seeded numpy Generator for the noise.
    :return: measured specific force and rate, (R, S, 3) FRD, and the per-run
        counts of clipped samples.
    """
    runs = errors.runs
    si = spec_si(spec)
    f_true = _true_signal(f_true_frd, runs, 'f_true_frd')
    omega_true = _true_signal(omega_true_frd, runs, 'omega_true_frd')
    # One buffer of unit normals, filled for the accelerometer, then for the gyro.
    unit = np.empty((runs,) + f_true.shape[1:])
    f_meas, accel_clipped = _apply(errors.accel_matrix(), errors.accel_bias,
                                   errors.accel_noise_sigma, errors.accel_noise_reading,
                                   f_true, unit, rng, spec.clip_to_range, si.accel_range)
    if omega_true.shape[1:] != unit.shape[1:]:
        unit = np.empty((runs,) + omega_true.shape[1:])
    omega_meas, gyro_clipped = _apply(errors.gyro_matrix(), errors.gyro_bias,
                                      errors.gyro_noise_sigma, errors.gyro_noise_reading,
                                      omega_true, unit, rng, spec.clip_to_range, si.gyro_range)
    return Measurement(f_meas, omega_meas, accel_clipped, gyro_clipped)


def measure(spec: ImuSpec, errors: ImuErrors, f_true_frd: np.ndarray,
            omega_true_frd: np.ndarray, rng: np.random.Generator
            ) -> tuple[np.ndarray, np.ndarray]:
    """
    Apply the error model to true IMU signals.

    Same as :func:`measure_counted` without the clip counts.

    :param spec: the IMU spec (for the range clip).
    :param errors: the per-run errors, from :func:`draw_errors`.
    :param f_true_frd: (R, S, 3) or (1, S, 3) true specific force at the IMU, m/s^2, FRD.
    :param omega_true_frd: (R, S, 3) or (1, S, 3) true body rate, rad/s, FRD.
    :param rng: seeded numpy Generator for the noise.
    :return: ``(f_meas_frd, omega_meas_frd)``, each (R, S, 3): m/s^2 and rad/s, FRD.
    """
    out = measure_counted(spec, errors, f_true_frd, omega_true_frd, rng)
    return out.f_meas_frd, out.omega_meas_frd


def _true_signal(x: np.ndarray, runs: int, name: str) -> np.ndarray:
    """Return a true signal as a float64 (R, S, 3) or (1, S, 3) array, checked."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 3 or x.shape[-1] != 3 or x.shape[0] not in (1, runs):
        raise ValueError(f'{name} must have shape ({runs}, S, 3) or (1, S, 3), got {x.shape}')
    if x.shape[0] > 1 and x.strides[0] == 0:  # one signal broadcast to every run
        x = x[:1]
    return np.ascontiguousarray(x)


def _apply(matrix: np.ndarray, bias: np.ndarray, sigma: np.ndarray, reading: str,
           x: np.ndarray, unit: np.ndarray, rng: np.random.Generator, clip: bool,
           limit: float) -> tuple[np.ndarray, np.ndarray]:
    """
    Return one sensor's measurements and per-run clip counts (see :func:`measure_counted`).

    :param matrix: (R, 3, 3) S + M; ``bias`` (R, 3); ``sigma`` (3,) noise 1-sigma.
    :param reading: 'per_sample' or 'per_run'.
    :param x: (R, S, 3) or (1, S, 3) true signal.
    :param unit: (R, S, 3) work buffer, filled with unit normals from ``rng``.
    :param rng: seeded numpy Generator.
    :param clip: saturate at ``limit`` (full-scale range, the signal's unit).
    :return: (R, S, 3) measurements and (R,) counts of samples with any axis at full scale.
    """
    if reading not in NOISE_READING_CHOICES:
        raise ValueError(f'noise reading must be one of {", ".join(NOISE_READING_CHOICES)}, '
                         f'got {reading!r}')
    rng.standard_normal(out=unit)  # drawn whole under both readings (same stream use)
    out = np.empty(unit.shape)
    clipped = np.zeros(unit.shape[0], dtype=np.int64)
    _measure(np.ascontiguousarray(matrix, dtype=float), np.ascontiguousarray(bias, dtype=float),
             np.ascontiguousarray(sigma, dtype=float), reading == 'per_run',
             x, unit, bool(clip), float(limit), out, clipped)
    return out, clipped.astype(int)


@jit
def _measure(matrix, bias, sigma, per_run, x, unit, clip, limit, out, clipped):
    """
    Write ``y = x + (S + M) x + b + sigma * z`` (then the range clip) into ``out``, compiled.

    ``(S + M) x`` is summed over the axes in the order x, z, y: the order numpy's einsum gave
    (the vectorised version this replaces), so the measurements are the same to the bit.
    Under 'per_run' every sample of a run takes the run's first unit normal.  ``clipped[r]``
    counts the samples of run r with any axis at or beyond ``limit`` before the clip.
    """
    shared = x.shape[0] == 1
    for r in range(out.shape[0]):
        xr = x[0] if shared else x[r]
        for k in range(out.shape[1]):
            kz = 0 if per_run else k
            x0, x1, x2 = xr[k, 0], xr[k, 1], xr[k, 2]
            hit = False
            for i in range(3):
                m = (matrix[r, i, 0] * x0 + matrix[r, i, 2] * x2) + matrix[r, i, 1] * x1
                y = xr[k, i] + m + bias[r, i] + unit[r, kz, i] * sigma[i]
                if clip:
                    if abs(y) >= limit:
                        hit = True
                    y = min(max(y, -limit), limit)
                out[r, k, i] = y
            if hit:
                clipped[r] += 1
