"""General inverse kinematics of the tool tip, for any arm (docs/arms.md, "Inverse kinematics").

Gauss–Newton steps with the minimum-norm least-squares step (the solution nearest the start for a
redundant arm), joint limits clipped; where they do not converge, a bounded nonlinear least-squares
solve (scipy's trust-region reflective ``least_squares``, joint limits as bounds) of the 6 pose residuals of
``tool_tip``: the position error and the rotation error log(R_FC R_FD^T) as an
axis-angle vector, both in the frame F the pose is given in. Drake gives the
forward kinematics and the tool tip's spatial Jacobian (its rotational rows are
the exact derivative of the rotation error at zero error). It starts from the
seed (default ``q_nominal``); when that start does not reach the pose, from
``starts`` more configurations drawn uniformly within the limits by a
generator seeded with ``seed``, and returns the solution nearest ``q_nominal``.
Same arguments, same answer.

For the PUMA, :meth:`drake_hfp.robots.puma560.model.RobotKinematics.ik` (closed form, all 8
branches) stays the fast path; ``tests/test_arms.py`` checks that both agree.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import Frame, JacobianWrtVariable

from drake_hfp.common.errors import UnreachablePoseError
from drake_hfp.robots.arm import Arm

__all__ = ["ArmIK", "ArmKinematics", "kinematics_of"]

#: Largest pose residual (m; rad) of a solution.
TOLERANCE = 1e-10


class ArmIK:
    """Forward and numerical inverse kinematics of an arm's ``tool_tip`` in a frame F.

    Owns a context of the (finalised) plant, so it never touches a simulation's.
    The plant's other positions (none for an arm loaded by
    :func:`drake_hfp.robots.loading.add_user_arm`) stay at their defaults.
    """

    def __init__(self, arm: Arm, frame: Frame | None = None):
        self.arm = arm
        self.plant = arm.plant
        self.frame = frame if frame is not None else arm.base
        self._context = self.plant.CreateDefaultContext()
        self._q_all = self.plant.GetPositions(self._context).copy()
        self.q_indices = arm.q_indices()
        self.q_lower = self.plant.GetPositionLowerLimits()[self.q_indices]
        self.q_upper = self.plant.GetPositionUpperLimits()[self.q_indices]

    def _set_q(self, q) -> None:
        self._q_all[self.q_indices] = q
        self.plant.SetPositions(self._context, self._q_all)

    def X_FC(self, q) -> RigidTransform:
        """Pose of ``tool_tip`` in F at joint angles q (rad)."""
        self._set_q(np.asarray(q, dtype=float))
        return self.plant.CalcRelativeTransform(self._context, self.frame, self.arm.tool_tip)

    def residual(self, q, X_FD: RigidTransform) -> np.ndarray:
        """(p_FC - p_FD, log(R_FC R_FD^T)) in F: zero where the tool tip is at the pose D."""
        X_FC = self.X_FC(q)
        angle_axis = (X_FC.rotation() @ X_FD.rotation().inverse()).ToAngleAxis()
        return np.concatenate([X_FC.translation() - X_FD.translation(), angle_axis.angle() * angle_axis.axis()])

    def manipulability(self, q) -> float:
        """w = √det(J Jᵀ) of the tool tip's 6×n Jacobian at q (Yoshikawa 1985; |det J| for n = 6)."""
        J = self._jacobian(np.asarray(q, dtype=float), None)
        return math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))

    def _jacobian(self, q, X_FD) -> np.ndarray:
        self._set_q(np.asarray(q, dtype=float))
        J = self.plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kQDot, self.arm.tool_tip, np.zeros(3), self.frame, self.frame
        )
        J = J[:, self.q_indices]
        return np.vstack([J[3:], J[:3]])

    def _newton(self, q0, X_FD, lower, upper, iterations: int = 30) -> tuple[np.ndarray, float]:
        """Gauss–Newton steps q ← clip(q − J⁺ r) from q0 (the minimum-norm step: for a redundant arm the
        solution nearest q0); the residual's largest entry at the end."""
        q, best = np.array(q0, dtype=float), (math.inf, None)
        for _ in range(iterations):  # to rounding: past TOLERANCE while the residual still falls
            r = self.residual(q, X_FD)
            error = float(np.max(np.abs(r)))
            if error >= best[0]:
                break
            best = (error, q)
            q = np.clip(q - np.linalg.lstsq(self._jacobian(q, X_FD), r, rcond=None)[0], lower, upper)
        return best[1], best[0]

    def _walk(self, q0, X_FD, lower, upper) -> tuple[np.ndarray, float]:
        q, error = self._newton(q0, X_FD, lower, upper)
        if error <= TOLERANCE:
            return q, error
        import scipy.optimize  # here: importing it costs a run's start-up 0.3 s, and the PUMA never needs it

        result = scipy.optimize.least_squares(
            self.residual,
            q0,
            jac=self._jacobian,
            bounds=(lower, upper),
            method="trf",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=100,
            args=(X_FD,),
        )
        return result.x, float(np.max(np.abs(self.residual(result.x, X_FD))))

    def _bounds(self, respect_joint_limits: bool) -> tuple[np.ndarray, np.ndarray]:
        if respect_joint_limits:
            return self.q_lower, self.q_upper
        n = len(self.q_indices)
        return np.full(n, -np.inf), np.full(n, np.inf)

    def _starts(self, q0, lower, upper, starts: int, seed: int):
        yield q0
        rng = np.random.default_rng(seed)
        lo, hi = np.maximum(lower, -math.pi), np.minimum(upper, math.pi)
        for _ in range(starts):
            yield rng.uniform(lo, hi)

    def solve(
        self,
        X_FD: RigidTransform,
        *,
        q_nominal=None,
        q_seed=None,
        respect_joint_limits: bool = True,
        starts: int = 16,
        seed: int = 0,
    ) -> np.ndarray:
        """Joint angles that put ``tool_tip`` at the pose X_FD.

        Args:
            X_FD: the desired pose of the tool tip in F.
            q_nominal: the posture a solution is picked nearest to; None = the
                middle of the joint limits (0 where a joint has none).
            q_seed: the first start; None = ``q_nominal``.
            respect_joint_limits: the model's position limits as bounds
                (False: a purely kinematic solution, for reach studies).
            starts: further starts when the first does not reach the pose.
            seed: the seed of those starts' draws.

        Raises:
            UnreachablePoseError: no start reached the pose within TOLERANCE
                (out of reach, or not within the joint limits).
        """
        lower, upper = self._bounds(respect_joint_limits)
        if q_nominal is None:
            middle = self.q_lower + self.q_upper  # nan where a joint has no limits
            q_nominal = np.where(np.isfinite(middle), middle / 2, 0.0)
        q_nominal = np.asarray(q_nominal, dtype=float)
        if q_nominal.shape != (len(self.q_indices),):
            raise ValueError(
                f"q_nominal needs {len(self.q_indices)} entries (one per arm joint); got {q_nominal.shape}"
            )
        q0 = np.asarray(q_seed if q_seed is not None else q_nominal, dtype=float)
        found, best = [], math.inf
        for i, start in enumerate(self._starts(q0, lower, upper, starts, seed)):
            q, error = self._walk(self._inside(start, lower, upper), X_FD, lower, upper)
            best = min(best, error)
            if error <= TOLERANCE:
                if i == 0:
                    return q
                found.append(q)
        if not found:
            raise UnreachablePoseError(
                f"tool pose p = {np.array2string(X_FD.translation(), precision=4)} m in {self.frame.name()}: "
                f"no IK solution{' within the joint limits' if respect_joint_limits else ''} "
                f"from {starts + 1} starts (smallest residual {best:.3g})"
            )
        return min(found, key=lambda q: float(np.linalg.norm(q - q_nominal)))

    @staticmethod
    def _inside(q, lower, upper) -> np.ndarray:
        """q moved strictly inside the bounds (the solver needs an interior start)."""
        span = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
        margin = 1e-9 * np.maximum(span, 1.0)
        return np.clip(q, lower + margin, upper - margin)


