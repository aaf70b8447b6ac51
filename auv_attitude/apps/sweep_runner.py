# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Running a sweep: the sweep file, the cell cache, Dask, the tables.

The grid and its cells are :mod:`auv_attitude.core.analysis.sweep`.

``auv-attitude sweep`` reads its axes from the command line and/or a YAML sweep file
(:func:`load_sweep_file`), makes one :class:`~auv_attitude.core.analysis.sweep.CellTask` per cell
(:func:`make_tasks`), and computes the cells that its output folder does not hold yet
(:func:`run_sweep`): in this process (``workers=0``) or on Dask, a ``LocalCluster`` of worker
processes with one thread each, or an existing cluster given by its scheduler address.  Each
finished cell is written at once to ``OUT/cells/<key>.json`` (atomically), so an interrupted
sweep resumes where it stopped and a rerun computes nothing.  The tables
(``results.csv``/``.json``: one row per cell and method; ``crossings.csv``/``.json``: where
each method crosses the threshold along each axis) are made from the cell files in cell
order, so they are the same whatever ran the cells.

A sweep file (every key optional; the command line adds axes and cells and overrides the
rest)::

    design: grid            # grid | oneway | cells
    axes:
      gyro_bias: [0.25, 0.5, 1, 2, 4]
      gyro_misalignment: log:0.5:8:5
    cells:                  # with design: cells
      - {gyro_bias: 2, noise_reading: per_sample}
    runs: 500
    seed: 1
    rate_hz: 100.0
    duration: 20.0
    disperse: false
    methods: [accel, gyro, complementary, weighted, improved]
    threshold: 1.0
    magnetometer: false     # true: every method with use_mag, the heading scored (and
                            # undisturbed beside it); axes sim.mag.* vary the magnetometer
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
from pathlib import Path
import time
from typing import Any, Callable, Mapping, Sequence

from auv_attitude import __version__
from auv_attitude.apps.outputs import check_output, OutputError
from auv_attitude.core.analysis import montecarlo, sweep
from auv_attitude.core.analysis import warm as compiled
from auv_attitude.core.estimation import estimators
from auv_attitude.core.files import write_atomic, write_json
from auv_attitude.core.params import ConfigError, shown

#: What a sweep writes in its output folder (and all a folder it reuses may hold).
ENTRIES = ('sweep.json', 'cells', 'results.csv', 'results.json', 'crossings.csv',
           'crossings.json', 'plots')
#: The manifest's ``kind``: how a folder is recognised as a sweep's output.
KIND = 'auv-attitude sweep'
#: Seconds to wait for the scheduler given by ``--scheduler``: for the TCP connection, then
#: again for the Dask handshake, then for the client's registration.
SCHEDULER_TIMEOUT_S = 10.0
#: Most cells a sweep takes (each is a Monte Carlo); checked before any cell is built.
MAX_CELLS = 10_000
#: Seconds per run, sample and method of a cell's Monte Carlo on one core, measured on this
#: machine idle (500 runs x 2001 samples x 5 methods in 7.3 s, docs/SWEEP.md); a loaded machine
#: takes up to ten times longer, so the estimate is a lower bound.
SECONDS_PER_RUN_SAMPLE_METHOD = 1.5e-6
#: Longest sweep started without ``--max-hours``, h (at the estimate's idle rate).
DEFAULT_MAX_HOURS = 2.0
#: The words of the printed crossing table (and the README's) for the statuses of
#: crossings.csv: the metric is already above the threshold at the smallest value of the
#: axis, or below it over the whole axis.
STATUS_WORDS = {'below_grid': 'above', 'beyond_grid': 'below'}
FILE_KEYS = ('design', 'axes', 'cells', 'runs', 'seed', 'rate_hz', 'duration', 'disperse',
             'methods', 'threshold', 'magnetometer')

Say = Callable[[str], None]


