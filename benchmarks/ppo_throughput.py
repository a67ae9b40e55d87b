"""PPO training throughput with train.py's defaults: --vec-env batch against dummy.

    python benchmarks/ppo_throughput.py [--timesteps 32768] [--repeats 2]   # -> benchmarks/results/ppo_throughput.md

Runs ``train.py`` in this process with the shipped hyperparameters (8 envs,
``agents/hyperparams/ppo.yml``), no evaluations and no checkpoints, for
``--timesteps`` steps with each vector env in turn, alternating, ``--repeats``
times; steps/s = the run's steps / its ``wall_seconds`` (train_summary.yml:
``learn`` plus the final save).  The same seed, so both learn on the same episodes
(the batched env gives DummyVecEnv's bits: tests/test_train.py).  Measured in one run.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
OUT = ROOT / "benchmarks" / "results" / "ppo_throughput.md"
KINDS = ("dummy", "batch")


def one_run(kind: str, timesteps: int, log: Path) -> float:
    import train

    run = train.main(
        [
            "--vec-env",
            kind,
            "--timesteps",
            str(timesteps),
            "--eval-freq",
            "0",
            "--checkpoint-freq",
            "0",
            "--no-progress",
            "--log-dir",
            str(log / kind),
        ]
    )
    summary = yaml.safe_load((run / "train_summary.yml").read_text())
    return summary["timesteps"] / summary["wall_seconds"]


def main(argv=None):
    from gimball_env.files import write_report

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=32768)
    ap.add_argument("--repeats", type=int, default=2)
    args = ap.parse_args(argv)
    rates = {k: [] for k in KINDS}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for kind in KINDS:
                rates[kind].append(one_run(kind, args.timesteps, Path(tmp)))
                print(f"{kind}: {rates[kind][-1]:.0f} steps/s", flush=True)
    best = {k: max(v) for k, v in rates.items()}
    lines = [
        "# PPO training throughput, train.py defaults",
        "",
        f"`python benchmarks/ppo_throughput.py --timesteps {args.timesteps} --repeats {args.repeats}`: "
        f"{os.cpu_count()} cores, 8 envs, the shipped PPO hyperparameters, torch on 1 thread; best of "
        f"{args.repeats} alternating runs, measured in one run.",
        "",
        "| --vec-env | steps/s (each run) | best |",
        "|---|---|---:|",
    ]
    for k in KINDS:
        lines.append(f"| {k} | {', '.join(f'{r:.0f}' for r in rates[k])} | {best[k]:.0f} |")
    lines += ["", f"batch / dummy: **{best['batch'] / best['dummy']:.2f}x** steps/s."]
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
