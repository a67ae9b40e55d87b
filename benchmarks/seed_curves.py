"""Learning curves of a task's baselines over their training seeds, against steps and against wall time.

    python benchmarks/seed_curves.py --group "blind MLP" RUN [RUN ...] [--group LABEL RUN ...] --out FIG.png [--title TEXT]
    python benchmarks/seed_curves.py --replot FIG.json [--group LABEL RUN ...] --out FIG.png

The curves drawn are also written to ``FIG.json`` (beside the figure: every run's steps,
returns and wall minutes, by group), because run folders are not part of the repository:
``--replot`` redraws a figure from that file alone, and ``--group`` adds runs to it (a
seed trained later), writing the new figure's data beside it.

Each RUN is a train.py run folder (``<log-dir>/<algo>/<env-id>_<n>``) or a shipped agent
(``agents/<name>``). From its EvalCallback record (``eval/evaluations.npz``, or a shipped
agent's ``evaluations.npz``: the mean return of its deterministic evaluation episodes at
each evaluation) and the wall time at which TensorBoard logged each evaluation (``tb/``,
``eval/mean_reward``), one figure: the mean evaluation return against training steps and
against wall minutes, a thin line per run and each group's interquartile mean (over its
runs) in bold. A run without TensorBoard logs (a shipped agent keeps none) has no wall-time
curve; its group's wall-time IQM is over the runs that have one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run_curve(run: Path):
    """(steps, mean return, wall minutes since the first event; NaN without tb/) of a run's evaluations."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    npz = run / "eval" / "evaluations.npz"
    d = np.load(npz if npz.exists() else run / "evaluations.npz")
    steps, ret = d["timesteps"], d["results"].mean(axis=1)
    events, start = [], None
    for tb in sorted((run / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(tb.parent))
        acc.Reload()
        if "eval/mean_reward" in acc.Tags()["scalars"]:
            events += acc.Scalars("eval/mean_reward")
            start = min(e.wall_time for t in acc.Tags()["scalars"] for e in acc.Scalars(t))
    wall = {e.step: (e.wall_time - start) / 60.0 for e in events}
    minutes = np.array([wall.get(int(s), np.nan) for s in steps])
    return steps, ret, minutes


def main(argv=None):
    import json
    import warnings

    from agents.protocol import iqm
    from gimball_env.files import atomic_write, atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--group",
        nargs="+",
        action="append",
        default=[],
        metavar=("LABEL", "RUN"),
        help="a baseline's label and its run folders (runs of a label already in --replot's data join it)",
    )
    ap.add_argument("--replot", type=Path, default=None, help="a figure's data file (FIG.json) to start from")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--title", default=None, help="(default: --replot's title, else none)")
    args = ap.parse_args(argv)
    data = {"title": "", "groups": []}
    if args.replot is not None:
        try:
            data = json.loads(args.replot.read_text())
            assert isinstance(data["groups"], list)
        except (OSError, ValueError, KeyError, TypeError, AssertionError) as e:
            ap.error(f"--replot: {args.replot} is not a figure's data file ({e})")
    if not args.group and not data["groups"]:
        ap.error("give --group LABEL RUN ... or --replot FIG.json")
    for label, *runs in args.group:
        if not runs:
            ap.error(f"--group {label}: no run folders")
        group = next((g for g in data["groups"] if g["label"] == label), None)
        if group is None:
            group = {"label": label, "runs": []}
            data["groups"].append(group)
        for r in runs:
            if any(x["run"] == r for x in group["runs"]):
                ap.error(f"--group {label}: {r} is already in its curves")
            steps, ret, minutes = run_curve(Path(r))
            group["runs"].append(
                {
                    "run": r,
                    "steps": steps.tolist(),
                    "returns": ret.tolist(),
                    "minutes": [None if not np.isfinite(m) else float(m) for m in minutes],
                }
            )
    if args.title is not None:
        data["title"] = args.title
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for g, group in enumerate(data["groups"]):
        label, color = group["label"], f"C{g}"
        curves = [
            (
                np.array(r["steps"]),
                np.array(r["returns"], float),
                np.array([np.nan if m is None else m for m in r["minutes"]], float),
            )
            for r in group["runs"]
        ]
        for steps, ret, minutes in curves:
            a.plot(steps, ret, lw=0.7, alpha=0.45, color=color)
            b.plot(minutes, ret, lw=0.7, alpha=0.45, color=color)
        n = min(len(c[0]) for c in curves)
        mid = np.array([iqm([c[1][i] for c in curves]) for i in range(n)])
        a.plot(curves[0][0][:n], mid, color=color, lw=2.2, label=f"{label}: IQM of {len(curves)} run(s)")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # (runs without a wall-time record)
            wall = np.nanmean([c[2][:n] for c in curves], axis=0)
        b.plot(wall, mid, color=color, lw=2.2)
    a.set_xlabel("training steps")
    b.set_xlabel("wall time (min; 2 cores)")
    a.set_ylabel("mean evaluation return")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    a.legend(fontsize=8)
    fig.suptitle(data["title"], fontsize=10)
    fig.tight_layout()
    atomic_write(args.out, lambda fh: fig.savefig(fh, format="png", dpi=110))
    atomic_write_text(args.out.with_suffix(".json"), json.dumps(data, indent=0))
    print(f"wrote {args.out} and {args.out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
