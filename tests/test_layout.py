"""The package layout is the pipeline: no module imports from a folder after its own, and no import cycles."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "nsmo"

# The pipeline, in order; a module may import from its own folder and from folders before it.
# Top-level helpers (errors, _checks, _numba, _toml, switching) sit below everything; cli.py above.
ORDER = ["<shared>", "model", "io", "identify", "design", "estimation", "control", "sim", "report", "<cli>"]


def _folder(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in ("__init__",):
        return "<cli>" if module == "nsmo" else "<shared>"
    if parts[1] == "cli" or parts[1] == "__main__":
        return "<cli>"
    if parts[1] in ORDER:
        return parts[1]
    return "<shared>"


def _modules():
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        yield ".".join(parts), path, is_pkg


def _imports(module: str, path: Path, is_pkg: bool, top_level_only: bool = False):
    """The nsmo modules that ``module`` imports (absolute names), each with its line."""
    tree = ast.parse(path.read_text())
    package = module if is_pkg else module.rpartition(".")[0]
    nodes = tree.body if top_level_only else ast.walk(tree)
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("nsmo"):
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                yield (sub if (ROOT.parent / (sub.replace(".", "/") + ".py")).exists()
                       or (ROOT.parent / sub.replace(".", "/")).is_dir() else target), node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("nsmo"):
                    yield alias.name, node.lineno


def test_no_import_climbs_back_up_the_pipeline():
    bad = []
    for module, path, is_pkg in _modules():
        own = ORDER.index(_folder(module))
        for target, line in _imports(module, path, is_pkg):
            if module == "nsmo" or target == "nsmo":
                continue
            if ORDER.index(_folder(target)) > own:
                bad.append(f"{path.relative_to(ROOT.parent)}:{line} imports {target}")
    assert not bad, "imports against the pipeline order:\n" + "\n".join(bad)


def test_no_import_cycles_at_module_level():
    graph = {}
    for module, path, is_pkg in _modules():
        graph[module] = {t for t, _ in _imports(module, path, is_pkg, top_level_only=True)
                         if t != module and not module.startswith(t + ".")}   # a module imports its parent package
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if state.get(t) == "open":
                pytest.fail("import cycle: " + " -> ".join(stack[stack.index(t):] + [t]))
            if t in graph and t not in state:
                visit(t)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_each_concept_keeps_its_kernels():
    """No kernel module serving several concepts at the top: only the shared helpers live in nsmo/_numba.py."""
    assert not (ROOT / "_kernels.py").exists()
    shared = ast.parse((ROOT / "_numba.py").read_text())
    def is_njit(d):
        return isinstance(d, ast.Call) and getattr(d.func, "id", None) == "njit"

    kernels = [n.name for n in shared.body if isinstance(n, ast.FunctionDef) and any(map(is_njit, n.decorator_list))]
    assert set(kernels) == {"sigma", "all_finite"}


def test_every_subpackage_is_installed():
    """pyproject lists every folder of nsmo/ (a missing one imports in a checkout but not from a wheel)."""
    import sys

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    listed = set(tomllib.loads((ROOT.parent / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {"nsmo." + p.parent.relative_to(ROOT).as_posix().replace("/", ".") for p in ROOT.rglob("__init__.py")
               if p.parent != ROOT}
    assert folders <= listed, f"missing from pyproject's packages: {sorted(folders - listed)}"
