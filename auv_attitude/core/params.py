# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Typed, documented configuration shared by the core, the nodes and the CLI.

A configuration is a frozen dataclass whose fields are made with :func:`param`:
each carries its unit, a description, an optional closed range and where the
number comes from.  The same metadata declares the ROS parameters of a node
(with descriptors and ranges), validates values read from a YAML file and
writes the documentation, so a parameter is described in exactly one place.

YAML files use the ROS 2 parameter-file shape
``<node_name>: {ros__parameters: {...}}``; nested keys flatten to dotted names
(``vehicle.mass``), as ROS does.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping

import yaml


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


#: Longest representation of a value echoed in a message; longer ones are cut (with their size).
SHOWN_LIMIT = 60


def shown(value: Any, limit: int = SHOWN_LIMIT) -> str:
    """
    Return ``repr(value)`` for a message, cut to ``limit`` characters with the value's size.

    A refused 1 MB string is echoed as its first characters and its length, not whole.

    :param value: the value to show.
    :param limit: longest text returned before the size note.
    :return: the representation.
    """
    text = repr(value)
    if len(text) <= limit:
        return text
    if isinstance(value, str):
        size = f'{len(value)} characters'
    elif isinstance(value, (bytes, bytearray)):
        size = f'{len(value)} bytes'
    elif hasattr(value, '__len__'):
        size = f'{len(value)} items'
    else:
        size = f'{len(text)} characters'
    return f'{text[:limit]}... ({size})'


def param(default: Any, *, unit: str, description: str, low: float | None = None,
          high: float | None = None, source: str = '', length: int | None = None,
          choices: tuple[str, ...] | None = None, items: type = float,
          max_length: int | None = None) -> Any:
    """
    Declare a configuration field.

    :param default: default value (float, int, bool, str, or a tuple of floats or strings).
    :param unit: SI unit or datasheet unit of the value ('' when dimensionless).
    :param description: one sentence saying what the value is.
    :param low: inclusive lower bound for numbers (each element of a tuple).
    :param high: inclusive upper bound for numbers (each element of a tuple).
    :param source: where the number comes from.
    :param length: required length of a tuple value.
    :param choices: allowed values of a string (or of each string of a tuple).
    :param items: element type of a tuple: float (a fixed-length vector) or str (a list of
        names of any length).
    :param max_length: most characters of a string (e.g. a frame id).
    :return: a dataclass field.
    """
    if isinstance(default, list):
        default = tuple(default)
    if length is None and isinstance(default, tuple) and items is float:
        length = len(default)
    meta = {'unit': unit, 'description': description, 'low': low, 'high': high,
            'source': source, 'choices': choices, 'length': length, 'items': items,
            'max_length': max_length}
    return dataclasses.field(default=default, metadata=meta)


def _coerce(name: str, field: dataclasses.Field, value: Any) -> Any:
    default = field.default
    meta = field.metadata

    def number(v: Any, kind: type) -> float | int:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f'parameter {name!r}: expected a number, got {shown(v)}')
        if kind is int:
            if isinstance(v, float) and not v.is_integer():
                raise ConfigError(f'parameter {name!r}: expected an integer, got {shown(v)}')
            v = int(v)
        else:
            v = float(v)
            if not math.isfinite(v):
                raise ConfigError(f'parameter {name!r}: expected a finite number, got {shown(v)}')
        low, high = meta.get('low'), meta.get('high')
        if low is not None and v < low or high is not None and v > high:
            raise ConfigError(f'parameter {name!r}: {shown(v)} is outside [{low}, {high}] '
                              f'{meta.get("unit", "")}'.rstrip())
        return v

    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f'parameter {name!r}: expected true or false, got {shown(value)}')
        return value
    if isinstance(default, int):
        return number(value, int)
    if isinstance(default, float):
        return number(value, float)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f'parameter {name!r}: expected a string, got {shown(value)}')
        choices = meta.get('choices')
        if choices and value not in choices:
            raise ConfigError(f'parameter {name!r}: expected one of {", ".join(choices)}, '
                              f'got {shown(value)}')
        longest = meta.get('max_length')
        if longest is not None and len(value) > longest:
            raise ConfigError(f'parameter {name!r}: {len(value)} characters, more than the '
                              f'{longest} allowed ({shown(value)})')
        return value
    if isinstance(default, tuple) and meta.get('items') is str:
        value = () if value is None else value
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ConfigError(f'parameter {name!r}: expected a list of strings, got '
                              f'{shown(value)}')
        choices = meta.get('choices')
        bad = [v for v in value if choices and v not in choices]
        if bad:
            raise ConfigError(f'parameter {name!r}: {shown(bad[0])} is not one of '
                              f'{", ".join(choices)}')
        return tuple(value)
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f'parameter {name!r}: expected a list of numbers, got '
                              f'{shown(value)}')
        length = meta.get('length')
        if length is not None and len(value) != length:
            raise ConfigError(f'parameter {name!r}: expected {length} numbers, '
                              f'got {len(value)}')
        return tuple(number(v, float) for v in value)
    raise ConfigError(f'parameter {name!r}: unsupported type {type(default).__name__}')


