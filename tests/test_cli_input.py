"""A user's mistake on any command line: one line naming it on stderr, exit status 2, nothing written.

Property-based (hypothesis): a command and one wrong argument are drawn; the
rest of the command line is valid, so the refusal must come from the drawn
argument. The commands run in-process; each refuses before it trains, rolls
out or writes anything.
"""

import ast
import contextlib
import io
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import train
from agents import enjoy, evaluate
from agents.reporting import shipped as report
from gimball_env import analytic, validation
from gimball_env import slip_sweep as sw
from test_env_input import INVALID, SCALE

TMP = Path(tempfile.mkdtemp(prefix="gimball-cli-fuzz-"))
NOT_YAML = TMP / "bad.yml"
NOT_YAML.write_text("GimBall-v0: [")
A_FILE = TMP / "a_file"
A_FILE.write_text("x")
MISSING = str(TMP / "missing")

NUMBER_TEXT = st.sampled_from(["abc", "", "1e", "--", "0x"])


@st.composite
def env_kwarg_text(draw):
    """``key=value`` text of an invalid env kwarg, as a user would type it."""
    kind = draw(st.sampled_from(["invalid value", "unknown key", "no equals"]))
    if kind == "unknown key":
        return draw(st.sampled_from(["frictoin=0.1", "Friction=0.2", "speed=1", "mu=0.1", "contact=patch"]))
    if kind == "no equals":
        return draw(st.sampled_from(["friction", "0.1", "=0.1"]))
    name = draw(st.sampled_from(sorted(INVALID)))
    value = draw(INVALID[name])
    text = repr(value)
    if isinstance(value, str):
        try:  # typed bare, "False" or "0.2" would be the bool or the number: quote those
            ast.literal_eval(value)
        except (ValueError, SyntaxError):
            text = value  # "spiral", "nope": a bare word stays a string, as parse_kv reads it
    return f"{name}={text}"


def _train_cases():
    # (a short --timesteps first: a mistake train.py failed to refuse would end in seconds, and fail the test)
    base = ["--log-dir", str(TMP / "runs"), "--no-progress", "--timesteps", "64"]
    return st.one_of(
        st.tuples(st.just("--env-kwargs"), env_kwarg_text()).map(lambda a: [*base, *a]),
        st.sampled_from(
            [
                ["--timesteps", "0"],
                ["--timesteps", "-5"],
                ["--timesteps", "1.5"],
                ["--n-envs", "0"],
                ["--n-envs", "-2"],
                ["--eval-freq", "-1"],
                ["--eval-episodes", "0"],
                ["--checkpoint-freq", "-1"],
                ["--resume", MISSING],
                ["--resume", str(A_FILE)],
                ["--hyperparams", MISSING],
                ["--hyperparams", str(NOT_YAML)],
                ["--env-id", "Nope-v0"],
                ["--vec-env", "threads"],
                ["--override"],
                ["--bogus"],
            ]
        ).map(lambda a: [*base, *a]),
        st.tuples(st.sampled_from(["--timesteps", "--n-envs", "--seed", "--eval-freq"]), NUMBER_TEXT).map(
            lambda a: [*base, *a]
        ),
    ).map(lambda argv: (train.main, "train.py", argv))


def _evaluate_cases():
    base = ["--policy", "zero", "--episodes", "1"]
    return st.one_of(
        st.tuples(st.just("--env-kwargs"), env_kwarg_text()).map(lambda a: [*base, *a]),
        st.sampled_from(
            [
                ["--episodes", "0"],
                ["--episodes", "-1"],
                ["--seed", "-1"],
                ["--friction", "-1"],
                ["--friction", "0"],
                ["--friction", "nan"],
                ["--friction", "inf"],
                ["--friction", "20"],
                ["--contact", "wheel"],
                ["--path", "spiral"],
                ["--stats", MISSING],
                ["--bogus"],
            ]
        ).map(lambda a: [*base, *a]),
        st.sampled_from(
            [["--policy", MISSING], ["--policy", str(A_FILE)], ["--policy", str(TMP)], ["--policy", "modelbased"], []]
        ),
        st.tuples(st.sampled_from(["--episodes", "--seed", "--friction"]), NUMBER_TEXT).map(lambda a: [*base, *a]),
    ).map(lambda argv: (evaluate.main, "python -m agents.evaluate", argv))


