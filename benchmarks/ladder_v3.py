"""The v3 ladder's runs from their records: does any seed stand still, and does the training return foretell the score?

    python benchmarks/ladder_v3.py                 # writes benchmarks/results/ladder_v3.md
    python benchmarks/ladder_v3.py --tasks v2      # the same of the v2 ladder, for comparison

For every recorded learned run of the chosen tasks' rungs (agents/baselines.yml): its mean
distance over the reference distance on the test episodes (protocol v2; a run that stands still
covers ~0), its test success, its cost (wall and CPU seconds of training, from the record), and
its best evaluation return during training (evaluations.npz) and its mean test return. The CPU seconds are the training
process's (run.yml's train_cpu_seconds: records made before it have none). Per task: Spearman's rho between
the best evaluation return and the test success over its learned runs (issue 36 asks >= 0.9). Per
rung: each test episode's return over the oracle's on the same seed and cell (the task's oracle
record), for the episodes that succeed and those that fail, and how many failures earn at least the
oracle's return (a reward that pays what the score refuses).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "baselines"
OUT = ROOT / "benchmarks" / "results" / "ladder_v3.md"
STILL = 0.8  # the least mean distance / reference distance of a run that does not stand still (issue 36)


def runs(version: str) -> list[dict]:
    """Every recorded learned run of the fast and ice tasks of ``version`` ("v2", "v3")."""
    out = []
    for rec in sorted(RESULTS.glob(f"*_{version}_*/s*/protocol.json")):
        folder = rec.parent
        cfg = yaml.safe_load((folder / "run.yml").read_text())
        cells = json.loads(rec.read_text())["cells"]
        success = np.nanmean([np.nanmean(np.array(c["success"], float)) for c in cells])
        reach = np.nanmean([np.nanmean(np.array(c["reference_progress"], float)) for c in cells])
        test_return = np.nanmean([np.nanmean(np.array(c["return"], float)) for c in cells])
        ev = np.load(folder / "evaluations.npz")
        best = float(np.max(ev["results"].mean(axis=1))) if len(ev["results"]) else float("nan")
        out.append(
            {
                "rung": folder.parent.name,
                "run": folder.name,
                "task": folder.parent.name.split("_")[0],
                # (rounded: a share of whole episodes, whose float sums over cells differ in the last
                # bit, 0.5333...32 against ...34, and a rank would break the tie they are)
                "success": round(float(success), 12),
                "reach": float(reach),
                "test_return": float(test_return),
                "best_eval": best,
                "wall_s": cfg.get("train_wall_seconds"),
                "cpu_s": cfg.get("train_cpu_seconds"),
                "resumed": "resumed_from" in cfg,  # (its costs are the last attempt's alone)
                "commit": cfg.get("commit"),
            }
        )
    return out


def _floor_ahead_against_blind(version: str) -> list[str]:
    """The floor-ahead MLP's success less the blind MLP's per curvature bucket on each task (issue 36
    asks that it be resolved on the ice task's tight bends): IQM over runs with the 95 % interval of the
    difference of their two-level bootstraps (agents.protocol.gap_interval, as the pages' gap table)."""
    from agents import protocol as pr
    from agents.pipeline.manifest import load_manifest
    from agents.pipeline.store import baseline_records
    from agents.reporting.tables import merge, pooled

    m = load_manifest()
    out = ["", "The floor-ahead MLP against the blind MLP, success per bucket (IQM over runs [95 % interval]):", ""]
    for task in ("fast", "ice"):
        recs = []
        for name in (f"{task}_{version}_floor_ahead", f"{task}_{version}_blind"):
            got = baseline_records(m, m.baseline(name)) if any(b.name == name for b in m.baselines) else []
            recs.append(merge(got, name) if len(got) > 1 else got[0] if got else None)
        if None in recs:
            continue
        cells = []
        for c in pr.CURVATURE_BUCKETS:
            gap, lo, hi = pr.gap_interval(pooled(recs[0], "success", c), pooled(recs[1], "success", c))
            cells.append(
                f"{c} {100 * gap:+.0f} % [{100 * lo:+.0f} %, {100 * hi:+.0f} %]"
                + (" resolved" if lo > 0 or hi < 0 else "")
            )
        out.append(f"- {task} ({len(recs[0]['runs'])} / {len(recs[1]['runs'])} runs): " + ", ".join(cells) + ".")
    return out


def _returns_against_the_oracle(version: str) -> list[str]:
    """Each learned rung's test episodes' return over the oracle's on the same episode (the same
    test seed in the same cell of the oracle's record), split by the protocol's success: the median
    and the 10th-90th percentiles, and the failures that earn at least the oracle's return."""
    out = [
        "",
        "Each rung's test episodes' return over the oracle's on the same seed and cell, median "
        "[10th, 90th percentile], for the episodes that succeed and those that fail:",
        "",
        "| rung | succeed | return / oracle's | fail | return / oracle's | failures earning ≥ the oracle's |",
        "|---|---:|---|---:|---|---:|",
    ]
    for task in ("fast", "ice"):
        oracle = sorted(RESULTS.glob(f"oracle_{task}_{version}/*/protocol.json"))
        if not oracle:
            continue
        o = json.loads(oracle[0].read_text())
        at = {(c["curvature"], c["friction"], c["contact_model"]): np.array(c["return"], float)[0] for c in o["cells"]}
        for rung in sorted({p.parent.parent.name for p in RESULTS.glob(f"{task}_{version}_*/s*/protocol.json")}):
            share = {1.0: [], 0.0: []}
            for rec in sorted(RESULTS.glob(f"{rung}/s*/protocol.json")):
                r = json.loads(rec.read_text())
                if r["test_set_sha256"] != o["test_set_sha256"]:
                    continue  # (another test set: its episodes are not the oracle's)
                for c in r["cells"]:
                    ref = at[(c["curvature"], c["friction"], c["contact_model"])]
                    rets, oks = np.array(c["return"], float)[0], np.array(c["success"], float)[0]
                    assert len(rets) == len(ref)  # (the same test set: the same episodes, in order)
                    for ret, ok, base in zip(rets, oks, ref):
                        share[float(ok)].append(float(ret / base))

            def quote(x):
                if not x:
                    return "–"
                p10, p50, p90 = np.percentile(x, [10, 50, 90])
                return f"{p50:.2f} [{p10:.2f}, {p90:.2f}]"

            high = sum(x >= 1.0 for x in share[0.0])
            out.append(
                f"| {rung} | {len(share[1.0])} | {quote(share[1.0])} | {len(share[0.0])} | {quote(share[0.0])} | "
                f"{high} |"
            )
    return out


def _main(argv=None):
    from scipy.stats import spearmanr

    ap = ArgumentParser(prog="python benchmarks/ladder_v3.py", description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="v3", help="the tasks' version: v2 or v3 (default v3)")
    ap.add_argument("--out", type=Path, default=None, help="the markdown to write (default: results/ladder_<v>.md)")
    args = ap.parse_args(argv)
    if args.tasks not in ("v2", "v3"):
        raise UsageError(f"--tasks must be v2 or v3, got {args.tasks!r}")
    out = args.out or OUT.with_name(f"ladder_{args.tasks}.md")
    rows = runs(args.tasks)
    if not rows:
        raise UsageError(f"no recorded {args.tasks} runs under {RESULTS}")
    given = sys.argv[1:] if argv is None else list(argv)
    lines = [
        f"# The {args.tasks} ladder's runs",
        "",
        f"Made by `{' '.join(['python benchmarks/ladder_v3.py', *given])}` "
        "(see its docstring) from the records under benchmarks/results/baselines/.",
        "",
        "| rung | run | test success | distance / reference | stands still | test return | best evaluation return | "
        "training wall (s) | training CPU (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    mark = lambda r: " †" if r["resumed"] else ""  # noqa: E731
    for r in rows:
        lines.append(
            f"| {r['rung']} | {r['run']} | {100 * r['success']:.0f} % | {r['reach']:.2f} | "
            f"{'yes' if r['reach'] < STILL else 'no'} | {r['test_return']:.0f} | {r['best_eval']:.0f} | "
            f"{r['wall_s'] or '–'}{mark(r)} | "
            f"{r['cpu_s'] or '–'}{mark(r)} |"
        )
    if any(r["resumed"] for r in rows):
        lines += ["", "†: resumed from a stopped attempt; the costs are the last attempt's alone, not the run's."]
    lines.append("")
    for task in ("fast", "ice"):
        sel = [r for r in rows if r["task"] == task]
        if len(sel) >= 3:
            rho = spearmanr([r["best_eval"] for r in sel], [r["success"] for r in sel]).statistic
            rho_test = spearmanr([r["test_return"] for r in sel], [r["success"] for r in sel]).statistic
            lines.append(
                f"- {task}: {len(sel)} learned runs, {sum(r['reach'] < STILL for r in sel)} stand still "
                f"(distance < {STILL:g} of the reference); Spearman's ρ between the best evaluation return "
                f"and the test success: {rho:.2f}; between the test return (the same episodes as the "
                f"success) and the test success: {rho_test:.2f}."
            )
        elif sel:
            lines.append(
                f"- {task}: {len(sel)} learned runs (too few for ρ), "
                f"{sum(r['reach'] < STILL for r in sel)} stand still."
            )
    lines += _floor_ahead_against_blind(args.tasks)
    lines += _returns_against_the_oracle(args.tasks)
    text = "\n".join(lines) + "\n"
    atomic_write_text(out, text)
    print(text)


def main(argv=None):
    return run_cli("python benchmarks/ladder_v3.py", _main, argv)


if __name__ == "__main__":
    main()
