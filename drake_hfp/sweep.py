"""Sweeps and studies: many runs of one scenario, one summary table.

A sweep file is one YAML mapping of the typed fields of :class:`SweepSpec`,
loaded with Drake's ``yaml_load_typed`` after the same strict schema check as a
scenario (an unknown key or a wrong type is one :class:`SweepError` naming the
file and the field)::

    description: "force error vs the ball's stiffness"
    scenario: parabola                 # a scenario name, or a path relative to this file
    overrides: [duration=13.0]         # applied to every point
    seed: 0                            # the sweep seed (each point's seed derives from it)
    grid:                              # the Cartesian product of these lists
      ball.hydroelastic_modulus: [1e5, 1e6, 1e7]
      controller.force.kpf: [0.1, 0.2]
    monte_carlo:                       # and/or random draws
      points: 50
      vary:
        controller_model.tool_mass_scale: {uniform: [0.8, 1.2]}
        controller_model.link_mass_scale: {uniform_each: [0.8, 1.2]}
    metrics: [force_error_rms_N, misalignment_max_deg, window_0.force_error_rms_N]
    figures:
      - {x: ball.hydroelastic_modulus, y: force_error_rms_N, group_by: controller.force.kpf, logx: true}

Points, in order: the grid's Cartesian product with the keys in file order and
the *last* key varying fastest (as :func:`itertools.product`); with Monte Carlo
as well, every grid point is repeated for the ``points`` draws (draw j varies
fastest). Point i is named ``point_{i:04d}``. Grid values are numbers, booleans
or strings; a string is YAML text given verbatim to the override, so a list
value is written as a string: ``sensor.noise_std: ["[0.1, 0.1, 0.2, 0, 0, 0]"]``.
Numbers are written as Python's float() reads them (``1e5``, ``2.5e-3``) for a
float field.
A grid key ``a+b`` links keys: each value is given to both (e.g.
``ball.friction+surfaces[0].material.friction: [0.1, 0.3]``, so that Drake's
combined friction 2 μ₁μ₂ / (μ₁ + μ₂) is the value itself).

Monte Carlo draw j of every key comes from ``numpy.random.default_rng([seed,
j])`` (keys in file order): ``uniform: [lo, hi]``, ``normal: [mean, std]``, and
``uniform_each`` / ``normal_each`` drawing every entry of a list-valued key
independently (the list's length is that of the scenario's value).

Each point's scenario gets ``seed`` and ``sensor.seed`` set to
``SeedSequence([sweep seed, i]).generate_state(1)[0]`` (before the sweep's
overrides, so ``overrides`` or the grid can fix them), ``outputs.progress`` and
``outputs.meshcat`` off and ``outputs.figures`` as ``point_figures``. Every
point's scenario is loaded and checked before anything runs. Results therefore
depend on the spec only, not on the executor or the order points finish in.

The output folder holds ``points/point_XXXX/`` (normal run folders),
``summary.csv`` (one row per point: ``point``, ``seed``, the varied values,
``status``, the chosen metrics, ``reason``; floats written with ``repr``, so
equal runs give byte-identical files), ``timing.csv`` (wall times: machine
dependent, kept out of the summary), ``sweep.json`` (spec, points, versions,
executor) and one PNG per entry of ``figures``. It is written into a temporary
folder beside the target and renamed into place when complete.

A point's status is ``completed``, ``aborted`` (a safety limit stopped it: a
result) or ``error`` (an exception; its message is the row's ``reason`` and
``error.txt`` in its folder has the traceback); no point stops the sweep.

Executors: a local process pool (``spawn``: Drake is not fork-safe, each worker
imports drake_hfp itself), or Dask (``scheduler``: an address given to
``distributed.Client``, or ``"local"`` for a ``LocalCluster``). The point
function :func:`run_point` takes plain data only, so it pickles to Dask
workers; a remote cluster's workers must see ``out_dir`` (shared file system).
"""

import concurrent.futures
import csv
import dataclasses
import io
import itertools
import json
import math
import multiprocessing
import os
import pathlib
import sys
import textwrap
import time
import traceback

import numpy as np
from pydrake.common.yaml import yaml_dump, yaml_load_data, yaml_load_typed

from drake_hfp.exceptions import DrakeHfpError
from drake_hfp.progress import Progress, format_duration, time_left
from drake_hfp.resources import STUDIES_DIR, find_named_yaml
from drake_hfp.scenario import (ScenarioError, _check, _get_field, field_parent, is_number_text, load_scenario,
                                read_yaml_file, takes_float)

__all__ = [
    "SweepError", "Distribution", "MonteCarloConfig", "SweepFigure", "SweepSpec", "SweepPoint", "Sweep",
    "DEFAULT_METRICS", "TIMING_METRICS", "STUDIES_DIR", "load_sweep", "run_sweep", "run_point", "SweepResult",
]

