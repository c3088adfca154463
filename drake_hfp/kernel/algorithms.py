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

import numba

from drake_hfp.kernel.dynamics import gravity_forces_views, inverse_dynamics_views, mass_matrix_views
from drake_hfp.kernel.kinematics import forward_kinematics_views, frame_kinematics_views, update_kinematics_views
from drake_hfp.kernel.model import data_views, model_views

__all__ = [
    "forward_kinematics",
    "update_kinematics",
    "frame_kinematics",
    "update_tool_kinematics",
    "inverse_dynamics",
    "mass_matrix",
    "gravity_forces",
    "bias_term",
    "rnea",
]


# --- the entry points on the flat arrays ------------------------------------------------------


@numba.njit(cache=True)
def forward_kinematics(model, data, q):
    """Poses of the bodies, joint axes and origins, centres of mass and inertias at q."""
    forward_kinematics_views(model_views(model), data_views(model, data), q)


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
    return mass_matrix_views(model_views(model), data_views(model, data))


@numba.njit(cache=True)
def gravity_forces(model, data):
    """τ_g(q) at the state of update_kinematics; returns the view of τ_g."""
    return gravity_forces_views(model_views(model), data_views(model, data))
