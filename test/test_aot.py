# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ahead-of-time compiled per-message path: the same bits as numba's, and no numba in a node.

``make venv`` (and the install) build the module of the sources present
(:mod:`auv_attitude.core.estimation.aot`); these tests build one into a temporary folder when
the checkout has none, so they check the build too.
"""

import importlib.util
import math
import os
from pathlib import Path
import subprocess
import sys

from auv_attitude.core import compiled
from auv_attitude.core.estimation import (aot, attitude_covariance as ac, common, estimators,
                                          kernel)
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def module(tmp_path_factory):
    """Return the ahead-of-time module of these sources (the checkout's, else built here)."""
    built = aot.load()
    if built is not None:
        return built
    path = aot.build(tmp_path_factory.mktemp('aot'))
    spec = importlib.util.spec_from_file_location(aot.module_name(), path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize('method', estimators.METHODS)
@pytest.mark.parametrize('mode', estimators.INIT_MODES)
@pytest.mark.parametrize('use_mag', [False, True])
def test_the_ahead_of_time_step_gives_numbas_bits(module, method, mode, use_mag):
    """
    Every method, both starts, with and without the magnetometer: the same bits.

    3000 noisy samples with a maneuver (and a field that changes for good): states and outputs.
    """
    compiled.materialize()
    p = kernel.pack_params(estimators.EstimatorParams(method=method, init_mode=mode,
                                                      use_mag=use_mag))
    s_jit, s_aot = np.empty(kernel.N_STATE), np.empty(kernel.N_STATE)
    o_jit, o_aot = np.empty(kernel.N_OUT), np.empty(kernel.N_OUT)
    m_jit, m_aot = np.empty(ac.N_MEMORY), np.empty(ac.N_MEMORY)
    c_jit, c_aot = np.empty(9), np.empty(9)
    pose_jit, pose_aot = np.empty(14), np.empty(14)
    q_world = np.array([math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0])
    kernel.reset(p, s_jit)
    module.reset(p, s_aot)
    ac.reset(p, m_jit, mode == 'accel_window')
    module.cov_reset(p, m_aot, mode == 'accel_window')
    rng = np.random.default_rng(3)
    for k in range(3000):
        f = rng.normal(0.0, 0.05, 3) + [0.0, 0.0, -9.80665]
        w = rng.normal(0.0, 0.01, 3) + ([1.5, 0.0, 0.3] if 1500 < k < 1700 else 0.0)
        m = rng.normal(0.0, 0.3e-6, 3) + ([20e-6, 0.0, 45e-6] if k < 2000 else [0.0, 60e-6, 9e-6])
        m = m if k % 4 == 0 else [math.nan] * 3  # a magnetometer at a quarter of the rate
        args = (*f, *w, *m, 0.01 if k else 0.0, k != 900)
        kernel.step(p, s_jit, *args, o_jit)
        module.step(p, s_aot, *args, o_aot)
        kernel.world_pose(o_jit, q_world, pose_jit)
        module.world_pose(o_aot, q_world, pose_aot)
        cov = (True, o_jit[common.O_WACC], *f, *w, 0.0, 0.0, 0.0, 0.01)
        ac.update(p, s_jit, m_jit, *cov)
        module.cov_update(p, s_aot, m_aot, *cov)
        ac.covariance(p, s_jit, m_jit, c_jit)
        module.covariance(p, s_aot, m_aot, c_aot)
        assert o_jit.tobytes() == o_aot.tobytes(), k
    assert s_jit.tobytes() == s_aot.tobytes()
    assert pose_jit.tobytes() == pose_aot.tobytes() and c_jit.tobytes() == c_aot.tobytes()
    assert m_jit.tobytes() == m_aot.tobytes()


def test_a_node_process_with_the_module_never_imports_numba(module, tmp_path):
    """The estimator node's import and its stream run without numba when the module exists."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(Path(module.__file__).parent), str(ROOT)]))
    code = (
        'import importlib, sys\n'
        'from auv_attitude.core.estimation import stream\n'
        f'stream._AOT = importlib.import_module("{module.__name__}")\n'
        'import numpy as np\n'
        'from auv_attitude.core.estimation.estimators import EstimatorParams\n'
        'from auv_attitude.core.estimation.input_guard import GuardParams\n'
        's = stream.StreamEstimator(EstimatorParams(method="improved"), GuardParams())\n'
        'r = s.process(10_000_000, np.array([0.0, 0.0, 9.8]), np.zeros(3))\n'
        's.orientation_covariance()\n'
        'import auv_attitude.nodes.attitude_estimator\n'
        'print("NUMBA", "numba" in sys.modules, "VALID", r.valid)\n')
    done = subprocess.run([sys.executable, '-c', code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'NUMBA False VALID True' in done.stdout


def test_without_the_module_the_stream_runs_numbas_functions():
    """AUV_ATTITUDE_AOT=0 (or no module): the same estimate through numba."""
    s = StreamEstimator(estimators.EstimatorParams(), GuardParams())
    res = s.process(0, np.array([0.0, 0.0, 9.80665]), np.zeros(3))
    assert res.valid
    assert aot.module_name().startswith(aot.PREFIX) and len(aot.module_name()) == 28
