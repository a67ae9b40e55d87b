"""``python -m gimball_env.slip_sweep``: run a grid, record it crash-safely, report it.

Exit status: 0 done; 2 a mistake in the command (one line says which); 1 the
output could not be written (the cells recorded before are kept); 128 + the
signal number after SIGINT / SIGTERM (the finished cells are recorded: rerun
with ``--resume`` to compute the rest).
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

from gimball_env.cli import ArgumentParser, console_entry, UsageError, run as run_cli
from gimball_env.slip_sweep import store
from gimball_env.slip_sweep.grid import MANOEUVRES, make_grid
from gimball_env.slip_sweep.reporting import plots, report
from gimball_env.slip_sweep.simulate import BACKENDS, Stopped, run_sweep


def build_parser():
    ap = ArgumentParser(
        prog="python -m gimball_env.slip_sweep", description="Slip across friction settings (GimBall lean rig and env)"
    )
    ap.add_argument("--mu", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.4, 0.8], help="friction coefficients")
    ap.add_argument(
        "--contact",
        nargs="+",
        default=["point", "patch:0.5", "patch:1", "patch:2"],
        help="'point' or 'patch:<diameter mm>'",
    )
    ap.add_argument(
        "--manoeuvre",
        nargs="+",
        default=["circle", "brake", "ramp", "onset"],
        choices=MANOEUVRES,
        metavar="MANOEUVRE",
        help=f"any of {', '.join(MANOEUVRES)}",
    )
    ap.add_argument(
        "--seeds", type=int, nargs="+", default=[0], help="0: the nominal manoeuvre; others jitter it by 5 %%"
    )
    ap.add_argument("--duration", type=float, default=10.0, help="s per scripted run or policy episode")
    ap.add_argument("--theta", type=float, default=0.2, help="the rig's lean (rad)")
    ap.add_argument("--omega-dot", type=float, default=1.0, help="rolling acceleration (rad/s^2)")
    ap.add_argument("--omega-end", type=float, default=1.0, help="final rolling rate (rad/s)")
    ap.add_argument("--brake-decel", type=float, default=4.0, help="brake deceleration (rad/s^2)")
    ap.add_argument(
        "--ice-mu",
        type=float,
        nargs="+",
        default=[0.02],
        help="friction on the ice of the ice_brake / ice_turn manoeuvres, one cell each (--mu: the floor before it)",
    )
    ap.add_argument("--policy", default=None, help="for manoeuvre 'policy': SB3 zip / run dir, or 'model-based'")
    ap.add_argument(
        "--backend", choices=BACKENDS, default="process", help="process (fastest here), rollout (threads), ray"
    )
    ap.add_argument("--workers", type=int, default=None, help="processes / threads (default: the CPU count)")
    ap.add_argument("--batch", type=int, default=25, help="cells per batch: the table is saved after each")
    ap.add_argument("--address", default=None, help="Ray cluster address (backend ray)")
    ap.add_argument("--out", type=Path, default=Path("slip_sweep_out"), help="output folder")
    ap.add_argument("--resume", action="store_true", help="keep the cells already in <out>/cells.csv")
    ap.add_argument("--overwrite", action="store_true", help="replace an existing <out>/cells.csv")
    ap.add_argument("--no-plots", action="store_true", help="no PNGs")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv=None):
    return run_cli("python -m gimball_env.slip_sweep", command, argv)


def command(argv=None, policies=None, prog: str = "python -m gimball_env.slip_sweep"):
    """The command. ``policies``: what runs policy cells, the agents package's
    (``agents.sweep``, whose ``python -m agents.sweep`` is this command with it): an object
    with ``check_policy(spec) -> digest`` (refusing a policy that cannot be loaded) and
    ``policy_rows`` (:func:`gimball_env.slip_sweep.simulate.run_cells`). Without it, policy
    cells are refused: this package sits below the agents."""
    ap = build_parser()
    ap.prog = prog
    args = ap.parse_args(argv)
    cells = _checked_grid(args)
    settings = _settings(args, policies)
    csv_path = args.out / "cells.csv"
    rows = _rows_so_far(args, settings, csv_path)
    keys = [c.key for c in cells]
    done = {r["cell"] for r in rows}
    todo = [c for c in cells if c.key not in done]
    args.out.mkdir(parents=True, exist_ok=True)
    invocation = {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}
    store.write_settings(args.out, settings, {**invocation, "cells": len(cells), "skipped": len(cells) - len(todo)})
    if not args.resume or not csv_path.exists():
        store.write_table(csv_path, store.ordered(rows, keys))
    t0 = time.time()
    _run_recording(args, todo, rows, keys, csv_path, len(cells), policies)
    wall = time.time() - t0
    store.write_table(csv_path, store.ordered(rows, keys))
    rows = store.read_csv(csv_path)
    print(
        f"{len(todo)} cells run ({len(cells) - len(todo)} skipped) in {wall:.1f} s"
        f" ({len(todo) / wall if wall > 0 and todo else 0:.1f} cells/s, backend {args.backend}); wrote {csv_path}"
    )
    from gimball_env.files import atomic_write_text

    atomic_write_text(args.out / "report.md", report(rows))
    if not args.no_plots:
        plots(rows, args.out)
        print(f"plots: {args.out}/slip_vs_mu.png, onset_map.png, onset_speed.png; report: {args.out}/report.md")
    return rows


def _checked_grid(args) -> list:
    """The sweep's cells from the arguments, every mistake a UsageError before anything runs."""
    if args.resume and args.overwrite:
        raise UsageError("--resume and --overwrite exclude each other")
    for name in ("workers", "batch"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise UsageError(f"--{name} must be >= 1, got {value}")
    try:
        return make_grid(
            args.mu,
            args.contact,
            args.manoeuvre,
            args.seeds,
            duration=args.duration,
            theta=args.theta,
            omega_dot=args.omega_dot,
            omega_end=args.omega_end,
            brake_decel=args.brake_decel,
            policy=args.policy,
            ice_mu=args.ice_mu,
        )
    except (TypeError, ValueError) as e:
        raise UsageError(str(e)) from None


def _settings(args, policies) -> dict:
    """What the results depend on (a resume must match it), the policy's digest included."""
    settings = store.result_settings(args)
    if args.policy is not None and "policy" in args.manoeuvre:
        if policies is None:
            raise UsageError(
                "--manoeuvre policy runs trained policies, which live in the agents package: "
                "python -m agents.sweep takes the same flags (so does gimball-sweep)"
            )
        # a missing or unreadable policy is refused before anything runs; the same path may hold a
        # retrained model: a resume must not reuse rows of the old one
        settings["policy_sha256"] = policies.check_policy(args.policy)
    return settings


def _rows_so_far(args, settings: dict, csv_path: Path) -> list:
    """The rows a ``--resume`` continues (checked against ``settings``; damaged rows dropped and
    said), else none, refusing to replace a table without ``--overwrite``."""
    rows = []
    if args.resume:
        try:
            store.check_resume(args.out, settings)
            rows, damaged = store.read_rows(csv_path)
        except store.StoreError as e:
            raise UsageError(str(e)) from None
        if damaged:
            print(
                f"slip_sweep: {len(damaged)} damaged rows in {csv_path} will be computed again: {damaged}",
                file=sys.stderr,
            )
    elif csv_path.exists() and not args.overwrite:
        raise UsageError(
            f"{csv_path} exists: pass --resume to continue it, --overwrite to replace it, or another --out"
        )
    return rows


class _WriteFailed(Exception):
    pass


def _run_recording(args, todo, rows: list, keys, csv_path: Path, n_cells: int, policies) -> None:
    """Run ``todo``, each batch of rows appended to ``rows`` and the table rewritten (write, then
    rename); SIGINT or SIGTERM stops it with the cells so far recorded (exit 128 + the signal),
    a failed write with the last complete table kept (exit 1)."""

    def record(new_rows):
        rows.extend({k: store._text(v) for k, v in r.items()} for r in new_rows)
        try:
            store.write_table(csv_path, store.ordered(rows, keys))
        except OSError as e:  # the table on disk is still the last complete one
            raise _WriteFailed(e.strerror or str(e)) from None

    # SIGINT / SIGTERM ask the sweep to stop (polled by run_sweep): no exception is raised
    # inside the pool's locks, and the workers are terminated on the way out
    received = []
    old = {
        sig: signal.signal(sig, lambda signum, frame: received.append(signum))
        for sig in (signal.SIGTERM, signal.SIGINT)
    }
    try:
        run_sweep(
            todo,
            args.backend,
            args.workers,
            args.address,
            progress=not args.no_progress,
            on_rows=record,
            batch=args.batch,
            stop=lambda: bool(received),
            policy_rows=None if policies is None else policies.policy_rows,
        )
        if received:
            raise Stopped()
    except Stopped:
        signum = received[0]
        recorded = len(set(keys) & {r["cell"] for r in rows})
        print(
            f"\nslip_sweep: stopped by {signal.Signals(signum).name}: {recorded} of "
            f"{n_cells} cells are recorded in {csv_path}; rerun with --resume to compute the rest",
            file=sys.stderr,
        )
        raise SystemExit(128 + signum) from None
    except _WriteFailed as e:
        print(f"slip_sweep: cannot write {csv_path}: {e}; the cells recorded before are kept", file=sys.stderr)
        raise SystemExit(1) from None
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


cli = console_entry(main)  # the console script (pyproject.toml)
