"""The GLSL preprocessor (includes, guard, cycles, defines, line table) and log rewriting.

No GL here: every shader tree is written into tmp_path by the test itself.
"""

from pathlib import Path

import pytest

from glintview.errors import BadInput, WorkFailed
from glintview.glsl import ShaderError, Source, locations_in, preprocess, rewrite_log


def tree(tmp_path: Path, files: dict[str, str]) -> Path:
    """A shaders root under tmp_path holding ``files`` (relpath -> text)."""
    root = tmp_path / "shaders"
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def line_of(source: Source, text: str) -> int:
    """The 1-based output line holding ``text`` (exactly once)."""
    hits = [i for i, line in enumerate(source.text.split("\n"), 1) if text in line]
    assert len(hits) == 1, (text, hits)
    return hits[0]


def test_nested_includes_resolve_against_the_root(tmp_path):
    root = tree(tmp_path, {
        "main.glsl": '#version 410\n#include "lib/a.glsl"\nvoid main() {}\n',
        "lib/a.glsl": '// a\n#include "lib/deep/b.glsl"\nfloat a() { return b(); }\n',
        "lib/deep/b.glsl": "float b() { return 1.0; }\n",
    })
    src = preprocess(root, "main.glsl")
    assert src.text == "#version 410\n// a\nfloat b() { return 1.0; }\nfloat a() { return b(); }\nvoid main() {}\n"
    assert src.lines == (
        ("main.glsl", 1),
        ("lib/a.glsl", 1),
        ("lib/deep/b.glsl", 1),
        ("lib/a.glsl", 3),
        ("main.glsl", 3),
    )
    assert src.files == {(root / p).resolve() for p in ("main.glsl", "lib/a.glsl", "lib/deep/b.glsl")}
    assert all(p.is_absolute() for p in src.files)


def test_include_guard_expands_a_file_once(tmp_path):
    root = tree(tmp_path, {
        "main.glsl": '#version 410\n#include "lib/a.glsl"\n#include "lib/b.glsl"\n#include "lib/common.glsl"\nvoid main() {}\n',
        "lib/a.glsl": '#include "lib/common.glsl"\nfloat a;\n',
        "lib/b.glsl": '#pragma once\n#include "lib/./common.glsl"\nfloat b;\n',
        "lib/common.glsl": "float common_value;\n",
    })
    src = preprocess(root, "main.glsl")
    assert src.text.count("float common_value;") == 1
    assert line_of(src, "common_value") < line_of(src, "float a;") < line_of(src, "float b;")
    assert "#pragma once" not in src.text
    assert len(src.text.split("\n")) - 1 == len(src.lines)


def test_include_cycle_names_the_chain(tmp_path):
    root = tree(tmp_path, {
        "a.glsl": '#version 410\n#include "lib/b.glsl"\nvoid main() {}\n',
        "lib/b.glsl": '// b\n\n#include "a.glsl"\n',
    })
    with pytest.raises(ShaderError) as info:
        preprocess(root, "a.glsl")
    assert str(info.value) == "shaders/lib/b.glsl:3: include cycle: a.glsl -> lib/b.glsl -> a.glsl"
    assert info.value.locations == [("lib/b.glsl", 3)]
    assert isinstance(info.value, WorkFailed)


def test_self_include_is_a_cycle(tmp_path):
    root = tree(tmp_path, {"a.glsl": '#version 410\n#include "lib/x.glsl"\n', "lib/x.glsl": '#include "lib/x.glsl"\n'})
    with pytest.raises(ShaderError, match=r"^shaders/lib/x\.glsl:1: include cycle: a\.glsl -> lib/x\.glsl -> lib/x\.glsl$"):
        preprocess(root, "a.glsl")


def test_missing_include_names_the_including_file_and_line(tmp_path):
    root = tree(tmp_path, {"main.glsl": '#version 410\n#include "lib/a.glsl"\n', "lib/a.glsl": '\n\n#include "lib/nope.glsl"\n'})
    with pytest.raises(ShaderError, match=r'^shaders/lib/a\.glsl:3: cannot include "lib/nope\.glsl"') as info:
        preprocess(root, "main.glsl")
    assert info.value.locations == [("lib/a.glsl", 3)]
    assert (root / "lib/nope.glsl").resolve() in info.value.files  # so a reloader watches for it


