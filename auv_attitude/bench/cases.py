# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The node benchmark's cases: one node at one rate (:func:`run_case`), and a sweep of them.

A case runs three processes (:class:`auv_attitude.apps.runner.ProcessGroup`) in a namespace of
their own: the paced publisher (:mod:`auv_attitude.bench.publisher`), the node under test
(:func:`node_argv`: ``attitude_estimator`` with a method, a variant's command or an input
mode, or the bare relay :mod:`auv_attitude.bench.imu_relay`, all with the same QoS) and the
receiver (:mod:`auv_attitude.bench.receiver`), while the driver samples the node's CPU time and
memory from ``/proc`` (:mod:`auv_attitude.bench.procfs`) every :data:`SAMPLE_PERIOD`; the
outcome is a :class:`CaseResult`.  :func:`run_sweep` runs the relay and the estimators at each
rate, alternately.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
import sys
import time

from auv_attitude.apps.runner import config_file, node_command, ProcessGroup
from auv_attitude.bench.procfs import cpu_of, loadavg, proc_sample
from auv_attitude.bench.stats import interp, rss_profile, stream_stats
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.ros.node_params import INPUT_MODES, LAUNCH_START
import numpy as np

RELAY = 'relay'
RELAY_BATCHED = 'relay_batched'
#: The relays: node name -> extra ROS arguments.
RELAYS = {RELAY: ['-p', 'node.max_batch:=1'], RELAY_BATCHED: []}
#: Subscription depth of the node under test (both nodes), messages.
NODE_DEPTH = 1000
#: Seconds between two samples of the node's CPU time and memory.
SAMPLE_PERIOD = 0.1


@dataclasses.dataclass
class CaseResult:
    """
    Everything measured in one case (one node at one rate).

    Latencies in ms from the publish to the arrival at the receiver; ``cpu_us_per_msg`` is the
    node process's CPU time over the stream (first send to last arrival) per message it handled;
    ``cpu_util`` the same CPU time over that wall time (1.0 = one core); ``other_received``
    the messages that came on :data:`~auv_attitude.bench.receiver.OTHER_OUTPUTS` (with
    ``listen_all``).
    """

    node: str
    rate_hz: float
    samples: int
    repeat: int = 0
    sent: int = 0
    received: int = 0
    unique: int = 0
    lost: int = 0
    duplicates: int = 0
    out_of_order: int = 0
    loss_fraction: float = float('nan')
    latency_p50_ms: float = float('nan')
    latency_p99_ms: float = float('nan')
    latency_max_ms: float = float('nan')
    tail_lag_ms: float = float('nan')
    pub_rate_hz: float = float('nan')
    pub_late: int = 0
    cpu_s: float = float('nan')
    cpu_us_per_msg: float = float('nan')
    cpu_util: float = float('nan')
    rss_start_mb: float = float('nan')
    rss_middle_mb: float = float('nan')
    rss_end_mb: float = float('nan')
    slope_kb_per_100k: float = float('nan')
    pub_cpu_util: float = float('nan')
    rx_cpu_util: float = float('nan')
    other_received: int = 0
    loadavg: str = ''
    sustained: bool = False
    error: str | None = None
    trace: dict | None = None


def node_name(method: str, input_mode: str = INPUT_MODES[0]) -> str:
    """
    Return the name of an estimator case: the method, with ``:<input mode>`` unless the default.

    :param method: estimator method, or ``'<method>+<variant>'``.
    :param input_mode: the node's ``node.input_mode``.
    :return: e.g. ``'improved'`` or ``'improved:low_cpu'``.
    """
    return method if input_mode == INPUT_MODES[0] else f'{method}:{input_mode}'


def node_argv(node: str, *, namespace: str, depth: int = NODE_DEPTH,
              variants: dict[str, list[str]] | None = None,
              period: float | None = None) -> list[str]:
    """
    Return the command of the node under test.

    :param node: ``'relay'``, ``'relay_batched'``, an estimator method (``'weighted'`` ...), or
        ``'<method>+<variant>'``: the method run by the command of that variant; either
        followed by ``':<input mode>'`` for another ``node.input_mode`` (:func:`node_name`).
    :param namespace: ROS namespace of the case.
    :param depth: subscription depth (``node.depth``), messages.
    :param variants: {variant name: argv prefix} of candidate builds of the estimator (for
        before/after comparisons in one run); the ROS arguments are appended.
    :param period: ``node.period`` of a low_cpu case, s (None: the shipped default).
    :return: argv.
    """
    qos = ['-p', 'node.reliability:=reliable', '-p', f'node.depth:={int(depth)}',
           '-r', f'__ns:={namespace}']
    if node in RELAYS:
        return ([sys.executable, '-m', 'auv_attitude.bench.imu_relay', '--ros-args'] + qos
                + RELAYS[node])
    node, _, mode = node.partition(':')
    if mode and mode not in INPUT_MODES:
        raise ValueError(f'unknown input mode {mode!r}: {", ".join(INPUT_MODES)}')
    if mode and mode != INPUT_MODES[0]:
        qos += ['-p', f'node.input_mode:={mode}']
        if period is not None:
            qos += ['-p', f'node.period:={float(period)!r}']
    method, _, variant = node.partition('+')
    if method not in METHODS:
        raise ValueError(f'unknown node {node!r}: {", ".join(RELAYS)} or one of '
                         f'{", ".join(METHODS)}')
    if variant:
        if variant not in (variants or {}):
            raise ValueError(f'unknown variant {variant!r} of node {node!r}')
        prefix = list(variants[variant])
    else:
        prefix = node_command('attitude_estimator')
    return prefix + [
        '--ros-args', '--params-file', str(config_file('attitude_estimator.yaml')),
        '-p', f'method:={method}'] + [  # the samples are a simulated launch
        arg for k, v in LAUNCH_START.items() for arg in ('-p', f'{k}:={v}')] + qos


