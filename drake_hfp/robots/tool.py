"""The wrist F/T sensor body and the ball-tipped tool, as SDFormat text: one description for every arm.

``tools/make_puma560_sdf.py`` writes the PUMA's sensor and tool with
:func:`end_effector_links` (the PUMA's model file is generated from it), and
:func:`tool_model_sdf` wraps the same links in a model of their own that
:mod:`drake_hfp.robots.loading` welds to a user arm's flange. The shapes and
where their numbers come from: ``models/puma560/README.md`` ("Wrist F/T sensor
and tool").

Frames of the links (z along the tool, out of the arm):

* ``ft_sensor_body``: origin on the mounting face (the flange plane).
* ``ft_sensor``: the sensor's measuring point, on its axis at half its thickness.
* ``tool``: origin on the sensor's tool-side face.
* ``tool_tip``: the ball centre, ``tool.length`` beyond that face.
"""

import dataclasses
import math

from drake_hfp.common.checks import require_positive

ALUMINIUM = 2700.0  # kg/m^3
STEEL = 7850.0  # kg/m^3

# The tool's shapes (m): aluminium adapter disc, aluminium rod, steel ball. The tool's
# inertia is computed from them (the contact ball of a scenario's ``ball:`` does not
# change it, as for the PUMA's model file).
ADAPTER_RADIUS = 0.03
ADAPTER_LENGTH = 0.008
ROD_RADIUS = 0.008
STEEL_BALL_RADIUS = 0.01

GREY = "0.70 0.70 0.68 1"
DARK = "0.25 0.25 0.27 1"
RED = "0.80 0.15 0.10 1"


@dataclasses.dataclass
class FtSensorBodyConfig:
    """The F/T sensor's body: a cylinder on the flange (default: the PUMA's JR3-like 67M25)."""

    # Diameter / 2, m (> 0).
    radius: float = 0.0335
    # Thickness along the flange's z, m (> 0).
    length: float = 0.025
    # Mass, kg (> 0); None = a solid aluminium cylinder of this size (0.238 kg by default).
    mass: float | None = None

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        require_positive(self, ("radius", "length"))
        if self.mass is not None and not (math.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"mass must be > 0 kg; got {self.mass}")


@dataclasses.dataclass
class BallToolConfig:
    """The ball-tipped tool on the sensor (default: the PUMA's, 0.1106 kg, ball 38.75 mm out)."""

    # From the sensor's tool-side face to the ball centre (tool_tip), m (> adapter, 8 mm).
    length: float = 0.03875
    # Mass, kg (> 0); None = the aluminium adapter and rod and the steel ball at this length.
    mass: float | None = None

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not (math.isfinite(self.length) and self.length > ADAPTER_LENGTH):
            raise ValueError(f"length must be > {ADAPTER_LENGTH} m (the adapter disc); got {self.length}")
        if self.mass is not None and not (math.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"mass must be > 0 kg; got {self.mass}")


# ----------------------------------------------------------------------------
# SDFormat text (every float written so that it reads back exactly).


def num(value: float) -> str:
    """Shortest text that reads back as exactly the same float."""
    return repr(float(value))


def fmt(*values: float) -> str:
    return " ".join(num(v) for v in values)


def inertial(mass: float, com, moments) -> str:
    ixx, iyy, izz = moments
    return f"""      <inertial>
        <pose>{fmt(*com)} 0 0 0</pose>
        <mass>{num(mass)}</mass>
        <inertia>
          <ixx>{num(ixx)}</ixx><iyy>{num(iyy)}</iyy><izz>{num(izz)}</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz>
        </inertia>
      </inertial>
"""


def visual(name: str, pose, geometry: str, rgba: str) -> str:
    return f"""      <visual name="{name}">
        <pose>{fmt(*pose)}</pose>
        <geometry>{geometry}</geometry>
        <material><diffuse>{rgba}</diffuse></material>
      </visual>
"""


def cylinder(r: float, length: float) -> str:
    return f"<cylinder><radius>{num(r)}</radius><length>{num(length)}</length></cylinder>"


def sphere(r: float) -> str:
    return f"<sphere><radius>{num(r)}</radius></sphere>"


# ----------------------------------------------------------------------------
# Mass properties.


def cylinder_inertia_z(m: float, r: float, h: float) -> tuple[float, float, float]:
    """Principal inertia (Ixx, Iyy, Izz) of a solid cylinder along z about its centre."""
    ixx = m * (3 * r * r + h * h) / 12.0
    return ixx, ixx, 0.5 * m * r * r


def sensor_inertial(sensor: FtSensorBodyConfig) -> tuple[float, tuple[float, float, float]]:
    """Mass and principal inertia (about its centre, on the axis at mid-thickness) of the sensor body."""
    mass = ALUMINIUM * math.pi * sensor.radius**2 * sensor.length
    moments = cylinder_inertia_z(mass, sensor.radius, sensor.length)
    return _scaled(mass, moments, sensor.mass)


