"""Tracking quality of a run's checkpoints: steps-to-tracking.

    python benchmarks/learning_progress.py runs/point/ppo/GimBall-v0_1 [--episodes 3]

Evaluates every checkpoint (with the VecNormalize statistics saved beside it)
on held-out seeds of the default task and prints mean cross-track error and
progress against schedule.
"""

import argparse
import re
from pathlib import Path

from agents.cli import parse_kv
from agents.evaluate import SB3Policy, run_episodes

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("run", type=Path)
ap.add_argument("--episodes", type=int, default=3)
ap.add_argument("--env-kwargs", nargs="*", default=[])
args = ap.parse_args()
kw = parse_kv(args.env_kwargs)
print("| steps | cross-track mean (cm) | progress / schedule | terminated |")
print("|---|---|---|---|")
ckpts = sorted([*args.run.glob("rl_model_*_steps.zip"), *args.run.glob("checkpoints/rl_model_*_steps.zip")],
               key=lambda p: int(re.findall(r"\d+", p.name)[0]))
for ck in ckpts:
    steps = int(re.findall(r"\d+", ck.name)[0])
    stats = ck.with_name(f"rl_model_vecnormalize_{steps}_steps.pkl")
    policy = SB3Policy(ck, stats=stats)  # the checkpoint with its own statistics
    row, _ = run_episodes(policy, {**policy.task, **kw}, args.episodes)  # the run's own task
    print(f"| {steps} | {100 * row.cross_track_mean:.2f} | {row.progress_ratio:.3f} | {row.terminated} |", flush=True)
