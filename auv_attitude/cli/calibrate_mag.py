# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude calibrate-mag``: the magnetometer's hard and soft iron from a turning recording.

The recording is read as ``replay`` and ``realdata`` read it (a bag's ``imu/mag``, a CSV's
``mag_x``, ``mag_y``, ``mag_z`` columns in tesla, a BROAD trial's ``imu_mag`` in uT;
:mod:`auv_attitude.apps.imu_log`), its readings fitted with an ellipsoid
(:func:`auv_attitude.core.analysis.mag_calibration.fit_ellipsoid`) and the result written
atomically as a parameter file of the estimator node: ``mag_bias_x``, ``mag_bias_y``,
``mag_bias_z`` (tesla, the hard iron, in the frame of the ``imu/mag`` messages) and
``mag_soft_iron`` (nine doubles, row-major), so that the calibrated field is
``mag_soft_iron @ (m - mag_bias)``.  The fit's residual, field norm, coverage and the number of
readings are comments in the file.  A plot of the raw and corrected readings on the three
coordinate planes is written beside it (same stem, ``.png``).  Outputs are checked before
anything is read; a refused output, a recording without magnetometer readings or one turned
through too few directions is one line, exit code 2.
"""

from __future__ import annotations

import datetime
from pathlib import Path
import shlex
import sys

from auv_attitude.apps.outputs import input_paths
from auv_attitude.cli.options import add_window, file_and_plot_outputs, SECONDS
from auv_attitude.ros import graph
import numpy as np

#: Tesla per microtesla.
T_PER_UT = 1e-6


def read_magnetometer(path, *, imu_topic: str = graph.IMU_RAW.absolute(),
                      start: float | None = None, end: float | None = None) -> np.ndarray:
    """
    Return a recording's magnetometer readings, tesla, in the frame of its messages.

    :param path: bag, CSV or BROAD HDF5.
    :param imu_topic: a bag's IMU topic (the magnetometer's stamps are its samples').
    :param start: keep samples from this time, s (None: from the first).
    :param end: keep samples before this time, s (None: to the last).
    :return: (N, 3) the finite readings (rows without a reading left out).
    :raises auv_attitude.apps.imu_log.LogError: an unreadable recording, an empty window, or
        one without a magnetometer reading.
    """
    from auv_attitude.apps import imu_log
    log = imu_log.open_log(path, imu_topic=imu_topic, finite=False).window(start, end).read()
    mag = log.mag_flu
    finite = (np.zeros(0, dtype=bool) if mag is None
              else np.all(np.isfinite(np.asarray(mag, dtype=float)), axis=1))
    if not finite.any():
        raise imu_log.LogError(f'{path}: no magnetometer reading (a bag needs '
                               f'{graph.IMU_MAG.absolute()}, a CSV the columns '
                               f'{", ".join(imu_log.CSV_MAG)}, a BROAD trial '
                               f'{imu_log.BROAD_MAG})')
    return np.asarray(mag, dtype=float)[finite]


def _num(value: float) -> str:
    return f'{value:.6e}'


def parameters_text(cal, command: str, source: str) -> str:
    """
    Return the parameter file of a calibration (the estimator node's ``mag_*`` parameters).

    :param cal: a :class:`auv_attitude.core.analysis.mag_calibration.MagCalibration` of
        readings in tesla.
    :param command: the command line that made it.
    :param source: what was read.
    :return: YAML text keyed ``/**`` (any node name and namespace, as the shipped files).
    """
    from auv_attitude.core.analysis.mag_calibration import MIN_COVERAGE
    b = cal.field_norm
    when = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='seconds')
    head = ['Magnetometer hard- and soft-iron calibration, written by', f'  {command}',
            f'({when}) from {cal.readings} readings of {source}.',
            'The calibrated field is mag_soft_iron @ (m - mag_bias): tesla, in the frame of',
            'the imu/mag messages (mag_soft_iron row-major).  Add it to the estimator node:',
            '  --params-file config/attitude_estimator.yaml --params-file <this file>',
            f'field norm: {b:.4e} T ({b / T_PER_UT:.3f} uT), the norm of the calibrated field',
            f'residual: RMS of |calibrated| - field norm = {cal.residual_rms:.3e} T '
            f'({100.0 * cal.residual_rms / b:.2f} % of the norm)',
            f'coverage: {cal.coverage:.3f} (the smallest spread of the directions: at least '
            f'{MIN_COVERAGE:g}; about 0.58 over the sphere)',
            f'readings: {cal.readings}',
            'Method and limits: docs/SENSORS.md (magnetometer calibration).']
    head += [f'warning: {w}' for w in cal.warnings]
    lines = [f'# {h}' for h in head] + ['/**:', '  ros__parameters:']
    for axis, value in zip('xyz', cal.hard_iron):
        lines.append(f'    mag_bias_{axis}: {_num(value)}')
    rows = [', '.join(_num(v) for v in row) for row in cal.soft_iron]
    lines.append('    mag_soft_iron: [' + (',\n                    '.join(rows)) + ']')
    return '\n'.join(lines) + '\n'


def _command(args) -> str:
    words = ['calibrate-mag', str(args.file), '--out', str(args.out)]
    for option, value in (('--start', args.start), ('--end', args.end),
                          ('--field-norm-ut', args.field_norm_ut)):
        if value is not None:
            words += [option, f'{value:g}']
    if args.imu_topic != graph.IMU_RAW.absolute():
        words += ['--imu-topic', args.imu_topic]
    words += ['--no-plot'] * args.no_plot
    return 'auv-attitude ' + ' '.join(shlex.quote(w) for w in words)


def cmd_calibrate_mag(args) -> int:
    """Fit the hard and soft iron of a recording's magnetometer; write them (and the plot)."""
    from auv_attitude.apps import imu_log
    from auv_attitude.core.analysis import mag_calibration
    inputs = input_paths(args.file)
    out, plot = file_and_plot_outputs(args, inputs, 'the parameters', 'the parameter file')
    norm = None if args.field_norm_ut is None else args.field_norm_ut * T_PER_UT
    try:
        mag = read_magnetometer(args.file, imu_topic=args.imu_topic, start=args.start,
                                end=args.end)
        cal = mag_calibration.fit_ellipsoid(mag, field_norm=norm)
    except (imu_log.LogError, mag_calibration.MagCalibrationError) as err:
        print(f'auv-attitude calibrate-mag: {args.file}: {err}'
              if isinstance(err, mag_calibration.MagCalibrationError)
              else f'auv-attitude calibrate-mag: {err}', file=sys.stderr)
        return 2
    from auv_attitude.core.files import write_atomic
    command = _command(args)
    write_atomic(out, parameters_text(cal, command, str(args.file)))
    hard = ', '.join(f'{v / T_PER_UT:+.3f}' for v in cal.hard_iron)
    print(f'auv-attitude calibrate-mag: {args.file}: {cal.readings} readings -> {out}')
    print(f'  hard iron [{hard}] uT; field norm {cal.field_norm / T_PER_UT:.3f} uT; residual '
          f'{cal.residual_rms / T_PER_UT:.3f} uT ({100.0 * cal.residual_rms / cal.field_norm:.2f}'
          f' %); coverage {cal.coverage:.3f}')
    print('  soft iron: ' + '; '.join(' '.join(f'{v:.4f}' for v in row)
                                      for row in cal.soft_iron))
    for text in cal.warnings:
        print(f'  warning: {text}')
    if plot is not None:
        from auv_attitude.report.mag_calibration_plot import figure_mag_calibration
        figure_mag_calibration(mag, cal, plot, command)
        print(f'  plot: {plot}')
    return 0


def add_parser(sub) -> None:
    """Add the ``calibrate-mag`` subcommand to the subparsers ``sub``."""
    cal = sub.add_parser('calibrate-mag',
                         help="the magnetometer's hard and soft iron from a turning recording",
                         description='Fit an ellipsoid to the magnetometer readings of a '
                                     'recording that turns the sensor through many '
                                     'orientations (every axis); write the hard iron '
                                     '(mag_bias_x/y/z, tesla) and the soft-iron correction '
                                     '(mag_soft_iron, 9 doubles row-major) as a parameter file '
                                     'of the estimator node, with the residual, field norm, '
                                     'coverage and readings as comments, and a plot of the raw '
                                     'and corrected readings beside it (same stem, .png).')
    cal.add_argument('file', type=Path,
                     help='bag (directory, .mcap or .db3) with imu/mag, CSV in the import format '
                          'with mag_x, mag_y, mag_z (tesla) or BROAD HDF5 (imu_mag, uT) '
                          '(required)')
    cal.add_argument('--out', type=Path, required=True,
                     help='parameter YAML to write (required; an existing file is refused '
                          'without --force)')
    cal.add_argument('--force', action='store_true',
                     help='replace an existing --out and its plot (default: refused)')
    add_window(cal, 'the start of the turns')
    cal.add_argument('--imu-topic', default=graph.IMU_RAW.absolute(),
                     help=f'IMU topic of a bag (default {graph.IMU_RAW.absolute()})')
    cal.add_argument('--field-norm-ut', type=SECONDS,
                     help='the local field norm, uT (a world magnetic model at the place), the '
                          'norm of the calibrated field (default: the geometric mean of the '
                          "fitted ellipsoid's semi-axes, which keeps the readings' volume)")
    cal.add_argument('--no-plot', action='store_true',
                     help='write no plot (default: OUT.png beside the parameter file)')
    cal.set_defaults(func=cmd_calibrate_mag)
