"""drake-hfp: hybrid force/position control in the robot tool space, on a PUMA 560 or any arm.

Commands:
  run NAME|FILE.yaml   simulate a scenario and write its run folder
  list                 the named scenarios with one-line descriptions
  new FILE.yaml        a named scenario copied to a file of your own (--from NAME)
  plot DIR             draw the figures of a run folder again from its log
  model-info [NAME]    print the robot's joints, limits, masses and tool frames (--robot FILE.yaml: any arm)
  sweep NAME|FILE.yaml run a sweep or study (many points, one summary table)
  place NAME|FILE.yaml the task-frame placement clear of singularities, most joint-limit margin (--write: into the YAML)
  bench [ARGS]         the performance benchmark (benchmarks/run.py of a source checkout)
"""

import argparse
import logging
import math
import os
import pathlib
import sys

from drake_hfp import __version__
from drake_hfp.common.errors import DrakeHfpError


def _cmd_model_info(args: argparse.Namespace) -> int:
    if args.robot and args.scenario:
        raise DrakeHfpError("model-info: give a scenario or --robot FILE.yaml, not both")
    if args.robot or args.scenario:
        from drake_hfp.common.errors import ScenarioError
        from drake_hfp.common.resources import DIAGRAMS_DIR, find_named_yaml
        from drake_hfp.robots.info import describe_robot_file

        path = (
            pathlib.Path(args.robot)
            if args.robot
            else find_named_yaml(args.scenario, DIAGRAMS_DIR, "scenario", "scenarios", ScenarioError)
        )
        if args.robot and not path.is_file():
            raise ScenarioError(f"--robot: robot file {path} not found")
        print(describe_robot_file(path, scenario=not args.robot))
        return 0
    from drake_hfp.robots.puma560.model import make_robot_plant, model_info

    print(model_info(make_robot_plant()))
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    from drake_hfp.common.resources import DIAGRAMS_DIR

    for path in [*sorted(DIAGRAMS_DIR.glob("*.yaml")), *sorted(DIAGRAMS_DIR.glob("arms/*.yaml"))]:
        name = path.relative_to(DIAGRAMS_DIR).with_suffix("").as_posix()  # arms/NAME: another arm than the PUMA
        print(f"{name:24s} {scenario_description(path)}")
    return 0


def _cmd_new(args: argparse.Namespace) -> int:
    """A named scenario copied to a new file, its relative paths (a user mesh, a model file) made absolute."""
    from drake_hfp.scenario.loading import copy_scenario

    target = copy_scenario(args.template, args.file)
    print(
        f"wrote {target} (a copy of {args.template}); edit it, then: drake-hfp place {target} --write; drake-hfp run {target}"
    )
    return 0


def scenario_description(path: pathlib.Path) -> str:
    """A scenario file's top-level ``description`` ("" without one), read without loading the scenario.

    ``drake-hfp list`` reads only the YAML's node tree (PyYAML's composer: the tags of the controller and
    surfaces stay unresolved), so it imports neither pydrake nor the compiled kernels.
    """
    import yaml

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    root = yaml.compose(path.read_text(encoding="utf-8"), Loader=loader)
    if isinstance(root, yaml.MappingNode):
        for key, value in root.value:
            if key.value == "description" and isinstance(value, yaml.ScalarNode):
                return value.value
    return ""


