"""Tests of drake_hfp.math.oat: the OAT convention, its inverse, rate maps, relocation."""

import math

import numpy as np
import pytest
from rotations import random_rotation, rot_x, rot_y, rot_z

from drake_hfp.common.errors import OatSingularityError
from drake_hfp.math.oat import (
    RELOCATION_P,
    THESIS_RELOCATION_P,
    Phi,
    Phi_dot,
    Phi_inv,
    R_from_oat,
    R_from_relocated_oat,
    angular_acceleration,
    det_Phi,
    oat_branches,
    oat_from_R,
    oat_rates_from_omega,
    omega_from_oat_rates,
    relocate,
    relocated_oat_from_R,
    wrap_angle,
    wrap_angle_scalar,
)

PI = math.pi


# --- independent helpers (do not use the module's) -------------------------


def approach_thesis_5_4(o, a, t):
    so, co, sa, ca, st, ct = (math.sin(o), math.cos(o), math.sin(a), math.cos(a), math.sin(t), math.cos(t))
    return np.array([so * sa * ct - co * st, -co * sa * ct - so * st, -ca * ct])


def vee(W):
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def principal_oats(rng, n):
    o = rng.uniform(-PI, PI, n)
    a = rng.uniform(-PI / 2 + 0.05, PI / 2 - 0.05, n)
    t = rng.uniform(-PI, PI, n)
    return np.column_stack([o, a, t])


@pytest.fixture
def rng():
    return np.random.default_rng(20240613)


# --- convention ------------------------------------------------------------


def test_approach_vector_matches_thesis_5_4_formula(rng):
    """The third column of R_from_oat is the §5.4 approach vector for 200 random angles."""
    for o, a, t in rng.uniform(-2 * PI, 2 * PI, size=(200, 3)):
        np.testing.assert_allclose(R_from_oat([o, a, t])[:, 2], approach_thesis_5_4(o, a, t), atol=1e-14)


def test_zero_angles_point_tool_down():
    """O = A = T = 0 gives R = diag(1, -1, -1), so the tool z axis points down."""
    R = R_from_oat([0.0, 0.0, 0.0])
    np.testing.assert_allclose(R, np.diag([1.0, -1.0, -1.0]), atol=1e-15)
    np.testing.assert_allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-15)


def test_R_is_a_proper_rotation(rng):
    """R_from_oat is orthonormal with determinant +1 for random angles."""
    for oat in rng.uniform(-2 * PI, 2 * PI, size=(100, 3)):
        R = R_from_oat(oat)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert abs(np.linalg.det(R) - 1.0) < 1e-14


def test_R_equals_explicit_elementary_product(rng):
    """R_from_oat equals Rz(O) Rx(-A) Ry(T) Rx(pi) built from matrices written in the test."""
    for o, a, t in rng.uniform(-2 * PI, 2 * PI, size=(100, 3)):
        expected = rot_z(o) @ rot_x(-a) @ rot_y(t) @ rot_x(PI)
        np.testing.assert_allclose(R_from_oat([o, a, t]), expected, atol=1e-14)


def test_wrap_angle_range_and_endpoints():
    """wrap_angle maps into (-pi, pi], sends -pi to pi and keeps the angle mod 2pi."""
    x = np.linspace(-20.0, 20.0, 2001)
    w = wrap_angle(x)
    assert np.all(w > -PI) and np.all(w <= PI)
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(x), atol=1e-12)
    assert wrap_angle(-PI) == PI
    assert wrap_angle(PI) == PI
    assert wrap_angle(3 * PI) == pytest.approx(PI)


