# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0

"""
The 6-DOF model of a tube-launched decoy AUV, assembled from its parameters.

The model follows Fossen's REMUS 100 / torpedo structure (Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, and ``remus100.m`` of his MSS toolbox)::

    M nu_dot + C_RB(nu) nu + C_A(nu) nu + D(nu) nu + g(q) = tau_prop + tau_fins + tau_cover

Frames and units: world NED, body FRD with its origin CO at the centre of buoyancy, the centre
of gravity ``z_g`` below it; state in SI; attitude the xyzw quaternion ``q_ned_frd``
(body-to-world).  Terms:

- rigid body about CO (parallel-axis inertia, CG offset coupling) and diagonal added mass
  (Lamb's k-factors); the added-mass Coriolis forces are kept, the destabilising Munk moment is
  scaled by ``munk_moment_scale`` (0, as Fossen zeroes it, by default);
- axial quadratic drag, linear hull lift at CO, strip-theory cross-flow drag (which also damps
  pitch and yaw rates), linear plus quadratic roll damping;
- four cruciform fins with lift from the LOCAL inflow ``v + omega x r_fin`` (so the fins damp
  p, q and r), a lift cap at the stall angle, induced drag, first-order actuator lag with angle
  and rate limits; the fins are stowed (no force) until deployment;
- a propeller (linearised Wageningen K_T, K_Q with the windmilling branch clamped) with a
  first-order spin-up lag; the hull takes the reaction of the motor torque (hydrodynamic torque
  plus rotor spin-up) and the rotor's gyroscopic moment;
- the tail cover, a drogue-like drag and a moment impulse during its separation window;
- neutral (or configurable) buoyancy with the CG below CB giving the roll/pitch pendulum.

The roll, pitch and yaw autopilot (pole placement as in MSS, propeller-torque feed-forward,
conditional-integration anti-windup, pitch/yaw commands de-rotated by roll) is switched on at
``ScenarioParams.autopilot_enable_time``; before that the fins are held at zero.

This module turns the parameters (:mod:`auv_attitude.core.simulation.vehicle_params`) into the
arrays that the compiled integration (:mod:`auv_attitude.core.simulation.vehicle_dynamics`)
takes: the mass matrix, the term table of the generalised force (:class:`Plant`), the scalar
coefficients and the autopilot gains, and it defines the layout of those arrays (the ``F_*``,
``C_*``, ``G_*`` and ``SC_*`` indices).
"""

from __future__ import annotations

import math

from auv_attitude.core.simulation.vehicle_params import AutopilotParams, VehicleParams
import numpy as np

DEG = math.pi / 180.0  # rad per degree
TWO_PI = 2.0 * math.pi

# Fin roll positions: fin i sits at angle gamma_i = i * 90 deg about +x, measured from the top
# (-z); its radial unit vector is (0, sin g, -cos g) and its lift normal (0, cos g, sin g), so
# the fins are 0 = top, 1 = starboard, 2 = bottom, 3 = port.
_FIN_GAMMA = np.arange(4) * (0.5 * math.pi)
_FIN_COS = np.round(np.cos(_FIN_GAMMA), 12)
_FIN_SIN = np.round(np.sin(_FIN_GAMMA), 12)


def mass_matrix(vehicle: VehicleParams) -> np.ndarray:
    """
    Return the 6x6 rigid-body plus added-mass matrix about the body origin CO.

    :param vehicle: vehicle parameters.
    :return: (6, 6) kg, kg m, kg m^2, ordered (u, v, w, p, q, r), FRD.
    """
    m, zg = vehicle.mass, vehicle.z_g
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    # -m S(r_g) and m S(r_g) with r_g = (0, 0, z_g).
    mrb[0, 4] = mrb[4, 0] = m * zg
    mrb[1, 3] = mrb[3, 1] = -m * zg
    mrb[3:, 3:] = np.diag([vehicle.ixx + m * zg * zg, vehicle.iyy + m * zg * zg, vehicle.izz])
    added = -np.array([vehicle.x_udot, vehicle.y_vdot, vehicle.y_vdot,
                       vehicle.k_pdot, vehicle.m_qdot, vehicle.m_qdot])
    return mrb + np.diag(added)


