"""The tables the docs quote are the stored output of the scripts that measured them."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    "doc, result",
    [
        ("docs/environment.md", "benchmarks/results/env_step.md"),
        ("docs/environment.md", "benchmarks/results/profile_step.md"),
        ("docs/slip_sweep.md", "benchmarks/results/sweep_backends.md"),
        ("docs/protocol.md", "benchmarks/results/reward_order.md"),
        ("docs/testing.md", None),
    ],
)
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
    body = [r for r in rows if not r.startswith(("| env |", "| backend |", "| N |", "| behaviour |"))]
    assert body
    for r in body:
        assert r in text, (doc, r)


def _cell(result: str, row_start: str, column: int) -> str:
    row = next(r for r in (ROOT / result).read_text().splitlines() if r.startswith(row_start))
    return row.split("|")[column].strip()


def test_the_speed_figures_quoted_are_the_stored_outputs():
    """README's and docs/environment.md's speed figures are the benchmark scripts' stored outputs."""
    readme, env_doc = (ROOT / "README.md").read_text(), (ROOT / "docs/environment.md").read_text()
    vs_dummy = _cell("benchmarks/results/vector_env.md", "| batched SB3 env / DummyVecEnv", 3)  # N = 64
    vs_raw = _cell("benchmarks/results/vector_env.md", "| batched SB3 env / raw physics", 3)
    ppo = (ROOT / "benchmarks/results/ppo_throughput.md").read_text().split("**")[1]  # "1.68x"
    threads = _cell("benchmarks/results/batch_physics.md", "| 64 |", 6)
    single = f"{float(_cell('benchmarks/results/env_step.md', '| GimBall-v0 |', 6)):.2f}"
    for doc in (readme, env_doc):
        assert f"**{vs_dummy}×**" in doc and f"**{ppo.rstrip('x')}×**" in doc
        assert f"{single}×" in doc and f"{threads}×" in doc
    share = _cell("benchmarks/results/vector_env.md", "| share of the batched SB3 env's step time in Batch.step", 3)
    assert f"| {share} | a share: the env's own Python is the other {100 - round(100 * float(share))} %" in readme
    assert f"**{vs_raw}**" in env_doc


def test_the_ice_sweep_agreement_quoted_is_the_stored_report():
    """docs/slip_sweep.md quotes how many ice cells agree: docs/slip_sweep_ice/report.md's own count,
    and that report's table has a "yes" in every row it counts."""
    report = (ROOT / "docs/slip_sweep_ice/report.md").read_text()
    line = next(r for r in report.splitlines() if "ice cells agree with the prediction" in r)
    count = line.split(" ice cells")[0]  # "30 of 30"
    assert f"**{count} ice cells" in (ROOT / "docs/slip_sweep.md").read_text()
    rows = [r for r in report.splitlines() if r.startswith("| ice_")]
    n_yes = sum(r.rstrip(" |").endswith("yes") for r in rows)
    assert count == f"{n_yes} of {len(rows)}"


