"""The lag term of the v3 reward: the charge for falling behind the reference, and its state.

The reward (gimball_env.scoring.reward_terms) pays distance gained along the path; the lag term
charges the distance a robot is behind ``REFERENCE_SHARE`` of its reference distance (the
success rule's share). Its forms (``TaskParams.lag_form``): per step, the shortfall capped or as
a share of the due distance (:func:`lag_charge`); at the end, the final shortfall share, paid as
the rise of a potential (:func:`lag_potential`), so that a late start that catches up pays
nothing of that part. :class:`Lag` is the component of :class:`gimball_env.core.Tasks` that
holds each robot's potential and charges a step, one robot's numbers or a batch's arrays alike,
with at an early end what standing still to the horizon would add.
"""

from __future__ import annotations

import math

import numpy as np

from gimball_env.contact import maximum, minimum, sqrt
from gimball_env.task import REFERENCE_SHARE, TaskParams

# m: the lag term charges the distance behind REFERENCE_SHARE of the reference distance, d_due, up
# to this much, and beyond d_due = LAG_CAP the same share of LAG_CAP as the shortfall is of d_due
# (lag_charge), so that its cost a step (lag_weight x LAG_CAP at most) stays of the order of the
# progress income's (at most progress_weight): uncapped, standing still cost 7.4 x the oracle's
# return and the return's scale was the lag's; capped at 2 m flat, every robot more than 2 m behind
# paid the same as one standing still, so that PPO from scratch found no gain in moving slowly and
# stood still (benchmarks/results/ladder_v3.md); as a share, creeping at half the profile pays
# about half of what standing pays, and the behaviour table's ordering holds
# (benchmarks/reward_order.py)
LAG_CAP = 2.0


def shortfall_share(behind, due):
    """The share of the due distance (REFERENCE_SHARE x the reference distance) not covered,
    ``behind`` / ``due``, in [0, 1]; while the due distance is under LAG_CAP, ``behind`` /
    LAG_CAP (so that the first steps, where both are near 0, are not a ratio of small numbers)."""
    return minimum(maximum(behind, 0.0) / maximum(due, LAG_CAP), 1.0)


def lag_charge(behind, due, form: str = "capped"):
    """The per-step lag forms' charge a step (m), before its weight, from the shortfall
    ``behind`` of the distance covered from ``due``, b, never below 0 and at most LAG_CAP.
    ``form`` (TaskParams.lag_form): ``"capped"``, min(b, LAG_CAP); ``"share"``, LAG_CAP x
    shortfall_share(b, due); ``"blend"``, half of each. A robot standing still pays LAG_CAP in
    all three once its due distance passes LAG_CAP; one creeping at half the profile, LAG_CAP
    too capped, 0.44 LAG_CAP as a share, 0.72 LAG_CAP blended. (``"final"``: lag_potential.)"""
    if form == "share":
        return LAG_CAP * shortfall_share(behind, due)
    capped = minimum(maximum(behind, 0.0), LAG_CAP)
    if form == "capped":
        return capped
    if form == "blend":
        return 0.5 * (capped + LAG_CAP * shortfall_share(behind, due))
    raise ValueError(f"lag_charge: form must be capped, share or blend, got {form!r}")


# lag_form="final": the cost of a final shortfall share s, ((s + e)^(1/4) - e^(1/4)) / ((1 + e)^(1/4) -
# e^(1/4)), 0 at 0 and 1 at 1, concave: a share of 0.12 short (creeping at 0.8 x the profile, which
# fails the success rule) costs 0.50 of standing still, so that it earns less than driving the
# target speed everywhere, which mostly passes (benchmarks/lag_forms.py); e keeps its slope at 0
# finite (54 instead of infinite). A fourth root, two square roots: correctly rounded, so that one
# robot's Python floats and a batch's arrays give the same bits
FINAL_EPS = 1e-3
FINAL_LAG_FORMS = ("final", "share+final")  # the lag forms with the final shortfall's potential
_FINAL_AT_0 = math.sqrt(math.sqrt(FINAL_EPS))
_FINAL_SCALE = math.sqrt(math.sqrt(1.0 + FINAL_EPS)) - _FINAL_AT_0