def _cmd_run(args: argparse.Namespace) -> int:
    import time

    start = time.perf_counter()
    from drake_hfp.run.simulate import simulate
    from drake_hfp.scenario.loading import load_scenario

    imports = time.perf_counter() - start

    overrides = list(args.set or [])
    if args.duration is not None:
        if not (math.isfinite(args.duration) and args.duration > 0):
            raise DrakeHfpError(f"--duration: the simulated time must be a finite number > 0 s; got {args.duration}")
        overrides.append(f"duration={args.duration}")
    clock = time.perf_counter()
    scenario = load_scenario(args.scenario, overrides)
    loaded = time.perf_counter() - clock
    if args.path:
        return _print_path(scenario)
    if not args.quiet:
        _announce_compiling(scenario)
    out = pathlib.Path(args.out) if args.out else pathlib.Path("runs") / default_run_name(args.scenario)
    try:
        result = simulate(
            scenario,
            out,
            overwrite=args.overwrite,
            progress=not args.quiet,
            meshcat=False if args.no_meshcat else None,
            timing={"imports_s": imports, "load_s": loaded},
        )
    except DrakeHfpError as error:  # with --debug the traceback shows where it was raised
        raise DrakeHfpError(f"{scenario.source_path}: {error}") from error
    from drake_hfp.run.outputs import results_block

    print(f"{result.status}: {out}" + (f" ({result.reason})" if result.reason else ""))
    print(results_block(result.metrics))
    return 0 if result.status == "completed" else 3


def default_run_name(scenario: str) -> str:
    """NAME for runs/NAME: the scenario's name; a run folder's scenario.yaml re-runs as <folder>_rerun."""
    path = pathlib.Path(scenario)
    if path.name == "scenario.yaml" and (path.parent / "metrics.json").is_file():
        return f"{path.resolve().parent.name}_rerun"
    return path.stem


def _print_path(scenario) -> int:
    """drake-hfp run --path: the trajectory's segments, their times, lengths and peak speeds; nothing is run."""
    from drake_hfp.planning.run_length import path_table
    from drake_hfp.station import build_diagram

    try:
        built = build_diagram(scenario)
    except DrakeHfpError as error:
        raise DrakeHfpError(f"{scenario.source_path}: {error}") from error
    print(path_table(scenario, built.trajectory))
    return 0


def _announce_compiling(scenario) -> None:
    """One line on stderr when the run will first compile its controller's step (an empty or stale cache)."""
    from drake_hfp.common.compile_cache import compile_notice, run_needs_compiling
    from drake_hfp.kernel.algorithms import update_tool_kinematics
    from drake_hfp.station import CONTROLLERS

    if run_needs_compiling((CONTROLLERS[type(scenario.controller)].STEP, update_tool_kinematics)):
        print(compile_notice(), file=sys.stderr, flush=True)


def _cmd_plot(args: argparse.Namespace) -> int:
    from drake_hfp.analysis.redraw import redraw_run_figures

    for path in redraw_run_figures(pathlib.Path(args.dir), fmt=args.format, dpi=args.dpi, size=args.size):
        print(path)
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from drake_hfp.studies.figures import redraw_figures
    from drake_hfp.studies.loading import load_sweep
    from drake_hfp.studies.sweep import run_sweep

    sweep = load_sweep(args.sweep)
    out = pathlib.Path(args.out) if args.out else pathlib.Path("sweeps") / sweep.name
    if args.figures_only:
        from drake_hfp.common.figure_files import check_format

        try:
            check_format(args.format, args.dpi)
        except ValueError as error:
            raise DrakeHfpError(f"--dpi: {error}") from None
        paths = redraw_figures(sweep, out, fmt=args.format, dpi=args.dpi)
        if not args.quiet:
            print(f"{len(paths)} figures drawn from {out / 'summary.csv'}")
        return 0
    result = run_sweep(
        sweep, out, workers=args.workers, scheduler=args.scheduler, overwrite=args.overwrite, quiet=args.quiet
    )
    if not args.quiet:
        counts = ", ".join(f"{result.count(s)} {s}" for s in ("completed", "aborted", "error") if result.count(s))
        print(f"{len(result.rows)} points ({counts}): {out}")
    return 3 if result.count("error") else 0


def _cmd_place(args: argparse.Namespace) -> int:
    from drake_hfp.planning.place import (
        check_writable,
        format_report,
        no_placement_message,
        plan_placement,
        write_task_frame,
    )
    from drake_hfp.scenario.loading import load_scenario

    for option, value in (("--span", args.span), ("--z-span", args.z_span)):
        if not (math.isfinite(value) and value >= 0):
            raise DrakeHfpError(f"{option}: the half-width searched must be a finite number >= 0 m; got {value}")
    scenario = load_scenario(args.scenario)
    path = scenario.source_path
    if args.write:
        check_writable(scenario)
    try:
        result = plan_placement(scenario, span=args.span, z_span=args.z_span)
    except DrakeHfpError as error:
        raise DrakeHfpError(f"{path}: {error}") from error
    print(format_report(result))
    failed = no_placement_message(result)
    if failed is not None:
        raise DrakeHfpError(f"{path}: task_frame: {'not written: ' if args.write else ''}{failed}")
    if not args.write:
        print(f"(drake-hfp place {args.scenario} --write puts the best placement into {path})")
        return 0
    write_task_frame(path, scenario, result.best, note=f"margin {result.best.margin:.3f} rad")
    print(f"wrote task_frame to {path} (only its offset and yaw changed; comments kept)")
    return 0


def _run_bench(bench_args: list[str]) -> int:
    import importlib.util

    from drake_hfp.common.resources import PACKAGE_DIR

    script = PACKAGE_DIR.parent / "benchmarks" / "run.py"
    if not script.is_file():
        raise DrakeHfpError(
            "the benchmark ships with the source tree (benchmarks/run.py); run it from a clone with an editable install"
        )
    spec = importlib.util.spec_from_file_location("drake_hfp_benchmarks", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main(bench_args)


def _add_subparser(sub, name: str, help: str):
    """A command's parser; it takes --debug too (before or after the command, e.g. ``run NAME --debug``)."""
    command = sub.add_parser(name, help=help)
    # SUPPRESS: without the option here, the global --debug's value stays in the namespace.
    command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=_DEBUG_HELP)
    return command


