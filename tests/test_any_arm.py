"""Any arm end to end: the wide damped inverse and its null space, a 7-joint controller against Drake's
dynamics, an arm of the test's own URDF running the table press, the run record, and bad input."""

import math
import pathlib

import numpy as np
import pytest
from controller_helpers import R_oat, actuation, exp_so3, log_so3, oat_of, start
from pydrake.multibody.tree import JacobianWrtVariable

from drake_hfp.cli import main
from drake_hfp.common.errors import ScenarioError
from drake_hfp.common.resources import DIAGRAMS_DIR
from drake_hfp.control import linalg
from drake_hfp.control.model import ControllerModel
from drake_hfp.robots.config import UserArm
from drake_hfp.run.simulate import simulate
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.systems.controllers.base import POSTURE_GAINS
from drake_hfp.systems.controllers.tool_ct import ToolComputedTorque, ToolComputedTorqueConfig

RNG = np.random.default_rng(11)
PANDA = UserArm(
    file="package://example-robot-data/robots/panda_description/urdf/panda.urdf",
    base="panda_link0",
    flange="panda_hand_tcp",
)
Q_PANDA = np.array([0.2, -0.4, 0.1, -2.0, 0.1, 1.8, 0.6])


# ----------------------------------------------------------------------------
# The compiled wide solve.


@pytest.mark.parametrize("smallest, damped", [(1.0, False), (0.3, False), (1e-3, True), (0.0, True)])
def test_wide_damped_solve_is_the_pseudo_inverse_or_the_damped_formula(smallest, damped):
    """6×7 J: above the threshold x = J⁺ b; below it Jᵀ(JJᵀ + λ²I)⁻¹ b, λ² = λ_max²(1 − w/w₀)², w = √det(JJᵀ)."""
    U, _ = np.linalg.qr(RNG.normal(size=(6, 6)))
    V, _ = np.linalg.qr(RNG.normal(size=(7, 7)))
    sigma = np.array([1.5, 1.2, 1.0, 0.9, 0.8, smallest])
    J = U @ np.hstack([np.diag(sigma), np.zeros((6, 1))]) @ V.T
    b = RNG.normal(size=6)
    w0, lam_max = 0.05, 0.04
    x = np.empty(7)
    lam2 = linalg.damped_wide_solve_into(J, b, w0, lam_max, x, np.empty((6, 6)), np.empty((6, 6)), np.empty(6))
    w = float(np.prod(sigma))
    if damped:
        expected_lam2 = lam_max**2 * (1 - w / w0) ** 2
        assert lam2 == pytest.approx(expected_lam2, rel=1e-12)
        np.testing.assert_allclose(x, J.T @ np.linalg.solve(J @ J.T + expected_lam2 * np.eye(6), b), atol=1e-12)
    else:
        assert lam2 == 0.0
        np.testing.assert_allclose(x, np.linalg.pinv(J) @ b, atol=1e-12)


# ----------------------------------------------------------------------------
# A 7-joint controller against Drake's own dynamics of the arm.


@pytest.fixture(scope="module")
def panda_model():
    return ControllerModel(robot=PANDA, q_nominal=Q_PANDA + np.array([0.1, 0.1, -0.2, 0.1, 0.0, -0.1, 0.3]))


def _drake_terms(model, q):
    """(M, C q̇ = 0 at rest, τ_g, J of C in T expressed in C (v; ω), R_TC, p_TC) from Drake's plant."""
    plant, arm = model.plant, model.robot
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    M = plant.CalcMassMatrix(context)
    tau_g = plant.CalcGravityGeneralizedForces(context)
    X_TC = plant.CalcRelativeTransform(context, arm.task, arm.tool_tip)
    J_T = plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kV, arm.tool_tip, np.zeros(3), arm.task, arm.task
    )
    R = X_TC.rotation().matrix()
    L = np.zeros((6, 6))
    L[:3, :3] = L[3:, 3:] = R.T
    return M, tau_g, L @ np.vstack([J_T[3:], J_T[:3]]), R, X_TC.translation()


