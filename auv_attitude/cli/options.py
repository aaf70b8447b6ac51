# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
What the subcommands of ``auv-attitude`` share: option types, option groups and checks.

The argparse types of numbers (:data:`POSITIVE`, :data:`SEED`, :data:`SECONDS`,
:data:`NONNEGATIVE`), the options several subcommands take (the parameter files, ``--methods``,
``--rate-hz``, ``--duration``, ``--storage``, ``--start``/``--end``, ``--timeout``), the
checks made before any work (an output path, a run folder, a folder of figures, the memory a
computation needs) and the readers of the shipped or given parameter files, ``-p NAME=VALUE``
overrides and method lists.
Every check refuses with one :class:`~auv_attitude.apps.outputs.OutputError` or
:class:`~auv_attitude.core.params.ConfigError` line (exit code 2, see
:mod:`auv_attitude.cli.command`).
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
from pathlib import Path
import sys
import time

from auv_attitude.apps.outputs import check_output, OutputError
from auv_attitude.core.estimation.estimators import METHODS
from auv_attitude.core.params import ConfigError, load_parameter_file, shown

DEFAULT_RUNS_DIR = Path('runs')
#: ``replay`` and ``import`` print progress only when they take longer than this, s.
PROGRESS_HOLD_S = 2.0
_COUNTS = ('no', 'one', 'two', 'three', 'four', 'five', 'six', 'seven', 'eight', 'nine', 'ten',
           'eleven', 'twelve')


def count_word(n: int) -> str:
    """Return a count in words for help texts ('five'), in digits from 13 on."""
    return _COUNTS[n] if 0 <= n < len(_COUNTS) else str(n)


def integer(low: int, high: int | None = None):
    """Return an argparse type: an integer in [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{shown(text)} is not an integer') from None
        if value < low or (high is not None and value > high):
            limits = f'>= {low}' if high is None else f'in [{low}, {high}]'
            raise argparse.ArgumentTypeError(f'{value} is not {limits}')
        return value
    return parse


def number(low: float, *, strict: bool):
    """Return an argparse type: a finite number > low (strict) or >= low."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{shown(text)} is not a number') from None
        if not math.isfinite(value) or (value <= low if strict else value < low):
            raise argparse.ArgumentTypeError(
                f'{shown(text)} is not a finite number {">" if strict else ">="} {low:g}')
        return value
    return parse


POSITIVE = integer(1)
SEED = integer(0)
SECONDS = number(0.0, strict=True)
NONNEGATIVE = number(0.0, strict=False)


# ---------------------------------------------------------------------------------------------
# Options several subcommands take (the help texts say each default)


def add_config_sim(parser, option: str = '--config-sim', *, named: bool = True) -> None:
    """
    Add the launch_sim parameter file option.

    :param parser: the subcommand's parser.
    :param option: the option's name (``--config`` for run and plot).
    :param named: the help names the shipped file (else: "the shipped one").
    """
    parser.add_argument(option, type=Path,
                        help='launch_sim parameter file (default: the shipped '
                             + ('config/launch_sim.yaml)' if named else 'one)'))


def add_config_estimator(parser, *, named: bool = True) -> None:
    """
    Add ``--config-estimator``, the attitude_estimator parameter file.

    :param parser: the subcommand's parser (or an argument group).
    :param named: the help names the shipped file (else: "the shipped one").
    """
    parser.add_argument('--config-estimator', type=Path,
                        help='attitude_estimator parameter file (default: the shipped '
                             + ('config/attitude_estimator.yaml)' if named else 'one)'))


def add_methods(parser, help_text: str) -> None:
    """
    Add ``--methods``: comma-separated estimator methods, all of the registry by default.

    :param parser: the subcommand's parser (or an argument group).
    :param help_text: the option's help (it says the default).
    """
    parser.add_argument('--methods', default=','.join(METHODS), help=help_text)


