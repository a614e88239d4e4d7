"""The study's stability figures as pictures: for each, a short side-by-side video and the map it summarises.

zk16 against the naive method (per-pixel reseeding) against the exact model
(fpp), on the probe (docs/accuracy.md sections 2 and 4), each panel named, in the
measurement view (render.view = ndf-ratio, X = D~ / D_g on the views' colour ramp):

* the flicker ratio at a level transition and at grazing (the study's
  ``mid-transition`` and ``tilt 60`` configurations): the texture slides by
  1/8 pixel per frame; a video, and the per-pixel flicker map of the same
  frames (glintview/flickermap.py);
* light-sweep burstiness: the light rises by 0.5 degrees per frame;
* level-transition smearing: the footprint grows over two octaves with the
  expected count held fixed (the density scaled with it).

:func:`motion_exhibits` writes them into a folder and returns the files;
:func:`exhibits_markdown` is the section of report.md that links them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

from glintview import stability
from glintview.animate import encode, motion as motion_mod
from glintview.animate.panels import Panel
from glintview.animate.sequence import render_sequence

METHODS = ("zk16", "naive", "fpp")  # those the catalog has are shown, in this order
FLICKER_EXHIBITS = (("mid-transition", "level-transition"), ("tilt 60", "grazing"))  # study config -> file slug
VIEW = "ndf-ratio"  # the measured X = D~ / D_g on its colour ramp: the bright specular plane's beauty is white


def _flicker_config(name: str) -> dict:
    from glintview.study.points import FLICKER_CONFIGS  # the study's own configurations, read only

    return dict(dict(FLICKER_CONFIGS)[name])


def _panels(scene, methods) -> list[Panel]:
    return [Panel(m, scene.with_values({"material.method": m})) for m in methods]


def _zoom(scene, frames: int, octaves: float = 2.0) -> motion_mod.Motion:
    """The extent over ``octaves`` octaves centred on the scene's, the density scaled to hold N P_g fixed."""
    v = scene.values
    e0, n0 = v["probe.extent"], v["material.density"]

    def step(i):
        e = e0 * 2.0 ** (octaves * (i / max(frames - 1, 1) - 0.5))
        return motion_mod.Step({"probe.extent": e, "material.density": n0 * (e0 / e) ** 2})

    return motion_mod.Motion("ramp", frames, f"level of detail over {octaves:g} octaves at a fixed N P_g", step)


def _sweep(scene, frames: int) -> motion_mod.Motion:
    """The light's elevation rising 0.5 degrees a frame, centred on the scene's (stability.light_sweep_frames)."""
    e0 = scene.values["light.elevation"] - (frames - 1) * stability.SWEEP_STEP_DEG / 2.0
    e0 = min(e0, 90.0 - (frames - 1) * stability.SWEEP_STEP_DEG)
    return motion_mod.Motion("light", frames, f"light rising {stability.SWEEP_STEP_DEG:g} degrees per frame",
                             lambda i: motion_mod.Step({"light.elevation": e0 + i * stability.SWEEP_STEP_DEG}))


def motion_exhibits(session, out_dir, size: int = 128, frames: int = 24, fps: float = 12.0,
                    methods: Sequence[str] = METHODS, quick: bool = False,
                    progress: Callable[[str], None] | None = None) -> list[Path]:
    """Write the videos (.mp4) and flicker maps (.png) into ``out_dir`` (made if missing); return their paths.

    ``quick``: 64 px and 9 frames (the study's --quick)."""
    from glintview.flickermap import flicker_map, write_flicker_map

    if quick:
        size, frames = min(size, 64), min(frames, 9)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    base = session.load_scene("probe", overrides={"material.density_randomization": 0.0, "render.view": VIEW})
    shown = [m for m in methods if m in session.catalog.methods]
    files: list[Path] = []

    def video(name: str, scene, motion, ndf: bool = False):
        writer = encode.open_writer(out / f"{name}.mp4", fps)
        r = render_sequence(session, _panels(scene, shown), motion, (size, size), writer, ndf=ndf)
        files.append(r.path)
        if progress:
            progress(name)
        return r

    for config, slug in FLICKER_EXHIBITS:
        scene = base.with_values(_flicker_config(config))
        m = motion_mod.slide(scene, stability.D_STEP, size, frames)
        r = video(f"motion-flicker-{slug}", scene, m, ndf=True)
        maps = [(name, flicker_map(x, m.delta)) for name, x in zip(shown, r.ndf)]
        title = (f"flicker ratio per pixel, probe {config} (texture sliding 1/8 px per frame, {frames} frames, "
                 f"delta = {m.delta:.3f})")
        files.append(write_flicker_map(out / f"flicker-map-{slug}.png", maps, title))
    video("motion-light-sweep", base, _sweep(base, frames))
    video("motion-level-transition", base, _zoom(base, frames))
    return files


CAPTIONS = {
    "motion-flicker-level-transition.mp4": "texture sliding 1/8 pixel per frame, mid-way between two levels",
    "flicker-map-level-transition.png": "its flicker ratio per pixel and per 16x16 block",
    "motion-flicker-grazing.mp4": "texture sliding 1/8 pixel per frame, plane tilted 60 degrees",
    "flicker-map-grazing.png": "its flicker ratio per pixel and per 16x16 block",
    "motion-light-sweep.mp4": "light rising 0.5 degrees per frame (burstiness)",
    "motion-level-transition.mp4": "footprint over two octaves at a fixed expected count (level-transition smearing)",
}


def exhibits_markdown(names: Sequence[str]) -> list[str]:
    """report.md's section linking the exhibits (file names relative to the report's folder)."""
    if not names:
        return []
    out = ["## The stability figures in motion", "",
           f"{' against '.join(METHODS)} (left to right), on the probe (docs/accuracy.md section 4):", ""]
    for n in names:
        name = Path(n).name
        link = f"![{CAPTIONS.get(name, name)}]({name})" if name.endswith(".png") else f"[{name}]({name})"
        out.append(f"- {link}: {CAPTIONS.get(name, '')}".rstrip(": "))
    return out + [""]
