# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The estimator's magnetometer input on real processes: ``imu/mag`` with ``use_mag``.

* ``use_mag:=true``: the node subscribes ``imu/mag``; a NaN, a zero and a saturated message are
  rejected and counted under their reasons in ``/diagnostics`` (``mag_<reason>``), the good
  ones are paired with the IMU samples, nothing published is NaN, and the closing line carries
  the magnetometer's counters; in both input modes.
* ``use_mag`` false (the shipped file): nothing is subscribed on ``imu/mag``.
* A singular ``mag_soft_iron`` stops the node at start with one line.
* The managed node subscribes ``imu/mag`` only when active.

Every wait is on the graph or on messages, with a time-out.
"""

import math

from auv_attitude.apps.runner import node_command, ProcessGroup
from auv_attitude.ros import convert, graph
from lifecycle_msgs.msg import Transition
import numpy as np
import pytest
from sensor_msgs.msg import MagneticField
from test_robot_conventions import estimator_process, one_line
from test_robot_processes import _change, Client, CONFIG, RELIABLE, START_TIMEOUT

pytestmark = pytest.mark.ros
EARTH_FLU = np.array([2.0e-5, -0.3e-5, -4.3e-5])  # T, about 48 uT, dipping down (FLU)
FQN = '/attitude_estimator'
NODE_ARGS = ['--ros-args', '--params-file', str(CONFIG / 'attitude_estimator.yaml'),
             '-p', 'node.reliability:=reliable', '-p', 'node.depth:=1000',
             '-p', 'node.diagnostics_period:=0.2', '-p', 'node.max_stamp_delay:=0.0']


class MagClient(Client):
    """The test client with an ``imu/mag`` publisher."""

    def __init__(self):
        super().__init__()
        self.mag_pub = self.node.create_publisher(MagneticField, graph.IMU_MAG.name, RELIABLE)
        self.mag = MagneticField()

    def send_mag(self, k: int, field) -> None:
        """Publish a magnetometer message at the stamp of IMU sample ``k`` (see send)."""
        convert.fill_mag(self.mag, t_ns=1_000_000_000 + 10_000_000 * k, frame_id='imu_link',
                         m_flu=np.asarray(field, dtype=float))
        self.mag_pub.publish(self.mag)


@pytest.fixture
def client():
    """Yield a test client on a private context."""
    c = MagClient()
    try:
        yield c
    finally:
        c.close()


@pytest.mark.parametrize('mode', ['low_latency', 'low_cpu'])
def test_with_use_mag_bad_magnetometer_messages_are_counted_by_reason(client, tmp_path, mode):
    """A NaN, a zero and a saturated field: rejected, each counted; the others paired."""
    bad = {10: [math.nan, 0.0, 4e-5], 20: [0.0, 0.0, 0.0], 30: [5e-3, 0.0, 4e-5]}
    with ProcessGroup(tmp_path) as group:
        group.start('estimator', node_command('attitude_estimator') + NODE_ARGS + [
            '-p', 'use_mag:=true', '-p', f'node.input_mode:={mode}'])
        client.spin_until(lambda: client.mag_pub.get_subscription_count() >= 1
                          and client.pub.get_subscription_count() >= 1, group, 'estimator',
                          'the estimator never subscribed imu/mag and imu/data_raw',
                          START_TIMEOUT)
        client.spin_until(lambda: client.sub.get_publisher_count() >= 1, group, 'estimator',
                          'imu/data never matched')
        for k in range(100):  # a magnetometer at 50 Hz beside the 100 Hz IMU, 45 messages
            if k % 2 == 0 and k < 90:
                client.send_mag(k, bad.get(k, EARTH_FLU))
            client.send(1)
            client.spin_for(0.01)  # about real time: the topics' delivery lags stay below 50 ms
        client.spin_until(lambda: len(client.out) == 100, group, 'estimator', 'not estimated')
        # The topics are not ordered between them: the last magnetometer message may be counted
        # after the last IMU sample.
        client.spin_until(lambda: (client.values(FQN).get('accepted'),
                                   client.values(FQN).get('mag_accepted')) == ('100', '42'),
                          group, 'estimator', 'no diagnostics after the samples')
        values = client.values(FQN)
        assert (values['mag_nonfinite'], values['mag_zero_norm'], values['mag_saturated']) == (
            '1', '1', '1'), values
        paired = int(values['mag_paired'])
        # Every one paired, stale or superseded, but one that came after the last IMU sample.
        assert paired + int(values['mag_stale']) + int(values['mag_superseded']) >= 41, values
        assert paired >= 40, values  # a loaded machine may deliver one or two late: stale
        status = next(s for arr in reversed(client.diag) for s in arr.status
                      if s.name == f'{FQN}: attitude estimator')
        assert 'magnetometer samples rejected' in status.message
        assert values['mag_state'] in ('0', '1', '2') and float(values['heading_sigma_deg']) > 0
        for m in client.out:
            q = [m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w]
            assert all(map(math.isfinite, q + list(m.orientation_covariance)))
        group.stop('estimator')
    log = (tmp_path / 'estimator.log').read_text()
    assert 'magnetometer on imu/mag' in log  # the start line
    assert "magnetometer {'accepted': 42, 'nonfinite': 1, 'saturated': 1, 'zero_norm': 1" in log


def test_without_use_mag_nothing_is_subscribed_on_imu_mag(client, tmp_path):
    with ProcessGroup(tmp_path) as group:
        group.start('estimator', node_command('attitude_estimator') + NODE_ARGS)
        client.spin_until(lambda: client.pub.get_subscription_count() >= 1, group, 'estimator',
                          'the estimator never subscribed imu/data_raw', START_TIMEOUT)
        client.spin_for(0.5)
        assert client.mag_pub.get_subscription_count() == 0
        client.send(10)
        client.spin_until(lambda: len(client.out) == 10, group, 'estimator', 'not estimated')
        client.spin_until(lambda: client.values(FQN).get('accepted') == '10', group,
                          'estimator', 'no diagnostics after the samples')
        assert not any(k.startswith('mag_') for k in client.values(FQN))
    assert 'no magnetometer (imu/mag not subscribed, use_mag false)' in (
        tmp_path / 'estimator.log').read_text()


@pytest.mark.parametrize('matrix, said', [
    ('[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]', 'is singular'),
    ('[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, .nan]', 'expected a finite number, got nan'),
])
def test_a_soft_iron_matrix_that_cannot_correct_the_field_stops_the_node_in_one_line(matrix,
                                                                                     said):
    line = one_line(estimator_process('--params-file', str(CONFIG / 'attitude_estimator.yaml'),
                                      '-p', 'use_mag:=true', '-p', f'mag_soft_iron:={matrix}'))
    assert line.startswith('attitude_estimator: invalid parameter: ') and said in line, line
    assert "'mag_soft_iron'" in line


def test_the_managed_node_subscribes_imu_mag_only_when_active(client, tmp_path):
    with ProcessGroup(tmp_path) as group:
        group.start('estimator', node_command('attitude_estimator_lifecycle') + NODE_ARGS + [
            '-p', 'use_mag:=true'])
        assert _change(client, group, Transition.TRANSITION_CONFIGURE)
        client.spin_for(0.5)
        assert client.mag_pub.get_subscription_count() == 0
        assert _change(client, group, Transition.TRANSITION_ACTIVATE)
        client.spin_until(lambda: client.mag_pub.get_subscription_count() == 1, group,
                          'estimator', 'activate did not subscribe imu/mag')
        assert _change(client, group, Transition.TRANSITION_DEACTIVATE)
        client.spin_until(lambda: client.mag_pub.get_subscription_count() == 0, group,
                          'estimator', 'deactivate did not unsubscribe imu/mag')
