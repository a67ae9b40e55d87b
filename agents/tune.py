"""Hyperparameter search for a manifest baseline with Optuna, as the rl-zoo tunes: ``python -m agents.tune``.

    python -m agents.tune fast_v2_floor_ahead --trials 20 --timesteps 300000
    python -m agents.tune fast_v2_floor_ahead --trials 30 --timesteps 300000    # later: 10 more trials

Each trial trains the baseline's entry (agents/baselines.yml: its env id, env kwargs, algorithm
and hyperparameter entry) with some of PPO's hyperparameters drawn by Optuna's TPE sampler
(the rl-zoo's ``sample_ppo_params`` ranges, narrowed to what this task's PPO uses), for
``--timesteps`` steps, and scores it on the validation set (the test protocol's cells on the
validation seeds, ``--validation-episodes`` each: never the test set), by success rate, ties
by mean return, as ``agents.ship`` ranks seeds.

``--space cost`` searches what a run costs instead: the batch's envs (``n_envs``), the rollout
(``n_steps``), the minibatch, the epochs and the learning rate, scored on two objectives, the
validation success and the trial's CPU seconds (Optuna's multi-objective TPE). Its pick is the
cheapest trial of the Pareto front whose validation success is at least the entry's own (trial
0), written to ``<results>/tuning/<baseline>_cost.yml`` with every trial's CPU and wall seconds:

    python -m agents.tune fast_v3_told --space cost --trials 10 --timesteps 1000000 --workers 2

``--workers N`` runs N processes on the one study (Optuna's shared storage), each a trial at a
time, until the study holds ``--trials`` finished trials (one more may finish, as a worker's last
trial was under way when the count was reached).

The study lives in a SQLite file under the manifest's runs (``<runs>/tune/<baseline>.db``), so
a killed search continues where it was: finished trials are kept, a trial that was cut off is
marked failed and the search goes on to ``--trials`` finished ones. The trials and the best
hyperparameters are written (write, then rename) to the manifest's
``<results>/tuning/<baseline>.yml`` (``benchmarks/results/baselines/tuning/``), which the protocol page
shows for the baselines the manifest's ``tuning`` list names: the trial budget, each trial's parameters, steps
and score, and the best entry in the zoo's format, ready to be a manifest entry's hyperparameter
file.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import yaml

from agents.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.cli import console_entry
from gimball_env.files import atomic_write_text

TUNED = ("learning_rate", "n_epochs", "batch_size", "gamma", "gae_lambda", "clip_range", "ent_coef")
# --space cost: what a run's cost depends on (the batch's envs and rollout, the update's epochs and
# minibatches) and the learning rate that a larger batch may want, scored on success and CPU seconds
COST_TUNED = ("n_envs", "n_steps", "batch_size", "n_epochs", "learning_rate")


def sample_ppo_params(trial, space: str = "ppo") -> dict:
    """PPO's hyperparameters for one trial (the rl-zoo's sample_ppo_params, its ranges around
    this project's PPO entry; ``space="cost"``: COST_TUNED's)."""
    keys, choices, bounds = SPACES[space]
    out = {}
    for key in keys:
        if key in choices:
            out[key] = trial.suggest_categorical(key, list(choices[key]))
        else:
            out[key] = trial.suggest_float(key, *bounds[key], log=True)
    return out


# The search space's choices and bounds (sample_ppo_params'), to place the entry's own values in it
CHOICES = {
    "n_epochs": (5, 10, 20),
    "batch_size": (128, 256, 512),
    "gamma": (0.98, 0.99, 0.995),
    "gae_lambda": (0.9, 0.95, 0.98),
    "clip_range": (0.1, 0.2, 0.3),
}
BOUNDS = {"learning_rate": (1e-4, 1e-3), "ent_coef": (1e-8, 1e-2)}
COST_CHOICES = {
    "n_envs": (8, 16, 32, 64),
    "n_steps": (64, 128, 256, 512),
    "batch_size": (256, 512, 1024, 2048),
    "n_epochs": (3, 5, 10),
}
SPACES = {"ppo": (TUNED, CHOICES, BOUNDS), "cost": (COST_TUNED, COST_CHOICES, BOUNDS)}


def start_params(entry: dict, space: str = "ppo") -> dict:
    """The baseline's own hyperparameters as a point of the search space, Optuna's first trial
    (``enqueue_trial``): the search starts from what the manifest trains, so its best trial is
    at least as good on validation as the entry at the same steps. A value outside the space is
    left to the sampler; an entropy coefficient of 0 is the space's floor, 1e-8 (the same PPO to
    float rounding: its entropy bonus is 1e-8 times an entropy of order 1)."""
    keys, choices, bounds = SPACES[space]
    out = {}
    for key in keys:
        if key not in entry:
            continue
        value = float(entry[key]) if key in bounds else entry[key]
        if key in choices and value in choices[key]:
            out[key] = value
        elif key in bounds:
            lo, hi = bounds[key]
            value = lo if key == "ent_coef" and value == 0.0 else value
            if lo <= value <= hi:
                out[key] = value
    return out


class _Objective:
    """One trial: train the baseline's entry with the trial's hyperparameters, score it on the
    validation set. Picklable, so that ``--workers`` processes each run trials of one study."""

    def __init__(self, baseline, folder: Path, timesteps: int, seed: int, validation_episodes: int, space: str):
        self.b, self.folder, self.timesteps, self.seed = baseline, folder, timesteps, seed
        self.validation_episodes, self.space = validation_episodes, space

    def __call__(self, trial):
        import os

        from agents import training
        from agents.evaluate import SB3Policy, one_torch_thread
        from agents.protocol import validation_scores

        one_torch_thread()
        b = self.b
        entry = {**b.hyperparams_entry, **sample_ppo_params(trial, self.space), "n_timesteps": self.timesteps}
        with tempfile.TemporaryDirectory(dir=self.folder) as tmp:
            hp = Path(tmp) / "hp.yml"
            hp.write_text(yaml.safe_dump({b.env_id: entry}))
            request = training.TrainRequest(
                env_id=b.env_id,
                algo="ppo",
                env_kwargs=dict(b.env_kwargs),
                timesteps=self.timesteps,
                seed=self.seed,
                hyperparams=hp,
                log_dir=self.folder / f"trial_{trial.number}",
                no_progress=True,
                eval_freq=0,
                checkpoint_freq=0,
            )
            c0 = os.times()
            run = training.run(request)
            c1 = os.times()
        cpu = (c1.user - c0.user) + (c1.system - c0.system)  # this process's, every thread: one trial at a time
        wall = float(yaml.safe_load((run / "train_summary.yml").read_text())["wall_seconds"])
        policy = SB3Policy(run / f"{b.env_id}.zip")
        score = validation_scores(policy, b.env_id, policy.task, self.validation_episodes)
        trial.set_user_attr("success", score["success"])
        trial.set_user_attr("return", score["return"])
        trial.set_user_attr("episodes", score["episodes"])
        trial.set_user_attr("cpu_seconds", cpu)
        trial.set_user_attr("wall_seconds", wall)
        print(
            f"trial {trial.number}: validation success {100 * score['success']:.1f} %, return "
            f"{score['return']:.1f}, {cpu:.0f} CPU s",
            flush=True,
        )
        value = score["success"] + 1e-6 * math.tanh(score["return"] / 1e4)  # (ties broken by return)
        return (value, cpu) if self.space == "cost" else value


def _work(study_name: str, storage: str, objective, trials: int, seed: int) -> None:
    """A worker process: trials of the shared study until it holds ``trials`` finished ones."""
    import optuna
    from optuna.study import MaxTrialsCallback

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.load_study(study_name=study_name, storage=storage, sampler=optuna.samplers.TPESampler(seed=seed))
    done = (optuna.trial.TrialState.COMPLETE,)
    if len(study.get_trials(deepcopy=False, states=done)) < trials:
        study.optimize(objective, callbacks=[MaxTrialsCallback(trials, states=done)])


def tune(
    name: str,
    trials: int,
    timesteps: int,
    manifest: Path | None = None,
    validation_episodes: int = 1,
    seed: int = 0,
    say=print,
    space: str = "ppo",
    workers: int = 1,
) -> dict:
    """Run the search to ``trials`` finished trials; returns what it writes to
    ``<results>/tuning/<name>.yml`` (``space="cost"``: ``<name>_cost.yml``)."""
    from agents.pipeline import jobs as pjobs
    from agents.pipeline import manifest as pmanifest
    from agents.reporting import pages

    m = pmanifest.load_manifest(manifest or pmanifest.MANIFEST)
    b = next((x for x in m.baselines if x.name == name), None)
    if b is None or not b.trained or b.algo != "ppo":
        raise UsageError(
            f"baseline: {name!r} is not a PPO baseline of {m.path} (those are "
            f"{[x.name for x in m.baselines if x.trained and x.algo == 'ppo']})"
        )
    for what, value, lo in (
        ("--trials", trials, 1),
        ("--timesteps", timesteps, 1),
        ("--validation-episodes", validation_episodes, 1),
        ("--workers", workers, 1),
    ):
        if value < lo:
            raise UsageError(f"{what} must be >= {lo}, got {value}")
    if space not in SPACES:
        raise UsageError(f"--space must be one of {sorted(SPACES)}, got {space!r}")
    study_name = name if space == "ppo" else f"{name}_{space}"
    folder = m.runs / "tune" / study_name
    folder.mkdir(parents=True, exist_ok=True)
    storage = f"sqlite:///{folder / 'study.db'}"
    study = _study(study_name, storage, space, seed)
    start = start_params(b.hyperparams_entry, space)
    if start and not study.get_trials(deepcopy=False):  # a new study: its first trial is the entry itself
        study.enqueue_trial(start)
    objective = _Objective(b, folder, timesteps, seed, validation_episodes, space)
    _search(study_name, storage, objective, trials, seed, workers)
    budget = {"trials": trials, "timesteps_per_trial": timesteps, "validation_episodes_per_cell": validation_episodes}
    out, best = _results(study, b, space, start, {**budget, "seed": seed})
    path = pages.tuning_results(m, study_name)  # (<results>/tuning/: the page shows it where the manifest names it)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, yaml.safe_dump(pjobs.plain_data(out), sort_keys=False, allow_unicode=True))
    say(
        f"best: trial {best.number}, validation success {100 * best.user_attrs.get('success', best.values[0]):.1f} %; wrote {path}"
    )
    return out


def _study(study_name: str, storage: str, space: str, seed: int):
    """The Optuna study (created, or loaded to go on), its trials that a kill cut off marked failed."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    directions = ["maximize", "minimize"] if space == "cost" else ["maximize"]
    study = optuna.create_study(
        study_name=study_name,
        storage=storage,
        load_if_exists=True,
        directions=directions,
        sampler=optuna.samplers.TPESampler(seed=seed),
    )
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):  # cut off by a kill
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)
    return study


