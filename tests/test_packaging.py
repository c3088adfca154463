"""Packaging: models/ and diagrams/ are shipped as drake_hfp.models and drake_hfp.diagrams.

The whole non-editable round trip (build the wheel, install it into a fresh virtual
environment, run `drake-hfp list`, `model-info` and a short `run` from another folder) is
`.ci/check_wheel`, run by `.ci/run`: it installs Drake again, which is too slow for the suite.
"""

import pathlib
import shutil
import subprocess
import sys
import tomllib
import zipfile

import pytest
from pydrake.multibody.parsing import PackageMap

from drake_hfp.common.resources import (
    DIAGRAMS_DIR,
    MODELS_DIR,
    PUMA560_URL,
    STUDIES_DIR,
    model_path,
    package_url_path,
    register_package,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]
SETUPTOOLS = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _python_packages(folder: pathlib.Path, name: str) -> set[str]:
    """Dotted names of folder and every subfolder with an __init__.py below it."""
    return {
        ".".join((name, *init.parent.relative_to(folder).parts))
        for init in folder.rglob("__init__.py")
        if "__pycache__" not in init.parts
    }


# Not part of a source tree: a wheel built from a copy without them is what a fresh clone builds
# (setuptools' build/ would put stale files into the wheel).
NOT_SOURCE = shutil.ignore_patterns(
    ".git", ".venv", ".ci-venv", "build", "dist", "runs", "sweeps", "*.egg-info", "__pycache__", ".pytest_cache"
)


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory) -> list[str]:
    """The file names in a wheel built from a clean copy of this checkout."""
    source = tmp_path_factory.mktemp("source") / "drake_hfp"
    shutil.copytree(ROOT, source, ignore=NOT_SOURCE, symlinks=True)
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(source)],
        check=True,
        capture_output=True,
    )
    (wheel,) = out.glob("drake_hfp-*.whl")
    return zipfile.ZipFile(wheel).namelist()


def test_every_package_is_listed():
    """pyproject.toml lists every Python package of drake_hfp/, models/ and diagrams/ (a new one must be added)."""
    found = (
        _python_packages(ROOT / "drake_hfp", "drake_hfp")
        | _python_packages(ROOT / "models", "drake_hfp.models")
        | _python_packages(ROOT / "diagrams", "drake_hfp.diagrams")
    )
    assert set(SETUPTOOLS["packages"]) == found
    assert SETUPTOOLS["package-dir"] == {"drake_hfp.models": "models", "drake_hfp.diagrams": "diagrams"}


def test_resources_are_the_checkout_folders():
    """In this (editable) install, the models and scenarios are the top-level folders of the checkout."""
    assert MODELS_DIR == ROOT / "models"
    assert DIAGRAMS_DIR == ROOT / "diagrams"
    assert STUDIES_DIR == ROOT / "diagrams" / "studies"
    assert not (ROOT / "drake_hfp" / "models").exists() and not (ROOT / "drake_hfp" / "diagrams").exists()


def test_package_url_resolves_as_drake_resolves_it():
    """package://drake_hfp/models/... names the same file for Drake's PackageMap and for package_url_path."""
    package_map = PackageMap.MakeEmpty()
    register_package(package_map)
    for url in (PUMA560_URL, "package://drake_hfp/models/surfaces/waves_200mm.stl"):
        resolved = pathlib.Path(package_map.ResolveUrl(url))
        assert resolved.is_file() and resolved == package_url_path(url)
    assert package_url_path(PUMA560_URL) == model_path("puma560/puma560.sdf")


@pytest.mark.parametrize(
    "url", ["package://drake_hfp/diagrams/parabola.yaml", "package://other/models/a.obj", "package://drake_hfp/"]
)
def test_package_url_outside_models_is_refused(url):
    """Only package://drake_hfp/models/... names a file of the package."""
    with pytest.raises(ValueError, match="only package://drake_hfp/models/"):
        package_url_path(url)


def test_wheel_ships_models_and_scenarios(wheel_names):
    """The wheel holds every model file, scenario and study inside drake_hfp/, the package.xml, and no bytecode."""
    names = set(wheel_names)
    shipped = [
        f"drake_hfp/models/{p.relative_to(MODELS_DIR).as_posix()}"
        for p in MODELS_DIR.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    ]
    shipped += [
        f"drake_hfp/diagrams/{p.relative_to(DIAGRAMS_DIR).as_posix()}"
        for p in DIAGRAMS_DIR.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    ]
    assert "drake_hfp/models/puma560/puma560.sdf" in shipped and "drake_hfp/diagrams/studies/noise.yaml" in shipped
    assert set(shipped) <= names, sorted(set(shipped) - names)
    assert {
        "drake_hfp/package.xml",
        "drake_hfp/diagrams/custom_diagram.py",
        "drake_hfp/surfaces/meshes.py",
        "drake_hfp/systems/controllers/tool_hybrid.py",
    } <= names
    assert not any("__pycache__" in name or name.endswith(".pyc") for name in names)
    assert not any(name.startswith(("models/", "diagrams/", "tests/", "tools/")) for name in names)


def test_license_and_citation_files():
    """LICENSE is the BSD-3-Clause text pyproject.toml names; CITATION.cff cites the thesis fully."""
    import yaml

    root = pathlib.Path(__file__).resolve().parent.parent
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    assert project["license"] == "BSD-3-Clause"
    assert (root / "LICENSE").read_text().startswith("BSD 3-Clause License")
    citation = yaml.safe_load((root / "CITATION.cff").read_text(encoding="utf-8"))
    thesis = citation["preferred-citation"]
    assert citation["cff-version"] == "1.2.0" and citation["license"] == project["license"]
    assert thesis["title"] == "Hybrid force/position control in the robot tool space"
    assert thesis["authors"] == [{"family-names": "Goradia", "given-names": "Amit Yogesh"}]
    assert thesis["year"] == 2001 and "Michigan State University" in thesis["institution"]["name"]
