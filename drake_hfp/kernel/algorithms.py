"""Compiled kinematics and dynamics of a serial robot: free functions over a constant model.

Pinocchio's shape: a constant model (built once from a MultibodyPlant by
:func:`drake_hfp.kernel.kernel_model_from_plant`), a reusable workspace
(:func:`make_data`), and free functions that read the model, write the
workspace and allocate nothing::

    update_kinematics(model, data, q, v)     # poses, twists, bias accelerations; then
    frame_kinematics(model, data)            # pose of C in T, Jacobians and J̇q̇ in T and in C
    update_tool_kinematics(model, data, q, v)  # the two above in one call
    inverse_dynamics(model, data, qdd)       # τ = D q̈ + C q̇ − τ_g (+ joint damping)
    mass_matrix(model, data)                 # D(q) (CRBA), rotor inertia included
    gravity_forces(model, data)              # τ_g(q)
    bias_term(model, data)                   # C(q, q̇) q̇
    rnea(model, data, q, v, a)               # update_kinematics + inverse_dynamics

``model`` and ``data`` are each ONE flat float64 array (numba unboxes an array
argument in well under a µs, a tuple of forty arrays in tens of µs); inside
compiled code :func:`model_views` and :func:`data_views` give them as named
views (:class:`KernelModel`, :class:`KernelData`), and the results are read
from those views (``data_views(model, data).J_C``). Plain arrays in, plain
arrays out, so that a compiled control step can call these functions (or the
``*_views`` ones on the views: :func:`update_kinematics_views`,
:func:`frame_kinematics_views`, :func:`inverse_dynamics_views`). numpy and numba only, no Drake.

Every vector is in the world frame W unless its name says otherwise. Body k is
the child of joint k, a revolute joint (kernel order = the plant's velocity
order); bodies welded to it are merged into its inertia. The equation of
motion is eq. 3.1.1 with Drake's signs (see
:mod:`drake_hfp.systems.controllers.base`): D q̈ + C q̇ = τ_g + τ + Jᵀ F.
"""

import collections

import numba
import numpy as np

__all__ = [
    "KernelModel",
    "KernelData",
    "pack_model",
    "make_data",
    "model_views",
    "data_views",
    "forward_kinematics",
    "update_kinematics",
    "frame_kinematics",
    "update_tool_kinematics",
    "update_kinematics_views",
    "frame_kinematics_views",
    "inverse_dynamics_views",
    "inverse_dynamics",
    "mass_matrix",
    "gravity_forces",
    "bias_term",
    "rnea",
]

KernelModel = collections.namedtuple(
    "KernelModel",
    [
        "tool_body",  # int: kernel body the tool frame C is fixed to
        "parent",  # (n,): kernel index of the parent body (stored as float), −1 for the fixed base
        "R_PF",
        "p_PF",  # (n,3,3), (n,3): joint frame F in the parent body frame (in W for −1)
        "axis_F",  # (n,3): unit joint axis in F (= in M)
        "R_MB",
        "p_MB",  # (n,3,3), (n,3): child body frame B in the joint's child frame M
        "mass",
        "com_B",  # (n,), (n,3): mass and centre of mass in B (welded bodies merged)
        "I_com_B",  # (n,3,3): rotational inertia about the centre of mass, in B
        "reflected_inertia",  # (n,): rotor inertia × gear ratio², added to D's diagonal
        "damping",  # (n,): joint viscous damping, N·m·s/rad
        "gravity_W",  # (3,): gravity acceleration in W (zeros when disabled)
        "R_BC",
        "p_BC",  # (3,3), (3,): C in the frame of body tool_body
        "R_WT",
        "p_WT",  # (3,3), (3,): the task frame T in W (fixed)
    ],
)

