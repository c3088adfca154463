"""Every LeafSystem of the package has a fixed-input unit test: a test marked ``fixed_input`` with its class,
which fails unless it evaluates an output of that class on a context with every input fixed (fixed_inputs.py)."""

import importlib
import inspect
import pathlib
import pkgutil

import pytest
from fixed_inputs import MARKER, recording_fixed_input_evals
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import Adder, ConstantVectorSource

import drake_hfp
from drake_hfp.systems.controllers.base import TorqueController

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


def _marks(obj) -> list:
    return [mark for mark in getattr(obj, "pytestmark", []) if mark.name == MARKER]


def marked_classes() -> dict[type, list[str]]:
    """Each class named by a fixed_input mark of a test in tests/test_*.py, with the tests that name it."""
    named: dict[type, list[str]] = {}
    for path in sorted(TESTS.glob("test_*.py")):
        module = importlib.import_module(path.stem)
        for name, test in inspect.getmembers(module, inspect.isfunction):
            if name.startswith("test_") and test.__module__ == module.__name__:
                for mark in _marks(module) + _marks(test):
                    for cls in mark.args:
                        named.setdefault(cls, []).append(f"{path.name}::{name}")
    return named


def test_every_leaf_system_has_a_fixed_input_test():
    """Each LeafSystem of the package is named by a fixed_input mark, but for the controllers' abstract bases
    (no compiled step of their own: TorqueController, PoseReferenceController), which run in their subclasses."""
    systems = package_leaf_systems()
    assert {
        "ToolHybrid",
        "TaskHybrid",
        "ToolComputedTorque",
        "TaskComputedTorque",
        "JointComputedTorque",
        "ContactGroundTruth",
    } <= {cls.__name__ for cls in systems}
    abstract = {cls for cls in systems if issubclass(cls, TorqueController) and cls.STEP is None}
    assert {cls.__name__ for cls in abstract} == {"TorqueController", "PoseReferenceController"}
    concrete = systems - abstract
    named = marked_classes()
    untested = sorted(f"{cls.__module__}.{cls.__qualname__}" for cls in concrete if cls not in named)
    assert not untested, f"LeafSystems without a fixed_input test: {untested}"


def test_the_recorder_needs_every_input_fixed_and_an_output_evaluated():
    """What the fixed_input check counts: an Eval on a context whose every input is fixed; not one with an
    input left unfixed, nor fixed inputs without an Eval."""
    adder, source = Adder(2, 1), ConstantVectorSource([1.0])
    with recording_fixed_input_evals() as evaluated:
        context = adder.CreateDefaultContext()
        adder.get_input_port(0).FixValue(context, [1.0])
        with pytest.raises(RuntimeError):
            adder.get_output_port().Eval(context)  # input 1 not connected: Drake refuses, nothing counted
        assert evaluated == set()
        adder.get_input_port(1).FixValue(context.Clone(), [2.0])  # another context
        assert evaluated == set()
        adder.get_input_port(1).FixValue(context, [2.0])
        assert evaluated == set()  # fixed, not evaluated yet
        assert adder.get_output_port().Eval(context)[0] == 3.0
        source.get_output_port().Eval(source.CreateDefaultContext())  # no inputs: its own context is enough
    assert evaluated == {Adder, ConstantVectorSource}
