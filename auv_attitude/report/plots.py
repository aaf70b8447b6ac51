# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
PNG figures in the layout of the paper's figures.

Angles and sensor axes are drawn in the paper's convention (body FRD, Euler ZYX roll phi,
pitch theta nose-up, yaw psi), so the pictures compare directly with the paper.
"""

from __future__ import annotations

from pathlib import Path

from auv_attitude.core.files import write_atomic
import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

TRUE_STYLE = {'color': 'tab:blue', 'linestyle': '--', 'linewidth': 2.5, 'label': 'true'}


def save_figure(fig, path: Path) -> Path:
    """Write a figure as PNG atomically (a temporary file, then a rename) and close it."""
    try:
        return write_atomic(path, lambda fh: fig.savefig(fh, format='png', dpi=110),
                            parents=True)
    finally:
        plt.close(fig)


def _three_axes(t, true, runs, labels, units, title, path, max_runs=10) -> Path:
    """Plot three components: measured runs as thin lines, the truth thick and dashed."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    for i, ax in enumerate(axes):
        if runs is not None:
            for r in range(min(max_runs, runs.shape[0])):
                ax.plot(t, runs[r, :, i], linewidth=0.7, alpha=0.8)
        ax.plot(t, true[:, i], **TRUE_STYLE)
        ax.set_ylabel(f'{labels[i]} [{units}]')
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(loc='upper right')
    axes[-1].set_xlabel('time since IMU power-on [s]')
    fig.tight_layout()
    return save_figure(fig, path)


def figure_euler(t, euler_rad, path) -> Path:
    """
    Write the paper's Figure 2: simulated (true) Euler angles.

    :param t: (S,) s.
    :param euler_rad: (S, 3) roll, pitch, yaw, rad (paper convention).
    :param path: output PNG.
    :return: the path written.
    """
    return _three_axes(t, np.degrees(np.unwrap(euler_rad, axis=0)), None,
                       ['roll phi', 'pitch theta', 'yaw psi'], 'deg',
                       'Fig. 2: simulated Euler angles of the vehicle', path)


def figure_accel(t, f_true, f_meas, path, max_runs=10) -> Path:
    """
    Write the paper's Figure 3: error-modelled accelerometer over the true specific force.

    :param t: (S,) s.
    :param f_true: (S, 3) m/s^2, FRD body.
    :param f_meas: (R, S, 3) m/s^2, FRD body.
    :param path: output PNG.
    :param max_runs: number of runs drawn.
    :return: the path written.
    """
    return _three_axes(t, f_true, f_meas, ['f_x', 'f_y', 'f_z'], 'm/s^2',
                       'Fig. 3: error-modelled accelerometer (FRD)', path, max_runs)


def figure_gyro(t, omega_true, omega_meas, path, max_runs=10) -> Path:
    """
    Write the paper's Figure 4: error-modelled gyro over the true body rates.

    :param t: (S,) s.
    :param omega_true: (S, 3) rad/s, FRD body.
    :param omega_meas: (R, S, 3) rad/s, FRD body.
    :param path: output PNG.
    :param max_runs: number of runs drawn.
    :return: the path written.
    """
    return _three_axes(t, np.degrees(omega_true), np.degrees(omega_meas), ['p', 'q', 'r'],
                       'deg/s', 'Fig. 4: error-modelled gyro (FRD)', path, max_runs)


# --- Monte Carlo figures (paper Figs. 5-10) ---------------------------------------------------

# s, transient | blending | steady (auv_attitude.core.analysis.metrics.PHASES)
PHASE_EDGES = (4.0, 6.0)
EULER_LABELS = ('roll phi [deg]', 'pitch theta [deg]')


def _same_truth(euler_true) -> bool:
    e = np.asarray(euler_true)
    return e.ndim == 2 or bool(np.all(e == e[:1]))


def _mark_phases(ax) -> None:
    for edge in PHASE_EDGES:
        ax.axvline(edge, color='0.5', linestyle=':', linewidth=1.0)


def _estimates_deg(euler_true, err_deg):
    """Return estimates as truth + wrapped error, deg, so +-180 deg wraps never draw jumps."""
    true = np.degrees(np.unwrap(np.asarray(euler_true)[..., :2], axis=-2))
    return true, true + np.asarray(err_deg)[..., :2]


