"""agents.baselines: a manifest rebuilt by one command, skipped where recorded, kill-safe.

One uninterrupted build of a tiny manifest (two trained baselines x two seeds of 512 and 256
steps, the second warm-started from the first, and the oracle; 1 s episodes, one per bucket)
is made once per module; the other builds (killed and rerun, on Ray, with a changed entry)
are compared with it. Two builds in this process's machine of the same entries give the same
bits: records, weights and statistics are compared exactly, the wall times apart.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from agents import baselines as pcli
from agents.pipeline import jobs as pjobs
from agents.pipeline import manifest as pmanifest
from agents.reporting import pages
from agents.pipeline import scheduler as pscheduler
from agents.pipeline import store as pstore
from agents.cli import UsageError
from agents.runs import repo_relative

REPO = Path(__file__).resolve().parent.parent
HP = {
    "GimBall-v0": {
        "n_envs": 2,
        "n_timesteps": 512,
        "policy": "MlpPolicy",
        "normalize": "dict(norm_obs=True, norm_reward=True)",
        "n_steps": 128,
        "batch_size": 64,
        "n_epochs": 1,
        "policy_kwargs": "dict(net_arch=dict(pi=[16], vf=[16]))",
    }
}
SHORT = {"max_episode_seconds": 1.0}
TINY = {
    "results": "results",
    "runs": "runs",
    "page": "RESULTS.md",
    "title": "Tiny",
    "ladder": {"page": "ladder.md", "rungs": ["small", "warm"]},
    "baselines": [
        {
            "name": "small",
            "label": "tiny PPO",
            "env_id": "GimBall-v0",
            "env_kwargs": SHORT,
            "algo": "ppo",
            "hyperparams": "hp.yml",
            "timesteps": 512,
            "seeds": [0, 1],
            "protocol_episodes": 1,
            "eval_freq": 256,
            "eval_episodes": 1,
        },
        {
            "name": "warm",
            "label": "tiny PPO, warm-started",
            "env_id": "GimBall-v0",
            "env_kwargs": SHORT,
            "algo": "ppo",
            "hyperparams": "hp.yml",
            "timesteps": 256,
            "seeds": [0, 1],
            "parent": "small",
            "protocol_episodes": 1,
            "eval_freq": 0,
        },
        {
            "name": "oracle",
            "label": "oracle",
            "env_id": "GimBall-v0",
            "env_kwargs": SHORT,
            "controller": "model-based",
            "protocol_episodes": 1,
        },
    ],
}


def _manifest(folder: Path, entries=TINY) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "hp.yml").write_text(yaml.safe_dump(HP))
    (folder / "manifest.yml").write_text(yaml.safe_dump(entries, sort_keys=False))
    return folder / "manifest.yml"


def _records(folder: Path) -> dict:
    """Every recorded run's protocol record, by run key, without what a rerun may change
    (wall times, the attempt folder a resumed or restarted run trained in)."""
    out = {}
    for rec in sorted((folder / "results").rglob("protocol.json")):
        r = json.loads(rec.read_text())
        for run in r["runs"]:
            for k in ("wall_seconds", "policy", "command", "trained_from", "commit"):
                run.pop(k, None)
        out[str(rec.parent.relative_to(folder / "results"))] = r
    return out


def _weights(folder: Path) -> dict:
    from stable_baselines3 import PPO

    out = {}
    for z in sorted((folder / "runs").rglob("GimBall-v0.zip")):
        if z.parent.parent.name == "ppo":
            out[str(z.parent.parent.parent.relative_to(folder / "runs"))] = {
                k: v.numpy() for k, v in PPO.load(z, device="cpu").policy.state_dict().items()
            }
    return out


def _session(sid: int) -> list[int]:
    """The processes of session ``sid`` (Linux's /proc; a command started with start_new_session)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()  # (after the command's name)
        except OSError:
            continue
        if fields[0] != "Z" and int(fields[3]) == sid:  # state, ppid, pgrp, session
            out.append(int(stat.parent.name))
    return out


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The tiny manifest built once, uninterrupted, on the local pool of 2."""
    folder = tmp_path_factory.mktemp("build")
    out = pscheduler.run(pmanifest.load_manifest(_manifest(folder)), workers=2, say=lambda s: None)
    pages.report(pmanifest.load_manifest(folder / "manifest.yml"), say=lambda s: None)
    return folder, out


@pytest.mark.slow  # (trains 4 tiny runs; the fixture is shared by this module's slow tests)
def test_a_tiny_manifest_rebuilds_from_scratch_and_a_rerun_skips_it(built):
    folder, out = built
    m = pmanifest.load_manifest(folder / "manifest.yml")
    keys = [j.key for j in pjobs.jobs_of(m)]
    assert sorted(out["done"]) == sorted(keys) and len(keys) == 5 and not out["failed"]
    for j in pjobs.jobs_of(m):
        have = {p.name for p in j.results_dir(m).iterdir()}
        need = {"run.yml", "protocol.json"} | (
            {"config.yml", "train_summary.yml", "scalars.csv"} if j.baseline.trained else set()
        )
        assert need <= have, (j.key, have)
        meta = yaml.safe_load((j.results_dir(m) / "run.yml").read_text())
        assert meta["hash"] == j.hash and meta["versions"]["mujoco"] and "commit" in meta
        assert "resumed_from" not in meta  # uninterrupted
    # the warm start began from its parent's final model of the same seed
    warm = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "warm" and j.seed == 1)
    cfg = yaml.safe_load((warm.results_dir(m) / "config.yml").read_text())
    parent = warm.parent.run_base(m).relative_to(m.runs)
    assert cfg["trained_from"]["model"].endswith(f"{parent}/ppo/GimBall-v0_1/GimBall-v0.zip")
    # the progress line's steps: the last evaluation's (none without evaluations or checkpoints)
    small = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "small")
    assert pscheduler.training_steps(small, m) == 512 and pscheduler.training_steps(warm, m) is None
    # every page is its render; a rerun runs nothing and changes no page
    assert pages.report(m, check=True, say=lambda s: None) == []
    again = pscheduler.run(m, workers=2, say=lambda s: None)
    assert again["done"] == [] and sorted(again["skipped"]) == sorted(keys)
    page = (folder / "RESULTS.md").read_text()
    assert page.count(f", commit {pjobs.commit()[:7]}") == 5  # each run's line names its commit (the oracle's too)
    assert "## Gaps between rungs" in page and "| tiny PPO | tiny PPO, warm-started | 2 / 2 |" in page
    text = (folder / "ladder.md").read_text()
    assert "| tiny PPO | `GimBall-v0` | 2 |" in text and "| tiny PPO, warm-started | `GimBall-v0` | 2 |" in text


@pytest.mark.slow
def test_the_same_entries_give_the_same_bits_and_a_changed_entry_retrains(built, tmp_path):
    """A second build of the same entries (another folder, the same machine) has the same
    weights and records; then a changed entry of it retrains that baseline and the ones
    warm-started from it (their hash covers the parent's), and skips the rest."""
    folder, _ = built
    other = tmp_path / "other"
    pscheduler.run(pmanifest.load_manifest(_manifest(other)), workers=1, say=lambda s: None)
    assert _records(other) == _records(folder)
    a, b = _weights(folder), _weights(other)
    assert a.keys() == b.keys() and len(a) == 4
    assert all(np.array_equal(a[k][p], b[k][p]) for k in a for p in a[k])
    changed = json.loads(json.dumps(TINY))
    changed["baselines"][0]["timesteps"] = 384
    m = pmanifest.load_manifest(_manifest(other, changed))
    out = pscheduler.run(m, workers=2, say=lambda s: None)
    assert sorted(k.split("/")[0] for k in out["done"]) == ["small", "small", "warm", "warm"]
    assert [k.split("/")[0] for k in out["skipped"]] == ["oracle"]


@pytest.mark.slow
def test_a_changed_protocol_evaluates_anew_and_keeps_the_trainings_wall_time(built, tmp_path):
    """A changed protocol moves the record's hash, not the training's: the rerun evaluates the
    trained runs again without training (no new attempt folder), and the new run.yml gives the
    training's wall time from the run's own summary, not the seconds this build spent on it."""
    import shutil

    folder, _ = built
    other = tmp_path / "copy"
    shutil.copytree(folder, other)
    changed = json.loads(json.dumps(TINY))
    changed["baselines"][0]["protocol_episodes"] = 2
    m = pmanifest.load_manifest(_manifest(other, changed))
    attempts = sorted(p.name for p in (other / "runs").rglob("GimBall-v0_*"))
    out = pscheduler.run(m, workers=1, only=["small"], say=lambda s: None)
    assert sorted(k.split("/")[0] for k in out["done"]) == ["small", "small"]
    assert sorted(p.name for p in (other / "runs").rglob("GimBall-v0_*")) == attempts
    for j in (j for j in pjobs.jobs_of(m, ["small"]) if j.baseline.name == "small"):
        meta = yaml.safe_load((j.results_dir(m) / "run.yml").read_text())
        summary = yaml.safe_load((j.results_dir(m) / "train_summary.yml").read_text())
        assert meta["trained_by_an_earlier_build"] and meta["train_wall_seconds"] == summary["wall_seconds"] > 0
        assert meta["train_cpu_seconds"] is None  # (unknown to this build; its own were ~0)


def test_a_build_resumes_only_an_attempt_made_with_the_package_versions_here(tmp_path, monkeypatch, capsys):
    """A stopped attempt made with other versions (a machine since upgraded), or one that
    records none, is not continued: the build trains anew beside it and says why; an attempt
    with this process's versions (read from the packages' metadata, not from the code under
    test) is resumed. A finished attempt stands for the job's run only where its versions are
    these. (How a 4.1.0 attempt once became half of a 4.2.0 record.)"""
    from importlib.metadata import version

    from agents import training

    m = pmanifest.load_manifest(_manifest(tmp_path))
    job = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "small")
    here = {
        "python": ".".join(map(str, sys.version_info[:3])),
        **{p: version(p) for p in ("gymnasium", "mujoco", "stable-baselines3", "sb3-contrib", "torch", "numpy")},
    }
    folder = job.run_base(m) / "ppo"

    def attempt(n, versions):
        run = folder / f"GimBall-v0_{n}"
        run.mkdir(parents=True)
        (run / "rl_model_128_steps.zip").write_bytes(b"")  # (never loaded: training.run is stubbed)
        (run / "config.yml").write_text(yaml.safe_dump({"env_id": "GimBall-v0", "versions": versions}))
        return run

    asked = []

    def fake_run(request):  # what _train asks of training, and a finished run folder back
        asked.append(request)
        done = tmp_path / f"done{len(asked)}"
        done.mkdir()
        (done / "train_summary.yml").write_text(yaml.safe_dump({"timesteps": job.baseline.timesteps}))
        return done

    monkeypatch.setattr(training, "run", fake_run)
    old = attempt(1, {**here, "mujoco": "4.1.0"})
    unknown = attempt(2, None)
    pscheduler._train(job, m, nthread=1)
    assert asked[-1].resume is None and asked[-1].seed == job.seed  # trained anew
    out = capsys.readouterr().out
    assert f"not resuming {old}: trained with mujoco 4.1.0 (here {here['mujoco']})" in out
    assert f"not resuming {unknown}: its config.yml records no package versions" in out
    same = attempt(3, here)
    resumed = {}
    pscheduler._train(job, m, nthread=1, resumed=resumed)
    assert asked[-1].resume == same and resumed == {"resumed_from": repo_relative(same)}
    # a finished attempt is the job's run only where it was trained with the versions here: else a
    # record made from it would name versions its training did not have
    (same / "GimBall-v0.zip").write_bytes(b"")
    (same / "train_summary.yml").write_text(yaml.safe_dump({"timesteps": job.baseline.timesteps}))
    n = len(asked)
    assert pscheduler._train(job, m, nthread=1) == same and len(asked) == n  # (not trained again)
    (same / "config.yml").write_text(yaml.safe_dump({"env_id": "GimBall-v0", "versions": {**here, "torch": "0.0.1"}}))
    assert pstore.trained_here(job, m) is None
    pscheduler._train(job, m, nthread=1)
    assert len(asked) == n + 1 and asked[-1].resume is None
    assert f"not using the finished {same}: trained with torch 0.0.1 (here {here['torch']})" in capsys.readouterr().out


