"""Training as a library: a run's configuration validated into a :class:`Plan`, and
:func:`train`, which runs it and returns the run folder.

``train.py`` is the command line over this module (its flags are :class:`TrainRequest`'s
fields), as the rl-zoo's ``train.py`` is over its ``ExperimentManager``; the baselines
pipeline (``agents.baselines``) calls it in-process::

    from agents.training import TrainRequest, plan_run, train
    plan = plan_run(TrainRequest(env_id="GimBallFast-v1", timesteps=20_000, seed=3, log_dir=Path("runs")))
    run = train(plan)   # runs/ppo/GimBallFast-v1_<n>/

What a run writes, how it stops on SIGINT/SIGTERM, resumes (``resume=``) and warm-starts
(``trained_agent=``) is described in ``train.py``'s docstring and help. Every input
is checked by :func:`plan_run` before anything is written; an input error is a
:class:`gimball_env.cli.UsageError` naming the flag.
"""

from __future__ import annotations

import dataclasses
import pickle
import re
import shlex
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from agents.cli import UsageError, check_env_id, check_kwargs, make_env
from agents.seeds import EVAL_SEED_OFFSET, EVAL_SET_SEED, TRAIN_SEED_LIMIT, VALIDATION_SEED
from agents.runs import (
    repo_relative,
    ALGOS,
    algo_class,
    checkpoint_steps,
    find_run_config,
    load_model,
    load_stats,
    model_algo,
    read_yaml,
    shipped_model,
    stats_for,
    version_differences,
    versions,
    write_zoo_files,
)
from gimball_env.files import atomic_write, atomic_write_text

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
REPO = Path(__file__).resolve().parent.parent  # the repository: run configs name files relative to it
DEFAULT_HYPERPARAMS = HYPERPARAMS_DIR / "ppo.yml"  # --algo ppo; --algo A reads HYPERPARAMS_DIR / f"{A}.yml"
ENV_ID = "GimBall-v0"
VEC_ENVS = ("batch", "dummy", "subproc")
# what each evaluation during training plays: "draw", new episodes each time (the zoo's
# EvalCallback: the eval envs' random stream goes on); "fixed", the same episodes every time,
# seeds EVAL_SET_SEED + i (agents.seeds), the same for every run of a task
EVAL_SETS = ("draw", "fixed")
ZOO_KEYS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "normalize",
    "frame_stack",
    "vec_env_wrapper",
)  # zoo entries that are not the algorithm's kwargs


def eval_zoo_string(value):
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
    table = read_yaml(path, "--hyperparams")
    if env_id not in table:
        raise UsageError(f"--hyperparams: {path} has no entry for {env_id!r} (keys: {list(table)})")
    entry = table[env_id]
    if not isinstance(entry, dict):
        raise UsageError(f"--hyperparams: {path}: the {env_id!r} entry must be a mapping")
    return dict(entry)


@dataclass
class Hyperparams:
    """A zoo entry resolved: what PPO gets, and the entry as used (for config.yml)."""

    entry: dict  # zoo format, with n_envs and n_timesteps as used
    policy: str
    ppo_kwargs: dict
    norm_kwargs: dict | None
    n_envs: int
    total: int
    frame_stack: int = 1  # observations stacked by VecFrameStack over the normalised ones (1: none)


def resolve_hyperparams(
    entry: dict, n_envs: int | None, total: int | None, source: str, algo: str = "ppo"
) -> Hyperparams:
    import inspect

    entry = dict(entry)
    try:
        n_envs = int(n_envs if n_envs is not None else entry.get("n_envs", 1))
        total = int(total if total is not None else entry["n_timesteps"])
    except KeyError:
        raise UsageError(f"{source}: no n_timesteps; give --timesteps") from None
    except (TypeError, ValueError) as e:
        raise UsageError(f"{source}: n_envs / n_timesteps must be numbers ({e})") from None
    if n_envs < 1:
        raise UsageError(f"--n-envs must be >= 1, got {n_envs}")
    if total < 1:
        raise UsageError(f"--timesteps must be >= 1, got {total}")
    entry["n_envs"], entry["n_timesteps"] = n_envs, total
    cls = algo_class(algo)
    ppo_args = set(inspect.signature(cls).parameters)
    unknown = [k for k in entry if k not in ZOO_KEYS and k not in ppo_args]
    if unknown:
        raise UsageError(
            f"{source}: unknown hyperparameters {unknown} (neither zoo keys {ZOO_KEYS} nor {cls.__name__} arguments)"
        )
    stack = entry.get("frame_stack", 1)
    if isinstance(stack, bool) or not isinstance(stack, int) or stack < 1:
        raise UsageError(f"{source}: frame_stack must be a whole number >= 1, got {stack!r}")
    ppo_kwargs = {k: v for k, v in entry.items() if k not in ZOO_KEYS}
    if entry.get("vec_env_wrapper") is not None:
        from agents.runs import wrapper_class

        try:
            wrapper_class(entry["vec_env_wrapper"])
        except UsageError as e:
            raise UsageError(f"{source}: {e}") from None
    normalize = entry.get("normalize", False)
    try:
        norm_kwargs = eval_zoo_string(normalize) if isinstance(normalize, str) else ({} if normalize else None)
        if "policy_kwargs" in ppo_kwargs:
            ppo_kwargs["policy_kwargs"] = eval_zoo_string(ppo_kwargs["policy_kwargs"])
    except Exception as e:  # noqa: BLE001  (a typo in the YAML's Python expression)
        raise UsageError(f"{source}: cannot evaluate normalize / policy_kwargs: {e}") from None
    for key in ("learning_rate", "clip_range"):
        if key in ppo_kwargs:
            ppo_kwargs[key] = _schedule(ppo_kwargs[key])
    policy = entry.get("policy", "MlpPolicy")
    if policy not in cls.policy_aliases:
        hint = {"ppo": "; an LSTM policy needs --algo ppo_lstm", "ppo_lstm": "; a feed-forward one needs --algo ppo"}[
            algo
        ]
        raise UsageError(
            f"{source}: policy {policy!r} is not a {cls.__name__} policy (it takes {sorted(cls.policy_aliases)}){hint}"
        )
    policy_args = set(inspect.signature(cls.policy_aliases[policy]).parameters)
    bad = sorted(set(ppo_kwargs.get("policy_kwargs") or {}) - policy_args)
    if bad:
        raise UsageError(
            f"{source}: policy_kwargs {bad} are not arguments of {cls.__name__}'s {policy}"
            + ("; LSTM arguments need --algo ppo_lstm" if any("lstm" in b for b in bad) else "")
        )
    return Hyperparams(entry, policy, ppo_kwargs, norm_kwargs, n_envs, total, stack)


