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


def _model_members(path):
    import json
    import zipfile

    with zipfile.ZipFile(path) as z:
        members = {i.filename: z.read(i) for i in z.infolist()}
    return json.loads(members.pop("data")), members


@pytest.fixture
def same_model():
    """``same_model(shipped, trained)``: the shipped SB3 zip holds the trained one's weights,
    optimiser, variables and fields byte for byte, except ``tensorboard_log``, which
    agents.ship sets to null (it names the training machine's folder)."""

    def check(shipped, trained):
        fields, members = _model_members(shipped)
        want_fields, want_members = _model_members(trained)
        assert members == want_members  # policy.pth, policy.optimizer.pth, ... unchanged
        assert fields.pop("tensorboard_log") is None
        want_fields.pop("tensorboard_log", None)
        assert fields == want_fields

    return check
