# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Attitude estimation for an underwater vehicle launched from a tube."""

#: The package version (package.xml and setup.py carry the same; a test checks it).
__version__ = '0.1.0'
