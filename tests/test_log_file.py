"""log.npz: every key, float32 where the precision is not needed, np.load reads it, same log same bytes."""

import io
import zipfile

import numpy as np
import pytest

from drake_hfp.analysis.metrics import compute_metrics
from drake_hfp.run.log import LOG_KEYS, LOG_STORED_DTYPES, make_log, save_log
from drake_hfp.run.loop import run_simulation
from drake_hfp.scenario.loading import load_scenario
from drake_hfp.station import build_diagram


@pytest.fixture(scope="module")
def table_log():
    """The in-memory log of 1.5 s of the table press (approach, impact at ≈ 1.06 s, press)."""
    scenario = load_scenario("table_tool_hybrid", ["duration=1.5", "outputs.figures=false"])
    built = build_diagram(scenario)
    outcome = run_simulation(built, scenario, quiet=True)
    return scenario, built, make_log(built, scenario, outcome.context)


def stored_dtype(key: str) -> np.dtype:
    return np.dtype(LOG_STORED_DTYPES.get(key, np.float32))


def test_every_key_documents_how_it_is_stored():
    """Each LOG_KEYS entry names the type log.npz stores it as (float32 unless exact times or flags)."""
    for key, doc in LOG_KEYS.items():
        assert f" {stored_dtype(key).name} " in f" {doc.replace(':', ' ')} ", (key, doc)
    assert {stored_dtype(k).name for k in ("t", "mode", "in_contact", "torque_clipped", "q")} == {
        "float64",
        "int8",
        "bool",
        "float32",
    }


def test_saved_log_loads_with_np_load_as_documented(table_log, tmp_path):
    """np.load gives every key with its shape, the documented type, and the float32 rounding of each value."""
    _, _, log = table_log
    assert set(log) == set(LOG_KEYS)
    save_log(tmp_path / "log.npz", log)
    with np.load(tmp_path / "log.npz") as saved:
        assert sorted(saved.files) == sorted(LOG_KEYS)
        for key, full in log.items():
            value = saved[key]
            assert value.shape == full.shape and value.dtype == stored_dtype(key), key
            expected = full.astype(stored_dtype(key))
            assert np.array_equal(value, expected, equal_nan=value.dtype.kind == "f"), key
        assert np.array_equal(saved["t"], log["t"])  # exact sample times
        assert set(np.unique(saved["mode"])) <= {0, 1, 2} and saved["in_contact"].any()
        assert np.array_equal(saved["mode"], log["mode"]) and np.array_equal(
            saved["torque_clipped"], log["torque_clipped"] > 0.5
        )


def test_same_log_same_bytes_and_smaller_than_float64(table_log, tmp_path):
    """Saving twice gives the same bytes; the file is under 40 % of the float64 savez_compressed one."""
    _, _, log = table_log
    save_log(tmp_path / "a.npz", log)
    save_log(tmp_path / "b.npz", {key: value.copy() for key, value in log.items()})
    data = (tmp_path / "a.npz").read_bytes()
    assert data == (tmp_path / "b.npz").read_bytes()
    assert {info.compress_type for info in zipfile.ZipFile(io.BytesIO(data)).infolist()} == {zipfile.ZIP_LZMA}
    np.savez_compressed(tmp_path / "float64.npz", **log)
    assert len(data) < 0.4 * (tmp_path / "float64.npz").stat().st_size


def test_metrics_from_the_stored_log_agree(table_log, tmp_path):
    """The metrics are computed from the full-precision log; from the stored file they agree to float32 resolution."""
    scenario, built, log = table_log
    save_log(tmp_path / "log.npz", log)
    with np.load(tmp_path / "log.npz") as saved:
        stored = {key: saved[key] for key in saved.files}
    full = compute_metrics(log, scenario, built.surfaces, wall_time=1.0)
    assert_close(compute_metrics(stored, scenario, built.surfaces, wall_time=1.0), full, "metrics")


def assert_close(got, expected, path):
    """Same structure; numbers within float32 rounding of the signals (1e-3 relative, 2e-5 absolute)."""
    if isinstance(expected, dict):
        assert got.keys() == expected.keys(), path
        for key in expected:
            assert_close(got[key], expected[key], f"{path}.{key}")
    elif isinstance(expected, list):
        assert len(got) == len(expected), path
        for i, (a, b) in enumerate(zip(got, expected)):
            assert_close(a, b, f"{path}[{i}]")
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert got == pytest.approx(expected, rel=1e-3, abs=2e-5, nan_ok=True), path
    else:
        assert got == expected, path


def test_writer_matches_what_zipfile_writes_and_reads(table_log, tmp_path):
    """The fast-LZMA archive passes zipfile's CRC check, holds the members np.savez names, and is within 5 % of
    the size zipfile's own LZMA (preset 6) gives the same arrays."""
    from drake_hfp.run.log import stored_log
    from drake_hfp.run.log_file import write_npz

    arrays = stored_log(table_log[2])
    write_npz(tmp_path / "fast.npz", arrays)
    with zipfile.ZipFile(tmp_path / "fast.npz") as archive:
        assert archive.testzip() is None  # every member decompresses with its CRC
        assert archive.namelist() == [f"{key}.npy" for key in arrays]
        members = {(info.compress_type, info.date_time) for info in archive.infolist()}
        assert members == {(zipfile.ZIP_LZMA, (1980, 1, 1, 0, 0, 0))}
    with zipfile.ZipFile(tmp_path / "preset6.npz", "w", compression=zipfile.ZIP_LZMA) as archive:
        for key, array in arrays.items():
            with archive.open(f"{key}.npy", "w") as stream:
                np.lib.format.write_array(stream, array, allow_pickle=False)
    with np.load(tmp_path / "fast.npz") as fast, np.load(tmp_path / "preset6.npz") as reference:
        for key in arrays:
            assert np.array_equal(fast[key], reference[key], equal_nan=fast[key].dtype.kind == "f")
            assert fast[key].dtype == reference[key].dtype
    assert (tmp_path / "fast.npz").stat().st_size < 1.05 * (tmp_path / "preset6.npz").stat().st_size


def test_the_same_bytes_from_one_thread_or_several(table_log, tmp_path):
    """The members compressed one at a time or by a pool of threads give the same file, in the given order."""
    from drake_hfp.run.log import stored_log
    from drake_hfp.run.log_file import write_npz

    arrays = stored_log(table_log[2])
    write_npz(tmp_path / "one.npz", arrays, workers=1)
    write_npz(tmp_path / "three.npz", arrays, workers=3)
    assert (tmp_path / "one.npz").read_bytes() == (tmp_path / "three.npz").read_bytes()
    with zipfile.ZipFile(tmp_path / "three.npz") as archive:
        assert archive.namelist() == [f"{key}.npy" for key in arrays]