#: The summary's metric columns when a sweep does not choose them (``status`` is always a column).
DEFAULT_METRICS = ("force_error_rms_N", "force_error_max_N", "misalignment_rms_deg", "misalignment_max_deg",
                   "contact_losses", "position_error_rms_m")

#: Machine-dependent metrics: in ``timing.csv``, never in ``summary.csv``.
TIMING_METRICS = ("wall_time_s", "real_time_factor", "timing_s")

_FIXED_COLUMNS = ("status", "reason")


class SweepError(ScenarioError):
    """A sweep file is wrong; the message names the file and the field."""


@dataclasses.dataclass
class Distribution:
    """How a Monte Carlo key is drawn: give exactly one field."""

    # [lo, hi]: uniform on [lo, hi).
    uniform: list[float] | None = None
    # [mean, std]: Gaussian.
    normal: list[float] | None = None
    # [lo, hi] for every entry of a list-valued key, independently.
    uniform_each: list[float] | None = None
    # [mean, std] for every entry of a list-valued key, independently.
    normal_each: list[float] | None = None

    def kind(self) -> tuple[str, list[float]]:
        """(field name, its two numbers); raises ValueError unless exactly one field is given and valid."""
        given = [(f.name, getattr(self, f.name)) for f in dataclasses.fields(self) if getattr(self, f.name) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of {', '.join(f.name for f in dataclasses.fields(self))}")
        name, params = given[0]
        if len(params) != 2 or not all(math.isfinite(p) for p in params):
            raise ValueError(f"{name} needs two finite numbers; got {params}")
        if name.startswith("uniform") and not params[0] <= params[1]:
            raise ValueError(f"{name} needs [lo, hi] with lo <= hi; got {params}")
        if name.startswith("normal") and not params[1] >= 0:
            raise ValueError(f"{name} needs [mean, std] with std >= 0; got {params}")
        return name, params


@dataclasses.dataclass
class MonteCarloConfig:
    """Random points: ``points`` draws of every key in ``vary``."""

    # Number of draws (>= 1).
    points: int = 1
    # Seed of the draws (>= 0); None = the sweep's seed.
    seed: int | None = None
    # Scenario key -> distribution.
    vary: dict[str, Distribution] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class SweepFigure:
    """One summary plot: a metric against a varied value, one line per group."""

    # A varied column (a grid or Monte Carlo key; list entries as key[i]).
    x: str = ""
    # A metric column (one of the sweep's metrics).
    y: str = ""
    # A varied column: one line per value (None: one set of points).
    group_by: str | None = None
    # More varied columns that split the lines too: one line per combination of values.
    group_by_also: list[str] = dataclasses.field(default_factory=list)
    # Only the points whose varied columns have these values, e.g. {"trajectory[3].max_speed": 0.05}.
    where: dict[str, int | float | bool | str] = dataclasses.field(default_factory=dict)
    # File name without .png (None: "<y>_vs_<x>").
    name: str | None = None
    # Logarithmic axes.
    logx: bool = False
    logy: bool = False


@dataclasses.dataclass
class SweepSpec:
    """A sweep file (see the module docstring)."""

    # One line saying what the sweep studies.
    description: str = ""
    # A scenario name (drake-hfp list) or a path relative to the sweep file.
    scenario: str = ""
    # key=value overrides applied to every point (as drake-hfp run --set).
    overrides: list[str] = dataclasses.field(default_factory=list)
    # The sweep seed (>= 0): each point's scenario seed derives from it and the point index.
    seed: int = 0
    # Scenario key -> the values it takes; the Cartesian product (last key fastest).
    grid: dict[str, list[int | float | bool | str]] = dataclasses.field(default_factory=dict)
    # Random draws (combined with the grid: every grid point, every draw).
    monte_carlo: MonteCarloConfig | None = None
    # Metric keys of metrics.json in the summary (dotted for nested ones: window_0.force_error_rms_N).
    metrics: list[str] = dataclasses.field(default_factory=lambda: list(DEFAULT_METRICS))
    # Summary plots, written as PNG.
    figures: list[SweepFigure] = dataclasses.field(default_factory=list)
    # Write each point's run figures too (slower).
    point_figures: bool = False
    # Human labels with units for the figures' axes, groups and selections: column or metric key -> label,
    # e.g. {"trajectory[3].max_speed": "peak slide speed (m/s)"}. A metric without one is named from its key
    # (its unit from the key's suffix); a varied column without one keeps its key.
    labels: dict[str, str] = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class SweepPoint:
    """One run of a sweep: its name, seed, varied values and full override list."""

    index: int
    name: str
    seed: int
    values: dict
    overrides: list[str]


@dataclasses.dataclass
class Sweep:
    """A loaded and checked sweep: the spec, where it came from, and its points."""

    spec: SweepSpec
    path: pathlib.Path
    scenario: str  # a scenario name or an absolute path, as given to load_scenario
    points: list[SweepPoint]
    varied_columns: list[str]

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def metric_columns(self) -> list[str]:
        return [m for m in self.spec.metrics if m not in _FIXED_COLUMNS]

    @property
    def columns(self) -> list[str]:
        """The summary's header."""
        return ["point", "seed", *self.varied_columns, "status", *self.metric_columns, "reason"]


@dataclasses.dataclass
class SweepResult:
    """What a sweep produced: its folder and one summary row (column -> value) per point."""

    out_dir: pathlib.Path
    rows: list[dict]

    def count(self, status: str) -> int:
        return sum(row["status"] == status for row in self.rows)


# ----------------------------------------------------------------------------
# Loading and checking a sweep file.

def _find_sweep_file(name_or_path: str) -> pathlib.Path:
    return find_named_yaml(name_or_path, STUDIES_DIR, "sweep", "studies", SweepError)


def _mapping(value, field: str) -> dict:
    """A mapping field of the raw data ({} when absent); ValueError naming the field otherwise."""
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ValueError(f"{field}: expected a mapping; got {value!r}")
    return value


def _check_schema(data, path: pathlib.Path) -> None:
    """The scenario loader's strict check, plus the entries of the mappings it does not descend into."""
    try:
        _check(data, SweepSpec, "")
        grid = _mapping(data.get("grid"), "grid")
        vary = _mapping(_mapping(data.get("monte_carlo"), "monte_carlo").get("vary"), "monte_carlo.vary")
        for key, values in grid.items():
            if not isinstance(values, list) or not values:
                raise ValueError(f"grid.{key}: expected a non-empty list of values; got {values!r}")
            for i, value in enumerate(values):
                if isinstance(value, (list, dict)) or value is None:
                    raise ValueError(f"grid.{key}[{i}]: expected a number, true/false or a string "
                                     f"(write a list value as a YAML string, e.g. \"[1, 2]\"); got {value!r}")
        for key, value in vary.items():
            _check(value, Distribution, f"monte_carlo.vary.{key}")
    except ValueError as error:
        raise SweepError(f"{path}: {error}") from None


def _read_spec(path: pathlib.Path) -> SweepSpec:
    text, data = read_yaml_file(path, "sweep", SweepError)
    _check_schema(data, path)
    try:
        return yaml_load_typed(schema=SweepSpec, data=text)
    except (ValueError, RuntimeError, TypeError) as error:
        raise SweepError(f"{path}: {error}") from None


def _check_spec(spec: SweepSpec) -> None:
    """Range checks the schema cannot express; raises ValueError('field: problem')."""
    if not spec.scenario:
        raise ValueError("scenario: give a scenario name or a path relative to the sweep file")
    if spec.seed < 0:
        raise ValueError(f"seed: must be >= 0; got {spec.seed}")
    mc = spec.monte_carlo
    if mc is not None:
        if mc.points < 1:
            raise ValueError(f"monte_carlo.points: must be >= 1; got {mc.points}")
        if mc.seed is not None and mc.seed < 0:
            raise ValueError(f"monte_carlo.seed: must be >= 0; got {mc.seed}")
        for key, dist in mc.vary.items():
            try:
                dist.kind()
            except ValueError as error:
                raise ValueError(f"monte_carlo.vary.{key}: {error}") from None
            if key in spec.grid:
                raise ValueError(f"monte_carlo.vary.{key}: also in grid; vary a key in one of them")
    for i, metric in enumerate(spec.metrics):
        if metric in TIMING_METRICS:
            raise ValueError(f"metrics[{i}]: {metric} is timing (machine dependent); it is in timing.csv")
    if len(set(spec.metrics)) != len(spec.metrics):
        raise ValueError(f"metrics: listed twice: {sorted({m for m in spec.metrics if spec.metrics.count(m) > 1})}")


def _scenario_ref(spec: SweepSpec, path: pathlib.Path) -> str:
    """A scenario name, or the scenario file's absolute path (relative paths are from the sweep file)."""
    if pathlib.Path(spec.scenario).suffix in (".yaml", ".yml"):
        return str((path.parent / spec.scenario).resolve())
    return spec.scenario


def _yaml_text(value) -> str:
    """``value`` as one line of YAML that reads back as the same value (Drake's emitter: 1.0e-05, .inf)."""
    if isinstance(value, list):  # item by item: the emitter wraps long lists over lines
        return "[" + ", ".join(_yaml_text(v) for v in value) + "]"
    text = yaml_dump({"v": value}).strip()
    if text.startswith("{") and text.endswith("}"):
        text = text[1:-1]
    return text.removeprefix("v:").strip()


def _current_value(scenario, key: str):
    """The scenario's value at a dotted key with list indices (as ``apply_overrides`` reads it)."""
    target, last = field_parent(scenario, key)
    return target[int(last)] if last.isdigit() else _get_field(target, last, key)


def point_seed(sweep_seed: int, index: int) -> int:
    """The seed of point ``index``: a pure function of the sweep seed and the index."""
    return int(np.random.SeedSequence([sweep_seed, index]).generate_state(1)[0])


def _grid_values(grid: dict, base_scenario) -> list[list[tuple[str, object, str]]]:
    """The grid's points: lists of (key, value, override text), last key fastest.

    A string is YAML text given verbatim to the override; for a float field, a
    string Python's float() reads (``1e5``, which YAML 1.1 leaves a string) is
    the number in the summary too.
    """
    axes = []
    for key, values in grid.items():
        axis = []
        for value in values:
            if isinstance(value, str):  # YAML text, verbatim
                try:
                    parsed = yaml_load_data(f"v: {value}")["v"]
                except Exception as error:  # the parser's message names the column
                    detail = " ".join(str(error).split())
                    raise ValueError(f"grid.{key}: malformed YAML value {value!r}: {detail}") from None
                if is_number_text(parsed) and takes_float(base_scenario, key.split("+")[0].strip()):
                    parsed = float(parsed)
                axis.append((key, parsed, value))
            else:
                axis.append((key, value, _yaml_text(value)))
        axes.append(axis)
    return [list(combo) for combo in itertools.product(*axes)]


def _draw(dist: Distribution, rng: np.random.Generator, length: int | None):
    name, (a, b) = dist.kind()
    size = length if name.endswith("_each") else None
    sample = rng.uniform(a, b, size) if name.startswith("uniform") else rng.normal(a, b, size)
    return [float(v) for v in sample] if size is not None else float(sample)


def monte_carlo_values(mc: MonteCarloConfig, seed: int, base_scenario) -> list[list[tuple[str, object, str]]]:
    """The Monte Carlo draws: for draw j, keys in file order, from ``default_rng([seed, j])``."""
    lengths = {}
    for key, dist in mc.vary.items():
        if dist.kind()[0].endswith("_each"):
            current = _current_value(base_scenario, key)
            if not isinstance(current, list):
                raise ValueError(f"monte_carlo.vary.{key}: {dist.kind()[0]} needs a list-valued key; "
                                 f"its value is {current!r}")
            lengths[key] = len(current)
    draws = []
    for j in range(mc.points):
        rng = np.random.default_rng([seed, j])
        values = {key: _draw(dist, rng, lengths.get(key)) for key, dist in mc.vary.items()}
        draws.append([(key, value, _yaml_text(value)) for key, value in values.items()])
    return draws


def _columns_of(values: dict) -> dict:
    """Varied values as summary columns: a list value becomes key[0], key[1], ..."""
    out = {}
    for key, value in values.items():
        if isinstance(value, list):
            out.update({f"{key}[{i}]": v for i, v in enumerate(value)})
        else:
            out[key] = value
    return out


def _point_overrides(spec: SweepSpec, seed: int, varied: list[tuple[str, object, str]]) -> list[str]:
    """The point's ``--set`` list; a linked key ``a+b`` sets a and b to the same value."""
    return [f"seed={seed}", f"sensor.seed={seed}", *spec.overrides,
            *(f"{k.strip()}={text}" for key, _, text in varied for k in key.split("+")),
            "outputs.progress=false", "outputs.meshcat=false",
            f"outputs.figures={'true' if spec.point_figures else 'false'}"]


def expand_points(spec: SweepSpec, base_scenario) -> list[SweepPoint]:
    """Every point of the sweep, in order (module docstring), with its seed and overrides."""
    grid = _grid_values(spec.grid, base_scenario)
    mc = spec.monte_carlo
    draws = [[]] if mc is None else monte_carlo_values(mc, spec.seed if mc.seed is None else mc.seed,
                                                       base_scenario)
    points = []
    for index, (g, d) in enumerate(itertools.product(grid, draws)):
        varied = [*g, *d]
        seed = point_seed(spec.seed, index)
        points.append(SweepPoint(index=index, name=f"point_{index:04d}", seed=seed,
                                 values={k: v for k, v, _ in varied},
                                 overrides=_point_overrides(spec, seed, varied)))
    return points


def _check_figures(spec: SweepSpec, varied_columns: list[str]) -> None:
    for i, fig in enumerate(spec.figures):
        if fig.x not in varied_columns:
            raise ValueError(f"figures[{i}].x: {fig.x!r} is not a varied column; "
                             f"varied: {', '.join(varied_columns) or 'none'}")
        if fig.y not in spec.metrics:
            raise ValueError(f"figures[{i}].y: {fig.y!r} is not one of the sweep's metrics: {', '.join(spec.metrics)}")
        named = [("group_by", fig.group_by)] if fig.group_by is not None else []
        named += [(f"group_by_also[{j}]", c) for j, c in enumerate(fig.group_by_also)]
        named += [(f"where.{c}", c) for c in fig.where]
        for field, column in named:
            if column not in varied_columns:
                raise ValueError(f"figures[{i}].{field}: {column!r} is not a varied column; "
                                 f"varied: {', '.join(varied_columns) or 'none'}")
        if fig.group_by_also and fig.group_by is None:
            raise ValueError(f"figures[{i}].group_by_also: needs group_by")
    for key, label in spec.labels.items():
        if not isinstance(label, str) or not label:
            raise ValueError(f"labels.{key}: expected a label text; got {label!r}")
        if key not in varied_columns and key not in spec.metrics:
            raise ValueError(f"labels.{key}: not a varied column or a metric of the sweep; "
                             f"varied: {', '.join(varied_columns) or 'none'}; metrics: {', '.join(spec.metrics)}")
    names = [_figure_name(fig) for fig in spec.figures]
    if len(set(names)) != len(names):
        raise ValueError(f"figures: two figures have the same file name; give them a name: {names}")


def load_sweep(name_or_path: str | pathlib.Path) -> Sweep:
    """Loads a sweep by name (diagrams/studies/NAME.yaml) or path, and checks every point.

    Raises:
        SweepError: naming the sweep file and the field (or the point and the
            scenario field) for every kind of mistake.
    """
    path = _find_sweep_file(str(name_or_path))
    spec = _read_spec(path)
    try:
        _check_spec(spec)
    except ValueError as error:
        raise SweepError(f"{path}: {error}") from None
    scenario = _scenario_ref(spec, path)
    try:
        base = load_scenario(scenario, spec.overrides)
    except ScenarioError as error:
        raise SweepError(f"{path}: scenario/overrides: {error}") from None
    try:
        points = expand_points(spec, base)
    except (ValueError, ScenarioError) as error:
        raise SweepError(f"{path}: {error}") from None
    for point in points:
        try:
            load_scenario(scenario, point.overrides)
        except ScenarioError as error:
            values = ", ".join(f"{k}={_yaml_text(v)}" for k, v in point.values.items())
            raise SweepError(f"{path}: {point.name} ({values}): {error}") from None
    varied_columns = list(dict.fromkeys(c for p in points for c in _columns_of(p.values)))
    try:
        _check_figures(spec, varied_columns)
    except ValueError as error:
        raise SweepError(f"{path}: {error}") from None
    return Sweep(spec=spec, path=path, scenario=scenario, points=points, varied_columns=varied_columns)


# ----------------------------------------------------------------------------
# One point (runs in a worker process: plain data in, plain data out).

def run_point(scenario: str, overrides: list[str], out_dir: str) -> dict:
    """Simulates one point into its run folder ``out_dir``; never raises for a failing run.

    Args:
        scenario: a scenario name or an absolute scenario file path.
        overrides: the point's ``key=value`` overrides.
        out_dir: the run folder to create.

    Returns:
        ``{"status", "reason", "metrics", "wall_time_s"}``: status "completed",
        "aborted" (a safety limit) or "error" (an exception; reason is its
        message, ``out_dir/error.txt`` the traceback).
    """
    start = time.perf_counter()
    try:
        from drake_hfp.simulate import simulate

        result = simulate(load_scenario(scenario, overrides), out_dir, quiet=True, meshcat=False)
        status, reason, metrics = result.status, result.reason, json.loads(json.dumps(result.metrics))
    except Exception as error:  # a failing point is a row of the table, not the end of the sweep
        status, reason, metrics = "error", f"{type(error).__name__}: {error}", {}
        folder = pathlib.Path(out_dir)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "error.txt").write_text(traceback.format_exc())
    return {"status": status, "reason": reason, "metrics": metrics, "wall_time_s": time.perf_counter() - start}


