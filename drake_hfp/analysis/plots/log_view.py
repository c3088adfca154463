"""The log as the figures read it: time, the impact switch, decimation, the settled window."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from drake_hfp.analysis.plots.options import MAX_POINTS

__all__ = ["SAMPLE_PERIOD", "FigureLog"]


SAMPLE_PERIOD = 1e-3  # s, used only when the log has no "t"


class FigureLog:
    """The log as float arrays of a common length N, plus a decimation index."""

    def __init__(self, log: Mapping[str, np.ndarray]):
        self._raw = log
        lengths = []
        for key in log.keys() if hasattr(log, "keys") else log:
            arr = np.asarray(log[key])
            if arr.ndim >= 1:
                lengths.append(arr.shape[0])
        if "t" in log:
            n = int(np.asarray(log["t"]).reshape(-1).shape[0])
        else:
            n = min(lengths) if lengths else 0
        self.n = n
        self.t = self.get("t", ()) if "t" in log else np.arange(n) * SAMPLE_PERIOD
        step = max(1, math.ceil(n / MAX_POINTS))
        idx = np.arange(0, n, step)
        if n and idx[-1] != n - 1:
            idx = np.append(idx[:-1] if len(idx) >= MAX_POINTS else idx, n - 1)
        self.idx = idx
        self.ts = self.t[idx]  # decimated time
        self.marker = "." if n <= 3 else None  # a 1-sample line is otherwise invisible
        self.in_contact = (
            np.nan_to_num(self.get("in_contact", ()), nan=0.0) > 0.5
            if self.has("in_contact")
            else np.zeros(n, dtype=bool)
        )
        self.mode = np.nan_to_num(self.get("mode", ())) if self.has("mode") else np.zeros(n)

    def has(self, key: str) -> bool:
        return key in self._raw

    def width(self, key: str) -> int:
        """Columns of a per-sample array (the joints of ``tau``: never assumed to be 6)."""
        shape = np.shape(self._raw[key])
        return int(np.prod(shape[1:])) if len(shape) > 1 else 1

    def get(self, key: str, tail: tuple) -> np.ndarray:
        """Float array of shape (N, *tail), NaN-padded if shorter (missing key: all NaN)."""
        out = np.full((self.n, *tail), np.nan)
        if key not in self._raw:
            return out
        arr = np.asarray(self._raw[key], dtype=float)
        width = int(np.prod(tail)) if tail else 1
        arr = arr.reshape(-1, width) if arr.size else np.empty((0, width))
        m = min(self.n, arr.shape[0])
        out.reshape(self.n, width)[:m] = arr[:m]
        return out

    def dec(self, arr: np.ndarray) -> np.ndarray:
        """Decimated rows of a per-sample array."""
        return arr[self.idx]

    def impact_time(self):
        hits = np.flatnonzero(self.mode >= 1)
        return float(self.t[hits[0]]) if hits.size else None
