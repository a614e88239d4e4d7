"""Methods are files: discovery, their @param declarations, and errors in them."""

import pytest

from glintview import methods, paths
from glintview.errors import BadInput
from glintview.params import Param, Registry
from glintview.registry import catalog


def test_shipped_methods_are_discovered_with_their_switches():
    cat = catalog(paths.shaders_root())
    assert {"zk16", "smooth", "naive"} <= set(cat.methods)
    zk = cat.methods["zk16"]
    assert zk.doc.startswith("Zirr & Kaplanyan")
    keys = {p.key for p in zk.params}
    assert {"material.zk16.swizzle", "material.zk16.hv_jitter", "material.zk16.coverage"} <= keys
    assert cat.registry["material.zk16.hv_scale"].scale == "log"
    assert cat.registry["material.method"].default == "fpp"
    assert {"material.fpp.layout", "material.fpp.level_bias"} <= {p.key for p in cat.methods["fpp"].params}


def test_a_new_file_is_a_new_method(tmp_path):
    (tmp_path / "glints").mkdir()
    (tmp_path / "glints" / "mine.glsl").write_text(
        '// @method My prototype\n// @param sharpness float 2.0 range=0:8 "how sharp"\n'
        '// @param mode choice a choices=a|b "which mode"\n')
    cat = catalog(tmp_path)
    assert cat.method_names == ["mine"]
    p = cat.registry["material.mine.sharpness"]
    assert (p.default, p.lo, p.hi, p.uniform) == (2.0, 0.0, 8.0, "p_sharpness")
    assert cat.registry["material.mine.mode"].uniform_value("b") == 1


@pytest.mark.parametrize("line,needle", [
    ('// @param x float "doc"', "expected NAME KIND DEFAULT"),
    ('// @param x float one "doc"', "not a float"),
    ('// @param x float 1 range=2 "doc"', "range must read LO:HI"),
    ('// @param x float 1 colour=red "doc"', "unknown option"),
    ('// @param x float 9 range=0:1 "doc"', "invalid declaration"),
])
def test_bad_declarations_name_file_and_line(tmp_path, line, needle):
    f = tmp_path / "m.glsl"
    f.write_text("// @method m\n" + line + "\n")
    with pytest.raises(BadInput) as e:
        methods.parse_method(f)
    assert f"{f}:2" in str(e.value) and needle in str(e.value)


def test_param_parsing_and_ranges():
    p = Param("material.roughness", "vec2", 0.3, "alpha_g", lo=0.01, hi=1.0)
    assert p.default == (0.3, 0.3) and p.parse([0.2, 0.5], "t") == (0.2, 0.5)
    for bad in ("rough", [0.1], [0.1, 2.0], True, float("nan")):
        with pytest.raises(BadInput, match="material.roughness"):
            p.parse(bad, "t")
    reg = Registry([p, Param("light.type", "choice", "point", "t", choices=("directional", "point"))])
    assert reg.parse_assignment("material.roughness=[0.2, 0.1]") == ("material.roughness", (0.2, 0.1))
    assert reg.parse_assignment("light.type=directional") == ("light.type", "directional")
    with pytest.raises(BadInput, match="expected KEY=VALUE"):
        reg.parse_assignment("material.roughness")
    with pytest.raises(BadInput, match="did you mean material.roughness"):
        reg.parse_assignment("roughness=0.2")


def test_define_switches_make_program_variants():
    from glintview.programs import all_programs, method_define

    cat = catalog(paths.shaders_root())
    cov = cat.registry["material.zk16.coverage"]
    assert cov.define == "P_COVERAGE" and cov.uniform is None
    values = cat.registry.defaults().replace({"material.zk16.coverage": "points"})
    assert method_define(cat, "zk16", values)["P_COVERAGE"] == 2
    assert method_define(cat, "zk16")["P_COVERAGE"] == 1  # the default, count
    shade = [s.defines.get("P_COVERAGE") for s in all_programs(cat) if s.fragment == "shade.frag"
             and "zk16" in s.defines["GLINT_METHOD"]]
    assert sorted(set(shade)) == [0, 1, 2]  # `check` compiles every variant (and the all-features one)
