"""Kinematics on the views: the forward pass (poses), the velocity pass, the tool frame's Jacobian and J̇q̇."""

import numba

from drake_hfp.kernel.stacked import add_cross_diff, add_scaled_cross, add_wwr, mm, mv, rotation_about_axis

__all__ = ["forward_kinematics_views", "update_kinematics_views", "frame_kinematics_views"]


@numba.njit(cache=True)
def forward_kinematics_views(m, d, q):
    """Poses of the bodies, joint axes and origins, centres of mass and inertias in W at q."""
    S = d.s33  # S[0] = R_WF (later R I), S[1] = R_WM
    for k in range(m.parent.shape[0]):
        p = int(m.parent[k])
        if p < 0:
            for i in range(3):
                d.o_W[k, i] = m.p_PF[k, i]
                for j in range(3):
                    S[0, i, j] = m.R_PF[k, i, j]
        else:
            mm(d.R_WB, p, m.R_PF, k, S, 0)
            mv(d.R_WB, p, m.p_PF, k, d.o_W, k)
            for i in range(3):
                d.o_W[k, i] += d.p_WB[p, i]
        mv(S, 0, m.axis_F, k, d.z_W, k)
        rotation_about_axis(m.axis_F, k, q[k], d.R_WB, k)  # R_FM, then R_WM = R_WF R_FM in S[1]
        mm(S, 0, d.R_WB, k, S, 1)
        mm(S, 1, m.R_MB, k, d.R_WB, k)
        mv(S, 1, m.p_MB, k, d.p_WB, k)
        mv(d.R_WB, k, m.com_B, k, d.com_W, k)
        for i in range(3):
            d.p_WB[k, i] += d.o_W[k, i]
            d.com_W[k, i] += d.p_WB[k, i]
        mm(d.R_WB, k, m.I_com_B, k, S, 0)  # R I, then (R I) Rᵀ
        for i in range(3):
            for j in range(3):
                d.I_com_W[k, i, j] = (
                    S[0, i, 0] * d.R_WB[k, j, 0] + S[0, i, 1] * d.R_WB[k, j, 1] + S[0, i, 2] * d.R_WB[k, j, 2]
                )


@numba.njit(cache=True)
def _velocity_pass(m, d, v):
    """Twists and bias accelerations (q̈ = 0, no gravity) of the body origins.

    The joint origin o_k is a point of the parent and of body k; from o_k to
    the body origin both are points of body k.
    """
    for k in range(m.parent.shape[0]):
        p = int(m.parent[k])
        for i in range(3):
            d.w_W[k, i] = d.z_W[k, i] * v[k]
            d.v_W[k, i] = d.alpha_W[k, i] = d.a_W[k, i] = 0.0
        if p >= 0:
            for i in range(3):
                d.w_W[k, i] += d.w_W[p, i]
                d.v_W[k, i] = d.v_W[p, i]
                d.alpha_W[k, i] = d.alpha_W[p, i]
                d.a_W[k, i] = d.a_W[p, i]
            add_cross_diff(d.w_W, p, d.o_W, k, d.p_WB, p, d.v_W, k)
            add_cross_diff(d.alpha_W, p, d.o_W, k, d.p_WB, p, d.a_W, k)
            add_wwr(d.w_W, p, d.o_W, k, d.p_WB, p, d.a_W, k)
            add_scaled_cross(d.w_W, p, d.z_W, k, v[k], d.alpha_W, k)  # α_k = α_P + ω_P × z q̇
        add_cross_diff(d.w_W, k, d.p_WB, k, d.o_W, k, d.v_W, k)
        add_cross_diff(d.alpha_W, k, d.p_WB, k, d.o_W, k, d.a_W, k)
        add_wwr(d.w_W, k, d.p_WB, k, d.o_W, k, d.a_W, k)


@numba.njit(cache=True)
def update_kinematics_views(m, d, q, v):
    """Poses, twists and bias accelerations of every body at (q, q̇)."""
    for i in range(q.shape[0]):
        d.q[i] = q[i]
        d.v[i] = v[i]
    forward_kinematics_views(m, d, q)
    _velocity_pass(m, d, v)


@numba.njit(cache=True)
def frame_kinematics_views(m, d):
    """Pose of C in T; Jacobian and bias acceleration of C in T, expressed in T and in C.

    Rows (v; ω) and (a; α). The bias is Drake's ``CalcBiasSpatialAcceleration``
    (J̇ q̇ of the point C, T fixed in W) re-expressed, without the λ̇ term of
    eq. B.6 (the tool-space controllers add it).
    """
    b, R_WC, p_WC, s3 = m.tool_body, d.R_WC, d.p_WC, d.s3
    for i in range(3):
        p_WC[i] = d.p_WB[b, i]
        for j in range(3):
            p_WC[i] += d.R_WB[b, i, j] * m.p_BC[j]
            R_WC[i, j] = (
                d.R_WB[b, i, 0] * m.R_BC[0, j] + d.R_WB[b, i, 1] * m.R_BC[1, j] + d.R_WB[b, i, 2] * m.R_BC[2, j]
            )
    for i in range(3):
        d.p_TC[i] = 0.0
        for j in range(3):
            d.p_TC[i] += m.R_WT[j, i] * (p_WC[j] - m.p_WT[j])
            d.R_TC[i, j] = m.R_WT[0, i] * R_WC[0, j] + m.R_WT[1, i] * R_WC[1, j] + m.R_WT[2, i] * R_WC[2, j]
        s3[1, i] = p_WC[i]  # C as a row, for the helpers
    d.J_T[:, :] = 0.0
    d.J_C[:, :] = 0.0
    k = b
    while k >= 0:  # the tool body's ancestors: column k is the twist of C for a unit rate of joint k
        s3[2, 0] = s3[2, 1] = s3[2, 2] = 0.0
        add_cross_diff(d.z_W, k, s3, 1, d.o_W, k, s3, 2)  # z_k × (p_WC − o_k)
        for i in range(3):
            for j in range(3):
                d.J_T[i, k] += m.R_WT[j, i] * s3[2, j]
                d.J_T[3 + i, k] += m.R_WT[j, i] * d.z_W[k, j]
                d.J_C[i, k] += R_WC[j, i] * s3[2, j]
                d.J_C[3 + i, k] += R_WC[j, i] * d.z_W[k, j]
        k = int(m.parent[k])
    for i in range(3):
        s3[2, i] = d.a_W[b, i]
    add_cross_diff(d.alpha_W, b, s3, 1, d.p_WB, b, s3, 2)
    add_wwr(d.w_W, b, s3, 1, d.p_WB, b, s3, 2)
    for i in range(3):
        d.Jdotv_T[i] = d.Jdotv_T[3 + i] = d.Jdotv_C[i] = d.Jdotv_C[3 + i] = 0.0
        for j in range(3):
            d.Jdotv_T[i] += m.R_WT[j, i] * s3[2, j]
            d.Jdotv_T[3 + i] += m.R_WT[j, i] * d.alpha_W[b, j]
            d.Jdotv_C[i] += R_WC[j, i] * s3[2, j]
            d.Jdotv_C[3 + i] += R_WC[j, i] * d.alpha_W[b, j]
