"""The records' store: run folders and attempts, the records' layout and atomic writes, digests, version checks.

Part of the baselines pipeline (agents/pipeline/__init__.py says what each part does).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import yaml

from agents.runs import version_differences
from agents.pipeline.jobs import Job, jobs_of
from agents.pipeline.manifest import Baseline, Manifest


ARTEFACTS = ("run.yml", "config.yml", "train_summary.yml", "evaluations.npz", "scalars.csv", "protocol.json")


def is_done(job: Job, m: Manifest) -> bool:
    return (job.results_dir(m) / "run.yml").is_file()


def attempts(base: Path, job: Job) -> list[Path]:
    """The job's training attempts (train.py run folders), oldest first."""
    folder = base / job.baseline.algo
    if not folder.is_dir():
        return []
    prefix = f"{job.baseline.env_id}_"
    found = [p for p in folder.iterdir() if p.name.startswith(prefix) and p.name[len(prefix) :].isdigit()]
    return sorted(found, key=lambda p: int(p.name[len(prefix) :]))


def run_finished(run: Path, total: int) -> bool:
    summary = run / "train_summary.yml"
    if not summary.is_file():
        return False
    s = yaml.safe_load(summary.read_text()) or {}
    return not s.get("interrupted") and int(s.get("timesteps", 0)) >= total


def trained_run(job: Job, m: Manifest) -> Path | None:
    """The job's finished training run folder, or None."""
    done = [r for r in attempts(job.run_base(m), job) if run_finished(r, job.baseline.timesteps)]
    return done[-1] if done else None


def versions_problem(run: Path) -> str | None:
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
    return done if done is not None and versions_problem(done) is None else None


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


def baseline_records(m: Manifest, b: Baseline, robots: str = "nominal") -> list[dict]:
    """The records of a baseline on the test robot set ``robots``: its recorded runs of the
    manifest's configuration (seed order), or its kept records (nominal robots)."""
    from agents.protocol import load_record

    if b.records:
        return [load_record(f"{b.name}={p}")[1] for p in b.records] if robots == "nominal" else []
    out = []
    for job in (j for j in jobs_of(m, [b.name]) if j.baseline.name == b.name):
        rec = job.results_dir(m) / protocol_file(robots)
        if rec.is_file():
            out.append(json.loads(rec.read_text()))
    return out
