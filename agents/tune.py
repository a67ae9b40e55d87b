"""Hyperparameter search for a manifest baseline with Optuna, as the rl-zoo tunes: ``python -m agents.tune``.

    python -m agents.tune fast_v2_floor_ahead --trials 20 --timesteps 300000
    python -m agents.tune fast_v2_floor_ahead --trials 30 --timesteps 300000    # later: 10 more trials

Each trial trains the baseline's entry (agents/baselines.yml: its env id, env kwargs, algorithm
and hyperparameter entry) with some of PPO's hyperparameters drawn by Optuna's TPE sampler
(the rl-zoo's ``sample_ppo_params`` ranges, narrowed to what this task's PPO uses), for
``--timesteps`` steps, and scores it on the validation set (the test protocol's cells on the
validation seeds, ``--validation-episodes`` each: never the test set), by success rate, ties
by mean return, as ``agents.ship`` ranks seeds.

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


def sample_ppo_params(trial) -> dict:
    """PPO's hyperparameters for one trial (the rl-zoo's sample_ppo_params, its ranges around
    this project's PPO entry)."""
    out = {}
    for key in TUNED:
        if key in CHOICES:
            out[key] = trial.suggest_categorical(key, list(CHOICES[key]))
        else:
            out[key] = trial.suggest_float(key, *BOUNDS[key], log=True)
    return out


# The search space's choices and bounds (sample_ppo_params'), to place the entry's own values in it
CHOICES = {"n_epochs": (5, 10, 20), "batch_size": (128, 256, 512), "gamma": (0.98, 0.99, 0.995),
           "gae_lambda": (0.9, 0.95, 0.98), "clip_range": (0.1, 0.2, 0.3)}  # fmt: skip
BOUNDS = {"learning_rate": (1e-4, 1e-3), "ent_coef": (1e-8, 1e-2)}


def start_params(entry: dict) -> dict:
    """The baseline's own hyperparameters as a point of the search space, Optuna's first trial
    (``enqueue_trial``): the search starts from what the manifest trains, so its best trial is
    at least as good on validation as the entry at the same steps. A value outside the space is
    left to the sampler; an entropy coefficient of 0 is the space's floor, 1e-8 (the same PPO to
    float rounding: its entropy bonus is 1e-8 times an entropy of order 1)."""
    out = {}
    for key in TUNED:
        if key not in entry:
            continue
        value = float(entry[key]) if key in BOUNDS else entry[key]
        if key in CHOICES and value in CHOICES[key]:
            out[key] = value
        elif key in BOUNDS:
            lo, hi = BOUNDS[key]
            value = lo if key == "ent_coef" and value == 0.0 else value
            if lo <= value <= hi:
                out[key] = value
    return out


