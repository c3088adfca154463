"""Desired push along the tool z axis, f_des(t) >= 0, and its rate.

Profiles (thesis ch. 5):

* :class:`Constant` — §5.3/§5.5: 10 N.
* :class:`Ramp` — §5.3: "at 12 s the desired force is ramped to 13 N within
  1 s" (linear by default; ``smooth=True`` uses a C1 cosine blend).
* :class:`Sine` — §5.4: f = 10 + sin(0.2 t).
* :class:`Piecewise` — pieces that take over at given times.
* :class:`Sum` — the sum of profiles (e.g. a constant plus a ramp).

Sign: f_des is the force the tool exerts on the environment along +z of the
tool frame C (positive = pushing); the sensed environment-on-tool force is then
f_z = -f_des in steady contact (docs/conventions.md).

Every profile here is, piece by piece, a polynomial plus sinusoids of time:
:class:`ForceProfileSource` outputs it from one Drake trajectory in C++
(:mod:`drake_hfp.trajectories.exact`), equal to :meth:`ForceProfile.value`
and :meth:`ForceProfile.rate` to rounding; a profile class without that form
(a user's own :class:`ForceProfile`) is evaluated in Python.
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, TrajectorySource

from drake_hfp.trajectories.exact import Piece, Wave, after, exact_trajectory, rebased, wave_rates

__all__ = ["Constant", "Ramp", "Sine", "Piecewise", "Sum", "ForceProfile", "ForceProfileSource"]


class ForceProfile:
    """A scalar desired force f(t) (N) with its exact rate f'(t) (N/s)."""

    def value(self, t: float) -> float:
        raise NotImplementedError

    def rate(self, t: float) -> float:
        raise NotImplementedError

    def lower_bound(self) -> float:
        """A lower bound of f over all t >= 0 (used to check f_des >= 0)."""
        raise NotImplementedError

    def breaks(self) -> list[float]:
        """The times where the exact form of f or f' changes (see :meth:`piece_at`)."""
        return []

    def piece_at(self, t: float) -> Piece | None:
        """Rows [f; f'] from ``t`` until the next break as a polynomial plus sinusoids of (τ = time − t).

        Valid for every t; the one before the first break also holds for all
        earlier times, and its polynomial part is constant (so is the one after
        the last break). None: no exact form (the source evaluates the profile
        in Python).
        """
        return None

    def check_nonnegative(self, path: str) -> None:
        """Raises ValueError('path...: problem') when f can go below 0 N (f_des is a push)."""
        if not self.lower_bound() >= 0:
            raise ValueError(f"{path}: {_NEGATIVE}; this profile can reach {self.lower_bound():g} N")


_NEGATIVE = "the desired force must stay >= 0 N (it is the push of the tool)"


@dataclasses.dataclass
class Constant(ForceProfile):
    """f(t) = value (N)."""

    # The desired push, N.
    value_N: float = 10.0

    def value(self, t):
        return self.value_N

    def rate(self, t):
        return 0.0

    def lower_bound(self):
        return self.value_N

    def check_nonnegative(self, path):
        if not self.value_N >= 0:
            raise ValueError(f"{path}.value_N: {_NEGATIVE}; got {self.value_N:g}")

    def piece_at(self, t):
        return _constant(t, self.value_N)


