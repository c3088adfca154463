"""Beyond the thesis, for surfaces the controller does not know: trace the task path, track a turning normal.

Two options of :class:`drake_hfp.systems.controllers.tool_hybrid.ToolHybrid`; docs/surface_following.md derives both.
Vectors are in the force frame F (the tool frame C when the force axis is tool z).

* :class:`SurfaceFollowingConfig` / :func:`follow_surface` — eq. 4.3.2 drives the unconstrained axes with
  the task path converted to the tool frame, h_des − h = R_TFᵀ(p_d − p). The part of p_d − p along the
  force axis is the path's height mismatch with the unknown surface; once the tool tilts, it leaks into
  tool x, y, and the ball settles where the tilted error balances, not on the user's path. Surface
  following replaces e_p = R_TFᵀ(p_d − p) by its projection along the approach axis u onto the plane
  normal to the force axis, e* = e − (e_z / u_z) u (all in F): e* has the task-plane components of
  p_d − p and none along the force axis, so only the task-plane error drives tool x and y, and the tool
  comes to rest on the path's projection along u onto the surface, whatever the path's height. The
  desired velocity ḣ_d and acceleration ḧ_d are projected the same way (ḧ* is the exact derivative of
  ḣ* while F turns at ω).
* :func:`update_normal_filter` / :func:`normal_rate` — the alignment loop of §4.3 turns tool z toward the
  sensed force, ν_tilt = Kp e_align − Kv ω; where the normal turns at ω_n (the ball sliding over a
  curved surface) it lags by Kv ω_n / Kp. The feed-forward estimates ω_n from the sensed force
  direction d (the push, −f/|f|, in T) with a critically damped second-order filter of bandwidth ω_f,
  d̈_f = ω_f² (d − d_f) − 2 ω_f ḋ_f, whose rate gives ω_n = d_f × ḋ_f / |d_f|², and the tilt loop
  becomes ν_tilt = Kp e_align + Kv (ω_n − ω). With a ball tip the sensed normal depends on where the
  ball centre is, not on how the tool turns about it, so the estimate is not fed back through the tilt.
  ω_n is faded in with the force (:func:`force_weight`) and, with friction, its roll part is scaled
  (:func:`roll_keep`).
"""

import dataclasses

import numpy as np

from drake_hfp.common.checks import unit_direction

__all__ = ["SurfaceFollowingConfig"]


@dataclasses.dataclass
class SurfaceFollowingConfig:
    """Surface following: the tool traces the path's projection along the approach axis onto the surface."""

    # Project the position error and the desired rates along the approach axis (after the impact switch).
    # On by default; false gives eq. 4.3.2 as the thesis writes it.
    enabled: bool = True
    # The approach axis u in the task frame T (normalised): the path is projected along it.
    axis: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    # Largest angle between the force axis and the approach axis the projection follows, ° (0, 89]:
    # beyond it 1/u_z becomes u_z / cos²(max_tilt_deg), which goes smoothly to 0 on a wall parallel to u
    # (no jump at u_z = 0, no blow-up).
    max_tilt_deg: float = 80.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        unit_direction(self, "axis")
        if not 0.0 < self.max_tilt_deg <= 89.0:
            raise ValueError(f"max_tilt_deg must be in (0, 89]; got {self.max_tilt_deg}")

    def unit_axis(self) -> np.ndarray:
        return unit_direction(self, "axis")