KernelData = collections.namedtuple(
    "KernelData",
    [
        "q",
        "v",
        "zeros",  # (n,) the state of update_kinematics, and zeros (q̈ of the bias term)
        # update_kinematics, per body k
        "R_WB",
        "p_WB",  # pose of body k
        "z_W",
        "o_W",  # joint k's axis and origin
        "w_W",
        "v_W",  # angular velocity, velocity of the body origin
        "alpha_W",
        "a_W",  # bias (q̈ = 0) angular acceleration and acceleration of the origin
        "com_W",
        "I_com_W",  # centre of mass and rotational inertia about it
        # inverse_dynamics scratch: accelerations with q̈ and gravity, net then joint wrenches (about o_k)
        "acc_alpha",
        "acc_a",
        "f_W",
        "t_W",
        # mass_matrix / gravity_forces scratch: composite inertia of each subtree
        "c_mass",
        "c_com",
        "c_I",
        "s3",
        "s33",  # (8,3), (2,3,3) scratch vectors and matrices
        # results
        "R_WC",
        "p_WC",  # pose of C in W
        "R_TC",
        "p_TC",  # pose of C in T
        "J_T",
        "J_C",  # (6,n) twist (v; ω) of C in T, expressed in T / in C
        "Jdotv_T",
        "Jdotv_C",  # (6,) Drake's bias acceleration (a; α) of C in T, expressed in T / in C
        "tau",
        "M",
        "tau_g",  # (n,), (n,n), (n,)
    ],
)


def model_shapes(n: int) -> dict:
    """Shape of each KernelModel field after the header (n, tool_body), in buffer order."""
    shapes = {
        "parent": (n,),
        "R_PF": (n, 3, 3),
        "p_PF": (n, 3),
        "axis_F": (n, 3),
        "R_MB": (n, 3, 3),
        "p_MB": (n, 3),
        "mass": (n,),
        "com_B": (n, 3),
        "I_com_B": (n, 3, 3),
        "reflected_inertia": (n,),
        "damping": (n,),
        "gravity_W": (3,),
        "R_BC": (3, 3),
        "p_BC": (3,),
        "R_WT": (3, 3),
        "p_WT": (3,),
    }
    assert list(shapes) == list(KernelModel._fields[1:])
    return shapes


def data_shapes(n: int) -> dict:
    """Shape of each KernelData field, in buffer order."""
    shapes = {name: (n, 3) for name in KernelData._fields}
    shapes.update(
        {
            "q": (n,),
            "v": (n,),
            "zeros": (n,),
            "R_WB": (n, 3, 3),
            "I_com_W": (n, 3, 3),
            "c_mass": (n,),
            "c_I": (n, 3, 3),
            "s3": (8, 3),
            "s33": (2, 3, 3),
            "R_WC": (3, 3),
            "p_WC": (3,),
            "R_TC": (3, 3),
            "p_TC": (3,),
            "J_T": (6, n),
            "J_C": (6, n),
            "Jdotv_T": (6,),
            "Jdotv_C": (6,),
            "tau": (n,),
            "M": (n, n),
            "tau_g": (n,),
        }
    )
    return shapes


def pack_model(tool_body: int, **fields) -> np.ndarray:
    """The flat model array: [n, tool_body, then every KernelModel field in order, row-major]."""
    n = len(fields["parent"])
    parts = [np.array([n, tool_body], dtype=float)]
    for name, shape in model_shapes(n).items():
        value = np.asarray(fields[name], dtype=float)
        if value.shape != shape:
            raise ValueError(f"kernel model field {name}: shape {value.shape}, expected {shape}")
        parts.append(value.ravel())
    return np.concatenate(parts)


def make_data(model: np.ndarray) -> np.ndarray:
    """The workspace of ``model``: one zeroed array holding every KernelData field, allocated once."""
    n = int(model[0])
    return np.zeros(sum(int(np.prod(s)) for s in data_shapes(n).values()))


# --- named views of the flat arrays (no copies) -------------------------------------------------


@numba.njit(cache=True, inline="always")
def _vec(buf, o, n):
    return buf[o : o + n], o + n


@numba.njit(cache=True, inline="always")
def _mat(buf, o, r, c):
    return buf[o : o + r * c].reshape((r, c)), o + r * c


@numba.njit(cache=True, inline="always")
def _mats(buf, o, n, r, c):
    return buf[o : o + n * r * c].reshape((n, r, c)), o + n * r * c