@dataclasses.dataclass
class Ramp(ForceProfile):
    """From ``start`` N to ``end`` N during [t_start, t_start + duration] (s).

    Linear (the thesis's §5.3 ramp, rate discontinuous at both ends) or, with
    ``smooth``, f = start + (end - start)(1 - cos(pi s))/2, s = (t - t_start)/duration.
    """

    # Force before the ramp, N.
    start: float = 0.0
    # Force after the ramp, N.
    end: float = 0.0
    # Time the ramp starts, s.
    t_start: float = 0.0
    # Ramp duration, s (> 0).
    duration: float = 1.0
    # Cosine blend (C1) instead of the linear ramp.
    smooth: bool = False

    def __post_init__(self):
        self.validate()

    def validate(self):
        if not self.duration > 0:
            raise ValueError(f"Ramp.duration must be > 0 s; got {self.duration}")

    def _s(self, t):
        return min(max((t - self.t_start) / self.duration, 0.0), 1.0)

    def value(self, t):
        s = self._s(t)
        blend = 0.5 * (1.0 - math.cos(math.pi * s)) if self.smooth else s
        return self.start + (self.end - self.start) * blend

    def rate(self, t):
        if not self.t_start < t < self.t_start + self.duration:
            return 0.0
        slope = (self.end - self.start) / self.duration
        return slope * 0.5 * math.pi * math.sin(math.pi * self._s(t)) if self.smooth else slope

    def lower_bound(self):
        return min(self.start, self.end)

    def breaks(self):
        t0, t1 = self.t_start, self.t_start + self.duration
        # linear: the rate is 0 at t_start itself and the slope from the next time Drake can break at
        # (2.2e-16 s or one double later; rate() is the slope already between them)
        return [t0, t1] if self.smooth else [t0, after(t0), t1]

    def piece_at(self, t):
        t0, t1 = self.t_start, self.t_start + self.duration
        if t < t0:
            return _constant(t, self.start)
        if t >= t1:
            return _constant(t, self.start + (self.end - self.start) * 1.0)
        delta = self.end - self.start
        if self.smooth:  # start + Δ/2 − Δ/2 cos(π (t − t0) / duration)
            omega = math.pi / self.duration
            K = np.array([[-0.5 * delta, 0.0]])
            ramp = Piece(
                t0,
                np.array([[self.start + 0.5 * delta], [0.0]]),
                (Wave(omega, np.vstack([K, wave_rates(K, omega, 1)]), np.array([1.0, 0.0])),),
            )
        else:
            slope = delta / self.duration
            ramp = Piece(t0, np.array([[self.start, slope], [slope if t > t0 else 0.0, 0.0]]))
        return rebased(ramp, t)

    def check_nonnegative(self, path):
        for name in ("start", "end"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{path}.{name}: {_NEGATIVE}; got {getattr(self, name):g}")


@dataclasses.dataclass
class Sine(ForceProfile):
    """f(t) = offset + amplitude sin(omega t + phase); §5.4 uses 10 + sin(0.2 t)."""

    # Mean force, N.
    offset: float = 10.0
    # Amplitude, N.
    amplitude: float = 1.0
    # Angular frequency, rad/s.
    omega: float = 0.2
    # Phase, rad.
    phase: float = 0.0

    def value(self, t):
        return self.offset + self.amplitude * math.sin(self.omega * t + self.phase)

    def rate(self, t):
        return self.amplitude * self.omega * math.cos(self.omega * t + self.phase)

    def lower_bound(self):
        return self.offset - abs(self.amplitude)

    def piece_at(self, t):
        """offset + a sin(ωt + φ): K e^{A_ω t} α with K = [a, 0], α = (sin φ, cos φ), from t = 0."""
        K = np.array([[self.amplitude, 0.0]])
        sine = Piece(
            0.0,
            np.array([[self.offset], [0.0]]),
            (
                Wave(
                    self.omega,
                    np.vstack([K, wave_rates(K, self.omega, 1)]),
                    np.array([math.sin(self.phase), math.cos(self.phase)]),
                ),
            ),
        )
        return rebased(sine, t)

    def check_nonnegative(self, path):
        if not self.lower_bound() >= 0:
            raise ValueError(
                f"{path}: {_NEGATIVE}; offset - |amplitude| = {self.offset:g} - "
                f"{abs(self.amplitude):g} = {self.lower_bound():g} N (keep |amplitude| <= offset)"
            )


@dataclasses.dataclass
class Sum(ForceProfile):
    """f(t) = sum of the terms' values."""

    # The terms (constant, ramp or sine).
    terms: list[Constant | Ramp | Sine] = dataclasses.field(default_factory=lambda: [Constant()])

    def value(self, t):
        return sum(p.value(t) for p in self.terms)

    def rate(self, t):
        return sum(p.rate(t) for p in self.terms)

    def lower_bound(self):
        return sum(p.lower_bound() for p in self.terms)

    def breaks(self):
        return sorted({b for p in self.terms for b in p.breaks()})

    def piece_at(self, t):
        parts = [p.piece_at(t) for p in self.terms]
        if any(part is None for part in parts):
            return None
        width = max(part.coefficients.shape[1] for part in parts)
        coefficients = np.zeros((2, width))
        for part in parts:
            coefficients[:, : part.coefficients.shape[1]] += part.coefficients
        return Piece(t, coefficients, tuple(w for part in parts for w in part.waves))

    def check_nonnegative(self, path):
        if not self.lower_bound() >= 0:
            bounds = ", ".join(f"{p.lower_bound():g}" for p in self.terms)
            raise ValueError(
                f"{path}.terms: {_NEGATIVE}; the terms' lowest values ({bounds} N) sum to {self.lower_bound():g} N"
            )


@dataclasses.dataclass
class Piecewise(ForceProfile):
    """Piece k is in force from times[k] until times[k+1]; times[0] must be 0.

    Each piece sees the absolute time t (not the time since it started).
    """

    # Start time of each piece, s; the first is 0.
    times: list[float] = dataclasses.field(default_factory=lambda: [0.0])
    # The pieces (constant, ramp, sine or sum).
    pieces: list[Constant | Ramp | Sine | Sum] = dataclasses.field(default_factory=lambda: [Constant()])

    def __post_init__(self):
        self.validate()

    def validate(self):
        if len(self.times) != len(self.pieces) or not self.pieces:
            raise ValueError("Piecewise needs one start time per piece and at least one piece")
        if self.times[0] != 0 or any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError(f"Piecewise.times must start at 0 and increase; got {list(self.times)}")

    def _piece(self, t):
        k = 0
        while k + 1 < len(self.times) and t >= self.times[k + 1]:
            k += 1
        return self.pieces[k]

    def value(self, t):
        return self._piece(t).value(t)

    def rate(self, t):
        return self._piece(t).rate(t)

    def lower_bound(self):
        return min(p.lower_bound() for p in self.pieces)

    def breaks(self):
        edges = list(self.times[1:])
        windows = zip([-math.inf] + edges, edges + [math.inf])
        return sorted(set(edges) | {b for p, (lo, hi) in zip(self.pieces, windows) for b in p.breaks() if lo < b < hi})

    def piece_at(self, t):
        return self._piece(t).piece_at(t)

    def check_nonnegative(self, path):
        for k, piece in enumerate(self.pieces):
            piece.check_nonnegative(f"{path}.pieces[{k}]")


def _constant(t: float, value: float) -> Piece:
    return Piece(t, np.array([[value], [0.0]]))


def exact_profile(profile: ForceProfile, horizon: float = 1000.0):
    """The profile's rows [f; f'] as one Drake trajectory, or None when a part has no exact form.

    ``horizon``: s after the last break (and after 0) up to which sinusoids are re-phased every turn
    (:mod:`drake_hfp.trajectories.exact`); later they go on with a growing rounding error.
    """
    breaks = sorted(set(profile.breaks()))
    first = min(breaks + [0.0]) - 1.0
    pieces = [profile.piece_at(t) for t in [first] + breaks]
    if any(piece is None for piece in pieces):
        return None
    width = max(piece.coefficients.shape[1] for piece in pieces)
    pieces = [
        Piece(piece.start, np.pad(piece.coefficients, ((0, 0), (0, width - piece.coefficients.shape[1]))), piece.waves)
        for piece in pieces
    ]
    return exact_trajectory(pieces, max(breaks + [0.0]) + horizon)


class ForceProfileSource(Diagram):
    """Outputs the desired push along tool z and its rate at the context time.

    Output ports:
        f_des: (1,) desired force the tool exerts along +z of C, N, >= 0.
        f_des_dot: (1,) its time derivative, N/s.

    The profile as one Drake trajectory in a C++ ``TrajectorySource``
    (:func:`exact_profile`; equal to the profile's value and rate to rounding,
    ≤ 1e-12, tested), split by a ``Demultiplexer``; a profile without an exact
    form is evaluated in Python.
    """

    def __init__(self, profile: ForceProfile, *, horizon: float = 1000.0):
        """``horizon``: how long (s) the exact trajectory's sinusoids keep their full precision (see
        :func:`exact_profile`; a run passes its duration)."""
        super().__init__()
        profile.check_nonnegative("profile")
        self.profile = profile
        builder = DiagramBuilder()
        exact = exact_profile(profile, horizon)
        if exact is not None:
            source = builder.AddNamedSystem("profile", TrajectorySource(exact))
            split = builder.AddNamedSystem("rate", Demultiplexer([1, 1]))
            builder.Connect(source.get_output_port(), split.get_input_port())
            ports = [split.get_output_port(0), split.get_output_port(1)]
        else:
            leaf = builder.AddNamedSystem("profile", ProfileLeaf(profile))
            ports = [leaf.get_output_port(0), leaf.get_output_port(1)]
        self.compiled = exact is not None  # evaluated in C++
        builder.ExportOutput(ports[0], "f_des")
        builder.ExportOutput(ports[1], "f_des_dot")
        builder.BuildInto(self)


class ProfileLeaf(LeafSystem):
    """f_des and its rate from the profile's value() and rate(), in Python."""

    def __init__(self, profile: ForceProfile):
        super().__init__()
        self.profile = profile
        self.DeclareVectorOutputPort("f_des", 1, self._calc_value, {self.time_ticket()})
        self.DeclareVectorOutputPort("f_des_dot", 1, self._calc_rate, {self.time_ticket()})

    def _calc_value(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.profile.value(context.get_time()))

    def _calc_rate(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.profile.rate(context.get_time()))
