# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``launch_sim`` node: a simulated tube launch publishing error-modelled IMU data.

The whole launch is computed when the node starts (the core's 6-DOF model and IMU error model,
one run); the node then publishes it sample by sample, paced by ``real_time_factor``, and exits
when the scenario ends.

Topics (relative names, so a namespace or a remap moves them):

* ``imu/data_raw`` (sensor_msgs/Imu): error-modelled IMU, FLU body frame, specific force in
  m/s^2 (+g on z when level at rest), rad/s, ``orientation_covariance[0] = -1``, diagonal
  per-sample covariances from the noise model (REP 145).
* ``imu/data_true`` (sensor_msgs/Imu): the same sample without sensor errors.
* ``imu/mag`` (sensor_msgs/MagneticField), with ``mag.enabled`` (the default): the
  magnetometer's samples (:mod:`auv_attitude.core.simulation.mag_model`: the earth field, the
  launch tube's and the thruster's fields, hard and soft iron, noise), tesla, FLU, the IMU's
  ``frame_id`` (REP 145), ``magnetic_field_covariance`` diagonal from the noise; one message per
  magnetometer sample (``mag.rate_hz``, fewer than the IMU's), stamped with its own time and
  sent with the IMU sample it goes to (the first at or after it).  Not counted by the end
  marker's ``samples=<N>``.
* ``ground_truth/pose`` (geometry_msgs/PoseStamped): true attitude of the body (FLU) in the
  world (ENU) and position, same stamps as the IMU samples.
* ``/clock`` (rosgraph_msgs/Clock): simulation time, for nodes with ``use_sim_time``.
* ``launch_sim/finished`` (std_msgs/Header, transient local): sent once at the end of the
  scenario; ``stamp`` is the last sample's stamp and ``frame_id`` reads ``samples=<N>``, the
  number of messages published on each data topic, so a subscriber or recorder can tell
  whether it lost any (:func:`auv_attitude.ros.graph.finished_samples` reads it).

QoS: every publisher is RELIABLE (a reliable publisher serves both reliable and best-effort
subscribers), KEEP_ALL when ``real_time_factor`` is 0 (as fast as possible: the writer keeps
every sample until each reliable subscriber has acknowledged it, and the node waits for those
acknowledgements before it reports the end, so a subscriber that keeps up loses nothing),
else KEEP_LAST with a depth of one second of samples; rclpy's ``qos_overrides.<topic>.
publisher.*`` parameters change them (:func:`auv_attitude.ros.qos.overridable`).

Start: the node waits (``wait_timeout``, 30 s, at most) until its subscribers are there,
:data:`auv_attitude.ros.node_params.LAUNCH_SIM_NODE_DEFAULTS`: two on ``imu/data_raw`` (an
estimator and a recorder) and two on ``ground_truth/pose`` (the evaluator and the recorder),
so the nodes started before it, as the README starts them, lose nothing of the launch.
``frame_id`` and ``world_frame_id`` must be frame ids tf2 takes, and differ.
"""

from __future__ import annotations

import sys
import time

from auv_attitude.core import frames
from auv_attitude.core.params import ConfigError, from_mapping
from auv_attitude.core.simulation import imu_model, mag_model, vehicle
from auv_attitude.core.simulation.dataset import LaunchConfig, make_launch_data
from auv_attitude.ros import convert, graph
from auv_attitude.ros.declare import declare_dataclass, refuse_undeclared
from auv_attitude.ros.entry import run_node
from auv_attitude.ros.frame_ids import check_distinct, check_frame_id
from auv_attitude.ros.node_params import LAUNCH_SIM_NODE_DEFAULTS, LaunchSimParams, PacingParams
from auv_attitude.ros.pacing import PacedPublisher, spin_until_done
from auv_attitude.ros.qos import overridable, source_qos
from geometry_msgs.msg import PoseStamped
import numpy as np
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, MagneticField


class LaunchSim(PacedPublisher):
    """Publish one simulated launch, then stop."""

    def __init__(self, **kwargs):
        super().__init__('launch_sim', **kwargs)
        flat = declare_dataclass(self, LaunchSimParams, prefix='')
        for cls, prefix in ((vehicle.VehicleParams, 'vehicle.'),
                            (vehicle.ScenarioParams, 'scenario.'),
                            (vehicle.AutopilotParams, 'autopilot.'),
                            (imu_model.ImuSpec, 'imu.'),
                            (mag_model.MagSpec, 'mag.')):
            flat.update(declare_dataclass(self, cls, prefix=prefix))
        flat.update(declare_dataclass(self, PacingParams, prefix='',
                                      defaults=LAUNCH_SIM_NODE_DEFAULTS))
        self.params = from_mapping(LaunchSimParams, flat, strict=False)
        self.pacing = from_mapping(PacingParams, flat, strict=False)
        p = self.params
        check_frame_id('frame_id', p.frame_id)
        check_frame_id('world_frame_id', p.world_frame_id)
        check_distinct(('world_frame_id', p.world_frame_id), ('frame_id', p.frame_id))
        qos = {t.name: overridable(self, t.name, 'publisher',
                                   source_qos(p.rate_hz, self.pacing.real_time_factor))
               for t in graph.SIM_DATA}
        refuse_undeclared(self)
        self.config = LaunchConfig.from_flat(flat)
        mag = self.config.mag
        if mag.enabled:
            qos[graph.IMU_MAG.name] = overridable(
                self, graph.IMU_MAG.name, 'publisher',
                source_qos(mag.rate_hz, self.pacing.real_time_factor))
        t0 = time.monotonic()
        data = make_launch_data(self.config, rate_hz=p.rate_hz, runs=1, seed=p.seed,
                                disperse=p.disperse, sensor_errors=p.sensor_errors)
        self._prepare(data)
        self.get_logger().info(
            f'launch_sim: {self.n_samples} samples at {p.rate_hz:g} Hz '
            f'({self.t_ns[-1] / 1e9:.2f} s, computed in {time.monotonic() - t0:.1f} s), '
            f'real_time_factor={self.pacing.real_time_factor:g}, seed={p.seed}, '
            f'sensor_errors={p.sensor_errors}, disperse={p.disperse}, frame_id={p.frame_id}, '
            + (f'{graph.IMU_MAG.name}: {self.n_mag} samples at {mag.rate_hz:g} Hz (tube '
               f'{"on" if mag.tube_disturbance else "off"}, thruster '
               f'{"on" if mag.thruster_disturbance else "off"}, hard iron '
               f'{self.hard_iron_ut} uT)' if mag.enabled else f'no {graph.IMU_MAG.name}'))

        self.pub_raw = self.create_publisher(Imu, graph.IMU_RAW.name, qos[graph.IMU_RAW.name])
        self.pub_true = self.create_publisher(Imu, graph.IMU_TRUE.name,
                                              qos[graph.IMU_TRUE.name])
        self.pub_pose = self.create_publisher(PoseStamped, graph.TRUTH_POSE.name,
                                              qos[graph.TRUTH_POSE.name])
        self.pub_clock = self.create_publisher(Clock, graph.CLOCK.name, qos[graph.CLOCK.name])
        pubs = dict(zip((t.name for t in graph.SIM_DATA),
                        (self.pub_raw, self.pub_true, self.pub_pose, self.pub_clock)))
        self.pub_mag = None
        if mag.enabled:
            self.pub_mag = self.create_publisher(MagneticField, graph.IMU_MAG.name,
                                                 qos[graph.IMU_MAG.name])
            pubs[graph.IMU_MAG.name] = self.pub_mag
        self.mag_published = 0
        self.start_pacing(t_ns=self.t_ns, pacing=self.pacing, publishers=pubs)

    def _prepare(self, data) -> None:
        """Convert the run to ROS frames once, before publishing starts."""
        self.n_samples = data.t.size
        self.t_ns = np.round(data.t * 1e9).astype(np.int64)
        self.f_raw = frames.frd_to_flu(data.f_meas[0])
        self.w_raw = frames.frd_to_flu(data.omega_meas[0])
        self.f_true = frames.frd_to_flu(data.f_true[0])
        self.w_true = frames.frd_to_flu(data.omega_true[0])
        self.q_enu_flu = frames.q_ned_frd_to_enu_flu(data.q_ned_frd[0])
        self.p_enu = frames.ned_to_enu(data.p_ned[0])
        # Variances are those of the noise in each FLU axis (a sign flip keeps variances).
        self.accel_var = np.asarray(data.accel_var, dtype=float)
        self.gyro_var = np.asarray(data.gyro_var, dtype=float)
        if not (np.all(np.isfinite(self.f_raw)) and np.all(np.isfinite(self.q_enu_flu))):
            raise ConfigError('the simulation produced non-finite values; check the parameters')
        self.n_mag = 0
        self.mag_row = np.zeros(self.n_samples, dtype=bool)
        if data.mag is not None:
            # Rows without a magnetometer sample are NaN in the data and are not published.
            self.mag_row = np.isfinite(data.mag_t)
            self.n_mag = int(np.count_nonzero(self.mag_row))
            self.mag_flu = frames.frd_to_flu(data.mag[0])
            self.mag_t_ns = np.where(self.mag_row, np.round(np.nan_to_num(data.mag_t) * 1e9),
                                     0).astype(np.int64)
            cov = np.zeros(9)
            cov[[0, 4, 8]] = data.mag_var
            self.mag_cov = cov
            self.hard_iron_ut = ', '.join(f'{v * 1e6:.2f}' for v in data.mag_errors.hard_iron[0])
            if not np.all(np.isfinite(self.mag_flu[self.mag_row])):
                raise ConfigError('the magnetometer model produced non-finite values; check '
                                  'the mag.* parameters')
        self.summary = {
            'samples': int(self.n_samples),
            'duration_s': float(data.t[-1]),
            'peak_abs_roll_deg': float(np.degrees(np.abs(data.euler[0, :, 0]).max())),
        }

    def publish_sample(self, k: int) -> None:
        p = self.params
        t_ns = int(self.t_ns[k])
        raw = Imu()
        convert.fill_imu(raw, t_ns=t_ns, frame_id=p.frame_id, f_flu=self.f_raw[k],
                         omega_flu=self.w_raw[k], accel_var=self.accel_var,
                         gyro_var=self.gyro_var)
        true = Imu()
        convert.fill_imu(true, t_ns=t_ns, frame_id=p.frame_id, f_flu=self.f_true[k],
                         omega_flu=self.w_true[k], accel_var=np.zeros(3), gyro_var=np.zeros(3))
        pose = PoseStamped()
        convert.fill_pose(pose, t_ns=t_ns, frame_id=p.world_frame_id,
                          q_enu_flu=self.q_enu_flu[k], p_enu=self.p_enu[k])
        clock = Clock()
        convert.set_stamp(clock.clock, t_ns)
        self.send(self.pub_clock, clock)
        self.send(self.pub_raw, raw)
        self.send(self.pub_true, true)
        self.send(self.pub_pose, pose)
        if self.pub_mag is not None and self.mag_row[k]:
            mag = MagneticField()
            convert.set_stamp(mag.header.stamp, int(self.mag_t_ns[k]))
            mag.header.frame_id = p.frame_id
            convert.set_vector3(mag.magnetic_field, self.mag_flu[k])
            mag.magnetic_field_covariance = self.mag_cov
            self.send(self.pub_mag, mag)
            self.mag_published += 1

    def finished_text(self, wall_s: float) -> str:
        """Return the INFO line logged at the end."""
        return (f'launch_sim finished: {self.published} samples on each of '
                + ', '.join(t.name for t in graph.SIM_DATA)
                + (f', {self.mag_published} on {graph.IMU_MAG.name}' if self.pub_mag else '')
                + f' in {wall_s:.2f} s wall '
                f'(peak |roll| {self.summary["peak_abs_roll_deg"]:.1f} deg)')


def main(args=None) -> int:
    """Run the node until the scenario ends, Ctrl-C or an external shutdown."""
    return run_node('launch_sim', LaunchSim, spin=spin_until_done, args=args)


if __name__ == '__main__':
    sys.exit(main())
