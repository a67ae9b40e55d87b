"""The manifest (agents/baselines.yml): its schema, declared once, and its loading and checks.

Part of the baselines pipeline (agents/pipeline/__init__.py says what each part does).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import yaml

from agents.cli import UsageError, check_kwargs
from agents.controllers import CONTROLLERS, ROBOT_SETS


REPO = Path(__file__).resolve().parents[2]

MANIFEST = REPO / "agents" / "baselines.yml"

TRAINING_KEYS = (
    "algo",
    "hyperparams",
    "timesteps",
    "seeds",
    "n_envs",
    "parent",
    "eval_freq",
    "eval_episodes",
    "eval_set",
    "checkpoint_freq",
)

KEYS = (
    "name",
    "label",
    "env_id",
    "env_kwargs",
    "controller",
    "records",
    "protocol_episodes",
    "protocol_robots",
    *TRAINING_KEYS,
)

TOP_KEYS = ("results", "runs", "page", "title", "intro", "ladder", "baselines", "tuning", "fold")
FOLD_KEYS = ("protocol_records", "held_out")  # what the page folds in besides the manifest's own records


@dataclass(frozen=True)
class Baseline:
    """One manifest entry, validated."""

    name: str
    label: str
    env_id: str
    env_kwargs: dict = field(default_factory=dict, hash=False)
    controller: str | None = None
    records: tuple = ()
    protocol_episodes: int = 5
    protocol_robots: tuple = ("nominal",)  # the test robot sets it is evaluated on (agents.protocol.ROBOT_SETS)
    algo: str = "ppo"
    hyperparams: Path | None = None
    hyperparams_entry: dict = field(default_factory=dict, hash=False)  # the file's entry for env_id, as read
    timesteps: int = 0
    seeds: tuple = ()
    n_envs: int | None = None
    parent: str | None = None
    eval_freq: int = 25_000
    eval_episodes: int = 5
    eval_set: str = "draw"  # agents.training.EVAL_SETS: what each evaluation during training plays
    checkpoint_freq: int = 100_000

    @property
    def trained(self) -> bool:
        return self.controller is None and not self.records


@dataclass(frozen=True)
class Manifest:
    path: Path
    results: Path
    runs: Path
    page: Path | None
    title: str
    intro: str
    ladder: tuple  # ({page, rungs}, ...): a ladder table per page or pages
    baselines: tuple
    tuning: tuple = ()  # the PPO baselines whose hyperparameter searches (agents.tune) the page shows
    # the earlier results the page folds in (``fold``): a protocol records manifest (agents.protocol_results'
    # format: the shipped agents' records from before the pipeline) and agents.report's held-out
    # evaluation of the shipped agents (its RESULTS.json), each a path or None
    protocol_records: Path | None = None
    held_out: Path | None = None

    def baseline(self, name: str) -> Baseline:
        return next(b for b in self.baselines if b.name == name)


def load_manifest(path: Path = MANIFEST) -> Manifest:
    """Read and check a manifest: every entry, before anything runs or is written. A mistake
    is a UsageError naming the entry and the key."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as e:
        raise UsageError(f"manifest {path}: cannot read it: {e}") from None
    where = f"manifest {path}"
    if not isinstance(data, dict) or not isinstance(data.get("baselines"), list) or not data["baselines"]:
        raise UsageError(f"{where}: needs 'baselines', a list of entries")
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise UsageError(f"{where}: unknown keys {unknown} (it takes {list(TOP_KEYS)})")
    base = path.resolve().parent
    out, names = [], set()
    for i, entry in enumerate(data["baselines"]):
        out.append(_baseline(entry, f"{where}: baselines[{i}]", where, base, names))
    _check_parents(out, where)
    ladder, tuning = _pages(data, out, where)
    fold = _fold(data.get("fold"), base, where)
    return Manifest(
        path.resolve(),
        (base / str(data.get("results", "results"))).resolve(),
        (base / str(data.get("runs", "runs"))).resolve(),
        (base / data["page"]).resolve() if data.get("page") else None,
        str(data.get("title") or "Baselines"),
        str(data.get("intro") or ""),
        tuple(ladder),
        tuple(out),
        tuple(tuning),
        **fold,
    )


