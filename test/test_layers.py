# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The package's layers, checked on its source: who may import whom, and where graph names live.

Every module under ``auv_attitude/`` is parsed with :mod:`ast` (nothing is imported), its
imports resolved to module names, and the rules of the layout checked:

1. no import cycle inside the package;
2. ``auv_attitude.core`` imports neither rclpy, a ROS message package nor rosbags;
3. no module outside ``auv_attitude.nodes`` imports a node module;
5. the layers, in the README's order: a module imports only modules of its own layer or of the
   layers before it (:data:`LAYERS`), and inside the core the shared modules (files, frames,
   params) come before estimation and simulation, which never import each other, and analysis
   last;
4. each topic name of :mod:`auv_attitude.ros.graph` and the end-marker format appear as a string
   literal in exactly one module: the graph's.  A literal counts when it is code, a string
   without whitespace (a name, a remap ``'imu/data_raw:=...'``, a ``'<topic>=<n>'`` entry, a
   piece of an f-string); docstrings and prose (descriptions, help and log text) are left out.
"""

import ast
from pathlib import Path
import re

from auv_attitude.ros import graph
import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'auv_attitude'
#: Top-level packages that are ROS (or its bag library), forbidden in the core.
ROS_PACKAGES = ('rclpy', 'rosbags', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs',
                'std_srvs', 'sensor_msgs', 'geometry_msgs', 'nav_msgs', 'diagnostic_msgs',
                'rosgraph_msgs', 'ament_index_python')


#: The layers in order (the README's table): each may import only itself and those before it.
LAYERS = ('auv_attitude.core', 'auv_attitude.report', 'auv_attitude.bags', 'auv_attitude.ros',
          'auv_attitude.nodes', 'auv_attitude.apps', 'auv_attitude.cli', 'auv_attitude.bench')
#: Inside the core: rank of each part (a part imports only parts of a lower rank, never a
#: sibling of the same rank).
CORE_PARTS = {'params': 0, 'compiled': 0, 'frames': 1, 'files': 1, 'estimation': 2,
              'simulation': 2, 'analysis': 3, '__main__': 4}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def _modules() -> dict:
    """Return {module name: parsed tree} of every module of the package."""
    return {_module_name(p): ast.parse(p.read_text(), filename=str(p))
            for p in sorted(PACKAGE.rglob('*.py'))}


MODULES = _modules()


def _imports(name: str, tree: ast.AST) -> set:
    """Return every module ``name`` imports (anywhere in it, functions included)."""
    is_package = name in MODULES and any(m.startswith(name + '.') for m in MODULES) or (
        name == 'auv_attitude')
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split('.') if is_package else name.split('.')[:-1]
                base = base[:len(base) - node.level + 1]
                module = '.'.join(base + ([node.module] if node.module else []))
            else:
                module = node.module
            out.add(module)
            # 'from pkg import mod' imports the module pkg.mod when there is one.
            out.update(f'{module}.{alias.name}' for alias in node.names
                       if f'{module}.{alias.name}' in MODULES)
    return out


def _internal_graph() -> dict:
    """Return {module: internal modules it imports}."""
    return {name: {m for m in _imports(name, tree) if m in MODULES and m != name}
            for name, tree in MODULES.items()}


def _cycle(edges: dict) -> list:
    """Return one import cycle as a list of modules, or [] when there is none."""
    state = {}
    stack = []

    def visit(node):
        state[node] = 'open'
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            # A package's __init__ runs before its submodules: importing 'a.b' imports 'a'.
            if state.get(nxt) == 'open':
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 'done'
        return []

    for node in sorted(edges):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return []


def test_the_checker_finds_what_it_looks_for():
    """Check the helpers on known facts, so the rules below cannot pass by reading nothing."""
    edges = _internal_graph()
    assert 'auv_attitude.ros.graph' in edges['auv_attitude.nodes.attitude_estimator']
    assert 'rclpy' in _imports('auv_attitude.ros.probe', MODULES['auv_attitude.ros.probe'])
    assert _cycle({'a': {'b'}, 'b': {'c'}, 'c': {'a'}}) == ['a', 'b', 'c', 'a']
    assert _cycle({'a': {'b'}, 'b': set()}) == []
    assert len(MODULES) > 30


def test_no_import_cycle_inside_the_package():
    """Check rule 1: the internal import graph has no cycle."""
    assert _cycle(_internal_graph()) == []


def test_every_compiled_function_uses_the_package_decorators():
    """Check that only core/compiled.py calls numba.njit (its cache covers the core's sources)."""
    calls = sorted(name for name, tree in MODULES.items() for node in ast.walk(tree)
                   if isinstance(node, ast.Attribute) and node.attr in ('njit', 'jit')
                   and isinstance(node.value, ast.Name) and node.value.id == 'numba')
    assert calls and set(calls) == {'auv_attitude.core.compiled'}, calls


def test_the_core_imports_no_ros():
    """Check rule 2: nothing in core imports rclpy, a message package or rosbags."""
    bad = {name: sorted(m for m in _imports(name, tree) if m.split('.')[0] in ROS_PACKAGES)
           for name, tree in MODULES.items() if name.startswith('auv_attitude.core')}
    assert not {k: v for k, v in bad.items() if v}
    assert any(name.startswith('auv_attitude.core.') for name in MODULES)


def test_only_nodes_import_node_modules():
    """Check rule 3: outside auv_attitude.nodes, no module imports a node module."""
    bad = {name: sorted(m for m in deps if m.startswith('auv_attitude.nodes'))
           for name, deps in _internal_graph().items()
           if not name.startswith('auv_attitude.nodes')}
    assert not {k: v for k, v in bad.items() if v}


def _layer(module: str) -> int:
    """Return the index of a module's layer in :data:`LAYERS` (-1: the package's own root)."""
    for i, layer in enumerate(LAYERS):
        if module == layer or module.startswith(layer + '.'):
            return i
    assert module == 'auv_attitude', f'{module} is in no layer of the README'
    return -1


def _layer_violations(edges: dict) -> list:
    """Return (importer, imported) pairs that import a later layer."""
    return sorted((a, b) for a, deps in edges.items() for b in deps if _layer(b) > _layer(a))


def _core_part(module: str) -> str | None:
    parts = module.split('.')
    return parts[2] if len(parts) > 2 and parts[1] == 'core' else None


def _core_violations(edges: dict) -> list:
    """Return core imports against :data:`CORE_PARTS`."""
    bad = []
    for a, deps in edges.items():
        pa = _core_part(a)
        if pa is None:
            continue
        for b in deps:
            pb = _core_part(b)
            if pb is None or pb == pa:
                continue
            if CORE_PARTS[pb] >= CORE_PARTS[pa]:  # a later part, or a sibling
                bad.append((a, b))
    return sorted(bad)


def test_every_module_is_in_a_layer_and_the_layers_are_folders():
    """Check that the package root holds no loose module and every core part is known."""
    loose = sorted(m for m in MODULES if m.count('.') == 1 and not any(
        m == layer for layer in LAYERS))
    assert loose == [], loose
    for m in MODULES:
        _layer(m)
        part = _core_part(m)
        assert part is None or part in CORE_PARTS, m


def test_each_layer_imports_only_itself_and_the_layers_before_it():
    """Check rule 5 on the package: no import runs to a later layer."""
    assert _layer_violations(_internal_graph()) == []


def test_the_core_parts_keep_their_order():
    """Check rule 5 inside the core: shared < estimation, simulation (apart) < analysis."""
    assert _core_violations(_internal_graph()) == []


def test_the_layer_rules_see_a_violation():
    """Check the rule checkers on made-up edges, so they cannot pass by seeing nothing."""
    assert _layer_violations({'auv_attitude.nodes.x': {'auv_attitude.apps.y'}}) == [
        ('auv_attitude.nodes.x', 'auv_attitude.apps.y')]
    assert _layer_violations({'auv_attitude.apps.y': {'auv_attitude.nodes.x'}}) == []
    assert _core_violations({'auv_attitude.core.estimation.a': {
        'auv_attitude.core.simulation.b', 'auv_attitude.core.frames'}}) == [
        ('auv_attitude.core.estimation.a', 'auv_attitude.core.simulation.b')]
    assert _core_violations({'auv_attitude.core.frames': {'auv_attitude.core.analysis.m'}})
    assert _core_violations({'auv_attitude.core.analysis.m': {
        'auv_attitude.core.estimation.a', 'auv_attitude.core.simulation.b'}}) == []


def _literals(tree: ast.AST) -> list:
    """Return the string constants of a module that are code: no docstring, no whitespace."""
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    return [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str) and id(n) not in docstrings
            and not any(c.isspace() for c in n.value)]


