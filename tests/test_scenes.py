"""Every scene in scenes/ loads and renders from each of its cameras; the paper's five have the bench's cameras."""

import numpy as np
import pytest

from glintview import bench, paths, scene
from glintview.registry import catalog

REGISTRY = catalog(paths.shaders_root()).registry
SCENE_FILES = sorted(paths.scenes_root().glob("*.toml"))
SIZE = (64, 64)


def _load(path):
    return scene.load(path, REGISTRY)


def _covered_mean(session, sc, camera, view):
    """The mean of a scalar view over the pixels the mesh covers."""
    session.renderer.render(sc.with_values({"render.view": view}), camera, SIZE)
    hdr = session.renderer.read_hdr()
    covered = hdr[..., 3] > 0
    assert covered.any(), f"{sc.name} {camera}: the mesh covers no pixel"
    return float(hdr[..., 0][covered].mean())


@pytest.mark.parametrize("path", SCENE_FILES, ids=lambda p: p.stem)
def test_scene_renders_from_every_camera(session, path):
    sc = _load(path)
    lit = {}
    for camera in sc.cameras:
        session.renderer.render(sc.with_values({"render.view": "beauty"}), camera, SIZE)
        assert session.ctx.error == "GL_NO_ERROR", f"{path.name} {camera}"
        hdr = session.renderer.read_hdr()
        assert hdr.shape == (SIZE[1], SIZE[0], 4)
        assert np.isfinite(hdr).all(), f"{path.name} {camera}: non-finite pixels"
        lit[camera] = int((hdr[..., :3].max(axis=-1) > 0).sum())
    assert max(lit.values()) > 0, f"{path.name}: every camera's beauty image is black ({lit})"


@pytest.mark.parametrize("name", bench.DEFAULT_SCENES)
def test_paper_scene_has_isotropic_and_grazing_cameras(name):
    sc = _load(paths.scenes_root() / f"{name}.toml")
    assert set(bench.DEFAULT_CAMERAS) <= set(sc.cameras)
    assert sc.values["material.method"] == "fpp"  # the default method of every shipped scene


@pytest.mark.parametrize("name", bench.DEFAULT_SCENES)
def test_grazing_camera_sees_more_anisotropic_footprints(session, name):
    """The anisotropy view (footprint long side over short, zk16) is larger from the grazing camera."""
    sc = _load(paths.scenes_root() / f"{name}.toml").with_values({"material.method": "zk16"})
    iso = _covered_mean(session, sc, "isotropic", "anisotropy")
    grazing = _covered_mean(session, sc, "grazing", "anisotropy")
    assert grazing > 1.3 * iso, (iso, grazing)


@pytest.mark.parametrize("name", bench.DEFAULT_SCENES)
def test_paper_scene_polygon_count_is_within_10_percent(name):
    sc = _load(paths.scenes_root() / f"{name}.toml")
    paper = bench.PAPER[name].polys
    assert abs(sc.mesh().triangle_count - paper) <= 0.1 * paper, (sc.mesh().triangle_count, paper)
