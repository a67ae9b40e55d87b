"""How many episodes a fixed evaluation set needs to rank policies as the test set does.

    python benchmarks/eval_set_size.py            # writes benchmarks/results/eval_set_size.md (+ .json)

Issue 36 asks that a run's best evaluation return during training foretell its test success
(Spearman's rho >= 0.9 over a task's learned runs). ``train.py --eval-set fixed`` evaluates on the
same episodes every time (seeds ``agents.seeds.EVAL_SET_SEED`` on); this pilot asks how many of
them rank policies right before the ladder is trained with it. It plays each shipped v3 agent's
final model (``agents/ppo_*_v3_*``, its record named by its source.yml) and the oracle on the
first ``--episodes`` episodes of the fixed set of their task, as trained (the task's own
friction range, contacts and zones; never a validation or test episode), and gives, for the
first N of them, each policy's mean return and Spearman's rho between those means and the
policies' test success (their protocol records, as benchmarks/ladder_v3.py reads them).

A pilot, not the acceptance measure: one model per rung (six policies a task, two of them at
100 %), final models rather than a training's best.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "eval_set_size.md"
TASKS = {"fast": "GimBallFast-v3", "ice": "GimBallIce-v3"}
SIZES = (5, 20, 60)


def policies(task: str) -> list[tuple[str, str, float]]:
    """(label, policy spec, test success) of each shipped v3 agent of the task and of its oracle."""
    from ladder_v3 import RESULTS, runs

    success = {f"{r['rung']}/{r['run']}": r["success"] for r in runs("v3")}
    out = []
    for agent in sorted(ROOT.glob(f"agents/ppo_{task}_v3_*")):
        record = Path(yaml.safe_load((agent / "source.yml").read_text())["record"])
        out.append((agent.name, str(agent), success[f"{record.parent.name}/{record.name}"]))
    (oracle,) = sorted(RESULTS.glob(f"oracle_{task}_v3/*/protocol.json"))
    cells = json.loads(oracle.read_text())["cells"]
    out.append(("oracle", "model-based", round(float(np.mean([np.mean(c["success"]) for c in cells])), 12)))
    return out


def returns(spec: str, env_id: str, episodes: int) -> list[float]:
    from agents.evaluate import make_policy
    from agents.rollout import play
    from agents.seeds import EVAL_SET_SEED

    policy = make_policy(spec)
    kwargs = dict(getattr(policy, "task", None) or {})  # (a shipped agent's own kwargs: what it observes)
    seeds = range(EVAL_SET_SEED, EVAL_SET_SEED + episodes)
    return [float(ep.return_) for ep in play(policy, env_id, kwargs, seeds, n_envs=20)]


def render(results: dict, episodes: int) -> str:
    from scipy.stats import spearmanr

    lines = [
        "# A fixed evaluation set's size against the test set's ranking",
        "",
        f"`python benchmarks/eval_set_size.py --episodes {episodes}` (its docstring says what it plays): each "
        "policy's mean return over the first N episodes of its task's fixed evaluation set (seeds "
        "`agents.seeds.EVAL_SET_SEED` on), and Spearman's ρ between those means and the policies' test "
        "success (their records).",
        "",
    ]
    for task, rows in results.items():
        sizes = [n for n in SIZES if n <= episodes]
        lines += [
            f"## {TASKS[task]}",
            "",
            "| policy | test success | " + " | ".join(f"mean return, N = {n}" for n in sizes) + " |",
            "|---|---:|" + "---:|" * len(sizes),
        ]
        for r in rows:
            means = " | ".join(f"{np.mean(r['returns'][:n]):.0f}" for n in sizes)
            lines.append(f"| {r['label']} | {100 * r['success']:.0f} % | {means} |")
        rho = [
            spearmanr([np.mean(r["returns"][:n]) for r in rows], [r["success"] for r in rows]).statistic for n in sizes
        ]
        lines += ["", "Spearman's ρ: " + ", ".join(f"N = {n} {x:.2f}" for n, x in zip(sizes, rho)) + ".", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = ArgumentParser(prog="python benchmarks/eval_set_size.py", description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=max(SIZES), help=f"episodes per policy (default {max(SIZES)})")
    ap.add_argument("--out", type=Path, default=OUT, help=f"the report (default {OUT.relative_to(ROOT)})")
    a = ap.parse_args(argv)

    def go(_):
        if a.episodes < min(SIZES):
            raise UsageError(f"--episodes must be >= {min(SIZES)}, got {a.episodes}")
        from agents.evaluate import one_torch_thread

        one_torch_thread()
        results = {}
        for task, env_id in TASKS.items():
            results[task] = []
            for label, spec, success in policies(task):
                got = returns(spec, env_id, a.episodes)
                results[task].append({"label": label, "success": success, "returns": got})
                print(f"{env_id} {label}: mean return {np.mean(got):.1f} over {len(got)}", flush=True)
        atomic_write_text(a.out.with_suffix(".json"), json.dumps(results, indent=1))
        atomic_write_text(a.out, render(results, a.episodes))
        print(f"wrote {a.out}")

    return run_cli("python benchmarks/eval_set_size.py", go, None)


if __name__ == "__main__":
    main()
