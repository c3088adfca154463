"""drake_hfp: hybrid force/position control in the robot tool space, in Drake.

The pure-math modules (:mod:`drake_hfp.math.oat`, :mod:`drake_hfp.math.frames`,
:mod:`drake_hfp.robots.puma560.kinematics`) import numpy only; :mod:`drake_hfp.robots.puma560.model`
and the systems import pydrake.
"""

__version__ = "0.1.0"