def next_run_dir(log_dir: Path, env_id: str, algo: str = "ppo") -> Path:
    base = log_dir / algo
    base.mkdir(parents=True, exist_ok=True)
    while True:
        ids = [int(m.group(1)) for p in base.iterdir() if (m := re.fullmatch(rf"{re.escape(env_id)}_(\d+)", p.name))]
        run = base / f"{env_id}_{max(ids, default=0) + 1}"
        try:
            run.mkdir()  # exclusive: two trainings started at once get different folders
            return run
        except FileExistsError:
            continue


@dataclass
class ResumeSource:
    model: Path
    stats: Path | None
    config: dict
    config_path: Path
    steps: int


def resume_source(path: Path) -> ResumeSource:
    """What ``--resume PATH`` continues: a run folder (its final model, else its latest
    checkpoint) or a model .zip, with the run's config.yml and the statistics saved with it."""
    if not path.exists():
        raise UsageError(f"--resume: {path} does not exist")
    cfg_path = find_run_config(path)
    if cfg_path is None:
        raise UsageError(
            f"--resume: no config.yml in or above {path}: cannot tell which task and hyperparameters the run used"
        )
    config = read_yaml(cfg_path, "--resume")
    for key in ("env_id", "hyperparams"):
        if key not in config:
            raise UsageError(f"--resume: {cfg_path} has no {key!r}: not a train.py run config")
    if path.is_dir():
        final = path / f"{config['env_id']}.zip"
        ckpts = sorted(
            [*path.glob("rl_model_*_steps.zip"), *(path / "checkpoints").glob("rl_model_*_steps.zip")],
            key=checkpoint_steps,
        )  # (older runs kept them in checkpoints/)
        shipped = shipped_model(path)  # an agent shipped by agents.ship (its run's best model)
        model = final if final.exists() else (ckpts[-1] if ckpts else shipped)
        if model is None:
            raise UsageError(
                f"--resume: {path} has neither {final.name}, rl_model_*_steps.zip nor a shipped <algo>/<env-id>.zip"
            )
    elif path.suffix == ".zip":
        model = path
    else:
        raise UsageError(f"--resume: {path} is neither a run folder nor a model .zip")
    return ResumeSource(model, stats_for(model), config, cfg_path, steps=-1)


@dataclass
class WarmStart:
    model: Path
    stats: Path | None
    steps: int
    sha256: str
    widen: bool = False  # a one-observation model starting a frame-stacked run


def warm_start_source(path: Path) -> tuple[Path, Path | None]:
    """The model ``--trained-agent PATH`` starts from (a .zip, or a run or agent folder's best
    or shipped model) and the statistics saved with it."""
    from agents.runs import resolve_policy_files

    if not Path(path).exists():
        raise UsageError(f"--trained-agent: {path} does not exist (a model .zip, or a run or agent folder)")
    try:
        return resolve_policy_files(Path(path))
    except UsageError as e:
        raise UsageError(str(e).replace("--policy", "--trained-agent", 1)) from None


def check_model_fits(
    what: str, model, model_path: Path, stats: Path | None, hp: Hyperparams, obs_space, act_space, hint: str = ""
) -> None:
    """The one check that a saved model fits the run's env, for ``--resume`` and ``--trained-agent``
    alike: its observations (with the run's frame stacking), its actions, and the VecNormalize
    statistics that a normalising run needs (``hint``: what the message adds where there are none)."""
    stacked = (obs_space.shape[0] * hp.frame_stack, *obs_space.shape[1:])
    if model.observation_space.shape != stacked:
        raise UsageError(
            f"{what}: {model_path} takes observations of shape {model.observation_space.shape}, "
            f"the env gives {stacked}"
            + (f" ({hp.frame_stack} stacked)" if hp.frame_stack > 1 else "")
            + " (observe_friction adds one entry)"
        )
    if model.action_space.shape != act_space.shape:
        raise UsageError(
            f"{what}: {model_path} acts with shape {model.action_space.shape}, the env takes {act_space.shape}"
        )
    if hp.norm_kwargs is not None:
        if stats is None:
            raise UsageError(f"{what}: no VecNormalize statistics saved with {model_path}, and this run {hint}")
        vn = load_stats(stats, what)
        if vn.obs_rms.mean.shape != obs_space.shape:
            raise UsageError(
                f"{what}: {stats} holds statistics of observations of shape "
                f"{vn.obs_rms.mean.shape}, the env gives {obs_space.shape}"
            )


