# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The Kalman arithmetic of ``improved`` (:mod:`auv_attitude.core.estimation.methods.improved`).

The error state, in this order: the attitude (rad, world NED: north, east, down), the
horizontal velocity (m/s, north, east), the gyro bias (rad/s, body FRD), the gyro scale
factors (''), then the optional blocks whose start the filter keeps in its layout: the six
gyro cross-axis terms (xy xz yx yz zx zy, '') and the accelerometer misalignment (rad, body
rotation vector).  The covariance is a row-major n x n block of the state row.

Over a Kalman interval the transition is ``F = I + A`` with ``A`` accumulated sample by
sample; only five of its rows are not zero:

* attitude row i: ``-int R_i dt`` (bias columns), ``-int R_ik w_k dt`` (scale columns),
  ``-int R_ia w_b dt`` (cross-axis term ab: the rate error on axis a from the rate on b);
* velocity north: ``int a_D dt`` (attitude east), and the misalignment columns;
* velocity east: ``-int a_D dt`` (attitude north), and the misalignment columns;

so ``F P F^T = P + A P + (A P)^T + A P A^T`` costs five rows, not a matrix product.
"""

from __future__ import annotations

from auv_attitude.core.estimation.common import jit

#: Error-state indices: attitude, velocity, bias, scale; the optional blocks start at IX.
IT, IV, IB, IS, IX = 0, 3, 5, 8, 11
#: The longest error state: the base, six cross-axis terms, three misalignment angles.
NX = IX + 6 + 3


@jit
def accumulate(s, ar, asc, r00, r01, r02, r10, r11, r12, r20, r21, r22, wx, wy, wz, dt):
    """Add ``R dt`` (at ``ar``) and ``R_ik w_k dt`` (at ``asc``), row-major 3 x 3, to the sums."""
    rows = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
    w = (wx * dt, wy * dt, wz * dt)
    for i in range(3):
        ri = rows[i]
        for k in range(3):
            s[ar + 3 * i + k] += ri[k] * dt
            s[asc + 3 * i + k] += ri[k] * w[k]


@jit
def accumulate_cross(s, ax, r00, r01, r02, r10, r11, r12, r20, r21, r22, wx, wy, wz, dt):
    """Add ``R_ia w_b dt`` of the six cross-axis pairs (a, b) for the three rows at ``ax``."""
    rows = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
    wxd, wyd, wzd = wx * dt, wy * dt, wz * dt
    for i in range(3):
        ri = rows[i]
        o = ax + 6 * i
        s[o] += ri[0] * wyd
        s[o + 1] += ri[0] * wzd
        s[o + 2] += ri[1] * wxd
        s[o + 3] += ri[1] * wzd
        s[o + 4] += ri[2] * wxd
        s[o + 5] += ri[2] * wyd


@jit
def accumulate_misalignment(s, am, r00, r01, r02, r10, r11, r12, r20, r21, r22, awx, awy, awz,
                            dt):
    """Add how an accelerometer misalignment moves the velocity north and east (at ``am``)."""
    rows0 = (r00, r01, r02)
    rows1 = (r10, r11, r12)
    rows2 = (r20, r21, r22)
    for k in range(3):
        s[am + k] += (-awz * rows1[k] + awy * rows2[k]) * dt
        s[am + 3 + k] += (awz * rows0[k] - awx * rows2[k]) * dt


@jit
def _row_dot(s, a, base, stride, ix, im, ar, asc, ax, az, am):
    """Return row ``a`` (0-4) of A times the vector ``s[base + k * stride]``."""
    if a < 3:
        r = ar + 3 * a
        c = asc + 3 * a
        v = -(s[r] * s[base + IB * stride] + s[r + 1] * s[base + (IB + 1) * stride]
              + s[r + 2] * s[base + (IB + 2) * stride]
              + s[c] * s[base + IS * stride] + s[c + 1] * s[base + (IS + 1) * stride]
              + s[c + 2] * s[base + (IS + 2) * stride])
        if ix >= 0:
            x = ax + 6 * a
            for k in range(6):
                v -= s[x + k] * s[base + (ix + k) * stride]
        return v
    if a == 3:
        v = s[az] * s[base + (IT + 1) * stride]
        m = am
    else:
        v = -s[az] * s[base + IT * stride]
        m = am + 3
    if im >= 0:
        for k in range(3):
            v += s[m + k] * s[base + (im + k) * stride]
    return v


@jit
def predict(s, p0, n, ix, im, ap, ar, asc, ax, az, am):
    """
    Replace the covariance at ``p0`` (n x n) by ``F P F^T`` (the noise is added by the caller).

    :param ap: the work rows (5 x NX) for ``A P``.
    :param ar: the sums of :func:`accumulate` (``ar``, ``asc``), :func:`accumulate_cross`
        (``ax``), of the vertical specific force (``az``) and of
        :func:`accumulate_misalignment` (``am``).
    """
    for a in range(5):
        for j in range(n):
            s[ap + a * NX + j] = _row_dot(s, a, p0 + j, n, ix, im, ar, asc, ax, az, am)
    for a in range(5):
        for b in range(5):
            s[p0 + a * n + b] += _row_dot(s, b, ap + a * NX, 1, ix, im, ar, asc, ax, az, am)
    for a in range(5):
        for j in range(n):
            v = s[ap + a * NX + j]
            s[p0 + a * n + j] += v
            s[p0 + j * n + a] += v


@jit
def unit_update(s, p0, n, i, resid, var, dx, ph):
    """Update the error state at ``dx`` with ``resid = dx[i] + noise(var)``."""
    row = p0 + i * n
    for j in range(n):
        s[ph + j] = s[row + j]
    sv = s[ph + i] + var
    if not (sv > 0.0):
        return
    innov = resid - s[dx + i]
    inv = 1.0 / sv
    for a in range(n):
        k = s[ph + a] * inv
        s[dx + a] += k * innov
        ra = p0 + a * n
        for b in range(n):
            s[ra + b] -= k * s[ph + b]


@jit
def vec3_update(s, p0, n, i0, h0, h1, h2, resid, var, dx, ph):
    """Update with ``resid = h . dx[i0:i0 + 3] + noise(var)``."""
    for a in range(n):
        ra = p0 + a * n + i0
        s[ph + a] = s[ra] * h0 + s[ra + 1] * h1 + s[ra + 2] * h2
    sv = h0 * s[ph + i0] + h1 * s[ph + i0 + 1] + h2 * s[ph + i0 + 2] + var
    if not (sv > 0.0):
        return
    innov = resid - (h0 * s[dx + i0] + h1 * s[dx + i0 + 1] + h2 * s[dx + i0 + 2])
    inv = 1.0 / sv
    for a in range(n):
        k = s[ph + a] * inv
        s[dx + a] += k * innov
        ra = p0 + a * n
        for b in range(a, n):
            s[ra + b] -= k * s[ph + b]
    for a in range(n):
        for b in range(a + 1, n):
            s[p0 + b * n + a] = s[p0 + a * n + b]


@jit
def forget(s, p0, n, i, var0):
    """Make error state ``i`` uncorrelated with variance ``var0``."""
    for j in range(n):
        s[p0 + i * n + j] = 0.0
        s[p0 + j * n + i] = 0.0
    s[p0 + i * n + i] = var0


@jit
def write_cov(s, p0, n, cov):
    """Write the (symmetrised) attitude block of the covariance, 3 x 3, at ``cov``."""
    for i in range(3):
        for j in range(3):
            s[cov + 3 * i + j] = 0.5 * (s[p0 + i * n + j] + s[p0 + j * n + i])