@pytest.mark.slow
def test_a_run_resumed_from_a_stopped_training_says_so_in_its_records(tmp_path):
    """A stopped training (its model saved short of its steps, as SIGTERM leaves it) is resumed,
    not the uninterrupted run's bits: its run.yml and its protocol record name the attempt it
    resumed (resumed_from); an uninterrupted run's records have no such key."""
    from agents import training

    entries = json.loads(json.dumps(TINY))
    entries["baselines"] = [entries["baselines"][0]]
    entries["baselines"][0]["seeds"] = [0]
    entries.pop("ladder")
    m = pmanifest.load_manifest(_manifest(tmp_path, entries))
    (job,) = pjobs.jobs_of(m)
    b = job.baseline
    stopped = training.run(
        training.TrainRequest(
            env_id=b.env_id,
            algo=b.algo,
            env_kwargs=dict(b.env_kwargs),
            timesteps=256,
            seed=0,
            hyperparams=b.hyperparams,
            log_dir=job.run_base(m),
            nthread=1,
            no_progress=True,
            eval_freq=0,
            checkpoint_freq=0,
        )
    )
    # what SIGTERM leaves: the run planned for the entry's steps, saved short of them, interrupted
    for name, key, value in (
        ("config.yml", "total_timesteps", b.timesteps),
        ("train_summary.yml", "interrupted", True),
    ):
        data = yaml.safe_load((stopped / name).read_text())
        data[key] = value
        (stopped / name).write_text(yaml.safe_dump(data, sort_keys=False))
    assert not pstore.run_finished(stopped, b.timesteps) and pstore.trained_run(job, m) is None
    out = pscheduler.run(m, workers=1, say=lambda s: None)
    assert out["done"] == [job.key], out
    meta = yaml.safe_load((job.results_dir(m) / "run.yml").read_text())
    record = json.loads((job.results_dir(m) / "protocol.json").read_text())
    assert meta["resumed_from"] == repo_relative(stopped) and record["runs"][0]["resumed_from"] == meta["resumed_from"]


