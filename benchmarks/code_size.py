"""The largest functions and classes of gimball_env/ and agents/, at a commit and now.

    python benchmarks/code_size.py                       # -> benchmarks/results/code_size.md
    python benchmarks/code_size.py --before 3541fca --top 20 --out /tmp/s.md

Reads every .py under gimball_env/ and agents/ (the shipped agents' folders have none) with
``ast``: a function's or class's size is its lines from its ``def``/``class`` to its last line
(decorators not counted, its docstring counted; a second column gives the docstrings' share, so
that a class whose length is its documentation, such as the env's Gymnasium docstring, reads as such). ``--before REV`` reads the same files as git
holds them at that commit, so a refactor's before and after come from one command. The aim the
codebase keeps (issue "A codebase the next maintainer can live in"): no function over about 60
lines, no class over about 250.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gimball_env.cli import ArgumentParser, UsageError, run as run_cli  # noqa: E402
from gimball_env.files import atomic_write_text  # noqa: E402

OUT = ROOT / "benchmarks" / "results" / "code_size.md"
PACKAGES = ("gimball_env", "agents")
FUNCTION_AIM, CLASS_AIM = 60, 250


def sources(rev: str | None) -> dict[str, str]:
    """{path: text} of the packages' modules, in the working tree or at git revision ``rev``."""
    if rev is None:
        return {str(p.relative_to(ROOT)): p.read_text() for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}
    listed = subprocess.run(
        ["git", "ls-tree", "-r", "--name-only", rev, *PACKAGES], cwd=ROOT, capture_output=True, text=True
    )
    if listed.returncode != 0:
        raise UsageError(f"--before: git does not know {rev!r} ({listed.stderr.strip()})")
    out = {}
    for name in listed.stdout.split():
        if name.endswith(".py"):
            out[name] = subprocess.run(
                ["git", "show", f"{rev}:{name}"], cwd=ROOT, capture_output=True, text=True
            ).stdout
    return out


def _docstring_lines(node) -> int:
    """Lines of the docstrings of ``node`` and of every function and class inside it."""
    count = 0
    for n in ast.walk(node):
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and ast.get_docstring(n) is not None:
            doc = n.body[0]
            count += doc.end_lineno - doc.lineno + 1
    return count


def sizes(texts: dict[str, str]) -> list[tuple[int, str, str, int]]:
    """(lines, kind, path:qualified name, docstring lines) of every function and class, largest first."""
    out = []
    for path, text in texts.items():
        tree = ast.parse(text)

        def walk(node, prefix):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    name = f"{prefix}{child.name}"
                    kind = "class" if isinstance(child, ast.ClassDef) else "function"
                    out.append((child.end_lineno - child.lineno + 1, kind, f"{path}:{name}", _docstring_lines(child)))
                    walk(child, f"{name}.")

        walk(tree, "")
    return sorted(out, key=lambda x: (-x[0], x[2]))


def table(rows, kind: str, top: int) -> list[str]:
    aim = FUNCTION_AIM if kind == "function" else CLASS_AIM
    chosen = [r for r in rows if r[1] == kind][:top]
    over = sum(1 for r in rows if r[1] == kind and r[0] > aim)
    plural = "classes" if kind == "class" else "functions"
    lines = [
        f"{over} {plural} over {aim} lines; the {len(chosen)} largest (docstrings: the lines of its own and its "
        "methods' docstrings, counted in its lines):",
        "",
        "| lines | docstrings | where |",
        "|---:|---:|---|",
    ]
    lines += [f"| {n} | {doc} | `{where}` |" for n, _, where, doc in chosen]
    return lines + [""]


def main(argv=None):
    ap = ArgumentParser(prog="python benchmarks/code_size.py", description=__doc__.splitlines()[0])
    ap.add_argument("--before", default=None, metavar="REV", help="also list them at this git revision")
    ap.add_argument("--top", type=int, default=15, help="rows per table (default 15)")
    ap.add_argument("--out", type=Path, default=OUT, help=f"the report (default {OUT.relative_to(ROOT)})")
    a = ap.parse_args(argv)

    def go(_):
        if a.top < 1:
            raise UsageError(f"--top must be >= 1, got {a.top}")
        parts = [f"# The largest functions and classes of {' and '.join(p + '/' for p in PACKAGES)}", ""]
        cmd = "python benchmarks/code_size.py" + (f" --before {a.before}" if a.before else "") + f" --top {a.top}"
        parts += [f"Made by `{cmd}` (its docstring says how sizes are counted).", ""]
        for label, rev in ([(f"At {a.before}", a.before)] if a.before else []) + [("Now", None)]:
            rows = sizes(sources(rev))
            parts += [f"## {label}", ""] + table(rows, "function", a.top) + table(rows, "class", a.top)
        atomic_write_text(a.out, "\n".join(parts))
        print(f"wrote {a.out}")

    return run_cli("python benchmarks/code_size.py", go, None)


if __name__ == "__main__":
    main()
