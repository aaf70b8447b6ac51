# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Start-up and parameters, on real node processes.

* Every node: a params file that does not parse or does not exist, and a malformed ``-p``,
  end with one line on stderr naming the problem and exit code 2 (``rclpy.init`` raised an
  18-line RCLError traceback and exit 1); an undeclared ``-p`` is refused by name with the
  nearest declared names (it was ignored, the default in force).
* ``attitude_estimator``: a misspelt name in a params file is refused the same way; a 1 MB
  value is echoed cut with its length (it was one 1,000,129-character line); a 1 MB
  ``fixed_frame`` is refused (it was accepted); at run time a set of an undeclared
  parameter is refused naming it (rclpy said ``undeclared parameter(s): []``).
"""

from pathlib import Path
import subprocess
import sys
import time

from auv_attitude.apps.runner import node_command, ProcessGroup
import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters, SetParametersAtomically
import rclpy
from rclpy.executors import SingleThreadedExecutor
import yaml

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
#: Every node of the package (and the benchmark's relay), by module.
NODES = {'launch_sim': 'auv_attitude.nodes.launch_sim',
         'attitude_estimator': 'auv_attitude.nodes.attitude_estimator',
         'attitude_evaluator': 'auv_attitude.nodes.attitude_evaluator',
         'bag_recorder': 'auv_attitude.nodes.bag_recorder',
         'bag_player': 'auv_attitude.nodes.bag_player',
         'imu_relay': 'auv_attitude.bench.imu_relay'}
MB = 1_000_000


def run(module: str, *ros_args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run a node module with ROS arguments until it exits (a refused start exits at once)."""
    return subprocess.run([sys.executable, '-m', module, '--ros-args', *ros_args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def one_line(proc: subprocess.CompletedProcess) -> str:
    """Assert exit 2 with exactly one line of output and no traceback; return the line."""
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    assert proc.returncode == 2, (proc.returncode, lines[-20:])
    assert 'Traceback' not in proc.stderr, proc.stderr[-2000:]
    assert len(lines) == 1, lines[:20]
    assert proc.stderr.strip() == lines[0]  # on stderr
    return lines[0]


@pytest.fixture(scope='module')
def bad_files(tmp_path_factory):
    """Return a params file that is not a parameter file, and a path that does not exist."""
    folder = tmp_path_factory.mktemp('params')
    unparsable = folder / 'unparsable.yaml'
    unparsable.write_text('a: [1, 2\n')
    return unparsable, folder / 'missing.yaml'


@pytest.mark.parametrize('node', sorted(NODES))
def test_argument_errors_are_one_line_and_exit_2(node, bad_files):
    """Check unparsable and missing params files and a malformed -p, on every node."""
    unparsable, missing = bad_files
    line = one_line(run(NODES[node], '--params-file', str(unparsable)))
    assert line.startswith(f'{node}: invalid arguments: ') and str(unparsable) in line
    assert "Couldn't parse params file" in line and ' at /' not in line  # no C source
    line = one_line(run(NODES[node], '--params-file', str(missing)))
    assert line == (f'{node}: invalid arguments: cannot read parameter file {missing}: '
                    'No such file or directory')
    line = one_line(run(NODES[node], '-p', 'method:='))
    assert line.startswith(f'{node}: invalid arguments: ') and "'-p method:='" in line


@pytest.mark.parametrize('node', sorted(NODES))
def test_an_undeclared_override_is_refused_with_the_nearest_names(node):
    """Check -p no_such_param:=1.0 names it; a near miss names the declared parameter."""
    line = one_line(run(NODES[node], '-p', 'no_such_param:=1.0'))
    assert line == (f"{node}: invalid parameter: undeclared parameter 'no_such_param' "
                    '(no declared name is close)')
    near = {'launch_sim': ('rate_hzz', 'rate_hz'), 'bag_player': ('bagg', 'bag'),
            'attitude_evaluator': ('report_dirr', 'report_dir'),
            'bag_recorder': ('ouptut', 'output'), 'imu_relay': ('node.depht', 'node.depth'),
            'attitude_estimator': ('weighted_rate_treshold', 'weighted_rate_threshold')}
    wrong, right = near[node]
    line = one_line(run(NODES[node], '-p', f'{wrong}:=1'))
    assert f"undeclared parameter '{wrong}' (nearest declared: '{right}'" in line


def _params_file(path: Path, values: dict) -> Path:
    path.write_text(yaml.safe_dump({'attitude_estimator': {'ros__parameters': values}}))
    return path


def test_a_misspelt_name_in_a_params_file_is_refused(tmp_path):
    """Check weighted_rate_treshold in a params file names the declared parameter."""
    typo = _params_file(tmp_path / 'typo.yaml', {'weighted_rate_treshold': 0.2})
    line = one_line(run(NODES['attitude_estimator'], '--params-file',
                        str(CONFIG / 'attitude_estimator.yaml'), '--params-file', str(typo)))
    assert line == ('attitude_estimator: invalid parameter: undeclared parameter '
                    "'weighted_rate_treshold' (nearest declared: 'weighted_rate_threshold', "
                    "'weighted_norm_threshold', 'init_rate_threshold')")


def test_a_megabyte_value_is_echoed_cut_and_a_megabyte_frame_id_is_refused(tmp_path):
    """Check a refused 1 MB value is shown by its start and length, and frame ids bounded."""
    huge = _params_file(tmp_path / 'huge.yaml', {'method': 'x' * MB})
    line = one_line(run(NODES['attitude_estimator'], '--params-file', str(huge)))
    assert len(line) < 300, len(line)
    assert "parameter 'method'" in line and f'({MB} characters)' in line
    frame = _params_file(tmp_path / 'frame.yaml', {'fixed_frame': 'f' * MB})
    line = one_line(run(NODES['attitude_estimator'], '--params-file', str(frame)))
    assert len(line) < 300, len(line)
    assert line.startswith('attitude_estimator: invalid parameter: parameter '
                           f"'fixed_frame': {MB} characters, more than the 256 allowed")


def _value(value: float) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


def test_setting_an_undeclared_parameter_at_run_time_names_it(tmp_path):
    """Check the parameter services of a running estimator name an undeclared parameter."""
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client_node = rclpy.create_node('param_client', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client_node)
    try:
        with ProcessGroup(tmp_path) as group:
            group.start('estimator', node_command('attitude_estimator') + [
                '--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml')])
            single = client_node.create_client(SetParameters,
                                               '/attitude_estimator/set_parameters')
            atomic = client_node.create_client(SetParametersAtomically,
                                               '/attitude_estimator/set_parameters_atomically')
            deadline = time.monotonic() + 120.0
            while not (single.service_is_ready() and atomic.service_is_ready()):
                assert group.procs['estimator'].poll() is None, group.log_tail('estimator')
                assert time.monotonic() < deadline, 'the estimator never offered its services'
                executor.spin_once(timeout_sec=0.1)

            def call(client, request):
                future = client.call_async(request)
                executor.spin_until_future_complete(future, timeout_sec=30.0)
                assert future.done(), 'no answer from the estimator'
                return future.result()

            typo = ParameterMsg(name='weighted_rate_treshold', value=_value(0.2))
            (result,) = call(single, SetParameters.Request(parameters=[typo])).results
            assert not result.successful
            assert result.reason == ("undeclared parameter 'weighted_rate_treshold' (nearest "
                                     "declared: 'weighted_rate_threshold', "
                                     "'weighted_norm_threshold', 'init_rate_threshold')")
            good = ParameterMsg(name='weighted_rate_threshold', value=_value(0.2))
            result = call(atomic, SetParametersAtomically.Request(parameters=[good, typo])).result
            assert not result.successful and "'weighted_rate_treshold'" in result.reason
            (result,) = call(single, SetParameters.Request(parameters=[good])).results
            assert result.successful, result.reason  # a declared one still changes
    finally:
        executor.shutdown()
        client_node.destroy_node()
        rclpy.try_shutdown(context=context)