def autopilot_gains(vehicle: VehicleParams, autopilot: AutopilotParams) -> np.ndarray:
    """
    Return the PID gains of the roll, pitch and yaw loops.

    :param vehicle: vehicle parameters (for the inertias).
    :param autopilot: autopilot parameters.
    :return: (3, 3) rows roll, pitch, yaw; columns Kp N m/rad, Kd N m s/rad, Ki N m/(rad s).
    """
    inertia = np.diag(mass_matrix(vehicle))[3:]
    omega = np.array([autopilot.roll_omega, autopilot.pitch_omega, autopilot.yaw_omega])
    zeta = np.array([autopilot.roll_zeta, autopilot.pitch_zeta, autopilot.yaw_zeta])
    kp = inertia * omega ** 2
    kd = 2.0 * zeta * omega * inertia
    ki = kp * omega / autopilot.integral_ratio
    return np.stack([kp, kd, ki], axis=-1)


# Names of the first ten state rows, for the term table of Plant.
_Z = ('u', 'v', 'w', 'p', 'q', 'r', 'ex', 'ey', 'ez', 'ew')
_ZI = {name: i for i, name in enumerate(_Z)}
# Generalised-force rows.
_X, _Y, _ZF, _K, _M, _N = range(6)
# Feature rows (see Plant): products z_a z_b of the first ten states, then the rest.
F_SQ = 100       # nu_i |nu_i|, 6 rows
F_LIN = 106      # nu_i, 6 rows
F_THRUST = 112   # propeller thrust T, N
F_TORQUE = 113   # motor torque on the rotor (hydrodynamic + spin-up), N m
F_GYRO = 114     # n q, n r (rotor gyroscopic moment), 2 rows
F_COVER = 116    # cover drag coefficient * u|u|, N
F_COVER_M = 117  # cover moment (pitch, yaw), N m, 2 rows
F_CROSS = 119    # cross-flow sums: sum(v_s |.|), sum(x v_s |.|), sum(w_s |.|), sum(x w_s |.|)
F_FIN = 123      # |u| e_i per fin (lift / kf), 4 rows
F_FIN_SQ = 127   # e_i^2 per fin (induced drag / kf), 4 rows
NF = 131


# Scalar coefficients of the compiled step (Plant.coef), by index.
COEF = ('wake1', 't0', 't1', 'tmin', 'q0', 'q1', 'qmin', 'inv_tn', 'spin_h', 'tan_stall',
        'inv_tf', 'fin_rate', 'fin_max', 'kf', 'rf', 'xf', 's_prop', 'n_max', 'cover')
(C_WAKE1, C_T0, C_T1, C_TMIN, C_Q0, C_Q1, C_QMIN, C_INV_TN, C_SPIN_H, C_TAN_STALL,
 C_INV_TF, C_FIN_RATE, C_FIN_MAX, C_KF, C_RF, C_XF, C_S_PROP, C_N_MAX,
 C_COVER) = range(len(COEF))
# Autopilot vector: Kp, Kd, Ki (roll, pitch, yaw), integral enable rad (3), feed-forward gain,
# integral limit, lowest scheduling speed, pitch and yaw references rad, update period s.
G_KP, G_KD, G_KI, G_I_ENABLE = 0, 3, 6, 9
G_FF, G_I_LIMIT, G_U_MIN, G_THETA_REF, G_PSI_REF, G_DT = range(12, 18)
N_G = 18
# Scenario vector: step s, launch depth m, motor start, fin deployment and autopilot times s.
SC_DT, SC_DEPTH, SC_MOTOR, SC_FINS, SC_AUTOPILOT = range(5)
N_SC = 5


