"""Errors raised by drake_hfp.

Every error a user can provoke (a bad scenario, an unreachable pose, an
orientation at the OAT singularity) derives from :class:`DrakeHfpError`, and its
message says what to change. The command line prints the message alone and
exits non-zero.
"""

__all__ = ["ScenarioError"]


class DrakeHfpError(Exception):
    """Base class of every error drake_hfp raises on purpose."""


class OatSingularityError(DrakeHfpError, ValueError):
    """An orientation is at (or too near) the OAT singularity A = +-pi/2.

    With the project's convention R = Rz(O) Rx(-A) Ry(T) Rx(pi), the angles O
    and T are not separable when cos(A) = 0 — exactly when the tool y axis s
    is vertical (|s_z| = 1; the approach vector is then horizontal) — and the
    rate map Phi is singular, det Phi = -cos A (thesis §4.4, App. A).
    """


class UnreachablePoseError(DrakeHfpError, ValueError):
    """No joint configuration of the arm reaches a requested tool pose."""


class ModelError(DrakeHfpError):
    """A model file is missing, unreadable or inconsistent."""


class ScenarioError(DrakeHfpError, ValueError):
    """A scenario file or override is wrong; the message names file and field."""
