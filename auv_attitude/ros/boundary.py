# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
What ``attitude_estimator`` does with one input message, without the rclpy node around it.

The live node (:mod:`auv_attitude.nodes.attitude_estimator`) and the offline replay
(:mod:`auv_attitude.apps.replay`) both run an :class:`EstimatorBoundary`, so a message gives the
same estimate and the same output messages on either path:

1. :meth:`EstimatorBoundary.read` reads the message and turns it into the body frame
   (``mount_rpy_deg``);
2. :class:`auv_attitude.core.estimation.stream.StreamEstimator` checks, counts and estimates
   (with ``constant_dt`` when set), and turns the estimate and its covariance into
   ``world_frame`` in the same compiled step;
3. :func:`auv_attitude.ros.estimates.estimate_messages` fills the output messages with those
   values.

With a magnetometer (``use_mag``, :class:`~auv_attitude.core.estimation.mag_input.MagInput`):
:meth:`EstimatorBoundary.add_mag` reads each ``imu/mag`` message (tesla, the IMU's frame, REP
145), checks and counts it, removes the hard and soft iron and holds it; :meth:`process`
pairs each IMU sample with the newest unused one at or before its stamp (no older than
``mag_max_age``), turns it into the body frame as the IMU's vectors (``mount_rpy_deg``) and
gives it to the estimator with the sample.

