# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Issue 22 on real processes: ``~/reset``, the lifecycle node, the README's start order.

* ``~/reset`` (std_srvs/srv/Trigger) on a running ``attitude_estimator``: the filter starts
  over as at start (``accel_window``: no estimate until the next stable window, then the tilt
  again), the request is counted in ``/diagnostics`` and logged.
* ``attitude_estimator_lifecycle`` driven through configure, activate, deactivate, cleanup and
  shutdown from a test client: unconfigured and inactive it neither subscribes nor publishes;
  active it estimates every sample; shutdown ends the process with 0.
* The README's ``ros2 run`` commands, in the README's order (the consumers first, launch_sim
  last): launch_sim waits for them, so the recorder's bag is complete and every sample is
  estimated and matched.

Every wait is on the graph or on messages, with a time-out; nothing asserts on wall time.
"""

import json
import math
from pathlib import Path
import re
import shlex
import time

from auv_attitude import bags
from auv_attitude.apps.runner import node_command, ProcessGroup
from auv_attitude.ros import convert, graph
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
G = 9.80665
START_TIMEOUT = 120.0  # a node process loads the compiled kernel: seconds
RELIABLE = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL,
                      depth=1000)
ROLL = math.radians(20.0)
F_ROLLED = np.array([0.0, G * math.sin(ROLL), G * math.cos(ROLL)])  # FLU, at rest


class Client:
    """The test's side: imu/data_raw out, imu/data and /diagnostics in, services called."""

    def __init__(self):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('robot_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.pub = self.node.create_publisher(Imu, graph.ESTIMATOR_INPUT.name, RELIABLE)
        self.out: list = []
        self.sub = self.node.create_subscription(Imu, graph.ESTIMATE_IMU.name, self.out.append,
                                                 RELIABLE)
        self.diag: list = []
        self.node.create_subscription(DiagnosticArray, graph.DIAGNOSTICS.name,
                                      self.diag.append, 100)
        self.k = 0
        self.msg = Imu()

    def close(self) -> None:
        """Destroy the node and shut the private context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def spin_until(self, cond, group: ProcessGroup, name: str, what: str,
                   timeout: float = 30.0) -> None:
        """Spin until ``cond()``; fail naming ``what`` if the process dies or time runs out."""
        deadline = time.monotonic() + timeout
        while not cond():
            assert group.procs[name].poll() is None, group.log_tail(name)
            assert time.monotonic() < deadline, f'{what}; log: {group.log_tail(name)}'
            self.executor.spin_once(timeout_sec=0.01)

    def spin_for(self, seconds: float) -> None:
        """Spin for a while (to see that nothing comes)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def send(self, n: int) -> None:
        """Publish the next ``n`` samples of a robot at rest rolled 20 deg, 100 Hz stamps."""
        for _ in range(n):
            convert.fill_imu(self.msg, t_ns=1_000_000_000 + 10_000_000 * self.k,
                             frame_id='imu_link', f_flu=F_ROLLED, omega_flu=np.zeros(3),
                             accel_var=np.full(3, 1e-4), gyro_var=np.full(3, 4e-6))
            self.pub.publish(self.msg)
            self.k += 1

    def call(self, client, request, group: ProcessGroup, name: str):
        """Call a service of the process and return the response."""
        self.spin_until(client.service_is_ready, group, name,
                        f'no service {client.srv_name}', START_TIMEOUT)
        future = client.call_async(request)
        self.spin_until(future.done, group, name, f'no answer from {client.srv_name}')
        return future.result()

    def values(self, fqn: str) -> dict:
        """Return the values of the last 'attitude estimator' status of node ``fqn``."""
        for arr in reversed(self.diag):
            for status in arr.status:
                if status.name == f'{fqn}: attitude estimator':
                    return {kv.key: kv.value for kv in status.values}
        return {}


def _roll_deg(msg: Imu) -> float:
    o = msg.orientation
    return math.degrees(math.atan2(2.0 * (o.w * o.x + o.y * o.z),
                                   1.0 - 2.0 * (o.x * o.x + o.y * o.y)))


def _valid(msg: Imu) -> bool:
    return msg.orientation_covariance[0] != -1.0


@pytest.fixture
def client():
    """Yield a test client on a private context."""
    c = Client()
    try:
        yield c
    finally:
        c.close()


def test_reset_starts_the_filter_over_counted_and_logged(client, tmp_path):
    """~/reset: valid before, no estimate after it until a stable window, the tilt again."""
    with ProcessGroup(tmp_path) as group:
        group.start('estimator', node_command('attitude_estimator') + [
            '--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml'),
            '-p', 'node.reliability:=reliable', '-p', 'node.depth:=1000',
            '-p', 'node.diagnostics_period:=0.2', '-p', 'node.max_stamp_delay:=0.0'])
        client.spin_until(lambda: client.pub.get_subscription_count() >= 1, group, 'estimator',
                          'the estimator never subscribed', START_TIMEOUT)
        client.spin_until(lambda: client.sub.get_publisher_count() >= 1, group, 'estimator',
                          'imu/data never matched')
        client.send(100)  # 1 s at rest: accel_window initialises after 0.5 s
        client.spin_until(lambda: len(client.out) == 100, group, 'estimator', 'not estimated')
        assert _valid(client.out[-1]) and _roll_deg(client.out[-1]) == pytest.approx(20.0,
                                                                                     abs=0.1)
        reset = client.node.create_client(Trigger, '/attitude_estimator/reset')
        response = client.call(reset, Trigger.Request(), group, 'estimator')
        assert response.success, response.message
        assert 'next stable accelerometer window' in response.message
        client.send(100)
        client.spin_until(lambda: len(client.out) == 200, group, 'estimator', 'not estimated')
        after = client.out[100:]
        assert not _valid(after[0])  # started over: nothing known until a stable window
        first = next(k for k, m in enumerate(after) if _valid(m))
        assert 40 <= first <= 60, first  # init_window 0.5 s
        assert _roll_deg(after[-1]) == pytest.approx(20.0, abs=0.1)
        client.diag.clear()
        client.spin_until(lambda: client.values('/attitude_estimator').get('accepted') == '200',
                          group, 'estimator', 'no diagnostics after the samples')
        values = client.values('/attitude_estimator')
        assert values['reset_requests'] == '1' and values['resets'] == '0', values
        group.stop('estimator')
        log = (tmp_path / 'estimator.log').read_text()
        assert 'estimator re-initialised: it starts again from the next stable' in log
        assert "'reset_requests': 1" in log  # the closing report


