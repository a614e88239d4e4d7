"""Geometry: named procedural generators, and mesh files; both cached, so no mesh is rebuilt per frame.

A generator is a function ``(**args) -> Mesh`` registered under a name with
``@generator("name")``; scene files name it in ``geometry.generator`` and pass
its keyword arguments in ``geometry.args``. A mesh file (.obj, .gltf, .glb,
.ply) is named by ``geometry.file`` or given to a command directly; it is read
by :mod:`glintview.geometry.meshfile` and cached by content
(:mod:`glintview.geometry.meshcache`).
"""

import functools
import inspect
from pathlib import Path
from typing import Callable

from glintview.errors import BadInput
from glintview.geometry.mesh import Mesh

_GENERATORS: dict[str, Callable[..., Mesh]] = {}


def generator(name: str):
    def register(fn):
        _GENERATORS[name] = fn
        return fn

    return register


@functools.cache
def _load_builtin() -> None:
    # Each module registers its generators on import (once per process).
    from glintview.geometry import basic, car, dress, sponza, terrain  # noqa: F401


def names() -> list[str]:
    _load_builtin()
    return sorted(_GENERATORS)


def parameters(name: str) -> dict[str, inspect.Parameter]:
    _load_builtin()
    return dict(inspect.signature(_GENERATORS[name]).parameters)


def describe(name: str) -> str:
    """The generator's docstring: what it builds and what its arguments mean."""
    _load_builtin()
    return inspect.getdoc(_GENERATORS[name]) or ""


def validate(name: str, args: dict, where: str) -> None:
    """Raise BadInput naming ``where`` if the generator or an argument is unknown."""
    _load_builtin()
    if name not in _GENERATORS:
        raise BadInput(f"{where}: geometry.generator: unknown generator {name!r}; expected one of {', '.join(names())}")
    params = parameters(name)
    for key, value in args.items():
        if key not in params:
            raise BadInput(
                f"{where}: geometry.args.{key}: unknown argument of generator {name!r}; "
                f"expected one of {', '.join(params) or '(none)'}"
            )
        default = params[key].default
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise BadInput(f"{where}: geometry.args.{key}: expected true or false, got {value!r}")
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise BadInput(f"{where}: geometry.args.{key}: expected a positive integer, got {value!r}")
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise BadInput(f"{where}: geometry.args.{key}: expected a number, got {value!r}")


@functools.lru_cache(maxsize=32)
def _build(name: str, frozen_args: tuple) -> Mesh:
    return _GENERATORS[name](**dict(frozen_args))


def build(name: str, args: dict | None = None) -> Mesh:
    """The mesh of generator ``name`` with ``args``, built once per process.

    Defaults are filled in before the cache lookup, so ``{}`` and the
    defaults spelled out share one mesh.
    """
    _load_builtin()
    return _build(name, _full_args(name, tuple(sorted((args or {}).items()))))


@functools.lru_cache(maxsize=64)
def _full_args(name: str, given: tuple) -> tuple:
    """The arguments with the defaults filled in; cached, since the renderer asks every frame."""
    bound = inspect.signature(_GENERATORS[name]).bind(**dict(given))
    bound.apply_defaults()
    return tuple(sorted(bound.arguments.items()))


# ------------------------------------------------------------ mesh files

MESH_EXTENSIONS = (".obj", ".gltf", ".glb", ".ply")  # glintview.geometry.meshfile.FORMATS
UP_AXES = ("y", "z")


def is_mesh_file(path) -> bool:
    """Whether ``path`` names a mesh file by its extension (what commands take for a scene)."""
    return str(path).lower().endswith(MESH_EXTENSIONS)


def load_file(path, up: str | None = None) -> Mesh:
    """The mesh of a file, parsed once per content; ``up``: "y" or "z" (None: the format's default).

    BadInput (exit 2) names the file and what is wrong with it.
    """
    from glintview.geometry import meshcache

    return meshcache.load(path, up)[0]


def file_info(path, up: str | None = None):
    """What loading the file found (glintview.geometry.meshfile.MeshInfo): counts, generated uvs, ..."""
    from glintview.geometry import meshcache

    return meshcache.load(path, up)[1]


def default_up(path) -> str:
    """The up axis a mesh file is read with when the scene names none (glintview.geometry.meshfile.DEFAULT_UP)."""
    from glintview.geometry import meshfile

    return meshfile.DEFAULT_UP[meshfile.format_of(Path(path))]
