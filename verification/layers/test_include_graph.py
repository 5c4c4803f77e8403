"""No two modules of the C++ code include each other, through any chain (docs/architecture.md,
"Layers"). A module is a header and its source file (core/io/json_reader.hpp and .cpp); a header
that only its folder's one source file includes (the engine's pass headers, included by
core/engine/engine.cpp alone) is part of that file's module. The layers' CMake libraries already
refuse an include of a higher layer; this finds circles within a layer too."""
import re
import sys
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
ROOTS = ("core", "app", "results_db")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def files():
    for root in ROOTS:
        yield from (p for p in (REPO / root).rglob("*") if p.suffix in (".hpp", ".cpp", ".h"))


def include_graph():
    graph = {}
    for path in files():
        rel = path.relative_to(REPO).as_posix()
        graph[rel] = {inc for inc in INCLUDE.findall(path.read_text()) if (REPO / inc).exists()}
    return graph


def modules(graph):
    """Each file's module: its path without the suffix, or for a private header the module of
    the one source file in its folder that includes it."""
    includers = defaultdict(set)
    for f, incs in graph.items():
        for inc in incs:
            includers[inc].add(f)
    module = {}
    for f in graph:
        stem = f.rsplit(".", 1)[0]
        users = includers.get(f, set())
        folder = f.rsplit("/", 1)[0]
        if (f.endswith(".hpp") and not Path(REPO / (stem + ".cpp")).exists() and len(users) == 1
                and next(iter(users)).endswith(".cpp") and next(iter(users)).rsplit("/", 1)[0] == folder):
            module[f] = next(iter(users)).rsplit(".", 1)[0]
        else:
            module[f] = stem
    # a private header included by another private header of the same module
    changed = True
    while changed:
        changed = False
        for f in graph:
            users = includers.get(f, set())
            targets = {module[u] for u in users}
            folder = f.rsplit("/", 1)[0]
            if (f.endswith(".hpp") and len(targets) == 1 and module[f] != next(iter(targets))
                    and not Path(REPO / (f.rsplit(".", 1)[0] + ".cpp")).exists()
                    and all(u.rsplit("/", 1)[0] == folder for u in users)):
                module[f] = next(iter(targets))
                changed = True
    return module


def cycles(graph, module):
    edges = defaultdict(set)
    for f, incs in graph.items():
        for inc in incs:
            if module[inc] != module[f]:
                edges[module[f]].add(module[inc])
    found, state = [], {}

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for n in sorted(edges[m]):
            if state.get(n) == 1:
                found.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(set(module.values())):
        if m not in state:
            visit(m, [])
    return found


def test_no_include_circle():
    graph = include_graph()
    found = cycles(graph, modules(graph))
    assert not found, "modules that include each other: " + "; ".join(" -> ".join(c) for c in found)


def test_a_circle_is_found():
    # the check itself: a made-up pair of modules that include each other is reported
    graph = {"core/a/x.hpp": set(), "core/a/x.cpp": {"core/a/x.hpp", "core/a/y.hpp"},
             "core/a/y.hpp": {"core/a/x.hpp"}, "core/a/y.cpp": {"core/a/y.hpp"}}
    module = {f: f.rsplit(".", 1)[0] for f in graph}
    assert cycles(graph, module)


if __name__ == "__main__":
    g = include_graph()
    c = cycles(g, modules(g))
    print(c or "no circle")
    sys.exit(1 if c else 0)
