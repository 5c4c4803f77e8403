"""The Python packages import one another without a circle: the graph of every import in
pipeline/, yade_cases/ and fineflow_formats/, at the top of a module and inside its functions
alike (a lazy import hides a circle from Python, not from this test), read from the source
with ast, must have no cycle. docs/architecture.md, "Python", gives the layers."""
import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("pipeline", "yade_cases", "fineflow_formats")


def modules(root: Path = REPO, packages=PACKAGES) -> dict[str, Path]:
    """Every module of the packages by dotted name (a package's __init__ by the package's)."""
    out = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _resolve(name: str, known: dict) -> str | None:
    """The longest known module that `name` (a dotted import target) names or lies in."""
    while name:
        if name in known:
            return name
        name = name.rpartition(".")[0]
    return None


def imports(module: str, path: Path, known: dict) -> set[str]:
    """The known modules `module` imports anywhere in its source."""
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[:len(base) - node.level + (1 if is_package else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module
            # `from . import cost` names the module pipeline.cost, `from .db import Run` lies in pipeline.db
            targets = [f"{prefix}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            hit = _resolve(t, known)
            if hit is not None and hit != module:
                out.add(hit)
    return out


def graph(root: Path = REPO, packages=PACKAGES) -> dict[str, set[str]]:
    known = modules(root, packages)
    return {m: imports(m, p, known) for m, p in known.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(g.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_every_package_is_there():
    for package in PACKAGES:
        assert (REPO / package / "__init__.py").is_file(), f"{package}/ is not a package"


def test_no_import_cycle():
    g = graph()
    assert len(g) > 30, sorted(g)  # the test reads the packages, not an empty folder
    assert "pipeline.paper_scale" in g["pipeline.analysis"]  # function-level and relative imports are read
    found = cycles(g)
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_the_formats_import_nothing_above_them():
    # fineflow_formats is the bottom layer: pipeline, yade_cases and bench import it, never the reverse
    g = graph()
    for module, targets in g.items():
        if module.startswith("fineflow_formats"):
            above = sorted(t for t in targets if not t.startswith("fineflow_formats"))
            assert not above, f"{module} imports {above}"
    assert any("fineflow_formats.snapshots" in g[m] for m in g if m.startswith("yade_cases"))
    assert "fineflow_formats.results_db" in g["pipeline.db"]


def test_a_cycle_is_found(tmp_path):
    # a circle closed only by an import inside a function, as pipeline/analysis.py and
    # pipeline/paper_scale.py had it: the test must see it
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .b import f\n")
    (pkg / "b.py").write_text("def f():\n    from . import a\n    return a\n")
    (pkg / "c.py").write_text("from pkg import b\n")
    g = graph(tmp_path, ("pkg",))
    assert g["pkg.a"] == {"pkg.b"} and g["pkg.b"] == {"pkg.a"} and g["pkg.c"] == {"pkg.b"}
    assert cycles(g) == [["pkg.a", "pkg.b"]]


if __name__ == "__main__":
    raise SystemExit(pytest.main([__file__, "-q"]))
