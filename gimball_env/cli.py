"""Command-line helpers shared by every command: train.py, the agents', the package's.

A user's mistake (an unknown or invalid ``--env-kwargs`` entry, a missing or
unreadable file, an incompatible policy) is a :class:`UsageError`: the
command prints it as one line, ``<prog>: error: <what is wrong>``, and exits
with status 2, as argparse does for a bad flag. Tracebacks are left for bugs.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import signal
import sys
from typing import Callable


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` shows every option's default: appended unless the help text already says it."""

    def _get_help_string(self, action):
        text = action.help or ""
        if (
            "default" in text
            or action.default in (None, argparse.SUPPRESS)
            or action.option_strings == []
            or isinstance(action, (argparse._HelpAction, argparse._StoreTrueAction))
        ):
            return text
        default = " ".join(map(str, action.default)) if isinstance(action.default, (list, tuple)) else action.default
        return f"{text} (default: {default})".strip()


class ArgumentParser(argparse.ArgumentParser):
    """argparse with every default in ``--help`` and a bad flag reported in one line (exit 2)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


class UsageError(ValueError):
    """A mistake in what the user asked for; printed as one line, exit status 2.

    A ValueError, so that library callers who catch bad input keep catching it."""


def parse_kv(items: list[str] | None, flag: str = "--env-kwargs") -> dict:
    """``["friction=0.1", "contact_model=patch", "friction=(0.05, 1.0)"]`` -> dict.

    Values are Python literals where they parse as one, strings otherwise."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UsageError(f"{flag}: expected key=value, got {item!r}")
        key, value = item.split("=", 1)
        if not key.isidentifier():
            raise UsageError(f"{flag}: {key!r} is not a parameter name (in {item!r})")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            out[key] = value
    return out


def check_kwargs(kwargs: dict, flag: str = "--env-kwargs"):
    from gimball_env.task import check_env_kwargs

    try:
        check_env_kwargs(kwargs)
    except (TypeError, ValueError) as e:
        raise UsageError(f"{flag}: {e}") from None


def console_entry(main: Callable) -> Callable:
    """A console-script entry point for ``main``: its return value is for library callers (a
    run folder, table rows); a console script must return an exit status, 0 here."""

    def entry():
        main()
        return 0

    entry.__doc__ = main.__doc__
    return entry


def run(prog: str, main: Callable, argv=None):
    """Run ``main(argv)``; a UsageError becomes one line on stderr and exit status 2."""
    try:
        return main(argv)
    except UsageError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None


def die_with_parent() -> None:
    """On Linux, have the kernel kill this process when its parent dies, even a parent killed
    with SIGKILL (PR_SET_PDEATHSIG): a worker never outlives the command that started it."""
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
        except OSError:
            pass


def pool_worker_init() -> None:
    """A process pool's worker: Ctrl-C is the parent's to handle (it stops the pool); SIGTERM,
    which the pool sends to stop them (``Pool.terminate``), ends them (a forked worker inherits
    the parent's handler); and it dies with its parent (:func:`die_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent()


def die_with(pid: int) -> None:
    """Have this process killed (SIGKILL) as soon as process ``pid`` ends, also where ``pid`` is
    not its parent: a fork server's worker and the driver whose pool it serves (the fork server
    lives on while any worker does, so :func:`die_with_parent` alone would keep them both). A
    daemon thread waits on a pidfd of ``pid`` (Linux 5.3+; elsewhere nothing is done)."""
    import os
    import select
    import threading

    if not hasattr(os, "pidfd_open"):
        return
    try:
        fd = os.pidfd_open(pid)
    except ProcessLookupError:  # (gone already)
        os.kill(os.getpid(), signal.SIGKILL)
    except OSError:
        return

    def wait():
        select.select([fd], [], [])
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=wait, name=f"die-with-{pid}", daemon=True).start()


def job_pool_worker_init(driver: int | None = None) -> None:
    """A worker of a pool whose jobs stop on SIGTERM (:func:`sigterm_stops_job`; the pipeline's
    trainings): as :func:`pool_worker_init`, but SIGTERM is ignored while it waits for a job, and
    the pool's own end (its shutdown's None job) is how it leaves; and it dies with ``driver``
    (:func:`die_with`), the process whose pool it is. A stop sends SIGTERM to every worker; an
    idle one that died of it could die holding the pool's queue lock (the idle ones wait for a
    job holding it), and then a worker still running could never take its way out and the
    pool's shutdown hung."""
    pool_worker_init()
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if driver is not None:
        die_with(driver)


@contextlib.contextmanager
def sigterm_stops_job():
    """In a pool worker, while a job runs: SIGTERM raises KeyboardInterrupt("SIGTERM") in it, as
    Ctrl-C would (a training under way saves its model: its own handler, set inside, does so);
    once the job ends, SIGTERM is ignored again (:func:`job_pool_worker_init`)."""

    def stop(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt("SIGTERM")

    signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
