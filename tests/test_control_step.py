"""The compiled control step's building blocks against the project's plain-numpy math and numpy's solver.

The controllers' behaviour is tested at their ports in test_controllers.py against independent references;
here the pieces the step computes inline are checked against their documented counterparts: the task → tool
conversion (drake_hfp.math.frames, eqs. 3.5.4, 3.5.6) and the damped least-squares solve (eqs. 3.3.4–3.3.6).
"""

import numpy as np
import pytest

from drake_hfp.control import linalg, tool_step, vectors
from drake_hfp.control.model import ControllerModel
from drake_hfp.kernel.algorithms import update_tool_kinematics
from drake_hfp.kernel.model import data_views, make_data
from drake_hfp.math.frames import tool_frame_errors, tool_rates_and_accel
from drake_hfp.math.oat import R_from_oat, oat_kinematics

RNG = np.random.default_rng(3)


@pytest.mark.parametrize("trial", range(4))
def test_tool_terms_are_the_task_to_tool_conversion(trial):
    """e, R_err, ḣ_d, ḧ_d, ḣ and 𝔍̇q̇ of the step equal drake_hfp.math.frames' functions on the kernel's kinematics."""
    model = ControllerModel()
    data = make_data(model.kernel_model)
    q, v = RNG.uniform(-1.0, 1.0, 6), RNG.normal(scale=0.5, size=6)
    y_d = np.concatenate((RNG.normal(scale=0.3, size=3), RNG.uniform(-1.0, 1.0, 3)))
    yd_d, ydd_d = RNG.normal(scale=0.2, size=6), RNG.normal(scale=0.5, size=6)
    u = np.zeros(vectors.U_SIZE)
    u[vectors.U.QV][:12] = np.concatenate([q, v])
    u[vectors.U.REF][:6], u[vectors.U.REF_DOT][:6], u[vectors.U.REF_DDOT][:6] = y_d, yd_d, ydd_d
    update_tool_kinematics(model.kernel_model, data, q, v)
    views = data_views(model.kernel_model, data)
    w = np.zeros(vectors.WORK_SIZE)
    tool_step.tool_terms(views, u, w)
    R, p = views.R_TC, views.p_TC
    V = views.J_C @ v
    R_des, omega_d, alpha_d = oat_kinematics(y_d[3:], yd_d[3:], ydd_d[3:])
    e, R_err = tool_frame_errors(p, R, y_d[:3], R_des)
    hd, hdd = tool_rates_and_accel(R, V[3:], yd_d[:3], ydd_d[:3], omega_d, alpha_d)
    jdv = views.Jdotv_C.copy()
    jdv[:3] -= np.cross(V[3:], V[:3])  # λ̇ J q̇ of eq. B.6
    np.testing.assert_allclose(w[vectors.W.E], e, atol=1e-14)
    np.testing.assert_allclose(w[vectors.W.RERR].reshape(3, 3), R_err, atol=1e-14)
    np.testing.assert_allclose(w[vectors.W.HD], hd, atol=1e-14)
    np.testing.assert_allclose(w[vectors.W.HDD], hdd, atol=1e-13)
    np.testing.assert_allclose(w[vectors.W.V], V, atol=1e-14)
    np.testing.assert_allclose(w[vectors.W.JDV], jdv, atol=1e-13)
    np.testing.assert_allclose(R_des, R_from_oat(y_d[3:]), atol=1e-15)


@pytest.mark.parametrize("smallest, damped", [(1.0, False), (0.2, False), (1e-3, True), (0.0, True)])
def test_damped_solve_is_numpys_solve_or_the_damped_formula(smallest, damped):
    """Above the threshold x = J⁻¹ b; below it x = Jᵀ(JJᵀ + λ²I)⁻¹ b with λ² = λ_max²(1 − w/w₀)²."""
    U, _ = np.linalg.qr(RNG.normal(size=(6, 6)))
    V, _ = np.linalg.qr(RNG.normal(size=(6, 6)))
    J = U @ np.diag([1.5, 1.2, 1.0, 0.9, 0.8, smallest]) @ V.T  # |det J| = the product of these
    b = RNG.normal(size=6)
    w0, lam_max = 0.05, 0.04
    x = np.empty(6)
    lam2 = linalg.damped_solve_into(J, b, w0, lam_max, x, np.empty((6, 6)), np.empty((6, 6)), np.empty(6))
    w = 1.5 * 1.2 * 0.9 * 0.8 * smallest
    assert (lam2 > 0.0) == damped
    if not damped:
        np.testing.assert_allclose(x, np.linalg.solve(J, b), rtol=1e-10, atol=1e-12)
    else:
        assert lam2 == pytest.approx(lam_max**2 * (1 - w / w0) ** 2, rel=1e-9)
        np.testing.assert_allclose(x, J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(6), b), rtol=1e-9, atol=1e-12)
