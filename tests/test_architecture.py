"""The package's shape (docs/architecture.md): imports flow one way, the core never imports the
outer layers, and nothing outside a robot's own module knows the Go2."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parents[1] / "src" / "zoco"
OUTER = ("zoco.outputs", "zoco.pictures", "zoco.batch", "zoco.cli", "zoco.api")
"""What the core must not import: results and datasets, pictures, batches, the command line."""
CORE = ("zoco.errors", "zoco.files", "zoco.plugins", "zoco.settings", "zoco.config", "zoco.plan", "zoco.gaits",
        "zoco.spline", "zoco.cost", "zoco.stance", "zoco.problem", "zoco.solver", "zoco.result", "zoco.metrics",
        "zoco.robots", "zoco.scenes", "zoco.tasks", "zoco.optimizers", "zoco.rollout")


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """zoco modules `name` imports anywhere in its file (TYPE_CHECKING and function bodies too)."""
    found = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for n in names:
            while n and n not in known:
                n = n.rpartition(".")[0]
            if n and n != name:
                found.add(n)
    return found


MODULES = _modules()
FACES = {name for name, path in MODULES.items() if path.name == "__init__.py"}
GRAPH = {name: _imports(name, path, set(MODULES)) - FACES for name, path in MODULES.items()}


def _in(name: str, packages: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in packages)


def test_no_import_cycles():
    """Depth-first search over the module graph (imports of package faces aside: they only re-export)."""
    state: dict[str, int] = {}

    def visit(name: str, trail: list[str]) -> None:
        state[name] = 1
        for dep in sorted(GRAPH[name]):
            if state.get(dep) == 1:
                pytest.fail("import cycle: " + " -> ".join(trail[trail.index(dep):] + [dep]))
            if dep not in state:
                visit(dep, trail + [dep])
        state[name] = 2

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])


def test_the_core_never_imports_outputs_pictures_batch_or_the_cli():
    offenders = {name: sorted(d for d in deps if _in(d, OUTER)) for name, deps in GRAPH.items()
                 if _in(name, CORE) and name not in FACES}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_nothing_outside_the_robots_names_the_go2():
    """The Go2's facts live in zoco/robots/: its module and constants are imported there alone, and
    its name appears elsewhere only as the configs' default robot."""
    importers = sorted(name for name, deps in GRAPH.items()
                       if {"zoco.robots.go2", "zoco.robots.go2_constants"} & deps and not _in(name, ("zoco.robots",)))
    assert importers == []
    named = sorted(str(path.relative_to(PACKAGE)) for path in PACKAGE.rglob("*.py")
                   if '"go2"' in path.read_text() and not path.is_relative_to(PACKAGE / "robots"))
    assert named == ["config.py"]


def test_modules_and_functions_stay_small():
    too_long = {name: n for name, path in MODULES.items() if (n := len(path.read_text().splitlines())) > 330}
    assert too_long == {}
    functions = {f"{name}.{node.name}": node.end_lineno - node.lineno + 1 for name, path in MODULES.items()
                 for node in ast.walk(ast.parse(path.read_text()))
                 if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef)}
    assert {k: v for k, v in functions.items() if v > 60} == {}
