"""The run folder as the record of an experiment: a scenario.yaml that re-runs anywhere, the code's revision.

The run folder's ``scenario.yaml`` is the resolved scenario (every field, the
overrides applied) written so that ``drake-hfp run runs/X/scenario.yaml`` gives
the same log from any folder (docs/running.md, "The run folder"):

* every kind picked by a tag keeps its tag (``!Hold {...}``, also for the kind
  an untagged value would give), and text stays UTF-8;
* a user mesh given by a file path is copied into the run folder
  (``surface_<i>_<name>``), the copy is what ``file`` names, and a comment
  gives the copy's name, the original's absolute path and its SHA-256, which a
  re-run checks the copy against (:func:`check_copied_meshes`); ``package://``
  meshes are part of the code, whose revision metrics.json's ``versions`` records;
* a user arm's model file (``robot: !UserArm``) and its package folders are
  written as absolute paths, and a comment gives the model file's path and
  SHA-256 (a ``package://`` URL is kept, with the file it resolves to).
"""

import dataclasses
import hashlib
import pathlib
import re
import shutil
import subprocess
import typing

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_data

from drake_hfp.common.resources import PACKAGE_DIR
from drake_hfp.surfaces.descriptions import UserMesh
from drake_hfp.surfaces.meshes import resolve_mesh_path

__all__ = [
    "scenario_tree",
    "tagged_scenario_yaml",
    "copy_user_meshes",
    "check_copied_meshes",
    "record_user_arm",
    "git_revision",
    "file_sha256",
]

#: The scenario.yaml comment of a copied mesh: its index, the copy's name, the original and its SHA-256.
_COPY_NOTE = re.compile(r"^# surfaces\[(\d+)\]\.file: (.+), a copy of (.+) \(sha256 ([0-9a-f]{64})\)$", re.MULTILINE)


class _TaggedDumper(yaml.SafeDumper):
    """PyYAML's safe dumper with Drake's layout (block mappings, flow lists of scalars) and ``_tag`` as a tag."""

    def represent_tagged(self, data: dict):
        if "_tag" not in data:
            return self.represent_dict(data)
        return self.represent_mapping(data["_tag"], {k: v for k, v in data.items() if k != "_tag"})

    def serialize_node(self, node, parent, index):
        if isinstance(node, yaml.MappingNode):
            node.flow_style = len(node.value) == 0
        return super().serialize_node(node, parent, index)


_TaggedDumper.add_representer(dict, _TaggedDumper.represent_tagged)


def _union_kinds(schema) -> tuple:
    """The non-None members of a Union type (empty for any other type)."""
    if typing.get_origin(schema) in (typing.Union, __import__("types").UnionType):
        return tuple(m for m in typing.get_args(schema) if m is not type(None))
    return ()


def _add_tags(value, schema, tree) -> None:
    """Gives every mapping of a Union field its kind's tag (Drake leaves the first kind untagged)."""
    if isinstance(tree, dict) and dataclasses.is_dataclass(value):
        if len(_union_kinds(schema)) > 1:
            tree.setdefault("_tag", f"!{type(value).__name__}")
        hints = typing.get_type_hints(type(value))
        for field in dataclasses.fields(value):
            if field.name in tree:
                _add_tags(getattr(value, field.name), hints[field.name], tree[field.name])
    elif isinstance(tree, list) and typing.get_origin(schema) is list:
        (item,) = typing.get_args(schema)
        for v, t in zip(value, tree):
            _add_tags(v, item, t)


def scenario_tree(scenario) -> dict:
    """The resolved scenario as plain YAML data, every Union value with its tag (``_tag``)."""
    tree = yaml_load_data(yaml_dump_typed(scenario))
    _add_tags(scenario, type(scenario), tree)
    return tree


def tagged_scenario_yaml(tree: dict) -> str:
    """YAML text of :func:`scenario_tree`'s data: tags kept, UTF-8 text unescaped, Drake's layout."""
    return yaml.dump(
        tree, Dumper=_TaggedDumper, default_flow_style=None, sort_keys=False, allow_unicode=True, width=100
    )


