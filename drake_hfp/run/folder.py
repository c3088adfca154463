"""A run folder written atomically: into a temporary folder beside the target, renamed into place when complete.

An interrupted run (Ctrl-C) becomes ``<out>.incomplete`` once it has
something worth keeping (:attr:`OutputFolder.keep_if_interrupted`); any other
error removes it. Used by ``drake-hfp run`` and ``drake-hfp sweep``.
"""

import contextlib
import os
import pathlib
import shutil

from drake_hfp.common.errors import DrakeHfpError

__all__ = ["OutputFolder", "atomic_output_folder"]


def _prepare_out_dir(out_dir: pathlib.Path, overwrite: bool) -> pathlib.Path:
    out_dir = pathlib.Path(out_dir)
    if out_dir.exists() and not overwrite:
        raise DrakeHfpError(f"output folder {out_dir} exists; choose another --out or pass --overwrite")
    parent = out_dir.parent if str(out_dir.parent) else pathlib.Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = parent / f".{out_dir.name}.tmp-{os.getpid()}"
        if tmp.exists():
            shutil.rmtree(tmp)
        tmp.mkdir()
    except OSError as error:
        raise DrakeHfpError(f"cannot write the output folder {out_dir}: {error.strerror}") from None
    return tmp


class OutputFolder:
    """A run's output folder written atomically (see :func:`atomic_output_folder`)."""

    def __init__(self, tmp: pathlib.Path):
        self.tmp = tmp  # where to write
        self.keep_if_interrupted = False  # set once there is something worth keeping


@contextlib.contextmanager
def atomic_output_folder(out_dir, overwrite: bool):
    """Yields an :class:`OutputFolder` whose ``tmp`` sits beside ``out_dir``.

    On success ``tmp`` is renamed to ``out_dir`` (replacing it with
    ``overwrite``); on Ctrl-C it becomes ``<out_dir>.incomplete`` if
    ``keep_if_interrupted`` was set, else it is removed; on any other error it
    is removed. An existing ``out_dir`` without ``overwrite`` is refused.
    """
    out_dir = pathlib.Path(out_dir)
    folder = OutputFolder(_prepare_out_dir(out_dir, overwrite))
    try:
        yield folder
    except KeyboardInterrupt:
        if folder.keep_if_interrupted:
            incomplete = out_dir.with_name(out_dir.name + ".incomplete")
            shutil.rmtree(incomplete, ignore_errors=True)
            folder.tmp.rename(incomplete)
        else:
            shutil.rmtree(folder.tmp, ignore_errors=True)
        raise
    except BaseException:
        shutil.rmtree(folder.tmp, ignore_errors=True)
        raise
    if out_dir.exists():
        shutil.rmtree(out_dir)
    folder.tmp.rename(out_dir)