def test_wrap_angle_numpy_and_compiled_agree_bit_for_bit(rng):
    """The numpy wrap and the compiled one (the control step's) give the same bits, NaN and ±π included."""
    x = np.concatenate(
        [rng.normal(scale=s, size=2000) for s in (1e-3, 1.0, 10.0, 1e6)]
        + [np.array([np.nan, 0.0, -0.0, PI, -PI, 3 * PI, -3 * PI, np.nextafter(PI, 4.0), np.nextafter(-PI, -4.0)])]
    )
    compiled = np.array([wrap_angle_scalar(v) for v in x])
    assert np.array_equal(wrap_angle(x).view(np.int64), compiled.view(np.int64))
    assert isinstance(wrap_angle(1.0), np.float64) and wrap_angle([[1.0, 7.0]]).shape == (1, 2)


# --- inverse -----------------------------------------------------------------


def test_round_trip_oat_R_oat_principal_range(rng):
    """oat -> R -> oat returns the angles to 1e-12 on 200 principal-range samples."""
    for oat in principal_oats(rng, 200):
        np.testing.assert_allclose(oat_from_R(R_from_oat(oat)), oat, rtol=0, atol=1e-12)


def test_round_trip_R_oat_R_random_rotations(rng):
    """R -> oat -> R reproduces random rotation matrices (from quaternions) to 1e-12."""
    for _ in range(200):
        R = random_rotation(rng)
        np.testing.assert_allclose(R_from_oat(oat_from_R(R)), R, rtol=0, atol=1e-12)


def test_principal_branch_is_wrapped_with_cos_A_positive(rng):
    """oat_from_R returns angles in (-pi, pi] with A in (-pi/2, pi/2)."""
    for _ in range(200):
        o, a, t = oat_from_R(random_rotation(rng))
        assert -PI < o <= PI and -PI < t <= PI
        assert -PI / 2 < a < PI / 2


def test_both_branches_reproduce_R_and_have_the_stated_form(rng):
    """Both rows of oat_branches give the same R, and the second is (O+pi, pi-A, T+pi)."""
    for _ in range(100):
        R = random_rotation(rng)
        first, second = oat_branches(R)
        np.testing.assert_allclose(first, oat_from_R(R), atol=0)
        np.testing.assert_allclose(R_from_oat(first), R, atol=1e-12)
        np.testing.assert_allclose(R_from_oat(second), R, atol=1e-12)
        expected = wrap_angle(first + np.array([PI, 0.0, PI]))
        expected[1] = wrap_angle(PI - first[1])
        np.testing.assert_allclose(wrap_angle(second - expected), 0.0, atol=1e-12)
        assert math.cos(second[1]) < 0.0


def test_near_picks_the_2pi_shift(rng):
    """near = sol + 2pi (+ noise) per angle returns sol shifted by those multiples of 2pi."""
    for oat in principal_oats(rng, 50):
        shifts = 2 * PI * rng.integers(-2, 3, size=3)
        prev = oat + shifts + rng.normal(scale=0.05, size=3)
        got = oat_from_R(R_from_oat(oat), near=prev)
        np.testing.assert_allclose(got, oat + shifts, atol=1e-11)


def test_near_picks_the_second_branch(rng):
    """near close to the second branch (with 2pi shifts) returns that branch, not the principal one."""
    for oat in principal_oats(rng, 50):
        R = R_from_oat(oat)
        second = oat_branches(R)[1]
        prev = second + np.array([2 * PI, 0.0, -2 * PI]) + rng.normal(scale=0.05, size=3)
        got = oat_from_R(R, near=prev)
        np.testing.assert_allclose(got, second + np.array([2 * PI, 0.0, -2 * PI]), atol=1e-11)
        assert math.cos(got[1]) < 0.0


def test_inverse_raises_at_singularity():
    """oat_from_R and oat_branches raise OatSingularityError at A = +-pi/2 and at A = pi/2 - 1e-9."""
    for a in (PI / 2, -PI / 2, PI / 2 - 1e-9):
        R = R_from_oat([0.3, a, -0.7])
        with pytest.raises(OatSingularityError, match="relocat"):
            oat_from_R(R)
        with pytest.raises(OatSingularityError):
            oat_branches(R)
    # Just outside the tolerance it works.
    oat_from_R(R_from_oat([0.3, PI / 2 - 1e-3, -0.7]))


