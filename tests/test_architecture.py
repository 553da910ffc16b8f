"""The house's rules on imports: every module of the three packages imports on its own, and no two modules import
each other, except the lazy conveniences listed here (the layers between packages are import-linter's contracts in
pyproject.toml, run by `make lint`)."""

from __future__ import annotations

import ast
import multiprocessing
import pkgutil
import subprocess
import sys
import traceback
from pathlib import Path

import grimp

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("processing", "server", "jitterlab")

# Module circles that exist only through an import inside a function, each a convenience worth its circle:
ALLOWED_CIRCLES = {
    # Motion.save() writes jitterlab's own format; the writer (datasets.native) builds Motions.
    frozenset({"processing.motion", "processing.datasets.native"}),
    # The registry looks a plugin's method up on first use; a plugin module registers Methods.
    frozenset({"processing.smoothing.registry", "processing.smoothing.plugins"}),
}


def _modules() -> list[str]:
    out = []
    for package in PACKAGES:
        out.append(package)
        for info in pkgutil.walk_packages([str(REPO / package)], prefix=f"{package}."):
            # Alembic loads its scripts by path (not as modules); a __main__ runs the program when imported.
            if ".migrations" not in info.name and not info.name.endswith(".__main__"):
                out.append(info.name)
    return sorted(out)


# Third-party packages the project's modules import, loaded once before the forks so that each child is quick.
_PRELOAD = ("numpy", "scipy.signal", "scipy.interpolate", "scipy.spatial.transform", "scipy.stats", "torch", "flask",
            "sqlalchemy", "alembic", "pandas", "matplotlib.pyplot", "onnxruntime", "pydantic", "yaml", "pygltflib",
            "numba")


def _import_each_alone() -> list[str]:
    """In this (fresh) interpreter: import the third-party packages, then each project module in a forked child
    that has imported none of the project; the failures, one text each."""
    for name in _PRELOAD:
        __import__(name)
    assert not [m for m in sys.modules if m.split(".")[0] in PACKAGES]
    context = multiprocessing.get_context("fork")
    errors = context.Queue()
    failed = []
    for name in _modules():
        child = context.Process(target=_import_alone, args=(name, errors))
        child.start()
        child.join(timeout=120)
        if child.exitcode != 0:
            failed.append(f"{name}: exit code {child.exitcode}")
    while not errors.empty():
        failed.append(errors.get())
    return failed


def _import_alone(name: str, errors: multiprocessing.Queue) -> None:
    try:
        __import__(name)
    except BaseException:  # noqa: BLE001 - reported to the parent, which fails the test with it
        errors.put(f"{name}: {traceback.format_exc(limit=3)}")
        raise SystemExit(1) from None


def test_every_module_imports_in_an_interpreter_that_has_imported_none_of_the_project():
    modules = _modules()
    assert {"processing.tuning", "processing.training.train", "server.api", "jitterlab.cli"} <= set(modules)
    # The pytest process has imported the project (conftest): a new interpreter runs the imports.
    out = subprocess.run([sys.executable, __file__], cwd=REPO, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-4000:]
    assert f"{len(modules)} modules imported alone" in out.stdout


def _circles(graph: grimp.ImportGraph) -> list[set[str]]:
    """Strongly connected components of the module graph with more than one module (Tarjan, iterative)."""
    edges = {m: sorted(graph.find_modules_directly_imported_by(m)) for m in sorted(graph.modules)}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[set[str]] = []
    for root in edges:
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = len(index)
                stack.append(node)
                on_stack.add(node)
            if i < len(edges[node]):
                work.append((node, i + 1))
                nxt = edges[node][i]
                if nxt not in index:
                    work.append((nxt, 0))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            if low[node] == index[node]:
                component = set()
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    component.add(top)
                    if top == node:
                        break
                if len(component) > 1:
                    found.append(component)
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
    return found


def test_no_two_modules_import_each_other_except_the_listed_lazy_conveniences():
    graph = grimp.build_graph(*PACKAGES, include_external_packages=False)
    circles = [c for c in _circles(graph) if frozenset(c) not in ALLOWED_CIRCLES]
    assert not circles, f"module circles: {[sorted(c) for c in circles]}"
    for allowed in ALLOWED_CIRCLES:  # each still a circle, and one of its two directions only inside a function
        a, b = sorted(allowed)
        assert {a, b} <= graph.modules
        directions = [_indented(graph, x, y) for x, y in ((a, b), (b, a))]
        assert all(d is not None for d in directions), f"{a} and {b} no longer import each other: unlist them"
        assert any(directions), f"{a} and {b} import each other at module level"


def _indented(graph: grimp.ImportGraph, importer: str, imported: str) -> bool | None:
    """None if ``importer`` does not import ``imported``; else whether every such import is indented (inside a
    function: the import runs when it is called, not when the module loads)."""
    details = graph.get_import_details(importer=importer, imported=imported)
    if not details:
        return None
    path = REPO / Path(*importer.split("."))
    source = (path / "__init__.py" if path.is_dir() else path.with_suffix(".py")).read_text().splitlines()
    return all(source[d["line_number"] - 1].startswith(" ") for d in details)


def test_the_circle_finder_finds_a_circle(tmp_path, monkeypatch):
    # The finder itself, on a made-up package with one circle (a -> b -> a) and one chain (c -> a).
    pkg = tmp_path / "circlepkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from circlepkg import b\n")
    (pkg / "b.py").write_text("def f():\n    from circlepkg import a\n")
    (pkg / "c.py").write_text("from circlepkg import a\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    graph = grimp.build_graph("circlepkg")
    assert _circles(graph) == [{"circlepkg.a", "circlepkg.b"}]



MAX_FUNCTION_LINES = 80


def _long_functions(root: Path) -> list[str]:
    """``path:line name (N lines)`` of every function or method over MAX_FUNCTION_LINES lines under ``root``."""
    out = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    out.append(f"{path.relative_to(root.parent)}:{node.lineno} {node.name} ({lines} lines)")
    return out


def test_no_function_of_the_product_is_longer_than_a_screen():
    long = [f for package in PACKAGES for f in _long_functions(REPO / package)]
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_the_length_check_sees_a_long_function(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES - 1))
    (pkg / "a.py").write_text(f"def short():\n{body}\n\n\ndef long():\n{body}\n    return 0\n")
    assert _long_functions(pkg) == [f"pkg/a.py:{MAX_FUNCTION_LINES + 3} long ({MAX_FUNCTION_LINES + 1} lines)"]

if __name__ == "__main__":  # run by the first test in a new interpreter
    sys.path.insert(0, str(REPO))
    problems = _import_each_alone()
    print("\n".join(problems) if problems else f"{len(_modules())} modules imported alone")
    sys.exit(1 if problems else 0)
