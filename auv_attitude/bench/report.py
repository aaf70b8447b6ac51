# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The node benchmark's report: a sweep reduced to the issue's figures, its tables, its JSON.

:func:`summarize` gives the highest sustained rate of each node, its ratio to the bare
relay's and, per rate, the added latency and the CPU-per-message ratio (paired with the relay
case of the same repeat); :func:`format_table` and :func:`format_long` are the text the driver
prints, :func:`write_json` writes a file atomically (numpy numbers and paths included).
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.bench.cases import CaseResult, RELAY, RELAY_BATCHED
from auv_attitude.core import files
import numpy as np


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` as indented JSON to ``path``, atomically (:mod:`auv_attitude.core.files`)."""
    files.write_json(path, data, indent=1, nan_as_null=False, parents=True)


def _best_rate(cases: list[CaseResult], node: str) -> float:
    # With repeats, a rate counts when most of its repeats sustained it: one lucky repeat
    # is not a rate the node sustains, one unlucky one (a neighbour's burst) does not undo it.
    votes = {}
    for c in cases:
        if c.node == node:
            votes.setdefault(c.rate_hz, []).append(c.sustained)
    ok = [rate for rate, v in votes.items() if 2 * sum(v) > len(v)]
    return max(ok) if ok else 0.0


def summarize(cases: list[CaseResult]) -> dict:
    """
    Reduce a sweep to the figures of the issue: highest sustained rate, ratios, added latency.

    :param cases: results of :func:`~auv_attitude.bench.cases.run_sweep`.
    :return: dict with, per node, the highest sustained rate (Hz; with repeats, a rate that
        most of its repeats sustained); per other node the ratio of its rate to the plain
        relay's (and to ``relay_batched``'s when it ran), and per rate the added median and
        p99 latency (ms) and the CPU-per-message ratio (the median over repeats of the paired
        differences and ratios).
    """
    nodes = list(dict.fromkeys(c.node for c in cases))
    best = {n: _best_rate(cases, n) for n in nodes}
    out = {'highest_sustained_hz': best, 'methods': {}}
    relay = {(c.rate_hz, c.repeat): c for c in cases if c.node == RELAY and not c.error}
    for node in nodes:
        if node == RELAY:
            continue
        pairs = {}
        for c in cases:
            r = relay.get((c.rate_hz, c.repeat))
            if c.node == node and not c.error and r is not None:
                pairs.setdefault(c.rate_hz, []).append((c, r))
        per_rate = {}
        for rate, group in sorted(pairs.items()):
            def med(fn):
                return float(np.median([fn(c, r) for c, r in group]))
            per_rate[f'{rate:g}'] = {
                'repeats': len(group),
                'both_sustained': sum(bool(c.sustained and r.sustained) for c, r in group),
                'added_p50_ms': med(lambda c, r: c.latency_p50_ms - r.latency_p50_ms),
                'added_p99_ms': med(lambda c, r: c.latency_p99_ms - r.latency_p99_ms),
                'cpu_ratio': med(lambda c, r: c.cpu_us_per_msg / r.cpu_us_per_msg),
                'added_cpu_us_per_msg': med(lambda c, r: c.cpu_us_per_msg - r.cpu_us_per_msg)}
        out['methods'][node] = {
            'rate_ratio': (best[node] / best[RELAY]) if best.get(RELAY) else float('nan'),
            'per_rate': per_rate}
        if best.get(RELAY_BATCHED) and node != RELAY_BATCHED:
            out['methods'][node]['rate_ratio_batched_relay'] = best[node] / best[RELAY_BATCHED]
    return out


def format_table(cases: list[CaseResult], summary: dict | None = None) -> str:
    """
    Return the sweep as a text table, then the summary lines.

    :param cases: results of :func:`~auv_attitude.bench.cases.run_sweep`.
    :param summary: the output of :func:`summarize` (computed when None).
    :return: the text.
    """
    summary = summary or summarize(cases)
    head = (f'{"node":>16} {"rate":>6} {"rep":>3} {"pub Hz":>7} {"sent":>7} {"lost":>6} '
            f'{"dup":>4} {"p50 ms":>7} {"p99 ms":>8} {"lag ms":>8} {"cpu us":>7} {"cpu":>5} '
            f'{"rss MB":>7}  verdict')
    lines = [head, '-' * len(head)]
    for c in cases:
        if c.error:
            lines.append(f'{c.node:>16} {c.rate_hz:6.0f}  ERROR {c.error.splitlines()[0]}')
            continue
        lines.append(
            f'{c.node:>16} {c.rate_hz:6.0f} {c.repeat:3d} {c.pub_rate_hz:7.0f} {c.sent:7d} '
            f'{c.lost:6d} '
            f'{c.duplicates:4d} {c.latency_p50_ms:7.2f} {c.latency_p99_ms:8.2f} '
            f'{c.tail_lag_ms:8.2f} {c.cpu_us_per_msg:7.1f} {c.cpu_util:5.2f} '
            f'{c.rss_end_mb:7.1f}  {"sustained" if c.sustained else "NOT sustained"}')
    best = summary['highest_sustained_hz']
    lines.append('')
    lines.append('highest sustained rate: ' + ', '.join(f'{n} {r:g} Hz' for n, r in best.items()))
    for node, m in summary['methods'].items():
        lines.append(f'{node} / relay: rate ratio {m["rate_ratio"]:.2f}' + (
            f'; / relay_batched: {m["rate_ratio_batched_relay"]:.2f}'
            if 'rate_ratio_batched_relay' in m else ''))
        for rate, v in m['per_rate'].items():
            lines.append(f'  {rate:>6} Hz: added latency p50 {v["added_p50_ms"]:+.3f} ms, '
                         f'p99 {v["added_p99_ms"]:+.3f} ms; CPU per message x'
                         f'{v["cpu_ratio"]:.2f} ({v["added_cpu_us_per_msg"]:+.1f} us); both '
                         f'sustained in {v["both_sustained"]} of {v["repeats"]}')
    return '\n'.join(lines)


def format_long(long: list[CaseResult]) -> str:
    """
    Return the long-stream results as text.

    :param long: results of the long cases.
    :return: the text.
    """
    lines = [f'{"node":>16} {"rate":>6} {"sent":>8} {"lost":>6} {"p50 ms":>7} {"p99 ms":>8} '
             f'{"cpu us":>7} {"RSS start":>9} {"middle":>7} {"end":>7} {"kB/100k":>8}']
    for c in long:
        if c.error:
            lines.append(f'{c.node:>16} {c.rate_hz:6.0f}  ERROR {c.error.splitlines()[0]}')
            continue
        lines.append(f'{c.node:>16} {c.rate_hz:6.0f} {c.sent:8d} {c.lost:6d} '
                     f'{c.latency_p50_ms:7.2f} {c.latency_p99_ms:8.2f} {c.cpu_us_per_msg:7.1f} '
                     f'{c.rss_start_mb:9.1f} {c.rss_middle_mb:7.1f} {c.rss_end_mb:7.1f} '
                     f'{c.slope_kb_per_100k:8.1f}')
    return '\n'.join(lines)
