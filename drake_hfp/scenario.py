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
import re
import typing

import yaml  # PyYAML, a dependency of drake (pydrake.common.yaml uses it)
from pydrake.common.yaml import yaml_load_data, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_hfp.arms.config import Puma560, RobotConfig
from drake_hfp.checks import require_positive
from drake_hfp.exceptions import DrakeHfpError
from drake_hfp.robot import ToolBallConfig
from drake_hfp.run_record import check_copied_meshes
from drake_hfp.surfaces import Box, HeightField, HollowSphere, ParabolicCylinder, Plane, UserMesh
from drake_hfp.systems.controller_config import validate_config
from drake_hfp.systems.controller_model import ModelErrorConfig
from drake_hfp.systems.force_profile import Constant, Piecewise, Ramp, Sine, Sum
from drake_hfp.systems.ft_sensor import ForceTorqueSensorConfig
from drake_hfp.systems.joint_ct import JointComputedTorqueConfig
from drake_hfp.systems.task_ct import TaskComputedTorqueConfig
from drake_hfp.systems.task_hybrid import TaskHybridConfig
from drake_hfp.systems.tool_ct import ToolComputedTorqueConfig
from drake_hfp.systems.tool_hybrid import ToolHybridConfig
from drake_hfp.systems.trajectory_source import Hold, Line, Sampled, ThesisCircle

