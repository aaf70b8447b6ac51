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

"""The Jazzy entry-point pattern shared by every node of the package."""

from __future__ import annotations

import sys
from typing import Callable

from auv_attitude.core.params import ConfigError
import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException


def run_node(name: str, factory: Callable, *, spin: Callable | None = None, args=None) -> int:
    """
    Create a node, spin it, and always shut down cleanly.

    ``rclpy.init``; build the node (a wrong parameter ends here with a message naming it and
    exit code 2, never a traceback); spin; Ctrl-C and external shutdown end quietly; the node
    is destroyed and the context shut down in every case.

    :param name: node name, for messages.
    :param factory: builds the node (called after rclpy.init).
    :param spin: spins the node until done (default: rclpy.spin).
    :param args: command-line arguments for rclpy.init.
    :return: the process exit code.
    """
    rclpy.init(args=args)
    node = None
    rc = 0
    try:
        node = factory()
        (spin or rclpy.spin)(node)
    except (ConfigError, ParameterException) as err:
        print(f'{name}: invalid parameter: {err}', file=sys.stderr)
        rc = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc
