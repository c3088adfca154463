"""The scenario's ``robot:`` section: which arm, picked by its YAML tag (docs/arms.md).

::

    robot: !Puma560 {}          # the project's PUMA 560 (the default)

    robot: !UserArm
      file: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
      packages: {example-robot-data: /path/to/share/example-robot-data}   # optional
      base: base_link           # welded to the world at the origin
      flange: tool0             # a body or frame; the F/T sensor and the ball tool mount on its +z

As in Drake, an untagged value is of the first kind listed (``!Puma560``).
The section is read from a robot file or a scenario file by
:func:`load_robot_section`; :class:`drake_hfp.scenario.schema.Scenario` has no
``robot`` field yet.
"""

import dataclasses
import pathlib

from drake_hfp.robots.tool import BallToolConfig, FtSensorBodyConfig

__all__ = ["Puma560", "UserArm", "RobotConfig", "RobotSection", "load_robot_section"]


@dataclasses.dataclass
class Puma560:
    """The project's PUMA 560 (models/puma560/), with its own F/T sensor and ball tool."""

    def validate(self) -> None:
        """Nothing to check: the PUMA has no fields."""


@dataclasses.dataclass
class UserArm:
    """A user's arm from its URDF or SDFormat file (docs/arms.md)."""

    # The model file: a path (relative to the YAML file's folder, or absolute) or a
    # package:// URL; URDF (.urdf) or SDFormat (.sdf).
    file: str = ""
    # Folders of the packages its package:// URLs name, {name: folder} (relative to the
    # YAML file's folder, or absolute). example-robot-data is found by itself when installed.
    packages: dict[str, str] = dataclasses.field(default_factory=dict)
    # The model's body welded to the world at the origin.
    base: str = ""
    # A body or frame of the model: the F/T sensor and the ball tool mount on it, along its +z.
    flange: str = ""
    # The F/T sensor's body on the flange (default: the PUMA's).
    ft_sensor_body: FtSensorBodyConfig = dataclasses.field(default_factory=FtSensorBodyConfig)
    # The ball-tipped tool on the sensor (default: the PUMA's).
    tool: BallToolConfig = dataclasses.field(default_factory=BallToolConfig)

    def validate(self) -> None:
        """Raises ValueError('field: problem') for an empty name or an out-of-range tool value."""
        for name in ("file", "base", "flange"):
            if not getattr(self, name).strip():
                raise ValueError(f"{name}: give the {_WHAT[name]}")
        for name, folder in self.packages.items():
            if not name or not str(folder).strip():
                raise ValueError(f"packages: give each package a name and a folder; got {name!r}: {folder!r}")
        for name in ("ft_sensor_body", "tool"):
            try:
                getattr(self, name).validate()
            except ValueError as error:
                raise ValueError(f"{name}.{error}") from None


_WHAT = {
    "file": "model file (URDF or SDFormat: a path or a package:// URL)",
    "base": "name of the model's body welded to the world",
    "flange": "name of the body or frame the F/T sensor and the tool mount on",
}

RobotConfig = Puma560 | UserArm


@dataclasses.dataclass
class RobotSection:
    """A file's ``robot:`` section (a robot file holds nothing else; a scenario file holds more)."""

    # The arm, picked by its YAML tag.
    robot: RobotConfig = dataclasses.field(default_factory=Puma560)


def load_robot_section(path: str | pathlib.Path, *, other_keys: bool = False) -> RobotConfig:
    """The ``robot:`` section of a YAML file (``!Puma560 {}`` when it has none).

    Args:
        path: a robot file (``robot:`` alone) or, with ``other_keys``, a
            scenario file (its other sections are not read here).
        other_keys: allow root keys besides ``robot``.

    Raises:
        ScenarioError: naming the file and the field (``robot.base: ...``).
    """
    from pydrake.common.yaml import yaml_load_typed

    from drake_hfp.common.errors import ScenarioError
    from drake_hfp.common.typed_yaml import check_typed as _check
    from drake_hfp.common.typed_yaml import read_yaml_file

    path = pathlib.Path(path)
    text, data = read_yaml_file(path, "robot", ScenarioError)
    try:
        if not isinstance(data, dict):
            raise ValueError("expected a mapping with a robot: section")
        extra = sorted(k for k in data if k != "robot" and not str(k).startswith("_"))
        if extra and not other_keys:
            raise ValueError(f"{extra[0]}: unknown field; a robot file holds robot: alone")
        _check(data.get("robot", {}), RobotConfig, "robot")
        section = (
            yaml_load_typed(schema=RobotSection, data=text, allow_yaml_with_no_schema=other_keys)
            if "robot" in data
            else RobotSection()
        )
        try:
            section.robot.validate()
        except ValueError as error:
            raise ValueError(f"robot.{error}") from None
    except (ValueError, RuntimeError, TypeError) as error:
        raise ScenarioError(f"{path}: {error}") from error
    section.robot.source_dir = path.resolve().parent  # relative paths are relative to the file
    return section.robot
