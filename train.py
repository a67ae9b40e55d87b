#!/usr/bin/env python
"""Train PPO on GimBall-v0 with stable-baselines3.

    python train.py                                    # defaults: agents/hyperparams/ppo.yml
    python train.py --env-kwargs contact_model=patch friction=0.1 --timesteps 300000
    python train.py --resume runs/ppo/GimBall-v0_1/checkpoints/rl_model_200000_steps.zip

Runs are laid out as rl-baselines3-zoo's: ``<log-dir>/ppo/<env-id>_<n>/`` holds
``<env-id>.zip`` (final model), ``vecnormalize.pkl`` (its observation/reward
statistics), ``best_model.zip`` + ``vecnormalize_best.pkl`` (best evaluation),
``config.yml`` (resolved hyperparameters, env kwargs, command line),
``checkpoints/`` and TensorBoard logs in ``tb/``.  Ctrl-C saves the model and
statistics before exiting.

Loading a model or statistics file unpickles code: load only files you trust.
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
import time
from pathlib import Path

import yaml

from agents.cli import parse_kv

DEFAULT_HYPERPARAMS = Path(__file__).resolve().parent / "agents" / "hyperparams" / "ppo.yml"
ENV_ID = "GimBall-v0"


def _eval_zoo_string(value):
    """Zoo hyperparameter strings such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``."""
    if not isinstance(value, str):
        return value
    import torch.nn as nn

    return eval(value, {"__builtins__": {}}, {"dict": dict, "nn": nn})  # trusted: our own YAML


def _schedule(value):
    """Zoo's ``lin_<x>`` learning-rate / clip-range schedules."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress: progress * start
    return value


def load_hyperparams(path: Path, env_id: str = ENV_ID) -> dict:
    with open(path) as f:
        table = yaml.safe_load(f)
    if env_id not in table:
        raise SystemExit(f"--hyperparams: {path} has no entry for {env_id!r} (keys: {list(table)})")
    return dict(table[env_id])


def next_run_dir(log_dir: Path, env_id: str) -> Path:
    base = log_dir / "ppo"
    base.mkdir(parents=True, exist_ok=True)
    ids = [int(m.group(1)) for p in base.iterdir() if (m := re.fullmatch(rf"{re.escape(env_id)}_(\d+)", p.name))]
    run = base / f"{env_id}_{max(ids, default=0) + 1}"
    run.mkdir()
    return run


def _stats_for(model_path: Path) -> Path:
    """The VecNormalize file saved beside a model or checkpoint."""
    m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", model_path.name)
    candidates = []
    if m:
        candidates.append(model_path.with_name(f"rl_model_vecnormalize_{m.group(1)}_steps.pkl"))
    if model_path.name == "best_model.zip":
        candidates.append(model_path.with_name("vecnormalize_best.pkl"))
    candidates += [model_path.with_name("vecnormalize.pkl"), model_path.parent.parent / "vecnormalize.pkl"]
    for c in candidates:
        if c.exists():
            return c
    raise SystemExit(f"--resume: no VecNormalize statistics found beside {model_path}")


def _repo_relative(path: Path) -> str:
    """``path`` relative to this repository when inside it (no machine paths in configs)."""
    root = Path(__file__).resolve().parent
    try:
        return str(Path(path).resolve().relative_to(root))
    except ValueError:
        return str(path)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description="Train PPO on GimBall-v0 (stable-baselines3).")
    ap.add_argument("--env-id", default=ENV_ID)
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                    help="any GimBall-v0 kwarg, e.g. contact_model=patch friction=0.1")
    ap.add_argument("--timesteps", type=float, default=None, help="total steps (default: n_timesteps of the YAML)")
    ap.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: n_envs of the YAML)")
    ap.add_argument("--vec-env", choices=["dummy", "subproc"], default="dummy")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--hyperparams", type=Path, default=DEFAULT_HYPERPARAMS, help="zoo-format YAML")
    ap.add_argument("--log-dir", type=Path, default=Path("runs"))
    ap.add_argument("--resume", type=Path, default=None, help="model/checkpoint .zip to continue from")
    ap.add_argument("--eval-freq", type=int, default=25_000, help="evaluate every N total steps (0: never)")
    ap.add_argument("--eval-episodes", type=int, default=5)
    ap.add_argument("--checkpoint-freq", type=int, default=100_000, help="checkpoint every N total steps")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap  # fmt: skip


