"""Tracking quality of training runs' checkpoints, and steps to the tracking threshold.

    python benchmarks/learning_progress.py RUN [RUN ...] [--episodes 3] [--out benchmarks/results/x.md]

Evaluates every checkpoint of each run (with the VecNormalize statistics saved
beside it) on held-out seeds (1000..) of the run's own task and prints mean
cross-track error, progress against schedule and early ends.  A run reaches the
threshold at its first checkpoint with mean cross-track <= 1 cm, no early end and
progress >= 0.95 of the schedule (the default task's tracking target).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from agents.cli import parse_kv
from agents.evaluate import SB3Policy, run_episodes
from gimball_env.files import write_report

MAX_CROSS_TRACK = 0.01  # m
MIN_PROGRESS = 0.95


def checkpoints(run: Path):
    found = [*run.glob("rl_model_*_steps.zip"), *run.glob("checkpoints/rl_model_*_steps.zip")]
    return sorted(found, key=lambda p: int(re.findall(r"\d+", p.name)[0]))


def evaluate_run(run: Path, episodes: int, kw: dict):
    rows = []
    for ck in checkpoints(run):
        steps = int(re.findall(r"\d+", ck.name)[0])
        stats = ck.with_name(f"rl_model_vecnormalize_{steps}_steps.pkl")
        policy = SB3Policy(ck, stats=stats)  # the checkpoint with its own statistics
        row, _ = run_episodes(policy, {**policy.task, **kw}, episodes)  # the run's own task
        rows.append((steps, row))
        print(
            f"{run}: {steps} steps: {100 * row.cross_track_mean:.2f} cm, {row.progress_ratio:.3f}, "
            f"{row.terminated} early ends",
            flush=True,
        )
    return rows


def reached(row) -> bool:
    return row.cross_track_mean <= MAX_CROSS_TRACK and row.terminated == 0 and row.progress_ratio >= MIN_PROGRESS


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+")
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--env-kwargs", nargs="*", default=[])
    ap.add_argument("--out", type=Path, default=None, help="also write the tables here (markdown)")
    args = ap.parse_args(argv)
    kw = parse_kv(args.env_kwargs)
    lines = [
        f"`python benchmarks/learning_progress.py {' '.join(map(str, args.runs))} --episodes {args.episodes}`: "
        f"held-out seeds 1000..{999 + args.episodes}; threshold: cross-track <= {100 * MAX_CROSS_TRACK:g} cm, "
        f"no early end, progress >= {MIN_PROGRESS} of the schedule.",
        "",
    ]
    firsts = []
    for run in args.runs:
        rows = evaluate_run(run, args.episodes, kw)
        first = next((s for s, r in rows if reached(r)), None)
        firsts.append(first)
        lines += [
            f"## {run}",
            "",
            "| steps | cross-track mean (cm) | progress / schedule | terminated |",
            "|---|---|---|---|",
        ]
        lines += [
            f"| {s} | {100 * r.cross_track_mean:.2f} | {r.progress_ratio:.3f} | {r.terminated} |" for s, r in rows
        ]
        lines += ["", f"Threshold first reached at: {first if first is not None else 'not reached'} steps.", ""]
    lines.append(f"Steps to threshold per run: {', '.join(str(f) for f in firsts)}.")
    if args.out:
        write_report(args.out, lines)
    else:
        print("\n".join(lines))


if __name__ == "__main__":
    main()
