"""Evaluate every shipped policy and the baselines; write agents/RESULTS.json, the learning curves and the
results page's part for them (benchmarks/results/baselines/RESULTS.md, the one results page).

    python -m agents.report [--episodes 10]

For each shipped policy (agents/ppo_*/) on the task it was trained for (its
config.yml: target speed, curvature bound, friction observation), the
model-based, zero-action and random baselines on the default task, and the
model-based one also on each shipped policy's task: held-out seeds (1000...),
random paths, mu in {0.05, 0.1, 0.2, 0.5, 1.0}, both contact models.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import yaml

from agents.runs import shipped_model
from agents.evaluate import TIGHT_BEND_ACCEL, format_table, make_policy, run_episodes, task_kwargs
from agents.reporting.pages import trained_line
from gimball_env.cli import ArgumentParser, UsageError, check_kwargs, run as run_cli
from gimball_env.files import atomic_write, atomic_write_text
from gimball_env.params import GRAVITY

AGENTS = Path(__file__).resolve().parents[1]  # agents/
PROTOCOL_MANIFEST = AGENTS.parent / "benchmarks" / "results" / "protocol" / "manifest.yml"
FRICTIONS = (0.05, 0.1, 0.2, 0.5, 1.0)
CONTACTS = ("point", "patch")


def still_command(label: str) -> str:
    return f"MUJOCO_GL=egl gimball-enjoy {label} --still agents/{label}/still.png --size 480 360"


def still_section(label: str) -> str:
    """The agent README's picture: the middle frame of its own episode on held-out path 1000."""
    if not (AGENTS / label / "still.png").exists():
        return ""
    return (
        f"![{label} on held-out path 1000](still.png)\n\n*The middle frame of its episode on held-out path "
        f"1000, in its own task: `{still_command(label)}` (add `--video {label}.mp4` for the whole "
        "episode).*\n\n"
    )


def reproduce_command(cfg: dict) -> str:
    """The run's command with its total steps made explicit: a command that relied on the
    YAML's n_timesteps trains another length once that default changes."""
    cmd = cfg["command"]
    if "--timesteps" in cmd.split() or not cmd.startswith("python train.py"):
        return cmd
    return cmd.replace("python train.py", f"python train.py --timesteps {int(cfg['total_timesteps'])}", 1)


def _runs_by_agent(manifest: Path) -> dict[str, list[tuple[str, dict, int]]]:
    """agents/<label> -> (baseline label, merged record, run index) of each of its runs in the
    held-out protocol's records (the manifest's records read once)."""
    from agents.reporting.tables import manifest_baselines

    if not Path(manifest).exists():
        return {}
    runs: dict[str, list[tuple[str, dict, int]]] = {}
    for baseline, rec in manifest_baselines(manifest)[1]:
        for i, run in enumerate(rec["runs"]):
            parts = Path(run["policy"]).parts
            if len(parts) >= 2 and parts[0] == "agents":
                runs.setdefault(parts[1], []).append((baseline, rec, i))
    return runs


def protocol_runs(label: str, manifest: Path = PROTOCOL_MANIFEST) -> list[tuple[str, dict, int]]:
    """(baseline label, merged record, run index) of every run of agents/<label> in the held-out
    protocol's records (benchmarks/results/protocol/manifest.yml: the results page's earlier records)."""
    return _runs_by_agent(manifest).get(label, [])


def _completes_none(runs: list[tuple[str, dict, int]]) -> bool:
    return bool(runs) and not any(np.nansum(c["success"][i]) for _, rec, i in runs for c in rec["cells"])


def never_succeeds(label: str, manifest: Path = PROTOCOL_MANIFEST) -> bool:
    """Whether agents/<label> was evaluated on the protocol and completed no episode of any test set."""
    return _completes_none(protocol_runs(label, manifest))


def never_succeeding(manifest: Path = PROTOCOL_MANIFEST) -> set[str]:
    """The labels of which ``never_succeeds`` holds, the records read once for all of them."""
    return {label for label, runs in _runs_by_agent(manifest).items() if _completes_none(runs)}


