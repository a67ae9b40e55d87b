"""Copy a training run's best model into agents/<name>/ as a shipped baseline.

    python -m agents.ship runs/point/ppo/GimBall-v0_1 agents/ppo_point_mu0.2

Copies best_model.zip -> ppo/GimBall-v0.zip with vecnormalize_best.pkl ->
ppo/GimBall-v0/vecnormalize.pkl (the statistics saved with that model) and the
zoo's config.yml / args.yml beside them -- the rl-zoo's layout, so that
``python -m rl_zoo3.enjoy --algo ppo --env GimBall-v0 --gym-packages gimball_env -f agents/<name>``
plays it -- plus the run's config.yml, training summary and evaluation history.
"""

from __future__ import annotations

from pathlib import Path

from agents.runs import SHIPPED_MODEL, read_yaml, write_zoo_files
from gimball_env.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.files import atomic_write

PAIRS = [("best_model.zip", SHIPPED_MODEL), ("vecnormalize_best.pkl", "ppo/GimBall-v0/vecnormalize.pkl"),
         ("config.yml", "config.yml"), ("train_summary.yml", "train_summary.yml"),
         ("eval/evaluations.npz", "evaluations.npz")]  # fmt: skip


def ship(run: Path, dest: Path, overwrite: bool = False):
    run, dest = Path(run), Path(dest)
    missing = [src for src, _ in PAIRS if not (run / src).exists()]
    if missing:
        raise UsageError(f"{run}: missing {missing} (a finished train.py run with evaluations)")
    if (dest / SHIPPED_MODEL).exists() and not overwrite:
        raise UsageError(f"{dest} already holds a shipped model: pass --overwrite to replace it")
    config = read_yaml(run / "config.yml", "config")
    (dest / "ppo" / "GimBall-v0").mkdir(parents=True, exist_ok=True)
    for src, dst in PAIRS:  # each file copied whole or not at all
        data = (run / src).read_bytes()
        atomic_write(dest / dst, lambda f: f.write(data))
    entry = {**config["hyperparams"], "n_timesteps": config["total_timesteps"], "n_envs": config["n_envs"]}
    write_zoo_files(dest / "ppo" / "GimBall-v0", config["env_id"], entry, config.get("env_kwargs") or {},
                    config.get("seed", 0), "agents")  # fmt: skip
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
