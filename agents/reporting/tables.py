"""The baselines' table on the held-out test protocol, from the records ``--protocol test --json`` wrote.

    python -m agents.evaluate --protocol test --policy RUN_A RUN_B RUN_C --episodes 5 --json a.json
    python -m agents.protocol_results "PPO, mu told=a.json" "model-based=b.json" --out page.md
    python -m agents.protocol_results --manifest benchmarks/results/protocol/manifest.yml --out page.md

A manifest (YAML) holds ``title``, ``intro`` and ``baselines``, a list of ``{label, record}``
with record paths relative to the manifest (``record`` may be a list: the runs of one baseline
evaluated apart, merged after checking they share the test set): the stored form of one document.

Each ``LABEL=FILE`` is one baseline: its task, test-set hash, every training run with its
steps, wall time and command, and one row per (curvature, mu, contact) bucket with the IQM
over runs and its 95 % two-level bootstrap interval (agents/protocol.py). Baselines on the
same test set (the same hash) are then compared bucket by bucket: success (and, where the task
has friction zones, success without sliding on them), time slipping (on the zones where the
task has them) and speed on tight bends. Nothing is run
here: every number comes from the records, which hold every episode.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from agents import protocol as pr
from agents.protocol import load_record
from gimball_env.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.files import atomic_write_text


def merge(records: list[dict], label: str) -> dict:
    """One record of the runs of several (each evaluated apart, e.g. a seed trained later): they
    must share the task, the episodes per bucket and the test set (its hash)."""
    if len({r.get("protocol", 1) for r in records}) > 1:  # written under both rules: each in v2's form
        records = [pr.as_v2(r) for r in records]
    first = records[0]
    for r in records[1:]:
        for key in ("env_id", "env_kwargs", "episodes", "test_set_sha256"):
            if r[key] != first[key]:
                raise UsageError(
                    f"baseline {label!r}: its records differ in {key} ({first[key]!r} and {r[key]!r}): "
                    "runs of one baseline must be evaluated on the same test set"
                )
    out = {**first, "runs": [run for r in records for run in r["runs"]], "cells": []}
    for cells in zip(*(r["cells"] for r in records)):
        c0 = cells[0]
        out["cells"].append({**c0, **{m: [row for c in cells for row in pr.cell_metric(c, m)] for m in pr.METRICS}})
    return out


def run_summary(record: dict, i: int) -> str:
    """Run ``i``'s own success rate over every episode of the test set, its speed on tight bends
    and (on tasks with friction zones) its share of time slipping on them."""
    import warnings

    cells = pr.cells_of(record)
    success = np.array([c.per_run["success"] for c in cells], float)  # (cells, runs, episodes): protocol v2
    v1 = np.array([c.per_run["success_v1"] for c in cells], float)
    bend = np.array([c.per_run["bend_speed"] for c in cells], float)
    zone = np.array([c.per_run["zone_slipping"] for c in cells], float)
    clean = pr.clean_success(v1, zone)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # (no tight bend reached, no zone met: NaN)
        b, z = np.nanmean(bend[:, i]), np.nanmean(zone[:, i])
    scored = np.isfinite(success[:, i]).all()
    return (
        (
            f"success {100 * success[:, i].mean():.0f} % of all episodes (protocol v2)"
            if scored
            else "not scored under protocol v2 (its record lacks the progress over the schedule)"
        )
        + f", {100 * v1[:, i].mean():.0f} % under v1"
        + (f" ({100 * clean[:, i].mean():.0f} % without sliding on the zones)" if math.isfinite(z) else "")
        + ", "
        + (f"{b:.3f} m/s on tight bends" if math.isfinite(b) else "no tight bend reached")
        + (
            f", slipping {100 * z:.0f} % of its time on friction zones (mean over the episodes that meet one)"
            if math.isfinite(z)
            else ""
        )
    )


def _runs_text(record: dict) -> list[str]:
    """One line per run: where it came from, and its own success rate and tight-bend speed over
    every episode of the test set (the spread between training seeds, before any aggregate)."""
    lines = []
    for i, r in enumerate(record["runs"]):
        own = run_summary(record, i)
        if "wall_seconds" in r:
            parent = r.get("trained_from")
            start = (
                f", warm-started from `{parent['model']}` (its {parent['timesteps']:,} steps not counted here)"
                if parent
                else ""
            )
            made = (
                f", commit {r['commit'][:7]}" + ("+dirty" if r["commit"].endswith("+dirty") else "")
                if r.get("commit")
                else ""
            )
            if r.get("resumed_from"):  # (train.py --resume seeds the resumed part's envs with the seed plus the steps)
                seed, took = (
                    f"resumed from `{r['resumed_from']}` (the resumed part's envs seeded {r.get('seed')}: the "
                    "run's seed plus its steps then)",
                    "steps, the resumed part in",
                )
            else:
                seed, took = f"seed {r.get('seed')}", "steps in"
            lines.append(
                f"- `{r['policy']}`: {seed}{made}, {r['timesteps']:,} {took} {r['wall_seconds']:.1f} s "
                f"({r.get('algo', 'ppo')}, --vec-env {r.get('vec_env')}{start}); {own}; `{r.get('command')}`"
            )
        else:
            made = (
                f", commit {r['commit'][:7]}" + ("+dirty" if r["commit"].endswith("+dirty") else "")
                if r.get("commit")
                else ""
            )
            lines.append(f"- `{r['policy']}` (not trained{made}); {own}")
    return lines


def compare(baselines: list[tuple[str, dict]], metric: str) -> list[str]:
    """One row per bucket, one column per baseline: ``metric``'s IQM [95 % CI]."""
    labels = [b[0] for b in baselines]
    cells = [{(c.curvature, c.friction, c.contact_model): c for c in pr.cells_of(r)} for _, r in baselines]
    lines = ["| curvature | μ | contact | " + " | ".join(labels) + " |", "|---|---|---|" + "---|" * len(labels)]
    for key in cells[0]:
        cname, fname, contact = key
        row = [pr.format_cell(cs[key].per_run[metric], metric) if key in cs else "–" for cs in cells]
        lines.append(f"| {cname} | {pr.FRICTION_BUCKETS[fname]:g} | {contact} | " + " | ".join(row) + " |")
    return lines


