"""The desired task-space pose of the tool tip, y = (x, y, z, O, A, T), and its rates, as a system.

:class:`TaskSpaceTrajectorySource` outputs a
:class:`~drake_hfp.trajectories.trajectory.TaskTrajectory` (segments played one
after the other from the robot's initial pose). The trajectory's parts are the
package :mod:`drake_hfp.trajectories`: the segment types
(:mod:`~drake_hfp.trajectories.segments`: :class:`Hold`, :class:`Line`,
:class:`ThesisCircle`, :class:`Analytic`, :class:`Sampled`), their compiled
pieces (:mod:`~drake_hfp.trajectories.pieces`), the parameter checks
(:mod:`~drake_hfp.trajectories.checks`) and the trajectory itself
(:mod:`~drake_hfp.trajectories.trajectory`).
"""

import math

from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, TrajectorySource

from drake_hfp.trajectories.segments import (
    TrajectoryError,
)
from drake_hfp.trajectories.trajectory import TaskTrajectory

__all__ = ["TaskSpaceTrajectorySource"]


class TaskSpaceTrajectorySource(Diagram):
    """Outputs the desired task-space pose of ``tool_tip`` and its rates at the context time.

    Output ports (all depend on time only):

    ============  ====  =========================================================
    port          size  content, order (x, y, z, O, A, T)
    ============  ====  =========================================================
    y_des         6     position of C in T (m), OAT angles of R_TC (rad)
    ydot_des      6     ẏ: m/s, rad/s (OAT-angle rates, not ω)
    yddot_des     6     ÿ: m/s², rad/s²
    ============  ====  =========================================================

    Before t = 0 and after the trajectory's end the outputs hold the first /
    last pose with zero rates (:class:`TaskTrajectory`).

    Hold, Line, ThesisCircle and Sampled segments are exact polynomials plus
    sinusoids of time: the trajectory is then one Drake trajectory
    (:meth:`TaskTrajectory.exact_trajectory`) in a C++ ``TrajectorySource``
    whose 18 rows a ``Demultiplexer`` splits into the three ports — no Python
    per step; it equals :meth:`TaskTrajectory.eval` to rounding (≤ 1e-12,
    tested). With an Analytic segment (a Python function) the ports are one
    Python system calling :meth:`TaskTrajectory.eval` (memoised: the three
    ports at one time cost one evaluation).

    Args:
        trajectory: The :class:`TaskTrajectory` to output.
    """

    def __init__(self, trajectory: TaskTrajectory):
        super().__init__()
        if not isinstance(trajectory, TaskTrajectory):
            raise TrajectoryError(f"TaskSpaceTrajectorySource needs a TaskTrajectory; got {type(trajectory).__name__}")
        self._trajectory = trajectory
        builder = DiagramBuilder()
        exact = trajectory.exact_trajectory()
        if exact is not None:
            source = builder.AddNamedSystem("trajectory", TrajectorySource(exact))
            split = builder.AddNamedSystem("rates", Demultiplexer([6, 6, 6]))
            builder.Connect(source.get_output_port(), split.get_input_port())
            ports = [split.get_output_port(i) for i in range(3)]
        else:
            leaf = builder.AddNamedSystem("trajectory", TrajectoryLeaf(trajectory))
            ports = [leaf.get_output_port(i) for i in range(3)]
        self.compiled = exact is not None  # evaluated in C++
        for port, name in zip(ports, ("y_des", "ydot_des", "yddot_des")):
            builder.ExportOutput(port, name)
        builder.BuildInto(self)

    @property
    def trajectory(self) -> TaskTrajectory:
        """The trajectory this source outputs."""
        return self._trajectory


class TrajectoryLeaf(LeafSystem):
    """The three ports from :meth:`TaskTrajectory.eval` in Python (for trajectories with an Analytic segment).

    The last evaluation (t → y, ẏ, ÿ) is memoised, so the three ports at one
    time cost one trajectory evaluation. This is context-independent and safe:
    the outputs are a pure function of time and the trajectory is immutable.
    """

    def __init__(self, trajectory: TaskTrajectory):
        super().__init__()
        self._trajectory = trajectory
        self._memo = (math.nan, trajectory.eval(0.0))
        ticket = {self.time_ticket()}
        self.DeclareVectorOutputPort(name="y_des", size=6, calc=self._calc_y, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(name="ydot_des", size=6, calc=self._calc_ydot, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(name="yddot_des", size=6, calc=self._calc_yddot, prerequisites_of_calc=ticket)

    def _eval(self, t: float):
        memo = self._memo  # one tuple: read and replaced atomically
        if memo[0] == t:
            return memo[1]
        out = self._trajectory.eval(t)
        self._memo = (t, out)
        return out

    def _calc_y(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._eval(context.get_time())[0])

    def _calc_ydot(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._eval(context.get_time())[1])

    def _calc_yddot(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._eval(context.get_time())[2])