def all_methods() -> str:
    """Return the default of ``--methods`` in words: 'all five' (the registry's methods)."""
    return f'all {count_word(len(METHODS))}'


def add_rate_hz(parser) -> None:
    """Add ``--rate-hz``, the IMU rate of a simulated launch (default 100 Hz)."""
    parser.add_argument('--rate-hz', type=SECONDS, default=100.0,
                        help='IMU rate, Hz (default 100)')


def add_duration(parser, *, kind=float) -> None:
    """
    Add ``--duration``, the simulated time (default: the config's).

    :param parser: the subcommand's parser.
    :param kind: the argparse type of the value.
    """
    parser.add_argument('--duration', type=kind,
                        help='simulated time, s (default: scenario.duration of the config, '
                             '20 s)')


def add_storage(parser, what: str) -> None:
    """
    Add ``--storage``: the rosbag2 storage of a bag written (mcap by default).

    :param parser: the subcommand's parser.
    :param what: the bag, in the help: 'of the recording', 'of the output bag' ...
    """
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap',
                        help=f'rosbag2 storage {what} (default mcap)')


def add_window(parser, what: str) -> None:
    """
    Add ``--start`` and ``--end``: the part of a recording read, in its stamps' seconds.

    :param parser: the subcommand's parser.
    :param what: what the start selects, in the help: 'an excerpt', 'the start of the rest'.
    """
    parser.add_argument('--start', type=float,
                        help=f'keep samples from this time, s ({what}; default: from the '
                             'first sample)')
    parser.add_argument('--end', type=float,
                        help='keep samples before this time, s (default: to the last sample)')


def file_and_plot_outputs(args, inputs, what: str, name: str):
    """
    Check a calibration's ``--out`` file, the plot beside it, and its ``--start``/``--end``.

    :param args: parsed ``--out``, ``--force``, ``--no-plot``, ``--start``, ``--end``.
    :param inputs: the input paths (never overwritten).
    :param what: what ``--out`` holds, in the message: 'the profile', 'the parameters'.
    :param name: what to name .yaml, in the message: 'the profile', 'the parameter file'.
    :return: (the output path, the plot's path or None).
    :raises OutputError: in one line.
    """
    out = check_output('--out', args.out, kind='file', inputs=inputs, force=args.force)
    plot = None if args.no_plot else out.with_suffix('.png')
    if plot is not None:
        if plot == out:
            raise OutputError(f'--out {out}: the plot is written beside {what} as '
                              f'{plot.name}; name {name} .yaml (or pass --no-plot)')
        check_output("--out's plot", plot, kind='file', inputs=inputs, force=args.force)
    if args.start is not None and args.end is not None and args.end <= args.start:
        raise OutputError(f'--end {args.end:g} is not after --start {args.start:g}')
    return out, plot


def add_timeout(parser) -> None:
    """Add ``--timeout``: the wall time after which a ROS run gives up (default 600 s)."""
    parser.add_argument('--timeout', type=SECONDS, default=600.0,
                        help='give up after this many s (default 600)')


# ---------------------------------------------------------------------------------------------
# Readers of the inputs


def parse_methods(text: str) -> tuple:
    """Return the methods of a ``--methods`` list (ConfigError: unknown, none or repeated)."""
    methods = tuple(m.strip() for m in text.split(',') if m.strip())
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods or len(set(methods)) != len(methods):
        raise ConfigError(f'--methods {shown(text)}: expected distinct names among '
                          f'{", ".join(METHODS)}')
    return methods