@pytest.mark.parametrize("delta", [np.zeros(6), np.array([0.004, -0.003, 0.002, 0.02, -0.01, 0.015])])
def test_redundant_tool_ct_is_the_task_law_plus_the_projected_posture_task(panda_model, delta):
    """Panda at rest, tool error δ in C: 𝔍q̈ = Kp δ (eq. 3.4.6) and (I − 𝔍⁺𝔍)q̈ = (I − 𝔍⁺𝔍) Kp,null (q_nom − q)."""
    model, q = panda_model, Q_PANDA
    config = ToolComputedTorqueConfig()
    M, tau_g, J, R, p = _drake_terms(model, q)
    y_des = np.concatenate((p + R @ delta[:3], oat_of(R @ exp_so3(delta[3:]), oat_of(R, np.zeros(3)))))
    controller = ToolComputedTorque(model, config)
    _, ctx = start(
        controller, {"estimated_state": np.concatenate((q, np.zeros(7))), "y_des": y_des, "ydot_des": np.zeros(6),
                     "yddot_des": np.zeros(6)},
    )  # fmt: skip
    tau = actuation(controller, ctx)
    assert tau.shape == (7,)
    qdd = np.linalg.solve(M, tau + tau_g)  # the plant's response at rest (no Coriolis, no joint damping at v = 0)
    e = np.concatenate((R.T @ (y_des[:3] - p), log_so3(R.T @ R_oat(y_des[3:]))))
    np.testing.assert_allclose(e, delta, atol=1e-12)  # the reference's error in C is δ
    np.testing.assert_allclose(J @ qdd, config.gains.kp_array * delta, atol=1e-8)
    N = np.eye(7) - np.linalg.pinv(J) @ J
    z = POSTURE_GAINS[0] * (model.q_nominal - q)
    np.testing.assert_allclose(N @ qdd, N @ z, atol=1e-8)
    assert np.linalg.norm(N @ z) > 0.5  # the posture task is really there


def test_controller_model_of_the_panda_has_its_joints_and_limits(panda_model):
    """The Panda's model: 7 joints, effort limits from its URDF, the posture given."""
    assert panda_model.num_joints == 7
    np.testing.assert_array_equal(panda_model.effort_limits, [87.0] * 4 + [12.0] * 3)
    assert panda_model.q_nominal.shape == (7,)


# ----------------------------------------------------------------------------
# An arm of the test's own URDF (not from any package) runs the table press.

_LINKS = (  # name, mass kg, the joint to it: axis, origin (xyz) in its parent
    ("shoulder", 4.0, "0 0 1", "0 0 0.30"),
    ("upper_arm", 3.0, "0 1 0", "0 0 0.10"),
    ("forearm", 2.0, "0 1 0", "0 0 0.40"),
    ("wrist_1", 1.0, "0 0 1", "0 0 0.35"),
    ("wrist_2", 0.8, "0 1 0", "0 0 0.05"),
    ("wrist_3", 0.5, "0 0 1", "0 0 0.05"),
    ("flange_link", 0.3, "0 1 0", "0 0 0.05"),
)


def write_own_arm(folder: pathlib.Path, joints: int = 7) -> pathlib.Path:
    """A URDF of its own: a base and ``joints`` revolute joints (yaw, pitch, pitch, roll, pitch, roll[, pitch]),
    each link a rod with its inertia, every joint with limits, speed and effort; the flange is the last link."""
    parts = ['<?xml version="1.0"?>\n<robot name="own_arm">\n', _urdf_link("base", 8.0, 0.1)]
    parent = "base"
    for k, (name, mass, axis, xyz) in enumerate(_LINKS[:joints], start=1):
        parts.append(_urdf_link(name, mass, float(_LINKS[k][3].split()[2]) if k < len(_LINKS) else 0.05))
        effort = 150.0 if k <= 3 else 30.0
        parts.append(
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="{name}"/>'
            f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="-2.9" upper="2.9" velocity="2.5" effort="{effort}"/><dynamics damping="0.1"/></joint>\n'
        )
        parent = name
    parts.append("</robot>\n")
    path = folder / "own_arm.urdf"
    path.write_text("".join(parts))
    return path


