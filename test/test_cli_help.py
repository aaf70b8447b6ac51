# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0


"""The top-level help names every subcommand, every option has help; ``--version``."""

import argparse
from pathlib import Path
import re
import subprocess
import sys

import auv_attitude
from auv_attitude.cli import command as cli

ROOT = Path(__file__).resolve().parents[1]


def test_the_version_is_the_one_of_package_xml_and_setup_py():
    """Check --version against package.xml and setup.py."""
    xml = re.search(r'<version>([^<]+)</version>', (ROOT / 'package.xml').read_text()).group(1)
    setup = re.search(r"version='([^']+)'", (ROOT / 'setup.py').read_text()).group(1)
    assert auv_attitude.__version__ == xml == setup
    out = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', '--version'],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.strip() == f'auv-attitude {xml}'


def test_the_help_lists_every_subcommand():
    """Check that the top-level help names each subcommand."""
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if a.dest == 'command').choices
    text = parser.format_help()
    for name in commands:
        assert f'``auv-attitude {name}``' in text, name


def _subcommands(parser):
    """Yield (name, parser) for the command and each of its subcommands."""
    yield 'auv-attitude', parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield f'auv-attitude {name}', sub


def _undocumented(parser) -> list[str]:
    """Return the options and positionals whose help is missing or does not give a default."""
    bad = []
    for prog, sub in _subcommands(parser):
        for action in sub._actions:
            if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                continue
            name = f'{prog} {"/".join(action.option_strings) or action.dest}'
            text = action.help
            if not text or text == argparse.SUPPRESS or not text.strip():
                bad.append(f'{name}: no help')
            elif (action.option_strings and not action.required
                    and 'default' not in text.lower()):
                bad.append(f'{name}: the help does not say the default ({text!r})')
    return bad


def test_every_option_and_positional_has_a_help_that_gives_its_default():
    """Walk the parser: every argument has help text; every optional option says its default."""
    assert _undocumented(cli.build_parser()) == []


def test_the_walk_finds_an_option_without_help():
    """Check the check itself: an option without help and one without a default are found."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    sub.choices['plot'].add_argument('--undocumented')
    sub.choices['bench'].add_argument('--no-default', help='a number')
    assert _undocumented(parser) == [
        'auv-attitude plot --undocumented: no help',
        "auv-attitude bench --no-default: the help does not say the default ('a number')"]
