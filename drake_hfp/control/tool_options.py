"""Beyond the thesis (ch. 6 limits): friction, a force axis at an angle, a soft contact transition.

Options of :class:`drake_hfp.systems.controllers.tool_hybrid.ToolHybrid`; the friction
estimate is on by default, the force axis and the soft transition off (the
surface-following and feed-forward options of
:mod:`drake_hfp.control.surface_config` are on by default):

* :class:`FrictionEstimatorConfig` / :func:`normal_force_estimate` — on a
  surface with Coulomb friction the sensed force while sliding is
  f = N n − μN ŝ (ŝ the sliding direction), tilted by atan μ from the normal
  n. Aligning the tool with f then leaves it atan μ off the normal and the
  force loop regulates |f| = N √(1 + μ²) instead of N. The estimator removes
  the component of f along the sliding direction, the direction of the tool
  velocity (tangent to the surface while sliding). It learns the friction
  coefficient μ̂ while sliding (:func:`update_friction`), removes nothing while
  μ̂ stays under ``min_friction`` (a frictionless surface gives the sensed
  force unchanged), and at rest, where the direction of static friction is
  unknown, keeps the last normal estimate as long as the sensed force lies
  within the friction cone atan μ̂ around it (:func:`normal_within_cone`).
* :class:`WrenchNormalConfig` — the surface normal from the whole wrench: the moment about the ball's
  centre is ρ d × f whatever the friction, so the push direction d is read from (f, τ) at rest and while
  sliding alike (:mod:`drake_hfp.control.wrench_normal`, docs/wrench_normal.md). It takes the friction
  estimate's place when on.
* :class:`ForceAxisConfig` / :func:`rotation_to_axis` — the force-controlled
  axis as a fixed direction d in the tool frame (default tool z). The hybrid
  law is evaluated in the frame F = C·R_CF with z_F = d: force along d,
  position on the plane normal to d, and the tilt turns d toward the sensed
  force — on a frictionless surface the tool then stands at the angle
  between d and z to the normal (polishing at 15°, say).
* :class:`ApproachConfig` / :func:`approach_speed` — a soft contact
  transition: in free motion the speed toward the surface along the force
  axis is limited to a speed chosen from the stiffest surface expected, and
  for ``impedance_time`` after the impact the force loop runs without its
  integral, with extra damping, on a reference ramped smoothly from the
  force at the impact to f_des. After a contact loss the re-approach is no
  faster than the approach speed either (no impedance phase on re-contact).
"""

import dataclasses
import math

import numpy as np

from drake_hfp.common.checks import require_positive, unit_direction
from drake_hfp.control.config import TOOL_HYBRID

__all__ = [
    "FrictionEstimatorConfig",
    "WrenchNormalConfig",
    "ForceAxisConfig",
    "rotation_to_axis",
    "force_axis_of",
    "ApproachConfig",
    "approach_speed",
    "peak_factor",
    "approach_axis_of",
    "surface_following_of",
    "followed_axis",
]


@dataclasses.dataclass
class FrictionEstimatorConfig:
    """Estimate of the normal force from the sensed force and the tool velocity (sliding with friction)."""

    # Use the estimate for the alignment and the force loop (the feed-forward keeps the sensed wrench).
    # On by default: on a frictionless surface it removes nothing (see min_friction).
    enabled: bool = True
    # Sliding speed at which the correction is half applied, m/s (> 0); the weight is
    # |v|² / (|v|² + v_half²), so a tool at rest (static friction, unknown direction) uses f as is.
    half_speed: float = 0.005
    # Largest friction coefficient believed (> 0): a force component against the motion larger
    # than this times the rest is not friction (an impact, a push into the surface) and is kept.
    max_friction: float = 1.0
    # Sliding test: the correction is applied in full while the velocity is within half this angle
    # of the plane normal to the force axis, and fades out linearly up to this angle, ° (0, 90]:
    # an approach or an impact (velocity along the axis) is not sliding.
    max_velocity_tilt_deg: float = 30.0
    # Distance from the tool frame's origin (the ball centre) to the contact point, m (>= 0): the
    # ball's radius. The sliding velocity is that of the contact point, v + ω × (r·d).
    contact_radius: float = 0.01
    # Time constant of the friction coefficient μ̂ learned while sliding, s (> 0).
    friction_time_constant: float = 0.3
    # Friction believed only above this μ̂ (>= 0): below it nothing is removed and the tool aligns with
    # the sensed force (a penetration rate or sensor noise reads as a few hundredths); the removal and
    # the cone held at rest ramp in between min_friction and twice it.
    min_friction: float = 0.05

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if not (self.friction_time_constant > 0 and self.min_friction >= 0):
            raise ValueError(
                f"friction_time_constant must be > 0 s and min_friction >= 0; got "
                f"{self.friction_time_constant}, {self.min_friction}"
            )
        if not (self.half_speed > 0 and self.max_friction > 0):
            raise ValueError(f"half_speed and max_friction must be > 0; got {self.half_speed}, {self.max_friction}")
        if not self.contact_radius >= 0:
            raise ValueError(f"contact_radius must be >= 0 m; got {self.contact_radius}")
        if not 0 < self.max_velocity_tilt_deg <= 90:
            raise ValueError(f"max_velocity_tilt_deg must be in (0, 90]; got {self.max_velocity_tilt_deg}")


