# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The shipped parameter files and the configuration dataclasses must agree.

Every field of a configuration dataclass appears in its node's YAML file with exactly the
node's default (the dataclass default, or the node's own where it has one:
``ESTIMATOR_NODE_DEFAULTS``, ``LAUNCH_SIM_NODE_DEFAULTS``), and the YAML has no key the
dataclass does not know, so the documented defaults, the code defaults and what a node loads
can never drift apart.  Every shipped file is keyed ``/**``, so it applies to its node in any
namespace: checked on the real node, started in ``/nav``.
"""

import dataclasses
from pathlib import Path

from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.estimation.mag_input import MagInputParams
from auv_attitude.core.params import ConfigError, from_mapping, load_parameter_file
from auv_attitude.core.simulation import imu_model, mag_model, vehicle
from auv_attitude.ros.node_params import ESTIMATOR_NODE_DEFAULTS, EstimatorNodeParams
from auv_attitude.ros.node_params import EvaluatorParams, FrameParams, ImuToolsParams
from auv_attitude.ros.node_params import LAUNCH_SIM_NODE_DEFAULTS, LaunchSimParams
from auv_attitude.ros.node_params import PacingParams, RecorderParams
import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config'

LAUNCH_SIM = [(LaunchSimParams, ''), (PacingParams, ''), (vehicle.VehicleParams, 'vehicle.'),
              (vehicle.ScenarioParams, 'scenario.'), (vehicle.AutopilotParams, 'autopilot.'),
              (imu_model.ImuSpec, 'imu.'), (mag_model.MagSpec, 'mag.')]
ESTIMATOR = [(estimators.EstimatorParams, ''), (FrameParams, ''), (ImuToolsParams, ''),
             (EstimatorNodeParams, 'node.'), (GuardParams, 'input.'), (SensorRange, 'imu.'),
             (MagInputParams, '')]
EVALUATOR = [(EvaluatorParams, '')]
RECORDER = [(RecorderParams, '')]
FILES = [('launch_sim', LAUNCH_SIM), ('attitude_estimator', ESTIMATOR),
         ('attitude_evaluator', EVALUATOR), ('bag_recorder', RECORDER)]
#: Each node's defaults where they differ from its dataclasses' (bare names).
NODE_DEFAULTS = {'launch_sim': LAUNCH_SIM_NODE_DEFAULTS,
                 'attitude_estimator': ESTIMATOR_NODE_DEFAULTS}


def _expected(sections, node_defaults=None):
    out = {}
    for cls, prefix in sections:
        for f in dataclasses.fields(cls):
            default = (node_defaults or {}).get(f.name, f.default) if not prefix else f.default
            if default == () and f.metadata.get('items') is str:
                continue  # an empty list cannot be written in a ROS parameter file
            out[prefix + f.name] = list(default) if isinstance(default, tuple) else default
    return out


@pytest.mark.parametrize('node, sections', FILES)
def test_node_yaml_matches_the_dataclasses(node, sections):
    flat = load_parameter_file(CONFIG / f'{node}.yaml', node)
    expected = _expected(sections, NODE_DEFAULTS.get(node))
    assert sorted(set(flat) - set(expected)) == [], 'keys in the YAML the code does not know'
    missing = sorted(set(expected) - set(flat))
    assert missing == [], f'parameters missing from config/{node}.yaml'
    for key, value in expected.items():
        got = flat[key]
        assert type(got) is type(value), f'{key}: YAML type {type(got).__name__} ' \
                                         f'!= {type(value).__name__} (ROS types are strict)'
        assert got == value, f'{key}: YAML {got!r} != default {value!r}'


def test_every_parameter_documents_its_unit_and_description():
    for cls, prefix in LAUNCH_SIM + ESTIMATOR + EVALUATOR + RECORDER:
        for f in dataclasses.fields(cls):
            assert 'unit' in f.metadata, prefix + f.name
            assert len(f.metadata['description']) > 10, prefix + f.name


def test_a_bad_value_names_the_parameter():
    with pytest.raises(ConfigError, match="'rate_hz'"):
        from_mapping(LaunchSimParams, {'rate_hz': -5.0})
    with pytest.raises(ConfigError, match="'seed'"):
        from_mapping(LaunchSimParams, {'seed': 'abc'})
    with pytest.raises(ConfigError, match="unknown parameter 'rate'"):
        from_mapping(LaunchSimParams, {'rate': 100.0})


def test_a_broken_file_gets_a_clear_message(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('launch_sim: [1, 2')
    with pytest.raises(ConfigError, match='not valid YAML') as refused:
        load_parameter_file(bad, 'launch_sim')
    assert '\n' not in str(refused.value) and '(line 1, column ' in str(refused.value)
    with pytest.raises(ConfigError, match='cannot read'):
        load_parameter_file(tmp_path / 'missing.yaml', 'launch_sim')
    other = tmp_path / 'other.yaml'
    other.write_text('other_node:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(ConfigError, match="no section for node 'launch_sim'"):
        load_parameter_file(other, 'launch_sim')


@pytest.mark.parametrize('node', [n for n, _ in FILES])
def test_every_shipped_file_is_keyed_for_any_namespace(node):
    """Check each shipped file's only top-level key is /** (a node name would miss /nav)."""
    tree = yaml.safe_load((CONFIG / f'{node}.yaml').read_text())
    assert list(tree) == ['/**'], list(tree)


def test_the_node_defaults_differ_from_the_dataclasses_on_purpose():
    """Check each node default names a field, and differs from the dataclass's (no stale one)."""
    for defaults, classes in ((ESTIMATOR_NODE_DEFAULTS, [estimators.EstimatorParams]),
                              (LAUNCH_SIM_NODE_DEFAULTS, [PacingParams])):
        fields = {f.name: f for cls in classes for f in dataclasses.fields(cls)}
        for name, value in defaults.items():
            assert name in fields and fields[name].default != value, name
