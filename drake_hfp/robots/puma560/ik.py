"""The PUMA 560's closed-form inverse kinematics: every branch of a pose, the branch nearest a posture, the
report of a pose out of reach. Branch labels and the DH model: :mod:`drake_hfp.robots.puma560.kinematics`."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.robots.puma560.kinematics import (
    DH_TABLE,
    TWO_PI,
    as_joint_vector,
    forward_kinematics_batch,
    geometric_jacobian,
    qlim,
    wrap,
)

__all__ = [
    "IkSolution",
    "inverse_kinematics_all",
    "inverse_kinematics_batch",
    "polish_solutions",
    "pose_residuals",
    "select_solution",
    "select_batch",
    "solve_ik",
    "reach_shortfall",
]


_ARMS, _ELBOWS, _WRISTS = ("right", "left"), ("up", "down"), ("noflip", "flip")

# Lengths used by the closed-form inverse kinematics, all derived from DH_TABLE.
_D1 = float(DH_TABLE[0, 0])


_A2 = float(DH_TABLE[1, 1])


_D3 = float(DH_TABLE[2, 0])


_A3 = float(DH_TABLE[2, 1])


_D4 = float(DH_TABLE[3, 0])


_ALPHA1 = float(DH_TABLE[0, 2])


_ALPHA3 = float(DH_TABLE[2, 2])


_FOREARM = math.hypot(_A3, _D4)  # elbow axis to wrist centre, in the arm plane


_FOREARM_ANGLE = math.atan2(_D4, _A3)  # angle of (a3, d4) in frame 3's x-y plane


_POLISH_THRESHOLD = 1e-12  # m and rad: residual above which Newton steps run


_POLISH_MAX_STEPS = 4


_LIMIT_TOL = 1e-12  # rad: rounding slack when testing joint limits


@dataclass(frozen=True, eq=False)
class IkSolution:
    """One solution of the inverse kinematics and its branch labels.

    Attributes:
        q: (6,) read-only joint angles in rad, each in (-pi, pi].
        arm: 'right' or 'left' (shoulder branch).
        elbow: 'up' or 'down' (elbow branch).
        wrist: 'noflip' or 'flip' (wrist branch).
    """

    q: np.ndarray
    arm: str
    elbow: str
    wrist: str

    def __post_init__(self) -> None:
        for name, allowed in (("arm", _ARMS), ("elbow", _ELBOWS), ("wrist", _WRISTS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        q = np.array(self.q, dtype=float).reshape(6)
        q.setflags(write=False)
        object.__setattr__(self, "q", q)

    @property
    def label(self) -> str:
        """Branch labels joined by '/', e.g. 'right/up/noflip'."""
        return f"{self.arm}/{self.elbow}/{self.wrist}"


def inverse_kinematics_all(
    X_0C: np.ndarray,
    X_6C: np.ndarray | None = None,
    *,
    tol: float = 1e-9,
    q4_hint: float = 0.0,
) -> list[IkSolution]:
    """Return every real joint solution that puts the tool frame C at X_0C.

    Closed form (Paul & Zhang style): X_06 = X_0C X_6C^-1; the wrist centre
    (origin of X_06) gives q1 (two shoulder branches, accounting for the
    shoulder offset d3), q3 (two elbow branches, accounting for the forearm
    offset a3) and q2; the wrist rotation R_36 = R_03^T R_06 =
    Rz(q4) Ry(-q5) Rz(q6) gives q4, q5, q6 (two wrist branches). Generic
    reachable poses therefore have 8 solutions, ordered right/left, then
    up/down, then noflip/flip. On a shoulder or elbow singularity the twin
    branches coincide and are returned twice.

    Wrist singularity: when |sin q5| < tol, q4 and q6 only enter through their
    sum (q5 = 0) or difference (q5 = pi); q4 is then kept at ``q4_hint``, q5
    is fitted and q6 solved for, and a single wrist solution labelled
    'noflip' is returned for that arm/elbow branch. Pinning q4 costs an
    orientation error of at most |sin q5| < tol rad (a position error of C of
    at most tol * |p_6C|, 1.2e-10 m for the default tol and a 0.12 m tool).

    Accuracy and polishing: q6 is computed from R_56 = (Rz(q4) Ry(-q5))^T R_36,
    which makes the closed form accurate to ~1e-14 m / 1e-15 rad even close
    to the wrist singularity. Every solution's pose residual is checked; only
    if it exceeds 1e-12 (m for the position of C, rad for the orientation)
    are up to four Newton steps on the geometric Jacobian applied (never for
    the pinned-q4 solutions). In tests with 10^5 random poses, half of them
    close to the wrist or elbow singularity, this safety net never ran.

    Args:
        X_0C: (4, 4) requested pose of the tool frame C in frame 0.
        X_6C: (4, 4) pose of C in frame 6; None = identity.
        tol: Dimensionless tolerance: poses beyond the workspace boundary by
            a relative amount below ``tol`` (rounding) are clipped onto it,
            and |sin q5| < tol is treated as the wrist singularity.
        q4_hint: Value given to q4 at the wrist singularity, rad.

    Returns:
        List of :class:`IkSolution`, each q wrapped into (-pi, pi]; empty if the
        wrist centre is out of reach (see :func:`solve_ik` for the reason).
    """
    X_0C = np.asarray(X_0C, dtype=float)
    X_06 = _remove_tool(X_0C, X_6C)
    p_06, R_06 = X_06[:3, 3], X_06[:3, :3]
    labels, angles, regular = [], [], []
    for arm, q1, x1 in _shoulder_branches(p_06, tol):
        for elbow, q2, q3 in _elbow_branches(x1, p_06[2] - _D1, tol):
            R_36 = _rotation_03(q1, q2, q3).T @ R_06
            for wrist, q4, q5, q6, singular in _wrist_branches(R_36, tol, q4_hint):
                labels.append((arm, elbow, wrist))
                angles.append((q1, q2, q3, q4, q5, q6))
                regular.append(not singular)
    if not angles:
        return []
    Q = wrap(np.array(angles))
    residuals = pose_residuals(Q, X_0C, X_6C)
    inaccurate = np.max(np.abs(residuals), axis=1) > _POLISH_THRESHOLD
    for i in np.flatnonzero(inaccurate & np.array(regular)):
        Q[i] = polish_solutions(Q[i], residuals[i], X_0C, X_6C)
    return [IkSolution(q, *label) for q, label in zip(Q, labels)]


def inverse_kinematics_batch(X_0C: np.ndarray, X_6C: np.ndarray | None = None, *, tol: float = 1e-9) -> np.ndarray:
    """Every closed-form solution for many poses at once: (..., 8, 6) joint angles, NaN where a branch has none.

    The same closed form as :func:`inverse_kinematics_all`, vectorised over
    the poses, for searches that solve thousands of poses (task-frame
    placement). The 8 branches are in its order: right/left, then up/down,
    then noflip/flip (index 4·arm + 2·elbow + wrist). Differences: no Newton
    polish (the closed form is accurate to ~1e-14), and at the wrist
    singularity (|sin q5| < tol) both wrist branches keep q4 = 0.

    Args:
        X_0C: (..., 4, 4) requested poses of the tool frame C in frame 0.
        X_6C: (4, 4) pose of C in frame 6; None = identity.
        tol: as in :func:`inverse_kinematics_all`.

    Returns:
        (..., 8, 6) joint angles wrapped into (-pi, pi], rad; a branch out of
        reach is all NaN.
    """
    X_0C = np.asarray(X_0C, dtype=float)
    X_06 = X_0C if X_6C is None else X_0C @ np.linalg.inv(np.asarray(X_6C, dtype=float))
    shape = X_06.shape[:-2]
    X_06 = X_06.reshape(-1, 4, 4)
    px, py, z1 = X_06[:, 0, 3], X_06[:, 1, 3], X_06[:, 2, 3] - _D1
    discriminant = px * px + py * py - _D3 * _D3
    x1_abs = np.sqrt(np.maximum(discriminant, 0.0))
    x1 = np.stack([x1_abs, -x1_abs], axis=1)  # (n, 2) right, left
    q1 = np.arctan2(py, px)[:, None] + np.arctan2(_D3, x1)
    cos_elbow = (x1 * x1 + z1[:, None] ** 2 - _A2 * _A2 - _FOREARM * _FOREARM) / (2.0 * _A2 * _FOREARM)
    ok = (discriminant >= -tol * _D3 * _D3)[:, None] & (np.abs(cos_elbow) <= 1.0 + tol)
    side = np.where(x1 >= 0.0, 1.0, -1.0)
    elbow = np.stack([-side, side], axis=2) * np.arccos(np.clip(cos_elbow, -1.0, 1.0))[:, :, None]  # (n, 2, 2)
    q3 = elbow - _FOREARM_ANGLE
    q2 = np.arctan2(z1[:, None], x1)[:, :, None] - np.arctan2(_FOREARM * np.sin(elbow), _A2 + _FOREARM * np.cos(elbow))
    q1 = np.broadcast_to(q1[:, :, None], q2.shape)
    R_36 = np.swapaxes(_rotation_03_batch(q1, q2, q3), -1, -2) @ X_06[:, None, None, :3, :3]
    q4, q5, q6 = _wrist_batch(R_36, tol)  # (n, 2, 2, 2)
    Q = np.stack(np.broadcast_arrays(q1[..., None], q2[..., None], q3[..., None], q4, q5, q6), axis=-1)
    Q = np.where(ok[:, :, None, None, None], wrap(Q), np.nan)
    return Q.reshape(shape + (8, 6))


def _rotation_03_batch(q1: np.ndarray, q2: np.ndarray, q3: np.ndarray) -> np.ndarray:
    """R_03 = Rz(q1) Rx(alpha1) Rz(q2 + q3) Rx(alpha3) for arrays of angles: (..., 3, 3)."""

    def rot_zx(theta, alpha):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), math.cos(alpha), math.sin(alpha)
        zero, one = np.zeros_like(ct), np.ones_like(ct)
        return np.stack(
            [
                np.stack([ct, -st * ca, st * sa], -1),
                np.stack([st, ct * ca, -ct * sa], -1),
                np.stack([zero, sa * one, ca * one], -1),
            ],
            -2,
        )

    return rot_zx(q1, _ALPHA1) @ rot_zx(q2 + q3, _ALPHA3)


def _wrist_batch(R_36: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q4, q5, q6), each (..., 2) for noflip/flip, with Rz(q4) Ry(-q5) Rz(q6) = R_36 (see :func:`_wrist_branches`)."""
    sin5_abs = np.hypot(R_36[..., 0, 2], R_36[..., 1, 2])[..., None]
    sign = np.array([-1.0, 1.0])
    singular = sin5_abs < tol
    q4 = np.where(singular, 0.0, np.arctan2(-sign * R_36[..., 1, 2, None], -sign * R_36[..., 0, 2, None]))
    sin5 = np.where(singular, -R_36[..., 0, 2, None], sign * sin5_abs)
    q5 = np.arctan2(sin5, R_36[..., 2, 2, None])
    c4, s4, c5, s5 = np.cos(q4), np.sin(q4), np.cos(q5), np.sin(q5)
    r0, r1, r2 = (R_36[..., i, 0, None] for i in range(3))
    q6 = np.arctan2(-s4 * r0 + c4 * r1, c4 * c5 * r0 + s4 * c5 * r1 + s5 * r2)
    return q4, q5, q6


