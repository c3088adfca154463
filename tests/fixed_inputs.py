"""The fixed-input test of a LeafSystem, recognised by what it runs.

A test marked ``@fixed_input_test(SomeLeafSystem, ...)`` (the pytest mark ``fixed_input``) must, for each class named, evaluate an
output port (``OutputPort.Eval``) of a system of that class on a context whose every input port was given
a value with ``InputPort.FixValue`` (a system without inputs: any context of its own). tests/conftest.py
records those calls while the marked test runs and fails the test when a class was not so evaluated;
tests/test_leaf_systems.py checks that every LeafSystem of the package has such a test.
"""

import contextlib

import pytest
from pydrake.systems.framework import InputPort, OutputPort

__all__ = ["fixed_input_test", "recording_fixed_input_evals", "MARKER"]

MARKER = "fixed_input"


def fixed_input_test(*classes: type):
    """The mark of a fixed-input test of these LeafSystem classes (``with_args``: a class alone is not a mark)."""
    return getattr(pytest.mark, MARKER).with_args(*classes)


@contextlib.contextmanager
def recording_fixed_input_evals():
    """While the block runs, the set it yields gets the class of each system evaluated on fixed inputs."""
    fixed: dict[int, tuple[object, set[int]]] = {}  # id(context) → (context, fixed port indices)
    evaluated: set[type] = set()
    fix_value, evaluate = InputPort.FixValue, OutputPort.Eval

    def recording_fix_value(port, context, value):
        entry = fixed.setdefault(id(context), (context, set()))  # the context is kept: its id stays its own
        entry[1].add(int(port.get_index()))
        return fix_value(port, context, value)

    def recording_eval(port, context):
        system = port.get_system()
        inputs = set(range(system.num_input_ports()))
        if inputs <= fixed.get(id(context), (None, set()))[1]:
            evaluated.add(type(system))
        return evaluate(port, context)

    InputPort.FixValue, OutputPort.Eval = recording_fix_value, recording_eval
    try:
        yield evaluated
    finally:
        InputPort.FixValue, OutputPort.Eval = fix_value, evaluate