@dataclasses.dataclass
class SweepSpec:
    """What to sweep: axes {name: values}, design, cells, and the Monte Carlo settings."""

    axes: dict = dataclasses.field(default_factory=dict)
    design: str = 'grid'
    cells: list = dataclasses.field(default_factory=list)
    runs: int = 500
    seed: int = 1
    rate_hz: float = 100.0
    duration: float | None = None
    disperse: bool = False
    methods: tuple = tuple(estimators.METHODS)
    threshold: float = 1.0
    magnetometer: bool = False


def _cell_entry(entry: Any, where: str) -> dict:
    if not isinstance(entry, Mapping) or not entry:
        raise ConfigError(f'{where}: a cell is a mapping {{axis: value}}, got {shown(entry)}')
    out = {}
    for name, value in entry.items():
        out[str(name)] = sweep.axis_values(str(name), [value])[0]
    return out


def parse_cell(text: str) -> dict:
    """
    Return a cell given on the command line: ``NAME=VALUE`` pairs separated by spaces.

    :param text: e.g. ``'gyro_bias=2 noise_reading=per_sample'``.
    :return: {axis: value}.
    :raises ConfigError: for a bad entry.
    """
    import yaml
    cell = {}
    for item in text.split():
        name, value = sweep.parse_assignment(item)
        cell[name] = yaml.safe_load(value)
    return _cell_entry(cell, f'--cell {shown(text)}')


def load_sweep_file(path: Path) -> dict[str, Any]:
    """
    Read a YAML sweep file (module docstring) into keyword values of :class:`SweepSpec`.

    :param path: the file.
    :return: {key: value} for the keys the file sets, axes and cells checked.
    :raises ConfigError: for a file that cannot be read, an unknown key or a bad value.
    """
    import yaml
    try:
        tree = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    except OSError as err:
        raise ConfigError(f'cannot read sweep file {path}: {err.strerror}') from None
    except yaml.YAMLError as err:
        raise ConfigError(f'sweep file {path} is not valid YAML: '
                          f'{" ".join(str(err).split())}') from None
    if not isinstance(tree, Mapping):
        raise ConfigError(f'sweep file {path}: expected a mapping at the top level')
    unknown = sorted(set(map(str, tree)) - set(FILE_KEYS))
    if unknown:
        raise ConfigError(f'sweep file {path}: unknown key {shown(unknown[0])}; known: '
                          f'{", ".join(FILE_KEYS)}')
    out = dict(tree)
    if 'axes' in out:
        if not isinstance(out['axes'], Mapping):
            raise ConfigError(f'sweep file {path}: axes is a mapping {{name: values}}')
        out['axes'] = {str(n): sweep.axis_values(str(n), v) for n, v in out['axes'].items()}
    if 'cells' in out:
        if not isinstance(out['cells'], list):
            raise ConfigError(f'sweep file {path}: cells is a list of mappings')
        out['cells'] = [_cell_entry(c, f'sweep file {path}') for c in out['cells']]
    if isinstance(out.get('methods'), str):
        out['methods'] = [m.strip() for m in out['methods'].split(',') if m.strip()]
    for key in ('runs', 'seed', 'rate_hz', 'duration', 'threshold'):
        if key in out:
            v = out[key]
            number = isinstance(v, (int, float)) and not isinstance(v, bool)
            if key in ('runs', 'seed'):
                low = 1 if key == 'runs' else 0
                if not (number and isinstance(v, int) and v >= low):
                    raise ConfigError(f'sweep file {path}: {key} {shown(v)} is not an integer '
                                      f'>= {low}')
            elif not (number and math.isfinite(v) and v > 0):
                raise ConfigError(f'sweep file {path}: {key} {shown(v)} is not a finite '
                                  'number > 0')
    for key in ('disperse', 'magnetometer'):
        if key in out and not isinstance(out[key], bool):
            raise ConfigError(f'sweep file {path}: {key} is true or false')
    return out