def _fold(fold, base: Path, where: str) -> dict:
    """The manifest's ``fold``: {protocol_records: a records manifest, held_out: a RESULTS.json},
    each relative to the manifest and there."""
    if fold is None:
        return {}
    if not isinstance(fold, dict) or not set(fold) <= set(FOLD_KEYS):
        raise UsageError(f"{where}: fold must be a mapping with keys among {list(FOLD_KEYS)}, got {fold!r}")
    out = {}
    for key, name in fold.items():
        path = (base / str(name)).resolve()
        if not path.is_file():
            raise UsageError(f"{where}: fold: {key}: {path} is not a file")
        out[key] = path
    return out


def _baseline(entry, at: str, where: str, base: Path, names: set) -> Baseline:
    """One entry of the manifest, checked (``at``: where it is, for the errors; ``names``: the
    names so far, which it joins); its task's keys first, then what kind of baseline it is."""
    if not isinstance(entry, dict):
        raise UsageError(f"{at}: an entry is a mapping")
    name = entry.get("name")
    if not isinstance(name, str) or not name.isidentifier():
        raise UsageError(f"{at}: 'name' must be an identifier, got {name!r}")
    at = f"{where}: baseline {name}"
    if name in names:
        raise UsageError(f"{at}: the name is used twice")
    names.add(name)
    unknown = sorted(set(entry) - set(KEYS))
    if unknown:
        raise UsageError(f"{at}: unknown keys {unknown} (an entry takes {list(KEYS)})")
    kinds = [k for k in ("controller", "records", "algo") if k in entry]
    if len(kinds) > 1:
        raise UsageError(f"{at}: give one of 'controller', 'records' or a training ('algo' ...), not {kinds}")
    kw = _task_fields(entry, name, at)
    if "records" in entry:
        files = entry["records"] if isinstance(entry["records"], list) else [entry["records"]]
        paths = tuple((base / f).resolve() for f in files)
        missing = [str(p) for p in paths if not p.is_file()]
        if missing:
            raise UsageError(f"{at}: records not found: {missing}")
        return Baseline(name, records=paths, **kw)
    if "controller" in entry:
        extra = sorted(set(entry) & set(TRAINING_KEYS))
        if entry["controller"] not in CONTROLLERS or extra:
            raise UsageError(
                f"{at}: controller must be one of {CONTROLLERS} with no training keys, got "
                f"{entry['controller']!r}" + (f" and {extra}" if extra else "")
            )
        return Baseline(name, controller=entry["controller"], **kw)
    return _training(entry, name, at, base, kw)


def _task_fields(entry: dict, name: str, at: str) -> dict:
    """The fields every kind of baseline has: its label, task and protocol, checked."""
    kw = dict(
        label=str(entry.get("label") or name),
        env_id=str(entry.get("env_id", "")),
        env_kwargs=dict(entry.get("env_kwargs") or {}),
    )
    _check_task(at, kw["env_id"], kw["env_kwargs"])
    episodes = entry.get("protocol_episodes", 5)
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise UsageError(f"{at}: protocol_episodes must be a whole number >= 1, got {episodes!r}")
    kw["protocol_episodes"] = episodes
    robots = entry.get("protocol_robots", ["nominal"])
    if (
        not isinstance(robots, list)
        or "nominal" not in robots
        or len(set(robots)) != len(robots)
        or not set(robots) <= set(ROBOT_SETS)
    ):
        raise UsageError(
            f"{at}: protocol_robots must be a list of distinct test robot sets from "
            f"{list(ROBOT_SETS)} that includes 'nominal', got {robots!r}"
        )
    kw["protocol_robots"] = tuple(r for r in ROBOT_SETS if r in robots)
    return kw


