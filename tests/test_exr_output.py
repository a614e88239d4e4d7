"""render -o FILE.exr: the linear float image, equal to the .npy of the same render; bad outputs exit."""

import numpy as np
import OpenEXR
import pytest

from cliutil import glintview


def channels(path):
    with OpenEXR.File(str(path)) as f:
        out = {}
        for name, ch in f.channels().items():
            px = np.asarray(ch.pixels)
            if px.ndim == 3:  # OpenEXR groups R, G, B, A into one "RGBA" array
                for i, c in enumerate(name):
                    out[c] = px[..., i]
            else:
                out[name] = px
        return out


@pytest.mark.parametrize("view", ["beauty", "cells", "level"])
def test_exr_reads_back_equal_to_the_npy_of_the_same_render(tmp_path, view):
    exr, npy = tmp_path / "a.exr", tmp_path / "a.npy"
    for out in (exr, npy):
        r = glintview("render", "dress", "-o", out, "--size", "48x40", "--view", view)
        assert r.returncode == 0, r.stderr
    ch, ref = channels(exr), np.load(npy)
    if view == "beauty":
        assert set(ch) == {"R", "G", "B", "A"}
        got = np.stack([ch["R"], ch["G"], ch["B"]], axis=-1)
        assert ch["A"].dtype == np.float32 and set(np.unique(ch["A"])) <= {0.0, 1.0} and ch["A"].max() == 1.0
    else:
        assert view in ch and "lit" in ch and (("points" in ch) == (view == "cells"))
        got = ch[view]
    assert got.dtype == np.float32 and got.shape == ref.shape
    assert np.array_equal(got, ref)


def test_an_exr_over_an_existing_file_is_all_or_nothing(tmp_path):
    out = tmp_path / "keep.exr"
    out.write_bytes(b"the user's old file")
    r = glintview("render", "dress", "-o", out, "--size", "32x32", "--set", "material.density=-1")
    assert r.returncode == 2 and "material.density" in r.stderr and "Traceback" not in r.stderr
    assert out.read_bytes() == b"the user's old file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.exr"]
