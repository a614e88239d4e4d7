"""The GPU timing path on llvmpipe, forced (``--timer gpu``, ``GLINTVIEW_TIMER=gpu``): the code an H100
runs, through a real bench row, a scripted viewer frame and the renderer; its errors and warnings; the
EGL context without libGL; the prepared GPU run (tools/gpu_bench.sh).

The figures are not timings here (docs/platform.md: llvmpipe's timer queries do not measure rasterisation)
and are never asserted; what is asserted is that the path runs, counts and labels what it should.
"""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from glintview import bench, context, rawgl, renderer as renderer_mod, timing
from glintview.cli import main
from glintview.commands import bench as bench_cmd
from glintview.context import ContextInfo
from conftest import Lent

REPO = Path(__file__).resolve().parent.parent
TINY = ["--size", "64x36", "--frames", "2", "--warmup", "0"]
ROWS = ["fullscreen", "--camera", "isotropic", "--method", "smooth", "zk16"]


@pytest.fixture
def cli(session, monkeypatch, capsys):
    """``glintview bench ARGS`` in-process on the shared session; (status, stdout, stderr), and the timers made."""
    monkeypatch.setattr(bench_cmd, "open_session", lambda device=None: Lent(session))
    made = []
    real = timing.timer_for

    def keep(*a, **k):
        made.append(real(*a, **k))
        return made[-1]

    monkeypatch.setattr(timing, "timer_for", keep)

    def run(*args):
        status = main(["bench", *map(str, args)])
        out = capsys.readouterr()
        return status, out.out, out.err

    run.timers = made
    return run


def software(session) -> bool:
    return context.info(session.ctx).is_software


def test_forced_gpu_timer_runs_bench_rows_and_drops_each_rows_first_frame(cli, session):
    status, out, err = cli(*ROWS, "--timer", "gpu", "--format", "json", *TINY)
    assert status == 0, err
    doc = json.loads(out)
    (timer,) = cli.timers
    assert isinstance(timer, timing.GpuTimer)
    want = timing.GPU_ON_SOFTWARE if software(session) else timing.GPU
    assert doc["meta"]["timer"] == want and {r["timer"] for r in doc["rows"]} == {want}
    for r in doc["rows"]:
        # fullscreen is under the sky: its background pass has a row too
        assert {p: s["samples"] for p, s in r["passes"].items()} == {"depth": 2, "shade": 2, "background": 2,
                                                                       "tonemap": 2}
        assert r["untimed"] == 0 and r["warmup"] == 0
    # two rows, two shading programs: each row's first frame (3 passes) is dropped, not only the first row's
    assert timer.dropped >= 2 * 3
    assert doc["meta"]["command"].endswith("--timer gpu")
    egl = doc["meta"]["egl"]
    assert egl["vendor"] and egl["device_index"] == 0 and egl["devices"]
    if software(session):
        assert "do not measure rasterisation" in " ".join(doc["meta"]["warnings"])
        assert "glintview: warning: GPU timer queries on a software rasterizer" in err


def test_the_markdown_names_the_egl_device_and_round_trips_through_json(cli):
    status, out, err = cli(*ROWS, "--timer", "gpu", "--format", "json", *TINY)
    assert status == 0, err
    report = bench.from_json(out)
    md = bench.to_markdown(report)
    assert re.search(r"^- EGL: .+, device 0 \(devices: 0: ", md, re.M), md
    assert bench.to_json(bench.from_json(bench.to_json(report))) == bench.to_json(report)


def test_a_gpu_request_that_cannot_run_exits_1_and_says_why(cli, monkeypatch):
    monkeypatch.setattr(rawgl, "library", lambda: None)  # no libOpenGL, no libGL
    status, out, err = cli(*ROWS, "--timer", "gpu", *TINY)
    assert status == 1 and out == ""
    assert "GPU timer was requested (--timer gpu or GLINTVIEW_TIMER=gpu) but cannot run: no GL library" in err
    assert "internal error" not in err and "Traceback" not in err


