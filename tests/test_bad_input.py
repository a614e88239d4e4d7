"""The corpus of bad input (issue 14): tests/bad_input/cases.toml, each case run as a user would type it.

Every case exits 2 with one ``glintview: error:`` message naming the file or option and the key or line
and what was expected; no traceback; the output folder is left as it was. All cases run through
glintview's command line in one child process (one interpreter start for the whole corpus).
"""

import json
import shutil
import subprocess
import sys
import tomllib

import pytest

from conftest import REPO

CORPUS = REPO / "tests" / "bad_input"
CASES = tomllib.loads((CORPUS / "cases.toml").read_text())["case"]
OLD = b"the user's existing output\n"

CHILD = r"""
import contextlib, io, json, os, sys, traceback
from glintview import cli
cases, outdir = json.load(open(sys.argv[1])), sys.argv[2]
def state():
    return {n: open(os.path.join(outdir, n), "rb").read() if os.path.isfile(os.path.join(outdir, n)) else None
            for n in sorted(os.listdir(outdir))}
results = {}
for c in cases:
    before = state()
    err, out = io.StringIO(), io.StringIO()
    tb = ""
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = cli.main(c["argv"])
        except SystemExit as e:
            rc = e.code if isinstance(e.code, int) else 2
        except BaseException:
            rc, tb = None, traceback.format_exc()
    after = state()
    results[c["name"]] = {"rc": rc, "stderr": err.getvalue(), "stdout": out.getvalue(), "traceback": tb,
                          "changed": sorted(k for k in set(before) | set(after) if before.get(k, 0) != after.get(k, 0))}
json.dump(results, open(sys.argv[3], "w"))
"""


def write_generated(corpus, outside):
    """The mesh cases that are not committed text: binary files, and a symlink leading out of the corpus."""
    import io
    import os

    import numpy as np
    import trimesh

    tri = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], process=False)
    glb = tri.export(file_type="glb")
    (corpus / "mesh-corrupt.glb").write_bytes(b"glTF" + bytes(np.random.default_rng(13).integers(0, 256, 60, dtype=np.uint8)))
    (corpus / "mesh-truncated.glb").write_bytes(glb[:len(glb) // 2])
    # a binary PLY whose header promises more data than follows
    ply = tri.export(file_type="ply", encoding="binary")
    (corpus / "mesh-corrupt.ply").write_bytes(ply[:ply.index(b"end_header") + 11 + 5])
    # a glTF whose buffer is a symlink to a file outside its folder
    files = tri.export(file_type="gltf")
    buffer_name = next(k for k in files if k.endswith(".bin"))
    text = files["model.gltf"].decode().replace(buffer_name, "link.bin")
    (corpus / "gltf-symlink-out.gltf").write_text(text)
    (outside / "secret.bin").write_bytes(files[buffer_name])
    os.symlink(outside / "secret.bin", corpus / "link.bin")
    assert trimesh.load(io.BytesIO(glb), file_type="glb", force="scene").geometry  # the source is good


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad_input")
    corpus = tmp / "corpus"
    shutil.copytree(CORPUS, corpus)
    (corpus / "folder.toml").mkdir()  # a scene path that is a folder
    (tmp / "outside").mkdir()
    write_generated(corpus, tmp / "outside")
    outdir = tmp / "out"
    outdir.mkdir()
    (outdir / "out.png").write_bytes(OLD)
    subst = {"{dir}": str(corpus), "{out}": str(outdir / "out.png"), "{outdir}": str(outdir)}

    def arg(a):
        for k, v in subst.items():
            a = a.replace(k, v)
        return a

    spec = tmp / "cases.json"
    spec.write_text(json.dumps([{"name": c["name"], "argv": [arg(a) for a in c["args"]]} for c in CASES]))
    res = tmp / "results.json"
    env = {k: v for k, v in __import__("os").environ.items() if k != "DISPLAY"}  # the viewer must fail before a window
    r = subprocess.run([sys.executable, "-c", CHILD, str(spec), str(outdir), str(res)], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(res.read_text())


def test_the_corpus_is_large_and_every_file_is_used():
    assert len(CASES) >= 40
    assert len({c["name"] for c in CASES}) == len(CASES)
    # a case names its files in its arguments, or (a companion it reads, such as an MTL) in `uses`;
    # a scene file names its mesh file in [geometry] file
    named = " ".join(" ".join(c["args"]) + " " + " ".join(f"{{dir}}/{u}" for u in c.get("uses", ())) for c in CASES)
    named += " ".join(f"{{dir}}/{tomllib.loads(p.read_text()).get('geometry', {}).get('file', '')}"
                      for p in CORPUS.glob("geometry-*.toml"))
    unused = [p.name for p in CORPUS.iterdir() if p.name != "cases.toml" and f"{{dir}}/{p.name}" not in named]
    assert unused == []


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_bad_input_exits_2_with_one_clear_message(results, case):
    r = results[case["name"]]
    assert not r["traceback"], r["traceback"]
    assert r["rc"] == 2, r
    lines = [x for x in r["stderr"].splitlines() if x.strip()]
    assert "Traceback" not in r["stderr"]
    assert [x for x in lines if x.startswith("glintview: error:")] == lines[-1:] and len(lines) == 1, lines
    for needle in case["expect"]:
        assert needle in lines[0], (needle, lines[0])
    assert r["changed"] == [], f"the output folder changed: {r['changed']}"
