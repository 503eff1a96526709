"""Where the shaders, the bundled model and the font live, in a wheel and in a checkout.

A wheel carries them inside the package (`orbitview/shaders`, `orbitview/assets`); an
editable install or a plain checkout reads the top-level `shaders/` and `assets/`.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # orbitview/, above gl/
_CHECKOUT_DIR = _PACKAGE_DIR.parent.parent

DEFAULT_MODEL_NAME = "fandisk.obj"
#: The font of every text overlay (DejaVu Sans Mono; its licence is beside it in assets/).
FONT_NAME = "DejaVuSansMono.ttf"


def resource_dir(name: str) -> Path:
    """The folder `name` ("shaders" or "assets"), preferring the copy inside the package."""
    for base in (_PACKAGE_DIR, _CHECKOUT_DIR):
        candidate = base / name
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"orbitview is installed without its {name}/ folder")


def shader_source(filename: str) -> str:
    """The text of one GLSL file from `shaders/`."""
    return (resource_dir("shaders") / filename).read_text(encoding="utf-8")


def with_defines(source: str, defines: tuple[str, ...]) -> str:
    """GLSL `source` with `#define NAME` lines after its #version line."""
    if not defines:
        return source
    version, _, rest = source.partition("\n")
    return "\n".join([version, *(f"#define {name}" for name in defines), rest])


def default_model_path() -> Path:
    """The bundled model that `orbitview` opens without a file argument."""
    return resource_dir("assets") / DEFAULT_MODEL_NAME


def font_path() -> Path:
    """The bundled TrueType font the overlays' text is drawn in."""
    return resource_dir("assets") / FONT_NAME
