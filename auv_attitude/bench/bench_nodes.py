# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Node benchmarks: throughput, latency, CPU per message and memory, against a bare relay.

Each case runs three processes (:class:`auv_attitude.apps.runner.ProcessGroup`), in a namespace of
their own so other ROS processes on the machine cannot cross the streams:

* a paced **publisher** (``python -m auv_attitude.bench.bench_nodes publisher``) that sends
  sensor_msgs/Imu on ``imu/data_raw`` (RELIABLE, KEEP_LAST 1000) at a target rate: gravity plus
  1 mg of noise, small body rates plus 0.25 deg/s of noise, so the estimator does real work.
  ``header.stamp`` is the wall time (``time.time_ns``) just before the publish: it is the
  measurement time for the estimator and, since the node copies the input header into
  ``imu/data``, it is also the send time the receiver subtracts to get the latency;
* the **node under test**: ``attitude_estimator`` (shipped ``config/attitude_estimator.yaml``,
  ``node.reliability:=reliable``, ``node.depth:=1000``, ``method`` selectable) or
  ``imu_relay`` (:mod:`auv_attitude.bench.imu_relay`, the same QoS): ``relay`` is the plain
  relay (``node.max_batch:=1``, one message per callback), the rclpy ceiling the ratios are
  taken against; ``relay_batched`` (``--batched-relay``) is the relay with the estimator's
  batched taking (:mod:`auv_attitude.ros.queued`), the ceiling of that design;
  ``<method>:low_cpu`` (``--input-modes low_latency,low_cpu``) is the estimator with
  ``node.input_mode:=low_cpu`` (:mod:`auv_attitude.ros.periodic`; ``--period`` sets
  ``node.period``), beside the default low-latency mode;
* a **receiver** (``python -m auv_attitude.bench.bench_nodes receiver``) that records the stamp and
  the arrival wall time of every ``imu/data`` message.  The estimator builds and publishes
  only the outputs that have a subscriber; with ``--listen-all`` the receiver also subscribes
  (raw, counting only) to ``attitude/weights``, ``attitude/rpy`` and ``attitude/pose``, so the
  estimator pays for all four outputs.

Before the measured stream the publisher sends warm-up messages (``frame_id`` ``bench_warmup``)
until the receiver has seen one come through the node (it answers on ``bench/ready``), so
discovery and first-call costs stay out of the figures; the stream ends with a marker on
``bench/done`` (``frame_id`` ``samples=N``).  The driver samples the node's CPU time
(utime + stime of ``/proc/<pid>/stat``, all threads) and resident memory (``/proc/<pid>/statm``)
every 0.1 s.

A rate is *sustained* when nothing was lost or duplicated, the publisher kept its pace
(>= 95 % of the target) and the node kept up: the median latency of the last 10 % of the
stream stays under ``--max-lag-ms`` (a node slower than the input fills its 1000-message queue
first, so a short stream can be lossless and still not sustainable; the growing latency shows
it).  With ``--repeats``, a rate counts as sustained when most of its repeats sustained it.
These are benchmarks: they report, nothing asserts a wall-clock figure.  Relay and
estimator run alternately at each rate of one sweep, because the machine is shared and noisy:
compare the ratios, not absolute numbers of different runs.

This module is the command line (and the entry of the ``publisher`` and ``receiver`` roles);
the parts are :mod:`~auv_attitude.bench.publisher` and :mod:`~auv_attitude.bench.receiver`
(the two processes), :mod:`~auv_attitude.bench.cases` (one case, a sweep),
:mod:`~auv_attitude.bench.procfs` (the ``/proc`` sampling), :mod:`~auv_attitude.bench.stats`
(the figures of one stream) and :mod:`~auv_attitude.bench.report` (the summary, the tables,
the JSON).

Usage (from the checkout)::

    .venv/bin/python -m auv_attitude.bench.bench_nodes --rates 250,500,1000,1500,2000,3000
        --seconds 4 --methods weighted --long 1000000 --json runs/bench_nodes.json

(one command line; docs/BENCHMARKS.md has the figures and the commands behind them).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path
import shlex
import subprocess
import sys
import tempfile
import time

