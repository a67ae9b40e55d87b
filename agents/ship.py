"""Copy a training run's best model into agents/<name>/ as a shipped baseline.

    python -m agents.ship runs/point/ppo/GimBall-v0_1 agents/ppo_point_mu0.2
    python -m agents.ship runs/s13/ppo/GimBall-v0_1 runs/s15/ppo/GimBall-v0_1 agents/ppo_robust --overwrite
    python -m agents.ship --baseline fast_v1_told agents/ppo_fast_told    # a baseline of agents/baselines.yml

Given runs of several training seeds, it ships the one with the highest success rate on the
validation set -- the test protocol's cells (curvature buckets x mu x contact), with
``--validation-episodes`` episodes each, on the validation seeds (agents.protocol.VALIDATION_SEED:
neither training's episodes nor the test set) -- ties broken by mean return, and writes what it
measured to ``<name>/selection.yml``: which seed ships is chosen by the benchmark's own measure,
without the test set.
The agent already shipped at the destination may be one of the candidates (its run folder
need not be kept): if it wins, it stays.

Copies best_model.zip -> <algo>/<env-id>.zip (ppo/GimBall-v0.zip) with vecnormalize_best.pkl ->
<algo>/<env-id>/vecnormalize.pkl (the statistics saved with that model) and the
zoo's config.yml / args.yml beside them -- the rl-zoo's layout, so that
``python -m rl_zoo3.enjoy --algo <algo> --env <env-id> --gym-packages gimball_env -f agents/<name>``
plays it -- plus the run's config.yml, training summary and evaluation history.

``--baseline NAME`` ships from the manifest (agents/baselines.yml): its seeds' runs compete at
their final models (the ones its protocol records measured), and ``source.yml`` names the
manifest entry, the seed, the run hash and the commit the shipped run was trained at. Each
recorded seed's run folder must hold the model its record measured (its weights' sha256, or
for older records its evaluations during training; agents.baselines.run_differs_from_record):
a folder trained elsewhere is refused, not shipped under another run's numbers. A fresh clone
has the records only: ``python -m agents.baselines retrain --only NAME`` brings the folders back.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

from agents.runs import SHIPPING_MARKER, read_yaml, shipped_model, version_differences, write_zoo_files
from gimball_env.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.files import atomic_write, atomic_write_text

RUN_FILES = ("best_model.zip", "vecnormalize_best.pkl", "config.yml", "train_summary.yml", "eval/evaluations.npz")
MODELS = ("best", "final")  # a run's best evaluation's model, or its last


def run_files(run: Path, model: str = "best") -> tuple[str, ...]:
    """The files a shipped agent copies from a run: its ``model`` ("best": best_model.zip with
    vecnormalize_best.pkl; "final": <env-id>.zip with <env-id>/vecnormalize.pkl), its config,
    summary and evaluation history."""
    if model == "best":
        return RUN_FILES
    env_id = read_yaml(run / "config.yml", "config")["env_id"]
    return (f"{env_id}.zip", f"{env_id}/vecnormalize.pkl", *RUN_FILES[2:])


def shipped_pairs(algo: str, env_id: str, files=RUN_FILES) -> list[tuple[str, str]]:
    """(file in the run, file in the agent folder): the zoo's ``<algo>/<env-id>.zip`` and
    ``<algo>/<env-id>/vecnormalize.pkl``, and the run's own records."""
    return list(
        zip(
            files,
            (
                f"{algo}/{env_id}.zip",
                f"{algo}/{env_id}/vecnormalize.pkl",
                "config.yml",
                "train_summary.yml",
                "evaluations.npz",
            ),
        )
    )