class ArmKinematics:
    """Forward and inverse kinematics of any arm's ``tool_tip`` in its task frame T, by :class:`ArmIK`.

    The same interface as the PUMA's closed-form :class:`drake_hfp.robots.puma560.model.RobotKinematics`, so the
    run's planning is one code for every arm.
    """

    def __init__(self, arm: Arm):
        self.robot = self.arm = arm
        self.plant = arm.plant
        self.solver = ArmIK(arm, frame=arm.task)  # its numerical IK in T
        self.q_lower, self.q_upper = self.solver.q_lower, self.solver.q_upper
        self.num_joints = arm.num_joints

    def X_TC(self, q) -> RigidTransform:
        """Pose of ``tool_tip`` in the task frame at joint angles q (rad)."""
        return self.solver.X_FC(q)

    def y(self, q, *, near=None) -> np.ndarray:
        """Tool pose y = (x, y, z, O, A, T) in the task frame at q."""
        from drake_hfp.robots.puma560.model import pose_to_y

        return pose_to_y(self.X_TC(q), near=near)

    def manipulability(self, q) -> float:
        """w = √det(J Jᵀ) of the tool tip's 6×n Jacobian at q (:meth:`ArmIK.manipulability`)."""
        return self.solver.manipulability(q)

    def ik(self, y, *, q_nominal=None, respect_joint_limits: bool = True) -> np.ndarray:
        """Joint angles that put ``tool_tip`` at y = (x, y, z, O, A, T) in T, nearest ``q_nominal``.

        ``q_nominal`` (default: the middle of the joint limits) is also the solver's first start, so
        a walk along a path that passes the previous solution stays on its branch.

        Raises:
            UnreachablePoseError: naming the pose (no solution from any start).
        """
        from drake_hfp.robots.puma560.model import describe_y, y_to_pose

        y = np.asarray(y, dtype=float)
        if y.shape != (6,):
            raise ValueError(f"a tool pose y has 6 entries (x, y, z, O, A, T); got shape {y.shape}")
        try:
            return self.solver.solve(y_to_pose(y), q_nominal=q_nominal, respect_joint_limits=respect_joint_limits)
        except UnreachablePoseError as error:
            raise UnreachablePoseError(
                f"{describe_y(y)} cannot be reached by the arm ({error}); move the pose or the task frame"
            ) from None


def kinematics_of(arm: Arm):
    """The arm's kinematics in T: the PUMA's closed form (its fast path), else :class:`ArmKinematics`."""
    if arm.is_puma:
        from drake_hfp.robots.puma560.model import RobotKinematics

        return RobotKinematics(arm)
    return ArmKinematics(arm)
