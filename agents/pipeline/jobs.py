"""A run of the pipeline: a (baseline, seed), identified by the sha256 of its whole configuration.

Part of the baselines pipeline (agents/pipeline/__init__.py says what each part does).
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym

from agents.cli import UsageError
from agents.pipeline.manifest import Baseline, Manifest, REPO, registered_task_hashed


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
            # (the runs from before the fixed set, each evaluation's own draw, keep their hashes)
            **({"eval_set": b.eval_set} if b.eval_set != "draw" else {}),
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
