"""Shared test machinery: the check of each LeafSystem's fixed-input test (tests/fixed_inputs.py)."""

import pytest
from fixed_inputs import MARKER, recording_fixed_input_evals


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        f"{MARKER}(*classes): the test evaluates an output of each LeafSystem class on a context whose every "
        "input is fixed (FixValue); checked while it runs",
    )


@pytest.fixture(autouse=True)
def _fixed_input_evals(request):
    """For a test marked fixed_input: fails it unless each class it names was evaluated on fixed inputs."""
    classes = [cls for marker in request.node.iter_markers(MARKER) for cls in marker.args]
    if not classes:
        yield
        return
    with recording_fixed_input_evals() as evaluated:
        yield
    missing = [cls.__name__ for cls in classes if cls not in evaluated]  # the class itself, not a subclass
    if missing:
        pytest.fail(f"marked {MARKER} but evaluated no output of {missing} on a context with every input fixed")
