"""The sweep's results store: ``cells.csv`` and ``settings.json``, crash-safe.

- **A cell is recorded completely or not at all.** After every batch the whole
  table is rewritten to a temporary file and renamed over ``cells.csv``
  (:func:`gimball_env.files.atomic_write`): a kill at any instant (SIGTERM,
  SIGKILL, a full disk) leaves the previous table or the new one.
- **Every row carries a checksum** of its fields (the last column,
  ``row_checksum``), so a row damaged outside the sweep (a truncated copy, a
  line that lost its last characters, a hand edit) is detected when the table
  is read: it is reported and its cell computed again, never kept.
- **Rows are kept in grid order**: the rows of the current grid in the order of
  the grid, then rows of earlier sweeps' cells, in the order they were found.
  An interrupted sweep resumed gives the same file as one that ran through.
- **A resumed sweep runs on the stored settings**: ``settings.json`` records
  every setting that changes a result (:data:`RESULT_SETTINGS`); ``--resume``
  with another value is refused, naming what differs. Each cell's key
  (:attr:`~gimball_env.slip_sweep.grid.Cell.key`) also holds all of its
  settings, so a row can only ever be reused for the cell it was computed for.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import warnings
from pathlib import Path

from gimball_env.files import atomic_write_text

DATA_COLUMNS = [
    "cell",
    "mu",
    "contact_model",
    "patch_diameter_mm",
    "manoeuvre",
    "seed",
    "theta",
    "omega_dot",
    "omega_end",
    "duration",
    "slip_mean",
    "slip_max",
    "spin_slip_mean",
    "spin_slip_max",
    "first_slip_time",
    "slip_fraction",
    "friction_usage_max",
    "radius_measured",
    "radius_kinematic",
    "radius_dynamic",
    "radius_err_kinematic",
    "radius_err_dynamic",
    "left_path",
    "onset_speed",
    "pred_mu_a",
    "pred_d_linear_mm",
    "pred_d_elliptic_mm",
    "pred_onset_speed",
    "onset_d_mm",
    "progress_m",
    "cross_track_mean",
    # on the ice (the ice manoeuvres' disc; a policy episode's friction zones): time on it, the
    # first step on it, slip there, and the analytic prediction of the ice manoeuvres
    "ice_mu",
    "ice_time",
    "ice_entry_time",
    "ice_slip_mean",
    "ice_slip_fraction",
    "ice_first_slip_time",
    "pred_ice_entry_time",
    "pred_ice_mu_a",
    "pred_ice_slip",
    "pred_ice_slip_time",
]
COLUMNS = DATA_COLUMNS + ["row_checksum"]
STORE_VERSION = 4  # 2: row checksums, full cell keys; 3: policy progress and cross-track columns; 4: ice columns
# The settings that change a cell's result (the rig's own numerics are fixed by the
# code: gimball_env.rig.RIG_SIM, recorded under "rig").
RESULT_SETTINGS = (
    "duration",
    "theta",
    "omega_dot",
    "omega_end",
    "brake_decel",
    "policy",
)  # (ice_mu, like mu, is a grid axis: in each cell key)


class StoreError(Exception):
    """The output folder holds something a resume must not build on."""


def _text(value) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    return str(value)


def checksum(values: list[str]) -> str:
    return hashlib.sha256("\x1f".join(values).encode("utf-8")).hexdigest()[:16]


def render(rows: list[dict]) -> str:
    """The CSV text of ``rows`` (dicts of DATA_COLUMNS), each with its checksum."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        values = [_text(r.get(k, math.nan)) for k in DATA_COLUMNS]
        w.writerow(values + [checksum(values)])
    return buf.getvalue()


def read_csv(path: Path) -> list[dict]:
    """The intact rows of ``cells.csv`` as dicts of strings (damaged rows warned about and dropped)."""
    rows, damaged = read_rows(path)
    if damaged:
        warnings.warn(f"{path}: {len(damaged)} damaged rows ignored (their cells will be computed again): {damaged}")
    return rows


def read_rows(path: Path) -> tuple[list[dict], list[str]]:
    """(intact rows, descriptions of the damaged ones). A missing or empty file holds no rows."""
    path = Path(path)
    if not path.exists():
        return [], []
    text = path.read_text(encoding="utf-8", errors="replace")
    if not text.strip():
        return [], []
    lines = text.split("\n")
    header = lines[0]
    expected = ",".join(COLUMNS)
    if header != expected:
        if expected.startswith(header) and len(lines) <= 2 and not "".join(lines[1:]).strip():
            return [], []  # a header cut short: nothing was recorded
        if header.split(",") == DATA_COLUMNS:
            raise StoreError(
                f"{path} was written by an older version of the sweep (no row checksums): its rows "
                "cannot be checked. Move it away or use another --out"
            )
        if header.startswith("cell,mu,"):
            raise StoreError(
                f"{path} was written by another version of the sweep (its columns differ from this "
                "version's): move it away or use another --out"
            )
        raise StoreError(f"{path} is not a slip-sweep table (its header is not the sweep's columns)")
    rows, damaged = [], []
    for n, fields in enumerate(csv.reader(io.StringIO("\n".join(lines[1:]))), start=2):
        if not fields:
            continue
        if len(fields) != len(COLUMNS) or checksum(fields[:-1]) != fields[-1]:
            damaged.append(f"line {n} ({fields[0][:60] if fields else ''})")
            continue
        rows.append(dict(zip(COLUMNS, fields)))
    return rows, damaged


def write_table(path: Path, rows: list[dict]):
    atomic_write_text(path, render(rows))


def ordered(rows: list[dict], keys: list[str]) -> list[dict]:
    """One row per cell key: the grid's in grid order, then the others in their order."""
    by_key = {}
    for r in rows:
        by_key.setdefault(r["cell"], r)  # the first one found wins (there is one in a table we wrote)
    grid = [by_key[k] for k in keys if k in by_key]
    in_grid = set(keys)
    return grid + [r for k, r in by_key.items() if k not in in_grid]


def result_settings(args_or_cell) -> dict:
    from gimball_env.rig import RIG_SIM

    settings = {k: getattr(args_or_cell, k) for k in RESULT_SETTINGS}
    settings["rig"] = {
        "timestep": RIG_SIM.timestep,
        "integrator": RIG_SIM.integrator,
        "solref_factor": RIG_SIM.solref_factor,
    }
    settings["store_version"] = STORE_VERSION
    return settings


def check_resume(out: Path, settings: dict):
    """Refuse to resume onto results computed with other settings (StoreError, naming them)."""
    path = Path(out) / "settings.json"
    if not path.exists():
        if (Path(out) / "cells.csv").exists():
            raise StoreError(f"{out}/cells.csv has no settings.json beside it: cannot tell how its rows were computed")
        return
    try:
        stored = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise StoreError(f"{path} is not readable JSON ({e}); move it away or use another --out") from None
    stored = stored.get("results", stored)  # version 1 kept the settings at the top level
    diff = [
        f"{k}: {stored.get(k, '<absent>')!r} in {path.name}, {v!r} now"
        for k, v in settings.items()
        if stored.get(k, "<absent>") != v
    ]
    if diff:
        raise StoreError(
            f"--resume: {out} holds results computed with other settings ({'; '.join(diff)}). "
            "Rerun with the stored settings, or use another --out"
        )


def write_settings(out: Path, settings: dict, invocation: dict):
    atomic_write_text(
        Path(out) / "settings.json", json.dumps({"results": settings, "invocation": invocation}, indent=1)
    )