def _results_rows() -> dict:
    """The results page's held-out rows (agents.report's, rendered from agents/RESULTS.json) by
    (policy, contact, mu): its cells, stripped."""
    rows, section = {}, None
    page = (ROOT / "benchmarks/results/baselines/RESULTS.md").read_text()
    for line in page[page.index("## The shipped agents on held-out seeds") :].splitlines():
        if line.startswith("### "):
            section = line[4:].strip()
        elif section and line.startswith("| ") and not line.startswith("| contact"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[(section, cells[0], cells[1])] = cells
    return rows


def test_the_fast_task_table_in_baselines_md_quotes_results_md():
    """docs/baselines.md's fast-task table (each friction-robust policy and the model-based
    controller at 1 m/s) quotes the results page's held-out rows, which agents.report measures: cross-track,
    speed, speed on tight bends, slip, time slipping and early ends, row by row."""
    rows, doc = _results_rows(), (ROOT / "docs/baselines.md").read_text()
    fast = "model-based (task: {'max_curvature': 1.0, 'slip_weight': 30, 'target_speed': 1.0})"
    table = doc.split("| policy | contact, μ | cross-track mean / max (cm) | speed (m/s) | speed on tight bends")[1]
    quoted = [r for r in table.split("\n\n")[0].splitlines() if r.startswith("| `")]
    assert len(quoted) >= 10
    for r in quoted:
        name, where = (c.strip() for c in r.strip("|").split("|")[:2])
        contact, mu = where.split(", ")
        c = rows[(fast if name == "`model-based`" else name.strip("`"), contact, mu)]
        assert r == f"| {name} | {where} | {c[4]} | {c[6]} | {c[7].split(' ')[0]} | {c[8]} | {c[9]} | {c[10]} / 10 |"


def test_the_test_times_quoted_are_the_stored_measurement():
    """README's and docs/testing.md's times of the two test tiers are benchmarks/test_times.py's
    stored output (benchmarks/results/test_times.md)."""
    readme, testing = (ROOT / "README.md").read_text(), (ROOT / "docs/testing.md").read_text()
    for tier in ("fast tier", "whole suite"):
        passed, wall = (
            _cell("benchmarks/results/test_times.md", f"| {tier} |", 3),
            _cell("benchmarks/results/test_times.md", f"| {tier} |", 4),
        )
        for doc in (readme, testing):
            assert f"{passed} tests in {wall} s" in doc, (tier, passed, wall)


def test_the_observation_counts_and_the_path_growth_quoted_are_the_codes():
    """The README and docs/environment.md quote the observation's length with and without its
    optional entries, and how the path grows: each against the code's own numbers."""
    import re

    from gimball_env.observables import FLOOR_AHEAD_NAMES, observation_names
    from gimball_env.tracking import PATH_GROWTH, START_PATH_LENGTH
    from gimball_env.task import TaskParams

    base = len(observation_names(TaskParams()))
    told = len(observation_names(TaskParams(observe_friction=True)))
    ahead = len(observation_names(TaskParams(observe_floor_ahead=True))) - base
    assert ahead == len(FLOOR_AHEAD_NAMES)
    readme, env_doc = (ROOT / "README.md").read_text(), (ROOT / "docs/environment.md").read_text()
    said = f"{base} egocentric observations\n({told} with `observe_friction=True`, {ahead} more with `observe_floor_ahead=True`)"
    assert said in readme
    assert (
        f"`Box(-inf, inf, ({base},), float64)`, egocentric ({told} with `observe_friction=True`, {ahead} more"
        in env_doc
    )
    growth = re.search(
        r"it starts ([0-9.]+) m beyond its growth margin.*?grows by a factor of ([0-9.]+)", env_doc, re.S
    )
    assert growth and (float(growth.group(1)), float(growth.group(2))) == (START_PATH_LENGTH, PATH_GROWTH)


def test_the_readme_layout_names_every_module():
    """A newcomer finds every module from the README's Layout: each .py of gimball_env/, its
    slip_sweep/ and agents/ (their __init__ and __main__ aside) is named there."""
    text = (ROOT / "README.md").read_text()
    layout = text[text.index("## Layout") :]
    layout = layout[: layout.index("```", layout.index("```") + 3)]
    missing = [
        str(p.relative_to(ROOT))
        for folder in ("gimball_env", "gimball_env/slip_sweep", "agents")
        for p in sorted((ROOT / folder).glob("*.py"))
        if p.name not in ("__init__.py", "__main__.py") and p.name not in layout
    ]
    assert not missing, missing


def test_the_cost_search_quoted_in_training_md_is_its_stored_result():
    """docs/training.md's cost-search table is benchmarks/results/baselines/tuning/fast_v3_told_cost.yml:
    every trial's knobs, validation success and CPU seconds, and the pick named as the entry."""
    import yaml

    saved = yaml.safe_load((ROOT / "benchmarks/results/baselines/tuning/fast_v3_told_cost.yml").read_text())
    text = (ROOT / "docs/training.md").read_text()
    table = text[text.index("<!-- cost search:") : text.index("<!-- cost search end -->")]
    rows = [r for r in table.splitlines() if r.startswith("| ") and r[2].isdigit()]
    assert len(rows) == len(saved["trials"])
    for row, t in zip(rows, saved["trials"]):
        cells = [c.strip() for c in row.strip("|").split("|")]
        p = t["params"]
        assert cells[0].split()[0] == str(t["number"])
        assert cells[1:5] == [
            f"{p['n_envs']} × {p['n_steps']}",
            str(p["batch_size"]),
            str(p["n_epochs"]),
            f"{p['learning_rate']:.1e}",
        ]
        assert cells[5] == f"{100 * t['success']:.1f} %" and cells[6] == f"{t['cpu_seconds']:.0f}"
    assert saved["best"]["number"] == 0 and "the search's pick is the entry itself" in text


def test_the_learner_cost_table_in_training_md_is_the_stored_benchmark():
    """docs/training.md's learner table is benchmarks/results/learners.md's, row for row, and that
    file is what benchmarks/learners.py renders from its stored per-run results (the JSON): a
    number typed into either by hand, or a result re-measured without re-rendering, fails here."""
    import importlib.util
    import json
    from types import SimpleNamespace

    spec = importlib.util.spec_from_file_location("learners", ROOT / "benchmarks" / "learners.py")
    learners = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(learners)
    table = lambda text: [r for r in text.splitlines() if r.startswith("|")]  # noqa: E731
    text = (ROOT / "docs/training.md").read_text()
    quotes = text.split("<!-- learners: ")[1:]
    assert [q.split(" -->")[0] for q in quotes] == [
        "benchmarks/results/learners.md",
        "benchmarks/results/learners_wide.md",
    ]
    for quote in quotes:
        md = ROOT / quote.split(" -->")[0]
        stored = md.read_text()
        results = json.loads(md.with_suffix(".json").read_text())
        rendered = learners.render(results, SimpleNamespace(workers=2))
        assert table(rendered) == table(stored), md
        assert table(quote[: quote.index("<!-- learners end -->")]) == table(stored), md


def test_the_eval_set_pilot_quoted_in_training_md_is_its_stored_output():
    """docs/training.md quotes benchmarks/results/eval_set_size.md's rho lines, task by task, and
    those are what benchmarks/eval_set_size.py renders from its stored returns and the records."""
    import importlib.util
    import json

    spec = importlib.util.spec_from_file_location("eval_set_size", ROOT / "benchmarks" / "eval_set_size.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    stored = (ROOT / "benchmarks/results/eval_set_size.md").read_text()
    results = json.loads((ROOT / "benchmarks/results/eval_set_size.json").read_text())
    assert mod.render(results, 60) == stored
    for task, rows in results.items():  # the successes are the records' (not typed in)
        assert [r["success"] for r in rows] == [s for _, _, s in mod.policies(task)], task
    rho = [
        line.removeprefix("Spearman's ρ: ").rstrip(".") for line in stored.splitlines() if line.startswith("Spearman")
    ]
    text = (ROOT / "docs/training.md").read_text()
    quoted = text[text.index("<!-- eval_set_size -->") + 22 : text.index("<!-- /eval_set_size -->")]
    assert quoted == f"{rho[0]} on GimBallFast-v3 and {rho[1]} on GimBallIce-v3"
