"""The viewer soak (issue 14) at its make-test size: a short scripted run of slider moves and drags, method
switches, A/B toggles, camera moves and preset saves in one viewer under Xvfb.

``make soak`` runs it for 20 minutes (glintview/soak/viewer.py, docs/reliability.md).
"""

import pytest

from glintview.soak import viewer

from conftest import UNDER_XVFB

pytestmark = UNDER_XVFB


def test_a_short_scripted_viewer_run(tmp_path):
    r = viewer.run(15, folder=tmp_path, warm=5)
    assert r.rc == 0, r.stderr
    assert len(r.rows) == 3 and all(row[2] and row[3] for row in r.rows)  # memory and GL objects reported
    assert len(r.frame_ms) > 50 and r.median_ms is not None and r.worst
    assert r.gl_growth is not None and r.rss_growth is not None and r.worst_frame_ratio is not None
    assert r.worst_wall_ratio is not None and len(r.wall_ms) == len(r.frame_ms)
    # the thread's CPU time of a frame is never more than its wall-clock span (1 ms: the clocks' rounding)
    walls = {fr: wall for fr, wall, cpu, gcms, acts in r.worst}
    assert all(cpu <= walls[fr] + 1.0 for fr, wall, cpu, gcms, acts in r.worst)
    assert r.gc and r.gc["frozen"] > 10000, r.gc  # start-up's objects frozen (glintview/viewer/app.py)
    assert all("python" in d and "mappings_kb" in d and "heap_trims" in d for d in r.details)
    # the machine's stall probe ran beside it (glintview/soak/noise.py), and the judgement has its figures
    assert r.probe is not None and len(r.probe.ms) > 100 and r.machine_expected is not None
    assert all("minor faults" in ph and "start" in ph for ph in r.phases.values())
    from glintview.viewer.app import SlowPhases

    # the phases add up to the frame's CPU time (each rounded to 1 us; the thread clock's own steps)
    assert all(abs(sum(ph[k] for k in SlowPhases.PHASES) - ph["ms"]) < 0.05 for ph in r.phases.values()), \
        [ph for ph in r.phases.values()][:2]
    near = r.machine_near(r.worst[0][0])  # the probe in the slowest frame's second
    assert near is not None and near["probe_ratio"] > 0 and near["busy"] is not None
    assert r.machine_busy(0.0, r.rows[-1][6]) is not None
    # where the panel's time went after the warm-up: its parts by name, each drawn in at most every frame
    costly = r.costliest_parts()
    assert costly and {"status", "timings: series", "timings: text", "timings: chart"} <= set(r.panel_parts), r.panel_parts
    # (the mean and the slowest are sums and maxima of figures rounded to 1 us: 1 us of slack between them)
    assert all(0 < n <= len(r.frame_ms) + 3 * len(r.rows) and 0 < mean <= top + 1e-3 for _, mean, top, n in costly)


def test_a_run_by_time_ends_by_sigterm_with_exit_0(tmp_path):
    # 30 seconds planned for far more rounds than it can do (the first seconds make the sky's six
    # positions): the soak closes the viewer by SIGTERM, which ends it as its window's close button does
    r = viewer.run(0, folder=tmp_path, minutes=0.5, warm=5)
    assert r.rc == 0, r.stderr
    assert r.stopped and 0 < r.rounds < r.planned, (r.rounds, r.planned)
    assert r.rows and r.seconds >= 30


def test_the_plan_covers_every_kind_of_action():
    acts = viewer.plan(12, ["fpp", "zk16", "smooth"])
    kinds = {a["do"] for a in acts}
    assert kinds >= {"slider", "drag", "set", "compare", "orbit", "pan", "zoom", "reset", "camera", "drag_view",
                     "save_preset", "load_preset", "report"}
    assert {a["value"] for a in acts if a["do"] == "set" and a.get("side") is None} == {"fpp", "zk16", "smooth"}


def test_the_light_visits_every_stop():
    # all six (the former formula visited two), and no more than the renderer keeps on the GPU
    # (Renderer.MAX_ENVIRONMENTS): after the warm-up no stop's sky is uploaded again, as for a user whose
    # light comes back to where it was (evictions: tests/test_renderer_environments.py)
    from glintview.renderer import Renderer

    acts = viewer.plan(12, ["fpp", "zk16", "smooth"])
    stops = {a["position"] for a in acts if a["do"] == "slider" and a["key"] == "light.elevation"}
    assert len(stops) == viewer.LIGHT_STOPS
    assert viewer.LIGHT_STOPS + 1 <= Renderer.MAX_ENVIRONMENTS  # the scene's own light besides



