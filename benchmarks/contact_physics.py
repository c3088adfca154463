#!/usr/bin/env python3
"""The contact physics compared: Drake's discrete contact approximations and SAP's relaxation time, the ball's mesh.

Each variant is a set of scenario overrides; each (scenario, variant) is one whole run
(:func:`drake_hfp.run.simulate.simulate`, no figures, no Meshcat), one at a time, and what it
measures comes from the run's metrics.json:

* ``table_tool_hybrid``: the impact's overshoot over f_des (``impact_overshoot_N``) and the settle
  time of the force (``force_settle_time_s``);
* ``crease_convex`` (a sharp convex 25° crease at 4 cm/s): the largest angle between tool z and the
  true normal (``misalignment_max_deg``) and the largest normal-force error
  (``normal_force_error_max_N``): the force's turn at an edge;
* ``sphere`` (frictionless): the misalignment while pressing (``misalignment_rms_deg``), where a
  faceted ball's contact force leans off the true normal;
* on every run, the lean the sensed moment shows (``moment_lean_*_deg``, :func:`moment_lean_deg`): how far
  the contact force misses the ball's centre, settled in contact;
* the cost: each run's real-time factor over that of the reference variant (the first) of the same
  scenario in the same invocation, from ``wall_time_s``.

The variants (``VARIANTS``) are the plant's SAP as the project ran it (no relaxation time set: Drake's
0.1 s per geometry, 0.2 s for the pair), SAP with a relaxation time per geometry set, and the
Hunt–Crossley approximations ``lagged`` and ``similar`` (which read the ``hunt_crossley_dissipation``
the ball and surfaces already set, d = 1 s/m); the ball-mesh variants (``MESH_VARIANTS``) refine the
ball's tetrahedral mesh on the sphere. Results go to ``--out`` (JSON) and a Markdown table on stdout.
Nothing here asserts a value.

    python -m benchmarks.contact_physics [--only table,crease,sphere,mesh] [--out FILE]
"""

import argparse
import json
import pathlib
import tempfile
import time

import numpy as np

BENCH_DIR = pathlib.Path(__file__).resolve().parent
DEFAULT_OUT = BENCH_DIR / "results" / "contact_physics.json"

#: (name, the plant's discrete approximation, SAP relaxation times (the ball's, every surface's) in s, or None).
VARIANTS = (
    ("sap, τ unset (Drake's 0.1 s each)", "sap", None),
    ("sap, τ = 10 ms each", "sap", (0.01, 0.01)),
    ("sap, τ = 1 ms each", "sap", (0.001, 0.001)),
    ("sap, τ = 1 ms ball, 0 surface", "sap", (0.001, 0.0)),
    ("lagged (Hunt–Crossley d = 1 s/m)", "lagged", None),
    ("similar (Hunt–Crossley d = 1 s/m)", "similar", None),
)

#: The ball's tetrahedral mesh on the frictionless sphere: resolution hints as fractions of its radius.
MESH_VARIANTS = (1.0, 0.5, 0.25)

#: (group, scenario, extra overrides, the metrics read).
CASES = (
    ("table", "table_tool_hybrid", ["duration=6.0"], ("impact_overshoot_N", "force_settle_time_s")),
    ("crease", "crease_convex", [], ("misalignment_max_deg", "normal_force_error_max_N", "misalignment_rms_deg")),
    ("sphere", "sphere", [], ("misalignment_rms_deg", "misalignment_max_deg", "normal_force_error_rms_N")),
)


def variant_overrides(scenario, approximation: str, relaxation_times: tuple[float, float] | None) -> list[str]:
    """The overrides of one variant: the approximation, and τ on the ball and on every surface."""
    overrides = [f"plant.discrete_contact_approximation={approximation}"]
    if relaxation_times is not None:
        ball, surface = relaxation_times
        overrides.append(f"ball.relaxation_time={ball!r}")
        overrides += [f"surfaces[{i}].material.relaxation_time={surface!r}" for i in range(len(scenario.surfaces))]
    return overrides


