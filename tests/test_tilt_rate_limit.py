"""The alignment's tilt-rate limit from every joint's speed limit (drake_hfp.control.alignment.tilt_rate_limit)."""

import numpy as np
import pytest

from drake_hfp.control.alignment import tilt_rate_limit
from drake_hfp.control.vectors import P_SIZE, WORK_SIZE, P, W


def _vectors(J, hdot, jlim, w_max):
    p = np.zeros(P_SIZE)
    p[P.AL_WMAX], p[P.DLS_W0], p[P.DLS_LMAX] = w_max, 1e-9, 0.0  # the exact inverse
    p[P.AL_JLIM][: len(jlim)] = jlim
    w = np.zeros(WORK_SIZE)
    w[W.J][: J.size] = J.ravel()
    w[W.V] = hdot
    return p, w


@pytest.mark.parametrize("seed", range(4))
def test_the_limit_is_where_the_first_joint_reaches_its_allowance(seed):
    """Against numpy: s = J⁻¹ (0, û), room = a − |q̇ − r s|, ω_max = min(AL_WMAX, minᵢ roomᵢ / |sᵢ|): at that tilt
    rate, the rest of the motion unchanged, no joint is past its allowance and the limiting one is at it."""
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(6, 6)) + 3.0 * np.eye(6)
    qdot = rng.normal(scale=0.3, size=6)
    hdot = J @ qdot
    jlim = rng.uniform(1.0, 3.0, size=6)
    p, w = _vectors(J, hdot, jlim, 50.0)
    rate = np.hypot(hdot[3], hdot[4])
    s = np.linalg.solve(J, np.r_[0, 0, 0, hdot[3] / rate, hdot[4] / rate, 0])
    room = np.maximum(jlim - np.abs(qdot - rate * s), 0.0)
    expected = min(50.0, np.min(room / np.abs(s)))
    limit = tilt_rate_limit(p, w, qdot)
    assert limit == pytest.approx(expected, rel=1e-9)
    rest = np.abs(qdot - rate * s)
    assert np.all(rest + limit * np.abs(s) <= jlim * (1 + 1e-9))  # no joint past its allowance at ω_max
    if expected < 50.0:
        i = np.argmin(room / np.abs(s))
        assert rest[i] + limit * abs(s[i]) == pytest.approx(jlim[i], rel=1e-9)  # the first one at it


def test_no_joint_allowance_or_no_tilt_gives_the_fixed_limit():
    J = np.eye(6)
    p, w = _vectors(J, np.array([0.1, 0, 0, 0.5, 0.2, 0]), [], 6.4)
    assert tilt_rate_limit(p, w, np.zeros(6)) == 6.4  # max_rate given: AL_JLIM 0
    p, w = _vectors(J, np.array([0.1, 0, 0, 0.0, 0.0, 0.3]), [1.0] * 6, 6.4)
    assert tilt_rate_limit(p, w, np.zeros(6)) == 6.4  # no tilt
    p, w = _vectors(J, np.array([0.0, 0, 0, 0.5, 0.0, 0]), [0.3] * 6, 6.4)
    assert tilt_rate_limit(p, w, np.array([0.0, 0, 0, 0.5, 0, 0])) == pytest.approx(0.3)  # J = 1: s = x̂
