#!/usr/bin/env python3
"""What a large user mesh costs a run: the same press-and-slide on a coarse and on a ≈100k-triangle mesh.

The surface is an egg-crate heightfield slab (waves 3 mm high, 10 cm
wavelength along x and y, 30 × 30 cm) written as binary STL twice: with a
coarse top grid (1 cm) and with a fine one (≈ 1.35 mm, ≈ 100k triangles), and
loaded as ``!UserMesh``. The run: approach, press 10 N, slide 25 cm across
the bumps, hold (8 s simulated, the tool-space hybrid), through
``drake_hfp.run.simulate.simulate`` with the default outputs (figures and the
Meshcat recording included). The two meshes alternate, ``--reps`` times each,
all in this one process; the ratio is the median of the per-repetition
fine/coarse ratios of the whole-run wall time.

Where the time goes, per run (functions timed in place, nothing else
changed):

* ``build``: ``build_diagram`` — reading and checking the STL (ours), the OBJ
  text handed to Drake (ours) and Drake's own load and hydroelastic BVH build
  (the rest);
* ``simulate``: the simulation (Drake's contact queries and SAP solve, the
  controllers, loggers);
* ``log + metrics``: ``make_log`` and ``compute_metrics``, where the metrics
  geometry answers the closest-point queries (its structures' build timed
  apart);
* ``outputs``: the rest (writing log.npz, the figures, meshcat.html).

Then the per-point cost of the mesh queries on the fine mesh, for the run's
logged contact points and ball centres.

    python benchmarks/mesh_cost.py            # 3 repetitions (≈ 10 min on a quiet 2-core machine)
    python benchmarks/mesh_cost.py --reps 1   # one of each

Writes ``benchmarks/results/mesh_cost.json`` and ``mesh_cost.md`` (``--out``).
"""

import argparse
import contextlib
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

BENCH_DIR = pathlib.Path(__file__).resolve().parent
DEFAULT_OUT = BENCH_DIR / "results"
TARGET_RATIO = 1.10  # issue: a 100k-triangle mesh adds <= 10 % to a run's wall time

SIZE = 0.3  # m, the slab's extent along x and y
AMPLITUDE, WAVELENGTH, THICKNESS = 0.003, 0.1, 0.05  # m
FACETS = {"coarse": 0.01, "fine": SIZE / 223}  # m; fine: 2·223² + 6·2·223 ≈ 102k triangles

SCENARIO = """\
description: "mesh cost benchmark: press 10 N and slide across an egg-crate heightfield (user mesh)"
duration: 8.0
task_frame: {{offset: [0.1, 0.1, -0.2], yaw: 2.1363}}
start: {{pose: [0.4, 0.5, 0.2, -1.6, 0.1, -0.1]}}
surfaces:
  - !UserMesh {{file: {file}, pose: [0.5, 0.4, 0.18, 0.0, 0.0, 0.0]}}
controller: !ToolHybridConfig {{}}
trajectory:
  - !Hold {{duration: 0.5}}
  - !Line {{target: [0.4, 0.5, 0.16, -1.6, 0.1, -0.1], duration: 2.0}}
  - !Hold {{duration: 1.0}}
  - !Line {{target: [0.6, 0.35, 0.16, -1.6, 0.1, -0.1], duration: 4.0}}
  - !Hold {{duration: 0.5}}
force: !Constant {{value_N: 10.0}}
sensor: {{gravity_compensation: true}}
outputs: {{progress: false}}
"""


def write_meshes(folder: pathlib.Path) -> dict:
    """The two STL files of the same egg-crate slab (a HeightField's mesh); {name: (path, triangles)}."""
    import trimesh

    from drake_hfp.surfaces.descriptions import HeightField
    from drake_hfp.surfaces.meshes import heightfield_slab_mesh
    from drake_hfp.surfaces.reliefs import Waves

    out = {}
    for name, facet in FACETS.items():
        surface = HeightField(
            relief=Waves(amplitude=AMPLITUDE, wavelength=WAVELENGTH, wavelength_y=WAVELENGTH),
            x_range=[-SIZE / 2, SIZE / 2],
            y_range=[-SIZE / 2, SIZE / 2],
            thickness=THICKNESS,
            facet=facet,
        )
        mesh = heightfield_slab_mesh(surface)
        path = folder / f"waves_{name}.stl"
        path.write_bytes(trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(file_type="stl"))
        out[name] = (path, mesh.num_triangles)
    return out


