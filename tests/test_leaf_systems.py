"""Every LeafSystem of the package is named by a test module (the standard: a unit test on each LeafSystem)."""

import importlib
import pathlib
import pkgutil
import re

from pydrake.systems.framework import LeafSystem

import drake_hfp

TESTS = pathlib.Path(__file__).resolve().parent


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def package_leaf_systems() -> set[type]:
    """The LeafSystem subclasses defined in drake_hfp, with every module of the package imported."""
    for module in pkgutil.walk_packages(drake_hfp.__path__, "drake_hfp."):
        importlib.import_module(module.name)
    return {cls for cls in _subclasses(LeafSystem) if cls.__module__.split(".")[0] == "drake_hfp"}


def test_every_leaf_system_is_named_by_a_test_module():
    """Each LeafSystem subclass of the package appears by name in some tests/test_*.py other than this one."""
    texts = {
        path.name: path.read_text() for path in TESTS.glob("test_*.py") if path.name != pathlib.Path(__file__).name
    }
    systems = package_leaf_systems()
    names = {cls.__name__ for cls in systems}
    assert {
        "ToolHybrid",
        "TaskHybrid",
        "ToolComputedTorque",
        "TaskComputedTorque",
        "JointComputedTorque",
        "ContactGroundTruth",
    } <= names, names
    unnamed = sorted(
        f"{cls.__module__}.{cls.__qualname__}"
        for cls in systems
        if not any(re.search(rf"\b{re.escape(cls.__name__)}\b", text) for text in texts.values())
    )
    assert not unnamed, f"LeafSystems that no test module names: {unnamed}"
