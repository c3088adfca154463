"""Loading a sweep file: its strict schema, its range checks, every point's scenario checked before anything runs."""

import pathlib

from pydrake.common.yaml import yaml_load_typed

from drake_hfp.common.errors import ScenarioError
from drake_hfp.common.resources import STUDIES_DIR, find_named_yaml
from drake_hfp.common.typed_yaml import check_typed as _check
from drake_hfp.common.typed_yaml import read_yaml_file
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.studies.points import columns_of, expand_points, yaml_text
from drake_hfp.studies.spec import TIMING_METRICS, Distribution, Sweep, SweepError, SweepSpec, figure_name

__all__ = ["check_figures", "load_sweep"]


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
                    raise ValueError(
                        f"grid.{key}[{i}]: expected a number, true/false or a string "
                        f'(write a list value as a YAML string, e.g. "[1, 2]"); got {value!r}'
                    )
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


def check_figures(spec: SweepSpec, varied_columns: list[str]) -> None:
    for i, fig in enumerate(spec.figures):
        if fig.x not in varied_columns:
            raise ValueError(
                f"figures[{i}].x: {fig.x!r} is not a varied column; varied: {', '.join(varied_columns) or 'none'}"
            )
        if fig.y not in spec.metrics:
            raise ValueError(f"figures[{i}].y: {fig.y!r} is not one of the sweep's metrics: {', '.join(spec.metrics)}")
        named = [("group_by", fig.group_by)] if fig.group_by is not None else []
        named += [(f"group_by_also[{j}]", c) for j, c in enumerate(fig.group_by_also)]
        named += [(f"where.{c}", c) for c in fig.where]
        for field, column in named:
            if column not in varied_columns:
                raise ValueError(
                    f"figures[{i}].{field}: {column!r} is not a varied column; "
                    f"varied: {', '.join(varied_columns) or 'none'}"
                )
        if fig.group_by_also and fig.group_by is None:
            raise ValueError(f"figures[{i}].group_by_also: needs group_by")
    for key, label in spec.labels.items():
        if not isinstance(label, str) or not label:
            raise ValueError(f"labels.{key}: expected a label text; got {label!r}")
        if key not in varied_columns and key not in spec.metrics:
            raise ValueError(
                f"labels.{key}: not a varied column or a metric of the sweep; "
                f"varied: {', '.join(varied_columns) or 'none'}; metrics: {', '.join(spec.metrics)}"
            )
    for key, names in spec.value_labels.items():
        if key not in varied_columns:
            raise ValueError(
                f"value_labels.{key}: not a varied column of the sweep; varied: {', '.join(varied_columns) or 'none'}"
            )
        for value, text in names.items():
            if not isinstance(text, str) or not text:
                raise ValueError(f"value_labels.{key}.{value}: expected a label text; got {text!r}")
    names = [figure_name(fig) for fig in spec.figures]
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
            values = ", ".join(f"{k}={yaml_text(v)}" for k, v in point.values.items())
            raise SweepError(f"{path}: {point.name} ({values}): {error}") from None
    varied_columns = list(dict.fromkeys(c for p in points for c in columns_of(p.values)))
    try:
        check_figures(spec, varied_columns)
    except ValueError as error:
        raise SweepError(f"{path}: {error}") from None
    return Sweep(spec=spec, path=path, scenario=scenario, points=points, varied_columns=varied_columns)
