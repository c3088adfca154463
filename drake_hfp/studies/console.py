"""A sweep on the console: the progress line, a line per failed point, the summary as a text table."""

from drake_hfp.run.progress import Progress, format_duration, time_left
from drake_hfp.studies.tables import cell

__all__ = ["format_table", "sweep_progress_text", "show_point_done"]


def _console_cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return cell(value)


def format_table(columns: list[str], rows: list[dict]) -> str:
    """The summary as an aligned text table (floats to 4 significant digits; reason left out)."""
    shown = [c for c in columns if c not in ("reason", "seed")]
    cells = [[_console_cell(row.get(c)) for c in shown] for row in rows]
    widths = [max(len(c), *(len(r[i]) for r in cells)) if cells else len(c) for i, c in enumerate(shown)]
    lines = ["  ".join(c.rjust(w) for c, w in zip(shown, widths))]
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in cells]
    return "\n".join(lines)


def sweep_progress_text(results: dict, total: int, elapsed: float) -> str:
    """The sweep's progress line: points done of the total, how many failed, wall time so far and left."""
    done = len(results)
    failed = {status: sum(r["status"] == status for r in results.values()) for status in ("aborted", "error")}
    counts = ", ".join(f"{n} {status}" for status, n in failed.items() if n)
    left = time_left(done, total, elapsed)
    return f"  {done}/{total} points done{f' ({counts})' if counts else ''}   wall {format_duration(elapsed)}" + (
        f"   about {format_duration(left)} left" if left is not None and done < total else ""
    )


def show_point_done(progress: Progress, results: dict, name: str) -> None:
    """Updates the sweep's progress; an aborted or failed point also gets a line of its own."""
    result = results[name]
    if result["status"] != "completed":
        progress.note(f"  {name} {result['status']}: {' '.join(str(result['reason']).split())}")
    progress.update(len(results), sweep_progress_text(results, progress.total, progress.elapsed()))
