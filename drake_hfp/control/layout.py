"""Named slots of a flat float vector, from one declared field list (the control step's vectors).

The compiled control step passes its parameters, inputs, work buffer and hybrid state as flat float64
arrays (numba unboxes one array in well under a µs). Each vector's layout is declared once, as a list of
``(name, size, doc)``; :class:`Layout` computes the offsets, and its :attr:`~Layout.slots` — a named tuple
of an ``int`` index for each size-1 field and a ``slice`` for each larger one, plus ``SIZE`` — is what the
Python side that fills a vector and the compiled code that reads it both index with::

    P = PARAMETERS.slots
    p[P.KP] = gains.kp_array        # Python
    kp = p[P.KP]                    # numba (nopython): a module-level named tuple is a compile-time constant

Every field has its own slots: no slot holds two meanings, no offset is counted by hand. numba's cache
keys on the source of the file that defines a compiled function, not on the globals it reads: a layout
declared in another module than its readers needs their cache cleared when it changes (the control step
declares its own vectors beside its code).
"""

import collections
import dataclasses

__all__ = ["Field", "Layout"]


@dataclasses.dataclass(frozen=True)
class Field:
    """One field of a :class:`Layout`: its name, first index, size and meaning."""

    name: str
    start: int
    size: int
    doc: str

    @property
    def stop(self) -> int:
        return self.start + self.size

    @property
    def slot(self) -> int | slice:
        """The field's index in the vector: an ``int`` for a scalar, a ``slice`` otherwise."""
        return self.start if self.size == 1 else slice(self.start, self.stop)


class Layout:
    """The layout of a flat vector: fields laid side by side in declaration order.

    Args:
        name: the vector's name (the class name of :attr:`slots`).
        fields: ``(name, size, doc)`` per field, in order; names are upper-case identifiers, sizes >= 1.
    """

    def __init__(self, name: str, fields: tuple[tuple[str, int, str], ...]):
        self.name = name
        self.fields: dict[str, Field] = {}
        start = 0
        for field_name, size, doc in fields:
            if field_name in self.fields or field_name == "SIZE":
                raise ValueError(f"{name}: field {field_name} declared twice (or named SIZE)")
            if int(size) != size or size < 1:
                raise ValueError(f"{name}.{field_name}: size must be an integer >= 1; got {size}")
            self.fields[field_name] = Field(field_name, start, int(size), doc)
            start += int(size)
        self.size = start
        slots_type = collections.namedtuple(name, [*self.fields, "SIZE"])
        self.slots = slots_type(*(f.slot for f in self.fields.values()), self.size)

    def __getitem__(self, name: str) -> Field:
        return self.fields[name]

    def table(self) -> str:
        """The layout as a plain-text table (index, size, name, meaning), for docs and errors."""
        rows = [f"{f.start:>4}  {f.size:>3}  {f.name:<16} {f.doc}" for f in self.fields.values()]
        return "\n".join([f"{self.name} ({self.size})", *rows])
