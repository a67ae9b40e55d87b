"""The learner's own cost: the ladder's PPO entry against its candidates, side by side in one run.

    python benchmarks/learners.py                       # -> benchmarks/results/learners.md (+ .json)
    python benchmarks/learners.py --steps 200000 --seeds 0 --out /tmp/l.md   # a quick look
    python benchmarks/learners.py --only today sb3_wide --seeds 0 1 2 --baseline-seeds 0 --out OTHER.md

Each candidate trains PPO told mu on ``GimBallFast-v3`` (the ladder's ``fast_v3_told`` rung, the
v3 step) for ``--steps`` steps, in a process of its own, ``--workers`` at a time on this
machine's cores (2 at a time here, so each number is measured beside another candidate's run, as
the pipeline runs the ladder), each run's physics on cores // workers threads as the pipeline gives
them (the rows stored before this took one thread per core each: two runs' four threads on two
cores, their settings say ``nthread`` 0). It records the run's wall time (its ``learn``), the process's CPU
seconds over the same span (``os.times``: every thread, user and system), and the model's
validation success and return (``agents.protocol.validation_scores``: the test protocol's cells
on the validation seeds, never the test set).

Candidates (``CANDIDATES``):

- ``today``: the configuration before issue 37, the baseline of every ratio: ``sb3``'s entry on the
  step every task had then (RK4 at 2 ms, 25 substeps of the same 50 ms env step) instead of the v3
  step (RK4 at 50/12 ms, 12 substeps);
- ``sb3``: the configuration before the cost search, stable-baselines3 PPO with
  ``agents/hyperparams/ppo.yml``'s ``GimBallFast-v3`` entry at ``BEFORE`` (8 envs of 512 steps,
  minibatches of 256, 10 epochs: the entry at commit 3541fca), trained by ``agents.training`` as
  the pipeline trains it;
- ``sb3_lean``: ``sb3`` with the cost knobs ``LEAN`` (16 envs of 256 steps: the same 4096-step
  rollout in half the calls of the batched env and of the policy; minibatches of 512 and 5 epochs:
  40 gradient steps per rollout instead of 160), the direction of the cost search's Pareto front
  (16 envs, 5 epochs) with the v3 entry's learning-rate decay kept;
- ``sb3_wide``: ``sb3`` with the same 4096-step rollout from 64 envs of 64 steps (``WIDE``: a
  sixteenth of the calls of the batched env, the policy and VecNormalize per sample) and 5 epochs
  of the same minibatches of 256 (80 gradient steps per rollout instead of 160): where
  ``benchmarks/results/learners.md``'s profile says the time goes (the rollout's per-call Python
  and PPO's epochs), keeping the minibatch and the learning rate;
- ``sb3_wide_small``: ``WIDE`` with ``sb3``'s 10 epochs and policy and value networks of 64 x 64
  (SB3's default size) instead of 128 x 128;
- ``sb3_tuned``: the same with the pick of ``python -m agents.tune fast_v3_told --space cost``
  (``benchmarks/results/baselines/tuning/fast_v3_told_cost.yml``), when that search has been run;
- ``sbx``: SBX (``sbx-rl``, stable-baselines' JAX port) PPO with ``sb3``'s entry (its activation
  mapped to flax's), on the same batched env and VecNormalize, when ``sbx`` is installed
  (``pip install sbx-rl``): otherwise its row says so.

PufferLib 3's PPO is not a candidate: its trainer takes a ``pufferlib.PufferEnv`` (its own
vectorisation and buffers), so driving it would need a second definition of the task's step,
which this project does not keep (one definition of the task, gimball_env.core).

A candidate's finished result is kept (``<out>.json``, written then renamed), so a killed run
continues with the candidates it has not finished; one whose settings differ from the
command's is run again.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "learners.md"
ENV_ID = "GimBallFast-v3"
ENV_KWARGS = {"observe_friction": True}
HYPERPARAMS = ROOT / "agents" / "hyperparams" / "ppo.yml"
TUNING = ROOT / "benchmarks" / "results" / "baselines" / "tuning" / "fast_v3_told_cost.yml"
CANDIDATES = ("today", "sb3", "sb3_lean", "sb3_wide", "sb3_wide_small", "sb3_tuned", "sbx")
# the cost knobs of the ladder's PPO entry before the cost search (agents/hyperparams/ppo.yml at 3541fca)
BEFORE = {"n_envs": 8, "n_steps": 512, "batch_size": 256, "n_epochs": 10}
LEAN = {"n_envs": 16, "n_steps": 256, "batch_size": 512, "n_epochs": 5}
WIDE = {"n_envs": 64, "n_steps": 64}
SMALL_NET = "dict(log_std_init=-1.0, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
KNOBS = {
    "sb3_lean": LEAN,
    "sb3_wide": {**WIDE, "n_epochs": 5},
    "sb3_wide_small": {**WIDE, "policy_kwargs": SMALL_NET},
}
# the step every task had before issue 37 (and GimBall-v0 and the v0-v2 tasks keep)
TODAY_STEP = {"timestep": 0.002, "integrator": "RK4", "frame_skip": 25}
BASELINE = "today"  # every ratio is against its mean wall


def env_kwargs_of(name: str) -> dict:
    """The env kwargs a candidate trains and is scored with."""
    return {**ENV_KWARGS, **(TODAY_STEP if name == "today" else {})}


def gimball_step() -> float:
    import gymnasium as gym

    import gimball_env  # noqa: F401

    return gym.spec(ENV_ID).kwargs["timestep"]


def entry_of(name: str) -> dict | None:
    """The zoo entry a candidate trains with, or None where it is not available."""
    from agents.training import load_hyperparams

    if name == "sb3_tuned":
        if not TUNING.is_file():
            return None
        return dict(yaml.safe_load(TUNING.read_text())["best"]["hyperparams"][ENV_ID])
    return {**load_hyperparams(HYPERPARAMS, ENV_ID), **BEFORE, **KNOBS.get(name, {})}


def unavailable(name: str) -> str | None:
    """Why a candidate cannot run here, or None."""
    if name == "sb3_tuned" and entry_of(name) is None:
        return f"no search yet: run python -m agents.tune fast_v3_told --space cost (writes {TUNING.relative_to(ROOT)})"
    if name == "sb3_tuned":
        search = yaml.safe_load(TUNING.read_text())
        if search["best"]["number"] == search["start"]["number"]:
            return (
                f"not run: the cost search ({TUNING.relative_to(ROOT)}) picked its start, the entry itself "
                f"({search['start']['params']})"
            )
    if name == "sbx":
        try:
            import sbx  # noqa: F401
        except ImportError:
            return "sbx-rl is not installed (pip install sbx-rl)"
    return None


class SBXPolicy:
    """An SBX PPO model with its frozen VecNormalize statistics, as agents.rollout plays a
    policy: ``wrap`` a VecEnv in the statistics, ``act`` deterministically on a batch."""

    def __init__(self, model, stats: Path):
        self.model, self.stats = model, stats

    def wrap(self, venv):
        from stable_baselines3.common.vec_env import VecNormalize

        venv = VecNormalize.load(str(self.stats), venv)
        venv.training, venv.norm_reward = False, False
        return venv

    def act(self, obs, state, episode_start, rowwise: bool = False):
        return self.model.predict(obs, deterministic=True)[0], None


def _train_sb3(entry: dict, env_kwargs: dict, steps: int, seed: int, folder: Path, nthread: int):
    from agents import training
    from agents.evaluate import SB3Policy

    hp = folder / "hp.yml"
    hp.write_text(yaml.safe_dump({ENV_ID: {**entry, "n_timesteps": steps}}))
    request = training.TrainRequest(
        env_id=ENV_ID,
        algo="ppo",
        env_kwargs=dict(env_kwargs),
        timesteps=steps,
        seed=seed,
        hyperparams=hp,
        log_dir=folder / "runs",
        no_progress=True,
        nthread=nthread,
        eval_freq=0,
        checkpoint_freq=0,
    )
    t0, c0 = time.perf_counter(), os.times()
    run = training.run(request)
    wall, c1 = time.perf_counter() - t0, os.times()
    return SB3Policy(run / f"{ENV_ID}.zip"), wall, (c1.user - c0.user) + (c1.system - c0.system)


def _train_sbx(entry: dict, env_kwargs: dict, steps: int, seed: int, folder: Path, nthread: int):
    import flax.linen as fnn
    import torch
    from sbx import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.training import make_batch_env, resolve_hyperparams

    hp = resolve_hyperparams({**entry, "n_timesteps": steps}, None, steps, str(HYPERPARAMS))
    kwargs = dict(hp.ppo_kwargs)
    policy_kwargs = dict(kwargs.pop("policy_kwargs", {}) or {})
    act = policy_kwargs.get("activation_fn")
    if act is not None:  # torch's module class -> flax's function of the same name
        policy_kwargs["activation_fn"] = getattr(fnn, act.__name__.lower())
    t0, c0 = time.perf_counter(), os.times()  # (the same span as sb3's training.run: envs, model, learn, save)
    venv = VecNormalize(make_batch_env(ENV_ID, env_kwargs, hp.n_envs, seed, nthread), **(hp.norm_kwargs or {}))
    torch.set_num_threads(1)
    model = PPO(hp.policy, venv, seed=seed, verbose=0, policy_kwargs=policy_kwargs, **kwargs)
    model.learn(steps)
    stats = folder / "vecnormalize.pkl"
    venv.save(str(stats))
    model.save(str(folder / "model.zip"))
    venv.close()
    wall, c1 = time.perf_counter() - t0, os.times()
    return SBXPolicy(model, stats), wall, (c1.user - c0.user) + (c1.system - c0.system)


def child(name: str, steps: int, seed: int, episodes: int, out: Path, nthread: int) -> None:
    """Train and score one candidate; its result to ``out`` (JSON, written then renamed)."""
    from agents.protocol import validation_scores
    from gimball_env.cli import die_with_parent

    die_with_parent()  # (set here, not as a preexec_fn: the parent starts its children from threads)
    entry = entry_of(name)
    with tempfile.TemporaryDirectory() as tmp:
        train = _train_sbx if name == "sbx" else _train_sb3
        policy, wall, cpu = train(entry, env_kwargs_of(name), steps, seed, Path(tmp), nthread)
        score = validation_scores(policy, ENV_ID, env_kwargs_of(name), episodes)
    atomic_write_text(out, json.dumps({"wall_s": wall, "cpu_s": cpu, **score}))


def settings(name: str, steps: int, seed: int, episodes: int, nthread: int) -> dict:
    return {
        "candidate": name,
        "steps": steps,
        "seed": seed,
        "validation_episodes": episodes,
        "entry": entry_of(name),
        "env_kwargs": env_kwargs_of(name),
        "nthread": nthread,
    }


def run_one(key: str, cfg: dict, folder: Path) -> dict:
    out = folder / f"{key}.json"
    cmd = [
        sys.executable,
        __file__,
        "--child",
        cfg["candidate"],
        "--steps",
        str(cfg["steps"]),
        "--seeds",
        str(cfg["seed"]),
        "--validation-episodes",
        str(cfg["validation_episodes"]),
        "--nthread",
        str(cfg["nthread"]),
        "--child-out",
        str(out),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:  # recorded as the candidate's row, not lost with the others' results
        last = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        return {"failed": f"exit {done.returncode}: {last[:200]}"}
    return json.loads(out.read_text())


def render(results: dict, args) -> str:
    lines = [
        "# The learner's own cost: PPO told mu on GimBallFast-v3, each candidate side by side",
        "",
        "Each row is `python benchmarks/learners.py --only CANDIDATE --seeds SEEDS --steps STEPS "
        "--validation-episodes EPISODES` with the row's own settings, kept in the table's JSON (the docstring says "
        f"what each candidate is); {os.cpu_count()} cores, {args.workers} runs at a time (the last run of a command "
        "runs alone once the others have ended, so its wall is the lower). *wall*: the run's (its envs, model, learn "
        "and save); *CPU*: the process's CPU seconds over the same span (every thread); *success*: validation "
        "success over the protocol's cells (EPISODES validation episodes each), mean over seeds. Steps, "
        "validation episodes and the physics' threads per run (0: one per core, each run's) per row: "
        + ", ".join(
            f"{r['settings']['candidate']} s{r['settings']['seed']} {r['settings']['steps']} / "
            f"{r['settings']['validation_episodes']} / {r['settings'].get('nthread', 0)}"
            for r in sorted(
                results.values(), key=lambda r: (r.get("candidate", ""), r.get("settings", {}).get("seed", 0))
            )
            if r and "settings" in r and "wall_s" in r
        )
        + ".",
        "",
        "| candidate | step | seeds | wall (s) | CPU (s) | wall / today's | CPU / today's | validation success "
        "(per seed) | validation return |",
        "|---|---|---|---:|---:|---:|---:|---|---:|",
    ]

    def done(name):
        return [r for r in results.values() if r and r.get("candidate") == name and "wall_s" in r]

    base = done(BASELINE)
    base_wall = sum(r["wall_s"] for r in base) / len(base) if base else math.nan
    base_cpu = sum(r["cpu_s"] for r in base) / len(base) if base else math.nan
    for name in CANDIDATES:
        rows = sorted(done(name), key=lambda r: r["settings"]["seed"])
        step = env_kwargs_of(name).get("timestep", gimball_step())
        step = f"RK4 {1e3 * step:.3g} ms"
        why = next(
            (
                r.get("unavailable") or r.get("failed")
                for r in results.values()
                if r and r.get("candidate") == name and ("unavailable" in r or "failed" in r)
            ),
            None,
        )
        if not rows:
            why = why or unavailable(name)
            if why is None:  # (a candidate this table's command did not ask for)
                continue
            lines.append(f"| {name} | {step} | – | – | – | – | – | {why} | – |")
            continue
        mean = lambda k: sum(r[k] for r in rows) / len(rows)  # noqa: E731
        per_seed = ", ".join(f"{100 * r['success']:.0f} %" for r in rows)
        lines.append(
            f"| {name} | {step} | {', '.join(str(r['settings']['seed']) for r in rows)} | {mean('wall_s'):.0f} | "
            f"{mean('cpu_s'):.0f} | {mean('wall_s') / base_wall:.2f} | {mean('cpu_s') / base_cpu:.2f} | "
            f"{100 * mean('success'):.1f} % ({per_seed}) | {mean('return'):.0f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = ArgumentParser(prog="python benchmarks/learners.py", description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000, help="steps per run (default 1000000)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0], help="training seeds per candidate (default 0)")
    ap.add_argument(
        "--baseline-seeds",
        type=int,
        nargs="+",
        help=f"training seeds of the baseline ({BASELINE}) when it differs from --seeds",
    )
    ap.add_argument("--validation-episodes", type=int, default=1, help="validation episodes per protocol cell")
    ap.add_argument("--workers", type=int, default=2, help="runs at once (default 2)")
    ap.add_argument("--only", nargs="+", choices=CANDIDATES, default=list(CANDIDATES), help="these candidates")
    ap.add_argument("--out", type=Path, default=OUT, help=f"the report (default {OUT.relative_to(ROOT)})")
    ap.add_argument("--child", choices=CANDIDATES, help=argparse_hidden())
    ap.add_argument("--child-out", type=Path, help=argparse_hidden())
    ap.add_argument("--nthread", type=int, default=0, help=argparse_hidden())
    a = ap.parse_args(argv)

    def go(_):
        for what, value in (
            ("--steps", a.steps),
            ("--validation-episodes", a.validation_episodes),
            ("--workers", a.workers),
        ):
            if value < 1:
                raise UsageError(f"{what} must be >= 1, got {value}")
        for what, seeds in (("--seeds", a.seeds), ("--baseline-seeds", a.baseline_seeds or [])):
            if any(seed < 0 for seed in seeds):
                raise UsageError(f"{what} must be >= 0, got {min(seeds)}")
        if a.child is not None:
            return child(a.child, a.steps, a.seeds[0], a.validation_episodes, a.child_out, a.nthread)
        store = a.out.with_suffix(".json")
        results = json.loads(store.read_text()) if store.is_file() else {}
        todo = {}
        nthread = max((os.cpu_count() or 1) // a.workers, 1)  # (the pipeline's: cores // workers each)
        for name in a.only:
            for seed in a.baseline_seeds if name == BASELINE and a.baseline_seeds else a.seeds:
                key, cfg = f"{name}_s{seed}", settings(name, a.steps, seed, a.validation_episodes, nthread)
                why = unavailable(name)
                if why is not None:
                    results[key] = {**cfg, "unavailable": why}
                elif results.get(key, {}).get("settings") != cfg or "failed" in results[key]:  # a failure runs again
                    todo[key] = cfg
        with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(a.workers) as pool:
            futures = {pool.submit(run_one, key, cfg, Path(tmp)): key for key, cfg in todo.items()}
            for fut in as_completed(futures):  # each result kept as it finishes
                key = futures[fut]
                results[key] = {"settings": todo[key], "candidate": todo[key]["candidate"], **fut.result()}
                atomic_write_text(store, json.dumps(results, indent=1, sort_keys=True))
                r = results[key]
                print(
                    f"{key}: {r['failed']}"
                    if "failed" in r
                    else f"{key}: {r['wall_s']:.0f} s, validation success {100 * r['success']:.1f} %",
                    flush=True,
                )
        atomic_write_text(store, json.dumps(results, indent=1, sort_keys=True))
        atomic_write_text(a.out, render(results, a))
        print(f"wrote {a.out}")

    return run_cli("python benchmarks/learners.py", go, None)


def argparse_hidden():
    import argparse

    return argparse.SUPPRESS


if __name__ == "__main__":
    main()
