# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The Allan deviation of a sensor at rest and the noise figures read from it (pure numpy).

:func:`allan_deviation` is the overlapping Allan deviation (IEEE Std 952 and 1293 define it)
of rate samples ``x`` at interval ``dt`` for cluster sizes ``m`` (octave-spaced by
:func:`cluster_sizes`), from the cumulative sum ``theta`` of the samples::

    avar(m dt) = sum_k (theta[k + 2m] - 2 theta[k + m] + theta[k])^2
                 / (2 (m dt)^2 (N + 1 - 2m))

:func:`fit_axis` reads the three figures a sensor profile takes (docs/SENSORS.md) off one
axis's curve, each from the part of the curve where its slope shows:

* the white noise density ``N`` (angle / velocity random walk): the line ``N / sqrt(tau)`` of
  slope -1/2 through the shortest cluster times where the curve has that slope, read at
  ``tau = 1 s``;
* the bias instability ``B``: the curve's flat minimum (the geometric mean of the points
  around the minimum within :data:`FLOOR_SPREAD` of it) divided by ``sqrt(2 ln 2 / pi)`` (0.664,
  the Allan deviation of flicker noise of coefficient ``B``), at its cluster time (the
  profile's bias time); resolvable only in a record of at least :data:`MIN_BIAS_RECORD_S` and
  where the minimum lies clearly above the white-noise line (the curve flattened; a curve still
  falling at its longest cluster time has no floor to read);
* the rate random walk ``K``: the line ``K sqrt(tau / 3)`` of slope +1/2 through the cluster
  times past the minimum where the curve has that slope, read at ``tau = 3 s``; only where the
  record is long enough to see it.

A figure that cannot be read is None with a note saying why.  Cluster times stop where fewer
than :data:`MIN_CLUSTERS` independent clusters fit the record (beyond, one point's relative
error passes 25 %).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: The Allan deviation of flicker rate noise of coefficient B is this times B.
BIAS_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)
#: Cluster time at which the -1/2 line gives the white noise density, s.
TAU_WHITE = 1.0
#: Cluster time at which the +1/2 line gives the rate random walk, s.
TAU_RRW = 3.0
#: Fewest independent clusters (record / tau) a cluster time needs.
MIN_CLUSTERS = 9
#: Shortest record whose Allan minimum is read as a bias instability, s.
MIN_BIAS_RECORD_S = 100.0
#: Largest |local slope - expected slope| of a point on a fitted line.
SLOPE_TOLERANCE = 0.15
#: The minimum is a floor only when it lies this factor above the white-noise line.
FLOOR_RATIO = 1.5
#: The floor is the geometric mean of the points around the minimum within this factor of it.
FLOOR_SPREAD = 1.25
#: Shortest cluster times of the -1/2 line averaged into N.
WHITE_POINTS = 3


def cluster_sizes(n: int) -> np.ndarray:
    """
    Return the octave-spaced cluster sizes 1, 2, 4, ... that a record of ``n`` samples holds.

    :param n: number of samples.
    :return: (M,) int64 sizes ``m`` with ``m <= n / MIN_CLUSTERS`` (empty when none fits).
    """
    top = n // MIN_CLUSTERS
    if top < 1:
        return np.zeros(0, dtype=np.int64)
    return 2 ** np.arange(int(math.log2(top)) + 1, dtype=np.int64)


def allan_deviation(x: np.ndarray, dt: float, m: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the overlapping Allan deviation of rate samples at the cluster sizes ``m``.

    :param x: (N,) or (N, K) samples (rad/s or m/s^2), uniformly spaced, finite.
    :param dt: sample interval, s.
    :param m: (M,) cluster sizes, each in [1, (N - 1) / 2] (None: :func:`cluster_sizes`).
    :return: (tau (M,) s, adev (M,) or (M, K), in the unit of ``x``).
    :raises ValueError: a cluster size out of range, or a non-finite sample.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    m = cluster_sizes(n) if m is None else np.asarray(m, dtype=np.int64)
    if m.size and (m.min() < 1 or 2 * m.max() > n - 1):
        raise ValueError(f'cluster sizes must lie in [1, {(n - 1) // 2}] for {n} samples')
    if not np.all(np.isfinite(x)):
        raise ValueError('the samples must be finite')
    # The mean drops out of every difference; removing it first keeps the sums small.
    theta = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x - x.mean(axis=0),
                                                                    axis=0)]) * dt
    adev = np.empty((len(m),) + x.shape[1:])
    for i, k in enumerate(m.tolist()):
        d = theta[2 * k:] - 2.0 * theta[k:-k] + theta[:-2 * k]
        adev[i] = np.sqrt(np.sum(d * d, axis=0) / (2.0 * (k * dt) ** 2 * (n + 1 - 2 * k)))
    return m * dt, adev


