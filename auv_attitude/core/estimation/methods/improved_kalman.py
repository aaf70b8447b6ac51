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

from auv_attitude.core.compiled import inline_np, jit_np

#: Error-state indices: attitude, velocity, bias, scale; the optional blocks start at IX.
IT, IV, IB, IS, IX = 0, 3, 5, 8, 11
#: The longest error state: the base, six cross-axis terms, three misalignment angles.
NX = IX + 6 + 3


@jit_np
def accumulate(s, ar, asc, r00, r01, r02, r10, r11, r12, r20, r21, r22, wx, wy, wz, dt):
    """Add ``R dt`` (at ``ar``) and ``R_ik w_k dt`` (at ``asc``), row-major 3 x 3, to the sums."""
    s[ar] += r00 * dt
    s[ar + 1] += r01 * dt
    s[ar + 2] += r02 * dt
    s[ar + 3] += r10 * dt
    s[ar + 4] += r11 * dt
    s[ar + 5] += r12 * dt
    s[ar + 6] += r20 * dt
    s[ar + 7] += r21 * dt
    s[ar + 8] += r22 * dt
    x, y, z = wx * dt, wy * dt, wz * dt
    s[asc] += r00 * x
    s[asc + 1] += r01 * y
    s[asc + 2] += r02 * z
    s[asc + 3] += r10 * x
    s[asc + 4] += r11 * y
    s[asc + 5] += r12 * z
    s[asc + 6] += r20 * x
    s[asc + 7] += r21 * y
    s[asc + 8] += r22 * z


@jit_np
def accumulate_cross(s, ax, r00, r01, r02, r10, r11, r12, r20, r21, r22, wx, wy, wz, dt):
    """Add ``R_ia w_b dt`` of the six cross-axis pairs (a, b) for the three rows at ``ax``."""
    x, y, z = wx * dt, wy * dt, wz * dt
    s[ax] += r00 * y
    s[ax + 1] += r00 * z
    s[ax + 2] += r01 * x
    s[ax + 3] += r01 * z
    s[ax + 4] += r02 * x
    s[ax + 5] += r02 * y
    s[ax + 6] += r10 * y
    s[ax + 7] += r10 * z
    s[ax + 8] += r11 * x
    s[ax + 9] += r11 * z
    s[ax + 10] += r12 * x
    s[ax + 11] += r12 * y
    s[ax + 12] += r20 * y
    s[ax + 13] += r20 * z
    s[ax + 14] += r21 * x
    s[ax + 15] += r21 * z
    s[ax + 16] += r22 * x
    s[ax + 17] += r22 * y


@jit_np
def accumulate_misalignment(s, am, r00, r01, r02, r10, r11, r12, r20, r21, r22, awx, awy, awz,
                            dt):
    """Add how an accelerometer misalignment moves the velocity north and east (at ``am``)."""
    x, y, z = awx * dt, awy * dt, awz * dt
    s[am] += -z * r10 + y * r20
    s[am + 1] += -z * r11 + y * r21
    s[am + 2] += -z * r12 + y * r22
    s[am + 3] += z * r00 - x * r20
    s[am + 4] += z * r01 - x * r21
    s[am + 5] += z * r02 - x * r22


@inline_np
def _apply(s, v, stride, ix, im, ar, asc, ax, az, am):
    """Return the five non-zero rows of A times the vector ``s[v + k * stride]``."""
    b0, b1, b2 = s[v + IB * stride], s[v + (IB + 1) * stride], s[v + (IB + 2) * stride]
    c0, c1, c2 = s[v + IS * stride], s[v + (IS + 1) * stride], s[v + (IS + 2) * stride]
    t0, t1 = s[v + IT * stride], s[v + (IT + 1) * stride]
    a0 = -(s[ar] * b0 + s[ar + 1] * b1 + s[ar + 2] * b2
           + s[asc] * c0 + s[asc + 1] * c1 + s[asc + 2] * c2)
    a1 = -(s[ar + 3] * b0 + s[ar + 4] * b1 + s[ar + 5] * b2
           + s[asc + 3] * c0 + s[asc + 4] * c1 + s[asc + 5] * c2)
    a2 = -(s[ar + 6] * b0 + s[ar + 7] * b1 + s[ar + 8] * b2
           + s[asc + 6] * c0 + s[asc + 7] * c1 + s[asc + 8] * c2)
    if ix >= 0:
        for k in range(6):
            x = s[v + (ix + k) * stride]
            a0 -= s[ax + k] * x
            a1 -= s[ax + 6 + k] * x
            a2 -= s[ax + 12 + k] * x
    a3 = s[az] * t1
    a4 = -s[az] * t0
    if im >= 0:
        for k in range(3):
            x = s[v + (im + k) * stride]
            a3 += s[am + k] * x
            a4 += s[am + 3 + k] * x
    return a0, a1, a2, a3, a4


