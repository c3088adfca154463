"""Where the package's model files and named scenarios are, for installed and editable packages alike.

The repository's top-level folders ``models/`` and ``diagrams/`` are shipped as the
subpackages ``drake_hfp.models`` and ``drake_hfp.diagrams`` (a setuptools ``package-dir``
mapping, see ``pyproject.toml``): in a wheel they sit inside the ``drake_hfp`` folder, in
an editable install they stay where they are in the checkout. :mod:`importlib.resources`
finds them in both cases. Drake finds the model files through the URI
``package://drake_hfp/models/...`` once :func:`register_package` has added the package
to a :class:`pydrake.multibody.parsing.PackageMap`.
"""

from __future__ import annotations

import importlib.resources
import pathlib

from drake_hfp.common.errors import ModelError

PACKAGE_NAME = "drake_hfp"
PACKAGE_DIR = pathlib.Path(__file__).resolve().parents[1]
PACKAGE_URL_PREFIX = f"package://{PACKAGE_NAME}/"
PUMA560_URL = f"{PACKAGE_URL_PREFIX}models/puma560/puma560.sdf"


def _resource_dir(subpackage: str) -> pathlib.Path:
    """The folder of ``drake_hfp.<subpackage>`` on disk (``models`` or ``diagrams``).

    When ``drake_hfp`` is imported from a source checkout that is not installed (or that
    shadows the installed package, as ``python -m`` from the checkout does), the subpackage
    is not importable; it is then the checkout's top-level folder, as ``pyproject.toml``
    maps it.
    """
    try:
        folder = importlib.resources.files(f"{PACKAGE_NAME}.{subpackage}")
    except ModuleNotFoundError:
        checkout = PACKAGE_DIR.parent / subpackage
        if (checkout / "__init__.py").is_file():
            return checkout
        raise ModelError(
            f"{PACKAGE_NAME}.{subpackage} is not installed; reinstall drake_hfp (pip install -e . in a checkout)"
        ) from None
    path = pathlib.Path(str(folder))
    if not path.is_dir():
        raise ModelError(f"{PACKAGE_NAME}.{subpackage} is not a folder on disk ({folder}); install drake_hfp unzipped")
    return path


MODELS_DIR = _resource_dir("models")
"""``models/``: ``puma560/`` (the robot) and ``surfaces/`` (example meshes)."""
DIAGRAMS_DIR = _resource_dir("diagrams")
"""``diagrams/``: the named scenarios ``NAME.yaml`` and ``custom_diagram.py``."""
STUDIES_DIR = DIAGRAMS_DIR / "studies"
"""``diagrams/studies/``: the named sweeps ``NAME.yaml``."""


def model_path(relative: str) -> pathlib.Path:
    """Absolute path of a file under ``models/``.

    Args:
        relative: path below ``models/``, e.g. ``"puma560/puma560.sdf"``.

    Raises:
        ModelError: the file is not there (a broken install).
    """
    path = MODELS_DIR / relative
    if not path.is_file():
        raise ModelError(f"model file {path} is missing; reinstall drake_hfp")
    return path


def package_url_path(url: str) -> pathlib.Path:
    """The file a ``package://drake_hfp/models/...`` URL names, as Drake's PackageMap resolves it.

    Args:
        url: a URL that starts with ``package://drake_hfp/``.

    Returns:
        The path (not checked for existence).

    Raises:
        ValueError: the URL is not ``package://drake_hfp/models/...``.
    """
    relative = pathlib.PurePosixPath(url.removeprefix(PACKAGE_URL_PREFIX))
    if not url.startswith(PACKAGE_URL_PREFIX) or relative.parts[:1] != ("models",):
        raise ValueError(f"{url!r}: only {PACKAGE_URL_PREFIX}models/... URLs name files of {PACKAGE_NAME}")
    return MODELS_DIR.joinpath(*relative.parts[1:])


def register_package(package_map) -> None:
    """Adds ``drake_hfp`` to a Drake PackageMap (no-op when already there).

    The package's root is the folder that holds ``models/``: the installed ``drake_hfp``
    folder, or the checkout in an editable install. ``package://drake_hfp/models/X`` is
    then ``MODELS_DIR / X`` in both.
    """
    if not package_map.Contains(PACKAGE_NAME):
        package_map.Add(PACKAGE_NAME, str(MODELS_DIR.parent))


def find_named_yaml(
    name_or_path, folder: pathlib.Path, what: str, known_as: str, error: type[Exception]
) -> pathlib.Path:
    """A YAML file by path (``*.yaml``/``*.yml``) or by name in ``folder``; ``error`` lists the known names.

    Args:
        name_or_path: a file path, or a name NAME for ``folder/NAME.yaml``.
        folder: where named files live.
        what: the kind of file in messages ("scenario", "sweep").
        known_as: what the named files are called in the message ("scenarios", "studies").
        error: the exception class raised.
    """
    path = pathlib.Path(name_or_path)
    if path.suffix in (".yaml", ".yml"):
        if not path.is_file():
            raise error(f"{what} file {path} not found")
        return path
    candidate = folder / f"{name_or_path}.yaml"
    if candidate.is_file():
        return candidate
    known = ", ".join(sorted(p.stem for p in folder.glob("*.yaml")))
    raise error(f"unknown {what} {name_or_path!r}; known {known_as}: {known}")
