# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Every command the README (and the docs beside it) shows is a real command (issue 22, item 2).

The cheap check, without running the long ones: each ``auv-attitude`` line of a code block is
parsed by the real parser (subcommand, options, their values, ``-p`` names against the
estimator's parameters), each ``make`` line names a target of the Makefile, no command uses a
path that only this machine has (``../shared``), and the set-up puts the command where the
README says (``tools/setup_env.sh`` installs the checkout into ``.venv``, giving
``.venv/bin/auv-attitude``).  Inline mentions (```auv-attitude replay BAG```) must name a real
subcommand.
"""

import contextlib
import io
from pathlib import Path
import re
import shlex

from auv_attitude.cli.command import build_parser
from auv_attitude.cli.options import estimator_parameter_names, parameter_overrides
from auv_attitude.core.params import load_parameter_file
import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / 'README.md', ROOT / 'bags' / 'README.md', ROOT / 'docs' / 'SWEEP.md',
        ROOT / 'docs' / 'RESULTS.md', ROOT / 'docs' / 'SENSORS.md']
COMMAND = ('.venv/bin/auv-attitude ', 'auv-attitude ')
#: Placeholders the docs use, and what stands for them in the check.
PLACEHOLDERS = {'<method>': 'weighted', 'N': '2', 'K': '1'}


def _blocks(text: str):
    """Yield the lines of the fenced code blocks of a Markdown text (not of ```text output)."""
    inside = output = False
    for line in text.splitlines():
        if line.startswith('```'):
            inside = not inside
            output = inside and line.strip() == '```text'
            continue
        if inside and not output:
            yield line.strip()


def commands():
    """Return [(doc, line)] of every auv-attitude and make line in the docs' code blocks."""
    out = []
    for doc in DOCS:
        for line in _blocks(doc.read_text(encoding='utf-8')):
            if line.startswith(COMMAND) or line.startswith('make '):
                line = shlex.join(shlex.split(line, comments=True))  # without a # comment
                out.append((doc.relative_to(ROOT).as_posix(), line))
    return out


def inline_mentions():
    """Return [(doc, text)] of the inline code spans that start with auv-attitude SUBCOMMAND."""
    out = []
    for doc in DOCS:
        for span in re.findall(r'`([^`\n]+)`', doc.read_text(encoding='utf-8')):
            if span.startswith(COMMAND) and len(span.split()) >= 2:
                out.append((doc.relative_to(ROOT).as_posix(), span))
    return out


def test_the_docs_show_commands():
    """Check that the extraction finds the README's commands (it must not pass by finding none)."""
    found = [line for doc, line in commands() if doc == 'README.md']
    assert any(' replay ' in line for line in found) and any(' realdata ' in line
                                                             for line in found)
    assert 'make run' in found and 'make venv' in found


@pytest.mark.parametrize('doc, line', commands())
def test_each_command_parses_as_written(doc, line):
    """Check a code-block command with the real parser, and its -p names."""
    assert '../shared' not in line and '/work/' not in line, (doc, line)
    words = shlex.split(line)
    if words[0] == 'make':
        targets = re.findall(r'^([a-z][a-z_-]*):', (ROOT / 'Makefile').read_text(), re.M)
        assert all(w in targets for w in words[1:]), (doc, line, targets)
        return
    if words[0].startswith('.venv/'):
        assert words[0] == '.venv/bin/auv-attitude'
    args = [PLACEHOLDERS.get(w, w) for w in words[1:]]
    args = [a.replace('<method>', 'weighted') for a in args]
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            parsed = build_parser().parse_args(args)
    except SystemExit as stop:
        pytest.fail(f'{doc}: {line!r} does not parse (exit {stop.code}): {err.getvalue()}')
    if getattr(parsed, 'param', None):
        flat = load_parameter_file(ROOT / 'config' / 'attitude_estimator.yaml',
                                   'attitude_estimator')
        parameter_overrides(parsed.param, estimator_parameter_names(flat))


@pytest.mark.parametrize('doc, span', inline_mentions())
def test_each_inline_mention_names_a_subcommand(doc, span):
    """Check that ``auv-attitude X ...`` in the text names a real subcommand X."""
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == 'command')
    assert span.split()[1] in sub.choices, (doc, span)
    assert '../shared' not in span, (doc, span)


def test_the_setup_installs_the_command_the_readme_uses():
    """Check that tools/setup_env.sh installs the checkout (editable), giving bin/auv-attitude."""
    setup = (ROOT / 'tools' / 'setup_env.sh').read_text()
    assert re.search(r'pip install [^\n]*--no-deps[^\n]*\n?[^\n]*-e "\$here"', setup), setup
    assert '"$venv/bin/auv-attitude" --version' in setup
    readme = (ROOT / 'README.md').read_text()
    assert '.venv/bin/auv-attitude' in readme and 'source .venv/bin/activate' in readme
    setup_py = (ROOT / 'setup.py').read_text()
    assert "'auv-attitude = auv_attitude.cli:main'" in setup_py