def test_singularity_error_is_a_value_error():
    """OatSingularityError can be caught as ValueError (as the exceptions module promises)."""
    with pytest.raises(ValueError):
        oat_from_R(R_from_oat([0.0, PI / 2, 0.0]))


def test_singular_set_is_tool_y_vertical(rng):
    """At A = +-pi/2 the tool y axis s is vertical, and only O - T (or O + T) matters."""
    o, t = 0.4, -1.1
    Rp = R_from_oat([o, PI / 2, t])
    Rm = R_from_oat([o, -PI / 2, t])
    assert abs(abs(Rp[2, 1]) - 1.0) < 1e-15 and abs(abs(Rm[2, 1]) - 1.0) < 1e-15
    np.testing.assert_allclose(R_from_oat([o + 0.5, PI / 2, t + 0.5]), Rp, atol=1e-14)
    np.testing.assert_allclose(R_from_oat([o + 0.5, -PI / 2, t - 0.5]), Rm, atol=1e-14)


# --- relocation ----------------------------------------------------------------


def test_relocation_matrix_is_an_involutive_rotation():
    """RELOCATION_P is a proper rotation, symmetric and its own inverse, giving [s, n, -a]."""
    P = RELOCATION_P
    np.testing.assert_allclose(P @ P, np.eye(3), atol=0)
    np.testing.assert_allclose(P, P.T, atol=0)
    assert np.linalg.det(P) == pytest.approx(1.0)
    R = R_from_oat([0.2, 0.5, -0.9])
    Rr = relocate(R)
    np.testing.assert_allclose(Rr, np.column_stack([R[:, 1], R[:, 0], -R[:, 2]]), atol=1e-15)
    np.testing.assert_allclose(relocate(Rr), R, atol=1e-15)


def test_thesis_relocation_matrix_does_not_move_this_singularity():
    """The thesis's App. A P ([a, -s, n]) keeps |s_z| = 1, so it cannot relocate this convention's singularity."""
    R = R_from_oat([0.3, PI / 2, -0.7])
    with pytest.raises(OatSingularityError):
        oat_from_R(R @ THESIS_RELOCATION_P)


def test_relocation_removes_the_singularity(rng):
    """At A = pi/2 oat_from_R fails, relocated_oat_from_R works and R_from_relocated_oat returns R."""
    for a in (PI / 2, -PI / 2, PI / 2 - 1e-9):
        o, t = rng.uniform(-PI, PI, 2)
        R = R_from_oat([o, a, t])
        with pytest.raises(OatSingularityError):
            oat_from_R(R)
        oat_r = relocated_oat_from_R(R)
        np.testing.assert_allclose(R_from_relocated_oat(oat_r), R, rtol=0, atol=1e-12)


def test_relocated_round_trip_random(rng):
    """relocated_oat_from_R and R_from_relocated_oat are inverse on random rotations."""
    for _ in range(100):
        R = random_rotation(rng)
        np.testing.assert_allclose(R_from_relocated_oat(relocated_oat_from_R(R)), R, rtol=0, atol=1e-12)


def test_relocated_angles_are_singular_where_tool_x_is_vertical():
    """The relocated singularity sits at |n_z| = 1 (tool x vertical), which is regular for the plain angles."""
    phi = 0.3
    n = np.array([0.0, 0.0, 1.0])
    s_axis = np.array([math.cos(phi), math.sin(phi), 0.0])
    R = np.column_stack([n, s_axis, np.cross(n, s_axis)])
    assert abs(R[2, 0] - 1.0) < 1e-15
    oat_from_R(R)  # regular for the plain angles
    with pytest.raises(OatSingularityError):
        relocated_oat_from_R(R)


# --- rate maps -----------------------------------------------------------------


