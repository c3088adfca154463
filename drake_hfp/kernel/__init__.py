"""A compiled kinematics and dynamics kernel (numba), built from a MultibodyPlant.

:func:`kernel_model_from_plant` reads the constant model from the plant,
:func:`make_data` allocates the workspace once, and the free functions of
:mod:`drake_hfp.kernel.algorithms` compute per step without allocating.
"""
