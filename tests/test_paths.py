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


def test_path_from_hand_made_points_and_locate():
    """A straight line along +x sampled every 1 cm: arc length, heading and curvature by
    hand; locate gives the projection's arc length and a signed offset (+ left, - right);
    the search only looks in its window around the hint."""
    x = np.arange(0.0, 5.0 + 1e-9, 0.01)
    p = Path(np.stack([x, np.zeros_like(x)], axis=1), "line")
    assert p.length == pytest.approx(5.0, abs=1e-12) and p.s[100] == pytest.approx(1.0, abs=1e-12)
    assert np.all(p.heading == 0.0) and np.all(p.curvature == 0.0)
    pp = p.locate((2.003, 0.25), hint=200)
    assert (pp.index, pp.progress, pp.cross_track) == (200, pytest.approx(2.003, abs=1e-12), pytest.approx(0.25))
    assert p.locate((2.0, -0.4), hint=195).cross_track == pytest.approx(-0.4)  # right of the path
    # window: from hint 0 the default search reaches 40 samples (0.4 m) ahead, not 2 m
    assert p.locate((2.0, 0.0), hint=0).index == 39 == p.locate((2.0, 0.0)).index  # the default hint is 0
    assert p.locate((2.0, 0.0), hint=0, ahead=len(p.s)).index == 200
    assert p.locate((0.0, 0.0), hint=300).index == 285  # 15 samples back
    assert p.locate((9.0, 0.0), hint=len(p.s) - 5).index == len(p.s) - 1  # the window ends at the last sample
    # a left turn: heading rises, curvature > 0
    th = np.linspace(0.0, 1.0, 101)
    arc = Path(np.stack([np.sin(th), 1 - np.cos(th)], axis=1))  # unit circle, 0.01 rad apart
    # (chord vs arc: 4e-6 relative; the last two samples share the last segment's heading)
    assert np.allclose(arc.curvature[1:-2], 1.0, rtol=1e-4) and arc.heading[-1] > arc.heading[0]


def test_generated_paths_extend_with_identical_samples_and_others_refuse():
    p = random_path(np.random.default_rng(3), max_curvature=0.5, length=20.0)
    q = p.extended(45.0)
    assert q.length == pytest.approx(45.0, abs=SAMPLE_SPACING) and q.name == "random"
    np.testing.assert_array_equal(q.points[: len(p.points)], p.points)
    assert q.extended(60.0).length == pytest.approx(60.0, abs=SAMPLE_SPACING)
    with pytest.raises(ValueError, match="cannot be extended"):
        Path(np.zeros((5, 2)) + np.arange(5)[:, None]).extended(10.0)
    # every kind through make_path, by name
    for kind, cls in (("circle", circle), ("figure8", figure8)):
        a = make_path(kind, rng=np.random.default_rng(0), length=12.0, radius=1.5, max_curvature=0.5)
        np.testing.assert_array_equal(a.points, cls(1.5, 12.0).points)
    r = make_path("random", rng=np.random.default_rng(7), length=12.0, radius=1.5, max_curvature=0.3)
    np.testing.assert_array_equal(r.points, random_path(np.random.default_rng(7), 0.3, 12.0).points)


def test_held_out_path_1000_is_the_one_the_published_results_were_measured_on():
    """GimBall-v0's random paths and reset states are part of the benchmark's definition: every published
    evaluation (docs/baselines.md, the results page) ran on held-out seeds 1000.., so a
    change to the generator (its wavelengths, phases, weights, amplitude, ease-in) or to
    the order in which reset draws from the RNG silently changes the task and must come
    with a new env version.  Points of held-out path 1000 as GimBall-v0 draws it, recorded
    from this version (1e-9 m: rounding of the cumulative sums)."""
    import gymnasium as gym

    import gimball_env  # noqa: F401

    env = gym.make("GimBall-v0")
    env.reset(seed=1000)
    drawn = env.unwrapped.path  # 20 m at the start; it grows as the robot nears its end
    p = drawn.extended(70.085)  # the 7010 samples the published version drew at reset
    assert len(p.points) == 7010 and p.name == "random"
    n = len(drawn.points) - 2  # growing leaves every sample as it was (the last two use one-sided differences)
    np.testing.assert_array_equal(p.points[: n + 2], drawn.points)
    np.testing.assert_array_equal(p.curvature[:n], drawn.curvature[:n])
    np.testing.assert_allclose(
        p.points[[500, 1500, 3000, 5000, 7000]],
        [
            [4.68678598982, -1.428741861864],
            [13.708043432458, -3.186445600553],
            [26.524867915812, -7.480252856734],
            [43.317256609185, -13.233268726516],
            [61.850325440493, -19.030447268508],
        ],
        rtol=0,
        atol=1e-9,
    )
    np.testing.assert_allclose(
        p.curvature[[500, 1500, 3000, 5000, 7000]],
        [-0.094238513499, -0.357951910252, -0.242907360476, -0.083544306779, 0.11605652476],
        rtol=0,
        atol=1e-9,
    )
    # and the reset state the robot starts that episode from (noise of scale 0.01 on
    # position, yaw, both hinges and every velocity)
    d = env.unwrapped.data
    np.testing.assert_allclose(
        d.qpos,
        [
            -0.00105517106218,
            -0.009649735817908,
            0.226,
            0.99999781647129,
            0.0,
            0.0,
            -0.002089749423048,
            -0.002375267781382,
            -0.003579441757226,
        ],
        rtol=0,
        atol=1e-12,
    )
    np.testing.assert_allclose(
        d.qvel,
        [
            -0.004392343400424,
            -0.005921735314516,
            0.002501293709049,
            0.003052086317241,
            0.007976150574969,
            0.009495275614143,
            -0.006921352609956,
            0.003981785507402,
        ],
        rtol=0,
        atol=1e-12,
    )


def test_path_names_and_the_smallest_path():
    assert circle(1.0, 5.0).name == "circle" and figure8(1.0, 5.0).name == "figure8"
    assert circle(1.0, 5.0).extended(8.0).name == "circle"
    three = Path([[0, 0], [1, 0], [2, 0]])  # integers are taken as floats
    assert three.name == "path" and three.points.dtype == np.float64 and three.length == 2.0
    with pytest.raises(ValueError, match="shape"):
        Path(np.zeros(6))  # one-dimensional
    with pytest.raises(ValueError, match="shape"):
        Path(np.zeros((4, 3)))


def test_figure8_alternates_lobes_lap_after_lap():
    """Laps 1, 3, 5 turn left, laps 2, 4 right (curvature +-1/r in the middle of each lap)."""
    r = 1.0
    lap = 2 * math.pi * r
    p = figure8(r, length=5.2 * lap)
    for n in range(5):
        i = int((n + 0.5) * lap / SAMPLE_SPACING)
        assert p.curvature[i] == pytest.approx((1.0 if n % 2 == 0 else -1.0) / r, rel=1e-9), n
