"""Where the study writes (issue 10, item 3): out/study by default, never the committed docs/study
unless asked (`make docs`); the folder is made with its parents; a partial study (--only) makes no
empty sections and no plotting warnings."""

import re
from pathlib import Path

from cliutil import REPO, glintview


def test_study_writes_out_study_by_default_and_docs_only_on_purpose():
    from glintview.cli import build_parser

    args = build_parser().parse_args(["study"])
    assert Path(args.output) == Path("out/study")
    make = (REPO / "Makefile").read_text()
    rules = dict(re.findall(r"^([\w-]+):[^;\n]*;(.*)$", make, re.M))
    assert "study" in rules["chart"] and "docs/study" not in rules["chart"], rules["chart"]
    assert "-o docs/study" in rules["docs"], rules.get("docs")


def test_a_partial_study_into_a_new_nested_folder(tmp_path):
    out = tmp_path / "a" / "b"
    r = glintview("study", "--quick", "--only", "naive", "-o", out, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "Warning" not in r.stderr and "No artists" not in r.stderr, r.stderr
    report = (out / "report.md").read_text()
    headings = re.findall(r"^## .*$", report, re.M)
    bodies = re.split(r"^## .*$", report, flags=re.M)[1:]
    assert all(b.strip() for b in bodies), headings  # no heading without a body
    assert not any("falls short" in h for h in headings)  # zk16 was not measured: nothing to say of it
    assert "docs/accuracy.md" in report and "shared/reference" not in report
