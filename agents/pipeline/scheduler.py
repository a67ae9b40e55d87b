"""Training and evaluating the runs: one run at a time, a local pool or Ray, and SIGTERM.

Part of the baselines pipeline (agents/pipeline/__init__.py says what each part does).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
from pathlib import Path

import yaml

from agents.cli import UsageError
from agents.runs import repo_relative, versions
from gimball_env.cli import job_pool_worker_init, sigterm_stops_job
from agents.pipeline.jobs import Job, commit, jobs_of, plain_data
from agents.pipeline.manifest import Manifest, load_manifest
from agents.pipeline.store import (
    attempts,
    run_finished,
    versions_problem,
    is_done,
    model_digest,
    protocol_file,
    record_differences,
    run_differs_from_record,
    scalars_csv,
    trained_here,
    trained_run,
    write_results,
)


PROGRESS_EVERY = 120.0  # s between the progress lines of the runs under way


def training_steps(job: Job, m: Manifest) -> int | None:
    """How far the job's newest training attempt has got: its last evaluation's or checkpoint's
    steps (None before either, or for a controller)."""
    if not job.baseline.trained:
        return None
    tried = attempts(job.run_base(m), job)
    if not tried:
        return None
    run, found = tried[-1], []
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


def _resumable(job: Job, base: Path) -> list[Path]:
    """The job's stopped attempts (a model or a checkpoint, its steps short) made with this
    process's package versions, oldest first; the others are said and left."""
    b, out = job.baseline, []
    for r in attempts(base, job):
        if not ((r / f"{b.env_id}.zip").exists() or any(r.glob("rl_model_*_steps.zip"))) or run_finished(
            r, b.timesteps
        ):
            continue
        if why := versions_problem(r):  # (one run trained with two versions of its packages is neither's record)
            print(f"not resuming {r}: {why}; training anew beside it", flush=True)
            continue
        out.append(r)
    return out


def _parent_folder(job: Job, m: Manifest) -> Path | None:
    """The run folder a warm start begins from (None without a parent): trained, and the run its
    record measured; else a RuntimeError that says what to run."""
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
    differs = run_differs_from_record(job.parent, m, parent) if parent and is_done(job.parent, m) else None
    if differs:  # (a retrain on another machine: its folder is kept, its record is not its model's)
        raise RuntimeError(
            f"its parent {job.parent.key}'s run folder is not the run its record measured ({differs}): "
            "a warm start from it would not be the run this record names as its parent; python -m "
            f"agents.baselines retrain --replace --only {job.parent.baseline.name} --seeds {job.parent.seed} "
            "records the parent anew from that folder"
        )
    return parent


def _train(job: Job, m: Manifest, nthread: int, resumed: dict | None = None) -> Path:
    """Train the job (or resume its stopped training) unless it is trained: its run folder.
    ``resumed``: filled with the attempt it resumed, where it resumed one."""
    from agents import training

    done = trained_here(job, m)
    if done is not None:
        return done
    b, base = job.baseline, job.run_base(m)
    if (other := trained_run(job, m)) is not None:
        print(f"not using the finished {other}: {versions_problem(other)}; training anew beside it", flush=True)
    resumable = _resumable(job, base)
    common = dict(
        log_dir=base,
        nthread=nthread,
        no_progress=True,
        eval_freq=b.eval_freq,
        eval_episodes=b.eval_episodes,
        eval_set=b.eval_set,
        checkpoint_freq=b.checkpoint_freq,
    )
    if resumable:
        request = training.TrainRequest(resume=resumable[-1], **common)
        print(f"resuming {resumable[-1]}", flush=True)
        if resumed is not None:
            resumed["resumed_from"] = repo_relative(resumable[-1])
    else:
        parent = _parent_folder(job, m)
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
    if not run_finished(run, b.timesteps):
        raise RuntimeError(f"training stopped before its {b.timesteps} steps ({run})")
    return run