def _remove_tool(X_0C: np.ndarray, X_6C: np.ndarray | None) -> np.ndarray:
    """Return X_06 = X_0C X_6C^-1 (rigid inverse)."""
    if X_6C is None:
        return X_0C
    X_6C = np.asarray(X_6C, dtype=float)
    X_C6 = np.eye(4)
    X_C6[:3, :3] = X_6C[:3, :3].T
    X_C6[:3, 3] = -X_6C[:3, :3].T @ X_6C[:3, 3]
    return X_0C @ X_C6


def _shoulder_branches(p_06: np.ndarray, tol: float) -> Iterator[tuple[str, float, float]]:
    """Yield (arm, q1, x1) for the right and left arm.

    x1 is the signed horizontal reach of the wrist centre along the arm
    direction (cos q1, sin q1, 0); the wrist centre is
    Rz(q1) (x1, -d3) in the horizontal plane.
    """
    px, py = float(p_06[0]), float(p_06[1])
    discriminant = px * px + py * py - _D3 * _D3
    if discriminant < -tol * _D3 * _D3:
        return
    x1_abs = math.sqrt(max(discriminant, 0.0))
    azimuth = math.atan2(py, px)
    for arm, x1 in (("right", x1_abs), ("left", -x1_abs)):
        yield arm, azimuth + math.atan2(_D3, x1), x1