@numba.njit(cache=True, inline="always")
def model_views(model):
    """The flat model as a KernelModel of views (the order of :func:`pack_model`)."""
    n = int(model[0])
    o = 2
    parent, o = _vec(model, o, n)
    R_PF, o = _mats(model, o, n, 3, 3)
    p_PF, o = _mat(model, o, n, 3)
    axis_F, o = _mat(model, o, n, 3)
    R_MB, o = _mats(model, o, n, 3, 3)
    p_MB, o = _mat(model, o, n, 3)
    mass, o = _vec(model, o, n)
    com_B, o = _mat(model, o, n, 3)
    I_com_B, o = _mats(model, o, n, 3, 3)
    reflected, o = _vec(model, o, n)
    damping, o = _vec(model, o, n)
    gravity, o = _vec(model, o, 3)
    R_BC, o = _mat(model, o, 3, 3)
    p_BC, o = _vec(model, o, 3)
    R_WT, o = _mat(model, o, 3, 3)
    p_WT, o = _vec(model, o, 3)
    return KernelModel(
        int(model[1]),
        parent,
        R_PF,
        p_PF,
        axis_F,
        R_MB,
        p_MB,
        mass,
        com_B,
        I_com_B,
        reflected,
        damping,
        gravity,
        R_BC,
        p_BC,
        R_WT,
        p_WT,
    )


@numba.njit(cache=True, inline="always")
def data_views(model, data):
    """The flat workspace as a KernelData of views (the order of KernelData's fields)."""
    n = int(model[0])
    o = 0
    q, o = _vec(data, o, n)
    v, o = _vec(data, o, n)
    zeros, o = _vec(data, o, n)
    R_WB, o = _mats(data, o, n, 3, 3)
    p_WB, o = _mat(data, o, n, 3)
    z_W, o = _mat(data, o, n, 3)
    o_W, o = _mat(data, o, n, 3)
    w_W, o = _mat(data, o, n, 3)
    v_W, o = _mat(data, o, n, 3)
    alpha_W, o = _mat(data, o, n, 3)
    a_W, o = _mat(data, o, n, 3)
    com_W, o = _mat(data, o, n, 3)
    I_com_W, o = _mats(data, o, n, 3, 3)
    acc_alpha, o = _mat(data, o, n, 3)
    acc_a, o = _mat(data, o, n, 3)
    f_W, o = _mat(data, o, n, 3)
    t_W, o = _mat(data, o, n, 3)
    c_mass, o = _vec(data, o, n)
    c_com, o = _mat(data, o, n, 3)
    c_I, o = _mats(data, o, n, 3, 3)
    s3, o = _mat(data, o, 8, 3)
    s33, o = _mats(data, o, 2, 3, 3)
    R_WC, o = _mat(data, o, 3, 3)
    p_WC, o = _vec(data, o, 3)
    R_TC, o = _mat(data, o, 3, 3)
    p_TC, o = _vec(data, o, 3)
    J_T, o = _mat(data, o, 6, n)
    J_C, o = _mat(data, o, 6, n)
    Jdotv_T, o = _vec(data, o, 6)
    Jdotv_C, o = _vec(data, o, 6)
    tau, o = _vec(data, o, n)
    M, o = _mat(data, o, n, n)
    tau_g, o = _vec(data, o, n)
    return KernelData(
        q,
        v,
        zeros,
        R_WB,
        p_WB,
        z_W,
        o_W,
        w_W,
        v_W,
        alpha_W,
        a_W,
        com_W,
        I_com_W,
        acc_alpha,
        acc_a,
        f_W,
        t_W,
        c_mass,
        c_com,
        c_I,
        s3,
        s33,
        R_WC,
        p_WC,
        R_TC,
        p_TC,
        J_T,
        J_C,
        Jdotv_T,
        Jdotv_C,
        tau,
        M,
        tau_g,
    )


# --- the entry points on the flat arrays ------------------------------------------------------


@numba.njit(cache=True)
def forward_kinematics(model, data, q):
    """Poses of the bodies, joint axes and origins, centres of mass and inertias at q."""
    _forward_kinematics(model_views(model), data_views(model, data), q)


@numba.njit(cache=True)
def update_kinematics(model, data, q, v):
    """Poses, twists and bias accelerations of every body at (q, q̇); the other calls read them."""
    update_kinematics_views(model_views(model), data_views(model, data), q, v)


