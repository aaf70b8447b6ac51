# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""``python -m auv_attitude.core``: compile the core's compiled code into numba's cache."""

from auv_attitude.core.analysis.warm import warm

print(f'auv_attitude: compiled code ready in {warm():.1f} s')