@pytest.mark.parametrize("line, problem", [
    ("#include lib/a.glsl", "malformed #include"),
    ('#include "../outside.glsl"', "must stay inside"),
    ('#include "lib/v.glsl"', "#version belongs in the main shader file"),
])
def test_bad_includes(tmp_path, line, problem):
    root = tree(tmp_path, {"main.glsl": f"#version 410\n{line}\n", "lib/v.glsl": "#version 410\n", "../outside.glsl": ""})
    with pytest.raises(ShaderError, match=problem):
        preprocess(root, "main.glsl")


def test_includes_in_comments_are_ignored(tmp_path):
    root = tree(tmp_path, {"main.glsl": '#version 410\n/* a block\n#include "lib/nope.glsl"\n*/\n// #include "lib/nope.glsl"\nvoid main() {}\n'})
    assert "void main" in preprocess(root, "main.glsl").text


def test_defines_follow_version_and_map_to_it(tmp_path):
    root = tree(tmp_path, {"main.glsl": "// header\n\n#version 410 core\n#extension GL_ARB_shading_language_420pack : enable\nvoid main() {}\n"})
    src = preprocess(root, "main.glsl", {"GLINTS": True, "OFF": False, "COUNT": 8, "SCALE": 0.25, "NAME": "vec3(1.0)", "FLAG": None})
    out = src.text.split("\n")
    assert out[:9] == [
        "// header",
        "",
        "#version 410 core",
        "#define GLINTS 1",
        "#define OFF 0",
        "#define COUNT 8",
        "#define SCALE 0.25",
        "#define NAME vec3(1.0)",
        "#define FLAG",
    ]
    assert out[9].startswith("#extension")
    assert src.lines[3:9] == (("main.glsl", 3),) * 6
    assert src.locate(10) == ("main.glsl", 4)


def test_leading_blank_lines_are_dropped_but_mapped(tmp_path):
    # moderngl strip()s sources, so a blank first line would shift every driver line number
    root = tree(tmp_path, {"main.glsl": "\n\n#version 410\nvoid main() {}\n"})
    src = preprocess(root, "main.glsl")
    assert src.text.startswith("#version 410\n")
    assert src.lines == (("main.glsl", 3), ("main.glsl", 4))


def test_crlf_sources_keep_their_line_numbers(tmp_path):
    root = tmp_path / "shaders"
    root.mkdir()
    (root / "main.glsl").write_bytes(b'#version 410\r\n#include "lib.glsl"\r\nvoid main() {}\r\n')
    (root / "lib.glsl").write_bytes(b"float a;\r\nfloat b;\r\n")
    src = preprocess(root, "main.glsl")
    assert "\r" not in src.text
    assert src.lines == (("main.glsl", 1), ("lib.glsl", 1), ("lib.glsl", 2), ("main.glsl", 3))


@pytest.mark.parametrize("name", ["1ABC", "A-B", "", "GL_THING", "A B"])
def test_bad_define_names_are_bad_input(tmp_path, name):
    root = tree(tmp_path, {"main.glsl": "#version 410\n"})
    with pytest.raises(BadInput, match="define"):
        preprocess(root, "main.glsl", {name: 1})


def test_bad_define_values_are_bad_input(tmp_path):
    root = tree(tmp_path, {"main.glsl": "#version 410\n"})
    for value in ("1\n#define X", float("nan"), [1]):
        with pytest.raises(BadInput, match="define A"):
            preprocess(root, "main.glsl", {"A": value})


def test_missing_main_file_is_bad_input(tmp_path):
    root = tree(tmp_path, {})
    with pytest.raises(BadInput, match=r"shaders/nope\.glsl"):
        preprocess(root, "nope.glsl")


def test_main_file_must_start_with_version(tmp_path):
    root = tree(tmp_path, {"main.glsl": "/* comment */\nprecision highp float;\n#version 410\n", "empty.glsl": "// only a comment\n"})
    with pytest.raises(ShaderError, match=r"^shaders/main\.glsl:2: expected #version"):
        preprocess(root, "main.glsl")
    with pytest.raises(ShaderError, match=r"^shaders/empty\.glsl:1: no #version"):
        preprocess(root, "empty.glsl")


def test_locate_clamps_into_range(tmp_path):
    root = tree(tmp_path, {"main.glsl": '#version 410\n#include "lib.glsl"\n', "lib.glsl": "float a;\nfloat b;\n"})
    src = preprocess(root, "main.glsl")
    assert src.locate(0) == ("main.glsl", 1)
    assert src.locate(-5) == ("main.glsl", 1)
    assert src.locate(3) == ("lib.glsl", 2)
    assert src.locate(99) == ("lib.glsl", 2)
    assert src.where(2) == "shaders/lib.glsl:1"


