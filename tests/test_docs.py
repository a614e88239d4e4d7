"""The docs are self-contained (issue 10, items 1 and 8): every file that README, docs/, the shader
contract, a command's help or the study's report names exists in the repository; nothing cites a
folder outside it; the scene-file reference is what the declarations generate today."""

import re
import subprocess
from pathlib import Path

import pytest

from glintview import paths

REPO = Path(__file__).resolve().parent.parent

# Names of what commands write (outputs, not files of the repository) and placeholders.
OUTPUTS = {"bench.json", "bench.md", "bench.log", "bench.csv", "glintview.png", "report.md", "study.json",
           "x.npy", "p.png", "s.png", "snow.png", "x.png", "a.png", "out.png", "shot.png", "state.json", "look.toml",
           "10_nvidia.json"}  # the last: NVIDIA's EGL vendor file, on a GPU machine
PLACEHOLDER = re.compile(r"NAME|METHOD|FILE|DIR|SCENE|PRESET|KEY|FOLDER|\bX\b|\bx\b")
SKIP_PREFIXES = ("out/", "/", "$", ".venv/", ".gl/", ".whl/", "tests/failures/", "build/", "dist/", "~")
# A file named by its extension, or a path into one of the repository's folders.
FILE_RE = re.compile(r"(?<![\w$/.~-])([\w./*-]*[\w*]\.(?:md|csv|toml|py|glsl|frag|vert|json|sh|txt|png))(?![\w/])")
PATH_RE = re.compile(r"(?<![\w$/.~-])((?:\.\./)*(?:docs|glintview|shaders|scenes|tests|tools|shared|lib|glints)/"
                     r"[\w./*-]*)")
STALE = re.compile(r"shared/reference|ACCURACY\.md|ANCHORS\.md|PLATFORM\.md|talk-transcript\.txt")


