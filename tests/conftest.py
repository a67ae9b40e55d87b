import os
import shutil
import sys

import pytest

# Headless rendering on machines without a display (MuJoCo's EGL backend works here).
os.environ.setdefault("MUJOCO_GL", "egl")

# One thread for torch's and the BLAS libraries' own pools in each test process (and, through the
# environment, in the CLIs the tests start), as train.py and agents.evaluate decide for theirs:
# the suite runs a pytest-xdist worker per core, and a torch op's second thread then waits for the
# core the other worker holds. Beside one busy process a shipped agent's predict took 4.8x (the
# LSTM) and 6.8x (an MLP) as long on 2 threads as on 1, and 1.1-1.2x when idle
# (benchmarks/results/torch_threads.md). Set before torch is imported (it reads OMP_NUM_THREADS
# once); a value the caller set is kept.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
if "torch" in sys.modules:  # (imported by a plugin before this file: set it there too)
    sys.modules["torch"].set_num_threads(int(os.environ["OMP_NUM_THREADS"]))


@pytest.fixture
def refused(capsys):
    """``refused(main, argv, prog)``: the command refuses ``argv`` as a user's mistake --
    exit status 2 and exactly one line on stderr, ``<prog>: error: ...`` -- and returns that line."""

    def check(main, argv, prog):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith(f"{prog}: error: "), err
        return err

    return check


def _model_members(path):
    import json
    import zipfile

    with zipfile.ZipFile(path) as z:
        members = {i.filename: z.read(i) for i in z.infolist()}
    return json.loads(members.pop("data")), members


@pytest.fixture
def same_model():
    """``same_model(shipped, trained)``: the shipped SB3 zip holds the trained one's weights,
    optimiser, variables and fields byte for byte, except ``tensorboard_log``, which
    agents.ship sets to null (it names the training machine's folder)."""

    def check(shipped, trained):
        fields, members = _model_members(shipped)
        want_fields, want_members = _model_members(trained)
        assert members == want_members  # policy.pth, policy.optimizer.pth, ... unchanged
        assert fields.pop("tensorboard_log") is None
        want_fields.pop("tensorboard_log", None)
        assert fields == want_fields

    return check


@pytest.fixture
def on_a_window():
    """``on_a_window(cmd)``: the command line that runs ``cmd`` where it can open a window: as it
    is on a display, else under Xvfb (``xvfb-run``, which .ci/run installs); skips where neither.
    Each pytest-xdist worker starts its search for a free X display at a number of its own:
    ``xvfb-run -a`` alone starts every search at 99, and two workers opening windows at once
    (tests/test_env.py and tests/test_enjoy.py, one per worker under ``-n 2``) can both find 99
    free and then collide on it."""

    def wrap(cmd):
        if os.environ.get("DISPLAY"):
            return list(cmd)
        if shutil.which("xvfb-run") is None:
            pytest.skip("no DISPLAY and no xvfb-run: cannot open a window for render_mode='human'")
        worker = os.environ.get("PYTEST_XDIST_WORKER", "gw-1")  # "gw0", "gw1", ...; none without -n
        start = 200 + 20 * (int(worker[2:]) + 1)
        return ["xvfb-run", "-a", "-n", str(start), *cmd]

    return wrap


# The longest test files first (their test time summed, `pytest -n 0 --durations=0`: on 2026-12-25
# test_agents 77 s, test_baselines 68, test_reference 62, test_train 55, test_validation 35,
# test_slip_sweep 32, test_vector 30, test_packaging 16, test_rollout 13, every other file under
# 10): under `-n 2 --dist loadfile --no-loadscope-reorder` (pyproject.toml) the files are handed
# to the workers in collection order, and a long file of few tests handed out last (xdist's own
# order puts the files with most tests first: test_validation.py came last) left one worker
# running alone at the end. Within a file the order is unchanged.
LONGEST_FIRST = (
    "test_agents.py",
    "test_baselines.py",
    "test_reference.py",
    "test_train.py",
    "test_validation.py",
    "test_slip_sweep.py",
    "test_vector.py",
    "test_packaging.py",
    "test_rollout.py",
)


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # (stable: a file's own order kept)
