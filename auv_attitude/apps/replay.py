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
replaced, not copied, and listed in the bag's custom data ``auv_attitude.replaced_topics``;
every copied topic keeps the offered QoS profiles the input bag recorded for it, so a
transient-local topic such as ``launch_sim/finished`` stays one on playback) and,
when the bag holds ground truth, the evaluation report.  On any failure the partial output is
removed: nothing is left that looks complete.

With ``use_mag`` and a bag that has ``/imu/mag`` (sensor_msgs/MagneticField) the magnetometer
messages are fed in bag order too, each before the IMU messages of its bag time and later,
as the node takes them (:meth:`auv_attitude.ros.boundary.EstimatorBoundary.add_mag`: checked,
corrected, paired by stamp); the output bag carries ``/imu/mag`` as every input topic, and the
magnetometer's counters are in the input counts (``mag_<name>``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
from pathlib import Path
import shutil
from typing import Callable

from auv_attitude import bags
from auv_attitude.apps.outputs import check_not_an_input, input_paths, OutputError
from auv_attitude.apps.progress import Ticker
from auv_attitude.core.estimation import estimators
from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
from auv_attitude.core.estimation.mag_input import MagInputParams
from auv_attitude.core.files import write_json
from auv_attitude.ros import graph
from auv_attitude.ros.boundary import EstimatorBoundary
from auv_attitude.ros.estimates import TF
from auv_attitude.ros.node_params import FrameParams, LAUNCH_START
from auv_attitude.ros.recording import is_simulated_launch, load_recording, Recording
from auv_attitude.ros.recording import truth_arrays
import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, MagneticField


#: Offered QoS written for the estimates and /tf: the node's outputs are reliable, volatile
#: (:func:`auv_attitude.ros.qos.output_qos`).
OUTPUT_QOS = 'reliable/volatile'


#: The record of what an offline replay wrote into its output folder (every file, relative):
#: ``--force`` removes only these, and refuses a folder holding anything else.
MANIFEST = '.auv-attitude-replay.json'
_KIND = 'auv-attitude replay'


def _files(folder: Path) -> list[str]:
    """Return every file (and symbolic link) under ``folder``, relative, sorted."""
    out = []
    for root, dirs, names in os.walk(folder):
        for name in names + [d for d in dirs if os.path.islink(os.path.join(root, d))]:
            out.append(os.path.relpath(os.path.join(root, name), folder))
    return sorted(out)


def earlier_output(out_dir: Path) -> list[str]:
    """
    Return the files an earlier replay wrote into ``out_dir``, refusing anything else.

    :param out_dir: an existing ``--out`` folder.
    :return: the files its manifest lists (relative paths).
    :raises OutputError: the folder has no manifest (not a replay's output, or one of an
        older version), it holds a file the manifest does not list (a user's, e.g. notes put
        into ``report/``), or a folder of it cannot be changed; one line, nothing removed.
    """
    try:
        record = json.loads((out_dir / MANIFEST).read_text(encoding='utf-8'))
        listed = set(record['files']) if record.get('kind') == _KIND else None
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        listed = None
    if listed is None:
        raise OutputError(f'--out {out_dir} has no {MANIFEST} saying what replay wrote there '
                          '(not a replay output, or one of an older version); --force replaces '
                          'only what this command wrote: remove it yourself or choose another '
                          '--out')
    present = [f for f in _files(out_dir) if f != MANIFEST]
    other = [f for f in present if f not in listed]
    if other:
        shown = ', '.join(other[:3]) + (f' and {len(other) - 3} more' if len(other) > 3 else '')
        raise OutputError(f'--out {out_dir} holds {shown}, which this command did not write; '
                          '--force replaces only what an earlier replay wrote (move them away '
                          'or choose another --out)')
    for folder in sorted({os.path.dirname(os.path.join(out_dir, f)) for f in present}
                         | {str(out_dir)}):
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f'--out {out_dir}: {folder} cannot be changed (no write '
                              'permission), so --force cannot replace the earlier output')
    return sorted(set(present) | {MANIFEST})


def _remove_earlier(out_dir: Path, files: list[str]) -> None:
    """Remove the files of an earlier replay, then its folders that are left empty."""
    try:
        for rel in files:
            path = out_dir / rel
            if path.is_symlink() or path.exists():
                path.unlink()
        folders = sorted({p for rel in files for p in Path(rel).parents if str(p) != '.'},
                         key=lambda p: -len(p.parts))
        for rel in folders:
            with contextlib.suppress(FileNotFoundError):
                os.rmdir(out_dir / rel)
        os.rmdir(out_dir)
    except OSError as err:
        raise OutputError(f'--out {out_dir}: cannot remove the earlier output '
                          f'({err.strerror or type(err).__name__}: {err.filename}); what is '
                          'left of it stays there') from None


