"""Does the return order behaviours as the score does? Every behaviour of agents.behaviours on the v2 and v3 rewards.

    python benchmarks/reward_order.py                     # writes benchmarks/results/reward_order.md (+ .json)
    python benchmarks/reward_order.py --seeds 1 --out /tmp/r.md

Each behaviour of :mod:`agents.behaviours` (the oracle, creeping, overspeed, the target speed
everywhere, standing still, late starts, a 4 cm offset, leaving the path and, on the ice task,
the oracle blind to the zones) plays the validation paths (seeds from 5 x 10^8, never a test
path) of the tight and medium buckets, ``--seeds`` of each, at mu = 0.05, 0.2 and 1 on both
contact models, on ``GimBallFast-v2`` / ``-v3`` and ``GimBallIce-v2`` / ``-v3`` (v3 steps its
physics at 50/12 ms, v2 at 2 ms: the same behaviour's episodes differ a little between them, so
each version's success is its own). Per task and version it gives each behaviour's mean return as a
fraction of the oracle's over the same episodes, its success (protocol v2's rule), the share
of episodes on which the oracle's return is at least the behaviour's (a behaviour that drives
exactly as the oracle ties it), and Goodman and Kruskal's gamma between the behaviours' mean
return and their success rate over the pairs whose success rates differ.

v3's acceptance (issue 36): the oracle highest on >= 95 % of episodes against every other
behaviour, standing still <= 5 % of the oracle's return, every behaviour that fails in most of
its episodes <= 0.9 x the oracle's, gamma >= 0.8 on each task.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
from multiprocessing import Pool
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "reward_order.md"
TASKS = ("GimBallFast", "GimBallIce")
VERSIONS = ("v2", "v3")
CONTACTS = ("point", "patch")
FRICTIONS = (0.05, 0.2, 1.0)
BUCKETS = ("tight", "medium")
# a behaviour within this share of the oracle's return on an episode ties it: it drove as the oracle
# did up to rounding (the zone-blind oracle where no zone binds: 0.02-0.05 % apart, the same
# distance to 1 cm and the same success)
TIE = 1e-3
# acceptance on v3 (issue 36)
BEST_SHARE, STAND_MOST, FAIL_MOST, GAMMA_LEAST = 0.95, 0.05, 0.9, 0.8

_ENVS: dict = {}


def play(env_id: str, contact: str, mu: float, seed: int, name: str) -> dict:
    """One episode of behaviour ``name`` (agents.behaviours) on ``env_id`` at (contact, mu):
    its return and the protocol's numbers of it (agents.reference_check.oracle_episode)."""
    import gymnasium as gym

    from agents.behaviours import behaviours
    from agents.protocol import success
    from agents.reference_check import oracle_episode

    key = (env_id, contact, mu)
    if key not in _ENVS:
        _ENVS[key] = gym.make(env_id, contact_model=contact, friction=mu)
    env = _ENVS[key]
    policy = behaviours(zoned=env.unwrapped.task.friction_zones is not None)[name]
    ep = oracle_episode(env, seed, policy=policy)
    ok = success(ep["terminated"], ep["cross_track"], ep["reference_progress"], ep["slipping"])
    return {
        "return": ep["env"],
        "success": float(ok),
        "reference_progress": ep["reference_progress"],
        "slipping": ep["slipping"],
        "cross_track": ep["cross_track"],
        "terminated": ep["terminated"],
    }


def _job(job):
    task, version, contact, mu, bucket, seed, name = job
    return job, play(f"{task}-{version}", contact, mu, seed, name)


def gamma(returns, successes) -> float:
    """Goodman and Kruskal's gamma between two sequences over the pairs whose ``successes``
    differ: (concordant - discordant) / (concordant + discordant); NaN without such pairs."""
    c = d = 0
    for i, j in itertools.combinations(range(len(returns)), 2):
        if successes[i] == successes[j] or returns[i] == returns[j]:
            continue
        s = (returns[i] - returns[j]) * (successes[i] - successes[j])
        c, d = c + (s > 0), d + (s < 0)
    return (c - d) / (c + d) if c + d else math.nan


