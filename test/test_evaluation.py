# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""Tests of the stamp matching, the scoring of one estimate stream and the report files."""

import json

from auv_attitude.core import frames
from auv_attitude.core.analysis import evaluation, metrics
from auv_attitude.report import evaluation_report as report
import numpy as np
import pytest

NS = 1_000_000_000
DT = 10_000_000  # 100 Hz


def q_enu(euler_ned_deg):
    """Return the ROS quaternion (ENU/FLU) of the paper's roll, pitch, yaw in deg (NED/FRD)."""
    return frames.q_ned_frd_to_enu_flu(frames.euler_to_quat(np.radians(euler_ned_deg)))


def trajectory(n, *, roll_offset=0.0, pitch=0.0):
    """Return stamps (ns), truth and estimate quaternions (ENU/FLU) of an n-sample run."""
    t_ns = np.arange(n, dtype=np.int64) * DT
    t = t_ns / NS
    euler = np.stack([20.0 * np.sin(t), np.full(n, pitch), 30.0 + 10.0 * t], axis=-1)
    est = euler.copy()
    est[:, 0] += roll_offset
    return t_ns, q_enu(euler), q_enu(est)


def ok(n):
    """Return n valid flags."""
    return np.ones(n, dtype=bool)


def test_exact_matching_takes_the_truth_at_the_same_stamp():
    """Check that equal stamps match and every other stamp is refused without a tolerance."""
    t_ns, q_true, _ = trajectory(5)
    est_t = np.array([2 * DT, 2 * DT + 1, 4 * DT, 6 * DT, -DT])
    q, matched = evaluation.match_truth(est_t, t_ns, q_true, tolerance_ns=0)
    assert matched.tolist() == [True, False, True, False, False]
    np.testing.assert_array_equal(q[0], q_true[2])
    np.testing.assert_array_equal(q[2], q_true[4])
    assert np.all(np.isnan(q[~matched]))