Frame ids (:mod:`auv_attitude.ros.frame_ids`): an input ``frame_id`` longer than
``FRAME_ID_MAX`` characters is cut to that length in every output (counted,
``frame_id_cut``); one that cannot be a ``/tf`` child of ``fixed_frame`` gets no transform
(counted, ``tf_refused``).  :meth:`EstimatorBoundary.restart` re-initialises the estimator as
at start (the node's ``~/reset`` service), keeping the counters.

The start-up yaw (``start_yaw``): ``zero`` starts the published yaw at 0 in ``world_frame``,
as imu_tools does without a magnetometer (ENU: facing east); ``init_yaw_deg`` starts at the
heading given there (NED yaw, clockwise from north: a launcher knows its tube's);
``auto`` (the default) takes ``init_yaw_deg`` in ``init_mode: launcher`` and ``zero`` in
``init_mode: accel_window``.  Roll and pitch never depend on it; without the magnetometer
(``use_mag``) yaw is unobservable and follows the gyro from there; with it the first field
measurement of an ``accel_window`` start sets the heading (core/estimation/heading.py).
"""

from __future__ import annotations

import dataclasses
import time

from auv_attitude.core import frames as fr
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.estimation.mag_input import MagInput, MagInputParams
from auv_attitude.core.estimation.stream import StreamEstimator, StreamResult
from auv_attitude.ros import convert, estimates, frame_ids
from auv_attitude.ros.node_params import FrameParams
import numpy as np


def start_params(params: estimators.EstimatorParams,
                 frames: FrameParams) -> estimators.EstimatorParams:
    """
    Return the estimator parameters with the start-up yaw of ``start_yaw`` (module docstring).

    :param params: the estimator parameters as given.
    :param frames: the node's frame parameters.
    :return: ``params``, or a copy whose ``init_yaw_deg`` gives a yaw of 0 in ``world_frame``.
    """
    zero = (frames.start_yaw == 'zero'
            or (frames.start_yaw == 'auto' and params.init_mode == 'accel_window'))
    if not zero:
        return params
    return dataclasses.replace(params, init_yaw_deg=fr.ZERO_YAW_HEADING_DEG[frames.world_frame])


class EstimatorBoundary:
    """One estimator between input messages and output messages (the module docstring)."""

    def __init__(self, params: estimators.EstimatorParams, guard: GuardParams,
                 sensor: SensorRange | None, frames: FrameParams,
                 mag: MagInputParams | None = None):
        """
        Check the frame parameters and start the estimator.

        :param params: estimator parameters (``start_yaw`` applied here).
        :param guard: input-check thresholds.
        :param sensor: the IMU's full-scale ranges (None: the defaults).
        :param frames: the frame and output parameters.
        :param mag: the magnetometer input's parameters when ``params.use_mag`` (None or
            ``use_mag`` false: no magnetometer input).
        :raises ConfigError: on frame parameters that do not go together.
        """
        self.frames = frames
        self.out = estimates.OutputFrames.of(frames, params.method)
        self._guard, self._sensor = guard, sensor
        #: The magnetometer input (None without ``use_mag``).
        self.mag = (MagInput(mag, guard.reset_jump) if mag is not None and params.use_mag
                    else None)
        self.stream = StreamEstimator(start_params(params, frames), guard, sensor,
                                      constant_dt=frames.constant_dt,
                                      world_frame=frames.world_frame)
        #: Input frame ids cut to FRAME_ID_MAX, and samples that got no /tf for their frame.
        self.frame_counts = {'frame_id_cut': 0, 'tf_refused': 0}
        #: What was wrong with the last sample's frame id (for the node's warning), or None.
        self.frame_note: str | None = None
        self._frame_seen: str | None = None  # the last input frame id checked for /tf
        self._tf_child: str | None = None  # it, when it can be a /tf child, else None
        self._tf_problem: str | None = None

    def restart(self) -> None:
        """
        Re-initialise the estimator as at start (``init_mode``), keeping its input counters.

        The filter starts over from the next sample: the launcher attitude, or the next stable
        accelerometer window.  The input checks (counters, learned rate, last stamp) go on.
        """
        old = self.stream
        self.stream = StreamEstimator(old.params, self._guard, self._sensor,
                                      constant_dt=self.frames.constant_dt,
                                      world_frame=self.frames.world_frame)
        self.stream.guard = old.guard

    @property
    def params(self) -> estimators.EstimatorParams:
        """Return the estimator parameters in use (with the start-up yaw)."""
        return self.stream.params

    def set_params(self, params: estimators.EstimatorParams) -> None:
        """Use new (validated) estimator parameters from the next sample on."""
        self.stream.set_params(start_params(params, self.frames))

    def read(self, msg):
        """
        Read an input message and turn it into the body frame, in place.

        With ``mount_rpy_deg`` the rates and the accelerations are turned into the body frame
        (a rigid mount: the lever arm's centripetal and tangential accelerations are not
        modelled; the estimators treat them as disturbances; their covariances are turned by
        :func:`auv_attitude.ros.estimates.estimate_values`); with ``base_frame`` the
        ``frame_id`` becomes it.  A ``frame_id`` longer than the outputs take is cut (counted);
        the input's frame, cut, is the ``/tf`` child of :meth:`messages`.

        :param msg: the input sensor_msgs/Imu (modified in place).
        :return: (t_ns, f_flu (3,) m/s^2, omega_flu (3,) rad/s) in the body frame, what the
            estimator takes.
        :raises AttributeError, TypeError, ValueError, OverflowError: an unreadable message
            (the caller counts it: ``stream.count_unreadable``).
        """
        t_ns, f, w = convert.imu_arrays(msg)
        frame_id, cut = frame_ids.bounded(msg.header.frame_id)
        self.frame_note = None
        if cut:
            self.frame_counts['frame_id_cut'] += 1
            self.frame_note = (f'an input frame_id of {len(msg.header.frame_id)} characters '
                               f'was cut to {frame_ids.FRAME_ID_MAX}')
            msg.header.frame_id = frame_id
        if frame_id != self._frame_seen:
            self._frame_seen = frame_id
            self._tf_problem = frame_ids.tf_problem(self.out.fixed_frame, frame_id)
            self._tf_child = frame_id if self._tf_problem is None else None
        q_mount = self.out.q_mount
        if q_mount is not None:
            f, w = fr.quat_rotate(q_mount, f), fr.quat_rotate(q_mount, w)
            convert.set_vector3(msg.linear_acceleration, f)
            convert.set_vector3(msg.angular_velocity, w)
        if self.out.base_frame:
            msg.header.frame_id = self.out.base_frame
        return t_ns, f, w

    def add_mag(self, msg) -> bool:
        """
        Take one ``imu/mag`` message (sensor_msgs/MagneticField): check, correct and hold it.

        :param msg: the message (tesla, the IMU's frame).
        :return: whether it was accepted (counted either way; an unreadable one as
            ``nonfinite``).
        """
        try:
            t_ns, m = convert.mag_arrays(msg)
        except (AttributeError, TypeError, ValueError, OverflowError):
            self.mag.count_unreadable()
            return False
        return self.mag.add(t_ns, m)

    def process(self, t_ns: int, f_flu, omega_flu) -> StreamResult | None:
        """
        Estimate one IMU sample (read by :meth:`read`), with its magnetometer sample if any.

        :param t_ns: stamp, ns.
        :param f_flu: (3,) specific force, m/s^2, body frame.
        :param omega_flu: (3,) body rate, rad/s, body frame.
        :return: the estimate, or None when the sample was skipped (counted).
        """
        if self.mag is None:
            return self.stream.process(t_ns, f_flu, omega_flu)
        m = self.mag.take(t_ns)
        if m is not None and self.out.q_mount is not None:
            m = fr.quat_rotate(self.out.q_mount, m)
        return self.stream.process(t_ns, f_flu, omega_flu, mag_flu=m)

    def input_report(self) -> dict:
        """Return the IMU input's counters, and the magnetometer's under ``mag_<name>``."""
        report = self.stream.input_report()
        if self.mag is not None:
            report.update({f'mag_{k}': v for k, v in self.mag.counts.items()})
        return report

    def warm(self) -> float:
        """
        Load (or, on a cold cache, compile) the compiled code one message goes through.

        A throwaway estimator of the same parameters and frames takes a few samples, its
        covariance and its output values, so that the first real message costs no more than the
        others: the node calls this before it subscribes, so that nothing it is sent is lost to
        start-up (a cold numba cache compiles for tens of seconds).

        :return: seconds it took.
        """
        t0 = time.perf_counter()
        stream = StreamEstimator(self.stream.params, GuardParams(), None,
                                 world_frame=self.frames.world_frame)
        covariances = {name: (0.0,) * 9 for name in estimates.PASSED_COVARIANCES}
        field = np.array([2e-5, 0.0, -4e-5]) if self.mag is not None else None
        for k in range(3):
            res = stream.process(10_000_000 * (k + 1), np.array([0.0, 0.0, 9.80665]),
                                 np.zeros(3), mag_flu=field)
            estimates.estimate_values(res, self.out, stream.orientation_covariance(),
                                      estimates.ALL_OUTPUTS, covariances, 'imu', (0.0,) * 3)
        return time.perf_counter() - t0

    def covariance(self, res: StreamResult, topics=None):
        """
        Return the estimator's orientation covariance for ``imu/data``, when it is built.

        :param res: the estimate of the last sample processed.
        :param topics: the keys to build, or None for all.
        :return: (9,) rad^2 about the ``world_frame`` axes, or None (not valid, or no
            ``imu/data``).
        """
        if not res.valid or (topics is not None and estimates.IMU not in topics):
            return None
        return self.stream.orientation_covariance()

    def messages(self, msg, res: StreamResult, topics=None) -> dict:
        """
        Build the output messages of an estimate of ``msg`` (:func:`estimates.estimate_messages`).

        :param msg: the message :meth:`read` read.
        :param res: its estimate.
        :param topics: the keys to build, or None for all.
        """
        if (self._tf_child is None and self.out.publish_tf and res.valid
                and (topics is None or estimates.TF in topics)):
            self.frame_counts['tf_refused'] += 1
            self.frame_note = f'no /tf for this sample: {self._tf_problem}'
        return estimates.estimate_messages(msg, res, self.out, self.covariance(res, topics),
                                           topics, self._tf_child)
