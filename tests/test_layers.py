"""Layering is a test: the import-linter contracts of pyproject.toml hold for hapticsim.

The contracts (``[tool.importlinter]``): dependencies point down only (cli > commands >
systems > bench | tuning > controllers | human > prediction | sensing > plant, recording,
...), the systems do not import each other, and no package has an import cycle. A second
test proves the checker can fail: a throwaway package with a forbidden import, checked
against contracts of the same three kinds, must be reported broken.

import-linter comes with the ``test`` extra (pinned in constraints.txt); each check runs
it in a fresh interpreter, so nothing this test process imported counts.
"""

from __future__ import annotations

import importlib.util
import os
import pkgutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

import hapticsim

def _require_linter() -> None:
    """import-linter is part of the test extra: its absence is a broken setup, not a skip."""
    if importlib.util.find_spec("importlinter") is None:
        pytest.fail("import-linter is missing: scripts/setup.sh test (pip install -c constraints.txt -e .[test])")


needs_linter = pytest.mark.usefixtures("_linter")


@pytest.fixture
def _linter() -> None:
    _require_linter()

ROOT = Path(__file__).resolve().parents[1]
_LINT = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"


def lint_imports(config: Path, python_path: Path) -> subprocess.CompletedProcess:
    """`lint-imports --config CONFIG` with `python_path` first on the path, uncached."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(python_path), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-c", _LINT, "--config", str(config), "--no-cache"],
                          capture_output=True, text=True, timeout=120, env=env, cwd=config.parent)


@needs_linter
def test_hapticsim_keeps_its_import_contracts():
    result = lint_imports(ROOT / "pyproject.toml", ROOT / "src")
    report = result.stdout + result.stderr
    assert "Contracts: 3 kept, 0 broken." in report, report
    assert result.returncode == 0, report


def test_every_module_of_the_package_root_sits_in_a_layer():
    """A new top-level module or package (a replay backend, hw/) must be given a layer, or
    the layers contract would not constrain it at all."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (layers,) = [c["layers"] for c in config["contracts"] if c["type"] == "layers"]
    names = [name.strip() for layer in layers for name in layer.replace(":", "|").split("|")]
    optional = {name[1:-1] for name in names if name.startswith("(") and name.endswith(")")}
    layered = {name for name in names if not name.startswith("(")} | optional
    modules = {f"hapticsim.{m.name}" for m in pkgutil.iter_modules(hapticsim.__path__)}
    assert modules - layered == set(), "place these in the layers contract of pyproject.toml"
    assert layered - optional - modules == set(), "the layers contract names modules that do not exist"


def _package(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


_CONTRACTS = """
[tool.importlinter]
root_package = "toy"

[[tool.importlinter.contracts]]
id = "layers"
name = "layers"
type = "layers"
layers = ["toy.high", "toy.low"]

[[tool.importlinter.contracts]]
id = "independent"
name = "independent"
type = "independence"
modules = ["toy.high.a", "toy.high.b"]

[[tool.importlinter.contracts]]
id = "no-cycles"
name = "no cycles"
type = "acyclic_siblings"
ancestors = ["toy"]
"""


@needs_linter
@pytest.mark.parametrize("forbidden, broken", [
    ({"toy/low/__init__.py": "from toy.high import a\n"}, ("layers", "no cycles")),
    ({"toy/high/a.py": "from toy.high import b\n", "toy/high/b.py": "from toy.high import a\n"},
     ("independent", "no cycles")),
])
def test_a_forbidden_import_breaks_the_same_kinds_of_contract(tmp_path, forbidden, broken):
    clean = {"toy/__init__.py": "", "toy/high/__init__.py": "", "toy/high/a.py": "from toy import low\n",
             "toy/high/b.py": "from toy.low import x\n", "toy/low/__init__.py": "", "toy/low/x.py": "X = 1\n"}
    config = tmp_path / "pyproject.toml"
    config.write_text(_CONTRACTS)
    _package(tmp_path, clean)
    kept = lint_imports(config, tmp_path)
    assert kept.returncode == 0 and "Contracts: 3 kept, 0 broken." in kept.stdout, kept.stdout + kept.stderr
    _package(tmp_path, forbidden)
    result = lint_imports(config, tmp_path)
    assert result.returncode != 0, result.stdout
    assert f"Contracts: {3 - len(broken)} kept, {len(broken)} broken." in result.stdout, result.stdout
    for name in broken:
        assert f"{name} BROKEN" in result.stdout, result.stdout