def _training(entry: dict, name: str, at: str, base: Path, kw: dict) -> Baseline:
    """A trained baseline: its algorithm, hyperparameter entry, seeds and step counts, checked."""
    from agents.seeds import TRAIN_SEED_LIMIT
    from agents.training import ALGOS, load_hyperparams

    algo = entry.get("algo")
    if algo not in ALGOS:
        raise UsageError(f"{at}: algo must be one of {list(ALGOS)}, got {algo!r}")
    hp = base / str(entry.get("hyperparams", f"hyperparams/{algo}.yml"))
    try:
        hp_entry = load_hyperparams(hp, kw["env_id"])
    except UsageError as e:
        raise UsageError(f"{at}: {e}") from None
    seeds = entry.get("seeds")
    if (
        not isinstance(seeds, list)
        or not seeds
        or len(set(seeds)) != len(seeds)
        or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < TRAIN_SEED_LIMIT for s in seeds)
    ):
        raise UsageError(
            f"{at}: seeds must be a list of distinct whole numbers in [0, {TRAIN_SEED_LIMIT}), got {seeds!r}"
        )
    numbers = {}
    for key, lo in (
        ("timesteps", 1),
        ("n_envs", 1),
        ("eval_freq", 0),
        ("eval_episodes", 1),
        ("checkpoint_freq", 0),
    ):
        value = entry.get(key, hp_entry.get("n_timesteps") if key == "timesteps" else None)
        if value is None:
            continue
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise UsageError(f"{at}: {key} must be a whole number >= {lo}, got {value!r}")
        numbers[key] = value
    if "timesteps" not in numbers:
        raise UsageError(f"{at}: no timesteps (nor n_timesteps in {hp})")
    from agents.training import EVAL_SETS

    eval_set = entry.get("eval_set", "draw")
    if eval_set not in EVAL_SETS:
        raise UsageError(f"{at}: eval_set must be one of {', '.join(EVAL_SETS)}, got {eval_set!r}")
    if eval_set != "draw":
        numbers["eval_set"] = eval_set
    return Baseline(
        name,
        algo=algo,
        hyperparams=hp,
        hyperparams_entry=hp_entry,
        seeds=tuple(seeds),
        parent=entry.get("parent"),
        **numbers,
        **kw,
    )


def _check_parents(out: list, where: str) -> None:
    """Each parent names a trained baseline of the manifest that has the child's seeds, and no
    parents form a cycle."""
    by_name = {b.name: b for b in out}
    for b in out:
        if b.parent is not None:
            p = by_name.get(b.parent)
            if p is None or not p.trained:
                raise UsageError(
                    f"{where}: baseline {b.name}: parent must name a trained baseline of this manifest, "
                    f"got {b.parent!r}"
                )
            if not set(b.seeds) <= set(p.seeds):
                raise UsageError(
                    f"{where}: baseline {b.name}: its seeds {list(b.seeds)} must be among its parent "
                    f"{p.name}'s {list(p.seeds)} (seed k starts from the parent's seed k)"
                )
    for b in out:  # no cycle of parents
        seen, at = set(), b
        while at.parent is not None:
            if at.name in seen:
                raise UsageError(f"{where}: baseline {b.name}: its parents form a cycle")
            seen.add(at.name)
            at = by_name[at.parent]


def _pages(data: dict, out: list, where: str) -> tuple[list, list]:
    """The manifest's ``ladder`` tables (a list of {page, rungs}) and ``tuning`` baselines, checked."""
    names = {b.name for b in out}
    ladder = data.get("ladder") or []
    ladder = [ladder] if isinstance(ladder, dict) else ladder
    if not isinstance(ladder, list) or any(
        not isinstance(x, dict) or set(x) != {"page", "rungs"} or not set(x["rungs"]) <= names for x in ladder
    ):
        raise UsageError(
            f"{where}: ladder must be {{page, rungs}}, or a list of them (a table per page), with rungs naming "
            "baselines of this manifest"
        )
    tuning = data.get("tuning") or []
    ppo = [b.name for b in out if b.trained and b.algo == "ppo"]
    if not isinstance(tuning, list) or not set(tuning) <= set(ppo) or len(set(tuning)) != len(tuning):
        raise UsageError(
            f"{where}: tuning must be a list of distinct PPO baselines of this manifest (those are "
            f"{ppo}), got {tuning!r}"
        )
    return ladder, tuning


def _check_task(at: str, env_id: str, env_kwargs: dict) -> None:

    import gimball_env  # noqa: F401

    try:
        gym.spec(env_id)
    except gym.error.Error as e:
        raise UsageError(f"{at}: env_id: {e}") from None
    try:
        check_kwargs(env_kwargs, f"{at}: env_kwargs")
    except UsageError as e:
        raise UsageError(str(e)) from None


def registered_task_hashed(env_id: str) -> bool:
    """Whether a job's hash holds its env id's registered kwargs (the task's reward weights and
    step): from the v3 tasks on, so that changing a registered task before its release makes
    its records stale instead of silently reusing them. (The older ids' records predate this,
    and their registered kwargs are frozen by Gymnasium's versioning rule.)"""
    name, _, version = env_id.rpartition("-v")
    return name in ("GimBallFast", "GimBallIce") and version.isdigit() and int(version) >= 3