class Timers:
    """Wall time accumulated in named functions while a run is inside :meth:`wrapping`."""

    def __init__(self):
        self.totals = {}  # name -> s; also "name in outer" for a call made inside another timed call
        self._stack = []

    def wrap(self, owner, attribute: str, name: str):
        original = getattr(owner, attribute)

        def timed(*args, **kwargs):
            start = time.perf_counter()
            self._stack.append(name)
            try:
                return original(*args, **kwargs)
            finally:
                self._stack.pop()
                elapsed = time.perf_counter() - start
                self.totals[name] = self.totals.get(name, 0.0) + elapsed
                for outer in self._stack:
                    key = f"{name} in {outer}"
                    self.totals[key] = self.totals.get(key, 0.0) + elapsed

        setattr(owner, attribute, timed)
        return original

    @contextlib.contextmanager
    def wrapping(self):
        import drake_hfp.analysis.metrics
        import drake_hfp.run.outputs
        import drake_hfp.run.simulate
        import drake_hfp.surfaces.kinds
        import drake_hfp.surfaces.proximity

        targets = [
            (drake_hfp.run.simulate, "build_diagram", "build"),
            (drake_hfp.run.simulate, "run_simulation", "simulate"),
            (drake_hfp.run.outputs, "make_log", "log"),
            (drake_hfp.analysis.metrics, "compute_metrics", "metrics"),
            (drake_hfp.surfaces.kinds, "load_user_mesh", "read and check the mesh (ours)"),
            (drake_hfp.surfaces.kinds, "in_memory_mesh", "OBJ text for Drake (ours)"),
            (drake_hfp.surfaces.proximity.MeshDistance, "__init__", "query structures (ours)"),
        ]
        originals = [(owner, attribute, self.wrap(owner, attribute, name)) for owner, attribute, name in targets]
        try:
            yield self
        finally:
            for owner, attribute, original in originals:
                setattr(owner, attribute, original)


def one_run(scenario_path: pathlib.Path, out: pathlib.Path) -> dict:
    from drake_hfp.run.simulate import simulate
    from drake_hfp.scenario.loading import load_scenario

    timers = Timers()
    scenario = load_scenario(scenario_path)
    start = time.perf_counter()
    with timers.wrapping():
        result = simulate(scenario, out, overwrite=True, quiet=True)
    total = time.perf_counter() - start
    t = timers.totals
    ours_in_build = sum(
        t.get(f"{name} in build", 0.0)
        for name in ("read and check the mesh (ours)", "OBJ text for Drake (ours)", "query structures (ours)")
    )
    return {
        "total_s": total,
        "build_s": t["build"],
        "simulate_s": t["simulate"],
        "log_metrics_s": t["log"] + t["metrics"],
        "query_structures_s": t.get("query structures (ours)", 0.0),
        "read_check_s": t.get("read and check the mesh (ours)", 0.0),
        "obj_text_s": t.get("OBJ text for Drake (ours)", 0.0),
        "drake_build_s": t["build"] - ours_in_build,
        "outputs_s": total - t["build"] - t["simulate"] - t["log"] - t["metrics"],
        "status": result.status,
        "force_error_rms_N": result.metrics.get("force_error_rms_N"),
        "misalignment_rms_deg": result.metrics.get("misalignment_rms_deg"),
        "contact_losses": result.metrics.get("contact_losses"),
        "load": [round(x, 2) for x in os.getloadavg()],
    }


def query_cost(stl: pathlib.Path, run_dir: pathlib.Path, reps: int = 3) -> dict:
    """µs per point of the fine mesh's metrics queries on the run's contact points and ball centres."""
    from drake_hfp.surfaces.descriptions import UserMesh
    from drake_hfp.surfaces.kinds import make_surface_geometry

    log = np.load(run_dir / "log.npz")
    pose = [0.5, 0.4, 0.18, 0.0, 0.0, 0.0]
    geometry = make_surface_geometry(UserMesh(file=str(stl), pose=pose))
    start = time.perf_counter()
    geometry.signed_distance(np.zeros(3))  # builds the structures
    build = time.perf_counter() - start
    contact = log["contact_point_T"][np.all(np.isfinite(log["contact_point_T"]), axis=1)]
    centres = log["p_TC"][log["in_contact"]]
    out = {"query_structures_s": build}
    for name, points in (("contact_points", contact), ("ball_centres", centres)):
        times = []
        for _ in range(reps):
            start = time.perf_counter()
            geometry.signed_distance_and_normal(points)
            times.append(time.perf_counter() - start)
        out[name] = {"points": int(len(points)), "us_per_point": 1e6 * statistics.median(times) / max(len(points), 1)}
    return out