def _elbow_branches(x1: float, z1: float, tol: float) -> Iterator[tuple[str, float, float]]:
    """Yield (elbow, q2, q3) for the elbow-up and elbow-down branches.

    Args:
        x1: Horizontal reach of the wrist centre in the arm plane, m.
        z1: Height of the wrist centre above the shoulder, m.
        tol: Relative tolerance on the law-of-cosines argument.
    """
    cos_elbow = (x1 * x1 + z1 * z1 - _A2 * _A2 - _FOREARM * _FOREARM) / (2.0 * _A2 * _FOREARM)
    if abs(cos_elbow) > 1.0 + tol:
        return
    elbow_abs = math.acos(min(1.0, max(-1.0, cos_elbow)))
    side = 1.0 if x1 >= 0.0 else -1.0
    # Elbow above the shoulder-wrist line <=> side * sin(q3 + phi) < 0.
    for elbow, sign in (("up", -side), ("down", side)):
        elbow_angle = sign * elbow_abs  # q3 + atan2(d4, a3)
        q3 = elbow_angle - _FOREARM_ANGLE
        u_x = _A2 + _FOREARM * math.cos(elbow_angle)
        u_z = _FOREARM * math.sin(elbow_angle)
        q2 = math.atan2(z1, x1) - math.atan2(u_z, u_x)
        yield elbow, q2, q3