def check_methods(methods: Sequence[str]) -> tuple:
    """
    Check the methods of a sweep (the registry's methods and the Monte Carlo's named variants).

    :param methods: names.
    :return: the names as a tuple.
    :raises ConfigError: for none, an unknown or a repeated name.
    """
    known = montecarlo.DEFAULT_METHODS
    methods = tuple(methods)
    if not methods or len(set(methods)) != len(methods) or any(m not in known for m in methods):
        raise ConfigError(f'methods {shown(",".join(map(str, methods)))}: expected distinct '
                          f'names among {", ".join(known)}')
    return methods


def count_cells(spec: SweepSpec) -> int:
    """
    Return how many cells the sweep has (an upper bound for ``oneway``), without building them.

    :param spec: the sweep.
    :return: the count.
    """
    lengths = [len(v) for v in spec.axes.values()]
    if spec.design == 'grid':
        return math.prod(lengths) if lengths else 0
    if spec.design == 'oneway':
        return 1 + sum(lengths)
    return len(spec.cells)


def check_size(spec: SweepSpec, samples: int, *, workers: int, cells: int | None = None,
               max_hours: float = DEFAULT_MAX_HOURS) -> float:
    """
    Refuse a sweep too large to start, before any cell is built; return its estimated time.

    :param spec: the sweep.
    :param samples: samples per run.
    :param workers: cells computed at once (1 for the serial run).
    :param cells: the cell count (default :func:`count_cells`).
    :param max_hours: the longest estimated time accepted, h.
    :return: the estimated time, s (at the idle rate: a lower bound).
    :raises OutputError: more than :data:`MAX_CELLS` cells, or an estimate above
        ``max_hours``; one line with the count and the estimate.
    """
    cells = count_cells(spec) if cells is None else cells
    per_cell = spec.runs * samples * len(spec.methods) * SECONDS_PER_RUN_SAMPLE_METHOD
    estimate = cells * per_cell / max(workers, 1)
    if cells > MAX_CELLS:
        raise OutputError(f'the sweep has {cells} cells, more than the {MAX_CELLS} it takes '
                          f'(at least {duration_text(estimate)} of compute); use fewer values '
                          'per axis or fewer axes')
    if estimate > max_hours * 3600.0:
        raise OutputError(f'the sweep would take at least {duration_text(estimate)} ({cells} '
                          f'cells x {spec.runs} runs x {samples} samples x {len(spec.methods)} '
                          f'methods on {max(workers, 1)} worker(s), at the idle speed of '
                          f'this machine), more than --max-hours {max_hours:g}; shrink it or '
                          'raise --max-hours')
    return estimate


def duration_text(seconds: float) -> str:
    """Return a duration in words: s, min, h or days."""
    if seconds >= 2 * 86400:
        return f'{seconds / 86400:.1f} days'
    if seconds >= 2 * 3600:
        return f'{seconds / 3600:.1f} h'
    if seconds >= 120:
        return f'{seconds / 60:.0f} min'
    return f'{seconds:.0f} s'


def make_tasks(spec: SweepSpec, flat_sim: Mapping[str, Any],
               params: estimators.EstimatorParams) -> tuple[list, dict]:
    """
    Expand the sweep into tasks, every cell validated and keyed, before any work.

    :param spec: the sweep.
    :param flat_sim: flat launch_sim parameters (the duration override already applied).
    :param params: base estimator parameters.
    :return: (tasks in cell order, {axis: baseline value}).
    :raises ConfigError: for a bad axis, cell or a cell whose configuration is refused.
    """
    config, _ = sweep.apply_cell({}, flat_sim, params)
    names = list(spec.axes) + [n for c in spec.cells for n in c if n not in spec.axes]
    base = {n: sweep.baseline(n, config, params) for n in names}
    cells = sweep.expand(spec.axes, design=spec.design, cells=spec.cells, base=base)
    digest = sweep.code_digest()
    tasks, seen = [], {}  # key -> cell: the duplicate check is linear in the cells
    for cell in cells:
        cfg, par = sweep.apply_cell(cell, flat_sim, params)
        if spec.magnetometer and not cfg.mag.enabled:
            raise ConfigError(f'cell {sweep.describe(cell)}: the sweep has the magnetometer on '
                              'but mag.enabled is false')
        task = sweep.CellTask(cell=cell, config=cfg, params=par, runs=spec.runs, seed=spec.seed,
                              rate_hz=spec.rate_hz, disperse=spec.disperse,
                              methods=tuple(spec.methods), use_mag=spec.magnetometer)
        key = sweep.cell_key(task, version=__version__, digest=digest)
        if key in seen:
            raise ConfigError(f'cells {sweep.describe(seen[key])} and {sweep.describe(cell)} '
                              'give the same configuration; drop one')
        seen[key] = cell
        tasks.append(dataclasses.replace(task, key=key))
    return tasks, base