__all__ = [
    "ScenarioError",
    "TaskFrameConfig",
    "StartConfig",
    "SafetyConfig",
    "MetricsConfig",
    "OutputsConfig",
    "Scenario",
    "load_scenario",
    "copy_scenario",
    "apply_overrides",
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


class ScenarioError(DrakeHfpError, ValueError):
    """A scenario file or override is wrong; the message names file and field."""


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
        from drake_hfp.plots import FORMATS, check_size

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


# ----------------------------------------------------------------------------
# Range checks of Drake's config structs (Drake itself throws late, or aborts the process).

#: The valid strings of MultibodyPlantConfig's enum-like fields, as its Drake 1.51
#: documentation lists them (tests/test_errors.py checks them against Drake).
PLANT_CHOICES = {
    "contact_model": ("point", "hydroelastic", "hydroelastic_with_fallback"),
    "discrete_contact_approximation": ("tamsi", "sap", "similar", "lagged"),
    "contact_surface_representation": ("triangle", "polygon"),
}


def _check_number(path: str, value: float, *, positive: bool, unit: str = "") -> None:
    ok = value > 0 if positive else value >= 0
    if not (math.isfinite(value) and ok):
        raise ValueError(f"{path}: must be a finite number {'>' if positive else '>='} 0{unit}; got {value!r}")


def _check_choice(path: str, value: str, choices) -> None:
    if value not in choices:
        raise ValueError(f"{path}: unknown value {value!r}; allowed: {', '.join(choices)}")


def check_plant_config(config: MultibodyPlantConfig, path: str) -> None:
    """Raises ValueError('path.field: problem') for a value Drake would refuse (this project needs a discrete plant)."""
    _check_number(f"{path}.time_step", config.time_step, positive=True, unit=" s")
    _check_number(f"{path}.penetration_allowance", config.penetration_allowance, positive=True, unit=" m")
    _check_number(f"{path}.stiction_tolerance", config.stiction_tolerance, positive=True, unit=" m/s")
    _check_number(f"{path}.sap_near_rigid_threshold", config.sap_near_rigid_threshold, positive=False)
    for name, choices in PLANT_CHOICES.items():
        _check_choice(f"{path}.{name}", getattr(config, name), choices)


def check_simulator_config(config: SimulatorConfig, path: str) -> None:
    """Raises ValueError('path.field: problem') for a value Drake would refuse or a run cannot use."""
    _check_choice(f"{path}.integration_scheme", config.integration_scheme, GetIntegrationSchemes())
    _check_number(f"{path}.max_step_size", config.max_step_size, positive=True, unit=" s")
    _check_number(f"{path}.accuracy", config.accuracy, positive=True)
    _check_number(f"{path}.target_realtime_rate", config.target_realtime_rate, positive=False)
    if config.start_time != 0:
        raise ValueError(f"{path}.start_time: a run starts at t = 0 s; got {config.start_time!r}")


# ----------------------------------------------------------------------------
# Schema check of the raw YAML data: unknown keys and wrong types, with paths.


def _type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def _union_members(t) -> tuple:
    origin = typing.get_origin(t)
    if origin in (typing.Union, __import__("types").UnionType):
        return typing.get_args(t)
    return ()


def _struct_fields(schema) -> dict | None:
    """{name: type} of a dataclass or of a Drake config struct (its ``__fields__``); None for other types."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    if isinstance(schema, type) and hasattr(schema, "__fields__"):  # e.g. MultibodyPlantConfig
        return {f.name: f.type for f in schema.__fields__}
    return None


def _check(data, schema, path: str) -> None:
    """Raises ScenarioError-like ValueError('path: problem') when data does not fit schema."""
    members = _union_members(schema)
    if members:
        non_none = [m for m in members if m is not type(None)]
        if data is None and type(None) in members:
            return
        if len(non_none) == 1:
            return _check(data, non_none[0], path)
        tag = data.get("_tag") if isinstance(data, dict) else None
        names = {f"!{_type_name(m)}": m for m in non_none}
        if tag is None:  # Drake's convention: an untagged value is of the first kind
            tag = f"!{_type_name(non_none[0])}"
        if tag not in names:
            raise ValueError(f"{path}: unknown kind {tag}; allowed: {', '.join(sorted(names))}")
        return _check({k: v for k, v in data.items() if k != "_tag"}, names[tag], path)
    fields = _struct_fields(schema)
    if fields is not None:
        if not isinstance(data, dict):
            raise ValueError(f"{path or 'the file'}: expected a mapping of {_type_name(schema)} fields")
        for key, value in data.items():
            if key == "_tag":
                raise ValueError(f"{path}: a tag {value} is not expected here")
            if key not in fields:
                raise ValueError(f"{path + '.' if path else ''}{key}: unknown field; allowed: {', '.join(fields)}")
            _check(value, fields[key], f"{path + '.' if path else ''}{key}")
        return
    origin = typing.get_origin(schema)
    if origin is list:
        if not isinstance(data, list):
            raise ValueError(f"{path}: expected a list; got {data!r}")
        (item,) = typing.get_args(schema)
        for i, value in enumerate(data):
            _check(value, item, f"{path}[{i}]")
        return
    if schema is float:
        if not is_number_text(data) and (isinstance(data, bool) or not isinstance(data, (int, float))):
            raise ValueError(f"{path}: expected a number; got {data!r}")
    elif schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ValueError(f"{path}: expected an integer; got {data!r}")
    elif schema is bool:
        if not isinstance(data, bool):
            raise ValueError(f"{path}: expected true or false; got {data!r}")
    elif schema is str:
        if not isinstance(data, str):
            raise ValueError(f"{path}: expected a string; got {data!r}")


def is_number_text(data) -> bool:
    """True for a string Python's float() reads (``1e9``, ``2e4``, ``-3E-2``, ``.5``).

    YAML 1.1 resolves such plain scalars as strings, not floats; Drake's
    ``yaml_load_typed`` (like Drake's C++ loader) reads a scalar by the field's
    type, so a float field takes them as numbers.
    """
    if not isinstance(data, str):
        return False
    try:
        float(data)
    except ValueError:
        return False
    return True


def copy_scenario(name_or_path: str, target: str | pathlib.Path) -> pathlib.Path:
    """Copies a scenario (a name or a file) to ``target``, its comments kept, for a user to edit.

    The scenario is loaded first (a bad one is refused). Relative file paths in it (a user mesh's
    ``file``, a user arm's ``file`` and ``packages``) are relative to the source's folder: where the
    copy goes elsewhere, each is rewritten as the absolute path it names.

    Raises:
        ScenarioError: the source does not load, or ``target`` exists or is not a ``.yaml`` file.
    """
    source = _find_scenario_file(str(name_or_path))
    load_scenario(source)
    target = pathlib.Path(target)
    if target.suffix not in (".yaml", ".yml"):
        raise ScenarioError(f"{target}: a scenario file ends in .yaml")
    if target.exists():
        raise ScenarioError(f"{target} exists; give another name (it is not overwritten)")
    text = source.read_text(encoding="utf-8")
    if source.resolve().parent != target.resolve().parent:
        text = _absolute_file_fields(text, source.resolve().parent)
    target.write_text(text, encoding="utf-8")
    return target


_FILE_FIELD = re.compile(r"^(\s*(?:-\s+)?file:\s*)(['\"]?)([^'\"#\n]+?)\2(\s*(?:#.*)?)$", re.MULTILINE)


def _absolute_file_fields(text: str, folder: pathlib.Path) -> str:
    """``file:`` values that are relative paths made absolute against ``folder`` (URLs and absolute paths kept)."""

    def absolute(match: re.Match) -> str:
        value = match[3].strip()
        if "://" in value or pathlib.Path(value).is_absolute():
            return match[0]
        return f"{match[1]}{match[2]}{(folder / value).resolve()}{match[2]}{match[4]}"

    return _FILE_FIELD.sub(absolute, text)


def _find_scenario_file(name_or_path: str) -> pathlib.Path:
    from drake_hfp.resources import DIAGRAMS_DIR, find_named_yaml

    return find_named_yaml(name_or_path, DIAGRAMS_DIR, "scenario", "scenarios", ScenarioError)


def read_yaml_file(path: pathlib.Path, what: str, error: type[Exception]) -> tuple[str, object]:
    """(text, raw data) of a YAML file ({} for an empty one); ``error`` names the file for unreadable or malformed YAML."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise error(f"{path}: cannot read the {what} file ({err.strerror})") from None
    try:
        data = yaml_load_data(text)
    except Exception as err:  # the YAML parser's own error names line and column
        raise error(f"{path}: malformed YAML: {err}".replace("\n", " ")) from None
    duplicate = _duplicate_key(yaml.compose(text, Loader=yaml.SafeLoader), "")
    if duplicate:
        raise error(f"{path}: {duplicate}")
    return text, ({} if data is None else data)


def _duplicate_key(node, path: str) -> str | None:
    """'key.path: problem' for the first key given twice in one mapping (YAML keeps the last silently)."""
    children = []
    if isinstance(node, yaml.MappingNode):
        lines = {}
        for key, value in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else str(key.value)
            child = f"{path}.{name}" if path else name
            line = key.start_mark.line + 1
            if name != "<<" and name in lines:  # merge keys '<<' are the loader's business
                where = f"twice on line {line}" if lines[name] == line else f"lines {lines[name]} and {line}"
                return f"{child}: duplicate key ({where}); give each key once"
            lines[name] = line
            children.append((value, child))
    elif isinstance(node, yaml.SequenceNode):
        children = [(item, f"{path}[{i}]") for i, item in enumerate(node.value)]
    for child_node, child_path in children:
        found = _duplicate_key(child_node, child_path)
        if found:
            return found
    return None


def load_scenario(name_or_path: str | pathlib.Path, overrides: list[str] | None = None) -> Scenario:
    """Loads and checks a scenario by name (diagrams/NAME.yaml) or path.

    Args:
        name_or_path: a scenario name or a YAML file path.
        overrides: ``key=value`` strings applied after loading (see
            :func:`apply_overrides`).

    Raises:
        ScenarioError: naming the file and the field, for every kind of mistake.
    """
    path = _find_scenario_file(str(name_or_path))
    text, data = read_yaml_file(path, "scenario", ScenarioError)
    try:
        _check(data, Scenario, "")
        scenario = yaml_load_typed(schema=Scenario, data=text)
    except (ValueError, RuntimeError, TypeError) as error:  # the cause: for --debug's traceback
        raise ScenarioError(f"{path}: {error}") from error
    if overrides:
        apply_overrides(scenario, overrides, source=str(path))
    try:
        check_copied_meshes(scenario, text, path)
        validate_config(scenario)
    except ValueError as error:
        raise ScenarioError(f"{path}: {error}{_blamed_overrides(str(error), overrides)}") from error
    # Where it came from, for the run folder's copy (declared in Scenario, not YAML fields).
    scenario.source_path, scenario.source_text = path, text
    scenario.overrides = tuple(overrides or ())
    return scenario


def _blamed_overrides(message: str, overrides: list[str] | None) -> str:
    """' (from the override k=v)' when an override set the field a message starts with, else ''."""

    def within(a: str, b: str) -> bool:  # field path a is b or inside b
        return a == b or a.startswith((b + ".", b + "["))

    field = re.match(r"[\w.\[\]]*", message).group()
    keys = [
        item
        for item in overrides or []
        if field and (within(field, item.split("=", 1)[0].strip()) or within(item.split("=", 1)[0].strip(), field))
    ]
    return f" (from the override {', '.join(keys)})" if keys else ""


def apply_overrides(scenario: Scenario, overrides: list[str], *, source: str = "--set") -> None:
    """Applies ``key=value`` overrides: dotted paths, list indices, YAML values.

    Examples: ``duration=3``, ``controller.force.kpf=0.4``,
    ``trajectory[1].duration=8``, ``ball.friction=0.1``, ``start.pose=[0,0.2,0,-1.57,0,0]``.
    """
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(f"{source}: override {item!r} is not key=value")
        key, text = item.split("=", 1)
        try:
            value = yaml_load_data(f"v: {text}")["v"]
            _set_path(scenario, key.strip(), value, text)
        except ScenarioError:
            raise
        except Exception as error:
            raise ScenarioError(f"{source}: override {key}: {error}") from None


def _typed_value(schema, text: str):
    """Loads ``text`` as a value of ``schema`` (tags, nested dataclasses) with Drake's loader."""
    wrapper = dataclasses.make_dataclass("Override", [("v", schema, dataclasses.field(default=None))])
    return yaml_load_typed(schema=wrapper, data=f"v: {text}").v


def field_parent(obj, key: str) -> tuple[object, str]:
    """(the object holding the field, its last name or list index) of a dotted key with list indices."""
    parts = key.replace("]", "").replace("[", ".").split(".")
    target = obj
    for part in parts[:-1]:
        target = target[int(part)] if part.isdigit() else _get_field(target, part, key)
    return target, parts[-1]


def takes_float(obj, key: str) -> bool:
    """True when the field at ``key`` (dotted, list indices) is a float, or an optional float."""
    target, last = field_parent(obj, key)
    if last.isdigit():
        return isinstance(target[int(last)], float)
    _get_field(target, last, key)
    schema = _struct_fields(type(target))[last]
    return schema is float or float in _union_members(schema)


def _set_path(obj, key: str, value, text: str) -> None:
    target, last = field_parent(obj, key)
    if last.isdigit():
        target[int(last)] = float(value)
        return
    _get_field(target, last, key)
    schema = _struct_fields(type(target))[last]
    try:
        _check(value, schema, key)
    except ValueError as error:
        raise ScenarioError(f"--set {error}") from None
    setattr(target, last, _typed_value(schema, text))


def _field_names(obj) -> list[str]:
    """Fields of a dataclass or of a Drake config struct (its __fields__)."""
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    return [f.name for f in getattr(type(obj), "__fields__", ())]


def _get_field(obj, name: str, key: str):
    names = _field_names(obj)
    if name not in names:
        raise ScenarioError(f"--set {key}: unknown field {name!r}; allowed: {', '.join(names) or 'none'}")
    return getattr(obj, name)