def _change(client, group, transition: int) -> bool:
    change = client.node.create_client(ChangeState, '/attitude_estimator/change_state')
    return client.call(change, ChangeState.Request(transition=Transition(id=transition)),
                       group, 'estimator').success


def _state(client, group) -> int:
    get = client.node.create_client(GetState, '/attitude_estimator/get_state')
    return client.call(get, GetState.Request(), group, 'estimator').current_state.id


def test_the_lifecycle_node_subscribes_and_publishes_only_when_active(client, tmp_path):
    """Unconfigured, inactive: no subscription, no output, no diagnostics; active: all."""
    fqn = '/attitude_estimator'
    with ProcessGroup(tmp_path) as group:
        group.start('estimator', node_command('attitude_estimator_lifecycle') + [
            '--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml'),
            '-p', 'node.reliability:=reliable', '-p', 'node.depth:=1000',
            '-p', 'node.diagnostics_period:=0.2', '-p', 'node.max_stamp_delay:=0.0'])
        assert _state(client, group) == State.PRIMARY_STATE_UNCONFIGURED
        client.spin_for(1.0)
        assert client.pub.get_subscription_count() == 0
        assert client.sub.get_publisher_count() == 0 and not client.diag

        assert _change(client, group, Transition.TRANSITION_CONFIGURE)
        assert _state(client, group) == State.PRIMARY_STATE_INACTIVE
        client.spin_until(lambda: client.sub.get_publisher_count() == 1, group, 'estimator',
                          'configure created no imu/data publisher')
        client.send(50)
        client.spin_for(1.0)
        assert client.pub.get_subscription_count() == 0 and not client.out
        assert not client.values(fqn)  # inactive: not even diagnostics

        assert _change(client, group, Transition.TRANSITION_ACTIVATE)
        client.spin_until(lambda: client.pub.get_subscription_count() == 1, group, 'estimator',
                          'activate did not subscribe')
        client.send(100)
        client.spin_until(lambda: len(client.out) == 100, group, 'estimator',
                          'the active node did not estimate every sample')
        assert _roll_deg(client.out[-1]) == pytest.approx(20.0, abs=0.1)
        client.spin_until(lambda: client.values(fqn).get('accepted') == '100', group,
                          'estimator', 'no diagnostics while active')

        assert _change(client, group, Transition.TRANSITION_DEACTIVATE)
        client.spin_until(lambda: client.pub.get_subscription_count() == 0, group, 'estimator',
                          'deactivate did not unsubscribe')
        client.diag.clear()
        client.send(50)
        client.spin_for(1.0)
        assert len(client.out) == 100 and not client.values(fqn)

        assert _change(client, group, Transition.TRANSITION_CLEANUP)
        assert _state(client, group) == State.PRIMARY_STATE_UNCONFIGURED
        client.spin_until(lambda: client.sub.get_publisher_count() == 0, group, 'estimator',
                          'cleanup left the imu/data publisher')
        assert _change(client, group, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert group.wait('estimator', timeout=30.0) == 0, group.log_tail('estimator')
    log = (tmp_path / 'estimator.log').read_text()
    assert 'attitude_estimator: 100 estimates (weighted)' in log  # the report at cleanup


# --- the README's start order -----------------------------------------------------------------

def readme_commands() -> list[list[str]]:
    """Return the README's ``ros2 run auv_attitude ...`` commands, in order, split."""
    text = (ROOT / 'README.md').read_text()
    section = text[text.index('## Running the nodes on a robot stack'):]
    block = re.search(r'```\n(ros2 run .*?)```', section, re.S).group(1)
    return [shlex.split(line) for line in block.splitlines() if line.strip()]


def test_the_readme_starts_the_consumers_first_and_launch_sim_last():
    """The README's order: launch_sim last, and its shipped file waits for the others."""
    exes = [cmd[3] for cmd in readme_commands()]
    assert exes[-1] == 'launch_sim' and set(exes[:-1]) == {
        'bag_recorder', 'attitude_evaluator', 'attitude_estimator'}
    sim = [cmd for cmd in readme_commands() if cmd[3] == 'launch_sim'][0]
    assert 'wait_for_subscribers' not in ' '.join(sim)  # the shipped file's wait does it


def test_following_the_readme_loses_nothing(tmp_path):
    """The README's commands as written, in its order: a complete bag, every sample matched."""
    share = 'install/auv_attitude/share/auv_attitude/config/'
    bag, report = tmp_path / 'launch_bag', tmp_path / 'report'
    with ProcessGroup(tmp_path / 'logs') as group:
        for cmd in readme_commands():
            exe = cmd[3]
            args = [a.replace(share, f'{CONFIG}/').replace('/tmp/launch_bag', str(bag))
                    .replace('/tmp/report', str(report)) for a in cmd[4:]]
            if exe == 'launch_sim':  # a short launch at real time, as the README runs it
                args += ['-p', 'scenario.duration:=3.0']
            group.start(exe, node_command(exe) + args)
        assert group.wait('launch_sim', timeout=START_TIMEOUT + 60.0) == 0, \
            group.log_tail('launch_sim', 40)
        deadline = time.monotonic() + 60.0
        while not (report / 'report.json').is_file():
            assert time.monotonic() < deadline, group.log_tail('attitude_evaluator', 40)
            assert not group.failed(), group.failed()
            time.sleep(0.2)
        time.sleep(1.5)  # the recorder's last discovery and flush
        group.stop('bag_recorder')
        assert group.procs['bag_recorder'].returncode == 0, group.log_tail('bag_recorder', 40)
    sim_log = (tmp_path / 'logs' / 'launch_sim.log').read_text()
    assert 'matched subscribers' not in sim_log  # it did not start on a time-out
    info = bags.bag_info(bag)
    assert info.complete, info.custom
    assert info.topics[graph.IMU_RAW.absolute()].count == 301
    assert info.topics[graph.ESTIMATE_IMU.absolute()].count == 301  # every sample estimated
    (evaluation,) = json.loads((report / 'report.json').read_text())['evaluations']
    assert evaluation['counts']['matched'] == 301, evaluation['counts']
    assert evaluation['counts']['unmatched'] == 0
