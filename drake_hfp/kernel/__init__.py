"""A compiled kinematics and dynamics kernel (numba), built from a MultibodyPlant.

Shaped as Pinocchio's model and data: :func:`~drake_hfp.kernel.from_plant.kernel_model_from_plant` reads the
constant model from the plant, :func:`~drake_hfp.kernel.model.make_data` allocates the workspace once
(:mod:`~drake_hfp.kernel.model`: the flat arrays and their views), and the entry points of
:mod:`~drake_hfp.kernel.algorithms` compute per step without allocating, on the passes of
:mod:`~drake_hfp.kernel.kinematics` and :mod:`~drake_hfp.kernel.dynamics`.
"""
