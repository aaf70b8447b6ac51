# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The Jazzy entry-point pattern shared by every node of the package.

Every start-up error is one line on stderr naming the problem, and exit code 2, never a
traceback: ROS arguments that ``rclpy.init`` cannot parse (a params file that is missing,
unreadable or not a parameter file, a malformed ``-p``), a node name or namespace that rcl
refuses, a parameter value that is refused, and a parameter that the node does not declare
(:func:`auv_attitude.ros.declare.refuse_undeclared`: a misspelt name would leave the default
in force without a word).
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
from typing import Callable

from auv_attitude.core.params import ConfigError
from auv_attitude.ros.declare import clip_text, refuse_undeclared
import rclpy
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

#: What rcl appends to its error strings: where in its C sources the error was set.
_C_SOURCE = re.compile(r',?\s*at \S+\.(?:c|cpp|h|hpp):\d+')


class StartupError(Exception):
    """The command line of a node cannot start it; the message names the problem."""


def _ros_sections(argv: list[str]) -> list[str]:
    """Return the arguments inside ``--ros-args`` ... (``--`` or the end) sections."""
    out, inside = [], False
    for arg in argv:
        if arg == '--ros-args':
            inside = True
        elif arg == '--' and inside:
            inside = False
        elif inside:
            out.append(arg)
    return out


def check_params_files(argv: list[str]) -> None:
    """
    Refuse a ``--params-file`` that names no readable file, before rcl reads it.

    :param argv: the process arguments.
    :raises StartupError: naming the file and why it cannot be read.
    """
    ros = _ros_sections(argv)
    for k, arg in enumerate(ros):
        if arg != '--params-file':
            continue
        if k + 1 >= len(ros):
            raise StartupError('invalid arguments: --params-file without a file name')
        path = ros[k + 1]
        try:
            with open(path, 'rb'):
                pass
        except OSError as err:
            raise StartupError(f'invalid arguments: cannot read parameter file {path}: '
                               f'{err.strerror}') from None


def rcl_message(err: BaseException) -> str:
    """Return rcl's error text as one line, without its C source locations."""
    text = str(err).replace('failed to initialize rcl: ', '', 1)
    text = _C_SOURCE.sub('', text)
    text = ' '.join(text.split()).rstrip(' ,').replace('. Error: error not set', '')
    if 'parameter override rule' in text:
        text += ' (expected -p name:=value, the value in YAML)'
    return text


@contextlib.contextmanager
def _stderr_held():
    """
    Hold what is written to file descriptor 2 (rcl's own log lines) in a temporary file.

    Yields a list that receives the held text when the block ends; the caller decides
    whether to write it out (a successful init) or drop it (the error is reported once).
    """
    held: list[str] = []
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as tmp:
            os.dup2(tmp.fileno(), 2)
            try:
                yield held
            finally:
                os.dup2(saved, 2)
                tmp.seek(0)
                held.append(tmp.read().decode(errors='replace'))
    finally:
        os.close(saved)


def init_from_arguments(args: list[str] | None) -> None:
    """
    ``rclpy.init`` on the process arguments, turning every failure into a StartupError.

    :param args: the arguments (None: ``sys.argv``).
    :raises StartupError: one line naming the problem.
    """
    argv = list(sys.argv if args is None else args)
    check_params_files(argv)
    with _stderr_held() as held:
        try:
            rclpy.init(args=args)
            failure = None
        except (_rclpy.RCLError, RuntimeError, ValueError) as err:
            failure = err
    if failure is not None:
        raise StartupError(f'invalid arguments: {rcl_message(failure)}') from None
    if held and held[0]:
        sys.stderr.write(held[0])


def run_node(name: str, factory: Callable, *, spin: Callable | None = None, args=None) -> int:
    """
    Create a node, spin it, and always shut down cleanly.

    ``rclpy.init`` (arguments it refuses end here); build the node (a wrong or undeclared
    parameter ends here); each start-up error is one line naming it and exit code 2, never a
    traceback; spin; Ctrl-C and external shutdown end quietly; the node is destroyed and the
    context shut down in every case.

    :param name: node name, for messages.
    :param factory: builds the node (called after rclpy.init).
    :param spin: spins the node until done (default: rclpy.spin).
    :param args: command-line arguments for rclpy.init.
    :return: the process exit code.
    """
    try:
        init_from_arguments(args)
    except StartupError as err:
        print(f'{name}: {clip_text(str(err))}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0
    node = None
    rc = 0
    try:
        try:
            node = factory()
            refuse_undeclared(node)
        except (ConfigError, ParameterException) as err:
            print(f'{name}: invalid parameter: {clip_text(str(err))}', file=sys.stderr)
            rc = 2
        except (NameValidationException, _rclpy.RCLError) as err:
            print(f'{name}: invalid arguments: {clip_text(rcl_message(err))}', file=sys.stderr)
            rc = 2
        if rc == 0:
            (spin or rclpy.spin)(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc
