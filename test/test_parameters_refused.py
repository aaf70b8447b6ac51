# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Wrong parameter values are refused with a reason naming the parameter, and change nothing.

``attitude_estimator`` (in-process, private context): every tunable gain (``cf_``,
``weighted_``, ``improved_``, ``maneuver_``) refuses values outside its range, NaN, +-Inf and
values of the wrong type, through ``set_parameters`` and ``set_parameters_atomically`` (what
the parameter services call); the ROS parameter and the estimator's active parameters keep
their previous values; a valid value is accepted and used from the next sample on.  The
structural parameters are read-only.  ``launch_sim`` refuses a wrong value at construction
(:class:`auv_attitude.core.params.ConfigError` or rclpy's ParameterException, both naming the
parameter), and its command line exits with code 2 and one line naming it, no traceback.
"""

import dataclasses
import math
from pathlib import Path
import subprocess
import sys

from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.params import ConfigError
from auv_attitude.nodes.attitude_estimator import AttitudeEstimator
from auv_attitude.nodes.launch_sim import LaunchSim
from auv_attitude.ros.node_params import EstimatorNodeParams
import numpy as np
import pytest
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter
from sensor_msgs.msg import Imu

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
G = estimators.STANDARD_GRAVITY

FIELDS = {f.name: f for f in dataclasses.fields(estimators.EstimatorParams)}
TUNABLE = sorted(n for n in FIELDS if n in estimators.TUNABLE
                 and FIELDS[n].metadata.get('choices') is None)
STRUCTURAL = sorted(
    [n for n in FIELDS if n not in TUNABLE]
    + ['node.' + f.name for f in dataclasses.fields(EstimatorNodeParams)]
    + ['input.' + f.name for f in dataclasses.fields(GuardParams)]
    + ['imu.' + f.name for f in dataclasses.fields(SensorRange)])


@pytest.fixture
def node(context):
    """Yield an attitude_estimator on the shipped configuration, started at a launcher."""
    n = AttitudeEstimator(context=context, cli_args=[
        '--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml'),
        '-p', 'init_mode:=launcher'])
    try:
        yield n
    finally:
        n.destroy_node()


def bad_values(name: str) -> list:
    """Return values of a double parameter that must be refused: range, NaN, Inf, type."""
    low, high = FIELDS[name].metadata['low'], FIELDS[name].metadata['high']
    return [math.nextafter(low, -math.inf), low - 1.0, -1e300, math.nextafter(high, math.inf),
            high + 1.0, 1e300, math.nan, math.inf, -math.inf, 'fast', True, [0.5, 0.5],
            ['a'], int(math.floor(low)) - 1]


def test_a_whole_number_is_taken_for_a_double_at_start_and_at_run_time(context, node):
    """``-p real_time_factor:=0`` (ROS reads an integer) and ``ros2 param set ... 1``."""
    sim = LaunchSim(context=context, parameter_overrides=[
        Parameter('real_time_factor', value=0), Parameter('scenario.duration', value=1)])
    try:
        assert sim.get_parameter('real_time_factor').value == 0.0
        assert sim.get_parameter('real_time_factor').type_ == Parameter.Type.DOUBLE
        assert sim.get_parameter('scenario.duration').value == 1.0
    finally:
        sim.destroy_node()
    name = 'weighted_rate_threshold'
    whole = int(math.ceil(FIELDS[name].metadata['low'] + 1e-9))
    assert node.set_parameters([Parameter(name, value=whole)])[0].successful
    assert node.get_parameter(name).value == float(whole)
    assert node.get_parameter(name).type_ == Parameter.Type.DOUBLE
    assert node.params.weighted_rate_threshold == float(whole)


def valid_change(name: str, current: float) -> float:
    """Return a valid value, different from the current one (halfway to the upper bound)."""
    high = FIELDS[name].metadata['high']
    return current + 0.5 * (high - current)


def same(a, b) -> bool:
    """Return whether two parameter values are equal (NaN never is)."""
    return a == b and type(a) is type(b)


def assert_unchanged(node, name: str, before) -> None:
    """Assert the ROS parameter and the estimator's parameters still hold ``before``."""
    assert same(node.get_parameter(name).value, before)
    assert same(getattr(node.stream.params, name), before)
    assert same(getattr(node.stream.active, name), before)


@pytest.mark.parametrize('name', TUNABLE)
def test_tunable_parameter_refuses_bad_values_and_keeps_its_value(node, name):
    """Check out-of-range, NaN, Inf and wrongly typed values are refused by name."""
    before = node.get_parameter(name).value
    assert isinstance(before, float) and same(getattr(node.stream.params, name), before)
    for value in bad_values(name):
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful, value
        assert name in result.reason, (value, result.reason)
        assert_unchanged(node, name, before)
        result = node.set_parameters_atomically([Parameter(name, value=value)])
        assert not result.successful and name in result.reason, (value, result.reason)
        assert_unchanged(node, name, before)


@pytest.mark.parametrize('name', TUNABLE)
def test_tunable_parameter_accepts_a_valid_change(node, name):
    """Check a valid value is accepted and becomes the estimator's active value."""
    new = valid_change(name, node.get_parameter(name).value)
    assert new != node.get_parameter(name).value
    result = node.set_parameters([Parameter(name, value=new)])[0]
    assert result.successful, result.reason
    assert node.get_parameter(name).value == new
    assert getattr(node.stream.params, name) == new
    assert getattr(node.stream.active, name) == new
    # The other parameters are untouched.
    for other in FIELDS:
        if other != name:
            assert same(getattr(node.stream.params, other), node.get_parameter(other).value)