def parameter_overrides(items, known=None) -> dict:
    """
    Return {name: value} of ``-p NAME=VALUE`` (or ``NAME:=VALUE``, as ROS writes it) items.

    Each value is read as YAML.  With ``known``, a name outside it is refused naming the
    three nearest known names, as the nodes refuse an undeclared parameter
    (:func:`auv_attitude.ros.declare.undeclared_message`).

    :param items: the ``-p`` arguments.
    :param known: the parameter names the command takes (None: any name).
    :return: {name: value}.
    :raises ConfigError: an item without ``=``, an empty name, or an unknown name.
    """
    import yaml
    overrides = {}
    for item in items:
        name, sep, value = item.partition('=')
        name = name.strip()
        if name.endswith(':'):
            name = name[:-1].strip()
        if not sep or not name:
            raise ConfigError(f'-p {shown(item)}: expected name=value (or name:=value)')
        if known is not None and name not in known:
            from auv_attitude.ros.declare import undeclared_message
            from auv_attitude.ros.node_params import IMU_TOOLS_ONLY
            raise ConfigError(f'-p {shown(item)}: '
                              + undeclared_message(name, sorted(known), IMU_TOOLS_ONLY))
        try:
            overrides[name] = yaml.safe_load(value)
        except yaml.YAMLError as err:
            raise ConfigError(f'-p {shown(item)}: the value is not valid YAML '
                              f'({" ".join(str(err).split())[:120]})') from None
    return overrides


def estimator_parameter_names(flat: dict) -> set:
    """
    Return the attitude_estimator parameter names an offline command takes with ``-p``.

    :param flat: the flat parameters of the estimator file in use (it lists every one).
    :return: the file's names and every field of the parameter classes the offline
        estimator reads (the estimator's, the frames', the magnetometer input's, ``input.*``
        and ``imu.*``).
    """
    import dataclasses
    from auv_attitude.core.estimation.estimators import EstimatorParams
    from auv_attitude.core.estimation.input_guard import GuardParams, SensorRange
    from auv_attitude.core.estimation.mag_input import MagInputParams
    from auv_attitude.ros.node_params import FrameParams
    names = set(flat)
    for cls, prefix in ((EstimatorParams, ''), (FrameParams, ''), (GuardParams, 'input.'),
                        (SensorRange, 'imu.'), (MagInputParams, '')):
        names.update(prefix + f.name for f in dataclasses.fields(cls))
    return names


def launch_config(path: Path | None):
    """Return (path, LaunchConfig) of a launch_sim file (None: the shipped one)."""
    from auv_attitude.apps.runner import config_file
    from auv_attitude.core.simulation.dataset import LaunchConfig
    path = path or config_file('launch_sim.yaml')
    return path, LaunchConfig.from_flat(load_parameter_file(path, 'launch_sim'))


def estimator_params(path: Path | None):
    """
    Return (path, EstimatorParams) of an attitude_estimator file (None: the shipped one).

    Its callers (montecarlo, sweep, bench, run) feed the estimator simulated launches: the
    start is the launcher's (``node_params.LAUNCH_START``) whatever the file says.
    """
    from auv_attitude.apps.runner import config_file
    from auv_attitude.ros.node_params import estimator_file_params
    path = path or config_file('attitude_estimator.yaml')
    return path, estimator_file_params(load_parameter_file(path, 'attitude_estimator'),
                                       launch=True)[0]


def with_duration(config, duration: float | None):
    """Return the launch config with its scenario's duration replaced (None: unchanged)."""
    import dataclasses
    if duration is None:
        return config
    return dataclasses.replace(config, scenario=dataclasses.replace(config.scenario,
                                                                    duration=duration))


def sample_count(config, rate_hz: float) -> int:
    """Check the IMU rate against the launch (ConfigError) and return the samples per run."""
    from auv_attitude.core.simulation import vehicle
    return vehicle.sample_count(config.scenario, rate_hz)


# ---------------------------------------------------------------------------------------------
# Checks of the outputs, before any work


def available_memory() -> int | None:
    """Return the bytes this process can still allocate (MemAvailable, cgroup limit), or None."""
    found = []
    try:
        for line in Path('/proc/meminfo').read_text().splitlines():
            if line.startswith('MemAvailable:'):
                found.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    try:
        limit = Path('/sys/fs/cgroup/memory.max').read_text().strip()
        used = Path('/sys/fs/cgroup/memory.current').read_text().strip()
        if limit.isdigit() and used.isdigit():
            found.append(int(limit) - int(used))
    except OSError:
        pass
    return min(found) if found else None