def _check_warm_start(path: Path, algo: str, hp: Hyperparams, obs_space, act_space) -> WarmStart:
    import hashlib

    zip_path, stats = warm_start_source(path)
    saved_by = model_algo(zip_path)
    if saved_by != algo:
        raise UsageError(
            f"--trained-agent: {zip_path} was saved by {saved_by}, this run trains {algo}: pass --algo {saved_by}"
        )
    model = load_model(zip_path, "--trained-agent")
    # a one-observation PPO may start a frame-stacked run: its input layers are widened
    widen = hp.frame_stack > 1 and algo == "ppo" and model.observation_space.shape == obs_space.shape
    fits = dataclasses.replace(hp, frame_stack=1) if widen else hp
    hint = "normalises its observations: the model's weights only fit the scaling it learnt with"
    check_model_fits("--trained-agent", model, zip_path, stats, fits, obs_space, act_space, hint)
    want = hp.ppo_kwargs.get("policy_kwargs") or {}
    if (model.policy_kwargs or {}) != want:
        raise UsageError(
            f"--trained-agent: {zip_path}'s network has policy_kwargs {model.policy_kwargs}, the "
            f"hyperparameters ask for {want}: a warm start keeps the network"
        )
    if hp.norm_kwargs is None and stats is not None:
        raise UsageError(
            f"--trained-agent: {zip_path} was trained on normalised observations ({stats}), and these "
            "hyperparameters do not normalise"
        )
    digest = hashlib.sha256(zip_path.read_bytes()).hexdigest()
    return WarmStart(zip_path, stats, int(model.num_timesteps), digest, widen)


def warm_start_weights(parent: dict, target: dict, frame_stack: int) -> dict:
    """The parent policy's parameters for the new run's network. Same shapes are copied; a model
    of one observation starting a run that stacks ``frame_stack`` gets its input layers widened,
    the parent's weights on the newest observation (VecFrameStack puts it last) and zeros on the
    older ones, so that it starts out acting exactly as the parent."""
    import torch

    out = {}
    for key, want in target.items():
        got = parent[key]
        if got.shape == want.shape:
            out[key] = got.clone()
        elif frame_stack > 1 and got.ndim == 2 and want.shape == (got.shape[0], got.shape[1] * frame_stack):
            out[key] = torch.zeros_like(want)
            out[key][:, -got.shape[1] :] = got
        else:  # (the architecture was checked equal before the run was planned)
            raise ValueError(f"{key}: the parent's {tuple(got.shape)} does not fit {tuple(want.shape)}")
    return out


@dataclass
class TrainRequest:
    """A run as asked for: ``train.py``'s flags, one field each (``env_kwargs`` a dict; None
    where a flag's default depends on the run, e.g. on ``resume``). :func:`plan_run` checks
    it and resolves it into a :class:`Plan`. ``command``: the command line recorded in the
    run's config.yml (default: the equivalent ``train.py`` command, :meth:`as_command`)."""

    env_id: str | None = None
    algo: str | None = None
    env_kwargs: dict | None = None
    timesteps: float | None = None
    n_envs: int | None = None
    vec_env: str | None = None
    nthread: int = 0
    seed: int | None = None
    hyperparams: Path | None = None
    log_dir: Path = Path("runs")
    resume: Path | None = None
    trained_agent: Path | None = None
    override: bool = False
    eval_freq: int = 25_000
    eval_episodes: int = 5
    eval_set: str | None = None  # None: "draw" for a new run, the run's own on --resume
    checkpoint_freq: int = 100_000
    device: str = "cpu"
    no_progress: bool = False
    command: str | None = None

    def as_command(self) -> str:
        """The ``train.py`` command line that asks for this run."""
        out = ["python", "train.py"]
        for f in dataclasses.fields(self):
            value, flag = getattr(self, f.name), "--" + f.name.replace("_", "-")
            if f.name == "command" or value == f.default:
                continue
            if isinstance(value, bool):
                out.append(flag)
            elif f.name == "env_kwargs":  # (none given: no flag, not a bare --env-kwargs)
                out += [flag, *(f"{k}={v!r}" for k, v in value.items())] if value else []  # (literals: parse_kv)
            elif isinstance(value, Path):
                out += [flag, repo_relative(value)]
            else:
                out += [flag, f"{value:g}" if isinstance(value, float) else str(value)]
        return shlex.join(out)


@dataclass
class Plan:
    """Everything a run needs, validated before anything is written (:func:`plan_run`); its
    ``request`` holds the run's options (log folder, evaluation, checkpoints, device)."""

    env_id: str
    env_kwargs: dict
    hp: Hyperparams
    seed: int
    resume: ResumeSource | None = None
    overrides: dict = field(default_factory=dict)
    hyperparams_file: str | None = None
    vec_env: str = "batch"
    algo: str = "ppo"
    init: WarmStart | None = None  # --trained-agent
    request: TrainRequest = field(default_factory=TrainRequest)
    eval_set: str = "draw"  # what its evaluations play (EVAL_SETS): the request's, or the resumed run's


