"""A run's log: the loggers' samples as arrays (:data:`LOG_KEYS`), and log.npz (:func:`save_log`).

:func:`make_log` reads every logger of a built diagram after a run and adds
what the loggers do not hold (the tool's pose and rates by FK, the forces in
T, the push along the controlled axis, the surface normal at the contact);
:func:`stored_log` and :func:`save_log` write it as log.npz, float32 unless
:data:`LOG_STORED_DTYPES` says otherwise.
"""

import concurrent.futures
import contextlib
import pathlib
import time

import numpy as np

from drake_hfp.control.config import TASK_HYBRID
from drake_hfp.control.hybrid_config import is_hybrid_config
from drake_hfp.control.tool_options import force_axis_of
from drake_hfp.math.oat import oat_rates_from_omega_along, oat_track
from drake_hfp.run.log_file import write_npz
from drake_hfp.scenario.schema import Scenario
from drake_hfp.station import Station

__all__ = ["LOG_KEYS", "LOG_STORED_DTYPES", "make_log", "stored_log", "save_log", "saving_log"]

LOG_KEYS = {
    "t": "(N,) float64 sample times, s (every control period)",
    "q": "(N, 6) float32 joint angles, rad",
    "v": "(N, 6) float32 joint rates, rad/s",
    "tau": "(N, 6) float32 commanded joint torques (held, clipped), N m",
    "torque_clipped": "(N,) bool: True where the controller clipped a torque",
    "p_TC": "(N, 3) float32 tool_tip position in the task frame, m",
    "R_TC": "(N, 3, 3) float32 tool_tip orientation in the task frame",
    "y": "(N, 6) float32 tool pose (x, y, z, O, A, T) in T, m and rad (OAT on the branch nearest y_des)",
    "y_des": "(N, 6) float32 desired tool pose in T",
    "ydot": "(N, 6) float32 tool rates (v, O', A', T') in T",
    "ydot_des": "(N, 6) float32 desired tool rates",
    "f_C": "(N, 3) float32 measured force of the environment on the tool, in the tool frame C, N (pressing: f_z < 0)",
    "tau_C": "(N, 3) float32 measured moment about C, in C, N m",
    "f_T": "(N, 3) float32 the measured force expressed in the task frame, N",
    "wrench_S": "(N, 6) float32 raw sensor output (f, tau) at S in S",
    "f_des": "(N,) float32 desired push of the tool along tool z (or the push direction), N, >= 0",
    "push": "(N,) float32 measured push along the controlled axis (-f_C,z for tool-frame control), N",
    "push_true": "(N,) float32 ground-truth push along the controlled axis (from the plant's contact results), N",
    "mode": "(N,) int8 controller mode: 0 free, 1 contact, 2 contact lost (0 for non-hybrid controllers)",
    "contact_force_T": "(N, 3) float32 ground truth: total contact force on the ball from the plant, in T, N",
    "contact_point_T": "(N, 3) float32 ground truth: force-weighted contact centroid, in T, m (NaN without contact)",
    "in_contact": "(N,) bool ground truth: the ball touches a surface",
    "surface_normal_T": "(N, 3) float32 analytic outward surface normal at the contact point, in T "
    "(NaN without contact)",
    "tool_z_T": "(N, 3) float32 tool z axis (approach vector a) in T",
    "force_axis_T": "(N, 3) float32 the tool's force-controlled axis d in T (= tool_z_T unless force_axis is set)",
    "f_des_T": "(N, 3) float32 desired push of the tool on the environment in T: f_des along the controlled axis "
    "(the push direction or force_axis_T), N (NaN for controllers without force control)",
}

#: How log.npz stores the keys that are not float32 (see LOG_KEYS). float32 keeps 7 significant
#: digits (0.06 µm at 1 m, 0.2 µrad at π, 1 µN at 10 N), below what a figure shows; metrics.json
#: is computed from the full-precision signals before they are stored. Sample times stay exact.
LOG_STORED_DTYPES = {"t": np.float64, "torque_clipped": np.bool_, "mode": np.int8, "in_contact": np.bool_}


def _logged(built: Station, context, name: str) -> tuple[np.ndarray, np.ndarray]:
    log = built.loggers[name].FindLog(context)
    return log.sample_times(), log.data().T


def _task_pose_and_rates(built: Station, state, y_des):
    """FK of every sample: p_TC, R_TC, y (OAT nearest y_des), ydot = (v, Φ⁻¹ω).


    The plant gives each sample's pose and spatial velocity of the tool tip in
    T; the OAT angles (each on the branch nearest the previous sample's, the
    first nearest y_des) and their rates are computed for all samples at once
    (:func:`drake_hfp.math.oat.oat_track`); NaN at the OAT singularity.
    """
    plant, robot = built.plant, built.robot
    ctx = plant.CreateDefaultContext()
    n = len(state)
    poses = np.empty((n, 12))  # X_TC as GetAsMatrix34, row-major
    twists = np.empty((n, 6))  # V_TC_T as [ω; v]
    for k in range(n):
        plant.SetPositionsAndVelocities(ctx, robot.instance, state[k])
        poses[k] = plant.CalcRelativeTransform(ctx, robot.task, robot.tool_tip).GetAsMatrix34().ravel()
        twists[k] = robot.tool_tip.CalcSpatialVelocity(ctx, robot.task, robot.task).get_coeffs()
    X = poses.reshape(n, 3, 4)
    p, R = X[:, :, 3].copy(), X[:, :, :3].copy()
    oat = oat_track(R, y_des[0, 3:]) if n else np.empty((0, 3))
    y = np.concatenate([p, oat], axis=1)
    ydot = np.concatenate([twists[:, 3:], oat_rates_from_omega_along(oat, twists[:, :3])], axis=1)
    return p, R, y, ydot


