# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Declare ROS parameters from the core's configuration dataclasses.

Each field made with :func:`auv_attitude.core.params.param` becomes a ROS parameter with a
descriptor carrying its description, unit, source and range, so the node, the YAML file and the
documentation share one definition.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType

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


def declare_dataclass(node, cls: type, *, prefix: str,
                      tunable: tuple[str, ...] = ()) -> dict[str, Any]:
    """
    Declare every field of ``cls`` as a parameter ``<prefix><field>`` and read them back.

    :param node: the rclpy node.
    :param cls: a configuration dataclass type.
    :param prefix: dotted prefix, e.g. ``'vehicle.'``.
    :param tunable: field-name prefixes of the gains that may change at run time; all others,
        and every choice (a field with ``choices``, e.g. a method), are read-only (structural).
    :return: flat mapping of the declared names to their values.
    """
    values = {}
    for field in dataclasses.fields(cls):
        name = prefix + field.name
        read_only = (not (tunable and field.name.startswith(tunable))
                     or field.metadata.get('choices') is not None)
        default = list(field.default) if isinstance(field.default, tuple) else field.default
        value = node.declare_parameter(
            name, default, descriptor(name, dict(field.metadata), field.default,
                                      read_only=read_only)).value
        values[name] = value
    return values
