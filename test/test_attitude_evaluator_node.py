# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of the ``attitude_evaluator`` node, in process on a private context and as a process.

A probe publishes a truth stream and an Imu estimate stream with a known roll offset through
real topics (each test in its own namespace), then the simulator's end marker; the report's
RMS must equal the offset and its counts must say what was lost, unmatched or late.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time
import uuid

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError
from auv_attitude.nodes.attitude_evaluator import AttitudeEvaluator, stream_name
from auv_attitude.report import evaluation_report as report
from auv_attitude.ros import convert, graph
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Vector3Stamped
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from std_msgs.msg import Header
from std_srvs.srv import Trigger

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config' / 'attitude_evaluator.yaml'
DT = 10_000_000  # ns, 100 Hz
OFFSET = 2.0  # deg of roll
HEADING = 1.5  # deg of yaw: with the roll offset, a heading error then a tilt of OFFSET
RELIABLE = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL,
                      depth=1000)
LATCHED = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST,
                     depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def attitudes(n):
    """Return stamps (ns) and the true and estimated ROS quaternions of an n-sample run."""
    t_ns = np.arange(n, dtype=np.int64) * DT
    t = t_ns / 1e9
    euler = np.stack([15.0 * np.sin(t), np.zeros(n), 40.0 + 8.0 * t], axis=-1)  # paper, deg
    est = euler + [OFFSET, 0.0, HEADING]
    to_ros = frames.q_ned_frd_to_enu_flu
    return (t_ns, to_ros(frames.euler_to_quat(np.radians(euler))),
            to_ros(frames.euler_to_quat(np.radians(est))))