def _search(study_name: str, storage: str, objective, trials: int, seed: int, workers: int) -> None:
    """Run trials to ``trials`` finished ones, in this process or in ``workers`` processes (the trials
    are CPU-bound Python), each with its own sampler seed."""
    if workers == 1:
        _work(study_name, storage, objective, trials, seed)
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    from gimball_env.cli import pool_worker_init

    # (each worker dies with this process: a killed search leaves no trial running unseen)
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=pool_worker_init) as pool:
        for f in [pool.submit(_work, study_name, storage, objective, trials, seed + k) for k in range(workers)]:
            f.result()


def _results(study, b, space: str, start, budget: dict):
    """What the search writes (the baseline, its budget, the objective, every finished trial, the
    best and, for the cost search, the Pareto front), and the best trial."""
    import optuna

    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    trial0 = next((t for t in complete if t.number == 0), None)
    if space == "cost":
        best, front = _cheapest_as_good(study, trial0)
    else:
        best, front = max(complete, key=lambda t: t.value), None
    cost = lambda t: (  # noqa: E731
        {
            "cpu_seconds": round(t.user_attrs.get("cpu_seconds", math.nan), 1),
            "wall_seconds": round(t.user_attrs.get("wall_seconds", math.nan), 1),
        }
        if space == "cost"
        else {}
    )
    out = {
        "baseline": b.name,
        "env_id": b.env_id,
        "env_kwargs": b.env_kwargs,
        "budget": budget,
        "sampler": "optuna TPESampler",
        "objective": (
            "validation success rate (ties broken by mean return) and the trial's CPU seconds; best: the cheapest "
            "trial of the Pareto front whose success is at least the entry's (trial 0)"
            if space == "cost"
            else "validation success rate, ties broken by mean return"
        ),
        "start": (
            {"number": 0, "params": start}
            if start and trial0 is not None and all(trial0.params.get(k) == v for k, v in start.items())
            else None
        ),
        "trials": [
            {
                "number": t.number,
                "params": t.params,
                "success": round(t.user_attrs.get("success", t.values[0]), 6),
                "return": round(t.user_attrs.get("return", math.nan), 2),
                **cost(t),
            }
            for t in complete
        ],
        **({"pareto_front": [t.number for t in front]} if front is not None else {}),
        "best": {"number": best.number, "hyperparams": {b.env_id: {**b.hyperparams_entry, **best.params}}},
    }
    return out, best