def _urdf_link(name: str, mass: float, length: float) -> str:
    i_axial, i_side = mass * 0.04**2 / 2, mass * (3 * 0.04**2 + length**2) / 12
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 {length / 2}"/><mass value="{mass}"/>'
        f'<inertia ixx="{i_side}" iyy="{i_side}" izz="{i_axial}" ixy="0" ixz="0" iyz="0"/></inertial>'
        f'<visual><origin xyz="0 0 {length / 2}"/><geometry><cylinder radius="0.04" length="{length}"/></geometry>'
        f"</visual></link>\n"
    )


TABLE_PRESS = """\
description: the table press on an arm of the test's own URDF
duration: {duration}
robot: !UserArm
  file: {file}
  base: base
  flange: {flange}
task_frame:
  offset: [0.5, 0.0, 0.35]
  yaw: 0.0
start:
  pose: [0.0, 0.0, 0.025, -1.5707963267948966, 0.0, 0.0]
  q_nominal: {q_nominal}
surfaces:
  - !Box
    size: [0.3, 0.3, 0.05]
    pose: [0.0, 0.0, -0.015, 0.0, 0.0, 0.0]
controller: !ToolHybridConfig {{}}
trajectory:
  - !Hold {{duration: 0.2}}
  - !Line {{target: [0.0, 0.0, 0.005, -1.5707963267948966, 0.0, 0.0], duration: 0.6}}
  - !Hold {{duration: 0.6}}
  # 3.6 cm in 1.5 s: the tool's own inertia (0.11 kg below the sensor) leans it < 0.1° (a faster slide leans more)
  - !Line {{target: [0.03, 0.02, 0.005, -1.5707963267948966, 0.0, 0.0], duration: 1.5}}
force: !Constant {{value_N: 10.0}}
sensor:
  gravity_compensation: true
outputs:
  figures: false
  meshcat: false
  progress: false
  metrics:
    settle_time: 0.5
"""

#: A posture with the tool pointing down in front of the arm (elbow up, wrist bent).
Q_NOMINAL = {6: [0.0, 0.5, 1.3, 0.0, 1.3, 0.0], 7: [0.0, 0.5, 1.3, 0.0, 1.3, 0.0, 0.0]}


def own_arm_scenario(folder: pathlib.Path, joints: int, duration: float = 3.0) -> pathlib.Path:
    urdf = write_own_arm(folder, joints)
    flange = _LINKS[joints - 1][0]
    path = folder / f"own_{joints}.yaml"
    path.write_text(TABLE_PRESS.format(duration=duration, file=urdf.name, flange=flange, q_nominal=Q_NOMINAL[joints]))
    return path


@pytest.mark.parametrize("joints", [6, 7])
def test_an_arm_of_its_own_urdf_runs_the_table_press(tmp_path, joints):
    """A 6- or 7-joint arm from a URDF written here presses 10 N on a table at the defaults and slides, no stop."""
    scenario = load_scenario(own_arm_scenario(tmp_path, joints))
    result = simulate(scenario, tmp_path / "run", overwrite=True, quiet=True)
    assert result.status == "completed", result.reason
    m = result.metrics
    assert m["t_switch_s"] is not None and m["contact_losses"] == 0
    log = np.load(tmp_path / "run" / "log.npz")
    assert log["q"].shape[1] == log["tau"].shape[1] == joints
    settled = log["t"] > m["t_switch_s"] + 0.5
    force = np.linalg.norm(log["contact_force_T"][settled], axis=1)
    assert np.sqrt(np.mean((force - 10.0) ** 2)) < 0.5
    tool_z, normal = log["tool_z_T"][settled], np.array([0.0, 0.0, -1.0])
    angle = np.degrees(np.arccos(np.clip(tool_z @ normal, -1, 1)))
    assert np.sqrt(np.mean(angle**2)) < 1.0 and angle.max() < 1.0
    assert m["misalignment_rms_deg"] < 1.0 and m["force_error_rms_N"] < 0.5


