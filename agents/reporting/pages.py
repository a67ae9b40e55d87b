"""The pipeline's pages, rendered from the records alone: the ladder and gap tables, wall times, curves.

Part of the baselines pipeline (agents/pipeline/__init__.py says what each part does).
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from agents.runs import repo_relative
from gimball_env.files import atomic_write_text
from agents.pipeline.jobs import jobs_of
from agents.pipeline.manifest import Baseline, Manifest
from agents.pipeline.store import baseline_records


def render(m: Manifest) -> dict:
    """{path: text} of every page the manifest's records give: the protocol page and the ladder
    table in its docs page (between its markers). Baselines without a record yet are listed
    as such."""
    from agents.reporting.tables import document, merge

    have, missing = [], []
    for b in m.baselines:
        recs = baseline_records(m, b)
        if recs:
            have.append((b.label, merge(recs, b.label) if len(recs) > 1 else recs[0]))
        else:
            missing.append(b.label)
    intro = [m.intro] if m.intro else []
    if missing:
        intro.append("Not yet recorded: " + "; ".join(missing) + ".")
    figures = [
        b
        for b in m.baselines
        if b.trained
        and any((j.results_dir(m) / "evaluations.npz").is_file() for j in jobs_of(m, [b.name]) if j.baseline is b)
    ]
    if figures:
        intro.append(
            "Learning curves (the training-time evaluations, one line per seed): "
            + ", ".join(f"[{b.name}]({_link(m, m.results / f'curves_{b.name}.png')})" for b in figures)
            + "."
        )
    pages = {}
    if m.page is not None:
        page = document(have, m.title, intro) if have else f"# {m.title}\n\nNothing recorded yet.\n"
        parts = gaps_table(m) + robots_table(m) + tuning_section(m) + wall_times(m) + folded(m)
        pages[m.page] = page + "\n".join(parts) + "\n"
    for ladder in m.ladder:  # each ladder table into its pages
        block = "\n".join(ladder_table(m, ladder["rungs"]))
        for name in [ladder["page"]] if isinstance(ladder["page"], str) else ladder["page"]:
            page = (m.path.parent / name).resolve()
            text = pages[page] if page in pages else page.read_text() if page.exists() else ""
            pages[page] = _with_block(text, block)
    from agents.reporting.agent_readme import manifest_agents, manifest_readme

    for agent in manifest_agents(m.path):  # the agents shipped from this manifest: their READMEs from the records
        pages[agent / "README.md"] = manifest_readme(agent)
    return pages


def folded(m: Manifest) -> list[str]:
    """The earlier results the manifest's ``fold`` names, as the page's last sections: the shipped
    agents' protocol records from before the pipeline (a records manifest, agents.protocol_results'
    format; its headings one level down) and agents.report's held-out evaluation (RESULTS.json)."""
    import json

    out = []
    if m.protocol_records is not None:
        from agents.reporting.tables import render_manifest

        lines = render_manifest(m.protocol_records).splitlines()
        out += [
            "## Earlier records: the shipped agents on the held-out test protocol",
            "",
            f"From the records that [{m.protocol_records.name}]({_link(m, m.protocol_records)}) lists (made "
            "before this pipeline, by `python -m agents.evaluate --protocol test --json`).",
            *("#" + line if line.startswith("## ") or line.startswith("### ") else line for line in lines[1:]),
        ]
    if m.held_out is not None:
        data = json.loads(m.held_out.read_text())
        out += held_out_sections(data, m.held_out.parent, lambda p: _link(m, p))
    return out


def trained_line(folder: Path) -> str:
    """How a shipped agent was trained, from its config.yml and train_summary.yml ("" if it has none)."""
    if not (folder / "config.yml").is_file() or not (folder / "train_summary.yml").is_file():
        return ""
    cfg = yaml.safe_load((folder / "config.yml").read_text())
    summ = yaml.safe_load((folder / "train_summary.yml").read_text())
    return (
        f"\n\nTrained with `{cfg['command']}` (env kwargs {cfg['env_kwargs'] or 'defaults'}): "
        f"{summ['timesteps']} steps in {summ['wall_seconds'] / 60:.1f} min on 2 CPU cores."
    )