def test_cross_constraint_is_refused_naming_both_parameters(node):
    """Check maneuver_gyro_below above maneuver_accel_above is refused, old values kept."""
    for name, value in (('maneuver_gyro_below', 0.95), ('maneuver_accel_above', 0.05)):
        before = node.get_parameter(name).value
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful
        assert 'maneuver_gyro_below' in result.reason
        assert 'maneuver_accel_above' in result.reason
        assert_unchanged(node, name, before)


def test_atomic_set_is_all_or_nothing(node):
    """Check one bad value in an atomic set refuses the good one with it."""
    kp, ki = node.get_parameter('cf_kp').value, node.get_parameter('cf_ki').value
    for bad in (-1.0, math.nan, 'x'):
        result = node.set_parameters_atomically([Parameter('cf_kp', value=0.5),
                                                 Parameter('cf_ki', value=bad)])
        assert not result.successful and 'cf_ki' in result.reason
        assert_unchanged(node, 'cf_kp', kp)
        assert_unchanged(node, 'cf_ki', ki)
    result = node.set_parameters_atomically([Parameter('cf_kp', value=0.5),
                                             Parameter('cf_ki', value=0.01)])
    assert result.successful
    assert (node.stream.params.cf_kp, node.stream.params.cf_ki) == (0.5, 0.01)


@pytest.mark.parametrize('name', STRUCTURAL)
def test_structural_parameter_is_read_only(node, name):
    """Check a structural parameter refuses even a valid value of its type, by name."""
    before = node.get_parameter(name).value
    if name == 'method':
        candidates = ['gyro', before]
    elif isinstance(before, str):
        candidates = [before]
    elif isinstance(before, float):
        candidates = [before, math.nan]
    else:
        candidates = [before]
    for value in candidates:
        result = node.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful
        assert name in result.reason
        assert same(node.get_parameter(name).value, before)
    if name in FIELDS:
        assert same(getattr(node.stream.params, name), before)


def test_a_valid_change_takes_effect_on_the_next_sample(node):
    """Check a raised weighted_rate_threshold lets the accelerometer in at 0.15 rad/s."""
    weights = []
    node.listened = lambda: frozenset(node.pubs)  # as if every output had a subscriber
    node.pubs['attitude/weights'].publish = weights.append
    for pub in ('imu/data', 'attitude/rpy', 'attitude/pose'):
        node.pubs[pub].publish = lambda m: None

    def sample(k: int) -> Imu:
        msg = Imu()
        msg.header.stamp.nanosec = 10_000_000 * k
        msg.linear_acceleration.z = G
        msg.angular_velocity.x = 0.15  # above the default 0.1 rad/s rate threshold
        return msg

    node._on_imu(sample(1))
    node._on_imu(sample(2))
    assert weights[-1].vector.x == 0.0  # gyro only above the threshold
    refused = node.set_parameters([Parameter('weighted_rate_threshold', value=-1.0)])[0]
    assert not refused.successful
    node._on_imu(sample(3))
    assert weights[-1].vector.x == 0.0
    assert node.set_parameters([Parameter('weighted_rate_threshold', value=1.0)])[0].successful
    node._on_imu(sample(4))
    p = node.stream.active
    want = estimators.sigmoid_weight(0.0, p.weighted_norm_threshold, p.weighted_norm_width) * (
        1.0 - 0.15 / 1.0)  # eq. 8 with a level, exact-g specific force
    assert weights[-1].vector.x == pytest.approx(float(want), rel=1e-9)
    assert np.isfinite(weights[-1].vector.y)


@pytest.mark.parametrize('name, value', [('cf_kp', -1.0), ('cf_kp', 'x'),
                                         ('weighted_norm_width', 0.0)])
def test_attitude_estimator_refuses_bad_values_at_construction(context, name, value):
    """Check a wrong startup value raises an error naming the parameter."""
    with pytest.raises((ConfigError, ParameterException), match=name):
        AttitudeEstimator(context=context, parameter_overrides=[Parameter(name, value=value)])


@pytest.mark.parametrize('name, value', [
    ('rate_hz', 7.0),                    # in range, but not 1 / (k * scenario.dt)
    ('vehicle.prop_handedness', 0),     # in range, but neither +1 nor -1
    ('wait_for', ['imu/data_raw']),      # not <topic>=<count>
])
def test_launch_sim_raises_config_error_naming_the_parameter(context, name, value):
    """Check launch_sim raises ConfigError naming the parameter at construction."""
    with pytest.raises(ConfigError, match=name.replace('.', r'\.')):
        LaunchSim(context=context, cli_args=['--ros-args', '--params-file',
                                             str(CONFIG / 'launch_sim.yaml')],
                  parameter_overrides=[Parameter(name, value=value),
                                       Parameter('scenario.duration', value=0.5)])


@pytest.mark.parametrize('name, value', [('rate_hz', -5.0), ('rate_hz', 'fast'),
                                         ('seed', -1), ('scenario.duration', math.nan)])
def test_launch_sim_refuses_out_of_range_values_at_construction(context, name, value):
    """Check rclpy refuses values outside the declared range or of the wrong type, by name."""
    with pytest.raises((ConfigError, ParameterException), match=name.replace('.', r'\.')):
        LaunchSim(context=context, parameter_overrides=[Parameter(name, value=value)])


@pytest.mark.parametrize('arg', ['rate_hz:=-5.0', 'rate_hz:=fast', 'rate_hz:=7.0'])
def test_launch_sim_command_line_exits_2_with_one_line(arg):
    """Check a wrong value on the command line exits 2 with one line naming it."""
    proc = subprocess.run(
        [sys.executable, '-m', 'auv_attitude.nodes.launch_sim', '--ros-args', '-p', arg],
        cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert 'rate_hz' in lines[0] and 'invalid parameter' in lines[0]
    assert 'Traceback' not in proc.stderr