def _rotation_03(q1: float, q2: float, q3: float) -> np.ndarray:
    """Return R_03 = Rz(q1) Rx(alpha1) Rz(q2 + q3) Rx(alpha3), the rotation of frame 3.

    Uses alpha2 = 0 (parallel joint-2 and joint-3 axes), as in DH_TABLE.
    """
    return _rot_zx(q1, _ALPHA1) @ _rot_zx(q2 + q3, _ALPHA3)


def _rot_zx(theta: float, alpha: float) -> np.ndarray:
    """Return Rz(theta) Rx(alpha), the rotation part of a DH transform."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])


def _wrist_branches(R_36: np.ndarray, tol: float, q4_hint: float) -> Iterator[tuple[str, float, float, float, bool]]:
    """Yield (wrist, q4, q5, q6, singular) with Rz(q4) Ry(-q5) Rz(q6) = R_36.

    Column 3 of R_36 is (-c4 s5, -s4 s5, c5). q4 and q5 come from it; q6 then
    comes from R_56 = (Rz(q4) Ry(-q5))^T R_36 = Rz(q6), so that q6 absorbs the
    rounding error of q4 (accurate even for small sin q5). At the singularity
    (|sin q5| < tol) q4 = q4_hint and q5 is the least-squares fit of column 3.
    """
    sin5_abs = math.hypot(R_36[0, 2], R_36[1, 2])
    cos5 = float(R_36[2, 2])
    if sin5_abs < tol:
        sin5 = -(math.cos(q4_hint) * R_36[0, 2] + math.sin(q4_hint) * R_36[1, 2])
        q5 = math.atan2(sin5, cos5)
        yield "noflip", q4_hint, q5, _q6_from(R_36, q4_hint, q5), True
        return
    for wrist, sign in (("noflip", -1.0), ("flip", 1.0)):
        q4 = math.atan2(-sign * R_36[1, 2], -sign * R_36[0, 2])
        q5 = math.atan2(sign * sin5_abs, cos5)
        yield wrist, q4, q5, _q6_from(R_36, q4, q5), False


def _q6_from(R_36: np.ndarray, q4: float, q5: float) -> float:
    """Return q6 from R_56 = (Rz(q4) Ry(-q5))^T R_36, which is ~Rz(q6).

    Only the first column of R_56 is needed: with M = Rz(q4) Ry(-q5),
    R_56[0, 0] = M[:, 0] . r and R_56[1, 0] = M[:, 1] . r, r = R_36[:, 0].
    """
    c4, s4, c5, s5 = math.cos(q4), math.sin(q4), math.cos(q5), math.sin(q5)
    r0, r1, r2 = R_36[0, 0], R_36[1, 0], R_36[2, 0]
    return math.atan2(-s4 * r0 + c4 * r1, c4 * c5 * r0 + s4 * c5 * r1 + s5 * r2)


def polish_solutions(q: np.ndarray, residual: np.ndarray, X_0C: np.ndarray, X_6C: np.ndarray | None) -> np.ndarray:
    """Return q refined by Newton steps on the geometric Jacobian.

    Args:
        q: (6,) joint angles, rad.
        residual: (6,) pose error of q, see :func:`pose_residuals`.
        X_0C: (4, 4) requested pose of C in frame 0.
        X_6C: (4, 4) pose of C in frame 6 or None.
    """
    for _ in range(_POLISH_MAX_STEPS):
        if np.max(np.abs(residual)) <= _POLISH_THRESHOLD:
            break
        step = np.linalg.lstsq(geometric_jacobian(q, X_6C), residual, rcond=1e-10)[0]
        new_q = wrap(q + step)
        new_residual = pose_residuals(new_q[np.newaxis], X_0C, X_6C)[0]
        if np.linalg.norm(new_residual) >= np.linalg.norm(residual):
            break
        q, residual = new_q, new_residual
    return q


def pose_residuals(Q: np.ndarray, X_0C: np.ndarray, X_6C: np.ndarray | None) -> np.ndarray:
    """Return the (n, 6) pose errors (dp; dw) of X_0C relative to FK(Q[i]), in frame 0.

    dp (m) is the position error of C, dw (rad) the small rotation vector with
    R_0C ~= (I + [dw]x) R_0C(q); both to first order match J dq.
    """
    X = forward_kinematics_batch(Q)
    if X_6C is not None:
        X = X @ np.asarray(X_6C, dtype=float)
    dp = X_0C[:3, 3] - X[:, :3, 3]
    R_err = X_0C[:3, :3] @ np.swapaxes(X[:, :3, :3], 1, 2)
    dw = 0.5 * np.stack(
        [
            R_err[:, 2, 1] - R_err[:, 1, 2],
            R_err[:, 0, 2] - R_err[:, 2, 0],
            R_err[:, 1, 0] - R_err[:, 0, 1],
        ],
        axis=1,
    )
    return np.concatenate([dp, dw], axis=1)


def select_solution(
    solutions: Sequence[IkSolution],
    q_nominal: Sequence[float],
    q_lower: Sequence[float],
    q_upper: Sequence[float],
) -> np.ndarray:
    """Return the solution, shifted by multiples of 2 pi, nearest q_nominal.

    For each solution every joint may be shifted by 2 pi k (k integer) as
    long as it stays within [q_lower, q_upper]; among all such candidates the
    one with the smallest Euclidean joint-space distance ||q - q_nominal||
    (unweighted, rad) is returned. Limits are tested with a 1e-12 rad slack
    for rounding and the result is clipped into them.

    Args:
        solutions: IK solutions, e.g. from :func:`inverse_kinematics_all`.
        q_nominal: (6,) preferred joint angles, rad.
        q_lower: (6,) lower joint limits, rad (may be -inf).
        q_upper: (6,) upper joint limits, rad (may be +inf).

    Returns:
        (6,) joint angles within the limits, rad.

    Raises:
        UnreachablePoseError: If ``solutions`` is empty ("out of reach") or no
            shifted solution fits within the limits ("joint limits"; the
            message lists the violated joints of the closest candidate).
    """
    if len(solutions) == 0:
        raise UnreachablePoseError("out of reach: the pose has no real inverse-kinematics solution")
    Q = np.array([s.q for s in solutions])
    lower = np.broadcast_to(np.asarray(q_lower, dtype=float), (6,))
    upper = np.broadcast_to(np.asarray(q_upper, dtype=float), (6,))
    q, index = select_batch(Q, as_joint_vector(q_nominal), lower, upper)
    if index < 0:
        k_min, k_max = _shift_range(Q, lower, upper)
        raise UnreachablePoseError(_joint_limit_report(solutions, Q, k_min, k_max, lower, upper))
    return q


def _shift_range(Q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The smallest and largest k for which Q + 2 pi k is within the limits (k_min > k_max: none)."""
    return np.ceil((lower - _LIMIT_TOL - Q) / TWO_PI), np.floor((upper + _LIMIT_TOL - Q) / TWO_PI)


