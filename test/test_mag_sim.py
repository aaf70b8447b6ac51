# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The simulated magnetometer: the earth field, the launch tube, the thrusters, the sample rows.

Plain tests of :mod:`auv_attitude.core.simulation.mag_model` through the data set the Monte
Carlo and launch_sim use, each against the model's own definition (the truth attitude and
position of the same launch).  launch_sim's ``imu/mag`` is tested in
test/test_launch_sim_node.py.
"""

import dataclasses
import math
from pathlib import Path
import subprocess
import sys

from auv_attitude.core import frames
from auv_attitude.core.analysis import montecarlo, sweep
from auv_attitude.core.estimation import estimators
from auv_attitude.core.params import ConfigError, load_parameter_file
from auv_attitude.core.simulation import dataset, mag_model
import numpy as np
import pytest

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'launch_sim.yaml'
FLAT = load_parameter_file(CONFIG, 'launch_sim')
RATE = 100.0


def config(duration=3.0, **mag):
    """Return the shipped configuration, ``duration`` s long, with magnetometer overrides."""
    flat = {**FLAT, 'scenario.duration': duration, **{f'mag.{k}': v for k, v in mag.items()}}
    return dataset.LaunchConfig.from_flat(flat)


def data(cfg, *, runs=3, seed=5, **kwargs):
    """Return the launch data of a configuration."""
    return dataset.make_launch_data(cfg, rate_hz=RATE, runs=runs, seed=seed, **kwargs)


def to_world(d, mag):
    """Turn magnetometer rows (on IMU stamps) in the world (NED) with the truth attitude."""
    rows = np.isfinite(d.mag_t)
    return frames.quat_rotate(d.q_ned_frd[:, rows], mag[:, rows]), rows


def test_the_earth_field_has_the_configured_norm_dip_and_declination():
    cfg = config(total_intensity=47.0e-6, inclination_deg=64.0, declination_deg=-7.5,
                 noise=0.0, tube_disturbance=False, thruster_disturbance=False)
    d = data(cfg)
    w, _ = to_world(d, d.mag_calibrated())  # iron drawn and removed: the earth field is left
    np.testing.assert_allclose(np.linalg.norm(w, axis=-1), 47.0e-6, rtol=1e-9)
    dip = np.degrees(np.arctan2(w[..., 2], np.hypot(w[..., 0], w[..., 1])))
    np.testing.assert_allclose(dip, 64.0, atol=1e-7)
    np.testing.assert_allclose(np.degrees(np.arctan2(w[..., 1], w[..., 0])), -7.5, atol=1e-7)
    # The raw reading carries the iron: not the earth field's norm.
    raw, _ = to_world(d, d.mag)
    assert np.max(np.abs(np.linalg.norm(raw, axis=-1) - 47.0e-6)) > 0.2e-6
    np.testing.assert_allclose(mag_model.earth_field_ned(cfg.mag),
                               np.median(w.reshape(-1, 3), axis=0), rtol=1e-9)


def test_the_tube_field_decays_with_the_distance_from_the_tube_mouth():
    cfg = config(tube_fraction=0.8, tube_decay_length=1.5, thruster_disturbance=False)
    d = data(cfg, sensor_errors=False)
    w, rows = to_world(d, d.mag)
    tube = w - mag_model.earth_field_ned(cfg.mag)
    distance = np.linalg.norm(d.p_ned[:, rows] - d.p_ned[:, :1], axis=-1)
    assert distance[0, -1] > 10.0  # the launch leaves the tube's field behind
    np.testing.assert_allclose(np.linalg.norm(tube, axis=-1),
                               0.8 * 50.0e-6 * np.exp(-distance / 1.5), rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(tube[:, 0], axis=-1), 0.8 * 50.0e-6, rtol=1e-9)
    # One world-fixed direction per run, another in each run.
    u = tube[:, :20] / np.linalg.norm(tube[:, :20], axis=-1, keepdims=True)
    np.testing.assert_allclose(u, np.broadcast_to(u[:, :1], u.shape), atol=1e-6)
    assert np.min(np.linalg.norm(u[0, 0] - u[1:, 0], axis=-1)) > 0.05
    # Switched off: none, whatever the distance.
    off = data(dataclasses.replace(cfg, mag=dataclasses.replace(cfg.mag,
                                                                tube_disturbance=False)),
               sensor_errors=False)
    w_off, _ = to_world(off, off.mag)
    np.testing.assert_allclose(w_off, np.broadcast_to(mag_model.earth_field_ned(cfg.mag),
                                                      w_off.shape), atol=1e-15)


def test_the_thruster_field_starts_at_propulsion_start_with_a_ripple():
    cfg = config(tube_disturbance=False, thruster_field=3.0e-6, thruster_ripple=0.2)
    d = data(cfg, sensor_errors=False)
    rows = np.isfinite(d.mag_t)
    t = d.t[rows]
    earth_body = frames.quat_rotate_inverse(d.q_ned_frd[:, rows],
                                            mag_model.earth_field_ned(cfg.mag))
    extra = np.linalg.norm(d.mag[:, rows] - earth_body, axis=-1)
    start = d.trajectory.events['motor_start'][0]
    assert start == cfg.scenario.motor_start_time > 0.0
    assert np.all(extra[:, t < start] < 1e-15)
    after = extra[:, t >= start]
    assert np.all((after >= 3.0e-6 * 0.8 - 1e-15) & (after <= 3.0e-6 * 1.2 + 1e-15))
    assert np.all(np.ptp(after, axis=1) > 3.0e-6 * 0.2)  # it ripples (0.5 Hz over 2.7 s)
    # Body-fixed: one direction per run.
    v = (d.mag[:, rows] - earth_body)[:, t >= start]
    u = v / np.linalg.norm(v, axis=-1, keepdims=True)
    np.testing.assert_allclose(u, np.broadcast_to(u[:, :1], u.shape), atol=1e-9)


def test_rows_without_a_magnetometer_sample_are_nan():
    d = data(config())  # 50 Hz beside 100 Hz
    rows = np.isfinite(d.mag_t)
    assert rows.sum() == 151 and rows[::2].all() and not rows[1::2].any()
    assert np.all(np.isnan(d.mag[:, ~rows])) and np.all(np.isfinite(d.mag[:, rows]))
    np.testing.assert_array_equal(d.mag_t[rows], d.t[rows])
    # 30 Hz: each sample goes to the first IMU sample at or after it, read at its own time.
    cfg = config(rate_hz=30.0, noise=0.0, tube_disturbance=False, thruster_disturbance=False)
    d = data(cfg, sensor_errors=False)
    rows = np.flatnonzero(np.isfinite(d.mag_t))
    t_mag = np.arange(91) / 30.0
    np.testing.assert_allclose(d.mag_t[rows], t_mag, atol=1e-12)
    assert np.all(d.t[rows] >= t_mag - 1e-12) and np.all(d.t[rows] - t_mag < 0.01)
    assert np.any(d.t[rows] - t_mag > 1e-3)  # some fall between IMU samples
    q, _ = mag_model.truth_at(d.t, d.trajectory.q_ned_frd, d.trajectory.p_ned, rows, t_mag)
    np.testing.assert_allclose(frames.quat_rotate(q, d.mag[:, rows]),
                               np.broadcast_to(mag_model.earth_field_ned(cfg.mag),
                                               (3, rows.size, 3)), atol=1e-15)
    with pytest.raises(ConfigError, match="'mag.rate_hz': 200 Hz is above the IMU rate"):
        data(config(rate_hz=200.0))


def test_the_seed_decides_and_the_magnetometer_changes_no_other_draw():
    cfg = config()
    a, b, c = data(cfg), data(cfg), data(cfg, seed=6)
    np.testing.assert_array_equal(a.mag, b.mag)
    assert not np.allclose(a.mag[:, ::2], c.mag[:, ::2])
    off = data(dataclasses.replace(cfg, mag=dataclasses.replace(cfg.mag, enabled=False)))
    assert off.mag is None and off.mag_t is None and off.mag_calibrated() is None
    np.testing.assert_array_equal(off.f_meas, a.f_meas)
    np.testing.assert_array_equal(off.omega_meas, a.omega_meas)
    # The undisturbed case: the same iron, noise and launch; only the disturbances differ.
    calm = data(dataclasses.replace(cfg, mag=dataclasses.replace(
        cfg.mag, tube_disturbance=False, thruster_disturbance=False)))
    np.testing.assert_array_equal(calm.mag_errors.hard_iron, a.mag_errors.hard_iron)
    np.testing.assert_array_equal(calm.f_meas, a.f_meas)
    late = np.isfinite(a.mag_t) & (a.t > 2.5)
    before = np.isfinite(a.mag_t) & (a.t < cfg.scenario.motor_start_time)
    assert np.max(np.abs(a.mag[:, late] - calm.mag[:, late])) > 1e-6  # the thruster
    assert np.max(np.abs(a.mag[:, before] - calm.mag[:, before])) > 10e-6  # the tube
    # The first runs of a larger draw are the runs of a smaller one.
    np.testing.assert_array_equal(data(cfg, runs=5).mag[:3], a.mag)


def test_bad_magnetometer_parameters_are_refused_with_their_name():
    with pytest.raises(ConfigError, match="'mag.tube_fraction'"):
        config(tube_fraction=-0.5)
    with pytest.raises(ConfigError, match="'mag.inclination_deg'"):
        config(inclination_deg=91.0)
    with pytest.raises(ConfigError, match="'mag.enabled': expected true or false"):
        config(enabled='yes')
    assert math.isclose(config().mag.total_intensity, 50.0e-6)


# --- the Monte Carlo and the sweep --------------------------------------------------------------

def test_the_tube_has_decayed_where_its_field_falls_below_a_hundredth_of_the_horizontal():
    cfg = config(duration=4.0)
    d = data(cfg)
    decay = montecarlo.tube_decay(cfg.mag, d)
    horizontal = 50.0e-6 * math.cos(math.radians(60.0))
    assert math.isclose(decay['horizontal_field_uT'], horizontal * 1e6)
    # At the mouth: 0.5 F over F cos 60 deg = 1.
    assert math.isclose(decay['ratio_at_phase_start']['transient'], 1.0, rel_tol=1e-12)
    # exp(-d / 2 m) / 1 < 0.01 from the distance 2 ln(100) m on.
    distance = np.linalg.norm(d.p_ned[0] - d.p_ned[0, 0], axis=-1)
    first = np.flatnonzero(distance > 2.0 * math.log(100.0))[0]
    assert decay['decayed_s'] == d.t[first] and 0.5 < d.t[first] < 2.0
    off = montecarlo.tube_decay(montecarlo.undisturbed(cfg.mag), d)
    assert off['decayed_s'] == 0.0 and off['ratio_at_phase_start']['transient'] == 0.0


def test_without_use_mag_the_monte_carlo_is_the_one_without_a_magnetometer():
    cfg = config(duration=2.0)
    params = estimators.EstimatorParams()
    a = montecarlo.run_montecarlo(cfg, params, runs=3, seed=2, rate_hz=RATE,
                                  methods=('gyro', 'improved'), parallel=False)
    b = montecarlo.run_montecarlo(montecarlo.without_mag(cfg), params, runs=3, seed=2,
                                  rate_hz=RATE, methods=('gyro', 'improved'), parallel=False)
    assert a.data.mag is None and a.heading is None and not a.use_mag
    for m in a.methods:
        np.testing.assert_array_equal(a.errors_deg[m], b.errors_deg[m])
    assert repr(a.tables) == repr(b.tables)  # (nan != nan: compared as text)
    with pytest.raises(ValueError, match='use_mag needs the magnetometer'):
        montecarlo.run_montecarlo(montecarlo.without_mag(cfg), params, runs=1, seed=2,
                                  rate_hz=RATE, methods=('gyro',), use_mag=True)


def test_the_sweep_varies_the_magnetometer_terms():
    params = estimators.EstimatorParams()
    for name in ('sim.mag.tube_fraction', 'sim.mag.tube_decay_length',
                 'sim.mag.thruster_field', 'sim.mag.noise'):
        assert sweep.axis_kind(name) == 'sim'
    cell = {'sim.mag.tube_fraction': 0.2, 'sim.mag.tube_decay_length': 4.0,
            'sim.mag.thruster_field': 5.0e-6, 'sim.mag.noise': 1.0e-6,
            'sim.mag.tube_disturbance': False}
    cfg, _ = sweep.apply_cell(cell, FLAT, params)
    assert (cfg.mag.tube_fraction, cfg.mag.tube_decay_length, cfg.mag.thruster_field,
            cfg.mag.noise, cfg.mag.tube_disturbance) == (0.2, 4.0, 5.0e-6, 1.0e-6, False)
    with pytest.raises(ConfigError, match=r"cell sim.mag.tube_fraction=-1: .*'mag.tube_fraction'"):
        sweep.apply_cell({'sim.mag.tube_fraction': -1.0}, FLAT, params)
    assert sweep.axis_values('sim.mag.tube_disturbance', 'true,false') == (True, False)


def test_montecarlo_mag_without_a_magnetometer_is_refused_in_one_line(tmp_path):
    text = CONFIG.read_text().replace('      enabled: true ', '      enabled: false')
    assert text != CONFIG.read_text()
    (tmp_path / 'sim.yaml').write_text(text)
    result = subprocess.run([sys.executable, '-m', 'auv_attitude.cli', 'montecarlo', '--mag',
                             '--runs', '2', '--config-sim', str(tmp_path / 'sim.yaml')],
                            cwd=CONFIG.parents[1], capture_output=True, text=True, timeout=180)
    assert result.returncode == 2, result.stderr
    assert result.stderr.strip().splitlines() == [
        f'auv-attitude: error: --mag: {tmp_path / "sim.yaml"} has no magnetometer '
        '(mag.enabled: false)'] or 'has no magnetometer (mag.enabled: false)' in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and result.stdout == ''


@pytest.fixture(scope='module')
def mag_mc():
    """Return a small Monte Carlo with the magnetometer (8 s: every phase has samples)."""
    return montecarlo.run_montecarlo(config(duration=8.0), estimators.EstimatorParams(),
                                     runs=3, seed=4, rate_hz=RATE,
                                     methods=('gyro', 'improved'), use_mag=True)


def test_the_monte_carlo_scores_the_heading_per_phase_with_use_mag(mag_mc):
    res = mag_mc
    assert res.use_mag and all(p.use_mag for p in res.params.values())
    assert res.params['improved'].sensor_mag_noise == 0.3e-6
    assert res.params['improved'].sensor_mag_rate == 50.0
    assert res.params['improved'].sensor_mag_delay == 0.0  # 50 Hz samples on 100 Hz stamps
    for tables in (res.heading, res.heading_undisturbed):
        assert list(tables) == [montecarlo.COMPASS, 'gyro', 'improved']
        for tab in tables.values():
            values = [tab['rms'], tab['run_rms_p95'], *tab['phases'].values()]
            assert all(math.isfinite(v) and v >= 0.0 for v in values)
            assert set(tab['phases']) == {'transient', 'blending', 'steady'}
    # The heading table is the yaw column of the errors.
    yaw = res.errors_deg['improved'][..., 2]
    assert math.isclose(res.heading['improved']['rms'], float(np.sqrt(np.nanmean(yaw ** 2))))
    # The field's own heading: its noise over the horizontal field undisturbed (0.3 / 25 rad),
    # far more in the tube.
    calm = res.heading_undisturbed[montecarlo.COMPASS]
    assert calm['rms'] == pytest.approx(math.degrees(0.3 / 25.0), rel=0.15)
    assert res.heading[montecarlo.COMPASS]['phases']['transient'] > 3.0 * calm['rms']
    mag = res.mag
    assert 0.5 < mag['decayed_s'] < 2.0
    for m in (montecarlo.COMPASS, 'gyro', 'improved'):
        v = mag['after_decay'][m]
        assert math.isfinite(v['disturbed']) and math.isfinite(v['undisturbed'])
        assert v['difference'] == v['disturbed'] - v['undisturbed']
    assert set(mag['disturbed_fraction']['improved']) == {'transient', 'blending', 'steady'}
    # The roll and pitch of the magnetometer run: the heading stage never touches the tilt.
    plain = montecarlo.run_montecarlo(config(duration=8.0), estimators.EstimatorParams(),
                                      runs=3, seed=4, rate_hz=RATE, methods=('improved',))
    np.testing.assert_allclose(res.errors_deg['improved'][..., :2],
                               plain.errors_deg['improved'][..., :2], atol=1e-9)


def test_the_heading_report_and_the_sweep_cell(mag_mc):
    from auv_attitude.report import montecarlo_report
    text = montecarlo_report.format_heading(mag_mc)
    for word in ('compass', 'gyro', 'improved', 'undisturbed', 'difference', 'decayed'):
        assert word in text
    summary = montecarlo_report.to_json_dict(mag_mc)['heading']
    arrays = montecarlo_report.export_arrays(mag_mc)
    np.testing.assert_array_equal(arrays['mag'], frames.frd_to_flu(mag_mc.data.mag))
    assert np.isnan(arrays['mag'][:, 1]).all() and np.isfinite(arrays['mag'][:, 0]).all()
    assert summary['disturbed']['improved'] == mag_mc.heading['improved']
    assert montecarlo_report.format_heading(
        montecarlo.run_montecarlo(config(duration=0.5), estimators.EstimatorParams(), runs=1,
                                  seed=4, rate_hz=RATE, methods=('gyro',))) == ''
    records = []
    for field in (0.0, 4.0e-6):
        cell = {'sim.mag.thruster_field': field}
        cfg, params = sweep.apply_cell(cell, {**FLAT, 'scenario.duration': 8.0},
                                       estimators.EstimatorParams())
        task = sweep.CellTask(cell=cell, config=cfg, params=params, runs=2, seed=4,
                              rate_hz=RATE, disperse=False, methods=('improved',),
                              use_mag=True)
        records.append(sweep.run_cell(task))
    rows = sweep.tidy_rows(records)
    assert [r['sim.mag.thruster_field'] for r in rows] == [0.0, 4.0e-6]
    for row in rows:
        for key in ('heading_rms', 'heading_rms_steady', 'heading_undisturbed_rms_steady',
                    'heading_after_decay', 'heading_after_decay_undisturbed', 'heading_run_p95'):
            assert math.isfinite(row[key]), key
        assert math.isclose(row['heading_after_decay_excess'], row['heading_after_decay']
                            - row['heading_after_decay_undisturbed'])
    # Undisturbed is the same in both cells: only the thruster's field differs.
    assert rows[0]['heading_undisturbed_rms'] == rows[1]['heading_undisturbed_rms']
    assert rows[1]['heading_rms_steady'] > rows[0]['heading_rms_steady']
    lines = sweep.crossings(rows, ['sim.mag.thruster_field'], threshold=1.0)
    assert {c['metric'] for c in lines} == set(sweep.CROSSING_METRICS + sweep.HEADING_METRICS)
    assert sweep.cell_key(task, version='x', digest='y') != sweep.cell_key(
        dataclasses.replace(task, use_mag=False), version='x', digest='y')
