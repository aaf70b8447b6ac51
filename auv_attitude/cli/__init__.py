# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""The ``auv-attitude`` command line: :func:`main` parses the arguments and runs a subcommand."""

from auv_attitude.cli.command import main

__all__ = ['main']
