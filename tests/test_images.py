"""glintview.images: PNG, EXR and Radiance HDR read as float32 data; every bad file a BadInput naming it."""

import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from glintview import rgbe
from glintview.errors import BadInput
from glintview.images import mip_chain, read_image, srgb_to_linear


def _paeth(a, b, c):
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def write_png(path, arr, ctype, depth, filters=(0,), interlace=False):
    """A PNG written byte by byte (Pillow cannot write 16-bit colour), rows filtered in turn by ``filters``."""
    arr = np.asarray(arr)
    h, w = arr.shape[:2]
    bpp = (arr.shape[2] if arr.ndim == 3 else 1) * depth // 8
    assert not interlace
    rows = [arr[y].astype(">u2" if depth == 16 else "u1").tobytes() for y in range(h)]
    out, prev = [], bytes(len(rows[0]))
    for y, row in enumerate(rows):
        f = filters[y % len(filters)]
        enc = bytearray(len(row))
        for i, x in enumerate(row):
            a = row[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            pred = (0, a, b, (a + b) // 2, _paeth(a, b, c))[f]
            enc[i] = (x - pred) & 255
        out.append(bytes((f,)) + bytes(enc))
        prev = row

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    data = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, ctype, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"".join(out))) + chunk(b"IEND", b""))
    path.write_bytes(data)
    return path


def write_exr(path, channels: dict):
    import OpenEXR

    # the bindings ignore strides: contiguous arrays only
    channels = {k: np.ascontiguousarray(v) for k, v in channels.items()}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, channels).write(str(path))
    return path


def write_hdr(path, rgb, rle=True, resolution=None):
    px = rgbe.encode(rgb)
    h, w = px.shape[:2]
    head = b"#?RADIANCE\n# test\nFORMAT=32-bit_rle_rgbe\n\n" + (resolution or f"-Y {h} +X {w}").encode() + b"\n"
    body = bytearray()
    for y in range(h):
        if not rle:
            body += px[y].tobytes()
            continue
        body += bytes((2, 2, w >> 8, w & 255))
        for c in range(4):
            ch = px[y, :, c].tobytes()
            x = 0
            while x < w:  # runs of equal bytes where there are 3 or more, literals otherwise
                run = 1
                while x + run < w and run < 127 and ch[x + run] == ch[x]:
                    run += 1
                if run >= 3:
                    body += bytes((128 + run, ch[x]))
                    x += run
                else:
                    n = min(128, w - x)
                    body += bytes((n,)) + ch[x:x + n]
                    x += n
    path.write_bytes(head + bytes(body))
    return path


# ------------------------------------------------------------------ round trips

@pytest.mark.parametrize("mode,channels", [("L", 1), ("LA", 2), ("RGB", 3), ("RGBA", 4)])
def test_png8_round_trip_as_data(tmp_path, mode, channels):
    rng = np.random.default_rng(1)
    arr = rng.integers(0, 256, (5, 7, channels), dtype=np.uint8)
    Image.fromarray(arr[:, :, 0] if channels == 1 else arr, mode).save(tmp_path / "a.png")
    img = read_image(tmp_path / "a.png", "material.density_map", color=False)
    assert img.dtype == np.float32 and img.shape == (5, 7, channels)
    np.testing.assert_allclose(img, arr / 255.0, atol=1e-7)


def test_png_grey16_round_trip(tmp_path):
    arr = np.array([[0, 1, 300, 65535], [40000, 2, 3, 65534]], dtype=np.uint16)
    Image.fromarray(arr).save(tmp_path / "g.png")
    img = read_image(tmp_path / "g.png", "m", color=False)
    np.testing.assert_allclose(img[:, :, 0], arr / 65535.0, rtol=1e-6)


@pytest.mark.parametrize("ctype,channels", [(2, 3), (6, 4), (4, 2)])
def test_png16_colour_keeps_both_bytes_under_every_filter(tmp_path, ctype, channels):
    rng = np.random.default_rng(ctype)
    arr = rng.integers(0, 65536, (6, 9, channels), dtype=np.uint16)
    write_png(tmp_path / "c.png", arr, ctype, 16, filters=(0, 1, 2, 3, 4))
    img = read_image(tmp_path / "c.png", "m", color=False)
    assert img.shape == (6, 9, channels)
    np.testing.assert_array_equal(np.round(img.astype(np.float64) * 65535).astype(np.uint16), arr)


