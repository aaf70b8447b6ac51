# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The offline mode of ``auv-attitude replay``: one estimator over a recorded launch, in process.

The bag is read and checked by :mod:`auv_attitude.ros.recording`.  The estimator runs in this
process over the bag's IMU messages in bag order, through the same
:class:`auv_attitude.core.estimation.stream.StreamEstimator` and the same message builder
(:mod:`auv_attitude.ros.estimates`) as the live ``attitude_estimator`` node, so both give the same
estimates on the same bag.  The output folder gets a new bag (every input topic copied with its bag
time, plus the estimates under ``/<namespace>/imu/data``, ``attitude/weights``, ``attitude/rpy``,
``attitude/pose``, each with the bag time of its input sample; input topics of those names are
replaced, not copied, and listed in the bag's custom data ``auv_attitude.replaced_topics``) and,
when the bag holds ground truth, the evaluation report.  On any failure the partial output is
removed: nothing is left that looks complete.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import shutil

from auv_attitude import bags
from auv_attitude.apps.outputs import check_not_an_input, input_paths
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.estimation.stream import StreamEstimator
from auv_attitude.ros import graph
from auv_attitude.ros.boundary import EstimatorBoundary
from auv_attitude.ros.estimates import TF
from auv_attitude.ros.node_params import FrameParams, LAUNCH_START
from auv_attitude.ros.recording import is_simulated_launch, load_recording, Recording
from auv_attitude.ros.recording import truth_arrays
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu


def run_stream(rec: Recording, params: estimators.EstimatorParams, guard: GuardParams,
               frames: FrameParams | None = None, sensor: SensorRange | None = None
               ) -> tuple[list, StreamEstimator, tuple]:
    """
    Run the estimator over the recording's IMU messages exactly as the live node does.

    :param rec: the recording.
    :param params: estimator parameters.
    :param guard: input-check thresholds.
    :param frames: the node's frame and output parameters (default: the node's defaults).
    :param sensor: the IMU's full-scale ranges (``imu.*``; default: the node's defaults).
    :return: ([(bag time ns, {relative topic or /tf: message})] per accepted sample, the
        stream with its counters, (t_ns (N,), q_enu_flu (N, 4), valid (N,) bool) of the
        estimates, what the evaluation scores whatever ``world_frame`` the messages use).
    :raises ConfigError: frame parameters that do not go together.
    """
    boundary = EstimatorBoundary(params, guard, sensor, frames or FrameParams())
    outputs, t, q, valid = [], [], [], []
    for _, t_bag, raw in rec.imu:
        msg = deserialize_message(raw, Imu)
        try:
            t_ns, f_flu, w_flu = boundary.read(msg)
        except (AttributeError, TypeError, ValueError, OverflowError):
            boundary.stream.count_unreadable()
            continue
        res = boundary.stream.process(t_ns, f_flu, w_flu)
        if res is not None:
            outputs.append((t_bag, boundary.messages(msg, res)))
            t.append(t_ns)
            q.append(res.q_enu_flu)
            valid.append(res.valid)
    arrays = (np.asarray(t, dtype=np.int64), np.asarray(q, dtype=float).reshape(-1, 4),
              np.asarray(valid, dtype=bool))
    return outputs, boundary.stream, arrays


def replay_offline(bag, out_dir: Path, *, params: estimators.EstimatorParams,
                   guard: GuardParams, frames: FrameParams | None = None, namespace: str = '',
                   imu_topic: str = graph.IMU_RAW.absolute(),
                   truth_topic: str = graph.TRUTH_POSE.absolute(),
                   storage: str = 'mcap', tolerance_s: float = 0.0, plots: bool = True,
                   allow_incomplete: bool = False, meta: dict | None = None,
                   replace: bool = False, sensor: SensorRange | None = None,
                   launch_start: bool = False) -> dict:
    """
    Run one estimator over a bag; write ``out_dir/bag`` and, with truth, ``out_dir/report``.

    :param bag: input bag.
    :param out_dir: output folder; it must not exist unless ``replace``.
    :param params: estimator parameters.
    :param guard: input-check thresholds.
    :param frames: the node's frame and output parameters (default: the node's defaults);
        with ``publish_tf`` the bag gets ``/tf`` (tf2_msgs/TFMessage, one transform per
        estimate, the estimate's bag time).
    :param namespace: the estimates go under ``/<namespace>/...`` ('' : at the root).
    :param imu_topic: IMU topic in the bag.
    :param truth_topic: ground-truth topic in the bag (absent: no report).
    :param storage: 'mcap' or 'sqlite3' for the new bag.
    :param tolerance_s: stamp-matching tolerance of the evaluation, s.
    :param plots: write the report's PNGs.
    :param allow_incomplete: accept an input bag marked incomplete.
    :param meta: extra fields for the report.
    :param replace: remove an existing ``out_dir``, but only once the input bag has been read
        and run (a bad bag leaves the old output as it was).
    :param sensor: the IMU's full-scale ranges (``imu.*``; default: the node's defaults).
    :param launch_start: a bag that is a simulated launch (it holds launch_sim's end marker,
        :func:`auv_attitude.ros.recording.is_simulated_launch`) starts the estimator at the
        launcher attitude (``init_mode: launcher``) whatever ``params`` say.
    :return: {'bag': path, 'report': {name: path} or None, 'counts': input counters (with
        ``missing`` and ``expected_rate``, :meth:`StreamEstimator.input_report`),
        'estimates': number of estimates, 'evaluation': Evaluation or None}.
    :raises bags.BagError: on a bad input bag (nothing is left in out_dir).
    :raises auv_attitude.apps.outputs.OutputError: ``out_dir`` is the bag, holds it or lies inside
        it (checked before anything is read or removed).
    """
    from auv_attitude.core.analysis.evaluation import evaluate
    from auv_attitude.report import evaluation_report as report
    out_dir = Path(out_dir)
    check_not_an_input('out_dir', out_dir, input_paths(bag))  # replace must never reach it
    rec = load_recording(bag, imu_topic=imu_topic, truth_topic=truth_topic,
                         allow_incomplete=allow_incomplete)
    if launch_start and is_simulated_launch(rec.info):
        params = dataclasses.replace(params, **LAUNCH_START)
    outputs, stream, estimated = run_stream(rec, params, guard, frames, sensor)
    if replace and (out_dir.is_symlink() or out_dir.is_file()):
        out_dir.unlink()  # a link is removed, never what it points to
    elif replace and out_dir.is_dir():
        shutil.rmtree(out_dir)
    if out_dir.exists():
        raise FileExistsError(f'{out_dir} exists')
    out_dir.mkdir(parents=True)
    try:
        writer = bags.BagWriter(out_dir / 'bag', storage=storage)
        with writer:
            where = {t.name: t.absolute(namespace) for t in graph.ESTIMATOR_OUTPUTS}
            produced = {t.absolute(namespace): t.msgtype for t in graph.ESTIMATOR_OUTPUTS}
            replaced = sorted(t for t in rec.info.topics if t in produced)
            for topic, ti in sorted(rec.info.topics.items()):
                if topic not in produced:
                    writer.add_topic(topic, ti.msgtype)
            for topic, msgtype in produced.items():
                writer.add_topic(topic, msgtype)
            if any(TF in msgs for _, msgs in outputs) and graph.TF.name not in rec.info.topics:
                writer.add_topic(graph.TF.name, graph.TF.msgtype)
            pending = iter(outputs)
            nxt = next(pending, None)
            for topic, _, t_bag, raw in bags.read_raw(rec.info.path, None,
                                                      allow_incomplete=allow_incomplete):
                if topic not in produced:
                    writer.write(topic, t_bag, raw)
                while nxt is not None and topic == imu_topic and nxt[0] <= t_bag:
                    for name, msg in nxt[1].items():
                        if name == TF:
                            writer.write(name, nxt[0],
                                         bags.tf_message([serialize_message(msg)]))
                        else:
                            writer.write(where[name], nxt[0], serialize_message(msg))
                    nxt = next(pending, None)
            writer.set_info('auv_attitude.source_bag', str(rec.info.path))
            writer.set_info('auv_attitude.method', params.method)
            writer.set_info('auv_attitude.input_counts', str(stream.input_report()))
            writer.set_info('auv_attitude.replaced_topics', ', '.join(replaced))
        bag_path = out_dir / 'bag'
        evaluation = report_paths = None
        if rec.truth_topic is not None:
            t_truth, q_truth = truth_arrays(rec)
            t_est, q_est, valid = estimated
            evaluation = evaluate(namespace.strip('/') or params.method, t_est, q_est, valid,
                                  t_truth, q_truth, tolerance_ns=int(round(tolerance_s * 1e9)),
                                  expected=len(rec.imu))
            report_paths = report.write_report(
                out_dir / 'report', [evaluation], plots=plots,
                meta={'source_bag': str(rec.info.path), 'mode': 'offline replay',
                      'method': params.method, 'init_mode': params.init_mode,
                      'imu_topic': imu_topic,
                      'truth_topic': rec.truth_topic, 'input_counts': stream.input_report(),
                      **(meta or {})})
    except BaseException:
        shutil.rmtree(out_dir, ignore_errors=True)
        raise
    return {'bag': bag_path, 'report': report_paths, 'counts': stream.input_report(),
            'estimates': len(outputs), 'evaluation': evaluation, 'init_mode': params.init_mode}
