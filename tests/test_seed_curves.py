"""benchmarks/seed_curves.py: the figure's data is stored beside it and a figure can be
redrawn and extended from that data alone (run folders are not in the repository)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import seed_curves  # noqa: E402


def _run(folder: Path, returns) -> Path:
    """A run folder as a shipped agent keeps it: evaluations.npz only (no TensorBoard)."""
    folder.mkdir(parents=True)
    r = np.asarray(returns, float)
    np.savez(
        folder / "evaluations.npz",
        timesteps=np.arange(1, len(r) + 1) * 1000,
        results=np.stack([r - 1, r + 1], axis=1),
        ep_lengths=np.full((len(r), 2), 600),
    )
    return folder


def test_curves_are_stored_and_a_replot_extends_them(tmp_path):
    a, b, c = (_run(tmp_path / n, v) for n, v in (("a", [1, 2, 3]), ("b", [3, 4, 5]), ("c", [10, 20, 30])))
    seed_curves.main(["--group", "one", str(a), str(b), "--out", str(tmp_path / "f.png"), "--title", "T"])
    data = json.loads((tmp_path / "f.json").read_text())
    assert data["title"] == "T"
    (g,) = data["groups"]
    # the stored returns are each evaluation's mean over its episodes (here r - 1 and r + 1)
    assert g["label"] == "one" and [r["returns"] for r in g["runs"]] == [[1, 2, 3], [3, 4, 5]]
    assert g["runs"][0]["steps"] == [1000, 2000, 3000] and g["runs"][0]["minutes"] == [None] * 3
    # the run folders go; the figure is redrawn from its data, with a later seed and a new group added
    for f in (a, b):
        for p in f.iterdir():
            p.unlink()
        f.rmdir()
    d = _run(tmp_path / "d", [5, 6, 7])
    seed_curves.main(
        [
            "--replot",
            str(tmp_path / "f.json"),
            "--group",
            "one",
            str(d),
            "--group",
            "two",
            str(c),
            "--out",
            str(tmp_path / "g.png"),
        ]
    )
    data = json.loads((tmp_path / "g.json").read_text())
    assert data["title"] == "T" and (tmp_path / "g.png").stat().st_size > 0
    assert [(g["label"], [r["run"] for r in g["runs"]]) for g in data["groups"]] == [
        ("one", [str(a), str(b), str(d)]),
        ("two", [str(c)]),
    ]


def test_a_run_twice_in_one_group_and_a_missing_data_file_are_refused(tmp_path, capsys):
    a = _run(tmp_path / "a", [1, 2])
    seed_curves.main(["--group", "one", str(a), "--out", str(tmp_path / "f.png")])
    for argv, says in (
        (["--replot", str(tmp_path / "f.json"), "--group", "one", str(a)], "already in its curves"),
        (["--replot", str(tmp_path / "nope.json")], "--replot"),
        ([], "--group LABEL RUN"),
    ):
        with pytest.raises(SystemExit) as e:
            seed_curves.main([*argv, "--out", str(tmp_path / "x.png")])
        assert e.value.code == 2 and says in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()
