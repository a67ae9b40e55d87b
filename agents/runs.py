"""Run folders and the files in them: one definition of where a run keeps what, and how it is read.

A run of ``train.py`` (and a shipped agent, ``agents/<name>/``) holds a model
``.zip``, the VecNormalize statistics saved with it, and ``config.yml`` (the
env id, env kwargs and hyperparameters it was trained with). Every reader --
``train.py --resume``, ``agents.evaluate``, the slip sweep's policy cells, the
report -- finds and loads them through this module, and every load error is a
:class:`~agents.cli.UsageError` that names the file.

Loading a model or statistics file unpickles code: load only files you trust.
"""

from __future__ import annotations

import os
import pickle
import re
import sys
from pathlib import Path

import yaml

from agents.cli import UsageError

# env kwargs an evaluation sets itself (its grid); every other kwarg of a run's
# config -- target speed, curvature, reward weights, patch diameter, the
# friction observation -- is the policy's task and is kept.
EVAL_GRID_KWARGS = ("contact_model", "friction", "path")
# A shipped agent (agents/<name>/) keeps its model where the rl-zoo looks when given the
# agent's folder: -f agents/<name> (default --exp-id 0) -> <name>/ppo/GimBall-v0.zip, with the
# zoo's GimBall-v0/{vecnormalize.pkl, config.yml, args.yml} beside it.
SHIPPED_MODEL = "ppo/GimBall-v0.zip"
MODEL_NAMES = ("best_model.zip", SHIPPED_MODEL, "GimBall-v0.zip", "model.zip")  # in a run/agent folder, in this order
# Which of a run folder's models a command reads (--model): "best", its best evaluation's during
# training (best_model.zip, what the rl-zoo ships; an agent folder's shipped model), or "final",
# the model its last step saved (<env-id>.zip, what the baselines pipeline records and ships)
MODEL_CHOICES = ("best", "final")
# The algorithms train.py trains, by the rl-zoo's names (its run folders: <log-dir>/<algo>/<env-id>_<n>/):
# the name, and the module and class that load it.
REPO = Path(__file__).resolve().parent.parent  # the checkout (where a run's files are named from)
ALGOS = {"ppo": ("stable_baselines3", "PPO"), "ppo_lstm": ("sb3_contrib", "RecurrentPPO")}


VERSIONED_PACKAGES = ("gymnasium", "mujoco", "stable-baselines3", "sb3-contrib", "torch", "numpy")


