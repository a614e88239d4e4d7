"""The renderer: a shadow map, a depth pre-pass, the shading pass into an HDR float target,
the environment behind the scene, a tonemap pass.

Each pass is a named unit bracketed by ``timer.section(name)``, so the
timing harness and the viewer time them alike. The shading program of a
method is ``mesh.vert`` + ``shade.frag`` with the method's file included
(define ``GLINT_METHOD``); programs come from the shader library, which
reloads them when a file changes. The textures a method file declares
(``@texture``, glintview/textures.py) are uploaded once per context and
bound to texture units 1, 2, ... (unit 0 is the tonemap pass's input); the
material's maps to MAP_UNIT on, the shadow map to SHADOW_UNIT, the
environment's textures to ENV_UNIT on. A pass a scene does not need (no
shadows, no environment) is not drawn and has no row in the timings.
"""

from __future__ import annotations

import contextlib
import math
import time
from pathlib import Path

import moderngl
import numpy as np

from glintview import maps, textures, views
from glintview.errors import WorkFailed, notice
from glintview.camera import camera_state
from glintview.glsl.library import ShaderLibrary
from glintview.params import light_of
from glintview.programs import method_define
from glintview.registry import Catalog
from glintview.scene import Scene
from glintview.shadows import shadow_camera

PASSES = ("shadow", "depth", "shade", "background", "tonemap")
MAP_UNIT, SHADOW_UNIT, ENV_UNIT = 5, 10, 11  # method textures: 1 to 4


def _gpu_memory_free(ctx: moderngl.Context) -> int | None:
    """Bytes the GL can still allocate, where it says: NVIDIA's and AMD's extensions; llvmpipe
    allocates from system memory (MemAvailable); None when nothing says."""
    extensions = ctx.extensions
    try:
        if "GL_NVX_gpu_memory_info" in extensions:
            return int(ctx.info.get("GPU_MEMORY_INFO_CURRENT_AVAILABLE_VIDMEM_NVX", 0) or 0) * 1024 or None
    except Exception:  # an extension a driver lists but does not answer: no figure
        return None
    renderer = ctx.info.get("GL_RENDERER", "")
    if "llvmpipe" in renderer or "softpipe" in renderer:
        try:
            with open("/proc/meminfo") as f:
                for line in f:
                    if line.startswith("MemAvailable:"):
                        return int(line.split()[1]) * 1024
        except OSError:
            return None
    return None


def target_bytes(size: tuple[int, int]) -> int:
    """Memory of the frame's targets: the float HDR colour, 8-bit tonemapped colour, 32-bit depth."""
    w, h = size
    return w * h * (16 + 4 + 4)


def feature_defines(values) -> dict:
    """The defines of what a scene's shading needs beyond its method: maps, shadows, an environment."""
    if values is None:
        return {}
    out = maps.defines(values)
    if values.get("light.shadows"):
        out["SHADOWS"] = 1
    if values.get("environment.map", "none") != "none":
        out["ENVIRONMENT"] = 1
    return out


class NullTimer:
    def section(self, name: str):
        return contextlib.nullcontext()


def split_offset(offset: float) -> tuple[int, float]:
    """An offset as integer tile + fraction in [0, 1), done in float64 (shaders/README.md)."""
    tile = math.floor(offset)
    return int(tile), float(offset - tile)


def parameter_uniforms(catalog: Catalog, values) -> dict:
    """The uniforms fed straight from parameters: the core ones and the selected method's own."""
    method = values["material.method"]
    out = {}
    for p in catalog.registry:
        if p.uniform and (p.key.count(".") == 1 or p.key.startswith(f"material.{method}.")):
            out[p.uniform] = p.uniform_value(values[p.key])
    return out


