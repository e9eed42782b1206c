"""The package's modules import each other without a cycle (imports inside functions too)."""

import ast
from pathlib import Path

import infantroll

PACKAGE = Path(infantroll.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str, known: dict[str, Path]) -> str | None:
    """The package module that ``name`` (a module, or a name in one) stands for."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def _type_checking_only(tree: ast.Module) -> set[int]:
    """Ids of the import nodes under ``if TYPE_CHECKING:``: annotations, never run."""
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return skip


def _imports(module: str, path: Path, known: dict[str, Path]) -> set[str]:
    """Every package module that ``module`` imports when it runs, at module level or in a
    function (imports for type checkers only are no runtime dependency)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out: set[str] = set()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _type_checking_only(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            # `from a import b` may import module a.b or name b of a
            names = [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        out.update(r for n in names if (r := _resolve(n, known)) and r != module)
    return out


def _graph() -> dict[str, set[str]]:
    known = _modules()
    return {m: _imports(m, p, known) for m, p in known.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as its modules in order (first repeated at the end), or None."""
    state: dict[str, str] = {}  # "open" while on the path, "done" once explored
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = "open"
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return [*path[path.index(nxt):], nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = "done"
        return None

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return None


def test_the_package_has_no_import_cycle():
    cycle = _cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_graph_sees_imports_inside_functions_and_finds_a_cycle():
    graph = _graph()
    # jobs.py imports the cohort trainer only inside its training stage
    assert "infantroll.train.cohort" in graph["infantroll.experiments.jobs"]
    assert "infantroll.experiments.jobs" in graph["infantroll.experiments.cohorts"]
    looped = {**graph, "infantroll.experiments.jobs": graph["infantroll.experiments.jobs"]
              | {"infantroll.experiments.cohorts"}}
    cycle = _cycle(looped)
    assert cycle is not None and cycle[0] == cycle[-1]
    assert {"infantroll.experiments.jobs", "infantroll.experiments.cohorts"} <= set(cycle)