def test_Phi_matches_finite_differences_of_R(rng):
    """[Phi(oat) oat_dot]x equals R_dot R^T from central differences of R_from_oat (< 1e-8)."""
    h = 1e-5
    for _ in range(100):
        oat = rng.uniform(-PI, PI, 3)
        oat[1] = rng.uniform(-1.4, 1.4)
        oat_dot = rng.normal(size=3)
        R_dot = (R_from_oat(oat + h * oat_dot) - R_from_oat(oat - h * oat_dot)) / (2 * h)
        W = R_dot @ R_from_oat(oat).T
        assert np.abs(W + W.T).max() < 1e-8  # skew, as it must be
        omega_fd = vee(W)
        assert np.abs(Phi(oat) @ oat_dot - omega_fd).max() < 1e-8
        assert np.abs(omega_from_oat_rates(oat, oat_dot) - omega_fd).max() < 1e-8


def test_Phi_dot_matches_finite_differences_of_Phi(rng):
    """Phi_dot equals the central difference of Phi along oat + oat_dot t (< 1e-7)."""
    h = 1e-5
    for _ in range(100):
        oat = rng.uniform(-PI, PI, 3)
        oat_dot = rng.normal(size=3)
        fd = (Phi(oat + h * oat_dot) - Phi(oat - h * oat_dot)) / (2 * h)
        assert np.abs(Phi_dot(oat, oat_dot) - fd).max() < 1e-7


def test_angular_acceleration_matches_finite_differences(rng):
    """angular_acceleration equals d/dt of omega along a quadratic oat(t) (< 1e-7)."""
    h = 1e-5
    for _ in range(50):
        oat0 = rng.uniform(-1.2, 1.2, 3)
        v, acc = rng.normal(size=3), rng.normal(size=3)

        def omega_at(t):
            return Phi(oat0 + v * t + 0.5 * acc * t * t) @ (v + acc * t)

        fd = (omega_at(h) - omega_at(-h)) / (2 * h)
        assert np.abs(angular_acceleration(oat0, v, acc) - fd).max() < 1e-7


def test_angular_acceleration_is_Phi_oat_ddot_plus_Phi_dot_oat_dot(rng):
    """The written-out angular_acceleration equals Phi·oat_ddot + Phi_dot·oat_dot."""
    for _ in range(100):
        oat, v, acc = rng.uniform(-PI, PI, 3), rng.normal(size=3), rng.normal(size=3)
        expected = Phi(oat) @ acc + Phi_dot(oat, v) @ v
        np.testing.assert_allclose(angular_acceleration(oat, v, acc), expected, atol=1e-13)


def test_Phi_inv_inverts_Phi(rng):
    """Phi_inv(oat) Phi(oat) = I and oat_rates_from_omega inverts omega_from_oat_rates."""
    for _ in range(100):
        oat = rng.uniform(-PI, PI, 3)
        oat[1] = rng.uniform(-1.5, 1.5)
        np.testing.assert_allclose(Phi_inv(oat) @ Phi(oat), np.eye(3), atol=1e-12)
        r = rng.normal(size=3)
        np.testing.assert_allclose(oat_rates_from_omega(oat, omega_from_oat_rates(oat, r)), r, atol=1e-11)


def test_det_Phi_is_minus_cos_A(rng):
    """det(Phi) = -cos A: numerical determinant matches the closed form for random angles."""
    for _ in range(200):
        oat = rng.uniform(-2 * PI, 2 * PI, 3)
        assert np.linalg.det(Phi(oat)) == pytest.approx(-math.cos(oat[1]), abs=1e-14)
        assert det_Phi(oat) == pytest.approx(-math.cos(oat[1]), abs=1e-15)


def test_Phi_singular_exactly_at_A_pm_half_pi(rng):
    """|det Phi| < 1e-12 at A = +-pi/2 for any O, T, and it is well away from zero elsewhere."""
    for _ in range(50):
        o, t = rng.uniform(-PI, PI, 2)
        for a in (PI / 2, -PI / 2):
            assert abs(np.linalg.det(Phi([o, a, t]))) < 1e-12
        a = rng.uniform(-PI / 2 + 0.01, PI / 2 - 0.01)
        assert abs(np.linalg.det(Phi([o, a, t]))) > 0.009


