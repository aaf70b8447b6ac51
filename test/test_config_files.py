# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The shipped parameter files and the configuration dataclasses must agree.

Every field of a configuration dataclass appears in its node's YAML file with exactly the
dataclass default, and the YAML has no key the dataclass does not know, so the documented
defaults, the code defaults and what a node loads can never drift apart.
"""

import dataclasses
from pathlib import Path

from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.params import ConfigError, from_mapping, load_parameter_file
from auv_attitude.core.simulation import imu_model, vehicle
from auv_attitude.ros.node_params import EstimatorNodeParams, EvaluatorParams, FrameParams
from auv_attitude.ros.node_params import LaunchSimParams
from auv_attitude.ros.node_params import PacingParams, RecorderParams
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config'

LAUNCH_SIM = [(LaunchSimParams, ''), (PacingParams, ''), (vehicle.VehicleParams, 'vehicle.'),
              (vehicle.ScenarioParams, 'scenario.'), (vehicle.AutopilotParams, 'autopilot.'),
              (imu_model.ImuSpec, 'imu.')]
ESTIMATOR = [(estimators.EstimatorParams, ''), (FrameParams, ''), (EstimatorNodeParams, 'node.'),
             (GuardParams, 'input.'), (SensorRange, 'imu.')]
EVALUATOR = [(EvaluatorParams, '')]
RECORDER = [(RecorderParams, '')]
FILES = [('launch_sim', LAUNCH_SIM), ('attitude_estimator', ESTIMATOR),
         ('attitude_evaluator', EVALUATOR), ('bag_recorder', RECORDER)]


def _expected(sections):
    out = {}
    for cls, prefix in sections:
        for f in dataclasses.fields(cls):
            if f.default == () and f.metadata.get('items') is str:
                continue  # an empty list cannot be written in a ROS parameter file
            out[prefix + f.name] = list(f.default) if isinstance(f.default, tuple) else f.default
    return out


@pytest.mark.parametrize('node, sections', FILES)
def test_node_yaml_matches_the_dataclasses(node, sections):
    flat = load_parameter_file(CONFIG / f'{node}.yaml', node)
    expected = _expected(sections)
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
    with pytest.raises(ConfigError, match='not valid YAML'):
        load_parameter_file(bad, 'launch_sim')
    with pytest.raises(ConfigError, match='cannot read'):
        load_parameter_file(tmp_path / 'missing.yaml', 'launch_sim')
    other = tmp_path / 'other.yaml'
    other.write_text('other_node:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(ConfigError, match="no section for node 'launch_sim'"):
        load_parameter_file(other, 'launch_sim')