def _is_gimball(env_id: str) -> bool:
    import gymnasium as gym

    return str(gym.spec(env_id).entry_point).startswith("gimball_env")


def plan_run(args: TrainRequest) -> Plan:
    """Validate every input of a run (files, env id, env kwargs, hyperparameters, resume
    source) and resolve it; nothing is written."""
    import gimball_env  # noqa: F401  (registers GimBall-v0)

    _check_flags(args)
    if args.resume is not None and args.trained_agent is not None:
        raise UsageError("--trained-agent starts a new run from a model, --resume continues a run: give one of them")
    cli_kwargs = dict(args.env_kwargs) if args.env_kwargs is not None else None
    plan = _plan_fresh(args, cli_kwargs) if args.resume is None else _plan_resume(args, cli_kwargs)
    env_id, env_kwargs, algo, hp, seed, resume, hp_source, overrides = plan
    obs_space, act_space = _env_spaces(env_id, env_kwargs)
    if resume is not None:
        seed = _check_resume_model(args, resume, hp, obs_space, act_space, seed)
    top = seed + EVAL_SEED_OFFSET + max(hp.n_envs, args.eval_episodes)  # (a resumed run's seed grows with its steps)
    if top > EVAL_SET_SEED:
        raise UsageError(
            f"--seed: this run would seed its envs up to {top}, into the fixed evaluation set's seeds from "
            f"{EVAL_SET_SEED} and the validation seeds above them (agents/seeds.py): pass a smaller --seed"
        )
    eval_set = _eval_set(args, resume, overrides)
    if eval_set == "fixed" and EVAL_SET_SEED + args.eval_episodes > VALIDATION_SEED:
        raise UsageError(
            f"--eval-episodes: a fixed set of {args.eval_episodes} episodes would reach the validation seeds from "
            f"{VALIDATION_SEED} (agents/seeds.py)"
        )
    init = None
    if args.trained_agent is not None:
        init = _check_warm_start(args.trained_agent, algo, hp, obs_space, act_space)
    vec_env = _vec_env_kind(args, env_id)
    if vec_env == "batch" and "autoreset" in env_kwargs:
        raise UsageError("--env-kwargs autoreset: a gym.make wrapper; the batched env resets as SB3's VecEnvs do")
    return Plan(env_id, env_kwargs, hp, seed, resume, overrides, hp_source, vec_env, algo, init, args, eval_set)


def _eval_set(args: TrainRequest, resume: ResumeSource | None, overrides: dict) -> str:
    """The run's evaluation set: the command line's (default "draw"); on --resume the run's own
    (its config.yml; "draw" for runs from before it was recorded), as its env kwargs are: a
    resumed run whose best model was picked on a fixed set keeps picking on it, and another
    set on the command line is refused unless --override (then recorded in ``overrides``)."""
    if resume is None:
        return args.eval_set or "draw"
    run_set = (resume.config.get("evaluation") or {}).get("set") or "draw"
    if args.eval_set is None or args.eval_set == run_set:
        return run_set
    if not args.override:
        raise UsageError(
            f"--resume: --eval-set {args.eval_set} conflicts with the run's evaluation set {run_set!r} "
            f"({resume.config_path}): its best model so far was picked on that set. Drop --eval-set to "
            "continue the run as it was, or add --override to change it"
        )
    overrides["eval_set"] = {"run": run_set, "now": args.eval_set}
    return args.eval_set


def _check_flags(args: TrainRequest) -> None:
    """The numeric flags, each in its range."""
    for name in ("eval_freq", "eval_episodes", "checkpoint_freq"):
        if getattr(args, name) < 0 or (name == "eval_episodes" and args.eval_episodes < 1):
            raise UsageError(f"--{name.replace('_', '-')} must be >= {1 if name == 'eval_episodes' else 0}")
    if args.eval_set is not None and args.eval_set not in EVAL_SETS:
        raise UsageError(f"--eval-set must be one of {', '.join(EVAL_SETS)}, got {args.eval_set!r}")
    if args.seed is not None and not 0 <= args.seed < TRAIN_SEED_LIMIT:
        raise UsageError(
            f"--seed must be in [0, {TRAIN_SEED_LIMIT}): seeds from 10^9 are the held-out test set's "
            f"(agents/protocol.py), got {args.seed}"
        )
    if args.timesteps is not None and (args.timesteps != int(args.timesteps) or args.timesteps < 1):
        raise UsageError(f"--timesteps must be a whole number >= 1, got {args.timesteps:g}")


def _plan_fresh(args: TrainRequest, cli_kwargs: dict | None) -> tuple:
    """A new run's (env id, env kwargs, algo, hyperparameters, seed, None, their file, {})."""
    if args.override:
        raise UsageError("--override only applies with --resume")
    env_id = args.env_id or ENV_ID
    algo = args.algo or "ppo"
    hp_file = args.hyperparams or HYPERPARAMS_DIR / f"{algo}.yml"
    check_env_id(env_id)
    hp = resolve_hyperparams(
        load_hyperparams(hp_file, env_id), args.n_envs, args.timesteps, f"--hyperparams {hp_file}", algo
    )
    seed = 0 if args.seed is None else args.seed
    return env_id, cli_kwargs or {}, algo, hp, seed, None, repo_relative(hp_file), {}


