# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude recover``: a killed recording copied into a finished bag (marked incomplete).

Every message of the recording (a killed recorder's ``<name>.partial``, or a bag marked
incomplete) is copied by :func:`auv_attitude.bags.recover_bag` into a new bag; the recording
itself is not changed.  An unreadable recording is refused with one line (exit code 2).
"""

from __future__ import annotations

from pathlib import Path
import sys

from auv_attitude.apps.outputs import input_paths
from auv_attitude.cli.options import check_bag_out


def cmd_recover(args) -> int:
    """Copy an incomplete recording (a killed recorder's .partial) into a finished bag."""
    from auv_attitude import bags
    check_bag_out(args.out, input_paths(args.bag))
    try:
        info = bags.recover_bag(args.bag, args.out, storage=args.storage)
    except bags.BagError as err:
        print(f'auv-attitude recover: {err}', file=sys.stderr)
        return 2
    print(f'auv-attitude recover: {args.bag} -> {info.path}: {info.message_count} messages on '
          f'{len(info.topics)} topics, a finished rosbag2 bag marked incomplete: '
          f'{bags.clip(info.custom.get(bags.KEY_REASON, ""))}')
    return 0


def add_parser(sub) -> None:
    """Add the ``recover`` subcommand to the subparsers ``sub``."""
    rc = sub.add_parser('recover', help='a killed or incomplete recording as a finished bag',
                        description='Copy every message an incomplete recording holds (a killed '
                                    "recorder's <name>.partial, or a bag marked incomplete) "
                                    'into a new bag that rosbags, the mcap readers and ros2 bag '
                                    'open; it is marked incomplete and says what was recovered. '
                                    'The recording itself is not changed.')
    rc.add_argument('bag', type=Path,
                    help='the recording (a .partial directory or a bag; required)')
    rc.add_argument('--out', type=Path, required=True,
                    help='bag directory to create (required; must not exist)')
    rc.add_argument('--storage', choices=('mcap', 'sqlite3'),
                    help="storage of the new bag (default: the recording's)")
    rc.set_defaults(func=cmd_recover)
