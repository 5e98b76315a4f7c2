"""The package layout is the pipeline: no module imports from a folder after its own, no import cycles, no module
reaching into another object's private attributes, no function longer than 80 lines of code."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent / "nsmo"

# The pipeline, in order; a module may import from its own folder and from folders before it.
# Top-level helpers (errors, _checks, _numba, _toml, switching) sit below everything; cli.py above.
# io and identify sit beside the pipeline, after the model (identify reads logs through io). sweep runs the pipeline
# many times and keeps each run's report figures, so it comes after report (whose sweep module reads rows only).
ORDER = ["<shared>", "model", "io", "identify", "design", "estimation", "detect", "control", "sim", "live", "report",
         "sweep", "<cli>"]


def _folder(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in ("__init__",):
        return "<cli>" if module == "nsmo" else "<shared>"
    if parts[1] in ("cli", "__main__", "_parser", "_terminal"):   # the command line and its two helpers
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


def _code_lines(fn: ast.AST) -> int:
    """Lines of a function's body, its docstring left out."""
    body = fn.body
    first = body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        if len(body) == 1:
            return 0
        first = body[1]
    return fn.end_lineno - first.lineno + 1


def _private_reaches(tree: ast.AST) -> list[str]:
    """``x._name`` on anything but ``self`` or ``cls``."""
    return [ast.unparse(node) for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
            and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))
            and not (isinstance(node.value, ast.Call) and getattr(node.value.func, "id", None) == "super")]


def test_no_function_is_longer_than_80_lines_of_code():
    long = []
    for _, path, _ in _modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _code_lines(node) > 80:
                long.append(f"{path.relative_to(ROOT.parent)}:{node.lineno} {node.name} ({_code_lines(node)} lines)")
    assert not long, "functions over 80 lines of code:\n" + "\n".join(long)


def test_no_module_reaches_into_another_objects_private_attributes():
    """A module's objects keep their privates to themselves; modules such as ``_kernels`` are reached by name and
    their functions are public."""
    bad = [f"{path.relative_to(ROOT.parent)}: {hit}" for _, path, _ in _modules()
           for hit in _private_reaches(ast.parse(path.read_text()))]
    assert not bad, "private attributes of other objects:\n" + "\n".join(bad)


def test_the_rule_scanners_find_what_they_look_for():
    """A test that cannot fail proves nothing: both scanners flag a made-up offender."""
    src = 'def f(robot):\n    """doc"""\n' + "    x = 1\n" * 81 + "    return self._ok, robot._q, cls._ok, super()._ok\n"
    tree = ast.parse(src)
    assert _code_lines(tree.body[0]) == 82
    assert _private_reaches(tree) == ["robot._q"]


def test_cli_only_wires():
    """cli.py stays a wiring layer: under 350 lines, and no report text, file format or global print state."""
    text = (ROOT / "cli.py").read_text()
    assert len(text.splitlines()) < 350
    for fragment in ("set_printoptions", "json.dumps", ".write_text(", "savetxt"):
        assert fragment not in text, fragment
