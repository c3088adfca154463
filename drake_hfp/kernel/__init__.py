"""A compiled kinematics and dynamics kernel (numba), built from a MultibodyPlant.

:func:`kernel_model_from_plant` reads the constant model from the plant,
:func:`make_data` allocates the workspace once, and the free functions of
:mod:`drake_hfp.kernel.algorithms` compute per step without allocating.
"""

from drake_hfp.kernel.algorithms import (
    KernelData,
    KernelModel,
    bias_term,
    data_views,
    forward_kinematics,
    frame_kinematics,
    frame_kinematics_views,
    gravity_forces,
    inverse_dynamics,
    inverse_dynamics_views,
    make_data,
    mass_matrix,
    model_views,
    pack_model,
    rnea,
    update_kinematics,
    update_kinematics_views,
    update_tool_kinematics,
)
from drake_hfp.kernel.from_plant import kernel_model_from_plant

__all__ = [
    "KernelModel",
    "KernelData",
    "kernel_model_from_plant",
    "pack_model",
    "make_data",
    "model_views",
    "data_views",
    "update_kinematics",
    "update_tool_kinematics",
    "update_kinematics_views",
    "frame_kinematics_views",
    "inverse_dynamics_views",
    "forward_kinematics",
    "frame_kinematics",
    "inverse_dynamics",
    "mass_matrix",
    "gravity_forces",
    "bias_term",
    "rnea",
]