def drake_contact_cost(scenario_path: pathlib.Path, run_dir: pathlib.Path, samples: int = 40) -> dict:
    """Drake's own hydroelastic query at logged contact configurations: µs per query and contact polygons.

    ``QueryObject.ComputeContactSurfacesWithFallback`` (what the plant asks
    SceneGraph for each step; polygon representation) at ``samples`` logged
    joint configurations in contact, each set into the plant's context.
    """
    from pydrake.geometry import HydroelasticContactRepresentation

    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    log = np.load(run_dir / "log.npz")
    rows = np.flatnonzero(log["in_contact"])
    rows = rows[np.linspace(0, len(rows) - 1, samples).astype(int)]
    built = build_diagram(load_scenario(scenario_path))
    context = built.diagram.CreateDefaultContext()
    plant_context = built.plant.GetMyMutableContextFromRoot(context)
    port = built.plant.get_geometry_query_input_port()
    times, faces = [], []
    for row in rows:
        built.plant.SetPositions(plant_context, built.robot.instance, log["q"][row])
        query = port.Eval(plant_context)
        start = time.perf_counter()
        surfaces, _ = query.ComputeContactSurfacesWithFallback(HydroelasticContactRepresentation.kPolygon)
        times.append(time.perf_counter() - start)
        faces.append(sum(s.num_faces() for s in surfaces))
    return {"us_per_query": 1e6 * statistics.median(times), "contact_polygons": statistics.median(faces)}


