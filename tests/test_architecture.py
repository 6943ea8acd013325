"""The shape of xlbuild/: a package per loop, imports only downwards, no cycle, small modules.

    cli.py          the face                       (may import every package)
    grading/        the gate, LibreOffice, judging  (classroom, build, core)
    classroom/      rosters, variants, class sets   (build, core)
    build/          one workbook                    (core)
    core/           params, model, layout, texts …  (nothing of xlbuild's but itself)

Read from the source with `ast`, every import counted (a function's own too), so a lazy import
cannot hide an upward arrow or a cycle. The rules are checked on a made-up tree first, so the
checker is known to find what it looks for.
"""
from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "xlbuild"
FLOORS = {"core": 0, "build": 1, "classroom": 2, "grading": 3}  # cli, __init__, __main__: the top
TOP = 4
MAX_MODULE_LINES, MAX_FUNCTION_LINES = 600, 60
CORE_MAY_NOT = ("xlsxwriter", "openpyxl", "formulas", "tqdm")  # no spreadsheet library below build


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path, root: Path) -> set[str]:
    """Every module `path` imports (absolute names), at any depth of the file."""
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)  # 'from . import model' names a module
    return out


def tree(root: Path) -> dict[str, set[str]]:
    """Module -> the package's own modules it imports."""
    files = {module_name(p, root): p for p in root.rglob("*.py")}
    return {m: {i for i in imports(p, root) if i in files and i != m} for m, p in files.items()}


def floor(module: str) -> int:
    parts = module.split(".")
    return FLOORS.get(parts[1], TOP) if len(parts) > 1 else TOP


def upward(graph: dict[str, set[str]]) -> list[str]:
    """'a -> b' for every import of a module on a higher floor than the importer's."""
    return sorted(f"{a} -> {b}" for a, bs in graph.items() for b in bs if floor(b) > floor(a))


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every cycle among the modules, each once, by depth-first search."""
    found, state = [], {}

    def visit(node, path):
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                found.append(path[path.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def parent_packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The graph without the edges to a package's own __init__ from inside it (importing a
    sibling through 'from . import x' names the package first)."""
    return {a: {b for b in bs if not a.startswith(b + ".")} for a, bs in graph.items()}


def long_functions(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            lines = node.end_lineno - node.lineno + 1
            if lines > MAX_FUNCTION_LINES:
                out.append(f"{path.name}:{node.lineno} {node.name} ({lines} lines)")
    return out


GRAPH = parent_packages(tree(PACKAGE))


def test_the_checker_finds_an_upward_import_and_a_cycle(tmp_path):
    """A made-up xlbuild/ with core importing grading, and build's two modules importing each
    other: both found; the same tree without them: nothing."""
    root = tmp_path / "xlbuild"
    for folder in ("core", "build", "grading"):
        (root / folder).mkdir(parents=True)
        (root / folder / "__init__.py").write_text('"""x"""\n')
    (root / "__init__.py").write_text("")
    (root / "core" / "model.py").write_text("def f():\n    from ..grading import judge\n")
    (root / "grading" / "judge.py").write_text("from ..core import model\n")
    (root / "build" / "a.py").write_text("from . import b\n")
    (root / "build" / "b.py").write_text("from .a import x\n")
    graph = parent_packages(tree(root))
    assert upward(graph) == ["xlbuild.core.model -> xlbuild.grading",
                             "xlbuild.core.model -> xlbuild.grading.judge"]
    assert sorted(map(tuple, cycles(graph))) == [("xlbuild.build.a", "xlbuild.build.b", "xlbuild.build.a"),
                                                  ("xlbuild.core.model", "xlbuild.grading.judge",
                                                   "xlbuild.core.model")]
    (root / "core" / "model.py").write_text("import numpy\n")
    (root / "build" / "b.py").write_text("x = 1\n")
    graph = parent_packages(tree(root))
    assert upward(graph) == [] and cycles(graph) == []


def test_every_import_points_down_a_floor_or_stays_on_it():
    assert len(GRAPH) > 30  # the whole package was read
    assert upward(GRAPH) == []


def test_no_import_cycle():
    assert cycles(GRAPH) == []


@pytest.mark.parametrize("package", sorted(FLOORS))
def test_each_package_says_what_it_owns_and_may_import(package):
    doc = ast.get_docstring(ast.parse((PACKAGE / package / "__init__.py").read_text(encoding="utf-8")))
    assert doc and "import" in doc, f"xlbuild/{package}/__init__.py: say what it owns and may import"


def test_the_core_knows_no_spreadsheet_library_and_the_model_no_word():
    core = [p for p in (PACKAGE / "core").rglob("*.py")]
    found = {f"{p.name}: {i}" for p in core for i in imports(p, PACKAGE) if i.split(".")[0] in CORE_MAY_NOT}
    assert found == set()
    assert GRAPH["xlbuild.core.model"] == set(), "the model imports nothing of xlbuild's (no texts)"


def test_every_package_is_installed():
    """pyproject.toml lists every folder of xlbuild/ that is a package (a missing one would be
    left out of a wheel, though the source checkout runs)."""
    with open(PACKAGE.parent / "pyproject.toml", "rb") as f:
        listed = set(tomllib.load(f)["tool"]["setuptools"]["packages"])
    folders = {module_name(p, PACKAGE) for p in PACKAGE.rglob("__init__.py")}
    assert folders - listed == set()
    assert {p for p in listed if not p.startswith("xlbuild.templates")} - folders == set()


def test_modules_and_functions_are_small():
    files = sorted(PACKAGE.rglob("*.py"))
    big = [f"{p.relative_to(PACKAGE)} ({n} lines)" for p in files
           if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES]
    assert big == []
    assert [f for p in files for f in long_functions(p)] == []
