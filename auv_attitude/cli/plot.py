# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude plot``: PNGs of the paper's Figures 2-4 (true Euler angles, accelerometer, gyro).

The launch data of ``--runs`` runs (sensor errors drawn per run) are simulated in this process
and drawn by :mod:`auv_attitude.report.plots`; the output folder and the memory the arrays
need are checked first.
"""

from __future__ import annotations

from pathlib import Path
import time

from auv_attitude.apps.outputs import input_paths
from auv_attitude.cli.options import (add_config_sim, add_rate_hz, check_memory, figure_folder,
                                      launch_config, POSITIVE, sample_count, SEED)


def cmd_plot(args) -> int:
    """Write the paper's Figures 2-4 as PNGs."""
    import numpy as np

    from auv_attitude.core.analysis import montecarlo
    from auv_attitude.core.simulation.dataset import make_launch_data
    from auv_attitude.report import plots
    cfg_path, config = launch_config(args.config)
    out = figure_folder('--out', Path(args.out), inputs=input_paths(cfg_path), force=args.force)
    samples = sample_count(config, args.rate_hz)
    check_memory(montecarlo.memory_estimate(args.runs, samples, methods=()),
                 f'plot --runs {args.runs} ({samples} samples per run)')
    t0 = time.monotonic()
    data = make_launch_data(config, rate_hz=args.rate_hz, runs=args.runs, seed=args.seed)
    written = [
        plots.figure_euler(data.t, data.euler[0], out / 'fig2_euler_true.png'),
        plots.figure_accel(data.t, data.f_true[0], data.f_meas, out / 'fig3_accel.png'),
        plots.figure_gyro(data.t, data.omega_true[0], data.omega_meas, out / 'fig4_gyro.png'),
    ]
    roll = np.degrees(data.euler[0, :, 0])
    print(f'auv-attitude plot: {args.runs} runs, seed {args.seed}, {time.monotonic() - t0:.1f} s; '
          f'peak |roll| {np.abs(roll).max():.1f} deg at t = {data.t[np.abs(roll).argmax()]:.2f} s')
    for path in written:
        print(f'  wrote {path}')
    return 0


def add_parser(sub) -> None:
    """Add the ``plot`` subcommand to the subparsers ``sub``."""
    plot = sub.add_parser('plot', help="PNGs of the paper's Figures 2-4")
    plot.add_argument('--out', default='runs/plots', help='output folder (default runs/plots)')
    plot.add_argument('--force', action='store_true',
                      help='write into an existing, non-empty --out (its figures replaced; '
                           'default: refused)')
    plot.add_argument('--runs', type=POSITIVE, default=10,
                      help='runs with sensor errors drawn (default 10)')
    plot.add_argument('--seed', type=SEED, default=0,
                      help='seed of the sensor-error draws (default 0)')
    add_rate_hz(plot)
    add_config_sim(plot, '--config')
    plot.set_defaults(func=cmd_plot)
