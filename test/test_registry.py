# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The estimator registry: one declaration per estimator, and what a new one has to touch.

The main test copies the package into a temporary tree, adds a small estimator there the way
``auv_attitude/core/estimation/registry.py`` says (its module, its line in the registry and
the dispatchers, its parameters in the YAML), and runs it through the batch, the stream, the
node's parameters (a real node, asked and set) and the offline replay of a shipped bag, in
processes of that tree.  The files it changed are counted against the original tree.
"""

import ast
import dataclasses
import filecmp
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import textwrap

from auv_attitude.core.estimation import common, estimators, registry
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / 'docs' / 'ESTIMATORS.md'


def test_the_docs_table_is_what_the_declarations_say():
    """docs/ESTIMATORS.md is the output of its generator on today's declarations."""
    assert DOCS.read_text() == estimators.docs_markdown(), (
        'regenerate: python -m auv_attitude.core.estimation.estimators > docs/ESTIMATORS.md')
    for e in registry.ESTIMATORS:
        assert f'## `{e.name}`' in DOCS.read_text()


def _branches(source: str, function: str) -> list:
    """Return the module names a dispatcher calls, in the order of its branches."""
    tree = ast.parse(source)
    (fn,) = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == function]
    calls = [n for n in ast.walk(fn) if isinstance(n, ast.Call)
             and isinstance(n.func, ast.Attribute) and isinstance(n.func.value, ast.Name)]
    return [n.func.value.id for n in sorted(calls, key=lambda n: n.lineno)]


def test_the_dispatch_branches_follow_the_registry_order():
    """Branch k of each dispatcher calls the module of ESTIMATORS[k] (its code is k)."""
    source = Path(registry.__file__).read_text()
    modules = [e.update.py_func.__module__.rsplit('.', 1)[1] for e in registry.ESTIMATORS]
    for function in ('reset', 'initialise', 'update'):
        assert _branches(source, function) == modules, function
    assert registry.CODE == {m: i for i, m in enumerate(registry.METHODS)}
    with pytest.raises(ValueError, match='unknown method .nope.: accel'):
        registry.get('nope')


def test_every_per_method_list_is_derived_from_the_declarations():
    """The method choices, tunables, bias methods and parameters come from the registry."""
    fields = {f.name: f for f in dataclasses.fields(estimators.EstimatorParams)}
    assert fields['method'].metadata['choices'] == registry.METHODS == estimators.METHODS
    own = [f.name for e in registry.ESTIMATORS for f in dataclasses.fields(e.params)]
    assert len(own) == len(set(own)), 'two estimators declare the same parameter name'
    assert set(own) <= set(estimators.TUNABLE) and set(own) <= set(fields)
    assert {f.name for f in dataclasses.fields(common.CommonParams)} <= set(fields)
    assert estimators.BIAS_METHODS == tuple(e.name for e in registry.ESTIMATORS if e.bias)
    for e in registry.ESTIMATORS:
        assert set(dict(e.state)) <= set(e.state_slots)
        assert e.state_size == common.N_COMMON_STATE + sum(n for _, n in e.state)
        if e.bias:
            assert e.state_slots[e.bias].stop - e.state_slots[e.bias].start == 3
        assert e.covariance_kind(estimators.EstimatorParams(method=e.name)) in (
            common.COVARIANCE_KINDS)


# --- a new estimator, added as the registry's docstring says ---------------------------------