def _lookup(metrics: dict, key: str):
    """A metric by dotted key (window_0.force_error_rms_N); None when absent."""
    value = metrics
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def _row(sweep: Sweep, point: SweepPoint, result: dict) -> dict:
    row = {"point": point.name, "seed": point.seed, **_columns_of(point.values), "status": result["status"]}
    row.update({m: _lookup(result["metrics"], m) for m in sweep.metric_columns})
    row["reason"] = " ".join(str(result["reason"]).split())
    return row


# ----------------------------------------------------------------------------
# Executors: each calls on_done(point name, result dict) as points finish.

def _default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _run_local(jobs: dict, workers: int, on_done) -> str:
    """A process pool with the spawn context (each worker imports drake_hfp afresh)."""
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(run_point, *args): name for name, args in jobs.items()}
        try:
            for future in concurrent.futures.as_completed(futures):
                on_done(futures[future], _future_result(future))
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return f"local process pool, {workers} workers (spawn)"


def _future_result(future) -> dict:
    """The point's result; a worker that died (or a lost Dask task) is an error row."""
    try:
        return future.result()
    except Exception as error:
        return {"status": "error", "reason": f"worker failed: {type(error).__name__}: {error}", "metrics": {},
                "wall_time_s": None}


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise DrakeHfpError("--scheduler needs Dask: pip install 'drake_hfp[sweep]' "
                            "(dask[distributed]); without --scheduler the sweep uses a local process pool") from None
    return distributed


