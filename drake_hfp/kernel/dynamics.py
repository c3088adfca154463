"""Dynamics on the views: the recursive Newton–Euler inverse dynamics, composite inertias, the mass matrix,
the gravity forces."""

import numba

from drake_hfp.kernel.stacked import add_cross_diff, add_moment, add_scaled_cross, add_wwr, mv

__all__ = ["inverse_dynamics_views", "mass_matrix_views", "gravity_forces_views"]


@numba.njit(cache=True)
def inverse_dynamics_views(m, d, qdd, applied):
    """τ = D q̈ + C q̇ (− τ_g + damping·q̇ when ``applied``): the recursive Newton–Euler pass (eq. 3.1.1).

    ``applied`` True: gravity and joint damping are the applied forces, as in
    Drake's CalcInverseDynamics with CalcForceElementsContribution (the torque
    of every control law, eqs. 3.2.1, 3.3.4, 3.4.5). False: D q̈ + C q̇ alone
    (with q̈ = 0, Drake's CalcBiasTerm). The rotor inertia adds reflected·q̈.
    Gravity enters as the base accelerating at −g. Returns ``d.tau``.
    """
    n = m.parent.shape[0]
    al, a, f, t = d.acc_alpha, d.acc_a, d.f_W, d.t_W
    for k in range(n):  # forward: accelerations with q̈
        p = int(m.parent[k])
        for i in range(3):
            al[k, i] = d.z_W[k, i] * qdd[k]
            a[k, i] = -m.gravity_W[i] if applied else 0.0
        if p >= 0:
            for i in range(3):
                al[k, i] += al[p, i]
                a[k, i] = a[p, i]
            add_scaled_cross(d.w_W, p, d.z_W, k, d.v[k], al, k)  # + ω_P × z q̇
            add_cross_diff(al, p, d.o_W, k, d.p_WB, p, a, k)
            add_wwr(d.w_W, p, d.o_W, k, d.p_WB, p, a, k)
        add_cross_diff(al, k, d.p_WB, k, d.o_W, k, a, k)
        add_wwr(d.w_W, k, d.p_WB, k, d.o_W, k, a, k)
    for k in range(n):  # net wrench on each body: f = m a_com, torque about o_k
        for i in range(3):
            f[k, i] = a[k, i]
        add_cross_diff(al, k, d.com_W, k, d.p_WB, k, f, k)
        add_wwr(d.w_W, k, d.com_W, k, d.p_WB, k, f, k)
        for i in range(3):
            f[k, i] *= m.mass[k]
        mv(d.I_com_W, k, al, k, t, k)
        mv(d.I_com_W, k, d.w_W, k, d.s3, 0)  # I ω, then t += ω × I ω
        add_scaled_cross(d.w_W, k, d.s3, 0, 1.0, t, k)
        add_moment(d.com_W, k, d.o_W, k, f, k, t, k)
    for k in range(n - 1, -1, -1):  # backward: the subtree's wrench through joint k, about o_k
        d.tau[k] = (
            d.z_W[k, 0] * t[k, 0] + d.z_W[k, 1] * t[k, 1] + d.z_W[k, 2] * t[k, 2] + m.reflected_inertia[k] * qdd[k]
        )
        if applied:
            d.tau[k] += m.damping[k] * d.v[k]
        p = int(m.parent[k])
        if p >= 0:
            for i in range(3):
                f[p, i] += f[k, i]
                t[p, i] += t[k, i]
            add_moment(d.o_W, k, d.o_W, p, f, k, t, p)
    return d.tau


@numba.njit(cache=True)
def _composite_inertias(m, d):
    """Mass, centre of mass and rotational inertia (about that centre, in W) of each body's subtree."""
    n = m.parent.shape[0]
    for k in range(n):
        d.c_mass[k] = m.mass[k]
        for i in range(3):
            d.c_com[k, i] = d.com_W[k, i]
            for j in range(3):
                d.c_I[k, i, j] = d.I_com_W[k, i, j]
    for k in range(n - 1, -1, -1):  # every child (index > k) is complete before k merges into its parent
        p = int(m.parent[k])
        if p < 0:
            continue
        m1, m2 = d.c_mass[p], d.c_mass[k]
        total = m1 + m2
        for i in range(3):
            d.s3[4, i] = (m1 * d.c_com[p, i] + m2 * d.c_com[k, i]) / total if total > 0.0 else d.c_com[p, i]
        _add_parallel_axis(d.c_I, p, m1, d.c_com, p, d.s3, 4)
        _add_parallel_axis(d.c_I, p, m2, d.c_com, k, d.s3, 4)
        for i in range(3):
            d.c_com[p, i] = d.s3[4, i]
            for j in range(3):
                d.c_I[p, i, j] += d.c_I[k, i, j]
        d.c_mass[p] = total


@numba.njit(cache=True)
def _add_parallel_axis(I, k, mass, p, ip, c, ic):
    """I[k] += m (|r|² 1 − r rᵀ), r = p[ip] − c[ic]: the inertia about c of a point mass m at p."""
    r = (p[ip, 0] - c[ic, 0], p[ip, 1] - c[ic, 1], p[ip, 2] - c[ic, 2])
    rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    for i in range(3):
        for j in range(3):
            I[k, i, j] += mass * ((rr if i == j else 0.0) - r[i] * r[j])


@numba.njit(cache=True)
def mass_matrix_views(m, d):
    """D(q) by the composite-rigid-body algorithm, reflected rotor inertia on the diagonal (eq. 3.1.1).

    Column j: the momentum of subtree j turning at unit rate about joint j;
    D_ij is its moment about joint i's axis (i an ancestor of j). Returns ``d.M``.
    """
    n = m.parent.shape[0]
    _composite_inertias(m, d)
    s3 = d.s3  # s3[5] linear momentum, s3[6] angular momentum about the subtree's centre, s3[7] about o_i
    d.M[:, :] = 0.0
    for j in range(n):
        s3[5, 0] = s3[5, 1] = s3[5, 2] = 0.0
        add_cross_diff(d.z_W, j, d.c_com, j, d.o_W, j, s3, 5)
        for r in range(3):
            s3[5, r] *= d.c_mass[j]
        mv(d.c_I, j, d.z_W, j, s3, 6)
        i = j
        while i >= 0:
            for r in range(3):
                s3[7, r] = s3[6, r]
            add_moment(d.c_com, j, d.o_W, i, s3, 5, s3, 7)
            d.M[i, j] = d.z_W[i, 0] * s3[7, 0] + d.z_W[i, 1] * s3[7, 1] + d.z_W[i, 2] * s3[7, 2]
            d.M[j, i] = d.M[i, j]
            i = int(m.parent[i])
        d.M[j, j] += m.reflected_inertia[j]
    return d.M


@numba.njit(cache=True)
def gravity_forces_views(m, d):
    """τ_g(q) = −G(q): the moment of each subtree's weight about its joint axis. Returns ``d.tau_g``."""
    _composite_inertias(m, d)
    s3 = d.s3
    for k in range(m.parent.shape[0]):
        for i in range(3):
            s3[5, i] = d.c_mass[k] * m.gravity_W[i]
            s3[6, i] = 0.0
        add_moment(d.c_com, k, d.o_W, k, s3, 5, s3, 6)
        d.tau_g[k] = d.z_W[k, 0] * s3[6, 0] + d.z_W[k, 1] * s3[6, 1] + d.z_W[k, 2] * s3[6, 2]
    return d.tau_g
