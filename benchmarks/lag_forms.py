"""How each lag form of the v3 reward orders the behaviours: the table that chose ``lag_form="final"``.

    python benchmarks/lag_forms.py                 # writes benchmarks/results/lag_forms.md
    python benchmarks/lag_forms.py --seeds 1 --out /tmp/l.md

The lag term is the one part of the v3 reward that the first v3 ladder showed to matter for
learning: capped flat at 2 m a step (``lag_form="capped"``, v3 as first registered), PPO from
scratch stood still in 5 of 10 fast-task runs. This plays the behaviours of
:mod:`agents.behaviours` once on the v3 tasks (the same validation paths, contacts and mu as
``benchmarks/reward_order.py``) and scores each episode under every form of
:data:`gimball_env.task.LAG_FORMS`, with the functions the env uses
(:func:`gimball_env.lag.lag_charge`, :func:`gimball_env.lag.lag_potential`): the physics does
not depend on the reward, so one play serves every form. Per form and task it gives
``reward_order.py``'s acceptance (the oracle highest, standing still, the failing behaviours'
best, Goodman and Kruskal's gamma) and what the form pays a robot for moving slowly, *creep
gain*: creeping at 0.6 x the profile's return less standing still's, over the oracle's return
(PPO's first step off standing still: capped, creeping saves little of the lag).
"""

from __future__ import annotations

import sys
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import reward_order  # noqa: E402  (benchmarks/reward_order.py: its summary and acceptance)

from gimball_env.cli import run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "lag_forms.md"
SHOWN = ("creep_0.6", "creep_0.8", "late_2s", "late_5s", "target_speed", "overspeed_1.1", "overspeed_1.25")


def play(job) -> tuple:
    """One v3 episode of behaviour ``name``: the return without its lag, the due distance and
    the distance covered at each step, the due distance at each step after an early end to the
    horizon, and the protocol's success."""
    import gymnasium as gym

    from agents.behaviours import behaviours
    from agents.protocol import success
    from gimball_env.task import REFERENCE_SHARE

    task, contact, mu, bucket, seed, name = job
    env = gym.make(f"{task}-v3", contact_model=contact, friction=mu)
    u = env.unwrapped
    policy = behaviours(zoned=task == "GimBallIce")[name]
    obs, _ = env.reset(seed=seed)
    policy.reset(u)
    start, rest, due, covered, cross, slipping = u.path_progress, 0.0, [], [], [], []
    while True:
        obs, reward, term, trunc, info = env.step(policy(obs, u))
        rest += reward - info["reward_lag"]
        due.append(REFERENCE_SHARE * info["reference_distance"])
        covered.append(info["progress"] - start)
        cross.append(abs(info["cross_track_error"]))
        slipping.append(bool(info["slipping"]))
        if term or trunc:
            break
    early = bool(info["reward_termination"] != 0.0)
    steps, horizon = len(due), u.task.horizon_steps
    after = (
        [REFERENCE_SHARE * u.reference_distance_at(k * u.dt) for k in range(steps + 1, horizon + 1)] if early else []
    )
    progress = covered[-1] / info["reference_distance"] if info["reference_distance"] > 0 else 0.0
    ok = success(float(early), float(np.mean(cross)), progress, float(np.mean(slipping)))
    return job, {
        "rest": rest,
        "due": due,
        "covered": covered,
        "after": after,
        "success": ok,
        "horizon": horizon,
        "reference_progress": progress,
    }


