"""The first run's compile notice: numba's cache index read for a function, missing, written and stale."""

import importlib
import sys

from drake_hfp import cli
from drake_hfp.common.compile_cache import compile_notice, is_cached
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.systems.controllers.tool_hybrid import ToolHybrid

SOURCE = "import numba\n\n\n@numba.njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n"


def test_cache_index_is_missing_then_written_then_stale(tmp_path, monkeypatch):
    """A cache=True function is not cached before its first call, cached after it, stale once its file changes."""
    (tmp_path / "cached_twice.py").write_text(SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("cached_twice")
    try:
        assert not is_cached(module.twice)
        assert module.twice(2.0) == 4.0  # compiles and writes the cache beside the source
        assert is_cached(module.twice)
        (tmp_path / "cached_twice.py").write_text(SOURCE + "# edited\n")  # a new version of the source
        module = importlib.reload(module)
        assert not is_cached(module.twice)
    finally:
        sys.modules.pop("cached_twice", None)


def test_run_announces_compiling_in_one_line(monkeypatch, capsys):
    """With a cold cache the run prints the one-line notice on stderr; with a warm one nothing."""
    scenario = load_scenario("table_tool_hybrid")
    monkeypatch.setattr("drake_hfp.common.compile_cache.run_needs_compiling", lambda steps: ToolHybrid.STEP in steps)
    cli._announce_compiling(scenario)
    err = capsys.readouterr().err
    assert err == compile_notice() + "\n" and "once" in err and " s)" in err
    monkeypatch.setattr("drake_hfp.common.compile_cache.run_needs_compiling", lambda steps: False)
    cli._announce_compiling(scenario)
    assert capsys.readouterr().err == ""
