# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The ``auv-attitude`` command line: :func:`main` parses the arguments and runs a subcommand.

One module per subcommand (``run``, ``replay``, ``plot``, ``montecarlo``, ``bench``, ``sweep``,
``import_log`` for ``import``, ``realdata``, ``recover``), what they share in ``options``, and
``command``, which assembles the parser and holds :func:`main`.
"""

from auv_attitude.cli.command import main

__all__ = ['main']
