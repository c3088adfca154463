"""``drake-hfp model-info`` for any arm: its chain, limits, efforts, masses, rotor inertia and tool frames.

The PUMA keeps :func:`drake_hfp.robots.puma560.model.model_info` (its output is unchanged);
:func:`arm_info` describes an arm loaded by :func:`drake_hfp.robots.loading.add_user_arm`
and says what the model does not give.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hfp.robots.arm import Arm

__all__ = ["arm_info", "describe_robot", "describe_robot_file"]


def _vec(v, precision: int = 5) -> str:
    return np.array2string(np.round(np.asarray(v, dtype=float), 9) + 0.0, precision=precision, suppress_small=True)


def _joint_line(d) -> str:
    effort = f"tau<={d.effort:7.1f} ({d.effort_source})" if d.effort is not None else "tau: none in the model"
    rotor = (
        f"Jm*G^2 = {d.rotor_inertia:.3g} x {d.gear_ratio:.4g}^2"
        if d.rotor_inertia is not None
        else "rotor inertia: none in the model"
    )
    return f"  {d.name}: [{d.lower:+.4f}, {d.upper:+.4f}]  v<={d.velocity:.2f}  {effort}  {rotor}" + (
        f"  damping {d.damping:.3g}" if d.damping else ""
    )


def _body_lines(arm: Arm, instance, title: str) -> list[str]:
    plant = arm.plant
    lines, total, massless = [title], 0.0, []
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        m = body.default_mass()
        total += m
        if not m > 0:
            massless.append(body.name())
        lines.append(f"  {body.name():24s} {m:8.4f}")
    lines.append(f"  {'total':24s} {total:8.4f}")
    if massless:
        lines.append(f"  no mass or inertia in the model: {', '.join(massless)}")
    return lines


def _missing(arm: Arm) -> list[str]:
    data = arm.joint_data
    out = []
    for what, names in (
        ("effort limit", [d.name for d in data if d.effort is None]),
        ("rotor inertia", [d.name for d in data if d.rotor_inertia is None]),
    ):
        if names:
            out.append(f"  {what}: {'all joints' if len(names) == len(data) else ', '.join(names)}")
    return ["not in the model:"] + out if out else ["not in the model: nothing (limits, efforts, rotor inertia given)"]


def arm_info(arm: Arm) -> str:
    """A readable summary of a (finalised) arm's joints, limits, masses and tool frames."""
    plant = arm.plant
    context = plant.CreateDefaultContext()
    lines = [
        f"{arm.name}: base {arm.base.name()} welded to the world at the origin, flange {arm.flange.name()}",
        "",
        (
            f"arm joints ({arm.num_joints}, base to flange; position limits rad, velocity rad/s, effort N m,"
            " rotor inertia kg m^2, gear ratio):"
        ),
    ]
    lines += [_joint_line(d) for d in arm.joint_data]
    lines.append(
        "locked joints (welded at their default position): " + (", ".join(arm.locked) if arm.locked else "none")
    )
    lines.append("")
    lines += _body_lines(arm, arm.instance, "bodies of the model (mass kg):")
    if arm.tool_instance != arm.instance:
        lines += _body_lines(arm, arm.tool_instance, "F/T sensor body and tool (drake_hfp, mass kg):")
    lines.append("")
    lines += _missing(arm)
    lines.append("")
    for frame in (arm.ft_sensor, arm.tool_tip):
        X = plant.CalcRelativeTransform(context, arm.flange, frame)
        rpy = np.degrees(RollPitchYaw(X.rotation()).vector())
        lines.append(
            f"frame {frame.name():10s} in the flange {arm.flange.name()}: p = {_vec(X.translation())} m, "
            f"rpy = {_vec(rpy, 3)} deg"
        )
    lines.append("tool_tip: origin at the ball centre, z = approach direction out of the tool (= the flange's +z)")
    X_BC = plant.CalcRelativeTransform(context, arm.base, arm.tool_tip)
    lines.append(f"tool_tip in the base at the default joint angles: p = {_vec(X_BC.translation())} m")
    return "\n".join(lines)


def describe_robot(config) -> str:
    """model-info's text for a ``robot:`` section: the PUMA's as today, any other arm's by :func:`arm_info`."""
    from drake_hfp.robots.config import Puma560
    from drake_hfp.robots.loading import make_arm_plant

    if isinstance(config, Puma560):
        from drake_hfp.robots.puma560.model import make_robot_plant, model_info

        return model_info(make_robot_plant())
    return arm_info(make_arm_plant(config))


def describe_robot_file(path, *, scenario: bool) -> str:
    """model-info's text for the ``robot:`` section of a robot file or (``scenario``) a scenario file.

    Raises:
        ScenarioError: naming the file and the field, for a bad section or a
            model that does not load (``FILE: robot.base: ...``).
    """
    from drake_hfp.common.errors import ModelError, ScenarioError
    from drake_hfp.robots.config import load_robot_section

    config = load_robot_section(path, other_keys=scenario)
    try:
        return describe_robot(config)
    except ModelError as error:
        raise ScenarioError(f"{path}: {error}") from error
