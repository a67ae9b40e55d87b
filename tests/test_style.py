"""The formatter and the linter hold over the tree (pyproject.toml's [tool.ruff]): a change that
is not formatted, or that leaves an unused import or an undefined name, fails here, in the fast
tier, before review. The version is pinned in the dev extra: another ruff may format otherwise."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _ruff(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ruff", *args], cwd=REPO, capture_output=True, text=True)


def test_the_tree_is_formatted():
    out = _ruff("format", "--check", ".")
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_linter_passes():
    out = _ruff("check", ".")
    assert out.returncode == 0, out.stdout + out.stderr