def summarise(episodes: dict, task: str, version: str) -> dict:
    """Per behaviour of ``task`` on ``version``: mean return over the oracle's, success rate,
    the share of episodes where the oracle's return is at least its own, mean distance over the
    reference; and the task's gamma. ``episodes``: {(task, version, contact, mu, bucket, seed,
    name): play's dict}."""
    keys = [k for k in episodes if k[0] == task and k[1] == version]
    names = list(dict.fromkeys(k[6] for k in keys))
    cells = sorted({k[2:6] for k in keys})
    ret = {n: np.array([episodes[(task, version, *c, n)]["return"] for c in cells]) for n in names}
    ok = {n: np.array([episodes[(task, version, *c, n)]["success"] for c in cells]) for n in names}
    ref = {n: np.array([episodes[(task, version, *c, n)]["reference_progress"] for c in cells]) for n in names}
    oracle = ret["oracle"].mean()
    rows = {
        n: {
            "fraction": float(ret[n].mean() / oracle),
            "success": float(ok[n].mean()),
            "oracle_at_least": float(np.mean(ret["oracle"] >= ret[n] - TIE * np.abs(ret["oracle"]))),
            "oracle_above": float(np.mean(ret["oracle"] > ret[n])),
            "reference_progress": float(ref[n].mean()),
            "mean_return": float(ret[n].mean()),
        }
        for n in names
    }
    g = gamma([rows[n]["mean_return"] for n in names], [rows[n]["success"] for n in names])
    return {"behaviours": rows, "gamma": g, "episodes": len(cells)}


def acceptance(summary: dict) -> dict:
    """The v3 acceptance items of one task's summary: each (holds, the measured number)."""
    rows = {n: r for n, r in summary["behaviours"].items() if n != "oracle"}
    best = min(r["oracle_at_least"] for r in rows.values())
    failing = [r["fraction"] for r in rows.values() if r["success"] < 0.5]
    return {
        "oracle highest": (best >= BEST_SHARE, best),
        "standing still": (rows["stand_still"]["fraction"] <= STAND_MOST, rows["stand_still"]["fraction"]),
        "failing behaviours": (max(failing) <= FAIL_MOST, max(failing)),
        "gamma": (summary["gamma"] >= GAMMA_LEAST, summary["gamma"]),
    }