def run_stream(rec: Recording, params: estimators.EstimatorParams, guard: GuardParams,
               frames: FrameParams | None = None, sensor: SensorRange | None = None,
               say: Callable[[str], None] | None = None,
               mag: MagInputParams | None = None) -> tuple[list, EstimatorBoundary, tuple]:
    """
    Run the estimator over the recording's IMU messages exactly as the live node does.

    :param rec: the recording.
    :param params: estimator parameters.
    :param guard: input-check thresholds.
    :param frames: the node's frame and output parameters (default: the node's defaults).
    :param sensor: the IMU's full-scale ranges (``imu.*``; default: the node's defaults).
    :param say: receives a progress line every few seconds (None: silent).
    :param mag: the magnetometer input's parameters (default: the node's); used with
        ``params.use_mag`` when the recording has a magnetometer topic.
    :return: ([(bag time ns, {relative topic or /tf: message})] per accepted sample, the
        boundary with its counters (``boundary.stream``, ``boundary.input_report()``),
        (t_ns (N,), q_enu_flu (N, 4), valid (N,) bool) of the estimates, what the evaluation
        scores whatever ``world_frame`` the messages use).
    :raises ConfigError: frame parameters that do not go together.
    """
    with_mag = rec.mag_topic is not None
    boundary = EstimatorBoundary(params, guard, sensor, frames or FrameParams(),
                                 (mag or MagInputParams()) if with_mag else None)
    mags = rec.mag if boundary.mag is not None else []
    j = 0
    if say is not None:
        say('loading the compiled estimator (compiled on first use: 30-90 s)')
        say(f'estimator ready in {boundary.warm():.1f} s')
    outputs, t, q, valid = [], [], [], []
    tick = Ticker(say, 'estimator', len(rec.imu), 'IMU messages')
    for k, (_, t_bag, raw) in enumerate(rec.imu):
        if not k % 256:
            tick(k)
        while j < len(mags) and mags[j][1] <= t_bag:  # what the node has taken by now
            boundary.add_mag(deserialize_message(mags[j][2], MagneticField))
            j += 1
        msg = deserialize_message(raw, Imu)
        try:
            t_ns, f_flu, w_flu = boundary.read(msg)
        except (AttributeError, TypeError, ValueError, OverflowError):
            boundary.stream.count_unreadable()
            continue
        res = boundary.process(t_ns, f_flu, w_flu)
        if res is not None:
            outputs.append((t_bag, boundary.messages(msg, res)))
            t.append(t_ns)
            q.append(res.q_enu_flu)
            valid.append(res.valid)
    arrays = (np.asarray(t, dtype=np.int64), np.asarray(q, dtype=float).reshape(-1, 4),
              np.asarray(valid, dtype=bool))
    return outputs, boundary, arrays