class Graph:
    """The evaluator and a probe node on one executor of a private context."""

    def __init__(self, overrides, *, topic='weighted/imu/data', pose=False):
        self.ns = f'/evaltest_{uuid.uuid4().hex[:8]}'
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.node = self.probe = None
        self.rx = {'rms': [], 'diag': []}
        try:
            self.node = AttitudeEvaluator(
                context=self.context, namespace=self.ns,
                cli_args=['--ros-args', '--params-file', str(CONFIG)],
                parameter_overrides=[Parameter(k, value=v) for k, v in
                                     {'estimate_topics': [topic], 'rms_period': 0.1,
                                      'estimate_type': 'pose' if pose else 'imu',
                                      **overrides}.items()])
            self.probe = rclpy.create_node('probe', namespace=self.ns, context=self.context)
            self.pose = pose
            self.pub_est = self.probe.create_publisher(PoseStamped if pose else Imu, topic,
                                                       RELIABLE)
            self.pub_truth = self.probe.create_publisher(PoseStamped, 'ground_truth/pose',
                                                         RELIABLE)
            self.pub_end = self.probe.create_publisher(Header, 'launch_sim/finished', LATCHED)
            name = self.node.streams[0].name
            self.probe.create_subscription(Vector3Stamped, f'evaluation/{name}/rms',
                                           self.rx['rms'].append, 10)
            self.probe.create_subscription(DiagnosticArray, '/diagnostics',
                                           self._on_diag, 10)
            self.executor.add_node(self.node)
            self.executor.add_node(self.probe)
            self.spin_until(lambda: self.pub_est.get_subscription_count() >= 1
                            and self.pub_truth.get_subscription_count() >= 1, 10.0)
        except BaseException:
            self.close()
            raise

    def _on_diag(self, msg):
        if any(s.name.startswith(self.node.get_fully_qualified_name()) for s in msg.status):
            self.rx['diag'].append(msg)

    def spin_until(self, done, timeout):
        """Spin until done() or the deadline; return done()."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not done():
            self.executor.spin_once(timeout_sec=0.01)
        return done()

    def wait_received(self, truth, estimates, timeout=10.0):
        """Spin until the evaluator holds this many truth and estimate messages."""
        return self.spin_until(lambda: len(self.node.truth_t) == truth
                               and len(self.node.streams[0].t) == estimates, timeout)

    def spin_for(self, seconds):
        """Spin for a while."""
        self.spin_until(lambda: False, seconds)

    def publish(self, t_ns, q_true, q_est, *, skip_truth=(), skip_est=(), no_estimate=0):
        """Publish truth and estimate samples (minus the skipped indices)."""
        for k in range(len(t_ns)):
            if k not in skip_truth:
                pose = PoseStamped()
                convert.fill_pose(pose, t_ns=int(t_ns[k]), frame_id='odom',
                                  q_enu_flu=q_true[k], p_enu=(0.0, 0.0, 0.0))
                self.pub_truth.publish(pose)
            if k not in skip_est and self.pose and k >= no_estimate:
                pose = PoseStamped()
                convert.fill_pose(pose, t_ns=int(t_ns[k]), frame_id='odom',
                                  q_enu_flu=q_est[k], p_enu=(0.0, 0.0, 0.0))
                self.pub_est.publish(pose)
            elif k not in skip_est and not self.pose:
                imu = Imu()
                convert.set_stamp(imu.header.stamp, int(t_ns[k]))
                imu.header.frame_id = 'imu_link'
                if k < no_estimate:
                    imu.orientation_covariance[0] = -1.0
                else:
                    convert.set_quaternion(imu.orientation, q_est[k])
                    imu.orientation_covariance[[0, 4, 8]] = [1e-4, 1e-4, 1.0]
                self.pub_est.publish(imu)
            self.executor.spin_once(timeout_sec=0.0)

    def finish(self, samples, last_ns):
        """Publish the simulator's end marker."""
        msg = Header()
        convert.set_stamp(msg.stamp, int(last_ns))
        msg.frame_id = graph.finished_frame_id(samples)
        self.pub_end.publish(msg)

    def call_write_report(self):
        """Call ~/write_report and return the response."""
        client = self.probe.create_client(Trigger, f'{self.ns}/attitude_evaluator/write_report')
        assert self.spin_until(client.service_is_ready, 10.0)
        future = client.call_async(Trigger.Request())
        assert self.spin_until(future.done, 10.0)
        return future.result()

    def close(self):
        """Destroy both nodes (the evaluator writes or rewrites its report) and shut down."""
        self.executor.shutdown()
        for n in (self.node, self.probe):
            if n is not None:
                n.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_end_of_run_report_rms_counts_losses_and_late(tmp_path):
    """Check the report after the end marker: RMS = offset, lost/unmatched/late counted."""
    n = 700
    t_ns, q_true, q_est = attitudes(n)
    out = tmp_path / 'report'
    g = Graph({'report_dir': str(out), 'drain_timeout': 0.5})
    try:
        assert g.node.streams[0].name == 'weighted'
        g.publish(t_ns, q_true, q_est, skip_truth={300}, skip_est={400}, no_estimate=20)
        assert g.wait_received(n - 1, n - 1)
        g.spin_until(lambda: len(g.rx['rms']) >= 2, 5.0)
        g.finish(n, t_ns[-1])
        assert g.spin_until(lambda: (out / 'report.json').is_file(), 10.0)
        assert g.node.final and 'nothing new for 0.5 s' in g.node.final_reason
        rep = report.load_report(out)
        tab = rep['tables']['weighted']
        assert tab['roll']['rms'] == pytest.approx(OFFSET, abs=1e-9)
        assert tab['pitch']['rms'] == pytest.approx(0.0, abs=1e-9)
        assert tab['tilt']['rms'] == pytest.approx(OFFSET, abs=1e-6)
        assert tab['heading']['rms'] == pytest.approx(HEADING, abs=1e-6)
        for phase in ('transient', 'blending', 'steady'):
            assert tab['roll']['phases'][phase] == pytest.approx(OFFSET, abs=1e-9)
        c = rep['counts']['weighted']
        assert c['received'] == n - 1 and c['no_estimate'] == 20
        assert c['unmatched'] == 1 and c['matched'] == n - 1 - 20 - 1
        assert c['truth_received'] == n - 1 and c['truth_expected'] == n
        assert c['lost_truth'] == 1 and c['lost_estimates'] == 1 and c['late'] == 0
        assert rep['meta']['expected_per_stream'] == n and rep['meta']['end_marker'] is True
        md = (out / 'report.md').read_text()
        assert 'WARNING' in md and '1 lost_truth' in md and '1 lost_estimates' in md
        assert {'weighted_attitude', 'weighted_error'} <= set(rep['files'])
        assert (out / 'weighted_error.png').is_file()
        # The running RMS was published while the run went on, never NaN.
        rms = np.array([[m.vector.x, m.vector.y, m.vector.z] for m in g.rx['rms']])
        assert rms.shape[0] >= 2 and np.all(np.isfinite(rms))
        np.testing.assert_allclose(rms[-1], [OFFSET, 0.0, OFFSET], atol=1e-6)
        assert g.rx['diag']
        values = {kv.key: kv.value for msg in g.rx['diag'] for st in msg.status
                  for kv in st.values}
        assert float(values['rms_heading_deg']) == pytest.approx(HEADING, abs=1e-3)
        # Estimates after the report are late, not scored; shutdown rewrites the report.
        g.publish(t_ns[:3] + n * DT, q_true[:3], q_est[:3], skip_truth=range(3))
        assert g.spin_until(lambda: g.node.streams[0].late == 3, 5.0)
    finally:
        g.close()
    rep = report.load_report(out)
    assert rep['counts']['weighted']['late'] == 3
    assert rep['counts']['weighted']['matched'] == n - 1 - 20 - 1
    assert 'rewritten at shutdown' in rep['meta']['reason']
    assert '3 late' in (out / 'report.md').read_text()


