# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``python -m auv_attitude.core [--install SOURCE]``: compile the core's code ahead of its use.

Without options (``make venv``): every numba function into numba's cache, and the estimator's
per-message path ahead of time (:mod:`auv_attitude.core.estimation.aot`).  With ``--install``
(the package's install step, run in the installed tree): the ahead-of-time module, copied from
the checkout ``SOURCE`` when it was built there from the same sources, else built; and the
simulation (launch_sim's) into numba's cache.  A step that cannot be done (no C compiler, no
numba) is said in one line; the nodes then compile what they need when they start.
"""

import argparse
from pathlib import Path
import shutil
import sys
import time

from auv_attitude.core.estimation import aot


def _aot(source: Path | None) -> bool:
    """Put the ahead-of-time module in place (copied from ``source`` or built); say how."""
    t0 = time.perf_counter()
    name = aot.module_name()
    if source is not None:
        for built in (source / 'auv_attitude' / 'core' / 'estimation').glob(f'{name}.*'):
            shutil.copy2(built, aot.HERE / built.name)
            print(f'auv_attitude: ahead-of-time estimator {built.name} copied from {source}')
            return True
    try:
        path = aot.build()
    except Exception as err:  # noqa: B902 - any failure: the numba path remains
        print(f'auv_attitude: ahead-of-time estimator not built ({type(err).__name__}: '
              f'{str(err).splitlines()[0] if str(err) else ""}); nodes use numba')
        return False
    print(f'auv_attitude: ahead-of-time estimator {path.name} built in '
          f'{time.perf_counter() - t0:.1f} s')
    return True


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='python -m auv_attitude.core', description=__doc__)
    ap.add_argument('--install', type=Path, metavar='SOURCE',
                    help='the install step: copy or build the ahead-of-time module, compile '
                         'the simulation (default: compile everything)')
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    have_aot = _aot(args.install)
    if args.install is None:
        from auv_attitude.core.analysis.warm import warm
        warm()
    else:
        from auv_attitude.core.simulation import dataset
        dataset.warm()
        if not have_aot:
            from auv_attitude.core.estimation import stream
            stream.warm()
    print(f'auv_attitude: compiled code ready in {time.perf_counter() - t0:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
