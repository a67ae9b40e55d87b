"""The README of an agent shipped from the baselines manifest, rendered from committed files alone.

``agents.ship --baseline`` writes it when it ships; ``python -m agents.baselines report`` renders
it again with the pages (and the committed-pages test compares it). It reads the agent's
``source.yml`` (the manifest entry, seed and run hash it came from), its config, training summary
and ``selection.yml``, and the run's committed protocol records: nothing that lives only in a run
folder.
"""

from __future__ import annotations

from pathlib import Path

from agents.runs import read_yaml, shipped_model


def manifest_readme(dest: Path, repo: Path | None = None) -> str | None:
    """The README of an agent shipped from a manifest entry (``dest/source.yml``), rendered from
    committed files alone: where it came from (entry, seed, run hash, commit), the command that
    trained it, how its seed was picked (selection.yml), and what the held-out protocol measured
    of this run (its committed records: per curvature bucket, μ and contact pooled; one table
    per test robot set it was evaluated on). None for an agent shipped otherwise."""
    repo = Path(repo) if repo is not None else Path(__file__).resolve().parents[2]
    dest = Path(dest)
    if not (dest / "source.yml").is_file():
        return None
    src = read_yaml(dest / "source.yml", "source.yml")
    name = dest.name
    record_dir = repo / src["record"]
    sets = [
        (robots, record_dir / pr_file)
        for robots, pr_file in (("nominal", "protocol.json"), ("perturbed", "protocol_perturbed.json"))
    ]
    lines = _origin(dest, src) + _selection(dest, src) + _measured(sets)
    lines += [
        "",
        f"Evaluate: `python -m agents.evaluate --protocol test --policy agents/{name}`"
        + (" (add `--robots perturbed` for robots it never saw)" if sets[1][1].is_file() else "")
        + ".",
        "",
        "Loading executes pickled code: load only files you trust.",
        "",
    ]
    return "\n".join(lines)


def _origin(dest: Path, src: dict) -> list[str]:
    """The README's head: what the agent is, where it comes from, how it was trained and rebuilt."""
    cfg = read_yaml(dest / "config.yml", "config.yml")
    summary = (
        read_yaml(dest / "train_summary.yml", "train_summary.yml") if (dest / "train_summary.yml").is_file() else {}
    )
    algo, env_id, name = cfg.get("algo", "ppo"), cfg["env_id"], dest.name
    kind = {"ppo": "PPO", "ppo_lstm": "Recurrent PPO (LSTM)"}.get(algo, algo)
    stack = (cfg.get("hyperparams") or {}).get("frame_stack")
    kind += f" with {stack} stacked observations" if stack else ""
    kwargs = cfg.get("env_kwargs") or {}
    lines = [
        f"# {name}",
        "",
        f"{kind} policy for `{env_id}`" + (f" with env kwargs `{kwargs}`" if kwargs else "") + ": "
        f"`{algo}/{env_id}.zip` with its VecNormalize statistics `{algo}/{env_id}/vecnormalize.pkl`, laid out "
        f"as the rl-zoo's (`python -m rl_zoo3.enjoy --algo {algo} --env {env_id} --gym-packages gimball_env -f "
        f'agents/{name}` plays it; `agents.load_agent("{name}")` loads it with its task).',
        "",
        f"**Where it comes from.** The manifest `{src['manifest']}`, entry `{src['baseline']}` "
        f'("{src["label"]}"), seed {src["seed"]}: run `{str(src["run_hash"])[:12]}`, trained at commit '
        f"`{str(src.get('commit') or 'unknown')[:7]}`; its committed record and small artefacts are in "
        f"`{src['record']}`. It is that run's final model, the one its protocol record measured.",
    ]
    if summary:
        lines += [
            "",
            f"Trained with `{cfg.get('command', 'train.py')}`: {summary.get('timesteps')} steps in "
            f"{summary.get('wall_seconds', 0) / 60:.1f} min of wall time on this project's 2 CPU cores, "
            f"shared with the other runs of its build.",
        ]
    chosen = src.get("candidate_seeds")
    among = f" --seeds {' '.join(map(str, chosen))}" if chosen else ""
    lines += [
        "",
        f"Rebuild: `python -m agents.baselines run --only {src['baseline']}` (a clone, whose records are "
        f"there: `python -m agents.baselines retrain --only {src['baseline']}{among}`), then "
        f"`python -m agents.ship --baseline {src['baseline']} agents/{name}{among} --overwrite`.",
    ]
    if src.get("seeds_left_out"):
        left = src["seeds_left_out"]
        lines += [
            "",
            f"**Only seed{'s' if len(chosen) > 1 else ''} {', '.join(map(str, chosen))} of the entry "
            f"competed** (`--seeds`)"
            + (": with one candidate there was no choice to make" if len(chosen) == 1 else "")
            + ". Left out of the choice, when it shipped "
            f"({'their records' if len(left) > 1 else 'its record'} still on the ladder and the protocol page):",
        ]
        lines += [""] + [f"- seed {k}: {why}" for k, why in left.items()]
    return lines


