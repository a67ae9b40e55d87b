import os

import pytest

# Headless rendering on machines without a display (MuJoCo's EGL backend works here).
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture
def refused(capsys):
    """``refused(main, argv, prog)``: the command refuses ``argv`` as a user's mistake --
    exit status 2 and exactly one line on stderr, ``<prog>: error: ...`` -- and returns that line."""

    def check(main, argv, prog):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith(f"{prog}: error: "), err
        return err

    return check
