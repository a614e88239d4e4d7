"""GLSL for glintview: an include-aware preprocessor with a line table, compiler
logs rewritten to ``shaders/file.glsl:LINE``, and a program cache that hot-reloads.

See :mod:`glintview.glsl.preprocess`, :mod:`glintview.glsl.errors` and
:mod:`glintview.glsl.library`.
"""

from glintview.glsl.errors import ShaderError, locations_in, rewrite_log
from glintview.glsl.library import ProgramHandle, ShaderLibrary
from glintview.glsl.preprocess import Source, preprocess

__all__ = ["ProgramHandle", "ShaderError", "ShaderLibrary", "Source", "locations_in", "preprocess", "rewrite_log"]