def _run_dask(jobs: dict, scheduler: str, workers: int, on_done) -> str:
    """Submits run_point to a Dask cluster: an address, or "local" for a LocalCluster of processes."""
    import logging

    distributed = _import_distributed()
    cluster = None
    try:
        if scheduler == "local":
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               dashboard_address=None, silence_logs=logging.ERROR)
            client = distributed.Client(cluster)
            where = f"Dask LocalCluster, {workers} worker processes"
        else:
            client = distributed.Client(scheduler)
            where = f"Dask scheduler {scheduler}"
    except OSError as error:
        if cluster is not None:
            cluster.close()
        raise DrakeHfpError(f"cannot reach the Dask scheduler {scheduler}: {error}") from None
    try:
        futures = {client.submit(run_point, *args, key=f"drake-hfp-{name}-{os.getpid()}-{time.time_ns()}",
                                 pure=False): name for name, args in jobs.items()}
        for future in distributed.as_completed(list(futures)):
            on_done(futures[future], _future_result(future))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return where


# ----------------------------------------------------------------------------
# Outputs.

def _cell(value) -> str:
    """A CSV cell: floats with repr (exact, so equal runs give equal files), None empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def _write_csv(path: pathlib.Path, columns: list[str], rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    path.write_text(buffer.getvalue())


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    from drake_hfp.run_outputs import versions as run_versions

    out = {**run_versions(), "numpy": np.__version__, "python": sys.version.split()[0]}
    for package in ("dask", "distributed"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            pass
    return out


def _write_sweep_json(path: pathlib.Path, sweep: Sweep, rows: dict, executor: str, wall: float) -> None:
    info = {
        "sweep": str(sweep.path), "description": sweep.spec.description, "scenario": sweep.scenario,
        "spec": dataclasses.asdict(sweep.spec), "columns": sweep.columns,
        "points": [{"point": p.name, "index": p.index, "seed": p.seed, "values": p.values,
                    "overrides": p.overrides, "status": rows[p.name]["status"]} for p in sweep.points],
        "versions": _versions(), "executor": executor, "wall_time_s": wall,
    }
    path.write_text(json.dumps(info, indent=2) + "\n")


def _figure_name(fig: SweepFigure) -> str:
    return fig.name or f"{fig.y}_vs_{fig.x}".replace("[", "_").replace("]", "")


def _as_float(value) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan


#: Units of the metric keys' suffixes (metrics.json's naming: force_error_rms_N, misalignment_max_deg, ...).
_METRIC_UNITS = {"N": "N", "deg": "°", "m": "m", "s": "s", "rad": "rad", "Nm": "N m"}
_METRIC_STATS = {"rms": "RMS", "max": "max", "mean_abs": "mean |·| of", "mean": "mean"}


def metric_label(key: str) -> str:
    """A readable label with the unit for a metric key: segment_3.misalignment_max_deg -> 'max misalignment,
    trajectory[3] (°)'."""
    window, _, name = key.rpartition(".")
    words, unit = name.split("_"), ""
    if len(words) > 1 and words[-1] in _METRIC_UNITS:
        unit = _METRIC_UNITS[words.pop()]
    stat = ""
    for short in ("mean_abs", "rms", "max", "mean"):
        part = short.split("_")
        if words[-len(part):] == part and len(words) > len(part):
            stat, words = _METRIC_STATS[short], words[:-len(part)]
            break
    text = " ".join(([stat] if stat else []) + words)
    if window.startswith("segment_"):
        text += f" over trajectory[{window.removeprefix('segment_')}]"
    elif window.startswith("window_"):
        text += f" in window {window.removeprefix('window_')}"
    elif window:
        text += f", {window}"
    return f"{text} ({unit})" if unit else text


