"""docs/reliability.md, written by ``make soak`` (glintview/soak/__main__.py): what it says besides the measured
figures (the findings the figures rest on, the parts not built) is the code's, word for word, so a change to
either shows here before the next soak."""

from glintview.soak import __main__ as soak

from conftest import REPO

REPORT = REPO / "docs" / "reliability.md"


def _bullets() -> set[str]:
    return {line[2:] for line in REPORT.read_text(encoding="utf-8").splitlines() if line.startswith("- ")}


def test_the_report_holds_the_findings_and_the_parts_not_built_as_the_code_states_them():
    bullets = _bullets()
    missing = [x[:80] for x in soak.FINDINGS + soak.NOT_BUILT if x not in bullets]
    assert missing == [], "docs/reliability.md is behind glintview/soak/__main__.py (run make soak): " + repr(missing)


def test_the_report_names_its_command_and_date():
    text = REPORT.read_text(encoding="utf-8")
    assert "- command: `make soak` (`python -m glintview.soak -o docs/reliability.md`)" in text
    assert "- date: " in text and "- machine: " in text


def _viewer_run(rss_of):
    # reports every REPORT_EVERY rounds to round 600, the warm-up to 120: 8 whole cycles after it
    from glintview.soak import viewer

    rows = [(r, 10 * r, rss_of(r), 94, 0.8, 5.0, float(r)) for r in range(5, 601, viewer.REPORT_EVERY)]
    details = [{"mappings_kb": {"heap": 100, "large": 200, "small": 3, "files": 50, "shared": 0},
                "malloc_kb": {"in_use": 90, "free": 10}, "python": {"blocks": 7}} for _ in rows]
    return viewer.Result(600, 600.0, 0, 120, rows=rows, details=details)


def test_the_viewer_summary_gives_the_line_it_judges_by_and_two_reports_beside():
    v = _viewer_run(lambda r: 300_000 + (6_000 if r % 10 == 0 else 0))
    text = soak._compared(v)
    assert text.startswith("growth by a line through the means of whole 60-round cycles of reports")
    assert ("resident memory +0.00% +- 0.00% over 7.9 min through 8 cycle means (one-sided 95% bound +0.00%; "
            "residuals' lag-1 autocorrelation +0.00; +0.000 MB a minute)") in text
    assert "two reports compared, from round 120 to round 600" in text
    details = soak.viewer_details(v)
    assert "| 100 / 200 / 3 / 50 / 0 | 90 / 10 | 7 |" in details  # the memory by mapping, glibc's heaps, Python's
    assert "The memory line's points (each whole 60-round cycle of 12 reports" in details
    assert details.count(" MB; ") + details.count(" MB. ") == 8  # every point listed


def test_a_short_viewer_run_says_it_was_judged_by_two_reports():
    from glintview.soak import viewer

    rows = [(r, 10 * r, 300_000, 94, 0.8, 5.0, float(r)) for r in range(5, 101, viewer.REPORT_EVERY)]
    text = soak._compared(viewer.Result(100, 100.0, 0, 20, rows=rows))
    assert "resident memory no line (0 whole cycles, 5 needed), judged by the two reports" in text
    assert "live GL objects no line (0 whole cycles, 5 needed)" in text
    assert "two reports compared, from round 20 to round 100" in text


def test_the_viewer_row_gives_the_heap_trims_of_the_last_report():
    from glintview.soak import viewer

    v = _viewer_run(lambda r: 300_000)
    assert viewer.trims_text(v) == ""  # a viewer that did not trim (GLINTVIEW_VIEWER_PLAIN_HEAP)
    v.details[-1]["heap_trims"] = {"count": 39, "ms": 36.04, "max_ms": 1.894}
    assert viewer.trims_text(v) == ("the heap trimmed 39 times (36.0 ms of the viewer thread's time in all, the "
                                    "longest 1.89 ms); ")