def file_sha256(path: pathlib.Path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def copy_user_meshes(scenario, tree: dict, folder: pathlib.Path) -> list[str]:
    """Copies each user mesh given by a file path into ``folder`` and points ``tree``'s ``file`` at the copy.

    Returns a comment line per copied mesh: the original's absolute path and its SHA-256.
    """
    source = scenario.source_path
    base_dir = source.parent if source is not None else None
    notes = []
    for i, surface in enumerate(scenario.surfaces):
        if not isinstance(surface, UserMesh) or surface.file.startswith("package://"):
            continue
        original = resolve_mesh_path(surface.file, base_dir)
        name = f"surface_{i}_{original.name}"
        shutil.copyfile(original, folder / name)
        tree["surfaces"][i]["file"] = name
        notes.append(f"# surfaces[{i}].file: {name}, a copy of {original} (sha256 {file_sha256(original)})")
    return notes


def record_user_arm(scenario, tree: dict) -> list[str]:
    """A user arm's paths in ``tree`` made absolute; a comment line with its model file's path and SHA-256.

    Returns no line for the PUMA (its model is part of the code).
    """
    from drake_hfp.robots.config import UserArm
    from drake_hfp.robots.model_file import model_file_path

    arm = scenario.robot
    if not isinstance(arm, UserArm):
        return []
    base_dir = scenario.source_path.parent if scenario.source_path is not None else pathlib.Path.cwd()
    path = model_file_path(arm, base_dir)
    section = tree["robot"]
    if not arm.file.strip().startswith("package://"):
        section["file"] = str(path)
    section["packages"] = {name: str((base_dir / folder).resolve()) for name, folder in arm.packages.items()}
    return [f"# robot.file: {path} (sha256 {file_sha256(path)})"]


def check_copied_meshes(scenario, text: str, path: pathlib.Path) -> None:
    """Checks each mesh copy a run folder's scenario.yaml records against the SHA-256 recorded with it.

    Args:
        scenario: the scenario loaded from ``text``.
        text: the scenario file's text (its comments name the copies, as :func:`copy_user_meshes` wrote them).
        path: the scenario file (the copies are beside it).

    Raises:
        ValueError: naming the copy whose contents differ from the recorded ones (or ``robot.file``, for
        a user arm's model file that changed). A copy that the scenario no longer names (an override),
        or that is missing (the mesh loader says so), is not checked.
    """
    for match in _COPY_NOTE.finditer(text):
        i, name, original, recorded = int(match[1]), match[2], match[3], match[4]
        surfaces = scenario.surfaces
        if i >= len(surfaces) or not isinstance(surfaces[i], UserMesh) or surfaces[i].file != name:
            continue
        copy = path.parent / name
        if copy.is_file() and file_sha256(copy) != recorded:
            raise ValueError(
                f"surfaces[{i}].file: {copy.resolve()} is not the mesh this run folder recorded: its SHA-256 "
                f"{file_sha256(copy)} differs from the {recorded} of the copy of {original}"
            )
    _check_recorded_arm(scenario, text)


#: The scenario.yaml comment of a user arm's model file: its path and SHA-256.
_ARM_NOTE = re.compile(r"^# robot\.file: (.+) \(sha256 ([0-9a-f]{64})\)$", re.MULTILINE)


def _check_recorded_arm(scenario, text: str) -> None:
    """A run folder's user arm model file must still be the one its scenario.yaml recorded (same SHA-256)."""
    from drake_hfp.robots.config import UserArm

    match = _ARM_NOTE.search(text)
    arm = scenario.robot
    if match is None or not isinstance(arm, UserArm):
        return
    model = pathlib.Path(match[1])
    if model.is_file() and file_sha256(model) != match[2]:
        raise ValueError(
            f"robot.file: {model} is not the model this run folder recorded: its SHA-256 {file_sha256(model)} "
            f"differs from the recorded {match[2]}"
        )


def git_revision() -> str | None:
    """The checkout's revision (``git describe --always --dirty``) when drake_hfp runs from one, else None."""
    root = PACKAGE_DIR.parent
    if not (root / ".git").exists() or not (root / "pyproject.toml").is_file():
        return None
    try:
        done = subprocess.run(
            ["git", "-C", str(root), "describe", "--always", "--dirty", "--abbrev=40"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout.strip() or None if done.returncode == 0 else None
