"""The layers of the design, checked by reading every import of every module (those inside
functions too): each subpackage imports only its own layer and the layers below it, there
are no import circles, and glfw, moderngl and trimesh stay where they belong.

The layers, bottom to top (README, "Architecture"):
    camera, mesh   (independent of each other)
    io             (files -> Model)
    gl             (moderngl, any context)
    app            (the viewer; glfw in app/window.py only)
    cli            (the commands)
`orbitview.errors` may be imported by every layer; the package root (the public names,
lazily) only by the command line.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "src" / "orbitview"
LAYERS = {"camera": 0, "mesh": 0, "io": 1, "gl": 2, "app": 3, "cli": 4}
SHARED = {"orbitview.errors"}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """Every module `path` imports, anywhere in it (lazy imports included)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            # `from orbitview.io import stl` imports the module orbitview.io.stl
            found |= {
                f"{node.module}.{alias.name}"
                for alias in node.names
                if (PACKAGE.parent / node.module.replace(".", "/") / f"{alias.name}.py").exists()
            }
    return found


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
GRAPH = {name: {m for m in imports_of(path) if m in MODULES} for name, path in MODULES.items()}


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


@pytest.mark.parametrize("module", sorted(MODULES))
def test_each_module_imports_only_its_layer_and_those_below(module):
    own = layer_of(module)
    for target in GRAPH[module]:
        if target in SHARED or target == module:
            continue
        theirs = layer_of(target)
        if target == "orbitview":  # the public facade: for the command line only
            assert own == "cli", f"{module} imports the package root"
            continue
        if own is None:  # the root and __main__ may use anything
            continue
        assert theirs is not None, f"{module} imports {target}, which is in no layer"
        if own in ("camera", "mesh"):
            assert theirs == own, f"{module} ({own}) imports {target} ({theirs})"
        else:
            assert LAYERS[theirs] <= LAYERS[own], (
                f"{module} ({own}) imports {target} from the higher layer {theirs}"
            )


def test_there_are_no_import_circles():
    circles = []
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(GRAPH[module]):
            if target == "orbitview" or target == module:
                continue
            if state.get(target) == 1:
                circles.append(" -> ".join([*path[path.index(target) :], target]))
            elif target not in state:
                visit(target, [*path, target])
        state[module] = 2

    for module in sorted(GRAPH):
        if module not in state:
            visit(module, [module])
    assert not circles, "import circles:\n" + "\n".join(circles)


@pytest.mark.parametrize(
    ("library", "allowed"),
    [
        ("glfw", {"orbitview.app.window"}),
        ("moderngl", {"orbitview.gl", "orbitview.app"}),
        ("trimesh", {"orbitview.io"}),
    ],
)
def test_libraries_are_imported_only_by_their_layer(library, allowed):
    users = {
        name
        for name, path in MODULES.items()
        if any(m == library or m.startswith(library + ".") for m in imports_of(path))
    }
    strays = {u for u in users if not any(u == a or u.startswith(a + ".") for a in allowed)}
    assert not strays, f"{library} imported outside {sorted(allowed)}: {sorted(strays)}"


def test_every_subpackage_says_what_it_holds_and_may_import():
    for layer in LAYERS:
        text = (PACKAGE / layer / "__init__.py").read_text()
        assert "May import" in text, f"{layer}/__init__.py does not say what it may import"


def test_the_public_names_stay_where_users_found_them():
    import orbitview

    for name in orbitview.__all__:
        assert getattr(orbitview, name) is not None, name
    from orbitview import rotation

    assert rotation.slerp is orbitview.slerp
