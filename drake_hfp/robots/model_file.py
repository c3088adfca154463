"""A user's arm model file: found (package://, example-robot-data), read without its collisions, and parsed
with the file named in every error."""

import importlib.metadata
import logging
import pathlib
import re
import xml.etree.ElementTree as ET

from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from drake_hfp.common.errors import ModelError
from drake_hfp.common.resources import register_package
from drake_hfp.robots.config import UserArm

__all__ = [
    "EXAMPLE_ROBOT_DATA",
    "example_robot_data_dir",
    "fill_package_map",
    "find_model_file",
    "model_file_path",
    "DRAKE_NS",
    "read_xml",
    "parse_model",
]


EXAMPLE_ROBOT_DATA = "example-robot-data"


def example_robot_data_dir() -> pathlib.Path | None:
    """The share folder of the installed ``example-robot-data`` wheel (its package:// root), or None."""
    try:
        dist = importlib.metadata.distribution(EXAMPLE_ROBOT_DATA)
    except importlib.metadata.PackageNotFoundError:
        return None
    folder = pathlib.Path(str(dist.locate_file(f"cmeel.prefix/share/{EXAMPLE_ROBOT_DATA}")))
    return folder if (folder / "robots").is_dir() else None


def fill_package_map(package_map, config: UserArm, source_dir: pathlib.Path) -> None:
    register_package(package_map)
    for name, folder in config.packages.items():
        path = (source_dir / folder).resolve()
        if not path.is_dir():
            raise ModelError(f"robot.packages.{name}: no folder {path}")
        if package_map.Contains(name):
            package_map.Remove(name)
        package_map.Add(name, str(path))
    found = example_robot_data_dir()
    if found is not None and not package_map.Contains(EXAMPLE_ROBOT_DATA):
        package_map.Add(EXAMPLE_ROBOT_DATA, str(found))


def find_model_file(package_map, config: UserArm, source_dir: pathlib.Path) -> pathlib.Path:
    """The file ``robot.file`` names (checked to exist and to be URDF or SDFormat)."""
    url = config.file.strip()
    if url.startswith("package://"):
        name = url.removeprefix("package://").split("/", 1)[0]
        if not package_map.Contains(name):
            hint = " (pip install 'drake_hfp[arms]' installs it)" if name == EXAMPLE_ROBOT_DATA else ""
            raise ModelError(
                f"robot.file: {url}: unknown package {name!r}{hint}; give its folder in robot.packages "
                f"(known: {', '.join(sorted(package_map.GetPackageNames()))})"
            )
        path = pathlib.Path(package_map.ResolveUrl(url))
    elif "://" in url:
        raise ModelError(f"robot.file: {url}: give a path or a package:// URL")
    else:
        path = (source_dir / url).resolve()
    if not path.is_file():
        raise ModelError(f"robot.file: no file {path}" + (f" ({url})" if url != str(path) else ""))
    if path.suffix.lower() not in (".urdf", ".sdf"):
        raise ModelError(f"robot.file: {path.name}: a model file is URDF (.urdf) or SDFormat (.sdf)")
    return path


def model_file_path(config: UserArm, source_dir: pathlib.Path) -> pathlib.Path:
    """The model file ``robot.file`` names, resolved as the arm's loading resolves it.

    Raises:
        ModelError: naming ``robot.file`` or ``robot.packages.NAME``.
    """
    parser = Parser(MultibodyPlant(0.0))
    fill_package_map(parser.package_map(), config, pathlib.Path(source_dir))
    return find_model_file(parser.package_map(), config, pathlib.Path(source_dir))


DRAKE_NS = "http://drake.mit.edu"


