# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
Tests of ``auv-attitude replay`` on the shipped example bags and on broken ones.

Offline replay must reproduce the numbers bags/README.md states; live replay (the bag played
into a real graph of processes) must give the same estimates as offline; a bad bag gets one
clear message, exit code 2, and no output folder.
"""

import json
from pathlib import Path
import re
import shutil
import subprocess
import sys

from auv_attitude import bags
from auv_attitude.apps.replay import load_recording
from auv_attitude.core.estimation.estimators import METHODS
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / 'bags' / 'launch_seed0_weighted'
README = ROOT / 'bags' / 'README.md'


def cli(*args, timeout=240):
    """Run ``auv-attitude`` from this checkout; return the completed process."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def stated_numbers() -> dict:
    """Return {method: (roll, pitch)} from the offline-replay table of bags/README.md."""
    out = {}
    for line in README.read_text().splitlines():
        m = re.match(r'\|\s*`?(\w+)`?\s*\|'
                     r'\s*([0-9.]+)\s*\|\s*([0-9.]+)\s*\|', line)
        if m:
            out[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    return out


def orientations(bag: Path, topic: str) -> np.ndarray:
    """Return (N, 14): stamp, xyzw and the orientation covariance of each Imu on topic."""
    rows = []
    for stamp, _, raw in load_recording(bag, imu_topic=topic, truth_topic=None).imu:
        m = deserialize_message(raw, Imu)
        o = m.orientation
        rows.append([stamp, o.x, o.y, o.z, o.w, *m.orientation_covariance])
    return np.array(rows)


def test_the_readme_states_every_method():
    """Check that the README has a number for each method of the registry, and no other."""
    assert sorted(stated_numbers()) == sorted(METHODS)


@pytest.mark.parametrize('method', ['gyro', 'weighted', 'improved'])
def test_offline_replay_gives_the_numbers_the_readme_states(method, tmp_path):
    """Check the offline replay of the shipped bag against bags/README.md."""
    out = tmp_path / method
    result = cli('replay', EXAMPLE, '--method', method, '--out', out, '--no-plots')
    assert result.returncode == 0, result.stdout + result.stderr
    rep = json.loads((out / 'report' / 'report.json').read_text())
    (ev,) = rep['evaluations']
    roll, pitch = stated_numbers()[method]
    assert round(ev['table']['roll']['rms'], 3) == roll
    assert round(ev['table']['pitch']['rms'], 3) == pitch
    assert ev['counts']['matched'] == 2001 and ev['counts']['unmatched'] == 0
    info = bags.bag_info(out / 'bag')
    assert info.complete
    assert info.topics['/imu/data'].count == 2001
    assert info.topics['/imu/data_raw'].count == 2001  # the input is copied


def test_a_sensor_profile_tells_improved_the_simulated_sensor(tmp_path):
    """--sensor-profile: the Table 1 sensor's figures; lower roll and pitch than the defaults."""
    told = cli('replay', EXAMPLE, '--method', 'improved', '--no-plots', '--out', tmp_path / 't',
               '--sensor-profile', ROOT / 'config' / 'sensors' / 'table1_per_sample.yaml')
    assert told.returncode == 0, told.stderr
    (ev,) = json.loads((tmp_path / 't' / 'report' / 'report.json').read_text())['evaluations']
    roll, pitch = stated_numbers()['improved']
    assert ev['table']['roll']['rms'] < 0.5 * roll and ev['table']['pitch']['rms'] < 0.7 * pitch
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    weighted_rate_threshold: 0.2\n')
    refused = cli('replay', EXAMPLE, '--method', 'improved', '--out', tmp_path / 'b',
                  '--sensor-profile', bad)
    assert refused.returncode == 2 and 'not a sensor figure' in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    assert not (tmp_path / 'b').exists()


def test_offline_replay_takes_parameters_and_refuses_bad_ones(tmp_path):
    """Check that -p changes the result and that a wrong value is refused by name."""
    base = cli('replay', EXAMPLE, '--method', 'weighted', '--out', tmp_path / 'a', '--no-plots')
    other = cli('replay', EXAMPLE, '--method', 'weighted', '-p', 'weighted_rate_threshold=0.5',
                '--out', tmp_path / 'b', '--no-plots')
    assert base.returncode == 0 and other.returncode == 0, other.stderr
    rms = [json.loads((tmp_path / d / 'report' / 'report.json').read_text())
           ['evaluations'][0]['table']['pitch']['rms'] for d in ('a', 'b')]
    assert rms[0] != rms[1]
    bad = cli('replay', EXAMPLE, '-p', 'weighted_rate_threshold=-1', '--out', tmp_path / 'c')
    assert bad.returncode == 2 and 'weighted_rate_threshold' in bad.stderr
    assert not (tmp_path / 'c').exists()


def test_replay_never_overwrites_unless_asked(tmp_path):
    """
    Check that an existing output is refused, kept on a bad bag, and replaced with --force.

    --force replaces an earlier replay output only: a folder holding anything else is refused.
    """
    out = tmp_path / 'o'
    result = cli('replay', EXAMPLE, '--method', 'weighted', '--out', out, '--no-plots')
    assert result.returncode == 0, result.stderr
    first = (out / 'report' / 'report.json').read_text()
    result = cli('replay', EXAMPLE, '--method', 'gyro', '--out', out, '--no-plots')
    assert result.returncode == 2 and 'exists' in result.stderr
    result = cli('replay', tmp_path / 'no-such-bag', '--out', out, '--force')
    assert result.returncode == 2 and (out / 'report' / 'report.json').read_text() == first
    (out / 'keep.txt').write_text('mine')
    result = cli('replay', EXAMPLE, '--method', 'gyro', '--out', out, '--no-plots', '--force')
    assert result.returncode == 2 and 'keep.txt, which this command did not write' in \
        result.stderr
    assert (out / 'keep.txt').read_text() == 'mine'
    (out / 'keep.txt').unlink()
    result = cli('replay', EXAMPLE, '--method', 'gyro', '--out', out, '--no-plots', '--force')
    assert result.returncode == 0, result.stderr
    assert (out / 'report' / 'report.json').read_text() != first and (out / 'bag').is_dir()


def test_live_replay_gives_the_same_estimates_as_offline(tmp_path):
    """Check that the bag played into a real graph gives the offline estimates exactly."""
    live = cli('replay', EXAMPLE, '--live', '--with-graph', '--rate', '0', '--methods',
               'improved', '--no-plots', '--out', tmp_path / 'live')
    assert live.returncode == 0, live.stdout + live.stderr
    off = cli('replay', EXAMPLE, '--method', 'improved', '--namespace', 'improved',
              '--out', tmp_path / 'off', '--no-plots')
    assert off.returncode == 0, off.stderr
    a = orientations(tmp_path / 'live' / 'bag', '/improved/imu/data')
    b = orientations(tmp_path / 'off' / 'bag', '/improved/imu/data')
    assert a.shape == b.shape == (2001, 14)
    assert np.array_equal(a, b)


def _broken_bags(tmp_path: Path) -> dict:
    """Build one bag per failure case from the example bag."""
    cases = {}
    zero = tmp_path / 'zero.mcap'
    zero.write_bytes(b'')
    cases['zero-byte'] = (zero, 'empty')
    trunc = tmp_path / 'truncated'
    shutil.copytree(EXAMPLE, trunc)
    (data,) = list(trunc.glob('*.mcap'))
    data.write_bytes(data.read_bytes()[: data.stat().st_size // 2])
    cases['truncated'] = (trunc, 'truncated')
    meta = tmp_path / 'badmeta'
    shutil.copytree(EXAMPLE, meta)
    (meta / 'metadata.yaml').write_text('rosbag2_bagfile_information: [not, a, mapping\n')
    cases['metadata'] = (meta, 'metadata')
    cases['missing'] = (tmp_path / 'nothing-here', 'does not exist')
    return cases


@pytest.mark.parametrize('case', ['zero-byte', 'truncated', 'metadata', 'missing'])
def test_a_broken_bag_gets_one_clear_message_and_no_output(case, tmp_path):
    """Check each broken bag: exit code 2, a message naming the problem, no output."""
    bag, words = _broken_bags(tmp_path)[case]
    out = tmp_path / 'out'
    result = cli('replay', bag, '--out', out)
    assert result.returncode == 2, result.stdout + result.stderr
    assert words in result.stderr.lower(), result.stderr
    assert 'Traceback' not in result.stderr
    assert not out.exists()


def test_a_bag_without_the_imu_topic_or_with_another_type_is_refused(tmp_path):
    """Check the topic checks: a missing topic lists the bag's topics; a wrong type says so."""
    result = cli('replay', EXAMPLE, '--imu-topic', '/no/such/imu', '--out', tmp_path / 'a')
    assert result.returncode == 2
    assert "no IMU topic '/no/such/imu'" in result.stderr and '/imu/data_raw' in result.stderr
    result = cli('replay', EXAMPLE, '--imu-topic', '/ground_truth/pose', '--out', tmp_path / 'b')
    assert result.returncode == 2
    assert 'geometry_msgs/msg/PoseStamped, expected sensor_msgs/msg/Imu' in result.stderr
    assert not (tmp_path / 'a').exists() and not (tmp_path / 'b').exists()


def test_live_replay_of_a_broken_bag_fails_before_starting_anything(tmp_path):
    """Check that the live mode checks the bag first and starts no process."""
    result = cli('replay', tmp_path / 'nothing', '--live')
    assert result.returncode == 2 and 'does not exist' in result.stderr.lower()
