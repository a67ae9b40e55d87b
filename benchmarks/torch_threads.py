"""What torch's thread count costs a shipped agent's step, alone and beside a busy core.

    python benchmarks/torch_threads.py        # -> benchmarks/results/torch_threads.md

The test suite runs a pytest-xdist worker per core (``pytest -n 2`` on the project's 2 cores), and
torch's intra-op pool has a thread per core by default: a forward pass then hands half its work to
a thread that waits for the core the other worker holds. This measures one shipped agent's
deterministic ``predict`` (the call a rollout makes each step; one observation) with 1 and 2 torch
threads, on an idle machine and beside one busy process (a Python loop standing for the other
worker), for the recurrent agent (``ppo_lstm_ice_v2``: an LSTM of 256) and an MLP one
(``ppo_robust``). Each case is timed over ``STEPS`` calls after ``WARM`` unmeasured ones, in one
process, the cases one after the other; the busy process is started before and ended after its
cases. tests/conftest.py sets one thread per test process from this (train.py and agents.evaluate
already use one).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from agents import evaluate as ev  # noqa: E402
from gimball_env.files import write_report  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "torch_threads.md"
AGENTS = ("ppo_lstm_ice_v2", "ppo_robust")
STEPS, WARM = 300, 20
BUSY = "import os, sys\nwhile os.getppid() == int(sys.argv[1]):\n    pass"  # spins while its parent lives


def per_call_ms(policy, obs) -> float:
    state, start = None, np.ones(1, bool)
    for i in range(WARM + STEPS):
        if i == WARM:
            t0 = time.perf_counter()
        _, state = policy.act(obs, state, start)
        start = np.zeros(1, bool)
    return (time.perf_counter() - t0) / STEPS * 1e3


def main() -> None:
    policies = {name: ev.SB3Policy(ROOT / "agents" / name) for name in AGENTS}
    obs = {name: np.zeros((1, *p.model.observation_space.shape), np.float32) for name, p in policies.items()}
    rows = []
    for beside in ("idle", "one busy process"):
        busy = None
        if beside != "idle":
            # (it spins until this process ends, however it ends: a busy loop left behind holds a
            # core and slows whatever runs next, unseen)
            busy = subprocess.Popen([sys.executable, "-c", BUSY, str(os.getpid())])
            time.sleep(1.0)
        try:
            for name, policy in policies.items():
                times = {}
                for n in (1, 2):
                    torch.set_num_threads(n)
                    times[n] = per_call_ms(policy, obs[name])
                rows.append((beside, name, times[1], times[2]))
        finally:
            if busy is not None:
                busy.kill()
                busy.wait()
    lines = [
        "# torch threads: a shipped agent's predict per step",
        "",
        f"`python benchmarks/torch_threads.py` (see its docstring; Python {platform.python_version()}, torch "
        f"{torch.__version__}, {len(os.sched_getaffinity(0))} cores): one deterministic "
        f"predict of one observation, the mean over {STEPS} calls.",
        "",
        "| machine | agent | 1 thread (ms) | 2 threads (ms) | 2 threads / 1 |",
        "|---|---|---:|---:|---:|",
    ]
    lines += [f"| {b} | {a} | {one:.3f} | {two:.3f} | {two / one:.1f}× |" for b, a, one, two in rows]
    write_report(OUT, lines)


if __name__ == "__main__":
    main()
