# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude realdata``: every method and the public peers scored on real recordings.

Each recording runs through the replay path and the installed public filters (vqf, ahrs,
imufusion) and is scored BROAD's way, the inclination RMSE at the truth instants (BROAD's
movement samples; from ``--score-from`` on where the recording has no movement mask, e.g. a
CSV whose truth is sparse; :mod:`auv_attitude.apps.realdata`), and with a magnetometer the 9D
rows' heading RMSE; the Markdown table goes to stdout, OUT gets results.md, results.json and a
bar chart per trial.
"""

from __future__ import annotations

from pathlib import Path
import sys

from auv_attitude.apps.outputs import check_output, input_paths
from auv_attitude.cli.options import (add_config_estimator, add_methods,
                                      estimator_parameter_names, NONNEGATIVE,
                                      parameter_overrides, parse_methods, progress)
from auv_attitude.core.analysis.broad_metrics import SCORE_FROM_S
from auv_attitude.core.estimation.estimators import METHODS


def cmd_realdata(args) -> int:
    """Score every method and the installed peers on real recordings; table, JSON, charts."""
    from auv_attitude.apps import imu_log, realdata
    import shlex
    check_output('--out', args.out, kind='folder',
                 inputs=input_paths(*args.trials, args.config_estimator))
    from auv_attitude.apps.runner import config_file
    from auv_attitude.core.params import load_parameter_file
    flat = load_parameter_file(args.config_estimator or config_file('attitude_estimator.yaml'),
                               'attitude_estimator')
    overrides = parameter_overrides(args.param, estimator_parameter_names(flat))
    missing = realdata.missing_peers() if not args.no_peers else []
    if missing:
        print(f'auv-attitude realdata: peers not installed, skipped: {", ".join(missing)} '
              '(pip install them to compare)', file=sys.stderr)
    say = progress('realdata')
    results = []
    try:
        for path in args.trials:
            results.append(realdata.score_recording(
                path, methods=parse_methods(args.methods), overrides=overrides,
                config=args.config_estimator, peers=not args.no_peers, progress=say,
                score_from_s=args.score_from))
    except (imu_log.LogError, ValueError) as err:
        print(f'auv-attitude realdata: {err}', file=sys.stderr)
        return 2
    words = ['realdata', *map(str, args.trials), '--out', str(args.out)]
    words += [] if args.methods == ','.join(METHODS) else ['--methods', args.methods]
    words += [w for item in args.param for w in ('-p', item)]
    words += [] if args.score_from is None else ['--score-from', f'{args.score_from:g}']
    words += ['--no-peers'] * args.no_peers + ['--no-plots'] * args.no_plots
    command = 'auv-attitude ' + ' '.join(shlex.quote(w) for w in words)
    written = realdata.write_outputs(results, args.out, command=command, missing=missing,
                                     plots=not args.no_plots)
    print(realdata.format_markdown(results, missing=missing), flush=True)
    for path in written:
        say(f'wrote {path}')
    return 0


def add_parser(sub) -> None:
    """Add the ``realdata`` subcommand to the subparsers ``sub``."""
    rd = sub.add_parser('realdata', help="score every method on real recordings, BROAD's way",
                        description='Run every method through the replay path (init_mode '
                                    'accel_window, and the launcher attitude set to the true '
                                    'first attitude) and the installed public filters (vqf, '
                                    'ahrs, imufusion) on each recording; score the inclination '
                                    'RMSE over the movement samples (heading RMSE beside it); '
                                    'a recording with a magnetometer also gets each method with '
                                    "use_mag and the peers' 9D estimates, scored on heading "
                                    'and total error too; write OUT/results.md, OUT/results.json '
                                    'and a bar chart per trial.')
    rd.add_argument('trials', type=Path, nargs='+',
                    help='BROAD HDF5 files, CSVs or bags made by import (one or more, '
                         'required)')
    rd.add_argument('--out', type=Path, required=True,
                    help='output folder (required; must not exist)')
    add_methods(rd, 'comma-separated package methods (default: all)')
    rd.add_argument('-p', '--param', action='append', default=[], metavar='NAME=VALUE',
                    help='override an estimator parameter for every method (repeatable; '
                         'NAME:=VALUE too; default: none)')
    add_config_estimator(rd)
    rd.add_argument('--score-from', type=NONNEGATIVE, default=None, metavar='SECONDS',
                    help='score the truth instants from SECONDS after the first sample on '
                         f'(default: {SCORE_FROM_S:g} s on a recording without a movement '
                         "mask, to let the filters converge; BROAD's movement samples from "
                         'the start on one with it)')
    rd.add_argument('--no-peers', action='store_true',
                    help="only the package's methods (default: also the installed peers)")
    rd.add_argument('--no-plots', action='store_true',
                    help='write no bar charts (default: one per trial)')
    rd.set_defaults(func=cmd_realdata)