@numba.njit(cache=True)
def update_tool_kinematics(model, data, q, v):
    """update_kinematics, then frame_kinematics: what a tool- or task-space controller reads, in one call."""
    m, d = model_views(model), data_views(model, data)
    update_kinematics_views(m, d, q, v)
    frame_kinematics_views(m, d)


@numba.njit(cache=True)
def frame_kinematics(model, data):
    """Pose of C in T; Jacobian and bias acceleration of C, in T and in C (after update_kinematics)."""
    frame_kinematics_views(model_views(model), data_views(model, data))


@numba.njit(cache=True)
def inverse_dynamics(model, data, qdd, applied=True):
    """τ = D q̈ + C q̇ − τ_g (+ damping·q̇) at the state of update_kinematics; returns the view of τ."""
    return inverse_dynamics_views(model_views(model), data_views(model, data), qdd, applied)


@numba.njit(cache=True)
def rnea(model, data, q, v, a):
    """τ = D q̈ + C q̇ − τ_g (+ damping·q̇) at (q, q̇, q̈ = a), Pinocchio's ``rnea``; returns the view of τ."""
    m, d = model_views(model), data_views(model, data)
    update_kinematics_views(m, d, q, v)
    return inverse_dynamics_views(m, d, a, True)


@numba.njit(cache=True)
def bias_term(model, data):
    """C(q, q̇) q̇ (Drake's CalcBiasTerm) at the state of update_kinematics; returns the view of τ."""
    d = data_views(model, data)
    return inverse_dynamics_views(model_views(model), d, d.zeros, False)


@numba.njit(cache=True)
def mass_matrix(model, data):
    """D(q), rotor inertia included, at the state of update_kinematics; returns the view of D."""
    return _mass_matrix(model_views(model), data_views(model, data))


@numba.njit(cache=True)
def gravity_forces(model, data):
    """τ_g(q) at the state of update_kinematics; returns the view of τ_g."""
    return _gravity_forces(model_views(model), data_views(model, data))


# --- small helpers on stacked arrays (row or matrix i of an (n,3) / (n,3,3) array) ---------------
# They index the stacked arrays directly: a view per row would cost a reference count each.


@numba.njit(cache=True)
def _mm(A, a, B, b, C, c):
    """C[c] = A[a] · B[b]."""
    for i in range(3):
        x0, x1, x2 = A[a, i, 0], A[a, i, 1], A[a, i, 2]
        for j in range(3):
            C[c, i, j] = x0 * B[b, 0, j] + x1 * B[b, 1, j] + x2 * B[b, 2, j]


@numba.njit(cache=True)
def _mv(A, a, x, i, y, j):
    """y[j] = A[a] · x[i]."""
    x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
    for r in range(3):
        y[j, r] = A[a, r, 0] * x0 + A[a, r, 1] * x1 + A[a, r, 2] * x2


@numba.njit(cache=True)
def _add_cross_diff(a, ia, p, ip, o, io, out, k):
    """out[k] += a[ia] × (p[ip] − o[io])."""
    d0, d1, d2 = p[ip, 0] - o[io, 0], p[ip, 1] - o[io, 1], p[ip, 2] - o[io, 2]
    out[k, 0] += a[ia, 1] * d2 - a[ia, 2] * d1
    out[k, 1] += a[ia, 2] * d0 - a[ia, 0] * d2
    out[k, 2] += a[ia, 0] * d1 - a[ia, 1] * d0


@numba.njit(cache=True)
def _add_scaled_cross(a, ia, b, ib, s, out, k):
    """out[k] += s (a[ia] × b[ib])."""
    out[k, 0] += s * (a[ia, 1] * b[ib, 2] - a[ia, 2] * b[ib, 1])
    out[k, 1] += s * (a[ia, 2] * b[ib, 0] - a[ia, 0] * b[ib, 2])
    out[k, 2] += s * (a[ia, 0] * b[ib, 1] - a[ia, 1] * b[ib, 0])


