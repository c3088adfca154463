"""ForceProfileSource against the thesis's force profiles written out here."""

import math

import numpy as np
import pytest
from fixed_inputs import fixed_input_test

from drake_hfp.systems.sources.force_profile import (
    Constant,
    ForceProfile,
    ForceProfileSource,
    Piecewise,
    ProfileLeaf,
    Ramp,
    Sine,
    Sum,
)
from drake_hfp.trajectories.exact import after


def evaluate(profile, times):
    source = ForceProfileSource(profile)
    context = source.CreateDefaultContext()
    f, fdot = [], []
    for t in times:
        context.SetTime(t)
        f.append(source.GetOutputPort("f_des").Eval(context)[0])
        fdot.append(source.GetOutputPort("f_des_dot").Eval(context)[0])
    return np.array(f), np.array(fdot)


def test_constant():
    """A constant profile outputs its value and zero rate."""
    f, fdot = evaluate(Constant(10.0), [0.0, 3.3, 100.0])
    assert np.all(f == 10.0) and np.all(fdot == 0.0)


def test_thesis_ramp_5_3():
    """§5.3: 10 N, at 12 s ramped linearly to 13 N within 1 s."""
    profile = Sum([Constant(10.0), Ramp(start=0.0, end=3.0, t_start=12.0, duration=1.0)])
    t = np.array([0.0, 11.99, 12.25, 12.5, 12.999, 13.0, 20.0])
    f, fdot = evaluate(profile, t)
    expected = 10 + 3 * np.clip(t - 12.0, 0, 1)
    assert np.allclose(f, expected, atol=1e-12)
    assert np.allclose(fdot, [0, 0, 3, 3, 3, 0, 0])


def test_sine_5_4():
    """§5.4: f = 10 + sin(0.2 t), rate 0.2 cos(0.2 t)."""
    t = np.linspace(0, 60, 37)
    f, fdot = evaluate(Sine(offset=10, amplitude=1, omega=0.2), t)
    assert np.allclose(f, 10 + np.sin(0.2 * t), atol=1e-12)
    assert np.allclose(fdot, 0.2 * np.cos(0.2 * t), atol=1e-12)


@pytest.mark.parametrize(
    "profile",
    [
        Ramp(start=2.0, end=7.0, t_start=1.0, duration=2.0, smooth=True),
        Sine(offset=5, amplitude=2, omega=1.3, phase=0.4),
        Piecewise(times=[0.0, 2.0], pieces=[Constant(4.0), Sine(offset=4, amplitude=1, omega=2.0, phase=-4.0)]),
    ],
)
def test_rate_is_the_derivative(profile):
    """The rate output equals the central difference of the force output."""
    t = np.linspace(0.05, 4.95, 50)
    h = 1e-6
    f_plus, _ = evaluate(profile, t + h)
    f_minus, _ = evaluate(profile, t - h)
    _, fdot = evaluate(profile, t)
    assert np.allclose(fdot, (f_plus - f_minus) / (2 * h), atol=1e-5)


def test_smooth_ramp_values():
    """The smooth ramp is the cosine blend, equal to the ends outside the window."""
    profile = Ramp(start=10.0, end=13.0, t_start=12.0, duration=1.0, smooth=True)
    t = np.array([11.0, 12.0, 12.5, 13.0, 14.0])
    f, fdot = evaluate(profile, t)
    assert np.allclose(f, [10, 10, 11.5, 13, 13])
    assert fdot[2] == pytest.approx(3 * math.pi / 2)


def test_piecewise_switches_at_the_given_time():
    """Piece k takes over exactly at times[k]."""
    f, _ = evaluate(Piecewise(times=[0.0, 5.0], pieces=[Constant(10.0), Constant(12.0)]), [4.999, 5.0])
    assert list(f) == [10.0, 12.0]


def test_negative_force_is_refused():
    """A profile that can go below 0 N is a clear error."""
    with pytest.raises(ValueError, match=">= 0"):
        ForceProfileSource(Sine(offset=0.5, amplitude=1.0, omega=1.0))
    with pytest.raises(ValueError, match="duration"):
        Ramp(start=0, end=1, t_start=0, duration=0)