@pytest.mark.slow
def test_a_sigterm_to_the_build_saves_the_training_under_way_and_keeps_what_finished(tmp_path):
    """SIGTERM to the driver alone (as a scheduler or ``kill`` sends it) stops the build in
    order: the training under way saves its model short of its steps (interrupted, SIGTERM),
    the run that finished before keeps its record, nothing else is recorded, and the command
    says so in one line with status 143 (128 + 15). (Before the driver handled SIGTERM it died
    at once, its workers with it, and no model was saved: a rerun could only go back to a
    periodic checkpoint.) Two workers, one of them idle once the oracle's run has ended: the
    stop used to SIGTERM every worker, and the idle one died holding the pool's queue lock, so
    the training worker, its model saved, never got its way out and the driver hung in the
    pool's shutdown. What the rerun does with such a stopped run is the test above."""
    entries = json.loads(json.dumps(TINY))
    ppo, _, oracle = entries["baselines"]
    entries["baselines"] = [dict(oracle), dict(ppo, seeds=[0], timesteps=10_000_000, eval_freq=0)]
    entries.pop("ladder")
    manifest = _manifest(tmp_path, entries)
    m = pmanifest.load_manifest(manifest)
    done, job = pjobs.jobs_of(m)
    assert done.baseline.name == "oracle" and job.baseline.name == "small"
    cmd = [sys.executable, "-m", "agents.baselines", "run", str(manifest), "--workers", "2"]
    proc = subprocess.Popen(
        cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not (done.results_dir(m) / "protocol.json").is_file():
            time.sleep(0.1)
        while time.time() < deadline and not any(pstore.attempts(job.run_base(m), job)):
            time.sleep(0.1)
        (attempt,) = pstore.attempts(job.run_base(m), job)
        while time.time() < deadline and not list(attempt.glob("tb/**/events.out.tfevents.*")):
            time.sleep(0.1)
        time.sleep(0.5)  # (a rollout or so into its ten million steps; the oracle's worker idle)
        assert proc.poll() is None, "the build ended before it could be stopped"
        proc.send_signal(signal.SIGTERM)  # the driver only, not its process group
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert err.strip().splitlines()[-1].startswith("baselines: stopped (SIGTERM)"), err
    summary = yaml.safe_load((attempt / "train_summary.yml").read_text())
    assert summary["interrupted"] and summary["signal"] == "SIGTERM", summary
    assert 0 < summary["timesteps"] < job.baseline.timesteps
    assert (attempt / "GimBall-v0.zip").is_file() and (attempt / "GimBall-v0" / "vecnormalize.pkl").is_file()
    assert pstore.trained_run(job, m) is None
    assert [p.parent for p in (tmp_path / "results").rglob("protocol.json")] == [done.results_dir(m)]


@pytest.mark.slow
def test_a_sigkill_mid_build_then_a_rerun_gives_the_uninterrupted_records(built, tmp_path):
    """The command is killed (SIGKILL, the driver alone) as its first run's record is being
    written or just after; its pool's workers and their fork server end with it (no process of
    its session is left: a worker is the fork server's child, and outlived the driver until it
    watched the driver itself); the rerun skips what was recorded, redoes what was cut off, and
    every record equals the uninterrupted build's (no half-written run folder is left in
    results: a CI run once killed it inside the temporary folder's writing)."""
    folder, _ = built
    killed = tmp_path / "killed"
    manifest = _manifest(killed)
    cmd = [sys.executable, "-m", "agents.baselines", "run", str(manifest), "--workers", "1"]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.time() + 120
        while time.time() < deadline and not list((killed / "results").rglob("run.yml")):
            time.sleep(0.05)
        assert proc.poll() is None, "the build ended before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        while time.time() < deadline + 20 and _session(proc.pid):
            time.sleep(0.1)
        assert not _session(proc.pid), "processes of the killed build live on"
    finally:
        if _session(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    # (the kill may land while the first run's files are being written: its temporary folder is
    # no record, and the rerun must redo that run)
    recorded = [
        p
        for p in (killed / "results").rglob("run.yml")
        if not any(part.startswith(".") for part in p.relative_to(killed / "results").parts)
    ]
    assert len(recorded) < 5
    out = pscheduler.run(pmanifest.load_manifest(manifest), workers=2, say=lambda s: None)
    assert len(out["skipped"]) == len(recorded) and len(out["done"]) == 5 - len(recorded)
    assert _records(killed) == _records(folder)
    assert not [p for p in (killed / "results").rglob(".*") if p.is_dir()]  # no temporary folder left


@pytest.mark.slow
def test_a_local_ray_cluster_gives_the_pools_records(built, tmp_path):
    """A warm start and its parent (seed 0 of the tiny manifest's chain: the parent's folder handed
    from one Ray task to the next) built on a local Ray cluster give the local pool's records, bit
    for bit. (One chain, not the whole manifest: each Ray worker imports the training stack anew.)"""
    pytest.importorskip("ray")
    import ray

    folder, _ = built
    other = tmp_path / "ray"
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        m = pmanifest.load_manifest(_manifest(other))
        out = pscheduler.run(m, only=["warm"], seeds=[0], ray_address="local", say=lambda s: None)
    finally:
        ray.shutdown()
    assert sorted(out["done"]) == sorted(j.key for j in pjobs.jobs_of(m, ["warm"], [0])) and not out["failed"]
    assert len(out["done"]) == 2
    mine = _records(other)
    assert mine == {k: v for k, v in _records(folder).items() if k in mine}


def test_the_committed_pages_are_the_reports_render():
    """agents/baselines.yml: its protocol page and ladder table equal what the report renders
    from the committed records (python -m agents.baselines report rewrites them)."""
    m = pmanifest.load_manifest()
    assert pages.report(m, check=True, say=lambda s: None) == []


@pytest.mark.parametrize(
    "change, words",
    [
        ({"algo": "sac"}, "algo must be one of"),
        ({"seeds": [0, 0]}, "seeds must be a list of distinct"),
        ({"seeds": [10**9]}, "seeds must be"),
        ({"env_id": "GimBall-v9"}, "env_id"),
        ({"env_kwargs": {"frictoin": 0.2}}, "frictoin"),
        ({"timesteps": 0}, "timesteps must be a whole number >= 1"),
        ({"parent": "oracle"}, "parent must name a trained baseline"),
        ({"colour": 1}, "unknown keys ['colour']"),
        ({"hyperparams": "nope.yml"}, "nope.yml"),
        ({"controller": "model-based"}, "give one of"),
        ({"protocol_robots": ["perturbed"]}, "protocol_robots must be"),
        ({"protocol_robots": ["nominal", "hardest"]}, "protocol_robots must be"),
        ({"eval_set": "random"}, "eval_set must be one of draw, fixed"),
    ],
)
def test_every_manifest_mistake_is_refused_naming_its_entry_before_anything_runs(tmp_path, change, words):
    entries = json.loads(json.dumps(TINY))
    entries["baselines"][0].update(change)
    with pytest.raises(UsageError) as e:
        pmanifest.load_manifest(_manifest(tmp_path, entries))
    assert words in str(e.value) and "baseline small" in str(e.value)
    assert not (tmp_path / "runs").exists() and not (tmp_path / "results").exists()


@pytest.mark.parametrize(
    "fold, words",
    [({"colour": "x.json"}, "fold must be a mapping with keys among"), ({"held_out": "none.json"}, "is not a file")],
)
def test_a_fold_mistake_is_refused_naming_the_key(tmp_path, fold, words):
    """The page's ``fold`` (the earlier results it renders in): only its two keys, each a file."""
    entries = {**json.loads(json.dumps(TINY)), "fold": fold}
    with pytest.raises(UsageError) as e:
        pmanifest.load_manifest(_manifest(tmp_path, entries))
    assert words in str(e.value) and "fold" in str(e.value)


def test_seeds_picks_those_seeds_of_the_trained_baselines_and_refuses_a_seed_none_has(tmp_path, refused):
    """--seeds 1: seed 1 of each trained baseline (the warm start's parent of seed 1 with it), no
    controller (it has no seed); a seed no chosen baseline trains is one line, exit 2, before
    anything is made."""
    m = pmanifest.load_manifest(_manifest(tmp_path))
    every = {(j.baseline.name, j.seed) for j in pjobs.jobs_of(m)}
    assert every == {("small", 0), ("small", 1), ("warm", 0), ("warm", 1), ("oracle", None)}
    assert {(j.baseline.name, j.seed) for j in pjobs.jobs_of(m, seeds=[1])} == {("small", 1), ("warm", 1)}
    assert {(j.baseline.name, j.seed) for j in pjobs.jobs_of(m, ["warm"], [0])} == {("small", 0), ("warm", 0)}
    assert {(j.baseline.name, j.seed) for j in pjobs.jobs_of(m, ["small"], [0, 1])} == {("small", 0), ("small", 1)}
    for command in ("run", "retrain"):
        err = refused(
            pcli.main, [command, str(m.path), "--only", "small", "--seeds", "1", "7"], "python -m agents.baselines"
        )
        assert "--seeds: [7] is not a training seed of ['small'] (those are [0, 1])" in err, err
    assert not (tmp_path / "runs").exists() and not (tmp_path / "results").exists()


def test_the_hash_covers_the_whole_configuration(tmp_path):
    """The run hash changes with every input of a run (the hyperparameter entry's content, not
    its file's name; the parent's training) and only with them; a changed protocol changes
    the record's hash, not the training's (nothing retrains)."""
    m = pmanifest.load_manifest(_manifest(tmp_path))
    base = {j.key.split("-")[0]: j.hash for j in pjobs.jobs_of(m)}
    assert len(set(base.values())) == 5
    hp = dict(HP["GimBall-v0"], n_epochs=2)
    (tmp_path / "hp2.yml").write_text(yaml.safe_dump({"GimBall-v0": hp}))
    for change, moved in (
        ({"hyperparams": "hp2.yml"}, {"small/s0", "small/s1", "warm/s0", "warm/s1"}),
        ({"label": "another label"}, set()),
        ({"protocol_episodes": 2}, {"small/s0", "small/s1"}),
        ({"protocol_robots": ["nominal", "perturbed"]}, {"small/s0", "small/s1"}),
        ({"eval_set": "fixed"}, {"small/s0", "small/s1", "warm/s0", "warm/s1"}),
        ({"eval_set": "draw"}, set()),  # (the default: the records from before the key keep their hashes)
    ):
        entries = json.loads(json.dumps(TINY))
        entries["baselines"][0].update(change)
        m2 = pmanifest.load_manifest(_manifest(tmp_path, entries))
        now = {j.key.split("-")[0]: j.hash for j in pjobs.jobs_of(m2)}
        assert {k for k in base if now[k] != base[k]} == moved, change
        trained = {j.key.split("-")[0]: j.train_hash for j in pjobs.jobs_of(m2)}
        protocol = "protocol_episodes" in change or "protocol_robots" in change
        assert (trained == {j.key.split("-")[0]: j.train_hash for j in pjobs.jobs_of(m)}) == (protocol or not moved), (
            change
        )


def test_a_worker_refuses_a_run_whose_manifest_entry_changed_since_the_build_planned_it(tmp_path):
    """The driver plans a run by its hash; a worker reads the manifest again. An entry changed
    (or removed) in between would train another configuration under the planned record: the
    worker runs nothing and says why; an unreadable manifest is a failed run too, not a crash."""
    m = pmanifest.load_manifest(_manifest(tmp_path))
    job = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "small" and j.seed == 0)
    changed = json.loads(json.dumps(TINY))
    changed["baselines"][0]["timesteps"] = 384
    _manifest(tmp_path, changed)
    res = pscheduler._worker_job((str(m.path), "small", 0, 1, job.hash))
    assert "changed since this build planned the run" in res["error"] and "files" not in res
    (tmp_path / "manifest.yml").write_text("baselines: [oops")
    assert "cannot be read" in pscheduler._worker_job((str(m.path), "small", 0, 1, job.hash))["error"]
    assert not (tmp_path / "runs").exists()


@pytest.mark.slow  # (two builds, each an oracle's protocol: 4-5 s)
def test_a_baseline_on_the_perturbed_robots_gets_a_record_of_each_set_and_a_row_of_each(tmp_path):
    """protocol_robots [nominal, perturbed]: the run is evaluated on both test robot sets.
    protocol.json is the nominal set's, the record a manifest without protocol_robots writes
    (the robot sets came later: the nominal one changes nothing); protocol_perturbed.json
    names its set, draws its robots from "hard" (the episodes' paths those of the same seeds)
    and hashes them; the page gets the table of both."""
    oracle = {
        "name": "oracle",
        "label": "oracle",
        "env_id": "GimBall-v0",
        "env_kwargs": SHORT,
        "controller": "model-based",
        "protocol_episodes": 1,
    }
    plain = {"results": "results", "runs": "runs", "page": "RESULTS.md", "title": "Tiny", "baselines": [oracle]}
    both = json.loads(json.dumps(plain))
    both["baselines"][0]["protocol_robots"] = ["nominal", "perturbed"]
    for name, entries in (("plain", plain), ("both", both)):
        m = pmanifest.load_manifest(_manifest(tmp_path / name, entries))
        assert not pscheduler.run(m, workers=1, say=lambda s: None)["failed"]
        pages.report(m, say=lambda s: None)
    (a,) = (tmp_path / "plain" / "results").rglob("protocol.json")
    (b,) = (tmp_path / "both" / "results").rglob("protocol.json")
    (c,) = (tmp_path / "both" / "results").rglob("protocol_perturbed.json")
    strip = lambda r: {**r, "runs": [{k: v for k, v in x.items() if k != "run_hash"} for x in r["runs"]]}  # noqa: E731
    nominal, perturbed = json.loads(b.read_text()), json.loads(c.read_text())
    assert strip(nominal) == strip(json.loads(a.read_text()))
    assert nominal["robots"] == "nominal" and perturbed["robots"] == "perturbed"
    assert perturbed["env_kwargs"] == {**SHORT, "robot_randomization": "hard"}
    assert perturbed["test_set_sha256"] != nominal["test_set_sha256"]
    assert [c["curvature"] for c in perturbed["cells"]] == [c["curvature"] for c in nominal["cells"]]
    page = (tmp_path / "both" / "RESULTS.md").read_text()
    assert "## On robots it never saw" in page
    assert "| oracle | nominal | 1 |" in page and "| oracle | perturbed | 1 |" in page
    assert "On robots it never saw" not in (tmp_path / "plain" / "RESULTS.md").read_text()


def test_what_randomisation_costs_and_buys_pairs_each_randomised_baseline_with_its_nominal_twin(tmp_path):
    """The gaps of a baseline trained with randomisation against the one trained without it
    (same task, algorithm, hyperparameters and steps), per test robot set: records written by
    hand (a committed oracle record, every episode kept or ended early), so each gap
    is known: +0 where both succeed, +100 % (resolved) where only the randomised one does; a
    baseline with other steps is no twin."""
    (template,) = (REPO / "benchmarks/results/baselines/oracle_fast_v2").glob("*/protocol.json")
    base = dict(
        env_id="GimBall-v0",
        algo="ppo",
        hyperparams="hp.yml",
        timesteps=512,
        seeds=[0],
        protocol_robots=["nominal", "perturbed"],
    )
    entries = {
        "results": "results",
        "runs": "runs",
        "page": "RESULTS.md",
        "title": "Tiny",
        "baselines": [
            {"name": "plain", "label": "plain", "env_kwargs": SHORT, **base},
            {"name": "mild", "label": "mild", "env_kwargs": {**SHORT, "robot_randomization": "mild"}, **base},
            {
                "name": "other",
                "label": "other",
                "env_kwargs": {**SHORT, "observation_noise": 1.0},
                **base,
                "timesteps": 256,
            },
        ],
    }
    m = pmanifest.load_manifest(_manifest(tmp_path, entries))
    succeeds = {
        ("plain", "nominal"): 1,
        ("plain", "perturbed"): 0,
        ("mild", "nominal"): 1,
        ("mild", "perturbed"): 1,
        ("other", "nominal"): 0,
        ("other", "perturbed"): 0,
    }
    for j in pjobs.jobs_of(m):
        for robots in ("nominal", "perturbed"):
            rec = json.loads(template.read_text())
            for c in rec["cells"]:  # (the oracle succeeds in every episode; one ended early fails)
                ok = succeeds[j.baseline.name, robots]
                c["success"] = [[ok] * len(c["success"][0])]
                c["terminated"] = [[1 - ok] * len(c["terminated"][0])]
            folder = j.results_dir(m)
            folder.mkdir(parents=True, exist_ok=True)
            (folder / pstore.protocol_file(robots)).write_text(json.dumps(rec))
    lines = pages.randomisation_gaps(m, m.baselines)
    rows = [r for r in lines if r.startswith("| mild |") or r.startswith("| other |")]
    assert rows == [
        "| mild | plain | nominal | 1 / 1 | +0 % [+0 %, +0 %] | +0 % [+0 %, +0 %] | +0 % [+0 %, +0 %] |",
        "| mild | plain | perturbed | 1 / 1 | " + " | ".join(["+100 % [+100 %, +100 %] **resolved**"] * 3) + " |",
    ], lines


@pytest.mark.slow
def test_a_baseline_ships_from_the_manifest_at_the_model_its_record_measured(built, tmp_path, refused, same_model):
    """agents.ship --baseline: the seeds of a manifest baseline compete on the validation set
    at their final models (the ones the protocol records measured); the agent folder holds
    that run's final model (byte for byte but the TensorBoard folder's path), and source.yml names the entry and the run hash."""
    from agents import ship
    from agents.reporting import agent_readme

    folder, _ = built
    m = pmanifest.load_manifest(folder / "manifest.yml")
    dest = tmp_path / "agent"
    ship.main(["--baseline", "small", "--manifest", str(m.path), "--validation-episodes", "1", str(dest)])
    source = yaml.safe_load((dest / "source.yml").read_text())
    job = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "small" and j.seed == source["seed"])
    assert source["baseline"] == "small" and source["run_hash"] == job.hash and source["train_hash"] == job.train_hash
    run = pstore.trained_run(job, m)
    same_model(dest / "ppo" / "GimBall-v0.zip", run / "GimBall-v0.zip")
    assert (dest / "ppo" / "GimBall-v0" / "vecnormalize.pkl").read_bytes() == (
        run / "GimBall-v0" / "vecnormalize.pkl"
    ).read_bytes()
    chosen = yaml.safe_load((dest / "selection.yml").read_text())
    assert len(chosen["runs"]) == 2 and "final model" in chosen["rule"]
    # its README, from the committed files alone: the entry, seed and run, and the run's own record
    readme = (dest / "README.md").read_text()
    assert readme == agent_readme.manifest_readme(dest)
    assert f'entry `small` ("tiny PPO"), seed {source["seed"]}: run `{job.hash[:12]}`' in readme
    rec = json.loads((job.results_dir(m) / "protocol.json").read_text())
    rows = [r.split("|")[1:-1] for r in readme.splitlines() if r.startswith(("| gentle", "| medium", "| tight"))]
    assert sum(int(r[1]) for r in rows) == sum(np.size(c["success"]) for c in rec["cells"])  # every episode, once
    own = np.mean([x for c in rec["cells"] for x in np.ravel(c["success"])])
    pooled = sum(int(r[1]) * float(r[2].strip(" %")) for r in rows) / sum(int(r[1]) for r in rows)
    assert abs(pooled - 100 * own) <= 0.5 * len(rows)  # (each bucket's percentage is rounded to 1 %)
    named = tmp_path / "agents" / "ppo_tiny"
    shutil.copytree(dest, named)
    assert agent_readme.manifest_agents(m.path, root=named.parent) == [named]
    assert agent_readme.manifest_agents(tmp_path / "other.yml", root=named.parent) == []
    err = refused(
        ship.main, ["--baseline", "oracle", "--manifest", str(m.path), str(tmp_path / "x")], "python -m agents.ship"
    )
    assert "not a trained baseline" in err
    # --seeds: only those compete; the agent names the seeds left out (one candidate: no choice made)
    other = 1 - source["seed"]
    ship.main(["--baseline", "small", "--manifest", str(m.path), str(tmp_path / "one"), "--seeds", str(other)])
    one = yaml.safe_load((tmp_path / "one" / "source.yml").read_text())
    assert one["seed"] == other and one["candidate_seeds"] == [other]
    assert one["seeds_left_out"] == {source["seed"]: "its model is here"}  # (same machine, same versions)
    assert not (tmp_path / "one" / "selection.yml").exists()
    same_model(
        tmp_path / "one" / "ppo" / "GimBall-v0.zip",
        pstore.trained_run(next(j for j in pjobs.jobs_of(m) if j.baseline.name == "small" and j.seed == other), m)
        / "GimBall-v0.zip",
    )
    text = (tmp_path / "one" / "README.md").read_text()
    assert (
        f"**Only seed {other} of the entry competed** (`--seeds`): with one candidate" in text
        and f"- seed {source['seed']}: its model is here" in text
        and f"--baseline small agents/one --seeds {other} --overwrite" in text
    ), text
    assert "Only seed" not in readme  # (all seeds competed there)
    # a seed left out whose model is gone and whose record another mujoco made: both said
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    mc = pmanifest.load_manifest(copy / "manifest.yml")
    gone = next(j for j in pjobs.jobs_of(mc) if j.baseline.name == "small" and j.seed == source["seed"])
    meta = yaml.safe_load((gone.results_dir(mc) / "run.yml").read_text())
    meta["versions"]["mujoco"] = "0.0.1"
    (gone.results_dir(mc) / "run.yml").write_text(yaml.safe_dump(meta))
    shutil.rmtree(gone.run_base(mc))
    ship.main(["--baseline", "small", "--manifest", str(mc.path), str(tmp_path / "two"), "--seeds", str(other)])
    why = yaml.safe_load((tmp_path / "two" / "source.yml").read_text())["seeds_left_out"][source["seed"]]
    assert (
        why
        == f"its run folder (the model) is not here; its record was made with mujoco 0.0.1 (here {mujoco.__version__})"
    )
    # the agent already shipped stands in for its seed's run folder, gone in a clone: both seeds
    # compete again, and the same validation gives the same choice, which stays
    stand = tmp_path / "stand"
    shutil.copytree(dest, stand)
    again = ["--baseline", "small", "--manifest", str(mc.path), "--validation-episodes", "1", str(stand), "--overwrite"]
    ship.main(again)
    kept = yaml.safe_load((stand / "selection.yml").read_text())
    assert sorted(r["seed"] for r in kept["runs"]) == [0, 1] and kept["shipped"].endswith(
        "(as shipped before this choice)"
    )
    assert [r["success"] for r in kept["runs"]] == [r["success"] for r in chosen["runs"]]
    assert yaml.safe_load((stand / "source.yml").read_text())["seed"] == source["seed"]
    same_model(stand / "ppo" / "GimBall-v0.zip", dest / "ppo" / "GimBall-v0.zip")
    # an agent whose weights are not its source's record's (here the other seed's) stands in for nothing
    shutil.copy(
        pstore.trained_run(next(j for j in pjobs.jobs_of(mc) if j.baseline.name == "small" and j.seed == other), mc)
        / "GimBall-v0.zip",
        stand / "ppo" / "GimBall-v0.zip",
    )
    err = refused(ship.main, again, "python -m agents.ship")
    assert "their run folders (the models) are not here" in err and "retrain" in err
    for argv, words in (
        (["--baseline", "small", "--seeds", "0", "5"], "--seeds: [5] is not a training seed of ['small']"),
        (["--seeds", "0"], "--seeds applies to --baseline"),
    ):
        err = refused(
            ship.main,
            [str(tmp_path / "y"), *argv, "--manifest", str(m.path)]
            if "--baseline" in argv
            else [str(folder), str(tmp_path / "y"), *argv],
            "python -m agents.ship",
        )
        assert words in err, err