def test_Phi_inv_raises_at_singularity():
    """Phi_inv and oat_rates_from_omega raise OatSingularityError at A = +-pi/2 and pi/2 - 1e-9."""
    for a in (PI / 2, -PI / 2, PI / 2 - 1e-9):
        with pytest.raises(OatSingularityError):
            Phi_inv([0.1, a, 0.2])
        with pytest.raises(OatSingularityError):
            oat_rates_from_omega([0.1, a, 0.2], [1.0, 0.0, 0.0])


def test_oat_kinematics_matches_the_separate_functions():
    """oat_kinematics equals R_from_oat, Phi·ȯ and Phi·ö + Phi_dot·ȯ on random angles and rates."""
    from drake_hfp.math.oat import oat_kinematics

    rng = np.random.default_rng(11)
    for _ in range(100):
        oat, od, odd = rng.uniform(-1.4, 1.4, 3), rng.normal(size=3), rng.normal(size=3)
        R, w, a = oat_kinematics(oat, od, odd)
        assert np.allclose(R, R_from_oat(oat), atol=1e-15)
        assert np.allclose(w, Phi(oat) @ od, atol=1e-14)
        assert np.allclose(a, Phi(oat) @ odd + Phi_dot(oat, od) @ od, atol=1e-13)


def test_oat_track_equals_oat_from_R_sample_by_sample():
    """oat_track: each sample as oat_from_R(near=previous), through 2π wraps, a branch flip and a singular sample."""
    from drake_hfp.math.oat import oat_track

    t = np.linspace(0.0, 1.0, 400)
    oats = np.stack([3.0 * np.sin(7 * t) + 4 * t, 1.2 * np.sin(3 * t), -2.5 + 9 * t], axis=1)  # O and T wrap
    oats[150] = [0.3, math.pi / 2, 0.2]  # at the singularity: NaN, and the next is nearest the one before
    Rs = np.array([R_from_oat(o) for o in oats])
    near = oats[0] + np.array([0.0, 0.0, 2 * math.pi])  # start on another 2π shift of T
    got = oat_track(Rs, near)
    prev = near
    for k, R in enumerate(Rs):
        if k == 150:
            assert np.all(np.isnan(got[k]))
            continue
        expected = oat_from_R(R, near=prev)
        assert np.allclose(got[k], expected, rtol=0, atol=1e-12), k
        prev = expected
    assert np.allclose(got[0], oats[0] + [0, 0, 2 * math.pi], atol=1e-9)  # the start's shift is kept
    second = oat_track(Rs[200:210], [oats[200, 0] + math.pi, math.pi - oats[200, 1], oats[200, 2] + math.pi])
    assert np.allclose(
        second[0], [oats[200, 0] + math.pi, math.pi - oats[200, 1], oats[200, 2] + math.pi], atol=1e-9
    )  # the other branch when near it


def test_oat_rates_along_equal_the_single_sample_map():
    """oat_rates_from_omega_along equals oat_rates_from_omega row by row; NaN at the singularity."""
    from drake_hfp.math.oat import oat_rates_from_omega, oat_rates_from_omega_along

    rng = np.random.default_rng(5)
    oats = rng.uniform(-3, 3, size=(200, 3))
    oats[:, 1] = rng.uniform(-1.5, 1.5, 200)
    oats[7, 1] = math.pi / 2
    omega = rng.normal(size=(200, 3))
    got = oat_rates_from_omega_along(oats, omega)
    for k in range(200):
        if k == 7:
            assert np.all(np.isnan(got[k]))
        else:
            assert np.allclose(got[k], oat_rates_from_omega(oats[k], omega[k]), rtol=1e-12, atol=1e-12), k