@pytest.mark.parametrize(
    "profile",
    [
        Constant(10.0),
        Sum([Constant(10.0), Ramp(start=0.0, end=3.0, t_start=12.0, duration=1.0)]),
        Ramp(start=2.0, end=7.0, t_start=1.5, duration=2.0, smooth=True),
        Sine(offset=10.0, amplitude=1.0, omega=0.2),
        Sine(offset=5.0, amplitude=-2.0, omega=3.1, phase=0.7),
        Sum(
            [
                Constant(3.0),
                Sine(offset=5.0, amplitude=1.0, omega=2.0, phase=0.3),
                Ramp(start=1.0, end=4.0, t_start=0.5, duration=0.3),
                Ramp(start=0.0, end=2.0, t_start=0.6, duration=1.0, smooth=True),
            ]
        ),
        Piecewise(
            times=[0.0, 2.0, 5.0],
            pieces=[
                Constant(4.0),
                Sum([Constant(4.0), Ramp(start=0.0, end=2.0, t_start=1.0, duration=2.5)]),
                Sine(offset=8.0, amplitude=1.0, omega=1.0),
            ],
        ),
    ],
    ids=["constant", "thesis-ramp", "smooth-ramp", "thesis-sine", "fast-sine", "sum", "piecewise"],
)
def test_compiled_source_equals_the_profile(profile):
    """The C++ source equals the profile's value() and rate() to 1e-12, on a grid and at every break.

    The one exception, by construction: a linear ramp's rate is 0 at t_start itself and the slope
    from the next time Drake can break at (2.2e-16 s later); a double strictly between is skipped.
    """
    source = ForceProfileSource(profile, horizon=80.0)
    assert source.compiled
    context = source.CreateDefaultContext()
    breaks = np.array(profile.breaks())
    times = np.concatenate(
        [
            np.linspace(-3.0, 80.0, 8001),
            breaks,
            np.nextafter(breaks, -np.inf),
            [after(b) for b in breaks],
            np.arange(0.0, 20.0, 1e-3),
        ]
    )
    ramp_starts = [b for b in breaks if after(b) > np.nextafter(b, np.inf)]
    worst = [0.0, 0.0]
    for t in times:
        t = float(t)
        if any(b < t < after(b) for b in ramp_starts):
            continue
        context.SetTime(t)
        worst[0] = max(worst[0], abs(source.GetOutputPort("f_des").Eval(context)[0] - profile.value(t)))
        worst[1] = max(worst[1], abs(source.GetOutputPort("f_des_dot").Eval(context)[0] - profile.rate(t)))
    assert max(worst) <= 1e-12, worst


class Wobble(ForceProfile):
    """A user's own profile: value and rate only, no exact form."""

    def value(self, t):
        return 5.0 + math.tanh(t)

    def rate(self, t):
        return 1.0 - math.tanh(t) ** 2

    def lower_bound(self):
        return 4.0


def test_a_profile_without_an_exact_form_is_evaluated_in_python():
    """A user's own ForceProfile (value and rate only) is output as it computes them."""
    source = ForceProfileSource(Wobble())
    assert not source.compiled
    f, fdot = evaluate(Wobble(), [0.0, 0.5, 3.0])
    assert np.array_equal(f, [5.0 + math.tanh(t) for t in (0.0, 0.5, 3.0)])
    assert np.array_equal(fdot, [1.0 - math.tanh(t) ** 2 for t in (0.0, 0.5, 3.0)])


@fixed_input_test(ProfileLeaf)
def test_profile_leaf_outputs_value_and_rate():
    """ProfileLeaf, the Python system of a profile without an exact form: f_des and f_des_dot at the context time."""
    leaf = ProfileLeaf(Wobble())
    context = leaf.CreateDefaultContext()
    for t in [0.0, 0.3, 2.0]:
        context.SetTime(t)
        assert leaf.GetOutputPort("f_des").Eval(context)[0] == pytest.approx(5.0 + math.tanh(t), abs=1e-15)
        assert leaf.GetOutputPort("f_des_dot").Eval(context)[0] == pytest.approx(1.0 / math.cosh(t) ** 2, abs=1e-15)