@pytest.mark.slow
def test_a_clone_without_run_folders_trains_them_again_checked_against_their_records(built, tmp_path, refused):
    """A fresh clone holds the records, not the run folders. ship --baseline says so and names
    retrain; retrain trains the four runs again (the warm starts after their parents) and finds
    each equal to its record, with the build's own weights, rewriting no record; a record planted
    with one episode changed by 1e-9 m is reported as not reproduced and left as it is. Then
    ship refuses a run folder whose model is not its record's: a seed's model file swapped for
    the other seed's (by the weights' digest), and, for a record without the digest (made before
    it was added), a folder whose evaluations are another run's."""
    from agents import ship

    folder, _ = built
    clone = tmp_path / "clone"
    clone.mkdir()
    for name in ("manifest.yml", "hp.yml"):
        shutil.copy(folder / name, clone / name)
    shutil.copytree(folder / "results", clone / "results")
    m = pmanifest.load_manifest(clone / "manifest.yml")
    ship_small = ["--baseline", "small", "--manifest", str(m.path), "--validation-episodes", "1", "--overwrite"]
    err = refused(ship.main, [*ship_small, str(tmp_path / "a")], "python -m agents.ship")
    assert "run folders (the models) are not here" in err and "retrain --only small" in err
    planted = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "warm" and j.seed == 1)
    rec = planted.results_dir(m) / "protocol.json"
    r = json.loads(rec.read_text())
    r["cells"][-1]["cross_track"] = (np.asarray(r["cells"][-1]["cross_track"]) + 1e-9).tolist()
    rec.write_text(json.dumps(r, indent=1) + "\n")
    before = {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()}
    out = pscheduler.run(m, workers=2, say=lambda s: None, retrain=True)
    trained = sorted(j.key for j in pjobs.jobs_of(m) if j.baseline.trained)
    assert sorted(out["done"]) == [k for k in trained if k != planted.key], out
    assert list(out["failed"]) == [planted.key] and "protocol.json differ" in out["failed"][planted.key]
    assert {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()} == before  # no record rewritten
    mine, theirs = _weights(clone), _weights(folder)
    assert sorted(mine) == sorted(theirs) and len(mine) == 4
    assert all(np.array_equal(mine[k][t], theirs[k][t]) for k in mine for t in mine[k])
    assert pscheduler.run(m, workers=2, say=lambda s: None, retrain=True)["done"] == []  # every folder is here now
    # --replace: the planted record, its folder gone, is recorded anew from the run trained again
    # here: this machine's record (the build's, bit for bit), naming what it replaced; nothing else moves
    shutil.rmtree(pstore.trained_run(planted, m))
    before = {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()}
    out = pscheduler.run(m, workers=2, say=lambda s: None, retrain=True, replace=True)
    assert out["replaced"] == [planted.key] and out["done"] == [] and out["failed"] == {}, out
    after = {p: p.read_bytes() for p in (clone / "results").rglob("*") if p.is_file()}
    moved = sorted(p.relative_to(planted.results_dir(m)).as_posix() for p in after if after[p] != before.get(p))
    # the record and its run.yml move; besides them only what holds this run's own folders and times may
    # (config.yml's command names the clone's folders, scalars.csv its time/fps, train_summary.yml its wall
    # seconds); evaluations.npz, the same bits, does not
    assert {"protocol.json", "run.yml"} <= set(moved) <= {
        "config.yml",
        "protocol.json",
        "run.yml",
        "scalars.csv",
        "train_summary.yml",
    } and set(after) == set(before), moved
    at = str(planted.results_dir(m).relative_to(clone / "results"))
    assert _records(clone)[at] == _records(folder)[at]
    meta = yaml.safe_load((planted.results_dir(m) / "run.yml").read_text())
    assert meta["replaces"]["differed"] == ["protocol.json"] and meta["replaces"]["commit"] == pjobs.commit()
    assert meta["model_sha256"] == pstore.model_digest(pstore.trained_run(planted, m) / "GimBall-v0.zip")
    ship.main([*ship_small, str(tmp_path / "a")])  # (ships: each folder is its record's run)
    s0, s1 = (next(j for j in pjobs.jobs_of(m) if j.baseline.name == "small" and j.seed == s) for s in (0, 1))
    r0, r1 = pstore.trained_run(s0, m), pstore.trained_run(s1, m)
    own = (r0 / "GimBall-v0.zip").read_bytes()
    shutil.copy(r1 / "GimBall-v0.zip", r0 / "GimBall-v0.zip")
    err = refused(ship.main, [*ship_small, str(tmp_path / "b")], "python -m agents.ship")
    assert f"{s0.key}'s run folder is not the run its record measured: its final model's weights" in err, err
    (r0 / "GimBall-v0.zip").write_bytes(own)
    meta = s1.results_dir(m) / "run.yml"
    meta.write_text(yaml.safe_dump({k: v for k, v in yaml.safe_load(meta.read_text()).items() if k != "model_sha256"}))
    shutil.copy(r0 / "eval" / "evaluations.npz", r1 / "eval" / "evaluations.npz")
    err = refused(ship.main, [*ship_small, str(tmp_path / "b")], "python -m agents.ship")
    assert f"{s1.key}'s run folder is not the run its record measured: its evaluations during training" in err, err


