"""The controllers' kinds and the check of their configs (scenario.py loads the configs and calls it).

Each controller config class declares its :class:`ControllerKind` as ``KIND``
(:data:`JOINT_CT`, :data:`TASK_CT`, :data:`TOOL_CT`, :data:`TASK_HYBRID`,
:data:`TOOL_HYBRID`); :func:`validate_config` checks a loaded config and every
nested one, naming the dotted field.
"""

import dataclasses
import inspect

__all__ = ["ControllerKind", "JOINT_CT", "TASK_CT", "TOOL_CT", "TASK_HYBRID", "TOOL_HYBRID", "validate_config"]


@dataclasses.dataclass(frozen=True)
class ControllerKind:
    """What a controller config configures, declared by each config class as ``KIND`` (never guessed from its fields).

    The five kinds are the constants below (:data:`TOOL_HYBRID`, ...).
    """

    # The space the control law is written in: "joint", "task" or "tool".
    space: str
    # True for the hybrid force/position controllers (force loop, impact switch, wrench and f_des inputs).
    hybrid: bool = False


JOINT_CT = ControllerKind("joint")
TASK_CT = ControllerKind("task")
TOOL_CT = ControllerKind("tool")
TASK_HYBRID = ControllerKind("task", hybrid=True)  # pushes along a fixed task direction (push_direction)
TOOL_HYBRID = ControllerKind("tool", hybrid=True)  # pushes along its tool-frame force axis


def validate_config(config, path: str = "") -> None:
    """Calls ``validate()`` on a config dataclass and every nested one.

    YAML loading sets fields after construction, so ``__post_init__`` alone
    does not see loaded values; call this after loading. A ValueError is
    re-raised with the dotted field path of the config in front, e.g.
    ``controller.force: kpf must be >= 0; got -1``.
    """
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            validate_config(value, f"{path}{field.name}.")
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if dataclasses.is_dataclass(item):
                    validate_config(item, f"{path}{field.name}[{i}].")
    if _has_plain_validate(config):
        try:
            config.validate()
        except ValueError as error:
            raise ValueError(f"{path.rstrip('.')}: {error}" if path else str(error)) from None


def _has_plain_validate(config) -> bool:
    """True when ``config.validate()`` can be called without arguments."""
    method = getattr(config, "validate", None)
    if method is None:
        return False
    params = inspect.signature(method).parameters.values()
    return all(p.default is not inspect.Parameter.empty or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in params)
