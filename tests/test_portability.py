"""tools/portability.py (make test-portable): its spreads, its use of the chapter tests' checker, and
the configurations it sets (never OpenBLAS's kernel choice)."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def port():
    spec = importlib.util.spec_from_file_location("_portability", ROOT / "tools" / "portability.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_spread_is_elementwise_over_configurations(port):
    s = port.spread({"a": [1.0, 10.0], "b": [1.5, 10.0], "c": [0.5, 10.25]})
    assert s["max_abs_spread"] == pytest.approx(1.0)            # 1.5 - 0.5 in the first entry
    assert s["max_rel_spread"] == pytest.approx(1.0 / 1.5)      # against the largest |value| there
    assert port.spread({"a": 3.0, "b": 3.0}) == {"max_abs_spread": 0.0, "max_rel_spread": 0.0}
    assert port.spread({"a": "cold start", "b": "cold start"})["all_equal"] is True
    differs = port.spread({"a": "cold start", "b": "stored"})
    assert differs["all_equal"] is False and differs["max_abs_spread"] is None
    # one configuration (or one that ran) gives no spread at all, not a spread of 0
    assert port.spread({"a": 1.0, "b": None})["max_abs_spread"] is None


def test_check_all_uses_the_chapter_tests_checker(port):
    chk = port._checker()
    expected = {"gap": {"max": 1e-6}, "n": {"equals": 3}, "x": {"value": 2.0, "rtol": 1e-3}}
    assert port.check_all(chk, {"gap": 1e-7, "n": 3, "x": 2.001}, expected) == []
    fails = port.check_all(chk, {"gap": 2e-6, "n": 3, "x": 2.1, "extra": 1}, expected)
    assert len(fails) == 3
    assert any("gap" in f and "exceeds bound" in f for f in fails)
    assert any("x" in f for f in fails) and any("without an expected value" in f for f in fails)
    assert port.check_all(chk, {"n": 3, "x": 2.0}, expected), "an absent key must fail"


def test_configurations_leave_openblas_kernels_alone(port):
    configs = port.configurations()
    assert {"simd-baseline", "blas-1-thread", "guess-perturbed", "guess-perturbed-2"} <= set(configs)
    for c in configs.values():
        assert not set(c["env"]) & set(port.MACHINE_VARS)
    assert configs["simd-baseline"]["env"]["NPY_DISABLE_CPU_FEATURES"] == " ".join(port.simd_groups())
    assert configs["blas-1-thread"]["env"]["OPENBLAS_NUM_THREADS"] == "1"
    assert configs["guess-perturbed"]["env"]["ROLLINGROBOTS_PERTURB_GUESS"] == "1e-12"
    assert configs["guess-perturbed-2"]["env"]["ROLLINGROBOTS_PERTURB_GUESS"] == "3e-12"


def test_make_test_runs_the_unit_suite_under_a_second_configuration():
    make = (ROOT / "Makefile").read_text()
    test_recipe = make.split("\ntest:", 1)[1].split("\n\n", 1)[0]
    assert "unit REQUIRE_FULL=1 SECOND_CONFIG=1" in test_recipe
    unit_recipe = make.split("\nunit:", 1)[1].split("\n\n", 1)[0]
    assert unit_recipe.split("\n", 2)[1].lstrip().startswith("$(SIMD_OFF) ")
    assert "NPY_DISABLE_CPU_FEATURES" in make.split("\nSIMD_OFF =", 1)[1].split("\n", 1)[0]
    assert "OPENBLAS_CORETYPE=" not in make and "unset OPENBLAS" not in make


def test_merge_replaces_only_the_rerun_chapters_and_their_failures(port, tmp_path):
    import json

    a = {"configurations": {"x": {}}, "chapters": {"ch1": {"keys": {"k": 1}}, "ch2": {"keys": {"k": 2}}},
         "last_run": {"chapters": ["ch1", "ch2"], "configurations": ["x"], "wall_seconds": 1.0,
                      "failures": ["x ch1: k bad", "x ch2: k bad"]}}
    b = {"configurations": {"x": {}}, "chapters": {"ch2": {"keys": {"k": 3}}},
         "last_run": {"chapters": ["ch2"], "configurations": ["x"], "wall_seconds": 2.0, "failures": []}}
    out, src = tmp_path / "out.json", tmp_path / "src.json"
    out.write_text(json.dumps(a))
    src.write_text(json.dumps(b))
    assert port.merge(src, out) == 1                      # ch1's failure remains
    m = json.loads(out.read_text())
    assert m["chapters"] == {"ch1": {"keys": {"k": 1}}, "ch2": {"keys": {"k": 3}}}
    assert m["last_run"]["failures"] == ["x ch1: k bad"]
    assert m["last_run"]["merged"][0]["chapters"] == ["ch2"]