def one_run(name: str, overrides: list[str], metrics: tuple[str, ...]) -> dict:
    """One whole run of ``name`` with ``overrides``: the metrics read, its status and its real-time factor."""
    from drake_hfp.run.simulate import simulate
    from drake_hfp.scenario.loading import load_scenario

    scenario = load_scenario(name, ["outputs.figures=false", "outputs.progress=false", *overrides])
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        result = simulate(scenario, pathlib.Path(folder) / "run", quiet=True, meshcat=False)
        wall = time.perf_counter() - start
        with np.load(pathlib.Path(folder) / "run" / "log.npz") as log:
            lean = moment_lean_deg(log, result.metrics, scenario)
    m = result.metrics
    return {
        "status": result.status,
        "reason": result.reason,
        "overrides": overrides,
        "real_time_factor": m.get("real_time_factor"),
        "wall_s": wall,
        **{key: m.get(key) for key in metrics},
        "moment_lean_rms_deg": lean[0],
        "moment_lean_max_deg": lean[1],
    }


def moment_lean_deg(log, metrics: dict, scenario) -> tuple[float | None, float | None]:
    """(RMS, max) of the lean the sensed moment about the ball's centre shows, settled in contact, degrees.

    A frictionless contact force on a true sphere passes through its centre C: the moment about C is
    zero. A faceted ball's force does not, and |τ_C| = |p| |f| sin θ with |p| ≈ the radius ρ: the angle
    θ = asin(|τ_C| / (ρ |f|)) by which the force misses the centre, what a normal read from the whole
    wrench would lean by.
    """
    t_switch = metrics.get("t_switch_s")
    if t_switch is None:
        return None, None
    f, tau = np.asarray(log["f_C"], dtype=float), np.asarray(log["tau_C"], dtype=float)
    sel = (log["t"] >= t_switch + scenario.outputs.metrics.settle_time) & log["in_contact"]
    push = np.linalg.norm(f[sel], axis=1)
    ok = push > 1.0  # N: a contact that presses
    ratio = np.linalg.norm(tau[sel][ok], axis=1) / (scenario.ball.radius * push[ok])
    theta = np.degrees(np.arcsin(np.clip(ratio, 0.0, 1.0)))
    if theta.size == 0:
        return None, None
    return float(np.sqrt(np.mean(theta**2))), float(theta.max())


def physics_rows(group: str, name: str, extra: list[str], metrics: tuple[str, ...]) -> list[dict]:
    from drake_hfp.scenario.loading import load_scenario

    scenario = load_scenario(name, extra)
    rows = []
    for label, approximation, tau in VARIANTS:
        row = one_run(name, extra + variant_overrides(scenario, approximation, tau), metrics)
        rows.append({"group": group, "scenario": name, "variant": label, **row})
        print(f"[contact_physics] {name}: {label}: {row['status']}", flush=True)
    return with_cost(rows)


def mesh_rows() -> list[dict]:
    from drake_hfp.scenario.loading import load_scenario

    scenario = load_scenario("sphere")
    metrics = CASES[2][3]
    rows = []
    for fraction in MESH_VARIANTS:
        hint = fraction * scenario.ball.radius
        row = one_run("sphere", [f"ball.resolution_hint={hint!r}"], metrics)
        rows.append({"group": "mesh", "scenario": "sphere", "variant": f"ball hint {fraction:g} r", **row})
        print(f"[contact_physics] sphere: ball hint {fraction:g} r: {row['status']}", flush=True)
    return with_cost(rows)


def with_cost(rows: list[dict]) -> list[dict]:
    """Each row's real-time factor over the first row's (the reference variant, the same scenario)."""
    ref = rows[0]["real_time_factor"]
    for row in rows:
        rtf = row["real_time_factor"]
        row["cost_vs_reference"] = (ref / rtf) if rtf and ref else None
    return rows


def markdown(rows: list[dict]) -> str:
    lines = []
    for group in dict.fromkeys(row["group"] for row in rows):
        part = [row for row in rows if row["group"] == group]
        keys = [
            k for k in part[0] if k not in ("group", "scenario", "variant", "status", "reason", "overrides", "wall_s")
        ]
        lines += [f"\n{part[0]['scenario']}:\n", "| variant | status | " + " | ".join(keys) + " |"]
        lines.append("|---|---|" + "---:|" * len(keys))
        for row in part:
            cells = [f"{row[k]:.3g}" if isinstance(row[k], float) else str(row[k]) for k in keys]
            lines.append(f"| {row['variant']} | {row['status']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--only", default="table,crease,sphere,mesh", help="comma-separated groups")
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    groups = set(args.only.split(","))
    rows = []
    for group, name, extra, metrics in CASES:
        if group in groups:
            rows += physics_rows(group, name, list(extra), metrics)
    if "mesh" in groups:
        rows += mesh_rows()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1))
    print(markdown(rows))


if __name__ == "__main__":
    main()