class Plant:
    """
    Precomputed coefficients of the compiled state derivative (state (NX,) of one run).

    The generalised force is linear in a feature vector: the products ``z_a z_b`` of velocity,
    rate and quaternion components (Coriolis, hull lift, restoring and quaternion kinematics
    are all bilinear in them), ``nu |nu|``, ``nu`` and a few nonlinear rows (propeller,
    cover, cross-flow strips, fins).  The term table in ``__init__`` writes each physical term
    once; the derivative is then one product ``A @ features`` with
    ``A = [M^-1 C; kinematics]`` (``a_mat``), taken over its non-zero entries (``products``,
    with the cross-flow sums and the fin inflow); ``coef`` holds the scalar coefficients.
    """

    NX = 15  # u v w p q r | qx qy qz qw | n | fin0..fin3

    def __init__(self, vp: VehicleParams) -> None:
        rho = vp.water_density
        weight = vp.mass * vp.gravity
        wb = weight * (1.0 - vp.buoyancy_ratio)  # net weight W - B
        zgw = vp.z_g * weight
        mzg = vp.mass * vp.z_g
        mmat = mass_matrix(vp)
        a_lin = -np.array([vp.x_udot, vp.y_vdot, vp.y_vdot])
        m11, m22, m33 = vp.mass + a_lin
        i44, i55, i66 = np.diag(mmat)[3:]
        frontal = 0.25 * math.pi * vp.diameter ** 2
        cl_hull = 0.5 * rho * 0.7 * vp.length * vp.diameter * vp.hull_lift_slope
        ns = vp.crossflow_strips
        dx = vp.length / ns
        xs = -0.5 * vp.length + dx * (np.arange(ns) + 0.5)
        cf = -0.5 * rho * vp.crossflow_drag_coefficient * vp.diameter * dx
        kf = 0.5 * rho * vp.fin_area * vp.fin_lift_slope
        rf, xf = vp.fin_radius, vp.fin_x
        s_prop = float(vp.prop_handedness)
        spin_h = TWO_PI * vp.prop_rotor_inertia  # rotor angular momentum per rev/s

        c = np.zeros((6, NF))

        def quad(row: int, a: str, b: str, coef: float) -> None:
            i, j = sorted((_ZI[a], _ZI[b]))
            c[row, 10 * i + j] += coef

        # Axial drag, hull lift at CO, roll damping.
        c[_X, F_SQ + 0] = -0.5 * rho * vp.axial_drag_coefficient * frontal
        quad(_Y, 'u', 'v', -cl_hull)
        quad(_ZF, 'u', 'w', -cl_hull)
        c[_K, F_LIN + 3] = vp.roll_linear_damping
        c[_K, F_SQ + 3] = vp.roll_quadratic_damping
        # Gravity direction in body axes g_b = R^T (0, 0, 1) for a unit quaternion:
        # (2(xz - yw), 2(yz + xw), w^2 + z^2 - x^2 - y^2).  Net weight at CO, weight moment
        # r_g x W g_b = z_g W (-g_by, g_bx, 0).
        g_b = ((('ex', 'ez', 2.0), ('ey', 'ew', -2.0)),
               (('ey', 'ez', 2.0), ('ex', 'ew', 2.0)),
               (('ew', 'ew', 1.0), ('ez', 'ez', 1.0), ('ex', 'ex', -1.0), ('ey', 'ey', -1.0)))
        for axis, terms in enumerate(g_b):
            for a, b, k in terms:
                quad(_X + axis, a, b, wb * k)
        for a, b, k in g_b[1]:
            quad(_K, a, b, -zgw * k)
        for a, b, k in g_b[0]:
            quad(_M, a, b, zgw * k)
        # Rigid-body plus added-mass Coriolis: -omega x ((m + A) v) and -omega x (I omega),
        # CG offset: -m omega x (omega x r_g) and -m r_g x (omega x v), Munk moment -(v x A v).
        quad(_X, 'q', 'w', -m33)
        quad(_X, 'r', 'v', m22)
        quad(_Y, 'r', 'u', -m11)
        quad(_Y, 'p', 'w', m33)
        quad(_ZF, 'p', 'v', -m22)
        quad(_ZF, 'q', 'u', m11)
        quad(_K, 'q', 'r', i55 - i66)
        quad(_M, 'r', 'p', i66 - i44)
        quad(_N, 'p', 'q', i44 - i55)
        quad(_X, 'p', 'r', -mzg)
        quad(_Y, 'q', 'r', -mzg)
        quad(_ZF, 'p', 'p', mzg)
        quad(_ZF, 'q', 'q', mzg)
        quad(_K, 'r', 'u', mzg)
        quad(_K, 'p', 'w', -mzg)
        quad(_M, 'q', 'w', -mzg)
        quad(_M, 'r', 'v', mzg)
        quad(_M, 'u', 'w', -vp.munk_moment_scale * (a_lin[0] - a_lin[2]))
        quad(_N, 'u', 'v', -vp.munk_moment_scale * (a_lin[1] - a_lin[0]))
        # Propeller thrust, reaction of the motor torque, rotor gyroscopic moment -omega x h.
        c[_X, F_THRUST] = 1.0 - vp.prop_thrust_deduction
        c[_K, F_TORQUE] = -s_prop
        c[_M, F_GYRO + 1] = -s_prop * spin_h
        c[_N, F_GYRO + 0] = s_prop * spin_h
        # Tail cover.
        c[_X, F_COVER] = 1.0
        c[_M, F_COVER_M] = 1.0
        c[_N, F_COVER_M + 1] = 1.0
        # Cross-flow strips: force cf * (v_s, w_s) |.|, moment (0, -x F_z, x F_y).
        c[_Y, F_CROSS + 0] = cf
        c[_N, F_CROSS + 1] = cf
        c[_ZF, F_CROSS + 2] = cf
        c[_M, F_CROSS + 3] = -cf
        # Fins: lift kf |u| e_i along the normal (0, cos g, sin g) at (x_f, r_f radial):
        # moment (r_f F, -x_f sin g F, x_f cos g F); induced drag -kf e_i^2.
        for i in range(4):
            c[_Y, F_FIN + i] = kf * _FIN_COS[i]
            c[_ZF, F_FIN + i] = kf * _FIN_SIN[i]
            c[_K, F_FIN + i] = kf * rf
            c[_M, F_FIN + i] = -xf * kf * _FIN_SIN[i]
            c[_N, F_FIN + i] = xf * kf * _FIN_COS[i]
            c[_X, F_FIN_SQ + i] = -kf
        self.gen_force = c
        # Quaternion kinematics q_dot = 0.5 q (x) (omega, 0), bilinear in omega and q.
        kin = np.zeros((4, NF))
        rows = ((('ew', 'p', 1), ('ey', 'r', 1), ('ez', 'q', -1)),
                (('ew', 'q', 1), ('ex', 'r', -1), ('ez', 'p', 1)),
                (('ew', 'r', 1), ('ex', 'q', 1), ('ey', 'p', -1)),
                (('ex', 'p', -1), ('ey', 'q', -1), ('ez', 'r', -1)))
        for row, terms in enumerate(rows):
            for a, b, k in terms:
                i, j = sorted((_ZI[a], _ZI[b]))
                kin[row, 10 * i + j] += 0.5 * k
        minv = np.linalg.inv(mmat)
        a_mat = np.concatenate([minv @ c, kin])  # (10, NF)
        # Cross-flow: local (v + x r, w - x q) per strip; sums [1, x] per component.
        xs2 = np.stack([xs, -xs])  # (2, Ns)
        cross = np.zeros((4, 2 * ns))
        cross[0, :ns], cross[1, :ns] = 1.0, xs
        cross[2, ns:], cross[3, ns:] = 1.0, xs
        # Fin local normal inflow w_n = cos g (v + x_f r) + sin g (w - x_f q) + r_f p.
        wn = np.zeros((4, 6))
        wn[:, 1] = _FIN_COS
        wn[:, 5] = xf * _FIN_COS
        wn[:, 2] = _FIN_SIN
        wn[:, 4] = -xf * _FIN_SIN
        wn[:, 3] = rf
        d = vp.prop_diameter
        coef = np.empty(len(COEF))
        coef[C_WAKE1] = 1.0 - vp.prop_wake_fraction
        coef[C_T0] = rho * d ** 4 * vp.prop_kt0
        coef[C_T1] = rho * d ** 3 * (vp.prop_kt_jmax - vp.prop_kt0) / vp.prop_jmax
        coef[C_TMIN] = rho * d ** 4 * vp.prop_kt_min
        coef[C_Q0] = rho * d ** 5 * vp.prop_kq0
        coef[C_Q1] = rho * d ** 4 * (vp.prop_kq_jmax - vp.prop_kq0) / vp.prop_jmax
        coef[C_QMIN] = rho * d ** 5 * vp.prop_kq_min
        coef[C_INV_TN] = 1.0 / vp.prop_time_constant
        coef[C_SPIN_H] = spin_h
        coef[C_TAN_STALL] = math.tan(vp.fin_stall_angle_deg * DEG)
        coef[C_INV_TF] = 1.0 / vp.fin_time_constant
        coef[C_FIN_RATE] = vp.fin_max_rate_deg * DEG
        coef[C_FIN_MAX] = vp.fin_max_angle_deg * DEG
        coef[C_KF], coef[C_RF], coef[C_XF] = kf, rf, xf
        coef[C_S_PROP] = s_prop
        coef[C_N_MAX] = vp.prop_max_rps
        coef[C_COVER] = -0.5 * rho * vp.cover_drag_coefficient * vp.cover_area
        self.coef = coef
        self.a_mat = a_mat
        # The three products of the step in compressed sparse rows, summed in column order.
        self.products = _csr(a_mat) + _csr(cross) + _csr(wn)
        self.xs2 = xs2
        self.fin_sin = _FIN_SIN.copy()
        self.fin_cos = _FIN_COS.copy()


