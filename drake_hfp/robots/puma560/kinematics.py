"""Kinematics of the Unimation PUMA 560: forward, Jacobian, closed-form inverse.

Pure numpy (no pydrake), so it can be imported and tested anywhere.

Model
-----
Standard (distal) Denavit-Hartenberg parameters of Corke's Robotics Toolbox
``Puma560`` (Corke & Armstrong-Helouvry 1994), without joint offsets. The
transform of joint i is ``A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` and
``X_0i = A_1 ... A_i`` (``X_0i`` is the pose of frame i in the base frame 0).

* Frame 0 is the base on the floor, z up along the joint-1 axis; the
  shoulder (intersection of the joint-1 and joint-2 axes) is ``d1`` above it.
* At q = 0 the upper arm points along +x0, the forearm points up (+z0), the
  shoulder offset ``d3`` puts the arm on the -y0 side, and the wrist centre
  is at ``(a2 + a3, -d3, d1 + d4) = (0.4521, -0.15005, 1.1036)`` m.
* Frame 6's origin is the wrist centre (``d6 = 0``). The tool frame C is
  rigidly attached to frame 6 by ``X_6C`` (supplied by the caller).

Poses are 4x4 homogeneous matrices in monogram notation: ``X_0C`` is the pose
of frame C measured and expressed in frame 0. Lengths are in metres, angles in
radians unless a name says ``_DEG``.

Branch labels of the inverse kinematics (every label is geometric, so it
depends only on q, not on how the solution was computed):

* arm ``'right'`` / ``'left'``: the wrist centre lies in front of / behind the
  shoulder along the horizontal arm direction ``(cos q1, sin q1, 0)``; for the
  right arm a positive q2 raises the wrist (the definition of Fu, Gonzalez &
  Lee). At q = 0 the arm is a right arm: seen from behind the robot, the arm
  hangs on the right of the shoulder.
* elbow ``'up'`` / ``'down'``: the elbow (origin of frame 2, on the joint-3
  axis) is above / below the line from the shoulder to the wrist centre. For
  the right arm, elbow up means ``sin(q3 + phi) < 0`` with
  ``phi = atan2(d4, a3)`` (87.3 deg), i.e. q3 in (-267.3, -87.3) deg, within
  the limits q3 in [-225, -87.3) deg; for the left arm the opposite.
* wrist ``'noflip'`` / ``'flip'``: ``sin q5 <= 0`` / ``sin q5 > 0``. The two
  branches differ by ``(q4, q5, q6) -> (q4 + pi, -q5, q6 + pi)``. The labels
  are chosen so that the natural tool-down posture in front of the robot with
  an untwisted forearm (q4 = 0, e.g. :data:`Q_NOMINAL`) is ``'noflip'``; the
  flipped twin needs q4 = +-180 deg, outside the q4 limits.

Compare branches with other software by geometry, not by letter: the 'l'/'r'
and 'n'/'f' letters of Corke's ``ikine6s`` have not kept one meaning across
toolbox releases.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from drake_hfp.math.oat import wrap_angle

__all__ = [
    "DH_TABLE",
    "QLIM_DEG",
    "Q_NOMINAL",
    "dh_transform",
    "forward_kinematics",
    "frame_poses",
    "geometric_jacobian",
    "qlim",
]

_PI = math.pi
TWO_PI = 2.0 * math.pi

DH_TABLE = np.array(
    [
        # d (m)    a (m)    alpha (rad)
        [0.6718, 0.0, +_PI / 2],
        [0.0, 0.4318, 0.0],
        [0.15005, 0.0203, -_PI / 2],
        [0.4318, 0.0, +_PI / 2],
        [0.0, 0.0, -_PI / 2],
        [0.0, 0.0, 0.0],
    ]
)
"""(6, 3) standard DH parameters (d_i, a_i, alpha_i) of joints 1..6; theta_i = q_i."""
DH_TABLE.setflags(write=False)

QLIM_DEG = np.array(
    [
        [-160.0, 160.0],
        [-45.0, 225.0],
        [-225.0, 45.0],
        [-110.0, 170.0],
        [-100.0, 100.0],
        [-266.0, 266.0],
    ]
)
"""(6, 2) joint limits (lower, upper) in degrees (Wang & Chen 1991, as in Corke's toolbox)."""
QLIM_DEG.setflags(write=False)

Q_NOMINAL = np.array([0.0, _PI / 4, -_PI, 0.0, -_PI / 4, 0.0])
"""Nominal posture (rad): right arm, elbow up, wrist not flipped, tool straight down.

``q = (0, 45, -180, 0, -45, 0)`` deg. The arm faces +x0; the upper arm rises
45 deg forward, the elbow is bent at a right angle (q3 + atan2(d4, a3) = -92.7
deg) so that the forearm descends 45 deg forward, and the wrist bends the
remaining 45 deg so that z6 (and a tool along z6) points straight down
(q2 + q3 + q5 = -pi). The wrist centre is at (0.596, -0.150, 0.657) m in frame
0, 0.60 m in front of and 0.014 m below the shoulder. It is Corke's ``qn``
with q5 mirrored (tool down instead of forward) and q3 written as -pi, inside
the q3 range [-225, 45] deg. Every joint is at least 45 deg from its limits
(except q4, 110 deg from its lower one), |sin q5| = 0.71 (far from the wrist
singularity) and the elbow and shoulder are far from their singularities
(condition number of the 6x6 Jacobian at frame 6 about 7.5).
"""
Q_NOMINAL.setflags(write=False)


def qlim() -> np.ndarray:
    """Return the joint limits in radians.

    Returns:
        (6, 2) array, row i = (lower, upper) limit of joint i+1 in rad.
    """
    return np.radians(QLIM_DEG)


# --- forward kinematics ------------------------------------------------------


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Return the standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha).

    Args:
        theta: Joint angle about z_{i-1}, rad.
        d: Offset along z_{i-1}, m.
        a: Link length along x_i, m.
        alpha: Link twist about x_i, rad.

    Returns:
        (4, 4) pose X_{i-1,i} of frame i in frame i-1.
    """
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def frame_poses(q: Sequence[float]) -> list[np.ndarray]:
    """Return the poses of the seven DH frames in the base frame.

    Args:
        q: (6,) joint angles, rad.

    Returns:
        List [X_00, X_01, ..., X_06] of (4, 4) poses in frame 0 (X_00 = I).
    """
    q = as_joint_vector(q)
    poses = [np.eye(4)]
    for theta, (d, a, alpha) in zip(q, DH_TABLE):
        poses.append(poses[-1] @ dh_transform(theta, d, a, alpha))
    return poses


def forward_kinematics(q: Sequence[float], X_6C: np.ndarray | None = None) -> np.ndarray:
    """Return the pose of the tool frame C in the base frame (thesis App. B eq. B.2).

    The thesis writes ⁰A₆ out term by term; here it is the product of the DH
    transforms of :data:`DH_TABLE` (tests/test_puma_kinematics.py checks it
    against an independent DH product, tests/test_model.py the model file
    against the same product).

    Args:
        q: (6,) joint angles, rad.
        X_6C: (4, 4) pose of the tool frame C in frame 6; None = identity
            (then C is frame 6, whose origin is the wrist centre).

    Returns:
        (4, 4) pose X_0C.
    """
    X_06 = frame_poses(q)[-1]
    return X_06 if X_6C is None else X_06 @ np.asarray(X_6C, dtype=float)


def geometric_jacobian(q: Sequence[float], X_6C: np.ndarray | None = None) -> np.ndarray:
    """Return the geometric Jacobian of the tool frame C, in frame 0 (thesis App. B eq. B.1).

    Column i maps qdot_i to the spatial velocity of frame C: translational
    velocity of the point C (origin of frame C) on top, angular velocity
    below, both expressed in frame 0: ``(v_0C; w_0C) = J qdot``.

    Args:
        q: (6,) joint angles, rad.
        X_6C: (4, 4) pose of C in frame 6; None = identity (point = wrist centre).

    Returns:
        (6, 6) Jacobian; rows 0-2 in m/rad, rows 3-5 dimensionless.
    """
    poses = np.array(frame_poses(q))
    X_0C = poses[6] if X_6C is None else poses[6] @ np.asarray(X_6C, dtype=float)
    axes = poses[:6, :3, 2]  # row i: z of frame i = axis of joint i+1
    lever = X_0C[:3, 3] - poses[:6, :3, 3]  # from a point of that axis to C
    return np.vstack([np.cross(axes, lever).T, axes.T])


# --- inverse kinematics ------------------------------------------------------


def forward_kinematics_batch(Q: np.ndarray) -> np.ndarray:
    """Return the (n, 4, 4) poses X_06 for the (n, 6) joint angles Q (rad)."""
    ct, st = np.cos(Q), np.sin(Q)
    d, a, alpha = DH_TABLE.T
    ca, sa = np.cos(alpha), np.sin(alpha)
    A = np.zeros(Q.shape + (4, 4))  # A[k, i] = joint i+1 transform of solution k
    A[..., 0, 0], A[..., 0, 1], A[..., 0, 2], A[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    A[..., 1, 0], A[..., 1, 1], A[..., 1, 2], A[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    A[..., 2, 1], A[..., 2, 2], A[..., 2, 3], A[..., 3, 3] = sa, ca, d, 1.0
    X = A[:, 0]
    for i in range(1, 6):
        X = X @ A[:, i]
    return X


# --- small helpers -----------------------------------------------------------


def as_joint_vector(q: Sequence[float]) -> np.ndarray:
    """Return q as a (6,) float array or raise ValueError."""
    q = np.asarray(q, dtype=float)
    if q.shape != (6,):
        raise ValueError(f"expected 6 joint angles, got an array of shape {q.shape}")
    return q


def wrap(angles: np.ndarray) -> np.ndarray:
    """Joint angles (rad) wrapped into (−π, π] exactly, the IK's convention.

    The project's one wrap (:func:`drake_hfp.math.oat.wrap_angle`) mirrored, −wrap(−a) = mod(a + π, 2π) − π,
    with the rounding edge −π (an angle a ulp above π) sent to π.
    """
    wrapped = -wrap_angle(-np.asarray(angles, dtype=float))
    return np.where(wrapped <= -_PI, _PI, wrapped)
