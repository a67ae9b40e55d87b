"""Mutation testing of the physics and task code with mutmut (not in CI: slow).

    python benchmarks/mutation.py                      # every scope, ~30-60 min on 2 cores
    python benchmarks/mutation.py --scope contact      # one scope
    python benchmarks/mutation.py --out benchmarks/results/mutation_before.md

mutmut (https://github.com/boxed/mutmut) rewrites each function of the files
it mutates into many small variants ("mutants": ``<`` -> ``<=``, ``+`` -> ``-``,
a constant changed, an argument dropped, ...) and runs the tests that reach
that function against each one.  A mutant is *killed* when some test fails.
A surviving mutant is a change to the code that no test notices: either a gap
in the tests, or an *equivalent* mutant, one that cannot change any result
(``max(h2, 1e-18)`` -> ``max(h2, 1.000001e-18)``).  Equivalent mutants are
listed in ``benchmarks/mutation_equivalent.toml`` by function and mutated line
(not by mutmut's mutant number, which shifts when a function changes), each with
the reason it cannot change a result; an entry that matches no surviving mutant
is reported, not silently kept.

The run works on a copy of the repository's tracked files in ``--workdir``
(mutmut writes its ``mutants/`` tree there), so the checkout is untouched.
Scopes and what is scored:

- ``contact``: every function of ``gimball_env/contact.py``;
- ``analytic``: every function of ``gimball_env/analytic.py`` (the precession
  models) -- the CLI printer (``main``, ``format_paper_numbers``) included;
- ``paths``: every function of ``gimball_env/paths.py``;
- ``env``: the single env's own code in ``gimball_env/env.py``: the action
  check, ``step`` and ``reset_model`` (until bda0dd4 this scope also held the
  reward shapes, kinematics and observation, which moved to ``core``).
  Construction and rendering are not in the scope (their own tests check them:
  ``tests/test_env_input.py``, ``tests/test_enjoy.py``);
- ``core``: every function of ``gimball_env/core.py``, the task over a batch
  axis (instability test, reset draws, step) that the single and the batched envs
  share; ``scoring`` and ``observables``: its reward, termination and info
  (``gimball_env/scoring.py``) and its kinematics and observation
  (``gimball_env/observables.py``), which were ``core``'s until issue 39 (the stored
  tables before it count them under ``core``).

The score per scope is killed / (mutants - equivalent); mutmut's "timeout"
(the mutant made the tests run past 3x their normal time + 10 s, e.g. an endless loop)
counts as killed, and so does a crash of the test process ("segfault": the mutant broke
MuJoCo's input); "no tests" and "survived" count as not killed.  The table goes to
``--out`` (default ``benchmarks/results/mutation.md``), written atomically.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gimball_env.files import atomic_write_text  # noqa: E402

SCOPES = {
    "contact": ("gimball_env/contact.py", None),
    "analytic": ("gimball_env/analytic.py", None),
    "paths": ("gimball_env/paths.py", None),
    "env": ("gimball_env/env.py", ("_check_action", "step", "reset_model")),
    "core": ("gimball_env/core.py", None),
    "scoring": ("gimball_env/scoring.py", None),
    "observables": ("gimball_env/observables.py", None),
}

# The tests mutmut runs for each scope: the test files that exercise its module
# directly or through the env, the rig and the sweep.  Left out: what cannot see a
# mutant (tests that start a fresh Python import the checkout, not mutmut's copy:
# subprocess, vector envs, Ray, signals, a window) and the slow end-to-end runs whose
# physics the selected tests check piece by piece (the CLI content runs, hypothesis
# fuzzing, Gymnasium's and SB3's env checkers, the sweep's resume and crash tests).
EXCLUDE = " and ".join(
    f"not {k}"
    for k in (  # pytest -k matches substrings: names specific enough
        "ray_backend",
        "sigterm",
        "sigkill",
        "check_env_human_mode",
        "subprocess_vector_env",
        "orphan",
        "full_disk",
        "damaged_table",
        "resume",
        "quick_validation",
        "check_env",
        "valid_kwargs_step",
        "any_invalid_kwarg",
        "invalid_action_raises",
        "cli_end_to_end",
        "policy_sweep_reports",
        "every_setting",
    )
)
TESTS = {
    "contact": [
        "test_contact",
        "test_rig",
        "test_validation",
        "test_model_physics",
        "test_slip_sweep",
        "test_reward",
        "test_observation",
        "test_env",
    ],
    "analytic": [
        "test_analytic",
        "test_validation",
        "test_rig",
        "test_slip_sweep",
        "test_model_based",
        "test_model_physics",
    ],
    "paths": ["test_paths", "test_env", "test_observation", "test_reward", "test_env_input"],
    "env": [
        "test_env",
        "test_reward",
        "test_observation",
        "test_env_input",
        "test_model_based",
        "test_slip_sweep",
        "test_paths",
    ],
    # (not test_vector: mutmut forks its workers from a process whose mujoco.batch thread
    # pool then hangs them; the single-env tests reach every line of core.py)
    "core": [
        "test_env",
        "test_reward",
        "test_observation",
        "test_env_input",
        "test_model_based",
        "test_paths",
        "test_contact",
    ],
}
TESTS["scoring"] = TESTS["observables"] = TESTS["core"]  # (the same tests reach them, through the same step)

EQUIVALENT_FILE = ROOT / "benchmarks" / "mutation_equivalent.toml"


def copy_tree(workdir: Path, rev: str | None) -> None:
    """The repository's files at ``rev`` (a commit), or the checkout's tracked and
    untracked files with their uncommitted edits (``rev`` None), into ``workdir``."""
    if workdir.exists():
        shutil.rmtree(workdir)
    workdir.mkdir(parents=True)
    if rev is not None:
        archive = subprocess.run(["git", "archive", rev], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(workdir)], input=archive, check=True)
        return
    files = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split("\n")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            dst = workdir / f
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


def configure(workdir: Path, scope: str) -> None:
    tests = [f"tests/{t}.py" for t in TESTS[scope] if (workdir / "tests" / f"{t}.py").exists()]
    conf = {
        "source_paths": ["gimball_env/"],
        "only_mutate": [SCOPES[scope][0]],
        "also_copy": ["agents/", "train.py", "benchmarks/", "docs/"],
        "pytest_add_cli_args_test_selection": tests + ["-k", EXCLUDE, "-p", "no:cacheprovider"],
        "use_git_change_detection": False,
        # a mutant that makes the tests run 3x longer than normal (+10 s) is counted as a
        # timeout (killed): an endless loop or a path that never ends; mutmut's default
        # 15x made such mutants cost minutes each here
        "timeout_multiplier": 3.0,
        "timeout_constant": 10.0,
    }
    lines = ["", "[tool.mutmut]"] + [f"{k} = {json.dumps(v)}" for k, v in conf.items()]
    with open(workdir / "pyproject.toml", "a") as fh:
        fh.write("\n".join(lines) + "\n")


def mutmut(workdir: Path, *args: str, check: bool = True) -> str:
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONHASHSEED="0")
    r = subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=workdir, env=env, capture_output=True, text=True)
    if check and r.returncode:
        raise SystemExit(f"mutmut {' '.join(args)} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return r.stdout


def function_of(name: str) -> str:
    """``gimball_env.env.xǁGimBallEnvǁstep__mutmut_12`` -> ``step``;
    ``gimball_env.paths.x_circle__mutmut_3`` -> ``circle``."""
    base = name.rsplit("__mutmut_", 1)[0].rsplit(".", 1)[-1]
    return base.split("ǁ")[-1] if "ǁ" in base else base[2:]


def added_line(diff: str) -> str:
    plus = [ln[1:].strip() for ln in diff.splitlines() if ln.startswith("+") and not ln.startswith("+++")]
    return " / ".join(plus)


def _mutmut_version() -> str:
    from importlib.metadata import version

    return version("mutmut")


def load_equivalents() -> dict:
    """{(function, mutated line): reason} from benchmarks/mutation_equivalent.toml.  Keyed by
    the mutated function and line rather than mutmut's mutant number, which shifts when
    the function changes."""
    if not EQUIVALENT_FILE.exists():
        return {}
    entries = tomllib.loads(EQUIVALENT_FILE.read_text()).get("equivalent", [])
    return {(e["function"], e["line"].strip()): e["reason"] for e in entries}


def score(workdir: Path, scope: str, functions, equivalents: dict):
    module = SCOPES[scope][0][:-3].replace("/", ".")
    rows = []
    for line in mutmut(workdir, "results", "--all", "true").splitlines():
        m = re.match(r"\s*(\S+): (.+)$", line)
        if not m:
            continue
        name, status = m.group(1), m.group(2).strip()
        if not name.startswith(module + "."):
            continue
        fn = function_of(name)
        if functions is not None and fn not in functions:
            continue
        rows.append((name, fn, status))
    counts = {"mutants": len(rows), "killed": 0, "equivalent": 0, "survived": []}
    used = set()
    for name, fn, status in rows:
        if status in ("killed", "timeout", "segfault", "caught by type check"):
            counts["killed"] += 1
            continue
        plus = added_line(mutmut(workdir, "show", name, check=False))
        key = (name.rsplit("__mutmut_", 1)[0], plus)
        if key in equivalents:
            counts["equivalent"] += 1
            used.add(key)
        else:
            counts["survived"].append((name, status, plus))
    # entries for this module that matched no surviving mutant: the code changed under
    # them, or a new test kills the mutant after all (then the entry was wrong)
    counts["stale"] = [
        k
        for k in equivalents
        if k[0].startswith(module + ".")
        and k not in used
        and (functions is None or function_of(k[0] + "__mutmut_0") in functions)
    ]
    scored = counts["mutants"] - counts["equivalent"]
    counts["score"] = counts["killed"] / scored if scored else 1.0
    return counts


def report(results: dict, minutes: dict, seconds: float, args) -> str:
    rev = f" --rev {args.rev}" if args.rev else ""
    scopes = f" --scope {' '.join(args.scope)}" if args.scope != list(SCOPES) else ""
    out = [
        "# Mutation testing",
        "",
        f"`python benchmarks/mutation.py{rev}{scopes}` (mutmut {_mutmut_version()}, "
        + (
            f"scored again from the finished run in {args.workdir} with the current equivalents list"
            if args.score_only
            else f"{seconds / 60:.0f} min on {os.cpu_count()} cores"
        )
        + f"){' on the code and tests of ' + args.rev if args.rev else ''}.",
        "Score = killed / (mutants - equivalent); equivalent mutants and their reasons:",
        "`benchmarks/mutation_equivalent.toml`.",
        "",
        "| scope | mutants | killed | equivalent | not killed | score | minutes |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for scope, c in results.items():
        out.append(
            f"| {scope} (`{SCOPES[scope][0]}`) | {c['mutants']} | {c['killed']} | {c['equivalent']} |"
            f" {len(c['survived'])} | {100 * c['score']:.1f} % | "
            f"{'–' if minutes[scope] is None else format(minutes[scope], '.0f')} |"
        )
    for scope, c in results.items():
        if c["survived"]:
            out += ["", f"## Not killed: {scope}", ""]
            out += [f"- `{n}` ({s}): `{p}`" for n, s, p in c["survived"]]
        if c["stale"]:
            out += ["", f"## Equivalence entries that matched no surviving mutant: {scope}", ""]
            out += [f"- `{fn}`: `{line}`" for fn, line in c["stale"]]
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scope", nargs="+", choices=list(SCOPES), default=list(SCOPES))
    ap.add_argument("--rev", default=None, help="test the code and tests of this commit (default: the checkout)")
    ap.add_argument("--workdir", type=Path, default=Path("/tmp/gimball-mutation"))
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "mutation.md")
    ap.add_argument("--max-children", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--reuse", action="store_true", help="keep the workdir's earlier results (mutmut caches verdicts)")
    ap.add_argument(
        "--score-only",
        action="store_true",
        help="do not run mutmut: score the workdir's finished run again (after editing the equivalents)",
    )
    args = ap.parse_args(argv)
    t0 = time.time()
    equivalents = load_equivalents()
    results, minutes = {}, {}
    for scope in args.scope:
        t1 = time.time()
        work = args.workdir / scope
        if args.score_only:
            if not (work / "mutants").is_dir():
                raise SystemExit(f"--score-only: {work} holds no finished mutmut run")
        elif not args.reuse or not work.exists():
            copy_tree(work, args.rev)
            configure(work, scope)
        module, functions = SCOPES[scope][0][:-3].replace("/", "."), SCOPES[scope][1]
        # module functions are x_<name>, methods x<sep><Class><sep><name>
        names = [f"{module}.*"] if functions is None else [f"{module}.x*{fn}__mutmut_*" for fn in functions]
        print(f"{scope}: mutmut run in {work} ...", flush=True)
        r = (
            subprocess.CompletedProcess([], 0)
            if args.score_only
            else subprocess.run(
                [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.max_children), *names],
                cwd=work,
                env=dict(os.environ, MUJOCO_GL="egl", PYTHONHASHSEED="0"),
                stdout=subprocess.DEVNULL,
            )
        )
        if r.returncode:
            raise SystemExit(f"mutmut run failed in {work} ({r.returncode})")
        results[scope] = score(work, scope, functions, equivalents)
        minutes[scope] = None if args.score_only else (time.time() - t1) / 60
        print(f"{scope}: {100 * results[scope]['score']:.1f} %", flush=True)
    text = report(results, minutes, time.time() - t0, args)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, text)
    print(text)


if __name__ == "__main__":
    main()
