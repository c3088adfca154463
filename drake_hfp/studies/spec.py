"""A sweep file's typed fields (:class:`SweepSpec`) and what a loaded sweep is (:class:`Sweep`, its points)."""

import dataclasses
import math
import pathlib

from drake_hfp.common.errors import ScenarioError

__all__ = [
    "DEFAULT_METRICS",
    "TIMING_METRICS",
    "FIXED_COLUMNS",
    "SweepError",
    "Distribution",
    "MonteCarloConfig",
    "SweepFigure",
    "SweepSpec",
    "SweepPoint",
    "Sweep",
    "SweepResult",
    "figure_name",
]


#: The summary's metric columns when a sweep does not choose them (``status`` is always a column).
DEFAULT_METRICS = (
    "force_error_rms_N",
    "force_error_max_N",
    "misalignment_rms_deg",
    "misalignment_max_deg",
    "contact_losses",
    "position_error_rms_m",
)

#: Machine-dependent metrics: in ``timing.csv``, never in ``summary.csv``.
TIMING_METRICS = ("wall_time_s", "real_time_factor", "timing_s")

FIXED_COLUMNS = ("status", "reason")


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
    # Legend names of a varied column's values: column -> {value: text}, e.g. {"surfaces[0].relief.concave":
    # {true: "concave", false: "convex"}} (the keys as YAML reads them: true, 0.5, or quoted text). A value
    # without one reads "<label> on/off" (a boolean) or "<label> = <value>".
    value_labels: dict[str, dict[str, str]] = dataclasses.field(default_factory=dict)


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
        return [m for m in self.spec.metrics if m not in FIXED_COLUMNS]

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


def figure_name(fig: SweepFigure) -> str:
    return fig.name or f"{fig.y}_vs_{fig.x}".replace("[", "_").replace("]", "")
