#!/usr/bin/env python3
"""drake_hfp benchmark: wall time of the controllers against Drake's C++ reference.

The entry point of ``drake-hfp bench``: options, the selection, and the order of
the groups (see benchmarks/README.md). The work lives beside it:

* ``contenders.py`` — free: the §5.2 circle in free motion, 16 s simulated,
  contenders (a)-(e) built from the same pieces, run in turn.
* ``scenarios.py`` — contact (``table_tool_hybrid`` and ``parabola``, full
  length, through ``drake_hfp.run.simulate``, with their C++ floor), output (log
  size, Meshcat recording cost) and sweep (only with ``--sweep``: the ball's
  resolution hint, the surface facet size).
* ``report.py`` — the targets, the tables, the sweep figure, the README section.
* ``measure.py`` — the machine, the load, medians, a controller's cost per update.

Writes ``results.json`` and ``results.md`` into ``--out`` (default
benchmarks/results/) and prints the tables. Run it alone on the machine: it
runs one simulation at a time, and anything else running shows in the numbers
(the load average is recorded with each group).

    python benchmarks/run.py                 # free + contact + output, 3 repetitions
    python benchmarks/run.py --quick         # 2 s smoke version, 1 repetition
    python benchmarks/run.py --only free     # or a,b,c,d,e,table_tool_hybrid,parabola,output,sweep
    python benchmarks/run.py --sweep --contact-reps 1
"""

import argparse
import json
import pathlib
import shutil
import sys
import time

if __package__ in (None, ""):  # run as a script (python benchmarks/run.py, drake-hfp bench)
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))

from benchmarks.contenders import FREE_CONTENDERS, bench_free  # noqa: E402
from benchmarks.kernel_cost import bench_kernel  # noqa: E402
from benchmarks.measure import machine_info, note, source_digest  # noqa: E402
from benchmarks.report import (  # noqa: E402  # noqa: E402
    DEFAULT_OUT,
    README,
    README_END,
    README_START,
    evaluate_targets,
    make_markdown,
    plot_sweep,
    update_readme,
)
from benchmarks.scenarios import (  # noqa: E402
    ACCEPTANCE,
    CONTACT_SCENARIOS,
    SWEEPS,
    bench_contact,
    bench_output,
    bench_sweep,  # noqa: E402
)
from benchmarks.step_cost import bench_steps  # noqa: E402

GROUPS = {
    "free": list(FREE_CONTENDERS),
    "kernel": ["kernel"],
    "contact": list(CONTACT_SCENARIOS),
    "output": ["output"],
    "steps": ["systems", "circle", "parts"],
    "sweep": list(SWEEPS),
}


