# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
What can be checked of the launch files without ``launch`` (not installable here).

Each file is read as what it is (Python by ``ast``, XML by ElementTree): every executable it
starts is an entry point of the package, every parameter file it names is shipped, every
parameter it sets is one the node declares (the node is built for real on a private rclpy
context and asked), and every remapping starts from the estimator's input topic.
"""

import ast
from pathlib import Path
import re
import xml.etree.ElementTree as ET

from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.nodes.attitude_evaluator import AttitudeEvaluator
from auv_attitude.nodes.launch_sim import LaunchSim
from auv_attitude.ros import graph
import pytest
from ros_graph import private_graph

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch'
NODES = {'attitude_estimator': AttitudeEstimator, 'attitude_evaluator': AttitudeEvaluator,
         'launch_sim': LaunchSim}


def _entry_points() -> set[str]:
    text = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"'([a-z_-]+) = auv_attitude\.", text))


def _python_launch(path: Path) -> tuple[list[dict], set[str]]:
    """Return ([{exe, params, remap_from}], yaml names) of a Python launch file."""
    tree = ast.parse(path.read_text())
    nodes, yamls = [], set()
    for call in ast.walk(tree):
        if isinstance(call, ast.Constant) and isinstance(call.value, str) and (
                call.value.endswith('.yaml')):
            yamls.add(call.value)
        if not (isinstance(call, ast.Call) and getattr(call.func, 'id', '') == 'Node'):
            continue
        kw = {k.arg: k.value for k in call.keywords}
        params = set()
        for item in getattr(kw.get('parameters'), 'elts', []):
            if isinstance(item, ast.Dict):
                params |= {k.value for k in item.keys}
        remap_from = set()
        for pair in ast.walk(kw['remappings']) if 'remappings' in kw else []:
            if isinstance(pair, ast.Tuple):
                remap_from.add(ast.unparse(pair.elts[0]))
        nodes.append({'exe': kw['executable'].value, 'params': params,
                      'remap_from': remap_from})
    return nodes, yamls


def _xml_launch(path: Path) -> tuple[list[dict], set[str]]:
    root = ET.parse(path).getroot()
    nodes, yamls = [], set()
    for arg in root.iter('arg'):
        if arg.get('default', '').endswith('.yaml'):
            yamls.add(arg.get('default'))
    for node in root.iter('node'):
        params = {p.get('name') for p in node.iter('param') if p.get('name')}
        yamls |= {p.get('from') for p in node.iter('param')
                  if p.get('from', '').endswith('.yaml')}
        nodes.append({'exe': node.get('exec'), 'params': params,
                      'remap_from': {r.get('from') for r in node.iter('remap')}})
    return nodes, yamls


def _read(path: Path):
    return _python_launch(path) if path.suffix == '.py' else _xml_launch(path)


FILES = sorted(LAUNCH.glob('*.launch.*'))


def test_both_graphs_come_in_python_and_xml():
    names = {p.name for p in FILES}
    for stem in ('attitude_estimator', 'sim_graph'):
        assert {f'{stem}.launch.py', f'{stem}.launch.xml'} <= names


@pytest.mark.parametrize('path', FILES, ids=lambda p: p.name)
def test_executables_parameter_files_and_remappings_exist(path):
    nodes, yamls = _read(path)
    assert nodes, f'{path.name} starts no node'
    assert {n['exe'] for n in nodes} <= _entry_points()
    assert yamls, f'{path.name} names no parameter file'
    for name in yamls:
        assert (ROOT / 'config' / Path(name).name).is_file(), name
    for n in nodes:
        for source in n['remap_from']:
            assert source in (repr(graph.ESTIMATOR_INPUT.name), graph.ESTIMATOR_INPUT.name,
                              'graph.ESTIMATOR_INPUT.name'), source


def _declared(exe: str) -> set[str]:
    with private_graph(lambda context: NODES[exe](context=context)) as (node, _, _):
        return set(node.list_parameters([], 0).names)


def test_every_parameter_set_is_declared_by_its_node():
    wanted = {}
    for path in FILES:
        for n in _read(path)[0]:
            wanted.setdefault(n['exe'], set()).update(n['params'])
    assert set(wanted) == set(NODES)
    for exe, params in wanted.items():
        declared = _declared(exe)
        assert params <= declared, (exe, sorted(params - declared))
        assert 'method' not in declared or exe == 'attitude_estimator'
