# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude import``: a real IMU log (BROAD HDF5 or CSV) as a rosbag2 bag that replay reads.

The log is read and written by :mod:`auv_attitude.apps.imu_log` (IMU, truth poses where the
log has them, movement changes); an unreadable log is refused with one line (exit code 2).
The module is not named ``import``: that is a Python keyword.
"""

from __future__ import annotations

from pathlib import Path
import sys

from auv_attitude.apps.outputs import input_paths
from auv_attitude.cli.options import (add_storage, add_window, check_bag_out, NONNEGATIVE,
                                      progress, PROGRESS_HOLD_S)
from auv_attitude.ros import graph


def cmd_import(args) -> int:
    """Turn a BROAD HDF5 file or a CSV into a rosbag2 bag with IMU, truth and movement."""
    from auv_attitude.apps import imu_log
    check_bag_out(args.out, input_paths(args.file))
    say = progress('import', hold_s=PROGRESS_HOLD_S)
    try:
        say(f'reading {args.file}')
        log = imu_log.open_log(args.file)
        if args.start is not None or args.end is not None:
            log = log.window(args.start, args.end)
        say(f'{log.info}: {log.total if log.total is not None else "?"} samples'
            + (f' at {log.rate_hz:.3f} Hz' if log.rate_hz else '') + f'; writing {args.out} '
            f'({args.storage})')
        res = imu_log.write_bag(log, args.out, storage=args.storage,
                                gyro_stddev=args.gyro_stddev, accel_stddev=args.accel_stddev,
                                gyro_unit=args.gyro_unit, accel_unit=args.accel_unit, say=say)
    except imu_log.LogError as err:
        print(f'auv-attitude import: {err}', file=sys.stderr)
        return 2
    print(f'auv-attitude import: {args.file} -> {res["bag"]}: {res["imu"]} IMU samples, '
          f'{res["poses"]} truth poses, {res["movement_changes"]} movement changes'
          + (f', {res["mag"]} magnetometer samples' if res['mag'] else ''))
    if res['truth_skipped']:
        print(f'  {res["truth_skipped"]} samples have no truth (NaN, e.g. markers lost): '
              'no pose written for them')
    for text in res['warnings']:
        print(f'  warning: {text}')
    if res['warnings']:
        print(f'  {len(res["warnings"])} unit warning(s), also in the bag\'s custom data '
              '(auv_attitude.import.warnings)')
    return 0


def add_parser(sub) -> None:
    """Add the ``import`` subcommand to the subparsers ``sub``."""
    imp = sub.add_parser('import', help='a real IMU log (BROAD HDF5 or CSV) as a bag',
                         description='Write FILE as a rosbag2 bag that replay reads: '
                                     f'{graph.IMU_RAW.absolute()} (sensor_msgs/Imu), and when '
                                     f'the file has them {graph.TRUTH_POSE.absolute()} '
                                     '(PoseStamped, one per sample with finite truth) and '
                                     f'{graph.TRUTH_MOVEMENT.absolute()} (std_msgs/Header per '
                                     'change of the movement mask), '
                                     f'{graph.IMU_MAG.absolute()} (sensor_msgs/MagneticField, '
                                     "tesla; BROAD's imu_mag is uT) per sample with a reading. "
                                     'CSV header: time, gyro_x..z '
                                     '(rad/s), accel_x..z (m/s^2), optional q_w..q_z (body -> '
                                     'ENU), pos_x..z (m), movement (0/1), mag_x..z (T, empty '
                                     'cells where no reading); see '
                                     'auv_attitude/apps/imu_log.py.')
    imp.add_argument('file', type=Path,
                     help='BROAD trial (.hdf5/.h5) or CSV (.csv) to read (required)')
    imp.add_argument('--out', type=Path, required=True,
                     help='bag directory to create (required; must not exist)')
    add_window(imp, 'an excerpt')
    add_storage(imp, 'of the bag')
    imp.add_argument('--gyro-stddev', type=NONNEGATIVE, default=0.0,
                     help='per-sample gyro noise, rad/s, for the covariance (default 0: '
                          'unknown)')
    imp.add_argument('--accel-stddev', type=NONNEGATIVE, default=0.0,
                     help='per-sample accelerometer noise, m/s^2, for the covariance '
                          '(default 0: unknown)')
    imp.add_argument('--gyro-unit', choices=('rad/s', 'deg/s'), default='rad/s',
                     help="the log's gyro unit, converted to rad/s (default rad/s)")
    imp.add_argument('--accel-unit', choices=('m/s^2', 'g'), default='m/s^2',
                     help="the log's accelerometer unit, converted to m/s^2 (default m/s^2)")
    imp.set_defaults(func=cmd_import)
