# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Check that every source file carries the copyright and licence header.

ament_copyright is not published on PyPI, so this test does its job: every Python and shell
file of the package (setup.py excepted, as ament_copyright does) names the copyright holder and
the Apache-2.0 licence in its first lines.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP_DIRS = {'.venv', 'build', 'install', 'log', 'runs', '.git'}


def _sources():
    for path in sorted(ROOT.rglob('*')):
        rel = path.relative_to(ROOT)
        hidden = any(part.startswith('.') and part != '.ci' for part in rel.parts)
        if rel.parts[0] in SKIP_DIRS or hidden:
            continue
        if path.name == 'setup.py' and path.parent == ROOT:
            continue
        if path.suffix in ('.py', '.sh') or (path.parent.name == '.ci' and path.is_file()):
            yield path


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    missing = []
    sources = list(_sources())
    assert len(sources) > 5, 'the source scan found almost nothing; is ROOT right?'
    for path in sources:
        head = '\n'.join(path.read_text(encoding='utf-8').splitlines()[:15])
        if 'Copyright' not in head or ('Apache License' not in head and 'Apache-2.0' not in head):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, 'files without a copyright/licence header: ' + ', '.join(missing)
