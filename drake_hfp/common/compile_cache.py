"""Whether numba's on-disk cache holds a run's compiled control step (the first run compiles it once).

The controllers' 1 kHz steps and the kinematics kernel are numba functions compiled on their first call
and cached beside their sources (``__pycache__/*.nbi`` index, ``*.nbc`` code). A cache is *cold* for a
function when its index is missing or was written for another version of the source file (numba 0.68 keys
the index by a hash of the file's contents): the next call then compiles it.
"""

__all__ = ["COMPILE_ESTIMATE_S", "is_cached", "run_needs_compiling", "compile_notice"]

#: About how long the first run compiles (s): the tool-space step and the kernel, 47 s of CPU measured
#: with an empty cache (a table run on a 2-core machine; docs/performance.md); the other steps take less.
COMPILE_ESTIMATE_S = 45


def is_cached(dispatcher) -> bool:
    """True when numba's cache holds compiled code of ``dispatcher`` for its current source.

    Reads the index numba itself reads before compiling (``FunctionCache``'s index file, which is empty
    when missing or stale). A function without a disk cache, or a numba whose cache has another shape,
    counts as cached: nothing is announced that cannot be known.
    """
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except (AttributeError, OSError, EOFError, ValueError):
        return True


def run_needs_compiling(dispatchers) -> bool:
    """True when any of a run's numba functions (its controller's step, the kernel) will compile first."""
    return not all(is_cached(f) for f in dispatchers)


def compile_notice() -> str:
    """The one line the first run prints before it compiles."""
    return (
        f"Compiling the controller's numba kernels once (about {COMPILE_ESTIMATE_S} s); "
        "later runs load them from the cache."
    )