def _plan_resume(args: TrainRequest, cli_kwargs: dict | None) -> tuple:
    """A resumed run's (env id, env kwargs, algo, hyperparameters, seed, source, their file,
    overrides): the run's own, a command-line value that differs refused unless --override."""
    resume = resume_source(args.resume)
    cfg = resume.config
    env_id = cfg["env_id"]
    if args.env_id is not None and args.env_id != env_id:
        raise UsageError(
            f"--env-id {args.env_id} conflicts with the run's env id {env_id} ({resume.config_path}): "
            "a run continues on its own environment"
        )
    algo = cfg.get("algo", "ppo")  # (runs from before --algo were all PPO)
    if args.algo is not None and args.algo != algo:
        raise UsageError(f"--algo {args.algo} conflicts with the run's algorithm {algo} ({resume.config_path})")
    if algo not in ALGOS or model_algo(resume.model) != algo:
        raise UsageError(
            f"--resume: {resume.model} was saved by {model_algo(resume.model)}, but its run config "
            f"{resume.config_path} says {algo!r}"
        )
    if args.hyperparams is not None:
        raise UsageError(
            f"--hyperparams conflicts with --resume: the hyperparameters come from the run "
            f"({resume.config_path}) and its model file"
        )
    _check_resume_versions(resume)
    env_kwargs, overrides, run_n_envs = _resume_overrides(args, resume, cli_kwargs, env_id)
    planned = cfg.get("total_timesteps") or (cfg["hyperparams"] or {}).get("n_timesteps")
    if not isinstance(planned, (int, float)) and args.timesteps is None:
        raise UsageError(f"--resume: {resume.config_path} records no total_timesteps: give --timesteps")
    planned = int(planned) if isinstance(planned, (int, float)) else None
    hp = resolve_hyperparams(
        cfg["hyperparams"],
        args.n_envs or run_n_envs,
        args.timesteps if args.timesteps is not None else planned,
        f"--resume {resume.config_path}",
        algo,
    )
    return env_id, env_kwargs, algo, hp, args.seed, resume, cfg.get("hyperparams_file"), overrides


def _check_resume_versions(resume: ResumeSource) -> None:
    """A run continues only on the package versions it was trained with (where it recorded them)."""
    cfg = resume.config
    if cfg.get("versions") is None:  # (a run from before config.yml recorded them)
        print(
            f"--resume: {resume.config_path} records no package versions: the versions it was trained with "
            "are not checked against these",
            file=sys.stderr,
        )
    elif other := version_differences(cfg["versions"]):
        raise UsageError(
            f"--resume: {resume.config_path} was trained with {', '.join(other)}: a run trained on "
            "two versions of its packages is a record of neither. Start a new run from its model "
            "instead (--trained-agent)"
        )


def _resume_overrides(args: TrainRequest, resume: ResumeSource, cli_kwargs: dict | None, env_id: str) -> tuple:
    """(env kwargs, overrides, the run's n_envs): the run's env kwargs and n_envs with the
    command line's where --override allows them, each difference named."""
    cfg = resume.config
    env_kwargs = dict(cfg.get("env_kwargs") or {})
    if cli_kwargs and _is_gimball(env_id):
        check_kwargs(cli_kwargs)  # an unknown or invalid kwarg is its own error, not a conflict
    overrides = {}
    for key, value in (cli_kwargs or {}).items():  # command-line kwargs change the run's, one by one
        old = env_kwargs.get(key, "<default>")
        if _plain(old) != _plain(value):  # (a YAML list is the tuple it was given as)
            overrides[f"env_kwargs.{key}"] = {"run": old, "now": value}
    run_n_envs = int(cfg.get("n_envs") or cfg["hyperparams"].get("n_envs", 1))
    if args.n_envs is not None and args.n_envs != run_n_envs:
        overrides["n_envs"] = {"run": run_n_envs, "now": args.n_envs}
    if overrides and not args.override:
        diff = "; ".join(f"{k}: the run has {v['run']!r}, the command line {v['now']!r}" for k, v in overrides.items())
        raise UsageError(
            f"--resume: the command line conflicts with the run ({resume.config_path}): {diff}. "
            "Drop those flags to continue the run as it was, or add --override to change them"
        )
    env_kwargs.update(cli_kwargs or {})
    return env_kwargs, overrides, run_n_envs


def _env_spaces(env_id: str, env_kwargs: dict) -> tuple:
    """The env's (observation space, action space), its kwargs checked by making it once."""
    import gymnasium as gym

    if _is_gimball(env_id):
        check_kwargs(env_kwargs)
    try:
        probe = gym.make(env_id, **env_kwargs)
    except (TypeError, ValueError) as e:
        raise UsageError(f"--env-kwargs: {e}") from None
    spaces = probe.observation_space, probe.action_space
    probe.close()
    return spaces


