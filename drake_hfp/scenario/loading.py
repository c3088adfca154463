"""Scenario files: found by name or path, read strictly, copied for editing."""

import pathlib
import re

from pydrake.common.yaml import yaml_load_typed

from drake_hfp.common.errors import ScenarioError
from drake_hfp.common.typed_yaml import check_typed, read_yaml_file
from drake_hfp.control.config import validate_config
from drake_hfp.scenario.overrides import apply_overrides
from drake_hfp.scenario.record import check_copied_meshes
from drake_hfp.scenario.schema import Scenario

__all__ = ["load_scenario", "copy_scenario"]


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
    from drake_hfp.common.resources import DIAGRAMS_DIR, find_named_yaml

    return find_named_yaml(name_or_path, DIAGRAMS_DIR, "scenario", "scenarios", ScenarioError)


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
        check_typed(data, Scenario, "")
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


def scenario_folder(scenario: Scenario) -> pathlib.Path | None:
    """The folder a scenario's relative paths are relative to (its file's), None for one built in code."""
    return scenario.source_path.parent if scenario.source_path is not None else None