def read_xml(path: pathlib.Path) -> ET.Element:
    """The file's XML tree; ``drake:`` elements keep their prefix (Drake reads them by it)."""
    text = path.read_text()
    if "xmlns:drake" not in text:  # Drake's parser takes drake: tags without the declaration
        text = re.sub(r"<(robot|sdf)\b", rf'<\1 xmlns:drake="{DRAKE_NS}"', text, count=1)
    try:
        return ET.fromstring(text)
    except ET.ParseError as error:
        raise ModelError(f"robot.file: {path} is not readable XML ({error})") from None


_COLLISION = re.compile(r"<collision\b(?:[^>]*/>|.*?</collision\s*>)", re.S)


# A real controller's soft limits (ROS's <safety_controller>), which Drake's parser ignores with a warning.
_SAFETY_CONTROLLER = re.compile(r"<safety_controller\b(?:[^>]*/>|.*?</safety_controller\s*>)", re.S)


_URDF_MESH_FILE = re.compile(r"""(<mesh\b[^>]*?\bfilename\s*=\s*)(["'])(.*?)\2""", re.S)


_SDF_URI = re.compile(r"(<uri>\s*)(.*?)(\s*</uri>)", re.S)


def _without_collisions(text: str, path: pathlib.Path) -> str:
    """The model's text without its collision geometry (and ROS's ``<safety_controller>`` soft limits, which
    Drake ignores with a warning), its relative mesh paths made file:// URLs.

    The ball is the only collision geometry, as on the PUMA (and Drake 1.51
    cannot make the convex hulls of STL collision meshes such as the Panda's).
    Each removed element leaves its line breaks, so Drake's messages give the
    file's own line numbers.
    """

    def absolute(name: str) -> str:
        # file:// (Drake takes no plain paths in a model given as text)
        return name if "://" in name or not name.strip() else (path.parent / name.strip()).resolve().as_uri()

    text = _COLLISION.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    text = _SAFETY_CONTROLLER.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    text = _URDF_MESH_FILE.sub(lambda m: f"{m.group(1)}{m.group(2)}{absolute(m.group(3))}{m.group(2)}", text)
    return _SDF_URI.sub(lambda m: f"{m.group(1)}{absolute(m.group(2))}{m.group(3)}", text)


class _NameTheFile(logging.Filter):
    """Puts the file's path into Drake's parser messages about the text it was given, and passes each
    kind of warning once (a model repeats one per joint); :attr:`repeats` counts the ones held back."""

    _LOCATION = re.compile(r"^.*?:\d+: ")

    def __init__(self, path: pathlib.Path):
        super().__init__()
        self._literal, self._path = f"<literal-string>{path.suffix.lower()}", str(path)
        self.repeats: dict[str, int] = {}

    def filter(self, record: logging.LogRecord) -> bool:
        if not isinstance(record.msg, str):
            return True
        record.msg = record.msg.replace(self._literal, self._path)
        kind = self._LOCATION.sub("", record.msg)
        if kind in self.repeats:
            self.repeats[kind] += 1
            return False
        self.repeats[kind] = 0
        return True

    def summary(self) -> list[str]:
        """One line per kind of warning that was held back: how many more times the model gave it."""
        return [f"{self._path}: {n} more like: {kind}" for kind, n in self.repeats.items() if n]


def parse_model(parser: Parser, path: pathlib.Path) -> ModelInstanceIndex:
    text = _without_collisions(path.read_text(), path)
    drake_log, name_the_file = logging.getLogger("drake"), _NameTheFile(path)
    drake_log.addFilter(name_the_file)
    try:
        instances = parser.AddModelsFromString(text, path.suffix.lower().lstrip("."))
    except RuntimeError as error:
        message = str(error).replace(name_the_file._literal, str(path)).replace("\n", " ")
        raise ModelError(f"robot.file: Drake cannot load {path}: {message}") from None
    finally:
        drake_log.removeFilter(name_the_file)
    for line in name_the_file.summary():
        drake_log.warning(line)
    if len(instances) != 1:
        raise ModelError(f"robot.file: {path.name} holds {len(instances)} models; an arm file holds one")
    return instances[0]
