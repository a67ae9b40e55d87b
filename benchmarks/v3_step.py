"""The v3 tasks' step (RK4 at 50/12 ms) against the v2 tasks' (RK4 at 2 ms): the slip floor, the oracle, the cost.

    python benchmarks/v3_step.py                  # writes benchmarks/results/v3_step.md
    python benchmarks/v3_step.py --episodes 2 --out /tmp/s.md

On ``GimBallFast-v2`` and ``GimBallFast-v3`` (the same task at 2 ms and at
gimball_env.params.V3_SIM), in one process:

- the slip measure's floor (its spurious slip speed): the mean ``info["slip_speed"]``
  of a robot standing still (zero action, 10 s) and of the oracle rolling a nearly
  straight path (a 1 km circle) at the 1 m/s target, at mu = 1 on both contacts, where
  nothing slips; it must stay below a tenth of the "slipping" threshold;
- the oracle on the tight validation paths at mu = 0.05 and 1 on both contacts: its
  success (protocol v2's rule), time slipping and mean |cross-track|, on both steps;
- the wall time of an env step of those oracle episodes, v3 over v2 (the same
  process, interleaved by episode).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.contact import SLIP_SPEED_THRESHOLD  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "v3_step.md"
IDS = ("GimBallFast-v2", "GimBallFast-v3")
CELLS = (("point", 0.05), ("patch", 0.05), ("point", 1.0), ("patch", 1.0))


def slip_floor(env_id: str, contact: str, rolling: bool) -> float:
    """Mean slip speed (m/s) standing still (zero action) or rolling a 1 km circle with the
    oracle at mu = 1, over steps 50-200 (after the start's transient)."""
    from agents.model_based import ModelBasedController

    env = gym.make(env_id, contact_model=contact, friction=1.0, path="circle", path_radius=1000.0)
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    policy = ModelBasedController()
    policy.reset(u)
    slips = []
    for i in range(200):
        a = policy(obs, u) if rolling else np.zeros(2, np.float32)
        obs, _, term, trunc, info = env.step(a)
        if i >= 50:
            slips.append(info["slip_speed"])
        if term or trunc:
            raise RuntimeError(f"{env_id} {contact}: the floor run ended at step {i}")
    env.close()
    return float(np.mean(slips))


def oracle(env_id: str, contact: str, mu: float, seeds) -> tuple[list[dict], float]:
    """The oracle's episodes on ``seeds`` and the wall seconds per env step."""
    from agents.protocol import success
    from agents.reference_check import oracle_episode

    env = gym.make(env_id, contact_model=contact, friction=mu)
    eps, steps, wall = [], 0, 0.0
    for seed in seeds:
        t0 = time.perf_counter()
        ep = oracle_episode(env, seed)
        wall += time.perf_counter() - t0
        steps += env.unwrapped._steps
        ep["success"] = float(success(ep["terminated"], ep["cross_track"], ep["reference_progress"], ep["slipping"]))
        eps.append(ep)
    env.close()
    return eps, wall / steps


def _main(argv=None):
    ap = ArgumentParser(prog="python benchmarks/v3_step.py", description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=5, help="tight validation paths per cell (default 5)")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    if not 1 <= args.episodes <= 50:
        raise UsageError(f"--episodes must be in [1, 50], got {args.episodes}")
    from agents.protocol import VALIDATION_SEED, held_out_set

    given = sys.argv[1:] if argv is None else list(argv)
    lines = [
        "# The v3 step against the v2 step",
        "",
        f"Made by `{' '.join(['python benchmarks/v3_step.py', *given])}` (see its docstring), one process.",
        "",
        "| env | h (ms) | substeps | contact | slip floor standing (mm/s) | slip floor rolling 1 m/s (mm/s) |",
        "|---|---|---|---|---|---|",
    ]
    floors = []
    for env_id in IDS:
        u = gym.make(env_id).unwrapped
        for contact in ("point", "patch"):
            still, rolling = slip_floor(env_id, contact, False), slip_floor(env_id, contact, True)
            floors += [still, rolling]
            lines.append(
                f"| {env_id} | {1e3 * u.model.opt.timestep:.3g} | {u.frame_skip} | {contact} | "
                f"{1e3 * still:.3f} | {1e3 * rolling:.3f} |"
            )
    seeds = held_out_set(IDS[1], {}, args.episodes, start=VALIDATION_SEED)["tight"]
    lines += [
        "",
        f"The largest floor is {1e3 * max(floors):.3f} mm/s, against a tenth of the slipping threshold, "
        f"{1e2 * SLIP_SPEED_THRESHOLD:.1f} mm/s.",
        "",
        f"The oracle on the tight validation paths {seeds}:",
        "",
        "| contact | μ | v2 success | v3 success | v2 time slipping | v3 time slipping | v2 mean cross-track (cm) "
        "| v3 mean cross-track (cm) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    per_step = {i: [] for i in IDS}
    for contact, mu in CELLS:
        got = {}
        for env_id in IDS:
            got[env_id], wall = oracle(env_id, contact, mu, seeds)
            per_step[env_id].append(wall)
        f = lambda k, i, s=100.0, d=0: f"{s * np.mean([e[k] for e in got[i]]):.{d}f}"  # noqa: E731
        lines.append(
            f"| {contact} | {mu:g} | {f('success', IDS[0])} % | {f('success', IDS[1])} % | "
            f"{f('slipping', IDS[0], d=1)} % | {f('slipping', IDS[1], d=1)} % | "
            f"{f('cross_track', IDS[0], d=2)} | {f('cross_track', IDS[1], d=2)} |"
        )
        print(lines[-1], flush=True)
    ms = {i: 1e3 * float(np.mean(v)) for i, v in per_step.items()}
    lines += [
        "",
        f"Wall time of an oracle env step: v2 {ms[IDS[0]]:.3f} ms, v3 {ms[IDS[1]]:.3f} ms; v3 / v2 = "
        f"{ms[IDS[1]] / ms[IDS[0]]:.2f} (the env's Python and the controller included).",
    ]
    text = "\n".join(lines) + "\n"
    atomic_write_text(args.out, text)
    print(text)


def main(argv=None):
    return run_cli("python benchmarks/v3_step.py", _main, argv)


if __name__ == "__main__":
    main()
