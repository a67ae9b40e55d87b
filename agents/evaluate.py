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

import numpy as np

import gimball_env  # noqa: F401  (registers GimBall-v0)
from agents.cli import ArgumentParser, UsageError, check_env_id, check_kwargs, parse_kv, run as run_cli
from gimball_env.cli import console_entry
from agents.runs import (
    frame_stack,
    load_model,
    load_stats,
    model_algo,
    MODEL_CHOICES,
    resolve_policy_files,
    run_config,
    task_kwargs,
    trained_normalized,
    vec_env_wrapper,
)
from gimball_env.files import atomic_write_text
from gimball_env.paths import PATHS

from agents.protocol import TIGHT_BEND_ACCEL  # noqa: F401  (defined with the protocol's metrics)
from agents.controllers import CONTROLLERS, ROBOT_SETS
from agents.seeds import QUICK_CHECK_SEED

# the quick check's first seed: not a held-out set (agents/seeds.py says why; the protocol's sets are)
HELD_OUT_SEED = QUICK_CHECK_SEED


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
    """A PPO or RecurrentPPO .zip with its VecNormalize observation statistics, run as SB3
    trained it: :meth:`wrap` puts a VecEnv in SB3's own ``VecNormalize`` (the saved statistics,
    frozen; rewards raw) and ``VecFrameStack`` (the run's ``frame_stack``), and :meth:`act`
    gives the deterministic actions of a batch of observations, an LSTM's state carried per
    env with ``episode_start`` (agents.rollout plays episodes with both).  Called as
    ``policy(obs, env)`` on one env's observations (the controllers' interface, for the
    viewer), it normalises and stacks with the same SB3 code, one env at a time.

    ``path``: an agent/run directory or a .zip (``model``: which of a run directory's models,
    agents.runs.MODEL_CHOICES); ``stats``: its VecNormalize file when it
    is not the one saved beside the model (e.g. a checkpoint's). A policy trained with
    VecNormalize (its config.yml says so, or there is no config.yml to say otherwise)
    is refused when no statistics can be found, unless ``allow_unnormalized``: without
    them its observations reach it unscaled and it acts on nonsense."""

    def __init__(
        self,
        path: Path,
        device: str = "cpu",
        stats: Path | None = None,
        allow_unnormalized: bool = False,
        model: str = "best",
    ):
        zip_path, found = resolve_policy_files(Path(path), model)
        stats = Path(stats) if stats is not None else found
        self.model = load_model(zip_path, "--policy", device=device)
        config, cfg_path = run_config(zip_path)
        self.normalizer = None  # the saved VecNormalize (its statistics), when it normalises observations
        self.frame_stack = frame_stack(config)
        want = self.model.observation_space.shape  # one observation's statistics: stacking comes after them
        want = (want[0] // self.frame_stack, *want[1:])
        if stats is not None:
            if not stats.is_file():
                raise UsageError(f"--stats: {stats} does not exist")
            vn = load_stats(stats, "--stats")
            if vn.obs_rms.mean.shape != want:
                raise UsageError(
                    f"--stats: {stats} holds statistics of observations of shape {vn.obs_rms.mean.shape}, "
                    f"but {zip_path} takes {want}: they are not this model's"
                )
            if vn.norm_obs:
                self.normalizer = vn
        elif not allow_unnormalized and trained_normalized(config) is not False:
            why = (
                f"its {cfg_path} says it was trained with VecNormalize"
                if config is not None
                else "there is no config.yml to say it was trained without VecNormalize"
            )
            raise UsageError(
                f"--policy: no VecNormalize statistics saved with {zip_path}, and {why}. Name them "
                "with --stats FILE, or pass --unnormalized to run it on raw observations anyway"
            )
        self.stats = stats
        self.recurrent = model_algo(zip_path) == "ppo_lstm"
        self._stack, self._state, self._start = None, None, True
        self.name = str(zip_path)
        self.task = task_kwargs(zip_path)
        self.env_id = (config or {}).get("env_id")  # the env id it was trained on (its config.yml)
        self.wrapper = vec_env_wrapper(config)  # e.g. the residual over the model-based controller
        self._base = None  # its controller, when called one env at a time

    @property
    def obs_rms(self):
        """The saved observation statistics (SB3's RunningMeanStd), or None without them."""
        return None if self.normalizer is None else self.normalizer.obs_rms

    def check(self, observation_space) -> None:
        """Refuse an env whose observations this model does not take (one observation's shape)."""
        want, got = self.model.observation_space.shape, observation_space.shape
        got = (got[0] * self.frame_stack, *got[1:])
        if want != got:
            raise UsageError(
                f"{self.name} takes observations of shape {want}, the env gives {got}"
                + (f" ({self.frame_stack} stacked)" if self.frame_stack > 1 else "")
                + ": evaluate it on the task "
                f"it was trained for (its config.yml env_kwargs {self.task}; observe_friction adds one entry)"
            )

    def wrap(self, venv):
        """``venv`` in the wrappers this policy was trained in: SB3's VecNormalize with its
        statistics (a copy: frozen, rewards raw) and VecFrameStack."""
        from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

        self.check(venv.observation_space)
        if self.wrapper is not None:  # below VecNormalize, as train.py wrapped it
            venv = self.wrapper(venv)
        if self.normalizer is not None:
            venv = VecNormalize.load(str(self.stats), venv)  # (read again: a wrapper owns its statistics)
            venv.training, venv.norm_reward = False, False
        return VecFrameStack(venv, self.frame_stack) if self.frame_stack > 1 else venv

    def act(self, obs, state, episode_start, rowwise: bool = False):
        """(actions, state) for a batch of (normalised, stacked) observations: the model's
        deterministic ``predict``, on the whole batch or, with ``rowwise``, one row at a time
        (to the bit what one env alone gets)."""
        if not rowwise or len(obs) == 1:
            if self.recurrent:
                return self.model.predict(obs, state=state, episode_start=episode_start, deterministic=True)
            return self.model.predict(obs, deterministic=True)[0], None
        if not self.recurrent:
            return self._rows(obs), None
        rows, states = [], []
        for i in range(len(obs)):
            s = None if state is None else tuple(x[:, i : i + 1] for x in state)
            a, s = self.act(obs[i : i + 1], s, episode_start[i : i + 1])
            rows.append(a)
            states.append(s)
        new = (
            None
            if states[0] is None
            else tuple(np.concatenate([s[k] for s in states], axis=1) for k in range(len(states[0])))
        )
        return np.concatenate(rows), new

    def _rows(self, obs):
        """``model.predict`` of each row alone, stacked: the steps of SB3's BasePolicy.predict
        done once for the batch (eval mode, the tensor, the action's clip to its box) and only
        the network's forward row by row, each row a (1, obs) tensor as predict makes it (so the
        same bits as predict on one row: tests/test_rollout.py), at a fraction of the cost."""
        import torch as th
        from gymnasium import spaces

        policy = self.model.policy
        policy.set_training_mode(False)
        tensor, _ = policy.obs_to_tensor(obs)
        with th.no_grad():
            out = th.cat([policy._predict(tensor[i : i + 1], deterministic=True) for i in range(len(obs))])
        actions = out.cpu().numpy().reshape((-1, *policy.action_space.shape))
        if isinstance(policy.action_space, spaces.Box):
            if policy.squash_output:
                return policy.unscale_action(actions)
            return np.clip(actions, policy.action_space.low, policy.action_space.high)
        return actions

    def reset(self, env):
        self.check(env.observation_space)
        self._stack, self._state, self._start = None, None, True
        if self.wrapper is not None:
            from agents.residual import make_controller

            self._base = make_controller()
            self._base.reset(env)

    def __call__(self, obs, env):
        from stable_baselines3.common.vec_env.stacked_observations import StackedObservations

        base = None if self._base is None else self._base(obs, env)  # the residual's controller, on the raw observation
        obs = np.asarray(obs)[None]
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        if self.frame_stack > 1:  # VecFrameStack's own stacking
            if self._stack is None:
                self._stack = StackedObservations(1, self.frame_stack, env.observation_space)
                obs = self._stack.reset(obs)
            else:
                obs, _ = self._stack.update(obs, np.zeros(1, bool), [{}])
        action, self._state = self.act(obs, self._state, np.array([self._start]))
        self._start = False
        if base is not None:
            from agents.residual import residual_action

            return residual_action(base, action[0], getattr(self.wrapper, "SCALE", 1.0))
        return action[0]


class ConstantPolicy:
    def __init__(self, kind: str, seed: int = 0):
        self.kind, self.rng, self.name = kind, np.random.default_rng(seed), kind

    def reset(self, env):
        pass

    def __call__(self, obs, env):
        if self.kind == "zero":
            return np.zeros(2, np.float32)
        return self.rng.uniform(-1, 1, 2).astype(np.float32)


def make_policy(
    spec: str, device: str = "cpu", stats: Path | None = None, allow_unnormalized: bool = False, model: str = "best"
):
    if spec in ("zero", "random") + CONTROLLERS and stats is not None:
        raise UsageError(f"--stats applies to a trained policy, not to {spec!r}")
    if spec in ("zero", "random"):
        return ConstantPolicy(spec)
    if spec in CONTROLLERS:
        from agents.model_based import ModelBasedController

        # model-based-nominal: planning with the nominal robot, not the episode's (robot_randomization)
        return ModelBasedController(told_robot=spec == "model-based")
    from agents.load import agent_path  # a shipped agent by name (ppo_robust), else a path

    return SB3Policy(agent_path(spec), device=device, stats=stats, allow_unnormalized=allow_unnormalized, model=model)


def policy_env_id(policy, env_id: str | None = None) -> str:
    """The env id a policy runs on: ``env_id`` when given, else the one its run trained on
    (its config.yml), else GimBall-v0. A policy trained on GimBallIce-v0 keeps its zones and
    its friction range: they are that id's registered kwargs, not in its run's env_kwargs."""
    return env_id or getattr(policy, "env_id", None) or "GimBall-v0"


def run_episodes(
    policy, env_kwargs: dict, episodes: int, seed: int = HELD_OUT_SEED, traces: bool = False, env_id: str | None = None
) -> tuple[EvalRow, list[dict]]:
    """Deterministic episodes on seeds ``seed ..`` of ``policy_env_id(policy, env_id)``
    (agents.rollout.play: side by side in one batch for a trained policy): the table row,
    pooled over every stable step of every episode, and one dict per episode (with
    ``traces``: its per-step progress, speed, slip speed and path curvature)."""
    from agents.rollout import play

    eps = play(policy, policy_env_id(policy, env_id), env_kwargs, range(seed, seed + episodes))
    per_episode, lag, ratio = [], [], []
    for ep in eps:
        c = ep.columns
        covered = c["progress"] - ep.start_progress
        lag.append(np.abs(ep.target_speed * np.cumsum(np.full(len(covered), ep.dt)) - covered))
        ratio.append(ep.covered / (ep.target_speed * ep.time))
        per_episode.append(
            {
                "seed": ep.seed,
                "return": ep.return_,
                "steps": ep.steps,
                "terminated": ep.terminated,
                "cross_track_mean": float(np.mean(np.abs(c["cross_track_error"]))),
            }
        )
        if traces:
            per_episode[-1].update(
                progress=covered.tolist(),
                speed=c["speed"].tolist(),
                slip_speed=c["slip_speed"].tolist(),
                path_curvature=c["path_curvature"].tolist(),
            )
    pooled = {k: np.concatenate([ep.columns[k] for ep in eps]) for k in eps[0].columns}
    returns = [ep.return_ for ep in eps]
    xte, speed, slip = np.abs(pooled["cross_track_error"]), pooled["speed"], pooled["slip_speed"]
    tight = eps[0].target_speed ** 2 * np.abs(pooled["path_curvature"]) > TIGHT_BEND_ACCEL
    row = EvalRow(
        contact_model=env_kwargs.get("contact_model", "point"),
        friction=float(env_kwargs.get("friction", 0.2)),
        episodes=episodes,
        return_mean=float(np.mean(returns)),
        return_std=float(np.std(returns)),
        cross_track_mean=float(np.mean(xte)),
        cross_track_max=float(np.max(xte)),
        speed_mean=float(np.mean(speed)),
        slip_mean=float(np.mean(slip)),
        slip_max=float(np.max(slip)),
        slipping_fraction=float(np.mean(pooled["slipping"])),
        terminated=sum(ep.terminated for ep in eps),
        progress_ratio=float(np.mean(ratio)),
        lag_mean=float(np.mean(np.concatenate(lag))),
        tight_bend_speed=float(np.mean(speed[tight])) if tight.any() else float("nan"),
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
    ap = ArgumentParser(
        prog="python -m agents.evaluate",
        description=__doc__.splitlines()[0],
    )
    ap.add_argument(
        "--policy",
        required=True,
        nargs="+",
        help="shipped agent name (ppo_robust), run/agent dir, .zip, 'model-based', 'zero' or 'random'; "
        "with --protocol, several: one per training seed",
    )
    ap.add_argument(
        "--protocol",
        choices=["test"],
        default=None,
        help="test: the fixed held-out test set of agents/protocol.py (curvature x friction x contact "
        "buckets, success rate, IQM and 95%% bootstrap intervals over the policies); --episodes per bucket",
    )
    ap.add_argument(
        "--robots",
        choices=list(ROBOT_SETS),
        default=None,
        help="with --protocol: the test robots, the task's own (nominal, the default) or one drawn per "
        "test seed from the 'hard' ranges (perturbed; agents/protocol.py)",
    )
    _policy_task_arguments(ap)
    _episode_arguments(ap)
    return ap


def _policy_task_arguments(ap) -> None:
    """How the policy is played: its env id, its statistics and which model file of a run folder."""
    ap.add_argument("--env-id", default=None, help="the task's env id (default: the policy's own, from its config.yml)")
    ap.add_argument(
        "--stats", type=Path, default=None, help="VecNormalize statistics (default: those saved with the model)"
    )
    ap.add_argument(
        "--model",
        choices=MODEL_CHOICES,
        default="best",
        help="which model of a run folder: best (its best evaluation's during training, best_model.zip) or "
        "final (its last, <env-id>.zip, what the baselines pipeline records) (default: best)",
    )
    ap.add_argument(
        "--unnormalized",
        action="store_true",
        help="run a policy trained with VecNormalize without its statistics (diagnosis only)",
    )


def _episode_arguments(ap) -> None:
    """The cells and episodes played, and where the rows go."""
    ap.add_argument("--friction", type=float, nargs="+", default=[0.2], help="floor friction coefficients mu")
    ap.add_argument("--contact", nargs="+", default=["point"], choices=["point", "patch"], help="contact models")
    ap.add_argument("--path", default="random", choices=list(PATHS), help="reference path")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per (contact, mu) cell")
    ap.add_argument(
        "--seed",
        type=int,
        default=HELD_OUT_SEED,
        help="first seed of the quick check (not a held-out set: agents/seeds.py; the protocol's sets are)",
    )
    ap.add_argument(
        "--env-kwargs",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="change the policy's task (default: the task of its config.yml)",
    )
    ap.add_argument("--json", type=Path, default=None, help="also write the rows as JSON")
    ap.add_argument("--device", default="cpu", help="torch device")


def main(argv=None):
    return run_cli("python -m agents.evaluate", _main, argv)


def _main(argv=None):
    args = build_parser().parse_args(argv)
    one_torch_thread()
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    extra = parse_kv(args.env_kwargs)
    if args.robots is not None and args.protocol is None:
        raise UsageError("--robots: the test robot sets are the protocol's; use it with --protocol test")
    if args.protocol is not None:
        args.robots = args.robots or "nominal"
        return _protocol(args, extra)
    if len(args.policy) > 1:
        raise UsageError("--policy: several policies only with --protocol (one per training seed)")
    policy = make_policy(
        args.policy[0], args.device, stats=args.stats, allow_unnormalized=args.unnormalized, model=args.model
    )
    task = getattr(policy, "task", {})  # a trained policy's own task; --env-kwargs change it
    grid = [
        {**task, "contact_model": c, "friction": mu, "path": args.path, **extra}
        for c in args.contact
        for mu in args.friction
    ]
    for kw in grid:  # every cell checked before the first episode runs
        check_kwargs(kw)
    env_id = policy_env_id(policy, args.env_id)
    if args.env_id is not None:
        check_env_id(env_id)
    rows = [run_episodes(policy, kw, args.episodes, args.seed, env_id=env_id)[0] for kw in grid]
    print(
        f"policy: {getattr(policy, 'name', args.policy[0])}, {env_id}, task: {task or 'defaults'}, path: {args.path}, "
        f"seeds {args.seed}..{args.seed + args.episodes - 1}"
    )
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
    policies = [
        make_policy(p, args.device, stats=args.stats, allow_unnormalized=args.unnormalized, model=args.model)
        for p in args.policy
    ]
    tasks = {repr(getattr(p, "task", {})) for p in policies}
    if len(tasks) > 1:
        raise UsageError(
            f"--policy: the policies were trained on different tasks {sorted(tasks)}; the protocol "
            "aggregates runs of one task"
        )
    task = {k: v for k, v in getattr(policies[0], "task", {}).items()}
    ids = {policy_env_id(p) for p in policies if getattr(p, "env_id", None)}
    if len(ids) > 1 and args.env_id is None:
        raise UsageError(
            f"--policy: the policies were trained on different env ids {sorted(ids)}; the protocol "
            "aggregates runs of one task"
        )
    env_id = policy_env_id(policies[0], args.env_id)
    check_env_id(env_id)
    for key in ("friction", "contact_model"):
        if key in {**task, **extra}:
            raise UsageError(f"--env-kwargs {key}: the protocol sets it per bucket")
    for key in pr.HARDWARE_KWARGS:
        if key in extra:
            raise UsageError(f"--env-kwargs {key}: the protocol sets it by its robot set (--robots)")
    kwargs = pr.robot_set_kwargs({**task, **extra}, args.robots)
    check_kwargs({**kwargs, "friction": 0.2})
    seeds = pr.held_out_set(env_id, kwargs, args.episodes)
    results = pr.run_protocol(policies, env_id, kwargs, args.episodes, seeds=seeds)
    print(
        f"protocol test: {env_id} {kwargs or ''}, {args.robots} robots, {len(policies)} run(s), "
        f"{args.episodes} episodes per bucket, "
        f"test set sha256 {pr.held_out_hash(env_id, kwargs, seeds)[:16]}"
    )
    print(pr.format_protocol(results))
    if args.json:
        atomic_write_text(
            args.json,
            json.dumps(
                pr.results_record(policies, env_id, kwargs, args.episodes, seeds, results, robots=args.robots), indent=1
            ),
        )
    return results


def one_torch_thread():
    """One env, one small network, a call per step: torch's own threads only contend (with
    the physics and with a training run beside it), as train.py also decides."""
    try:
        import torch
    except ImportError:  # (the analytic controllers need no torch)
        return
    torch.set_num_threads(1)


cli = console_entry(main)  # the console script (pyproject.toml)

if __name__ == "__main__":
    main()
