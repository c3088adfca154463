"""The benchmark command runs (a smoke test: no timing is asserted)."""

import json
import subprocess
import sys


def test_bench_quick_runs_and_writes_results(tmp_path):
    """`drake-hfp bench --quick --only floor,idc` finishes and writes results.json with both contenders."""
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "drake_hfp.cli",
            "bench",
            "--quick",
            "--only",
            "floor,idc",
            "--out",
            str(tmp_path),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    data = json.loads((tmp_path / "results.json").read_text())
    text = json.dumps(data)
    assert "floor" in text and "idc" in text
    assert (tmp_path / "results.md").is_file()