_DEBUG_HELP = "show the traceback of an error"


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-hfp", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"drake_hfp {__version__}")
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    run = _add_subparser(sub, "run", help="simulate a scenario and write its run folder")
    run.add_argument("scenario", help="a scenario name (drake-hfp list) or a YAML file")
    run.add_argument("--out", help="run folder (default runs/NAME)")
    run.add_argument("--duration", type=float, help="simulated time, s (overrides the scenario's)")
    run.add_argument("--no-meshcat", action="store_true", help="do not record meshcat.html")
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario field, e.g. --set controller.force.kpf=0.2 (repeatable)",
    )
    run.add_argument("--overwrite", action="store_true", help="replace an existing run folder")
    run.add_argument(
        "--quiet",
        action="store_true",
        help="no progress output (the progress line and the compile notice); the warnings and the results "
        "block at the end are printed all the same",
    )
    run.add_argument(
        "--path",
        action="store_true",
        help="print the path's segments (times, lengths, peak speeds) against the duration; run nothing",
    )
    run.set_defaults(func=_cmd_run)
    lst = _add_subparser(sub, "list", help="the named scenarios with one-line descriptions")
    lst.set_defaults(func=_cmd_list)
    new = _add_subparser(sub, "new", help="start a scenario of your own: a named scenario copied to a file")
    new.add_argument("file", help="the new scenario file, e.g. my_scenario.yaml (not overwritten)")
    new.add_argument(
        "--from",
        dest="template",
        default="user_mesh",
        help="the named scenario to copy (drake-hfp list; default user_mesh: your own mesh, a slide)",
    )
    new.set_defaults(func=_cmd_new)
    plot = _add_subparser(sub, "plot", help="draw the figures of a run folder again from its log")
    plot.add_argument("dir", help="a run folder")
    plot.add_argument(
        "--format",
        choices=("png", "svg", "pdf"),
        help="the figures' file format (default: the run's outputs.figure_format, png)",
    )
    plot.add_argument(
        "--dpi",
        type=float,
        help="the PNG figures' resolution (default: the run's outputs.figure_dpi, 100); svg and pdf ignore it (a warning)",
    )
    plot.add_argument(
        "--size",
        metavar="WxH",
        help="every figure's width and height in inches, e.g. 3.5x2.5 for one column, in the paper style "
        "(8 pt text, thin lines, no title; default: the run's outputs.figure_size, else each figure's own)",
    )
    plot.set_defaults(func=_cmd_plot)
    info = _add_subparser(sub, "model-info", help="print the robot's joints, limits, masses and tool frames")
    info.add_argument("scenario", nargs="?", help="a scenario name or YAML file: describe its robot: section's arm")
    info.add_argument(
        "--robot", metavar="FILE.yaml", help="a robot file (a robot: section alone, docs/arms.md): describe that arm"
    )
    info.set_defaults(func=_cmd_model_info)
    sweep = _add_subparser(sub, "sweep", help="run a sweep or study and write its summary table")
    sweep.add_argument("sweep", help="a study name (diagrams/studies/NAME.yaml) or a sweep YAML file")
    sweep.add_argument("--workers", type=int, help="local worker processes (default: the number of cores)")
    sweep.add_argument(
        "--scheduler",
        metavar="ADDRESS|local",
        help="run the points on a Dask cluster (its scheduler address), or 'local' for a Dask "
        "LocalCluster of --workers processes (needs drake_hfp[sweep])",
    )
    sweep.add_argument("--out", help="sweep folder (default sweeps/NAME)")
    sweep.add_argument("--overwrite", action="store_true", help="replace an existing sweep folder")
    sweep.add_argument("--quiet", action="store_true", help="no progress output and no table")
    sweep.add_argument(
        "--figures-only",
        action="store_true",
        help="draw the figures again from the sweep folder's summary.csv (runs nothing)",
    )
    sweep.add_argument(
        "--format",
        choices=("png", "svg", "pdf"),
        default="png",
        help="with --figures-only: the figures' file format (default png)",
    )
    sweep.add_argument("--dpi", type=float, default=110.0, help="with --figures-only: the PNG resolution (default 110)")
    sweep.set_defaults(func=_cmd_sweep)
    place = _add_subparser(
        sub, "place", help="the task-frame placement clear of singularities with the largest joint-limit margin"
    )
    place.add_argument("scenario", help="a scenario name (drake-hfp list) or a YAML file")
    place.add_argument(
        "--write",
        action="store_true",
        help="put the placement into the scenario file's task_frame (the rest of the file is kept)",
    )
    place.add_argument("--span", type=float, default=0.3, help="half-width of the horizontal offsets searched, m")
    place.add_argument("--z-span", type=float, default=0.2, help="half-width of the vertical offsets searched, m")
    place.set_defaults(func=_cmd_place)
    bench = sub.add_parser("bench", help="the performance benchmark (see benchmarks/README.md)", add_help=False)
    bench.set_defaults(func=lambda args: _run_bench([]))
    return parser


class _WarningLines(logging.Handler):
    """The drake_hfp logger's warnings on the current stderr, as ``drake-hfp: warning: ...``."""

    def emit(self, record: logging.LogRecord) -> None:
        print(f"drake-hfp: warning: {record.getMessage()}", file=sys.stderr, flush=True)


def _show_warnings() -> None:
    logger = logging.getLogger("drake_hfp")
    if not any(isinstance(handler, _WarningLines) for handler in logger.handlers):
        logger.addHandler(_WarningLines(logging.WARNING))
        logger.propagate = False


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    _show_warnings()
    if argv[:1] == ["bench"]:  # the benchmark has its own options
        try:
            return _run_bench(argv[1:])
        except DrakeHfpError as error:
            print(f"drake-hfp: error: {error}", file=sys.stderr)
            return 1
    parser = make_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        status = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's last flush
        return status
    except DrakeHfpError as error:
        if args.debug:
            raise
        print(f"drake-hfp: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("drake-hfp: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (drake-hfp list | head): stop quietly, as a Unix tool does
        _silence_stdout()
        return 141


def _silence_stdout() -> None:
    """Points stdout at /dev/null, so the interpreter's final flush of a closed pipe raises nothing."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


if __name__ == "__main__":
    sys.exit(main())
