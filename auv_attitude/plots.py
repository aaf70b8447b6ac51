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

"""
PNG figures in the layout of the paper's figures.

Angles and sensor axes are drawn in the paper's convention (body FRD, Euler ZYX roll phi,
pitch theta nose-up, yaw psi), so the pictures compare directly with the paper.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

TRUE_STYLE = {'color': 'tab:blue', 'linestyle': '--', 'linewidth': 2.5, 'label': 'true'}


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + '.tmp.png')
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path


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
    return _save(fig, path)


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