def select_batch(Q: np.ndarray, q_nominal: np.ndarray, q_lower, q_upper) -> tuple[np.ndarray, np.ndarray]:
    """:func:`select_solution` for arrays: in each set of candidates, the one nearest q_nominal within the limits.

    Args:
        Q: (..., m, 6) candidate solutions, rad (a row of NaN: no solution on that branch).
        q_nominal: (..., 6) preferred joint angles, rad (broadcast against Q's leading axes).
        q_lower, q_upper: (6,) limits, rad (may be -inf / inf).

    Returns:
        (q, index): (..., 6) the chosen solution, shifted by 2 pi k and clipped
        into the limits as in :func:`select_solution` (NaN where no candidate
        fits), and (...,) the candidate's index (-1 where none fits).
    """
    q_nominal = np.asarray(q_nominal, dtype=float)[..., None, :]
    lower, upper = np.asarray(q_lower, dtype=float), np.asarray(q_upper, dtype=float)
    with np.errstate(invalid="ignore"):
        k_min, k_max = _shift_range(Q, lower, upper)
        fits = np.all(k_min <= k_max, axis=-1)
        candidates = Q + TWO_PI * np.clip(np.round((q_nominal - Q) / TWO_PI), k_min, k_max)
    distance = np.where(fits, np.linalg.norm(candidates - q_nominal, axis=-1), np.inf)
    index = np.argmin(distance, axis=-1)
    best = np.take_along_axis(candidates, index[..., None, None], axis=-2)[..., 0, :]
    none = ~np.isfinite(np.min(distance, axis=-1))
    return np.where(none[..., None], np.nan, np.clip(best, lower, upper)), np.where(none, -1, index)