def versions() -> dict:
    """The versions of Python and of the packages a run's numbers depend on, in this process
    (what a run folder's config.yml and a baseline's run.yml record)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": sys.version.split()[0]}
    for pkg in VERSIONED_PACKAGES:
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def version_differences(made: dict, here: dict | None = None) -> list[str]:
    """What of the versions ``made`` (a record's) this process does not have, each as
    ``"mujoco 4.1.0 (here 4.2.0)"``; empty where they agree."""
    here = versions() if here is None else here
    return [f"{k} {v} (here {here.get(k)})" for k, v in made.items() if here.get(k) != v]


def repo_relative(path: Path) -> str:
    """``path`` relative to this repository when inside it, else relative to the GimBall checkout
    it lies in (a folder with agents/baselines.yml beside benchmarks/results: the pipeline's
    ``--root``, whose run folders the records name), else as given: no machine paths in configs
    and records. The path as written (made absolute, its links kept: a checkout's ``runs`` may be a
    link to a disk elsewhere) is tried before the path its links lead to."""
    for p in dict.fromkeys((Path(os.path.abspath(path)), Path(path).resolve())):
        for base in (REPO, *p.parents):
            if base == REPO or (
                (base / "agents" / "baselines.yml").is_file() and (base / "benchmarks" / "results").is_dir()
            ):
                try:
                    return str(p.relative_to(base))
                except ValueError:
                    continue
    return str(path)


def algo_class(algo: str):
    """The SB3 class of an algorithm named as in ALGOS."""
    import importlib

    module, name = ALGOS[algo]
    return getattr(importlib.import_module(module), name)


def shipped_model(folder: Path) -> Path | None:
    """A shipped agent's model, laid out as the rl-zoo lays out a run: ``<algo>/<env-id>.zip``."""
    folder = Path(folder)
    if (folder / SHIPPED_MODEL).exists():
        return folder / SHIPPED_MODEL
    return next((z for algo in ALGOS for z in sorted((folder / algo).glob("*.zip"))), None)


def model_algo(path: Path) -> str:
    """Which of ALGOS saved a model .zip: read from the policy class recorded in the file
    (SB3 writes its module into the zip's ``data``), so that every reader loads a file with
    the class that wrote it, whatever folder it lies in."""
    import json
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            module = json.loads(z.read("data"))["policy_class"]["__module__"]
    except Exception:  # noqa: BLE001  (not an SB3 zip: PPO.load names the problem)
        return "ppo"
    return "ppo_lstm" if module.startswith("sb3_contrib.common.recurrent") else "ppo"


def read_yaml(path: Path, what: str) -> dict:
    """A YAML mapping, or a UsageError naming the file."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except OSError as e:
        raise UsageError(f"{what}: cannot read {path}: {e.strerror or e}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise UsageError(f"{what}: {path} is not valid YAML{where}: {getattr(e, 'problem', e)}") from None
    if not isinstance(data, dict):
        raise UsageError(f"{what}: {path} must hold a YAML mapping, got {type(data).__name__}")
    return data


def stats_for(model_path: Path) -> Path | None:
    """The VecNormalize file saved beside a model or checkpoint (None when there is none)."""
    m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", model_path.name)
    candidates = []
    if m:
        candidates.append(model_path.with_name(f"rl_model_vecnormalize_{m.group(1)}_steps.pkl"))
    elif model_path.name == "best_model.zip":
        candidates.append(model_path.with_name("vecnormalize_best.pkl"))
    else:  # a shipped model.zip; a run's final <env-id>.zip keeps them in <env-id>/, as the zoo does
        candidates += [model_path.with_name("vecnormalize.pkl"), model_path.with_suffix("") / "vecnormalize.pkl"]
    return next((c for c in candidates if c.exists()), None)


def checkpoint_steps(p: Path) -> int:
    m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name)
    return int(m.group(1)) if m else -1


def find_run_config(model: Path) -> Path | None:
    """A run's config.yml: beside its models (one level above the checkpoints/ of older runs)."""
    here = model if model.is_dir() else model.parent
    return next((d / "config.yml" for d in (here, here.parent) if (d / "config.yml").exists()), None)


def load_stats(path: Path, what: str):
    """A VecNormalize pickle, or a UsageError naming the file."""
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with open(path, "rb") as f:
            vn = pickle.load(f)  # trusted file named by the user (module docstring)
    except Exception as e:  # noqa: BLE001  (a truncated or foreign file fails in many ways)
        raise UsageError(f"{what}: {path} is not readable VecNormalize statistics ({type(e).__name__}: {e})") from None
    if not isinstance(vn, VecNormalize):
        raise UsageError(f"{what}: {path} holds a {type(vn).__name__}, not VecNormalize statistics")
    return vn


def load_model(path: Path, what: str, device: str = "cpu", **kwargs):
    """A PPO or RecurrentPPO model (``model_algo`` tells which), or a UsageError naming the file."""
    algo = model_algo(path)
    try:
        return algo_class(algo).load(str(path), device=device, **kwargs)
    except Exception as e:  # noqa: BLE001
        raise UsageError(
            f"{what}: {path} is not a loadable SB3 {ALGOS[algo][1]} model ({type(e).__name__}: {e})"
        ) from None


def frame_stack(config: dict | None) -> int:
    """How many observations the run's policy sees at once (the zoo's ``frame_stack``
    hyperparameter: VecFrameStack over the normalised observations); 1 without stacking."""
    n = ((config or {}).get("hyperparams") or {}).get("frame_stack") or 1
    return int(n)


def vec_env_wrapper(config: dict | None):
    """The VecEnv wrapper the run's envs were wrapped in below VecNormalize (the zoo's
    ``vec_env_wrapper`` hyperparameter, a ``module.Class`` name; this project's is
    ``agents.residual.ModelBasedResidual``), or None."""
    name = ((config or {}).get("hyperparams") or {}).get("vec_env_wrapper")
    return None if name is None else wrapper_class(name)


def wrapper_class(name):
    """The class a ``vec_env_wrapper`` hyperparameter names (``module.Class``); a UsageError
    when it names none."""
    import importlib

    if not isinstance(name, str) or "." not in name:
        raise UsageError(f"vec_env_wrapper must name a class as module.Class, got {name!r}")
    module, _, cls = name.rpartition(".")
    try:
        return getattr(importlib.import_module(module), cls)
    except (ImportError, AttributeError) as e:
        raise UsageError(f"vec_env_wrapper {name!r}: {e}") from None


def write_zoo_files(
    folder: Path,
    env_id: str,
    entry: dict,
    env_kwargs: dict,
    seed: int,
    log_folder: str,
    trained_agent: str = "",
    algo: str = "ppo",
):
    """The rl-zoo's own run files in ``folder`` (``<run>/<env-id>/``): ``config.yml``, the zoo
    hyperparameter entry as used, and ``args.yml``, the arguments its enjoy reads (env kwargs)."""
    from gimball_env.files import atomic_write_text

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / "config.yml", yaml.safe_dump(dict(entry), sort_keys=True))
    args = {
        "algo": algo,
        "env": env_id,
        "env_kwargs": dict(env_kwargs) or None,
        "seed": seed,
        "n_timesteps": entry.get("n_timesteps"),
        "n_envs": entry.get("n_envs"),
        "log_folder": log_folder,
        "trained_agent": trained_agent,
    }
    atomic_write_text(folder / "args.yml", yaml.safe_dump(args, sort_keys=True))