def _rows(rss_of, last=595):
    # (round, frame, rss KiB, GL objects, cpu median, cpu max, seconds), a report every REPORT_EVERY rounds
    return [(r, 10 * r, rss_of(r), 80, 0.8, 5.0, float(r)) for r in range(viewer.REPORT_EVERY, last + 1,
                                                                        viewer.REPORT_EVERY)]


def test_memory_is_compared_at_the_same_point_of_the_cycle():
    # a swing of 2% between reports in two states (the A/B split on at every other one) is not growth
    swing = viewer.Result(0, 0.0, 0, 120, rows=_rows(lambda r: 300_000 + (6_000 if r % 10 == 0 else 0)))
    first, last = swing.compared()
    assert first[0] == 120 and last[0] == 540 and first[0] % viewer.CYCLE == 0 == last[0] % viewer.CYCLE
    assert swing.rss_growth == 0.0
    assert swing.rss_growth_any == pytest.approx(-0.0196, abs=1e-3)  # 120 had the split on, 595 not
    assert swing.rss_range == (300_000, 306_000)
    # growth of 2% over the run shows between reports of one state too
    leak = viewer.Result(0, 0.0, 0, 120, rows=_rows(lambda r: 300_000 + 15 * r + (6_000 if r % 10 == 0 else 0)))
    assert leak.rss_growth == pytest.approx(15 * (540 - 120) / 307_800, rel=1e-6)
    assert leak.rss_growth > 0.01


def test_memory_is_judged_by_a_line_through_the_means_of_whole_cycles():
    # the swing above (2% between reports, the A/B split on at every other one) over the reports after the
    # warm-up (round 120) to round 600: the whole cycles are rounds 121 to 180, ..., 541 to 600 (8, the warm-up's
    # report at 120 closing a cycle of its own), flat, met; the same with a leak of 2% over the run is not
    def swing(r):
        return 300_000 + (6_000 if r % 10 == 0 else 0)

    flat = viewer.Result(0, 0.0, 0, 120, rows=_rows(swing, last=600))
    t = flat.rss_trend
    assert t is not None and t.blocks == 8 == len(t.points) and t.span_s == 600 - 125
    assert t.growth == pytest.approx(0.0, abs=1e-9) and flat.memory_ok and flat.gl_ok
    leak = viewer.Result(0, 0.0, 0, 120, rows=_rows(lambda r: swing(r) + 6_000 * (r - 120) / 480, last=600))
    assert leak.rss_trend.growth == pytest.approx(0.02, abs=0.002)
    assert not leak.memory_ok and leak.gl_ok and not leak.ok
    # the two reports the summary prints beside the line see the same leak
    assert leak.rss_growth > 0.01


def test_a_cycle_missing_a_report_is_left_out_of_the_line():
    # one report of the cycle of rounds 241 to 300 lost: 7 whole cycles, not 8 blocks shifted off the cycle
    rows = [r for r in _rows(lambda r: 300_000 + (6_000 if r % 10 == 0 else 0), last=600) if r[0] != 250]
    t = viewer.Result(0, 0.0, 0, 120, rows=rows).rss_trend
    assert t.blocks == 7 and t.growth == pytest.approx(0.0, abs=1e-9)


def test_a_short_run_is_judged_by_its_compared_reports():
    short = viewer.Result(0, 0.0, 0, 20, rows=_rows(lambda r: 300_000 + r, last=100))
    assert short.rss_trend is None and short.memory_ok  # +0.03%
    grown = viewer.Result(0, 0.0, 0, 20, rows=_rows(lambda r: 300_000 + 60 * r, last=100))
    assert grown.rss_trend is None and grown.rss_growth > 0.01 and not grown.memory_ok


def test_a_run_shorter_than_two_cycles_compares_its_first_and_last_reports():
    short = viewer.Result(0, 0.0, 0, 20, rows=_rows(lambda r: 300_000 + r, last=100))
    first, last = short.compared()
    assert (first[0], last[0]) == (20, 100)


def test_the_panels_parts_are_added_up_over_reports():
    shares = [{"timings": {"frames": 10, "ms": 5.0, "max_ms": 1.5}},
              {"timings": {"frames": 30, "ms": 3.0, "max_ms": 0.5}, "status": {"frames": 30, "ms": 30.0, "max_ms": 4.0}}]
    added = viewer.add_parts(shares)
    assert added == {"timings": {"frames": 40, "ms": 8.0, "max_ms": 1.5}, "status": {"frames": 30, "ms": 30.0, "max_ms": 4.0}}
    r = viewer.Result(0, 0.0, 0, 0, panel_parts=added)
    # the costliest by time in all (30 ms against 8), each with its mean per frame drawn
    assert r.costliest_parts() == [("status", 1.0, 4.0, 30), ("timings", 0.2, 1.5, 40)]
    assert r.costliest_parts(1) == [("status", 1.0, 4.0, 30)]
