"""The sweep's cells: one :class:`Cell` per (manoeuvre, contact, mu, seed), every setting validated."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, fields

import numpy as np

from gimball_env.checks import choice, integer, real
from gimball_env.params import MAX_FRICTION, ContactParams

MANOEUVRES = ("circle", "brake", "ramp", "onset", "policy")
MAX_DURATION = 120.0  # s of rig time per cell: 480 000 rig steps, 7.7 MB of commands per cell
BRAKE_HOLD = 1.0  # s at omega_end before the brake starts


@dataclass(frozen=True)
class Cell:
    """One run of the sweep. Every field changes its result, and every field is in :attr:`key`."""

    mu: float
    contact: str  # "point" or "patch:<diameter in mm>"
    manoeuvre: str
    seed: int = 0
    theta: float = 0.2
    omega_dot: float = 1.0
    omega_end: float = 1.0
    duration: float = 10.0
    brake_decel: float = 4.0
    policy: str | None = None

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        set_("mu", real("mu", self.mu, lo=0.0, hi=MAX_FRICTION))
        set_("contact", parse_contact(self.contact))
        choice("manoeuvre", self.manoeuvre, MANOEUVRES)
        set_("seed", integer("seed", self.seed, lo=0, hi=2**32 - 1))
        set_("theta", real("theta", self.theta, lo=0.0, hi=1.2))  # the rig's lean (rad)
        set_("omega_dot", real("omega_dot", self.omega_dot, lo=0.0, hi=100.0))
        set_("omega_end", real("omega_end", self.omega_end, lo=0.0, hi=100.0))
        set_("duration", real("duration", self.duration, lo=0.0, hi=MAX_DURATION))
        set_("brake_decel", real("brake_decel", self.brake_decel, lo=0.0, hi=100.0))
        if self.policy is not None and not isinstance(self.policy, str):
            raise TypeError(f"policy must be a path or 'model-based', got {self.policy!r}")
        if self.manoeuvre == "policy" and not self.policy:
            raise ValueError("manoeuvre 'policy' needs policy= (an SB3 .zip / run dir, or 'model-based')")
        accel = self.omega_end / (self.omega_dot * 0.95)  # the slowest seed's acceleration time
        if self.manoeuvre == "onset" and accel + 0.05 > MAX_DURATION:
            raise ValueError(f"omega_end / omega_dot must be <= {MAX_DURATION - 0.05:g} s for an onset scan, "
                             f"got {self.omega_end:g} / {self.omega_dot:g}")  # fmt: skip
        if self.manoeuvre == "brake":
            need = accel + BRAKE_HOLD + self.omega_end / self.brake_decel
            if self.duration < need:
                raise ValueError(f"duration must cover the brake manoeuvre (accelerate, hold {BRAKE_HOLD:g} s, "
                                 f"brake to rest): >= {need:.3g} s, got {self.duration:g}")  # fmt: skip

    @property
    def key(self) -> str:
        """Every setting of the cell, exactly (repr of each float): a resumed sweep can only
        reuse a row computed with the same settings."""
        parts = [self.manoeuvre, self.contact]
        for f in fields(self):
            if f.name not in ("manoeuvre", "contact"):
                v = getattr(self, f.name)
                parts.append(f"{f.name}={v!r}" if not isinstance(v, float) else f"{f.name}={float(v)!r}")
        return "|".join(parts)

    def contact_params(self, diameter_mm: float | None = None) -> ContactParams:
        if self.contact == "point":
            return ContactParams("point", self.mu)
        d = float(self.contact.split(":", 1)[1]) if diameter_mm is None else diameter_mm
        return ContactParams("patch", self.mu, d * 1e-3)

    def jittered(self) -> tuple[float, float]:
        """(theta, omega_dot): nominal for seed 0, else within +-5 % (a neighbourhood of the manoeuvre)."""
        if self.seed == 0:
            return self.theta, self.omega_dot
        rng = np.random.default_rng(self.seed)
        return self.theta * rng.uniform(0.95, 1.05), self.omega_dot * rng.uniform(0.95, 1.05)


def parse_contact(spec: str) -> str:
    if not isinstance(spec, str):
        raise TypeError(f"contact must be 'point' or 'patch:<diameter mm>', got {spec!r}")
    if spec == "point":
        return spec
    if spec.startswith("patch:"):
        try:
            d = float(spec.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"contact must be 'point' or 'patch:<diameter mm>', got {spec!r}") from None
        if not (math.isfinite(d) and 0 < d <= 200):
            raise ValueError(f"contact patch diameter must be in (0, 200] mm, got {spec!r}")
        return f"patch:{d:g}"
    raise ValueError(f"contact must be 'point' or 'patch:<diameter mm>', got {spec!r}")


def make_grid(mus, contacts, manoeuvres, seeds=(0,), **kw) -> list[Cell]:
    """All cells of the grid, validated (every list non-empty, every setting in range)."""
    for name, values in (("mu", mus), ("contact", contacts), ("manoeuvre", manoeuvres), ("seeds", seeds)):
        if len(values) == 0:
            raise ValueError(f"{name} must be a non-empty list")
    for m in manoeuvres:
        choice("manoeuvre", m, MANOEUVRES)
    contacts = [parse_contact(c) for c in contacts]
    cells = []
    for man in manoeuvres:
        for c in contacts:
            if man == "onset" and c != contacts[0] and not c.startswith("patch"):
                continue
            for mu in mus:
                for s in seeds:
                    # an onset scan chooses its own diameters: one cell per mu, whatever the contact list
                    cells.append(Cell(mu, "patch:1" if man == "onset" else c, man, s, **kw))
    # deduplicate (onset); drop patches below MuJoCo's torsion floor (mu d / 3 < 1e-5 m) with a warning
    seen, out, dropped = set(), [], []
    for c in cells:
        if c.key in seen:
            continue
        seen.add(c.key)
        if c.manoeuvre != "onset":
            try:
                c.contact_params()
            except ValueError:
                dropped.append(c.key)
                continue
        out.append(c)
    if dropped:
        warnings.warn(f"slip sweep: {len(dropped)} cells dropped, patch below MuJoCo's torsion floor: {dropped}")
    if not out:
        raise ValueError("the grid has no valid cell (every patch is below MuJoCo's torsion floor)")
    return out
