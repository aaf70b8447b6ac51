# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The node benchmark's statistics of one stream: losses, duplicates, latency, memory growth.

Pure functions of the numbers a case recorded (no rclpy, no processes): :func:`stream_stats`
counts what the receiver got against what the publisher sent and summarises the latency,
:func:`rss_profile` the node's resident memory over the stream, and :func:`interp` reads a
sampled series (the node's CPU time) at a wall time.  The reduction of a whole sweep is
:func:`auv_attitude.bench.report.summarize`.
"""

from __future__ import annotations

import numpy as np


def stream_stats(sent: int, stamps_ns, recv_ns, *, tail_fraction: float = 0.1) -> dict:
    """
    Count losses and duplicates of one stream and summarise its latency.

    Messages are identified by their stamp (the publisher makes every stamp unique).

    :param sent: number of messages the publisher sent.
    :param stamps_ns: (M,) int stamps of the received messages, in arrival order, ns.
    :param recv_ns: (M,) int arrival wall times, ns (same clock as the stamps).
    :param tail_fraction: share of the stream, at its end, whose median latency is the lag.
    :return: dict with received, unique, lost, duplicates, out_of_order, loss_fraction and
        latency_{p50,p99,max}_ms, tail_lag_ms (NaN when nothing arrived).
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    recv = np.asarray(recv_ns, dtype=np.int64)
    if stamps.shape != recv.shape:
        raise ValueError('stamps_ns and recv_ns must have the same length')
    received = int(stamps.size)
    unique = int(np.unique(stamps).size)
    lost = max(int(sent) - unique, 0)
    out = {'sent': int(sent), 'received': received, 'unique': unique, 'lost': lost,
           'duplicates': received - unique,
           'out_of_order': int(np.count_nonzero(np.diff(stamps) < 0)) if received > 1 else 0,
           'loss_fraction': lost / sent if sent > 0 else 0.0}
    nan = float('nan')
    if received == 0:
        out.update(latency_p50_ms=nan, latency_p99_ms=nan, latency_max_ms=nan,
                   tail_lag_ms=nan)
        return out
    lat_ms = (recv - stamps) / 1e6
    tail = lat_ms[-max(1, int(round(received * tail_fraction))):]
    out.update(latency_p50_ms=float(np.median(lat_ms)),
               latency_p99_ms=float(np.percentile(lat_ms, 99)),
               latency_max_ms=float(lat_ms.max()), tail_lag_ms=float(np.median(tail)))
    return out


def rss_profile(t_s, rss_bytes, *, t_start: float, t_end: float, rate_hz: float,
                skip_fraction: float = 0.1) -> dict:
    """
    Summarise resident memory over a stream: start, middle, end and the growth per message.

    :param t_s: (K,) sample wall times, s.
    :param rss_bytes: (K,) resident set sizes, bytes.
    :param t_start: wall time of the first message, s.
    :param t_end: wall time of the last message, s.
    :param rate_hz: message rate, Hz (converts time into messages handled).
    :param skip_fraction: share of the stream at its start left out of the slope (warm-up).
    :return: dict with rss_{start,middle,end}_mb and slope_kb_per_100k (least squares over
        the stream after the skipped part; NaN with fewer than 3 samples).
    """
    t = np.asarray(t_s, dtype=float)
    rss = np.asarray(rss_bytes, dtype=float)
    inside = (t >= t_start) & (t <= t_end)
    t_in, rss_in = t[inside], rss[inside]
    nan = float('nan')
    if t_in.size == 0:
        return {'rss_start_mb': nan, 'rss_middle_mb': nan, 'rss_end_mb': nan,
                'slope_kb_per_100k': nan, 'rss_samples': 0}

    def at(when: float) -> float:
        return float(rss_in[np.argmin(np.abs(t_in - when))]) / 2 ** 20

    fit = t_in >= t_start + skip_fraction * (t_end - t_start)
    slope = nan
    if np.count_nonzero(fit) >= 3:
        msgs = (t_in[fit] - t_start) * rate_hz
        if np.ptp(msgs) > 0:
            slope = float(np.polyfit(msgs, rss_in[fit], 1)[0]) * 1e5 / 1024.0
    return {'rss_start_mb': at(t_start), 'rss_middle_mb': at(0.5 * (t_start + t_end)),
            'rss_end_mb': at(t_end), 'slope_kb_per_100k': slope,
            'rss_samples': int(t_in.size)}


def interp(t_s, values, when: float) -> float:
    """Return the series ``values`` sampled at ``t_s`` (s), linearly interpolated at ``when``."""
    return float(np.interp(when, np.asarray(t_s, dtype=float), np.asarray(values, dtype=float)))