def protocol_section(label: str, manifest: Path = PROTOCOL_MANIFEST) -> str:
    """What the held-out protocol measured of agents/<label>: one line per test set it was
    evaluated on; and, where it succeeds in no episode, that it does not do the task."""
    from agents.reporting.tables import run_summary

    runs, lines = protocol_runs(label, manifest), []
    for baseline, rec, i in runs:
        task = f"{rec['env_id']} {rec['env_kwargs']}" if rec["env_kwargs"] else rec["env_id"]
        lines.append(
            f'- {task} (test set `{rec["test_set_sha256"][:16]}`, baseline "{baseline}", '
            f"{len(rec['runs'])} run(s)): this policy's {run_summary(rec, i)}."
        )
    if not lines:
        return ""
    text = (
        "On the held-out test protocol (every bucket on the results page, `benchmarks/results/baselines/RESULTS.md`, defined in "
        "`docs/protocol.md`):\n\n" + "\n".join(lines) + "\n\n"
    )
    if _completes_none(runs):
        text += (
            "**It completes no episode of the test set**: it is shipped as a measured negative result "
            "(`docs/baselines.md` says what it shows), not as a policy that does the task.\n\n"
        )
    return text


def shipped(root: Path = AGENTS) -> list[Path]:
    return sorted(p for p in Path(root).glob("ppo_*") if shipped_model(p) is not None)


