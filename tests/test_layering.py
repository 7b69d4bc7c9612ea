"""The import graph points one way: kernel/ imports only numpy, numba, math and itself."""

import ast
from pathlib import Path

KERNEL = Path(__file__).resolve().parents[1] / "jamsweep" / "kernel"
ALLOWED = {"numpy", "numba", "math", "jamsweep.kernel"}


def test_kernel_imports_nothing_else():
    for path in KERNEL.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            for name in names:
                assert any(name == a or name.startswith(a + ".") for a in ALLOWED), (path, name)