def tune(name: str, trials: int, timesteps: int, manifest: Path | None = None, validation_episodes: int = 1,
         seed: int = 0, say=print) -> dict:  # fmt: skip
    """Run the search to ``trials`` finished trials; returns what it writes to ``<results>/tuning/<name>.yml``."""
    import optuna

    from agents import baselines as bl
    from agents import training
    from agents.evaluate import SB3Policy, _one_torch_thread
    from agents.protocol import validation_scores

    m = bl.load_manifest(manifest or bl.MANIFEST)
    b = next((x for x in m.baselines if x.name == name), None)
    if b is None or not b.trained or b.algo != "ppo":
        raise UsageError(f"baseline: {name!r} is not a PPO baseline of {m.path} (those are "
                         f"{[x.name for x in m.baselines if x.trained and x.algo == 'ppo']})")  # fmt: skip
    for what, value, lo in (("--trials", trials, 1), ("--timesteps", timesteps, 1),
                            ("--validation-episodes", validation_episodes, 1)):  # fmt: skip
        if value < lo:
            raise UsageError(f"{what} must be >= {lo}, got {value}")
    folder = m.runs / "tune" / name
    folder.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=name, storage=f"sqlite:///{folder / 'study.db'}", load_if_exists=True,
                                direction="maximize", sampler=optuna.samplers.TPESampler(seed=seed))  # fmt: skip
    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):  # cut off by a kill
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)
    start = start_params(b.hyperparams_entry)
    if start and not study.get_trials(deepcopy=False):  # a new study: its first trial is the entry itself
        study.enqueue_trial(start)
    _one_torch_thread()

    def objective(trial) -> float:
        entry = {**b.hyperparams_entry, **sample_ppo_params(trial), "n_timesteps": timesteps}
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            hp = Path(tmp) / "hp.yml"
            hp.write_text(yaml.safe_dump({b.env_id: entry}))
            request = training.TrainRequest(env_id=b.env_id, algo="ppo", env_kwargs=dict(b.env_kwargs),
                                            timesteps=timesteps, seed=seed, hyperparams=hp,
                                            log_dir=folder / f"trial_{trial.number}", no_progress=True, eval_freq=0,
                                            checkpoint_freq=0)  # fmt: skip
            run = training.run(request)
        policy = SB3Policy(run / f"{b.env_id}.zip")
        score = validation_scores(policy, b.env_id, policy.task, validation_episodes)
        trial.set_user_attr("return", score["return"])
        trial.set_user_attr("episodes", score["episodes"])
        say(f"trial {trial.number}: validation success {100 * score['success']:.1f} %, return {score['return']:.1f}")
        return score["success"] + 1e-6 * math.tanh(score["return"] / 1e4)  # (ties broken by return)

    done = len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))
    if done < trials:
        study.optimize(objective, n_trials=trials - done)
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    best = max(complete, key=lambda t: t.value)
    trial0 = next((t for t in complete if t.number == 0), None)
    out = {"baseline": name, "env_id": b.env_id, "env_kwargs": b.env_kwargs, "budget": {"trials": trials,
           "timesteps_per_trial": timesteps, "validation_episodes_per_cell": validation_episodes, "seed": seed},
           "sampler": "optuna TPESampler", "objective": "validation success rate, ties broken by mean return",
           "start": ({"number": 0, "params": start} if start and trial0 is not None
                     and all(trial0.params.get(k) == v for k, v in start.items()) else None),
           "trials": [{"number": t.number, "params": t.params, "success": round(t.value, 6),
                       "return": round(t.user_attrs.get("return", math.nan), 2)} for t in complete],
           "best": {"number": best.number, "hyperparams": {b.env_id: {**b.hyperparams_entry, **best.params}}}}  # fmt: skip
    path = bl.tuning_results(m, name)  # (<results>/tuning/: the page shows it where the manifest's tuning names it)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, yaml.safe_dump(bl._plain(out), sort_keys=False, allow_unicode=True))
    say(f"best: trial {best.number}, validation success {100 * best.value:.1f} %; wrote {path}")
    return out


def main(argv=None):
    ap = ArgumentParser(prog="python -m agents.tune", description=__doc__.splitlines()[0])
    ap.add_argument("baseline", help="a PPO baseline of the manifest (its entry is the search's start)")
    ap.add_argument("--trials", type=int, default=20, help="finished trials to reach (default 20)")
    ap.add_argument("--timesteps", type=int, default=300_000, help="steps per trial (default 300000)")
    ap.add_argument("--validation-episodes", type=int, default=1, help="validation episodes per protocol cell")
    ap.add_argument("--manifest", type=Path, default=None, help="default: agents/baselines.yml")
    ap.add_argument("--seed", type=int, default=0, help="the trials' training seed and the sampler's")
    a = ap.parse_args(argv)
    return run_cli("python -m agents.tune", lambda _: tune(a.baseline, a.trials, a.timesteps, a.manifest,
                                                           a.validation_episodes, a.seed), None)  # fmt: skip


cli = console_entry(main)

if __name__ == "__main__":
    main()
