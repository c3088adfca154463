"""What every figure builder may need besides the log and the title: the size, the settled window, the limits."""

import dataclasses

import numpy as np

__all__ = ["MAX_POINTS", "NARROW_IN", "Options"]


#: At most this many points per plotted line (the log is decimated by a constant stride).
MAX_POINTS = 5000


#: Paper figures narrower than this (inches, e.g. one 3.5 in column) leave out the settled-window column of
#: contact.png and the last panel of alignment.png; their whole-run panels have steady-state limits anyway.
NARROW_IN = 5.0


@dataclasses.dataclass(frozen=True)
class Options:
    """What every figure builder may need besides the log and the title."""

    size: tuple[float, float] | None = None
    settle_time: float | None = 2.0
    torque_limits: np.ndarray | None = None
    controller: object = None
    # Where the settled window ends, s: a contact lost for good (metrics.json's settled_end_s), or None.
    settled_end: float | None = None

    @property
    def paper(self) -> bool:
        return self.size is not None

    @property
    def narrow(self) -> bool:
        """A paper figure under :data:`NARROW_IN` wide: no room for the settled-window column or panel."""
        return self.paper and self.size[0] < NARROW_IN