def portable_model(data: bytes) -> bytes:
    """An SB3 model file (a zip) with the one field that names the training machine's folders,
    ``tensorboard_log`` (the run's TensorBoard folder, an absolute path when the run was given
    one), set to null; every other member is copied byte for byte, so the weights, the
    optimiser and the statistics are those trained. A shipped agent then carries no path of
    the machine that trained it; SB3 reads a null ``tensorboard_log`` as "no TensorBoard"."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as src, zipfile.ZipFile(out, "w") as dst:
        for info in src.infolist():
            member = src.read(info)
            if info.filename == "data":
                fields = json.loads(member)
                if "tensorboard_log" in fields:
                    fields["tensorboard_log"] = None
                member = json.dumps(fields, indent=4).encode()  # (SB3's own layout of the field list)
            dst.writestr(info, member)
    return out.getvalue()


def _checked(run: Path, model: str = "best") -> dict:
    if not (run / "config.yml").is_file():
        raise UsageError(f"{run}: missing ['config.yml'] (a finished train.py run with evaluations)")
    missing = [src for src in run_files(run, model) if not (run / src).exists()]
    if missing:
        raise UsageError(f"{run}: missing {missing} (a finished train.py run with evaluations)")
    return read_yaml(run / "config.yml", "config")


def _candidate(run: Path, dest: Path, model: str = "best") -> tuple[Path, dict]:
    """A run to rank: its model and config. ``dest`` itself may be one (the agent shipped
    there, whose run folder need not be kept): its shipped model competes with the runs."""
    if run.resolve() == dest.resolve() and shipped_model(dest) is not None:
        return shipped_model(dest), read_yaml(dest / "config.yml", "config")
    config = _checked(run, model)
    return run / run_files(run, model)[0], config


def training_seed(config: dict) -> int | None:
    """The training seed of a run from its config: a resumed attempt's own seed is its origin's
    plus the steps it resumed at (agents.training), so the origin's, following ``resumed_from``
    back through the attempts (paths relative to the checkout, or absolute) while their configs
    are there."""
    root = Path(__file__).resolve().parent.parent
    for _ in range(100):  # (a chain of resumes is short; a cycle cannot be)
        origin = config.get("resumed_from")
        if not origin:
            break
        model = Path(origin) if Path(origin).is_absolute() else root / origin
        folder = model.parent if model.suffix == ".zip" else model
        if not (folder / "config.yml").is_file():
            return None  # (the origin's folder is gone: its seed is not known here)
        config = read_yaml(folder / "config.yml", "config")
    return config.get("seed")


def rank(rows: list[dict]) -> int:
    """The run to ship: the highest validation success rate, ties broken by mean return."""
    return max(range(len(rows)), key=lambda i: (rows[i]["success"], rows[i]["return_mean"]))


def select(runs: list[Path], episodes: int, dest: Path | None = None, model: str = "best") -> tuple[int, dict]:
    """The index of the run to ship among runs of one task, and the record of the choice:
    each run's best model on the validation set (the test protocol's cells, ``episodes`` per
    cell, on the validation seeds)."""
    from agents.evaluate import SB3Policy, one_torch_thread
    from agents.protocol import VALIDATION_SEED, validation_scores

    models, configs = zip(*(_candidate(r, dest if dest is not None else Path("/nonexistent"), model) for r in runs))
    tasks = {repr((c["env_id"], c.get("env_kwargs") or {}, c.get("algo", "ppo"))) for c in configs}
    if len(tasks) > 1:
        raise UsageError(
            f"runs: they were trained on different tasks or algorithms {sorted(tasks)}: ship picks "
            "among training seeds of one task"
        )
    one_torch_thread()
    rows = []
    for run, zip_path, config in zip(runs, models, configs):
        policy = SB3Policy(zip_path)
        score = validation_scores(policy, config["env_id"], policy.task, episodes)
        name = repo_relative(run)  # (no machine's folder in a committed agent)
        shown = (
            f"{name} (as shipped before this choice)" if dest is not None and run.resolve() == dest.resolve() else name
        )
        rows.append(
            {
                "run": shown,
                "seed": training_seed(config),
                "success": round(score["success"], 4),
                "return_mean": round(score["return"], 2),
                "episodes": score["episodes"],
            }
        )
        print(
            f"{run}: seed {rows[-1]['seed']}, validation success {100 * score['success']:.1f} %, "
            f"mean return {score['return']:.1f} over {score['episodes']} episodes"
        )
    best = rank(rows)
    record = {
        "rule": f"highest success rate of each run's {model} model on the validation set (the test protocol's "
        "cells on the validation seeds), ties broken by mean return",
        "validation_seeds_from": VALIDATION_SEED,
        "episodes_per_cell": episodes,
        "runs": rows,
        "shipped": rows[best]["run"],
    }
    return best, record


def repo_relative(path: Path, repo: Path = Path(__file__).resolve().parent.parent) -> str:
    """``path`` as the repository names it: relative to ``repo``, also where it lies behind a link
    at the repository's top (``runs`` may be one, to another disk, and the manifest's run folders
    are resolved through it), else as given."""
    path = Path(path)
    target = path.resolve()
    for base, name in [(repo, None)] + [(link.resolve(), link.name) for link in repo.iterdir() if link.is_symlink()]:
        if target.is_relative_to(base):
            rel = target.relative_to(base)
            return str(rel if name is None else Path(name) / rel)
    return str(path)


def ship(run, dest: Path, overwrite: bool = False, validation_episodes: int = 3, model: str = "best", source=None):
    """Ship ``run`` (or the best of several runs) to ``dest``. ``model``: which of a run's
    models ("best", "final"); ``source``: a callable giving, for the shipped run, what
    ``dest/source.yml`` records of where it came from (a manifest entry and its run hash)."""
    runs = [Path(r) for r in run] if isinstance(run, (list, tuple)) else [Path(run)]
    dest = Path(dest)
    if validation_episodes < 1:
        raise UsageError(f"--validation-episodes must be >= 1, got {validation_episodes}")
    for r in runs:
        _candidate(r, dest, model) if len(runs) > 1 else _checked(r, model)
    if shipped_model(dest) is not None and not overwrite:
        raise UsageError(f"{dest} already holds a shipped model: pass --overwrite to replace it")
    selection = None
    if len(runs) > 1:
        best, selection = select(runs, validation_episodes, dest, model)
        run = runs[best]
        if run.resolve() == dest.resolve():  # the agent already shipped there wins: it stays
            atomic_write_text(dest / "selection.yml", _yaml(selection))
            if source is not None:  # (the seeds it was chosen among have changed)
                atomic_write_text(dest / "source.yml", _yaml(source(run)))
            print(f"{dest} already holds the best of the runs: kept")
            return
    else:
        run = runs[0]
    config = read_yaml(run / "config.yml", "config")
    algo, env_id = config.get("algo", "ppo"), config["env_id"]
    (dest / algo / env_id).mkdir(parents=True, exist_ok=True)
    # Each file is copied whole or not at all, but a kill between two of them would leave one
    # run's model beside another's statistics: the marker, removed last, makes every loader
    # refuse the folder until a ship completes (agents.runs.resolve_policy_files).
    atomic_write_text(dest / SHIPPING_MARKER, f"shipping {run}\n")
    for src, dst in shipped_pairs(algo, env_id, run_files(run, model)):
        data = (run / src).read_bytes()
        if dst.endswith(".zip"):
            data = portable_model(data)
        atomic_write(dest / dst, lambda f: f.write(data))
    entry = {**config["hyperparams"], "n_timesteps": config["total_timesteps"], "n_envs": config["n_envs"]}
    write_zoo_files(
        dest / algo / env_id, env_id, entry, config.get("env_kwargs") or {}, config.get("seed", 0), "agents", algo=algo
    )
    if selection is not None:
        atomic_write_text(dest / "selection.yml", _yaml(selection))
    elif (dest / "selection.yml").exists():  # a choice among other runs no longer describes this agent
        (dest / "selection.yml").unlink()
    if source is not None:
        atomic_write_text(dest / "source.yml", _yaml(source(run)))
    elif (dest / "source.yml").exists():
        (dest / "source.yml").unlink()
    (dest / SHIPPING_MARKER).unlink()
    print(f"shipped {run} -> {dest}")


def ship_baseline(
    name: str,
    dest: Path,
    manifest: Path | None = None,
    overwrite: bool = False,
    validation_episodes: int = 3,
    seeds=None,
) -> None:
    """Ship a baseline of the manifest (agents/baselines.yml): the best of its trained seeds on
    the validation set, at the final model its protocol record measured; ``dest/source.yml``
    names the manifest, the entry, the seed, the run's hashes and the commit it trained at.
    ``seeds``: only those seeds compete (the others' records still stand on the pages); source.yml
    and the README name the seeds left out of the choice."""
    from agents.pipeline import manifest as pmanifest

    m = pmanifest.load_manifest(manifest or pmanifest.MANIFEST)
    b = next((x for x in m.baselines if x.name == name), None)
    if b is None or not b.trained:
        trained = [x.name for x in m.baselines if x.trained]
        raise UsageError(f"--baseline: {name!r} is not a trained baseline of {m.path} (those are {trained})")
    found = _candidates(m, name, Path(dest), seeds)
    if found is None:
        return
    jobs, runs = found
    source = _source_of(m, b, jobs, runs, seeds)
    ship(list(runs.values()), dest, overwrite, validation_episodes, model="final", source=source)
    from agents.reporting.agent_readme import manifest_readme

    readme = manifest_readme(dest)
    if readme is not None:  # (agents.baselines report renders it again from the same files)
        atomic_write_text(Path(dest) / "README.md", readme)


def _candidates(m, name: str, dest: Path, seeds):
    """The jobs of baseline ``name`` (``seeds``: those seeds) and their run folders, each checked to be
    here and to be the run its record measured (the agent already at ``dest`` competes for its seed);
    None when that agent is the only candidate (nothing to do). A missing or unlike run is a
    UsageError that says how to get it."""
    from agents.pipeline import jobs as pjobs
    from agents.pipeline import store as pstore

    jobs = [j for j in pjobs.jobs_of(m, [name], seeds) if j.baseline.name == name]  # (refuses a seed not the entry's)
    runs = {j: pstore.trained_run(j, m) for j in jobs}
    shipped = _shipped_from(dest, name, jobs, m)
    if shipped is not None and runs[shipped] is None:  # the agent already there competes for its seed
        runs[shipped] = dest
        if len(runs) == 1:
            print(f"{dest} already holds seed {shipped.seed}, the only candidate: kept")
            return None
    gone = [j.key for j, r in runs.items() if r is None and pstore.is_done(j, m)]
    if gone:
        raise UsageError(
            f"--baseline {name}: recorded, but their run folders (the models) are not here: {gone} "
            f"(python -m agents.baselines retrain --only {name} trains them again and checks each "
            "against its record)"
        )
    missing = [j.key for j, r in runs.items() if r is None]
    if missing:
        raise UsageError(
            f"--baseline {name}: not trained yet: {missing} (python -m agents.baselines run --only {name})"
        )
    unlike = {
        j.key: why
        for j, r in runs.items()
        if pstore.is_done(j, m) and r != dest and (why := pstore.run_differs_from_record(j, m, r))
    }
    if unlike:  # (a model its record does not describe would ship under that record's numbers)
        raise UsageError(
            f"--baseline {name}: "
            + "; ".join(f"{k}'s run folder is not the run its record measured: {w}" for k, w in unlike.items())
            + " (trained on another machine or with other versions? ship its run folder by path, or "
            "remove its record and rerun python -m agents.baselines run)"
        )
    return jobs, runs


def _source_of(m, b, jobs, runs: dict, seeds):
    """The function that gives the shipped run's source.yml: the manifest, the entry, the seed, the
    run's hashes, the commit it trained at and its record; with ``seeds``, the candidates and what
    is known of each seed left out of the choice."""
    from agents.pipeline import jobs as pjobs
    from agents.pipeline import store as pstore
    from agents.runs import repo_relative

    by_run = {r.resolve(): j for j, r in runs.items()}

    def left_out(j) -> str:
        """What this machine knows of a seed left out of the choice: is its model here, and was its
        record made with the package versions here (else a retrain cannot reproduce it)."""
        if not pstore.is_done(j, m):
            return "not trained yet"
        other = version_differences(read_yaml(j.results_dir(m) / "run.yml", "run.yml").get("versions") or {})
        folder = (
            "its model is here" if pstore.trained_run(j, m) is not None else "its run folder (the model) is not here"
        )
        return folder + (f"; its record was made with {', '.join(other)}" if other else "")

    def source(run: Path) -> dict:
        j = by_run[run.resolve()]
        meta = j.results_dir(m) / "run.yml"
        made = read_yaml(meta, "run.yml") if meta.is_file() else {}
        out = {
            "manifest": repo_relative(m.path),
            "baseline": b.name,
            "label": b.label,
            "seed": j.seed,
            "run_hash": j.hash,
            "train_hash": j.train_hash,
            "commit": made.get("commit"),
            "record": repo_relative(j.results_dir(m)),
        }
        if seeds is not None:  # (a choice among some of the entry's seeds says which, and what is known of the rest)
            out |= {
                "candidate_seeds": sorted(x.seed for x in jobs),
                "seeds_left_out": {
                    x.seed: left_out(x)
                    for x in pjobs.jobs_of(m, [b.name])
                    if x.baseline.name == b.name and x.seed not in seeds
                },
            }
        return out

    return source


def _shipped_from(dest: Path, name: str, jobs, m):
    """The job (of ``jobs``, the baseline ``name``'s) that the agent already shipped at ``dest``
    came from, when its ``source.yml`` names that run and its weights are the ones the run's
    record measured; else None. Such an agent stands in for its run folder, which a clone lacks."""
    from agents.pipeline import store as pstore

    model = shipped_model(dest)
    if model is None or not (dest / "source.yml").is_file():
        return None
    src = read_yaml(dest / "source.yml", "source.yml")
    job = next((j for j in jobs if src.get("baseline") == name and src.get("run_hash") == j.hash), None)
    if (
        job is None
        or not pstore.is_done(job, m)
        or pstore.model_differs_from_record(job, m, model, dest / "evaluations.npz")
    ):
        return None
    return job


def _yaml(data) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def main(argv=None):
    ap = ArgumentParser(prog="python -m agents.ship", description=__doc__.splitlines()[0])
    ap.add_argument(
        "run",
        type=Path,
        nargs="*",
        help="a train.py run folder, or several (training seeds of one task: "
        "the one with the best validation return ships; the destination itself may be one of them)",
    )
    ap.add_argument(
        "--baseline",
        default=None,
        metavar="NAME",
        help="instead of runs: a trained baseline of the manifest (its seeds' final models compete)",
    )
    ap.add_argument("--manifest", type=Path, default=None, help="with --baseline (default: agents/baselines.yml)")
    ap.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        metavar="SEED",
        help="with --baseline: only these of its seeds compete (default: all of them)",
    )
    ap.add_argument("dest", type=Path, help="agents/<name>")
    ap.add_argument("--overwrite", action="store_true", help="replace an agent already shipped there")
    ap.add_argument(
        "--validation-episodes",
        type=int,
        default=3,
        help="validation episodes per protocol cell that rank several runs (default: 3)",
    )
    a = ap.parse_args(argv)

    def go(_):
        if (a.baseline is None) == (not a.run):
            raise UsageError("give the runs to ship, or --baseline NAME (not both)")
        if a.baseline is not None:
            return ship_baseline(a.baseline, a.dest, a.manifest, a.overwrite, a.validation_episodes, a.seeds)
        if a.manifest is not None or a.seeds is not None:
            raise UsageError(f"{'--manifest' if a.manifest is not None else '--seeds'} applies to --baseline")
        return ship(a.run, a.dest, a.overwrite, a.validation_episodes)

    return run_cli("python -m agents.ship", go, None)


if __name__ == "__main__":
    main()