@dataclasses.dataclass(frozen=True)
class AxisFit:
    """
    The figures of one axis read off its Allan deviation (None: not resolvable, see the note).

    ``noise_density`` (unit/sqrt(Hz)) from the -1/2 line through ``white_taus`` (s, first and
    last point); ``bias_instability`` (unit) and ``bias_tau`` (s, the minimum's cluster time);
    ``rate_random_walk`` (unit/sqrt(s): rad/s/sqrt(s), m/s^2/sqrt(s)) from the +1/2 line
    through ``rrw_taus``; the notes say how each was read or why it was not.
    """

    noise_density: float
    white_taus: tuple[float, float]
    white_note: str
    bias_instability: float | None
    bias_tau: float | None
    bias_note: str
    rate_random_walk: float | None
    rrw_taus: tuple[float, float] | None
    rrw_note: str

    def white_line(self, tau: np.ndarray) -> np.ndarray:
        """Return the fitted -1/2 line at the cluster times ``tau``."""
        return self.noise_density / np.sqrt(tau)

    def rrw_line(self, tau: np.ndarray) -> np.ndarray | None:
        """Return the fitted +1/2 line at ``tau`` (None: no rate random walk resolved)."""
        if self.rate_random_walk is None:
            return None
        return self.rate_random_walk * np.sqrt(np.asarray(tau) / TAU_RRW)


def _runs(ok: np.ndarray) -> list[np.ndarray]:
    """Return the index runs of consecutive True entries of a bool array."""
    idx = np.flatnonzero(ok)
    if not idx.size:
        return []
    return np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)


def fit_axis(tau: np.ndarray, adev: np.ndarray, duration: float) -> AxisFit:
    """
    Read white noise, bias instability and rate random walk off one axis's Allan deviation.

    :param tau: (M,) cluster times, s, increasing (octave-spaced), M >= 1.
    :param adev: (M,) Allan deviation at them.
    :param duration: length of the record, s.
    :return: the figures (see the module docstring for how each is read).
    """
    tau = np.asarray(tau, dtype=float)
    adev = np.asarray(adev, dtype=float)
    if tau.size == 0:
        raise ValueError('no cluster time: the record is too short for an Allan deviation')
    log_t, log_a = np.log(tau), np.log(np.maximum(adev, np.finfo(float).tiny))
    slope = np.diff(log_a) / np.diff(log_t)
    # White noise: the first run of -1/2 slope; its shortest cluster times.
    runs = _runs(np.abs(slope + 0.5) <= SLOPE_TOLERANCE)
    if runs:
        pts = np.arange(runs[0][0], min(runs[0][-1] + 1, runs[0][0] + WHITE_POINTS - 1) + 1)
        white_note = (f'-1/2 line through tau {tau[pts[0]]:.3g}-{tau[pts[-1]]:.3g} s, read at '
                      f'{TAU_WHITE:g} s')
    elif slope.size:
        k = int(np.argmin(np.abs(slope + 0.5)))
        pts = np.array([k])
        white_note = (f'no -1/2 slope on the curve; the point of slope nearest it '
                      f'({slope[k]:+.2f}) at tau {tau[k]:.3g} s, read at {TAU_WHITE:g} s')
    else:
        pts = np.array([0])
        white_note = f'one cluster time only ({tau[0]:.3g} s), read at {TAU_WHITE:g} s'
    noise = float(np.exp(np.mean(log_a[pts] + 0.5 * log_t[pts])))
    white_taus = (float(tau[pts[0]]), float(tau[pts[-1]]))
    # Bias instability: the flat minimum, where it lies clearly above the white line.
    k = int(np.argmin(adev))
    ratio = adev[k] * math.sqrt(tau[k]) / noise
    bias = bias_tau = None
    if duration < MIN_BIAS_RECORD_S:
        bias_note = (f'not resolvable: the record is {duration:.1f} s, less than '
                     f'{MIN_BIAS_RECORD_S:g} s')
    elif ratio < FLOOR_RATIO:
        bias_note = (f'not resolvable: the curve still follows the -1/2 line at its longest '
                     f'cluster time {tau[-1]:.3g} s (no floor; the bias instability is below '
                     f'{adev[-1] / BIAS_FACTOR:.3g})')
    else:
        run = next(r for r in _runs(adev <= FLOOR_SPREAD * adev[k]) if k in r)
        floor = float(np.exp(np.mean(log_a[run])))
        bias, bias_tau = floor / BIAS_FACTOR, float(tau[k])
        bias_note = (f'Allan floor {floor:.3g} (tau {tau[run[0]]:.3g}-{tau[run[-1]]:.3g} s, '
                     f'minimum at {tau[k]:.3g} s) / {BIAS_FACTOR:.3f}')
        if k == tau.size - 1:
            bias_note += ' (at the longest cluster time: the floor may lie lower)'
    # Rate random walk: +1/2 slope past the minimum.
    after = np.arange(slope.size) >= k
    runs = _runs((np.abs(slope - 0.5) <= SLOPE_TOLERANCE) & after)
    rrw = rrw_taus = None
    if runs:
        pts = np.concatenate(runs) + 1  # the later point of each segment: the RRW's own
        rrw = float(np.exp(np.mean(log_a[pts] + 0.5 * (math.log(TAU_RRW) - log_t[pts]))))
        rrw_taus = (float(tau[pts[0]]), float(tau[pts[-1]]))
        rrw_note = (f'+1/2 line through tau {rrw_taus[0]:.3g}-{rrw_taus[1]:.3g} s, read at '
                    f'{TAU_RRW:g} s')
    else:
        rrw_note = (f'not resolvable: no +1/2 slope past the minimum up to the longest '
                    f'cluster time {tau[-1]:.3g} s (a record of {duration:.0f} s holds '
                    f'{MIN_CLUSTERS} clusters of it)')
    return AxisFit(noise_density=noise, white_taus=white_taus, white_note=white_note,
                   bias_instability=bias, bias_tau=bias_tau, bias_note=bias_note,
                   rate_random_walk=rrw, rrw_taus=rrw_taus, rrw_note=rrw_note)
