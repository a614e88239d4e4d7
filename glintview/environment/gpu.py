"""An Environment's GL textures and the uniforms of shaders/lib/environment.glsl.

``bind(program, first_unit)`` binds, relative to ``first_unit``:

    +0  uEnvBackground  RGB float, linear with GL mipmaps (trilinear), repeat in u, clamp in v: the radiance
    +1  uEnvSpecular    RGB float, prefilter.LEVELS mip levels, level k the lobe at alpha_k (written, not generated)
    +2  uEnvBrdf        RG float, linear, clamped: the split-sum (A, B), x = n.v, y = the alpha coordinate

and sets ``uEnvSH`` (9 vec3), ``uEnvIntensity`` and ``uEnvRotation`` (radians);
names a program lacks are skipped, as glintview/renderer.py's set_uniforms does.
"""

from __future__ import annotations

import math

import moderngl
import numpy as np

from glintview.environment import equirect

SAMPLERS = ("uEnvBackground", "uEnvSpecular", "uEnvBrdf")


def _max_size(ctx) -> int:
    try:
        return int(ctx.info["GL_MAX_TEXTURE_SIZE"])
    except (KeyError, TypeError, ValueError):
        return 4096


class EnvironmentTextures:
    def __init__(self, ctx: moderngl.Context, env):
        self.ctx = ctx
        self.env = env
        rad = np.ascontiguousarray(env.radiance, dtype=np.float32)
        limit = _max_size(ctx)
        if rad.shape[1] > limit:  # keep within the GL limit: average down on the sphere
            rad = equirect.resample(rad, limit // 2, limit).astype(np.float32)
        h, w = rad.shape[:2]
        self.background = ctx.texture((w, h), 3, rad.tobytes(), dtype="f4")
        self.background.build_mipmaps()
        self.background.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        self.background.repeat_x, self.background.repeat_y = True, False

        levels = env.specular
        h0, w0 = levels[0].shape[:2]
        self.specular = ctx.texture((w0, h0), 3, np.ascontiguousarray(levels[0], np.float32).tobytes(), dtype="f4")
        if len(levels) > 1:
            self.specular.build_mipmaps(0, len(levels) - 1)  # allocates levels 1.. (sizes halve: powers of two)
            for k, level in enumerate(levels[1:], 1):
                self.specular.write(np.ascontiguousarray(level, np.float32).tobytes(), level=k)
            self.specular.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        else:
            self.specular.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.specular.repeat_x, self.specular.repeat_y = True, False

        table = np.ascontiguousarray(env.brdf, np.float32)
        self.brdf = ctx.texture((table.shape[1], table.shape[0]), 2, table.tobytes(), dtype="f4")
        self.brdf.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self.brdf.repeat_x = self.brdf.repeat_y = False
        self._sh = np.ascontiguousarray(env.sh, np.float32).tobytes()
        # the textures' storage as uploaded (float32 texels, mip chains included), what a cache of them is
        # bounded by: approximate, since a GL may pad RGB texels to RGBA (up to 4/3 of this)
        background = w * h * 4 // 3  # a full chain: 4/3 of the base
        specular = sum(level.shape[0] * level.shape[1] for level in levels)
        self.nbytes = 4 * (3 * (background + specular) + 2 * table.shape[0] * table.shape[1])

    @property
    def textures(self) -> tuple[moderngl.Texture, ...]:
        return self.background, self.specular, self.brdf

    def bind(self, program: moderngl.Program, first_unit: int, *, intensity: float | None = None,
             rotation: float | None = None) -> None:
        """Bind to units first_unit.. first_unit + 2 and set the uniforms (intensity, rotation in degrees:
        the Environment's unless given)."""
        for i, (name, tex) in enumerate(zip(SAMPLERS, self.textures)):
            tex.use(first_unit + i)
            member = program.get(name, None)
            if isinstance(member, moderngl.Uniform):
                member.value = first_unit + i
        values = {"uEnvIntensity": float(self.env.intensity if intensity is None else intensity),
                  "uEnvRotation": math.radians(self.env.rotation if rotation is None else rotation)}
        if not self.env.enabled:
            values["uEnvIntensity"] = 0.0
        for name, value in values.items():
            member = program.get(name, None)
            if isinstance(member, moderngl.Uniform):
                member.value = value
        member = program.get("uEnvSH", None)
        if isinstance(member, moderngl.Uniform):
            member.write(self._sh)

    def release(self) -> None:
        for tex in self.textures:
            tex.release()
