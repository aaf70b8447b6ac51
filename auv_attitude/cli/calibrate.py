# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude calibrate``: a sensor profile (and its Allan plot) from a recording at rest.

The recording is read as ``replay`` and ``realdata`` read it (a bag's IMU topic, a CSV in the
import format, a BROAD trial), its figures computed by :mod:`auv_attitude.apps.calibrate` and
written atomically as a profile in the format of ``config/sensors/*.yaml``, with the Allan
plot beside it (same stem, ``.png``).  The outputs are checked before anything is read; a
refused output or recording is one line, exit code 2.
"""

from __future__ import annotations

from pathlib import Path
import shlex
import sys

from auv_attitude.apps.outputs import input_paths
from auv_attitude.cli.options import add_window, file_and_plot_outputs, SECONDS
from auv_attitude.core.estimation.common import STANDARD_GRAVITY
from auv_attitude.ros import graph


def _command(args) -> str:
    words = ['calibrate', str(args.file), '--out', str(args.out)]
    for option, value in (('--start', args.start), ('--end', args.end)):
        if value is not None:
            words += [option, f'{value:g}']
    if args.imu_topic != graph.IMU_RAW.absolute():
        words += ['--imu-topic', args.imu_topic]
    if args.gravity != STANDARD_GRAVITY:
        words += ['--gravity', f'{args.gravity:g}']
    words += ['--no-plot'] * args.no_plot
    return 'auv-attitude ' + ' '.join(shlex.quote(w) for w in words)


def _summary(cal) -> list[str]:
    """Return the figures per axis as lines of a table."""
    lines = [f'{"axis":8} {"noise density":>14} {"bias instab.":>13} {"at tau s":>9} '
             f'{"rate r. walk":>13} {"mean":>11}']
    for curve in (cal.gyro, cal.accel):
        for axis, fit, mean in zip('xyz', curve.fits, curve.mean):
            bi = '-' if fit.bias_instability is None else f'{fit.bias_instability:.3e}'
            bt = '-' if fit.bias_tau is None else f'{fit.bias_tau:.3g}'
            k = '-' if fit.rate_random_walk is None else f'{fit.rate_random_walk:.3e}'
            lines.append(f'{curve.name + "_" + axis:8} {fit.noise_density:14.3e} {bi:>13} '
                         f'{bt:>9} {k:>13} {mean:+11.3e}')
    lines.append(f'units: gyro rad/s/sqrt(Hz), rad/s, rad/s/sqrt(s), rad/s; accel the same '
                 f'with m/s^2; |mean f| - g = {cal.accel_along:+.3e} m/s^2 (g {cal.gravity:g})')
    return lines


def cmd_calibrate(args) -> int:
    """Compute a sensor profile from a rest recording; write it (and its Allan plot)."""
    from auv_attitude.apps import calibrate, imu_log
    inputs = input_paths(args.file)
    out, plot = file_and_plot_outputs(args, inputs, 'the profile', 'the profile')
    try:
        log = calibrate.read_rest(args.file, imu_topic=args.imu_topic, start=args.start,
                                  end=args.end)
        cal = calibrate.calibrate(log, gravity=args.gravity)
    except (imu_log.LogError, calibrate.CalibrationError) as err:
        print(f'auv-attitude calibrate: {err}', file=sys.stderr)
        return 2
    from auv_attitude.core.files import write_atomic
    command = _command(args)
    write_atomic(out, calibrate.profile_text(cal, command))
    print(f'auv-attitude calibrate: {args.file}: {cal.samples} samples at {1.0 / cal.dt:.4g} '
          f'Hz, {cal.duration:.1f} s -> {out}')
    for line in _summary(cal):
        print('  ' + line)
    for text in cal.notes:
        print(f'  note: {text}')
    for text in cal.warnings:
        print(f'  warning: {text}')
    if plot is not None:
        from auv_attitude.report.allan_plot import figure_allan
        figure_allan((cal.gyro, cal.accel), plot, command)
        print(f'  plot: {plot}')
    return 0


def add_parser(sub) -> None:
    """Add the ``calibrate`` subcommand to the subparsers ``sub``."""
    cal = sub.add_parser('calibrate', help='a sensor profile from a recording at rest',
                         description='Compute the Allan deviation of each gyro and '
                                     'accelerometer axis of a recording at rest; write the white '
                                     'noise density (-1/2 line at tau 1 s), the bias '
                                     'instability (flat minimum / 0.664, from 100 s of record), '
                                     'the turn-on biases (means; the accelerometer: |f| - g) '
                                     'as a sensor profile in the format of config/sensors/*.yaml '
                                     '(the rate random walk, +1/2 line at tau 3 s, as a '
                                     "comment), each figure's source beside it, and the Allan "
                                     'plot beside the profile (same stem, .png).')
    cal.add_argument('file', type=Path,
                     help='bag (directory, .mcap or .db3), CSV in the import format or BROAD '
                          'HDF5 (required)')
    cal.add_argument('--out', type=Path, required=True,
                     help='profile YAML to write (required; an existing file is refused '
                          'without --force)')
    cal.add_argument('--force', action='store_true',
                     help='replace an existing --out and its plot (default: refused)')
    add_window(cal, 'the start of the rest')
    cal.add_argument('--imu-topic', default=graph.IMU_RAW.absolute(),
                     help=f'IMU topic of a bag (default {graph.IMU_RAW.absolute()})')
    cal.add_argument('--gravity', type=SECONDS, default=STANDARD_GRAVITY,
                     help='local gravity, m/s^2, for the accelerometer bias |f| - g '
                          f'(default {STANDARD_GRAVITY})')
    cal.add_argument('--no-plot', action='store_true',
                     help='write no Allan plot (default: PROFILE.png beside the profile)')
    cal.set_defaults(func=cmd_calibrate)
