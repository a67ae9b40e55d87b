"""Which policy does the ice task's own reward prefer? Returns on GimBallIce-v0's validation episodes.

    python benchmarks/ice_returns.py LABEL=POLICY [LABEL=POLICY ...] [--episodes 30]
        # -> benchmarks/results/ice_returns.md

Each policy plays ``--episodes`` deterministic episodes of ``GimBallIce-v0`` with
slip weight 30 (the weight every ice baseline was trained with), its own
observation (``observe_friction`` as its run had it), μ and the contact model
drawn per episode and the zones laid out at random, as in training, on the
validation seeds (``agents.protocol.VALIDATION_SEED``: neither training's nor the
test set's). ``zero`` stands still. The table gives each one's mean return with
a 95 % percentile bootstrap interval over the episodes (scipy), its progress over
the schedule and its share of time slipping on the zones.

A policy trained on the ice task that returns less on that task's reward than a
policy trained elsewhere has not found what its reward pays for: its training,
not the reward, stopped it.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np
from scipy.stats import bootstrap

from agents.evaluate import one_torch_thread, make_policy
from agents.protocol import VALIDATION_SEED, validation_episodes
from gimball_env.files import write_report

OUT = Path(__file__).resolve().parent / "results" / "ice_returns.md"
ENV_ID = "GimBallIce-v0"
SLIP_WEIGHT = 30


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policies", nargs="+", help="LABEL=POLICY: a shipped agent, a run folder, or zero")
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args(argv)
    pairs = [p.split("=", 1) if "=" in p else (p, p) for p in a.policies]
    one_torch_thread()
    lines = [
        f"# Returns on {ENV_ID}'s own reward (slip weight {SLIP_WEIGHT})",
        "",
        f"`python benchmarks/ice_returns.py {' '.join(shlex.quote(p) for p in a.policies)} --episodes {a.episodes}`",
        "",
        f"{a.episodes} deterministic episodes each, seeds {VALIDATION_SEED}..{VALIDATION_SEED + a.episodes - 1} "
        "(validation: neither training's nor the test set's), μ in [0.05, 1] and the contact model drawn per "
        "episode, random low-friction zones, as in training. Return: mean [95 % bootstrap interval over the "
        "episodes]. A policy that returns less than another on this reward has not found what it pays for.",
        "",
        "| policy | return | progress / schedule | time slipping on zones | episodes ended early |",
        "|---|---|---|---|---|",
    ]
    for label, spec in pairs:
        policy = make_policy(spec)
        task = dict(getattr(policy, "task", {}) or {})
        task.update({"slip_weight": SLIP_WEIGHT})
        eps = validation_episodes(policy, ENV_ID, task, a.episodes)
        ret = np.array([e["return"] for e in eps])
        ci = bootstrap(
            (ret,), np.mean, confidence_level=0.95, method="percentile", n_resamples=5000, random_state=0
        ).confidence_interval
        zone = np.array([e["zone_slipping"] for e in eps])
        lines.append(
            f"| {label} | {ret.mean():.0f} [{ci.low:.0f}, {ci.high:.0f}] | "
            f"{np.mean([e['progress'] for e in eps]):.2f} | {100 * np.nanmean(zone):.0f} % | "
            f"{int(sum(e['terminated'] for e in eps))} of {a.episodes} |"
        )
        print(lines[-1], file=sys.stderr, flush=True)
    write_report(a.out, lines)


if __name__ == "__main__":
    main()