def _gib(n: float) -> str:
    for unit, size in (('TiB', 2 ** 40), ('GiB', 2 ** 30), ('MiB', 2 ** 20)):
        if n >= size:
            return f'{n / size:.1f} {unit}'
    return f'{n / 2 ** 20:.2f} MiB'


def check_memory(need: int, what: str) -> None:
    """Refuse a computation whose arrays would not fit in the memory available now."""
    have = available_memory()
    if have is not None and need > have:
        raise OutputError(f'{what} needs about {_gib(need)} of memory for its arrays; this '
                          f'machine has {_gib(have)} available: use fewer runs')


def _stamp() -> str:
    return datetime.datetime.now().strftime('%Y%m%d-%H%M%S')


def run_path(base: Path, name: str | None, *, prefix: str = 'run', inputs=(),
             option: str = '--runs-dir') -> Path:
    """Check a run folder ``base/name`` before any work (refused: one OutputError line)."""
    if name is not None and (not name or name in ('.', '..') or '/' in name):
        raise OutputError(f'--name {shown(name)}: expected a folder name (no /, not . or ..)')
    check_output(option, base, kind='folder', inputs=inputs, may_exist=True)
    path = base / (name or f'{prefix}-{_stamp()}')
    if os.path.lexists(path):
        raise OutputError(f'{path} exists; choose another --name')
    check_output(option, path, kind='folder', inputs=inputs)
    return path


def distinct_outputs(outputs: dict) -> None:
    """Refuse two output options that name the same path, or one inside the other."""
    given = [(k, Path(os.path.realpath(v)), v) for k, v in outputs.items() if v is not None]
    for i, (a, pa, va) in enumerate(given):
        for b, pb, vb in given[i + 1:]:
            if pa == pb or pa in pb.parents or pb in pa.parents:
                raise OutputError(f'{a} {va} and {b} {vb} overlap (the same path, or one '
                                  'inside the other); give them separate paths')


def figure_folder(option: str, path: Path, *, inputs, force: bool) -> Path:
    """Check a folder of figures: new, empty, or (with --force) one whose PNGs are replaced."""
    try:
        empty = path.is_dir() and not any(path.iterdir())
    except OSError:
        empty = False
    return check_output(option, path, kind='folder', inputs=inputs, force=force,
                        may_exist=path.is_dir() and (empty or force))


def check_bag_out(out: Path, inputs) -> None:
    """Refuse a bag ``--out`` that is or holds an input, or whose ``.partial`` exists."""
    from auv_attitude import bags
    check_output('--out', out, kind='folder', inputs=inputs)
    partial = out.with_name(out.name + bags.PARTIAL_SUFFIX)
    if os.path.lexists(partial):
        raise OutputError(f'--out {out}: {partial} exists (an unfinished bag of that name); '
                          'choose another --out')


def progress(prefix: str, hold_s: float = 0.0):
    """
    Return a callable printing ``[<prefix> <elapsed> s] <text>`` lines to stderr.

    :param prefix: the command, e.g. ``'replay'``.
    :param hold_s: lines said in the first ``hold_s`` seconds from the first one are held
        back and printed with the first line after that, so a command that ends (or refuses
        its input) sooner prints no progress at all; its one line of refusal stays the only
        line.  The time runs from the first line (the work), not from the process's start
        (its imports take seconds on a loaded machine).
    :return: the callable.
    """
    start = None
    held = []

    def say(text: str) -> None:
        nonlocal start
        if start is None:
            start = time.monotonic()
        now = time.monotonic() - start
        if now < hold_s:
            held.append((now, text))
            return
        for when, line in held:
            print(f'[{prefix} {when:6.1f} s] {line}', file=sys.stderr)
        held.clear()
        print(f'[{prefix} {now:6.1f} s] {text}', file=sys.stderr, flush=True)
    return say
