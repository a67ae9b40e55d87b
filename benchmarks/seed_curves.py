"""Learning curves of a task's baselines over their training seeds, against steps and against wall time.

    python benchmarks/seed_curves.py --group "blind MLP" RUN [RUN ...] [--group LABEL RUN ...] --out FIG.png [--title TEXT]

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
    import warnings

    from agents.protocol import iqm
    from gimball_env.files import atomic_write

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--group", nargs="+", action="append", required=True, metavar=("LABEL", "RUN"),
                    help="a baseline's label and its run folders")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--title", default="")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for g, (label, *runs) in enumerate(args.group):
        if not runs:
            ap.error(f"--group {label}: no run folders")
        color = f"C{g}"
        curves = [run_curve(Path(r)) for r in runs]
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
    fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    atomic_write(args.out, lambda fh: fig.savefig(fh, format="png", dpi=110))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