def _trained_policy(job: Job, m: Manifest, nthread: int, meta: dict, files: dict, t0: float, c0: float):
    """Train the job (unless trained), fill ``meta`` with its training's times, folder and model
    digest and ``files`` with the run's artefacts; its final model as a policy."""
    from agents.evaluate import SB3Policy

    b = job.baseline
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
        meta["train_cpu_seconds"] = None  # (not known: this process's were ~0, which a projection would believe)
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
    return policy


def run_job(job: Job, m: Manifest, nthread: int = 1) -> dict:
    """Train (unless trained) and evaluate one job on the protocol: ``{name: bytes}`` of its
    artefacts (ARTEFACTS), which the caller writes into its results folder."""
    from agents import protocol as pr
    from agents.evaluate import one_torch_thread, make_policy, policy_env_id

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
        policy = _trained_policy(job, m, nthread, meta, files, t0, c0)
        env_id, kwargs = policy_env_id(policy), dict(policy.task)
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
            with sigterm_stops_job():  # (the pool's close SIGTERMs every worker; an idle one ignores it)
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
    (its new record replaces the old one whole, and its run.yml names what it replaced): "replaced";
    a run folder here that a plain ``retrain`` left because it differed is recorded anew from it,
    without training again. A warm start refuses a parent folder that is not its record's run."""
    if replace and not retrain:
        raise ValueError("replace applies to retrain only")
    jobs = jobs_of(m, only, seeds)
    for stale in m.results.glob("*/.*"):  # a write cut short by a kill (write_results' temporary folders)
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
    todo = _todo(jobs, m, retrain, replace)
    skipped = [j.key for j in jobs if j not in todo]
    workers, nthread = _sizes(workers, len(todo))
    say(_plan_line(m, len(jobs), len(todo), len(skipped), retrain, ray_address, workers, nthread))
    out = {"done": [], "skipped": skipped, "failed": {}, "replaced": []}
    if not todo:
        return out

    def ready(j: Job) -> bool:
        if j.parent is None:
            return True
        return trained_run(j.parent, m) is not None or (not retrain and is_done(j.parent, m))

    def finish(j: Job, res: dict):
        if "error" in res:
            out["failed"][j.key] = res["error"]
            say(f"  failed  {j.key}: {res['error']} (log {res['log']})")
        elif retrain:
            _finish_retrained(j, m, res, replace, out, say)
        else:
            dest = write_results(j, m, res["files"])
            out["done"].append(j.key)
            say(f"  done    {j.key} in {res['wall']:.0f} s -> {repo_relative(dest)}")

    submit, collect = _backend(ray_address, workers, nthread)
    with _stop_on_sigterm():  # SIGTERM stops the build as Ctrl-C does (the finally below runs)
        stopped = True
        try:
            _drive(m, todo, workers, nthread, submit, collect, ready, finish, out, say)
            stopped = False
        finally:
            submit.close(stopped)  # stopped (Ctrl-C, SIGTERM, an error): the workers' trainings save and stop
    return out


def _todo(jobs, m: Manifest, retrain: bool, replace: bool = False) -> list:
    """The jobs to run, seed by seed across the baselines (every rung's first seed before any rung's
    second), so that a build cut short has the whole ladder at fewer seeds; a warm start still waits
    for its parent. ``retrain``: the recorded trained runs whose run folder is not here (and with
    ``replace``, those whose folder here is not their record's run: _to_retrain)."""
    rank = {b.name: i for i, b in enumerate(m.baselines)}
    order = sorted(
        jobs, key=lambda j: ((j.baseline.seeds.index(j.seed) if j.seed is not None else -1), rank[j.baseline.name])
    )
    if retrain:
        return [j for j in order if j.baseline.trained and is_done(j, m) and _to_retrain(j, m, replace)]
    return [j for j in order if not is_done(j, m)]


