"""The mutation harness (glintview/soak/mutate.py, ``make mutate``): its list of mutants, and its mechanics on a toy tree.

``make mutate`` itself (every mutant against its tests) takes minutes and is
not run here; this checks that the list still matches the code (every
original line is in its file exactly once, at HEAD and in the checkout), and
that a mutant is applied to a copy, killed or not by its tests, and the copy
restored.
"""

import shutil
import subprocess
from pathlib import Path

import pytest

from glintview.soak import mutate

REPO = Path(__file__).resolve().parent.parent


def test_there_are_at_least_25_mutants_over_every_area_of_the_issue():
    assert len(mutate.MUTANTS) >= 25
    areas = {m.area for m in mutate.MUTANTS}
    assert areas >= {"sampler", "hash", "footprint", "biscale model", "coverage and blend", "BRDF assembly", "ruler",
                     "parameter checks", "timers"}, areas
    files = {m.file for m in mutate.MUTANTS}
    assert files >= {"shaders/lib/binomial.glsl", "shaders/lib/hash.glsl", "shaders/lib/footprint.glsl",
                     "shaders/lib/biscale.glsl", "shaders/glints/zk16.glsl", "shaders/glints/fpp.glsl",
                     "shaders/shade.frag", "shaders/lib/beckmann.glsl", "glintview/ruler.py", "glintview/params.py",
                     "glintview/timing.py"}, files


def test_every_original_line_is_in_its_file_exactly_once_in_the_checkout():
    assert mutate.check_list(mutate.Tree(REPO)) == []


@pytest.mark.skipif(shutil.which("git") is None or not (REPO / ".git").exists(), reason="not a git checkout")
def test_every_original_line_is_in_its_file_exactly_once_at_head():
    # make mutate copies HEAD (git archive): the list must match what is committed
    assert mutate.check_list(mutate.GitHead(REPO)) == []


def test_a_line_not_found_or_found_twice_is_an_error():
    m = mutate.Mutant("x", "sampler", "f.glsl", "a = 1;", "a = 2;", ("t.py",), "bug")
    assert mutate.apply("b;\n    a = 1;  \nc;", m) == "b;\n    a = 2;\nc;"  # indentation kept
    with pytest.raises(ValueError, match="found 0 times"):
        mutate.apply("b;\na = 3;\n", m)
    with pytest.raises(ValueError, match="found 2 times"):
        mutate.apply("a = 1;\na = 1;\n", m)


def test_the_section_replaces_only_its_own_part_of_the_report():
    doc = "# Reliability\n\ntable\n\n## Not built yet\n\n- x\n"
    one = mutate.splice(doc, f"{mutate.BEGIN}\nfirst\n{mutate.END}\n")
    assert one.index("table") < one.index("first") < one.index("## Not built yet")
    two = mutate.splice(one, f"{mutate.BEGIN}\nsecond\n{mutate.END}\n")
    assert "first" not in two and "second" in two and two.count(mutate.BEGIN) == 1
    assert two.replace(mutate.kept_section(two), "") == one.replace(mutate.kept_section(one), "")


def toy_tree(tmp_path: Path) -> Path:
    copy = tmp_path / "copy"
    (copy / "pkg").mkdir(parents=True)
    (copy / "pkg" / "__init__.py").write_text("")
    (copy / "pkg" / "calc.py").write_text("def twice(x):\n    return 2 * x\n\n\ndef same(x):\n    return x\n")
    (copy / "test_calc.py").write_text("from pkg.calc import twice\n\n\ndef test_twice():\n    assert twice(3) == 6\n")
    return copy


def test_a_mutant_is_killed_by_a_failing_test_and_the_copy_restored(tmp_path):
    copy = toy_tree(tmp_path)
    before = (copy / "pkg" / "calc.py").read_bytes()
    killed = mutate.run_one(mutate.Mutant("k", "toy", "pkg/calc.py", "return 2 * x", "return 2 + x",
                                          ("test_calc.py",), "bug"), copy, timeout=120)
    assert killed.killed and not killed.error, killed
    assert "test_twice" in killed.how
    assert (copy / "pkg" / "calc.py").read_bytes() == before
    # a mutant of code no test reaches survives
    survived = mutate.run_one(mutate.Mutant("s", "toy", "pkg/calc.py", "return x", "return -x",
                                            ("test_calc.py",), "bug"), copy, timeout=120)
    assert not survived.killed and not survived.error, survived
    assert (copy / "pkg" / "calc.py").read_bytes() == before
    # a line that is not there is the harness's error, not a survivor
    missing = mutate.run_one(mutate.Mutant("m", "toy", "pkg/calc.py", "return 3 * x", "return 4 * x",
                                           ("test_calc.py",), "bug"), copy, timeout=120)
    assert missing.error and "found 0 times" in missing.error
    assert (copy / "pkg" / "calc.py").read_bytes() == before


def test_make_mutate_is_a_target():
    make = (REPO / "Makefile").read_text()
    assert "\nmutate:" in make and "glintview.soak.mutate" in make
    out = subprocess.run(["make", "-n", "-C", str(REPO), "mutate"], capture_output=True, text=True)
    assert out.returncode == 0 and "glintview.soak.mutate" in out.stdout, out.stdout + out.stderr
