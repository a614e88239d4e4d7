"""The cell hash against a reference: lib/hash.glsl's pcg4d (Jarzynski and Olano, "Hash Functions for GPU
Rendering", JCGT 2020) and u01, reimplemented here in numpy with 32-bit wrapping, must give the very
bits the shader gives (tests/test_hash.py tests statistics, which a weaker hash can pass too)."""

import numpy as np

from conftest import render_fullscreen

ZK16_SEED = 0x2016


def pcg4d(v):
    """v: (..., 4) uint32."""
    v = v.astype(np.uint32) * np.uint32(1664525) + np.uint32(1013904223)

    def mix(v):
        x, y, z, w = (v[..., i].copy() for i in range(4))
        x += y * w
        y += z * x
        z += x * y
        w += y * z
        return np.stack([x, y, z, w], axis=-1)

    v = mix(v)
    v ^= v >> np.uint32(16)
    return mix(v)


def u01(x):
    return (x >> np.uint32(9)).astype(np.float64) * (1.0 / 8388608.0) + 1.0 / 16777216.0


def test_the_cell_hash_is_pcg4d_bit_for_bit(ctx, session):
    # tools/cell_hash.frag with the swizzle off: cell (x, y) of level L hashes (x, y, L + 1024, seed)
    origin, level, size = (4_000_000_000, 7), -3, (64, 32)
    got = render_fullscreen(ctx, session.library, "tools/cell_hash.frag",
                            {"uOrigin": origin, "uLevel": level, "p_swizzle": 0}, size)
    with np.errstate(over="ignore"):
        ys, xs = np.mgrid[0:size[1], 0:size[0]].astype(np.uint64)
        key = np.stack([(origin[0] + xs) % 2**32, origin[1] + ys, np.full_like(xs, level + 1024),
                        np.full_like(xs, ZK16_SEED)], axis=-1).astype(np.uint32)
        want = u01(pcg4d(key))
    # u01 is exact in float32 (a 23-bit integer times a power of two, plus 2^-24)
    assert np.array_equal(got.astype(np.float64), want.astype(np.float32).astype(np.float64)), \
        (got[0, 0], want[0, 0])
