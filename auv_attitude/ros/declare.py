# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Declare ROS parameters from the core's configuration dataclasses, and refuse the others.

Each field made with :func:`auv_attitude.core.params.param` becomes a ROS parameter with a
descriptor carrying its description, unit, source and range, so the node, the YAML file and the
documentation share one definition.

A parameter a node does not declare is refused, by name, with the nearest declared names
(:mod:`difflib`): at start, from a params file or a ``-p`` override
(:func:`refuse_undeclared`; rclpy would keep the default in force without a word), and at run
time (:class:`NamedRefusals`; rclpy's own refusal reads ``undeclared parameter(s): []``).
Every refusal names its parameters, and a long value is echoed cut, with its size
(:func:`clip_text`).
"""

from __future__ import annotations

import dataclasses
import difflib
import re
from typing import Any

from auv_attitude.core.params import ConfigError, shown, SHOWN_LIMIT
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING,
          tuple: ParameterType.PARAMETER_DOUBLE_ARRAY}


def descriptor(name: str, meta: dict[str, Any], default: Any, *,
               read_only: bool) -> ParameterDescriptor:
    """
    Build the ParameterDescriptor of one configuration field.

    :param name: full dotted parameter name.
    :param meta: the field's metadata (unit, description, low, high, source).
    :param default: the default value (its type sets the parameter type).
    :param read_only: whether the parameter may change after start.
    :return: the descriptor.
    """
    unit = meta.get('unit') or 'dimensionless'
    text = f'{meta.get("description", "")} [{unit}]'
    if meta.get('source'):
        text += f' Source: {meta["source"]}.'
    kind = (ParameterType.PARAMETER_STRING_ARRAY if meta.get('items') is str
            else _TYPES[type(default)])
    # A string list may default to [] (which rclpy types as a byte array): typed dynamically so
    # an override of strings is accepted; the core's param() rules check the value.
    desc = ParameterDescriptor(name=name, type=kind, description=text, read_only=read_only,
                               dynamic_typing=meta.get('items') is str)
    low, high = meta.get('low'), meta.get('high')
    if low is not None and high is not None and not isinstance(default, (bool, str, tuple)):
        if isinstance(default, int):
            desc.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=0)]
        else:
            desc.floating_point_range = [FloatingPointRange(
                from_value=float(low), to_value=float(high), step=0.0)]
    return desc


def declare_dataclass(node, cls: type, *, prefix: str, tunable: tuple[str, ...] = (),
                      defaults: dict[str, Any] | None = None) -> dict[str, Any]:
    """
    Declare every field of ``cls`` as a parameter ``<prefix><field>`` and read them back.

    :param node: the rclpy node.
    :param cls: a configuration dataclass type.
    :param prefix: dotted prefix, e.g. ``'vehicle.'``.
    :param tunable: names of the fields that may change at run time (gains, thresholds); all
        others, and every choice (a field with ``choices``, e.g. a method), are read-only
        (structural).
    :param defaults: {field name: the node's default} where it differs from the dataclass's
        (e.g. :data:`auv_attitude.ros.node_params.ESTIMATOR_NODE_DEFAULTS`).
    :return: flat mapping of the declared names to their values.
    """
    values = {}
    overrides = getattr(node, '_parameter_overrides', {})  # rclpy's, from --ros-args -p
    for field in dataclasses.fields(cls):
        name = prefix + field.name
        if isinstance(field.default, float) and name in overrides:
            overrides[name] = as_double(overrides[name])
        read_only = field.name not in tunable or field.metadata.get('choices') is not None
        default = (defaults or {}).get(field.name, field.default)
        default = list(default) if isinstance(default, tuple) else default
        value = node.declare_parameter(
            name, default, descriptor(name, dict(field.metadata), field.default,
                                      read_only=read_only)).value
        values[name] = value
    return values


def as_double(parameter: Parameter) -> Parameter:
    """
    Return an integer parameter as the same value in a double (``-p real_time_factor:=0``).

    ROS reads ``0`` as an integer and refuses it for a double parameter; every figure here that
    is a double takes a whole number too.  Any other parameter is returned as it is.
    """
    if parameter.type_ == Parameter.Type.INTEGER:
        return Parameter(parameter.name, Parameter.Type.DOUBLE, float(parameter.value))
    return parameter


#: Longest message line; a longer one keeps its start and end (where rclpy names the parameter).
TEXT_LIMIT = 1000
#: A quoted or bracketed run this long in a message is a value echoed back: cut it.
_LONG_QUOTED = re.compile(r"'([^']{%d,})'" % (2 * SHOWN_LIMIT))
_LONG_LIST = re.compile(r'\[([^\[\]]{%d,})\]' % (2 * SHOWN_LIMIT))


def clip_text(text: str) -> str:
    """
    Return a message as one line with every long echoed value cut (keeping its size).

    :param text: a refusal or error message (rclpy's or the core's).
    :return: at most :data:`TEXT_LIMIT` characters on one line.
    """
    text = ' '.join(str(text).split())
    text = _LONG_QUOTED.sub(lambda m: shown(m.group(1)), text)
    text = _LONG_LIST.sub(
        lambda m: f'[{m.group(1)[:SHOWN_LIMIT]}... ({len(m.group(1))} characters)]', text)
    if len(text) > TEXT_LIMIT:
        half = TEXT_LIMIT // 2
        text = f'{text[:half]} ... ({len(text) - 2 * half} characters cut) ... {text[-half:]}'
    return text


def declared_names(node) -> list[str]:
    """Return the names of every parameter the node has declared."""
    return list(node.list_parameters([], 0).names)


def undeclared_message(name: str, declared, hints=None) -> str:
    """
    Return the refusal of an undeclared parameter: its name and the nearest declared names.

    :param name: the undeclared name.
    :param declared: the node's declared names.
    :param hints: {name: reason} for names known from other packages (e.g.
        :data:`auv_attitude.ros.node_params.IMU_TOOLS_ONLY`).
    :return: one sentence.
    """
    if hints and name in hints:
        return f'undeclared parameter {shown(name)} ({hints[name]})'
    near = difflib.get_close_matches(name, list(declared), n=3, cutoff=0.6)
    hint = (f'nearest declared: {", ".join(map(repr, near))}' if near
            else 'no declared name is close')
    return f'undeclared parameter {shown(name)} ({hint})'


def refuse_undeclared(node, hints=None) -> None:
    """
    Refuse the parameter overrides (params files, ``-p``) that name no declared parameter.

    Call it once the node has declared all its parameters, before it acts on them.  rclpy
    keeps every override in ``Node._parameter_overrides`` (the params files and ``-p`` of the
    context and the node, and the constructor's ``parameter_overrides``) and applies only
    those that a declaration asks for.

    :param node: an rclpy node.
    :param hints: {name: reason} for names known from other packages (see
        :func:`undeclared_message`).
    :raises ConfigError: naming every undeclared override and its nearest declared names.
    """
    overrides = getattr(node, '_parameter_overrides', None) or {}
    unknown = sorted(name for name in overrides if not node.has_parameter(name))
    if unknown:
        declared = declared_names(node)
        raise ConfigError('; '.join(undeclared_message(n, declared, hints) for n in unknown))


class UndeclaredParameter(ParameterNotDeclaredException):
    """A set of a parameter the node does not declare, naming it and the nearest ones."""

    def __init__(self, names: list[str], declared):
        """Build the message from the undeclared names and the node's declared names."""
        self.parameters = list(names)
        Exception.__init__(self, '; '.join(undeclared_message(n, declared) for n in names))


def name_refusal(params, result: SetParametersResult) -> SetParametersResult:
    """
    Name the parameters in a refusal that does not name them (rclpy's type check), clipped.

    :param params: the rclpy Parameters of the set.
    :param result: its result, changed in place.
    :return: ``result``.
    """
    if not result.successful:
        reason = clip_text(result.reason)
        if not any(p.name in reason for p in params):
            names = ', '.join(repr(p.name) for p in params)
            reason = f'parameter {names}: {reason}'
        result.reason = reason
    return result


class NamedRefusals:
    """
    Mixin before rclpy's Node: every refused set names its parameters, values cut short.

    The parameter services (``ros2 param set``) call :meth:`set_parameters_atomically`; an
    undeclared name raises :class:`UndeclaredParameter`, which the service turns into the
    refusal's reason.
    """

    def _checked_set(self, parameter_list) -> list:
        """Refuse undeclared names; return the list with whole numbers for doubles as doubles."""
        unknown = [p.name for p in parameter_list if not self.has_parameter(p.name)]
        if unknown:
            raise UndeclaredParameter(unknown, declared_names(self))
        return [as_double(p) if self.get_parameter(p.name).type_ == Parameter.Type.DOUBLE
                else p for p in parameter_list]

    def set_parameters(self, parameter_list) -> list:
        """
        Set parameters one by one (rclpy), naming the parameter in every refusal.

        :param parameter_list: the rclpy Parameters to set.
        :return: one SetParametersResult per parameter.
        :raises UndeclaredParameter: at the first undeclared one (those before it are set).
        """
        results = []
        for p in parameter_list:
            p = self._checked_set([p])[0]
            results.append(name_refusal([p], super().set_parameters([p])[0]))
        return results

    def set_parameters_atomically(self, parameter_list) -> SetParametersResult:
        """
        Set parameters all or none (rclpy; the parameter services), naming them on refusal.

        :param parameter_list: the rclpy Parameters to set.
        :return: the aggregate SetParametersResult.
        :raises UndeclaredParameter: when any is undeclared (none is set).
        """
        parameter_list = self._checked_set(parameter_list)
        return name_refusal(parameter_list, super().set_parameters_atomically(parameter_list))