@numba.njit(cache=True)
def _add_wwr(w, iw, p, ip, o, io, out, k):
    """out[k] += w × (w × (p[ip] − o[io])), w = w[iw]: the centripetal acceleration of p about o."""
    w0, w1, w2 = w[iw, 0], w[iw, 1], w[iw, 2]
    d0, d1, d2 = p[ip, 0] - o[io, 0], p[ip, 1] - o[io, 1], p[ip, 2] - o[io, 2]
    c0, c1, c2 = w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0
    out[k, 0] += w1 * c2 - w2 * c1
    out[k, 1] += w2 * c0 - w0 * c2
    out[k, 2] += w0 * c1 - w1 * c0


@numba.njit(cache=True)
def _add_moment(p, ip, o, io, f, i_f, out, k):
    """out[k] += (p[ip] − o[io]) × f[i_f]: the moment about o of a force f acting at p."""
    d0, d1, d2 = p[ip, 0] - o[io, 0], p[ip, 1] - o[io, 1], p[ip, 2] - o[io, 2]
    out[k, 0] += d1 * f[i_f, 2] - d2 * f[i_f, 1]
    out[k, 1] += d2 * f[i_f, 0] - d0 * f[i_f, 2]
    out[k, 2] += d0 * f[i_f, 1] - d1 * f[i_f, 0]


@numba.njit(cache=True)
def _rotation_about_axis(axis, k, angle, R, r):
    """R[r] = Rot(axis[k], angle) (Rodrigues), axis[k] a unit vector."""
    s, c = np.sin(angle), np.cos(angle)
    t = 1.0 - c
    x, y, z = axis[k, 0], axis[k, 1], axis[k, 2]
    R[r, 0, 0], R[r, 0, 1], R[r, 0, 2] = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    R[r, 1, 0], R[r, 1, 1], R[r, 1, 2] = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    R[r, 2, 0], R[r, 2, 1], R[r, 2, 2] = t * x * z - s * y, t * y * z + s * x, c + t * z * z


# --- kinematics -------------------------------------------------------------------------------


@numba.njit(cache=True)
def _forward_kinematics(m, d, q):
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
            _mm(d.R_WB, p, m.R_PF, k, S, 0)
            _mv(d.R_WB, p, m.p_PF, k, d.o_W, k)
            for i in range(3):
                d.o_W[k, i] += d.p_WB[p, i]
        _mv(S, 0, m.axis_F, k, d.z_W, k)
        _rotation_about_axis(m.axis_F, k, q[k], d.R_WB, k)  # R_FM, then R_WM = R_WF R_FM in S[1]
        _mm(S, 0, d.R_WB, k, S, 1)
        _mm(S, 1, m.R_MB, k, d.R_WB, k)
        _mv(S, 1, m.p_MB, k, d.p_WB, k)
        _mv(d.R_WB, k, m.com_B, k, d.com_W, k)
        for i in range(3):
            d.p_WB[k, i] += d.o_W[k, i]
            d.com_W[k, i] += d.p_WB[k, i]
        _mm(d.R_WB, k, m.I_com_B, k, S, 0)  # R I, then (R I) Rᵀ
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
            _add_cross_diff(d.w_W, p, d.o_W, k, d.p_WB, p, d.v_W, k)
            _add_cross_diff(d.alpha_W, p, d.o_W, k, d.p_WB, p, d.a_W, k)
            _add_wwr(d.w_W, p, d.o_W, k, d.p_WB, p, d.a_W, k)
            _add_scaled_cross(d.w_W, p, d.z_W, k, v[k], d.alpha_W, k)  # α_k = α_P + ω_P × z q̇
        _add_cross_diff(d.w_W, k, d.p_WB, k, d.o_W, k, d.v_W, k)
        _add_cross_diff(d.alpha_W, k, d.p_WB, k, d.o_W, k, d.a_W, k)
        _add_wwr(d.w_W, k, d.p_WB, k, d.o_W, k, d.a_W, k)


