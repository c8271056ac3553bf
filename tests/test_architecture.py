"""The package's layout rules, checked on the source with ``ast`` (issue: one house for the pipeline).

- no import cycle between the modules of ``src/swarmtopo``;
- each layer imports only from the layers below it (the pipeline order);
- imports inside functions only for optional heavy dependencies, never of the package itself,
  each with a comment saying why;
- no module over 450 lines and no function over 60 lines (numba kernels excepted).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "swarmtopo"

#: Layers, lowest first. A module may import from its own layer and the layers before it.
LAYERS: list[tuple[str, ...]] = [
    ("errors",),
    ("_version", "_validate", "_gate", "grid", "_io", "_digital", "_edt", "_zip", "outputs"),
    ("domain",),
    ("logs",),
    ("swarm",),
    ("probability",),
    ("topology",),
    ("segmentation",),
    ("confidence",),
    ("gvd",),
    ("topomap",),
    ("plot",),
    ("pipeline",),
    ("evaluate", "export"),
    ("report",),
    ("experiment",),
    ("server",),
    ("cli", "__main__"),
]
MAX_MODULE_LINES = 450
MAX_FUNCTION_LINES = 60


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def _imports(module: str, path: Path) -> list[tuple[str, int, bool]]:
    """(imported swarmtopo module, line, inside a function) for every runtime import."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: list[tuple[str, int, bool]] = []

    def resolve(node: ast.ImportFrom) -> str:
        if node.level == 0:
            return node.module or ""
        base = package.split(".")
        base = base[: len(base) - (node.level - 1)]
        return ".".join(base + ([node.module] if node.module else []))

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                continue
            fn = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.split(".")[0] == "swarmtopo":
                        found.append((alias.name, child.lineno, in_function))
            elif isinstance(child, ast.ImportFrom):
                target = resolve(child)
                if target.split(".")[0] != "swarmtopo":
                    continue
                for alias in child.names:
                    sub = f"{target}.{alias.name}"
                    found.append((sub if sub in MODULES else target, child.lineno, in_function))
            visit(child, fn)

    visit(tree, False)
    return found


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for m, path in MODULES.items():
        for target, _, _ in _imports(m, path):
            if target in MODULES and target != m:
                graph[m].add(target)
    return graph


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2:
        return None  # the front door, swarmtopo/__init__.py, may import every stage
    for i, names in enumerate(LAYERS):
        if parts[1] in names:
            return i
    return None


def test_every_module_has_a_layer():
    missing = [m for m in MODULES if m != "swarmtopo" and _layer(m) is None]
    assert not missing, f"modules in no layer of tests/test_architecture.py: {missing}"


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of `graph` as a list of nodes (first == last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return [*stack[stack.index(v):], v]
            if v not in state and (cycle := dfs(v)):
                return cycle
        stack.pop()
        state[u] = 2
        return None

    for m in sorted(graph):
        if m not in state and (cycle := dfs(m)):
            return cycle
    return None


def test_no_import_cycle():
    cycle = _find_cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_cycle_detector_finds_a_planted_cycle():
    # the detector itself must be able to fail
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    cycle = _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}})
    assert cycle is not None and cycle[0] == cycle[-1] and set(cycle) == {"a", "b", "c"}


def test_layers_import_only_downwards():
    bad = []
    for m, path in MODULES.items():
        lm = _layer(m)
        if lm is None:
            continue
        for target, line, _ in _imports(m, path):
            lt = _layer(target)
            if lt is not None and lt > lm:
                bad.append(f"{path.relative_to(SRC.parent)}:{line} imports {target} (a later stage)")
    assert not bad, "\n".join(bad)


#: The one exception: the command line imports the stages inside each subcommand's runner, so that
#: building the parser (``swarmtopo --help``) loads no numba, scipy or matplotlib (issue 10).
LAZY_PACKAGE_IMPORTS = ("swarmtopo.cli",)


def test_no_package_import_inside_functions():
    bad = [f"{path.relative_to(SRC.parent)}:{line} imports {target} inside a function"
           for m, path in MODULES.items() for target, line, inner in _imports(m, path)
           if inner and not m.startswith(LAZY_PACKAGE_IMPORTS)]
    assert not bad, "\n".join(bad)


def test_imports_inside_functions_say_why():
    bad = []
    for path in MODULES.values():
        lines = path.read_text().splitlines()
        tree = ast.parse("\n".join(lines))
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    here, above = lines[node.lineno - 1], lines[node.lineno - 2] if node.lineno > 1 else ""
                    if "#" not in here and not above.strip().startswith("#"):
                        bad.append(f"{path.relative_to(SRC.parent)}:{node.lineno}: {here.strip()}")
    assert not bad, "imports inside functions need a comment (why lazy):\n" + "\n".join(sorted(set(bad)))


def test_module_sizes():
    big = {str(p.relative_to(SRC.parent)): n for p in MODULES.values()
           if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"


def _is_numba(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in {"njit", "jit", "vectorize", "guvectorize", "stencil"}:
            return True
    return False


def test_function_sizes():
    long = []
    for path in MODULES.values():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _is_numba(node):
                body = node.body
                # the docstring does not count
                if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                    body = body[1:]
                if not body:
                    continue
                n = body[-1].end_lineno - body[0].lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(SRC.parent)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(long)


def test_front_door_exposes_the_stages():
    import swarmtopo

    for name in ("domain", "logs", "swarm", "probability", "topology", "segmentation", "gvd", "topomap",
                 "pipeline", "evaluate", "experiment", "plot", "report"):
        assert hasattr(swarmtopo, name), f"swarmtopo.{name} is not reachable from `import swarmtopo`"
    for name in ("simulate", "build_map", "TopoMap", "SwarmtopoError"):
        assert hasattr(swarmtopo, name)
