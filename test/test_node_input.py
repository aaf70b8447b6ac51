# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Implausible samples and dropped input, through a real ``attitude_estimator`` process.

* Samples beyond the sensor's full scale (a 1e100 rad/s and a 40 rad/s gyro, a 300 m/s^2
  accelerometer) are skipped and counted per reason, and no estimate moves; they were used and
  threw the estimate off.
* Samples missing from the stamps are counted under ``missing`` in ``/diagnostics`` and in the
  node's closing report; a gap at rest is bridged, so the five good samples after it are
  estimated (a re-initialisation needs 0.5 s of them: the node ended ``valid=False``).
* A 20,000-message burst under the default QoS (best effort, depth 100): every sample is either
  processed or counted missing, and the node ends valid.

Every wait is on the graph or on messages, with a time-out; nothing asserts on wall time.
"""

import math
from pathlib import Path
import time

from auv_attitude.apps.runner import node_command, ProcessGroup
from auv_attitude.ros import convert
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'attitude_estimator.yaml'
G = 9.80665
MS = 1_000_000
T0_NS = 1_000_000_000  # the first stamp: 1 s
START_TIMEOUT = 120.0  # the estimator process loads the compiled kernel: seconds


class Client:
    """The test's side of the graph: publishes imu/data_raw, hears imu/data and /diagnostics."""

    def __init__(self, reliable: bool):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('input_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        qos = QoSProfile(reliability=(ReliabilityPolicy.RELIABLE if reliable
                                      else ReliabilityPolicy.BEST_EFFORT),
                         history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST,
                         depth=1000 if reliable else 5)
        self.pub = self.node.create_publisher(Imu, 'imu/data_raw', qos)
        self.out: list = []
        self.sub = self.node.create_subscription(Imu, 'imu/data', self.out.append, QoSProfile(
            reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL, depth=1000))
        self.diag: list = []
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self.diag.append, 100)
        self.msg = Imu()
        self.rng = np.random.default_rng(14)

    def close(self) -> None:
        """Destroy the node and shut the private context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def spin_until(self, cond, group: ProcessGroup, timeout: float, what: str) -> None:
        """Spin until ``cond()``; fail naming ``what`` if the estimator dies or time runs out."""
        deadline = time.monotonic() + timeout
        while not cond():
            assert group.procs['estimator'].poll() is None, group.log_tail('estimator')
            assert time.monotonic() < deadline, (
                f'{what() if callable(what) else what}; {group.log_tail("estimator")}')
            self.executor.spin_once(timeout_sec=0.01)

    def send(self, k: int, f=None, w=None) -> None:
        """Publish sample ``k`` (stamp 1 s + 10 ms * k): level and at rest unless given."""
        f = np.array([0.0, 0.0, G]) + self.rng.normal(0.0, 0.01, 3) if f is None else f
        w = self.rng.normal(0.0, 0.002, 3) if w is None else w
        convert.fill_imu(self.msg, t_ns=T0_NS + 10 * MS * k, frame_id='imu_link',
                         f_flu=np.asarray(f, dtype=float), omega_flu=np.asarray(w, dtype=float),
                         accel_var=np.full(3, 1e-4), gyro_var=np.full(3, 4e-6))
        self.pub.publish(self.msg)

    def stamps(self) -> list:
        """Return the sample indices of the estimates received so far."""
        return [(convert.stamp_to_ns(m.header.stamp) - T0_NS) // (10 * MS) for m in self.out]

    def final_diagnostics(self, group: ProcessGroup, accepted: int) -> dict:
        """Return the first /diagnostics values that count ``accepted`` samples."""
        def counted():
            return any(self._values(d).get('accepted') == str(accepted) for d in self.diag)
        self.spin_until(counted, group, 30.0, f'no diagnostics with accepted={accepted}')
        return next(v for v in map(self._values, self.diag) if v.get('accepted') == str(accepted))

    @staticmethod
    def _values(arr: DiagnosticArray) -> dict:
        status = [s for s in arr.status if 'attitude estimator' in s.name]
        return {kv.key: kv.value for kv in status[0].values} if status else {}


def _start(group: ProcessGroup, client: Client, *ros_args: str) -> None:
    group.start('estimator', node_command('attitude_estimator') + [
        '--ros-args', '--params-file', str(CONFIG), '-p', 'node.diagnostics_period:=0.2',
        *ros_args])
    client.spin_until(lambda: (client.pub.get_subscription_count() >= 1
                               and client.sub.get_publisher_count() >= 1),
                      group, START_TIMEOUT, 'the estimator never matched')


def _tilt_deg(msg: Imu) -> float:
    """Return the angle between the estimate's z axis and the vertical, deg."""
    o = msg.orientation
    zz = 1.0 - 2.0 * (o.x * o.x + o.y * o.y)
    return math.degrees(math.acos(max(-1.0, min(1.0, zz))))


