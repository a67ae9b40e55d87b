"""What a user installs and cites: console scripts, the citation file, the license."""

import json
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent


def test_citation_cff_is_valid_against_the_format_schema():
    import jsonschema

    schema = json.loads((ROOT / "tests" / "data" / "citation_cff_1.2.0_schema.json").read_text())
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    jsonschema.validate(cff, schema)  # raises on any violation
    paper = cff["references"][0]
    assert paper["authors"][0]["family-names"] == "Ylikorpi" and "doi" not in paper  # no invented DOI
    assert cff["license"] == "MIT" and "MIT License" in (ROOT / "LICENSE").read_text()


@pytest.mark.parametrize(
    "script", ["gimball-train", "gimball-evaluate", "gimball-sweep", "gimball-validate", "gimball-enjoy"]
)
def test_console_scripts_are_installed_and_answer_help(script):
    exe = shutil.which(script)
    if exe is None:
        pytest.skip(f"{script} not on PATH: the package is not installed in this environment")
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "usage:" in out.stdout


@pytest.mark.slow  # (subprocess CLIs: see docs/testing.md: the tiers)
def test_console_scripts_exit_0_after_real_work(tmp_path):
    """A console script's exit status is its main's outcome, not its return value (a run
    folder or table rows passed to sys.exit would print them and exit 1)."""
    runs = [
        ["gimball-evaluate", "--policy", "zero", "--episodes", "1", "--env-kwargs", "max_episode_steps=5"],
        [
            "gimball-enjoy",
            "model-based",
            "--still",
            str(tmp_path / "x.png"),
            "--size",
            "64",
            "64",
            "--env-kwargs",
            "max_episode_steps=4",
        ],
        [
            "gimball-sweep",
            "--mu",
            "0.5",
            "--contact",
            "point",
            "--manoeuvre",
            "circle",
            "--duration",
            "0.5",
            "--out",
            str(tmp_path / "sweep"),
            "--no-plots",
            "--no-progress",
            "--backend",
            "rollout",
        ],
    ]
    for argv in runs:
        if shutil.which(argv[0]) is None:
            pytest.skip(f"{argv[0]} not on PATH: the package is not installed in this environment")
        out = subprocess.run(
            argv, capture_output=True, text=True, timeout=300, env={**__import__("os").environ, "MUJOCO_GL": "egl"}
        )
        assert out.returncode == 0, (argv, out.stderr[-2000:])


@pytest.mark.slow  # (builds a wheel and a venv: about a minute)
def test_the_wheel_works_as_users_install_it_outside_a_checkout(tmp_path):
    """A wheel built from the checkout (``pip wheel .``) and installed without ``-e`` into a scratch
    venv that sees the suite's packages but not the checkout, run from another folder:
    ``gym.make``, ``load_agent``, ``gimball-enjoy``, ``gimball-train`` and the validation's CLI work;
    the wheel installs no top-level ``train`` module (a name that could shadow another package's);
    and the pipeline's ``list``, whose records live in a clone, says so in one line (exit 2)."""
    import sys
    import sysconfig
    import zipfile

    # built from a copy of the tracked files: setuptools writes build/ beside its source, and a
    # build/ left in the checkout would put its stale modules into the next wheel
    src = tmp_path / "src"
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in filter(None, files.decode().split("\0")):
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    wheels = tmp_path / "wheels"
    build = [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation", "-q", "-w"]
    subprocess.run([*build, str(wheels)], check=True, capture_output=True, timeout=600)
    wheel = next(wheels.glob("gimball*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "train.py" not in names and "agents/train_cli.py" in names
    assert any(n.startswith("agents/ppo_robust/") and n.endswith(".zip") for n in names)  # a shipped agent
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    site = Path(
        subprocess.run(
            [str(venv / "bin" / "python"), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    # the suite's packages, as a plain path entry: its .pth files (the checkout's editable finder)
    # are not run from there, so the checkout is not importable in the scratch venv
    (site / "suite.pth").write_text(sysconfig.get_path("purelib") + "\n")
    pip = [sys.executable, "-m", "pip", "--python", str(venv / "bin" / "python"), "install", "--no-deps", "-q"]
    subprocess.run([*pip, str(wheel)], check=True, capture_output=True, timeout=600)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "MUJOCO_GL": "egl", "HOME": str(tmp_path)}

    def run(*cmd):
        return subprocess.run(list(cmd), cwd=work, env=env, capture_output=True, text=True, timeout=600)

    py = str(venv / "bin" / "python")
    out = run(
        py,
        "-c",
        "import gymnasium as gym, gimball_env, agents; from agents.load import load_agent; "
        "assert str(gimball_env.__file__).startswith(" + repr(str(site)) + "), gimball_env.__file__; "
        "env = gym.make('GimBall-v0'); env.reset(seed=0); env.step(env.action_space.sample()); "
        "model, venv = load_agent('ppo_robust'); obs = venv.reset(); model.predict(obs, deterministic=True); "
        "import importlib.util; assert importlib.util.find_spec('train') is None; print('ok')",
    )
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-2000:]
    for cmd in (
        [str(venv / "bin" / "gimball-train"), "--help"],
        [py, "-m", "gimball_env.validation", "--help"],
        [str(venv / "bin" / "gimball-enjoy"), "model-based", "--still", "x.png", "--size", "64", "64"],
    ):
        out = run(*cmd)
        assert out.returncode == 0, (cmd, out.stderr[-2000:])
    assert (work / "x.png").stat().st_size > 0
    out = run(py, "-m", "agents.baselines", "list")
    assert out.returncode == 2 and "a checkout of the GimBall repository" in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