def pooled(record: dict, metric: str, curvature: str) -> np.ndarray:
    """(runs, episodes) of ``metric`` over every cell of a curvature bucket: its episodes at
    every mu and with both contacts taken together, per run."""
    return np.concatenate([c.per_run[metric] for c in pr.cells_of(record) if c.curvature == curvature], axis=1)


def by_curvature(baselines: list[tuple[str, dict]], zoned: bool) -> list[str]:
    """One row per baseline: per curvature bucket (pooled over mu and contact) its success
    rate (protocol v2, '–' where its records cannot be scored under it; then v1's), its share of time slipping (on the zones, where the task has them), and its speed
    on tight bends in the tight bucket: IQM over runs [95 % CI]."""
    curvatures = [c for c in pr.CURVATURE_BUCKETS if any(x["curvature"] == c for x in baselines[0][1]["cells"])]
    slip = "zone_slipping" if zoned else "slipping"
    head = (
        ["baseline", "runs"]
        + [f"success, {c}" for c in curvatures]
        + [f"v1 success, {c}" for c in curvatures]
        + ([f"v1 success without sliding, {c}" for c in curvatures] if zoned else [])
        + [("time slipping on zones, " if zoned else "time slipping, ") + c for c in curvatures]
        + (["speed on tight bends (m/s), tight"] if "tight" in curvatures else [])
    )
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, rec in baselines:
        row = [label, str(len(rec["runs"]))]
        row += [pr.format_cell(pooled(rec, "success", c), "success") for c in curvatures]
        row += [pr.format_cell(pooled(rec, "success_v1", c), "success_v1") for c in curvatures]
        row += [pr.format_cell(pooled(rec, "clean_success", c), "clean_success") for c in curvatures] if zoned else []
        row += [pr.format_cell(pooled(rec, slip, c), slip) for c in curvatures]
        row += [pr.format_cell(pooled(rec, "bend_speed", "tight"), "bend_speed")] if "tight" in curvatures else []
        lines.append("| " + " | ".join(row) + " |")
    return lines


def document(baselines: list[tuple[str, dict]], title: str, intro: list[str]) -> str:
    out = [f"# {title}", "", *intro, ""]
    groups: dict[str, list] = {}
    for label, rec in baselines:
        groups.setdefault(rec["test_set_sha256"], []).append((label, rec))
    for label, rec in baselines:
        n = len(rec["runs"])
        out += [
            f"## {label}",
            "",
            f"`{rec['env_id']}` {rec['env_kwargs'] or ''}: {n} run(s) × {rec['episodes']} "
            f"episodes per bucket, test set sha256 `{rec['test_set_sha256'][:16]}`.",
            "",
            *_runs_text(rec),
            "",
            pr.format_protocol(pr.cells_of(rec)),
            "",
        ]
    for sha, group in groups.items():
        if len(group) < 2:
            continue
        zoned = any(np.isfinite(np.array(c["zone_slipping"], float)).any() for _, r in group for c in r["cells"])
        names = ", ".join(g[0] for g in group)
        out += [
            f"## Bucket by bucket on one test set (`{sha[:16]}`): {names}",
            "",
            "### By curvature bucket, its μ and contact cells pooled: IQM over runs [95 % CI]",
            "",
            *by_curvature(group, zoned),
            "",
        ]
        shown = (("success", "success rate"),) + (
            (
                (
                    "clean_success",
                    "success without sliding on the zones "
                    f"(at most {100 * pr.CLEAN_ZONE_SLIPPING:.0f} % of the time on them)",
                ),
            )
            if zoned
            else ()
        )
        for metric, what in (
            *shown,
            (
                "zone_slipping" if zoned else "slipping",
                "time slipping on the friction zones" if zoned else "time slipping",
            ),
            ("bend_speed", "speed on tight bends (m/s)"),
            ("cross_track", "mean cross-track (cm)"),
        ):
            if metric in pr.METRICS and not any(
                np.isfinite(np.array(c[metric], float)).any() for _, r in group for c in r["cells"]
            ):
                continue  # (e.g. no tight bend on the default task's paths: a column of dashes says nothing)
            out += [f"### {what}: IQM over runs [95 % CI]", "", *compare(group, metric), ""]
    return "\n".join(out) + "\n"


