# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude calibrate``: a sensor profile from a recording of the IMU at rest.

:func:`read_rest` reads the recording with the readers of :mod:`auv_attitude.apps.imu_log`
(a bag's IMU topic, a CSV in the import format, a BROAD trial), keeping non-finite samples so
that :func:`calibrate` counts and skips them.  :func:`calibrate` computes each gyro and
accelerometer axis's Allan deviation and reads the figures off it
(:mod:`auv_attitude.core.analysis.allan`), the turn-on biases from the means, and says what
makes the figures doubtful: skipped samples, non-uniform stamps, motion (an axis whose spread
is far above its white noise), a record too short for a bias instability or a rate random
walk.  :func:`profile_text` writes the figures as a sensor profile in the format of
``config/sensors/*.yaml`` (read by :func:`auv_attitude.core.estimation.estimators.load_profile`),
each figure's source in a comment beside it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
import textwrap

from auv_attitude.apps import imu_log
from auv_attitude.core.analysis import allan
from auv_attitude.core.estimation.common import STANDARD_GRAVITY
from auv_attitude.ros import convert, graph
import numpy as np

#: Shortest record calibrate takes, s.
MIN_RECORD_S = 10.0
#: An axis whose spread exceeds its sample-to-sample noise this many times is moving.
MOTION_RATIO = 3.0
#: A stamp interval that differs from the median by more than this fraction is non-uniform.
STAMP_TOLERANCE = 0.01
AXES = ('x', 'y', 'z')
#: Longest line of the profile (the shipped profiles' and the code's).
WIDTH = 99
#: What the profile's figures cannot be measured at rest (the node keeps its own values).
NOT_AT_REST = ('sensor_gyro_scale_factor', 'sensor_gyro_misalignment', 'sensor_gyro_rate_error',
               'sensor_accel_misalignment')


class CalibrationError(ValueError):
    """A recording calibrate cannot use: one line naming the file and the problem."""


@dataclasses.dataclass(frozen=True)
class SensorCurve:
    """One sensor's three axes: Allan deviation ``adev`` (M, 3) at ``tau`` (M,), the fits."""

    name: str
    unit: str
    tau: np.ndarray
    adev: np.ndarray
    fits: tuple
    mean: np.ndarray
    std: np.ndarray


@dataclasses.dataclass(frozen=True)
class Calibration:
    """
    What calibrate found in a rest recording.

    ``samples`` used (``skipped`` non-finite ones left out), ``dt`` the median interval (s),
    ``duration`` = samples * dt, ``span`` the first and last stamp (s); ``gyro`` and ``accel``
    the curves; ``accel_along`` = |mean f| - g (m/s^2), the accelerometer bias along the mean
    direction of gravity; ``notes`` what the figures rest on, ``warnings`` what makes them
    doubtful.
    """

    source: Path
    info: str
    samples: int
    skipped: int
    dt: float
    duration: float
    span: tuple[float, float]
    gravity: float
    gyro: SensorCurve
    accel: SensorCurve
    accel_along: float
    notes: list
    warnings: list


def read_rest(path, *, imu_topic: str = graph.IMU_RAW.absolute(), start: float | None = None,
              end: float | None = None) -> imu_log.ImuLog:
    """
    Read a recording (bag, CSV, BROAD HDF5) as calibrate takes it: non-finite samples kept.

    :param path: the file or bag.
    :param imu_topic: a bag's IMU topic.
    :param start: keep samples from this time, s (None: from the first).
    :param end: keep samples before this time, s (None: to the last).
    :return: the log.
    :raises imu_log.LogError: an unreadable recording, or an empty window.
    """
    return imu_log.open_log(path, imu_topic=imu_topic, finite=False).window(start, end).read()


def _stamps(t_ns: np.ndarray) -> tuple[float, str | None]:
    """Return the median interval (s) and a note when the stamps are not uniform."""
    d = np.diff(t_ns) / convert.NS_PER_S
    dt = float(np.median(d))
    off = np.abs(d - dt) > STAMP_TOLERANCE * dt
    if not off.any():
        return dt, None
    gaps = int((d > 1.5 * dt).sum())
    return dt, (f'non-uniform stamps: {int(off.sum())} of {len(d)} intervals differ from the '
                f'median {dt * 1e3:.4g} ms by more than {STAMP_TOLERANCE:.0%} (from '
                f'{d.min() * 1e3:.4g} to {d.max() * 1e3:.4g} ms; {gaps} gaps longer than 1.5 '
                'intervals); the Allan deviation takes the samples as uniform at the median')


def _curve(name: str, unit: str, x: np.ndarray, dt: float, duration: float) -> SensorCurve:
    tau, adev = allan.allan_deviation(x, dt)
    fits = tuple(allan.fit_axis(tau, adev[:, i], duration) for i in range(3))
    return SensorCurve(name=name, unit=unit, tau=tau, adev=adev, fits=fits,
                       mean=x.mean(axis=0), std=x.std(axis=0))


def calibrate(log: imu_log.ImuLog, *, gravity: float = STANDARD_GRAVITY) -> Calibration:
    """
    Compute the noise figures and turn-on biases of a recording at rest.

    :param log: the recording (non-finite samples allowed: counted and skipped).
    :param gravity: the local gravity, m/s^2 (the accelerometer bias is |mean f| - it).
    :return: the calibration.
    :raises CalibrationError: fewer than :data:`MIN_RECORD_S` of finite samples.
    """
    good = np.all(np.isfinite(log.omega_flu), axis=1) & np.all(np.isfinite(log.f_flu), axis=1)
    skipped = int((~good).sum())
    t_ns, omega, f = log.t_ns[good], log.omega_flu[good], log.f_flu[good]
    n = len(t_ns)
    where = f'{log.source}' + (f' ({log.info})' if log.info else '')
    if n < 2 * allan.MIN_CLUSTERS:
        raise CalibrationError(f'{where}: {n} finite samples ({skipped} non-finite); '
                               f'calibrate needs at least {MIN_RECORD_S:g} s at rest')
    dt, stamp_note = _stamps(t_ns)
    duration = n * dt
    if duration < MIN_RECORD_S:
        raise CalibrationError(f'{where}: {duration:.2f} s of finite samples ({n} at '
                               f'{1.0 / dt:.4g} Hz); calibrate needs at least '
                               f'{MIN_RECORD_S:g} s at rest ({allan.MIN_BIAS_RECORD_S:g} s for '
                               'a bias instability)')
    notes, warnings = [], []
    if skipped:
        warnings.append(f'{skipped} samples with a non-finite gyro or accelerometer value '
                        f'skipped (of {len(log.t_ns)})')
    if stamp_note:
        warnings.append(stamp_note)
    gyro = _curve('gyro', 'rad/s', omega, dt, duration)
    accel = _curve('accel', 'm/s^2', f, dt, duration)
    for curve in (gyro, accel):
        for axis, fit, std, white in zip(AXES, curve.fits, curve.std, curve.adev[0]):
            if std > MOTION_RATIO * white:
                warnings.append(f'motion: {curve.name}_{axis} spreads {std:.3g} {curve.unit} '
                                f'(std), {std / white:.1f} times its sample-to-sample noise '
                                f'({white:.3g}, the Allan deviation at one sample); was the '
                                'IMU at rest? (select the rest with --start/--end)')
            if fit.white_taus[0] > 4.0 * dt:
                warnings.append(f'{curve.name}_{axis}: no -1/2 slope at the shortest cluster '
                                f'times (its line starts at tau {fit.white_taus[0]:.3g} s): '
                                'the noise density is doubtful')
    norm = float(np.linalg.norm(accel.mean))
    if duration < allan.MIN_BIAS_RECORD_S:
        notes.append(f'the record is {duration:.1f} s: no bias instability (it needs '
                     f'{allan.MIN_BIAS_RECORD_S:g} s)')
    return Calibration(source=Path(log.source), info=log.info, samples=n, skipped=skipped,
                       dt=dt, duration=duration,
                       span=(t_ns[0] / convert.NS_PER_S, t_ns[-1] / convert.NS_PER_S),
                       gravity=gravity, gyro=gyro, accel=accel, accel_along=norm - gravity,
                       notes=notes, warnings=warnings)


def _num(value: float) -> str:
    """Return a figure as YAML reads a float (a dot and a signed exponent)."""
    return f'{value:.3e}'


def _per_axis(values, fmt='{:.3g}') -> str:
    return ', '.join(f'{a} {fmt.format(v)}' for a, v in zip(AXES, values))


def _largest(fits, field: str):
    """Return (index, value) of the largest resolved figure of three axes (None: none)."""
    values = [getattr(fit, field) for fit in fits]
    known = [(v, i) for i, v in enumerate(values) if v is not None]
    if not known:
        return None, None
    v, i = max(known)
    return i, v


def profile_entries(cal: Calibration) -> list:
    """
    Return the profile as [(name or None, value, unit, [comment lines])], in the file's order.

    A None name is a figure without a profile parameter (comments only); a None value a
    parameter that the recording cannot give (written as a comment, so the node keeps its own).
    """
    g, a = cal.gyro, cal.accel
    out = []

    def noise(curve, name, unit):
        i, v = _largest(curve.fits, 'noise_density')
        out.append((name, v, unit, [
            f'Allan deviation of the {curve.name}, the -1/2 line at tau {allan.TAU_WHITE:g} s: '
            f'the largest axis of {_per_axis(f.noise_density for f in curve.fits)}',
            f'({AXES[i]}: {curve.fits[i].white_note})']))

    def bias_instability(curve, name, time_name):
        i, v = _largest(curve.fits, 'bias_instability')
        if v is None:
            out.append((name, None, curve.unit, [
                f'{curve.name} bias instability {curve.fits[0].bias_note} (x; '
                f'y, z alike): the node keeps its value']))
            out.append((time_name, None, 's', ['no bias instability: no correlation time']))
            return
        fit = curve.fits[i]
        notes = ', '.join(f'{ax} {f.bias_instability:.3g}' if f.bias_instability is not None
                          else f'{ax} not resolvable' for ax, f in zip(AXES, curve.fits))
        out.append((name, v, curve.unit, [
            f'Allan floor / {allan.BIAS_FACTOR:.3f} (sqrt(2 ln2 / pi)): the largest axis of '
            f'{notes}', f'({AXES[i]}: {fit.bias_note})']))
        out.append((time_name, fit.bias_tau, 's', [
            f'the cluster time of the {AXES[i]} axis Allan minimum']))

    noise(g, 'sensor_gyro_noise_density', 'rad/s/sqrt(Hz)')
    bias_instability(g, 'sensor_gyro_bias_instability', 'sensor_gyro_bias_time')
    rms = float(np.sqrt(np.mean(g.mean ** 2)))
    out.append(('sensor_gyro_turn_on_bias', rms, 'rad/s', [
        f'the mean rate at rest, RMS of the three axes: {_per_axis(g.mean, "{:+.3e}")} rad/s',
        "(one power-on of one unit; it holds the earth's rotation, up to 7.3e-5 rad/s)"]))
    for name in NOT_AT_REST[:3]:
        out.append((name, None, '', ['not measurable at rest: the node keeps its value']))
    noise(a, 'sensor_accel_noise_density', 'm/s^2/sqrt(Hz)')
    out.append(('sensor_accel_bias', abs(cal.accel_along), 'm/s^2', [
        f'|mean specific force| - g = {math.hypot(*a.mean):.6f} - {cal.gravity:.5f} = '
        f'{cal.accel_along:+.3e} m/s^2, the bias along the mean direction',
        f'(mean {_per_axis(a.mean, "{:+.5f}")}; the other two components need other '
        'orientations: one orientation gives only this)']))
    out.append((NOT_AT_REST[3], None, '', ['not measurable at rest: the node keeps its value']))
    # Figures the profile has no parameter for.
    for curve, unit in ((g, 'rad/s/sqrt(s)'), (a, 'm/s^2/sqrt(s)')):
        lines = [f'{curve.name} rate random walk (+1/2 line at tau {allan.TAU_RRW:g} s, {unit}):']
        lines += [f'  {ax}: {f.rate_random_walk:.3g} ({f.rrw_note})' if f.rate_random_walk
                  is not None else f'  {ax}: {f.rrw_note}' for ax, f in zip(AXES, curve.fits)]
        out.append((None, None, '', lines))
    lines = ['accel bias instability (Allan floor / 0.664, m/s^2):']
    lines += [f'  {ax}: {f.bias_instability:.3g} ({f.bias_note})' if f.bias_instability
              is not None else f'  {ax}: {f.bias_note}' for ax, f in zip(AXES, a.fits)]
    out.append((None, None, '', lines))
    return out


def _comment(text: str, indent: str) -> list[str]:
    """Return a comment as lines of at most :data:`WIDTH` characters (a leading space kept)."""
    lead = text[:len(text) - len(text.lstrip())]
    return textwrap.wrap(text.strip(), WIDTH, initial_indent=f'{indent}# {lead}',
                         subsequent_indent=f'{indent}# {lead}  ', break_long_words=False,
                         break_on_hyphens=False)


def profile_text(cal: Calibration, command: str) -> str:
    """
    Return the sensor profile YAML (the format of ``config/sensors/*.yaml``).

    :param cal: the calibration.
    :param command: the command line that made it, for the header.
    :return: the text; :func:`~auv_attitude.core.estimation.estimators.load_profile` reads it.
    """
    src = f'{cal.source}' + (f' ({cal.info})' if cal.info else '')
    head = [f'Sensor profile: measured at rest by `{command}`',
            f'from {src}: {cal.samples} samples at {1.0 / cal.dt:.4g} Hz, {cal.duration:.1f} s '
            f'(stamps {cal.span[0]:.3f}-{cal.span[1]:.3f} s).',
            "Add it to a node's parameters as a second file:",
            '  --params-file config/attitude_estimator.yaml --params-file <this file>',
            'or in Python: dataclasses.replace(params, **estimators.load_profile(path)).',
            'Units and conventions: docs/SENSORS.md (a noise density here is the angle / velocity '
            'random', 'walk: a sample over dt has sigma = density / sqrt(dt)).']
    head += [f'note: {n}' for n in cal.notes] + [f'warning: {w}' for w in cal.warnings]
    lines = [w for h in head for w in _comment(h, '')] + ['/**:', '  ros__parameters:']
    for name, value, unit, comments in profile_entries(cal):
        lines += [w for c in comments for w in _comment(c, '    ')]
        if name is None:
            continue
        if value is None:
            lines.append(f'    # {name}: not set')
            continue
        entry = f'    {name}: {_num(value)}'
        lines.append(f'{entry:<41}  # {unit}')
    return '\n'.join(lines) + '\n'
