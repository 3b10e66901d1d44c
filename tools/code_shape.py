"""The shape of the code, as the next engineer meets it: lines per package, the largest files, the
longest functions, and the imports between the kernel's subpackages (lazy imports included).

    python tools/code_shape.py [--modules]    # --modules: every kernel module's imports too
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KERNEL = ROOT / "src" / "embr_kernel"
MODULES = set()  # every kernel module's name, filled below


def module_name(path: Path) -> str:
    """``embr_kernel.x.y`` of a file of the kernel."""
    parts = path.relative_to(KERNEL.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> set[str]:
    """The embr_kernel modules ``path`` imports, at any depth of its code (lazy imports too)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("embr_kernel")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("embr_kernel"):
                submodules = {f"{target}.{a.name}" for a in node.names} & MODULES
                found |= submodules if len(submodules) == len(node.names) else submodules | {target}
    return found


def kernel_graph() -> dict[str, set[str]]:
    """Kernel module → the kernel modules it imports (a package only where a name is taken from it)."""
    modules = {module_name(p): p for p in KERNEL.rglob("*.py")}
    return {m: {t for t in imports(p) if t in modules and t != m} for m, p in modules.items()}


MODULES.update(module_name(p) for p in KERNEL.rglob("*.py"))


def subpackage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 or (len(parts) == 2 and (KERNEL / parts[1]).is_dir()) else "(top)"


def main() -> None:
    files = (
        [p for p in ROOT.glob("src/**/*.py")]
        + [p for p in ROOT.glob("plugins/**/*.py")]
        + [p for p in ROOT.glob("characters/**/*.py")]
    )
    files = [p for p in files if ".venv" not in p.parts and "build" not in p.parts]
    lines = {p: len(p.read_text(encoding="utf-8").splitlines()) for p in files}
    by_package = Counter()
    for p, n in lines.items():
        rel = p.relative_to(ROOT).parts
        key = (
            "/".join(rel[:3])
            if rel[0] == "src" and len(rel) > 3
            else "src/embr_kernel (top level)"
            if rel[0] == "src"
            else "/".join(rel[:3])
        )
        by_package[key] += n
    print("lines per package")
    for key, n in sorted(by_package.items()):
        print(f"  {n:>6}  {key}")
    print(f"  {sum(lines.values()):>6}  in all ({len(files)} files)")
    print("\nlargest files")
    for p, n in sorted(lines.items(), key=lambda i: -i[1])[:10]:
        print(f"  {n:>6}  {p.relative_to(ROOT)}")
    functions = []
    for p in files:
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions.append(
                    (node.end_lineno - node.lineno + 1, f"{p.relative_to(ROOT)}:{node.lineno} {node.name}")
                )
    print("\nlongest functions")
    for n, where in sorted(functions, reverse=True)[:8]:
        print(f"  {n:>6}  {where}")
    graph = kernel_graph()
    edges = Counter(
        (subpackage(a), subpackage(b))
        for a, targets in graph.items()
        for b in targets
        if subpackage(a) != subpackage(b)
    )
    print(f"\nimports between the kernel's subpackages: {len(edges)} pairs, {sum(edges.values())} module edges")
    for (a, b), n in sorted(edges.items()):
        print(f"  {a:>16} → {b:<16} {n}")
    if "--modules" in sys.argv:
        for m in sorted(graph):
            print(f"{m}: {' '.join(sorted(graph[m]))}")


if __name__ == "__main__":
    main()