def _selection(args) -> list[str]:
    if args.only:
        chosen = []
        aliases = {v[0]: k for k, v in FREE_CONTENDERS.items()}
        for item in args.only.replace(" ", "").split(","):
            if not item:
                continue
            item = aliases.get(item, item)
            if item in GROUPS:
                chosen += GROUPS[item]
            elif (
                item in FREE_CONTENDERS
                or item in CONTACT_SCENARIOS
                or item in ("output", "kernel")
                or item in SWEEPS
                or item in GROUPS["steps"]
            ):
                chosen.append(item)
            else:
                raise SystemExit(
                    f"--only: unknown name {item!r}; use groups {', '.join(GROUPS)} or "
                    f"a-e ({', '.join(aliases)}), {', '.join(CONTACT_SCENARIOS)}, output, "
                    "systems, circle, parts, sweep_table, sweep_parabola"
                )
        return list(dict.fromkeys(chosen))
    chosen = GROUPS["free"] + GROUPS["kernel"] + GROUPS["contact"] + GROUPS["output"] + GROUPS["steps"]
    if args.sweep:
        chosen += GROUPS["sweep"]
    return chosen


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-hfp bench", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="smoke version: 2 s simulated everywhere, 1 repetition (well under a minute)",
    )
    parser.add_argument("--out", type=pathlib.Path, default=DEFAULT_OUT, help="results folder (default %(default)s)")
    parser.add_argument(
        "--only",
        metavar="NAMES",
        help="comma-separated groups (free, kernel, contact, output, steps, sweep) or items (a-e or "
        "floor, idc, joint_ct, tool_ct, tool_hybrid; table_tool_hybrid, parabola, sphere; output; "
        "systems, circle, parts; sweep_table, sweep_parabola)",
    )
    parser.add_argument(
        "--reps",
        type=int,
        default=3,
        help="repetitions of each free-motion contender (>= 3 for the report; default %(default)s)",
    )
    parser.add_argument(
        "--contact-reps",
        type=int,
        default=None,
        help="repetitions of each contact scenario (default: --reps; parabola is 72 s simulated)",
    )
    parser.add_argument("--sweep", action="store_true", help="also run the resolution sweeps")
    parser.add_argument(
        "--sweep-reps",
        type=int,
        default=2,
        help="repetitions per sweep point, the order reversed each time (default 2; 1 with --quick)",
    )
    parser.add_argument("--free-duration", type=float, default=16.0, help="simulated time of the free-motion runs")
    parser.add_argument(
        "--no-contact-timing",
        action="store_true",
        help="skip the extra run per contact scenario that times the controller's updates",
    )
    parser.add_argument("--keep-runs", action="store_true", help="keep the run folders (OUT/runs/)")
    parser.add_argument(
        "--update-readme",
        action="store_true",
        help="write the tables into benchmarks/README.md between the results markers",
    )
    parser.add_argument("--fail-on-miss", action="store_true", help="exit status 4 when a target is not met")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    if args.reps < 1 or (args.contact_reps is not None and args.contact_reps < 1) or args.sweep_reps < 1:
        raise SystemExit("repetitions must be >= 1")
    selection = _selection(args)
    reps = 1 if args.quick else args.reps
    contact_reps = 1 if args.quick else (args.contact_reps or args.reps)
    free_duration = 2.0 if args.quick else args.free_duration
    contact_duration = 2.0 if args.quick else None
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    results = {
        "machine": machine_info(),
        "settings": {
            "argv": list(sys.argv[1:] if argv is None else argv),
            "quick": args.quick,
            "selection": selection,
            "reps": reps,
            "contact_reps": contact_reps,
            "sweep_reps": args.sweep_reps,
            "free_duration_s": free_duration,
            "contact_duration_s": contact_duration,
            "acceptance_limits_provisional": {k: {m: list(v) for m, v in d.items()} for k, d in ACCEPTANCE.items()},
        },
    }
    note(f"drake_hfp benchmark -> {out} ({', '.join(selection)})", args.quiet)
    failures = []
    free_keys = [k for k in FREE_CONTENDERS if k in selection]
    if free_keys:
        results["free_motion"] = bench_free(free_keys, free_duration, reps, args.quiet)
        failures += [k for k, c in results["free_motion"]["contenders"].items() if c.get("error")]
    if "kernel" in selection:
        try:
            results["kernel"] = bench_kernel(args.quick, args.quiet)
        except Exception as error:
            failures.append("kernel")
            note(f"  kernel failed: {type(error).__name__}: {error}", args.quiet)
    contact_names = [n for n in CONTACT_SCENARIOS if n in selection]
    if contact_names:
        note("contact scenarios:", args.quiet)
        results["contact"] = bench_contact(
            contact_names, contact_duration, contact_reps, out, not args.no_contact_timing, args.quiet
        )
        failures += [n for n, e in results["contact"].items() if e.get("error")]
    if "output" in selection:
        try:
            results["output"] = bench_output(1.0 if args.quick else 4.0, contact_reps, out, args.quiet)
        except Exception as error:
            failures.append("output")
            note(f"  output failed: {type(error).__name__}: {error}", args.quiet)
    steps_items = [s for s in GROUPS["steps"] if s in selection]
    if steps_items:
        note("steps:", args.quiet)
        results["steps"] = bench_steps(steps_items, args.quick, reps)
        failures += [f"steps {item}" for item in results["steps"]["errors"]]
    sweep_items = [s for s in GROUPS["sweep"] if s in selection]
    if sweep_items:
        note("sweep:", args.quiet)
        results["sweep"] = bench_sweep(sweep_items, args.quick, 1 if args.quick else args.sweep_reps, out, args.quiet)
        plot = plot_sweep(results["sweep"], out / "sweep.png")
        results["sweep_plot"] = str(plot) if plot else None
    if not args.keep_runs:
        shutil.rmtree(out / "runs", ignore_errors=True)
    import drake_hfp

    digest = source_digest(pathlib.Path(drake_hfp.__file__).parent)
    results["machine"]["drake_hfp_source_sha256_at_end"] = digest
    if digest != results["machine"]["drake_hfp_source_sha256"]:
        note("note: the drake_hfp sources changed during the run (modules imported earlier were measured)", args.quiet)
    results["targets"] = evaluate_targets(results)
    results["elapsed_s"] = time.perf_counter() - t_start
    (out / "results.json").write_text(json.dumps(results, indent=2, default=float) + "\n")
    markdown = make_markdown(results)
    (out / "results.md").write_text(markdown)
    print(markdown)
    if args.update_readme and not update_readme(markdown):
        note(f"{README} has no {README_START} ... {README_END} section; not updated", args.quiet)
    note(f"wrote {out / 'results.json'} and {out / 'results.md'}", args.quiet)
    if failures:
        note(f"errors in: {', '.join(failures)}", args.quiet)
        return 1
    if args.fail_on_miss and any(t["met"] is False for t in results["targets"]):
        return 4
    return 0


if __name__ == "__main__":
    sys.exit(main())
