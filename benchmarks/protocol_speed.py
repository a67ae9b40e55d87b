"""The protocol of one policy, one env at a time against side by side in a batch, in one run.

    python benchmarks/protocol_speed.py [--policy ppo_robust] [--env-id GimBallFast-v0] [--episodes 10]
    # -> benchmarks/results/protocol_speed.md

Every protocol cell (curvature bucket x friction x contact) of the policy's task, its
``--episodes`` test seeds each, played three ways, cell by cell in turn so that the machine's
drift hits all three alike: the one-env loop (``agents.rollout.play(n_envs=1)``: one
``gym.make`` env in SB3's DummyVecEnv, what the protocol did before it ran on a batch),
the batch with the network one row at a time (``rowwise=True``, the default: the same numbers
to the bit) and the batch with the rows through the network together (``rowwise=False``).
The script checks that the first two gave byte-identical protocol metrics for every episode,
and reports the wall times and their ratios, with the time a single MuJoCo batch of the same
size takes for the same env steps (the physics' own floor on these 2 cores).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "protocol_speed.md"


def main(argv=None):
    from agents import protocol as pr
    from agents.evaluate import make_policy
    from agents.rollout import play

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", default="ppo_robust")
    ap.add_argument("--env-id", default="GimBallFast-v0")
    ap.add_argument("--episodes", type=int, default=10, help="test seeds per cell")
    args = ap.parse_args(argv)
    policy = make_policy(args.policy)
    task = {k: v for k, v in policy.task.items() if k not in ("friction", "contact_model")}
    seeds = pr.held_out_set(args.env_id, task, args.episodes)
    ways = {
        "one env at a time (n_envs=1)": dict(n_envs=1),
        "batch, network row by row (default)": {},
        "batch, network rows together (rowwise=False)": dict(rowwise=False),
    }
    wall = dict.fromkeys(ways, 0.0)
    metrics = {w: [] for w in ways}
    steps = 0
    for cname, cell_seeds in seeds.items():
        for mu in pr.FRICTION_BUCKETS.values():
            for contact in pr.CONTACTS:
                kw = {**task, "friction": mu, "contact_model": contact}
                for way, opts in ways.items():
                    t = time.perf_counter()
                    eps = play(policy, args.env_id, kw, cell_seeds, **opts)
                    wall[way] += time.perf_counter() - t
                    metrics[way] += [json.dumps(pr.episode_metrics(ep), sort_keys=True) for ep in eps]
                steps += sum(ep.steps for ep in eps)
                print(
                    f"{cname} mu={mu} {contact}: "
                    + ", ".join(f"{w.split(' (')[0]} {s:.1f} s" for w, s in wall.items()),
                    flush=True,
                )
    one, row, together = (metrics[w] for w in ways)
    if row != one:
        raise SystemExit("the batch's episodes are not the one-env loop's: a bug (tests/test_rollout.py)")
    same_fast = sum(a == b for a, b in zip(together, one))
    physics = _physics_seconds(args.env_id, task, args.episodes, steps)
    names = list(ways)
    lines = [
        "# The protocol on a batch",
        "",
        f"`python benchmarks/protocol_speed.py --policy {args.policy} --env-id {args.env_id} --episodes "
        f"{args.episodes}`: every cell of the protocol ({len(one)} episodes, {steps} env steps), played three "
        f"ways cell by cell in one run, {os.cpu_count()} cores.",
        "",
        "| way | wall (s) | against one env at a time |",
        "|---|---:|---:|",
    ]
    for w in names:
        lines.append(f"| {w} | {wall[w]:.1f} | {wall[names[0]] / wall[w]:.2f}× |")
    lines += [
        "",
        f"- The batch with the network row by row gave every episode's protocol metrics byte for byte "
        f"as the one-env loop ({len(one)} of {len(one)}); with the rows together, {same_fast} of {len(one)} "
        "(the network's rounding differs in the last bit, and a closed loop carries it on).",
        f"- MuJoCo alone, stepping the same {steps} env steps in batches of {args.episodes} on 2 threads, "
        f"takes about {physics:.1f} s: the floor of any way of running these episodes here "
        f"({wall[names[0]] / physics:.1f}× below the one-env loop).",
    ]
    write_report(OUT, lines)


def _physics_seconds(env_id: str, task: dict, n: int, steps: int) -> float:
    """Seconds a mujoco.batch of n of this task's robots (2 threads) takes for ``steps`` env
    steps, from a short timing of random commands."""
    from mujoco.batch import Batch

    from gimball_env.sb3 import GimBallVecEnv

    spec = gym.spec(env_id)
    e = GimBallVecEnv(n, nthread=2, **{**spec.kwargs, **task}).engine
    b = Batch(e.model, n, nthread=2)
    b.reset()
    ctrl = b.bind("ctrl")
    rng = np.random.default_rng(0)
    k, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 3.0:
        ctrl[:] = rng.uniform(-1, 1, ctrl.shape)
        b.step(nstep=e.task.frame_skip)
        k += 1
    return (time.perf_counter() - t0) / (k * n) * steps


if __name__ == "__main__":
    main()
