"""The shape of the code, checked from its source with ``ast`` (issue 19): the kernel's subpackages
import one way, in the order ``docs/architecture.md`` draws them, and no module imports itself
round a circle — lazy imports (inside functions) included."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
KERNEL = ROOT / "src" / "embr_kernel"
#: The kernel's layers, lowest first: a module imports from its own layer or those below it.
LAYERS = ("core", "contracts", "assets", "output", "plugin_system", "engine", "cli")
SOURCES = [ROOT / "src", *sorted(ROOT.glob("plugins/*/*/src")), *sorted(ROOT.glob("characters/*/src"))]


def _modules() -> dict[str, Path]:
    """Every module of the repository's packages by dotted name."""
    found = {}
    for source in SOURCES:
        for path in source.rglob("*.py"):
            parts = path.relative_to(source).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


MODULES = _modules()


def imports(name: str) -> set[str]:
    """The repository modules ``name`` imports anywhere in its code; ``from package import x`` counts
    as an import of the package only where ``x`` is not a module."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([node.module] if node.module else []))
            submodules = {f"{base}.{a.name}" for a in node.names} & MODULES.keys()
            found |= submodules if len(submodules) == len(node.names) else submodules | {base}
    return {m for m in found if m in MODULES and m != name}


GRAPH = {name: imports(name) for name in MODULES}


def layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if parts[0] == "embr_kernel" and len(parts) > 1 and parts[1] in LAYERS else None


def test_every_kernel_module_lives_in_a_layer():
    loose = sorted(
        m for m in MODULES if m.startswith("embr_kernel.") and layer(m) is None and m != "embr_kernel.__main__"
    )
    assert loose == [], f"kernel modules outside the layers {LAYERS}: {loose}"


def test_the_architecture_page_names_every_module_of_each_layer():
    """docs/architecture.md's layer table and the folders match one to one."""
    table = {}
    for line in (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| `") and len(cells) == 3 and cells[0].strip("`") in LAYERS:
            table[cells[0].strip("`")] = {m.strip(" `") for m in cells[1].split(",")}
    folders = {name: {p.stem for p in (KERNEL / name).glob("*.py") if p.stem != "__init__"} for name in LAYERS}
    assert table == folders


def test_kernel_files_stay_small_and_the_core_a_newcomer_reads_first_stays_short():
    """No kernel file over 400 lines; contracts + engine (what to read first) under 3,500."""
    sizes = {p: len(p.read_text(encoding="utf-8").splitlines()) for p in KERNEL.rglob("*.py")}
    assert {str(p.relative_to(KERNEL)): n for p, n in sizes.items() if n > 400} == {}
    first = sum(n for p, n in sizes.items() if p.parent.name in ("contracts", "engine"))
    assert first < 3500, f"contracts + engine: {first} lines"


def test_the_kernels_layers_import_one_way():
    upward = sorted(
        f"{a} ({LAYERS[layer(a)]}) imports {b} ({LAYERS[layer(b)]})"
        for a, targets in GRAPH.items()
        for b in targets
        if layer(a) is not None and layer(b) is not None and layer(b) > layer(a)
    )
    assert upward == [], "imports against the layer order:\n" + "\n".join(upward)


def test_nothing_in_the_kernel_imports_the_package_itself():
    # embr_kernel/__init__ gathers the public names from every layer: importing it from inside is a circle
    inside = sorted(m for m, targets in GRAPH.items() if m.startswith("embr_kernel.") and "embr_kernel" in targets)
    assert inside == [], f"kernel modules importing embr_kernel itself: {inside}"


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` (its modules in order), or None."""
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return path[path.index(target) :] + [target]
            if target not in state and (found := visit(target)):
                return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


@pytest.mark.parametrize("package", sorted({m.split(".")[0] for m in MODULES}))
def test_no_import_circles(package):
    graph = {
        m: {t for t in targets if t.split(".")[0] == package}
        for m, targets in GRAPH.items()
        if m.split(".")[0] == package
    }
    cycle = _cycle(graph)
    assert cycle is None, "an import circle: " + " → ".join(cycle)


def test_the_kernels_subpackages_import_one_way_as_packages():
    edges = {
        (LAYERS[layer(a)], LAYERS[layer(b)])
        for a, targets in GRAPH.items()
        for b in targets
        if layer(a) is not None and layer(b) is not None and layer(a) != layer(b)
    }
    graph = {a: {b for x, b in edges if x == a} for a in LAYERS}
    assert _cycle(graph) is None


COMMAND_MODULES = {m for m in MODULES if m.startswith("embr_kernel.cli.") and m.endswith("_commands")}


def _kernel_names_imported(module: str) -> list[tuple[str, str]]:
    """(module, name) of every ``from embr_kernel… import name`` in ``module``."""
    found = []
    for node in ast.walk(ast.parse(MODULES[module].read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").startswith("embr_kernel"):
            found += [(node.module, a.name) for a in node.names]
    return found


def test_plugins_use_the_kernels_public_api_only():
    plugins = [m for m in MODULES if not m.startswith("embr_kernel")]
    private = sorted(
        f"{m}: {source}.{name}"
        for m in plugins
        for source, name in _kernel_names_imported(m)
        if name.startswith("_") or any(part.startswith("_") for part in source.split("."))
    )
    commands = sorted(f"{m}: {t}" for m in plugins for t in GRAPH[m] if t in COMMAND_MODULES)
    assert private == [], "plugins importing private kernel names:\n" + "\n".join(private)
    assert commands == [], "plugins importing built-in command modules (use embr_kernel.cli):\n" + "\n".join(commands)