def held_out_sections(data: dict, root: Path, link) -> list[str]:
    """The results page's part for agents.report's evaluation (``data``: its RESULTS.json): each
    policy's table per contact and mu on the held-out seeds, the shipped agents' training lines
    from their folders under ``root``, and the figures beside it (``link``: a path as the page links it)."""
    from agents.evaluate import EvalRow, format_table

    episodes = next((r["episodes"] for v in data.values() for r in v["rows"]), 0)
    out = [
        "## The shipped agents on held-out seeds, per contact and μ",
        "",
        f"Measured by `python -m agents.report --episodes {episodes}` (held-out seeds 1000..{999 + episodes}, "
        "random paths never seen in training, deterministic actions), which writes "
        f"[{Path(link(root / 'RESULTS.json')).name}]({link(root / 'RESULTS.json')}); rendered here from it.",
        "",
    ]
    for label, entry in data.items():
        rows = [EvalRow(**r) for r in entry["rows"]]
        out += [f"### {label}{trained_line(root / label)}", "", format_table(rows), ""]
    for figure, what in (
        ("learning_curves.png", "learning curves"),
        ("slow_down.png", "ppo_robust slows down on low friction"),
    ):
        if (root / figure).is_file():
            out += [f"![{what}]({link(root / figure)})", ""]
    return out


LSTM_RATE = 0.41  # RecurrentPPO's steps/s over the MLP's here (benchmarks/results/memory_policy_speed.md)


def _projection(pending: list, mean: dict) -> list[str]:
    """What the runs not recorded yet (``pending``) would take at the measured mean wall times
    (``mean``, by kind): a projection, two at a time here, 16 on 16 cores, and on a cluster."""

    def guess(j):
        if j.baseline.controller:
            return mean.get("controller", 0.0)
        return mean.get(j.baseline.algo, mean["ppo"] / (LSTM_RATE if j.baseline.algo == "ppo_lstm" else 1.0))

    rest = sum(guess(j) for j in pending)
    longest = max(guess(j) for j in pending)
    clock = lambda k: max(rest / k, longest) / 3600  # noqa: E731  (k at a time: never less than the longest run)
    n = len(pending)
    lstm = (
        f"an LSTM run {mean['ppo_lstm'] / 60:.0f} min, measured"
        if "ppo_lstm" in mean
        else f"an LSTM run at {LSTM_RATE} of its speed, benchmarks/results/memory_policy_speed.md"
    )
    return [
        f"A projection, not a measurement: the {n} run{'s' if n > 1 else ''} not recorded yet would take about "
        f"{rest / 3600:.1f} h of run time at the measured means (a PPO run {mean['ppo'] / 60:.0f} min with its "
        f"evaluation; {lstm}): "
        f"{clock(2):.1f} h here with two at a time, {clock(16):.1f} h on 16 cores with 16 at a time, and the "
        f"longest run's, {longest / 3600:.1f} h, on a cluster with a core per run.",
        "",
    ]