def _check_resume_model(args: TrainRequest, resume: ResumeSource, hp: Hyperparams, obs_space, act_space, seed):
    """The resumed model fits the env and has steps left to train; returns the run's seed
    (by default its own plus its steps: the env streams go on instead of replaying)."""
    model = load_model(resume.model, "--resume")
    resume.steps = int(model.num_timesteps)
    hint = (
        "normalises its observations (expected vecnormalize.pkl or rl_model_vecnormalize_<steps>_steps.pkl beside it)"
    )
    check_model_fits("--resume", model, resume.model, resume.stats, hp, obs_space, act_space, hint)
    if hp.total <= resume.steps:
        asked = "the total asked for" if args.timesteps is not None else "the run's planned total"
        raise UsageError(
            f"--resume: {resume.model} already has {resume.steps} steps and {asked} is "
            f"{hp.total}: nothing to train. --timesteps is the total to reach (not steps to add): "
            f"pass more than {resume.steps}"
        )
    return int(resume.config.get("seed") or 0) + resume.steps if seed is None else seed


def _vec_env_kind(args, env_id: str) -> str:
    """--vec-env, defaulting to batch for an env with GimBall's batched entry point."""
    import gymnasium as gym

    batched = str(gym.spec(env_id).vector_entry_point or "").startswith("gimball_env.")
    if args.nthread < 0:
        raise UsageError(f"--nthread must be >= 0 (0: one thread per CPU), got {args.nthread}")
    if args.vec_env == "batch" and not batched:
        raise UsageError(
            f"--vec-env batch: {env_id} has no batched implementation (GimBall's envs do); "
            "use --vec-env dummy or subproc"
        )
    if args.vec_env not in (None, "batch") and args.nthread:
        raise UsageError(f"--nthread applies to --vec-env batch, not {args.vec_env}")
    return args.vec_env or ("batch" if batched else "dummy")


