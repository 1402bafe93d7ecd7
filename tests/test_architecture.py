"""The layering that ARCHITECTURE.md describes, checked on the code: no import circles, no
upward imports between crates, and each Python module importing only what its layer may."""

from __future__ import annotations

import ast
import graphlib
import pathlib
import re
import sys

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "turbo"


def module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


#: Every module of the package, the native one included.
MODULE_NAMES = {module_name(p) for p in PACKAGE.rglob("*.py")} | {"turbo._core"}


def _type_checking(node: ast.If) -> bool:
    return isinstance(node.test, ast.Name | ast.Attribute) and "TYPE_CHECKING" in ast.unparse(node.test)


def turbo_imports(path: pathlib.Path, *, top_level: bool) -> set[str]:
    """The turbo modules ``path`` imports: at module level only (``top_level``), or anywhere;
    ``if TYPE_CHECKING:`` blocks never count."""
    tree = ast.parse(path.read_text())
    found: set[str] = set()
    package = module_name(path) if path.name == "__init__.py" else module_name(path).rpartition(".")[0]

    def visit(nodes: list[ast.stmt], depth: int) -> None:
        for node in nodes:
            if isinstance(node, ast.If) and _type_checking(node):
                visit(node.orelse, depth)
                continue
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names if a.name.split(".")[0] == "turbo")
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + [base])
                    base = base.rstrip(".")
                if base.split(".")[0] == "turbo":
                    # `from turbo import _core` imports the module turbo._core.
                    subs = {f"{base}.{a.name}" for a in node.names} & MODULE_NAMES
                    found.update(subs or {base})
            for field in ("body", "orelse", "finalbody", "handlers"):
                children = getattr(node, field, None)
                if not children:
                    continue
                inner = isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)
                if top_level and isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    continue
                visit(children, depth + inner)

    visit(tree.body, 0)
    return {m for m in found if m != module_name(path)}


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def resolve(name: str) -> str:
    """``name`` as a module of the package (an imported name inside a module maps to it)."""
    while name not in MODULE_NAMES and "." in name:
        name = name.rpartition(".")[0]
    return name


def test_python_imports_have_no_circles() -> None:
    graph = {m: {resolve(i) for i in turbo_imports(p, top_level=True)} - {m} for m, p in MODULES.items()}
    graphlib.TopologicalSorter(graph).prepare()  # raises CycleError on a circle


#: What each low layer may import of turbo (anywhere in the module, functions included).
ALLOWED = {
    "turbo.errors": set(),
    "turbo.atomic_io": {"turbo.errors"},
    "turbo.bem": {"turbo._core", "turbo.errors"},
    "turbo.plant": {"turbo._core", "turbo.errors"},
    "turbo.summary": {"turbo._core"},
    "turbo.turbines": {"turbo._core", "turbo.errors", "turbo.bem", "turbo.plant"},
    "turbo.agents.bo": {"turbo.errors", "turbo.atomic_io"},
    # plots.power_curve solves the ideal curve it draws with analysis.steady_state.
    "turbo.plots": {
        "turbo._core",
        "turbo.errors",
        "turbo.atomic_io",
        "turbo.bem",
        "turbo.plant",
        "turbo.analysis.steady_state",
    },
}
_DDPG_HELPERS = {
    f"turbo.agents.{h}"
    for h in ("obs_scaling", "replay", "noise", "checkpoint", "episode_log", "ddpg_config")
}
for _helper in _DDPG_HELPERS:
    ALLOWED[_helper] = {"turbo.errors", "turbo.atomic_io"} | (_DDPG_HELPERS - {_helper})


@pytest.mark.parametrize("module", sorted(ALLOWED))
def test_low_layers_import_only_what_they_may(module: str) -> None:
    imported = {resolve(i) for i in turbo_imports(MODULES[module], top_level=False)}
    assert imported <= ALLOWED[module], f"{module} imports {sorted(imported - ALLOWED[module])}"


def test_no_module_imports_the_cli_or_the_experiments_from_below() -> None:
    high = ("turbo.cli", "turbo.experiments")
    for m, p in MODULES.items():
        if m.startswith(high) or m == "turbo":
            continue
        imported = {resolve(i) for i in turbo_imports(p, top_level=False)}
        assert not {i for i in imported if i.startswith(high)}, m


def test_crates_depend_only_downward() -> None:
    def turbo_deps(crate: str) -> set[str]:
        manifest = tomllib.loads((ROOT / "crates" / crate / "Cargo.toml").read_text())
        return {d for d in manifest.get("dependencies", {}) if d.startswith("turbo")}

    assert turbo_deps("bem") == set()
    assert turbo_deps("plant") == {"turbo-bem"}
    for crate in ("bem", "plant"):
        manifest = (ROOT / "crates" / crate / "Cargo.toml").read_text()
        assert "pyo3" not in manifest and "numpy" not in manifest, crate


def test_bindings_plant_modules_do_not_import_the_controllers() -> None:
    for path in (ROOT / "crates" / "py" / "src" / "plant").glob("*.rs"):
        assert not re.search(r"crate::controllers", path.read_text()), path.name