def manifest_baselines(path: Path) -> tuple[dict, list[tuple[str, dict]]]:
    """A manifest and its baselines, (label, record) each, a baseline's records merged."""
    from agents.runs import read_yaml

    m = read_yaml(path, "--manifest")
    baselines = []
    try:
        for b in m["baselines"]:
            files = b["record"] if isinstance(b["record"], list) else [b["record"]]
            recs = [load_record(f"{b['label']}={Path(path).parent / f}")[1] for f in files]
            baselines.append((b["label"], merge(recs, b["label"]) if len(recs) > 1 else recs[0]))
    except (KeyError, TypeError):
        raise UsageError(
            f"--manifest: {path} needs baselines: a list of {{label, record}} (record: a file or a list of files)"
        ) from None
    return m, baselines


def render_manifest(path: Path) -> str:
    """The document a manifest describes."""
    m, baselines = manifest_baselines(path)
    intro = m.get("intro") or ""
    return document(baselines, m.get("title") or "Baselines on the held-out test protocol", [intro] if intro else [])


def rescore(paths: list[Path]) -> list[str]:
    """Rescore protocol v1 records in place (write, then rename): every file is read and checked
    before any is written."""
    records = []
    for p in paths:
        try:
            records.append(load_record(f"{p}={p}")[1])
        except UsageError as e:
            raise UsageError(f"--rescore: {str(e).split(': ', 1)[1]}") from None
    done = []
    for path, record in zip(paths, records):
        try:
            new = pr.rescore_record(record)
        except ValueError as e:
            raise UsageError(f"--rescore: {path}: {e}") from None
        if new is record:
            why = (
                "already has protocol v2's inputs"
                if record.get("protocol", 1) >= 2 or "rescored" in record
                else "lacks the progress over the schedule: it cannot be scored under protocol v2"
            )
            print(f"{path}: unchanged ({why})")
            continue
        atomic_write_text(path, json.dumps(new, indent=1) + "\n")
        print(f"{path}: reference_progress added (protocol v2 can score it)")
        done.append(str(path))
    return done


def main(argv=None):
    return run_cli("python -m agents.protocol_results", _main, argv)


def _main(argv=None):
    ap = ArgumentParser(prog="python -m agents.protocol_results", description=__doc__.splitlines()[0])
    ap.add_argument("baselines", nargs="*", metavar="LABEL=FILE.json", help="a protocol record per baseline")
    ap.add_argument("--manifest", type=Path, default=None, help="a YAML manifest instead (title, intro, baselines)")
    ap.add_argument("--out", type=Path, default=None, help="the markdown file to write")
    ap.add_argument(
        "--rescore",
        type=Path,
        nargs="+",
        default=None,
        metavar="FILE.json",
        help="add protocol v2's input (reference_progress) to protocol v1 records, in place, from their "
        "stored progress and each episode's reference distance (agents.protocol.rescore_record)",
    )
    ap.add_argument("--title", default="Baselines on the held-out test protocol")
    ap.add_argument("--intro", default="", help="a paragraph under the title (how the records were made)")
    args = ap.parse_args(argv)
    if args.rescore is not None:
        if args.baselines or args.manifest is not None or args.out is not None:
            raise UsageError("--rescore takes record files only (no baselines, --manifest or --out)")
        return rescore(args.rescore)
    if args.out is None:
        raise UsageError("--out is required (the markdown file to write)")
    if (args.manifest is None) == (not args.baselines):
        raise UsageError("give either LABEL=FILE.json baselines or --manifest, not both or neither")
    if args.manifest is not None:
        text = render_manifest(args.manifest)
    else:
        baselines = [load_record(s) for s in args.baselines]
        text = document(baselines, args.title, [args.intro] if args.intro else [])
    atomic_write_text(args.out, text)
    print(f"wrote {args.out}")
    return text


if __name__ == "__main__":
    main()
