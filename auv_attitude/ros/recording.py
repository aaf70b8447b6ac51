# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
A recorded launch read from a bag and checked: its IMU stream and its ground truth.

``bag_player`` publishes a recording, the offline replay (:mod:`auv_attitude.apps.replay`) runs the
estimator over it, and the CLI checks a bag with it before it starts any process.
"""

from __future__ import annotations

import dataclasses

from auv_attitude import bags
from auv_attitude.ros import convert, graph
from geometry_msgs.msg import PoseStamped
import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, MagneticField


@dataclasses.dataclass
class Recording:
    """
    The IMU stream (and the truth and the magnetometer, if any) of a bag, in bag order.

    ``imu``, ``truth`` and ``mag`` are lists of (header stamp ns, bag time ns, CDR bytes).
    """

    info: bags.BagInfo
    imu_topic: str
    truth_topic: str | None
    imu: list
    truth: list
    mag_topic: str | None = None
    mag: list = dataclasses.field(default_factory=list)


def is_simulated_launch(info: bags.BagInfo) -> bool:
    """
    Return whether a bag is a simulated launch: it holds launch_sim's end marker.

    ``auv-attitude run`` and a recorder next to ``launch_sim`` record the marker
    (:data:`auv_attitude.ros.graph.END_MARKER`); an imported real log (``auv-attitude
    import``) has none.  A replay of a launch starts the estimator at the launcher attitude
    (:data:`auv_attitude.ros.node_params.LAUNCH_START`).

    :param info: the bag's metadata.
    """
    return graph.END_MARKER.absolute() in info.topics


def _check_topic(info: bags.BagInfo, topic: str, msgtype: str, what: str) -> None:
    if topic not in info.topics:
        have = ', '.join(f'{t} ({i.msgtype})' for t, i in sorted(info.topics.items())) or 'none'
        raise bags.BagError(f'{info.path}: no {what} topic {bags.clip(repr(topic), 100)} in the '
                            f'bag; its topics: {bags.clip(have, 400)}')
    if info.topics[topic].msgtype != msgtype:
        raise bags.BagError(f'{info.path}: topic {topic!r} has type '
                            f'{info.topics[topic].msgtype}, expected {msgtype}')


def load_recording(path, *, imu_topic: str = graph.IMU_RAW.absolute(),
                   truth_topic: str | None = graph.TRUTH_POSE.absolute(),
                   mag_topic: str | None = graph.IMU_MAG.absolute(),
                   allow_incomplete: bool = False) -> Recording:
    """
    Open a bag and read its IMU stream and ground truth, checking everything first.

    :param path: bag directory (or its storage file).
    :param imu_topic: sensor_msgs/Imu topic to replay.
    :param truth_topic: geometry_msgs/PoseStamped ground truth; None or a topic missing from
        the bag: no truth (the replay then has nothing to score against).
    :param mag_topic: sensor_msgs/MagneticField magnetometer; None or a topic missing from the
        bag: none.
    :param allow_incomplete: read a bag marked incomplete (or a killed recording).
    :return: the recording.
    :raises bags.BagError: naming the bag and the problem (missing topic, wrong type,
        corrupt or truncated bag, unreadable message).
    """
    info = bags.bag_info(path, allow_incomplete=allow_incomplete)
    _check_topic(info, imu_topic, graph.IMU_TYPE, 'IMU')
    if truth_topic and truth_topic in info.topics:
        _check_topic(info, truth_topic, graph.POSE_TYPE, 'ground-truth')
    else:
        truth_topic = None
    if mag_topic and mag_topic in info.topics:
        _check_topic(info, mag_topic, graph.IMU_MAG.msgtype, 'magnetometer')
    else:
        mag_topic = None
    rec = Recording(info=info, imu_topic=imu_topic, truth_topic=truth_topic, imu=[], truth=[],
                    mag_topic=mag_topic)
    wanted = [imu_topic] + [t for t in (truth_topic, mag_topic) if t]
    kinds = {imu_topic: (Imu, rec.imu), truth_topic: (PoseStamped, rec.truth),
             mag_topic: (MagneticField, rec.mag)}
    for topic, _, t_bag, raw in bags.read_raw(info.path, wanted,
                                              allow_incomplete=allow_incomplete):
        cls, target = kinds[topic]
        try:
            msg = deserialize_message(raw, cls)
        except Exception as err:  # rclpy raises a bare RuntimeError-like error
            raise bags.BagError(f'{info.path}: message {len(target) + 1} of {topic!r} does '
                                f'not deserialise as {cls.__name__}: {err}') from err
        target.append((convert.stamp_to_ns(msg.header.stamp), int(t_bag), raw))
    if not rec.imu:
        raise bags.BagError(f'{info.path}: topic {imu_topic!r} has no messages')
    return rec


def _stamped_arrays(entries: list, cls, read, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (t_ns (M,), values (M, width)) of (stamp, bag time, CDR) entries, via ``read``."""
    t, v = [], []
    for _, _, raw in entries:
        t_ns, v_k = read(deserialize_message(raw, cls))
        t.append(t_ns)
        v.append(v_k)
    return np.asarray(t, dtype=np.int64), np.asarray(v, dtype=float).reshape(-1, width)


def truth_arrays(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the ground truth of a recording as arrays.

    :param rec: the recording.
    :return: (t_ns (M,), q_enu_flu (M, 4) xyzw); empty when the bag has no truth.
    """
    return _stamped_arrays(rec.truth, PoseStamped, convert.pose_arrays, 4)


def mag_arrays(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the magnetometer stream of a recording as arrays, in bag order.

    :param rec: the recording.
    :return: (t_ns (M,), m (M, 3) T as recorded); empty when the bag has none.
    """
    return _stamped_arrays(rec.mag, MagneticField, convert.mag_arrays, 3)