@jit_np
def predict(s, p0, n, ix, im, ap, ar, asc, ax, az, am):
    """
    Replace the covariance at ``p0`` (n x n) by ``F P F^T`` (the noise is added by the caller).

    :param ap: the work rows (5 x NX) for ``A P``.
    :param ar: the sums of :func:`accumulate` (``ar``, ``asc``), :func:`accumulate_cross`
        (``ax``), of the vertical specific force (``az``) and of
        :func:`accumulate_misalignment` (``am``).
    """
    for j in range(n):
        a0, a1, a2, a3, a4 = _apply(s, p0 + j, n, ix, im, ar, asc, ax, az, am)
        s[ap + j] = a0
        s[ap + NX + j] = a1
        s[ap + 2 * NX + j] = a2
        s[ap + 3 * NX + j] = a3
        s[ap + 4 * NX + j] = a4
    for a in range(5):
        a0, a1, a2, a3, a4 = _apply(s, ap + a * NX, 1, ix, im, ar, asc, ax, az, am)
        r = p0 + a * n
        s[r] += a0
        s[r + 1] += a1
        s[r + 2] += a2
        s[r + 3] += a3
        s[r + 4] += a4
    for a in range(5):
        for j in range(n):
            v = s[ap + a * NX + j]
            s[p0 + a * n + j] += v
            s[p0 + j * n + a] += v


@jit_np
def pair_update(s, p0, n, i, r0, r1, var, dx, ph):
    """
    Update the error state with ``r0 = dx[i] + noise``, ``r1 = dx[i + 1] + noise`` (var each).

    The two measurements at once: one pass over the covariance (``ph`` holds 2 x NX).
    """
    q = ph + NX
    for j in range(n):
        s[ph + j] = s[p0 + i * n + j]
        s[q + j] = s[p0 + (i + 1) * n + j]
    s00, s01, s11 = s[ph + i] + var, s[ph + i + 1], s[q + i + 1] + var
    det = s00 * s11 - s01 * s01
    if not (s00 > 0.0 and s11 > 0.0 and det > 0.0):
        return
    e0, e1 = r0 - s[dx + i], r1 - s[dx + i + 1]
    i00, i01, i11 = s11 / det, -s01 / det, s00 / det
    for a in range(n):
        h0, h1 = s[ph + a], s[q + a]
        k0 = h0 * i00 + h1 * i01
        k1 = h0 * i01 + h1 * i11
        s[dx + a] += k0 * e0 + k1 * e1
        ra = p0 + a * n
        for b in range(n):
            s[ra + b] -= k0 * s[ph + b] + k1 * s[q + b]


@jit_np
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


@jit_np
def forget(s, p0, n, i, var0):
    """Make error state ``i`` uncorrelated with variance ``var0``."""
    for j in range(n):
        s[p0 + i * n + j] = 0.0
        s[p0 + j * n + i] = 0.0
    s[p0 + i * n + i] = var0


@jit_np
def write_cov(s, p0, n, cov):
    """Write the (symmetrised) attitude block of the covariance, 3 x 3, at ``cov``."""
    for i in range(3):
        for j in range(3):
            s[cov + 3 * i + j] = 0.5 * (s[p0 + i * n + j] + s[p0 + j * n + i])
