"""Which speed does each reward pay best? The oracle at 0.6 x (creeping), 1.0 x and 1.2 x (overspeed) the profile, and at the target speed everywhere.

    python benchmarks/reward_order_v1.py                      # writes benchmarks/results/reward_order_v1.md
    python benchmarks/reward_order_v1.py --seeds 1 --out /tmp/r.md

One episode per (task, contact, mu, tight test path, scale): its return on the v1 reward
(progress paid against the feasible profile under the robot) and, from the same steps, on the
v0 reward (against the fixed target speed), with its share of time slipping
(agents.reference_check.oracle_episode). The v1 reward should rank 1.0 x first everywhere
(tests/test_reference.py holds it on one path per row); the table shows where v0 does not.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents import reference_check as rc  # noqa: E402
from agents.protocol import held_out_set  # noqa: E402
from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

CASES = [
    ("GimBallFast-v1", "point", 0.05),
    ("GimBallFast-v1", "patch", 0.05),
    ("GimBallFast-v1", "point", 1.0),
    ("GimBallFast-v1", "patch", 1.0),
    ("GimBallIce-v1", "point", 0.2),
    ("GimBallIce-v1", "patch", 0.2),
    ("GimBallIce-v1", "point", 1.0),
    ("GimBallIce-v1", "patch", 1.0),
]
SCALES = (0.6, 1.0, 1.2)
OUT = Path(__file__).resolve().parent / "results" / "reward_order_v1.md"


def _main(argv=None):
    ap = ArgumentParser(prog="python benchmarks/reward_order_v1.py", description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3, help="tight test paths per row (default 3)")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if not 1 <= args.seeds <= 20:
        raise UsageError(f"--seeds must be in [1, 20], got {args.seeds}")
    given = sys.argv[1:] if argv is None else list(argv)
    lines = [
        f"# Reward ordering: the oracle at {', '.join(f'{s:g}' for s in SCALES)} x the profile",
        "",
        f"Made by `{' '.join(['python benchmarks/reward_order_v1.py', *given])}` (see its docstring). Per row: the task's tight test paths (seeds from 10^9), one episode per scale; "
        "returns summed over 600 steps. **Best** is the scale with the highest return on that reward.",
        "",
        "The last of the four columns, *target*, is the same controller driving the target speed everywhere, "
        "blind to the floor and the bend (what a policy that ignores friction does).",
        "",
        "| task | contact | μ | seed | v1 return at 0.6 / 1.0 / 1.2 / target | v1 best | v0 return at 0.6 / 1.0 / "
        "1.2 / target | v0 best | time slipping at 0.6 / 1.0 / 1.2 / target |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    wins = {"v1": 0, "v0": 0}  # rows where 1.0 x beats creeping and overspeed
    beats_target = {"v1": 0, "v0": 0}
    gap = {"v1": [], "v0": []}  # return of 1.0 x minus the best of the others
    rows = 0
    for env_id, contact, mu in CASES:
        env = gym.make(env_id, friction=mu, contact_model=contact)
        for seed in held_out_set(env_id, {}, args.seeds)["tight"]:
            got = {s: rc.oracle_episode(env, seed, s) for s in SCALES}
            got["target"] = rc.oracle_episode(env, seed, 1.0, follow="target")
            keys = (*SCALES, "target")
            best = {k: max(keys, key=lambda s: got[s][k]) for k in ("v1", "v0")}
            for k in wins:
                wins[k] += got[1.0][k] > max(got[0.6][k], got[1.2][k])
                beats_target[k] += got[1.0][k] > got["target"][k]
                gap[k].append(got[1.0][k] - max(got[s][k] for s in keys if s != 1.0))
            rows += 1
            name = lambda s: "target" if s == "target" else f"{s:g} x"  # noqa: E731
            fmt = lambda k: " / ".join(f"{got[s][k]:.0f}" for s in keys)  # noqa: E731
            lines.append(
                f"| {env_id} | {contact} | {mu:g} | {seed} | {fmt('v1')} | {name(best['v1'])} | {fmt('v0')} | "
                f"{name(best['v0'])} | " + " / ".join(f"{100 * got[s]['slipping']:.0f} %" for s in keys) + " |"
            )
            print(lines[-1], flush=True)
        env.close()
    # a blind policy on the ice layouts: its return on both rewards against the oracle's
    from agents.evaluate import make_policy

    blind = make_policy("ppo_robust_blind")
    lines += [
        "",
        "## A blind policy on the ice layouts",
        "",
        "`ppo_robust_blind` (no μ, no zones in training) on the same GimBallIce-v1 rows, against the oracle "
        "(1.0 x): each return, and the oracle's lead on each reward.",
        "",
        "| contact | μ | seed | blind: v1 / v0 return | oracle: v1 / v0 return | oracle's lead, v1 / v0 | "
        "blind: time slipping |",
        "|---|---|---|---|---|---|---|",
    ]
    leads = {"v1": [], "v0": []}
    for env_id, contact, mu in CASES:
        if env_id != "GimBallIce-v1":
            continue
        env = gym.make(env_id, friction=mu, contact_model=contact)
        for seed in held_out_set(env_id, {}, args.seeds)["tight"]:
            b = rc.oracle_episode(env, seed, 1.0, policy=blind)
            o = rc.oracle_episode(env, seed, 1.0)
            for k in leads:
                leads[k].append(o[k] - b[k])
            lines.append(
                f"| {contact} | {mu:g} | {seed} | {b['v1']:.0f} / {b['v0']:.0f} | {o['v1']:.0f} / {o['v0']:.0f} "
                f"| {o['v1'] - b['v1']:.0f} / {o['v0'] - b['v0']:.0f} | {100 * b['slipping']:.0f} % |"
            )
            print(lines[-1], flush=True)
        env.close()
    lines += [
        "",
        f"The oracle's lead over the blind policy: v1 {np.mean(leads['v1']):.0f} on average "
        f"({min(leads['v1']):.0f} to {max(leads['v1']):.0f}), v0 {np.mean(leads['v0']):.0f} "
        f"({min(leads['v0']):.0f} to {max(leads['v0']):.0f}).",
    ]
    lines += [
        "",
        "## Summary",
        "",
        f"1.0 x the profile earns more than creeping (0.6 x) and overspeed (1.2 x) on the v1 reward in "
        f"{wins['v1']} of {rows} rows and on the v0 reward in {wins['v0']} of {rows}; more than the target "
        f"speed everywhere in {beats_target['v1']} (v1) and {beats_target['v0']} (v0) of {rows}. Its lead over "
        f"the best other speed: v1 {min(gap['v1']):.0f} to {max(gap['v1']):.0f}, v0 {min(gap['v0']):.0f} to "
        f"{max(gap['v0']):.0f}.",
    ]
    atomic_write_text(args.out, "\n".join(lines) + "\n")
    print(lines[-1])


def main(argv=None):
    return run_cli("python benchmarks/reward_order_v1.py", _main, argv)


if __name__ == "__main__":
    main()