def _csr(mat: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return a matrix in compressed sparse rows: row starts, column indices, values.

    :param mat: (m, n) float64.
    :return: (m + 1,) int64 row pointers, (nnz,) int64 columns, (nnz,) float64 values.
    """
    rows, cols = np.nonzero(mat)
    ptr = np.searchsorted(rows, np.arange(mat.shape[0] + 1)).astype(np.int64)
    return ptr, cols.astype(np.int64), np.ascontiguousarray(mat[rows, cols], dtype=float)


def autopilot_vector(vp: VehicleParams, ap: AutopilotParams, ref: tuple[float, float],
                     dt: float) -> np.ndarray:
    """
    Return the autopilot vector of the compiled autopilot (layout ``G_*``).

    :param vp: vehicle parameters (for the gains).
    :param ap: autopilot parameters.
    :param ref: pitch and yaw references, rad.
    :param dt: autopilot update period, s.
    :return: (N_G,) float64.
    """
    g = np.empty(N_G)
    gains = autopilot_gains(vp, ap)
    g[G_KP:G_KP + 3], g[G_KD:G_KD + 3], g[G_KI:G_KI + 3] = gains.T
    g[G_I_ENABLE:G_I_ENABLE + 3] = np.array([ap.roll_integral_enable_deg,
                                             ap.pitch_yaw_integral_enable_deg,
                                             ap.pitch_yaw_integral_enable_deg]) * DEG
    g[G_FF], g[G_I_LIMIT] = ap.torque_feedforward_gain, ap.integral_limit
    g[G_U_MIN], (g[G_THETA_REF], g[G_PSI_REF]), g[G_DT] = ap.min_schedule_speed, ref, dt
    return g