from auv_attitude.bench.cases import (case_line, NODE_DEPTH, node_name, RELAY, run_case,
                                      run_sweep)
from auv_attitude.bench.procfs import loadavg
from auv_attitude.bench.publisher import run_publisher
from auv_attitude.bench.receiver import run_receiver
from auv_attitude.bench.report import format_long, format_table, summarize, write_json
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.ros.node_params import INPUT_MODES

DEFAULT_RATES = (250.0, 500.0, 1000.0, 1500.0, 2000.0, 3000.0)


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(',') if v.strip()]


def _names(text: str) -> list[str]:
    names = [v.strip() for v in text.split(',') if v.strip()]
    for n in names:
        if n not in METHODS:
            raise argparse.ArgumentTypeError(f'unknown method {n!r}: {", ".join(METHODS)}')
    return names


def _modes(text: str) -> list[str]:
    modes = [v.strip() for v in text.split(',') if v.strip()]
    for m in modes:
        if m not in INPUT_MODES:
            raise argparse.ArgumentTypeError(f'unknown input mode {m!r}: {", ".join(INPUT_MODES)}')
    return modes


def _bench_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='python -m auv_attitude.bench.bench_nodes',
        description='Node benchmarks against a bare relay: throughput, latency, CPU, memory. '
                    '(Internal roles: "publisher ..." and "receiver ...".)')
    p.add_argument('--rates', type=_floats, default=list(DEFAULT_RATES),
                   help='comma-separated publish rates, Hz (default 250,...,3000)')
    p.add_argument('--seconds', type=float, default=4.0, help='stream length per case, s')
    p.add_argument('--methods', type=_names, default=['weighted'],
                   help='comma-separated estimator methods (the relay always runs too)')
    p.add_argument('--input-modes', type=_modes, default=[INPUT_MODES[0]],
                   help='comma-separated node.input_mode values each method runs in '
                        f'({", ".join(INPUT_MODES)}; default {INPUT_MODES[0]}); a method in a '
                        'mode other than the default is named <method>:<mode>')
    p.add_argument('--period', type=float, default=None,
                   help='node.period of the low_cpu cases, s (default: the shipped one)')
    p.add_argument('--repeats', type=int, default=1, help='cases per node and rate')
    p.add_argument('--long', type=int, default=0, metavar='N',
                   help='also stream N samples to each node for CPU and memory (0: skip)')
    p.add_argument('--long-rate', type=float, default=None,
                   help='rate of the long stream, Hz (default: the lowest highest-sustained '
                        'rate of the sweep, at most 2000)')
    p.add_argument('--long-nodes', type=str, default=None,
                   help='comma-separated nodes of the long stream (default: relay and methods)')
    p.add_argument('--max-lag-ms', type=float, default=50.0,
                   help='tail latency above which a node did not keep up, ms')
    p.add_argument('--variant', action='append', default=[], metavar='NAME=COMMAND',
                   help='also run each method with this command instead of the shipped '
                        'attitude_estimator (a candidate build, for before/after in one run). '
                        'For another checkout use "env -C DIR PYTHONPATH=DIR python -m ...": '
                        'python -m puts the current directory first on sys.path')
    p.add_argument('--batched-relay', action='store_true',
                   help='also run relay_batched, the relay with batched taking (node.max_batch)')
    p.add_argument('--listen-all', action='store_true',
                   help='the receiver also subscribes to attitude/weights, rpy and pose, so the '
                        'estimator builds and publishes all four outputs')
    p.add_argument('--log-dir', type=Path, help='keep the process logs here (default: temp)')
    p.add_argument('--json', type=Path, help='also write every figure as JSON here')
    return p


def _role(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog=f'python -m auv_attitude.bench.bench_nodes {argv[0]}')
    p.add_argument('--out', type=Path, required=True)
    p.add_argument('--namespace', default='')
    if argv[0] == 'publisher':
        p.add_argument('--rate', type=float, required=True)
        p.add_argument('--samples', type=int, required=True)
        p.add_argument('--seed', type=int, default=0)
        a = p.parse_args(argv[1:])
        return run_publisher(rate_hz=a.rate, samples=a.samples, out=a.out,
                             namespace=a.namespace, seed=a.seed)
    p.add_argument('--expect', type=int, required=True)
    p.add_argument('--listen-all', action='store_true')
    a = p.parse_args(argv[1:])
    return run_receiver(out=a.out, expect=a.expect, namespace=a.namespace,
                        listen_all=a.listen_all)