# ----------------------------------------------------------------------------
# The run record and bad input.


def test_the_run_folder_records_the_arm_and_re_runs_identically(tmp_path):
    """scenario.yaml names the model file by its absolute path with its SHA-256; re-run from it, the log is the same."""
    path = own_arm_scenario(tmp_path, 6, duration=0.9)
    first = simulate(load_scenario(path), tmp_path / "a", overwrite=True, quiet=True)
    assert first.status == "completed"
    text = (tmp_path / "a" / "scenario.yaml").read_text()
    urdf = (tmp_path / "own_arm.urdf").resolve()
    import hashlib

    assert f"# robot.file: {urdf} (sha256 {hashlib.sha256(urdf.read_bytes()).hexdigest()})" in text
    assert "!UserArm" in text
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "scenario.yaml").write_text(text)
    second = simulate(load_scenario(elsewhere / "scenario.yaml"), tmp_path / "b", overwrite=True, quiet=True)
    assert second.status == "completed"
    a, b = np.load(tmp_path / "a" / "log.npz"), np.load(tmp_path / "b" / "log.npz")
    assert sorted(a.files) == sorted(b.files)
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_a_re_run_refuses_a_changed_model_file(tmp_path):
    """The model file changed since the run: re-running the run folder's scenario.yaml is one robot.file error."""
    path = own_arm_scenario(tmp_path, 6, duration=0.01)
    simulate(load_scenario(path), tmp_path / "a", overwrite=True, quiet=True)
    urdf = tmp_path / "own_arm.urdf"
    urdf.write_text(urdf.read_text().replace('effort="30.0"', 'effort="31.0"', 1))
    with pytest.raises(ScenarioError, match="robot.file: .*own_arm.urdf is not the model this run folder recorded"):
        load_scenario(tmp_path / "a" / "scenario.yaml")


def test_the_pumas_run_folder_names_its_arm(tmp_path):
    """A named scenario's resolved scenario.yaml says robot: !Puma560 {}."""
    simulate(load_scenario("table_tool_hybrid", ["duration=0.01"]), tmp_path / "p", overwrite=True, quiet=True)
    assert "robot: !Puma560 {}" in (tmp_path / "p" / "scenario.yaml").read_text()


def _run_cli(scenario: pathlib.Path, capsys) -> tuple[int, str]:
    """(exit status, stderr) of ``drake-hfp run SCENARIO`` for 10 ms, in this process."""
    out = str(scenario.parent / "out")
    status = main(["run", str(scenario), "--duration", "0.01", "--out", out, "--no-meshcat", "--quiet"])
    return status, capsys.readouterr().err


def _replace_nth(text: str, old: str, new: str, n: int) -> str:
    """``text`` with the n-th (1-based) occurrence of ``old`` replaced."""
    at = -1
    for _ in range(n):
        at = text.index(old, at + 1)
    return text[:at] + new + text[at + len(old) :]