def lag_return(ep: dict, form: str) -> float:
    """The episode's lag term summed, under ``form`` (minus: a cost), as the env charges it: the
    per-step charges (to the horizon after an early end, standing still), and for the forms with
    the final shortfall the potential at the end (at the horizon after an early end)."""
    from gimball_env.lag import FINAL_LAG_FORMS, lag_charge, lag_potential

    due, covered, horizon = np.array(ep["due"]), np.array(ep["covered"]), ep["horizon"]
    total = 0.0
    if form != "final":
        per_step = form.removesuffix("+final")
        total += lag_charge(due - covered, due, per_step).sum()
        if ep["after"]:
            after = np.array(ep["after"])
            total += lag_charge(after - covered[-1], after, per_step).sum()
    if form in FINAL_LAG_FORMS:
        d, steps = (ep["after"][-1], horizon) if ep["after"] else (due[-1], len(due))
        total += lag_potential(d - covered[-1], d, steps, horizon)
    return -float(total)


def report(played: dict, command: str, seeds: int) -> str:
    from gimball_env.task import LAG_FORMS

    episodes = {}
    for (task, contact, mu, bucket, seed, name), ep in played.items():
        for form in LAG_FORMS:
            episodes[(task, form, contact, mu, bucket, seed, name)] = {
                "return": ep["rest"] + lag_return(ep, form),
                "success": ep["success"],
                "reference_progress": ep["reference_progress"],
            }
    lines = [
        "# The v3 reward's lag forms: how each orders the behaviours",
        "",
        f"Made by `{command}` (see its docstring): each behaviour played once on the v3 tasks, {seeds} validation "
        "paths of each of the tight and medium buckets at μ 0.05, 0.2, 1 on both contact models, and scored under "
        "each lag form. *creep gain*: creeping at 0.6 × the profile's return less standing still's, over the "
        "oracle's (what moving slowly earns over standing still). Then each behaviour's return over the oracle's, "
        "with its success. The acceptance is `benchmarks/reward_order.py`'s: the oracle highest on ≥ 95 % of "
        "episodes, standing still ≤ 0.05, every behaviour failing in most episodes ≤ 0.9, γ ≥ 0.8.",
        "",
    ]
    for task in reward_order.TASKS:
        lines += [
            f"## {task}",
            "",
            "| lag form | γ | oracle highest | standing still | failing, best | creep gain | "
            + " | ".join(SHOWN)
            + " |",
            "|---" * (7 + len(SHOWN)) + "|",
        ]
        for form in LAG_FORMS:
            s = reward_order.summarise(episodes, task, form)
            a = reward_order.acceptance(s)
            b = s["behaviours"]
            mark = lambda k, text: text if a[k][0] else f"**{text}**"  # noqa: E731  (a failed item in bold)
            gain = b["creep_0.6"]["fraction"] - b["stand_still"]["fraction"]
            cells = [
                mark("gamma", f"{s['gamma']:.2f}"),
                mark("oracle highest", f"{a['oracle highest'][1]:.0%}"),
                mark("standing still", f"{a['standing still'][1]:.2f}"),
                mark("failing behaviours", f"{a['failing behaviours'][1]:.2f}"),
                f"{gain:.2f}",
                *(f"{b[n]['fraction']:.2f} ({100 * b[n]['success']:.0f} %)" for n in SHOWN),
            ]
            lines.append(f"| {form} | " + " | ".join(cells) + " |")
        lines.append("")
    import gimball_env

    lines += [
        "A failed acceptance item is in bold. The registered v3 tasks use "
        f"`{gimball_env.V3_REWARD['lag_form']}` (`gimball_env.V3_REWARD`).",
        "",
    ]
    return "\n".join(lines)


def _main(argv=None):
    args = reward_order.parse("python benchmarks/lag_forms.py", __doc__.splitlines()[0], OUT, argv)
    jobs = list(reward_order.cells(args.seeds))
    with Pool(args.workers) as pool:
        played = dict(pool.imap_unordered(play, jobs, chunksize=4))
    given = sys.argv[1:] if argv is None else list(argv)
    text = report(played, " ".join(["python benchmarks/lag_forms.py", *given]), args.seeds)
    atomic_write_text(args.out, text)
    print(text)


def main(argv=None):
    return run_cli("python benchmarks/lag_forms.py", _main, argv)


if __name__ == "__main__":
    sys.exit(main())