def _self_command(role: str, *args: str) -> list[str]:
    return [sys.executable, '-m', 'auv_attitude.bench.bench_nodes', role, *args]


def run_case(node: str, rate_hz: float, samples: int, *, log_dir: Path,
             max_lag_ms: float = 50.0, seed: int = 0, timeout: float | None = None,
             keep_samples: bool = False, listen_all: bool = False,
             variants: dict[str, list[str]] | None = None,
             period: float | None = None) -> CaseResult:
    """
    Run one case: publisher -> node -> receiver, with the node's CPU and memory sampled.

    :param node: ``'relay'``, an estimator method or ``'<method>+<variant>'``.
    :param rate_hz: publish rate, Hz.
    :param samples: measured messages.
    :param log_dir: folder for the process logs and the intermediate files of this case.
    :param max_lag_ms: tail latency above which the node did not keep up, ms.
    :param seed: seed of the signal noise.
    :param timeout: wall-time limit of the case, s (default: 60 s + 3 x the stream).
    :param keep_samples: also attach the CPU/RSS samples (``result.trace``, at most 2000).
    :param listen_all: the receiver also subscribes to
        :data:`~auv_attitude.bench.receiver.OTHER_OUTPUTS`.
    :param variants: see :func:`node_argv`.
    :param period: see :func:`node_argv`.
    :return: the result; ``error`` set when a process failed or the case timed out.
    """
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    result = CaseResult(node=node, rate_hz=float(rate_hz), samples=int(samples))
    tag = node.replace('+', '_').replace(':', '_')
    namespace = f'/bench_{os.getpid()}_{tag}_{int(rate_hz)}_{int(time.time() * 1e3) % 10 ** 7}'
    pub_out, rx_out = log_dir / 'publisher.json', log_dir / 'receiver.npz'
    for stale in (pub_out, rx_out):
        stale.unlink(missing_ok=True)
    if timeout is None:
        timeout = 60.0 + 3.0 * samples / rate_hz
    trace_t, trace_cpu, trace_rss, others = [], [], [], []
    load_before = loadavg()
    with ProcessGroup(log_dir) as group:
        proc = group.start('node', node_argv(node, namespace=namespace, variants=variants,
                                             period=period))
        group.start('receiver', _self_command(
            'receiver', '--expect', str(samples), '--out', str(rx_out), '--namespace', namespace,
            *(['--listen-all'] if listen_all else [])))
        group.start('publisher', _self_command(
            'publisher', '--rate', repr(float(rate_hz)), '--samples', str(samples),
            '--out', str(pub_out), '--namespace', namespace, '--seed', str(seed)))
        deadline = time.monotonic() + timeout
        receiver = group.procs['receiver']
        while receiver.poll() is None:
            try:
                cpu, rss = proc_sample(proc.pid)
            except (OSError, ValueError, IndexError):
                break
            trace_t.append(time.time())
            trace_cpu.append(cpu)
            trace_rss.append(rss)
            others.append(cpu_of(group.procs['publisher'].pid, receiver.pid))
            failed = group.failed()
            if failed:
                result.error = ', '.join(f'{n} exited with {rc}' for n, rc in failed)
                break
            if proc.poll() is not None:
                result.error = f'node exited with {proc.returncode}'
                break
            if time.monotonic() > deadline:
                result.error = f'timed out after {timeout:.0f} s'
                break
            time.sleep(SAMPLE_PERIOD)
        if result.error is None and receiver.returncode not in (0, None):
            result.error = f'receiver exited with {receiver.returncode}'
    result.loadavg = f'{load_before} -> {loadavg()}'
    if result.error is None and not (pub_out.is_file() and rx_out.is_file()):
        result.error = 'the publisher or the receiver wrote no result'
    if result.error is not None:
        tails = '\n'.join(f'--- {n}.log\n{group.log_tail(n)}' for n in group.procs)
        result.error += '\n' + tails
        return result
    pub = json.loads(pub_out.read_text())
    with np.load(rx_out) as rx:
        stamps, recv = rx['stamps'], rx['recv']
        result.other_received = int(rx['other_counts'].sum())
    stats = stream_stats(pub['sent'], stamps, recv)
    for key, value in stats.items():
        if hasattr(result, key):
            setattr(result, key, value)
    result.pub_rate_hz = float(pub['rate_hz'])
    result.pub_late = int(pub['late_by_a_period'])
    t_first = pub['t_first_ns'] / 1e9
    t_last = max(pub['t_last_ns'], int(recv.max()) if recv.size else 0) / 1e9
    if len(trace_t) >= 2 and trace_t[0] <= t_first and trace_t[-1] >= t_last:
        cpu_s = interp(trace_t, trace_cpu, t_last) - interp(trace_t, trace_cpu, t_first)
        result.cpu_s = cpu_s
        handled = max(result.unique, 1)
        result.cpu_us_per_msg = cpu_s / handled * 1e6
        result.cpu_util = cpu_s / max(t_last - t_first, 1e-9)
        for i, key in enumerate(('pub_cpu_util', 'rx_cpu_util')):
            series = [o[i] for o in others]
            if all(math.isfinite(v) for v in series):
                setattr(result, key, (interp(trace_t, series, t_last)
                                      - interp(trace_t, series, t_first))
                        / max(t_last - t_first, 1e-9))
    mem = rss_profile(trace_t, trace_rss, t_start=t_first, t_end=pub['t_last_ns'] / 1e9,
                      rate_hz=rate_hz)
    for key in ('rss_start_mb', 'rss_middle_mb', 'rss_end_mb', 'slope_kb_per_100k'):
        setattr(result, key, mem[key])
    result.sustained = bool(result.lost == 0 and result.duplicates == 0
                            and result.unique == result.sent
                            and result.pub_rate_hz >= 0.95 * rate_hz
                            and result.tail_lag_ms <= max_lag_ms)
    if keep_samples:
        keep = np.unique(np.linspace(0, len(trace_t) - 1, min(len(trace_t), 2000)).astype(int))
        result.trace = {'t_s': [trace_t[i] - t_first for i in keep],
                        'cpu_s': [trace_cpu[i] for i in keep],
                        'rss_mb': [trace_rss[i] / 2 ** 20 for i in keep]}
    return result


