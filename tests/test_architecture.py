"""The layers of the design, checked by reading every import of every module (those inside
functions too, relative ones resolved from the module's package, and the string literals
given to `importlib.import_module` or `__import__`): each subpackage imports only its own
layer and the layers below it, there are no import circles, and glfw, moderngl and trimesh
stay where they belong. A layer may not import by a computed name, which no reader of the
source can follow; the package root does (its lazy public names) and is in no layer.

The layers, bottom to top (docs/architecture.md, "Architecture"):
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
LAYERS = {"camera": 0, "mesh": 0, "io": 1, "gl": 2, "app": 3, "dataset": 3, "notebook": 3, "cli": 4}
SHARED = {"orbitview.errors"}
#: The calls that import the module their first argument names.
IMPORT_CALLS = {"import_module", "__import__"}
#: What `imports_of` reports for an import call whose name is not a string literal.
COMPUTED = "<computed>"


def module_name(path: Path, package: Path = PACKAGE) -> str:
    parts = path.relative_to(package.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str, package: Path = PACKAGE) -> bool:
    """Whether `name` is a module or subpackage of the tree at `package`."""
    where = package.parent / name.replace(".", "/")
    return where.with_suffix(".py").exists() or (where / "__init__.py").exists()


def absolute(name: str, level: int, home: str) -> str:
    """The module `name` with `level` leading dots names, seen from the package `home`."""
    if level == 0:
        return name
    parts = home.split(".")
    base = ".".join(parts[: len(parts) - level + 1])
    return f"{base}.{name}" if name else base


def _import_call_target(node: ast.Call, home: str, calls: set[str]) -> str | None:
    """The module an import call (a function named in `calls`) imports, COMPUTED when its
    name is no string literal, None for any other call."""
    func = node.func
    called = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
    if called not in calls or not node.args:
        return None
    name = node.args[0]
    if not (isinstance(name, ast.Constant) and isinstance(name.value, str)):
        return COMPUTED
    dots = len(name.value) - len(name.value.lstrip("."))
    if called != "__import__" and len(node.args) > 1:  # import_module(".x", "a.b")
        anchor = node.args[1]
        if isinstance(anchor, ast.Constant) and isinstance(anchor.value, str):
            home = anchor.value
    return absolute(name.value[dots:], dots, home)


def imports_of(path: Path, package: Path = PACKAGE) -> set[str]:
    """Every module `path` imports, anywhere in it (lazy imports included), by its absolute
    name; COMPUTED among them where an import call's name is worked out at run time."""
    name = module_name(path, package)
    home = name if path.name == "__init__.py" else name.rpartition(".")[0]
    tree = ast.parse(path.read_text())
    calls = IMPORT_CALLS | {  # `from importlib import import_module as fetch`
        alias.asname
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.module == "importlib"
        for alias in node.names
        if alias.name == "import_module" and alias.asname
    }
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = absolute(node.module or "", node.level, home)
            found.add(base)
            # `from orbitview.io import stl` (or `from ..io import stl`) imports orbitview.io.stl
            found |= {
                f"{base}.{alias.name}"
                for alias in node.names
                if is_module(f"{base}.{alias.name}", package)
            }
        elif isinstance(node, ast.Call):
            target = _import_call_target(node, home, calls)
            if target is not None:
                found.add(target)
    return found


def modules_of(package: Path = PACKAGE) -> dict[str, Path]:
    return {module_name(p, package): p for p in sorted(package.rglob("*.py"))}


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """Each module of the tree at `package` and the modules of that tree it imports
    (COMPUTED kept: it stands for any of them)."""
    modules = modules_of(package)
    return {
        name: {m for m in imports_of(path, package) if m in modules or m == COMPUTED}
        for name, path in modules.items()
    }


MODULES = modules_of()
GRAPH = import_graph()


def layer_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def layer_violations(module: str, targets: set[str]) -> list[str]:
    """What breaks the layers among `module`'s imports `targets`, one line each."""
    own = layer_of(module)
    found = []
    for target in sorted(targets):
        if target in SHARED or target == module:
            continue
        theirs = layer_of(target)
        if target == COMPUTED:
            if own is not None:
                found.append(f"{module} ({own}) imports a module by a computed name")
        elif target == "orbitview":  # the public facade: for the command line only
            if own != "cli":
                found.append(f"{module} imports the package root")
        elif own is None:  # the root and __main__ may use anything
            continue
        elif theirs is None:
            found.append(f"{module} imports {target}, which is in no layer")
        elif own in ("camera", "mesh"):
            if theirs != own:
                found.append(f"{module} ({own}) imports {target} ({theirs})")
        elif LAYERS[theirs] > LAYERS[own]:
            found.append(f"{module} ({own}) imports {target} from the higher layer {theirs}")
    return found


@pytest.mark.parametrize("module", sorted(MODULES))
def test_each_module_imports_only_its_layer_and_those_below(module):
    assert not layer_violations(module, GRAPH[module])


#: An upward import from camera/x.py, spelled each way the check must see through.
UPWARD = "orbitview.gl.renderer (gl)"
IMPORT = "from importlib import import_module"


@pytest.mark.parametrize(
    ("source", "broken"),
    [
        ("from ..gl import renderer", UPWARD),
        ("from ..gl.renderer import Renderer", UPWARD),
        ("from .. import gl", "orbitview.gl (gl)"),
        ("def late():\n    from ..gl import renderer", UPWARD),
        ("import importlib; importlib.import_module('orbitview.gl.renderer')", UPWARD),
        (f"{IMPORT}\nimport_module('..gl.renderer', __package__)", UPWARD),
        (f"{IMPORT}\nimport_module('.renderer', 'orbitview.gl')", UPWARD),
        (f"{IMPORT} as fetch\nfetch('orbitview.gl.renderer')", UPWARD),
        ("__import__('orbitview.gl.renderer')", UPWARD),
        ("import importlib; NAME = 'orbitview.gl'; importlib.import_module(NAME)", "computed"),
    ],
)
def test_an_upward_import_fails_however_it_is_spelled(tmp_path, source, broken):
    root = tmp_path / "orbitview"
    for name, text in {
        "__init__.py": "",
        "camera/__init__.py": "",
        "camera/x.py": source + "\n",
        "camera/y.py": "from . import x\nfrom .x import late\n",  # within its layer: fine
        "gl/__init__.py": "",
        "gl/renderer.py": "",
    }.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    graph = import_graph(root)
    assert graph["orbitview.camera.y"] == {"orbitview.camera", "orbitview.camera.x"}
    assert not layer_violations("orbitview.camera.y", graph["orbitview.camera.y"])
    found = layer_violations("orbitview.camera.x", graph["orbitview.camera.x"])
    assert any(broken in line for line in found), found


def test_there_are_no_import_circles():
    circles = []
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(GRAPH[module]):
            if target in ("orbitview", COMPUTED) or target == module:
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
        try:
            value = getattr(orbitview, name)
        except ImportError as error:  # an optional extra's name, the extra not installed
            assert "pip install" in str(error), (name, error)
            continue
        assert value is not None, name
    from orbitview.camera import rotation

    assert rotation.slerp is orbitview.slerp