def describe_key(tasks: Sequence[sweep.CellTask], key: str) -> str:
    """Return the description of the task with this key."""
    return next(sweep.describe(t.cell) for t in tasks if t.key == key)


def check_out(out: Path, inputs) -> bool:
    """
    Check ``--out``: a new folder, an empty one, or an earlier sweep's output (reused).

    :param out: the folder.
    :param inputs: the paths the sweep reads.
    :return: whether it is an earlier sweep's output.
    :raises OutputError: for anything else (nothing of the user's is ever overwritten).
    """
    out = Path(out)
    if not out.is_dir() or out.is_symlink():
        check_output('--out', out, kind='folder', inputs=inputs)
        return False
    try:
        entries = sorted(os.listdir(out))
    except OSError as err:
        raise OutputError(f'--out {out} cannot be listed ({err.strerror})') from None
    if not entries:
        check_output('--out', out, kind='folder', inputs=inputs, may_exist=True)
        return False
    other = [e for e in entries if e not in ENTRIES and not e.startswith('.')]
    try:
        manifest = json.loads((out / 'sweep.json').read_text(encoding='utf-8'))
        ours = isinstance(manifest, dict) and manifest.get('kind') == KIND
    except (OSError, ValueError):
        ours = False
    if other or not ours:
        held = ', '.join(other[:3]) if other else 'no sweep.json of an earlier sweep'
        raise OutputError(f'--out {out} exists and is not an earlier sweep output ({held}); '
                          'choose another --out (a sweep reuses only its own folder)')
    check_output('--out', out, kind='folder', inputs=inputs, may_exist=True)
    return True


def cell_path(out: Path, key: str) -> Path:
    """Return the cache file of a cell."""
    return Path(out) / 'cells' / f'{key}.json'


def load_cell(out: Path, key: str) -> dict | None:
    """
    Return a cached cell record, or None when there is none (or it is unreadable or stale).

    :param out: the sweep folder.
    :param key: the cell's key.
    :return: the record or None.
    """
    try:
        rec = json.loads(cell_path(out, key).read_text(encoding='utf-8'))
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get('key') != key or \
            rec.get('format') != sweep.CELL_FORMAT or not isinstance(rec.get('methods'), dict):
        return None
    return rec


def check_scheduler_address(address: str) -> tuple[str, str]:
    """
    Parse a ``--scheduler`` address the way Dask does, before connecting.

    :param address: e.g. ``tcp://127.0.0.1:8786`` (a bare ``HOST:PORT`` is tcp).
    :return: (the address with its scheme, ``HOST:PORT``).
    :raises ConfigError: an address that cannot be parsed, a scheme other than tcp or tls, or
        no port; one line.
    """
    from distributed.comm.addressing import parse_address, parse_host_port
    text = str(address).strip()
    try:
        scheme, loc = parse_address(text if '://' in text else f'tcp://{text}')
        if scheme not in ('tcp', 'tls'):
            raise ValueError(f'scheme {scheme!r}: expected tcp:// or tls://')
        host, port = parse_host_port(loc)
        if not host or not 0 < int(port) < 65536:
            raise ValueError('expected HOST:PORT with a port in 1-65535')
    except (ValueError, TypeError) as err:
        raise ConfigError(f'--scheduler {shown(address)} is not an address Dask can parse '
                          f'({" ".join(str(err).split())[:120]}); expected '
                          'tcp://HOST:PORT') from None
    return f'{scheme}://{loc}', loc