def validate(obj: Any, *, prefix: str = '') -> None:
    """
    Check every field of a configuration instance: type, finiteness, range, length, choices.

    Call it from ``__post_init__`` so that a configuration built directly is checked by the
    same rules as one read from a file.

    :param obj: a dataclass instance whose fields were made with :func:`param`.
    :param prefix: dotted prefix used to name a parameter in the error message.
    :raises ConfigError: naming the first offending parameter.
    """
    for f in dataclasses.fields(obj):
        _coerce(prefix + f.name, f, getattr(obj, f.name))


def from_mapping(cls: type, values: Mapping[str, Any], *, prefix: str = '',
                 strict: bool = True) -> Any:
    """
    Build and validate a configuration dataclass from flat dotted names.

    :param cls: a dataclass type whose fields were made with :func:`param`.
    :param values: flat mapping, e.g. ``{'vehicle.mass': 100.0}``.
    :param prefix: prefix of this dataclass's names, e.g. ``'vehicle.'``.
    :param strict: refuse names under ``prefix`` that ``cls`` does not know.
    :return: an instance of ``cls``.
    :raises ConfigError: naming the offending parameter.
    """
    known = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in values.items():
        if not key.startswith(prefix):
            continue
        short = key[len(prefix):]
        if short in known:
            kwargs[short] = _coerce(key, known[short], value)
        elif strict and '.' not in short:
            raise ConfigError(f'unknown parameter {shown(key)}; known: '
                              f'{", ".join(prefix + k for k in sorted(known))}')
    return cls(**kwargs)


def describe(cls: type, *, prefix: str = '') -> list[dict[str, Any]]:
    """
    List the parameters of a configuration dataclass.

    :param cls: a dataclass type whose fields were made with :func:`param`.
    :param prefix: dotted prefix to put before each name.
    :return: one dict per field: name, default, unit, description, low, high, source.
    """
    out = []
    for f in dataclasses.fields(cls):
        out.append({'name': prefix + f.name, 'default': f.default, **f.metadata})
    return out


def flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """
    Flatten nested mappings into dotted names, as ROS 2 parameter files do.

    :param tree: nested mapping.
    :param prefix: prefix for the names.
    :return: flat mapping.
    """
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            out.update(flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def load_parameter_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """
    Read the ``ros__parameters`` of one node from a ROS 2 parameter file.

    Accepts ``node_name``, ``/node_name`` and the wildcard ``/**`` as top-level keys.

    :param path: YAML file.
    :param node_name: node whose parameters to return.
    :return: flat mapping of dotted names to values.
    :raises ConfigError: when the file cannot be read or has the wrong shape.
    """
    path = Path(path)
    try:
        tree = yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as err:
        raise ConfigError(f'cannot read parameter file {path}: {err.strerror}') from err
    except yaml.YAMLError as err:  # one line: the problem and where (PyYAML's is several)
        mark = getattr(err, 'problem_mark', None)
        where = f' (line {mark.line + 1}, column {mark.column + 1})' if mark is not None else ''
        problem = getattr(err, 'problem', None) or str(err)
        raise ConfigError(f'parameter file {path} is not valid YAML: '
                          f'{" ".join(str(problem).split())}{where}') from err
    if not isinstance(tree, Mapping):
        raise ConfigError(f'parameter file {path}: expected a mapping at the top level')
    out: dict[str, Any] = {}
    for key in ('/**', node_name, '/' + node_name):
        section = tree.get(key)
        if section is None:
            continue
        if not isinstance(section, Mapping) or not isinstance(
                section.get('ros__parameters'), Mapping):
            raise ConfigError(f'parameter file {path}: {shown(key)} has no ros__parameters '
                              'mapping')
        out.update(flatten(section['ros__parameters']))
    if not out:
        raise ConfigError(f'parameter file {path}: no section for node {shown(node_name)}')
    return out
