# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The evaluation report of one run: ``report.json``, ``report.md`` and PNG plots.

Written by the ``attitude_evaluator`` node, the pipeline runner and the offline replay from
:class:`auv_attitude.core.analysis.evaluation.Evaluation` objects; free of ROS.  Angles are the
paper's (roll phi, pitch theta, NED/FRD Euler ZYX), errors wrapped, in degrees.  The main table
has the shape of the paper's Table 2 (RMS roll and pitch per estimator) with the tilt error
and the heading error (BROAD's, see :mod:`auv_attitude.core.analysis.evaluation`) beside it and
the paper's numbers where the estimate's name is one of its methods; then the RMS per phase;
then the message counts, with a WARNING line when anything was unmatched, lost or late.
Every file is written atomically (temporary file, then rename: :mod:`auv_attitude.core.files`)
and ``report.json`` last, so its presence means the report is complete.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
import re
from typing import Any, Iterable, Mapping

from auv_attitude.core.analysis import metrics
from auv_attitude.core.analysis.evaluation import Evaluation
from auv_attitude.core.analysis.paper import PAPER_TABLE2
from auv_attitude.core.files import jsonable, write_atomic, write_json
from auv_attitude.report import plots as plotting

REPORT_JSON = 'report.json'
REPORT_MD = 'report.md'
FORMAT = 'auv_attitude.evaluation/1'
PHASE_AXES = ('roll', 'pitch', 'tilt', 'heading', 'yaw', 'rotation')
COUNT_COLUMNS = ('received', 'matched', 'unmatched', 'no_estimate', 'invalid', 'duplicates',
                 'late', 'truth_received', 'truth_expected', 'lost_truth', 'lost_estimates')


def _fmt(x: Any, width: int = 0) -> str:
    ok = isinstance(x, (int, float)) and math.isfinite(x)
    return f'{x:{width}.4f}' if ok else f'{"-":>{width}}'


def _count(x: Any) -> str:
    return '?' if x is None else str(x)


def _rms(table: Mapping[str, Any], axis: str) -> Any:
    """Return the overall RMS of one axis, None when the table has none (an older report)."""
    return table.get(axis, {}).get('rms')


def _paper(name: str, axis: str) -> str:
    value = PAPER_TABLE2.get(name, {}).get(axis)
    return '-' if value is None else f'{value:.4f}'


def _phase_header() -> str:
    return ('RMS per phase (deg, s since the time origin): ' + ', '.join(
        f'{k} [{lo:g}, {hi:g})' for k, (lo, hi) in metrics.PHASES.items())
        + "; heading is BROAD's heading error (the error's rotation about the vertical), yaw "
        'the wrapped Euler yaw error: both gyro-propagated without a magnetometer '
        '(unobservable); rotation the angle of the whole rotation error')


def warnings_of(evaluations: Iterable[Evaluation],
                meta: Mapping[str, Any] | None = None) -> list[str]:
    """
    Return one WARNING line per estimate stream that did not score every sample.

    :param evaluations: the scored streams.
    :param meta: the run description; ``end_marker: False`` (the run was stopped before the
        source's end) adds a line saying the scores cover only what arrived.
    :return: lines starting with ``WARNING:`` (empty when every stream is complete).
    """
    out = []
    if meta is not None and meta.get('end_marker') is False:
        out.append(f'WARNING: the run did not reach its end marker ({meta.get("reason", "")}): '
                   'the scores cover only the messages that arrived before')
    for e in evaluations:
        found = e.problems
        if e.gaps:
            found = found + ['no estimate over ' + ', '.join(
                f'{a:.3f}-{b:.3f} s' for a, b in e.gaps[:5]) + (' ...' if len(e.gaps) > 5
                                                                else '')]
        if found:
            out.append(f'WARNING: {e.name}: {", ".join(found)} '
                       f'({e.counts["received"]} estimate messages received, '
                       f'{e.counts["matched"]} scored): this run did not deliver, match or '
                       'score every message')
    return out


def _rows(source) -> list[tuple[str, dict, dict]]:
    """Return (name, table, counts) of each stream of a list of Evaluations or a report dict."""
    if isinstance(source, Mapping):
        return [(e['name'], e['table'], e['counts']) for e in source.get('evaluations', [])]
    return [(e.name, e.table, e.counts) for e in source]


def format_table(evaluations: list[Evaluation] | Mapping[str, Any]) -> str:
    """
    Return the text table of a report: RMS per estimate, then per phase.

    The heading column comes last, after the paper's, so the columns before it keep the places
    they had before the heading was scored (a script that reads the matched count, the fifth
    word of a row, still finds it).

    :param evaluations: the scored streams in row order, or a report read by
        :func:`load_report` (its null values print as '-').
    :return: multi-line text (no trailing newline).
    """
    rows = _rows(evaluations)
    lines = ['RMS attitude error (deg), paper convention (roll phi, pitch theta; tilt = angle '
             "of the vertical; heading = BROAD's heading error, unobservable without a "
             'magnetometer); [paper Table 2, 500 runs] where the name is one of its methods',
             f'{"estimate":16}{"roll":>10}{"pitch":>10}{"tilt":>10}{"matched":>9}'
             f'{"paper roll":>12}{"paper pitch":>12}{"heading":>10}']
    for name, tab, counts in rows:
        lines.append(f'{name:16}{_fmt(tab["roll"]["rms"], 10)}{_fmt(tab["pitch"]["rms"], 10)}'
                     f'{_fmt(tab["tilt"]["rms"], 10)}{_count(counts.get("matched")):>9}'
                     f'{_paper(name, "roll"):>12}{_paper(name, "pitch"):>12}'
                     f'{_fmt(_rms(tab, "heading"), 10)}')
    lines += ['', _phase_header(),
              f'{"estimate":16}{"axis":9}' + ''.join(f'{n:>11}' for n in metrics.PHASES)
              + f'{"all":>11}']
    for name, table, _ in rows:
        for axis in PHASE_AXES:
            if axis not in table:  # a report written before yaw and rotation were scored
                continue
            tab = table[axis]
            lines.append(f'{name:16}{axis:9}'
                         + ''.join(_fmt(tab['phases'][n], 11) for n in metrics.PHASES)
                         + _fmt(tab['rms'], 11))
    return '\n'.join(line.rstrip() for line in lines)


def format_markdown(evaluations: list[Evaluation], meta: Mapping[str, Any]) -> str:
    """
    Return the text of ``report.md``.

    :param evaluations: the scored streams, in row order.
    :param meta: run description (written as a list of key: value).
    :return: Markdown text ending with a newline.
    """
    lines = ['# Attitude evaluation report', '']
    lines += [f'- {k}: {v}' for k, v in meta.items()]
    lines += ['', '## RMS attitude error (deg)', '',
              'Paper convention (roll phi, pitch theta, NED/FRD Euler ZYX), wrapped errors; '
              'tilt is the angle between the estimated and the true vertical; heading is '
              "BROAD's heading error, 2 atan(|d_z / d_w|) of d = q_est q_true^-1 in the world "
              'frame (the gyro-propagated yaw without a magnetometer: unobservable).  The paper '
              'columns are its Table 2 (500 runs) where the estimate is one of its methods.', '',
              '| estimate | roll RMS [deg] | pitch RMS [deg] | tilt RMS [deg] '
              '| heading RMS [deg] | matched | paper roll | paper pitch |',
              '|---|---:|---:|---:|---:|---:|---:|---:|']
    for e in evaluations:
        tab = e.table
        lines.append(f'| {e.name} | {_fmt(tab["roll"]["rms"])} | {_fmt(tab["pitch"]["rms"])} '
                     f'| {_fmt(tab["tilt"]["rms"])} | {_fmt(_rms(tab, "heading"))} '
                     f'| {e.counts["matched"]} '
                     f'| {_paper(e.name, "roll")} | {_paper(e.name, "pitch")} |')
    lines += ['', f'## {_phase_header()}', '',
              '| estimate | axis | ' + ' | '.join(metrics.PHASES) + ' | all | max abs |',
              '|---|---|' + '---:|' * (len(metrics.PHASES) + 2)]
    for e in evaluations:
        for axis in PHASE_AXES:
            if axis not in e.table:
                continue
            tab = e.table[axis]
            lines.append(f'| {e.name} | {axis} | '
                         + ' | '.join(_fmt(tab['phases'][n]) for n in metrics.PHASES)
                         + f' | {_fmt(tab["rms"])} | {_fmt(tab["max_abs"])} |')
    lines += ['', '## Messages', '',
              '| estimate | ' + ' | '.join(COUNT_COLUMNS) + ' |',
              '|---|' + '---:|' * len(COUNT_COLUMNS)]
    for e in evaluations:
        lines.append(f'| {e.name} | '
                     + ' | '.join(_count(e.counts.get(c)) for c in COUNT_COLUMNS) + ' |')
    lines += ['', '? = unknown (no end marker with the number of published messages).', '']
    found = warnings_of(evaluations, meta)
    lines += [f'**{w}**' for w in found] if found else [
        'Every message was matched and scored: none unmatched, lost or late.']
    return '\n'.join(lines) + '\n'


def _file_stem(name: str) -> str:
    return re.sub(r'[^A-Za-z0-9_.-]', '_', name) or 'estimate'


def report_dict(evaluations: list[Evaluation], meta: Mapping[str, Any],
                files: Mapping[str, Path] | None = None) -> dict:
    """
    Return the content of ``report.json`` (NaN and infinity as null).

    :param evaluations: the scored streams.
    :param meta: run description.
    :param files: {key: path} of the other files of the report (names are stored).
    :return: {'format', 'meta', 'phases' {phase: [lo, hi] s since the time origin},
        'evaluations' [{'name', 'counts', 'table' (of
        :func:`auv_attitude.core.analysis.evaluation.score_table`), 'problems' [phrase],
        'origin_ns'}]
        in row order, 'tables' {name: table} and 'counts' {name: counts} (the same, by name),
        'warnings' [line], 'files' {key: file name}}.
    """
    return jsonable({
        'format': FORMAT,
        'meta': dict(meta),
        'phases': {k: [lo, hi] for k, (lo, hi) in metrics.PHASES.items()},
        'evaluations': [{'name': e.name, 'counts': e.counts, 'table': e.table,
                         'problems': e.problems, 'origin_ns': e.origin_ns, 'gaps_s': e.gaps}
                        for e in evaluations],
        'tables': {e.name: e.table for e in evaluations},
        'counts': {e.name: e.counts for e in evaluations},
        'warnings': warnings_of(evaluations, meta),
        'files': {k: Path(p).name for k, p in (files or {}).items()},
    })


def write_report(out_dir: Path, evaluations: list[Evaluation], *, meta: dict,
                 plots: bool = True, overwrite: bool = False) -> dict[str, Path]:
    """
    Write ``report.json``, ``report.md`` and (optionally) two PNGs per estimate stream.

    The PNGs are ``<name>_attitude.png`` (roll and pitch, estimate vs truth) and
    ``<name>_error.png`` (roll, pitch and tilt error over time, phases marked); a stream
    without matched samples gets none.

    :param out_dir: folder of the report (created if missing).
    :param evaluations: the scored streams, in row order; names must be unique.
    :param meta: run description (JSON-serialisable values; others are written as text).
    :param plots: write the PNGs.
    :param overwrite: replace an existing ``report.json``.
    :return: {'json': path, 'md': path, '<name>_attitude': path, '<name>_error': path, ...}.
    :raises FileExistsError: when ``report.json`` exists and ``overwrite`` is False.
    :raises ValueError: when two streams have the same name.
    """
    out_dir = Path(out_dir)
    names = [e.name for e in evaluations]
    if len(set(names)) != len(names):
        raise ValueError(f'estimate names must be unique, got {names}')
    json_path = out_dir / REPORT_JSON
    if json_path.exists() and not overwrite:
        raise FileExistsError(f'{json_path} exists; refusing to overwrite it '
                              '(set overwrite to replace it)')
    out_dir.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    if plots:
        for e in evaluations:
            if e.t.size == 0:
                continue
            stem = _file_stem(e.name)
            files[f'{e.name}_attitude'] = plotting.figure_estimate_vs_truth(
                e.t, e.euler_true_deg, e.err_deg, out_dir / f'{stem}_attitude.png', e.name)
            files[f'{e.name}_error'] = plotting.figure_error_over_time(
                e.t, e.err_deg, e.tilt_deg, out_dir / f'{stem}_error.png', e.name)
    files = {'md': write_atomic(out_dir / REPORT_MD, format_markdown(evaluations, meta)),
             **files}
    return {'json': write_json(json_path, report_dict(evaluations, meta, files)), **files}


def load_report(path: Path) -> dict:
    """
    Read a report written by :func:`write_report`.

    :param path: the ``report.json`` file or its folder.
    :return: the dict of :func:`report_dict` (null where a value was NaN).
    """
    path = Path(path)
    if path.is_dir():
        path = path / REPORT_JSON
    return json.loads(path.read_text(encoding='utf-8'))