def probe_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT_S) -> None:
    """
    Connect to a Dask scheduler and complete its handshake, each step within ``timeout``.

    Dask's own client waits without a limit for the handshake of a peer that accepts the TCP
    connection and says nothing, and reads the first 8 bytes of any answer as the length of a
    message to allocate (an HTTP server's ``HTTP/1.1`` is 3.5e18 bytes); this probe says
    either in one line instead.

    :param address: the parsed address (:func:`check_scheduler_address`).
    :param timeout: seconds for the connection, and again for the handshake.
    :raises ConfigError: naming what the peer did.
    """
    import asyncio
    from distributed.comm import connect

    async def handshake():
        comm = await connect(address, timeout=timeout)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(handshake(), 2 * timeout))
    except (asyncio.TimeoutError, TimeoutError):
        raise ConfigError(f'--scheduler {address}: the peer accepts TCP but did not complete a '
                          f'Dask handshake within {timeout:g} s; is a Dask scheduler '
                          'listening there (not its dashboard, not another service)?') from None
    except OSError as err:
        raise ConfigError(f'--scheduler {address}: cannot connect within {timeout:g} s '
                          f'({" ".join(str(err).split())[:160]}); is `dask scheduler` '
                          'running there? (docs/SWEEP.md)') from None
    except Exception as err:  # MemoryError, ValueError, msgpack errors: not Dask's protocol
        raise ConfigError(f'--scheduler {address}: the peer answered, but not as a Dask '
                          f'scheduler ({type(err).__name__}: {" ".join(str(err).split())[:100]});'
                          " is it the dashboard's port or another service?") from None


def _importable(name: str = 'auv_attitude'):
    """Return (True, where) when ``name`` imports in this process, else (False, the error)."""
    import importlib
    try:
        module = importlib.import_module(name)
    except Exception as err:  # ModuleNotFoundError and anything its import raises
        return False, f'{type(err).__name__}: {err}'
    return True, str(getattr(module, '__file__', ''))


def check_cluster_imports(client, address: str) -> int:
    """
    Refuse a cluster whose scheduler or workers cannot import auv_attitude; return the workers.

    The cells' function is pickled by reference (``auv_attitude.core.analysis.sweep``), so the
    scheduler and every worker must import the package; the check itself is sent by value.

    :param client: a connected ``distributed.Client``.
    :param address: the scheduler's address, for the message.
    :return: the number of workers.
    :raises ConfigError: no worker, or a process that cannot import the package; one line
        with what to start instead.
    """
    import types
    probe = types.FunctionType(_importable.__code__, {'__builtins__': __builtins__},
                               '_importable', _importable.__defaults__)
    probe.__module__ = '__main__'  # cloudpickle sends __main__'s functions by value
    hint = ("start `dask scheduler` and `dask worker` from a checkout's .venv (make venv "
            'installs the package into it) or with PYTHONPATH set to the checkout; '
            'docs/SWEEP.md')
    try:  # workers started with the sweep may still be registering
        client.wait_for_workers(1, timeout=SCHEDULER_TIMEOUT_S)
    except Exception:  # distributed's TimeoutError (or the scheduler went away): said below
        pass
    try:
        scheduler = client.run_on_scheduler(probe)
        workers = client.run(probe)
    except Exception as err:
        raise ConfigError(f'--scheduler {address}: the cluster cannot run the import check '
                          f'({type(err).__name__}: {" ".join(str(err).split())[:120]}); '
                          f'{hint}') from None
    bad = [f'the scheduler ({scheduler[1]})'] if not scheduler[0] else []
    failing = [w for w, (ok, _) in workers.items() if not ok]
    if failing:
        bad.append(f'{len(failing)} of {len(workers)} worker(s) ({workers[failing[0]][1]})')
    if bad:
        raise ConfigError(f'--scheduler {address}: the cluster cannot import auv_attitude: '
                          f'{"; ".join(bad)}; {hint}')
    if not workers:
        raise ConfigError(f'--scheduler {address}: no worker joined the scheduler within '
                          f'{SCHEDULER_TIMEOUT_S:g} s; start `dask worker` processes '
                          '(docs/SWEEP.md)')
    return len(workers)