def test_impossible_samples_are_skipped_and_missing_ones_counted(tmp_path):
    """Check the range skips, the missing count, the bridged gap and the closing report."""
    client = Client(reliable=True)
    try:
        with ProcessGroup(tmp_path) as group:
            _start(group, client, '-p', 'node.reliability:=reliable',
                   '-p', 'node.depth:=10000')
            bad = {100: (None, [1e100, 0.0, 0.0]), 150: (None, [0.0, 40.0, 0.0]),
                   200: ([0.0, 0.0, 300.0], None)}
            sent = []
            for k in range(300):
                client.send(k, *bad.get(k, (None, None)))
                sent.append(k)
            for k in range(300, 500):  # every tenth sample lost: 20 missing
                if k % 10 != 5:
                    client.send(k)
                    sent.append(k)
            for k in range(650, 655):  # a 1.5 s hole (150 missing), then five good samples
                client.send(k)
                sent.append(k)
            good = [k for k in sent if k not in bad]
            client.spin_until(lambda: len(client.out) >= len(good), group, 60.0,
                              'estimates missing')
            assert client.stamps() == good  # the three impossible samples were skipped
            values = client.final_diagnostics(group, len(good))
            assert values['gyro_over_range'] == '2' and values['accel_over_range'] == '1'
            assert values['nonfinite'] == '0'
            assert values['missing'] == str(20 + 150) and values['expected_rate'] == '100.0'
            assert values['gap'] == '1' and values['bridged'] == '1' and values['resets'] == '0'
            assert values['valid'] == 'True'
            # No estimate moved: level within noise all along, and the last five are valid.
            assert max(_tilt_deg(m) for m in client.out) < 0.5
            assert all(m.orientation_covariance[0] > 0.0 for m in client.out[-5:])
            group.stop('estimator')
            log = (tmp_path / 'estimator.log').read_text()
    finally:
        client.close()
    closing = [line for line in log.splitlines() if 'estimates (weighted)' in line]
    assert len(closing) == 1, log[-3000:]
    assert f'{len(good)} estimates' in closing[0] and 'last valid=True' in closing[0]
    assert "'missing': 170" in closing[0] and "'gyro_over_range': 2" in closing[0]


def test_a_burst_under_the_default_qos_is_accounted_for_and_ends_valid(tmp_path):
    """Check processed + missing = sent for 20,000 messages sent as fast as possible."""
    client = Client(reliable=False)
    try:
        with ProcessGroup(tmp_path) as group:
            _start(group, client)  # best effort, depth 100: the defaults
            k = 0

            def paced_until_estimated(limit: int) -> None:
                """Send samples one by one until the node's estimate of the last one is here."""
                nonlocal k
                for _ in range(limit):
                    client.send(k)
                    k += 1
                    # Up to 1 s for its estimate: a node on a loaded machine may lag behind
                    # a burst by more than one pacing interval, and would then never be seen
                    # to catch up if each sample had only 50 ms.
                    end = time.monotonic() + 1.0
                    while time.monotonic() < end:
                        client.executor.spin_once(timeout_sec=0.005)
                        if client.out and client.stamps()[-1] == k - 1:
                            return
                raise AssertionError(f'no estimate of sample {k - 1}')

            paced_until_estimated(200)  # the head: the first sample the node got is known
            paced_until_estimated(200)
            first = client.stamps()[0]
            for _ in range(20_000):  # the burst, as fast as Python publishes
                client.send(k)
                k += 1
            for _ in range(20):  # the tail, paced
                paced_until_estimated(200)
            last = k - 1
            client.spin_until(lambda: any(
                int(client._values(d).get('accepted', 0)) + int(client._values(d).get(
                    'missing', 0)) >= last - first + 1 for d in client.diag), group, 30.0,
                lambda: (f'the counters do not account for samples {first}..{last}: '
                         f'{client._values(client.diag[-1]) if client.diag else "no diagnostics"}'
                         f', first estimates {client.stamps()[:3]}'))
            values = client._values(client.diag[-1])
    finally:
        client.close()
    accepted, missing = int(values['accepted']), int(values['missing'])
    print(f'burst: samples {first}..{last}, accepted {accepted}, missing {missing}, '
          f"gap {values['gap']}, bridged {values['bridged']}, resets {values['resets']}, "
          f"valid {values['valid']}")
    assert accepted + missing == last - first + 1
    assert values['expected_rate'] == '100.0'
    assert values['duplicate'] == values['backwards'] == values['restart'] == '0'
    assert values['resets'] == '0' and values['bridged'] == values['gap']
    assert values['valid'] == 'True'
