"""Train PPO on GimBall-v0 with stable-baselines3: the command line of ``python train.py`` (a
checkout's thin script over this module) and of the ``gimball-train`` console script.

    python train.py                                    # defaults: agents/hyperparams/ppo.yml
    python train.py --env-kwargs contact_model=patch friction=0.1 --timesteps 300000
    python train.py --resume runs/ppo/GimBall-v0_1     # continue a run (its latest model)

Runs are laid out exactly as rl-baselines3-zoo lays out its own, so that
``python -m rl_zoo3.enjoy --algo ppo --env GimBall-v0 --gym-packages gimball_env
-f <log-dir> --exp-id <n>`` plays them with their statistics and env kwargs:
``<log-dir>/ppo/<env-id>_<n>/`` holds ``<env-id>.zip`` (final model),
``<env-id>/vecnormalize.pkl`` (its observation/reward statistics),
``<env-id>/config.yml`` (the zoo entry as used) and ``<env-id>/args.yml``
(env id, env kwargs, seed, as the zoo's enjoy reads them), checkpoints
``rl_model_<steps>_steps.zip`` + ``rl_model_vecnormalize_<steps>_steps.pkl``,
``best_model.zip`` + ``vecnormalize_best.pkl`` (best evaluation) and, for this
project, ``config.yml`` (everything about the run: hyperparameters as used and
resolved, env kwargs, command line), ``train_summary.yml`` and TensorBoard
logs in ``tb/``.

Stopping: Ctrl-C (SIGINT) or SIGTERM saves the model and statistics, then
exits with status 0; further signals while it saves are ignored. Every file is
written to a temporary file and renamed into place, so a kill at any instant
leaves the previous file or the new one, never a broken one.

Resuming: ``--resume RUN_OR_MODEL`` continues the same run in a new run folder.
The env id, env kwargs, number of envs, hyperparameters, normalisation and evaluation set come
from the run's ``config.yml`` (and the model file); a command-line value that
conflicts with the run's is refused, naming both, unless ``--override`` is
given (then the new config records it). ``--timesteps`` is the run's *total*
(as ``n_timesteps`` is for a fresh run): by default the run's planned total,
so an interrupted run resumes to where it was meant to end; a total the model
has already reached is refused, and so is a run trained with other package
versions (its ``config.yml`` records them).

Warm start: ``--trained-agent MODEL_OR_RUN`` (the rl-zoo's flag) starts a new run
from a trained model's weights and its VecNormalize statistics instead of from
scratch, on the task, hyperparameters and seed the command line gives (a fresh
run's defaults; the optimiser starts afresh): a curriculum, e.g. the fast task's
policy continued on the ice task. The step count starts at 0 and ``--timesteps``
counts this run's steps; the model must have been saved by ``--algo``, take the
env's observation (with its frame stacking) and actions, have the
hyperparameters' network (``policy_kwargs``) and, when the run normalises, bring
its statistics. A PPO model of one observation may start a frame-stacked run:
its input layers are widened with zero weights on the older observations, so
the new policy starts out acting exactly as the old one and can learn to use
the history. ``config.yml`` records the model it started from (path, sha256,
steps).

Loading a model or statistics file unpickles code: load only files you trust.
"""

from __future__ import annotations

import argparse
import shlex
import signal
import sys
from pathlib import Path

from agents.cli import ArgumentParser, parse_kv, run as run_cli

# The training itself is agents.training's (a library: the baselines pipeline calls it too);
# its names stay importable from here, as they were.
from agents.training import (
    ALGOS,
    DEFAULT_HYPERPARAMS,  # noqa: F401
    ENV_ID,
    EVAL_SETS,
    HYPERPARAMS_DIR,  # noqa: F401
    VEC_ENVS,
    Plan,  # noqa: F401
    TrainRequest,  # noqa: F401
    eval_zoo_string,  # noqa: F401
    plan_run,
    resolve_hyperparams,  # noqa: F401
    train,
    warm_start_weights,  # noqa: F401
)


def build_parser() -> argparse.ArgumentParser:
    ap = ArgumentParser(
        prog="train.py",
        description="Train PPO (or recurrent PPO) on GimBall-v0 (stable-baselines3, sb3-contrib).",
        epilog="On --resume, --env-id, --env-kwargs, --n-envs and --hyperparams default to the run's own; "
        "a different value is refused unless --override is given.",
    )
    _task_arguments(ap)
    _training_arguments(ap)
    _run_folder_arguments(ap)
    return ap


