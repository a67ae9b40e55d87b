"""Reference paths and their geometry.

Every path is a densely sampled open polyline in the floor plane, starting at
the origin heading along +x (where the robot starts), with arc length,
heading and signed curvature (positive = turning left) at each sample.
Closed shapes (circle, figure-8) are repeated for as many laps as the
requested length needs.  :meth:`Path.locate` returns the closest point,
signed cross-track error and arc-length progress, searching a window around
the previous closest sample so that a self-crossing path (figure-8) is
followed lap by lap instead of jumping at the crossing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

PATHS = ("circle", "figure8", "random")

SAMPLE_SPACING = 0.01  # m between samples: cross-track error resolution well below 1 mm


class PathPoint(NamedTuple):
    index: int
    progress: float  # arc length of the projection (m)
    cross_track: float  # signed lateral offset of the query from the path, + = left (m)
    heading: float  # path heading at the closest point (rad)
    curvature: float  # path curvature at the closest point (1/m)


class Path:
    """A sampled planar path: ``points`` (N, 2) spaced ~``SAMPLE_SPACING`` apart."""

    def __init__(self, points: np.ndarray, name: str = "path"):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise ValueError(f"points must have shape (N >= 3, 2), got {pts.shape}")
        self.name = name
        self.points = pts
        seg = np.diff(pts, axis=0)
        seglen = np.hypot(seg[:, 0], seg[:, 1])
        self.s = np.concatenate([[0.0], np.cumsum(seglen)])
        heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
        self.heading = np.concatenate([heading, heading[-1:]])
        # Curvature = d(heading)/ds, central differences on the samples.
        self.curvature = np.gradient(self.heading, self.s)
        self.tangent = np.stack([np.cos(self.heading), np.sin(self.heading)], axis=1)
        # Python-list copies of the coordinates for the per-step scalar lookups (faster than
        # numpy scalars); what locate reads at its closest sample, one row per sample
        self.xs, self.ys = pts[:, 0].tolist(), pts[:, 1].tolist()
        self._table = np.column_stack([pts, self.tangent, self.s, self.heading, self.curvature])

    @property
    def length(self) -> float:
        return float(self.s[-1])

    # A generated path (circle, figure-8, random) can be regenerated longer: the
    # samples it has are recomputed identically (the same curvature profile,
    # integrated by the same cumulative sums), more are appended.
    _regenerate = None

    def extended(self, length: float) -> "Path":
        """The same path, ``length`` long (its samples so far unchanged)."""
        if self._regenerate is None:
            raise ValueError(f"path {self.name!r} was not generated from a curvature profile and cannot be extended")
        return self._regenerate(length)

    def locate(self, xy, hint: int = 0, back: int = 15, ahead: int = 40) -> PathPoint:
        """Closest point to ``xy`` among samples ``hint - back .. hint + ahead``.

        The default window (0.15 m back, 0.4 m ahead) covers an env step at top
        speed (0.09 m) four times over; ``back=0, ahead=len(path.s)`` searches everything.
        """
        lo = max(hint - back, 0)
        hi = min(hint + ahead, len(self.s))
        x, y = float(xy[0]), float(xy[1])
        p = self.points[lo:hi]
        dx = p[:, 0] - x
        dy = p[:, 1] - y
        i = lo + int((dx * dx + dy * dy).argmin())
        px, py, tx, ty, s, heading, kappa = self._table[i].tolist()
        progress, cross = project(x, y, px, py, tx, ty, s)
        return PathPoint(i, progress, cross, heading, kappa)


def project(x, y, px, py, tx, ty, s):
    """(progress, signed cross-track) of the floor point (x, y) on the path's tangent at a
    sample (px, py), unit tangent (tx, ty), arc length s: numbers, or arrays over a batch of
    robots (gimball_env.tracking.PathTable.locate), alike."""
    rx, ry = x - px, y - py
    along = rx * tx + ry * ty
    return s + along, tx * ry - ty * rx


def _from_curvature(kappa_fn, length: float) -> np.ndarray:
    """Integrate heading and position from a curvature profile kappa(s)."""
    s = np.arange(0.0, length + SAMPLE_SPACING, SAMPLE_SPACING)
    kappa = kappa_fn(s)
    # trapezoidal heading, then midpoint positions: exact for arcs to O(ds^2)
    heading = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * SAMPLE_SPACING)])
    mid = 0.5 * (heading[1:] + heading[:-1])
    xy = np.zeros((len(s), 2))
    xy[1:, 0] = np.cumsum(np.cos(mid) * SAMPLE_SPACING)
    xy[1:, 1] = np.cumsum(np.sin(mid) * SAMPLE_SPACING)
    return xy


def _generated(kappa_fn, length: float, name: str) -> Path:
    path = Path(_from_curvature(kappa_fn, length), name)
    path._regenerate = lambda new_length: _generated(kappa_fn, new_length, name)
    return path


def circle(radius: float, length: float) -> Path:
    """Counter-clockwise circle of ``radius`` through the origin, centre (0, radius)."""
    return _generated(lambda s: np.full_like(s, 1.0 / radius), length, "circle")


def figure8(radius: float, length: float) -> Path:
    """Two tangent circles of ``radius`` meeting at the origin: left lap, then right lap."""
    lap = 2 * math.pi * radius

    def kappa(s):
        return np.where(np.floor(s / lap) % 2 == 0, 1.0, -1.0) / radius

    return _generated(kappa, length, "figure8")


def random_path(rng: np.random.Generator, max_curvature: float, length: float, n_modes: int = 4) -> Path:
    """Smooth random path: curvature a sum of random sinusoids in arc length.

    Wavelengths 4-20 m, random phases and weights, scaled so |kappa| never
    exceeds ``max_curvature``; curvature is eased in over the first 1 m so the
    robot starts on a straight.  Deterministic given ``rng``.
    """
    wavelengths = rng.uniform(4.0, 20.0, n_modes)
    phases = rng.uniform(0.0, 2 * math.pi, n_modes)
    weights = rng.uniform(0.3, 1.0, n_modes) * rng.choice([-1.0, 1.0], n_modes)
    amp = max_curvature * rng.uniform(0.6, 1.0)

    def kappa(s):
        k = sum(w * np.sin(2 * math.pi * s / lam + ph) for w, lam, ph in zip(weights, wavelengths, phases))
        k = amp * k / np.sum(np.abs(weights))  # |k| <= amp <= max_curvature
        return k * np.clip(s / 1.0, 0.0, 1.0)

    return _generated(kappa, length, "random")


def make_path(kind: str, *, rng: np.random.Generator, length: float, radius: float, max_curvature: float) -> Path:
    if kind == "circle":
        return circle(radius, length)
    if kind == "figure8":
        return figure8(radius, length)
    if kind == "random":
        return random_path(rng, max_curvature, length)
    raise ValueError(f"path must be one of {PATHS}, got {kind!r}")
