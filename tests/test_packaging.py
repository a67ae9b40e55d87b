"""What a user installs and cites: console scripts, the citation file, the license."""

import json
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent


def test_citation_cff_is_valid_against_the_format_schema():
    import jsonschema

    schema = json.loads((ROOT / "tests" / "data" / "citation_cff_1.2.0_schema.json").read_text())
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    jsonschema.validate(cff, schema)  # raises on any violation
    paper = cff["references"][0]
    assert paper["authors"][0]["family-names"] == "Ylikorpi" and "doi" not in paper  # no invented DOI
    assert cff["license"] == "MIT" and "MIT License" in (ROOT / "LICENSE").read_text()


@pytest.mark.parametrize(
    "script", ["gimball-train", "gimball-evaluate", "gimball-sweep", "gimball-validate", "gimball-enjoy"]
)
def test_console_scripts_are_installed_and_answer_help(script):
    exe = shutil.which(script)
    if exe is None:
        pytest.skip(f"{script} not on PATH: the package is not installed in this environment")
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "usage:" in out.stdout


@pytest.mark.slow  # (subprocess CLIs: see docs/testing.md: the tiers)
def test_console_scripts_exit_0_after_real_work(tmp_path):
    """A console script's exit status is its main's outcome, not its return value (a run
    folder or table rows passed to sys.exit would print them and exit 1)."""
    runs = [
        ["gimball-evaluate", "--policy", "zero", "--episodes", "1", "--env-kwargs", "max_episode_steps=5"],
        [
            "gimball-enjoy",
            "model-based",
            "--still",
            str(tmp_path / "x.png"),
            "--size",
            "64",
            "64",
            "--env-kwargs",
            "max_episode_steps=4",
        ],
        [
            "gimball-sweep",
            "--mu",
            "0.5",
            "--contact",
            "point",
            "--manoeuvre",
            "circle",
            "--duration",
            "0.5",
            "--out",
            str(tmp_path / "sweep"),
            "--no-plots",
            "--no-progress",
            "--backend",
            "rollout",
        ],
    ]
    for argv in runs:
        if shutil.which(argv[0]) is None:
            pytest.skip(f"{argv[0]} not on PATH: the package is not installed in this environment")
        out = subprocess.run(
            argv, capture_output=True, text=True, timeout=300, env={**__import__("os").environ, "MUJOCO_GL": "egl"}
        )
        assert out.returncode == 0, (argv, out.stderr[-2000:])
