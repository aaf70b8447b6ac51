# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Lint the package with ament_flake8 (99 columns, single quotes, Google import order)."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXCLUDE = ['.venv', 'build', 'install', 'log', 'runs']


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=[str(ROOT), '--exclude', *[str(ROOT / e) for e in EXCLUDE]])
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)
