"""The timing harness: schema and behaviour, never timing values.

Runs at tiny sizes (64x36, 2 frames after 1 warm-up) on the shared session
context; the command line runs in-process with that session lent to it.
"""

import csv
import io
import itertools
import json

import pytest

from glintview import bench, context, paths, timing
from glintview.cli import main
from glintview.commands import bench as bench_cmd
from glintview.registry import catalog as make_catalog
from conftest import Lent

SIZE = (64, 36)
FRAMES, WARMUP = 2, 1
TINY = ["--size", "64x36", "--frames", str(FRAMES), "--warmup", str(WARMUP)]
MD_HEAD = ("| Scene | Polys | Isotropic ms | Grazing ms | grazing/isotropic | zk16/smooth | cells mean | cells max | "
           "points mean | paper isotropic ms | paper grazing ms |")


@pytest.fixture
def cli(session, monkeypatch, capsys):
    """Run ``glintview ARGS`` in-process on the shared session; (status, stdout, stderr)."""
    monkeypatch.setattr(bench_cmd, "open_session", lambda device=None: Lent(session))

    def run(*args):
        status = main(["bench", *map(str, args)])
        out = capsys.readouterr()
        return status, out.out, out.err

    return run


@pytest.fixture(scope="module")
def report(session):
    """The default table (all five scenes, both cameras, zk16 and smooth) at a tiny size."""
    jobs = bench.plan(session.catalog, bench.DEFAULT_SCENES, bench.DEFAULT_METHODS)
    return bench.run(session, jobs, SIZE, FRAMES, WARMUP)


def test_a_row_per_scene_camera_and_method(report):
    got = [(r.scene, r.camera, r.method) for r in report.rows]
    want = list(itertools.product(bench.DEFAULT_SCENES, bench.DEFAULT_CAMERAS, bench.DEFAULT_METHODS))
    assert got == want
    assert report.complete and report.planned == len(want)


def test_every_figure_is_positive_and_every_pass_has_the_frames(report):
    for r in report.rows:
        assert set(r.passes) >= {"depth", "shade", "tonemap"}, r.passes
        for name, s in r.passes.items():
            assert len(s.samples_ms) == FRAMES, (r.scene, r.camera, r.method, name)
            assert 0 < s.min <= s.median <= s.max, (r.scene, r.camera, r.method, name)
        assert r.size == SIZE and r.frames == FRAMES and r.warmup == WARMUP
        assert 0 < r.coverage <= 1
        assert r.polys > 0
        if r.method in ("zk16", "fpp"):
            assert 0 < r.cells_mean <= r.cells_max
        else:  # the smooth BRDF evaluates no cells
            assert r.cells_mean == r.cells_max == 0
        # points (the cells view's B channel): fpp places microdetails in crossed cells, zk16's default none
        assert (r.points_mean > 0) == (r.method == "fpp"), (r.method, r.camera, r.points_mean)


def test_timer_is_the_wall_clock_on_a_software_renderer(session, report):
    want = timing.WALL if context.info(session.ctx).is_software else timing.GPU
    assert report.meta["timer"] == want
    assert {r.timer for r in report.rows} == {want}


def test_polygon_counts_are_within_10_percent_of_the_papers(report):
    for r in report.rows:
        assert r.paper is not None
        assert abs(r.polys - r.paper.polys) <= 0.1 * r.paper.polys, (r.scene, r.polys, r.paper.polys)


def test_metadata_names_renderer_version_size_date_and_commit(session, report):
    m = report.meta
    assert m["renderer"] == context.info(session.ctx).renderer and m["gl_version"]
    assert (m["width"], m["height"]) == SIZE and m["frames"] == FRAMES and m["warmup"] == WARMUP
    assert m["date"] and "git_commit" in m and m["max_anisotropy"] == 16


def test_markdown_mirrors_the_papers_table(report):
    md = bench.to_markdown(report)
    lines = md.splitlines()
    assert MD_HEAD in lines
    first = lines.index(MD_HEAD)
    body = list(itertools.takewhile(lambda l: l.startswith("|"), lines[first + 2:]))
    assert [l.split("|")[1].strip() for l in body] == list(bench.DEFAULT_SCENES)
    assert all(len(l.split("|")) == len(MD_HEAD.split("|")) for l in body)
    assert "shade pass" in md and "## Every pass" in md
    # the paper's own figures, in their own columns
    assert "| 0.9 | 2.9 |" in body[0]


def test_json_carries_every_figure(report):
    doc = json.loads(bench.to_json(report))
    assert doc["complete"] is True and len(doc["rows"]) == len(report.rows)
    row = doc["rows"][0]
    for key in ("scene", "camera", "method", "polys", "paper_polys", "paper_ms", "timer", "cells_mean",
                "cells_max", "vs_reference", "vs_isotropic", "table_ms"):
        assert key in row
    assert set(row["passes"]["shade"]) >= {"min_ms", "median_ms", "max_ms", "samples_ms"}


def test_csv_has_a_row_per_measurement(report):
    rows = list(csv.DictReader(io.StringIO(bench.to_csv(report))))
    assert len(rows) == len(report.rows)
    assert {"shade_median_ms", "depth_min_ms", "tonemap_max_ms", "timer", "renderer"} <= set(rows[0])
    assert all(float(r["shade_median_ms"]) > 0 for r in rows)