def connect_cluster(scheduler: str, *, check: bool = True):
    """
    Return a ``distributed.Client`` of the scheduler at ``scheduler``, checked.

    :param scheduler: the ``--scheduler`` address.
    :param check: also check that the scheduler and its workers import the package.
    :return: (client, the parsed address); the caller closes the client.
    :raises ConfigError: a bad address, a peer that is not a Dask scheduler, a client that does
        not register within :data:`SCHEDULER_TIMEOUT_S`, or a cluster that cannot import the
        package; one line each.
    """
    from dask.distributed import Client
    address, _ = check_scheduler_address(scheduler)
    probe_scheduler(address)
    try:
        client = Client(address, timeout=SCHEDULER_TIMEOUT_S)
    except (OSError, ValueError, TimeoutError) as err:
        raise ConfigError(f'--scheduler {shown(scheduler)}: the client did not register '
                          f'within {SCHEDULER_TIMEOUT_S:g} s '
                          f'({" ".join(str(err).split())[:200]})') from None
    if check:
        try:
            check_cluster_imports(client, address)
        except BaseException:
            client.close()
            raise
    return client, address


def check_cluster(scheduler: str) -> int:
    """
    Check a ``--scheduler`` cluster before any work (see :func:`connect_cluster`).

    :param scheduler: the address.
    :return: its number of workers.
    :raises ConfigError: as :func:`connect_cluster`.
    """
    client, address = connect_cluster(scheduler, check=False)
    with client:
        return check_cluster_imports(client, address)


def _run_serial(tasks, done: Callable[[dict], None]) -> dict:
    for task in tasks:
        done(sweep.run_cell(task))
    return {'workers': 0, 'scheduler': 'in-process'}


def _run_dask(tasks, done: Callable[[dict], None], *, workers: int, scheduler: str | None,
              say: Say, ready: Callable[[], None] = lambda: None) -> dict:
    import contextlib
    from dask.distributed import as_completed, Client, LocalCluster
    import logging
    with contextlib.ExitStack() as stack:
        if scheduler:
            client, where = connect_cluster(scheduler)
            stack.enter_context(client)
        else:
            cluster = stack.enter_context(LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=':0', silence_logs=logging.ERROR))  # no fixed port
            client = stack.enter_context(Client(cluster))
            where = f'LocalCluster {workers} worker process(es), 1 thread each'
        ready()  # the cluster works: now the output folder is marked as a sweep's
        # Each worker loads the compiled kernel from the on-disk cache the parent warmed.
        warm = client.run(compiled.warm)
        n = len(warm)
        say(f'dask: {where}; {n} worker(s) ready, kernel loaded in '
            f'{max(warm.values()):.1f} s at most')
        futures = [client.submit(sweep.run_cell, t, key=f'sweep-cell-{t.key}', pure=False)
                   for t in tasks]
        try:
            for future in as_completed(futures):
                done(future.result())
        finally:
            client.cancel(futures)
    return {'workers': n, 'scheduler': where}