def _to_retrain(j: Job, m: Manifest, replace: bool) -> bool:
    """A recorded run ``retrain`` takes: its run folder is not here; or, with ``replace``, it is
    here but not the run its record measured (trained again on another machine, whose record
    was kept): then it is evaluated from that folder, not trained, and recorded anew."""
    here = trained_run(j, m)
    return here is None or (replace and run_differs_from_record(j, m, here) is not None)


def _drive(m: Manifest, todo, workers, nthread, submit, collect, ready, finish, out, say) -> None:
    """Start ``todo``'s jobs as workers free up and their parents are ready, ``finish`` each as it ends,
    and say every PROGRESS_EVERY seconds where the running ones are; a job whose parent failed is
    skipped (failed, with the reason)."""
    waiting, running, blocked = list(todo), {}, set()  # blocked: jobs whose parent failed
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
            return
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


def _sizes(workers: int | None, n: int) -> tuple[int, int]:
    """(workers, threads each) for ``n`` runs: never more runs at once than cores (default: the
    CPU count), the cores shared out among them."""
    cores = os.cpu_count() or 1
    workers = max(1, min(workers or cores, cores, n or 1))
    return workers, max(1, cores // workers)


def _plan_line(m: Manifest, n_jobs, n_todo, n_skipped, retrain, ray_address, workers, nthread) -> str:
    """The build's first line: how many runs, how many to run, on what."""
    return (
        f"baselines: {n_jobs} runs in {repo_relative(m.path)}, "
        + (
            f"{n_todo} recorded runs to train again, {n_skipped} not (no record, a controller, or "
            "their run folder is here) "
            if retrain
            else f"{n_skipped} recorded, {n_todo} to run "
        )
        + f"({'Ray at ' + ray_address if ray_address else f'{workers} workers'}, {nthread} threads each)"
    )


def _finish_retrained(j: Job, m: Manifest, res: dict, replace: bool, out: dict, say) -> None:
    """A retrained run's end: "done" if it reproduces its record bit for bit; else, with ``replace``,
    recorded anew (its run.yml naming what it replaced), or "failed" with what differs."""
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
    elif differ:
        out["failed"][j.key] = (
            f"trained again in {folder}, it does not reproduce its record: "
            f"{', '.join(differ)} differ (another machine or other versions: "
            "docs/baselines.md); the record stays as it was"
        )
        say(f"  differs {j.key}: {out['failed'][j.key]}")
    else:
        out["done"].append(j.key)
        say(f"  reproduced {j.key} in {res['wall']:.0f} s: its record, bit for bit; its model in {folder}")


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


# what the pool's fork server imports once, so that each worker starts with the training stack loaded
# (torch._dynamo: a torch optimiser's first step imports it, sympy with it, 1.2 s of CPU)
PRELOAD = ["agents.pipeline.scheduler", "agents.training", "stable_baselines3", "sb3_contrib", "torch._dynamo"]


def _pool_context():
    """The local pool's start method: a fork server where the platform has one (Linux, macOS), which
    imports :data:`PRELOAD` once per driver and forks each worker from that clean, single-threaded
    process; else spawn. (Spawned, every worker of every build imported torch and SB3 anew: 2-3 s
    of CPU a worker.) The server starts at the driver's first pool, with its environment and working
    folder then; a worker reads what it needs from the manifest's absolute paths. The server outlives
    a killed driver while any worker lives (each holds its end of the server's pipe), so each worker
    dies with the driver itself (gimball_env.cli.die_with), not only with its parent, the server."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(PRELOAD)
    return ctx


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

    pool = ProcessPoolExecutor(
        workers, mp_context=_pool_context(), initializer=job_pool_worker_init, initargs=(os.getpid(),)
    )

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
                p.terminate()  # (an idle worker ignores it and leaves at the shutdown: job_pool_worker_init)
        pool.shutdown(wait=True, cancel_futures=True)

    submit.close = close
    return submit, collect
