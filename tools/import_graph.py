"""Print suspctl's module import graph: its cycles, and each module's imports.

Every ``import`` counts, at module level or inside a function (a lazy import still
closes a loop). A node is a module (``suspctl.analysis.metrics``) or a package's
``__init__`` (``suspctl.analysis``); ``from suspctl.x import y`` is an edge to the
submodule ``suspctl.x.y`` when there is one, else to ``suspctl.x``. The parent packages
Python runs on the way are edges too (importing ``suspctl.a.b.c`` runs
``suspctl/a/__init__.py`` and ``suspctl/a/b/__init__.py``, whatever they import),
except the importer's own enclosing packages (already being initialised) and the root
(its loaders are lazy). A module that calls ``importlib.import_module`` or
``__import__`` has an edge to every module that one of its strings names: absolute
(``"suspctl.report"``), relative (``"..report"``, from its package) or a name in its
package (``"sim"``, as ``suspctl/__init__.py``'s PEP 562 loader has them).

Usage::

    python3 tools/import_graph.py            # the cycles (strongly connected components)
    python3 tools/import_graph.py --edges    # and every edge with file:line
    python3 tools/import_graph.py --src /elsewhere/src/suspctl   # another checkout
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections import defaultdict
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "suspctl"


def modules(src: Path = SRC) -> dict[str, Path]:
    """Every module of the package: dotted name -> file."""
    out = {}
    for path in sorted(src.rglob("*.py")):
        parts = ["suspctl", *path.relative_to(src).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    """The module ``name`` names, or its nearest enclosing known module."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        candidate = ".".join(parts[:k])
        if candidate in known:
            return candidate
    return None


def _string_targets(text: str, package: list[str]) -> list[str]:
    """The module names a string may name in an import by string, most likely first."""
    if not text.strip(".") or not all(p.isidentifier() for p in text.strip(".").split(".")):
        return []
    if text.startswith("."):  # relative, from the module's package
        level = len(text) - len(text.lstrip("."))
        base = package[:len(package) - (level - 1)]
        return [".".join(base + text.lstrip(".").split("."))]
    return [text, ".".join(package + text.split("."))]  # absolute, or a name in the package


def _add(edges, known, here: str, name: str, where: str) -> None:
    """The edges of one import of ``name`` by ``here``: the module it names and the
    parent packages Python runs on the way (not ``here``'s own, not the root)."""
    target = _resolve(name, known)
    if not target:
        return
    parts = target.split(".")
    own = {".".join(here.split(".")[:k]) for k in range(1, here.count(".") + 2)}
    parents = [".".join(parts[:k]) for k in range(2, len(parts))]
    for t in [p for p in parents if p not in own and p in known] + [target]:
        if t != here:
            edges[here].setdefault(t, []).append(
                where if t == target else f"{where} (runs {t.replace('.', '/')}/__init__.py)")


def graph(src: Path = SRC) -> dict[str, dict[str, list[str]]]:
    """module -> {imported module: ["file:line (lazy)", ...]} over every import."""
    known = modules(src)
    edges: dict[str, dict[str, list[str]]] = defaultdict(dict)
    for here, path in known.items():
        is_package = path.name == "__init__.py"
        package = here.split(".") if is_package else here.split(".")[:-1]
        tree = ast.parse(path.read_text(encoding="utf-8"))

        def visit(node, lazy, here=here, package=package, path=path):
            for child in ast.iter_child_nodes(node):
                inner = lazy or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
                names = []
                if isinstance(child, ast.ImportFrom):
                    if child.level:
                        base = package[:len(package) - (child.level - 1)]
                        module = ".".join(base + (child.module.split(".") if child.module
                                                  else []))
                    else:
                        module = child.module or ""
                    if module == "suspctl" or module.startswith("suspctl."):
                        for alias in child.names:
                            sub = f"{module}.{alias.name}"
                            names.append(sub if sub in known else module)
                elif isinstance(child, ast.Import):
                    names = [a.name for a in child.names
                             if a.name == "suspctl" or a.name.startswith("suspctl.")]
                for name in names:
                    where = f"{path.relative_to(src.parent)}:{child.lineno}"
                    _add(edges, known, here, name, where + (" (lazy)" if inner else ""))
                visit(child, inner)

        visit(tree, False)
        # Imports by string (a PEP 562 loader's ``importlib.import_module(_WHERE[name],
        # __name__)``, ``__import__("suspctl.x")``): every string of such a module that
        # names a module is an edge, as lazy as any function-level import.
        if any((isinstance(n, ast.Attribute) and n.attr == "import_module")
               or (isinstance(n, ast.Name) and n.id in ("import_module", "__import__"))
               for n in ast.walk(tree)):
            for node in ast.walk(tree):
                if isinstance(node, ast.Constant) and isinstance(node.value, str):
                    for name in _string_targets(node.value, package):
                        if name in known:
                            _add(edges, known, here, name, f"{path.relative_to(src.parent)}:"
                                 f"{node.lineno} (import_module)")
                            break
    for name in known:
        edges.setdefault(name, {})
    return {here: {target: list(dict.fromkeys(where)) for target, where in targets.items()}
            for here, targets in edges.items()}


def cycles(edges: dict[str, dict[str, list[str]]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))

    def strong(v):
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, {}):
            if w not in index:
                strong(w)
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

    for v in sorted(edges):
        if v not in index:
            strong(v)
    return sorted(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edges", action="store_true", help="print every edge too")
    parser.add_argument("--src", type=Path, default=SRC,
                        help="the package folder (default: this tree's src/suspctl)")
    args = parser.parse_args(argv)
    edges = graph(args.src)
    found = cycles(edges)
    print(f"{len(edges)} modules, {sum(map(len, edges.values()))} import edges, "
          f"{len(found)} cycle(s)")
    for component in found:
        print(f"cycle of {len(component)}: " + ", ".join(component))
        members = set(component)
        for here in component:
            for target, where in sorted(edges[here].items()):
                if target in members:
                    print(f"    {here} -> {target}  ({', '.join(where)})")
    if args.edges:
        for here in sorted(edges):
            for target, where in sorted(edges[here].items()):
                print(f"{here} -> {target}  ({', '.join(where)})")
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
