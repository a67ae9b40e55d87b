"""Every published baseline rebuilt from one manifest: ``python -m agents.baselines``.

    python -m agents.baselines run                         # agents/baselines.yml: train, evaluate, record, render
    python -m agents.baselines run --only fast_floor_ahead --workers 2
    python -m agents.baselines run --ray auto              # the same runs as Ray tasks on a cluster
    python -m agents.baselines retrain --only fast_v2_told # a clone's recorded runs trained again, checked against their records
    python -m agents.baselines retrain --only fast_v2_lstm --seeds 1   # one seed of it
    python -m agents.baselines retrain --replace --only ice_v2_told     # and record anew those that differ
    python -m agents.baselines report [--check]            # the pages and figures from the committed records
    python -m agents.baselines list                        # each (baseline, seed), its hash and whether it is done

**The manifest** (``agents/baselines.yml``; YAML) names every baseline: ``name`` (an
identifier), ``label`` (its line on the pages), ``env_id`` and ``env_kwargs``, and then either
a training (``algo``, ``hyperparams``: a zoo-format file relative to the manifest, its entry
for the env id; ``timesteps``; ``seeds``; optionally ``n_envs``, ``parent``: the baseline whose
run of the same seed it warm-starts from, ``eval_freq``, ``checkpoint_freq``), or a
``controller`` (``model-based``: the oracle; evaluated, never trained), or ``records``: protocol
records kept from runs this manifest cannot rebuild (their folders are gone), shown as such.
``protocol_episodes`` (default 5) sets the test set. Top-level keys: ``results`` (where the
records and small artefacts go, committed), ``runs`` (where run folders go, ignored by git),
``page`` (the protocol page the report renders), ``title`` and ``intro``, and ``ladder``
(``page``: the pages, one or a list, whose ladder table it renders between its markers;
``rungs``: the baselines of the table; or a list of such tables, one per page).

**A run** is a (baseline, seed), identified by the sha256 of its whole configuration: the
env id and kwargs, the algorithm, the hyperparameter *entry* (its content, not its file name),
the steps, seed, evaluation and checkpoint settings, the parent run's hash and the protocol's
version and episodes. A changed entry gets another hash and trains anew (a changed protocol
only evaluates anew: the run folder is keyed by the training's part of the hash); an
unchanged one whose record is in ``results`` is skipped. Its artefacts go to ``<results>/<name>/s<seed>-<hash>/``
(``run.yml``: the configuration, hash, commit and package versions, wall times; the run's
``config.yml``, ``train_summary.yml``, ``evaluations.npz``, the training scalars as
``scalars.csv``, and ``protocol.json``, the protocol record): written into a temporary folder
and renamed into place once every file is there, so a kill at any instant leaves a run either
recorded whole or not at all. Models and checkpoints stay in the run folder under ``runs``.

Each run is evaluated at its final model, and a warm start begins from its parent's final
model (a run's best evaluation during training is kept in its folder, but it was picked on 5
training-time episodes).

**Kill it and rerun: it continues.** A recorded run is skipped. A run whose training finished
is evaluated from its saved model. A run whose training was stopped resumes from its last
checkpoint (``train.py --resume``: the final model a SIGINT/SIGTERM saved, else the last
periodic checkpoint). Ctrl-C or SIGTERM to the command stops its pool in order: each training
under way saves its model short of its steps, nothing is recorded, and it exits with 128 + the
signal's number; SIGKILL leaves the periodic checkpoints only; SB3's checkpoints hold the weights, optimiser and statistics but not the
envs' state or the sampler's random stream, so a run resumed mid-training is a valid run of
its configuration but not the bits an uninterrupted one gives, and its run.yml and protocol
record say so (``resumed_from``: the attempt it continued). A run killed before its first
checkpoint starts again from scratch, which gives the uninterrupted run's bits.

**Workers.** ``--workers N`` (default: the CPU count, never more runs than cores): a local
pool of N processes, each run's physics on ``cores // N`` threads and torch on one; a run
whose parent is not yet trained waits for it. ``--ray ADDRESS`` sends the same runs to a Ray
cluster as tasks (``ray.init(address=ADDRESS)``; ``local`` starts a local cluster), each
asking for its threads as CPUs; each run's artefacts come back to the driver, which writes
them into ``results``. On a cluster a run's folder (models, checkpoints) is on the node that
trained it: a rerun resumes a stopped run only where that folder is reachable (a shared
``runs``), and trains it again elsewhere. Progress lines per run: started (with its log), its steps every two
minutes while it trains, done or failed; a failed run does not stop the others, and the
summary names it (exit status 1).

**Reproducible on one machine**: the same entry and seed at the same commit on the same
machine give the same weights, statistics and record, to the bit (``tests/test_baselines.py``);
across machines float rounding differs and a closed loop carries it on, so records agree
only within the spread of seeds.

**A clone has the records, not the models.** ``retrain`` trains again the recorded runs whose
run folders are not here and compares each with its record (``run(..., retrain=True)``):
its protocol records episode by episode, its evaluations during training, and its final
weights' sha256 (``model_sha256`` in run.yml, from records made since it was added). A run
that reproduces its record is the run the record measured, and agents.ship may ship it; one
that does not is reported with what differs, and its record is left as it was. agents.ship
checks every candidate run folder against its record the same way before it competes.
``retrain --replace`` records anew the runs that do not reproduce their records (records made
on another machine, or with other versions: their run.yml says which): the new record,
measured from the model now here, replaces the old one whole (written beside it, then renamed),
its run.yml keeps the old one's commit, versions and what differed (``replaces``), and the
pages are rendered again. A kill leaves each record either the old or the new one.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import yaml

from agents.cli import ArgumentParser, UsageError, check_kwargs, run as run_cli
from agents.controllers import CONTROLLERS, ROBOT_SETS
from agents.runs import repo_relative, version_differences, versions
from gimball_env.cli import console_entry, pool_worker_init
from gimball_env.files import atomic_write_text

REPO = Path(__file__).resolve().parent.parent
MANIFEST = Path(__file__).resolve().parent / "baselines.yml"
TRAINING_KEYS = (
    "algo",
    "hyperparams",
    "timesteps",
    "seeds",
    "n_envs",
    "parent",
    "eval_freq",
    "eval_episodes",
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
TOP_KEYS = ("results", "runs", "page", "title", "intro", "ladder", "baselines", "tuning")
ARTEFACTS = ("run.yml", "config.yml", "train_summary.yml", "evaluations.npz", "scalars.csv", "protocol.json")


# ---------------------------------------------------------------------------- the manifest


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

    def baseline(self, name: str) -> Baseline:
        return next(b for b in self.baselines if b.name == name)


def load_manifest(path: Path = MANIFEST) -> Manifest:
    """Read and check a manifest: every entry, before anything runs or is written. A mistake
    is a UsageError naming the entry and the key."""
    from agents.training import ALGOS, load_hyperparams
    from agents.seeds import TRAIN_SEED_LIMIT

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
        at = f"{where}: baselines[{i}]"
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
        if "records" in entry:
            files = entry["records"] if isinstance(entry["records"], list) else [entry["records"]]
            paths = tuple((base / f).resolve() for f in files)
            missing = [str(p) for p in paths if not p.is_file()]
            if missing:
                raise UsageError(f"{at}: records not found: {missing}")
            out.append(Baseline(name, records=paths, **kw))
            continue
        if "controller" in entry:
            extra = sorted(set(entry) & set(TRAINING_KEYS))
            if entry["controller"] not in CONTROLLERS or extra:
                raise UsageError(
                    f"{at}: controller must be one of {CONTROLLERS} with no training keys, got "
                    f"{entry['controller']!r}" + (f" and {extra}" if extra else "")
                )
            out.append(Baseline(name, controller=entry["controller"], **kw))
            continue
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
        out.append(
            Baseline(
                name,
                algo=algo,
                hyperparams=hp,
                hyperparams_entry=hp_entry,
                seeds=tuple(seeds),
                parent=entry.get("parent"),
                **numbers,
                **kw,
            )
        )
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
    ladder = data.get("ladder") or []
    ladder = [ladder] if isinstance(ladder, dict) else ladder
    if not isinstance(ladder, list) or any(
        not isinstance(x, dict) or set(x) != {"page", "rungs"} or not set(x["rungs"]) <= set(by_name) for x in ladder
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
    )


def _check_task(at: str, env_id: str, env_kwargs: dict) -> None:
    import gymnasium as gym

    import gimball_env  # noqa: F401

    try:
        gym.spec(env_id)
    except gym.error.Error as e:
        raise UsageError(f"{at}: env_id: {e}") from None
    try:
        check_kwargs(env_kwargs, f"{at}: env_kwargs")
    except UsageError as e:
        raise UsageError(str(e)) from None


# ---------------------------------------------------------------------------------- the runs


def registered_task_hashed(env_id: str) -> bool:
    """Whether a job's hash holds its env id's registered kwargs (the task's reward weights and
    step): from the v3 tasks on, so that changing a registered task before its release makes
    its records stale instead of silently reusing them. (The older ids' records predate this,
    and their registered kwargs are frozen by Gymnasium's versioning rule.)"""
    name, _, version = env_id.rpartition("-v")
    return name in ("GimBallFast", "GimBallIce") and version.isdigit() and int(version) >= 3


@dataclass(frozen=True)
class Job:
    """One (baseline, seed): what it runs, its hash, and its parent's job."""

    baseline: Baseline
    seed: int | None
    parent: "Job | None" = None

    @property
    def train_config(self) -> dict:
        """What the training depends on: the run folder's hash (a changed evaluation does not
        retrain). A controller trains nothing: its task only."""
        b = self.baseline
        out = {"env_id": b.env_id, "env_kwargs": b.env_kwargs}
        if registered_task_hashed(b.env_id):  # (older ids keep their records' hashes)
            out["registered_kwargs"] = dict(gym.spec(b.env_id).kwargs)
        if b.controller:
            return {**out, "controller": b.controller}
        return {
            **out,
            "algo": b.algo,
            "hyperparams": b.hyperparams_entry,
            "timesteps": b.timesteps,
            "seed": self.seed,
            "n_envs": b.n_envs,
            "eval_freq": b.eval_freq,
            "eval_episodes": b.eval_episodes,
            "checkpoint_freq": b.checkpoint_freq,
            "parent": self.parent.train_hash if self.parent else None,
        }

    @property
    def config(self) -> dict:
        """The whole configuration, the record's hash: the training's and the protocol's."""
        from agents.protocol import PROTOCOL_VERSION

        protocol = {"version": PROTOCOL_VERSION, "episodes": self.baseline.protocol_episodes}
        if self.baseline.protocol_robots != ("nominal",):  # (the records from before the robot sets keep their hash)
            protocol["robots"] = list(self.baseline.protocol_robots)
        return {**self.train_config, "protocol": protocol}

    @property
    def hash(self) -> str:
        return _digest(self.config)

    @property
    def train_hash(self) -> str:
        return _digest(self.train_config)

    @property
    def key(self) -> str:
        """Where its record goes under results: ``<name>/s<seed>-<hash[:12]>``."""
        return self._key(self.hash)

    def _key(self, digest: str) -> str:
        return f"{self.baseline.name}/" + (f"s{self.seed}-" if self.seed is not None else "") + digest[:12]

    def results_dir(self, m: Manifest) -> Path:
        return m.results / self.key

    def run_base(self, m: Manifest) -> Path:
        """Its run folders (training attempts) under runs: ``<name>/s<seed>-<train_hash[:12]>``."""
        return m.runs / self._key(self.train_hash)


def _digest(config: dict) -> str:
    return hashlib.sha256(json.dumps(plain_data(config), sort_keys=True).encode()).hexdigest()


def plain_data(value):
    """A YAML-safe copy of a record's data: keys as strings, tuples as lists, paths as strings."""
    if isinstance(value, dict):
        return {str(k): plain_data(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_data(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def jobs_of(m: Manifest, only=None, seeds=None) -> list[Job]:
    """Every (baseline, seed) of the manifest (controllers: one job), parents before children;
    ``only``: those baselines (and what they start from); ``seeds``: those training seeds of the
    trained baselines (a controller has none, so it is left out)."""
    if only:
        unknown = sorted(set(only) - {b.name for b in m.baselines})
        if unknown:
            raise UsageError(f"--only: no baselines {unknown} in {m.path} (it has {[b.name for b in m.baselines]})")
    if seeds is not None:
        chosen = [b for b in m.baselines if (not only or b.name in only) and b.trained and not b.records]
        have = sorted({s for b in chosen for s in b.seeds})
        unknown = sorted(set(seeds) - set(have))
        if unknown:
            raise UsageError(
                f"--seeds: {unknown} is not a training seed of "
                + (f"{sorted(only)}" if only else "any baseline")
                + f" (those are {have})"
            )
    made: dict[tuple, Job] = {}

    def job(b: Baseline, seed) -> Job:
        if (b.name, seed) not in made:
            parent = job(m.baseline(b.parent), seed) if b.parent else None
            made[(b.name, seed)] = Job(b, seed, parent)
        return made[(b.name, seed)]

    wanted = set(only or [b.name for b in m.baselines])
    for b in m.baselines:
        if b.name in wanted and not b.records:
            for seed in b.seeds if b.trained else (None,):
                if seeds is None or (seed is not None and seed in seeds):
                    job(b, seed)
    return list(made.values())


def is_done(job: Job, m: Manifest) -> bool:
    return (job.results_dir(m) / "run.yml").is_file()


_COMMIT = []  # this process's commit, asked once: the code it imported is the code it runs


def commit() -> str | None:
    """The repository's commit when this process first asked (with ``+dirty`` when its tracked
    files differed from it), or None outside a git checkout."""
    if not _COMMIT:
        _COMMIT.append(_git_commit())
    return _COMMIT[0]


def _git_commit() -> str | None:
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True, check=True)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty else "")


def _attempts(base: Path, job: Job) -> list[Path]:
    """The job's training attempts (train.py run folders), oldest first."""
    folder = base / job.baseline.algo
    if not folder.is_dir():
        return []
    prefix = f"{job.baseline.env_id}_"
    found = [p for p in folder.iterdir() if p.name.startswith(prefix) and p.name[len(prefix) :].isdigit()]
    return sorted(found, key=lambda p: int(p.name[len(prefix) :]))


def _finished(run: Path, total: int) -> bool:
    summary = run / "train_summary.yml"
    if not summary.is_file():
        return False
    s = yaml.safe_load(summary.read_text()) or {}
    return not s.get("interrupted") and int(s.get("timesteps", 0)) >= total


def trained_run(job: Job, m: Manifest) -> Path | None:
    """The job's finished training run folder, or None."""
    done = [r for r in _attempts(job.run_base(m), job) if _finished(r, job.baseline.timesteps)]
    return done[-1] if done else None


def _versions_problem(run: Path) -> str | None:
    """Why a training attempt was not made with this process's package versions (as its
    config.yml records them), or None when it was."""
    made = (
        (yaml.safe_load((run / "config.yml").read_text()) or {}).get("versions")
        if (run / "config.yml").is_file()
        else None
    )
    if made is None:
        return "its config.yml records no package versions"
    other = version_differences(made)
    return f"trained with {', '.join(other)}" if other else None


def trained_here(job: Job, m: Manifest) -> Path | None:
    """The job's finished run folder when it was trained with this process's package versions
    (a record made from it names them), or None."""
    done = trained_run(job, m)
    return done if done is not None and _versions_problem(done) is None else None


PROGRESS_EVERY = 120.0  # s between the progress lines of the runs under way


def training_steps(job: Job, m: Manifest) -> int | None:
    """How far the job's newest training attempt has got: its last evaluation's or checkpoint's
    steps (None before either, or for a controller)."""
    if not job.baseline.trained:
        return None
    attempts = _attempts(job.run_base(m), job)
    if not attempts:
        return None
    run, found = attempts[-1], []
    npz = run / "eval" / "evaluations.npz"
    if npz.is_file():
        import numpy as np

        try:
            t = np.load(npz)["timesteps"]
            found += [int(t[-1])] if len(t) else []
        except (OSError, ValueError, KeyError):  # (being replaced: the next line will tell)
            pass
    from agents.runs import checkpoint_steps

    found += [checkpoint_steps(p) for p in run.glob("rl_model_*_steps.zip")]
    return max(found) if found else None


def _train(job: Job, m: Manifest, nthread: int, resumed: dict | None = None) -> Path:
    """Train the job (or resume its stopped training) unless it is trained: its run folder.
    ``resumed``: filled with the attempt it resumed, where it resumed one."""
    from agents import training

    done = trained_here(job, m)
    if done is not None:
        return done
    b, base = job.baseline, job.run_base(m)
    if (other := trained_run(job, m)) is not None:
        print(f"not using the finished {other}: {_versions_problem(other)}; training anew beside it", flush=True)
    resumable = []
    for r in _attempts(base, job):
        if not ((r / f"{b.env_id}.zip").exists() or any(r.glob("rl_model_*_steps.zip"))) or _finished(r, b.timesteps):
            continue
        if why := _versions_problem(r):  # (one run trained with two versions of its packages is neither's record)
            print(f"not resuming {r}: {why}; training anew beside it", flush=True)
            continue
        resumable.append(r)
    common = dict(
        log_dir=base,
        nthread=nthread,
        no_progress=True,
        eval_freq=b.eval_freq,
        eval_episodes=b.eval_episodes,
        checkpoint_freq=b.checkpoint_freq,
    )
    if resumable:
        request = training.TrainRequest(resume=resumable[-1], **common)
        print(f"resuming {resumable[-1]}", flush=True)
        if resumed is not None:
            resumed["resumed_from"] = repo_relative(resumable[-1])
    else:
        parent = trained_run(job.parent, m) if job.parent else None
        if job.parent and parent is None:
            why = (
                (
                    "is recorded but its run folder is not here (python -m agents.baselines retrain --only "
                    f"{job.parent.baseline.name} trains it again)"
                )
                if is_done(job.parent, m)
                else "is not trained"
            )
            raise RuntimeError(f"its parent {job.parent.key} {why}")
        request = training.TrainRequest(
            env_id=b.env_id,
            algo=b.algo,
            env_kwargs=dict(b.env_kwargs),
            timesteps=b.timesteps,
            n_envs=b.n_envs,
            seed=job.seed,
            hyperparams=b.hyperparams,
            trained_agent=None if parent is None else parent / f"{job.parent.baseline.env_id}.zip",  # (its own task)
            **common,
        )
    run = training.run(request)  # (its config.yml records the equivalent train.py command)
    if not _finished(run, b.timesteps):
        raise RuntimeError(f"training stopped before its {b.timesteps} steps ({run})")
    return run


def scalars_csv(run: Path) -> str:
    """The run's TensorBoard scalars as CSV (tag, step, value), in tag then step order."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    rows = []
    for events in sorted((run / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            rows += [(tag, e.step, e.value) for e in acc.Scalars(tag)]
    rows.sort(key=lambda r: (r[0], r[1]))
    return "tag,step,value\n" + "".join(f"{t},{s},{v!r}\n" for t, s, v in rows)


def run_job(job: Job, m: Manifest, nthread: int = 1) -> dict:
    """Train (unless trained) and evaluate one job on the protocol: ``{name: bytes}`` of its
    artefacts (ARTEFACTS), which the caller writes into its results folder."""
    from agents import protocol as pr
    from agents.evaluate import SB3Policy, one_torch_thread, make_policy, policy_env_id

    one_torch_thread()
    t0, c0 = time.time(), time.process_time()
    b = job.baseline
    files, meta = (
        {},
        {
            "baseline": b.name,
            "label": b.label,
            "seed": job.seed,
            "hash": job.hash,
            "train_hash": job.train_hash,
            "config": job.config,
            "commit": commit(),
            "versions": versions(),
        },
    )
    if b.trained:
        earlier = trained_here(job, m)  # trained by an earlier build (then evaluated anew: a changed protocol)
        resumed = {}
        run = _train(job, m, nthread, resumed)
        if resumed:  # not the uninterrupted run's bits (SB3's checkpoints hold no env state): the record says so
            meta["resumed_from"] = resumed["resumed_from"]
        meta["train_wall_seconds"] = round(time.time() - t0, 1)
        # this process's CPU seconds (all its threads): what the run costs whatever else ran beside it
        meta["train_cpu_seconds"] = round(time.process_time() - c0, 1)
        if earlier is not None:  # its training's wall time is that build's, from the run's own summary
            summary = yaml.safe_load((run / "train_summary.yml").read_text()) or {}
            meta["train_wall_seconds"] = summary.get("wall_seconds")
            meta["trained_by_an_earlier_build"] = True
        meta["run_folder"] = repo_relative(run)
        meta["model_sha256"] = model_digest(run / f"{b.env_id}.zip")  # (what agents.ship checks a run folder by)
        policy = SB3Policy(run / f"{b.env_id}.zip")  # the run's final model (not its best evaluation's)
        for name, src in (
            ("config.yml", run / "config.yml"),
            ("train_summary.yml", run / "train_summary.yml"),
            ("evaluations.npz", run / "eval" / "evaluations.npz"),
        ):
            if src.is_file():
                files[name] = src.read_bytes()
        files["scalars.csv"] = scalars_csv(run).encode()
        env_id = policy_env_id(policy)
        kwargs = dict(policy.task)
    else:
        policy, env_id, kwargs = make_policy(b.controller), b.env_id, dict(b.env_kwargs)
    t1 = time.time()
    for robots in b.protocol_robots:  # protocol.json: the nominal robots; protocol_<set>.json: the others
        task = pr.robot_set_kwargs(kwargs, robots)
        seeds = pr.held_out_set(env_id, task, b.protocol_episodes)
        results = pr.run_protocol([policy], env_id, task, b.protocol_episodes, seeds=seeds)
        record = pr.results_record([policy], env_id, task, b.protocol_episodes, seeds, results, robots=robots)
        for r in record["runs"]:
            r.update(commit=meta["commit"], run_hash=job.hash[:12], baseline=b.name)
            if "resumed_from" in meta:
                r["resumed_from"] = meta["resumed_from"]
        files[protocol_file(robots)] = (json.dumps(record, indent=1) + "\n").encode()
    meta["protocol_wall_seconds"] = round(time.time() - t1, 1)
    files["run.yml"] = yaml.safe_dump(plain_data(meta), sort_keys=False).encode()
    return files


def protocol_file(robots: str = "nominal") -> str:
    """The name of a run's protocol record on the test robot set ``robots``."""
    return "protocol.json" if robots == "nominal" else f"protocol_{robots}.json"


def model_digest(path: Path) -> str:
    """The sha256 of a saved SB3 model's policy weights (``policy.pth``'s tensors by name, with
    their dtypes and shapes): two files of the same weights agree whatever else their zips hold
    (agents.ship rewrites one field of the zip)."""
    import io
    import zipfile

    import torch

    with zipfile.ZipFile(path) as z:
        state = torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu", weights_only=True)
    h = hashlib.sha256()
    for name in sorted(state):
        t = state[name].detach().cpu().contiguous()
        h.update(f"{name}|{t.dtype}|{tuple(t.shape)}|".encode())
        h.update(t.numpy().tobytes())
    return h.hexdigest()


VOLATILE_RUN_FIELDS = ("policy", "wall_seconds", "command", "commit", "resumed_from", "trained_from")  # (a rerun's own)


def _same_arrays(a: bytes | Path, b: bytes | Path) -> bool:
    import io

    import numpy as np

    load = lambda x: np.load(io.BytesIO(x) if isinstance(x, bytes) else x)  # noqa: E731
    with load(a) as x, load(b) as y:
        return sorted(x.files) == sorted(y.files) and all(np.array_equal(x[k], y[k]) for k in x.files)


def record_differences(job: Job, m: Manifest, files: dict) -> list[str]:
    """What a run trained again (``files``: run_job's artefacts) does not reproduce of the
    job's committed record: its protocol records (every cell's every episode, the runs' fields
    but where and when it ran), its evaluations during training, its model's digest."""
    rec = job.results_dir(m)
    out = []
    for path in sorted(rec.glob("protocol*.json")):

        def plain(data):
            r = json.loads(data)
            for run in r["runs"]:
                for k in VOLATILE_RUN_FIELDS:
                    run.pop(k, None)
            return r

        if path.name not in files or plain(files[path.name]) != plain(path.read_bytes()):
            out.append(path.name)
    if (rec / "evaluations.npz").is_file():
        if "evaluations.npz" not in files or not _same_arrays(files["evaluations.npz"], rec / "evaluations.npz"):
            out.append("evaluations.npz")
    want = (yaml.safe_load((rec / "run.yml").read_text()) or {}).get("model_sha256")
    got = (yaml.safe_load(files.get("run.yml", b"")) or {}).get("model_sha256")
    if want and got != want:
        out.append("the model's weights (run.yml model_sha256)")
    return out


def run_differs_from_record(job: Job, m: Manifest, run: Path) -> str | None:
    """None when the run folder holds the model the job's committed record measured; else why
    not, or why it cannot be told (agents.ship ships only the runs their records describe)."""
    return model_differs_from_record(job, m, run / f"{job.baseline.env_id}.zip", run / "eval" / "evaluations.npz")


def model_differs_from_record(job: Job, m: Manifest, model: Path, evaluations: Path | None = None) -> str | None:
    """None when ``model`` (a run's final model, or an agent shipped from it) has the weights the
    job's record measured, by their digest, or for a record from before the digest, when
    ``evaluations`` (the run's evaluations during training) are the record's; else why not."""
    rec = job.results_dir(m)
    want = (yaml.safe_load((rec / "run.yml").read_text()) or {}).get("model_sha256")
    if want:
        got = model_digest(model)
        if got == want:
            return None
        return (
            f"its final model's weights are not those its record measured (sha256 {got[:12]}, the record's {want[:12]})"
        )
    if (rec / "evaluations.npz").is_file() and evaluations is not None and evaluations.is_file():
        if _same_arrays(evaluations, rec / "evaluations.npz"):
            return None
        return "its evaluations during training are not those of its record"
    return "its record holds neither its model's digest nor its evaluations during training: nothing shows it is the run the record measured"


def write_results(job: Job, m: Manifest, files: dict) -> Path:
    """The job's artefacts into its results folder, whole or not at all: a temporary folder
    beside it, every file written and synced, then renamed into place."""
    dest = job.results_dir(m)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dest.name}.", dir=dest.parent))
    try:
        for name, data in files.items():
            with open(tmp / name, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
        if dest.exists():  # (a rerun of a recorded job: the old one goes only once the new one is whole)
            old = dest.with_name(f".{dest.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(dest, old)
            os.replace(tmp, dest)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return dest


def _worker_job(payload) -> dict:
    """A pool worker's (or Ray task's) job: its log to the run's pipeline.log, its artefacts
    (or its error) back to the driver. It reads the manifest again (a worker may be another
    machine): a manifest changed since the driver planned the run, which would train another
    configuration than the one the driver records, fails the run and says so."""
    manifest_path, name, seed, nthread, planned = payload
    try:
        m = load_manifest(manifest_path)
        job = next((j for j in jobs_of(m, [name]) if j.baseline.name == name and j.seed == seed), None)
    except (UsageError, OSError) as e:
        return {"hash": planned, "error": f"the manifest cannot be read now: {e}", "log": str(manifest_path)}
    if job is None or job.hash != planned:
        return {
            "hash": planned,
            "error": f"{manifest_path} changed since this build planned the run (its entry "
            f"{name} seed {seed} is now {'gone' if job is None else job.hash[:12]}); nothing was run: rerun "
            "the build",
            "log": str(manifest_path),
        }
    log = job.run_base(m) / "pipeline.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    with open(log, "a") as f, contextlib.redirect_stdout(f), contextlib.redirect_stderr(f):
        print(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} {job.key}", flush=True)
        try:
            files = run_job(job, m, nthread)
        except BaseException as e:  # noqa: BLE001  (a failed run is reported, the others go on)
            import traceback

            traceback.print_exc()
            return {"hash": planned, "error": f"{type(e).__name__}: {e}", "log": str(log)}
    return {"hash": planned, "files": files, "log": str(log), "wall": time.time() - t0}


def run(
    m: Manifest,
    only=None,
    workers: int | None = None,
    ray_address: str | None = None,
    say=print,
    retrain: bool = False,
    seeds=None,
    replace: bool = False,
) -> dict:
    """Run every job of ``m`` (``only``: those baselines; ``seeds``: those seeds) that is not recorded; returns
    ``{"done": [...], "skipped": [...], "failed": {key: error}}``.

    ``retrain``: instead, train again every *recorded* run whose run folder is not here (a
    fresh clone holds the records, not the models), evaluate it on the protocol as its build
    did, and compare: "done" are the runs that reproduce their committed record bit for bit
    (protocol records, evaluations, weights), "failed" the others, with what differs. Its
    record is never rewritten; the run folder stays, for agents.ship, which checks it again.
    ``replace`` (with ``retrain``): a run that differs from its record is recorded anew instead
    (its new record replaces the old one whole, and its run.yml names what it replaced): "replaced"."""
    if replace and not retrain:
        raise ValueError("replace applies to retrain only")
    jobs = jobs_of(m, only, seeds)
    for stale in m.results.glob("*/.*"):  # a write cut short by a kill (write_results' temporary folders)
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
    # seed by seed across the baselines (every rung's first seed before any rung's second), so that a
    # build cut short has the whole ladder at fewer seeds; a warm start still waits for its parent
    rank = {b.name: i for i, b in enumerate(m.baselines)}
    order = sorted(
        jobs, key=lambda j: ((j.baseline.seeds.index(j.seed) if j.seed is not None else -1), rank[j.baseline.name])
    )
    if retrain:
        todo = [j for j in order if j.baseline.trained and is_done(j, m) and trained_run(j, m) is None]
    else:
        todo = [j for j in order if not is_done(j, m)]
    skipped = [j.key for j in jobs if j not in todo]
    cores = os.cpu_count() or 1
    workers = max(1, min(workers or cores, cores, len(todo) or 1))
    nthread = max(1, cores // workers)
    say(
        f"baselines: {len(jobs)} runs in {repo_relative(m.path)}, "
        + (
            f"{len(todo)} recorded runs to train again, {len(skipped)} not (no record, a controller, or "
            "their run folder is here) "
            if retrain
            else f"{len(skipped)} recorded, {len(todo)} to run "
        )
        + f"({'Ray at ' + ray_address if ray_address else f'{workers} workers'}, {nthread} threads each)"
    )
    out = {"done": [], "skipped": skipped, "failed": {}, "replaced": []}
    if not todo:
        return out
    waiting = list(todo)
    blocked = set()  # jobs whose parent failed

    def ready(j: Job) -> bool:
        if j.parent is None:
            return True
        return trained_run(j.parent, m) is not None or (not retrain and is_done(j.parent, m))

    def finish(j: Job, res: dict):
        if "error" in res:
            out["failed"][j.key] = res["error"]
            say(f"  failed  {j.key}: {res['error']} (log {res['log']})")
            return
        if retrain:
            folder = (yaml.safe_load(res["files"]["run.yml"]) or {}).get("run_folder")
            differ = record_differences(j, m, res["files"])
            if differ and replace:
                old = yaml.safe_load((j.results_dir(m) / "run.yml").read_text()) or {}
                meta = yaml.safe_load(res["files"]["run.yml"]) or {}
                meta["replaces"] = {"commit": old.get("commit"), "versions": old.get("versions"), "differed": differ}
                files = {**res["files"], "run.yml": yaml.safe_dump(plain_data(meta), sort_keys=False).encode()}
                dest = write_results(j, m, files)
                out["replaced"].append(j.key)
                was = ", ".join(f"{k} {v}" for k, v in (old.get("versions") or {}).items() if k in ("mujoco", "torch"))
                say(
                    f"  replaced {j.key} in {res['wall']:.0f} s: its record (commit {str(old.get('commit'))[:7]}, "
                    f"{was}) did not reproduce ({', '.join(differ)}); recorded anew -> {repo_relative(dest)}"
                )
                return
            if differ:
                out["failed"][j.key] = (
                    f"trained again in {folder}, it does not reproduce its record: "
                    f"{', '.join(differ)} differ (another machine or other versions: "
                    "docs/baselines.md); the record stays as it was"
                )
                say(f"  differs {j.key}: {out['failed'][j.key]}")
                return
            out["done"].append(j.key)
            say(f"  reproduced {j.key} in {res['wall']:.0f} s: its record, bit for bit; its model in {folder}")
            return
        dest = write_results(j, m, res["files"])
        out["done"].append(j.key)
        say(f"  done    {j.key} in {res['wall']:.0f} s -> {repo_relative(dest)}")

    submit, collect = _backend(ray_address, workers, nthread)
    with _stop_on_sigterm():  # SIGTERM stops the build as Ctrl-C does (the finally below runs)
        running = {}
        stopped = True
        try:
            while waiting or running:
                for j in list(waiting):
                    if j.parent is not None and (j.parent.key in out["failed"] or j.parent.key in blocked):
                        waiting.remove(j)
                        blocked.add(j.key)
                        out["failed"][j.key] = f"its parent {j.parent.key} failed"
                        say(f"  skipped {j.key}: its parent {j.parent.key} failed")
                    elif len(running) < workers and ready(j):
                        waiting.remove(j)
                        running[j.key] = (j, submit((str(m.path), j.baseline.name, j.seed, nthread, j.hash)))
                        say(f"  started {j.key} (log {repo_relative(j.run_base(m) / 'pipeline.log')})")
                if not running:
                    if waiting:  # (parents neither done nor running: cannot happen with parents first)
                        raise RuntimeError(f"runs waiting on parents that never ran: {[j.key for j in waiting]}")
                    break
                got = collect(running, PROGRESS_EVERY)
                if got is None:  # none ended within the interval: where each running one is
                    for j, _ in running.values():
                        steps = training_steps(j, m)
                        if steps is not None:
                            say(f"  running {j.key}: {steps:,} of {j.baseline.timesteps:,} steps")
                    continue
                key, res = got
                j, _ = running.pop(key)
                finish(j, res)
            stopped = False
        finally:
            submit.close(stopped)  # stopped (Ctrl-C, SIGTERM, an error): the workers' trainings save and stop
    return out


@contextlib.contextmanager
def _stop_on_sigterm():
    """SIGTERM (a scheduler's or ``kill``'s stop) raises KeyboardInterrupt in the driver, as
    Ctrl-C does, so that its pool is closed in order: each worker's training gets SIGTERM,
    saves its model short of its steps, and a rerun resumes it. Without it the driver died
    at once and its workers with it (PR_SET_PDEATHSIG), leaving only periodic checkpoints.
    Further SIGTERMs while the pool closes are ignored. (Only the main thread can set
    handlers: elsewhere, nothing changes.)"""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt("SIGTERM")

    old = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _backend(ray_address, workers, nthread):
    """(submit, collect): submit(payload) -> handle; collect(running) -> (key, result) of the
    first run to end."""
    if ray_address:
        import ray

        if not ray.is_initialized():
            ray.init(
                address=None if ray_address == "local" else ray_address, ignore_reinit_error=True, log_to_driver=False
            )
        remote = ray.remote(num_cpus=nthread)(_worker_job)

        def submit(payload):
            return remote.remote(payload)

        def collect(running, timeout):
            refs = {h: k for k, (_, h) in running.items()}
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=timeout)
            return (refs[ready[0]], ray.get(ready[0])) if ready else None

        submit.close = lambda stopped: None
        return submit, collect
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=pool_worker_init)

    def submit(payload):
        return pool.submit(_worker_job, payload)

    def collect(running, timeout):
        futures = {h: k for k, (_, h) in running.items()}
        done, _ = wait(list(futures), timeout=timeout, return_when=FIRST_COMPLETED)
        if not done:
            return None
        f = next(iter(done))
        return futures[f], f.result()

    def close(stopped: bool):
        if stopped:  # SIGTERM: a training saves its model and stops (train.py's handler); a rerun resumes it
            for p in multiprocessing.active_children():  # (the pool's workers: this pool is the only one here)
                p.terminate()
        pool.shutdown(wait=True, cancel_futures=True)

    submit.close = close
    return submit, collect


# --------------------------------------------------------------------------------- the report


def baseline_records(m: Manifest, b: Baseline, robots: str = "nominal") -> list[dict]:
    """The records of a baseline on the test robot set ``robots``: its recorded runs of the
    manifest's configuration (seed order), or its kept records (nominal robots)."""
    from agents.protocol_results import load_record

    if b.records:
        return [load_record(f"{b.name}={p}")[1] for p in b.records] if robots == "nominal" else []
    out = []
    for job in (j for j in jobs_of(m, [b.name]) if j.baseline.name == b.name):
        rec = job.results_dir(m) / protocol_file(robots)
        if rec.is_file():
            out.append(json.loads(rec.read_text()))
    return out


def render(m: Manifest) -> dict:
    """{path: text} of every page the manifest's records give: the protocol page and the ladder
    table in its docs page (between its markers). Baselines without a record yet are listed
    as such."""
    from agents.protocol_results import document, merge

    have, missing = [], []
    for b in m.baselines:
        recs = baseline_records(m, b)
        if recs:
            have.append((b.label, merge(recs, b.label) if len(recs) > 1 else recs[0]))
        else:
            missing.append(b.label)
    intro = [m.intro] if m.intro else []
    if missing:
        intro.append("Not yet recorded: " + "; ".join(missing) + ".")
    figures = [
        b
        for b in m.baselines
        if b.trained
        and any((j.results_dir(m) / "evaluations.npz").is_file() for j in jobs_of(m, [b.name]) if j.baseline is b)
    ]
    if figures:
        intro.append(
            "Learning curves (the training-time evaluations, one line per seed): "
            + ", ".join(f"[{b.name}]({_link(m, m.results / f'curves_{b.name}.png')})" for b in figures)
            + "."
        )
    pages = {}
    if m.page is not None:
        page = document(have, m.title, intro) if have else f"# {m.title}\n\nNothing recorded yet.\n"
        pages[m.page] = page + "\n".join(gaps_table(m) + robots_table(m) + tuning_section(m) + wall_times(m)) + "\n"
    for ladder in m.ladder:  # each ladder table into its pages
        block = "\n".join(ladder_table(m, ladder["rungs"]))
        for name in [ladder["page"]] if isinstance(ladder["page"], str) else ladder["page"]:
            page = (m.path.parent / name).resolve()
            text = pages[page] if page in pages else page.read_text() if page.exists() else ""
            pages[page] = _with_block(text, block)
    from agents.agent_readme import manifest_agents, manifest_readme

    for agent in manifest_agents(m.path):  # the agents shipped from this manifest: their READMEs from the records
        pages[agent / "README.md"] = manifest_readme(agent)
    return pages


LSTM_RATE = 0.41  # RecurrentPPO's steps/s over the MLP's here (benchmarks/results/memory_policy_speed.md)


def wall_times(m: Manifest) -> list[str]:
    """The recorded runs' wall times (their run.yml) per baseline, and what the whole manifest
    would take at the per-run times measured: a projection, each run not yet recorded taken at
    the mean of its kind (a controller's evaluation, or a PPO run's training and evaluation, an
    LSTM's at LSTM_RATE of that speed). A resumed run's ``train_wall_seconds`` is the time of
    its last attempt only: it counts in the total (a lower bound) but not in the means."""
    rows, walls, pending, partial = [], {"controller": [], "ppo": []}, [], 0.0
    n_resumed = 0
    for b in m.baselines:
        if b.records:
            continue
        metas = []
        for j in (j for j in jobs_of(m, [b.name]) if j.baseline.name == b.name):
            meta = j.results_dir(m) / "run.yml"
            if meta.is_file():
                metas.append(yaml.safe_load(meta.read_text()))
            else:
                pending.append(j)
        if not metas:
            continue
        whole = [x for x in metas if "resumed_from" not in x]
        resumed = [x for x in metas if "resumed_from" in x]
        n_resumed += len(resumed)
        partial += sum(x.get("train_wall_seconds", 0.0) + x.get("protocol_wall_seconds", 0.0) for x in resumed)
        train = [x.get("train_wall_seconds", 0.0) for x in whole]
        proto = [x.get("protocol_wall_seconds", 0.0) for x in metas]
        kind = "controller" if b.controller else "ppo" if b.algo == "ppo" else b.algo
        walls.setdefault(kind, []).extend(t + x.get("protocol_wall_seconds", 0.0) for t, x in zip(train, whole))
        runs = f"{len(metas)}" + (f" ({len(resumed)} resumed)" if resumed else "")
        mean_train = f"{sum(train) / len(train):.0f}" if train else "– (resumed only)"
        rows.append(f"| {b.label} | {runs} | {mean_train} | {sum(proto) / len(metas):.0f} |")
    if not rows:
        return []
    done = sum(sum(v) for v in walls.values()) + partial
    n_done = sum(len(v) for v in walls.values()) + n_resumed
    out = [
        "## Wall times",
        "",
        f"From each recorded run's run.yml: the {n_done} recorded runs' times add up to {done / 3600:.1f} h "
        f"(about {done / 2 / 3600:.1f} h of the clock had they run two at a time on this project's 2 cores, one "
        "thread each; each run's time is its own wall time, longer where more runs shared the cores)"
        + (
            f"; {n_resumed} of them resumed an attempt that a stop interrupted, and their time is that of the "
            "last attempt only, so the sum is a lower bound and the means below leave them out"
            if n_resumed
            else ""
        )
        + ".",
        "",
    ]
    mean = {k: sum(v) / len(v) for k, v in walls.items() if v}
    if pending and "ppo" in mean:

        def guess(j):
            if j.baseline.controller:
                return mean.get("controller", 0.0)
            return mean.get(j.baseline.algo, mean["ppo"] / (LSTM_RATE if j.baseline.algo == "ppo_lstm" else 1.0))

        rest = sum(guess(j) for j in pending)
        longest = max(guess(j) for j in pending)
        clock = lambda k: max(rest / k, longest) / 3600  # noqa: E731  (k at a time: never less than the longest run)
        n = len(pending)
        lstm = (
            f"an LSTM run {mean['ppo_lstm'] / 60:.0f} min, measured"
            if "ppo_lstm" in mean
            else f"an LSTM run at {LSTM_RATE} of its speed, benchmarks/results/memory_policy_speed.md"
        )
        out += [
            f"A projection, not a measurement: the {n} run{'s' if n > 1 else ''} not recorded yet would take about "
            f"{rest / 3600:.1f} h of run time at the measured means (a PPO run {mean['ppo'] / 60:.0f} min with its "
            f"evaluation; {lstm}): "
            f"{clock(2):.1f} h here with two at a time, {clock(16):.1f} h on 16 cores with 16 at a time, and the "
            f"longest run's, {longest / 3600:.1f} h, on a cluster with a core per run.",
            "",
        ]
    return out + [
        "| baseline | runs | training (s, mean of the runs not resumed) | protocol (s, mean) |",
        "|---|---|---|---|",
        *rows,
        "",
    ]


def _link(m: Manifest, target: Path) -> str:
    """``target`` relative to the protocol page's folder (a Markdown link from the page)."""
    return os.path.relpath(target, (m.page or m.path).parent)


BEGIN, END = "<!-- ladder: rendered by python -m agents.baselines report -->", "<!-- ladder end -->"


def _with_block(text: str, block: str) -> str:
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        return head + BEGIN + "\n" + block + "\n" + END + rest.split(END, 1)[1]
    return text.rstrip("\n") + ("\n\n" if text else "") + BEGIN + "\n" + block + "\n" + END + "\n"


def _bucket_header(first: str) -> list[str]:
    from agents import protocol as pr

    return [
        f"| {first} | runs | "
        + " | ".join(f"success, {c}" for c in pr.CURVATURE_BUCKETS)
        + " | "
        + " | ".join(f"time slipping, {c}" for c in pr.CURVATURE_BUCKETS)
        + " |",
        "|---|---|---|" + "---|" * (2 * len(pr.CURVATURE_BUCKETS)),
    ]


def _bucket_row(m: Manifest, b: Baseline, second: str, robots: str = "nominal") -> str:
    """A table row of baseline ``b`` on the test robots ``robots``: its label, ``second``
    (None: the records' env id), its runs and, per curvature bucket pooled over mu and contact,
    its success (protocol v2) and time slipping, IQM over runs [95 % CI]."""
    from agents import protocol as pr
    from agents.protocol_results import merge, pooled

    recs = baseline_records(m, b, robots)
    if not recs:
        return (
            f"| {b.label} | {second or '`' + b.env_id + '`'} | 0 | "
            + " | ".join(["not yet run"] * 2 * len(pr.CURVATURE_BUCKETS))
            + " |"
        )
    rec = merge(recs, b.label) if len(recs) > 1 else recs[0]
    have = {c["curvature"] for c in rec["cells"]}
    cells = [
        pr.format_cell(pooled(rec, metric, c), metric) if c in have else "–"
        for metric in ("success", "slipping")
        for c in pr.CURVATURE_BUCKETS
    ]
    shown = second or f"`{rec['env_id']}`"
    return f"| {b.label} | {shown} | {len(rec['runs'])} | " + " | ".join(cells) + " |"


def gaps_table(m: Manifest) -> list[str]:
    """The gaps between neighbouring rungs of the ladder on one task: per curvature bucket the
    upper rung's success less the lower one's (pooled over mu and contact, IQM over runs) with
    the 95 % interval of the difference of their bootstraps (agents.protocol.gap_interval);
    a gap is resolved where that interval excludes 0."""
    from agents import protocol as pr
    from agents.protocol_results import merge, pooled

    rungs = []
    for name in ladder_rungs(m):
        b = m.baseline(name)
        recs = baseline_records(m, b)
        if recs:
            rungs.append((b, merge(recs, b.label) if len(recs) > 1 else recs[0]))
    pairs = [(u, d) for (u, d) in zip(rungs, rungs[1:]) if u[1]["env_id"] == d[1]["env_id"]]
    if not pairs:
        return []
    lines = [
        "## Gaps between rungs",
        "",
        "Each rung of the ladder against the next one down on the same task: the difference of their "
        "success (protocol v2) per curvature bucket, pooled over μ and contact, IQM over runs, with the "
        "95 % interval of the difference of their two-level bootstraps. **resolved**: the interval "
        "excludes 0; otherwise these runs and episodes cannot tell the two rungs apart there.",
        "",
        "| upper rung | lower rung | runs | " + " | ".join(f"gap, {c}" for c in pr.CURVATURE_BUCKETS) + " |",
        "|---|---|---|" + "---|" * len(pr.CURVATURE_BUCKETS),
    ]
    for (bu, ru), (bd, rd) in pairs:
        have = {c["curvature"] for c in ru["cells"]} & {c["curvature"] for c in rd["cells"]}
        cells = []
        for c in pr.CURVATURE_BUCKETS:
            if c not in have:
                cells.append("–")
                continue
            gap, lo, hi = pr.gap_interval(pooled(ru, "success", c), pooled(rd, "success", c))
            shown = f"{100 * gap:+.0f} % [{100 * lo:+.0f} %, {100 * hi:+.0f} %]"
            cells.append(shown + (" **resolved**" if lo > 0 or hi < 0 else ""))
        lines.append(f"| {bu.label} | {bd.label} | {len(ru['runs'])} / {len(rd['runs'])} | " + " | ".join(cells) + " |")
    return lines + [""]


def tuning_results(m: Manifest, name: str) -> Path:
    """Where agents.tune writes a baseline's search: ``<results>/tuning/<name>.yml``."""
    return m.results / "tuning" / f"{name}.yml"


def tuning_section(m: Manifest) -> list[str]:
    """The manifest's hyperparameter searches (its ``tuning`` list): per baseline the stated
    budget, each finished trial's hyperparameters and validation score, the trial that is the
    entry's own PPO and the best one; a search not yet run says so."""
    if not m.tuning:
        return []
    lines = [
        "## Hyperparameter searches",
        "",
        "`python -m agents.tune NAME --trials N --timesteps T`: Optuna's TPE sampler over PPO's hyperparameters "
        "(the rl-zoo's `sample_ppo_params` ranges), its first trial the entry's own PPO; each trial trains T steps "
        "and is scored on the validation set (never the test set) by success rate, ties by mean return.",
        "",
    ]
    for name in m.tuning:
        path = tuning_results(m, name)
        if not path.is_file():
            lines += [f"### {name}", "", "Not run yet.", ""]
            continue
        t = yaml.safe_load(path.read_text())
        budget = t["budget"]
        start = (t.get("start") or {}).get("number")
        best = t["best"]["number"]
        keys = list(dict.fromkeys(k for trial in t["trials"] for k in trial["params"]))
        lines += [
            f"### {name}",
            "",
            f"Budget: {budget['trials']} finished trials of {budget['timesteps_per_trial']:,} steps, "
            f"{budget['validation_episodes_per_cell']} validation episode(s) per protocol cell, seed "
            f"{budget['seed']} ({_link(m, path)}).",
            "",
            "| trial | " + " | ".join(keys) + " | validation success | mean return |",
            "|---|" + "---|" * len(keys) + "---|---|",
        ]
        for trial in sorted(t["trials"], key=lambda x: x["number"]):
            tag = " (the entry)" if trial["number"] == start else ""
            tag += " **best**" if trial["number"] == best else ""
            vals = [
                f"{trial['params'][k]:.3g}"
                if isinstance(trial["params"].get(k), float)
                else str(trial["params"].get(k, "–"))
                for k in keys
            ]
            lines.append(
                f"| {trial['number']}{tag} | "
                + " | ".join(vals)
                + f" | {100 * trial['success']:.1f} % | {trial['return']:.1f} |"
            )
        verdict = (
            "The entry's own PPO is the best trial: within this budget the search found nothing better."
            if best == start
            else f"Trial {best} beats the entry's own PPO on validation at {budget['timesteps_per_trial']:,} steps; "
            "its hyperparameters are in the file above, ready to be a manifest entry's."
        )
        lines += ["", verdict, ""]
    return lines


def robots_table(m: Manifest) -> list[str]:
    """The baselines evaluated on more than the nominal robots: per baseline and test robot
    set, its success and time slipping per curvature bucket, IQM over runs [95 % CI]."""
    rows = [b for b in m.baselines if len(b.protocol_robots) > 1]
    if not rows:
        return []
    lines = [
        "## On robots it never saw",
        "",
        "Each baseline on the task's nominal robot and on the perturbed test robots (one robot per test "
        'seed, drawn from the `"hard"` ranges of docs/environment.md; `python -m agents.evaluate '
        "--protocol test --robots perturbed`), with observation noise, latency and pushes off in both. "
        "Success (protocol v2) and time slipping per curvature bucket, pooled over μ and contact, "
        "IQM over runs [95 % CI].",
        "",
        *_bucket_header("baseline | test robots"),
    ]
    lines += [_bucket_row(m, b, robots, robots) for b in rows for robots in b.protocol_robots]
    return lines + [""] + randomisation_gaps(m, rows)


def randomisation_gaps(m: Manifest, rows: list) -> list[str]:
    """What training with randomisation costs on the nominal robots and buys on the perturbed
    ones: each baseline trained with hardware kwargs (agents.protocol.HARDWARE_KWARGS) against
    the baseline of the same task, algorithm, hyperparameters and steps trained without them,
    per test robot set and curvature bucket, with the 95 % interval of the difference
    (agents.protocol.gap_interval, as the gaps between rungs)."""
    from agents import protocol as pr
    from agents.protocol_results import merge, pooled

    def base_of(b):
        plain = {k: v for k, v in b.env_kwargs.items() if k not in pr.HARDWARE_KWARGS}
        if not b.trained or plain == b.env_kwargs:
            return None
        return next(
            (
                x
                for x in rows
                if x.trained
                and x.env_id == b.env_id
                and x.env_kwargs == plain
                and (x.algo, x.hyperparams_entry, x.timesteps) == (b.algo, b.hyperparams_entry, b.timesteps)
            ),
            None,
        )

    pairs = [(b, base_of(b)) for b in rows if base_of(b) is not None]
    lines = []
    for b, base in pairs:
        for robots in b.protocol_robots:
            if robots not in base.protocol_robots:
                continue
            ra, rb = baseline_records(m, b, robots), baseline_records(m, base, robots)
            if not ra or not rb:
                continue
            ra, rb = (merge(r, "x") if len(r) > 1 else r[0] for r in (ra, rb))
            cells = []
            for c in pr.CURVATURE_BUCKETS:
                if ra["test_set_sha256"] != rb["test_set_sha256"]:
                    cells.append("– (other test sets)")
                    continue
                gap, lo, hi = pr.gap_interval(pooled(ra, "success", c), pooled(rb, "success", c))
                cells.append(
                    f"{100 * gap:+.0f} % [{100 * lo:+.0f} %, {100 * hi:+.0f} %]"
                    + (" **resolved**" if lo > 0 or hi < 0 else "")
                )
            lines.append(
                f"| {b.label} | {base.label} | {robots} | {len(ra['runs'])} / {len(rb['runs'])} | "
                + " | ".join(cells)
                + " |"
            )
    if not lines:
        return []
    head = [
        "### What randomisation costs and buys",
        "",
        "Each baseline trained with randomisation against the same PPO trained on the nominal robot alone, on "
        "each test robot set: the difference of their success (protocol v2) per curvature bucket, pooled over μ "
        "and contact, IQM over runs, with the 95 % interval of the difference of their two-level bootstraps "
        "(**resolved**: it excludes 0). On the nominal robots a negative gap is what randomisation costs; on "
        "the perturbed ones a positive gap is what it buys.",
        "",
        "| trained with randomisation | trained on the nominal robot | test robots | runs | "
        + " | ".join(f"gap, {c}" for c in pr.CURVATURE_BUCKETS)
        + " |",
        "|---|---|---|---|" + "---|" * len(pr.CURVATURE_BUCKETS),
    ]
    return head + lines + [""]


def ladder_rungs(m: Manifest) -> list[str]:
    """Every rung of the manifest's ladder tables, in their order, each once."""
    return list(dict.fromkeys(name for ladder in m.ladder for name in ladder["rungs"]))


def ladder_table(m: Manifest, rungs=None) -> list[str]:
    """A ladder table (``rungs``; default: every rung of the manifest's tables): per rung its runs
    and, per curvature bucket pooled over mu and contact, its success (protocol v2) and time
    slipping, IQM over runs [95 % CI]."""
    return _bucket_header("rung | task") + [
        _bucket_row(m, m.baseline(name), None) for name in (ladder_rungs(m) if rungs is None else rungs)
    ]


def curves(m: Manifest) -> dict:
    """{path: png bytes}: each trained baseline's learning curves (mean evaluation return
    against steps, one line per seed) from its recorded evaluations.npz."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    out = {}
    for b in m.baselines:
        if not b.trained:
            continue
        series = []
        for job in (j for j in jobs_of(m, [b.name]) if j.baseline.name == b.name):
            npz = job.results_dir(m) / "evaluations.npz"
            if npz.is_file():
                d = np.load(npz)
                series.append((job.seed, d["timesteps"], d["results"].mean(axis=1)))
        if not series:
            continue
        fig, ax = plt.subplots(figsize=(6, 3.5))
        for seed, t, r in series:
            ax.plot(t, r, label=f"seed {seed}")
        ax.set(xlabel="steps", ylabel="mean evaluation return", title=b.label)
        ax.legend(fontsize=8)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        out[m.results / f"curves_{b.name}.png"] = buf.getvalue()
    return out


def report(m: Manifest, check: bool = False, say=print) -> list[Path]:
    """Write the rendered pages and figures (each atomically), or with ``check`` only compare
    the pages: the paths that differ from what is committed."""
    from gimball_env.files import atomic_write

    differ = []
    for path, text in render(m).items():
        if not path.exists() or path.read_text() != text:
            differ.append(path)
            if not check:
                path.parent.mkdir(parents=True, exist_ok=True)
                atomic_write_text(path, text)
    if not check:
        for path, png in curves(m).items():
            atomic_write(path, lambda f, png=png: f.write(png))
    for p in differ:
        say(f"{'differs' if check else 'wrote'}: {repo_relative(p)}")
    return differ


# ------------------------------------------------------------------------------ command line


def build_parser():
    ap = ArgumentParser(prog="python -m agents.baselines", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    for command, what in (
        ("run", "train, evaluate and record every run not yet recorded; then render the pages"),
        (
            "retrain",
            "train again the recorded runs whose run folders are not here (a fresh clone's) "
            "and check that each reproduces its record; no record is rewritten but with --replace",
        ),
    ):
        r = sub.add_parser(command, help=what)
        if command == "retrain":
            r.add_argument(
                "--replace",
                action="store_true",
                help="record anew each run that does not reproduce its record (another machine's or other "
                "versions'), replacing that record whole, and render the pages again",
            )
        _manifest_args(r)
        r.add_argument(
            "--only", nargs="+", metavar="NAME", help="only these baselines (and the parents they start from)"
        )
        r.add_argument(
            "--seeds",
            nargs="+",
            type=int,
            metavar="SEED",
            help="only these training seeds of the trained baselines (the controllers have none)",
        )
        r.add_argument("--workers", type=int, default=None, help="runs at once (default: the CPU count)")
        r.add_argument("--ray", default=None, metavar="ADDRESS", help="run on a Ray cluster (local: a local one)")
    p = sub.add_parser("report", help="render the pages and figures from the recorded runs")
    _manifest_args(p)
    p.add_argument("--check", action="store_true", help="write nothing: exit 1 if a page differs from its render")
    s = sub.add_parser("list", help="each run, its hash and whether it is recorded")
    _manifest_args(s)
    return ap


def _manifest_args(p) -> None:
    p.add_argument(
        "manifest", nargs="?", type=Path, default=None, help="default: the checkout's agents/baselines.yml (--root)"
    )
    p.add_argument(
        "--root",
        type=Path,
        default=None,
        help="the checkout whose manifest and records to use (default: the current folder if it is one, else "
        "the checkout this package runs from)",
    )


def checkout_manifest(root: Path | None) -> Path:
    """The manifest of a checkout, ``<root>/agents/baselines.yml`` beside its ``benchmarks/results``:
    ``root``, else the current folder, else the checkout this package runs from. An installed
    package is no checkout (its records are not installed): a UsageError says so in one line."""
    for base in [root] if root is not None else [Path.cwd(), REPO]:
        manifest = base / "agents" / "baselines.yml"
        if manifest.is_file() and (base / "benchmarks" / "results").is_dir():
            return manifest
    where = f"--root {root} is not" if root is not None else f"neither the current folder ({Path.cwd()}) nor {REPO} is"
    raise UsageError(
        f"{where} a checkout of the GimBall repository (agents/baselines.yml beside benchmarks/results/): the "
        "pipeline's records live in a clone, not in the installed package; run it from a clone's root or pass --root"
    )


def main(argv=None):
    return run_cli("python -m agents.baselines", _main, argv)


def _main(argv=None):
    args = build_parser().parse_args(argv)
    m = load_manifest(args.manifest if args.manifest is not None else checkout_manifest(args.root))
    if args.command == "list":
        for j in jobs_of(m):
            here = j.baseline.trained and trained_run(j, m) is not None
            state = (
                ("recorded" if here or not j.baseline.trained else "recorded, its run folder not here")
                if is_done(j, m)
                else "trained, not evaluated"
                if here
                else "to run"
            )
            print(f"{j.key}: {state}")
        return None
    if args.command == "report":
        differ = report(m, check=args.check)
        if args.check and differ:
            raise SystemExit(1)
        return differ
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.ray is not None and args.workers is not None:
        raise UsageError("--workers sizes the local pool; with --ray the cluster decides")
    jobs_of(m, args.only, args.seeds)  # (--only and --seeds checked before anything runs)
    try:
        out = run(
            m,
            args.only,
            args.workers,
            args.ray,
            retrain=args.command == "retrain",
            seeds=args.seeds,
            replace=getattr(args, "replace", False),
        )
    except KeyboardInterrupt as e:  # Ctrl-C or SIGTERM: the trainings under way saved their models
        import signal

        name = e.args[0] if e.args and e.args[0] == "SIGTERM" else "SIGINT"
        print(
            f"baselines: stopped ({name}); the trainings under way saved their models short of their "
            "steps and a rerun resumes them; nothing half-finished was recorded",
            file=sys.stderr,
        )
        raise SystemExit(128 + signal.Signals[name].value) from None  # (as the slip sweep exits)
    if args.command == "retrain":
        if out["replaced"]:
            report(m)
        print(
            f"baselines: {len(out['done'])} trained again and reproduced, "
            + (f"{len(out['replaced'])} recorded anew, " if args.replace else "")
            + f"{len(out['failed'])} failed or differ"
            + ("".join(f"\n  failed: {k}: {e}" for k, e in out["failed"].items()))
        )
        if out["failed"]:
            raise SystemExit(1)
        return out
    report(m)
    print(
        f"baselines: {len(out['done'])} run, {len(out['skipped'])} already recorded, {len(out['failed'])} failed"
        + ("".join(f"\n  failed: {k}: {e}" for k, e in out["failed"].items()))
    )
    if out["failed"]:
        raise SystemExit(1)
    return out


cli = console_entry(main)  # the console script gimball-baselines (pyproject.toml)

if __name__ == "__main__":
    main()
