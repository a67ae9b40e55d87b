"""Reference paths: geometry against closed forms, lap-by-lap following, curvature bounds."""

import math

import numpy as np
import pytest

from gimball_env.paths import SAMPLE_SPACING, Path, circle, figure8, make_path, random_path


def test_circle_geometry():
    r = 2.0
    p = circle(r, length=3 * 2 * math.pi * r)
    # every sample on the circle of centre (0, r)
    d = np.hypot(p.points[:, 0], p.points[:, 1] - r)
    # ds^2 / (4 r): samples are the vertices of 1 cm chords taken at the midpoint heading, which
    # lie on a circle offset from the true one by O(ds^2 / r) (measured 4.2e-6 m at r = 2 m)
    tol = SAMPLE_SPACING**2 / (4 * r)
    assert np.abs(d - r).max() < tol
    assert p.length == pytest.approx(3 * 2 * math.pi * r, abs=SAMPLE_SPACING)
    inner = p.curvature[2:-2]  # (the ends use one-sided differences)
    assert np.allclose(inner, 1 / r, rtol=1e-9)
    # closed: after one lap (2 pi r of arc) it is back at the start, heading +x again
    lap = int(round(2 * math.pi * r / SAMPLE_SPACING))
    assert np.hypot(*p.points[lap]) < SAMPLE_SPACING
    # (the nearest sample lies within half a sample of the lap: 0.0025 rad of heading on 2 m)
    assert p.heading[lap] == pytest.approx(2 * math.pi, abs=SAMPLE_SPACING / r)


def test_figure8_geometry_and_lap_by_lap_following():
    r = 1.5
    lap = 2 * math.pi * r
    p = figure8(r, length=2 * lap * 2)  # two figure-8s
    n = int(round(lap / SAMPLE_SPACING))
    # first lobe left (centre (0, r)), second lobe right (centre (0, -r)), through the origin
    left = np.hypot(p.points[: n - 2, 0], p.points[: n - 2, 1] - r)
    right = np.hypot(p.points[n + 2 : 2 * n - 2, 0], p.points[n + 2 : 2 * n - 2, 1] + r)
    tol = SAMPLE_SPACING**2 / (4 * r)  # as for the circle: O(ds^2 / r) from the 1 cm chords
    assert np.abs(left - r).max() < tol
    # the switch to the second lobe falls on a sample, up to 1 cm past the lap: its centre moves
    # by less than 1 mm (measured 0.45 mm)
    assert np.abs(right - r).max() < 1e-3
    assert np.allclose(p.curvature[5 : n - 5], 1 / r) and np.allclose(p.curvature[n + 5 : 2 * n - 5], -1 / r)
    # following it: a point moving along the path, located with the previous hint each time,
    # keeps its progress through the self-crossing at the origin (never jumps to the other lobe)
    hint, last = 0, 0.0
    for s in np.arange(0.05, p.length - 1.0, 0.07):
        i = int(s / SAMPLE_SPACING)
        q = p.points[i] + 0.03 * np.array([-math.sin(p.heading[i]), math.cos(p.heading[i])])  # 3 cm left of it
        pp = p.locate(q, hint)
        assert pp.progress == pytest.approx(p.s[i], abs=0.011)  # 1.1 cm: one sample of resolution
        assert pp.cross_track == pytest.approx(0.03, abs=1e-3)
        assert pp.progress > last
        hint, last = pp.index, pp.progress
    # a global search from the crossing can pick either lobe; the windowed one cannot
    crossing = p.points[n]
    assert abs(p.locate(crossing, hint=n).progress - p.s[n]) < 0.02


@pytest.mark.parametrize("kappa", [0.2, 0.5, 1.0])
def test_random_paths_respect_their_curvature_bound(kappa):
    worst = 0.0
    for seed in range(20):
        p = random_path(np.random.default_rng(seed), max_curvature=kappa, length=100.0)
        worst = max(worst, np.abs(p.curvature[2:-2]).max())
        # starts straight along +x: curvature is eased in over the first metre (the first
        # sample's one-sided difference sees the first 1 cm of it: < 1 % of the bound)
        # heading: the first segment's midpoint, at most kappa (1 cm)^2 / (4 x 1 m) with the 1 m ease-in (x4 margin)
        assert abs(p.curvature[0]) < 0.01 * kappa and abs(p.heading[0]) < kappa * SAMPLE_SPACING**2
        assert np.allclose(p.points[0], 0.0)
    # 1e-6: the sampled curvature (central differences of the heading) of a profile bounded by kappa
    assert worst <= kappa * (1 + 1e-6)
    assert worst > 0.5 * kappa  # the bound is used, not far below it


def test_make_path_refuses_unknown_kinds_and_bad_points():
    with pytest.raises(ValueError, match="path must be one of"):
        make_path("spiral", rng=np.random.default_rng(0), length=10, radius=1, max_curvature=0.5)
    with pytest.raises(ValueError, match="shape"):
        Path(np.zeros((2, 2)))