def wall_times(m: Manifest) -> list[str]:
    """The recorded runs' wall times (their run.yml) per baseline, and what the whole manifest
    would take at the per-run times measured: a projection, each run not yet recorded taken at
    the mean of its kind (a controller's evaluation, or a PPO run's training and evaluation, an
    LSTM's at LSTM_RATE of that speed). A resumed run's ``train_wall_seconds`` is the time of
    its last attempt only: it counts in the total (a lower bound) but not in the means."""
    rows, walls, pending, partial = [], {"controller": [], "ppo": []}, [], 0.0
    n_resumed = 0
    for b in m.baselines:
        if b.records:
            continue
        metas = []
        for j in (j for j in jobs_of(m, [b.name]) if j.baseline.name == b.name):
            meta = j.results_dir(m) / "run.yml"
            if meta.is_file():
                metas.append(yaml.safe_load(meta.read_text()))
            else:
                pending.append(j)
        if not metas:
            continue
        whole = [x for x in metas if "resumed_from" not in x]
        resumed = [x for x in metas if "resumed_from" in x]
        n_resumed += len(resumed)
        partial += sum(x.get("train_wall_seconds", 0.0) + x.get("protocol_wall_seconds", 0.0) for x in resumed)
        train = [x.get("train_wall_seconds", 0.0) for x in whole]
        proto = [x.get("protocol_wall_seconds", 0.0) for x in metas]
        kind = "controller" if b.controller else "ppo" if b.algo == "ppo" else b.algo
        walls.setdefault(kind, []).extend(t + x.get("protocol_wall_seconds", 0.0) for t, x in zip(train, whole))
        runs = f"{len(metas)}" + (f" ({len(resumed)} resumed)" if resumed else "")
        mean_train = f"{sum(train) / len(train):.0f}" if train else "– (resumed only)"
        rows.append(f"| {b.label} | {runs} | {mean_train} | {sum(proto) / len(metas):.0f} |")
    if not rows:
        return []
    done = sum(sum(v) for v in walls.values()) + partial
    n_done = sum(len(v) for v in walls.values()) + n_resumed
    out = [
        "## Wall times",
        "",
        f"From each recorded run's run.yml: the {n_done} recorded runs' times add up to {done / 3600:.1f} h "
        f"(about {done / 2 / 3600:.1f} h of the clock had they run two at a time on this project's 2 cores, one "
        "thread each; each run's time is its own wall time, longer where more runs shared the cores)"
        + (
            f"; {n_resumed} of them resumed an attempt that a stop interrupted, and their time is that of the "
            "last attempt only, so the sum is a lower bound and the means below leave them out"
            if n_resumed
            else ""
        )
        + ".",
        "",
    ]
    mean = {k: sum(v) / len(v) for k, v in walls.items() if v}
    if pending and "ppo" in mean:
        out += _projection(pending, mean)
    return out + [
        "| baseline | runs | training (s, mean of the runs not resumed) | protocol (s, mean) |",
        "|---|---|---|---|",
        *rows,
        "",
    ]


def _link(m: Manifest, target: Path) -> str:
    """``target`` relative to the protocol page's folder (a Markdown link from the page)."""
    return os.path.relpath(target, (m.page or m.path).parent)


BEGIN, END = "<!-- ladder: rendered by python -m agents.baselines report -->", "<!-- ladder end -->"


def _with_block(text: str, block: str) -> str:
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        return head + BEGIN + "\n" + block + "\n" + END + rest.split(END, 1)[1]
    return text.rstrip("\n") + ("\n\n" if text else "") + BEGIN + "\n" + block + "\n" + END + "\n"


def _bucket_header(first: str) -> list[str]:
    from agents import protocol as pr

    return [
        f"| {first} | runs | "
        + " | ".join(f"success, {c}" for c in pr.CURVATURE_BUCKETS)
        + " | "
        + " | ".join(f"time slipping, {c}" for c in pr.CURVATURE_BUCKETS)
        + " |",
        "|---|---|---|" + "---|" * (2 * len(pr.CURVATURE_BUCKETS)),
    ]


def _bucket_row(m: Manifest, b: Baseline, second: str, robots: str = "nominal") -> str:
    """A table row of baseline ``b`` on the test robots ``robots``: its label, ``second``
    (None: the records' env id), its runs and, per curvature bucket pooled over mu and contact,
    its success (protocol v2) and time slipping, IQM over runs [95 % CI]."""
    from agents import protocol as pr
    from agents.reporting.tables import merge, pooled

    recs = baseline_records(m, b, robots)
    if not recs:
        return (
            f"| {b.label} | {second or '`' + b.env_id + '`'} | 0 | "
            + " | ".join(["not yet run"] * 2 * len(pr.CURVATURE_BUCKETS))
            + " |"
        )
    rec = merge(recs, b.label) if len(recs) > 1 else recs[0]
    have = {c["curvature"] for c in rec["cells"]}
    cells = [
        pr.format_cell(pooled(rec, metric, c), metric) if c in have else "–"
        for metric in ("success", "slipping")
        for c in pr.CURVATURE_BUCKETS
    ]
    shown = second or f"`{rec['env_id']}`"
    return f"| {b.label} | {shown} | {len(rec['runs'])} | " + " | ".join(cells) + " |"


