"""The import graph points one way, wing by wing, and has no cycle.

    base (jamsweep._version, jamsweep.files) <- sim <- campaign <- analysis <- bench <- cli

A module may import from its own wing and from the wings before it, never after; the numba
kernels (jamsweep.sim.kernel) import only numpy, numba, math and each other (the cache stamp,
kernel.cache, also hashlib and os); the package's
`__init__` (the public API) imports on first use, by name, and no module imports it back. Every
import statement counts, also those inside functions (the lazy imports of the command line).
"""

import ast
import shutil
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "jamsweep"
WINGS = ["base", "sim", "campaign", "analysis", "bench", "cli"]
BASE = {"jamsweep._version", "jamsweep.files"}
# typing: the NamedTuple records the kernels take (kernel/records.py)
KERNEL_ALLOWED = {"numpy", "numba", "math", "typing", "jamsweep.sim.kernel"}
# the cache stamp (kernel/cache.py) hashes the kernel sources: it reads files, it computes nothing
CACHE_ALLOWED = KERNEL_ALLOWED | {"hashlib", "os", "__future__"}


def module_name(root: Path, path: Path) -> str:
    parts = ["jamsweep", *path.relative_to(root).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(root: Path) -> dict[str, Path]:
    return {module_name(root, p): p for p in sorted(root.rglob("*.py"))}


def imports(path: Path, known: set[str]) -> set[str]:
    """Every module `path` imports (`from a import b` counts as a.b where a.b is a module)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                out.add(sub if sub in known else node.module)
    return out


def wing(module: str) -> str:
    if module in BASE:
        return "base"
    return module.split(".")[1] if module.count(".") >= 1 else "api"


def violations(root: Path) -> list[str]:
    """Everything wrong with the import graph under `root` (a copy of jamsweep/)."""
    mods = modules(root)
    graph = {m: {i for i in imports(p, set(mods)) if i in mods} for m, p in mods.items()}
    wrong = []
    for m, p in mods.items():
        if m == "jamsweep":
            continue  # the public API: imports nothing but _version, statically
        if wing(m) not in WINGS:
            wrong.append(f"{m}: not in a wing {WINGS}")
            continue
        for i in graph[m]:
            if i == "jamsweep":
                wrong.append(f"{m} imports the public API (import from its module instead)")
            elif WINGS.index(wing(i)) > WINGS.index(wing(m)):
                wrong.append(f"{m} ({wing(m)}) imports {i} ({wing(i)}): wings point one way")
        if m.startswith("jamsweep.sim.kernel"):
            allowed = CACHE_ALLOWED if m == "jamsweep.sim.kernel.cache" else KERNEL_ALLOWED
            for name in imports(p, set(mods)):
                if not any(name == a or name.startswith(a + ".") for a in allowed):
                    wrong.append(f"{m}: a kernel imports {name}")
    wrong += [f"import cycle: {' -> '.join(c)}" for c in cycles(graph)]
    return wrong


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle per strongly connected part with more than one module (or a self-import)."""
    found, state = [], {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                found.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    return found


def test_wings_point_one_way_and_have_no_cycle():
    assert violations(PACKAGE) == []


def test_api_imports_nothing_eagerly_but_the_version():
    assert imports(PACKAGE / "__init__.py", set(modules(PACKAGE))) == {
        "__future__",
        "importlib",
        "jamsweep._version",
    }


def test_every_module_has_a_home():
    names = set(modules(PACKAGE))
    for w in WINGS[1:]:
        assert f"jamsweep.{w}" in names, f"wing {w} has no package"
    assert {wing(m) for m in names} <= {*WINGS, "api"}


@pytest.fixture
def copy(tmp_path):
    root = tmp_path / "jamsweep"
    shutil.copytree(PACKAGE, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root


def _add_import(path: Path, line: str) -> None:
    path.write_text(path.read_text() + f"\n{line}\n")


def test_checker_sees_an_import_against_the_wings(copy):
    _add_import(copy / "sim" / "observables.py", "from jamsweep.analysis import fit")
    assert any("wings point one way" in v for v in violations(copy))


def test_checker_sees_a_cycle_inside_a_wing(copy):
    _add_import(copy / "sim" / "state.py", "from jamsweep.sim.scene import Scene")
    assert any(v.startswith("import cycle") for v in violations(copy))


def test_checker_sees_a_kernel_importing_the_driver(copy):
    _add_import(copy / "sim" / "kernel" / "contact.py", "import jamsweep.sim.units")
    assert any("a kernel imports" in v for v in violations(copy))


def test_checker_sees_a_lazy_import_of_the_api(copy):
    path = copy / "campaign" / "store.py"
    path.write_text(path.read_text() + "\n\ndef _f():\n    from jamsweep import reduce\n")
    assert any("imports the public API" in v for v in violations(copy))


def test_public_api_names_resolve():
    import jamsweep

    for name in jamsweep.__all__:
        assert getattr(jamsweep, name) is not None, name
    with pytest.raises(AttributeError):
        jamsweep.no_such_name  # noqa: B018
