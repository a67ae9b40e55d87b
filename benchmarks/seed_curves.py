"""Learning curves of the runs of one task (training seeds), against steps and against wall time.

    python benchmarks/seed_curves.py RUN [RUN ...] --out FIG.png [--title TEXT]

Each RUN is a train.py run folder (``<log-dir>/ppo/<env-id>_<n>``). From its
EvalCallback record (``eval/evaluations.npz``: the mean return of its
deterministic evaluation episodes at each evaluation) and the wall time at which
TensorBoard logged each evaluation (``tb/``, ``eval/mean_reward``), one figure:
the mean evaluation return against training steps and against wall minutes,
a thin line per run and their interquartile mean (over runs) in bold.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def run_curve(run: Path):
    """(steps, mean return, wall minutes since the first event) of a run's evaluations."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    d = np.load(run / "eval" / "evaluations.npz")
    steps, ret = d["timesteps"], d["results"].mean(axis=1)
    events = []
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
    from agents.protocol import iqm
    from gimball_env.files import atomic_write

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--title", default="")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = [run_curve(r) for r in args.runs]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for run, (steps, ret, minutes) in zip(args.runs, curves):
        a.plot(steps, ret, lw=0.8, alpha=0.6, label=run.parent.parent.name)
        b.plot(minutes, ret, lw=0.8, alpha=0.6)
    n = min(len(c[0]) for c in curves)
    mid = np.array([iqm([c[1][i] for c in curves]) for i in range(n)])
    a.plot(curves[0][0][:n], mid, "k", lw=2, label=f"IQM of {len(curves)} runs")
    b.plot(np.nanmean([c[2][:n] for c in curves], axis=0), mid, "k", lw=2)
    a.set_xlabel("training steps")
    b.set_xlabel("wall time (min; 2 cores, one run at a time)")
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