# -- log rewriting ------------------------------------------------------------

@pytest.fixture
def flattened(tmp_path) -> Source:
    root = tree(tmp_path, {
        "main.frag": '#version 410\n#include "lib/noise.glsl"\nout vec4 colour;\nvoid main() {\n    colour = vec4(noise(x));\n}\n',
        "lib/noise.glsl": "// noise\nfloat noise(float v) {\n    return fract(sin(v) * y);\n}\n",
    })
    return preprocess(root, "main.frag", {"GLINTS": 1})
    # output lines: 1 #version, 2 #define, 3-6 lib/noise.glsl 1-4, 7 out, 8 main, 9 colour =, 10 }


def test_rewrite_mesa_log(flattened):
    log = (
        "0:5(23): error: `y' undeclared\n"
        "0:5(12): error: operands to arithmetic operators must be numeric\n"
        "0:9(23): error: `x' undeclared\n"
        "0:1(10): preprocessor error: syntax error\n"
        "0:7(1): warning: unused\n"
        "error: some linker thing\n"
    )
    assert rewrite_log(log, flattened).split("\n") == [
        "shaders/lib/noise.glsl:3: error: `y' undeclared",
        "shaders/lib/noise.glsl:3: error: operands to arithmetic operators must be numeric",
        "shaders/main.frag:5: error: `x' undeclared",
        "shaders/main.frag:1: error: syntax error",
        "shaders/main.frag:3: warning: unused",
        "error: some linker thing",
    ]
    assert locations_in(log, flattened) == [("lib/noise.glsl", 3), ("main.frag", 5), ("main.frag", 1), ("main.frag", 3)]
    assert rewrite_log("0:9(23): error: `x' undeclared", flattened, "fragment") == "shaders/main.frag:5: error: `x' undeclared (fragment shader)"


def test_rewrite_nvidia_log(flattened):
    # as NVIDIA's driver (GLSL compiler of the 5xx series) reports it
    log = (
        "0(5) : error C1503: undefined variable \"y\"\n"
        "0(9) : error C1008: undefined variable \"x\"\n"
        "0(7) : warning C7533: global variable gl_FragColor is deprecated after version 120\n"
    )
    assert rewrite_log(log, flattened).split("\n") == [
        'shaders/lib/noise.glsl:3: error: C1503: undefined variable "y"',
        'shaders/main.frag:5: error: C1008: undefined variable "x"',
        "shaders/main.frag:3: warning: C7533: global variable gl_FragColor is deprecated after version 120",
    ]
    assert locations_in(log, flattened) == [("lib/noise.glsl", 3), ("main.frag", 5), ("main.frag", 3)]


def test_rewrite_glslang_log(flattened):
    log = "ERROR: 0:5: 'y' : undeclared identifier\nERROR: 1 compilation errors.  No code generated.\n"
    assert rewrite_log(log, flattened).split("\n") == [
        "shaders/lib/noise.glsl:3: error: 'y' : undeclared identifier",
        "ERROR: 1 compilation errors.  No code generated.",
    ]


def test_include_macro_names_the_file_from_a_define(tmp_path):
    from glintview.glsl.preprocess import preprocess

    (tmp_path / "glints").mkdir()
    (tmp_path / "glints" / "a.glsl").write_text("float method_a() { return 1.0; }\n")
    (tmp_path / "main.frag").write_text("#version 410 core\n#include METHOD\nvoid main() {}\n")
    src = preprocess(tmp_path, "main.frag", {"METHOD": '"glints/a.glsl"', "N": 3})
    assert "method_a" in src.text
    assert "#define N 3" in src.text
    assert "METHOD" not in src.text  # an include macro is consumed, not emitted
    assert src.locate(src.text.split("\n").index("float method_a() { return 1.0; }") + 1) == ("glints/a.glsl", 1)


def test_include_of_an_unknown_macro_is_an_error(tmp_path):
    import pytest

    from glintview.glsl.errors import ShaderError
    from glintview.glsl.preprocess import preprocess

    (tmp_path / "main.frag").write_text("#version 410 core\n#include METHOD\n")
    with pytest.raises(ShaderError, match="main.frag:2.*METHOD"):
        preprocess(tmp_path, "main.frag")