def test_interpolation_within_the_tolerance_is_a_slerp():
    """Check the truth halfway and a quarter of the way along a known rotation."""
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    q0 = frames.quat_from_rotvec(np.radians(10.0) * axis)
    q1 = frames.quat_from_rotvec(np.radians(50.0) * axis)
    truth_t = np.array([0, 20 * DT // 10])  # 0 and 20 ms
    est_t = np.array([10 * DT // 10, 5 * DT // 10])  # 10 ms, 5 ms
    q, matched = evaluation.match_truth(est_t, truth_t, np.stack([q0, q1]),
                                        tolerance_ns=20_000_000)
    assert matched.all()
    np.testing.assert_allclose(q[0], frames.quat_from_rotvec(np.radians(30.0) * axis),
                               atol=1e-12)
    np.testing.assert_allclose(q[1], frames.quat_from_rotvec(np.radians(20.0) * axis),
                               atol=1e-12)
    # Both truth samples must be within the tolerance; 0 is exact-only.
    _, matched = evaluation.match_truth(est_t, truth_t, np.stack([q0, q1]),
                                        tolerance_ns=12_000_000)
    assert matched.tolist() == [True, False]
    _, matched = evaluation.match_truth(est_t, truth_t, np.stack([q0, q1]), tolerance_ns=0)
    assert not matched.any()


def test_slerp_takes_the_short_arc_of_sign_flipped_quaternions():
    """Check that q and -q (the same attitude) interpolate to that attitude, not through 180."""
    q = frames.quat_from_rotvec(np.radians([0.0, 0.0, 40.0]))
    out = frames.quat_slerp(q[None], -q[None], np.array([0.5]))
    assert abs(np.dot(out[0], q)) == pytest.approx(1.0, abs=1e-12)


def test_matching_refuses_unsorted_truth():
    """Check that unsorted or repeated truth stamps are an error, not a silent mismatch."""
    q = np.tile([0.0, 0.0, 0.0, 1.0], (3, 1))
    with pytest.raises(ValueError, match='strictly increasing'):
        evaluation.match_truth([0], [0, 2, 1], q, tolerance_ns=0)
    with pytest.raises(ValueError, match='strictly increasing'):
        evaluation.match_truth([0], [0, 1, 1], q, tolerance_ns=0)


def test_constant_roll_error_gives_its_rms_overall_and_per_phase():
    """Check that a 2 deg roll offset scores RMS 2 in roll and tilt, 0 in pitch, every phase."""
    t_ns, q_true, q_est = trajectory(800, roll_offset=2.0)
    e = evaluation.evaluate('weighted', t_ns, q_est, ok(800), t_ns, q_true, tolerance_ns=0)
    assert e.counts['matched'] == 800
    assert e.table['roll']['rms'] == pytest.approx(2.0, abs=1e-9)
    assert e.table['pitch']['rms'] == pytest.approx(0.0, abs=1e-9)
    assert e.table['tilt']['rms'] == pytest.approx(2.0, abs=1e-6)
    for name in metrics.PHASES:
        assert e.table['roll']['phases'][name] == pytest.approx(2.0, abs=1e-9)
        assert e.table['tilt']['phases'][name] == pytest.approx(2.0, abs=1e-6)
    np.testing.assert_allclose(e.err_deg[:, 0], 2.0, atol=1e-9)
    np.testing.assert_allclose(e.euler_est_deg[:, 0] - e.euler_true_deg[:, 0], 2.0, atol=1e-9)
    np.testing.assert_allclose(e.t, t_ns / NS)
    assert e.problems == []


def test_phases_are_seconds_since_the_first_truth_stamp():
    """Check the time origin: the first truth stamp by default, or the one given."""
    t_ns, q_true, q_est = trajectory(700, roll_offset=1.0)
    start = 100 * NS
    e = evaluation.evaluate('w', t_ns + start, q_est, ok(700), t_ns + start, q_true,
                            tolerance_ns=0)
    assert e.origin_ns == start
    assert e.t[0] == 0.0 and e.t[-1] == pytest.approx(6.99)
    assert e.table['roll']['phases']['steady'] == pytest.approx(1.0, abs=1e-9)
    e0 = evaluation.evaluate('w', t_ns + start, q_est, ok(700), t_ns + start, q_true,
                             tolerance_ns=0, origin_ns=0)
    assert np.isnan(e0.table['roll']['phases']['transient'])


def test_phase_errors_are_told_apart():
    """Check per-phase RMS with a 1 deg pitch error in the transient and 3 deg later."""
    t_ns, q_true, _ = trajectory(800)
    t = t_ns / NS
    euler_true = np.stack([20.0 * np.sin(t), np.zeros(800), 30.0 + 10.0 * t], axis=-1)
    est = euler_true.copy()
    est[:, 1] += np.where(t < 4.0, 1.0, 3.0)
    e = evaluation.evaluate('w', t_ns, q_enu(est), ok(800), t_ns, q_true, tolerance_ns=0)
    phases = e.table['pitch']['phases']
    assert phases['transient'] == pytest.approx(1.0, abs=1e-9)
    assert phases['blending'] == pytest.approx(3.0, abs=1e-9)
    assert phases['steady'] == pytest.approx(3.0, abs=1e-9)
    assert e.table['pitch']['rms'] == pytest.approx(np.sqrt((400 + 9 * 400) / 800), abs=1e-9)


def test_errors_wrap_at_180_deg():
    """Check that roll 179 against -179 is a 2 deg error, not 358."""
    t_ns = np.arange(10, dtype=np.int64) * DT
    q_true = np.tile(q_enu([-179.0, 0.0, 10.0]), (10, 1))
    q_est = np.tile(q_enu([179.0, 0.0, 10.0]), (10, 1))
    e = evaluation.evaluate('w', t_ns, q_est, ok(10), t_ns, q_true, tolerance_ns=0)
    np.testing.assert_allclose(e.err_deg[:, 0], -2.0, atol=1e-9)
    assert e.table['roll']['rms'] == pytest.approx(2.0, abs=1e-9)
    assert e.table['tilt']['rms'] == pytest.approx(2.0, abs=1e-6)


def test_unmatched_no_estimate_invalid_and_duplicates_are_counted():
    """Check that each estimate message lands in exactly one count and bad ones are not used."""
    n = 100
    t_ns, q_true, q_est = trajectory(n, roll_offset=2.0)
    valid = ok(n)
    valid[:10] = False  # initialising: no estimate
    q_est = q_est.copy()
    q_est[20] = np.nan
    q_est[21] = 0.0
    est_t = np.concatenate([t_ns, t_ns[50:52]])  # two repeated stamps
    q_rep = np.concatenate([q_est, q_est[50:52]])
    v_rep = np.concatenate([valid, valid[50:52]])
    keep = np.ones(n, dtype=bool)
    keep[[30, 31, 32]] = False  # truth lost
    truth_t = np.concatenate([t_ns[keep], t_ns[:1]])  # and one repeated
    truth_q = np.concatenate([q_true[keep], q_true[:1]])
    e = evaluation.evaluate('w', est_t, q_rep, v_rep, truth_t, truth_q, tolerance_ns=0,
                            expected=n)
    c = e.counts
    assert c['received'] == 102
    assert c['no_estimate'] == 10
    assert c['invalid'] == 2
    assert c['estimate_duplicates'] == 2 and c['truth_duplicates'] == 1
    assert c['duplicates'] == 3
    assert c['unmatched'] == 3
    assert c['matched'] == 100 - 10 - 2 - 3
    assert (c['matched'] + c['unmatched'] + c['no_estimate'] + c['invalid']
            + c['estimate_duplicates']) == c['received']
    assert c['truth_received'] == 98 and c['truth_expected'] == n
    assert c['lost_truth'] == 3 and c['lost_estimates'] == 0
    assert np.all(np.isfinite(e.err_deg)) and e.table['roll']['rms'] == pytest.approx(2.0)
    assert '3 unmatched' in e.problems and '3 lost_truth' in e.problems


def test_lost_and_late_estimates_with_the_expected_count():
    """Check lost counts: late messages arrived (not lost); unknown expected gives None."""
    n = 50
    t_ns, q_true, q_est = trajectory(n)
    e = evaluation.evaluate('w', t_ns[:40], q_est[:40], ok(40), t_ns, q_true, tolerance_ns=0,
                            expected=n, late=4)
    assert e.counts['lost_estimates'] == 6 and e.counts['late'] == 4
    assert e.counts['lost_truth'] == 0
    assert '6 lost_estimates' in e.problems and '4 late' in e.problems
    pose = evaluation.evaluate('w', t_ns[:40], q_est[:40], ok(40), t_ns[:45], q_true[:45],
                               tolerance_ns=0, expected=n, truth_late=2,
                               expected_estimates=False)
    assert pose.counts['lost_estimates'] is None and pose.counts['lost_truth'] == 3
    unknown = evaluation.evaluate('w', t_ns, q_est, ok(n), t_ns, q_true, tolerance_ns=0)
    assert unknown.counts['truth_expected'] is None
    assert unknown.counts['lost_truth'] is None and unknown.counts['lost_estimates'] is None


def test_nothing_matched_gives_nan_not_an_error():
    """Check that a stream without any matched sample scores NaN and says so."""
    t_ns, q_true, q_est = trajectory(20)
    e = evaluation.evaluate('w', t_ns, q_est, ok(20), t_ns + 1, q_true, tolerance_ns=0)
    assert e.counts['matched'] == 0 and e.counts['unmatched'] == 20
    assert np.isnan(e.table['roll']['rms']) and np.isnan(e.table['tilt']['rms'])
    assert 'no matched sample' in e.problems
    empty = evaluation.evaluate('w', [], np.zeros((0, 4)), [], [], np.zeros((0, 4)),
                                tolerance_ns=0)
    assert empty.counts['received'] == 0 and empty.t.shape == (0,)


def test_running_rms_is_the_rms_so_far_and_skips_non_finite():
    """Check the incremental RMS against the batch RMS and its NaN handling."""
    rng = np.random.default_rng(3)
    err = rng.normal(size=(200, 3))
    run = evaluation.RunningRms()
    assert run.count == 0 and all(np.isnan(run.value))
    for chunk in np.array_split(err, 7):
        run.add(chunk[:, 0], chunk[:, 1], chunk[:, 2])
    run.add(np.nan, 1.0, 1.0)
    run.add(1.0, 1.0, np.inf)
    assert run.count == 200
    np.testing.assert_allclose(run.value, metrics.rms(err, axis=0), rtol=1e-12)
    run.add(5.0, 5.0, 5.0)
    assert run.count == 201
    assert run.heading_count == 0 and np.isnan(run.heading)


def test_running_heading_rms_counts_its_own_finite_samples():
    """Check the running heading RMS: its own count, a NaN heading skipped alone."""
    run = evaluation.RunningRms()
    run.add([1.0, 1.0, 1.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [3.0, np.nan, 4.0])
    assert run.count == 3 and run.heading_count == 2
    assert run.heading == pytest.approx(np.sqrt((9.0 + 16.0) / 2))


def _with_losses():
    t_ns, q_true, q_est = trajectory(700, roll_offset=2.0)
    keep = np.ones(700, dtype=bool)
    keep[100] = False
    return evaluation.evaluate('weighted', t_ns, q_est, ok(700), t_ns[keep], q_true[keep],
                               tolerance_ns=0, expected=700)


def test_report_files_json_round_trip_and_markdown(tmp_path):
    """Check the files, the JSON content after reading back and the Markdown table."""
    t_ns, q_true, q_est = trajectory(700, roll_offset=2.0)
    good = evaluation.evaluate('gyro', t_ns, q_est, ok(700), t_ns, q_true, tolerance_ns=0,
                               expected=700)
    lossy = _with_losses()
    paths = report.write_report(tmp_path / 'rep', [good, lossy], meta={'run': 'unit test'})
    assert set(paths) == {'json', 'md', 'gyro_attitude', 'gyro_error', 'weighted_attitude',
                          'weighted_error'}
    for p in paths.values():
        assert p.is_file() and p.stat().st_size > 0
    assert not list((tmp_path / 'rep').glob('*.tmp*'))
    rep = report.load_report(tmp_path / 'rep')
    assert rep == report.load_report(paths['json'])
    assert rep['meta'] == {'run': 'unit test'}
    assert list(rep['tables']) == ['gyro', 'weighted']
    assert [e['name'] for e in rep['evaluations']] == ['gyro', 'weighted']
    assert rep['evaluations'][1]['counts'] == rep['counts']['weighted']
    assert rep['evaluations'][1]['table'] == rep['tables']['weighted']
    assert rep['tables']['gyro']['roll']['rms'] == pytest.approx(2.0, abs=1e-9)
    steady_tilt = rep['tables']['weighted']['tilt']['phases']['steady']
    assert steady_tilt == pytest.approx(2.0, abs=1e-6)
    assert rep['counts']['weighted'] == lossy.counts
    assert rep['counts']['weighted']['lost_truth'] == 1
    assert rep['phases']['steady'] == [6.0, None]
    assert len(rep['warnings']) == 1 and 'weighted' in rep['warnings'][0]
    json.dumps(rep, allow_nan=False)
    md = paths['md'].read_text()
    assert ('| estimate | roll RMS [deg] | pitch RMS [deg] | tilt RMS [deg] '
            '| heading RMS [deg] |') in md
    assert '| gyro | 2.0000 | 0.0000 | 2.0000 | 0.0000 | 700 | 1.8132 | 5.9502 |' in md
    assert '| weighted | roll | 2.0000 | 2.0000 | 2.0000 | 2.0000 |' in md
    assert '| weighted | heading | 0.0000 | 0.0000 | 0.0000 | 0.0000 |' in md
    warning = [line for line in md.splitlines() if 'WARNING' in line]
    assert len(warning) == 1 and 'weighted' in warning[0] and '1 lost_truth' in warning[0]
    assert '1 unmatched' in warning[0]


def test_a_complete_run_has_no_warning(tmp_path):
    """Check that a run without losses says so and prints no WARNING."""
    t_ns, q_true, q_est = trajectory(100, roll_offset=2.0)
    e = evaluation.evaluate('w', t_ns, q_est, ok(100), t_ns, q_true, tolerance_ns=0,
                            expected=100)
    paths = report.write_report(tmp_path, [e], meta={}, plots=False)
    assert set(paths) == {'json', 'md'}
    md = paths['md'].read_text()
    assert 'WARNING' not in md and 'none unmatched, lost or late' in md
    assert report.load_report(tmp_path)['warnings'] == []


def test_report_refuses_to_overwrite(tmp_path):
    """Check that an existing report.json is kept unless overwrite is set."""
    t_ns, q_true, q_est = trajectory(50, roll_offset=2.0)
    e = evaluation.evaluate('w', t_ns, q_est, ok(50), t_ns, q_true, tolerance_ns=0)
    (tmp_path / 'report.json').write_text('{"old": true}')
    with pytest.raises(FileExistsError, match='refusing to overwrite'):
        report.write_report(tmp_path, [e], meta={}, plots=False)
    assert report.load_report(tmp_path) == {'old': True}
    assert not (tmp_path / 'report.md').exists()
    report.write_report(tmp_path, [e], meta={}, plots=False, overwrite=True)
    assert report.load_report(tmp_path)['tables']['w']['roll']['rms'] == pytest.approx(2.0)
    with pytest.raises(ValueError, match='unique'):
        report.write_report(tmp_path / 'x', [e, e], meta={}, plots=False)


def test_format_table_shape(tmp_path):
    """Check the terminal table: one row per estimate, then per-phase rows, same from JSON."""
    t_ns, q_true, q_est = trajectory(700, roll_offset=2.0)
    a = evaluation.evaluate('weighted', t_ns, q_est, ok(700), t_ns, q_true, tolerance_ns=0)
    b = evaluation.evaluate('mine', t_ns, q_true, ok(700), t_ns, q_true, tolerance_ns=0)
    text = report.format_table([a, b])
    lines = text.splitlines()
    assert lines[1].split() == ['estimate', 'roll', 'pitch', 'tilt', 'matched', 'paper', 'roll',
                                'paper', 'pitch', 'heading']
    assert lines[2].split() == ['weighted', '2.0000', '0.0000', '2.0000', '700', '0.4411',
                                '0.7421', '0.0000']
    assert lines[3].split() == ['mine', '0.0000', '0.0000', '0.0000', '700', '-', '-', '0.0000']
    assert lines[4] == ''
    assert lines[6].split() == ['estimate', 'axis', *metrics.PHASES, 'all']
    rows = [line.split()[:2] for line in lines[7:]]
    assert rows == [[n, axis] for n in ('weighted', 'mine')
                    for axis in ('roll', 'pitch', 'tilt', 'heading', 'yaw', 'rotation')]
    assert a.table['rotation']['rms'] == pytest.approx(2.0, abs=1e-9)
    assert a.table['yaw']['rms'] == pytest.approx(0.0, abs=1e-9)
    report.write_report(tmp_path, [a, b], meta={}, plots=False)
    assert report.format_table(report.load_report(tmp_path)) == text


def test_a_heading_error_is_yaw_and_rotation_not_tilt():
    """Check that a pure heading offset shows in yaw and the whole rotation, never in tilt."""
    t_ns, q_true, _ = trajectory(300)
    yaw = frames.quat_from_rotvec(np.array([0.0, 0.0, np.radians(5.0)]))
    q_est = frames.quat_multiply(np.broadcast_to(yaw, q_true.shape), q_true)
    e = evaluation.evaluate('x', t_ns, q_est, ok(300), t_ns, q_true, tolerance_ns=0)
    assert e.table['tilt']['rms'] == pytest.approx(0.0, abs=1e-6)
    assert e.table['rotation']['rms'] == pytest.approx(5.0, abs=1e-6)
    assert abs(e.table['yaw']['rms']) == pytest.approx(5.0, abs=1e-6)
    assert e.table['heading']['rms'] == pytest.approx(5.0, abs=1e-6)
    assert e.rotation_deg.shape == e.heading_deg.shape == (300,)


def test_heading_is_the_rotation_about_the_world_vertical_at_any_pitch():
    """Check heading = a world-vertical error at a steep pitch; a body-axis error tilts."""
    t_ns, q_true, _ = trajectory(200, pitch=80.0)
    about_up = frames.quat_from_rotvec(np.array([0.0, 0.0, np.radians(3.0)]))
    q_est = frames.quat_multiply(np.broadcast_to(about_up, q_true.shape), q_true)
    e = evaluation.evaluate('x', t_ns, q_est, ok(200), t_ns, q_true, tolerance_ns=0)
    np.testing.assert_allclose(e.heading_deg, 3.0, atol=1e-6)
    assert e.table['tilt']['rms'] == pytest.approx(0.0, abs=1e-6)
    # a rotation about the body x axis, nearly vertical at 80 deg pitch: mostly heading, some
    # tilt, and the two together are the whole rotation
    about_body_x = frames.quat_from_rotvec(np.array([np.radians(3.0), 0.0, 0.0]))
    q_est = frames.quat_multiply(q_true, np.broadcast_to(about_body_x, q_true.shape))
    e = evaluation.evaluate('x', t_ns, q_est, ok(200), t_ns, q_true, tolerance_ns=0)
    assert 2.9 < e.table['heading']['rms'] < 3.0
    assert 0.0 < e.table['tilt']['rms'] < 1.0
    np.testing.assert_allclose(np.cos(np.radians(e.rotation_deg) / 2),
                               np.cos(np.radians(e.heading_deg) / 2)
                               * np.cos(np.radians(e.tilt_deg) / 2), atol=1e-9)


def test_a_report_written_before_the_heading_score_still_prints():
    """Check that a report.json without 'heading' prints '-' in its column, not an error."""
    t_ns, q_true, q_est = trajectory(100, roll_offset=1.0)
    e = evaluation.evaluate('old', t_ns, q_est, ok(100), t_ns, q_true, tolerance_ns=0)
    doc = report.report_dict([e], meta={})
    for ev in doc['evaluations']:
        del ev['table']['heading']
    lines = report.format_table(doc).splitlines()
    assert lines[2].split() == ['old', '1.0000', '0.0000', '1.0000', '100', '-', '-', '-']
    assert [line.split()[1] for line in lines[6:]] == ['roll', 'pitch', 'tilt', 'yaw',
                                                       'rotation']


def test_uncovered_truth_samples_are_grouped_into_gaps():
    """Check that truth stamps without any estimate become counted, located gaps."""
    truth = np.arange(0, 100) * 10_000_000
    est = np.concatenate([truth[:20], truth[35:80], truth[81:]])
    uncovered, spans = evaluation.uncovered_spans(truth, est, tolerance_ns=0)
    assert uncovered.sum() == 16
    assert spans == [(200_000_000, 340_000_000), (800_000_000, 800_000_000)]
    _, spans = evaluation.uncovered_spans(truth, est + 3_000_000, tolerance_ns=5_000_000)
    assert len(spans) == 2
    uncovered, spans = evaluation.uncovered_spans(truth, np.zeros(0, dtype=np.int64),
                                                  tolerance_ns=0)
    assert uncovered.all() and spans == [(0, 990_000_000)]


def test_a_report_of_a_run_stopped_early_says_so():
    """Check the WARNING of a run that never saw its end marker."""
    from auv_attitude.report import evaluation_report as report
    t = np.arange(10) * 10_000_000
    q = np.tile([0.0, 0.0, 0.0, 1.0], (10, 1))
    ev = evaluation.evaluate('w', t, q, np.ones(10, bool), t, q, tolerance_ns=0)
    assert report.warnings_of([ev]) == []
    (line,) = report.warnings_of([ev], {'end_marker': False, 'reason': 'shutdown'})
    assert 'did not reach its end marker (shutdown)' in line
    assert report.warnings_of([ev], {'end_marker': True}) == []