def _sweep_cases():
    base = ["--mu", "0.2", "--contact", "point", "--manoeuvre", "circle", "--out", str(TMP / "sweep"), "--no-progress"]
    return st.one_of(
        st.sampled_from(
            [
                ["--mu", "-1"],
                ["--mu", "0"],
                ["--mu", "nan"],
                ["--mu", "inf"],
                ["--mu", "11"],
                ["--contact", "wheel"],
                ["--contact", "patch:"],
                ["--contact", "patch:-2"],
                ["--contact", "patch:nan"],
                ["--manoeuvre", "spiral"],
                ["--manoeuvre", "policy"],
                ["--duration", "0"],
                ["--duration", "-3"],
                ["--duration", "1e9"],
                ["--theta", "0"],
                ["--theta", "3"],
                ["--omega-dot", "0"],
                ["--omega-end", "0"],
                ["--brake-decel", "-1"],
                ["--seeds", "-1"],
                ["--workers", "0"],
                ["--batch", "0"],
                ["--backend", "dask"],
                ["--resume", "--overwrite"],
                ["--bogus"],
                ["--manoeuvre", "policy", "--policy", MISSING],
            ]
        ).map(lambda a: [*base, *a]),
        st.tuples(st.sampled_from(["--mu", "--duration", "--theta", "--seeds", "--workers"]), NUMBER_TEXT).map(
            lambda a: [*base, *a]
        ),
    ).map(lambda argv: (sw.main, "python -m gimball_env.slip_sweep", argv))


def _other_cases():
    return st.sampled_from(
        [
            (validation.main, "python -m gimball_env.validation", ["--out", str(A_FILE / "x")]),
            (validation.main, "python -m gimball_env.validation", ["--bogus"]),
            (analytic.main, "python -m gimball_env.analytic", ["--bogus"]),
            (analytic.main, "python -m gimball_env.analytic", ["extra"]),
            (report.main, "python -m agents.report", ["--episodes", "0"]),
            (report.main, "python -m agents.report", ["--episodes", "x"]),
            (enjoy.main, "python -m agents.enjoy", [MISSING]),
            (enjoy.main, "python -m agents.enjoy", ["model-based", "--episodes", "0"]),
            (enjoy.main, "python -m agents.enjoy", ["model-based", "--video", str(TMP / "x.avi")]),
            (enjoy.main, "python -m agents.enjoy", ["model-based", "--still", str(TMP / "x.jpg")]),
            (enjoy.main, "python -m agents.enjoy", ["model-based", "--size", "0"]),
            (enjoy.main, "python -m agents.enjoy", []),
        ]
    )


CASES = st.one_of(_train_cases(), _evaluate_cases(), _sweep_cases(), _other_cases())


def _run(main, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        with pytest.raises(SystemExit) as e:
            main(argv)
    return e.value.code, err.getvalue().strip()


@settings(max_examples=80 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=CASES)
def test_a_mistake_is_one_line_and_exit_status_2(case):
    main, prog, argv = case
    before = sorted(p.name for p in TMP.rglob("*"))
    code, err = _run(main, argv)
    assert code == 2, (argv, err)
    assert len(err.splitlines()) == 1 and err.startswith(f"{prog}: error: "), (argv, err)
    assert "Traceback" not in err
    assert sorted(p.name for p in TMP.rglob("*")) == before, argv  # nothing written


@pytest.mark.parametrize(
    "main", [train.main, evaluate.main, sw.main, validation.main, analytic.main, report.main, enjoy.main]
)
def test_every_cli_honours_help(main):
    code, _ = _run(main, ["--help"])
    assert code == 0


def test_the_example_that_once_leaked_a_traceback():
    """An unknown --env-kwargs key reached gym.make and ended in a TypeError traceback."""
    code, err = _run(train.main, ["--log-dir", str(TMP / "runs"), "--env-kwargs", "frictoin=0.1"])
    assert code == 2 and "did you mean 'friction'" in err
    assert not (TMP / "runs").exists() or not any((TMP / "runs").rglob("GimBall-v0_*"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_a_worker_dies_with_its_parent_even_one_killed_with_sigkill(tmp_path):
    """gimball_env.cli.die_with_parent (every pool's worker initialiser, and the children of
    benchmarks/learners.py): a parent that starts a worker and is then SIGKILLed, as a killed
    search or pipeline is, leaves no worker running (it held CPU for 30 min once, unseen)."""
    import os
    import signal
    import subprocess
    import time

    pidfile = tmp_path / "child.pid"
    parent = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import subprocess, sys, time; from gimball_env.cli import die_with_parent; "
            "c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'], preexec_fn=die_with_parent); "
            f"open({str(pidfile)!r}, 'w').write(str(c.pid)); time.sleep(60)",
        ]
    )
    for _ in range(200):
        if pidfile.is_file() and pidfile.read_text():
            break
        time.sleep(0.05)
    child = int(pidfile.read_text())
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait(timeout=10)
    for _ in range(100):  # the kernel's signal, delivered at once; reaped by init
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            break
        with open(f"/proc/{child}/stat") as f:
            if f.read().split()[2] == "Z":  # a zombie: dead, awaiting its reaper
                break
        time.sleep(0.05)
    else:
        os.kill(child, signal.SIGKILL)
        pytest.fail("the worker outlived its SIGKILLed parent")