def gaps_table(m: Manifest) -> list[str]:
    """The gaps between neighbouring rungs of the ladder on one task: per curvature bucket the
    upper rung's success less the lower one's (pooled over mu and contact, IQM over runs) with
    the 95 % interval of the difference of their bootstraps (agents.protocol.gap_interval);
    a gap is resolved where that interval excludes 0."""
    from agents import protocol as pr
    from agents.reporting.tables import merge, pooled

    rungs = []
    for name in ladder_rungs(m):
        b = m.baseline(name)
        recs = baseline_records(m, b)
        if recs:
            rungs.append((b, merge(recs, b.label) if len(recs) > 1 else recs[0]))
    pairs = [(u, d) for (u, d) in zip(rungs, rungs[1:]) if u[1]["env_id"] == d[1]["env_id"]]
    if not pairs:
        return []
    lines = [
        "## Gaps between rungs",
        "",
        "Each rung of the ladder against the next one down on the same task: the difference of their "
        "success (protocol v2) per curvature bucket, pooled over μ and contact, IQM over runs, with the "
        "95 % interval of the difference of their two-level bootstraps. **resolved**: the interval "
        "excludes 0; otherwise these runs and episodes cannot tell the two rungs apart there.",
        "",
        "| upper rung | lower rung | runs | " + " | ".join(f"gap, {c}" for c in pr.CURVATURE_BUCKETS) + " |",
        "|---|---|---|" + "---|" * len(pr.CURVATURE_BUCKETS),
    ]
    for (bu, ru), (bd, rd) in pairs:
        have = {c["curvature"] for c in ru["cells"]} & {c["curvature"] for c in rd["cells"]}
        cells = []
        for c in pr.CURVATURE_BUCKETS:
            if c not in have:
                cells.append("–")
                continue
            gap, lo, hi = pr.gap_interval(pooled(ru, "success", c), pooled(rd, "success", c))
            shown = f"{100 * gap:+.0f} % [{100 * lo:+.0f} %, {100 * hi:+.0f} %]"
            cells.append(shown + (" **resolved**" if lo > 0 or hi < 0 else ""))
        lines.append(f"| {bu.label} | {bd.label} | {len(ru['runs'])} / {len(rd['runs'])} | " + " | ".join(cells) + " |")
    return lines + [""]


def tuning_results(m: Manifest, name: str) -> Path:
    """Where agents.tune writes a baseline's search: ``<results>/tuning/<name>.yml``."""
    return m.results / "tuning" / f"{name}.yml"