@pytest.mark.slow  # (the module's tiny build; trains one 256-step warm start)
def test_a_warm_start_refuses_a_parent_folder_that_is_not_its_records_run_and_replace_records_it_anew(built, tmp_path):
    """A retrain on another machine keeps its run folder but not its record (the record is the
    other machine's run). A warm start from that folder would be recorded as the child of the
    recorded parent, which it is not: the build refuses it, naming the command that records the
    parent anew. retrain alone leaves the folder; retrain --replace records it anew from the
    folder, evaluated, not trained again (no new attempt), after which the child runs. Planted:
    the parent's record names other weights (its run.yml model_sha256), as another machine's
    record does."""
    folder, _ = built
    clone = tmp_path / "clone"
    shutil.copytree(folder, clone)
    m = pmanifest.load_manifest(clone / "manifest.yml")
    parent, child = (
        next(j for j in pjobs.jobs_of(m) if j.baseline.name == n and j.seed == 1) for n in ("small", "warm")
    )
    meta_file = parent.results_dir(m) / "run.yml"
    meta = yaml.safe_load(meta_file.read_text())
    own = meta["model_sha256"]
    meta_file.write_text(yaml.safe_dump({**meta, "model_sha256": "0" * 64}, sort_keys=False))
    shutil.rmtree(child.results_dir(m))
    shutil.rmtree(pstore.trained_run(child, m))
    out = pscheduler.run(m, only=["warm"], seeds=[1], workers=1, say=lambda s: None)
    err = out["failed"].get(child.key, "")
    assert out["done"] == [] and "is not the run its record measured" in err, out
    assert "retrain --replace --only small --seeds 1" in err and not child.results_dir(m).exists()
    assert pscheduler.run(m, only=["small"], seeds=[1], workers=1, say=lambda s: None, retrain=True)["done"] == []
    attempts = sorted(p.name for p in parent.run_base(m).iterdir())
    out = pscheduler.run(m, only=["small"], seeds=[1], workers=1, say=lambda s: None, retrain=True, replace=True)
    assert out["replaced"] == [parent.key] and out["failed"] == {}, out
    assert sorted(p.name for p in parent.run_base(m).iterdir()) == attempts  # evaluated from the folder, not trained
    meta = yaml.safe_load(meta_file.read_text())
    assert meta["model_sha256"] == own and "the model's weights (run.yml model_sha256)" in meta["replaces"]["differed"]
    out = pscheduler.run(m, only=["warm"], seeds=[1], workers=1, say=lambda s: None)
    assert out["done"] == [child.key] and out["failed"] == {}, out