def final_shortfall_cost(share):
    """The cost of a shortfall share in [0, 1], 0 to 1 (FINAL_EPS)."""
    return (sqrt(sqrt(share + FINAL_EPS)) - _FINAL_AT_0) / _FINAL_SCALE


def lag_potential(behind, due, steps, horizon):
    """``lag_form="final"``'s potential after ``steps`` steps: LAG_CAP x min(steps, horizon) x
    final_shortfall_cost(shortfall_share(behind, due)). Each step charges its rise (the lag term
    is minus the potential's change, 0 at the reset), so that an episode's lag sums to its value
    at the end: LAG_CAP x horizon x the cost of the final shortfall share, the success rule's
    distance share and nothing else (a late start that catches up pays nothing), paid as it
    happens (a robot falling behind late in the episode pays at once). A robot standing still
    pays LAG_CAP a step."""
    return LAG_CAP * minimum(steps, horizon) * final_shortfall_cost(shortfall_share(behind, due))


class Lag:
    """The lag term's state of ``n`` robots: ``phi``, each one's lag potential (the forms of
    FINAL_LAG_FORMS; 0 at the reset), and the charge of a step (:meth:`step`). ``tracking``:
    the task's :class:`gimball_env.tracking.Tracking`, whose profiles give the reference
    distance to the horizon that an early end is charged for."""

    def __init__(self, task: TaskParams, n: int, tracking):
        self.task, self.dt, self.tracking = task, task.dt, tracking
        self.phi = np.zeros(n)

    def step(self, ref_d, covered, steps, early, bad, rows, phi_before):
        """The lag term's charge this step before its weight, and the robots' lag potential after
        it (unchanged but for the forms of FINAL_LAG_FORMS), one robot's numbers or a batch's arrays alike, from
        the reference distance ``ref_d``, the distance ``covered`` since the reset and the step
        count. The per-step forms charge lag_charge, the final ones the rise of lag_potential (and
        ``"share+final"`` both). At an
        early end (not for ``bad`` rows) either adds what standing still from there to the horizon
        would: the per-step charges to come, or the potential at the horizon
        (:meth:`standing`)."""
        task = self.task
        if not task.lag_weight:
            return 0.0 * ref_d, phi_before
        due = REFERENCE_SHARE * ref_d
        form = task.lag_form
        final = form in FINAL_LAG_FORMS
        lag = 0.0 * ref_d
        if form != "final":  # a per-step charge
            lag = lag + lag_charge(due - covered, due, form.removesuffix("+final"))
        phi = phi_before
        if final:
            phi = lag_potential(due - covered, due, steps, task.horizon_steps)
            lag = lag + (phi - phi_before)
        if not isinstance(early, np.ndarray):  # one robot
            if early:
                lag = lag + self.standing(rows[0], steps, covered) - (phi if final else 0.0)
            return lag, phi
        ends = np.flatnonzero(early & ~bad)
        if len(ends):
            lag = np.array(lag, dtype=float)
            for j in ends.tolist():
                lag[j] += self.standing(int(rows[j]), int(steps[j]), float(covered[j])) - (phi[j] if final else 0.0)
        return lag, phi

    def standing(self, i: int, steps: int, covered: float) -> float:
        """What robot i would be charged for the lag standing still from step ``steps`` to the
        horizon (TaskParams.horizon_steps), having covered ``covered`` m, from its profile's
        distance d over its path grown as far as the horizon needs: the per-step charges to come
        (the sum over the steps k after this one of lag_charge(REFERENCE_SHARE d(k dt) - covered,
        REFERENCE_SHARE d(k dt))), and for the forms with ``"final"`` the rise of the lag potential
        from this step's to the horizon's."""
        task = self.task
        dt, last, form = self.dt, task.horizon_steps, task.lag_form
        covered_due = lambda d: (REFERENCE_SHARE * d - covered, REFERENCE_SHARE * d)  # noqa: E731
        out = 0.0
        ahead = self.tracking.horizon_distances(i, steps) if steps < last else None  # (once: it may grow a path copy)
        if ahead is not None and form != "final":
            out += float(lag_charge(*covered_due(ahead), form.removesuffix("+final")).sum())
        if form in FINAL_LAG_FORMS:
            d = ahead[-1] if ahead is not None else self.tracking.profiles[i].distance_at(steps * dt)
            out += float(lag_potential(*covered_due(d), max(steps, last), last))
        return out