def test_png_palette_gives_rgb(tmp_path):
    im = Image.new("P", (3, 2))
    im.putpalette([255, 0, 0, 0, 128, 0] + [0] * 762)
    im.putdata([0, 1, 0, 1, 1, 0])
    im.save(tmp_path / "p.png")
    img = read_image(tmp_path / "p.png", "m", color=False)
    assert img.shape == (2, 3, 3)
    np.testing.assert_allclose(img[0, 1], [0, 128 / 255, 0], atol=1e-7)


def test_srgb_decode_known_values(tmp_path):
    # IEC 61966-2-1: 0 -> 0, 255 -> 1, 10/255 (linear part) -> 10/255/12.92, 128 -> 0.2158605
    arr = np.array([[[0, 10, 128], [255, 255, 255]]], dtype=np.uint8)
    Image.fromarray(arr, "RGB").save(tmp_path / "s.png")
    img = read_image(tmp_path / "s.png", "material.diffuse_map", color=True)
    np.testing.assert_allclose(img[0, 0], [0.0, 10 / 255 / 12.92, 0.2158605], rtol=1e-5)
    np.testing.assert_allclose(img[0, 1], [1, 1, 1], rtol=1e-6)
    assert srgb_to_linear(0.5) == pytest.approx(0.21404114, rel=1e-6)


def test_srgb_leaves_alpha_linear(tmp_path):
    arr = np.full((1, 1, 4), 128, dtype=np.uint8)
    Image.fromarray(arr, "RGBA").save(tmp_path / "a.png")
    img = read_image(tmp_path / "a.png", "m", color=True)
    np.testing.assert_allclose(img[0, 0], [0.2158605] * 3 + [128 / 255], rtol=1e-5)


def test_exr_round_trip_float_half_and_grey(tmp_path):
    rng = np.random.default_rng(3)
    rgb = rng.random((4, 6, 3), dtype=np.float32) * 100
    img = read_image(write_exr(tmp_path / "f.exr", {"RGB": rgb}), "environment.map", color=True)
    np.testing.assert_array_equal(img, rgb)
    half = rgb.astype(np.float16)
    rgba = np.concatenate([half, np.ones((4, 6, 1), np.float16)], axis=2)
    img = read_image(write_exr(tmp_path / "h.exr", {"RGBA": rgba}), "m", color=False)
    assert img.shape == (4, 6, 4)
    np.testing.assert_array_equal(img, rgba.astype(np.float32))
    img = read_image(write_exr(tmp_path / "y.exr", {"Y": rgb[:, :, 0]}), "m", color=False)
    np.testing.assert_array_equal(img[:, :, 0], rgb[:, :, 0])


def test_exr_top_row_first(tmp_path):
    y = np.arange(3, dtype=np.float32)[:, None].repeat(2, 1)
    img = read_image(write_exr(tmp_path / "y.exr", {"Y": y}), "m", color=False)
    assert img[0, 0, 0] == 0 and img[2, 0, 0] == 2


