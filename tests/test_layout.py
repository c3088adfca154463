"""The control step's vector layouts: offsets from one declared field list, each field its own slots."""

import re

import numba
import numpy as np
import pytest

from drake_hfp.control import control_step as cs
from drake_hfp.control.layout import Layout
from drake_hfp.resources import PACKAGE_DIR
from drake_hfp.systems.hybrid_common import HYBRID_STATE_LAYOUT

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
    [(cs.INPUTS, "U"), (cs.PARAMETERS, "P"), (cs.WORK, "W"), (HYBRID_STATE_LAYOUT, "X|HybridState")],
)
def test_every_field_of_the_step_layouts_is_used(layout, names):
    """No dead slot: each field has its meaning and is indexed by name (``P.KP``, ``HybridState.MODE``) somewhere
    in the package's code, through the names its slots go by there."""
    code = "\n".join(path.read_text(encoding="utf-8") for path in PACKAGE_DIR.rglob("*.py"))
    unused = [name for name in layout.fields if not re.search(rf"\b(?:{names})\.{name}\b", code)]
    assert not unused, f"{layout.name}: fields no code indexes: {unused}"
    assert all(field.doc for field in layout.fields.values())


@pytest.mark.parametrize(
    "name", ["JointComputedTorque", "TaskComputedTorque", "ToolComputedTorque", "TaskHybrid", "ToolHybrid"]
)
def test_controller_inputs_follow_the_input_layout(name):
    """The controllers copy their ports into u in the order of INPUTS: the layout has the same order."""
    import drake_hfp.systems as systems

    sizes = [size for _, size in getattr(systems, name).INPUTS]
    starts = list(np.cumsum([0, *sizes])[:-1])
    fields = ("Q", "REF", "REF_DOT", "REF_DDOT", "WRENCH", "F_DES", "F_DES_DOT")[: len(sizes)]
    assert starts == [cs.INPUTS[n].start for n in fields]
    assert sizes[1:] == [cs.INPUTS[n].size for n in fields[1:]]
