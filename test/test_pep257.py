# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Check docstrings with ament_pep257 (the ament convention of pydocstyle)."""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    rc = main(argv=[str(ROOT / 'auv_attitude'), str(ROOT / 'test'), str(ROOT / 'tools')])
    assert rc == 0, 'Found code style errors / warnings'