def main(argv=None) -> Path:
    args = build_parser().parse_args(argv)

    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    import gimball_env  # noqa: F401  (registers GimBall-v0)

    hp = load_hyperparams(args.hyperparams, args.env_id)
    env_kwargs = parse_kv(args.env_kwargs)
    gym.spec(args.env_id)  # fail early on an unknown id
    gym.make(args.env_id, **env_kwargs).close()  # fail early (ValueError) on a bad kwarg

    n_envs = args.n_envs or int(hp.pop("n_envs", 1))
    hp.pop("n_envs", None)
    total = int(args.timesteps if args.timesteps is not None else hp.pop("n_timesteps"))
    hp.pop("n_timesteps", None)
    policy = hp.pop("policy", "MlpPolicy")
    normalize = hp.pop("normalize", False)
    norm_kwargs = _eval_zoo_string(normalize) if isinstance(normalize, str) else ({} if normalize else None)
    if "policy_kwargs" in hp:
        hp["policy_kwargs"] = _eval_zoo_string(hp["policy_kwargs"])
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _schedule(hp[key])

    stats_path = None
    if args.resume is not None:
        if not args.resume.exists():
            raise SystemExit(f"--resume: {args.resume} does not exist")
        stats_path = _stats_for(args.resume)
    run = next_run_dir(args.log_dir, args.env_id)  # only after every check passed
    torch.set_num_threads(1)
    vec_cls = SubprocVecEnv if args.vec_env == "subproc" else DummyVecEnv
    venv = make_vec_env(args.env_id, n_envs=n_envs, seed=args.seed, env_kwargs=env_kwargs, vec_env_cls=vec_cls)
    eval_env = make_vec_env(args.env_id, n_envs=1, seed=args.seed + 10_000, env_kwargs=env_kwargs)

    start_steps = 0
    if args.resume is not None:
        stats = stats_path
        venv = VecNormalize.load(str(stats), venv)
        venv.training = True
        model = PPO.load(str(args.resume), env=venv, device=args.device, tensorboard_log=str(run / "tb"))
        start_steps = model.num_timesteps
        print(f"Resuming from {args.resume} ({start_steps} steps) with statistics {stats}")
    else:
        if norm_kwargs is not None:
            venv = VecNormalize(venv, **norm_kwargs)
        model = PPO(policy, venv, seed=args.seed, device=args.device, verbose=0,
                    tensorboard_log=str(run / "tb"), **hp)  # fmt: skip
    if isinstance(venv, VecNormalize):
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=venv.gamma)

    config = {
        "env_id": args.env_id,
        "env_kwargs": env_kwargs,
        "hyperparams": load_hyperparams(args.hyperparams, args.env_id),
        "hyperparams_file": _repo_relative(args.hyperparams),
        "n_envs": n_envs,
        "total_timesteps": total,
        "seed": args.seed,
        "vec_env": args.vec_env,
        "resumed_from": str(args.resume) if args.resume else None,
        "command": shlex.join(["python", *sys.argv]),
    }
    (run / "config.yml").write_text(yaml.safe_dump(config, sort_keys=False))

    def save_best_stats(_locals=None, _globals=None):
        if isinstance(venv, VecNormalize):
            venv.save(str(run / "vecnormalize_best.pkl"))
        return True

    from stable_baselines3.common.callbacks import BaseCallback

    class SaveStatsOnBest(BaseCallback):
        def _on_step(self) -> bool:
            return save_best_stats()

    callbacks = [
        CheckpointCallback(max(args.checkpoint_freq // n_envs, 1), str(run / "checkpoints"), save_vecnormalize=True)
    ]
    if args.eval_freq > 0:
        callbacks.append(
            EvalCallback(eval_env, best_model_save_path=str(run), log_path=str(run / "eval"),
                         eval_freq=max(args.eval_freq // n_envs, 1), n_eval_episodes=args.eval_episodes,
                         deterministic=True, callback_on_new_best=SaveStatsOnBest(), verbose=0)  # fmt: skip
        )

    print(f"Training PPO on {args.env_id} {env_kwargs or ''} for {total} steps with {n_envs} envs")
    print(f"Writing to {run}")
    print(f"Watch it with: tensorboard --logdir {run / 'tb'}")
    t0 = time.time()
    interrupted = False
    try:
        model.learn(total_timesteps=max(total - start_steps, 0), callback=CallbackList(callbacks),
                    progress_bar=not args.no_progress, reset_num_timesteps=args.resume is None,
                    tb_log_name="PPO")  # fmt: skip
    except KeyboardInterrupt:
        interrupted = True
        print("Interrupted: saving the model and statistics")
    model.save(str(run / f"{args.env_id}.zip"))
    if isinstance(venv, VecNormalize):
        venv.save(str(run / "vecnormalize.pkl"))
    wall = time.time() - t0
    (run / "train_summary.yml").write_text(
        yaml.safe_dump({"timesteps": int(model.num_timesteps), "wall_seconds": round(wall, 1),
                        "interrupted": interrupted})  # fmt: skip
    )
    print(f"Saved {run / (args.env_id + '.zip')} after {model.num_timesteps} steps in {wall:.0f} s")
    venv.close()
    eval_env.close()
    return run


if __name__ == "__main__":
    main()