@numba.njit(cache=True)
def update_kinematics_views(m, d, q, v):
    """Poses, twists and bias accelerations of every body at (q, q̇)."""
    for i in range(q.shape[0]):
        d.q[i] = q[i]
        d.v[i] = v[i]
    _forward_kinematics(m, d, q)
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
        _add_cross_diff(d.z_W, k, s3, 1, d.o_W, k, s3, 2)  # z_k × (p_WC − o_k)
        for i in range(3):
            for j in range(3):
                d.J_T[i, k] += m.R_WT[j, i] * s3[2, j]
                d.J_T[3 + i, k] += m.R_WT[j, i] * d.z_W[k, j]
                d.J_C[i, k] += R_WC[j, i] * s3[2, j]
                d.J_C[3 + i, k] += R_WC[j, i] * d.z_W[k, j]
        k = int(m.parent[k])
    for i in range(3):
        s3[2, i] = d.a_W[b, i]
    _add_cross_diff(d.alpha_W, b, s3, 1, d.p_WB, b, s3, 2)
    _add_wwr(d.w_W, b, s3, 1, d.p_WB, b, s3, 2)
    for i in range(3):
        d.Jdotv_T[i] = d.Jdotv_T[3 + i] = d.Jdotv_C[i] = d.Jdotv_C[3 + i] = 0.0
        for j in range(3):
            d.Jdotv_T[i] += m.R_WT[j, i] * s3[2, j]
            d.Jdotv_T[3 + i] += m.R_WT[j, i] * d.alpha_W[b, j]
            d.Jdotv_C[i] += R_WC[j, i] * s3[2, j]
            d.Jdotv_C[3 + i] += R_WC[j, i] * d.alpha_W[b, j]


# --- dynamics ---------------------------------------------------------------------------------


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
            _add_scaled_cross(d.w_W, p, d.z_W, k, d.v[k], al, k)  # + ω_P × z q̇
            _add_cross_diff(al, p, d.o_W, k, d.p_WB, p, a, k)
            _add_wwr(d.w_W, p, d.o_W, k, d.p_WB, p, a, k)
        _add_cross_diff(al, k, d.p_WB, k, d.o_W, k, a, k)
        _add_wwr(d.w_W, k, d.p_WB, k, d.o_W, k, a, k)
    for k in range(n):  # net wrench on each body: f = m a_com, torque about o_k
        for i in range(3):
            f[k, i] = a[k, i]
        _add_cross_diff(al, k, d.com_W, k, d.p_WB, k, f, k)
        _add_wwr(d.w_W, k, d.com_W, k, d.p_WB, k, f, k)
        for i in range(3):
            f[k, i] *= m.mass[k]
        _mv(d.I_com_W, k, al, k, t, k)
        _mv(d.I_com_W, k, d.w_W, k, d.s3, 0)  # I ω, then t += ω × I ω
        _add_scaled_cross(d.w_W, k, d.s3, 0, 1.0, t, k)
        _add_moment(d.com_W, k, d.o_W, k, f, k, t, k)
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
            _add_moment(d.o_W, k, d.o_W, p, f, k, t, p)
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
def _mass_matrix(m, d):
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
        _add_cross_diff(d.z_W, j, d.c_com, j, d.o_W, j, s3, 5)
        for r in range(3):
            s3[5, r] *= d.c_mass[j]
        _mv(d.c_I, j, d.z_W, j, s3, 6)
        i = j
        while i >= 0:
            for r in range(3):
                s3[7, r] = s3[6, r]
            _add_moment(d.c_com, j, d.o_W, i, s3, 5, s3, 7)
            d.M[i, j] = d.z_W[i, 0] * s3[7, 0] + d.z_W[i, 1] * s3[7, 1] + d.z_W[i, 2] * s3[7, 2]
            d.M[j, i] = d.M[i, j]
            i = int(m.parent[i])
        d.M[j, j] += m.reflected_inertia[j]
    return d.M


@numba.njit(cache=True)
def _gravity_forces(m, d):
    """τ_g(q) = −G(q): the moment of each subtree's weight about its joint axis. Returns ``d.tau_g``."""
    _composite_inertias(m, d)
    s3 = d.s3
    for k in range(m.parent.shape[0]):
        for i in range(3):
            s3[5, i] = d.c_mass[k] * m.gravity_W[i]
            s3[6, i] = 0.0
        _add_moment(d.c_com, k, d.o_W, k, s3, 5, s3, 6)
        d.tau_g[k] = d.z_W[k, 0] * s3[6, 0] + d.z_W[k, 1] * s3[6, 1] + d.z_W[k, 2] * s3[6, 2]
    return d.tau_g
