"""The sweep's cells: one :class:`Cell` per (manoeuvre, contact, mu, seed), every setting validated."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, fields

import numpy as np

from gimball_env.checks import choice, integer, real
from gimball_env.params import MAX_FRICTION, ContactParams

MANOEUVRES = ("circle", "brake", "ramp", "onset", "policy", "ice_brake", "ice_turn")
ICE_MANOEUVRES = ("ice_brake", "ice_turn")  # the rig rolls from the floor (mu) onto ice (ice_mu)
MAX_DURATION = 120.0  # s of rig time per cell: 480 000 rig steps, 7.7 MB of commands per cell
BRAKE_HOLD = 1.0  # s at omega_end before the brake starts
# Where the ice begins (the ice manoeuvres): the point the rig reaches ICE_BRAKE_LEAD s before
# its brake starts (ice_brake: it rolls onto the ice at speed, then brakes on it), or
# ICE_TURN_AFTER s after it reaches omega_end (ice_turn: it turns onto the ice at steady speed).
# The ice is a disc of ICE_RADIUS whose edge passes through that point, its centre straight
# ahead: the rig crosses the edge there at right angles and stays on the ice for the rest of
# a straight run, or for nearly all of a turn's next revolution.
ICE_BRAKE_LEAD = 0.5  # s
ICE_TURN_AFTER = 1.0  # s
ICE_TURN_MIN_ON_ICE = 1.0  # s an ice_turn cell must last past its entry
ICE_RADIUS = 50.0  # m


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
    ice_mu: float | None = None  # the ice manoeuvres' friction on the ice (mu is the floor's before it)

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
        if self.manoeuvre in ICE_MANOEUVRES:
            if self.ice_mu is None:
                raise ValueError(f"manoeuvre {self.manoeuvre!r} needs ice_mu= (the friction on the ice)")
            set_("ice_mu", real("ice_mu", self.ice_mu, lo=0.0, hi=MAX_FRICTION))
            if self.ice_mu <= 0.0:
                raise ValueError(f"ice_mu must be > 0, got {self.ice_mu!r}")
        elif self.ice_mu is not None:
            set_("ice_mu", None)  # (no ice in this manoeuvre: the cell does not depend on it)
        if self.manoeuvre == "policy" and not self.policy:
            raise ValueError("manoeuvre 'policy' needs policy= (an SB3 .zip / run dir, or 'model-based')")
        accel = self.omega_end / (self.omega_dot * 0.95)  # the slowest seed's acceleration time
        if self.manoeuvre == "onset" and accel + 0.05 > MAX_DURATION:
            raise ValueError(
                f"omega_end / omega_dot must be <= {MAX_DURATION - 0.05:g} s for an onset scan, "
                f"got {self.omega_end:g} / {self.omega_dot:g}"
            )
        if self.manoeuvre == "ice_turn" and self.duration < accel + ICE_TURN_AFTER + ICE_TURN_MIN_ON_ICE:
            raise ValueError(
                f"duration must cover the ice turn (accelerate, {ICE_TURN_AFTER:g} s to the ice, "
                f"{ICE_TURN_MIN_ON_ICE:g} s on it): >= {accel + ICE_TURN_AFTER + ICE_TURN_MIN_ON_ICE:.3g} s, "
                f"got {self.duration:g}"
            )
        if self.manoeuvre in ("brake", "ice_brake"):
            need = accel + BRAKE_HOLD + self.omega_end / self.brake_decel
            if self.duration < need:
                raise ValueError(
                    f"duration must cover the brake manoeuvre (accelerate, hold {BRAKE_HOLD:g} s, "
                    f"brake to rest): >= {need:.3g} s, got {self.duration:g}"
                )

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

    def ice_contact_params(self, contact: ContactParams | None = None) -> ContactParams:
        """The contact on the ice: the cell's own (or ``contact``) with ice_mu."""
        return (contact or self.contact_params()).replace(friction=self.ice_mu)

    def jittered(self) -> tuple[float, float]:
        """(theta, omega_dot): nominal for seed 0, else within +-5 % (a neighbourhood of the manoeuvre)."""
        if self.seed == 0:
            return self.theta, self.omega_dot
        rng = np.random.default_rng(self.seed)
        return self.theta * rng.uniform(0.95, 1.05), self.omega_dot * rng.uniform(0.95, 1.05)

    def ice_entry_time(self, omega_dot: float) -> float:
        """When the rig reaches the ice's edge (ice manoeuvres), for its (jittered) acceleration."""
        ta = self.omega_end / omega_dot
        return ta + BRAKE_HOLD - ICE_BRAKE_LEAD if self.manoeuvre == "ice_brake" else ta + ICE_TURN_AFTER

    def ice_zone(self, theta: float, omega_dot: float, k: float, radius: float) -> tuple[float, float, float]:
        """The ice disc (x, y, radius) of an ice manoeuvre: its edge where the analytic path
        (22-25, Omega = k omega from the origin heading +x) is at ``ice_entry_time``, its centre
        ICE_RADIUS straight ahead of that point."""
        from gimball_env import analytic as an

        t_e = self.ice_entry_time(omega_dot)
        profile = an.AccelerationProfile(accel=omega_dot, accel_time=self.omega_end / omega_dot)
        if k * profile.angle(t_e) < 1e-9:  # (no lean: a straight run along x)
            x, y, phi = radius * math.cos(theta) * float(profile.angle(t_e)), 0.0, 0.0
        else:
            phi, x, y = (float(v) for v in an.trajectory(t_e, k, theta, radius, profile))
        return x + ICE_RADIUS * math.cos(phi), y + ICE_RADIUS * math.sin(phi), ICE_RADIUS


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
    """All cells of the grid, validated (every list non-empty, every setting in range). ``mus``
    are the floor's; the ice manoeuvres run once per ``ice_mu`` (kw: one value or a list)."""
    for name, values in (("mu", mus), ("contact", contacts), ("manoeuvre", manoeuvres), ("seeds", seeds)):
        if len(values) == 0:
            raise ValueError(f"{name} must be a non-empty list")
    for m in manoeuvres:
        choice("manoeuvre", m, MANOEUVRES)
    contacts = [parse_contact(c) for c in contacts]
    ice_mus = kw.pop("ice_mu", None)
    ice_mus = list(ice_mus) if isinstance(ice_mus, (list, tuple)) else [ice_mus]
    if not ice_mus:
        raise ValueError("ice_mu must be a non-empty list")
    for ice in ice_mus:  # checked even when no ice manoeuvre runs: a bad value is a mistake either way
        if ice is not None and not real("ice_mu", ice, lo=0.0, hi=MAX_FRICTION) > 0.0:
            raise ValueError(f"ice_mu must be > 0, got {ice!r}")
    cells = []
    for man in manoeuvres:
        for c in contacts:
            if man == "onset" and c != contacts[0] and not c.startswith("patch"):
                continue
            for mu in mus:
                for ice in ice_mus if man in ICE_MANOEUVRES else [None]:
                    for s in seeds:
                        # an onset scan chooses its own diameters: one cell per mu, whatever the contact list
                        cells.append(Cell(mu, "patch:1" if man == "onset" else c, man, s, ice_mu=ice, **kw))
    # deduplicate (onset); drop patches below MuJoCo's torsion floor (mu d / 3 < 1e-5 m) with a warning
    seen, out, dropped = set(), [], []
    for c in cells:
        if c.key in seen:
            continue
        seen.add(c.key)
        if c.manoeuvre != "onset":
            try:
                c.contact_params()
                if c.manoeuvre in ICE_MANOEUVRES:
                    c.ice_contact_params()
            except ValueError:
                dropped.append(c.key)
                continue
        out.append(c)
    if dropped:
        warnings.warn(f"slip sweep: {len(dropped)} cells dropped, patch below MuJoCo's torsion floor: {dropped}")
    if not out:
        raise ValueError("the grid has no valid cell (every patch is below MuJoCo's torsion floor)")
    return out
