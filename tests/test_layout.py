"""The control step's vector layouts: offsets from one declared field list, each field its own slots."""

import re

import numba
import numpy as np
import pytest

from drake_hfp.common.resources import PACKAGE_DIR
from drake_hfp.control import vectors
from drake_hfp.control.hybrid import HYBRID_STATE_LAYOUT
from drake_hfp.control.layout import Layout


@pytest.fixture(scope="module")
def puma_model():
    from drake_hfp.control.model import ControllerModel

    return ControllerModel()


DEMO = Layout("Demo", (("A", 1, "a scalar"), ("B", 3, "a vector"), ("C", 9, "a 3×3 matrix")))
D = DEMO.slots


def test_offsets_are_laid_side_by_side():
    assert (DEMO["A"].start, DEMO["B"].start, DEMO["C"].start, DEMO.size) == (0, 1, 4, 13)
    assert D.A == 0 and D.B == slice(1, 4) and D.C == slice(4, 13) and D.SIZE == 13


def test_bad_fields_are_refused():
    with pytest.raises(ValueError, match="declared twice"):
        Layout("Bad", (("A", 1, ""), ("A", 2, "")))
    with pytest.raises(ValueError, match="B: size"):
        Layout("Bad", (("B", 0, ""),))


@numba.njit
def _read(v):
    return v[D.A] + v[D.B][2] + v[D.C].reshape((3, 3))[2, 2]


def test_slots_index_compiled_code():
    v = np.arange(13.0)
    assert _read(v) == 0.0 + 3.0 + 12.0


@pytest.mark.parametrize(
    "layout, names",
    [(vectors.INPUTS, "U"), (vectors.PARAMETERS, "P"), (vectors.WORK, "W"), (HYBRID_STATE_LAYOUT, "X|HybridState")],
)
def test_every_field_of_the_step_layouts_is_used(layout, names):
    """No dead slot: each field has its meaning and is indexed by name (``P.KP``, ``HybridState.MODE``) somewhere
    in the package's code, through the names its slots go by there."""
    code = "\n".join(path.read_text(encoding="utf-8") for path in PACKAGE_DIR.rglob("*.py"))
    unused = [name for name in layout.fields if not re.search(rf"\b(?:{names})\.{name}\b", code)]
    assert not unused, f"{layout.name}: fields no code indexes: {unused}"
    assert all(field.doc for field in layout.fields.values())


#: The field of the step's input vector each port's value must land in (as the compiled step reads it).
PORT_TO_FIELD = {
    "estimated_state": "QV",
    "y_des": "REF",
    "ydot_des": "REF_DOT",
    "yddot_des": "REF_DDOT",
    "q_des": "REF",
    "qdot_des": "REF_DOT",
    "qddot_des": "REF_DDOT",
    "wrench_C": "WRENCH",
    "f_des": "F_DES",
    "f_des_dot": "F_DES_DOT",
}


@pytest.mark.parametrize(
    "name", ["JointComputedTorque", "TaskComputedTorque", "ToolComputedTorque", "TaskHybrid", "ToolHybrid"]
)
def test_controller_inputs_land_in_their_fields(name, puma_model):
    """Each input port's fixed value is copied into the leading entries of its field of u, the rest left 0."""
    import importlib

    module = {
        "JointComputedTorque": "joint_ct",
        "TaskComputedTorque": "task_ct",
        "ToolComputedTorque": "tool_ct",
        "TaskHybrid": "task_hybrid",
        "ToolHybrid": "tool_hybrid",
    }[name]
    controller = getattr(importlib.import_module(f"drake_hfp.systems.controllers.{module}"), name)(puma_model)
    context = controller.CreateDefaultContext()
    expected = np.zeros(vectors.U_SIZE)
    for i in range(controller.num_input_ports()):
        port = controller.get_input_port(i)
        value = 0.1 * (i + 1) + 0.01 * np.arange(port.size())
        port.FixValue(context, value)
        field = vectors.INPUTS[PORT_TO_FIELD[port.get_name()]]
        assert port.size() <= field.size, port.get_name()
        expected[field.start : field.start + port.size()] = value
    u = controller._read_inputs(context).copy()
    expected[vectors.U.T] = context.get_time()
    expected[vectors.U.HAS_WRENCH] = u[vectors.U.HAS_WRENCH]
    np.testing.assert_array_equal(u, expected)
