"""Where the shader and scene trees are: the checkout, or the wheel's package data."""

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _find(name: str) -> Path:
    checkout = _PACKAGE.parent / name  # editable install / source tree: edit in place
    if checkout.is_dir():
        return checkout
    return _PACKAGE / "_data" / name  # built wheel


def shaders_root() -> Path:
    return _find("shaders")


def scenes_root() -> Path:
    return _find("scenes")