LOWPASS = '''\
# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""``lowpass``: the accelerometer tilt through a first-order low-pass; yaw from the gyro."""

from __future__ import annotations

import dataclasses

from auv_attitude.core.estimation.common import (Estimator, inline, param_index, propagate, S_E,
                                                 S_Q, state_index, tilt_output)
from auv_attitude.core.frames import wrap
from auv_attitude.core.params import param


@dataclasses.dataclass(frozen=True)
class LowpassParams:
    """The one parameter of ``lowpass``."""

    lowpass_tau: float = param(0.5, unit='s', low=1e-3, high=100.0, source='test',
                               description='lowpass: time constant of the tilt low-pass')


STATE = (('started', 1),)
_P_TAU = param_index(LowpassParams)['lowpass_tau']
_S_STARTED = state_index(STATE)['started']


@inline
def update(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt, norm_error, rate,
           t_roll, t_pitch, rest):
    """Advance one sample."""
    x, y, z, w, roll, pitch, yaw = propagate(p, s, S_Q, S_E, ix, iy, iz, dt)
    a = 0.0
    if ok_f:
        a = 1.0 if s[_S_STARTED] == 0.0 else dt / (p[_P_TAU] + dt)
        s[_S_STARTED] = 1.0
    roll = s[S_E] + a * wrap(t_roll - s[S_E])
    pitch = s[S_E + 1] + a * wrap(t_pitch - s[S_E + 1])
    x, y, z, w, roll, pitch, yaw = tilt_output(roll, pitch, yaw)
    return x, y, z, w, roll, pitch, yaw, a


@inline
def reset(p, s):
    """Start with nothing low-passed."""
    s[_S_STARTED] = 0.0


@inline
def initialise(p, s, ready, dt):
    """Start the low-pass at the first estimate."""
    s[_S_STARTED] = 0.0


ESTIMATOR = Estimator(name='lowpass', summary='the accelerometer tilt, low-passed',
                      params=LowpassParams, state=STATE, reset=reset, update=update,
                      initialise=initialise)
'''

#: What the new estimator runs through, in a process of the new tree.
SCRIPT = """\
import json, sys
import numpy as np
import rclpy
from rclpy.parameter import Parameter
from auv_attitude.core import frames
from auv_attitude.core.estimation import estimators as est
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator

t = np.arange(400) / 100.0
roll = np.radians(20.0) * (t > 1.0)
f = np.zeros((400, 3))
f[:, 1], f[:, 2] = -9.80665 * np.sin(roll), -9.80665 * np.cos(roll)  # FRD, eq. 4
w = np.zeros((400, 3))
p = est.EstimatorParams(method='lowpass', lowpass_tau=0.2)
batch = est.run(p, f[None], w[None], t)
stream = StreamEstimator(p, GuardParams())
q = [stream.process(int(k * 1e7), frames.frd_to_flu(f[k]), frames.frd_to_flu(w[k])).q_enu_flu
     for k in range(400)]
enu = frames.q_ned_frd_to_enu_flu(batch.q_ned_frd[0])
rclpy.init()
node = AttitudeEstimator(cli_args=['--ros-args', '--params-file', sys.argv[1],
                                   '-p', 'method:=lowpass', '-p', 'lowpass_tau:=0.3'])
declared = node.get_parameter('lowpass_tau').value
set_ok = node.set_parameters([Parameter('lowpass_tau', value=0.4)])[0].successful
refused = not node.set_parameters([Parameter('lowpass_tau', value=-1.0)])[0].successful
after = node.get_parameter('lowpass_tau').value
read_only = node.describe_parameter('lowpass_tau').read_only
node.destroy_node()
rclpy.shutdown()
print(json.dumps({
    'roll_start_deg': float(np.degrees(batch.euler[0, 50, 0])),
    'roll_end_deg': float(np.degrees(batch.euler[0, -1, 0])),
    'roll_1s_after_deg': float(np.degrees(batch.euler[0, 120, 0])),
    'stream_minus_batch': float(np.abs(np.array(q) - enu).max()),
    'declared': declared, 'set_ok': set_ok, 'refused': refused, 'after': after,
    'read_only': read_only, 'methods': list(est.METHODS)}))
"""