def _machine() -> dict:
    root = Path(__file__).resolve().parents[2]
    info = {'cpus': os.cpu_count(), 'loadavg': loadavg(), 'python': sys.version.split()[0],
            'rmw': os.environ.get('RMW_IMPLEMENTATION', 'default (rmw_fastrtps_cpp)')}
    try:
        info['git'] = subprocess.run(['git', '-C', str(root), 'describe', '--always', '--dirty'],
                                     capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return info


def _variants(specs: list[str]) -> dict[str, list[str]]:
    out = {}
    for spec in specs:
        name, sep, command = spec.partition('=')
        if not sep or not name.isidentifier() or not command.strip():
            raise SystemExit(f'bench_nodes: --variant expects NAME=COMMAND, got {spec!r}')
        out[name] = shlex.split(command)
    return out


def main(argv: list[str] | None = None) -> int:
    """
    Run the benchmark (or, with a first argument ``publisher``/``receiver``, one role).

    :param argv: command-line arguments (default ``sys.argv[1:]``).
    :return: exit code: 0, or 1 when a case failed to run.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ('publisher', 'receiver'):
        return _role(argv)
    args = _bench_parser().parse_args(argv)
    variants = _variants(args.variant)

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory(prefix='bench_nodes_') as tmp:
        log_dir = args.log_dir or Path(tmp)
        if args.rates:
            say(f'bench_nodes: rates {", ".join(f"{r:g}" for r in args.rates)} Hz, '
                f'{args.seconds:g} s each, relay and {", ".join(args.methods)}; logs in {log_dir}')
        start = time.monotonic()
        cases = run_sweep(args.rates, args.seconds, args.methods, log_dir=log_dir / 'sweep',
                          max_lag_ms=args.max_lag_ms, repeats=args.repeats, progress=say,
                          batched_relay=args.batched_relay, listen_all=args.listen_all,
                          variants=variants, input_modes=args.input_modes, period=args.period)
        summary = summarize(cases)
        if cases:
            print(format_table(cases, summary), flush=True)
        long = []
        if args.long > 0:
            best = [r for r in summary['highest_sustained_hz'].values() if r > 0]
            rate = args.long_rate or min([2000.0] + best)
            nodes = (args.long_nodes.split(',') if args.long_nodes
                     else [RELAY] + [node_name(m, mode) for m in args.methods
                                     for mode in args.input_modes])
            for node in nodes:
                say(f'bench_nodes: long stream, {node}, {args.long} samples at {rate:g} Hz '
                    f'(~{args.long / rate / 60:.1f} min)')
                res = run_case(node, rate, args.long, max_lag_ms=args.max_lag_ms,
                               log_dir=log_dir / f'long_{node}', keep_samples=True,
                               listen_all=args.listen_all, variants=variants,
                               period=args.period)
                long.append(res)
                say(case_line(res))
            print('\nlong stream (CPU per message, resident memory)\n' + format_long(long),
                  flush=True)
        if args.json is not None:
            write_json(args.json, {
                'machine': _machine(), 'wall_s': time.monotonic() - start,
                'config': {'rates': args.rates, 'seconds': args.seconds,
                           'methods': args.methods, 'repeats': args.repeats,
                           'max_lag_ms': args.max_lag_ms, 'node_depth': NODE_DEPTH,
                           'long': args.long, 'variants': variants,
                           'input_modes': args.input_modes, 'period': args.period,
                           'batched_relay': args.batched_relay,
                           'listen_all': args.listen_all},
                'cases': [dataclasses.asdict(c) for c in cases], 'summary': summary,
                'long': [dataclasses.asdict(c) for c in long]})
            say(f'bench_nodes: wrote {args.json}')
    failed = [c for c in cases + long if c.error]
    for c in failed:
        say(f'bench_nodes: {c.node} at {c.rate_hz:g} Hz failed: {c.error}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