def run_sweep(rates, seconds: float, methods, *, log_dir: Path, max_lag_ms: float = 50.0,
              repeats: int = 1, progress=None, batched_relay: bool = False,
              listen_all: bool = False,
              variants: dict[str, list[str]] | None = None,
              input_modes=(INPUT_MODES[0],), period: float | None = None) -> list[CaseResult]:
    """
    Run the relay and each estimator method at every rate, alternately (one run, side by side).

    The order within a rate alternates (relay first, then last) so a slow drift of the
    machine's load does not favour one node.

    :param rates: publish rates, Hz.
    :param seconds: length of each stream, s.
    :param methods: estimator methods, e.g. ``['weighted']``; each is also run by every
        variant (``'weighted+<variant>'``).
    :param log_dir: folder for the logs (one sub-folder per case).
    :param max_lag_ms: see :func:`run_case`.
    :param repeats: cases per node and rate.
    :param progress: optional callable taking one line of text.
    :param batched_relay: also run ``relay_batched``.
    :param listen_all: see :func:`run_case`.
    :param variants: see :func:`node_argv`.
    :param input_modes: the ``node.input_mode`` values each method (and variant) runs in.
    :param period: see :func:`node_argv`.
    :return: one result per case, in the order run.
    """
    results = []
    nodes = [RELAY] + ([RELAY_BATCHED] if batched_relay else [])
    for m in methods:
        nodes += [node_name(name, mode) for name in [m] + [f'{m}+{v}' for v in (variants or {})]
                  for mode in input_modes]
    for i, rate in enumerate(rates):
        for rep in range(repeats):
            order = nodes if (i + rep) % 2 == 0 else nodes[::-1]
            for node in order:
                samples = max(2, int(round(rate * seconds)))
                res = run_case(node, rate, samples, max_lag_ms=max_lag_ms, variants=variants,
                               listen_all=listen_all, period=period,
                               log_dir=Path(log_dir) / f'{node}_{int(rate)}Hz_{rep}')
                res.repeat = rep
                results.append(res)
                if progress is not None:
                    progress(case_line(res))
    return results


def case_line(r: CaseResult) -> str:
    """Return the one-line progress report of a case."""
    if r.error:
        return f'{r.node:>16} {r.rate_hz:7.0f} Hz  ERROR {r.error.splitlines()[0]}'
    return (f'{r.node:>16} {r.rate_hz:7.0f} Hz  sent {r.sent:7d} lost {r.lost:6d} '
            f'dup {r.duplicates:4d}  p50 {r.latency_p50_ms:7.2f} ms  p99 '
            f'{r.latency_p99_ms:8.2f} ms  lag {r.tail_lag_ms:8.2f} ms  '
            f'cpu {r.cpu_us_per_msg:6.1f} us/msg  {"ok" if r.sustained else "NOT sustained"}')