def test_auto_on_a_gpu_without_the_query_calls_warns_on_stderr_and_in_the_report(cli, monkeypatch):
    monkeypatch.setattr(rawgl, "library", lambda: None)
    monkeypatch.setattr(timing, "info", lambda ctx: ContextInfo("NVIDIA H100 80GB HBM3/PCIe/SSE2", "4.6", "NVIDIA"))
    status, out, err = cli(*ROWS, "--format", "json", *TINY)
    assert status == 0, err
    doc = json.loads(out)
    assert "glintview: warning: GPU timer queries unavailable" in err
    assert any("GPU timer queries unavailable" in w for w in doc["meta"]["warnings"])
    assert all("the GPU timer was unavailable" in r["timer"] for r in doc["rows"])


def test_a_gpu_expected_but_a_software_renderer_used_is_said(cli, session, monkeypatch):
    if not software(session):
        pytest.skip("the session renders on a GPU")
    monkeypatch.setattr(context, "gpu_hints", lambda: ["/dev/nvidia0 exists"])
    status, out, err = cli(*ROWS, "--format", "json", *TINY)
    assert status == 0, err
    assert "a GPU was expected (/dev/nvidia0 exists) but the renderer is llvmpipe" in err
    assert any("10_nvidia.json" in w for w in json.loads(out)["meta"]["warnings"])


def test_frames_beyond_the_sample_history_are_kept(cli, session, monkeypatch):
    monkeypatch.setattr(timing, "HISTORY", 2)  # stands in for 1000: --frames 3 is beyond it
    status, out, err = cli(*ROWS, "--timer", "gpu", "--format", "json", "--size", "64x36", "--frames", "3",
                           "--warmup", "0")
    assert status == 0, err
    assert all(s["samples"] == 3 for r in json.loads(out)["rows"] for s in r["passes"].values())
    # a timer lent to the harness that keeps fewer is refused, not silently short
    jobs = bench.plan(session.catalog, ["fullscreen"], ["smooth"], ["isotropic"])
    with pytest.raises(bench.BadInput, match="--frames 3: more than the timer keeps \\(2 samples"):
        bench.run(session, jobs, (64, 36), 3, 0, timer=timing.WallTimer(session.ctx, history=2))


def test_warm_up_lasts_its_time(session):
    jobs = bench.plan(session.catalog, ["fullscreen"], ["smooth"], ["isotropic"])
    rep = bench.run(session, jobs, (64, 36), 1, 1, timer=timing.WallTimer(session.ctx), warmup_s=0.3)
    (row,) = rep.rows
    assert row.warmup_s >= 0.3 and row.warmup >= 1  # frames until the time is up (at least the one asked)
    assert rep.meta["warmup_s"] == 0.3


@pytest.mark.parametrize("args,env,named", [
    (["--device", "99"], {}, "--device 99: no such EGL device; expected 0 to"),
    (["--device", "-1"], {}, "--device -1: expected an EGL device index"),
    (["--warmup-time", "-1"], {}, "--warmup-time -1: expected seconds"),
    ([], {"GLINTVIEW_TIMER": "fast"}, "GLINTVIEW_TIMER=fast: expected one of auto, wall, gpu"),
    ([], {"GLCONTEXT_DEVICE_INDEX": "x"}, "GLCONTEXT_DEVICE_INDEX=x: expected an EGL device index"),
])
def test_bad_timer_and_device_input_exits_2(monkeypatch, capsys, args, env, named):
    for k, v in env.items():
        monkeypatch.setenv(k, v)
    # the real open_session: a bad device is refused before any context is made
    assert main(["bench", "fullscreen", *TINY, *args]) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err


class _Recorder:
    """A timer that notes whether a section is open, for the calls the renderer makes."""

    def __init__(self):
        self.open = None
        self.inside = []  # (call, section) made while a section was open

    def section(self, name):
        import contextlib

        @contextlib.contextmanager
        def bracket():
            self.open = name
            try:
                yield
            finally:
                self.open = None

        return bracket()


