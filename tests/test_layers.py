"""The packages' layers, held by import-linter's contracts ([tool.importlinter] in
pyproject.toml): gimball_env (the env) below agents (policies, evaluation, training) below
train.py, and no import cycle between the modules of either package. Imports inside
functions count: a lazy import of a higher layer is still a dependency on it."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
LINT = [sys.executable, "-c", "import sys; from importlinter.cli import lint_imports_command as c; sys.exit(c())"]


def _lint(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [*LINT, "--config", str(root / "pyproject.toml"), "--no-cache"],
        cwd=root,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(root), "PATH": ""},
    )


def test_the_layers_hold():
    out = _lint(REPO)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert out.stdout.count("KEPT") == 3


@pytest.mark.parametrize(
    "module, planted, broken",
    [
        (
            "gimball_env/slip_sweep/simulate.py",
            "    from agents.evaluate import make_policy\n",
            "gimball_env is not allowed to import agents",
        ),
        ("agents/protocol.py", "    from agents.evaluate import make_policy\n", "No cycles are allowed in agents"),
        ("agents/rollout.py", "    import train\n", "agents is not allowed to import train"),
    ],
)
def test_a_planted_import_breaks_its_contract(tmp_path, module, planted, broken):
    """The contracts catch the imports they forbid, lazy ones included: a copy of the
    packages with one planted inside a function fails with that contract's message."""
    for name in ("gimball_env", "agents"):
        shutil.copytree(
            REPO / name, tmp_path / name, ignore=shutil.ignore_patterns("*.zip", "*.pkl", "*.png", "__pycache__")
        )
    shutil.copy(REPO / "pyproject.toml", tmp_path)
    shutil.copy(REPO / "train.py", tmp_path)
    path = tmp_path / module
    path.write_text(path.read_text() + "\n\ndef _planted():\n" + planted)
    out = _lint(tmp_path)
    assert out.returncode != 0 and broken in out.stdout, out.stdout[-3000:]