def _cheapest_as_good(study, trial0):
    """The cost search's pick: of the Pareto front (success up, CPU seconds down), the cheapest
    trial whose success is at least the entry's (trial 0), else the front's most successful."""
    front = sorted(study.best_trials, key=lambda t: t.values[1])
    floor = trial0.values[0] if trial0 is not None else -math.inf
    good = [t for t in front if t.values[0] >= floor]
    return (good[0] if good else max(front, key=lambda t: t.values[0])), front


def main(argv=None):
    ap = ArgumentParser(prog="python -m agents.tune", description=__doc__.splitlines()[0])
    ap.add_argument("baseline", help="a PPO baseline of the manifest (its entry is the search's start)")
    ap.add_argument("--trials", type=int, default=20, help="finished trials to reach (default 20)")
    ap.add_argument("--timesteps", type=int, default=300_000, help="steps per trial (default 300000)")
    ap.add_argument("--validation-episodes", type=int, default=1, help="validation episodes per protocol cell")
    ap.add_argument("--manifest", type=Path, default=None, help="default: agents/baselines.yml")
    ap.add_argument("--seed", type=int, default=0, help="the trials' training seed and the sampler's")
    ap.add_argument(
        "--space",
        choices=sorted(SPACES),
        default="ppo",
        help="ppo: the learning hyperparameters (the zoo's), by validation success; cost: the batch's envs and "
        "rollout, the epochs, minibatch and learning rate, by validation success and CPU seconds (default ppo)",
    )
    ap.add_argument("--workers", type=int, default=1, help="processes running trials of the study at once (default 1)")
    a = ap.parse_args(argv)
    return run_cli(
        "python -m agents.tune",
        lambda _: tune(
            a.baseline,
            a.trials,
            a.timesteps,
            a.manifest,
            a.validation_episodes,
            a.seed,
            space=a.space,
            workers=a.workers,
        ),
        None,
    )


cli = console_entry(main)

if __name__ == "__main__":
    main()
