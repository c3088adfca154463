"""Editing a scenario file's YAML text in place: one field replaced, the rest (comments, order, style) kept verbatim."""

import dataclasses
import os
import pathlib
import re

import yaml

from drake_hfp.common.errors import DrakeHfpError
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.scenario.schema import Scenario

__all__ = ["set_task_frame"]


def _dump(scenario: Scenario) -> str:
    from pydrake.common.yaml import yaml_dump_typed

    return yaml_dump_typed(scenario)


def _replace_file(path: pathlib.Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise DrakeHfpError(f"{path}: cannot write the scenario file ({error.strerror})") from None


def _number(x: float) -> str:
    """A float YAML 1.1 reads as a float (a dot, no bare exponent)."""
    text = repr(float(x) + 0.0)
    return text if re.fullmatch(r"-?\d+\.\d+", text) else f"{x:.6f}"


def _offset_text(offset) -> str:
    return "[" + ", ".join(_number(v) for v in offset) + "]"


def _flow_text(offset, yaw: float) -> str:
    return f"{{offset: {_offset_text(offset)}, yaw: {_number(yaw)}}}"


def _end(node) -> int:
    """Where a node's own text ends (a block collection's end mark runs on to the next token)."""
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) and not node.flow_style and node.value:
        last = node.value[-1]
        return _end(last[1] if isinstance(last, tuple) else last)
    return node.end_mark.index


def _child(mapping, key: str):
    """(key node, value node) of a mapping's key, or None."""
    for k, v in mapping.value:
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            return k, v
    return None


def _with_task_frame(text: str, offset, yaw: float, note: str, path) -> str:
    """The file text with task_frame's offset and yaw replaced (or task_frame added at the end)."""
    root = yaml.compose(text, Loader=yaml.SafeLoader)
    if not isinstance(root, yaml.MappingNode):
        raise DrakeHfpError(f"{path}: expected a mapping of scenario fields")
    found = _child(root, "task_frame")
    if found is None:
        return (
            text
            + ("" if text.endswith("\n") or not text else "\n")
            + f"task_frame:\n  offset: {_offset_text(offset)}\n  yaw: {_number(yaw)}\n"
        )
    frame = found[1]
    if (
        not isinstance(frame, yaml.MappingNode)
        or frame.flow_style
        or any(_child(frame, key) is None for key in ("offset", "yaw"))
    ):
        start, end = frame.start_mark.index, _end(frame)
        return text[:start] + _flow_text(offset, yaw) + text[end:]
    yaw_node, offset_node = _child(frame, "yaw")[1], _child(frame, "offset")[1]
    edits = [(yaw_node, _number(yaw))]
    if (
        isinstance(offset_node, yaml.SequenceNode)
        and len(offset_node.value) == 3
        and all(isinstance(item, yaml.ScalarNode) for item in offset_node.value)
    ):  # each number in place: style, comments kept
        edits += [(item, _number(v)) for item, v in zip(offset_node.value, offset)]
    else:
        edits.append((offset_node, _offset_text(offset)))
    for node, value in sorted(edits, key=lambda e: -e[0].start_mark.index):
        end = _end(node)
        if node is yaw_node and note:
            comment, end = _eol_comment(text, end, note)
            value += comment
        text = text[: node.start_mark.index] + value + text[end:]
    return text


def _eol_comment(text: str, end: int, note: str) -> tuple[str, int]:
    """(the note as a comment, end of the replaced span): an earlier place note is replaced, another comment kept."""
    line_end = text.find("\n", end)
    line_end = len(text) if line_end < 0 else line_end
    rest = text[end:line_end]
    if rest.strip() and not rest.strip().startswith("# drake-hfp place"):
        return "", end
    return f"  # drake-hfp place: {note}", line_end


def set_task_frame(path: pathlib.Path, scenario: Scenario, offset: list[float], yaw: float, *, note: str = "") -> None:
    """Sets ``task_frame`` in the scenario file ``path`` to (offset, yaw), everything else kept verbatim.

    The file is loaded again after the edit and must give ``scenario`` with the new task frame; otherwise it
    is put back as it was.

    Raises:
        DrakeHfpError: the scenario was loaded with overrides, or the file cannot be edited in place (a task
            frame built from YAML anchors).
    """
    if scenario.overrides:
        raise DrakeHfpError(
            f"{path}: the scenario was loaded with overrides ({', '.join(scenario.overrides)}); "
            f"place the file's own scenario"
        )
    text = path.read_text()
    new_text = _with_task_frame(text, offset, yaw, note, path)
    expected = dataclasses.replace(
        scenario, task_frame=dataclasses.replace(scenario.task_frame, offset=list(offset), yaw=yaw)
    )
    _replace_file(path, new_text)
    try:
        same = _dump(load_scenario(path)) == _dump(expected)
    except DrakeHfpError:
        same = False
    if not same:
        _replace_file(path, text)
        raise DrakeHfpError(
            f"{path}: task_frame: cannot be updated in place (is it built from YAML anchors?); "
            f"set it by hand: task_frame: {_flow_text(offset, yaw)}"
        )
