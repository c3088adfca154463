"""A contact loss that cannot run away: the tool hybrid's loss test, its bounded search and hold.

docs/contact_loss.md derives what the wrist sensor reads once the ball has left the surface and
why the loss is tested on this estimate. The pieces, used by the compiled step
(:mod:`drake_hfp.control.contact_loss`, ``update_contact_loss`` and the functions beside it):

* :func:`tool_load` — mass m and centre of mass r of everything beyond the sensor weld, from the
  controller's own robot model (never the simulation's plant).
* :func:`inertial_force_into` — the tool's own inertial force m a_cm predicted from the commanded
  acceleration. The gravity-compensated sensor reads f = f_env − m a_cm, so f_env ≈ f + m a_cm.
* :func:`low_pass_into` — the first-order filter of that contact-force estimate (vector, so the
  noise averages out before the magnitude is taken).
* :func:`count_weak` — the up/down count of weak samples that declares the loss.
* :func:`search_advance` — the search's distance along the approach axis: it moves at the
  approach speed to ``search_distance`` (or back to −``search_distance`` while no push is asked
  for: a lift-off), then stays: the tool holds there.
"""

import numpy as np
from pydrake.multibody.tree import SpatialInertia

__all__ = ["tool_load", "tool_inertia"]


def tool_load(model) -> tuple[float, np.ndarray]:
    """(m, r_C): mass of the bodies beyond the sensor weld (sensor body + tool), kg, and their centre of
    mass from the tool frame C, expressed in C, m — from a controller's own model (mass errors included).

    Args:
        model: a :class:`~drake_hfp.systems.controllers.base.ControllerModel`.
    """
    from drake_hfp.robots.arm import bodies_beyond as _bodies_beyond

    plant, robot, context = model.plant, model.robot, model.context
    mass, moment = 0.0, np.zeros(3)
    for body in _bodies_beyond(plant, robot.ft_sensor_weld):
        M = body.CalcSpatialInertiaInBodyFrame(context)
        X_CB = plant.CalcRelativeTransform(context, robot.tool_tip, body.body_frame())
        mass += M.get_mass()
        moment += M.get_mass() * (X_CB @ np.asarray(M.get_com(), dtype=float))
    return mass, (moment / mass if mass > 0 else np.zeros(3))


def tool_inertia(model) -> np.ndarray:
    """I_cm: the 3×3 rotational inertia of the bodies beyond the sensor weld about their common centre of
    mass, expressed in the tool frame C, kg m² — from a controller's own model, as :func:`tool_load`.

    Each body's spatial inertia is re-expressed in C and shifted to C, the sum shifted to its centre of
    mass (Drake's ``SpatialInertia`` ``ReExpress``, ``Shift`` and ``+=``).
    """
    from drake_hfp.robots.arm import bodies_beyond as _bodies_beyond

    plant, robot, context = model.plant, model.robot, model.context
    total = SpatialInertia.Zero()
    for body in _bodies_beyond(plant, robot.ft_sensor_weld):
        X_CB = plant.CalcRelativeTransform(context, robot.tool_tip, body.body_frame())
        total += body.CalcSpatialInertiaInBodyFrame(context).ReExpress(X_CB.rotation()).Shift(-X_CB.translation())
    if total.get_mass() <= 0:
        return np.zeros((3, 3))
    return total.Shift(total.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
