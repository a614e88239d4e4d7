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
