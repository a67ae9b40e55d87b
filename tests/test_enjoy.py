"""agents.enjoy: watching a policy headless (mp4, still) and its refusals."""

import sys

import numpy as np
import pytest

from agents import enjoy


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_video_has_one_frame_per_step_at_the_env_fps(tmp_path):
    imageio = pytest.importorskip("imageio.v2")
    pytest.importorskip("imageio_ffmpeg")
    video, still = tmp_path / "x.mp4", tmp_path / "x.png"
    steps = enjoy.main(
        [
            "ppo_point_mu0.2",
            "--episodes",
            "2",
            "--video",
            str(video),
            "--still",
            str(still),
            "--size",
            "96",
            "64",
            "--env-kwargs",
            "max_episode_steps=30",
        ]
    )
    assert steps == [30, 30]
    reader = imageio.get_reader(str(video))
    meta = reader.get_meta_data()
    assert reader.count_frames() == 60 and meta["fps"] == 20.0 and tuple(meta["size"]) == (96, 64)
    frame = reader.get_data(10)
    assert frame.shape == (64, 96, 3) and frame.std() > 5  # the scene, not a blank buffer
    # the caption strip: dark, with white text in it
    top = frame[:12].astype(float)
    assert top.mean() < 80 and top.max() > 180
    from PIL import Image

    assert np.asarray(Image.open(still)).shape == (64, 96, 3)


def test_a_missing_video_dependency_names_the_extra(tmp_path, monkeypatch, refused):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails as if not installed
    err = refused(enjoy.main, ["model-based", "--video", str(tmp_path / "x.mp4")], "python -m agents.enjoy")
    assert 'pip install "gimball-env[video]"' in err
    assert not (tmp_path / "x.mp4").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["nope"], "does not exist"),
        (["model-based", "--episodes", "0"], "--episodes"),
        (["model-based", "--video", "x.avi"], ".mp4"),
        (["ppo_point_mu0.2", "--env-kwargs", "frictoin=1"], "frictoin"),
    ],
)
def test_mistakes_are_one_line(argv, words, refused):
    assert words in refused(enjoy.main, argv, "python -m agents.enjoy")


def test_a_live_window_with_render_mode_human(tmp_path, on_a_window):
    """Without --video/--still, enjoy opens a window: on the display, or under Xvfb when there is
    none (.ci/run installs it). A subprocess, because GLFW aborts without a display."""
    import os
    import subprocess

    cmd = [
        sys.executable,
        "-m",
        "agents.enjoy",
        "model-based",
        "--size",
        "64",
        "64",
        "--env-kwargs",
        "max_episode_steps=5",
    ]
    cmd = on_a_window(cmd)
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}  # the window needs GLFW, not EGL
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "episode 1: seed 1000, 5 steps" in out.stdout
