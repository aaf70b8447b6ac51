# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""``python -m auv_attitude.cli``: the ``auv-attitude`` command."""

import sys

from auv_attitude.cli.command import main

sys.exit(main())
