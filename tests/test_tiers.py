"""The edit loop's tier, `pytest -m "not slow"`, keeps a test of every test module (they mirror the
package's modules): only what is slow is marked so (training, subprocess CLIs, long rollouts)."""

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def _is_slow(decorator) -> bool:
    # @pytest.mark.slow, or @pytest.mark.slow(...) called
    node = decorator.func if isinstance(decorator, ast.Call) else decorator
    return isinstance(node, ast.Attribute) and node.attr == "slow"


def fast_tests(path: Path) -> list[str]:
    """The test functions of a test file that are not marked slow (nor the whole module)."""
    tree = ast.parse(path.read_text())
    for node in tree.body:  # a module-level pytestmark = pytest.mark.slow marks every test
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "pytestmark" for t in node.targets):
            values = node.value.elts if isinstance(node.value, (ast.List, ast.Tuple)) else [node.value]
            if any(_is_slow(v) for v in values):
                return []
    return [
        n.name
        for n in tree.body
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
        and n.name.startswith("test_")
        and not any(_is_slow(d) for d in n.decorator_list)
    ]


def test_every_test_module_keeps_a_fast_test():
    files = sorted(TESTS.glob("test_*.py"))
    assert len(files) > 20
    empty = [f.name for f in files if not fast_tests(f)]
    assert not empty, f"no test outside the slow tier in {empty}"


def test_the_slow_marker_is_seen(tmp_path):
    """The check reads the markers as pytest does: a decorated test is slow, a plain one is not,
    and a module-level pytestmark makes every test slow."""
    f = tmp_path / "test_x.py"
    f.write_text(
        "import pytest\n\n@pytest.mark.slow\ndef test_a(): pass\n\n\n@pytest.mark.slow()\ndef test_b(): pass\n"
        "\n\ndef test_c(): pass\n"
    )
    assert fast_tests(f) == ["test_c"]
    f.write_text("import pytest\n\npytestmark = [pytest.mark.slow]\n\n\ndef test_c(): pass\n")
    assert fast_tests(f) == []
