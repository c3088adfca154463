"""Scenarios: typed dataclasses loaded from YAML with Drake's loader.

A scenario file holds one scenario at its root (root keys starting with ``_``
are dropped, so ``_templates:`` with YAML anchors are free). The controller,
the trajectory segments, the force profile and the surfaces are picked by YAML
tags (``controller: !ToolHybridConfig {...}``, ``- !Line {...}``; as in Drake,
an untagged value is of the first kind listed). Loading is
strict: an unknown key, a wrong type or an out-of-range value is one
:class:`ScenarioError` naming the file and the field path.

Every coordinate is in the task frame T (docs/conventions.md) unless a field says
otherwise.
"""

import dataclasses
import math
import pathlib
import typing

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from drake_hfp.common.checks import require_positive
from drake_hfp.control.model import ModelErrorConfig
from drake_hfp.robots.config import Puma560, RobotConfig
from drake_hfp.robots.puma560.model import ToolBallConfig
from drake_hfp.scenario.drake_checks import check_plant_config, check_simulator_config
from drake_hfp.surfaces.descriptions import Box, HeightField, HollowSphere, ParabolicCylinder, Plane, UserMesh
from drake_hfp.systems.controllers.joint_ct import JointComputedTorqueConfig
from drake_hfp.systems.controllers.task_ct import TaskComputedTorqueConfig
from drake_hfp.systems.controllers.task_hybrid import TaskHybridConfig
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorqueConfig
from drake_hfp.systems.controllers.tool_hybrid import ToolHybridConfig
from drake_hfp.systems.sensors.ft_sensor import ForceTorqueSensorConfig
from drake_hfp.systems.sources.force_profile import Constant, Piecewise, Ramp, Sine, Sum
from drake_hfp.trajectories.segments import Hold, Line, Sampled, ThesisCircle

__all__ = [
    "TaskFrameConfig",
    "StartConfig",
    "SafetyConfig",
    "MetricsConfig",
    "OutputsConfig",
    "Scenario",
    "ControllerConfig",
    "SurfaceConfig",
    "SegmentConfig",
    "ForceConfig",
]

ControllerConfig = (
    JointComputedTorqueConfig
    | TaskComputedTorqueConfig
    | ToolComputedTorqueConfig
    | TaskHybridConfig
    | ToolHybridConfig
)
SurfaceConfig = Box | Plane | ParabolicCylinder | HollowSphere | UserMesh | HeightField
SegmentConfig = Hold | Line | ThesisCircle | Sampled
ForceConfig = Constant | Ramp | Sine | Sum | Piecewise


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        time_step=1e-3, discrete_contact_approximation="sap", contact_model="hydroelastic_with_fallback"
    )


@dataclasses.dataclass
class TaskFrameConfig:
    """Placement of the task frame T relative to the shoulder (docs/scenarios.md, "Task-frame placement")."""

    # Translation of T from the shoulder, in the shoulder frame (x, y, z), m.
    offset: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Rotation of T about the vertical axis, rad.
    yaw: float = 0.0

    def validate(self) -> None:
        if len(self.offset) != 3 or not all(math.isfinite(v) for v in self.offset):
            raise ValueError(f"offset needs 3 finite entries (m); got {self.offset}")
        if not math.isfinite(self.yaw):
            raise ValueError(f"yaw must be finite (rad); got {self.yaw}")


@dataclasses.dataclass
class StartConfig:
    """The robot's initial configuration: a tool pose solved by IK, or joint angles."""

    # Initial tool pose y = (x, y, z, O, A, T) of tool_tip in T, m and rad.
    pose: list[float] | None = None
    # Or the initial joint angles, one per arm joint (q1..q6 on the PUMA), rad (give exactly one of pose and q).
    q: list[float] | None = None
    # Posture the IK branch is chosen nearest to, one angle per arm joint, rad; None = the PUMA's right
    # arm, elbow up, no flip, or a user arm's middle of its joint limits.
    q_nominal: list[float] | None = None

    def validate(self) -> None:
        if (self.pose is None) == (self.q is None):
            raise ValueError("give exactly one of pose (a tool pose for IK) and q (joint angles)")
        if self.pose is not None and (len(self.pose) != 6 or not all(math.isfinite(v) for v in self.pose)):
            raise ValueError(f"pose needs 6 finite entries (x, y, z, O, A, T); got {self.pose}")
        for name in ("q", "q_nominal"):  # their length is the arm's, checked when the arm is loaded
            value = getattr(self, name)
            if value is not None and (len(value) < 6 or not all(math.isfinite(v) for v in value)):
                raise ValueError(f"{name} needs one finite angle per arm joint (6 or more); got {value}")