def run_config(model: Path) -> tuple[dict | None, Path | None]:
    """The run's config.yml as a dict (and its path), or (None, None) when there is none."""
    path = find_run_config(Path(model))
    return (read_yaml(path, "config"), path) if path is not None else (None, None)


def trained_normalized(config: dict | None) -> bool | None:
    """Whether the run normalised its observations (config's hyperparams.normalize); None: unknown."""
    if config is None or "hyperparams" not in config:
        return None
    normalize = (config.get("hyperparams") or {}).get("normalize", False)
    if isinstance(normalize, str):
        return "norm_obs=False" not in normalize.replace(" ", "")
    return bool(normalize)


SHIPPING_MARKER = ".shipping"  # in an agent folder while agents.ship copies into it


def final_model(run: Path) -> Path | None:
    """A run folder's final model, the <env-id>.zip its last step saved (None when it has none)."""
    return next(iter(sorted(Path(run).glob("GimBall*-v*.zip"))), None)


def resolve_policy_files(path: Path, model: str = "best") -> tuple[Path, Path | None]:
    """A run/agent directory's model or a .zip, and the statistics saved with that model (None
    when there are none). ``model`` (MODEL_CHOICES) picks in a directory: ``"best"``, its
    best_model.zip, else its shipped or model.zip, else its final model; ``"final"``, a run's
    final model (an agent folder, which holds one model, is refused). A .zip is itself."""
    path = Path(path)
    if model not in MODEL_CHOICES:
        raise UsageError(f"--model must be one of {', '.join(MODEL_CHOICES)}, got {model!r}")
    if path.is_dir() and (path / SHIPPING_MARKER).exists():
        raise UsageError(
            f"{path}: an agents.ship into it was interrupted ({(path / SHIPPING_MARKER).read_text().strip()}), "
            "so its model and statistics may come from different runs: run that agents.ship again"
        )
    if path.is_dir() and model == "final":
        zip_path = final_model(path)
        if zip_path is None:
            what = "an agent folder holds the one model it shipped" if shipped_model(path) else "no GimBall*-v*.zip"
            raise UsageError(f"--policy: --model final needs a run folder's final model, and {path} has none ({what})")
    elif path.is_dir():
        zip_path = (
            next((path / n for n in MODEL_NAMES if (path / n).exists()), None)
            or shipped_model(path)
            or final_model(path)
        )
        if zip_path is None:
            raise UsageError(f"--policy: no {' / '.join(MODEL_NAMES)} in {path}")
    elif path.suffix == ".zip" and path.is_file():
        zip_path = path
    elif not path.exists():
        raise UsageError(
            f"--policy: {path} does not exist (a run or agent folder, a .zip, 'model-based', 'zero' or 'random')"
        )
    else:
        raise UsageError(f"--policy: {path} is neither a folder nor a .zip")
    return zip_path, stats_for(zip_path)


def task_kwargs(agent: Path) -> dict:
    """The task a trained policy was made for: its run's env kwargs less those an evaluation
    sets itself (EVAL_GRID_KWARGS); {} when it has no config.yml."""
    agent = Path(agent)
    if not agent.exists():  # 'model-based', 'zero', 'random'
        return {}
    config, _ = run_config(agent)
    if config is None:
        return {}
    kw = config.get("env_kwargs") or {}
    return {k: v for k, v in kw.items() if k not in EVAL_GRID_KWARGS}