def tuning_section(m: Manifest) -> list[str]:
    """The manifest's hyperparameter searches (its ``tuning`` list): per baseline the stated
    budget, each finished trial's hyperparameters and validation score, the trial that is the
    entry's own PPO and the best one; a search not yet run says so."""
    if not m.tuning:
        return []
    lines = [
        "## Hyperparameter searches",
        "",
        "`python -m agents.tune NAME --trials N --timesteps T`: Optuna's TPE sampler over PPO's hyperparameters "
        "(the rl-zoo's `sample_ppo_params` ranges), its first trial the entry's own PPO; each trial trains T steps "
        "and is scored on the validation set (never the test set) by success rate, ties by mean return.",
        "",
    ]
    for name in m.tuning:
        path = tuning_results(m, name)
        if not path.is_file():
            lines += [f"### {name}", "", "Not run yet.", ""]
            continue
        t = yaml.safe_load(path.read_text())
        budget = t["budget"]
        start = (t.get("start") or {}).get("number")
        best = t["best"]["number"]
        keys = list(dict.fromkeys(k for trial in t["trials"] for k in trial["params"]))
        lines += [
            f"### {name}",
            "",
            f"Budget: {budget['trials']} finished trials of {budget['timesteps_per_trial']:,} steps, "
            f"{budget['validation_episodes_per_cell']} validation episode(s) per protocol cell, seed "
            f"{budget['seed']} ({_link(m, path)}).",
            "",
            "| trial | " + " | ".join(keys) + " | validation success | mean return |",
            "|---|" + "---|" * len(keys) + "---|---|",
        ]
        for trial in sorted(t["trials"], key=lambda x: x["number"]):
            tag = " (the entry)" if trial["number"] == start else ""
            tag += " **best**" if trial["number"] == best else ""
            vals = [
                f"{trial['params'][k]:.3g}"
                if isinstance(trial["params"].get(k), float)
                else str(trial["params"].get(k, "–"))
                for k in keys
            ]
            lines.append(
                f"| {trial['number']}{tag} | "
                + " | ".join(vals)
                + f" | {100 * trial['success']:.1f} % | {trial['return']:.1f} |"
            )
        verdict = (
            "The entry's own PPO is the best trial: within this budget the search found nothing better."
            if best == start
            else f"Trial {best} beats the entry's own PPO on validation at {budget['timesteps_per_trial']:,} steps; "
            "its hyperparameters are in the file above, ready to be a manifest entry's."
        )
        lines += ["", verdict, ""]
    return lines


def robots_table(m: Manifest) -> list[str]:
    """The baselines evaluated on more than the nominal robots: per baseline and test robot
    set, its success and time slipping per curvature bucket, IQM over runs [95 % CI]."""
    rows = [b for b in m.baselines if len(b.protocol_robots) > 1]
    if not rows:
        return []
    lines = [
        "## On robots it never saw",
        "",
        "Each baseline on the task's nominal robot and on the perturbed test robots (one robot per test "
        'seed, drawn from the `"hard"` ranges of docs/environment.md; `python -m agents.evaluate '
        "--protocol test --robots perturbed`), with observation noise, latency and pushes off in both. "
        "Success (protocol v2) and time slipping per curvature bucket, pooled over μ and contact, "
        "IQM over runs [95 % CI].",
        "",
        *_bucket_header("baseline | test robots"),
    ]
    lines += [_bucket_row(m, b, robots, robots) for b in rows for robots in b.protocol_robots]
    return lines + [""] + randomisation_gaps(m, rows)