def test_complete_run_ends_as_soon_as_everything_arrived(tmp_path):
    """Check that with every message in, the report comes without the drain time-out."""
    n = 120
    t_ns, q_true, q_est = attitudes(n)
    g = Graph({'report_dir': str(tmp_path), 'drain_timeout': 60.0, 'exit_after_report': True,
               'plots': False})
    try:
        g.finish(n, t_ns[-1])
        g.spin_for(0.2)
        assert not g.node.final  # the marker came first: wait for the data
        g.publish(t_ns, q_true, q_est)
        assert g.spin_until(lambda: g.node.done, 10.0)
        assert g.node.final_reason == 'end of run (every message arrived)'
        rep = report.load_report(tmp_path)
        assert rep['counts']['weighted']['matched'] == n and rep['warnings'] == []
        assert rep['counts']['weighted']['lost_truth'] == 0
        assert not list(tmp_path.glob('*.png'))
    finally:
        g.close()


def test_trigger_service_writes_the_report_with_interpolated_truth(tmp_path):
    """Check ~/write_report mid-run; truth at 50 Hz is interpolated within the tolerance."""
    n = 101
    t_ns, q_true, q_est = attitudes(n)
    g = Graph({'report_dir': str(tmp_path), 'match_tolerance': 0.015, 'plots': False},
              topic='imu/data')
    try:
        assert g.node.streams[0].name == 'imu_data'
        g.publish(t_ns, q_true, q_est, skip_truth=set(range(1, n, 2)))
        assert g.wait_received(n // 2 + 1, n)
        response = g.call_write_report()
        assert response.success, response.message
        assert response.message.endswith('report.json')
        rep = report.load_report(tmp_path)
        assert rep['meta']['reason'] == 'write_report service call'
        c = rep['counts']['imu_data']
        assert c['matched'] == n and c['unmatched'] == 0
        assert c['truth_expected'] is None and c['lost_truth'] is None
        assert rep['tables']['imu_data']['roll']['rms'] == pytest.approx(OFFSET, abs=1e-3)
        again = g.call_write_report()  # rewrites its own report
        assert again.success and 'rewritten on request' in report.load_report(
            tmp_path)['meta']['reason']
        # An end marker after the report brings the expected count: rewritten with it.
        g.finish(n, t_ns[-1])
        assert g.spin_until(lambda: g.node.expected == n, 5.0)
        rep = report.load_report(tmp_path)
        assert 'rewritten with the counts of the end marker' in rep['meta']['reason']
        assert rep['counts']['imu_data']['truth_expected'] == n
        assert rep['counts']['imu_data']['lost_truth'] == n - (n // 2 + 1)
        assert rep['counts']['imu_data']['lost_estimates'] == 0
    finally:
        g.close()


def test_pose_stream_ends_at_the_last_stamp(tmp_path):
    """Check a PoseStamped stream (published only while valid) against the end marker."""
    n = 150
    t_ns, q_true, q_est = attitudes(n)
    g = Graph({'report_dir': str(tmp_path), 'drain_timeout': 60.0, 'plots': False},
              topic='/weighted/attitude/pose', pose=True)
    try:
        assert g.node.streams[0].name == 'weighted'
        g.publish(t_ns, q_true, q_est, no_estimate=10)
        g.finish(n, t_ns[-1])
        assert g.spin_until(lambda: g.node.final, 10.0)
        assert g.node.final_reason == 'end of run (every message arrived)'
    finally:
        g.close()
    rep = report.load_report(tmp_path)
    c = rep['counts']['weighted']
    assert c['received'] == c['matched'] == n - 10 and c['no_estimate'] == 0
    assert c['lost_estimates'] is None and c['lost_truth'] == 0
    assert rep['tables']['weighted']['roll']['rms'] == pytest.approx(OFFSET, abs=1e-9)
    assert rep['warnings'] == []


def test_exact_matching_refuses_interpolation(tmp_path):
    """Check that with the default exact matching the in-between estimates are unmatched."""
    n = 41
    t_ns, q_true, q_est = attitudes(n)
    g = Graph({'report_dir': str(tmp_path), 'plots': False})
    try:
        g.publish(t_ns, q_true, q_est, skip_truth=set(range(1, n, 2)))
        assert g.wait_received(n // 2 + 1, n)
        assert g.call_write_report().success
    finally:
        g.close()
    c = report.load_report(tmp_path)['counts']['weighted']
    assert c['matched'] == 21 and c['unmatched'] == 20


def test_shutdown_writes_the_report_and_refuses_to_overwrite(tmp_path):
    """Check the shutdown path, and that an old report.json is kept without overwrite."""
    n = 30
    t_ns, q_true, q_est = attitudes(n)
    g = Graph({'report_dir': str(tmp_path / 'a'), 'plots': False})
    try:
        bad = q_est.copy()
        bad[5] = np.nan
        g.publish(t_ns, q_true, bad)
        assert g.wait_received(n, n)
    finally:
        g.close()
    rep = report.load_report(tmp_path / 'a')
    assert rep['meta']['reason'] == 'shutdown before the end of the run'
    assert rep['counts']['weighted']['invalid'] == 1
    assert rep['counts']['weighted']['matched'] == n - 1
    assert rep['tables']['weighted']['roll']['rms'] == pytest.approx(OFFSET, abs=1e-9)

    (tmp_path / 'b').mkdir()
    (tmp_path / 'b' / 'report.json').write_text('{"old": 1}')
    g = Graph({'report_dir': str(tmp_path / 'b'), 'plots': False})
    try:
        g.publish(t_ns, q_true, q_est)
        assert g.wait_received(n, n)
        response = g.call_write_report()
        assert not response.success and 'refusing to overwrite' in response.message
    finally:
        g.close()
    assert report.load_report(tmp_path / 'b') == {'old': 1}


def test_bad_stream_parameters_are_refused():
    """Check the names parameter: one per topic, valid and unique."""
    assert stream_name('/weighted/imu/data', 'imu') == 'weighted'
    assert stream_name('/a/b/attitude/pose', 'pose') == 'a_b'
    assert stream_name('imu/data', 'imu') == 'imu_data'
    assert stream_name('/9/imu/data', 'imu') == 'e_9'
    for names, match in ((['a', 'b'], 'expected 1 names'), (['a-b'], 'not a valid name')):
        with pytest.raises(ConfigError, match=match):
            Graph({'names': names})
    with pytest.raises(ConfigError, match='unique'):
        Graph({'estimate_topics': ['x/imu/data', 'y/imu/data'], 'names': ['s', 's']})


def test_sigint_writes_the_report(tmp_path):
    """Check the real exit path of the process: Ctrl-C writes the report, exit code 0."""
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    proc = subprocess.Popen(
        [sys.executable, '-m', 'auv_attitude.nodes.attitude_evaluator', '--ros-args',
         '-r', f'__ns:=/evaltest_{uuid.uuid4().hex[:8]}', '--params-file', str(CONFIG),
         '-p', f'report_dir:={tmp_path}', '-p', 'plots:=false'],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = ''
        deadline = time.monotonic() + 15.0
        while 'attitude_evaluator: 1 imu stream' not in line and time.monotonic() < deadline:
            line = proc.stdout.readline()
        assert 'attitude_evaluator: 1 imu stream' in line
        # That line ends the constructor; give the process time to enter spin (an interrupt
        # before the node exists ends it without a report, as for any node).
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=15.0)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, output
    assert 'evaluation report (shutdown before the end of the run)' in output
    assert 'WARNING: imu_data: no matched sample' in output
    rep = report.load_report(tmp_path)
    assert rep['counts']['imu_data']['received'] == 0
