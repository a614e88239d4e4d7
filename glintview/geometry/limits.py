"""How large a mesh file may be: refused before the upload, not by a GPU driver after it.

The renderer uploads one vertex buffer of 11 float32 per vertex (44 bytes:
position, normal, tangent, uv; glintview/geometry/mesh.py) and one index
buffer of 3 uint32 per triangle, and draws them in one call. The limits:

- each buffer at most 2 GiB (``MAX_BUFFER_BYTES``): OpenGL sizes a buffer in
  ``GLsizeiptr``, but drivers commonly refuse or fail single buffers past
  2^31 bytes (a signed 32-bit size inside), and moderngl gives no way to ask.
  That caps a mesh at 48,806,446 vertices and 178,956,970 triangles;
- the draw's index count fits GL's ``GLsizei`` (2^31 - 1; implied by the above);
- the host memory: loading builds the arrays and the upload copies them
  into the interleaved buffer), about ``HOST_COPIES`` times the buffers'
  size; this must fit in the memory the system reports available
  (``MemAvailable`` of /proc/meminfo; skipped where there is none). The GPU's
  own memory is not known to OpenGL without vendor extensions, so a mesh under
  these limits can still exhaust a small GPU: the driver's error then says so.

PLY headers and glTF accessors state their counts, so those are checked
before the parse too (a 100 byte file that claims a billion vertices is
refused without reading on); every mesh is checked again after the parse.
"""

from __future__ import annotations

from pathlib import Path

from glintview.errors import BadInput

VERTEX_BYTES = 44  # Mesh.VERTEX_FORMAT "3f 3f 3f 2f"
TRIANGLE_BYTES = 12  # 3 uint32
MAX_BUFFER_BYTES = 2**31
MAX_VERTICES = MAX_BUFFER_BYTES // VERTEX_BYTES
MAX_TRIANGLES = MAX_BUFFER_BYTES // TRIANGLE_BYTES
# the parser's arrays and the float64 work arrays (together about twice the float32 mesh), the
# float32 mesh itself, and the interleaved copy the upload makes
HOST_COPIES = 4


def available_memory() -> int | None:
    """Bytes the kernel says can be allocated without swapping (None where unknown)."""
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check(vertices: int, triangles: int, where, stated: bool = False) -> None:
    """BadInput naming ``where`` if a mesh of this size cannot be drawn in one call."""
    what = "states" if stated else "has"
    if vertices > MAX_VERTICES:
        raise BadInput(f"{where}: the mesh {what} {vertices:,} vertices; the limit is {MAX_VERTICES:,} "
                       f"(a vertex buffer of at most 2 GiB at {VERTEX_BYTES} bytes a vertex)")
    if triangles > MAX_TRIANGLES:
        raise BadInput(f"{where}: the mesh {what} {triangles:,} triangles; the limit is {MAX_TRIANGLES:,} "
                       f"(an index buffer of at most 2 GiB at {TRIANGLE_BYTES} bytes a triangle)")
    need = HOST_COPIES * (vertices * VERTEX_BYTES + triangles * TRIANGLE_BYTES)
    free = available_memory()
    if free is not None and need > free:
        raise BadInput(f"{where}: the mesh {what} {vertices:,} vertices and {triangles:,} triangles, which need "
                       f"about {need / 2**30:.1f} GiB of memory to load and upload; {free / 2**30:.1f} GiB is available")
