"""Training throughput of the memory policies on GimBallIce-v0: the blind MLP, 4 stacked
observations, and RecurrentPPO with and without an LSTM critic.

    python benchmarks/memory_policy_speed.py [--timesteps 16384]   # -> benchmarks/results/memory_policy_speed.md

Runs ``train.py`` in this process with each shipped entry (agents/hyperparams/ppo.yml,
ppo_stack4.yml, ppo_lstm.yml; the last also with ``enable_critic_lstm=True``, the
sb3-contrib default), no evaluations and no checkpoints, for ``--timesteps`` steps each,
the same seed; steps/s = the run's steps / its ``wall_seconds``. Measured in one run, so
the ratios hold on this machine even when another job shares its cores.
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
OUT = ROOT / "benchmarks" / "results" / "memory_policy_speed.md"
HP = ROOT / "agents" / "hyperparams"


def one_run(name: str, argv: list[str], timesteps: int, log: Path) -> float:
    import train

    run = train.main(
        [
            *argv,
            "--env-id",
            "GimBallIce-v0",
            "--env-kwargs",
            "slip_weight=30",
            "--timesteps",
            str(timesteps),
            "--eval-freq",
            "0",
            "--checkpoint-freq",
            "0",
            "--no-progress",
            "--log-dir",
            str(log / name),
        ]
    )
    summary = yaml.safe_load((run / "train_summary.yml").read_text())
    return summary["timesteps"] / summary["wall_seconds"]


def main(argv=None):
    from gimball_env.files import write_report

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=16384)
    ap.add_argument("--note", default="", help="a line on what else ran on the machine meanwhile")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        critic = Path(tmp) / "ppo_lstm_critic.yml"
        table = yaml.safe_load((HP / "ppo_lstm.yml").read_text())
        entry = table["GimBallIce-v0"]
        entry["policy_kwargs"] = entry["policy_kwargs"].replace("enable_critic_lstm=False", "enable_critic_lstm=True")
        critic.write_text(yaml.safe_dump({"GimBallIce-v0": entry}))
        runs = {
            "blind MLP (ppo.yml)": [],
            "4 stacked observations (ppo_stack4.yml)": ["--hyperparams", str(HP / "ppo_stack4.yml")],
            "RecurrentPPO, MLP critic (ppo_lstm.yml)": ["--algo", "ppo_lstm"],
            "RecurrentPPO, LSTM critic (sb3-contrib's default)": ["--algo", "ppo_lstm", "--hyperparams", str(critic)],
        }
        rates = {}
        for name, extra in runs.items():
            rates[name] = one_run(str(len(rates)), extra, args.timesteps, Path(tmp))
            print(f"{name}: {rates[name]:.0f} steps/s", flush=True)
    base = rates["blind MLP (ppo.yml)"]
    lines = [
        "# Training throughput of the memory policies, GimBallIce-v0",
        "",
        f"`python benchmarks/memory_policy_speed.py --timesteps {args.timesteps}`: {os.cpu_count()} cores, 8 "
        "batched envs, torch on 1 thread, slip_weight=30, measured in one run."
        + (f" {args.note}" if args.note else ""),
        "",
        "| policy | steps/s | relative to the blind MLP |",
        "|---|---:|---:|",
    ]
    for name, r in rates.items():
        lines.append(f"| {name} | {r:.0f} | {r / base:.2f} |")
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