@pytest.mark.slow
def test_a_tuning_search_scores_on_validation_and_continues_after_a_kill(tmp_path):
    """agents.tune on the tiny manifest: a trial scored on the validation set; a trial left
    running (as a kill leaves it) is marked failed and the search goes on, a second call asking
    for 2 trials adds one; the results file lists the finished trials and the best one's
    hyperparameters as a zoo entry."""
    import optuna

    from agents import tune

    m = pmanifest.load_manifest(_manifest(tmp_path))
    # the entry's own values where the space has them (64 is not among its batch sizes: sampled)
    (tmp_path / "hp.yml").write_text(
        yaml.safe_dump({"GimBall-v0": {**HP["GimBall-v0"], "learning_rate": 5e-4, "n_epochs": 5}})
    )
    m = pmanifest.load_manifest(m.path)
    out = tune.tune("small", trials=1, timesteps=256, manifest=m.path, say=lambda s: None)
    assert [t["number"] for t in out["trials"]] == [0]
    assert out["start"]["params"] == {"learning_rate": 5e-4, "n_epochs": 5}  # trial 0: the entry itself
    assert out["trials"][0]["params"]["learning_rate"] == 5e-4 and out["trials"][0]["params"]["n_epochs"] == 5
    db = f"sqlite:///{m.runs / 'tune' / 'small' / 'study.db'}"
    optuna.load_study(study_name="small", storage=db).ask()  # trial 1: started, never finished
    out = tune.tune("small", trials=2, timesteps=256, manifest=m.path, say=lambda s: None)
    states = [t.state.name for t in optuna.load_study(study_name="small", storage=db).get_trials(deepcopy=False)]
    assert states == ["COMPLETE", "FAIL", "COMPLETE"] and len(out["trials"]) == 2
    saved = yaml.safe_load((m.results / "tuning" / "small.yml").read_text())
    best = next(t for t in saved["trials"] if t["number"] == saved["best"]["number"])
    assert best["success"] == max(t["success"] for t in saved["trials"])  # (ties: by return)
    entry = saved["best"]["hyperparams"]["GimBall-v0"]
    assert saved["budget"]["trials"] == 2 and entry["n_steps"] == HP["GimBall-v0"]["n_steps"]
    assert all(entry[k] == v for k, v in best["params"].items()) and set(best["params"]) == set(tune.TUNED)
    # the manifest's tuning list puts the search on the page: the budget and a row per finished trial
    entries = {**TINY, "tuning": ["small"]}
    (tmp_path / "manifest.yml").write_text(yaml.safe_dump(entries, sort_keys=False))
    section = pages.tuning_section(pmanifest.load_manifest(m.path))
    assert "Budget: 2 finished trials of 256 steps, 1 validation episode(s) per protocol cell, seed 0" in "\n".join(
        section
    )
    rows = [r for r in section if r.startswith(("| 0", "| 2"))]
    assert len(rows) == 2 and rows[0].startswith("| 0 (the entry)") and "5" in rows[0].split("|")[3]
    assert sum("**best**" in r for r in rows) == 1
    for bad in (["oracle"], ["nope"], "small"):
        (tmp_path / "manifest.yml").write_text(yaml.safe_dump({**TINY, "tuning": bad}, sort_keys=False))
        with pytest.raises(UsageError, match="tuning must be a list of distinct PPO baselines"):
            pmanifest.load_manifest(m.path)