def learning_curves(out: Path, root: Path = AGENTS):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for p in shipped(root):
        d = np.load(p / "evaluations.npz")
        r = d["results"].mean(axis=1)
        ax.plot(d["timesteps"], r, label=p.name)
    ax.set_xlabel("training steps")
    ax.set_ylabel("mean eval return (5 episodes)")
    ax.set_title(
        "PPO on GimBall-v0: EvalCallback during training\n(each run's own task and weights: the ppo_robust ones run at 1 m/s with slip_weight 30)",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    atomic_write(out, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)


def slow_down_figure(out: Path, seed: int = 1000, root: Path = AGENTS):
    """ppo_robust's speed along one held-out path at three frictions, beside
    ppo_robust_blind's at the lowest, with the tight bends shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.8))
    runs = [("ppo_robust", mu, "-") for mu in (1.0, 0.2, 0.05)] + [("ppo_robust_blind", 0.05, ":")]
    for name, mu, style in runs:
        policy = make_policy(str(Path(root) / name))
        _, (ep,) = run_episodes(policy, {**policy.task, "friction": mu}, 1, seed, traces=True)
        s, v = np.array(ep["progress"]), np.array(ep["speed"])
        ax.plot(s, v, style, lw=1.3, label=f"{name}, μ = {mu:g}")
    v_t = policy.task["target_speed"]
    tight = v_t**2 * np.abs(np.array(ep["path_curvature"])) > TIGHT_BEND_ACCEL
    ax.fill_between(
        s,
        0,
        1,
        where=tight,
        transform=ax.get_xaxis_transform(),
        color="0.85",
        lw=0,
        label=f"bends needing > {TIGHT_BEND_ACCEL / GRAVITY:g} g at {v_t:g} m/s",
    )
    ax.set_xlabel("distance along the path (m)")
    ax.set_ylabel("speed (m/s)")
    ax.set_ylim(0, 1.1 * v_t)
    ax.set_title(f"Held-out random path (seed {seed}), point contact, target {v_t:g} m/s", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    atomic_write(out, lambda fh: fig.savefig(fh, format="png", dpi=110))
    plt.close(fig)


def main(argv=None):
    return run_cli("python -m agents.report", _main, argv)


def _parser() -> ArgumentParser:
    ap = ArgumentParser(
        prog="python -m agents.report",
        description=__doc__.splitlines()[0],
    )
    ap.add_argument("--episodes", type=int, default=10, help="held-out episodes per (contact, mu) cell")
    ap.add_argument(
        "--out",
        type=Path,
        default=AGENTS / "RESULTS.json",
        help="the measured rows (JSON); the checkout's one results page (benchmarks/results/baselines/RESULTS.md) "
        "is rendered from the default one",
    )
    ap.add_argument(
        "--agents",
        type=Path,
        default=AGENTS,
        help="folder of the shipped agents (ppo_*/); their README.md and the figures are written there",
    )
    ap.add_argument("--friction", type=float, nargs="+", default=list(FRICTIONS), help="floor friction coefficients mu")
    ap.add_argument("--contact", nargs="+", default=list(CONTACTS), choices=list(CONTACTS), help="contact models")
    return ap


def _main(argv=None):
    args = _parser().parse_args(argv)
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if not args.agents.is_dir():
        raise UsageError(f"--agents: {args.agents} is not a folder")
    for mu in args.friction:
        check_kwargs({"friction": mu}, "--friction")
    root = args.agents
    data = {}
    for name, env_id, task in _entries(root):
        policy = make_policy(name)
        rows = [
            run_episodes(policy, {"contact_model": c, "friction": mu, **task}, args.episodes, env_id=env_id)[0]
            for c in args.contact
            for mu in args.friction
        ]
        label = Path(name).name if Path(name).is_dir() else _label(name, env_id, task)
        if Path(name).is_dir() and not (Path(name) / "source.yml").is_file():
            # (an agent shipped from the manifest has its README from its records: agents.baselines report)
            cfg = yaml.safe_load((Path(name) / "config.yml").read_text())
            _write_readme(Path(name), label, cfg, trained_line(Path(name)), rows, args.episodes)
        data[label] = {"task": task, "rows": [asdict(r) for r in rows]}
        print(f"## {label}\n\n{format_table(rows)}\n", flush=True)
    if shipped(root):
        learning_curves(root / "learning_curves.png", root)
    if {"ppo_robust", "ppo_robust_blind"} <= {p.name for p in shipped(root)}:
        slow_down_figure(root / "slow_down.png", root=root)
    atomic_write_text(args.out, json.dumps(data, indent=1))
    print(f"wrote {args.out}")
    _render_the_page(args.out)


def _label(name: str, env_id: str, task: dict) -> str:
    return name + (f" ({env_id})" if env_id != "GimBall-v0" else "") + (f" (task: {task})" if task else "")


def _render_the_page(results: Path) -> None:
    """Render the one results page when ``results`` is the one the checkout's manifest folds in."""
    from agents.pipeline.manifest import MANIFEST, load_manifest
    from agents.reporting.pages import report

    if not MANIFEST.is_file():
        print("no checkout manifest here (an installed package): the results page is not rendered")
        return
    m = load_manifest(MANIFEST)
    if m.held_out is not None and m.held_out == Path(results).resolve():
        report(m)
    else:
        print(f"{results} is not what {MANIFEST} folds into its page: no page rendered")


def _entries(root: Path) -> list:
    """(policy, env id, task kwargs) to evaluate: each shipped agent on its own task, the baselines on
    the default task, and the model-based one also on each shipped policy's own task."""
    entries = [
        (str(p), yaml.safe_load((p / "config.yml").read_text()).get("env_id", "GimBall-v0"), task_kwargs(p))
        for p in shipped(root)
    ]
    entries += [("model-based", "GimBall-v0", {}), ("zero", "GimBall-v0", {}), ("random", "GimBall-v0", {})]
    tasks = {(e, tuple(sorted((k, v) for k, v in t.items() if k != "observe_friction"))) for _, e, t in entries}
    for env_id, t in sorted(tasks):
        if t or env_id != "GimBall-v0":  # the model-based controller reads mu itself: observe_friction is moot
            entries.append(("model-based", env_id, dict(t)))
    return entries


def _write_readme(folder: Path, label: str, cfg: dict, extra: str, rows, episodes: int) -> None:
    """The README of an agent shipped by path (not from the manifest): what it is, how to reproduce and
    evaluate it, its protocol records and this evaluation's table."""
    algo, env_id = cfg.get("algo", "ppo"), cfg["env_id"]
    kind = {"ppo": "PPO", "ppo_lstm": "Recurrent PPO (LSTM)"}[algo]
    stack = (cfg.get("hyperparams") or {}).get("frame_stack")
    kind += f" with {stack} stacked observations" if stack else ""
    atomic_write_text(
        folder / "README.md",
        f"# {label}\n\n{kind} policy for {env_id}: `{algo}/{env_id}.zip` with its VecNormalize statistics "
        f"`{algo}/{env_id}/vecnormalize.pkl`, laid out as the rl-zoo's (`python -m rl_zoo3.enjoy --algo {algo} "
        f"--env {env_id} --gym-packages gimball_env -f agents/{label}` plays it); hyperparameters and env "
        f"kwargs in `config.yml` "
        f"(from `{cfg['hyperparams_file'].split('/')[-1]}`, zoo format), evaluation history in "
        f"`evaluations.npz`.{extra}\n\nReproduce: `{reproduce_command(cfg)}`, then "
        f"`python -m agents.ship runs/.../{env_id}_1 agents/{label}`.\n\nEvaluate: "
        f"`python -m agents.evaluate --policy agents/{label} --friction 0.05 0.1 0.2 0.5 1.0 --contact point patch`"
        f"\n\n{protocol_section(label)}"
        f"Evaluation ({episodes} held-out seeds each, `python -m agents.report`):\n\n{format_table(rows)}\n\n"
        f"{still_section(label)}Loading executes pickled code: load only files you trust.\n",
    )


if __name__ == "__main__":
    main()