@dataclasses.dataclass
class WrenchNormalConfig:
    """The push direction from the whole wrench: the force leaned by the moment's lever (docs/wrench_normal.md)."""

    # Read the normal from the force and the moment for the alignment, its feed-forward and the force loop
    # (the friction estimate is then not used).
    enabled: bool = False
    # The ball's radius, m (> 0); null: the scenario's ball (ball.radius; without a scenario, the model's 1 cm).
    ball_radius: float | None = None
    # The ball's hydroelastic modulus, Pa (>= 0; 0: rigid, no sink); null: the scenario's ball.
    ball_modulus: float | None = None
    # The lean is faded in with the force, from the contact-loss threshold to this |f|, N (> 0).
    full_force: float = 2.0
    # A sample is dropped as the tool's inertial moment reaches this share of ρ |f| (the moment of a 90°
    # lean), (0, 1]; the normal is held meanwhile.
    max_inertial_share: float = 0.25
    # The lean is faded in over this time after the impact switch, s (>= 0).
    settle_time: float = 0.05
    # Largest lean believed, ° (0, 90): the widest friction cone; a larger moment is clipped to it.
    max_lean_deg: float = 45.0
    # Time constant of the held normal's filter, s (>= 0; 0: each trusted sample in full).
    filter_time: float = 0.01
    # Averaging time of the lever's refinement while sliding, s (> 0); it starts this long after the switch.
    lever_time: float = 0.5
    # Sliding speed at which a sample counts half for the lever, m/s (> 0).
    lever_half_speed: float = 0.005
    # The prior lever's weight, as a sliding speed times the sine of a lean, m/s (> 0): (5 mm/s × sin 5°) by
    # default, so a slide at cm/s with friction takes over from r − δ within the averaging time.
    lever_prior: float = 0.0005

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        if self.ball_radius is not None and not (math.isfinite(self.ball_radius) and self.ball_radius > 0):
            raise ValueError(f"ball_radius must be > 0 m (or null: the scenario's ball); got {self.ball_radius}")
        if self.ball_modulus is not None and not (math.isfinite(self.ball_modulus) and self.ball_modulus >= 0):
            raise ValueError(f"ball_modulus must be >= 0 Pa (or null: the scenario's ball); got {self.ball_modulus}")
        require_positive(self, ("full_force",))
        if not 0 < self.max_inertial_share <= 1:
            raise ValueError(f"max_inertial_share must be in (0, 1]; got {self.max_inertial_share}")
        if not self.settle_time >= 0:
            raise ValueError(f"settle_time must be >= 0 s; got {self.settle_time}")
        if not 0 < self.max_lean_deg < 90:
            raise ValueError(f"max_lean_deg must be in (0, 90); got {self.max_lean_deg}")
        if not self.filter_time >= 0:
            raise ValueError(f"filter_time must be >= 0 s; got {self.filter_time}")
        require_positive(self, ("lever_time", "lever_half_speed", "lever_prior"))