def _tracked() -> list[str]:
    r = subprocess.run(["git", "-C", str(REPO), "ls-files"], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip("not a git checkout")
    return [p for p in r.stdout.splitlines() if (REPO / p).is_file()]


def _inside(p: Path) -> bool:
    return p.exists() and p.resolve().is_relative_to(REPO.resolve())


def _exists(name: str, doc: Path, basenames: set[str]) -> bool:
    """In the repository: from its root, the doc's folder, shaders/ or glintview/; a bare name anywhere."""
    name = name.rstrip("/.")
    if "/" not in name and not _inside(REPO / name):
        return name in basenames or any(Path(b).match(name) for b in basenames)
    for base in (REPO, doc.parent, REPO / "shaders", REPO / "glintview"):
        if "*" in name:
            if any(_inside(p) for p in base.glob(name)):
                return True
        elif _inside(base / name):
            return True
    return False


def _names(text: str) -> set[str]:
    found = set(FILE_RE.findall(text)) | set(PATH_RE.findall(text))
    out = set()
    for n in found:
        n = n.rstrip(".,:;)")
        if not n or n.startswith(SKIP_PREFIXES) or PLACEHOLDER.search(n) or n in OUTPUTS:
            continue
        out.add(n)
    return out


def _help_texts() -> str:
    from glintview.cli import build_parser

    parser = build_parser()
    texts = [parser.format_help()]
    for action in parser._subparsers._group_actions:  # noqa: SLF001 (argparse offers no public walk)
        for sub in action.choices.values():
            texts.append(sub.format_help())
    return "\n".join(texts)


def _documents() -> dict[str, str]:
    docs = {p: (REPO / p).read_text(encoding="utf-8") for p in
            ["README.md", "shaders/README.md", *sorted(str(d.relative_to(REPO)) for d in (REPO / "docs").rglob("*.md"))]}
    docs["(help texts)"] = _help_texts()
    docs["glintview/study/report.py"] = (REPO / "glintview/study/report.py").read_text(encoding="utf-8")
    return docs


def test_every_file_a_doc_or_help_text_names_exists():
    tracked = _tracked()
    basenames = {Path(p).name for p in tracked} | set(tracked)
    missing = []
    for where, text in _documents().items():
        doc = REPO / where if not where.startswith("(") else REPO / "README.md"
        for name in sorted(_names(text)):
            if not _exists(name, doc, basenames):
                missing.append(f"{where}: {name}")
    assert not missing, "named but not in the repository:\n" + "\n".join(missing)


def test_the_check_can_fail():
    # the same extraction finds the references this issue removed
    names = _names("see ../shared/reference/ACCURACY.md section 2 and PLATFORM.md; docs/nosuch.md")
    tracked = {Path(p).name for p in _tracked()}
    assert {n for n in names if not _exists(n, REPO / "README.md", tracked)} == {
        "../shared/reference/ACCURACY.md", "PLATFORM.md", "docs/nosuch.md"}


def test_nothing_cites_a_reference_outside_the_repository():
    stale = []
    for rel in _tracked():
        if rel == "tests/test_docs.py":
            continue
        try:
            text = (REPO / rel).read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # a binary file (the study's charts)
        for lineno, line in enumerate(text.splitlines(), 1):
            if STALE.search(line) and "shared/reference\" not in report" not in line:
                stale.append(f"{rel}:{lineno}: {line.strip()[:100]}")
    assert not stale, "cites a file outside the repository:\n" + "\n".join(stale)


def test_scene_reference_is_up_to_date():
    from glintview.registry import catalog
    from glintview.scene_reference import reference

    tracked = [Path(p).stem for p in _tracked() if p.startswith("shaders/glints/") and p.endswith(".glsl")]
    want = reference(catalog(paths.shaders_root()), tracked)
    have = (REPO / "docs" / "scene-reference.md").read_text(encoding="utf-8")
    assert have == want, "docs/scene-reference.md is out of date: run `make scene-reference`"


def test_scene_reference_covers_every_declared_key():
    from glintview import geometry, scene
    from glintview.registry import catalog
    from glintview.scene_reference import reference

    cat = catalog(paths.shaders_root())
    text = reference(cat)
    for table in scene.TABLES:
        assert f"[{table}]" in text
    for key in [*scene.CAMERA_KEYS, *scene.SCENE_KEYS, *scene.GEOMETRY_KEYS]:
        assert f"| `{key}` |" in text, key
    for p in cat.registry:
        assert f"| `{p.name}` |" in text, p.key
    for g in geometry.names():
        assert f'generator = "{g}"' in text
        for arg in geometry.parameters(g):
            assert f"| `{arg}` |" in text, (g, arg)


def test_readme_starts_with_run_and_test_and_documents_what_users_ask_for():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    first = re.search(r"```sh\n(.*?)```", readme, re.S).group(1).splitlines()
    assert first[0].startswith("make run") and first[1].startswith("make test")
    from glintview import geometry, scene

    for g in geometry.names():
        row = next((line for line in readme.splitlines() if line.startswith(f"| `{g}` |")), "")
        assert row, f"README: no row for the generator {g}"
        for arg, p in geometry.parameters(g).items():
            assert f"`{arg}` {p.default:g}" in row, (g, arg, p.default)  # the argument and its default
    for key in scene.CAMERA_KEYS:
        assert f"`{key}`" in readme, key
    assert "docs/scene-reference.md" in readme and "Presets" in readme
    assert "../" not in readme


def test_run_times_are_stated_with_machine_and_load():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    section = readme.split("### How long things take", 1)[1].split("\n### ", 1)[0]
    assert "cores" in section and "load average" in section and "GPU" in section
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    assert {"`make test`", "`make bench`", "`make chart`"} <= {r.split("|")[1].strip().split(" (")[0] for r in rows}
    for r in rows:
        cells = [c.strip() for c in r.strip("|").split("|")]
        assert re.search(r"\d", cells[1]) and re.search(r"\d+(\.\d+)? to \d", cells[2]) and cells[3], r
    bench = (REPO / "docs" / "bench.md").read_text(encoding="utf-8")
    took = [p for p in bench.split("\n\n") if re.search(r"took \d", p)]
    assert took and all("load" in p for p in took), took