def test_no_binds_or_uploads_inside_a_timed_section(session, monkeypatch):
    """On a GPU a query brackets GPU time: Python's uploads and binds inside it would be counted as idle GPU."""
    import moderngl

    rec = _Recorder()

    def spy(name, real):
        def call(*a, **k):
            if rec.open:
                rec.inside.append((name, rec.open))
            return real(*a, **k)
        return call

    monkeypatch.setattr(renderer_mod, "set_uniforms", spy("set_uniforms", renderer_mod.set_uniforms))
    for cls in (moderngl.Framebuffer, moderngl.Texture):
        monkeypatch.setattr(cls, "use", spy(f"{cls.__name__}.use", cls.use))
    scene = session.load_scene("fullscreen")
    saved = session.renderer.timer
    session.renderer.timer = rec
    try:
        session.renderer.render(scene, "isotropic", (64, 36))
    finally:
        session.renderer.timer = saved
    assert rec.inside == []


def test_without_libgl_the_headless_context_runs_on_libopengl():
    """glcontext asks for libGL (find_library('GL'), else libGL.so): an image without libgl1 must still work."""
    code = r"""
import ctypes.util, re
real = ctypes.util.find_library
ctypes.util.find_library = lambda name: None if name == "GL" else real(name)  # no libgl1 on this image
from glintview import context, timing
ctx = context.headless()
t = timing.GpuTimer(ctx)
with t.section("clear"):
    ctx.clear(0.0, 0.0, 0.0)
t.collect(wait=True)
maps = open("/proc/self/maps").read()
print(ctx.info["GL_RENDERER"], len(t.samples["clear"]), bool(re.search(r"/libOpenGL\.so", maps)),
      bool(re.search(r"/libGL\.so", maps)))
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split()[-3:] == ["1", "True", "False"], res.stdout  # one timed clear; libGL never loaded


XVFB = shutil.which("xvfb-run")


@pytest.mark.window
@pytest.mark.skipif(XVFB is None, reason="xvfb-run is not installed (Debian packages xvfb and xauth)")
def test_the_viewer_times_scripted_frames_with_the_gpu_timer(tmp_path):
    script = tmp_path / "s.json"
    script.write_text(json.dumps([{"do": "wait_frames", "n": 4}, {"do": "report", "path": "r.json"}]))
    cmd = [XVFB, "-a", "-s", "-screen 0 1280x1024x24", sys.executable, "-m", "glintview", "--debug", "view",
           "fullscreen", "--size", "480x300", "--panel-width", "240", "--render-scale", "0.5", "--continuous",
           "--frames", "6", "--script", str(script)]
    env = {**__import__("os").environ, "GLINTVIEW_TIMER": "gpu"}
    res = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=90, env=env)
    assert res.returncode == 0, f"stdout:\n{res.stdout}\nstderr:\n{res.stderr}"
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["timer_kind"].startswith(timing.GPU)
    assert set(rep["timings_ms"]["A"]) == {"depth", "shade", "background", "tonemap"}, rep["timings_ms"]


def test_the_prepared_gpu_run_script():
    script = REPO / "tools" / "gpu_bench.sh"
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    printed = subprocess.run(["bash", str(script), "--print"], capture_output=True, text=True, check=True).stdout
    assert "bash tools/gpu_bench.sh --run" in printed and ".gl/" in printed and ".whl/" in printed
    bad = subprocess.run(["bash", str(script), "--frobnicate"], capture_output=True, text=True)
    assert bad.returncode == 1 and "unknown argument --frobnicate" in bad.stderr
    if (REPO / ".git").exists() and shutil.which("git"):
        ignored = subprocess.run(["git", "-C", str(REPO), "check-ignore", ".gl/x.deb", ".whl/x.whl"],
                                 capture_output=True, text=True)
        assert ignored.stdout.split() == [".gl/x.deb", ".whl/x.whl"], "the fetched files must stay out of git"