def figure_attitude_runs(t, euler_true, err_deg, path, title, max_runs=10) -> Path:
    """
    Write roll and pitch of several runs of one estimator over the truth (paper Figs. 5-7, 9).

    :param t: (S,) s.
    :param euler_true: (R, S, 3) or (S, 3) true roll, pitch, yaw rad (paper convention).
    :param err_deg: (R, S, 3) wrapped estimate-minus-truth errors deg (NaN: no estimate).
    :param path: output PNG.
    :param title: figure title.
    :param max_runs: number of runs drawn.
    :return: the path written.
    """
    truth = np.asarray(euler_true)
    if truth.ndim == 2:
        truth = np.broadcast_to(truth, np.shape(err_deg))
    n = min(int(max_runs), truth.shape[0])
    true, est = _estimates_deg(truth[:n], np.asarray(err_deg)[:n])
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    common = _same_truth(truth[:n])
    for i, ax in enumerate(axes):
        for r in range(n):
            line, = ax.plot(t, est[r, :, i], linewidth=0.7, alpha=0.8)
            if not common:
                ax.plot(t, true[r, :, i], color=line.get_color(), linestyle='--', linewidth=0.8)
        if common:
            ax.plot(t, true[0, :, i], **TRUE_STYLE)
        _mark_phases(ax)
        ax.set_ylabel(EULER_LABELS[i])
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f'{title} ({n} runs; truth dashed)')
    if common:
        axes[0].legend(loc='upper right')
    axes[-1].set_xlabel('time since IMU power-on [s]')
    fig.tight_layout()
    return save_figure(fig, path)


def figure_weights(t, w_gyro, w_accel, path, max_runs=1) -> Path:
    """
    Write the fusion weights over time (paper Fig. 8): W_gyro and W_accel of eq. (8).

    :param t: (S,) s.
    :param w_gyro: (R, S) gyro weight, 0..1.
    :param w_accel: (R, S) accelerometer weight, 0..1 (= 1 - w_gyro).
    :param path: output PNG.
    :param max_runs: number of single runs drawn thin behind the mean over all runs.
    :return: the path written.
    """
    w_gyro = np.asarray(w_gyro, dtype=float)
    w_accel = np.asarray(w_accel, dtype=float)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for ax, w, name, color in ((axes[0], w_gyro, 'W_gyro', 'tab:red'),
                               (axes[1], w_accel, 'W_accel', 'tab:green')):
        for r in range(min(int(max_runs), w.shape[0])):
            ax.plot(t, w[r], color=color, linewidth=0.5, alpha=0.4,
                    label='one run' if r == 0 else None)
        ax.plot(t, np.mean(w, axis=0), color=color, linewidth=2.0,
                label=f'mean of {w.shape[0]} runs')
        _mark_phases(ax)
        ax.set_ylabel(name)
        ax.set_ylim(-0.05, 1.05)
        ax.grid(True, alpha=0.3)
        ax.legend(loc='center right')
    axes[0].set_title('Fig. 8: weight functions of the proposed (weighted) estimator')
    axes[-1].set_xlabel('time since IMU power-on [s]  (dotted: 4 s and 6 s phase edges)')
    fig.tight_layout()
    return save_figure(fig, path)


def figure_mean(t, euler_true, err_by_label, path) -> Path:
    """
    Write the mean over all runs of several estimators over the truth (paper Fig. 10).

    :param t: (S,) s.
    :param euler_true: (R, S, 3) or (S, 3) true roll, pitch, yaw rad.
    :param err_by_label: {label: (R, S, 3) wrapped errors deg}, drawn in this order.
    :param path: output PNG.
    :return: the path written.
    """
    truth = np.asarray(euler_true)
    if truth.ndim == 2:
        truth = truth[None]
    true = np.mean(np.degrees(np.unwrap(truth[..., :2], axis=-2)), axis=0)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    runs = 0
    for label, err in err_by_label.items():
        err = np.asarray(err)
        runs = err.shape[0]
        mean_est = true + np.nanmean(err[..., :2], axis=0)
        for i, ax in enumerate(axes):
            ax.plot(t, mean_est[:, i], linewidth=1.3, label=label)
    for i, ax in enumerate(axes):
        ax.plot(t, true[:, i], **TRUE_STYLE)
        _mark_phases(ax)
        ax.set_ylabel(EULER_LABELS[i])
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f'Fig. 10: mean of {runs} Monte Carlo runs (truth dashed)')
    axes[0].legend(loc='upper right')
    axes[-1].set_xlabel('time since IMU power-on [s]')
    fig.tight_layout()
    return save_figure(fig, path)