def _joint_limit_report(
    solutions: Sequence[IkSolution],
    Q: np.ndarray,
    k_min: np.ndarray,
    k_max: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> str:
    """Describe the violated joints of the solution closest to the limits."""
    below = Q + TWO_PI * k_max  # largest shift not above the upper limit
    above = Q + TWO_PI * k_min  # smallest shift not below the lower limit
    under = np.where(k_min > k_max, lower - below, 0.0)
    over = np.where(k_min > k_max, above - upper, 0.0)
    use_above = over < under
    violation = np.where(use_above, over, under)
    best = int(np.argmin(violation.sum(axis=1)))
    parts = []
    for j in np.flatnonzero(violation[best] > 0.0):
        if use_above[best, j]:
            value, text, limit = above[best, j], "exceeds its upper limit", upper[j]
        else:
            value, text, limit = below[best, j], "is below its lower limit", lower[j]
        amount = violation[best, j]
        parts.append(
            f"q{j + 1} = {value:.3f} rad {text} {limit:.3f} rad by {amount:.3f} rad ({math.degrees(amount):.1f} deg)"
        )
    return (
        f"joint limits: none of the {len(solutions)} inverse-kinematics solutions fits "
        f"within the joint limits for any 2 pi shift; in the closest one "
        f"({solutions[best].label}) " + "; ".join(parts)
    )


def solve_ik(
    X_0C: np.ndarray,
    X_6C: np.ndarray | None,
    q_nominal: Sequence[float],
    q_lower: Sequence[float] | None = None,
    q_upper: Sequence[float] | None = None,
) -> np.ndarray:
    """Return the joint angles, within the limits, nearest q_nominal that reach X_0C.

    :func:`inverse_kinematics_all` followed by :func:`select_solution`.

    Args:
        X_0C: (4, 4) requested pose of the tool frame C in frame 0.
        X_6C: (4, 4) pose of C in frame 6; None = identity.
        q_nominal: (6,) preferred joint angles, rad (e.g. :data:`Q_NOMINAL`).
        q_lower: (6,) lower joint limits, rad; None = ``qlim()[:, 0]``.
        q_upper: (6,) upper joint limits, rad; None = ``qlim()[:, 1]``.

    Returns:
        (6,) joint angles, rad.

    Raises:
        UnreachablePoseError: The wrist centre is "out of reach" (the message
            gives its distance and the arm's reach) or every solution violates
            the "joint limits"; the message also states the requested pose.
    """
    X_0C = np.asarray(X_0C, dtype=float)
    limits = qlim()
    q_lower = limits[:, 0] if q_lower is None else q_lower
    q_upper = limits[:, 1] if q_upper is None else q_upper
    solutions = inverse_kinematics_all(X_0C, X_6C)
    if not solutions:
        reason = _reach_report(_remove_tool(X_0C, X_6C)[:3, 3])
        raise UnreachablePoseError(f"{_describe_pose(X_0C)} is {reason}")
    try:
        return select_solution(solutions, q_nominal, q_lower, q_upper)
    except UnreachablePoseError as error:
        raise UnreachablePoseError(f"{_describe_pose(X_0C)} cannot be reached within the {error}") from error


def _reach_report(p_06: np.ndarray) -> str:
    """Explain, with numbers, why the wrist centre p_06 (m, frame 0) is out of reach."""
    radial = math.hypot(p_06[0], p_06[1])
    height = p_06[2] - _D1
    in_plane = math.sqrt(max(radial * radial - _D3 * _D3, 0.0) + height * height)
    shoulder_distance = math.hypot(radial, height)
    far = math.hypot(_A2 + _FOREARM, _D3)
    near = math.hypot(_A2 - _FOREARM, _D3)
    where = (
        f"out of reach: the wrist centre ({p_06[0]:.4f}, {p_06[1]:.4f}, {p_06[2]:.4f}) m is "
        f"{shoulder_distance:.4f} m from the shoulder (0, 0, {_D1}) m"
    )
    if radial < _D3:
        return f"{where} and {radial:.4f} m from the joint-1 axis, closer than the shoulder offset d3 = {_D3} m"
    if in_plane > _A2 + _FOREARM:
        return (
            f"{where}, farther than the arm's reach {far:.4f} m "
            f"(upper arm a2 = {_A2} m, forearm sqrt(a3^2 + d4^2) = {_FOREARM:.4f} m, "
            f"shoulder offset d3 = {_D3} m)"
        )
    return f"{where}, closer than the arm's minimum reach {near:.4f} m"


def reach_shortfall(X_0C: np.ndarray, X_6C: np.ndarray | None) -> tuple[str, float, np.ndarray]:
    """How far the wrist centre of the tool pose X_0C lies outside the arm's workspace.

    The wrist centre is reachable when it is at least d3 from the joint-1 axis
    and its distance D from the shoulder point (0, 0, d1) is within
    [hypot(a2 - forearm, d3), hypot(a2 + forearm, d3)] (the arm plane's
    distance sqrt(D² - d3²) within [|a2 - forearm|, a2 + forearm];
    :func:`_reach_report` says the same in words). Moving the pose straight
    toward (away from) the shoulder point changes D by the distance moved, so
    the distance returned is the least move that brings it into reach.

    Returns:
        (what to do, how far, m, the point to move toward or away from in frame 0):
        ``"toward the shoulder"`` when too far, ``"away from the shoulder"`` when
        too near, ``"away from the joint-1 axis"`` inside the shoulder offset;
        ``("", 0.0, ...)`` when the wrist centre is within reach.
    """
    p_06 = _remove_tool(np.asarray(X_0C, dtype=float), X_6C)[:3, 3]
    shoulder = np.array([0.0, 0.0, _D1])
    radial = math.hypot(p_06[0], p_06[1])
    if radial < _D3:
        return "away from the joint-1 axis", _D3 - radial, shoulder
    distance = math.hypot(radial, p_06[2] - _D1)
    far, near = math.hypot(_A2 + _FOREARM, _D3), math.hypot(_A2 - _FOREARM, _D3)
    if distance > far:
        return "toward the shoulder", distance - far, shoulder
    if distance < near:
        return "away from the shoulder", near - distance, shoulder
    return "", 0.0, shoulder


def _describe_pose(X_0C: np.ndarray) -> str:
    """Return 'the requested pose X_0C (p = ..., R = ...)' for error messages."""
    p = X_0C[:3, 3]
    rows = ", ".join("[" + ", ".join(f"{v:.4f}" for v in row) + "]" for row in X_0C[:3, :3])
    return f"the requested pose X_0C (p = ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m, R = [{rows}])"
