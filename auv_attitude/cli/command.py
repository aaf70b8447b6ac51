# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``auv-attitude`` command: the parser of every subcommand, and :func:`main`.

Each subcommand is a module of :mod:`auv_attitude.cli` (its ``add_parser``, in
:data:`SUBCOMMANDS`, adds the subcommand and its options; its ``cmd_<name>`` does the work);
what they share is in :mod:`auv_attitude.cli.options`.  :func:`main` parses the arguments,
runs the subcommand and turns a refused input into one line and exit code 2
(:data:`DESCRIPTION`, the top-level help, lists the subcommands and the exit codes).
"""

from __future__ import annotations

import argparse
import sys

from auv_attitude.apps.outputs import OutputError
from auv_attitude.cli.bench import add_parser as add_bench
from auv_attitude.cli.calibrate import add_parser as add_calibrate
from auv_attitude.cli.calibrate_mag import add_parser as add_calibrate_mag
from auv_attitude.cli.import_log import add_parser as add_import
from auv_attitude.cli.montecarlo import add_parser as add_montecarlo
from auv_attitude.cli.options import count_word
from auv_attitude.cli.plot import add_parser as add_plot
from auv_attitude.cli.realdata import add_parser as add_realdata
from auv_attitude.cli.recover import add_parser as add_recover
from auv_attitude.cli.replay import add_parser as add_replay
from auv_attitude.cli.run import add_parser as add_run
from auv_attitude.cli.sweep import add_parser as add_sweep
from auv_attitude.core.analysis.montecarlo import DEFAULT_METHODS
from auv_attitude.core.params import ConfigError

#: The ``add_parser`` of each subcommand module, in the order of the parser's list.
SUBCOMMANDS = (add_run, add_replay, add_plot, add_montecarlo, add_bench, add_sweep, add_import,
               add_recover, add_realdata, add_calibrate, add_calibrate_mag)

#: The top-level help.
DESCRIPTION = f"""\
The ``auv-attitude`` command.

``auv-attitude run``        the main job: the simulated launch as a real ROS graph, with a summary
``auv-attitude replay``     a bag (yours, or one of bags/) through the estimator, offline or live
``auv-attitude plot``       PNGs of the paper's Figures 2-4 (truth, accelerometer, gyro)
``auv-attitude montecarlo`` N launches, all {count_word(len(DEFAULT_METHODS))} \
estimators, the paper's Table 2 and Figs. 5-10
``auv-attitude bench``      time of the batched estimators and speed-up over a plain Python loop
``auv-attitude sweep``      IMU selection study: error against each sensor-error term, on Dask
``auv-attitude import``     a real IMU log (BROAD HDF5 or CSV) as a bag that replay reads
``auv-attitude realdata``   every method and public peers scored on real recordings, BROAD's way
``auv-attitude recover``    a killed recording copied into a finished bag (marked incomplete)
``auv-attitude calibrate``  a sensor profile (noise, bias instability, biases) from a rest record
``auv-attitude calibrate-mag`` the magnetometer's hard and soft iron from a record that turns

Exit codes: 0 done; 2 a usage error, a refused path or a bad input, reported in one line
before any work; 1 a failure while working; ``run`` also 3 (it completed but lost or could not
match messages) and 4 (the evaluation completed and its table is printed, but the recorder
failed: a full disk, a file-size limit); 130 Ctrl-C.
"""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (and exit code 2)."""

    def error(self, message: str):
        """Print ``<prog>: error: <message>`` and exit with 2."""
        self.exit(2, f'{self.prog}: error: {message} (see {self.prog} --help)\n')


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the command."""
    parser = _Parser(prog='auv-attitude', description=DESCRIPTION,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    from auv_attitude import __version__
    parser.add_argument('--version', action='version', version=f'auv-attitude {__version__}')
    sub = parser.add_subparsers(dest='command', required=True,
                                help='the subcommand to run (required)')
    for add_parser in SUBCOMMANDS:
        add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``auv-attitude``."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except OutputError as err:
        print(f'auv-attitude {args.command}: error: {err}', file=sys.stderr)
        return 2
    except ConfigError as err:
        print(f'auv-attitude: invalid configuration: {err}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print('auv-attitude: interrupted; all processes stopped', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