def _task_arguments(ap) -> None:
    """The env and the algorithm: --env-id, --algo, --env-kwargs."""
    ap.add_argument("--env-id", default=None, help=f"registered env id (default: {ENV_ID})")
    ap.add_argument(
        "--algo",
        choices=list(ALGOS),
        default=None,
        help="ppo: stable-baselines3 PPO; ppo_lstm: sb3-contrib RecurrentPPO (an LSTM policy), as the "
        "rl-zoo names them (default: ppo; on --resume the run's own)",
    )
    ap.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="any GimBall-v0 kwarg, e.g. contact_model=patch friction=0.1 (default: none: the env's defaults)",
    )


def _training_arguments(ap) -> None:
    """How it trains: steps, envs and their stepping, seed, hyperparameters."""
    ap.add_argument(
        "--timesteps",
        type=float,
        default=None,
        help="the run's total steps (default: n_timesteps of the YAML; on --resume the run's planned total)",
    )
    ap.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: n_envs of the YAML)")
    ap.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        default=None,
        help="batch: every env in one mujoco.batch on C threads (gimball_env.sb3.GimBallVecEnv; the "
        "default for GimBall envs); dummy: DummyVecEnv (one process, the default otherwise); "
        "subproc: SubprocVecEnv (a process per env)",
    )
    ap.add_argument(
        "--nthread",
        type=int,
        default=0,
        help="threads stepping the batch with --vec-env batch (default 0: one per CPU)",
    )
    ap.add_argument(
        "--seed",
        type=int,
        default=None,
        help="seed of the model and envs (default: 0; on --resume the run's seed + its steps)",
    )
    ap.add_argument(
        "--hyperparams", type=Path, default=None, help="zoo-format YAML (default: <algo>.yml in agents/hyperparams)"
    )


def _run_folder_arguments(ap) -> None:
    """Where the run goes and what it continues or starts from; evaluations, checkpoints, device."""
    ap.add_argument("--log-dir", type=Path, default=Path("runs"), help="runs go to <log-dir>/ppo/<env-id>_<n>/")
    ap.add_argument("--resume", type=Path, default=None, help="run folder or model/checkpoint .zip to continue")
    ap.add_argument(
        "--trained-agent",
        type=Path,
        default=None,
        help="start a new run from this model's weights and statistics (a .zip, or a run or agent folder)",
    )
    ap.add_argument(
        "--override",
        action="store_true",
        help="on --resume, apply command-line env kwargs / n-envs that differ from the run's",
    )
    ap.add_argument("--eval-freq", type=int, default=25_000, help="evaluate every N total steps (0: never)")
    ap.add_argument("--eval-episodes", type=int, default=5, help="episodes per evaluation")
    ap.add_argument(
        "--eval-set",
        choices=EVAL_SETS,
        default=None,
        help="draw (the default): each evaluation draws new episodes (the zoo's EvalCallback); fixed: every "
        "evaluation plays the same episodes (agents.seeds.EVAL_SET_SEED on), so the best model is picked on one "
        "set. On --resume: the run's own",
    )
    ap.add_argument("--checkpoint-freq", type=int, default=100_000, help="checkpoint every N total steps (0: never)")
    ap.add_argument("--device", default="cpu", help="torch device")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")


def request_from_args(args: argparse.Namespace, argv: list[str]) -> TrainRequest:
    """The parsed flags as a :class:`agents.training.TrainRequest` (``--env-kwargs`` parsed),
    recording the command line as typed."""
    fields = vars(args)
    if fields["env_kwargs"] is not None:
        fields["env_kwargs"] = parse_kv(fields["env_kwargs"])
    return TrainRequest(**fields, command=shlex.join(["python", "train.py", *argv]))


def main(argv=None) -> Path:
    return run_cli("train.py", _main, argv)


def _main(argv=None) -> Path:
    argv = list(sys.argv[1:] if argv is None else argv)
    return train(plan_run(request_from_args(build_parser().parse_args(argv), argv)))


def cli() -> int:
    """The console script (pyproject.toml) and ``python train.py``: exit status 0 once saved."""
    main()
    # saved and closed: a late Ctrl-C / SIGTERM during interpreter shutdown changes nothing
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
