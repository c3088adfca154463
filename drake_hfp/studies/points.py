"""A sweep's points: the grid's Cartesian product and the Monte Carlo draws, each point's seed and overrides."""

import itertools

import numpy as np
from pydrake.common.yaml import yaml_dump, yaml_load_data

from drake_hfp.common.typed_yaml import field_parent, is_number_text, takes_float
from drake_hfp.common.typed_yaml import get_field as _get_field
from drake_hfp.studies.spec import Distribution, MonteCarloConfig, SweepPoint, SweepSpec

__all__ = ["yaml_text", "point_seed", "monte_carlo_values", "columns_of", "expand_points"]


def yaml_text(value) -> str:
    """``value`` as one line of YAML that reads back as the same value (Drake's emitter: 1.0e-05, .inf)."""
    if isinstance(value, list):  # item by item: the emitter wraps long lists over lines
        return "[" + ", ".join(yaml_text(v) for v in value) + "]"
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
                axis.append((key, value, yaml_text(value)))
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
                raise ValueError(
                    f"monte_carlo.vary.{key}: {dist.kind()[0]} needs a list-valued key; its value is {current!r}"
                )
            lengths[key] = len(current)
    draws = []
    for j in range(mc.points):
        rng = np.random.default_rng([seed, j])
        values = {key: _draw(dist, rng, lengths.get(key)) for key, dist in mc.vary.items()}
        draws.append([(key, value, yaml_text(value)) for key, value in values.items()])
    return draws


def columns_of(values: dict) -> dict:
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
    return [
        f"seed={seed}",
        f"sensor.seed={seed}",
        *spec.overrides,
        *(f"{k.strip()}={text}" for key, _, text in varied for k in key.split("+")),
        "outputs.progress=false",
        "outputs.meshcat=false",
        f"outputs.figures={'true' if spec.point_figures else 'false'}",
    ]


def expand_points(spec: SweepSpec, base_scenario) -> list[SweepPoint]:
    """Every point of the sweep, in order (module docstring), with its seed and overrides."""
    grid = _grid_values(spec.grid, base_scenario)
    mc = spec.monte_carlo
    draws = [[]] if mc is None else monte_carlo_values(mc, spec.seed if mc.seed is None else mc.seed, base_scenario)
    points = []
    for index, (g, d) in enumerate(itertools.product(grid, draws)):
        varied = [*g, *d]
        seed = point_seed(spec.seed, index)
        points.append(
            SweepPoint(
                index=index,
                name=f"point_{index:04d}",
                seed=seed,
                values={k: v for k, v, _ in varied},
                overrides=_point_overrides(spec, seed, varied),
            )
        )
    return points
