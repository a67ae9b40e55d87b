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


@pytest.mark.parametrize("script", ["gimball-train", "gimball-evaluate", "gimball-sweep", "gimball-validate", "gimball-enjoy"])
def test_console_scripts_are_installed_and_answer_help(script):
    exe = shutil.which(script)
    if exe is None:
        pytest.skip(f"{script} not on PATH: the package is not installed in this environment")
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "usage:" in out.stdout
