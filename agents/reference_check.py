"""The feasible speed profile is the real limit, from both sides: the oracle on MuJoCo at multiples of it.

    python -m agents.reference_check                       # writes docs/validation/reference.md
    python -m agents.reference_check --episodes 3 --scales 1.0 1.15 --out /tmp/r.md
    python -m agents.reference_check --env-id GimBallFast-v3 --out docs/validation/reference_v3.md

The oracle (agents.model_based, planning with the profile of gimball_env.reference) drives the
fast task's tight test paths (the protocol's tight bucket, seeds from 10^9) at ``scale`` times
the profile, at mu = 0.05 (friction binds) and mu = 1 (the lean binds), on both contact models.
An episode **slides** when it slips on more than ``SLIDES`` (5 %) of its time, the success rule's
bound, and **leaves the path** when its |cross-track| exceeds ``LEAVES`` (15 cm, three times the
success rule's bound on the mean) at some step. At 1.0 x none should do either; well above it,
most should: the smallest scale at which most episodes of a cell slide or leave the path is the
profile's measured margin in that cell.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from gimball_env.cli import ArgumentParser, UsageError, run as run_cli
from gimball_env.files import atomic_write_text

ENV_ID = "GimBallFast-v1"
SLIDES = 0.05  # share of the episode's time slipping (protocol v2's bound)
LEAVES = 0.15  # m of |cross-track| at some step
CELLS = (("point", 0.05), ("patch", 0.05), ("point", 1.0), ("patch", 1.0))
SCALES = (1.0, 1.05, 1.1, 1.15)
OUT = Path(__file__).resolve().parents[1] / "docs" / "validation" / "reference.md"


def oracle_episode(env, seed: int, scale: float = 1.0, follow: str = "profile", policy=None) -> dict:
    """One episode of the oracle at ``scale`` x the profile (``follow="target"``: at the target
    speed everywhere, blind to the floor; or ``policy``, any agents.evaluate policy). Returns its
    share of time slipping, mean and largest |cross-track|, distance over the reference distance,
    whether it ended early, and its return on the env's own reward and, from the same steps, on
    the v0 reward (progress paid against the target speed) and the v1 reward (against the
    profile under the robot): scoring.progress_reward either way."""
    from agents.model_based import ModelBasedController
    from gimball_env.scoring import progress_reward

    policy = policy or ModelBasedController(speed_scale=scale, follow=follow)
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    policy.reset(u)
    s0, w, v_t = u.path_progress, u.task.progress_weight, u.target_speed
    total = {"v0": 0.0, "v1": 0.0, "env": 0.0}
    xte, slipping, steps = [], [], 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs, u))
        steps += 1
        total["env"] += r
        if "path_speed" in info:  # (an unstable step has no info but sim_unstable)
            rest = r - info["reward_progress"]
            total["v0"] += rest + w * float(progress_reward(info["path_speed"], v_t))
            total["v1"] += rest + w * float(progress_reward(info["path_speed"], v_t, info["reference_speed"]))
            xte.append(abs(info["cross_track_error"]))
            slipping.append(info["slipping"])
        if term or trunc:
            break
    x = np.array(xte)
    unstable = bool(info.get("sim_unstable", False))
    ref = u.reference_distance_at(steps * u.dt) if unstable else info["reference_distance"]
    covered = (u.path_progress if unstable else info["progress"]) - s0
    return {
        **total,
        "slipping": float(np.mean(slipping)),
        "cross_track": float(x.mean()),
        "max_cross_track": float(x.max()),
        "reference_progress": covered / ref,
        "terminated": bool(term) or unstable,
    }


def fails(ep: dict) -> bool:
    """Slides (more than SLIDES of its time) or leaves the path (beyond LEAVES) or ends early."""
    return ep["slipping"] > SLIDES or ep["max_cross_track"] > LEAVES or ep["terminated"]


def measure(episodes: int, scales, cells=CELLS, seeds=None, env_id: str = ENV_ID) -> list[dict]:
    from agents.protocol import held_out_set

    seeds = seeds or held_out_set(env_id, {}, episodes)["tight"]
    rows = []
    for contact, mu in cells:
        env = gym.make(env_id, friction=mu, contact_model=contact)
        for scale in scales:
            eps = [oracle_episode(env, seed, scale) for seed in seeds]
            rows.append(
                {"contact": contact, "mu": mu, "scale": scale, "seeds": list(seeds), "episodes": eps, "env_id": env_id}
            )
        env.close()
    return rows


def margin(rows: list[dict], contact: str, mu: float) -> float:
    """The smallest measured scale at which most episodes of the cell slide or leave the path."""
    for r in sorted((r for r in rows if r["contact"] == contact and r["mu"] == mu), key=lambda r: r["scale"]):
        if sum(map(fails, r["episodes"])) * 2 > len(r["episodes"]):
            return r["scale"]
    return math.nan


def report(rows: list[dict], command: str) -> str:
    n = len(rows[0]["episodes"])
    lines = [
        "# The feasible speed profile against MuJoCo, from both sides",
        "",
        f"Made by `{command}`. The oracle (`agents.model_based`, planning with the profile of "
        f"`gimball_env.reference`) drives `{rows[0]['env_id']}`'s tight "
        f"test paths (seeds {rows[0]['seeds']}) at scale x the profile. An episode *slides* when it slips on "
        f"more than {100 * SLIDES:.0f} % of its time and *leaves the path* when its |cross-track| exceeds "
        f"{100 * LEAVES:.0f} cm at some step.",
        "",
        "| contact | μ | scale | episodes that slide or leave the path | time slipping (each episode, %) | "
        "largest |cross-track| (cm) | mean |cross-track| (cm) | distance / reference |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        eps = r["episodes"]
        f = lambda key, k=1.0, d=0: " ".join(f"{k * e[key]:.{d}f}" for e in eps)  # noqa: E731
        lines.append(
            f"| {r['contact']} | {r['mu']:g} | {r['scale']:.2f} | {sum(map(fails, eps))} of {n} | "
            f"{f('slipping', 100)} | {f('max_cross_track', 100)} | {f('cross_track', 100, 1)} | "
            f"{f('reference_progress', 1, 3)} |"
        )
    lines += [
        "",
        "**Measured margin** (the smallest measured scale at which most episodes of the cell slide or "
        "leave the path; at 1.0 x none does):",
        "",
    ]
    for contact, mu in dict.fromkeys((r["contact"], r["mu"]) for r in rows):
        m = margin(rows, contact, mu)
        lines.append(
            f"- {contact}, μ = {mu:g}: "
            + (f"{m:.2f} x the profile" if math.isfinite(m) else f"none up to {max(r['scale'] for r in rows):.2f} x")
        )
    return "\n".join(lines) + "\n"


def main(argv=None):
    return run_cli("python -m agents.reference_check", _main, argv)


def _main(argv=None):
    ap = ArgumentParser(prog="python -m agents.reference_check", description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=5, help="tight test paths per cell (default 5)")
    ap.add_argument("--scales", type=float, nargs="+", default=list(SCALES), help="multiples of the profile")
    ap.add_argument("--out", type=Path, default=OUT, help="the markdown report to write")
    ap.add_argument("--env-id", default=ENV_ID, help=f"the fast task's version (default {ENV_ID})")
    args = ap.parse_args(argv)
    fast = sorted(k for k in gym.registry if k.startswith("GimBallFast-v"))
    if args.env_id not in fast:
        raise UsageError(f"--env-id must be one of {fast}, got {args.env_id!r}")
    if not 1 <= args.episodes <= 100:
        raise UsageError(f"--episodes must be in [1, 100], got {args.episodes}")
    if not all(math.isfinite(s) and 0.1 <= s <= 3.0 for s in args.scales):
        raise UsageError(f"--scales must be in [0.1, 3], got {args.scales}")
    rows = measure(args.episodes, args.scales, env_id=args.env_id)
    given = sys.argv[1:] if argv is None else list(argv)
    text = report(rows, " ".join(["python -m agents.reference_check", *map(str, given)]))
    atomic_write_text(args.out, text)
    print(text)
    return rows


if __name__ == "__main__":
    main()