def test_the_search_starts_from_the_manifests_own_ppo():
    """start_params: the shipped PPO entry (agents/hyperparams/ppo.yml) placed in the search
    space, every tuned key of it; a value the space does not hold is left to the sampler."""
    from agents import tune

    entry = yaml.safe_load((REPO / "agents/hyperparams/ppo.yml").read_text())["GimBallFast-v2"]
    assert tune.start_params(entry) == {
        "learning_rate": 3e-4,
        "n_epochs": 10,
        "batch_size": 256,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 1e-8,
    }
    assert tune.start_params({"batch_size": 64, "learning_rate": 0.5, "gamma": 0.99}) == {"gamma": 0.99}


def test_the_wall_time_section_sums_every_run_and_leaves_resumed_runs_out_of_the_means(tmp_path):
    """run.yml files written by hand: two whole runs of 100 + 10 s and 300 + 30 s, and one
    resumed run whose 40 s is only its last attempt's time. The total counts all three (a lower
    bound: 480 s), the means only the whole runs (200 s training), and the one seed not recorded
    is projected at that mean (220 s)."""
    entries = {k: v for k, v in TINY.items() if k != "ladder"}
    entries["baselines"] = [{**TINY["baselines"][0], "seeds": [0, 1, 2, 3]}]
    m = pmanifest.load_manifest(_manifest(tmp_path, entries))
    times = {0: (100.0, 10.0, False), 1: (300.0, 30.0, False), 2: (40.0, 10.0, True)}
    for j in pjobs.jobs_of(m):
        if j.seed in times:
            train, proto, resumed = times[j.seed]
            j.results_dir(m).mkdir(parents=True)
            meta = {
                "train_wall_seconds": train,
                "protocol_wall_seconds": proto,
                **({"resumed_from": "runs/an-earlier-attempt"} if resumed else {}),
            }
            (j.results_dir(m) / "run.yml").write_text(yaml.safe_dump(meta))
    text = "\n".join(pages.wall_times(m))
    total = 110 + 330 + 50
    assert f"the 3 recorded runs' times add up to {total / 3600:.1f} h" in text, text
    assert "1 of them resumed" in text and "lower bound" in text
    assert "| tiny PPO | 3 (1 resumed) | 200 | 17 |" in text, text  # (10 + 30 + 10) / 3 s of protocol
    assert "the 1 run not recorded yet would take about 0.1 h" in text and "a PPO run 4 min" in text, text


def test_the_projection_never_runs_the_remaining_runs_faster_than_the_longest_of_them(tmp_path):
    """Two recorded runs of 2 h each (7200 s) and one to come: it takes 2.0 h of run time, and
    neither two nor sixteen cores make its clock shorter than its own 2.0 h (dividing by the
    cores gave 1.0 and 0.1 h)."""
    entries = {k: v for k, v in TINY.items() if k != "ladder"}
    entries["baselines"] = [{**TINY["baselines"][0], "seeds": [0, 1, 2]}]
    m = pmanifest.load_manifest(_manifest(tmp_path, entries))
    for j in pjobs.jobs_of(m):
        if j.seed in (0, 1):
            j.results_dir(m).mkdir(parents=True)
            (j.results_dir(m) / "run.yml").write_text(
                yaml.safe_dump({"train_wall_seconds": 7000.0, "protocol_wall_seconds": 200.0})
            )
    text = "\n".join(pages.wall_times(m))
    assert "would take about 2.0 h of run time" in text, text
    assert "2.0 h here with two at a time, 2.0 h on 16 cores" in text and "longest run's, 2.0 h" in text, text


def test_a_v3_jobs_hash_holds_its_registered_task_and_older_ids_keep_theirs(monkeypatch):
    """A change to a v3 task's registered kwargs (its reward weights, its step) before its
    release must make its records stale, not reuse them silently: the job hash holds them from
    v3 on. The older ids' hashes do not (their records predate it; their kwargs are frozen)."""
    import gymnasium as gym

    m = pmanifest.load_manifest()
    v3, v2 = pjobs.Job(m.baseline("oracle_fast_v3"), None), pjobs.Job(m.baseline("oracle_fast_v2"), None)
    before = (v3.hash, v2.hash)
    for env_id in ("GimBallFast-v3", "GimBallFast-v2"):
        spec = gym.spec(env_id)
        monkeypatch.setattr(spec, "kwargs", {**spec.kwargs, "slip_weight": 6.0})
    assert v3.hash != before[0] and v2.hash == before[1]


def test_the_cost_search_picks_the_cheapest_trial_that_succeeds_as_often_as_the_entry():
    """agents.tune --space cost: of the Pareto front (success up, CPU seconds down), the cheapest
    trial whose validation success is at least the entry's (trial 0); where none is, the front's
    most successful. Trials made by hand (optuna.trial.create_trial) with known values."""
    import optuna

    from agents import tune

    dist = optuna.distributions.CategoricalDistribution([8, 16, 32, 64])

    def study_of(points):
        study = optuna.create_study(directions=["maximize", "minimize"])
        for n_envs, (success, cpu) in points:
            study.add_trial(
                optuna.trial.create_trial(
                    params={"n_envs": n_envs}, distributions={"n_envs": dist}, values=[success, cpu]
                )
            )
        return study

    # trial 0 (the entry) 0.7 at 380 s; trial 2 as good at 250 s; trial 3 cheaper but worse; trial 1 dominated
    study = study_of([(8, (0.7, 380.0)), (16, (0.6, 400.0)), (32, (0.72, 250.0)), (64, (0.1, 200.0))])
    best, front = tune._cheapest_as_good(study, study.trials[0])
    assert best.number == 2 and sorted(t.number for t in front) == [2, 3]
    # nothing as good as the entry but the entry itself: the entry
    study = study_of([(8, (0.7, 380.0)), (64, (0.1, 200.0))])
    assert tune._cheapest_as_good(study, study.trials[0])[0].number == 0
    # the cost space places the entry's own cost knobs in it (64 steps is in it; 3e-4 within the bounds)
    assert tune.start_params(
        {"n_envs": 8, "n_steps": 512, "batch_size": 256, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.99}, "cost"
    ) == {"n_envs": 8, "n_steps": 512, "batch_size": 256, "n_epochs": 10, "learning_rate": 3e-4}