@pytest.mark.parametrize(
    "where, old, new, n, expected",
    [
        ("yaml", "flange: wrist_3", "flange: no_such_link", 1, "robot.flange: no body or frame 'no_such_link'"),
        ("yaml", "base: base", "base: upper_arm", 1, "robot.base: 'upper_arm' hangs on the joint"),
        ("yaml", "file: own_arm.urdf", "file: package://nowhere/own_arm.urdf", 1, "robot.file: package://nowhere"),
        ("urdf", 'type="revolute"', 'type="prismatic"', 2, "has the prismatic joint 'j2'"),
        ("urdf", 'type="revolute"><parent link="shoulder"/><child link="upper_arm"/><origin xyz="0 0 0.10" '
         'rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.9" upper="2.9"', 'type="continuous"><parent '
         'link="shoulder"/><child link="upper_arm"/><origin xyz="0 0 0.10" rpy="0 0 0"/><axis xyz="0 1 0"/><limit',
         1, "'j2' has no position limits"),
        ("yaml", "flange: wrist_3", "flange: wrist_2", 1, "has 5 joints"),
        ("urdf", "</visual>", '</visual><visual><geometry><mesh filename="gone.obj"/></geometry></visual>', 2,
         "gone.obj"),
    ],
)  # fmt: skip
def test_bad_arm_input_is_one_error_naming_the_field(tmp_path, capsys, where, old, new, n, expected):
    """A bad flange or base, a missing package, a prismatic or continuous joint, < 6 joints, a missing mesh:
    ``drake-hfp run`` exits 1 with one error line naming the field."""
    path = own_arm_scenario(tmp_path, 6, duration=0.01)
    target = path if where == "yaml" else tmp_path / "own_arm.urdf"
    target.write_text(_replace_nth(target.read_text(), old, new, n))
    status, err = _run_cli(path, capsys)
    assert status == 1, err
    lines = [line for line in err.splitlines() if line.startswith("drake-hfp: error:")]
    assert len(lines) == 1 and expected in lines[0], err
    assert "robot." in lines[0], lines[0]


def test_start_q_of_the_wrong_length_names_the_field(tmp_path):
    """start.q with 6 angles for a 7-joint arm: one ScenarioError naming start.q."""
    path = own_arm_scenario(tmp_path, 7, duration=0.01)
    path.write_text(
        path.read_text().replace(
            "  pose: [0.0, 0.0, 0.025, -1.5707963267948966, 0.0, 0.0]\n", "  q: [0, 0.5, 1.3, 0, 1.3, 0]\n"
        )
    )
    from drake_hfp.station import build_diagram

    with pytest.raises(ScenarioError, match="start.q: needs 7 joint angles"):
        build_diagram(load_scenario(path))


def test_a_pose_out_of_reach_names_the_start(tmp_path):
    """A start pose 3 m away from the arm: one ScenarioError naming start.pose."""
    path = own_arm_scenario(tmp_path, 6, duration=0.01)
    path.write_text(path.read_text().replace("offset: [0.5, 0.0, 0.35]", "offset: [3.0, 0.0, 0.35]"))
    from drake_hfp.station import build_diagram

    with pytest.raises(ScenarioError, match="start.pose: .* cannot be reached"):
        build_diagram(load_scenario(path))


def test_math_sanity_of_the_posture_gains():
    """The posture task is critically damped (Kv² = 4 Kp) and slower than the tool's 20 rad/s."""
    kp, kv = POSTURE_GAINS
    assert kv**2 == pytest.approx(4 * kp) and math.sqrt(kp) < 20.0


ARM_SCENARIOS = sorted(
    p.relative_to(p.parents[1]).with_suffix("").as_posix() for p in (DIAGRAMS_DIR / "arms").glob("*.yaml")
)


def test_the_arm_scenarios_are_the_four():
    """diagrams/arms/ holds the table press and the parabola on the UR5 and the Panda."""
    assert ARM_SCENARIOS == ["arms/panda_parabola", "arms/panda_table", "arms/ur5_parabola", "arms/ur5_table"]


@pytest.mark.parametrize("name", ARM_SCENARIOS)
def test_each_arm_scenario_runs_by_name(tmp_path, name):
    """Each arm scenario loads by its name, builds and runs 0.3 s with no stop (the full runs: docs/arms.md)."""
    result = simulate(load_scenario(name, ["duration=0.3", "outputs.figures=false"]), tmp_path / "r", quiet=True)
    assert result.status == "completed", result.reason
    assert np.load(tmp_path / "r" / "log.npz")["q"].shape[1] == (7 if "panda" in name else 6)
