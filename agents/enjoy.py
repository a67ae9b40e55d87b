"""Watch a policy drive GimBall: a live window, or an mp4 written headless.

    python -m agents.enjoy ppo_point_mu0.2                       # a window (needs a display)
    MUJOCO_GL=egl python -m agents.enjoy ppo_robust --episodes 1 --video robust.mp4
    python -m agents.enjoy runs/ppo/GimBall-v0_1 --env-kwargs friction=0.05
    python -m agents.enjoy model-based --video mb.mp4

AGENT_OR_RUN: a shipped agent's name (``agents/<name>``), a run folder, a model
``.zip``, or ``model-based``; it runs in its own task (its ``config.yml``) with its
VecNormalize statistics, deterministically. Each frame shows the path ahead (green)
and behind (grey), the robot, and a caption with the speed, cross-track error and
slip. Video: one frame per env step at the env's ``render_fps``, written with
imageio's ffmpeg plugin (``pip install "gimball-env[video]"``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from gimball_env.cli import ArgumentParser, console_entry, UsageError, check_kwargs, parse_kv, run as run_cli


def caption(frame: np.ndarray, lines: list[str]) -> np.ndarray:
    """The frame with a dark strip at the top carrying ``lines`` (Pillow's default font)."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    size = max(8, frame.shape[1] // 40)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    h = int(1.35 * size * len(lines)) + 8
    draw.rectangle([0, 0, frame.shape[1], h], fill=(0, 0, 0))
    for i, text in enumerate(lines):
        draw.text((6, 4 + int(1.35 * size * i)), text, fill=(255, 255, 255), font=font)
    return np.asarray(img)


def _writer(path: Path, fps: int):
    try:
        import imageio.v2 as imageio
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise UsageError('--video needs imageio\'s ffmpeg plugin: pip install "gimball-env[video]"') from None
    return imageio.get_writer(str(path), fps=fps, codec="libx264", quality=7, macro_block_size=16)


def build_parser():
    ap = ArgumentParser(prog="python -m agents.enjoy", description=__doc__.splitlines()[0])
    ap.add_argument("agent", metavar="AGENT_OR_RUN", help="shipped agent name, run folder, .zip, or 'model-based'")
    ap.add_argument("--episodes", type=int, default=1, help="episodes to play")
    ap.add_argument("--video", type=Path, default=None, help="write an mp4 here instead of opening a window")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE", help="change the agent's task")
    ap.add_argument("--seed", type=int, default=1000, help="seed of the first episode (held-out paths: >= 1000)")
    ap.add_argument("--still", type=Path, default=None, help="also save the first episode's middle frame as a PNG")
    ap.add_argument(
        "--size",
        type=int,
        nargs=2,
        default=[480, 480],
        metavar=("W", "H"),
        help="frame size in pixels (multiples of 16 for the mp4)",
    )
    return ap


def main(argv=None):
    return run_cli("python -m agents.enjoy", _main, argv)


def _main(argv=None):
    import gymnasium as gym

    from agents.evaluate import make_policy, policy_env_id
    from agents.load import agent_path

    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if args.video is not None and args.video.suffix.lower() != ".mp4":
        raise UsageError(f"--video must name an .mp4 file, got {args.video}")
    policy = make_policy(args.agent if args.agent == "model-based" else str(agent_path(args.agent)))
    task = {**getattr(policy, "task", {}), **_grid_kwargs(policy), **parse_kv(args.env_kwargs)}
    if args.still is not None and args.still.suffix.lower() != ".png":
        raise UsageError(f"--still must name a .png file, got {args.still}")
    headless = args.video is not None or args.still is not None
    mode = "rgb_array" if headless else "human"
    kw = {**task, "render_mode": mode, "width": args.size[0], "height": args.size[1]}
    check_kwargs(kw)
    writer = _writer(args.video, 1) if args.video is not None else None  # (the real fps below: checked early)
    env = gym.make(policy_env_id(policy), **kw)
    u = env.unwrapped
    middle = (env.spec.max_episode_steps or 600) // 2
    if writer is not None:
        writer.close()
        args.video.unlink(missing_ok=True)
        writer = _writer(args.video, u.metadata["render_fps"])
    steps = []
    try:
        for ep in range(args.episodes):
            obs, info = env.reset(seed=args.seed + ep)
            policy.reset(u)
            done, n, ret = False, 0, 0.0
            while not done:
                obs, r, term, trunc, info = env.step(policy(obs, u))
                done, n, ret = term or trunc, n + 1, ret + r
                still_now = args.still is not None and ep == 0 and n == middle
                if writer is not None or still_now:
                    frame = caption(env.render(), _lines(args.agent, info, u, n, ret))
                    if writer is not None:
                        writer.append_data(frame)
                    if still_now:
                        _save_png(args.still, frame)
            steps.append(n)
            print(
                f"episode {ep + 1}: seed {args.seed + ep}, {n} steps, return {ret:.1f}, "
                f"{'terminated' if term else 'time limit'}",
                flush=True,
            )
    finally:
        if writer is not None:
            writer.close()
        env.close()
    if args.video is not None:
        print(f"wrote {args.video}: {sum(steps)} frames at {u.metadata['render_fps']} fps")
    return steps


def _save_png(path: Path, frame: np.ndarray):
    from PIL import Image

    from gimball_env.files import atomic_write

    atomic_write(path, lambda f: Image.fromarray(frame).save(f, format="PNG"))


def _grid_kwargs(policy) -> dict:
    """contact model and friction of the agent's training task (the evaluation's grid keys)."""
    from agents.runs import run_config

    name = getattr(policy, "name", None)
    if name is None or not Path(name).exists():
        return {}
    config, _ = run_config(Path(name))
    kw = (config or {}).get("env_kwargs") or {}
    return {k: kw[k] for k in ("contact_model", "friction", "path") if k in kw}


def _lines(agent: str, info: dict, u, step: int, ret: float) -> list[str]:
    slip = info.get("slip_speed", math.nan)
    return [
        f"{Path(agent).name}: {info.get('contact_model', '?')} contact, mu = {info.get('friction', math.nan):.3g}, "
        f"t = {step * u.dt:.2f} s",
        f"speed {info.get('speed', math.nan):.2f} m/s (target {u.target_speed:g}), "
        f"cross-track {100 * info.get('cross_track_error', math.nan):+.1f} cm",
        f"slip {100 * slip:.2f} cm/s{' SLIPPING' if info.get('slipping') else ''}, return {ret:.0f}",
    ]


cli = console_entry(main)  # the console script (pyproject.toml)

if __name__ == "__main__":
    main()
