"""Copy a training run's best model into agents/<name>/ as a shipped baseline.

    python -m agents.ship runs/point/ppo/GimBall-v0_1 agents/ppo_point_mu0.2

Copies best_model.zip -> <algo>/<env-id>.zip (ppo/GimBall-v0.zip) with vecnormalize_best.pkl ->
<algo>/<env-id>/vecnormalize.pkl (the statistics saved with that model) and the
zoo's config.yml / args.yml beside them -- the rl-zoo's layout, so that
``python -m rl_zoo3.enjoy --algo <algo> --env <env-id> --gym-packages gimball_env -f agents/<name>``
plays it -- plus the run's config.yml, training summary and evaluation history.
"""

from __future__ import annotations

from pathlib import Path

from agents.runs import read_yaml, shipped_model, write_zoo_files
from gimball_env.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.files import atomic_write

RUN_FILES = ("best_model.zip", "vecnormalize_best.pkl", "config.yml", "train_summary.yml", "eval/evaluations.npz")


def shipped_pairs(algo: str, env_id: str) -> list[tuple[str, str]]:
    """(file in the run, file in the agent folder): the zoo's ``<algo>/<env-id>.zip`` and
    ``<algo>/<env-id>/vecnormalize.pkl``, and the run's own records."""
    return list(zip(RUN_FILES, (f"{algo}/{env_id}.zip", f"{algo}/{env_id}/vecnormalize.pkl", "config.yml",
                                "train_summary.yml", "evaluations.npz")))  # fmt: skip


def ship(run: Path, dest: Path, overwrite: bool = False):
    run, dest = Path(run), Path(dest)
    missing = [src for src in RUN_FILES if not (run / src).exists()]
    if missing:
        raise UsageError(f"{run}: missing {missing} (a finished train.py run with evaluations)")
    if shipped_model(dest) is not None and not overwrite:
        raise UsageError(f"{dest} already holds a shipped model: pass --overwrite to replace it")
    config = read_yaml(run / "config.yml", "config")
    algo, env_id = config.get("algo", "ppo"), config["env_id"]
    (dest / algo / env_id).mkdir(parents=True, exist_ok=True)
    for src, dst in shipped_pairs(algo, env_id):  # each file copied whole or not at all
        data = (run / src).read_bytes()
        atomic_write(dest / dst, lambda f: f.write(data))
    entry = {**config["hyperparams"], "n_timesteps": config["total_timesteps"], "n_envs": config["n_envs"]}
    write_zoo_files(dest / algo / env_id, env_id, entry, config.get("env_kwargs") or {},
                    config.get("seed", 0), "agents", algo=algo)  # fmt: skip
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
