"""The tables the docs quote are the stored output of the scripts that measured them."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("doc, result", [
    ("docs/environment.md", "benchmarks/results/env_step.md"),
    ("docs/slip_sweep.md", "benchmarks/results/sweep_backends.md"),
    ("docs/testing.md", None),
])  # fmt: skip
def test_docs_tables_are_the_scripts_output(doc, result):
    text = (ROOT / doc).read_text()
    if result is None:  # the mutation scores: each row's numbers from the two stored tables
        after = (ROOT / "benchmarks/results/mutation.md").read_text()
        before = (ROOT / "benchmarks/results/mutation_before.md").read_text()
        for module in ("contact", "analytic", "paths", "env"):
            row_a = next(r for r in after.splitlines() if r.startswith(f"| {module} "))
            row_b = next(r for r in before.splitlines() if r.startswith(f"| {module} "))
            score_a, score_b = row_a.split("|")[6].strip(), row_b.split("|")[6].strip()
            quoted = next(r for r in text.splitlines() if r.startswith(f"| `{module}.py`"))
            assert f"| {score_b} | {score_a} |" in quoted, (module, quoted)
        return
    rows = [r for r in (ROOT / result).read_text().splitlines() if r.startswith("| ") and "---" not in r]
    body = [r for r in rows if not r.startswith("| env |") and not r.startswith("| backend |")]
    assert body
    for r in body:
        assert r in text, (doc, r)
