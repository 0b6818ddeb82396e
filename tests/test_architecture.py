"""The import graph of ``src/effcomm``: no circle, and each package imports only the packages
below it (docs/architecture.md gives the layers)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "effcomm"

#: The layers, lowest first: a module may import its own layer's and lower layers' modules.
#: Keep in step with docs/architecture.md.
LAYERS: list[set[str]] = [
    {"io", "errors", "stats", "seeding", "checks", "fidelity"},
    {"channels"},
    {"envs", "codes"},
    {"agents", "baselines", "evaluation", "play"},
    {"runs"},
    {"comm", "train"},
    {"experiments"},
    {"cli"},
]


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(SRC).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The effcomm modules that ``name`` imports, at module level or inside functions."""
    is_pkg = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                pkg = pkg[: len(pkg) - node.level + 1]
                base = ".".join([*pkg, base] if base else pkg)
            # ``from a import b``: b is a module of a, or a name defined in a
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]  # fmt: skip
        else:
            continue
        for t in targets:
            while t and t not in modules:
                t = t.rpartition(".")[0]
            if t.startswith("effcomm") and t != name:
                out.add(t)
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2:
        return None  # the top-level package
    for i, layer in enumerate(LAYERS):
        if parts[1] in layer:
            return i
    raise AssertionError(f"{module} is in no layer of LAYERS: add it (and to the docs)")


def test_no_import_circle():
    graph = _graph()
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if n.startswith(m + "."):  # a package's __init__ importing its own modules
                continue
            if state.get(n) == 1:
                circle = [*stack[stack.index(n) :], n]
                raise AssertionError("import circle: " + " -> ".join(circle))
            if n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_each_package_imports_only_lower_layers():
    bad = []
    for m, deps in sorted(_graph().items()):
        lm = _layer(m)
        for d in sorted(deps):
            ld = _layer(d)
            if lm is not None and ld is not None and ld > lm:
                bad.append(f"{m} -> {d}")
    assert not bad, "imports that run up the layers:\n" + "\n".join(bad)