TOPICS = sorted({t.name for t in vars(graph).values() if isinstance(t, graph.Topic)})


def _mentions(text: str, topic: str) -> bool:
    """Return whether ``topic`` is a whole name in ``text`` ('imu/data' not in 'imu/data_raw')."""
    return re.search(r'(?<![\w])' + re.escape(topic.lstrip('/')) + r'(?![\w/])', text) is not None


@pytest.mark.parametrize('topic', TOPICS)
def test_each_topic_name_is_written_in_one_module(topic):
    """Check rule 4 for a topic: only the graph module holds it as a literal."""
    where = sorted(name for name, tree in MODULES.items()
                   if any(_mentions(s, topic) for s in _literals(tree)))
    assert where == ['auv_attitude.ros.graph'], where


def test_the_end_marker_format_is_written_in_one_module():
    """Check rule 4 for the end marker: its topic is the graph's, its format only there."""
    assert graph.END_MARKER.name in TOPICS
    assert graph.finished_frame_id(7) == 'samples=7'
    assert graph.finished_samples(type('Marker', (), {'frame_id': 'samples=7'})) == 7
    assert graph.finished_samples(type('Marker', (), {'frame_id': 'count=7'})) is None
    # Nobody else writes or parses 'samples=<N>': they call finished_frame_id/finished_samples.
    where = sorted(name for name, tree in MODULES.items()
                   if any('samples=' in s for s in _literals(tree)))
    assert where == [], where
    users = sorted(name for name, tree in MODULES.items()
                   if any(isinstance(n, ast.Attribute) and n.attr in (
                       'finished_frame_id', 'finished_samples') for n in ast.walk(tree)))
    assert 'auv_attitude.ros.pacing' in users and 'auv_attitude.nodes.bag_recorder' in users


def test_the_topic_check_sees_a_literal():
    """Check that the topic search finds names inside longer strings and keeps them apart."""
    assert _mentions("'-r', 'imu/data_raw:=/imu/data_raw'", 'imu/data_raw')
    assert _mentions('/weighted/imu/data', 'imu/data')
    assert not _mentions('imu/data_raw', 'imu/data')
    assert not _mentions('imu/data_true=1', 'imu/data')
    assert _mentions('/clock=1', '/clock')
    tree = ast.parse('"""Doc imu/data."""\nX = \'imu/data=2\'\nY = \'the imu/data topic\'\n')
    assert _literals(tree) == ['imu/data=2']
