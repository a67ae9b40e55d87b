"""Copy a training run's best model into agents/<name>/ as a shipped baseline.

    python -m agents.ship runs/point/ppo/GimBall-v0_1 agents/ppo_point_mu0.2

Copies best_model.zip -> model.zip with vecnormalize_best.pkl -> vecnormalize.pkl
(the statistics saved with that model), the resolved config.yml, the training
summary and the evaluation history (for the learning curve).
"""

from __future__ import annotations

from pathlib import Path

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.files import atomic_write

PAIRS = [("best_model.zip", "model.zip"), ("vecnormalize_best.pkl", "vecnormalize.pkl"), ("config.yml", "config.yml"),
         ("train_summary.yml", "train_summary.yml"), ("eval/evaluations.npz", "evaluations.npz")]  # fmt: skip


def ship(run: Path, dest: Path, overwrite: bool = False):
    run, dest = Path(run), Path(dest)
    missing = [src for src, _ in PAIRS if not (run / src).exists()]
    if missing:
        raise UsageError(f"{run}: missing {missing} (a finished train.py run with evaluations)")
    if (dest / "model.zip").exists() and not overwrite:
        raise UsageError(f"{dest} already holds a shipped model: pass --overwrite to replace it")
    dest.mkdir(parents=True, exist_ok=True)
    for src, dst in PAIRS:  # each file copied whole or not at all
        data = (run / src).read_bytes()
        atomic_write(dest / dst, lambda f: f.write(data))
    print(f"shipped {run} -> {dest}")


def main(argv=None):
    ap = ArgumentParser(prog="python -m agents.ship", description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a train.py run folder")
    ap.add_argument("dest", type=Path, help="agents/<name>")
    ap.add_argument("--overwrite", action="store_true", help="replace an agent already shipped there")
    a = ap.parse_args(argv)
    return run_cli("python -m agents.ship", lambda _: ship(a.run, a.dest, a.overwrite), None)


if __name__ == "__main__":
    main()