class _Signals:
    """SIGINT and SIGTERM stop training the same way (KeyboardInterrupt out of ``learn``);
    once a stop is under way, or while the run saves, further signals are ignored."""

    def __init__(self):
        self.received = None
        self.saving = False
        self._old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        name = signal.Signals(signum).name
        if self.received is None and not self.saving:
            self.received = name
            raise KeyboardInterrupt(name)
        print(f"{name} received: already saving, please wait", file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


def make_batch_env(env_id: str, env_kwargs: dict, n_envs: int, seed: int, nthread: int):
    """``n_envs`` envs of ``env_id`` in one GimBallVecEnv (its spec's kwargs and time limit under
    the user's), seeded as make_vec_env seeds a DummyVecEnv (env i: seed + i) and monitored as
    make_vec_env's Monitor wrappers do (episode returns and lengths in the infos)."""
    from stable_baselines3.common.vec_env import VecMonitor

    from gimball_env.sb3 import GimBallVecEnv

    venv = GimBallVecEnv.make(env_id, n_envs, nthread=nthread, **env_kwargs)
    venv.seed(seed)
    return VecMonitor(venv)


def close_vec_env(env, interrupted: bool):
    """Close a vec env; after an interruption, subprocess workers are terminated instead: an
    interrupted step may have left their pipes mid-message, where a polite close would wait forever."""
    base = env
    while hasattr(base, "venv"):
        base = base.venv
    procs = getattr(base, "processes", None)
    if interrupted and procs:
        for p in procs:
            p.terminate()
        for p in procs:
            p.join(timeout=10)
        base.closed = True
        return
    env.close()


def save_model(model, path: Path):
    atomic_write(path, lambda f: model.save(f))


def save_stats(venv, path: Path):
    atomic_write(path, lambda f: pickle.dump(venv, f))  # what VecNormalize.save writes


def _schedule_text(value):
    if isinstance(value, str) and value.startswith("lin_"):
        return f"linear from {float(value[4:]):g} at the start to 0 at the end"
    return value


def _plain(value):
    """A YAML-safe rendering of a hyperparameter value (classes by their import path)."""
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    return repr(value)


def resolved_ppo(model, hp: Hyperparams, vecnorm) -> dict:
    """The values the model trains with, SB3's defaults included (config.yml's ``ppo_resolved``)."""
    out = {"policy": type(model.policy).__name__}
    for key in (
        "n_steps",
        "batch_size",
        "n_epochs",
        "gamma",
        "gae_lambda",
        "ent_coef",
        "vf_coef",
        "max_grad_norm",
        "target_kl",
        "normalize_advantage",
        "use_sde",
        "sde_sample_freq",
    ):
        out[key] = _plain(getattr(model, key))
    for key in ("learning_rate", "clip_range"):
        value = hp.entry.get(key, getattr(model, key) if key == "learning_rate" else 0.2)
        out[key] = _schedule_text(value) if not callable(value) else repr(value)
    out["policy_kwargs"] = _plain(model.policy_kwargs)
    if vecnorm is not None:
        out["normalize"] = {
            k: _plain(getattr(vecnorm, k))
            for k in ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon")
        }
    else:
        out["normalize"] = None
    return out


def run(request: TrainRequest) -> Path:
    """Check ``request`` and train it: the run folder."""
    return train(plan_run(request))


@dataclasses.dataclass
class RunEnvs:
    """A run's training and evaluation VecEnvs, wrapped as the zoo wraps them; ``vecnorm`` is
    the VecNormalize layer whose statistics are saved (None when the run does not normalise)."""

    venv: object
    eval_env: object
    vecnorm: object | None

    @property
    def normalized(self) -> bool:
        return self.vecnorm is not None


def create_envs(plan: Plan) -> RunEnvs:
    """The zoo's create_envs: the batch (or SB3's vector envs), the entry's VecEnv wrapper,
    VecNormalize (a resumed or warm-started run's statistics), then VecFrameStack over the
    normalised observations (the rl-zoo's order)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecFrameStack, VecNormalize

    args, hp, env_id, env_kwargs = plan.request, plan.hp, plan.env_id, plan.env_kwargs
    if plan.vec_env == "batch":
        venv = make_batch_env(env_id, env_kwargs, hp.n_envs, plan.seed, args.nthread)
        # the evaluation's episodes side by side, one env each (SB3's evaluate_policy gives
        # env i of n the i-th of n episodes); stepped while training waits, on every thread
        eval_env = make_batch_env(env_id, env_kwargs, args.eval_episodes, plan.seed + EVAL_SEED_OFFSET, args.nthread)
    else:
        vec_cls = SubprocVecEnv if plan.vec_env == "subproc" else DummyVecEnv
        env_kwargs_with_id = {"env_id": env_id, **env_kwargs}
        venv = make_vec_env(
            make_env, n_envs=hp.n_envs, seed=plan.seed, env_kwargs=env_kwargs_with_id, vec_env_cls=vec_cls
        )
        eval_env = make_vec_env(
            make_env, n_envs=args.eval_episodes, seed=plan.seed + EVAL_SEED_OFFSET, env_kwargs=env_kwargs_with_id
        )  # (the batch's episodes: the same seeds)
    if hp.entry.get("vec_env_wrapper") is not None:  # (the zoo's key) e.g. the residual over the model-based controller
        from agents.runs import wrapper_class

        wrapper = wrapper_class(hp.entry["vec_env_wrapper"])
        venv, eval_env = wrapper(venv), wrapper(eval_env)
    vecnorm = None
    parent = plan.resume or plan.init  # the statistics a resumed or warm-started run goes on from
    if parent is not None and hp.norm_kwargs is not None:
        vecnorm = VecNormalize.load(str(parent.stats), venv)
        vecnorm.training = True
    elif hp.norm_kwargs is not None:
        vecnorm = VecNormalize(venv, **hp.norm_kwargs)
    venv = vecnorm if vecnorm is not None else venv
    if vecnorm is not None:
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, gamma=vecnorm.gamma)
    if hp.frame_stack > 1:
        venv, eval_env = VecFrameStack(venv, hp.frame_stack), VecFrameStack(eval_env, hp.frame_stack)
    return RunEnvs(venv, eval_env, vecnorm)


def build_model(plan: Plan, envs: RunEnvs, run: Path):
    """The zoo's setup_experiment's model: loaded to resume, built and given a trained model's
    weights (``--trained-agent``: this run's hyperparameters, seed and optimiser), or built
    fresh. Returns (model, the steps it already has)."""
    args, hp = plan.request, plan.hp
    algo_cls = algo_class(plan.algo)
    if plan.resume is not None:
        src = plan.resume
        model = algo_cls.load(str(src.model), env=envs.venv, device=args.device, tensorboard_log=str(run / "tb"))
        print(f"Resuming {src.model} ({model.num_timesteps} steps, statistics {src.stats}) towards {hp.total} steps")
        return model, model.num_timesteps
    model = algo_cls(
        hp.policy,
        envs.venv,
        seed=plan.seed,
        device=args.device,
        verbose=0,
        tensorboard_log=str(run / "tb"),
        **hp.ppo_kwargs,
    )
    if plan.init is not None:
        parent = load_model(plan.init.model, "--trained-agent", device=args.device)
        model.policy.load_state_dict(
            warm_start_weights(parent.policy.state_dict(), model.policy.state_dict(), hp.frame_stack)
        )
        print(
            f"Starting from {plan.init.model} ({plan.init.steps} steps, statistics {plan.init.stats})"
            + (f", its input layers widened to {hp.frame_stack} stacked observations" if plan.init.widen else "")
        )
    return model, 0


def write_run_config(plan: Plan, model, envs: RunEnvs, run: Path, start_steps: int) -> None:
    """The run's config.yml (everything about it) and the zoo's own files (rl_zoo3.enjoy reads them)."""
    args, hp, env_id, env_kwargs = plan.request, plan.hp, plan.env_id, plan.env_kwargs
    config = {
        "env_id": env_id,
        "algo": plan.algo,
        "ppo_resolved": resolved_ppo(model, hp, envs.vecnorm),
        "env_kwargs": env_kwargs,
        "hyperparams": hp.entry,  # zoo format, as used: n_envs and n_timesteps are this run's
        "hyperparams_file": plan.hyperparams_file,
        "n_envs": hp.n_envs,
        "total_timesteps": hp.total,
        "seed": plan.seed,
        "vec_env": plan.vec_env,
        "evaluation": {"freq": args.eval_freq, "episodes": args.eval_episodes, "set": plan.eval_set},
        "resumed_from": repo_relative(plan.resume.model) if plan.resume else None,
        "resumed_at_timesteps": start_steps if plan.resume else None,
        # (unknown, None, where it continues a run that did not record them)
        "versions": versions() if plan.resume is None or plan.resume.config.get("versions") else None,
        "overrides": plan.overrides or None,
        "trained_from": (
            {
                "model": repo_relative(plan.init.model),  # (no machine paths in a run's record)
                "sha256": plan.init.sha256,
                "timesteps": plan.init.steps,
                "stats": repo_relative(plan.init.stats) if plan.init.stats else None,
                "widened_to_frame_stack": hp.frame_stack if plan.init.widen else None,
            }
            if plan.init
            else None
        ),
        "command": args.command or args.as_command(),
    }
    atomic_write_text(run / "config.yml", yaml.safe_dump(config, sort_keys=False))
    write_zoo_files(
        run / env_id,
        env_id,
        hp.entry,
        env_kwargs,
        plan.seed,
        str(args.log_dir),
        str((plan.resume or plan.init).model) if (plan.resume or plan.init) else "",
        plan.algo,
    )


def make_callbacks(plan: Plan, envs: RunEnvs, run: Path) -> list:
    """The zoo's create_callbacks: the task's rollout metrics, atomic checkpoints (model and
    statistics) and the evaluation, which saves the best model with its statistics."""
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

    from agents.callbacks import GimBallEval, RolloutMetrics

    args, hp = plan.request, plan.hp

    class SaveBest(BaseCallback):
        """On a new best evaluation: the model and the statistics it was evaluated with."""

        def _on_step(self) -> bool:
            save_model(self.model, run / "best_model.zip")
            if envs.normalized:
                save_stats(envs.vecnorm, run / "vecnormalize_best.pkl")
            return True

    class AtomicCheckpoint(CheckpointCallback):
        def _on_step(self) -> bool:
            if self.n_calls % self.save_freq == 0:
                save_model(self.model, Path(self._checkpoint_path(extension="zip")))
                if envs.normalized:
                    save_stats(envs.vecnorm, Path(self._checkpoint_path("vecnormalize_", extension="pkl")))
            return True

    callbacks = [RolloutMetrics()]  # gimball/rollout/* in TensorBoard (agents/callbacks.py)
    if args.checkpoint_freq > 0:
        callbacks.append(AtomicCheckpoint(max(args.checkpoint_freq // hp.n_envs, 1), str(run)))
    if args.eval_freq > 0:
        callbacks.append(
            GimBallEval(
                envs.eval_env,
                run / "eval",
                best_model_save_path=None,
                eval_freq=max(args.eval_freq // hp.n_envs, 1),
                n_eval_episodes=args.eval_episodes,
                fixed_seed=EVAL_SET_SEED if plan.eval_set == "fixed" else None,
                deterministic=True,
                callback_on_new_best=SaveBest(),
                verbose=1,
            )
        )
    return callbacks


def learn_and_save(plan: Plan, model, envs: RunEnvs, run: Path, callbacks: list, start_steps: int) -> None:
    """Learn to the run's total; then, also when SIGINT or SIGTERM stopped it, save the model,
    its statistics and train_summary.yml, and close the envs."""
    from stable_baselines3.common.callbacks import CallbackList

    args, hp, env_id = plan.request, plan.hp, plan.env_id
    name = type(model).__name__
    print(f"Training {name} on {env_id} {plan.env_kwargs or ''} for {hp.total} steps with {hp.n_envs} envs")
    print(f"Writing to {run}")
    print(f"Watch it with: tensorboard --logdir {run / 'tb'}", flush=True)
    t0 = time.time()
    with _Signals() as signals:
        try:
            model.learn(
                total_timesteps=hp.total - start_steps,
                callback=CallbackList(callbacks),
                progress_bar=not args.no_progress,
                reset_num_timesteps=plan.resume is None,
                tb_log_name=name,
            )
        except KeyboardInterrupt:
            signals.received = signals.received or "SIGINT"
            print(f"\nInterrupted ({signals.received}): saving the model and statistics", file=sys.stderr)
        signals.saving = True
        save_model(model, run / f"{env_id}.zip")
        if envs.normalized:
            save_stats(envs.vecnorm, run / env_id / "vecnormalize.pkl")
        wall = time.time() - t0
        summary = {
            "timesteps": int(model.num_timesteps),
            "wall_seconds": round(wall, 1),
            "interrupted": signals.received is not None,
            "signal": signals.received,
        }
        atomic_write_text(run / "train_summary.yml", yaml.safe_dump(summary, sort_keys=False))
        print(f"Saved {run / (env_id + '.zip')} after {model.num_timesteps} steps in {wall:.0f} s")
        for env in (envs.venv, envs.eval_env):  # the run is saved: a failure to close does not fail it
            try:
                close_vec_env(env, interrupted=signals.received is not None)
            except Exception as e:  # noqa: BLE001
                print(
                    f"warning: closing the envs failed after the run was saved: {type(e).__name__}: {e}",
                    file=sys.stderr,
                )


def train(plan: Plan) -> Path:
    """Train the run ``plan`` resolves (:func:`plan_run`) and return its folder, once its
    model, statistics and summary are saved (also when SIGINT or SIGTERM stopped it): the
    steps of the rl-zoo's ExperimentManager, each its own function."""
    import torch

    run = next_run_dir(plan.request.log_dir, plan.env_id, plan.algo)
    torch.set_num_threads(1)
    envs = create_envs(plan)
    model, start_steps = build_model(plan, envs, run)
    write_run_config(plan, model, envs, run, start_steps)
    learn_and_save(plan, model, envs, run, make_callbacks(plan, envs, run), start_steps)
    return run
