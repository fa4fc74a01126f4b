"""The floor plan as a contract (docs/architecture.md): layers, no cycles, small modules.

The layers and the ban on cycles are import-linter contracts declared once, in
pyproject.toml ([tool.importlinter]); these tests run them over the import graph of the
installed source (every import, the ones inside functions included).
"""

from __future__ import annotations

from pathlib import Path

import grimp
import pytest
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "eea"
MAX_LINES = 400


def test_the_layer_and_cycle_contracts_are_kept(capsys: pytest.CaptureFixture[str]) -> None:
    code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "2 kept, 0 broken" in out


def test_no_module_imports_the_public_facade() -> None:
    # eea/__init__.py re-exports the public API from the layers; a layer importing it would
    # depend on every layer the facade names, hidden from the layers contract.
    graph = grimp.build_graph("eea")
    importers = graph.find_modules_that_directly_import("eea")
    assert importers == set(), importers


def test_every_layer_says_what_it_may_import() -> None:
    for package in sorted(p for p in SRC.iterdir() if (p / "__init__.py").exists()):
        doc = (package / "__init__.py").read_text()
        assert "import" in doc.split('"""')[1], f"{package.name}/__init__.py: no rule"


def test_no_module_is_over_400_lines() -> None:
    long = {
        str(p.relative_to(SRC)): n
        for p in SRC.rglob("*.py")
        if (n := len(p.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}


def test_the_top_of_the_package_holds_only_layers() -> None:
    entries = {p.name for p in SRC.iterdir() if p.name != "__pycache__" and not p.suffix == ".so"}
    layers = {"cli", "outputs", "study", "runs", "cycle", "config", "search", "rollout", "robot"}
    assert entries == layers | {"__init__.py", "__main__.py", "errors.py", "version.py", "py.typed"}
