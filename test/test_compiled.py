# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The compiled code's cache is keyed on all of the core's sources, not only the cached file's.

In a copy of the package, a first process compiles and caches the kernel; then one estimator
module (not the kernel's file) changes; a second process must run the changed estimator, not
the stale cached step (which numba's own keying, on the cached function's file only, loads).
"""

import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

from auv_attitude.core import compiled

ROOT = Path(__file__).resolve().parents[1]

RUN = """
import json
import numpy as np
from auv_attitude.core.estimation import estimators as est
t = np.arange(50) / 100.0
f = np.zeros((1, 50, 3)); f[..., 2] = -9.80665
w = np.zeros((1, 50, 3)); w[..., 0] = 0.5
out = est.run(est.EstimatorParams(method='gyro'), f, w, t)
print(json.dumps({'roll': float(out.euler[0, -1, 0])}))
"""


def _run(tree: Path, env: dict) -> float:
    done = subprocess.run([sys.executable, '-c', RUN], cwd=tree, env=env, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])['roll']


def test_a_changed_method_module_is_compiled_again_not_loaded_stale(tmp_path):
    tree = tmp_path / 'tree'
    shutil.copytree(ROOT / 'auv_attitude', tree / 'auv_attitude',
                    ignore=shutil.ignore_patterns('__pycache__'))
    env = dict(os.environ, PYTHONPATH=str(tree))
    env.pop('NUMBA_CACHE_DIR', None)  # the in-tree cache, as a checkout or an install has
    first = _run(tree, env)
    assert abs(first - 0.49 * 0.5) < 1e-9  # 49 intervals of 10 ms at 0.5 rad/s
    assert list((tree / 'auv_attitude/core/estimation/__pycache__').glob('kernel.step*.nbi'))
    gyro = tree / 'auv_attitude/core/estimation/methods/gyro.py'
    text = gyro.read_text()
    changed = text.replace('    return x, y, z, w, roll, pitch, yaw, 0.0',
                           '    return x, y, z, w, 2.0 * roll, pitch, yaw, 0.0')
    assert changed != text
    gyro.write_text(changed)
    second = _run(tree, env)
    assert abs(second - 2.0 * first) < 1e-9, (first, second)


def test_the_digest_follows_the_sources():
    """The stamp is the core's content: stable in one tree, different for another content."""
    assert compiled.core_digest() == compiled.core_digest()
    assert len(compiled.core_digest()) == 64
    assert compiled.CORE == ROOT / 'auv_attitude' / 'core'
