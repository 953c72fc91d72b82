"""The import contract of pyproject.toml ([tool.importlinter]): the layers of the package in one
direction, ``crash_env.core`` importing nothing of the package outside itself and nothing heavier
than numpy and numba, ``config`` and ``design`` importing no model; the baselines of ``agents/``
in one direction over the package, which imports none of them; and no import cycle between any
two modules of either. import-linter comes with the [test] extra; CI must run these checks."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
missing = pytest.mark.skipif(
    not os.environ.get("CI") and subprocess.run([sys.executable, "-c", "import importlinter"]).returncode != 0,
    reason="import-linter not installed (pip install -e '.[test]'); CI runs this check")


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


@missing
def test_import_contract_is_kept():
    code = ("import sys; from importlinter.cli import lint_imports; "
            "sys.exit(lint_imports(config_filename='pyproject.toml', no_cache=True, no_logo=True))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=_env(), capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout


def test_core_contract_names_every_other_top_level_module():
    """A new top-level module must join the core contract's forbidden list (else core could import it)."""
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    (core,) = [c for c in contracts if c["id"] == "core"]
    pkg = ROOT / "src" / "crash_env"
    tops = {f"crash_env.{p.stem}" for p in pkg.glob("*.py") if p.stem != "__init__"}
    tops |= {f"crash_env.{p.parent.name}" for p in pkg.glob("*/__init__.py")}
    assert set(core["forbidden_modules"]) == tops - {"crash_env.core"}


def test_agents_contract_names_every_agents_module():
    """A new module of agents/ must take its place in the agents layers (else it could import anything)."""
    contracts = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
    (agents,) = [c for c in contracts if c["id"] == "agents"]
    named = {m.strip() for layer in agents["layers"] for m in layer.split("|")}
    assert named == {p.stem for p in (ROOT / "agents").glob("*.py") if p.stem != "__init__"}


@missing
def test_no_import_cycle_between_any_two_modules():
    code = (
        "import grimp\n"
        "g = grimp.build_graph('crash_env', 'agents')\n"
        "bad = sorted({tuple(sorted((m, i))) for m in g.modules for i in g.find_modules_directly_imported_by(m)\n"
        "              if g.find_shortest_chain(importer=i, imported=m) is not None})\n"
        "print(bad)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=_env(), capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]", f"import cycles through these direct imports: {out.stdout}"
