# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
``auv-attitude replay`` of a bag with ``/imu/mag``: fed with ``use_mag``, copied either way.

The bag is made here (``auv-attitude import``'s writer, a 100 Hz IMU at rest beside a 25 Hz
magnetometer with a NaN and a zero reading), so nothing depends on the shared data.
"""

import dataclasses
import math
from pathlib import Path
import subprocess
import sys

from auv_attitude import bags
from auv_attitude.apps import imu_log
from auv_attitude.apps.replay import replay_offline
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams
from auv_attitude.ros import graph
from auv_attitude.ros.node_params import FrameParams
from geometry_msgs.msg import Vector3Stamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
N = 300


@pytest.fixture(scope='module')
def mag_bag(tmp_path_factory):
    """Return a bag of 3 s at rest, /imu/mag every fourth sample (75), one NaN, one zero."""
    t_ns = np.arange(N, dtype=np.int64) * 10_000_000
    mag = np.full((N, 3), np.nan)
    mag[::4] = [2.0e-5, -0.3e-5, -4.3e-5]
    mag[40] = [np.nan, 1e-5, 2e-5]
    mag[80] = 0.0
    log = imu_log.ImuLog(source=Path('synthetic'), t_ns=t_ns, omega_flu=np.zeros((N, 3)),
                         f_flu=np.tile([0.0, 0.0, 9.80665], (N, 1)), mag_flu=mag)
    out = tmp_path_factory.mktemp('mag') / 'bag'
    assert imu_log.write_bag(log, out)['mag'] == 75
    return out


def _count(bag, topic):
    return sum(1 for _ in bags.read_raw(bag, [topic]))


def _last_yaw_deg(bag) -> float:
    """Return the yaw of the last ``attitude/rpy`` (ENU, deg)."""
    *_, (_, _, _, raw) = bags.read_raw(bag, [graph.ESTIMATE_RPY.absolute()])
    return math.degrees(deserialize_message(raw, Vector3Stamped).vector.z)


#: The fixture's field points 8.53 deg right of the body's x axis: the body faces 8.53 deg west
#: of magnetic north, an ENU yaw of 98.53 deg.
FACING_ENU_DEG = 90.0 + math.degrees(math.atan2(0.3, 2.0))


def test_with_use_mag_the_bags_magnetometer_is_fed_and_counted(mag_bag, tmp_path):
    params = dataclasses.replace(estimators.EstimatorParams(method='improved',
                                                            init_mode='accel_window'),
                                 use_mag=True)
    res = replay_offline(mag_bag, tmp_path / 'out', params=params, guard=GuardParams())
    c = res['counts']
    assert (c['mag_accepted'], c['mag_nonfinite'], c['mag_zero_norm']) == (73, 1, 1), c
    assert c['mag_paired'] == 73 and c['mag_stale'] == c['mag_superseded'] == 0, c
    assert res['estimates'] == N
    # The output bag carries the input's /imu/mag as every input topic.
    assert _count(res['bag'], graph.IMU_MAG.absolute()) == 75
    assert "'mag_paired': 73" in bags.bag_info(res['bag']).custom['auv_attitude.input_counts']
    # The field reached the estimator: the yaw is the magnetic heading (start_yaw zero: 0).
    assert _last_yaw_deg(res['bag']) == pytest.approx(FACING_ENU_DEG, abs=0.5)


def test_without_use_mag_the_magnetometer_is_copied_but_not_fed(mag_bag, tmp_path):
    params = estimators.EstimatorParams(method='improved', init_mode='accel_window')
    res = replay_offline(mag_bag, tmp_path / 'out', params=params, guard=GuardParams())
    assert not any(k.startswith('mag_') for k in res['counts'])
    assert _count(res['bag'], graph.IMU_MAG.absolute()) == 75
    assert _last_yaw_deg(res['bag']) == pytest.approx(0.0, abs=0.01)  # the gyro's, at rest


def test_the_command_takes_use_mag(mag_bag, tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'replay', str(mag_bag),
                           '--method', 'improved', '--use-mag', '--out', str(tmp_path / 'o')],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "'mag_paired': 73" in proc.stdout and "'mag_nonfinite': 1" in proc.stdout


def test_the_field_is_turned_into_the_body_frame_with_the_imu(mag_bag, tmp_path):
    """An IMU yawed 90 deg left in the body (mount_rpy_deg): the body faces 90 deg more right."""
    params = dataclasses.replace(estimators.EstimatorParams(method='improved',
                                                            init_mode='accel_window'),
                                 use_mag=True)
    frames = FrameParams(mount_rpy_deg=(0.0, 0.0, 90.0), base_frame='base_link')
    res = replay_offline(mag_bag, tmp_path / 'out', params=params, guard=GuardParams(),
                         frames=frames)
    assert _last_yaw_deg(res['bag']) == pytest.approx(FACING_ENU_DEG - 90.0, abs=0.5)
