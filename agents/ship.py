"""Copy a training run's best model into agents/<name>/ as a shipped baseline.

    python -m agents.ship runs/point/ppo/GimBall-v0_1 agents/ppo_point_mu0.2

Copies best_model.zip -> model.zip with vecnormalize_best.pkl -> vecnormalize.pkl
(the statistics saved with that model), the resolved config.yml, the training
summary and the evaluation history (for the learning curve).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path


def ship(run: Path, dest: Path):
    pairs = [("best_model.zip", "model.zip"), ("vecnormalize_best.pkl", "vecnormalize.pkl"),
             ("config.yml", "config.yml"), ("train_summary.yml", "train_summary.yml"),
             ("eval/evaluations.npz", "evaluations.npz")]  # fmt: skip
    missing = [src for src, _ in pairs if not (run / src).exists()]
    if missing:
        raise SystemExit(f"{run}: missing {missing}")
    dest.mkdir(parents=True, exist_ok=True)
    for src, dst in pairs:
        shutil.copy2(run / src, dest / dst)
    print(f"shipped {run} -> {dest}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("dest", type=Path)
    a = ap.parse_args()
    ship(a.run, a.dest)