def figure_rms_over_time(t, err_by_label, path) -> Path:
    """
    Write the RMS over all runs of each estimator's error at every sample (companion of Fig. 10).

    The mean of Fig. 10 hides zero-mean errors (a random gyro bias drifts either way); the
    RMS across runs shows them growing with time.

    :param t: (S,) s.
    :param err_by_label: {label: (R, S, 3) wrapped errors deg}, drawn in this order.
    :param path: output PNG.
    :return: the path written.
    """
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    runs = 0
    for label, err in err_by_label.items():
        err = np.asarray(err)
        runs = err.shape[0]
        with np.errstate(all='ignore'):
            rms = np.sqrt(np.nanmean(np.square(err[..., :2]), axis=0))
        for i, ax in enumerate(axes):
            ax.plot(t, rms[:, i], linewidth=1.3, label=label)
    for i, ax in enumerate(axes):
        _mark_phases(ax)
        ax.set_yscale('log')
        ax.set_ylabel(f'RMS error {EULER_LABELS[i]}')
        ax.grid(True, which='both', alpha=0.3)
    axes[0].set_title(f'RMS across {runs} runs of the attitude error at each sample')
    axes[0].legend(loc='best', fontsize='small')
    axes[-1].set_xlabel('time since IMU power-on [s]')
    fig.tight_layout()
    return save_figure(fig, path)


def montecarlo_figures(result, out) -> list[Path]:
    """
    Write the paper's Figures 5-10 (and the RMS-over-time companion of Fig. 10).

    :param result: an :class:`auv_attitude.core.analysis.montecarlo.MonteCarloResult`.
    :param out: output folder.
    :return: the paths written (only the figures whose methods were run).
    """
    out = Path(out)
    truth = result.data.euler
    err = result.errors_deg
    t = result.t
    written = []
    for fig, method, title, n in (
            (5, 'accel', 'Fig. 5: attitude from the accelerometer', 10),
            (6, 'gyro', 'Fig. 6: attitude from the gyro', 10),
            (7, 'complementary', 'Fig. 7: complementary filter', 10),
            (9, 'weighted', 'Fig. 9: proposed weighting function', 30)):
        if method in err:
            written.append(figure_attitude_runs(t, truth, err[method],
                                                out / f'fig{fig}_{method}.png', title, n))
    if 'weighted' in result.outputs:
        o = result.outputs['weighted']
        written.append(figure_weights(t, o.w_gyro, o.w_accel, out / 'fig8_weights.png'))
    labels = {'gyro': 'gyro', 'accel': 'accelerometer', 'weighted': 'proposed (weighted)',
              'weighted_eq8': 'proposed, eq. 8 literal'}
    means = {label: err[m] for m, label in labels.items() if m in err}
    if means:
        written.append(figure_mean(t, truth, means, out / 'fig10_mean.png'))
    if err:
        written.append(figure_rms_over_time(t, err, out / 'fig10b_rms_over_time.png'))
    return sorted(written)


# --- Evaluation figures (attitude_evaluator, replay) ------------------------------------------


def figure_estimate_vs_truth(t, euler_true_deg, err_deg, path, title) -> Path:
    """
    Write roll and pitch of one estimate stream over the truth.

    The estimate is drawn as truth + wrapped error, so a +-180 deg wrap never draws a jump.

    :param t: (M,) s since the time origin.
    :param euler_true_deg: (M, 3) true roll phi, pitch theta, yaw psi, deg (paper convention).
    :param err_deg: (M, 3) wrapped estimate-minus-truth errors, deg.
    :param path: output PNG.
    :param title: figure title.
    :return: the path written.
    """
    true, est = _estimates_deg(np.radians(np.asarray(euler_true_deg, dtype=float)),
                               np.asarray(err_deg, dtype=float))
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6.5))
    for i, ax in enumerate(axes):
        ax.plot(t, est[:, i], linewidth=1.0, color='tab:red', label='estimate')
        ax.plot(t, true[:, i], **TRUE_STYLE)
        _mark_phases(ax)
        ax.set_ylabel(EULER_LABELS[i])
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f'{title}: estimate vs truth')
    axes[0].legend(loc='upper right')
    axes[-1].set_xlabel('time since the time origin [s]  (dotted: phase edges)')
    fig.tight_layout()
    return save_figure(fig, path)


def figure_error_over_time(t, err_deg, tilt_deg, path, title) -> Path:
    """
    Write the roll, pitch and tilt errors of one estimate stream over time, phases marked.

    :param t: (M,) s since the time origin.
    :param err_deg: (M, 3) wrapped estimate-minus-truth roll, pitch, yaw errors, deg.
    :param tilt_deg: (M,) tilt errors, deg.
    :param path: output PNG.
    :param title: figure title.
    :return: the path written.
    """
    err = np.asarray(err_deg, dtype=float)
    series = (err[:, 0], err[:, 1], np.asarray(tilt_deg, dtype=float))
    labels = ('roll phi error [deg]', 'pitch theta error [deg]', 'tilt error [deg]')
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    for ax, y, label in zip(axes, series, labels):
        ax.plot(t, y, linewidth=1.0, color='tab:red')
        ax.axhline(0.0, color='0.3', linewidth=0.6)
        _mark_phases(ax)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f'{title}: error over time (dotted: phase edges)')
    axes[-1].set_xlabel('time since the time origin [s]')
    fig.tight_layout()
    return save_figure(fig, path)
