"""Progress of a long run or sweep on the console, readable in a terminal and in a log file.

On a terminal the line is rewritten in place (a carriage return, then the new
text). Anywhere else (a file, a pipe, a CI log) a plain line is printed each
time the work passes the next tenth of its total, so a finished run leaves
exactly ten lines however often it reported.
"""

import math
import sys
import time

__all__ = ["Progress", "format_duration", "time_left"]


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def format_duration(seconds: float) -> str:
    """A wall time for people: '42 s', '3 min 05 s', '1 h 02 min'."""
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s"
    minutes, s = divmod(int(round(seconds)), 60)
    if minutes < 60:
        return f"{minutes} min {s:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


def time_left(done: float, total: float, elapsed: float) -> float | None:
    """Wall time still needed at the rate so far, s (None before anything is done)."""
    if done <= 0:
        return None
    return elapsed * (total - done) / done


class Progress:
    """Reports ``done`` out of ``total`` on ``stream`` (default: sys.stderr at construction).

    Args:
        total: the amount of work (simulated seconds, points), > 0.
        stream: where to write; a terminal gets the in-place line.
    """

    def __init__(self, total: float, *, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.terminal = _is_terminal(self.stream)
        self.total = total
        self.start = time.perf_counter()
        self._tenths_shown = 0
        self._width = 0  # length of the in-place line on a terminal

    def elapsed(self) -> float:
        """Wall time since the progress started, s."""
        return time.perf_counter() - self.start

    def update(self, done: float, text: str) -> None:
        """Shows ``text`` for ``done`` out of the total (in place, or once per tenth passed)."""
        if self.terminal:
            self._rewrite(text)
            return
        tenth = math.floor(10 * done / self.total + 1e-9) if self.total > 0 else 10
        if tenth > self._tenths_shown:
            self._tenths_shown = tenth
            print(text, file=self.stream, flush=True)

    def note(self, text: str) -> None:
        """A line that stays (e.g. a failed sweep point); on a terminal the in-place line is redrawn next update."""
        if self.terminal and self._width:
            self._rewrite(text)
            print(file=self.stream, flush=True)
            self._width = 0
        else:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        """Ends the in-place line on a terminal (nothing to do elsewhere)."""
        if self.terminal and self._width:
            print(file=self.stream, flush=True)
            self._width = 0

    def _rewrite(self, text: str) -> None:
        padding = " " * max(0, self._width - len(text))  # blank what a longer earlier line left
        print(f"\r{text}{padding}", end="", file=self.stream, flush=True)
        self._width = len(text)