def cold_import_s(module: str) -> float:
    """Seconds to import a module in a fresh interpreter (this one has it imported already)."""
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    return float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout)


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def report(results: dict) -> str:
    rows = [
        "| mesh | triangles | total (s) | build (s) | simulate (s) | log + metrics (s) | outputs (s) | "
        "force err RMS (N) | misalign. RMS (°) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name in FACETS:
        runs = results["runs"][name]
        rows.append(
            f"| {name} | {results['triangles'][name]} | {_median(runs, 'total_s'):.1f} | "
            f"{_median(runs, 'build_s'):.2f} | {_median(runs, 'simulate_s'):.1f} | "
            f"{_median(runs, 'log_metrics_s'):.2f} | {_median(runs, 'outputs_s'):.2f} | "
            f"{_median(runs, 'force_error_rms_N'):.3f} | {_median(runs, 'misalignment_rms_deg'):.2f} |"
        )
    s = results["summary"]
    fine = results["runs"]["fine"]
    q = results["query_cost"]
    dc = results["drake_contact"]
    lines = [
        f"Whole-run wall time, fine / coarse: **{s['ratio_total']:.3f}** (median of {len(fine)} per-repetition "
        f"ratios; target ≤ {TARGET_RATIO}: {'met' if s['ratio_total'] <= TARGET_RATIO else 'not met'}).",
        "",
        *rows,
        "",
        "Extra wall time of the fine mesh (medians of the per-repetition differences):",
        "",
        f"* ours (metrics queries, their structures, reading/checking the STL, OBJ text for Drake): "
        f"{s['extra_ours_s']:+.2f} s = {100 * s['extra_ours_fraction']:+.1f} % of the coarse run",
        f"* Drake's load and hydroelastic BVH build (build_diagram minus ours): {s['extra_drake_build_s']:+.2f} s",
        f"* the simulation (Drake's contact with more triangles in the patch): {s['extra_simulate_s']:+.2f} s; "
        f"Drake's hydroelastic query alone (ComputeContactSurfacesWithFallback at logged contact poses) "
        f"{dc['coarse']['us_per_query']:.0f} µs → {dc['fine']['us_per_query']:.0f} µs per step, contact polygons "
        f"{dc['coarse']['contact_polygons']:.0f} → {dc['fine']['contact_polygons']:.0f} (each one a SAP contact "
        f"constraint)",
        f"* outputs (log, figures, Meshcat recording with the mesh): {s['extra_outputs_s']:+.2f} s",
        "",
        f"Fine mesh, in each run: reading and checking the STL {_median(fine, 'read_check_s'):.2f} s, OBJ text "
        f"{_median(fine, 'obj_text_s'):.2f} s, query structures {_median(fine, 'query_structures_s'):.2f} s, "
        f"log + metrics {_median(fine, 'log_metrics_s'):.2f} s.",
        "",
        f"Metrics queries on the fine mesh: {q['contact_points']['us_per_point']:.1f} µs per contact point "
        f"({q['contact_points']['points']} points), {q['ball_centres']['us_per_point']:.1f} µs per ball centre "
        f"(1 cm off the surface; {q['ball_centres']['points']} points); structures built in "
        f"{q['query_structures_s']:.2f} s.",
        "",
        f"Once per process, not in the runs above: importing trimesh (the STL reader) took "
        f"{results['trimesh_import_s']:.2f} s, and one 0.2 s warm-up run loaded the rest.",
        "",
        f"Machine: {results['machine']['processor'] or results['machine']['platform']}, "
        f"{results['machine']['cpus']} CPUs; load averages before/after: {results['load_before']} / "
        f"{results['load_after']}.",
    ]
    return "\n".join(lines) + "\n"


def summarise(results: dict) -> dict:
    coarse, fine = results["runs"]["coarse"], results["runs"]["fine"]
    diff = lambda key: statistics.median(f[key] - c[key] for c, f in zip(coarse, fine))  # noqa: E731
    ours = lambda r: r["total_s"] - r["drake_build_s"] - r["simulate_s"] - r["outputs_s"]  # noqa: E731
    extra_ours = statistics.median(ours(f) - ours(c) for c, f in zip(coarse, fine))
    return {
        "ratio_total": statistics.median(f["total_s"] / c["total_s"] for c, f in zip(coarse, fine)),
        "extra_ours_s": extra_ours,
        "extra_ours_fraction": extra_ours / _median(coarse, "total_s"),
        "extra_drake_build_s": diff("drake_build_s"),
        "extra_simulate_s": diff("simulate_s"),
        "extra_outputs_s": diff("outputs_s"),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--reps", type=int, default=3, help="runs of each mesh (default 3)")
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT, help="results folder")
    args = parser.parse_args(argv)
    results = {
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
        },
        "load_before": [round(x, 2) for x in os.getloadavg()],
        "runs": {name: [] for name in FACETS},
    }
    with tempfile.TemporaryDirectory(prefix="mesh_cost-") as tmp:
        folder = pathlib.Path(tmp)
        meshes = write_meshes(folder)
        results["triangles"] = {name: n for name, (_, n) in meshes.items()}
        scenarios = {}
        for name, (path, _) in meshes.items():
            scenarios[name] = folder / f"{name}.yaml"
            scenarios[name].write_text(SCENARIO.format(file=path.name))
        results["trimesh_import_s"] = cold_import_s("trimesh")  # once per process: timed apart
        warm_up = folder / "warm_up.yaml"  # imports and first-use costs of the process, not measured
        warm_up.write_text(SCENARIO.format(file=meshes["coarse"][0].name).replace("duration: 8.0", "duration: 0.2"))
        one_run(warm_up, folder / "run_warm_up")
        for rep in range(args.reps):
            for name in FACETS if rep % 2 == 0 else reversed(list(FACETS)):
                run = one_run(scenarios[name], folder / f"run_{name}")
                results["runs"][name].append(run)
                print(
                    f"rep {rep + 1} {name}: total {run['total_s']:.1f} s (build {run['build_s']:.2f}, "
                    f"simulate {run['simulate_s']:.1f}, log+metrics {run['log_metrics_s']:.2f}, outputs "
                    f"{run['outputs_s']:.2f}) {run['status']}",
                    file=sys.stderr,
                    flush=True,
                )
        results["query_cost"] = query_cost(meshes["fine"][0], folder / "run_fine")
        results["drake_contact"] = {
            name: drake_contact_cost(scenarios[name], folder / f"run_{name}") for name in FACETS
        }
    results["load_after"] = [round(x, 2) for x in os.getloadavg()]
    results["summary"] = summarise(results)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "mesh_cost.json").write_text(json.dumps(results, indent=2) + "\n")
    text = report(results)
    (args.out / "mesh_cost.md").write_text("# Mesh cost\n\n" + text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