def _label(key: str, labels: dict, metric: bool = False) -> str:
    return labels.get(key) or (metric_label(key) if metric else key)


def _value_text(key: str, value, labels: dict) -> str:
    """'surface following on', 'peak slide speed (m/s) = 0.05': a group's or a selection's value."""
    if isinstance(value, bool) and key in labels:
        return f"{labels[key]} {'on' if value else 'off'}"
    return f"{_label(key, labels)} = {value}"


def summary_figure(rows: list[dict], fig_spec: SweepFigure, title: str, *, joined: bool = True,
                   labels: dict | None = None):
    """A matplotlib Figure (Agg canvas, no pyplot): y against x, one set of points per group_by value.

    Completed points are dots, joined in x order when ``joined`` (a grid key)
    and the x values of the group are distinct; aborted points are crosses;
    error points (no metrics) are left out. ``labels``: the sweep file's
    ``labels`` (column or metric key -> text with units).
    """
    labels = labels or {}
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    rows = [r for r in rows if all(r.get(key) == value for key, value in fig_spec.where.items())]
    keys = ([fig_spec.group_by] if fig_spec.group_by else []) + list(fig_spec.group_by_also)
    groups = list(dict.fromkeys(tuple(row.get(k) for k in keys) for row in rows))
    for group in groups:
        members = [r for r in rows if tuple(r.get(k) for k in keys) == group]
        members.sort(key=lambda r: _as_float(r.get(fig_spec.x)))
        done = [r for r in members if r["status"] == "completed"]
        x = [_as_float(r.get(fig_spec.x)) for r in done]
        y = [_as_float(r.get(fig_spec.y)) for r in done]
        label = ", ".join(_value_text(k, v, labels) for k, v in zip(keys, group)) if keys else None
        style = "o-" if joined and len(set(x)) == len(x) else "o"
        line, = ax.plot(x, y, style, ms=4, label=label)
        aborted = [r for r in members if r["status"] == "aborted"]
        if aborted:
            ax.plot([_as_float(r.get(fig_spec.x)) for r in aborted], [_as_float(r.get(fig_spec.y)) for r in aborted],
                    "x", color=line.get_color(), ms=7, label=f"{label + ', ' if label else ''}aborted")
    if fig_spec.logx:
        ax.set_xscale("log")
    if fig_spec.logy:
        ax.set_yscale("log")
    ax.set_xlabel(_label(fig_spec.x, labels))
    ax.set_ylabel(_label(fig_spec.y, labels, metric=True))
    for axis, log in (("x", fig_spec.logx), ("y", fig_spec.logy)):
        if not log:  # no offset notation ("+2e-1") on a linear axis
            ax.ticklabel_format(axis=axis, style="plain", useOffset=False)
    where = ", ".join(_value_text(k, v, labels) for k, v in fig_spec.where.items())
    ax.set_title(textwrap.fill(title + (f" ({where})" if where else ""), 78), fontsize=9)
    ax.grid(True, alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    height = 4.2 + LEGEND_LINE_IN * len(labels)  # the legend below the axes, one line per entry: it covers no point
    fig.set_size_inches(6.4, height)
    if handles:
        fig.legend(handles, labels, loc="lower center", fontsize=8, frameon=False)
    fig.subplots_adjust(left=0.14, right=0.97, bottom=(0.55 + LEGEND_LINE_IN * len(labels)) / height,
                        top=1.0 - 0.42 / height)
    return fig


LEGEND_LINE_IN = 0.2  # height of one legend entry below a summary figure, inches


def _parse_cell(text: str):
    """A summary.csv cell back to its value (the inverse of :func:`_cell`): None, bool, number, list, text."""
    if text == "":
        return None
    try:
        return json.loads(text)
    except ValueError:
        try:
            return float(text)  # nan, inf
        except ValueError:
            return text


def read_summary(path: pathlib.Path) -> list[dict]:
    """The rows of a sweep folder's summary.csv, each value as it was written (see :func:`_cell`)."""
    with open(path, newline="") as file:
        return [{key: _parse_cell(value) for key, value in row.items()} for row in csv.DictReader(file)]


def redraw_figures(sweep: "Sweep", folder: pathlib.Path, *, fmt: str = "png", dpi: float = 110) -> list[pathlib.Path]:
    """The sweep's figures drawn again from ``folder/summary.csv`` (no point is run), as PNG, SVG or PDF."""
    summary = folder / "summary.csv"
    if not summary.is_file():
        raise SweepError(f"{folder}: no summary.csv to draw the figures from (run the sweep first)")
    return _write_figures(folder, sweep, read_summary(summary), fmt=fmt, dpi=dpi)


def _write_figures(folder: pathlib.Path, sweep: Sweep, rows: list[dict], *, fmt: str = "png",
                   dpi: float = 110) -> list[pathlib.Path]:
    from drake_hfp.plots import save_figure  # matplotlib: imported when figures are drawn

    grid_columns = {c for p in sweep.points for c in _columns_of({k: p.values[k] for k in sweep.spec.grid})}
    paths = []
    for fig_spec in sweep.spec.figures:
        path = folder / f"{_figure_name(fig_spec)}.{fmt}"
        fig = summary_figure(rows, fig_spec, f"{sweep.name}: {sweep.spec.description}",
                             joined=fig_spec.x in grid_columns, labels=sweep.spec.labels)
        save_figure(fig, path, fmt, dpi)
        paths.append(path)
    return paths


def _console_cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return _cell(value)


def format_table(columns: list[str], rows: list[dict]) -> str:
    """The summary as an aligned text table (floats to 4 significant digits; reason left out)."""
    shown = [c for c in columns if c not in ("reason", "seed")]
    cells = [[_console_cell(row.get(c)) for c in shown] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) if cells else len(c) for i, c in enumerate(shown)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(shown, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in cells]
    return "\n".join(lines)


# ----------------------------------------------------------------------------
# The sweep.

def sweep_progress_text(results: dict, total: int, elapsed: float) -> str:
    """The sweep's progress line: points done of the total, how many failed, wall time so far and left."""
    done = len(results)
    failed = {status: sum(r["status"] == status for r in results.values()) for status in ("aborted", "error")}
    counts = ", ".join(f"{n} {status}" for status, n in failed.items() if n)
    left = time_left(done, total, elapsed)
    return (f"  {done}/{total} points done{f' ({counts})' if counts else ''}   wall {format_duration(elapsed)}"
            + (f"   about {format_duration(left)} left" if left is not None and done < total else ""))


def show_point_done(progress: Progress, results: dict, name: str) -> None:
    """Updates the sweep's progress; an aborted or failed point also gets a line of its own."""
    result = results[name]
    if result["status"] != "completed":
        progress.note(f"  {name} {result['status']}: {' '.join(str(result['reason']).split())}")
    progress.update(len(results), sweep_progress_text(results, progress.total, progress.elapsed()))


def run_sweep(sweep: Sweep | str | pathlib.Path, out_dir, *, workers: int | None = None,
              scheduler: str | None = None, overwrite: bool = False, quiet: bool = False) -> SweepResult:
    """Runs every point of a sweep and writes the sweep folder (module docstring).

    Args:
        sweep: a loaded :class:`Sweep`, or a sweep name or file (:func:`load_sweep`).
        out_dir: the sweep folder to create.
        workers: local processes (pool or LocalCluster); default the usable cores.
        scheduler: None for the local pool; a Dask scheduler address; "local"
            for a Dask LocalCluster of ``workers`` processes.
        overwrite: replace an existing folder.
        quiet: no progress or table on the console.

    Returns:
        The folder and the summary rows, sorted by point.
    """
    from drake_hfp.simulate import atomic_output_folder

    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    if workers is not None and workers < 1:
        raise DrakeHfpError(f"--workers must be >= 1; got {workers}")
    workers = min(workers or _default_workers(), len(sweep.points))
    if scheduler is not None:
        _import_distributed()
    out_dir = pathlib.Path(out_dir)
    results: dict[str, dict] = {}
    progress = None if quiet else Progress(len(sweep.points))

    def on_done(name: str, result: dict) -> None:
        results[name] = result
        if progress is not None:
            show_point_done(progress, results, name)

    start = time.perf_counter()
    with atomic_output_folder(out_dir, overwrite) as folder:
        tmp = folder.tmp
        jobs = {p.name: (sweep.scenario, p.overrides, str((tmp / "points" / p.name).resolve()))
                for p in sweep.points}
        (tmp / "points").mkdir()
        folder.keep_if_interrupted = True  # the points that ran are kept in <out>.incomplete
        if scheduler is None:
            executor = _run_local(jobs, workers, on_done)
        else:
            executor = _run_dask(jobs, scheduler, workers, on_done)
        if progress is not None:
            progress.close()
        rows = _write_sweep_outputs(tmp, sweep, results, executor, time.perf_counter() - start)
    if not quiet:
        print(format_table(sweep.columns, rows))
    return SweepResult(out_dir, rows)


def _write_sweep_outputs(tmp: pathlib.Path, sweep: Sweep, results: dict, executor: str, wall: float) -> list[dict]:
    """summary.csv, timing.csv, sweep.json and the figures; returns the summary rows."""
    ordered = [p for p in sweep.points if p.name in results]
    rows = [_row(sweep, p, results[p.name]) for p in ordered]
    _write_csv(tmp / "summary.csv", sweep.columns, rows)
    timing = [{"point": p.name, "wall_time_s": results[p.name]["wall_time_s"],
               "sim_wall_time_s": results[p.name]["metrics"].get("wall_time_s"),
               "real_time_factor": results[p.name]["metrics"].get("real_time_factor")} for p in ordered]
    _write_csv(tmp / "timing.csv", ["point", "wall_time_s", "sim_wall_time_s", "real_time_factor"], timing)
    by_name = {row["point"]: row for row in rows}
    _write_sweep_json(tmp / "sweep.json", sweep, by_name, executor, wall)
    _write_figures(tmp, sweep, rows)
    return rows