@dataclasses.dataclass
class SafetyConfig:
    """Limits that stop a run cleanly (the log up to that moment is still written)."""

    # Stop when a joint speed exceeds this multiple of its velocity limit (> 0).
    joint_velocity_factor: float = 1.5
    # Stop when the contact force on the ball exceeds this, N (> 0).
    max_contact_force: float = 200.0
    # Stop when the tool speed exceeds this, m/s (> 0).
    max_tool_speed: float = 2.0
    # Stop when the position tracking error of the tool exceeds this, m (> 0).
    max_position_error: float = 0.3
    # Joint torques are always clipped to the model's effort limits; stop when a
    # joint's command has stayed clipped at its limit this long without a break,
    # s (> 0). Brief saturation at an impact is normal (the parabola's wrist
    # saturates ≈ 46 ms as the tool turns onto the slope).
    max_torque_saturation_time: float = 0.2
    # Stop when a joint comes within 1° of a position limit (off: the run goes
    # on, and metrics.json lists each such stretch in joint_limit_events).
    stop_at_joint_limit: bool = False
    # Stop when the tool hybrid declares a contact loss (off: the tool searches a bounded distance and
    # holds, and metrics.json lists each loss episode in contact_loss_events).
    stop_on_contact_loss: bool = False

    def validate(self) -> None:
        require_positive(self, (field.name for field in dataclasses.fields(self) if field.type is float))


@dataclasses.dataclass
class MetricsConfig:
    """Which parts of a run the metrics cover (metrics.json)."""

    # Time after the impact switch t_sw excluded from force and alignment metrics, s (>= 0).
    settle_time: float = 2.0
    # Time from the start excluded from position-tracking metrics, s (>= 0).
    position_settle_time: float = 1.0
    # Extra windows [t0, t1] (s) reported separately, e.g. the steady holds of §5.3.
    windows: list[list[float]] = dataclasses.field(default_factory=list)
    # Contact transition: the window after the first contact searched for the force peak, s (> 0).
    impact_window: float = 1.5
    # Contact transition: |push − f_des| band for the force settling time, N (> 0).
    settle_band: float = 0.5
    # Drift (tool-plane position error while pressing) bound checked by drift_within_bound, m (> 0).
    drift_bound: float = 0.002
    # Trajectory segments (indices into trajectory) whose span is reported separately as segment_i,
    # with the windows' metrics (e.g. the slide, whatever its duration).
    segments: list[int] = dataclasses.field(default_factory=list)

    def validate(self) -> None:
        if not (self.settle_time >= 0 and self.position_settle_time >= 0):
            raise ValueError("settle_time and position_settle_time must be >= 0 s")
        require_positive(self, ("impact_window", "settle_band", "drift_bound"))
        for w in self.windows:
            if len(w) != 2 or not w[0] < w[1]:
                raise ValueError(f"windows entries must be [t0, t1] with t0 < t1; got {w}")


@dataclasses.dataclass
class OutputsConfig:
    """What a run writes besides log.npz and metrics.json."""

    # Write the thesis-style figures.
    figures: bool = True
    # Their file format: png, svg or pdf.
    figure_format: str = "png"
    # The PNG figures' resolution, dots per inch (10 to 2400).
    figure_dpi: float = 100.0
    # [width, height] of every figure, inches (1 to 40 each), drawn in the paper style (8 pt text, thin
    # lines, no title), e.g. [3.5, 2.5] for one column; empty: each figure's own screen size.
    figure_size: list[float] = dataclasses.field(default_factory=list)
    # Record the run in Meshcat and save meshcat.html.
    meshcat: bool = True
    # Show progress (simulated vs wall time) on long runs.
    progress: bool = True
    # Metric windows.
    metrics: MetricsConfig = dataclasses.field(default_factory=MetricsConfig)

    def validate(self) -> None:
        from drake_hfp.common.figure_files import FORMATS, check_size

        if self.figure_format not in FORMATS:
            raise ValueError(f"figure_format: unknown value {self.figure_format!r}; allowed: {', '.join(FORMATS)}")
        if not (math.isfinite(self.figure_dpi) and 10 <= self.figure_dpi <= 2400):
            raise ValueError(f"figure_dpi: must be a number in [10, 2400] (dots per inch); got {self.figure_dpi}")
        if self.figure_size:
            try:
                check_size(self.figure_size)
            except ValueError as error:
                raise ValueError(f"figure_size: {error}") from None


