"""Figure files: the formats, resolution and size a figure can be written at (checked before any is drawn)."""

import math

__all__ = ["FORMATS", "DEFAULT_DPI", "SIZE_RANGE", "check_format", "ignored_dpi_warning", "check_size", "parse_size"]

#: The file formats :func:`make_figures` writes (matplotlib's Agg, SVG and PDF backends).
FORMATS = ("png", "svg", "pdf")


#: Resolution of the PNG figures, dots per inch (the vector formats scale freely).
DEFAULT_DPI = 100


#: Smallest and largest figure width or height, inches.
SIZE_RANGE = (1.0, 40.0)


def check_format(fmt: str, dpi: float) -> None:
    """Raises ValueError naming the allowed values for a figure format or resolution no figure can have."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format must be one of {', '.join(FORMATS)}; got {fmt!r}")
    if not (isinstance(dpi, (int, float)) and math.isfinite(dpi) and 10 <= dpi <= 2400):
        raise ValueError(f"figure dpi must be a number in [10, 2400]; got {dpi!r}")


def ignored_dpi_warning(fmt: str, dpi: float, setting: str) -> str | None:
    """The warning for a resolution given with a vector format (SVG and PDF have none), else None.

    ``setting``: how the resolution was given (``--dpi``, ``outputs.figure_dpi``), for the message.
    """
    if fmt == "png":
        return None
    return f"{setting} = {dpi:g} is ignored: {fmt} figures are vector graphics (the resolution is for png)"


def check_size(size) -> tuple[float, float] | None:
    """The figure size as (width, height) in inches, or None; ValueError unless both are in [1, 40] in."""
    if size is None:
        return None
    try:
        width, height = (float(v) for v in size)
    except (TypeError, ValueError):
        raise ValueError(f"figure size must be [width, height] in inches; got {size!r}") from None
    if not all(math.isfinite(v) and SIZE_RANGE[0] <= v <= SIZE_RANGE[1] for v in (width, height)):
        raise ValueError(f"figure size must be [width, height] with each in {list(SIZE_RANGE)} inches; got {size!r}")
    return width, height


def parse_size(text: str) -> tuple[float, float]:
    """'3.5x2.5' -> (3.5, 2.5) inches; ValueError naming the form for anything else."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        width, height = (float(v) for v in parts)
    except ValueError:
        raise ValueError(f"figure size must be WxH in inches, e.g. 3.5x2.5; got {text!r}") from None
    return check_size((width, height))
