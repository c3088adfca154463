"""The controller model's per-update cost: the compiled kernel against Drake's queries, in one process.

One update of a tool-space controller's kinematics and dynamics, as ToolHybrid
does it: ``set_state(x)``, ``tool_kinematics()``, ``torque(q̈, F_C, J_C)``.

* kernel — :class:`drake_hfp.control.model.ControllerModel` (the compiled kernel);
* drake — :class:`DrakeQueries`, the same three calls on Drake's queries
  (CalcRelativeTransform, CalcJacobianSpatialVelocity,
  CalcBiasSpatialAcceleration, CalcInverseDynamics), the implementation the
  kernel replaced, kept here as the reference;
* kernel calls alone — the two numba calls per update without the Python
  wrapper (what a compiled control step pays).

The controllers' compiled control step calls the kernel directly (no model
object in between), so the whole update in a simulation is timed with the
contenders (UpdateTimer), not here.

The paths alternate over the same random states (each update a new state), and
the reported ratio is the median of the per-repetition ratios. The compile
time is measured in fresh processes with an empty numba cache (first run) and
again with the cache it left (second run).
"""

import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from benchmarks.measure import load_average, note, stats

_V_FIRST = [3, 4, 5, 0, 1, 2]  # Drake's [ω; v] rows → the project's (v; ω)


class DrakeQueries:
    """The controller model's per-step terms from Drake's own queries (the reference path)."""

    def __init__(self, X_ST=None):
        from pydrake.multibody.tree import MultibodyForces

        from drake_hfp.robots.puma560.model import make_robot_plant

        self.robot = make_robot_plant(X_ST=X_ST)
        self.plant = self.robot.plant
        self.context = self.plant.CreateDefaultContext()
        self._x = np.full(12, np.nan)
        self._forces = MultibodyForces(self.plant)
        self.effort_limits = np.array(
            [self.plant.get_joint_actuator(i).effort_limit() for i in self.plant.GetJointActuatorIndices()]
        )

    def set_state(self, x):
        if not np.array_equal(x, self._x):
            self.plant.SetPositionsAndVelocities(self.context, x)
            self._x[:] = x

    def tool_kinematics(self):
        from pydrake.multibody.tree import JacobianWrtVariable

        from drake_hfp.control.model import ToolKinematics

        plant, ctx, robot = self.plant, self.context, self.robot
        X_TC = plant.CalcRelativeTransform(ctx, robot.task, robot.tool_tip)
        J = plant.CalcJacobianSpatialVelocity(
            ctx, JacobianWrtVariable.kV, robot.tool_tip, np.zeros(3), robot.task, robot.tool_tip
        )
        A = plant.CalcBiasSpatialAcceleration(
            ctx, JacobianWrtVariable.kV, robot.tool_tip, np.zeros(3), robot.task, robot.tool_tip
        ).get_coeffs()
        M = X_TC.GetAsMatrix34()
        return ToolKinematics(M[:, 3], M[:, :3], J[_V_FIRST], A[_V_FIRST], self._x[6:])

    def torque(self, qddot, wrench=None, J=None):
        self.plant.CalcForceElementsContribution(self.context, self._forces)
        tau = self.plant.CalcInverseDynamics(self.context, qddot, self._forces)
        if wrench is not None:
            tau -= J.T @ wrench
        return tau


def _update(model, x, qddot, wrench):
    model.set_state(x)
    kin = model.tool_kinematics()
    return model.torque(qddot, wrench, kin.J_C)


def _time_path(run, states, qddots, wrench) -> tuple[float, float]:
    """µs per update (wall, CPU) over the states."""
    wall, cpu = time.perf_counter(), time.process_time()
    for x, qdd in zip(states, qddots):
        run(x, qdd, wrench)
    n = len(states)
    return (time.perf_counter() - wall) / n * 1e6, (time.process_time() - cpu) / n * 1e6