def true_surface_normals(surfaces, contact_points_T: np.ndarray, centres_T: np.ndarray, radius: float) -> np.ndarray:
    """The true outward normal (N, 3) in T at each contact point, from the surface nearest it.

    A surface's geometry gives its normal at the contact point, or, where it
    has ``ball_normal`` (a crease, :class:`~drake_hfp.surfaces.queries.CreaseGeometry`),
    the normal under the ball of ``radius`` at its centre (the offset
    surface's; docs/surfaces.md, "Creases and edges").
    """
    answers = [s.geometry.signed_distance_and_normal(contact_points_T) for s in surfaces]  # one query per surface
    best = np.argmin(np.abs([d for d, _ in answers]), axis=0)
    normals = [
        n if getattr(s.geometry, "ball_normal", None) is None else s.geometry.ball_normal(centres_T, radius)
        for s, (_, n) in zip(surfaces, answers, strict=True)
    ]
    return np.array(normals)[best, np.arange(len(contact_points_T))]


def make_log(built: Station, scenario: Scenario, context) -> dict:
    """All logged signals as arrays, keys as in :data:`LOG_KEYS`; ``context``: the run's root context."""
    # an interrupted run can stop between two loggers' publishes: keep the samples all loggers have
    n = min(built.loggers[name].FindLog(context).num_samples() for name in built.loggers)
    t, state = (a[:n] for a in _logged(built, context, "state"))

    def get(name):
        _, data = _logged(built, context, name)
        return data[:n]

    joints = built.robot.num_joints
    q, v = state[:, :joints], state[:, joints:]
    y_des, ydot_des = get("y_des"), get("ydot_des")
    p, R, y, ydot = _task_pose_and_rates(built, state, y_des)
    wrench_C = get("wrench_C")
    f_C = wrench_C[:, :3]
    f_T = np.einsum("nij,nj->ni", R, f_C)
    contact = get("contact")
    R_TW = built.X_WT.rotation().inverse().matrix()
    p_WT = built.X_WT.translation()
    contact_force_T = contact[:, :3] @ R_TW.T
    contact_point_T = (contact[:, 3:6] - p_WT) @ R_TW.T
    in_contact = contact[:, 6] > 0.5
    located = in_contact & np.all(np.isfinite(contact_point_T), axis=1)  # touching with zero force has no centroid
    mode = get("mode")[:, 0] if "mode" in built.loggers else np.zeros(n)
    d_C = force_axis_of(scenario.controller)  # the tool's force axis in C (tool z unless force_axis is set)
    force_axis_T = R @ d_C
    if scenario.controller.KIND == TASK_HYBRID:  # push along a fixed task direction
        axis_T = np.broadcast_to(np.asarray(scenario.controller.push_direction, dtype=float), (n, 3))
        push = -np.einsum("ni,ni->n", axis_T, f_T)
    else:  # along the tool's force axis d
        axis_T = force_axis_T
        push = -f_C @ d_C
    push_true = -np.einsum("ni,ni->n", axis_T, contact_force_T)
    f_des = get("f_des")[:, 0]
    f_des_T = f_des[:, None] * axis_T if is_hybrid_config(scenario.controller) else np.full((n, 3), np.nan)
    normal = np.full((n, 3), np.nan)
    if built.surfaces:
        pts = contact_point_T[located]
        if len(pts):
            normal[located] = true_surface_normals(built.surfaces, pts, p[located], scenario.ball.radius)
    return {
        "t": t,
        "q": q,
        "v": v,
        "tau": get("tau"),
        "torque_clipped": get("clipped")[:, 0],
        "p_TC": p,
        "R_TC": R,
        "y": y,
        "y_des": y_des,
        "ydot": ydot,
        "ydot_des": ydot_des,
        "f_C": f_C,
        "tau_C": wrench_C[:, 3:],
        "f_T": f_T,
        "wrench_S": get("wrench_S"),
        "f_des": f_des,
        "push": push,
        "push_true": push_true,
        "mode": mode,
        "contact_force_T": contact_force_T,
        "contact_point_T": contact_point_T,
        "in_contact": in_contact,
        "surface_normal_T": normal,
        "tool_z_T": R[:, :, 2],
        "force_axis_T": force_axis_T,
        "f_des_T": f_des_T,
    }


def stored_log(log: dict) -> dict:
    """Copies of the arrays as log.npz stores them: float32, unless :data:`LOG_STORED_DTYPES` names another type."""
    return {key: np.array(value, dtype=LOG_STORED_DTYPES.get(key, np.float32), order="C") for key, value in log.items()}


def save_log(path: pathlib.Path, log: dict) -> None:
    """Writes ``log.npz``: the arrays of :func:`stored_log` as LZMA ``.npz`` members (:mod:`drake_hfp.run.log_file`).


    ``np.load`` reads it as any ``.npz``; the same log gives the same bytes.
    """
    write_npz(path, stored_log(log))


@contextlib.contextmanager
def saving_log(path: pathlib.Path, log: dict, timing: dict | None = None):
    """Runs :func:`save_log` in a thread while the block runs (LZMA works without the GIL); waits for it.


    ``timing``: if given, gets ``log_write_s``, the thread's own wall time.
    """
    arrays = stored_log(log)  # copies: the block may go on using the log

    def write():
        start = time.perf_counter()
        write_npz(path, arrays)
        if timing is not None:
            timing["log_write_s"] = time.perf_counter() - start

    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as writer:
        saved = writer.submit(write)
        yield
        saved.result()