def run_sweep(tasks: Sequence[sweep.CellTask], out: Path, *, workers: int,
              scheduler: str | None = None, say: Say = print) -> dict[str, Any]:
    """
    Compute the cells ``out`` does not hold yet and return every record in cell order.

    :param tasks: :func:`make_tasks`.
    :param out: the sweep folder (checked by :func:`check_out`).
    :param workers: 0: in this process; N >= 1: a Dask ``LocalCluster`` of N processes.
    :param scheduler: address of an existing Dask scheduler (instead of a LocalCluster).
    :param say: receives one line per event (progress).
    :return: {records (cell order), computed, cached, wall_s, cell_s (sum of the computed
        cells' compute times), workers, scheduler}.
    """
    out = Path(out)
    records = {t.key: load_cell(out, t.key) for t in tasks}
    todo = [t for t in tasks if records[t.key] is None]
    cached = len(tasks) - len(todo)
    say(f'{len(tasks)} cells x {tasks[0].runs} runs x {len(tasks[0].methods)} methods: '
        f'{cached} cached in {out / "cells"}, {len(todo)} to compute')
    t0 = time.perf_counter()
    by_key = {t.key: t for t in todo}
    count = [0, 0.0]

    def done(rec: dict) -> None:
        write_json(cell_path(out, rec['key']), rec, parents=True)
        records[rec['key']] = rec
        count[0] += 1
        count[1] += rec['seconds']
        elapsed = time.perf_counter() - t0
        left = elapsed / count[0] * (len(todo) - count[0])
        best = min(rec['methods'].items(), key=lambda kv: kv[1]['rms']['tilt'] or float('inf'))
        say(f'cell {count[0]}/{len(todo)} [{_bar(count[0], len(todo))}] '
            f'{sweep.describe(by_key[rec["key"]].cell)}: {rec["seconds"]:.1f} s, lowest tilt '
            f'RMS {best[0]} {best[1]["rms"]["tilt"]:.3f} deg; ETA {left:.0f} s')

    info = {'workers': 0, 'scheduler': 'none (all cached)'}
    if todo:
        def ready() -> None:  # marks the folder as a sweep's before any cell
            if not (out / 'sweep.json').exists():
                write_json(out / 'sweep.json', {'kind': KIND, 'version': __version__,
                                                'status': 'started', 'history': []},
                           parents=True)
            (out / 'cells').mkdir(parents=True, exist_ok=True)
        compiled.warm()  # compile once here, into the cache the workers load
        if workers == 0 and not scheduler:
            ready()
            info = _run_serial(todo, done)
        else:
            # The folder is marked only once the cluster answers: a scheduler that cannot be
            # reached, or cannot import the package, leaves nothing behind.
            info = _run_dask(todo, done, workers=workers, scheduler=scheduler, say=say,
                             ready=ready)
    return {'records': [records[t.key] for t in tasks], 'computed': count[0], 'cached': cached,
            'wall_s': time.perf_counter() - t0, 'cell_s': count[1], **info}


def _bar(done: int, total: int, width: int = 20) -> str:
    k = round(width * done / max(total, 1))
    return '#' * k + '.' * (width - k)


