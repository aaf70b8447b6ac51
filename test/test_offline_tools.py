# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The offline tools as a ROS user meets them (issue 22, item 5).

``replay``: progress on stderr while it works, ``-p name:=value`` (the ROS spelling) taken like
``name=value``, an unknown name refused with the three nearest, the input's offered QoS kept in
the replayed bag (a transient-local end marker stays transient local).
"""

from pathlib import Path
import subprocess
import sys

from auv_attitude import bags
from auv_attitude.cli.options import parameter_overrides
from auv_attitude.core.params import ConfigError
import pytest

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / 'bags' / 'launch_seed0_weighted'
EXCERPT = ROOT / 'bags' / 'broad_02_excerpt'


def cli(*args, timeout=300):
    """Run ``auv-attitude`` from this checkout; return the completed process."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def test_ros_spelling_and_nearest_names():
    """Check ``:=``, ``=`` and the refusal of an unknown name (three nearest, one line)."""
    known = {'weighted_rate_threshold', 'weighted_norm_threshold', 'weighted_rate_low',
             'init_mode', 'method'}
    assert parameter_overrides(['weighted_rate_threshold:=0.2', 'init_mode=accel_window'],
                               known) == {'weighted_rate_threshold': 0.2,
                                          'init_mode': 'accel_window'}
    with pytest.raises(ConfigError) as err:
        parameter_overrides(['weighted_rate_treshold:=0.2'], known)
    text = str(err.value)
    assert "undeclared parameter 'weighted_rate_treshold' (nearest declared: " in text
    assert text.count("'weighted_") == 5 and 'init_mode' not in text and '\n' not in text
    with pytest.raises(ConfigError, match='expected name=value'):
        parameter_overrides(['weighted_rate_threshold'], known)


def test_replay_takes_the_ros_spelling_and_keeps_the_offered_qos(tmp_path):
    """Check -p name:=value equals name=value, and the QoS of every copied topic."""
    a = cli('replay', EXAMPLE, '--method', 'weighted', '-p', 'weighted_rate_threshold:=0.2',
            '--out', tmp_path / 'a', '--no-plots')
    b = cli('replay', EXAMPLE, '--method', 'weighted', '-p', 'weighted_rate_threshold=0.2',
            '--out', tmp_path / 'b', '--no-plots')
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert a.stdout.replace(str(tmp_path / 'a'), 'OUT') == \
        b.stdout.replace(str(tmp_path / 'b'), 'OUT')
    src, out = bags.bag_info(EXAMPLE), bags.bag_info(tmp_path / 'a' / 'bag')
    assert src.qos['/launch_sim/finished'] == 'reliable/transient_local'
    for topic, words in src.qos.items():
        if topic in out.topics and not topic.startswith('/weighted/'):
            assert out.qos[topic] == words, topic
    assert out.qos['/imu/data'] == out.qos['/tf'] == 'reliable/volatile'
    assert all(out.qos.values())  # no topic without a profile (was: [])


def test_replay_refuses_an_unknown_parameter_with_the_nearest_three(tmp_path):
    """Check the one-line refusal (it listed all 42 names on one 892-character line)."""
    bad = cli('replay', EXAMPLE, '-p', 'weighted_rate_treshold:=0.2', '--out', tmp_path / 'c')
    assert bad.returncode == 2
    (line,) = bad.stderr.strip().splitlines()
    assert "undeclared parameter 'weighted_rate_treshold' (nearest declared: " in line
    assert line.count(',') <= 2 and len(line) < 250, line
    assert not (tmp_path / 'c').exists()


def test_replay_and_import_show_progress_on_stderr(tmp_path):
    """Check the progress lines of a replay that takes more than two seconds."""
    done = cli('replay', EXCERPT, '--method', 'improved', '-p', 'init_mode:=accel_window',
               '--out', tmp_path / 'r', '--no-plots')
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines and all(line.startswith('[replay ') for line in lines), lines
    assert any('reading and checking' in line for line in lines)
    assert any('8572 estimates; writing' in line for line in lines)
    assert '[replay' not in done.stdout