def tool_inertial(tool: BallToolConfig) -> tuple[float, float, tuple[float, float, float]]:
    """Mass, centre-of-mass z and principal inertia of adapter + rod + ball.

    The tool body frame is at the sensor's tool-side face, z along the tool. A
    given ``tool.mass`` scales the shapes' inertia (same mass distribution).
    """
    rod_len = tool.length - ADAPTER_LENGTH
    parts = []  # (mass, z of centre, (Ixx, Iyy, Izz) about own centre)
    m = ALUMINIUM * math.pi * ADAPTER_RADIUS**2 * ADAPTER_LENGTH
    parts.append((m, ADAPTER_LENGTH / 2, cylinder_inertia_z(m, ADAPTER_RADIUS, ADAPTER_LENGTH)))
    m = ALUMINIUM * math.pi * ROD_RADIUS**2 * rod_len
    parts.append((m, ADAPTER_LENGTH + rod_len / 2, cylinder_inertia_z(m, ROD_RADIUS, rod_len)))
    m = STEEL * 4.0 / 3.0 * math.pi * STEEL_BALL_RADIUS**3
    i = 0.4 * m * STEEL_BALL_RADIUS**2
    parts.append((m, tool.length, (i, i, i)))
    mass = sum(p[0] for p in parts)
    zc = sum(p[0] * p[1] for p in parts) / mass
    ixx = sum(p[2][0] + p[0] * (p[1] - zc) ** 2 for p in parts)
    izz = sum(p[2][2] for p in parts)
    mass, moments = _scaled(mass, (ixx, ixx, izz), tool.mass)
    return mass, zc, moments


def _scaled(mass: float, moments, wanted: float | None):
    if wanted is None:
        return mass, tuple(moments)
    return wanted, tuple(v * wanted / mass for v in moments)


# ----------------------------------------------------------------------------
# The links.


def _zero_or_num(value: float) -> str:
    return "0" if value == 0 else num(value)


def end_effector_links(
    sensor: FtSensorBodyConfig,
    tool: BallToolConfig,
    ball,
    *,
    mount_link: str | None = None,
    mount_frame: str | None = None,
) -> str:
    """SDFormat text of the links ``ft_sensor_body`` and ``tool``, their frames and joints.

    Args:
        sensor, tool: the sensor body and the tool.
        ball: the contact ball (:class:`drake_hfp.robots.puma560.model.ToolBallConfig`): radius
            and hydroelastic properties of the tool's only collision geometry.
        mount_link: within one model (the PUMA's file), the link the sensor is
            welded to by the joint ``ft_sensor_weld``; None leaves the weld to
            the caller (a model of its own, :func:`tool_model_sdf`).
        mount_frame: with ``mount_link``, the frame the sensor's mounting face sits on.
    """
    sensor.validate()
    tool.validate()
    ball.validate()
    sensor_mass, s_moments = sensor_inertial(sensor)
    tool_mass, tool_zc, t_moments = tool_inertial(tool)
    rod_len = tool.length - ADAPTER_LENGTH
    half = sensor.length / 2
    hint = ball.resolution_hint if ball.resolution_hint is not None else ball.radius
    tau = getattr(ball, "relaxation_time", None)
    relaxation = f"          <drake:relaxation_time>{num(tau)}</drake:relaxation_time>\n" if tau is not None else ""
    pose = f'      <pose relative_to="{mount_frame}">0 0 0 0 0 0</pose>\n' if mount_link else ""
    weld = (
        f"""    <joint name="ft_sensor_weld" type="fixed">
      <parent>{mount_link}</parent>
      <child>ft_sensor_body</child>
      <pose relative_to="ft_sensor">0 0 0 0 0 0</pose>
    </joint>
"""
        if mount_link
        else ""
    )
    return f"""    <link name="ft_sensor_body">
{pose}{inertial(sensor_mass, (0, 0, half), s_moments)}{visual("sensor", (0, 0, half, 0, 0, 0), cylinder(sensor.radius, sensor.length), DARK)}    </link>
    <frame name="ft_sensor" attached_to="ft_sensor_body">
      <pose>0 0 {num(half)} 0 0 0</pose>
    </frame>
{weld}    <link name="tool">
      <pose relative_to="ft_sensor_body">0 0 {num(sensor.length)} 0 0 0</pose>
{inertial(tool_mass, (0, 0, tool_zc), t_moments)}{visual("adapter", (0, 0, ADAPTER_LENGTH / 2, 0, 0, 0), cylinder(ADAPTER_RADIUS, ADAPTER_LENGTH), GREY)}{visual("rod", (0, 0, ADAPTER_LENGTH + rod_len / 2, 0, 0, 0), cylinder(ROD_RADIUS, rod_len), GREY)}{visual("ball", (0, 0, tool.length, 0, 0, 0), sphere(ball.radius), RED)}      <collision name="ball">
        <pose>0 0 {num(tool.length)} 0 0 0</pose>
        <geometry>{sphere(ball.radius)}</geometry>
        <drake:proximity_properties>
          <drake:compliant_hydroelastic/>
          <drake:hydroelastic_modulus>{num(ball.hydroelastic_modulus)}</drake:hydroelastic_modulus>
          <drake:hunt_crossley_dissipation>{num(ball.hunt_crossley_dissipation)}</drake:hunt_crossley_dissipation>
          <drake:mesh_resolution_hint>{num(hint)}</drake:mesh_resolution_hint>
          <drake:mu_dynamic>{_zero_or_num(ball.friction)}</drake:mu_dynamic>
          <drake:mu_static>{_zero_or_num(ball.friction)}</drake:mu_static>
{relaxation}        </drake:proximity_properties>
      </collision>
    </link>
    <joint name="tool_weld" type="fixed">
      <parent>ft_sensor_body</parent>
      <child>tool</child>
    </joint>
    <frame name="tool_tip" attached_to="tool">
      <pose>0 0 {num(tool.length)} 0 0 0</pose>
    </frame>
"""


TOOL_MODEL_NAME = "drake_hfp_tool"


def tool_model_sdf(sensor: FtSensorBodyConfig, tool: BallToolConfig, ball) -> str:
    """A model of its own (``drake_hfp_tool``) holding the sensor body and the tool, not yet welded."""
    return f"""<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="{TOOL_MODEL_NAME}">
{end_effector_links(sensor, tool, ball)}  </model>
</sdf>
"""