def write_csv(rows: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """
    Write rows as CSV atomically (temporary file, then rename); None is an empty field.

    :param rows: dicts; the columns are the union of their keys in first-seen order.
    :param path: the file.
    :return: the path.
    """
    columns = list(dict.fromkeys(k for r in rows for k in r))
    text = io.StringIO(newline='')
    w = csv.DictWriter(text, fieldnames=columns, restval='')
    w.writeheader()
    for r in rows:
        w.writerow({k: ('' if v is None else repr(v) if isinstance(v, float) else v)
                    for k, v in r.items()})
    return write_atomic(path, text.getvalue())


def write_outputs(out: Path, spec: SweepSpec, tasks: Sequence[sweep.CellTask],
                  base: Mapping[str, Any], result: Mapping[str, Any], *, command: str,
                  config_files: Mapping[str, str], plots: bool = True) -> dict[str, Any]:
    """
    Write the tables, the crossings, the manifest and (optionally) the plots.

    :param out: the sweep folder.
    :param spec: the sweep.
    :param tasks: its tasks, in cell order.
    :param base: {axis: baseline value}.
    :param result: :func:`run_sweep`.
    :param command: the command line, for the manifest.
    :param config_files: {'launch_sim': path, 'attitude_estimator': path}.
    :param plots: also write the PNGs.
    :return: {rows, crossings, written (paths)}.
    """
    out = Path(out)
    axes = list(tasks[0].cell)
    rows = sweep.tidy_rows(result['records'])
    cross = sweep.crossings(rows, axes, threshold=spec.threshold, base=base)
    written = [write_csv(rows, out / 'results.csv'),
               write_json(out / 'results.json', {'axes': axes, 'rows': rows}, parents=True),
               write_csv(cross, out / 'crossings.csv'),
               write_json(out / 'crossings.json',
                          {'axes': axes, 'threshold': spec.threshold, 'crossings': cross},
                          parents=True)]
    try:  # the runs of earlier sweeps into this folder are kept (resumes, reruns)
        earlier = json.loads((out / 'sweep.json').read_text(encoding='utf-8'))
        history, old_plots = earlier.get('history', []), earlier.get('plots', [])
    except (OSError, ValueError, AttributeError):
        history, old_plots = [], []
    this_run = {k: result[k] for k in ('computed', 'cached', 'wall_s', 'cell_s', 'workers',
                                       'scheduler')}
    history = (history if isinstance(history, list) else []) + [
        {'finished': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()), **this_run}]
    manifest = {'kind': KIND, 'version': __version__, 'code_digest': sweep.code_digest(),
                'command': command, 'config_files': dict(config_files),
                'design': spec.design, 'axes': {a: list(v) for a, v in spec.axes.items()},
                'baseline': dict(base), 'runs': spec.runs, 'seed': spec.seed,
                'rate_hz': spec.rate_hz, 'duration_override_s': spec.duration,
                'disperse': spec.disperse, 'methods': list(spec.methods),
                'threshold': spec.threshold, 'magnetometer': spec.magnetometer,
                'cells': [{'key': t.key, **t.cell} for t in tasks],
                'last_run': this_run, 'history': history}
    figures = []
    if plots:
        from auv_attitude.report import sweep_plots
        figures = sweep_plots.sweep_figures(rows, cross, axes, base, out / 'plots',
                                            threshold=spec.threshold)
    # Figures an earlier sweep into this folder wrote and this one does not are removed (only
    # names that the earlier manifest lists: nothing else in the folder is touched).
    names = [p.name for p in figures]
    for name in old_plots if isinstance(old_plots, list) else []:
        stale = out / 'plots' / str(name)
        if str(name) not in names and '/' not in str(name) and stale.is_file():
            stale.unlink()
    manifest['plots'] = names
    written += figures + [write_json(out / 'sweep.json', manifest, parents=True)]
    return {'rows': rows, 'crossings': cross, 'written': written}


def format_crossings(cross: Sequence[Mapping[str, Any]], metric: str = 'tilt_rms') -> str:
    """
    Return the crossings at the baseline as a text table: one line per axis, one column per method.

    :param cross: :func:`auv_attitude.core.analysis.sweep.crossings`.
    :param metric: the metric shown.
    :return: the text.
    """
    lines = [c for c in cross if c['metric'] == metric and c['at_baseline']]
    if not lines:
        return f'no {metric} crossing line at the baseline (no numeric axis with 2+ values)'
    methods = list(dict.fromkeys(c['method'] for c in lines))
    axes = list(dict.fromkeys(c['axis'] for c in lines))
    thr = lines[0]['threshold']
    head = (f'value of each axis at which {metric} reaches {thr:g} deg, the other axes at '
            'baseline (above: already above it at the smallest value, below_grid in '
            'crossings.csv; below: below it over the whole axis, beyond_grid)')
    width = max(14, *(len(m) + 2 for m in methods))
    first = max(20, *(len(a) + 2 for a in axes))
    text = [head, 'axis'.ljust(first) + ''.join(m.rjust(width) for m in methods)]
    for a in axes:
        cells = []
        for m in methods:
            c = next((c for c in lines if c['axis'] == a and c['method'] == m), None)
            if c is None:
                cells.append('-')
            elif c['status'] == 'crossed':
                cells.append(f'{c["crossing"]:.3g}')
            else:
                cells.append(STATUS_WORDS.get(c['status'], c['status']))
        text.append(a.ljust(first) + ''.join(s.rjust(width) for s in cells))
    return '\n'.join(text)