def test_the_command_measures_what_was_asked_and_prints_json(cli):
    status, out, err = cli("fullscreen", "snow", "--camera", "grazing", "--method", "smooth", "--format", "json",
                           *TINY)
    assert status == 0, err
    doc = json.loads(out)
    assert [(r["scene"], r["camera"], r["method"]) for r in doc["rows"]] == [
        ("fullscreen", "grazing", "smooth"), ("snow", "grazing", "smooth")]
    assert doc["meta"]["command"].startswith("glintview bench fullscreen snow")
    assert "[2/2]" in err  # the progress display


def test_the_command_writes_markdown_to_a_file(cli, tmp_path):
    out = tmp_path / "table.md"
    status, stdout, err = cli("fullscreen", "-o", out, *TINY)
    assert status == 0, err
    assert stdout == "" and MD_HEAD in out.read_text()
    assert not list(tmp_path.glob(".*.tmp"))


def test_output_format_follows_the_file_suffix(cli, tmp_path):
    out = tmp_path / "table.csv"
    status, _, err = cli("fullscreen", "--method", "smooth", "--camera", "isotropic", "-o", out, *TINY)
    assert status == 0, err
    assert len(list(csv.DictReader(out.open()))) == 1


@pytest.mark.parametrize("args,named", [
    (["no-such-scene"], "no-such-scene"),
    (["fullscreen", "--method", "zk16", "no-such-method"], "no-such-method"),
    (["fullscreen", "--camera", "no-such-camera"], "no-such-camera"),
    (["fullscreen", "--size", "wide"], "--size"),
    (["fullscreen", "--frames", "0"], "--frames"),
    (["fullscreen", "-o", "/no/such/folder/t.md"], "/no/such/folder"),
])
def test_bad_input_exits_2_and_says_which(session, monkeypatch, capsys, args, named):
    def no_session(device=None):
        raise AssertionError("bad input must be refused before any GL work")

    monkeypatch.setattr(bench_cmd, "open_session", no_session)
    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err
    assert named in err and "error" in err


def test_ctrl_c_prints_what_was_measured(cli, monkeypatch):
    real = bench.measure
    calls = []

    def interrupt_second(*a, **k):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*a, **k)

    monkeypatch.setattr(bench, "measure", interrupt_second)
    status, out, err = cli("fullscreen", "--format", "json", *TINY)
    assert status == 130
    doc = json.loads(out)
    # fullscreen: two cameras, three default methods (fpp, zk16, smooth)
    assert doc["complete"] is False and doc["planned_rows"] == 6 and len(doc["rows"]) == 1
    assert "interrupted" in err


def test_ctrl_c_before_the_first_row_prints_no_empty_table(cli, monkeypatch):
    def interrupt(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(bench, "measure", interrupt)
    status, out, err = cli("fullscreen", *TINY)
    assert status == 130
    assert "0 of 6 rows measured" in out and "No row was measured." in out
    assert "()" not in out and "/smooth" not in out and "| Scene |" not in out, out
    assert "interrupted: 0 of 6 rows measured" in err


class _DroppingTimer:
    """Records only every other section: stands in for a GPU timer whose ring was full."""

    kind = "test (drops samples)"

    def __init__(self, ctx):
        self.inner = timing.WallTimer(ctx)
        self.samples = self.inner.samples
        self.n = {}

    def section(self, name):
        # every other section of each pass (whatever passes a frame has)
        self.n[name] = self.n.get(name, 0) + 1
        if self.n[name] % 2:
            return self.inner.section(name)
        import contextlib
        return contextlib.nullcontext()

    def collect(self, wait=False):
        pass

    def clear(self):
        self.inner.clear()


def test_missing_samples_are_topped_up_to_the_requested_frames(session):
    jobs = bench.plan(session.catalog, ["fullscreen"], ["smooth"], ["isotropic"])
    rep = bench.run(session, jobs, SIZE, 3, 0, timer=_DroppingTimer(session.ctx))
    (row,) = rep.rows
    assert row.timer == "test (drops samples)"
    assert all(len(s.samples_ms) == 3 for s in row.passes.values())


def test_the_papers_figures_match_the_reference_file():
    """glintview/bench.py carries the rows of docs/paper-table.csv: they agree."""
    ref = paths.shaders_root().parent / "docs" / "paper-table.csv"
    rows = list(csv.DictReader(l for l in ref.read_text().splitlines() if not l.startswith("#")))
    got = {(p.name, p.polys, p.isotropic_ms, p.grazing_ms) for p in bench.PAPER.values()}
    want = {(r["scene"], int(r["polys"]), float(r["isotropic_ms"]), float(r["grazing_ms"])) for r in rows}
    assert got == want


def test_plan_needs_no_gl_context():
    cat = make_catalog(paths.shaders_root())
    jobs = bench.plan(cat, ["fullscreen", "fullscreen"], ["zk16", "zk16"])
    assert [(j.scene.name, j.camera, j.method) for j in jobs] == [
        ("fullscreen", "isotropic", "zk16"), ("fullscreen", "grazing", "zk16")]
    assert all(j.scene.values["material.max_anisotropy"] == 16 for j in jobs)
    assert bench.plan(cat, ["fullscreen"], ["zk16"], max_anisotropy=4)[0].scene.values["material.max_anisotropy"] == 4


def test_default_frames_are_few_on_a_software_renderer(session):
    frames, warmup = bench.default_frames(session.ctx)
    if context.info(session.ctx).is_software:
        assert (frames, warmup) == bench.DEFAULT_FRAMES["software"]
    else:
        assert (frames, warmup) == bench.DEFAULT_FRAMES["gpu"]
    assert frames >= 1 and warmup >= 0