def replay_offline(bag, out_dir: Path, *, params: estimators.EstimatorParams,
                   guard: GuardParams, frames: FrameParams | None = None, namespace: str = '',
                   imu_topic: str = graph.IMU_RAW.absolute(),
                   truth_topic: str = graph.TRUTH_POSE.absolute(),
                   storage: str = 'mcap', tolerance_s: float = 0.0, plots: bool = True,
                   allow_incomplete: bool = False, meta: dict | None = None,
                   replace: bool = False, sensor: SensorRange | None = None,
                   say: Callable[[str], None] | None = None,
                   launch_start: bool = False, mag: MagInputParams | None = None) -> dict:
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
    :param replace: replace an earlier replay's ``out_dir``, but only once the input bag has
        been read and run (a bad bag leaves the old output as it was); only the files its
        :data:`MANIFEST` lists are removed, and a folder holding any other file is refused
        before the work (:func:`earlier_output`).
    :param sensor: the IMU's full-scale ranges (``imu.*``; default: the node's defaults).
    :param say: receives one progress line per phase, and every few seconds within a long one
        (``auv-attitude replay`` prints them on stderr; None: silent).
    :param launch_start: a bag that is a simulated launch (it holds launch_sim's end marker,
        :func:`auv_attitude.ros.recording.is_simulated_launch`) starts the estimator at the
        launcher attitude (``init_mode: launcher``) whatever ``params`` say.
    :param mag: the magnetometer input's parameters (default: the node's); with
        ``params.use_mag`` the bag's ``/imu/mag`` is fed to the estimator.
    :return: {'bag': path, 'report': {name: path} or None, 'counts': input counters (with
        ``missing`` and ``expected_rate``, :meth:`StreamEstimator.input_report`, and the
        magnetometer's as ``mag_<name>`` when it was fed),
        'estimates': number of estimates, 'evaluation': Evaluation or None, 'init_mode': the
        start used, 'unit_warnings': the input's suspected units (``InputGuard.unit_warnings``),
        'mag_unit_warnings': the magnetometer's (``MagGuard.unit_warnings``)}.
    :raises bags.BagError: on a bad input bag (nothing is left in out_dir).
    :raises auv_attitude.apps.outputs.OutputError: ``out_dir`` is the bag, holds it or lies inside
        it (checked before anything is read or removed).
    """
    from auv_attitude.core.analysis.evaluation import evaluate
    from auv_attitude.report import evaluation_report as report
    out_dir = Path(out_dir)
    check_not_an_input('out_dir', out_dir, input_paths(bag))  # replace must never reach it
    tell = say or (lambda text: None)
    tell(f'reading and checking {bag}')
    tickers = {}

    def reading(what: str, done: int, total: int) -> None:
        tickers.setdefault(what, Ticker(say, f'{what} {bag}', total))(done)
    with bags.reading_progress(reading if say is not None else None):
        rec = load_recording(bag, imu_topic=imu_topic, truth_topic=truth_topic,
                             allow_incomplete=allow_incomplete)
    if launch_start and is_simulated_launch(rec.info):
        params = dataclasses.replace(params, **LAUNCH_START)
    total = rec.info.message_count
    tell(f'{bag}: {total} messages on {len(rec.info.topics)} topics, {len(rec.imu)} on '
         f'{imu_topic}'
         + (f', {len(rec.mag)} on {rec.mag_topic} ('
            + ('fed: use_mag' if params.use_mag else 'not fed: use_mag false') + ')'
            if rec.mag_topic else '')
         + f'; running {params.method}')
    earlier = (earlier_output(out_dir) if replace and out_dir.is_dir()
               and not out_dir.is_symlink() else None)  # refused before the work
    outputs, boundary, estimated = run_stream(rec, params, guard, frames, sensor, say=say,
                                              mag=mag)
    stream, counts = boundary.stream, boundary.input_report()
    tell(f'{len(outputs)} estimates; writing {out_dir / "bag"} ({storage})')
    if replace and (out_dir.is_symlink() or out_dir.is_file()):
        out_dir.unlink()  # a link is removed, never what it points to
    elif earlier is not None:
        _remove_earlier(out_dir, earlier_output(out_dir))  # again: nothing added meanwhile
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
                if topic not in produced:  # the recorded publishers' QoS, kept
                    writer.add_topic(topic, ti.msgtype, qos=rec.info.qos.get(topic, ''))
            for topic, msgtype in produced.items():
                writer.add_topic(topic, msgtype, qos=OUTPUT_QOS)
            if any(TF in msgs for _, msgs in outputs) and graph.TF.name not in rec.info.topics:
                writer.add_topic(graph.TF.name, graph.TF.msgtype, qos=OUTPUT_QOS)
            pending = iter(outputs)
            nxt = next(pending, None)
            tick = Ticker(say, 'bag', total)
            for k, (topic, _, t_bag, raw) in enumerate(bags.read_raw(
                    rec.info.path, None, allow_incomplete=allow_incomplete)):
                if not k % 256:
                    tick(k)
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
            writer.set_info('auv_attitude.input_counts', str(counts))
            writer.set_info('auv_attitude.replaced_topics', ', '.join(replaced))
        bag_path = out_dir / 'bag'
        evaluation = report_paths = None
        if rec.truth_topic is not None:
            tell(f'scoring against {rec.truth_topic}; writing {out_dir / "report"}'
                 + ('' if plots else ' (no plots)'))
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
                      'truth_topic': rec.truth_topic, 'input_counts': counts,
                      **(meta or {})})
        write_json(out_dir / MANIFEST, {'kind': _KIND, 'files': _files(out_dir)})
    except BaseException:
        shutil.rmtree(out_dir, ignore_errors=True)
        raise
    mag_units = [] if boundary.mag is None else boundary.mag.guard.unit_warnings
    return {'bag': bag_path, 'report': report_paths, 'counts': counts,
            'estimates': len(outputs), 'evaluation': evaluation, 'init_mode': params.init_mode,
            'unit_warnings': list(stream.guard.unit_warnings),
            'mag_unit_warnings': list(mag_units)}
