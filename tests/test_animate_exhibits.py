"""The study's stability exhibits (glintview/animate/exhibits.py): videos and flicker maps, linked."""

from glintview.animate.exhibits import exhibits_markdown, motion_exhibits


def test_exhibits_are_written_and_linked(session, tmp_path):
    import imageio.v2 as imageio

    files = motion_exhibits(session, tmp_path / "study", size=32, frames=3)
    names = [f.name for f in files]
    assert names == ["motion-flicker-level-transition.mp4", "flicker-map-level-transition.png",
                     "motion-flicker-grazing.mp4", "flicker-map-grazing.png", "motion-light-sweep.mp4",
                     "motion-level-transition.mp4"]
    assert all(f.parent == tmp_path / "study" and f.stat().st_size > 1000 for f in files)
    with imageio.get_reader(files[0]) as r:
        frames = [f for f in r]
    methods = [m for m in ("zk16", "naive", "fpp") if m in session.catalog.methods]
    assert len(frames) == 3 and frames[0].shape[1] == 32 * len(methods) + 2 * (len(methods) - 1)
    md = "\n".join(exhibits_markdown(names))
    assert all(f"]({n})" in md for n in names) and "![" in md
    assert sorted(p.name for p in (tmp_path / "study").iterdir()) == sorted(names)
