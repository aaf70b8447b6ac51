# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The refusals of ``auv-attitude``: output paths and arguments, checked before any work.

Each case runs the command as a subprocess from this checkout, like a user, on real files and
folders in a temporary directory (and on ``/proc``, where nothing can be created).  A refusal
is exit code 2, one line on stderr naming the option and the path, no traceback, nothing
written, no input changed, and no progress line (the work never started).
"""

import hashlib
import os
from pathlib import Path
import shutil
import subprocess
import sys

from auv_attitude import bags
from auv_attitude.core.analysis import montecarlo
import pytest
from rosbags.rosbag2 import Reader

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / 'bags' / 'launch_seed1_all_3s'
SHORT_MC = ('montecarlo', '--runs', '2', '--duration', '1', '--noise-reading', 'per_sample')


def cli(*args, timeout=180):
    """Run ``auv-attitude`` from this checkout; return the completed process."""
    return subprocess.run([sys.executable, '-m', 'auv_attitude.cli', *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def refused(result, *words) -> str:
    """Check a refusal: exit 2, one stderr line with the words, no traceback, no progress."""
    err = result.stderr
    assert result.returncode == 2, result.stdout + err
    assert len(err.strip().splitlines()) == 1, err
    assert 'Traceback' not in err and result.stdout == '', result.stdout + err
    for word in words:
        assert word in err, err
    return err


def digest(path: Path) -> dict:
    """Return the sha256 of every file below (or at) a path, by relative path."""
    files = [path] if path.is_file() else sorted(p for p in path.rglob('*') if p.is_file())
    return {str(p.relative_to(path.parent)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in files}


def test_replay_never_deletes_or_writes_into_its_input(tmp_path):
    """Check --out equal to, holding, inside, or linked to the input bag, with --force."""
    v = tmp_path / 'v'
    shutil.copytree(BAG, v / 'bag')
    (tmp_path / 'link').symlink_to(v / 'bag')
    before = digest(v)
    cases = [(v, ('--force',), 'holds the input'), (v / 'bag', ('--force',), 'is the input'),
             (v / 'bag' / 'sub', (), 'is inside the input'),
             (tmp_path / 'link', ('--force',), 'is the input'),
             (v / 'bag', ('--live', '--with-graph'), 'is the input')]
    for out, extra, words in cases:
        refused(cli('replay', v / 'bag', '--out', out, '--no-plots', *extra), f'--out {out}',
                words)
        assert digest(v) == before, out
    assert sorted(os.listdir(tmp_path)) == ['link', 'v']
    # The bag's storage file stands for the bag folder.
    refused(cli('replay', v / 'bag' / 'launch_seed1_all_3s.mcap', '--out', v, '--force'),
            'holds the input')
    assert digest(v) == before


@pytest.fixture
def places(tmp_path):
    """Return a file, an empty and a full folder, a parameter file, a killed recording."""
    (tmp_path / 'FILE').write_text('mine')
    (tmp_path / 'DIR').mkdir()
    (tmp_path / 'FULL').mkdir()
    (tmp_path / 'FULL' / 'keep.txt').write_text('mine')
    shutil.copyfile(ROOT / 'config' / 'launch_sim.yaml', tmp_path / 'sim.yaml')
    return tmp_path


# (command, words in the refusal); T stands for the temporary directory of `places`.
OUTPUT_CASES = [
    (('replay', BAG, '--out', '/proc/x'), 'nothing can be created in /proc'),
    (('replay', BAG, '--out', 'T/FILE/sub'), 'T/FILE is not a folder'),
    (('replay', BAG, '--out', 'T/FULL', '--force'), 'keep.txt, which this command did not'),
    (('replay', BAG, '--out', 'T/DIR'), 'already exists; choose another --out or pass --force'),
    (SHORT_MC + ('--json', '/proc/x.json'), 'nothing can be created in /proc'),
    (SHORT_MC + ('--json', 'T/DIR', '--force'), '--json T/DIR is a folder'),
    (SHORT_MC + ('--json', 'T/FILE'), 'already exists; choose another --json or pass --force'),
    (SHORT_MC + ('--export', 'T/FILE/x.npz'), 'T/FILE is not a folder'),
    (SHORT_MC + ('--plots', 'T/FILE'), '--plots T/FILE exists and is not a folder'),
    (SHORT_MC + ('--plots', 'T/FULL'), 'pass --force'),
    (SHORT_MC + ('--json', 'T/DIR/a', '--plots', 'T/DIR/a'), 'overlap'),
    (SHORT_MC + ('--config-sim', 'T/sim.yaml', '--json', 'T/sim.yaml', '--force'),
     '--json T/sim.yaml is the input T/sim.yaml'),
    (('run', '--runs-dir', '/proc'), 'nothing can be created in /proc'),
    (('run', '--runs-dir', 'T/FILE'), '--runs-dir T/FILE exists and is not a folder'),
    (('run', '--runs-dir', 'T', '--name', 'FULL'), 'T/FULL exists; choose another --name'),
    (('run', '--runs-dir', 'T', '--name', '../x'), "--name '../x': expected a folder name"),
    (('plot', '--out', 'T/FILE'), '--out T/FILE exists and is not a folder'),
    (('plot', '--out', 'T/FULL'), 'pass --force'),
    (('bench', '--runs', '2', '--json', 'T/DIR'), '--json T/DIR is a folder'),
    (('bench', '--runs', '2', '--json', '/proc/b.json'), 'nothing can be created in /proc'),
    (('import', 'T/FILE', '--out', 'T/FILE'), '--out T/FILE is the input T/FILE'),
    (('import', 'T/FILE', '--out', '/proc/bag'), 'nothing can be created in /proc'),
    (('realdata', BAG, '--out', BAG / 'results'), 'is inside the input'),
    (('realdata', BAG, '--out', 'T/FILE/r'), 'T/FILE is not a folder'),
    (('recover', BAG, '--out', BAG / 'copy'), 'is inside the input'),
]


@pytest.mark.parametrize('args, words', OUTPUT_CASES,
                         ids=[' '.join(map(str, a)).replace(str(ROOT), '.')
                              for a, _ in OUTPUT_CASES])
def test_a_bad_output_path_is_one_line_before_any_work(places, args, words):
    """Check each output refusal: one line naming it, nothing written, no input changed."""
    before = digest(places)
    args = [places / a[2:] if str(a).startswith('T/') else places if a == 'T' else a
            for a in args]
    refused(cli(*args), words.replace('T/', f'{places}/'))
    assert digest(places) == before
    assert sorted(os.listdir(places)) == ['DIR', 'FILE', 'FULL', 'sim.yaml']
    assert not list(BAG.glob('results*')) and not (BAG / 'copy').exists()


ARGUMENT_CASES = [
    (('montecarlo', '--seed', '-1'), 'argument --seed: -1 is not >= 0'),
    (('montecarlo', '--runs', '0'), 'argument --runs: 0 is not >= 1'),
    (('montecarlo', '--runs', 'many'), "argument --runs: 'many' is not an integer"),
    (('montecarlo', '--budget', '--budget-runs', '0'), 'argument --budget-runs: 0 is not >= 1'),
    (('montecarlo', '--budget-runs', '5'), '--budget-runs is given without --budget'),
    (('montecarlo', '--rate-hz', '7'), '7.0 Hz is not 1 / (k * dt)'),
    (('montecarlo', '--rate-hz', 'nan'), "argument --rate-hz: 'nan' is not a finite number"),
    (('plot', '--runs', '0'), 'argument --runs: 0 is not >= 1'),
    (('plot', '--seed', '-3'), 'argument --seed: -3 is not >= 0'),
    (('bench', '--runs', '0'), 'argument --runs: 0 is not >= 1'),
    (('bench', '--ref-runs', '0'), 'argument --ref-runs: 0 is not >= 1'),
    (('replay', BAG, '--tolerance', '-1'), "argument --tolerance: '-1' is not a finite number"),
    (('run', '--real-time-factor', '-1'), "argument --real-time-factor: '-1' is not a finite"),
    (('run', '--timeout', '0'), "argument --timeout: '0' is not a finite number > 0"),
    (('run', '--seed', '3000000000'), "parameter 'seed': 3000000000 is outside"),
    (('import', BAG, '--out', '/tmp/x', '--gyro-stddev', '-1'), 'argument --gyro-stddev'),
]


@pytest.mark.parametrize('args, words', ARGUMENT_CASES,
                         ids=[' '.join(map(str, a)).replace(str(ROOT), '.')
                              for a, _ in ARGUMENT_CASES])
def test_a_bad_argument_is_one_line_before_any_work(args, words):
    """Check each argument refusal: exit 2, one line, before any progress line."""
    refused(cli(*args), words)


def test_a_monte_carlo_too_big_for_the_memory_is_refused_with_the_estimate():
    """Check --runs 100000000: refused at once with the memory it needs and what there is."""
    err = refused(cli('montecarlo', '--runs', '100000000'), 'needs about', 'TiB of memory',
                  'available: use fewer runs')
    need = montecarlo.memory_estimate(100_000_000, 2001, readings=2) / 2 ** 40
    assert f'about {need:.1f} TiB' in err


def test_the_memory_estimate_is_what_a_monte_carlo_holds():
    """Check the estimate against the bytes of the arrays a real (small) Monte Carlo keeps."""
    from auv_attitude.cli.options import launch_config, with_duration
    from auv_attitude.core.params import load_parameter_file
    from auv_attitude.ros.node_params import estimator_file_params
    _, config = launch_config(None)
    config = with_duration(config, 2.0)
    params = estimator_file_params(load_parameter_file(ROOT / 'config' /
                                                       'attitude_estimator.yaml',
                                                       'attitude_estimator'), launch=True)[0]
    res = montecarlo.run_montecarlo(config, params, runs=3, seed=1, rate_hz=100.0)
    held = res.data.f_meas.nbytes + res.data.omega_meas.nbytes
    for name, out in res.outputs.items():
        held += out.euler.base.nbytes + out.maneuver.nbytes + out.valid.nbytes
        held += res.errors_deg[name].nbytes
    estimate = montecarlo.memory_estimate(3, res.t.size)
    # Held arrays plus the transient of drawing (the largest of the phases, a few percent).
    assert held <= estimate <= 1.1 * held


def test_refusals_stay_short_and_name_what_they_refuse(tmp_path):
    """Check a 100 kB topic name and a 1 MB parameter value: cut, with their length."""
    topic = '/' + 'm' * 100_000
    err = refused(cli('replay', BAG, '--imu-topic', topic, '--out', tmp_path / 'o'),
                  "no IMU topic '/mmm", '(100003 characters)')
    assert len(err) < 1000
    text = (ROOT / 'config' / 'attitude_estimator.yaml').read_text()
    big = tmp_path / 'big.yaml'
    big.write_text(text.replace('method: weighted', 'method: ' + 'x' * 1_000_000))
    assert big.stat().st_size > 1_000_000
    err = refused(cli('replay', BAG, '--config-estimator', big, '--out', tmp_path / 'o'),
                  "parameter 'method'", '(1000000 characters)')
    assert len(err) < 1000 and not (tmp_path / 'o').exists()


KILLED = r"""
from auv_attitude import bags
import os, sys
w = bags.BagWriter(sys.argv[2], flush_every=100)
w.add_topic('/imu/data_raw', 'sensor_msgs/msg/Imu')
for _, _, t, raw in bags.read_raw(sys.argv[1], ['/imu/data_raw']):
    w.write('/imu/data_raw', t, raw)
