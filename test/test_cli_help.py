# Copyright 2026 The auv_attitude authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""The command's top-level help names every subcommand, and ``--version`` the package version."""

from pathlib import Path
import re
import subprocess
import sys

import auv_attitude
from auv_attitude import cli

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
