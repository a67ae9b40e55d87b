"""Evaluate a policy on GimBall-v0 across friction settings and contact models.

    python -m agents.evaluate --policy runs/ppo/GimBall-v0_1          # a run dir or a .zip
    python -m agents.evaluate --policy model-based                     # the analytic controller
    python -m agents.evaluate --policy zero --friction 0.05 0.2 1.0 --contact point patch

Runs deterministic episodes on held-out seeds (default 1000..), prints one
table row per (contact model, friction): mean +- std return, mean and max
cross-track error, mean speed, mean and max slip speed, fraction of time
slipping, and episodes terminated early.

A policy .zip and its VecNormalize .pkl are unpickled: they can run code, so
load only files you trust; only the paths you name are loaded.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401  (registers GimBall-v0)
from agents.cli import ArgumentParser, UsageError, check_kwargs, parse_kv, run as run_cli
from gimball_env.cli import console_entry
from agents.runs import (frame_stack, load_model, load_stats, model_algo, resolve_policy_files, run_config, task_kwargs,
                         trained_normalized)
from gimball_env.files import atomic_write_text
from gimball_env.paths import PATHS

from agents.protocol import TIGHT_BEND_ACCEL  # noqa: F401  (defined with the protocol's metrics)
HELD_OUT_SEED = 1000  # training uses seeds < 1000 (train.py: seed, seed + 10000 for its eval env... see README)


@dataclass
class EvalRow:
    contact_model: str
    friction: float
    episodes: int
    return_mean: float
    return_std: float
    cross_track_mean: float
    cross_track_max: float
    speed_mean: float
    slip_mean: float
    slip_max: float
    slipping_fraction: float
    terminated: int
    progress_ratio: float  # path covered / (target speed x time): 1 = on schedule
    lag_mean: float  # mean |target speed x t - progress| (m): how far behind schedule
    tight_bend_speed: float  # mean speed where target_speed^2 |curvature| > TIGHT_BEND_ACCEL (nan: none)
    tight_bend_fraction: float  # fraction of steps on such bends


class SB3Policy:
    """A PPO or RecurrentPPO .zip with its VecNormalize observation statistics, applied by hand per env.

    A policy with memory keeps it per episode, as SB3's VecEnvs give it during training:
    a frame-stacked one (its run's ``frame_stack``) sees the last k normalised observations,
    zeros before the episode's first (VecFrameStack's reset); a recurrent one carries its
    LSTM state from step to step, reset at the episode's start (``episode_start``).

    ``path``: an agent/run directory or a .zip; ``stats``: its VecNormalize file when it
    is not the one saved beside the model (e.g. a checkpoint's). A policy trained with
    VecNormalize (its config.yml says so, or there is no config.yml to say otherwise)
    is refused when no statistics can be found, unless ``allow_unnormalized``: without
    them its observations reach it unscaled and it acts on nonsense."""

    def __init__(self, path: Path, device: str = "cpu", stats: Path | None = None, allow_unnormalized: bool = False):
        zip_path, found = resolve_policy_files(Path(path))
        stats = Path(stats) if stats is not None else found
        self.model = load_model(zip_path, "--policy", device=device)
        config, cfg_path = run_config(zip_path)
        self.obs_rms, self.clip_obs, self.epsilon = None, 10.0, 1e-8
        self.frame_stack = frame_stack(config)
        want = self.model.observation_space.shape  # one observation's statistics: stacking comes after them
        want = (want[0] // self.frame_stack, *want[1:])
        if stats is not None:
            if not stats.is_file():
                raise UsageError(f"--stats: {stats} does not exist")
            vn = load_stats(stats, "--stats")
            if vn.obs_rms.mean.shape != want:
                raise UsageError(f"--stats: {stats} holds statistics of observations of shape {vn.obs_rms.mean.shape}, "
                                 f"but {zip_path} takes {want}: they are not this model's")  # fmt: skip
            if vn.norm_obs:
                self.obs_rms, self.clip_obs, self.epsilon = vn.obs_rms, vn.clip_obs, vn.epsilon
        elif not allow_unnormalized and trained_normalized(config) is not False:
            why = (f"its {cfg_path} says it was trained with VecNormalize" if config is not None
                   else "there is no config.yml to say it was trained without VecNormalize")  # fmt: skip
            raise UsageError(f"--policy: no VecNormalize statistics saved with {zip_path}, and {why}. Name them "
                             "with --stats FILE, or pass --unnormalized to run it on raw observations anyway")  # fmt: skip
        self.stats = stats
        self.recurrent = model_algo(zip_path) == "ppo_lstm"
        self._stack = self._state = None
        self.name = str(zip_path)
        self.task = task_kwargs(zip_path)
        self.env_id = (config or {}).get("env_id")  # the env id it was trained on (its config.yml)

    def reset(self, env):
        want, got = self.model.observation_space.shape, env.observation_space.shape
        got = (got[0] * self.frame_stack, *got[1:])
        if want != got:
            raise UsageError(
                f"{self.name} takes observations of shape {want}, the env gives {got}"
                + (f" ({self.frame_stack} stacked)" if self.frame_stack > 1 else "") + ": evaluate it on the task "
                f"it was trained for (its config.yml env_kwargs {self.task}; observe_friction adds one entry)"
            )
        self._stack = np.zeros(want, np.float32) if self.frame_stack > 1 else None
        self._state, self._start = None, True

    def __call__(self, obs, env):
        if self.obs_rms is not None:
            obs = np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon), -self.clip_obs, self.clip_obs)
        if self._stack is not None:  # VecFrameStack: shift left by one observation, newest last
            n = obs.shape[-1]
            self._stack[:-n] = self._stack[n:]
            self._stack[-n:] = obs
            obs = self._stack
        if self.recurrent:
            action, self._state = self.model.predict(obs, state=self._state, episode_start=np.array([self._start]),
                                                     deterministic=True)  # fmt: skip
            self._start = False
            return action
        action, _ = self.model.predict(obs, deterministic=True)
        return action


class ConstantPolicy:
    def __init__(self, kind: str, seed: int = 0):
        self.kind, self.rng, self.name = kind, np.random.default_rng(seed), kind

    def reset(self, env):
        pass

    def __call__(self, obs, env):
        if self.kind == "zero":
            return np.zeros(2, np.float32)
        return self.rng.uniform(-1, 1, 2).astype(np.float32)


def make_policy(spec: str, device: str = "cpu", stats: Path | None = None, allow_unnormalized: bool = False):
    if spec in ("zero", "random", "model-based") and stats is not None:
        raise UsageError(f"--stats applies to a trained policy, not to {spec!r}")
    if spec in ("zero", "random"):
        return ConstantPolicy(spec)
    if spec == "model-based":
        from agents.model_based import ModelBasedController

        return ModelBasedController()
    from agents.load import agent_path  # a shipped agent by name (ppo_robust), else a path

    return SB3Policy(agent_path(spec), device=device, stats=stats, allow_unnormalized=allow_unnormalized)


def policy_env_id(policy, env_id: str | None = None) -> str:
    """The env id a policy runs on: ``env_id`` when given, else the one its run trained on
    (its config.yml), else GimBall-v0. A policy trained on GimBallIce-v0 keeps its zones and
    its friction range: they are that id's registered kwargs, not in its run's env_kwargs."""
    return env_id or getattr(policy, "env_id", None) or "GimBall-v0"


def run_episodes(policy, env_kwargs: dict, episodes: int, seed: int = HELD_OUT_SEED,
                 traces: bool = False, env_id: str | None = None) -> tuple[EvalRow, list[dict]]:  # fmt: skip
    """Deterministic episodes on seeds ``seed ..`` of ``policy_env_id(policy, env_id)``: the
    table row, and one dict per episode (with ``traces``: its per-step progress, speed, slip
    speed and path curvature)."""
    env = gym.make(policy_env_id(policy, env_id), **env_kwargs)
    returns, terminated = [], 0
    xte, speed, slip, slipping, lag, ratio, tight = [], [], [], [], [], [], []
    per_episode = []
    for ep in range(episodes):
        obs, info = env.reset(seed=seed + ep)
        u = env.unwrapped
        policy.reset(u)
        total, done = 0.0, False
        ep_xte, trace = [], []
        bend = u.target_speed**2
        s0, t = u.path_progress, 0.0
        while not done:
            obs, r, term, trunc, info = env.step(policy(obs, env.unwrapped))
            total += r
            done = term or trunc
            t += u.dt
            lag.append(abs(u.target_speed * t - (info["progress"] - s0)))
            ep_xte.append(abs(info.get("cross_track_error", np.nan)))
            xte.append(ep_xte[-1])
            speed.append(info.get("speed", np.nan))
            slip.append(info.get("slip_speed", np.nan))
            slipping.append(info.get("slipping", False))
            tight.append(bend * abs(info["path_curvature"]) > TIGHT_BEND_ACCEL)
            if traces:
                trace.append((info["progress"] - s0, info["speed"], info["slip_speed"], info["path_curvature"]))
        terminated += int(term)
        returns.append(total)
        ratio.append((info["progress"] - s0) / (u.target_speed * t))
        per_episode.append({"seed": seed + ep, "return": total, "cross_track_mean": float(np.mean(ep_xte)),
                            "steps": len(ep_xte), "terminated": bool(term)})  # fmt: skip
        if traces:
            per_episode[-1].update(zip(("progress", "speed", "slip_speed", "path_curvature"), map(list, zip(*trace))))
    env.close()
    row = EvalRow(
        contact_model=env_kwargs.get("contact_model", "point"),
        friction=float(env_kwargs.get("friction", 0.2)),
        episodes=episodes,
        return_mean=float(np.mean(returns)),
        return_std=float(np.std(returns)),
        cross_track_mean=float(np.nanmean(xte)),
        cross_track_max=float(np.nanmax(xte)),
        speed_mean=float(np.nanmean(speed)),
        slip_mean=float(np.nanmean(slip)),
        slip_max=float(np.nanmax(slip)),
        slipping_fraction=float(np.mean(slipping)),
        terminated=terminated,
        progress_ratio=float(np.mean(ratio)),
        lag_mean=float(np.mean(lag)),
        tight_bend_speed=float(np.mean(np.asarray(speed)[tight])) if any(tight) else float("nan"),
        tight_bend_fraction=float(np.mean(tight)),
    )
    return row, per_episode


def _bend(r: EvalRow) -> str:
    if not r.tight_bend_fraction:
        return "– (none)"
    return f"{r.tight_bend_speed:.3f} ({100 * r.tight_bend_fraction:.0f} %)"


def format_table(rows: list[EvalRow]) -> str:
    lines = [
        "| contact | μ | episodes | return | cross-track mean / max (cm) | progress / schedule | speed (m/s) "
        "| speed on tight bends (m/s, share of time) | slip mean / max (cm/s) | time slipping | terminated early |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.contact_model} | {r.friction:g} | {r.episodes} | {r.return_mean:.0f} ± {r.return_std:.0f} "
            f"| {100 * r.cross_track_mean:.2f} / {100 * r.cross_track_max:.1f} | {r.progress_ratio:.3f} | {r.speed_mean:.3f} "
            f"| {_bend(r)} | {100 * r.slip_mean:.3f} / {100 * r.slip_max:.1f} | {100 * r.slipping_fraction:.1f} % | {r.terminated} |"
        )
    return "\n".join(lines)


def build_parser():
    ap = ArgumentParser(prog="python -m agents.evaluate", description=__doc__.splitlines()[0],
                                 )  # fmt: skip
    ap.add_argument("--policy", required=True, nargs="+",
                    help="shipped agent name (ppo_robust), run/agent dir, .zip, 'model-based', 'zero' or 'random'; "
                         "with --protocol, several: one per training seed")
    ap.add_argument("--protocol", choices=["test"], default=None,
                    help="test: the fixed held-out test set of agents/protocol.py (curvature x friction x contact "
                         "buckets, success rate, IQM and 95%% bootstrap intervals over the policies); --episodes per bucket")
    ap.add_argument("--env-id", default=None, help="the task's env id (default: the policy's own, from its config.yml)")
    ap.add_argument("--stats", type=Path, default=None, help="VecNormalize statistics (default: those saved with the model)")
    ap.add_argument("--unnormalized", action="store_true",
                    help="run a policy trained with VecNormalize without its statistics (diagnosis only)")
    ap.add_argument("--friction", type=float, nargs="+", default=[0.2], help="floor friction coefficients mu")
    ap.add_argument("--contact", nargs="+", default=["point"], choices=["point", "patch"], help="contact models")
    ap.add_argument("--path", default="random", choices=list(PATHS), help="reference path")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per (contact, mu) cell")
    ap.add_argument("--seed", type=int, default=HELD_OUT_SEED, help="first held-out seed")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                    help="change the policy's task (default: the task of its config.yml)")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows as JSON")
    ap.add_argument("--device", default="cpu", help="torch device")
    return ap


def main(argv=None):
    return run_cli("python -m agents.evaluate", _main, argv)


def _main(argv=None):
    args = build_parser().parse_args(argv)
    _one_torch_thread()
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    extra = parse_kv(args.env_kwargs)
    if args.protocol is not None:
        return _protocol(args, extra)
    if len(args.policy) > 1:
        raise UsageError("--policy: several policies only with --protocol (one per training seed)")
    policy = make_policy(args.policy[0], args.device, stats=args.stats, allow_unnormalized=args.unnormalized)
    task = getattr(policy, "task", {})  # a trained policy's own task; --env-kwargs change it
    grid = [{**task, "contact_model": c, "friction": mu, "path": args.path, **extra}
            for c in args.contact for mu in args.friction]  # fmt: skip
    for kw in grid:  # every cell checked before the first episode runs
        check_kwargs(kw)
    env_id = policy_env_id(policy, args.env_id)
    if args.env_id is not None:
        _check_env_id(env_id)
    rows = [run_episodes(policy, kw, args.episodes, args.seed, env_id=env_id)[0] for kw in grid]
    print(f"policy: {getattr(policy, 'name', args.policy[0])}, {env_id}, task: {task or 'defaults'}, path: {args.path}, "
          f"seeds {args.seed}..{args.seed + args.episodes - 1}")  # fmt: skip
    print(format_table(rows))
    if args.json:
        atomic_write_text(args.json, json.dumps([asdict(r) for r in rows], indent=1))
    return rows


def _protocol(args, extra: dict):
    """--protocol test: every policy on the fixed held-out test set of its task."""
    from agents import protocol as pr

    for name in ("friction", "contact", "path"):
        if getattr(args, name) != build_parser().get_default(name):
            raise UsageError(f"--{name}: the protocol fixes its own buckets; drop --{name}")
    if args.seed != HELD_OUT_SEED:
        raise UsageError(f"--seed: the protocol's seeds are fixed (from {pr.TEST_SEED}); drop --seed")
    policies = [make_policy(p, args.device, stats=args.stats, allow_unnormalized=args.unnormalized) for p in args.policy]
    tasks = {repr(getattr(p, "task", {})) for p in policies}
    if len(tasks) > 1:
        raise UsageError(f"--policy: the policies were trained on different tasks {sorted(tasks)}; the protocol "
                         "aggregates runs of one task")  # fmt: skip
    task = {k: v for k, v in getattr(policies[0], "task", {}).items()}
    ids = {policy_env_id(p) for p in policies if getattr(p, "env_id", None)}
    if len(ids) > 1 and args.env_id is None:
        raise UsageError(f"--policy: the policies were trained on different env ids {sorted(ids)}; the protocol "
                         "aggregates runs of one task")  # fmt: skip
    env_id = policy_env_id(policies[0], args.env_id)
    _check_env_id(env_id)
    kwargs = {**task, **extra}
    for key in ("friction", "contact_model"):
        if key in kwargs:
            raise UsageError(f"--env-kwargs {key}: the protocol sets it per bucket")
    check_kwargs({**kwargs, "friction": 0.2})
    seeds = pr.held_out_set(env_id, kwargs, args.episodes)
    results = pr.run_protocol(policies, env_id, kwargs, args.episodes, seeds=seeds)
    print(f"protocol test: {env_id} {kwargs or ''}, {len(policies)} run(s), {args.episodes} episodes per bucket, "
          f"test set sha256 {pr.held_out_hash(env_id, kwargs, seeds)[:16]}")
    print(pr.format_protocol(results))
    if args.json:
        atomic_write_text(args.json, json.dumps(pr.results_record(policies, env_id, kwargs, args.episodes, seeds, results),
                                                indent=1))  # fmt: skip
    return results


def _one_torch_thread():
    """One env, one small network, a call per step: torch's own threads only contend (with
    the physics and with a training run beside it), as train.py also decides."""
    try:
        import torch
    except ImportError:  # (the analytic controllers need no torch)
        return
    torch.set_num_threads(1)


def _check_env_id(env_id: str):
    try:
        gym.spec(env_id)
    except gym.error.Error as e:
        raise UsageError(f"--env-id: {e}") from None


cli = console_entry(main)  # the console script (pyproject.toml)

if __name__ == "__main__":
    main()