def set_uniforms(program: moderngl.Program, values: dict) -> None:
    """Set the uniforms a program has; drivers drop unused ones, so others are skipped."""
    for name, value in values.items():
        member = program.get(name, None)
        if member is None:
            continue
        if isinstance(member, moderngl.Uniform):
            if isinstance(value, bytes):
                member.write(value)
            else:
                member.value = value


class _GpuMesh:
    def __init__(self, ctx: moderngl.Context, mesh):
        self.mesh = mesh  # keep alive: the cache is keyed by its id
        self.vbo = ctx.buffer(mesh.interleaved().tobytes())
        self.ibo = ctx.buffer(mesh.indices.tobytes())
        lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
        self.centre = (lo + hi) / 2.0
        self.radius = float(np.linalg.norm(hi - lo) / 2.0) or 1.0

    def release(self):
        self.vbo.release()
        self.ibo.release()


class Renderer:
    def __init__(self, ctx: moderngl.Context, library: ShaderLibrary, catalog: Catalog, timer=None):
        self.ctx = ctx
        self.library = library
        self.catalog = catalog
        self.timer = timer or NullTimer()
        self.size: tuple[int, int] | None = None
        self._meshes: dict[int, _GpuMesh] = {}
        self._vaos: dict[tuple, moderngl.VertexArray] = {}
        self._fullscreen: dict[int, moderngl.VertexArray] = {}
        self._textures: dict[tuple, moderngl.Texture] = {}
        self.maps = maps.MapTextures(ctx)
        self._shadow: tuple | None = None  # (resolution, depth texture, framebuffer)
        self._environments: dict[tuple, object] = {}  # (spec, sun direction) -> EnvironmentTextures
        self.stood_in = False  # the last render drew another sun's sky for its own (environment(stand_in=))
        self.made_ms = 0.0  # the last render's time making environments (environment())
        self.memory_free = _gpu_memory_free  # a function of the context (tests replace it)
        self.hdr = self.ldr = self.depth = self.hdr_fbo = self.ldr_fbo = None

    # ------------------------------------------------------------ resources
    def resize(self, size: tuple[int, int]) -> None:
        if size == self.size:
            return
        self._release_targets()
        self.size = None
        w, h = size
        largest = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 0) or 0)
        if largest and max(w, h) > largest:
            raise WorkFailed(f"a {w}x{h} image is larger than this GL's largest texture ({largest} a side): "
                             f"render it smaller (--size)")
        need, free = target_bytes(size), self.memory_free(self.ctx)
        if free is not None and need > free:
            raise WorkFailed(f"a {w}x{h} image needs {need / 2**30:.1f} GiB of render targets and this GL has "
                             f"{free / 2**30:.1f} GiB free: render it smaller (--size)")
        try:
            self.hdr = self.ctx.texture(size, 4, dtype="f4")
            self.hdr.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self.depth = self.ctx.depth_renderbuffer(size)
            self.hdr_fbo = self.ctx.framebuffer([self.hdr], self.depth)
            self.ldr = self.ctx.texture(size, 4, dtype="f1")
            self.ldr_fbo = self.ctx.framebuffer([self.ldr])
            if self.ctx.error != "GL_NO_ERROR":
                raise moderngl.Error(self.ctx.error)
        except moderngl.Error as e:
            self._release_targets()
            raise WorkFailed(f"could not allocate the render targets of a {w}x{h} image ({e}): "
                             f"render it smaller (--size)") from None
        self.size = size

    def shading_program(self, method: str, values=None):
        """The shading program of ``method``, in the variant its define-switches in ``values`` select,
        with the code of the maps, shadows and environment ``values`` ask for."""
        return self.library.program("mesh.vert", "shade.frag",
                                    method_define(self.catalog, method, values) | feature_defines(values))

    def shadow_program(self):
        # its own program (same files): the light's matrix stays set across frames
        return self.library.program("mesh.vert", "depth.frag", {"SHADOW_PASS": 1})

    def depth_program(self):
        return self.library.program("mesh.vert", "depth.frag")

    def tonemap_program(self):
        return self.library.program("fullscreen.vert", "tonemap.frag")

    def background_program(self):
        return self.library.program("fullscreen.vert", "background.frag")

    # GPU copies kept, most recently used last: at most MAX_ENVIRONMENTS, and ENVIRONMENT_BYTES of textures
    # beyond the two most recent (the A/B split's two sides draw through this one renderer: two users'
    # images over the bytes would otherwise evict each other at every frame). A light animated under the
    # sky makes a sky per frame (4 MB of textures each), so there must be a bound; but an LRU of 4 with a
    # light that comes back to 6 places missed on every visit (a re-upload each: the viewer soak's memory swung by 10 MB while it did, docs/reliability.md).
    # 8 is also how many the in-memory array cache keeps (glintview/environment/cache.py MEMORY_ENTRIES,
    # the split-sum table among them). Each GPU copy also keeps its Environment's arrays (bind() reads its
    # intensity and rotation), so the bound holds about as much host memory again. The byte bound is for
    # users' images: an 8192 x 4096 .hdr is over 0.5 GB of textures with its mips.
    MAX_ENVIRONMENTS = 8
    ENVIRONMENT_BYTES = 1 << 30

    def environment(self, values, stand_in: bool = False):
        """The GL textures of ``values``' environment (glintview.environment), made at first use.

        ``stand_in``: a slider or the camera is being dragged. A sky is made for each sun direction (0.15
        to 0.2 s of prefiltering on llvmpipe's machine, several frames), so while the light is dragged under
        it the sky on the GPU whose sun is nearest stands in for one not made yet (in the A/B split too:
        each side's sky is filed by its sun), and ``self.stood_in`` says so: the viewer draws
        again with the right sky when the drag ends, as it refines a coarse image. ``self.made_ms`` adds up
        the time spent making environments, which is not the cost of drawing the frame."""
        import os

        from glintview import environment as env_mod
        from glintview.environment.gpu import EnvironmentTextures

        spec = values["environment.map"]
        sun = light_of(values).direction  # the sky's sun: the light's direction (elevation, azimuth)
        try:
            st = os.stat(spec) if spec not in ("none", "sky") else None
            stamp = (st.st_mtime_ns, st.st_size) if st else None
        except OSError:
            stamp = None  # environment.load names the problem
        key = (spec, stamp, sun if spec == "sky" else None)
        gpu = self._environments.pop(key, None)
        if gpu is None and stand_in and spec == "sky":
            skies = [(float(np.dot(k[2], sun)), g) for k, g in self._environments.items() if k[0] == "sky"]
            if skies:
                self.stood_in = True
                return max(skies, key=lambda s: s[0])[1]  # not filed under this sun: made when the drag ends
        if gpu is None:
            t0 = time.perf_counter()
            env = env_mod.load(spec, sun_direction=sun, base_dir=Path.cwd(), where="environment.map",
                               rotation=values["environment.rotation"])
            for note in env.notes:
                notice(note)
            gpu = EnvironmentTextures(self.ctx, env)
            self.made_ms += (time.perf_counter() - t0) * 1e3
        self._environments[key] = gpu  # most recently used last
        while len(self._environments) > self.MAX_ENVIRONMENTS or (
                len(self._environments) > 2
                and sum(g.nbytes for g in self._environments.values()) > self.ENVIRONMENT_BYTES):
            self._environments.pop(next(iter(self._environments))).release()
        return gpu

    MAX_MESHES = 8  # GPU copies kept; a probe sweep makes a new plane per extent and tilt

    def _gpu_mesh(self, mesh) -> _GpuMesh:
        key = id(mesh)
        gpu = self._meshes.pop(key, None) or _GpuMesh(self.ctx, mesh)
        self._meshes[key] = gpu  # most recently used last
        while len(self._meshes) > self.MAX_MESHES:
            old_key, old = next(iter(self._meshes.items()))
            for vkey in [k for k in self._vaos if k[1] == id(old)]:
                self._vaos.pop(vkey)[1].release()
            old.release()
            del self._meshes[old_key]
        return gpu

    def _vao(self, handle, gpu: _GpuMesh) -> moderngl.VertexArray:
        key = (id(handle), id(gpu))
        cached = self._vaos.get(key)
        if cached is not None and cached[0] == handle.generation:
            return cached[1]
        if cached is not None:
            cached[1].release()
        prog = handle.program
        names = [n for n in gpu.mesh.VERTEX_ATTRIBUTES]
        fmt = gpu.mesh.VERTEX_FORMAT.split()
        present = [n in prog for n in names]
        # attributes a program does not use are skipped by padding
        layout = " ".join(f if p else f"{int(f[0]) * 4}x" for f, p in zip(fmt, present))
        attrs = [n for n, p in zip(names, present) if p]
        vao = self.ctx.vertex_array(prog, [(gpu.vbo, layout, *attrs)], index_buffer=gpu.ibo, index_element_size=4)
        self._vaos[key] = (handle.generation, vao)
        return vao

    def _fullscreen_vao(self, handle) -> moderngl.VertexArray:
        cached = self._fullscreen.get(id(handle))
        if cached is not None and cached[0] == handle.generation:
            return cached[1]
        if cached is not None:
            cached[1].release()
        vao = self.ctx.vertex_array(handle.program, [])
        self._fullscreen[id(handle)] = (handle.generation, vao)
        return vao

    def method_texture(self, decl) -> moderngl.Texture:
        """The GL texture of a method's ``@texture`` declaration, generated (or read from the cache) at first use."""
        key = (textures.cache_key(decl), decl.filter, decl.wrap)
        tex = self._textures.get(key)
        if tex is None:
            try:
                arr = textures.load(decl)
            except ValueError as e:
                raise WorkFailed(str(e)) from None
            h, w, c = arr.shape
            tex = self.ctx.texture((w, h), c, arr.tobytes(), dtype=textures.DTYPES[arr.dtype])
            linear = decl.filter == "linear" and arr.dtype == np.float32  # integer textures filter nearest only
            tex.filter = (moderngl.LINEAR, moderngl.LINEAR) if linear else (moderngl.NEAREST, moderngl.NEAREST)
            tex.repeat_x = tex.repeat_y = decl.wrap == "repeat"
            self._textures[key] = tex
        return tex

    def bind_method_textures(self, program: moderngl.Program, method: str) -> None:
        """Bind ``method``'s declared textures to units 1, 2, ... and point its ``t_NAME`` samplers at them."""
        m = self.catalog.methods.get(method)
        for unit, decl in enumerate(m.textures if m is not None else (), start=1):
            self.method_texture(decl).use(location=unit)
            member = program.get(decl.uniform, None)
            if isinstance(member, moderngl.Uniform):
                member.value = unit

    # ------------------------------------------------------------ drawing
    def uniforms(self, scene: Scene, cam, gpu: _GpuMesh) -> dict:
        """Every uniform of the host-to-shader contract (shaders/README.md) for this frame, ``cam`` its
        camera.CameraState."""
        v = scene.values
        out = parameter_uniforms(self.catalog, v)
        light = light_of(v)
        tile, frac = split_offset(v["probe.uv_offset"])
        out.update(
            uViewProj=cam.view_proj.tobytes(), uCameraPos=cam.position, uCameraForward=cam.forward,
            uOrthographic=int(cam.ortho), uLightDirection=light.direction, uLightPosition=light.position,
            uUvTile=(tile, tile), uUvFrac=(frac, frac),
        )
        return out

    def _prepare_shadow(self, scene: Scene, gpu: _GpuMesh, shade):
        """The shadow pass's program, target and VAO, with the shading program's uniforms pointed at it."""
        v = scene.values
        res = int(v["light.shadow_resolution"])
        if self._shadow is None or self._shadow[0] != res:
            self._release_shadow()
            tex = self.ctx.depth_texture((res, res))
            tex.compare_func = "<="  # sampler2DShadow: hardware comparison, bilinear between 4 results
            tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            self._shadow = (res, tex, self.ctx.framebuffer(depth_attachment=tex))
        _, tex, fbo = self._shadow
        cam = shadow_camera(light_of(v), gpu.centre, gpu.radius, res)
        handle = self.shadow_program()
        set_uniforms(handle.program, {"uViewProj": cam.view_proj.tobytes()})
        tex.use(location=SHADOW_UNIT)
        set_uniforms(shade.program, {"uShadowMap": SHADOW_UNIT, "uLightViewProj": cam.view_proj.tobytes(),
                                     "uShadowTexel": cam.texel, "uShadowInvSize": (1.0 / res, 1.0 / res)})
        return handle, fbo, res, self._vao(handle, gpu)

    def render(self, scene: Scene, camera: str | None = None, size: tuple[int, int] | None = None,
               dragging: bool = False) -> None:
        """Draw all passes; the results stay in ``self.hdr`` (float) and ``self.ldr`` (8-bit sRGB).
        ``dragging``: a provisional image of a drag, in which a sky not made yet may stand in (environment)."""
        self.stood_in, self.made_ms = False, 0.0
        size = size or scene.size
        v = scene.values
        ctx = self.ctx
        # programs first: a shader that fails to build must not cost the last picture
        shade = self.shading_program(scene.values["material.method"], scene.values)
        depth = self.depth_program()
        tonemap = self.tonemap_program()
        self.resize(size)
        gpu = self._gpu_mesh(scene.mesh())
        cam = camera_state(scene.camera(camera), size, gpu.radius, gpu.centre)
        uniforms = self.uniforms(scene, cam, gpu)
        for handle in (shade, depth):
            set_uniforms(handle.program, uniforms)
        self.bind_method_textures(shade.program, scene.values["material.method"])
        self.maps.bind(shade.program, v, MAP_UNIT)
        shadow = self._prepare_shadow(scene, gpu, shade) if v["light.shadows"] else None
        env = self.environment(v, stand_in=dragging) if v["environment.map"] != "none" else None
        background = None
        if env is not None:
            env.bind(shade.program, ENV_UNIT, intensity=v["environment.intensity"], rotation=v["environment.rotation"])
            if v["environment.background"] and v["render.view"] == "beauty":
                background = self.background_program()
                env.bind(background.program, ENV_UNIT, intensity=v["environment.intensity"],
                         rotation=v["environment.rotation"])
                inv = np.linalg.inv(cam.view_proj.astype(np.float64)).astype("f4")
                set_uniforms(background.program, {"uInvViewProj": inv.tobytes(), "uViewport": tuple(map(float, size))})
        view = views.by_name(scene.values["render.view"])
        set_uniforms(tonemap.program, {
            "uHdr": 0, "uView": views.index(view.name), "uExposure": scene.values["render.exposure"],
            "uViewRange": (view.lo, view.hi), "uViewLog": int(view.log), "uBackground": (0.02, 0.02, 0.025),
            "uEnvBackground": int(background is not None),
            "uRampPos": [p for p, _ in views.RAMP], "uRampColor": [c for _, c in views.RAMP],
        })
        depth_vao, shade_vao, tonemap_vao = self._vao(depth, gpu), self._vao(shade, gpu), self._fullscreen_vao(tonemap)
        # Every section holds its draw call alone: binds, uploads and state changes are CPU work in
        # Python, and inside a GPU timer query the GPU would idle through them and count it.
        timer = self.timer
        begin = getattr(timer, "frame_begin", None)
        if begin is not None:  # the timer drops the first frame of a program: it includes compiling it
            handles = (depth, shade, tonemap) + ((shadow[0],) if shadow is not None else ()) + \
                ((background,) if background is not None else ())
            begin([(id(h), h.generation) for h in handles])

        if shadow is not None:
            _, shadow_fbo, res, shadow_vao = shadow
            shadow_fbo.use()
            ctx.viewport = (0, 0, res, res)
            shadow_fbo.clear(depth=1.0)
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.depth_func = "<"
            with timer.section("shadow"):
                shadow_vao.render(moderngl.TRIANGLES)
        self.hdr_fbo.use()
        ctx.viewport = (0, 0, *size)
        self.hdr_fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        self.hdr_fbo.color_mask = (False, False, False, False)
        with timer.section("depth"):
            depth_vao.render(moderngl.TRIANGLES)
        # only the nearest surface is shaded: glint cost is not multiplied by overdraw
        ctx.depth_func = "=="
        self.hdr_fbo.color_mask = (True, True, True, True)
        self.hdr_fbo.depth_mask = False
        with timer.section("shade"):
            shade_vao.render(moderngl.TRIANGLES)
        if background is not None:
            # where the depth is still the cleared 1.0: no surface
            ctx.depth_func = "<="
            bg_vao = self._fullscreen_vao(background)
            with timer.section("background"):
                bg_vao.render(moderngl.TRIANGLES, vertices=3)
        self.hdr_fbo.depth_mask = True
        ctx.disable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        self.ldr_fbo.use()
        self.hdr.use(0)
        with timer.section("tonemap"):
            tonemap_vao.render(moderngl.TRIANGLES, vertices=3)
        end = getattr(timer, "frame_end", None)
        if end is not None:
            end()

    def read_hdr(self) -> np.ndarray:
        """The shading pass's result, (H, W, 4) float32, top row first."""
        w, h = self.size
        data = self.hdr_fbo.read(components=4, dtype="f4")
        return np.frombuffer(data, dtype="f4").reshape(h, w, 4)[::-1].copy()

    def read_ldr(self) -> np.ndarray:
        """The tonemapped image, (H, W, 3) uint8, top row first."""
        w, h = self.size
        data = self.ldr_fbo.read(components=3)
        return np.frombuffer(data, dtype="u1").reshape(h, w, 3)[::-1].copy()

    def held(self) -> dict[str, int]:
        """What the renderer's caches hold now, by kind: a soak's report sets the live GL objects beside it."""
        return {"environments": len(self._environments), "meshes": len(self._meshes),
                "mesh vertex arrays": len(self._vaos), "fullscreen vertex arrays": len(self._fullscreen),
                "method textures": len(self._textures), "maps": self.maps.held(),
                "programs": len(self.library.handles), "shadow map": int(self._shadow is not None),
                "render targets": int(self.size is not None)}

    # ------------------------------------------------------------ cleanup
    def _release_targets(self):
        if self.hdr_fbo is not None:
            # moderngl re-binds the last framebuffer it used: never let that be a released one
            self.ctx.detect_framebuffer(0).use()
        for obj in (self.hdr_fbo, self.ldr_fbo, self.hdr, self.ldr, self.depth):
            if obj is not None:
                obj.release()
        self.hdr = self.ldr = self.depth = self.hdr_fbo = self.ldr_fbo = None

    def _release_shadow(self):
        if self._shadow is not None:
            self.ctx.detect_framebuffer(0).use()
            self._shadow[2].release()
            self._shadow[1].release()
            self._shadow = None

    def release(self) -> None:
        self._release_targets()
        self._release_shadow()
        self.maps.release()
        for env in self._environments.values():
            env.release()
        self._environments.clear()
        for _, vao in list(self._vaos.values()) + list(self._fullscreen.values()):
            vao.release()
        for gpu in self._meshes.values():
            gpu.release()
        for tex in self._textures.values():
            tex.release()
        self._textures.clear()
        self._vaos.clear()
        self._fullscreen.clear()
        self._meshes.clear()
        self.size = None
