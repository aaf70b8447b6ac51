# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The estimator's per-message path compiled ahead of time: a node that starts without numba.

numba compiles (or loads from its cache) on first use, and merely importing it and loading its
machine code takes most of a second or more; a node that subscribes only after that loses
nothing, but starts late.  :func:`build` compiles the functions one message goes through
(:func:`auv_attitude.core.estimation.kernel.step` with every method, ``reset``, the ENU and
world-frame poses, and the orientation covariance model) with ``numba.pycc`` into an extension
module next to this file, named after the digest of the core's sources
(:func:`auv_attitude.core.compiled.core_digest`); :func:`load` imports the module of the
sources present, or returns None (no module built, or built from other sources), and the
stream then uses the numba path.  The install (``setup.py``) and ``make venv`` build it; the
results are the same bits as numba's (``test_aot`` checks).  ``AUV_ATTITUDE_AOT=0`` turns it off.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

from auv_attitude.core import compiled

HERE = Path(__file__).resolve().parent
PREFIX = '_kernel_aot_'


def module_name() -> str:
    """Return the name of the extension module of the sources present."""
    return PREFIX + compiled.core_digest()[:16]


def load():
    """
    Return the ahead-of-time compiled module of these sources, or None.

    :return: a module with ``step``, ``reset``, ``enu_pose``, ``world_pose``, ``cov_reset``,
        ``cov_update`` and ``covariance`` (the signatures of the numba functions they wrap).
    """
    if os.environ.get('AUV_ATTITUDE_AOT', '1') == '0':
        return None
    try:
        return importlib.import_module(f'{__package__}.{module_name()}')
    except ImportError:
        return None


def build(output_dir: Path | None = None) -> Path:
    """
    Compile the per-message path into an extension module (needs numba and a C compiler).

    Earlier modules of other sources in the same folder are removed.

    :param output_dir: where to write it (default: next to this file).
    :return: the module's path.
    """
    from auv_attitude.core.estimation import attitude_covariance as ac, kernel
    from numba.pycc import CC
    compiled.materialize()
    out = Path(output_dir) if output_dir is not None else HERE
    name = module_name()
    cc = CC(name)
    cc.output_dir = str(out)
    cc.verbose = False
    v = 'f8[::1]'

    @cc.export('step', f'void({v}, {v}, f8, f8, f8, f8, f8, f8, f8, f8, f8, f8, b1, {v})')
    def step(p, s, fx, fy, fz, wx, wy, wz, mx, my, mz, dt, valid, out_):
        kernel.step(p, s, fx, fy, fz, wx, wy, wz, mx, my, mz, dt, valid, out_)

    @cc.export('reset', f'void({v}, {v})')
    def reset(p, s):
        kernel.reset(p, s)

    @cc.export('enu_pose', f'void({v}, {v})')
    def enu_pose(out_, pose):
        kernel.enu_pose(out_, pose)

    @cc.export('world_pose', f'void({v}, {v}, {v})')
    def world_pose(out_, q_world, pose):
        kernel.world_pose(out_, q_world, pose)

    @cc.export('cov_reset', f'void({v}, {v}, b1)')
    def cov_reset(p, m, window):
        ac.reset(p, m, window)

    floats = ', '.join(['f8'] * 11)

    @cc.export('cov_update', f'void({v}, {v}, {v}, b1, {floats})')
    def cov_update(p, s, m, valid, w_accel, fx, fy, fz, wx, wy, wz, lx, ly, lz, dt):
        ac.update(p, s, m, valid, w_accel, fx, fy, fz, wx, wy, wz, lx, ly, lz, dt)

    @cc.export('covariance', f'void({v}, {v}, {v}, {v})')
    def covariance(p, s, m, out_):
        ac.covariance(p, s, m, out_)

    cc.compile()
    built = [p for p in out.glob(f'{name}.*') if p.suffix in ('.so', '.pyd')]
    for old in out.glob(f'{PREFIX}*'):
        if old.name.split('.')[0] != name:
            old.unlink(missing_ok=True)
    if not built:
        raise RuntimeError(f'numba.pycc wrote no module {name} in {out}')
    return built[0]
