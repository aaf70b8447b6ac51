# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The package's layers, checked on its source: who may import whom, and where graph names live.

Every module under ``auv_attitude/`` is parsed with :mod:`ast` (nothing is imported), its
imports resolved to module names, and the rules of the layout checked:

1. no import cycle inside the package;
2. ``auv_attitude.core`` imports neither rclpy, a ROS message package nor rosbags;
3. no module outside ``auv_attitude.nodes`` imports a node module;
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