def _selection(dest: Path, src: dict) -> list[str]:
    """Which seed ships and why (the agent's selection.yml), if it was chosen among seeds."""
    if not (dest / "selection.yml").is_file():
        return []
    sel = read_yaml(dest / "selection.yml", "selection.yml")
    lines = [
        "",
        f"**Which seed ships.** {sel['rule'][0].upper()}{sel['rule'][1:]} "
        f"({sel['episodes_per_cell']} episodes per cell, seeds from {sel['validation_seeds_from']}):",
        "",
        "| seed | validation success | mean return | episodes |",
        "|---|---|---|---|",
    ]
    for r in sel["runs"]:
        mark = " (shipped)" if r["run"] == sel["shipped"] else ""
        lines.append(
            f"| {r.get('seed')}{mark} | {100 * r['success']:.1f} % | {r['return_mean']:.1f} | {r['episodes']} |"
        )
    return lines


def _measured(sets) -> list[str]:
    """What the held-out protocol measured of the run (its committed records ``sets``: (robots, path)),
    a table per curvature bucket, μ and contact pooled, per test robot set."""
    import json

    import numpy as np

    from agents import protocol as pr

    tables = []
    for robots, path in sets:
        if not path.is_file():
            continue
        rec = json.loads(path.read_text())
        head = (
            f"Test robots: **{robots}** (protocol v{rec['protocol']}, test set `{rec['test_set_sha256'][:16]}`, "
            f"{rec['episodes']} episodes per cell):"
        )
        rows = [
            "| curvature | episodes | success | cross-track (cm) | time slipping | reference distance covered |",
            "|---|---|---|---|---|---|",
        ]
        for bucket in pr.CURVATURE_BUCKETS:
            cells = [c for c in rec["cells"] if c["curvature"] == bucket]
            if not cells:
                continue
            get = lambda k: np.array([c[k][0] for c in cells], float).ravel()  # noqa: E731  (this run: index 0)
            succ, ct, slip, ref = get("success"), get("cross_track"), get("slipping"), get("reference_progress")
            ok = lambda x: x[np.isfinite(x)]  # noqa: E731
            rows.append(
                f"| {bucket} | {succ.size} | {100 * ok(succ).mean():.0f} % | {100 * ok(ct).mean():.1f} | "
                f"{100 * ok(slip).mean():.1f} % | {100 * ok(ref).mean():.0f} % |"
                if ok(succ).size
                else f"| {bucket} | {succ.size} | – | – | – | – |"
            )
        tables += ["", head, "", *rows]
    if not tables:
        return []
    lines = [
        "",
        "**What the held-out test protocol measured of this run** (docs/protocol.md; every cell and "
        "the other seeds: `benchmarks/results/baselines/RESULTS.md`):",
        *tables,
    ]
    never = all(
        not np.nansum(np.array(c["success"], float))
        for _, p in sets
        if p.is_file()
        for c in json.loads(p.read_text())["cells"]
    )
    if never:
        lines += [
            "",
            "**It completes no episode of the test set**: it is shipped as a measured negative result, "
            "not as a policy that does the task.",
        ]
    return lines


def manifest_agents(manifest: Path, root: Path | None = None) -> list[Path]:
    """The shipped agents (``root``: agents/) whose source.yml names ``manifest``."""
    root = Path(root) if root is not None else Path(__file__).resolve().parents[1]
    repo = root.parent
    out = []
    for d in sorted(root.glob("ppo_*")):
        if (d / "source.yml").is_file() and shipped_model(d) is not None:
            if (repo / read_yaml(d / "source.yml", "source.yml")["manifest"]).resolve() == Path(manifest).resolve():
                out.append(d)
    return out
