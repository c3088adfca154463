"""Overrides: ``key=value`` strings (dotted paths, list indices, YAML values) applied to a loaded scenario."""

import dataclasses

from pydrake.common.yaml import yaml_load_data, yaml_load_typed

from drake_hfp.common.errors import ScenarioError
from drake_hfp.common.typed_yaml import check_typed, field_parent, get_field, struct_fields
from drake_hfp.scenario.schema import Scenario

__all__ = ["apply_overrides"]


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


def _set_path(obj, key: str, value, text: str) -> None:
    target, last = field_parent(obj, key)
    if last.isdigit():
        target[int(last)] = float(value)
        return
    get_field(target, last, key)
    schema = struct_fields(type(target))[last]
    try:
        check_typed(value, schema, key)
    except ValueError as error:
        raise ScenarioError(f"--set {error}") from None
    setattr(target, last, _typed_value(schema, text))