def test_realdata_heading_agrees_with_replay(tmp_path):
    """
    Check realdata's heading on the BROAD excerpt against replay's yaw (it was 91 deg vs 1.3).

    Both start as the node does (``start_yaw`` auto: yaw 0 in ENU from ``accel_window``).
    """
    import json
    from auv_attitude.apps import realdata
    result = realdata.score_recording(EXCERPT, methods=('improved',), peers=False)
    heading = result['scores']['improved (accel_window)']['heading_rmse_deg']
    done = cli('replay', EXCERPT, '--method', 'improved', '-p', 'init_mode:=accel_window',
               '--out', tmp_path / 'r', '--no-plots')
    assert done.returncode == 0, done.stderr
    (ev,) = json.loads((tmp_path / 'r' / 'report' / 'report.json').read_text())['evaluations']
    yaw = ev['table']['yaw']['rms']
    assert heading < 3.0 and yaw < 3.0 and abs(heading - yaw) < 1.0, (heading, yaw)


def test_the_sweep_table_says_above_where_the_readme_does():
    """Check the printed crossing words: 'above' (README, below_grid in the file), 'below'."""
    from auv_attitude.apps.sweep_runner import format_crossings
    rows = [{'metric': 'tilt_rms', 'at_baseline': True, 'threshold': 1.0, 'axis': 'gyro_bias',
             'method': m, 'status': s, 'crossing': c}
            for m, s, c in (('gyro', 'below_grid', None), ('weighted', 'crossed', 3.99),
                            ('improved', 'beyond_grid', None))]
    text = format_crossings(rows)
    last = text.splitlines()[-1].split()
    assert last == ['gyro_bias', 'above', '3.99', 'below'], text
    assert 'below grid' not in text
    readme = (ROOT / 'README.md').read_text()
    assert '*above*: already above 1 deg at the smallest scale' in readme


def test_replay_force_replaces_only_what_it_wrote(tmp_path):
    """
    Check --force: a user's file inside the earlier output's report/ is never deleted.

    The earlier output lists its files (.auv-attitude-replay.json); --force refuses a folder
    holding any other file, before any work, and otherwise removes only the listed ones.
    """
    out = tmp_path / 'o'
    first = cli('replay', EXAMPLE, '--method', 'weighted', '--out', out, '--no-plots')
    assert first.returncode == 0, first.stderr
    assert (out / '.auv-attitude-replay.json').is_file()
    notes = out / 'report' / 'notes.txt'
    notes.write_text('mine')
    again = cli('replay', EXAMPLE, '--method', 'gyro', '--out', out, '--no-plots', '--force')
    assert again.returncode == 2
    (line,) = again.stderr.strip().splitlines()
    assert 'holds report/notes.txt, which this command did not write' in line, line
    assert notes.read_text() == 'mine' and (out / 'report' / 'report.json').is_file()
    notes.unlink()
    (out / '.auv-attitude-replay.json').unlink()  # an output without the record: refused
    again = cli('replay', EXAMPLE, '--method', 'gyro', '--out', out, '--no-plots', '--force')
    assert again.returncode == 2 and 'saying what replay wrote there' in again.stderr
    assert (out / 'report' / 'report.json').is_file()


def test_replay_force_onto_a_folder_it_cannot_change_is_one_line(tmp_path, monkeypatch, capsys):
    """Check a removal the file system refuses (was a PermissionError traceback)."""
    from auv_attitude.apps import replay
    from auv_attitude.cli import command
    out = tmp_path / 'o'
    assert cli('replay', EXAMPLE, '--method', 'gyro', '--out', out, '--no-plots').returncode == 0
    before = sorted(p.name for p in (out / 'report').iterdir())

    def refuse(path, *args, **kwargs):
        raise PermissionError(13, 'Permission denied', str(path))
    monkeypatch.setattr(replay.Path, 'unlink', refuse)
    rc = command.main(['replay', str(EXAMPLE), '--method', 'gyro', '--out', str(out),
                       '--no-plots', '--force'])
    err = capsys.readouterr().err.strip().splitlines()  # after the work: progress lines first
    assert rc == 2 and all(line.startswith('[replay ') for line in err[:-1]), err
    assert 'cannot remove the earlier output (Permission denied' in err[-1]
    assert 'Traceback' not in '\n'.join(err)
    assert sorted(p.name for p in (out / 'report').iterdir()) == before
    monkeypatch.setattr(replay.os, 'access', lambda *a: False)
    rc = command.main(['replay', str(EXAMPLE), '--method', 'gyro', '--out', str(out),
                       '--no-plots', '--force'])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and 'cannot be changed (no write permission)' in err[0]