def test_rgbe_known_values(tmp_path):
    # colr_color: (m + 0.5) 2^(E - 136); E = 128 + 1: (m + 0.5) / 128
    px = np.array([[[128, 64, 0, 129], [255, 255, 255, 136], [9, 9, 9, 0], [1, 2, 3, 128]]], np.uint8)
    path = tmp_path / "k.hdr"
    path.write_bytes(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 4\n" + px.tobytes())
    img = read_image(path, "environment.map", color=False)
    np.testing.assert_allclose(img[0], [[128.5 / 128, 64.5 / 128, 0.5 / 128], [255.5, 255.5, 255.5], [0, 0, 0],
                                        [1.5 / 256, 2.5 / 256, 3.5 / 256]], rtol=1e-7)


@pytest.mark.parametrize("rle", [True, False])
def test_hdr_round_trip_flat_and_rle(tmp_path, rle):
    rng = np.random.default_rng(4)
    rgb = rng.random((5, 40, 3)) * np.logspace(-3, 3, 40)[None, :, None]
    rgb[:, 10:30] = rgb[0, 10]  # long runs for the RLE
    img = read_image(write_hdr(tmp_path / "r.hdr", rgb, rle=rle), "environment.map", color=False)
    assert img.shape == (5, 40, 3)
    # 8-bit mantissas of the largest channel: a relative error below 1 / 256 of the pixel's maximum
    err = np.abs(img - rgb) / rgb.max(axis=2, keepdims=True)
    assert err.max() < 1 / 256


def test_hdr_orientations(tmp_path):
    rgb = np.arange(2 * 8 * 3, dtype=np.float64).reshape(2, 8, 3) + 1
    ref = read_image(write_hdr(tmp_path / "a.hdr", rgb, rle=False), "m", color=False)
    flipped = read_image(write_hdr(tmp_path / "b.hdr", rgb[::-1], rle=False, resolution="+Y 2 +X 8"), "m", color=False)
    np.testing.assert_array_equal(flipped, ref)
    cols = np.ascontiguousarray(rgb.transpose(1, 0, 2))  # stored column by column, top to bottom
    transposed = read_image(write_hdr(tmp_path / "c.hdr", cols, rle=False, resolution="+X 8 -Y 2"), "m", color=False)
    np.testing.assert_array_equal(transposed, ref)


def test_hdr_old_style_runs_and_exposure(tmp_path):
    px = np.array([[100, 50, 25, 130], [1, 1, 1, 3], [10, 10, 10, 130]], np.uint8)
    path = tmp_path / "o.hdr"
    path.write_bytes(b"#?RADIANCE\nEXPOSURE=2\n\n-Y 1 +X 5\n" + px.tobytes())
    img = read_image(path, "m", color=False)
    first = (np.array([100, 50, 25]) + 0.5) / 64 / 2
    np.testing.assert_allclose(img[0, :4], np.tile(first, (4, 1)), rtol=1e-6)
    np.testing.assert_allclose(img[0, 4], [10.5 / 128] * 3, rtol=1e-6)


def test_mip_chain_sizes_and_means():
    rng = np.random.default_rng(5)
    img = rng.random((7, 12, 3)).astype(np.float32)
    levels = mip_chain(img)
    assert [lv.shape[:2] for lv in levels] == [(7, 12), (3, 6), (1, 3), (1, 1)]
    for lv in levels:
        np.testing.assert_allclose(lv.mean(axis=(0, 1)), img.mean(axis=(0, 1)), rtol=1e-5)
    np.testing.assert_allclose(mip_chain(np.ones((4, 4, 1)))[1], 1.0)


# ------------------------------------------------------------------ bad files

def _msg(excinfo):
    return str(excinfo.value)


def test_missing_file(tmp_path):
    with pytest.raises(BadInput) as e:
        read_image(tmp_path / "none.png", "material.density_map", color=False)
    assert "material.density_map" in _msg(e) and "none.png" in _msg(e) and "no such file" in _msg(e)


def test_a_folder_is_not_a_file(tmp_path):
    (tmp_path / "d.png").mkdir()
    with pytest.raises(BadInput, match="d.png: not a file"):
        read_image(tmp_path / "d.png", "m", color=False)


def test_unknown_extension_lists_the_accepted(tmp_path):
    (tmp_path / "a.jpg").write_bytes(b"xx")
    with pytest.raises(BadInput) as e:
        read_image(tmp_path / "a.jpg", "m", color=False)
    assert "a.jpg" in _msg(e) and ".png, .exr, .hdr" in _msg(e)


@pytest.mark.parametrize("suffix", [".png", ".exr", ".hdr"])
def test_empty_and_garbage_files(tmp_path, suffix):
    (tmp_path / f"e{suffix}").write_bytes(b"")
    with pytest.raises(BadInput, match=f"e{suffix}: the file is empty"):
        read_image(tmp_path / f"e{suffix}", "m", color=False)
    (tmp_path / f"g{suffix}").write_bytes(b"not an image at all" * 10)
    with pytest.raises(BadInput, match=f"g\\{suffix}: not a"):
        read_image(tmp_path / f"g{suffix}", "m", color=False)


def test_truncated_png(tmp_path):
    arr = np.random.default_rng(6).integers(0, 256, (64, 64, 3), dtype=np.uint8)
    Image.fromarray(arr).save(tmp_path / "t.png")
    data = (tmp_path / "t.png").read_bytes()
    (tmp_path / "t.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(BadInput, match="t.png: not a readable PNG"):
        read_image(tmp_path / "t.png", "m", color=False)


def test_truncated_exr(tmp_path, capfd):
    import OpenEXR

    rgb = np.random.default_rng(7).random((64, 64, 3), dtype=np.float32)
    OpenEXR.File({"compression": OpenEXR.NO_COMPRESSION}, {"RGB": rgb}).write(str(tmp_path / "t.exr"))
    data = (tmp_path / "t.exr").read_bytes()
    (tmp_path / "t.exr").write_bytes(data[: len(data) // 2])
    with pytest.raises(BadInput, match="t.exr: not a readable OpenEXR file"):
        read_image(tmp_path / "t.exr", "m", color=False)
    assert capfd.readouterr().err == ""  # the library's own complaint is not printed: ours is the one message


@pytest.mark.parametrize("cut", [0.5, 0.99])
def test_truncated_hdr(tmp_path, cut):
    rgb = np.random.default_rng(8).random((16, 32, 3))
    data = write_hdr(tmp_path / "t.hdr", rgb).read_bytes()
    (tmp_path / "t.hdr").write_bytes(data[: int(len(data) * cut)])
    with pytest.raises(BadInput, match="t.hdr: .*(truncated|ends early)"):
        read_image(tmp_path / "t.hdr", "m", color=False)


@pytest.mark.parametrize("body,message", [
    (b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n", "header has no end"),
    (b"#?RADIANCE\n\n-Y 0 +X 4\n", "empty"),
    (b"#?RADIANCE\n\n+Z 3 +X 4\n", "resolution line"),
    (b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\0\0\0\0", "XYZ"),
    (b"#?RADIANCE\n\n-Y 1 +X 8\n" + bytes((2, 2, 0, 9)) + b"\0" * 40, "9 pixels wide"),
    (b"#?RADIANCE\n\n-Y 1 +X 8\n" + bytes((2, 2, 0, 8, 0)) + b"\0" * 40, "corrupt"),
])
def test_bad_hdr_headers_and_scanlines(tmp_path, body, message):
    (tmp_path / "b.hdr").write_bytes(body)
    with pytest.raises(BadInput, match=message) as e:
        read_image(tmp_path / "b.hdr", "environment.map", color=False)
    assert "environment.map" in _msg(e) and "b.hdr" in _msg(e)


def test_nan_and_inf_in_exr(tmp_path):
    rgb = np.ones((2, 3, 3), np.float32)
    rgb[1, 2, 0] = np.nan
    with pytest.raises(BadInput, match=r"n.exr: NaN or infinite value at pixel \(x=2, y=1\)"):
        read_image(write_exr(tmp_path / "n.exr", {"RGB": rgb}), "m", color=False)
    rgb[1, 2, 0] = np.inf
    with pytest.raises(BadInput, match="NaN or infinite"):
        read_image(write_exr(tmp_path / "i.exr", {"RGB": rgb}), "m", color=False)


def test_negative_refused_only_when_asked(tmp_path):
    rgb = np.ones((2, 3, 3), np.float32)
    rgb[0, 1, 2] = -0.5
    path = write_exr(tmp_path / "neg.exr", {"RGB": rgb})
    assert read_image(path, "m", color=False)[0, 1, 2] == -0.5
    with pytest.raises(BadInput, match=r"neg.exr: negative value -0.5 at pixel \(x=1, y=0\)"):
        read_image(path, "environment.map", color=False, nonnegative=True)


def test_exr_without_usable_channels(tmp_path):
    z = np.ones((2, 2), np.float32)
    with pytest.raises(BadInput, match="channels Z, depth.*expected R, G, B"):
        read_image(write_exr(tmp_path / "z.exr", {"Z": z, "depth": z}), "m", color=False)
    with pytest.raises(BadInput, match="uint32; expected half or float"):
        read_image(write_exr(tmp_path / "u.exr", {"Y": np.ones((2, 2), np.uint32)}), "m", color=False)


def test_too_large_refused_before_decoding(tmp_path):
    # headers that claim a huge image over a few bytes of data: refused by size, not by truncation
    (tmp_path / "big.hdr").write_bytes(b"#?RADIANCE\n\n-Y 20000 +X 40000\n\0\0\0\0")
    with pytest.raises(BadInput, match="40000 x 20000 pixels; at most 16384 on a side"):
        read_image(tmp_path / "big.hdr", "m", color=False)
    write_png(tmp_path / "big.png", np.zeros((1, 2), np.uint8), 0, 8)
    data = bytearray((tmp_path / "big.png").read_bytes())
    data[16:24] = struct.pack(">II", 20000, 1)  # IHDR width, height (CRC now wrong: Pillow reads IHDR first)
    data[29:33] = struct.pack(">I", zlib.crc32(bytes(data[12:29])) & 0xFFFFFFFF)
    (tmp_path / "big.png").write_bytes(bytes(data))
    with pytest.raises(BadInput, match="20000 x 1 pixels; at most 100 on a side"):
        read_image(tmp_path / "big.png", "m", color=False, max_side=100)
    path = write_exr(tmp_path / "big.exr", {"Y": np.zeros((3, 200), np.float32)})
    with pytest.raises(BadInput, match="200 x 3 pixels; at most 100"):
        read_image(path, "m", color=False, max_side=100)
