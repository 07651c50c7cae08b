"""The packages are laid in layers by role (docs/architecture.md, "The parts"): a module imports
only its own layer and the layers below it, and no two modules import each other, directly or
round a longer loop. Every import counts, at module level or inside a function."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

LAYERS = (
    ("roadevo.errors", "roadevo._jit", "roadevo._random", "roadevo.provenance", "roadevo.controller"),
    ("roadevo.scene", "roadevo.robot", "roadevo.camera"),
    ("roadevo.trial",),
    ("roadevo.optim",),
    ("roadevo.config",),
    ("roadevo.evolution",),
    ("roadevo.evaluation",),
    ("roadevo.analysis",),
    ("roadevo.campaigns",),
    ("roadevo.envs", "roadevo.api", "roadevo.cli", "roadevo.__main__"),
)
"""Bottom floor first."""


def modules() -> dict[str, Path]:
    out = {}
    for path in sorted((SRC / "roadevo").rglob("*.py")):
        parts = path.relative_to(SRC).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def imports(path: Path, known: dict[str, Path]) -> set[str]:
    """The roadevo modules ``path`` imports (a name imported from a package counts as its module
    when it is one, else as the package)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.split(".")[0] == "roadevo")
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "roadevo" and not node.level:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in known else node.module)
    return found


def layer(module: str) -> int | None:
    """The layer of a module; None for the package root (its metadata, ``__version__``, and the
    lazy re-exports of the public API sit outside the layers)."""
    for i, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    assert module == "roadevo", f"{module} is in no layer: add it to LAYERS and to docs/architecture.md"
    return None


def test_every_import_goes_to_the_same_layer_or_below():
    known = modules()
    upward = []
    for module, path in known.items():
        own = layer(module)
        for target in imports(path, known):
            other = layer(target)
            if own is not None and other is not None and other > own:
                upward.append(f"{module} (layer {own + 1}) imports {target} (layer {other + 1})")
    assert not upward, "imports that run back up the layers:\n  " + "\n  ".join(upward)


def test_the_package_root_is_imported_only_for_its_version():
    known = modules()
    for module, path in known.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "roadevo":
                assert [a.name for a in node.names] == ["__version__"], f"{module} imports {node.names[0].name} from roadevo"


def test_no_two_modules_import_each_other():
    known = modules()
    graph = {m: imports(p, known) - {m} for m, p in known.items()}
    graph["roadevo"] = set()  # the root's lazy re-exports and registration are not layering imports
    cycles, state = [], {}

    def visit(m, stack):
        state[m] = "open"
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == "open":
                cycles.append(" -> ".join(stack[stack.index(n):] + [n]))
            elif n not in state:
                visit(n, stack)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert not cycles, "import circles:\n  " + "\n  ".join(cycles)