def _add_lowpass(tree: Path) -> None:
    """Make the edits the registry's docstring lists, and only those."""
    (tree / 'auv_attitude/core/estimation/methods/lowpass.py').write_text(LOWPASS)
    reg = tree / 'auv_attitude/core/estimation/registry.py'
    text = reg.read_text()
    text = text.replace('gyro, improved, weighted\n', 'gyro, improved, lowpass, weighted\n')
    text = text.replace('improved.ESTIMATOR)', 'improved.ESTIMATOR, lowpass.ESTIMATOR)')
    for call in ('reset(p, s)', 'initialise(p, s, ready, dt)'):
        text = text.replace(f'    else:\n        improved.{call}\n',
                            f'    elif m == 4:\n        improved.{call}\n'
                            f'    else:\n        lowpass.{call}\n')
    args = ('(p, s, fx, fy, fz, f_norm, ok_f, wx, wy, wz, ix, iy, iz, dt,\n'
            '                           norm_error, rate, t_roll, t_pitch, rest)\n')
    text = text.replace(f'    return improved.update{args}',
                        f'    if m == 4:\n        return improved.update{args}'
                        f'    return lowpass.update{args}')
    reg.write_text(text)
    yaml = tree / 'config/attitude_estimator.yaml'
    yaml.write_text(yaml.read_text().replace(
        '    cf_kp:', '    lowpass_tau: 0.5             # s, lowpass: tilt low-pass\n    cf_kp:'))


def _changed(a: Path, b: Path) -> list:
    """Return the files that differ or exist in one tree only (sources and configs)."""
    out = []
    cmp = filecmp.dircmp(a, b, ignore=['__pycache__'])
    stack = [(cmp, '')]
    while stack:
        c, rel = stack.pop()
        out += [rel + n for n in c.left_only + c.right_only + c.diff_files]
        stack += [(sub, f'{rel}{name}/') for name, sub in c.subdirs.items()]
    return sorted(out)


@pytest.mark.ros
def test_an_extra_estimator_runs_everywhere_after_three_edits(tmp_path):
    """A new estimator: batch, stream, node parameters and replay, from 3 changed files."""
    tree = tmp_path / 'tree'
    for part in ('auv_attitude', 'config', 'bags'):
        shutil.copytree(ROOT / part, tree / part, ignore=shutil.ignore_patterns('__pycache__'))
    _add_lowpass(tree)
    changed = sorted(set(_changed(ROOT / 'auv_attitude', tree / 'auv_attitude'))
                     | {'config/' + n for n in _changed(ROOT / 'config', tree / 'config')})
    assert changed == ['config/attitude_estimator.yaml', 'core/estimation/methods/lowpass.py',
                       'core/estimation/registry.py'], changed
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_CACHE_DIR=str(tmp_path / 'numba'))
    script = tmp_path / 'run_lowpass.py'
    script.write_text(SCRIPT)
    config = tree / 'config/attitude_estimator.yaml'
    proc = subprocess.run([sys.executable, str(script), str(config)],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    assert got['methods'][-1] == 'lowpass'
    assert abs(got['roll_start_deg']) < 1e-9 and abs(got['roll_end_deg'] - 20.0) < 0.01
    assert 5.0 < got['roll_1s_after_deg'] < 19.0  # a low-pass, not a copy of the tilt
    assert got['stream_minus_batch'] < 1e-12  # the same step (ENU conversion to rounding)
    assert got['declared'] == 0.3 and got['set_ok'] and got['refused'] and got['after'] == 0.4
    assert not got['read_only']
    out = tmp_path / 'replay'
    proc = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'replay',
                           str(tree / 'bags/launch_seed0_weighted'), '--method', 'lowpass',
                           '-p', 'lowpass_tau=1.0', '--out', str(out), '--no-plots'],
                          cwd=tree, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    (ev,) = json.loads((out / 'report' / 'report.json').read_text())['evaluations']
    assert ev['counts']['matched'] == 2001 and 0.0 < ev['table']['roll']['rms'] < 90.0
    help_text = textwrap.dedent(registry.__doc__)
    assert 'append it below' in help_text and 'attitude_estimator.yaml' in help_text
