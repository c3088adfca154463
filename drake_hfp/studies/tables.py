"""A sweep folder's tables: summary.csv and timing.csv (floats with repr: equal runs, equal files), sweep.json."""

import csv
import dataclasses
import io
import json
import pathlib
import sys

import numpy as np

from drake_hfp.studies.points import columns_of
from drake_hfp.studies.spec import Sweep, SweepPoint

__all__ = ["cell", "write_csv", "summary_row", "sweep_versions", "write_sweep_json", "read_summary"]


def cell(value) -> str:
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


def write_csv(path: pathlib.Path, columns: list[str], rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([cell(row.get(c)) for c in columns])
    path.write_text(buffer.getvalue())


def _lookup(metrics: dict, key: str):
    """A metric by dotted key (window_0.force_error_rms_N); None when absent."""
    value = metrics
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def summary_row(sweep: Sweep, point: SweepPoint, result: dict) -> dict:
    row = {"point": point.name, "seed": point.seed, **columns_of(point.values), "status": result["status"]}
    row.update({m: _lookup(result["metrics"], m) for m in sweep.metric_columns})
    row["reason"] = " ".join(str(result["reason"]).split())
    return row


def sweep_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    from drake_hfp.run.outputs import versions as run_versions

    out = {**run_versions(), "numpy": np.__version__, "python": sys.version.split()[0]}
    for package in ("dask", "distributed"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            pass
    return out


def write_sweep_json(path: pathlib.Path, sweep: Sweep, rows: dict, executor: str, wall: float) -> None:
    info = {
        "sweep": str(sweep.path),
        "description": sweep.spec.description,
        "scenario": sweep.scenario,
        "spec": dataclasses.asdict(sweep.spec),
        "columns": sweep.columns,
        "points": [
            {
                "point": p.name,
                "index": p.index,
                "seed": p.seed,
                "values": p.values,
                "overrides": p.overrides,
                "status": rows[p.name]["status"],
            }
            for p in sweep.points
        ],
        "versions": sweep_versions(),
        "executor": executor,
        "wall_time_s": wall,
    }
    path.write_text(json.dumps(info, indent=2) + "\n")


def _parse_cell(text: str):
    """A summary.csv cell back to its value (the inverse of :func:`cell`): None, bool, number, list, text."""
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
    """The rows of a sweep folder's summary.csv, each value as it was written (see :func:`cell`)."""
    with open(path, newline="") as file:
        return [{key: _parse_cell(value) for key, value in row.items()} for row in csv.DictReader(file)]
