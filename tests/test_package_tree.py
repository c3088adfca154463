"""The package tree is the architecture: its rules, checked on the source (docs/layout.md).

* at most 4 modules sit directly in drake_hfp/;
* every module under drake_hfp/systems/ defines a Drake System;
* no module of the package is over 600 lines;
* no module imports another module's private names, and no package re-exports (every __init__ is a
  docstring);
* the import-linter contracts of pyproject.toml hold, and the package has no import cycle.
"""

import ast
import importlib
import inspect
import pathlib
import subprocess
import sys

import grimp
from pydrake.systems.framework import Diagram, LeafSystem

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "drake_hfp"
MODULES = sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _module_name(path: pathlib.Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")


def _imports(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and node.module.startswith("drake_hfp"):
            yield node


def test_at_most_four_modules_at_the_top():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(top) <= 4, top


def test_every_systems_module_defines_a_system():
    """A class defined in the module itself that is a LeafSystem or a Diagram."""
    missing = []
    for path in MODULES:
        if "systems" not in path.relative_to(PACKAGE).parts or path.name == "__init__.py":
            continue
        module = importlib.import_module(_module_name(path))
        systems = [
            cls
            for _, cls in inspect.getmembers(module, inspect.isclass)
            if cls.__module__ == module.__name__ and issubclass(cls, (LeafSystem, Diagram))
        ]
        if not systems:
            missing.append(module.__name__)
    assert missing == []


def test_no_module_over_600_lines():
    long = {_module_name(p): n for p in MODULES if (n := len(p.read_text(encoding="utf-8").splitlines())) > 600}
    assert long == {}


def test_no_private_names_across_modules():
    found = [
        f"{_module_name(path)}: from {node.module} import {alias.name}"
        for path in MODULES
        for node in _imports(ast.parse(path.read_text(encoding="utf-8")))
        for alias in node.names
        if alias.name.startswith("_") and not alias.name.endswith("__") and node.module != _module_name(path)
    ]
    assert found == []


def test_packages_do_not_re_export():
    """Every __init__.py is its package's docstring alone: names are imported from the module that defines them."""
    busy = []
    for path in PACKAGE.rglob("__init__.py"):
        body = ast.parse(path.read_text(encoding="utf-8")).body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]
        if [node for node in body if not (isinstance(node, ast.Assign) and node.targets[0].id == "__version__")]:
            busy.append(_module_name(path))
    assert busy == []


def test_no_import_cycles():
    """The module import graph (imports anywhere in a module, as import-linter counts them) is acyclic."""
    graph = grimp.build_graph("drake_hfp", include_external_packages=False)
    cycles = []
    for module in sorted(graph.modules):
        for imported in graph.find_modules_directly_imported_by(module):
            if imported != module and graph.chain_exists(importer=imported, imported=module):
                cycles.append(f"{module} <-> {imported}")
    assert cycles == []


def test_import_linter_contracts_hold():
    lint = pathlib.Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