def report(episodes: dict, command: str, seeds: int) -> tuple[str, dict]:
    out = {}
    lines = [
        "# Reward ordering: every gaming behaviour against the oracle, v2 and v3",
        "",
        f"Made by `{command}` (see its docstring): the behaviours of `agents/behaviours.py` on the validation "
        f"paths (seeds from 5 x 10^8), {seeds} of each of the tight and medium buckets, at μ "
        f"{', '.join(f'{m:g}' for m in FRICTIONS)} on both contact models: {len(FRICTIONS) * 2 * 2 * seeds} "
        "episodes per behaviour, task and version. v3 steps its physics at 50/12 ms and v2 at 2 ms, so a "
        "behaviour's episodes differ a little between the versions, and each has its own success.",
        "",
        "*return / oracle*: the behaviour's mean return over the oracle's on the same episodes; *oracle ≥*: the "
        f"share of episodes on which the oracle's return is at least the behaviour's less {100 * TIE:g} % of the "
        "oracle's (a tie: a behaviour that drives as the oracle does where nothing tells them apart), with, in "
        "brackets, the share on which it is strictly above; *success*: protocol v2's rule; "
        "*distance*: the distance covered over the reference distance (v3).",
        "",
    ]
    for task in TASKS:
        s = {v: summarise(episodes, task, v) for v in VERSIONS}
        out[task] = {
            v: {**s[v], "acceptance": {k: [bool(h), float(x)] for k, (h, x) in acceptance(s[v]).items()}}
            for v in VERSIONS
        }
        lines += [
            f"## {task}",
            "",
            "| behaviour | v2 success | v2 return / oracle | v2 oracle ≥ | v3 success | "
            "v3 distance | v3 return / oracle | v3 oracle ≥ |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for n, r3 in s["v3"]["behaviours"].items():
            r2 = s["v2"]["behaviours"][n]
            lines.append(
                f"| {n} | {100 * r2['success']:.0f} % | {r2['fraction']:.2f} | "
                f"{100 * r2['oracle_at_least']:.0f} % ({100 * r2['oracle_above']:.0f} %) | "
                f"{100 * r3['success']:.0f} % | {r3['reference_progress']:.2f} | {r3['fraction']:.2f} | "
                f"{100 * r3['oracle_at_least']:.0f} % ({100 * r3['oracle_above']:.0f} %) |"
            )
        lines += [
            "",
            f"Goodman and Kruskal's γ between mean return and success: v2 {s['v2']['gamma']:.2f}, "
            f"v3 {s['v3']['gamma']:.2f}.",
            "",
            "v3's acceptance:",
            "",
        ]
        a = acceptance(s["v3"])
        words = {
            "oracle highest": f"the oracle's return at least every other behaviour's on ≥ {100 * BEST_SHARE:.0f} "
            "% of episodes: worst {:.1%}",
            "standing still": f"standing still ≤ {STAND_MOST:g} × the oracle's return: {{:.2f}}",
            "failing behaviours": f"every behaviour failing in most episodes ≤ {FAIL_MOST:g} × the oracle's: "
            "highest {:.2f}",
            "gamma": f"γ ≥ {GAMMA_LEAST:g}: {{:.2f}}",
        }
        for k, (holds, x) in a.items():
            lines.append(f"- {'holds' if holds else '**fails**'}: {words[k].format(x)}")
        lines.append("")
    return "\n".join(lines), out


def parse(prog: str, description: str, out: Path, argv=None, out_help: str = "the markdown to write"):
    """The validation benchmarks' command line (this one's and benchmarks/lag_forms.py's):
    --seeds, --workers and --out, checked."""
    ap = ArgumentParser(prog=prog, description=description)
    ap.add_argument("--seeds", type=int, default=5, help="validation paths per bucket (default 5)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    ap.add_argument("--out", type=Path, default=out, help=out_help)
    args = ap.parse_args(argv)
    if not 1 <= args.seeds <= 50:
        raise UsageError(f"--seeds must be in [1, 50], got {args.seeds}")
    if not 1 <= args.workers <= 64:
        raise UsageError(f"--workers must be in [1, 64], got {args.workers}")
    return args


def cells(seeds: int):
    """Every (task, contact, mu, bucket, seed, behaviour) the table plays: ``seeds`` validation
    paths (from 5 x 10^8) of each bucket, the behaviours of agents.behaviours for the task."""
    from agents.behaviours import behaviours
    from agents.protocol import VALIDATION_SEED, held_out_set

    for task in TASKS:
        paths = held_out_set(f"{task}-v3", {}, seeds, start=VALIDATION_SEED)
        names = list(behaviours(zoned=task == "GimBallIce"))
        for contact, mu, bucket in itertools.product(CONTACTS, FRICTIONS, BUCKETS):
            yield from ((task, contact, mu, bucket, seed, n) for seed in paths[bucket] for n in names)


def _main(argv=None):
    args = parse(
        "python benchmarks/reward_order.py",
        __doc__.splitlines()[0],
        OUT,
        argv,
        "the markdown to write (and its .json beside it)",
    )
    jobs = [(task, v, *rest) for task, *rest in cells(args.seeds) for v in VERSIONS]
    episodes = {}
    with Pool(args.workers) as pool:
        for i, (job, ep) in enumerate(pool.imap_unordered(_job, jobs, chunksize=4)):
            episodes[job] = ep
            if i % 100 == 0:
                print(f"{i} of {len(jobs)} episodes", flush=True)
    given = sys.argv[1:] if argv is None else list(argv)
    text, out = report(episodes, " ".join(["python benchmarks/reward_order.py", *given]), args.seeds)
    atomic_write_text(args.out, text)
    # every episode, a line each (to rescore under another rule without playing them again)
    rows = [
        json.dumps([*job, {k: round(v, 6) if isinstance(v, float) else v for k, v in ep.items()}])
        for job, ep in sorted(episodes.items())
    ]
    body = json.dumps(out, indent=1)
    atomic_write_text(args.out.with_suffix(".json"), body[:-2] + ',\n "episodes": [\n' + ",\n".join(rows) + "\n ]\n}\n")
    print(text)
    return out


def main(argv=None):
    return run_cli("python benchmarks/reward_order.py", _main, argv)


if __name__ == "__main__":
    main()