@dataclasses.dataclass
class Scenario:
    """One simulation: robot, surfaces, controller, references, sensor, limits, outputs."""

    # One line saying what the scenario shows (drake-hfp list prints it).
    description: str = ""
    # Simulated time, s (> 0).
    duration: float = 1.0
    # Seed of every random draw (sensor noise).
    seed: int = 0
    # The arm, picked by its YAML tag: !Puma560 {} (the default) or !UserArm {file, base, flange, ...}
    # for a URDF or SDFormat arm of 6 or more revolute joints (docs/arms.md).
    robot: RobotConfig = dataclasses.field(default_factory=Puma560)
    # The simulation plant (time step 1 ms, SAP, hydroelastic_with_fallback).
    plant: MultibodyPlantConfig = dataclasses.field(default_factory=_default_plant_config)
    # Drake's simulator settings (e.g. target_realtime_rate: 1.0 to watch live).
    simulator: SimulatorConfig = dataclasses.field(default_factory=SimulatorConfig)
    # Task frame placement relative to the arm's placement frame (the PUMA's shoulder, a user arm's base).
    task_frame: TaskFrameConfig = dataclasses.field(default_factory=TaskFrameConfig)
    # Initial configuration.
    start: StartConfig = dataclasses.field(default_factory=StartConfig)
    # The compliant ball at the tool tip.
    ball: ToolBallConfig = dataclasses.field(default_factory=ToolBallConfig)
    # Unknown surfaces (the controller never sees them).
    surfaces: list[SurfaceConfig] = dataclasses.field(default_factory=list)
    # The controller, picked by its YAML tag, with its gains.
    controller: ControllerConfig = dataclasses.field(default_factory=ToolHybridConfig)
    # Deliberate mass errors of the controller's own robot model (robustness studies).
    controller_model: ModelErrorConfig = dataclasses.field(default_factory=ModelErrorConfig)
    # Task-space trajectory segments from the start pose.
    trajectory: list[SegmentConfig] = dataclasses.field(default_factory=list)
    # Desired push along tool z (or along the task hybrid's push direction), N.
    force: ForceConfig = dataclasses.field(default_factory=Constant)
    # The wrist force/torque sensor.
    sensor: ForceTorqueSensorConfig = dataclasses.field(default_factory=ForceTorqueSensorConfig)
    # Safety limits.
    safety: SafetyConfig = dataclasses.field(default_factory=SafetyConfig)
    # Outputs.
    outputs: OutputsConfig = dataclasses.field(default_factory=OutputsConfig)

    # Where the scenario came from, set by load_scenario (None / empty for one built in code). Declared as
    # ClassVar defaults so they are not YAML fields: not read from the file, not in its dump or its hash.
    # The file it was loaded from.
    source_path: typing.ClassVar[pathlib.Path | None] = None
    # That file's text.
    source_text: typing.ClassVar[str | None] = None
    # The ``--set key=value`` overrides applied after loading.
    overrides: typing.ClassVar[tuple[str, ...]] = ()

    def validate(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"duration must be > 0 s; got {self.duration}")
        for j, i in enumerate(self.outputs.metrics.segments):
            if not 0 <= i < len(self.trajectory):
                raise ValueError(
                    f"outputs.metrics.segments[{j}]: no trajectory segment {i} (trajectory has {len(self.trajectory)})"
                )
        check_plant_config(self.plant, "plant")
        check_simulator_config(self.simulator, "simulator")
        self.force.check_nonnegative("force")