w.flush()
os._exit(0)  # as if killed: no close, no metadata.yaml, no mcap footer
"""


def test_a_killed_recording_is_refused_naming_the_cli_option_and_recovered(tmp_path):
    """Check the refusal says --allow-incomplete, and that recover makes it readable."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    subprocess.run([sys.executable, '-c', KILLED, str(BAG), str(tmp_path / 'rec')], env=env,
                   check=True, timeout=120)
    partial = tmp_path / ('rec' + bags.PARTIAL_SUFFIX)
    assert partial.is_dir() and not (partial / 'metadata.yaml').exists()
    err = refused(cli('replay', tmp_path / 'rec', '--out', tmp_path / 'o'),
                  f'give {partial} and pass --allow-incomplete')
    assert 'read_raw' not in err
    err = refused(cli('replay', partial, '--out', tmp_path / 'o'), 'pass --allow-incomplete')
    assert 'read_raw' not in err
    err = refused(cli('replay', partial, '--live'), 'pass --allow-incomplete')
    err = refused(cli('realdata', partial, '--out', tmp_path / 'o'), 'auv-attitude recover')
    assert 'read_raw' not in err
    ok = cli('replay', partial, '--allow-incomplete', '--out', tmp_path / 'o', '--no-plots')
    assert ok.returncode == 0, ok.stderr
    ok = cli('recover', partial, '--out', tmp_path / 'fixed')
    assert ok.returncode == 0, ok.stderr
    assert '301 messages on 1 topics' in ok.stdout
    for bag in (tmp_path / 'o' / 'bag', tmp_path / 'fixed'):
        with Reader(bag) as reader:
            assert sum(1 for _ in reader.messages()) > 0
    refused(cli('recover', partial, '--out', tmp_path / 'fixed'), 'already exists')
