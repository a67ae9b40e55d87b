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
run of the same seed it warm-starts from, ``eval_freq``, ``eval_episodes``, ``eval_set``: ``fixed`` for
the same episodes at every evaluation, ``checkpoint_freq``), or a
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
signal's number; SIGKILL leaves the periodic checkpoints only (and ends the pool's workers with it); SB3's checkpoints hold the weights, optimiser and statistics but not the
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
pages are rendered again. A kill leaves each record either the old or the new one. A run folder
that a plain ``retrain`` left because it did not reproduce its record is recorded anew from that
folder by ``retrain --replace`` (evaluated, not trained again); until then a warm start refuses it
as a parent: its child's record would name a parent run that the folder is not.

**Where it lives.** This command sits above both halves it drives: ``agents.pipeline`` runs
and records, ``agents.reporting`` renders pages from the records (and so imports the
pipeline's store). Inside either package it would close an import cycle between them, which
the suite's import-linter contract refuses; so it stays here, beside them.
"""

from __future__ import annotations

import sys
from pathlib import Path


from gimball_env.cli import console_entry
from agents.cli import ArgumentParser, UsageError, run as run_cli
from agents.pipeline.jobs import jobs_of
from agents.pipeline.manifest import REPO, load_manifest
from agents.reporting.pages import report
from agents.pipeline.scheduler import run
from agents.pipeline.store import is_done, trained_run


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
        return _list(m)
    if args.command == "report":
        differ = report(m, check=args.check)
        if args.check and differ:
            raise SystemExit(1)
        return differ
    return _run(m, args)


def _list(m) -> None:
    """Each run of the manifest and its state, one line each."""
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


def _run(m, args):
    """``run`` and ``retrain``: the arguments checked before anything runs, the runs, the summary
    (exit status 1 if any failed; 128 + the signal's number if stopped)."""
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.ray is not None and args.workers is not None:
        raise UsageError("--workers sizes the local pool; with --ray the cluster decides")
    jobs_of(m, args.only, args.seeds)  # (--only and --seeds checked before anything runs)
    retrain = args.command == "retrain"
    try:
        out = run(
            m,
            args.only,
            args.workers,
            args.ray,
            retrain=retrain,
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
    if not retrain or out["replaced"]:
        report(m)
    if retrain:
        summary = (
            f"{len(out['done'])} trained again and reproduced, "
            + (f"{len(out['replaced'])} recorded anew, " if args.replace else "")
            + f"{len(out['failed'])} failed or differ"
        )
    else:
        summary = f"{len(out['done'])} run, {len(out['skipped'])} already recorded, {len(out['failed'])} failed"
    print("baselines: " + summary + "".join(f"\n  failed: {k}: {e}" for k, e in out["failed"].items()))
    if out["failed"]:
        raise SystemExit(1)
    return out


cli = console_entry(main)  # the console script gimball-baselines (pyproject.toml)

if __name__ == "__main__":
    main()
