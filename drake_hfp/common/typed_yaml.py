"""The typed-YAML checker: raw YAML data checked against dataclasses and Drake config structs, with field paths."""

import dataclasses
import pathlib
import typing

import yaml
from pydrake.common.yaml import yaml_load_data

from drake_hfp.common.errors import ScenarioError

__all__ = [
    "check_typed",
    "get_field",
    "field_names",
    "struct_fields",
    "union_members",
    "type_name",
    "is_number_text",
    "read_yaml_file",
    "duplicate_key",
    "field_parent",
    "takes_float",
]


def type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def union_members(t) -> tuple:
    origin = typing.get_origin(t)
    if origin in (typing.Union, __import__("types").UnionType):
        return typing.get_args(t)
    return ()


def struct_fields(schema) -> dict | None:
    """{name: type} of a dataclass or of a Drake config struct (its ``__fields__``); None for other types."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    if isinstance(schema, type) and hasattr(schema, "__fields__"):  # e.g. MultibodyPlantConfig
        return {f.name: f.type for f in schema.__fields__}
    return None


def check_typed(data, schema, path: str) -> None:
    """Raises ScenarioError-like ValueError('path: problem') when data does not fit schema."""
    members = union_members(schema)
    if members:
        non_none = [m for m in members if m is not type(None)]
        if data is None and type(None) in members:
            return
        if len(non_none) == 1:
            return check_typed(data, non_none[0], path)
        tag = data.get("_tag") if isinstance(data, dict) else None
        names = {f"!{type_name(m)}": m for m in non_none}
        if tag is None:  # Drake's convention: an untagged value is of the first kind
            tag = f"!{type_name(non_none[0])}"
        if tag not in names:
            raise ValueError(f"{path}: unknown kind {tag}; allowed: {', '.join(sorted(names))}")
        return check_typed({k: v for k, v in data.items() if k != "_tag"}, names[tag], path)
    fields = struct_fields(schema)
    if fields is not None:
        if not isinstance(data, dict):
            raise ValueError(f"{path or 'the file'}: expected a mapping of {type_name(schema)} fields")
        for key, value in data.items():
            if key == "_tag":
                raise ValueError(f"{path}: a tag {value} is not expected here")
            if key not in fields:
                raise ValueError(f"{path + '.' if path else ''}{key}: unknown field; allowed: {', '.join(fields)}")
            check_typed(value, fields[key], f"{path + '.' if path else ''}{key}")
        return
    origin = typing.get_origin(schema)
    if origin is list:
        if not isinstance(data, list):
            raise ValueError(f"{path}: expected a list; got {data!r}")
        (item,) = typing.get_args(schema)
        for i, value in enumerate(data):
            check_typed(value, item, f"{path}[{i}]")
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
    duplicate = duplicate_key(yaml.compose(text, Loader=yaml.SafeLoader), "")
    if duplicate:
        raise error(f"{path}: {duplicate}")
    return text, ({} if data is None else data)


def duplicate_key(node, path: str) -> str | None:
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
        found = duplicate_key(child_node, child_path)
        if found:
            return found
    return None


def field_parent(obj, key: str) -> tuple[object, str]:
    """(the object holding the field, its last name or list index) of a dotted key with list indices."""
    parts = key.replace("]", "").replace("[", ".").split(".")
    target = obj
    for part in parts[:-1]:
        target = target[int(part)] if part.isdigit() else get_field(target, part, key)
    return target, parts[-1]


def takes_float(obj, key: str) -> bool:
    """True when the field at ``key`` (dotted, list indices) is a float, or an optional float."""
    target, last = field_parent(obj, key)
    if last.isdigit():
        return isinstance(target[int(last)], float)
    get_field(target, last, key)
    schema = struct_fields(type(target))[last]
    return schema is float or float in union_members(schema)


def field_names(obj) -> list[str]:
    """Fields of a dataclass or of a Drake config struct (its __fields__)."""
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    return [f.name for f in getattr(type(obj), "__fields__", ())]


def get_field(obj, name: str, key: str):
    names = field_names(obj)
    if name not in names:
        raise ScenarioError(f"--set {key}: unknown field {name!r}; allowed: {', '.join(names) or 'none'}")
    return getattr(obj, name)
