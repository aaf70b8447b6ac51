# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Prove the installed layout the way ``ros2 run auv_attitude <exe>`` finds it.

A real ``colcon build`` of this checkout into a temporary workspace, then, in a fresh shell
that only sources the workspace's ``setup.bash``: the ament index knows the package, the
executables are in ``lib/auv_attitude/`` (what ros2run looks up), the config and package.xml
are in ``share/``, and the installed ``launch_sim`` runs a short launch to its end.
"""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import textwrap

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    colcon = shutil.which('colcon') or str(Path(sys.executable).with_name('colcon'))
    ws = tmp_path_factory.mktemp('ws')
    result = subprocess.run(
        [colcon, '--log-base', str(ws / 'log'), 'build', '--base-paths', str(ROOT),
         '--build-base', str(ws / 'build'), '--install-base', str(ws / 'install')],
        cwd=ws, capture_output=True, text=True, timeout=1200)
    assert result.returncode == 0, result.stdout + result.stderr
    return ws / 'install'


def _bash(install: Path, script: str, timeout: float = 120.0):
    env = {k: v for k, v in os.environ.items()
           if k not in ('AMENT_PREFIX_PATH', 'PYTHONPATH', 'COLCON_PREFIX_PATH')}
    # The interpreter that has rclpy (the venv, or a sourced Jazzy) stays on PATH.
    env['PATH'] = str(Path(sys.executable).parent) + os.pathsep + env.get('PATH', '')
    full = f'set -e\nsource {install}/setup.bash\n' + textwrap.dedent(script)
    return subprocess.run(['bash', '-c', full], env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_colcon_identifies_an_ament_python_package():
    colcon = shutil.which('colcon') or str(Path(sys.executable).with_name('colcon'))
    out = subprocess.run([colcon, 'list', '--base-paths', str(ROOT)], capture_output=True,
                         text=True, timeout=60).stdout
    assert 'auv_attitude' in out and '(ros.ament_python)' in out, out


def test_ament_index_and_lib_layout(workspace):
    result = _bash(workspace, """
        python3 - <<'PY'
        from ament_index_python.packages import get_package_prefix, get_package_share_directory
        import os
        prefix = get_package_prefix('auv_attitude')
        for exe in ('launch_sim', 'attitude_estimator', 'attitude_evaluator', 'bag_recorder',
                    'bag_player', 'auv-attitude'):
            path = os.path.join(prefix, 'lib', 'auv_attitude', exe)
            assert os.path.isfile(path) and os.access(path, os.X_OK), path
        # The benchmark's relay is a tool of the checkout, not an installed node.
        assert not os.path.exists(os.path.join(prefix, 'lib', 'auv_attitude', 'imu_relay'))
        share = get_package_share_directory('auv_attitude')
        for f in ('package.xml', 'config/launch_sim.yaml', 'launch/attitude_estimator.launch.py',
                  'launch/attitude_estimator.launch.xml', 'launch/sim_graph.launch.py',
                  'launch/sim_graph.launch.xml'):
            assert os.path.isfile(os.path.join(share, f)), f
        print('PREFIX', prefix)
        PY
        """)
    assert result.returncode == 0, result.stdout + result.stderr
    assert f'PREFIX {workspace}/auv_attitude' in result.stdout


def test_installed_launch_sim_runs_to_the_end(workspace):
    result = _bash(workspace, """
        prefix=$(python3 -c "from ament_index_python.packages import get_package_prefix as g
print(g('auv_attitude'))")
        share=$prefix/share/auv_attitude
        "$prefix/lib/auv_attitude/launch_sim" --ros-args \\
            --params-file "$share/config/launch_sim.yaml" \\
            -p real_time_factor:=0.0 -p scenario.duration:=0.5 -p wait_for_subscribers:=0 \\
            -p "wait_for:=['ground_truth/pose=0']"
        """)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'launch_sim finished: 51 samples' in result.stdout + result.stderr


COUNTER = """
import sys, time
import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
rclpy.init()
node = rclpy.create_node('estimate_counter')
got, done = [], []
reliable = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL,
                      depth=1000)
latched = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, depth=1,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
node.create_subscription(Imu, 'imu/data', got.append, reliable)
node.create_subscription(Header, 'launch_sim/finished', done.append, latched)
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline and not done:
    rclpy.spin_once(node, timeout_sec=0.1)
end = time.monotonic() + 3.0
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
print('ESTIMATES', len(got), 'FINISHED', done[0].frame_id if done else None, flush=True)
"""


def test_the_installed_estimator_loses_nothing_on_a_cold_cache(workspace, tmp_path):
    """
    The installed estimator on an empty numba cache, fed a simulated launch at real time.

    ``NUMBA_CACHE_DIR`` points at an empty folder and ``AUV_ATTITUDE_AOT=0`` sets the
    ahead-of-time module aside, so the node compiles its code at start (as on a robot whose
    build could not compile it): it does so before it subscribes, so launch_sim
    (waiting for its one subscriber, then publishing at real time into the default best-effort
    input) is estimated sample for sample.  A node that compiled on its first message lost the
    stream behind that message (6 estimates of 2001).
    """
    (tmp_path / 'counter.py').write_text(COUNTER)
    cache = tmp_path / 'numba-cache'
    cache.mkdir()
    result = _bash(workspace, f"""
        export NUMBA_CACHE_DIR={cache} AUV_ATTITUDE_AOT=0 ROS_DOMAIN_ID=${{ROS_DOMAIN_ID:-0}}
        prefix=$(python3 -c "from ament_index_python.packages import get_package_prefix as g
print(g('auv_attitude'))")
        share=$prefix/share/auv_attitude
        "$prefix/lib/auv_attitude/attitude_estimator" --ros-args \\
            --params-file "$share/config/attitude_estimator.yaml" -p method:=improved \\
            -p init_mode:=launcher -p "node.wait_for:=['imu/data=1']" \\
            > {tmp_path}/estimator.log 2>&1 &
        est=$!
        python3 {tmp_path}/counter.py 900 > {tmp_path}/counter.log 2>&1 &
        counter=$!
        "$prefix/lib/auv_attitude/launch_sim" --ros-args \\
            --params-file "$share/config/launch_sim.yaml" -p scenario.duration:=3.0 \\
            -p real_time_factor:=1.0 -p wait_for_subscribers:=1 -p wait_timeout:=600.0 \\
            -p "wait_for:=['ground_truth/pose=0']" > {tmp_path}/sim.log 2>&1
        wait $counter
        kill -INT $est; wait $est || true
        cat {tmp_path}/counter.log
        """, timeout=1200.0)
    logs = ''.join((tmp_path / f).read_text() for f in ('estimator.log', 'sim.log')
                   if (tmp_path / f).exists())
    assert result.returncode == 0, result.stdout + result.stderr + logs
    assert 'ESTIMATES 301 FINISHED samples=301' in result.stdout, result.stdout + logs
    assert any(p.suffix == '.nbi' for p in cache.rglob('*')), 'the node did not compile'
    assert 'estimator ready in' in logs and '(numba)' in logs


def test_the_install_puts_the_ahead_of_time_estimator_in_place(workspace):
    """The installed tree has the module of its sources, and the installed node uses it."""
    result = _bash(workspace, """
        python3 - <<'PY'
        import sys
        from auv_attitude.core.estimation import aot, stream
        print('AOT', aot.load() is not None, stream.compiled_path_is_numba(),
              'numba' in sys.modules)
        PY
        """)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'AOT True False False' in result.stdout, result.stdout + result.stderr