def test_a_child_on_another_task_starts_from_its_parents_model_under_the_parents_env_id(tmp_path, monkeypatch):
    """A warm start across tasks (an ice rung from the fast rung's run): the child is asked to
    start from ``<parent run>/<parent's env id>.zip``, the file the parent's training saved, not
    from a file named after the child's own task (which never exists: every v3 ice run failed so)."""
    from agents import training

    entries = dict(TINY)
    entries["baselines"] = [dict(b) for b in TINY["baselines"]]
    warm = next(b for b in entries["baselines"] if b["name"] == "warm")
    warm["env_id"] = "GimBallFast-v0"  # (the same observations as GimBall-v0's: a warm start can take them)
    (tmp_path / "hp.yml").write_text(yaml.safe_dump({**HP, "GimBallFast-v0": HP["GimBall-v0"]}))
    (tmp_path / "manifest.yml").write_text(yaml.safe_dump(entries, sort_keys=False))
    m = pmanifest.load_manifest(tmp_path / "manifest.yml")
    child = next(j for j in pjobs.jobs_of(m) if j.baseline.name == "warm" and j.seed == 0)
    parent_run = child.parent.run_base(m) / "ppo" / "GimBall-v0_1"
    parent_run.mkdir(parents=True)
    (parent_run / "train_summary.yml").write_text(yaml.safe_dump({"timesteps": child.parent.baseline.timesteps}))
    (parent_run / "GimBall-v0.zip").write_bytes(b"")  # (never loaded: training.run is stubbed)
    monkeypatch.setattr(pscheduler, "trained_run", lambda job, m: parent_run if job is child.parent else None)
    asked = []

    def fake_run(request):
        asked.append(request)
        done = tmp_path / "done"
        done.mkdir()
        (done / "train_summary.yml").write_text(yaml.safe_dump({"timesteps": child.baseline.timesteps}))
        return done

    monkeypatch.setattr(training, "run", fake_run)
    pscheduler._train(child, m, nthread=1)
    assert asked[0].env_id == "GimBallFast-v0" and asked[0].trained_agent == parent_run / "GimBall-v0.zip"


def test_a_ladder_may_be_a_table_per_page(tmp_path):
    """The manifest's ladder: one {page, rungs} (as the tiny manifest's), or a list of them, each
    page its own rungs (the README's v3 ladder, docs/baselines.md's v2); the gaps section takes
    every rung once, in order. A rung that is not a baseline is refused, in either form."""
    entries = {**TINY, "ladder": [{"page": "a.md", "rungs": ["small"]}, {"page": "b.md", "rungs": ["warm", "small"]}]}
    (tmp_path / "hp.yml").write_text(yaml.safe_dump(HP))
    (tmp_path / "manifest.yml").write_text(yaml.safe_dump(entries, sort_keys=False))
    m = pmanifest.load_manifest(tmp_path / "manifest.yml")
    assert [x["rungs"] for x in m.ladder] == [["small"], ["warm", "small"]]
    assert pages.ladder_rungs(m) == ["small", "warm"]
    for name in ("a.md", "b.md"):
        (tmp_path / name).write_text(f"# {name}\n\n{pages.BEGIN}\n{pages.END}\n")
    rendered = {p.name: text for p, text in pages.render(m).items()}
    rows = {name: [r for r in rendered[name].splitlines() if r.startswith("| tiny")] for name in ("a.md", "b.md")}
    assert [r.split(" | ")[0] for r in rows["a.md"]] == ["| tiny PPO"]
    assert [r.split(" | ")[0] for r in rows["b.md"]] == ["| tiny PPO, warm-started", "| tiny PPO"]
    for bad in ([{"page": "a.md", "rungs": ["nope"]}], {"page": "a.md", "rungs": ["nope"]}, [{"page": "a.md"}]):
        (tmp_path / "manifest.yml").write_text(yaml.safe_dump({**TINY, "ladder": bad}, sort_keys=False))
        with pytest.raises(UsageError, match="ladder must be"):
            pmanifest.load_manifest(tmp_path / "manifest.yml")


def test_a_path_in_another_checkout_is_written_relative_to_it(tmp_path):
    """The pipeline run with --root another checkout writes that checkout's run folders into
    configs and records: relative to it (records made with --root once named
    the other checkout's absolute run folders), as a path in this repository is relative to it; a path in no
    checkout stays as given."""
    other = tmp_path / "clone"
    (other / "agents").mkdir(parents=True)
    (other / "agents" / "baselines.yml").write_text("baselines: []\n")
    (other / "benchmarks" / "results").mkdir(parents=True)
    run = other / "runs" / "baselines" / "x" / "s0-abc"
    assert repo_relative(run) == "runs/baselines/x/s0-abc"
    assert repo_relative(pmanifest.REPO / "agents" / "baselines.yml") == "agents/baselines.yml"
    loose = tmp_path / "elsewhere" / "run"
    assert repo_relative(loose) == str(loose)


def test_a_run_folder_behind_a_link_is_written_by_its_path_in_the_checkout(tmp_path):
    """A checkout whose runs/ is a link to a disk outside it (a worktree sharing another's run
    folders): a model there is named by the checkout's runs/ path in the protocol record, not by
    the machine path the link leads to (three v3 records once carried the linked disk's absolute path)."""
    from agents.protocol import results_record

    checkout, disk = tmp_path / "clone", tmp_path / "disk"
    (checkout / "agents").mkdir(parents=True)
    (checkout / "agents" / "baselines.yml").write_text("baselines: []\n")
    (checkout / "benchmarks" / "results").mkdir(parents=True)
    (disk / "baselines" / "x" / "s0-abc").mkdir(parents=True)
    (checkout / "runs").symlink_to(disk)
    model = checkout / "runs" / "baselines" / "x" / "s0-abc" / "GimBall-v0.zip"
    assert repo_relative(model) == "runs/baselines/x/s0-abc/GimBall-v0.zip"
    record = results_record([str(model)], "GimBall-v0", {}, 1, {"tight": [10**9]}, [])
    assert record["runs"][0]["policy"] == "runs/baselines/x/s0-abc/GimBall-v0.zip"


def test_a_manifests_eval_set_reaches_the_training_it_plans(tmp_path, monkeypatch):
    """eval_set: fixed is in the run's hash, so the training must be asked for it too (a
    scheduler that dropped it would train the zoo's draw under the fixed set's record)."""
    from agents import training

    entries = json.loads(json.dumps(TINY))
    entries["baselines"][0]["eval_set"] = "fixed"
    m = pmanifest.load_manifest(_manifest(tmp_path, entries))
    asked = []

    def fake_run(request):
        asked.append(request)
        raise KeyboardInterrupt  # (stop there: nothing is trained)

    monkeypatch.setattr(training, "run", fake_run)
    for name, want in (("small", "fixed"), ("warm", "draw")):
        job = next(j for j in pjobs.jobs_of(m) if j.baseline.name == name and j.seed == 0)
        if job.parent is not None:
            monkeypatch.setattr(pscheduler, "_parent_folder", lambda job, m: tmp_path)
        with pytest.raises(KeyboardInterrupt):
            pscheduler._train(job, m, 1)
        assert asked[-1].eval_set == want, name