@dataclasses.dataclass
class ForceAxisConfig:
    """The force-controlled axis d in the tool frame (default tool z, the thesis's)."""

    # Direction d of the tool's push, expressed in C (normalised; its angle to z is the tilt to the normal).
    direction: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when the direction is unusable."""
        if unit_direction(self, "direction")[2] <= math.cos(math.radians(80.0)):
            raise ValueError(f"direction must be within 80° of tool z (pushing out of the tool); got {self.direction}")

    def unit(self) -> np.ndarray:
        return unit_direction(self, "direction")

    def angle_deg(self) -> float:
        """Angle between d and tool z, °."""
        return math.degrees(math.acos(min(1.0, self.unit()[2])))


def force_axis_of(controller_config) -> np.ndarray:
    """The unit force axis d in C of a controller config (tool z when it has no ``force_axis``)."""
    axis = getattr(controller_config, "force_axis", None)
    return axis.unit() if axis is not None else np.array([0.0, 0.0, 1.0])


def rotation_to_axis(d: np.ndarray) -> np.ndarray | None:
    """R_CF: the smallest rotation taking tool z onto the unit vector d (None when d = z).

    Rotation about z × d by the angle between them (Rodrigues' formula).
    """
    d = np.asarray(d, dtype=float) / np.linalg.norm(d)
    axis = np.array([-d[1], d[0], 0.0])  # z × d
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return None
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    c = d[2]
    return np.eye(3) + s * K + (1.0 - c) * K @ K


@dataclasses.dataclass
class ApproachConfig:
    """Soft contact transition: a speed-limited approach and an impedance phase after the impact."""

    # Off: the thesis's hard switch (the trajectory sets the impact speed, force PID from t_sw).
    enabled: bool = False
    # Stiffness of the stiffest surface expected at the ball, N/m (> 0).
    expected_stiffness: float = 2.0e4
    # Impact-force overshoot the approach speed is chosen for, N (> 0).
    max_overshoot: float = 0.5
    # Approach speed along the force axis, m/s; 0 = from expected_stiffness and max_overshoot.
    speed: float = 0.0
    # Upper bound of the computed approach speed, m/s (> 0).
    max_speed: float = 0.02
    # Impedance phase after the impact: reference ramp time, no integral, s (> 0).
    impedance_time: float = 0.3
    # Damping along the force axis during the impedance phase, 1/s (>= 0).
    impedance_damping: float = 120.0

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Raises ValueError naming the field when a value is out of range."""
        require_positive(self, ("expected_stiffness", "max_overshoot", "max_speed", "impedance_time"))
        if not (self.speed >= 0 and self.impedance_damping >= 0):
            raise ValueError("speed and impedance_damping must be >= 0")


def peak_factor(zeta: float) -> float:
    """Peak of x(t) for x'' + 2ζω x' + ω² x = 0, x(0) = 0, x'(0) = v, in units of v/ω.

    ζ < 1: exp(−ζ/√(1−ζ²) · atan2(√(1−ζ²), ζ)); ζ = 1: 1/e; ζ > 1 (overdamped):
    the same peak from the two real roots.
    """
    if zeta < 1.0 - 1e-9:
        wd = math.sqrt(1.0 - zeta * zeta)
        return math.exp(-zeta / wd * math.atan2(wd, zeta))
    if zeta <= 1.0 + 1e-9:
        return math.exp(-1.0)
    r = math.sqrt(zeta * zeta - 1.0)
    s1, s2 = -zeta + r, -zeta - r  # roots in units of ω
    t = math.log(s2 / s1) / (s1 - s2)
    return (math.exp(s1 * t) - math.exp(s2 * t)) / (s1 - s2)


def approach_speed(config: ApproachConfig, kpf: float, kdv: float, kvf: float = 0.0) -> float:
    """Approach speed so that the velocity part of the impact overshoot stays under ``max_overshoot``.

    After the switch the force loop (eq. 4.3.5 with the sensed force fed
    forward, so the arm acts as a unit mass along the axis) on a contact of
    stiffness K is x'' + (Kdv + Kvf K) x' + Kpf K x = Kpf f_d: ω = √(Kpf K),
    2ζω = Kdv + Kvf K. An impact at speed v adds a penetration peak
    v/ω · peak_factor(ζ), i.e. a force K v/ω · peak_factor(ζ); solved for v.
    """
    if config.speed > 0:
        return config.speed
    k = config.expected_stiffness
    omega = math.sqrt(max(kpf, 1e-12) * k)
    zeta = (kdv + kvf * k) / (2.0 * omega)
    return min(config.max_speed, config.max_overshoot * omega / (k * peak_factor(zeta)))


def approach_axis_of(controller_config) -> np.ndarray:
    """The approach axis u in T along which the path is projected onto the surface (task z by default)."""
    follow = surface_following_of(controller_config)
    return follow.unit_axis() if follow is not None else np.array([0.0, 0.0, 1.0])


def surface_following_of(controller_config):
    """The tool hybrid's ``surface_following`` config; None for the other kinds (which have none)."""
    return controller_config.surface_following if controller_config.KIND == TOOL_HYBRID else None


def followed_axis(controller_config) -> np.ndarray | None:
    """The approach axis in T when the controller follows the surface, else None."""
    follow = surface_following_of(controller_config)
    return follow.unit_axis() if follow is not None and follow.enabled else None
