"""The kernel's model and data: two flat arrays, their fields (KernelModel, KernelData), and named views of them
without copies."""

import collections

import numba
import numpy as np

__all__ = [
    "KernelModel",
    "KernelData",
    "model_shapes",
    "data_shapes",
    "pack_model",
    "make_data",
    "model_views",
    "data_views",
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