def bench_update(updates: int, reps: int, quiet: bool) -> dict:
    """Alternated repetitions of the three paths; medians and per-repetition ratios to the Drake path."""
    from drake_hfp.control.model import ControllerModel
    from drake_hfp.kernel.algorithms import inverse_dynamics, update_tool_kinematics

    compiled, reference = ControllerModel(), DrakeQueries()
    m, d = compiled.kernel_model, compiled.kernel_data
    rng = np.random.default_rng(0)
    states = [np.concatenate([rng.uniform(-2, 2, 6), rng.uniform(-1, 1, 6)]) for _ in range(updates)]
    qddots = [rng.uniform(-5, 5, 6) for _ in range(updates)]
    wrench = np.array([0.5, -0.3, -10.0, 0.01, 0.02, 0.0])
    x0 = states[0]
    np.testing.assert_allclose(
        _update(compiled, x0, qddots[0], wrench), _update(reference, x0, qddots[0], wrench), rtol=1e-9, atol=1e-9
    )

    def raw(x, qdd, _wrench):
        update_tool_kinematics(m, d, x[:6], x[6:])
        inverse_dynamics(m, d, qdd, True)

    paths = {
        "kernel": lambda x, qdd, w: _update(compiled, x, qdd, w),
        "drake": lambda x, qdd, w: _update(reference, x, qdd, w),
        "kernel_calls_only": raw,
    }
    for run in paths.values():  # warm-up (and the kernel's cache load)
        _time_path(run, states[:50], qddots[:50], wrench)
    samples = {name: {"wall_us": [], "cpu_us": []} for name in paths}
    for _ in range(reps):
        for name, run in paths.items():
            wall, cpu = _time_path(run, states, qddots, wrench)
            samples[name]["wall_us"].append(wall)
            samples[name]["cpu_us"].append(cpu)
    result = {"updates_per_rep": updates, "reps": reps, "paths": {}}
    for name, s in samples.items():
        ratios = [a / b for a, b in zip(s["wall_us"], samples["drake"]["wall_us"])]
        result["paths"][name] = {
            "wall_us": stats(s["wall_us"]),
            "cpu_us": stats(s["cpu_us"]),
            "ratio_to_drake": stats(ratios),
        }
        note(
            f"  kernel bench {name:18s} {statistics.median(s['wall_us']):7.2f} us/update (cpu "
            f"{statistics.median(s['cpu_us']):.2f}), / drake {statistics.median(ratios):.3f}",
            quiet,
        )
    return result


_COMPILE_PROBE = """
import time
t0 = time.perf_counter()
from drake_hfp.control.model import ControllerModel
t1 = time.perf_counter()
model = ControllerModel()
t2 = time.perf_counter()
model.set_state(__import__("numpy").full(12, 0.1))
model.torque(__import__("numpy").zeros(6)); model.mass_matrix(); model.gravity_forces(); model.bias_term()
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def bench_compile(quiet: bool) -> dict:
    """First run (empty numba cache: compiles) and second run (the cache it wrote), each a fresh process."""
    runs = []
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("first", "second"):
            start, cpu = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
            out = subprocess.run(
                [sys.executable, "-c", _COMPILE_PROBE],
                capture_output=True,
                text=True,
                env=env,
                check=True,
                cwd=pathlib.Path(__file__).resolve().parent.parent,
            ).stdout.split()
            total = time.perf_counter() - start
            usage = resource.getrusage(resource.RUSAGE_CHILDREN)
            process_cpu = usage.ru_utime + usage.ru_stime - cpu.ru_utime - cpu.ru_stime
            imports, build, first_calls = (float(x) for x in out)
            runs.append(
                {
                    "run": label,
                    "process_s": total,
                    "process_cpu_s": process_cpu,
                    "import_s": imports,
                    "construct_s": build,
                    "first_calls_s": first_calls,
                }
            )
            note(
                f"  kernel {label} run (fresh process): construction + first calls {build + first_calls:.2f} s "
                f"(whole process {total:.2f} s wall, {process_cpu:.2f} s CPU)",
                quiet,
            )
    return {"runs": runs}


def bench_kernel(quick: bool, quiet: bool) -> dict:
    """The per-update comparison, then the compile times."""
    load_before = load_average()
    result = {"update": bench_update(500 if quick else 2000, 1 if quick else 7, quiet), "compile": bench_compile(quiet)}
    result["load_before"], result["load_after"] = load_before, load_average()
    return result