def randomisation_gaps(m: Manifest, rows: list) -> list[str]:
    """What training with randomisation costs on the nominal robots and buys on the perturbed
    ones: each baseline trained with hardware kwargs (agents.protocol.HARDWARE_KWARGS) against
    the baseline of the same task, algorithm, hyperparameters and steps trained without them,
    per test robot set and curvature bucket, with the 95 % interval of the difference
    (agents.protocol.gap_interval, as the gaps between rungs)."""
    from agents import protocol as pr
    from agents.reporting.tables import merge, pooled

    def base_of(b):
        plain = {k: v for k, v in b.env_kwargs.items() if k not in pr.HARDWARE_KWARGS}
        if not b.trained or plain == b.env_kwargs:
            return None
        return next(
            (
                x
                for x in rows
                if x.trained
                and x.env_id == b.env_id
                and x.env_kwargs == plain
                and (x.algo, x.hyperparams_entry, x.timesteps) == (b.algo, b.hyperparams_entry, b.timesteps)
            ),
            None,
        )

    pairs = [(b, base_of(b)) for b in rows if base_of(b) is not None]
    lines = []
    for b, base in pairs:
        for robots in b.protocol_robots:
            if robots not in base.protocol_robots:
                continue
            ra, rb = baseline_records(m, b, robots), baseline_records(m, base, robots)
            if not ra or not rb:
                continue
            ra, rb = (merge(r, "x") if len(r) > 1 else r[0] for r in (ra, rb))
            cells = []
            for c in pr.CURVATURE_BUCKETS:
                if ra["test_set_sha256"] != rb["test_set_sha256"]:
                    cells.append("– (other test sets)")
                    continue
                gap, lo, hi = pr.gap_interval(pooled(ra, "success", c), pooled(rb, "success", c))
                cells.append(
                    f"{100 * gap:+.0f} % [{100 * lo:+.0f} %, {100 * hi:+.0f} %]"
                    + (" **resolved**" if lo > 0 or hi < 0 else "")
                )
            lines.append(
                f"| {b.label} | {base.label} | {robots} | {len(ra['runs'])} / {len(rb['runs'])} | "
                + " | ".join(cells)
                + " |"
            )
    if not lines:
        return []
    head = [
        "### What randomisation costs and buys",
        "",
        "Each baseline trained with randomisation against the same PPO trained on the nominal robot alone, on "
        "each test robot set: the difference of their success (protocol v2) per curvature bucket, pooled over μ "
        "and contact, IQM over runs, with the 95 % interval of the difference of their two-level bootstraps "
        "(**resolved**: it excludes 0). On the nominal robots a negative gap is what randomisation costs; on "
        "the perturbed ones a positive gap is what it buys.",
        "",
        "| trained with randomisation | trained on the nominal robot | test robots | runs | "
        + " | ".join(f"gap, {c}" for c in pr.CURVATURE_BUCKETS)
        + " |",
        "|---|---|---|---|" + "---|" * len(pr.CURVATURE_BUCKETS),
    ]
    return head + lines + [""]


def ladder_rungs(m: Manifest) -> list[str]:
    """Every rung of the manifest's ladder tables, in their order, each once."""
    return list(dict.fromkeys(name for ladder in m.ladder for name in ladder["rungs"]))


def ladder_table(m: Manifest, rungs=None) -> list[str]:
    """A ladder table (``rungs``; default: every rung of the manifest's tables): per rung its runs
    and, per curvature bucket pooled over mu and contact, its success (protocol v2) and time
    slipping, IQM over runs [95 % CI]."""
    return _bucket_header("rung | task") + [
        _bucket_row(m, m.baseline(name), None) for name in (ladder_rungs(m) if rungs is None else rungs)
    ]


def curves(m: Manifest) -> dict:
    """{path: png bytes}: each trained baseline's learning curves (mean evaluation return
    against steps, one line per seed) from its recorded evaluations.npz."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = {}
    for b in m.baselines:
        if not b.trained:
            continue
        series = []
        for job in (j for j in jobs_of(m, [b.name]) if j.baseline.name == b.name):
            npz = job.results_dir(m) / "evaluations.npz"
            if npz.is_file():
                d = np.load(npz)
                series.append((job.seed, d["timesteps"], d["results"].mean(axis=1)))
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5))
        for seed, t, r in series:
            ax.plot(t, r, label=f"seed {seed}")
        ax.set(xlabel="steps", ylabel="mean evaluation return", title=b.label)
        ax.legend(fontsize=8)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        out[m.results / f"curves_{b.name}.png"] = buf.getvalue()
    return out


def report(m: Manifest, check: bool = False, say=print) -> list[Path]:
    """Write the rendered pages and figures (each atomically), or with ``check`` only compare
    the pages: the paths that differ from what is committed."""
    from gimball_env.files import atomic_write

    differ = []
    for path, text in render(m).items():
        if not path.exists() or path.read_text() != text:
            differ.append(path)
            if not check:
                path.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_text(path, text)
    if not check:
        for path, png in curves(m).items():
            atomic_write(path, lambda f, png=png: f.write(png))
    for p in differ:
        say(f"{'differs' if check else 'wrote'}: {repo_relative(p)}")
    return differ
