"""Rulebooks other tools wrote: MATLAB's and fuzzylite's own example systems (issue 14 section 3).

Each fixture in ``tests/fixtures/foreign`` is written from its format's documentation; each must
import, validate, and evaluate to the values that documentation gives or implies.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import reference_evaluator as reference

import fuzzyc
from fuzzyc.compiler.standalone import module_source
from fuzzyc.loader import parse

FOREIGN = Path(__file__).resolve().parent / "fixtures" / "foreign"


def codes(text, format="fz"):
    return [(d.code, d.severity) for d in parse(text, format, "t." + format)[1]]


# ---- coverage over the rules -----------------------------------------------------------
def test_tipper_validates_and_matches_matlabs_documented_values():
    # food's terms are all 0 on (3, 7), but 'service is poor or food is rancid' and
    # 'service is good' fire there: MATLAB's stock example is not refused
    rulebook, diagnostics = parse((FOREIGN / "tipper.fis").read_text(), "fis", "tipper.fis")
    assert diagnostics == []
    kernel = fuzzyc.compile(rulebook)
    # evalfis(readfis("tipper"), [2 1; 4 5; 7 8]) in MATLAB's evalfis documentation
    np.testing.assert_allclose(kernel(np.array([[2.0, 1], [4, 5], [7, 8]])), [7.0169, 14.4585, 20.3414], atol=1e-4)


BOX = "input d [0, 10]\n    near: triangle(0, 0, 3)\n    far: triangle(7, 10, 10)\n"
OTHER = "input e [0, 1]\n    lo: triangle(0, 0, 1)\n    hi: triangle(0, 1, 1)\n"
OUT = "output r [0, 1]\n    low: triangle(0, 0, 1)\n    high: triangle(0, 1, 1)\n"


@pytest.mark.parametrize(
    "rules",
    [
        "if d is near or e is lo then r is low\nif d is far or e is hi then r is high\n",  # OR with another input
        "if d is near then r is low\nif d is far then r is high\nif e is lo then r is low\n",  # a rule on e alone
        "if d is near then r is low\nif d is not near then r is high\n",  # NOT covers the rest
        "if d is near then r is low\nif not (d is near or e is hi) then r is high\nif e is hi then r is high\n",
    ],
)
def test_a_gap_other_rules_cover_is_no_gap(rules):
    found = codes("rulebook t\n" + BOX + OTHER + OUT + rules)
    assert not {("coverage-gap", "warning"), ("uncovered-no-default", "error")} & set(found)


@pytest.mark.parametrize(
    "rules, where",
    [
        ("if d is near and e is lo then r is low\nif d is far then r is high\n", "d in [3, 7]"),
        # 'not d is near' is 0 only where near is 1: at d = 0
        ("if d is not near and e is lo then r is low\nif d is near and d is far then r is high\n", "d = 0"),
        # 'e is lo and e is hi' cannot both be 1 but both are above 0 inside (0, 1): covered
        ("if d is near then r is low\nif d is far or (e is lo and e is hi) then r is high\n", None),
        ("if d is near then r is low\nif d is far then r is high weight 0\nif e is hi then r is high weight 0\n", None),
    ],
)
def test_gaps_no_rule_can_fire_in_are_found_exactly(rules, where):
    diagnostics = parse("rulebook t\n" + BOX + OTHER + OUT + rules, "fz", "t.fz")[1]
    found = [d for d in diagnostics if d.code in ("coverage-gap", "uncovered-no-default")]
    if where is None:
        # weight 0 fires nothing: d in (3, 10] is uncovered
        assert found == [] or all("d in [3, 10]" in d.message for d in found)
        return
    assert [d.code for d in found] == ["uncovered-no-default", "coverage-gap"]
    assert all(where in d.message for d in found)


def test_a_gap_in_the_terms_stays_a_one_point_gap():
    text = "rulebook t\ninput d [0, 10]\n    a: triangle(0, 0, 5)\n    b: triangle(5, 10, 10)\n" + OUT
    diagnostics = parse(text + "if d is a then r is low\nif d is b then r is high\n", "fz", "t.fz")[1]
    assert [d.message for d in diagnostics if d.code == "coverage-gap"] == [
        "every term of 'd' is 0 at d = 5: no rule can fire there"
    ]


def test_a_region_no_rule_reads_is_uncovered_even_where_terms_are_not_zero():
    text = "rulebook t\n" + BOX.replace("triangle(0, 0, 3)", "triangle(0, 0, 8)") + OUT + "if d is near then r is low\n"
    messages = [d.message for d in parse(text, "fz", "t.fz")[1] if d.code == "uncovered-no-default"]
    assert messages == ["at d in [8, 10] no rule fires, and output 'r' has no default"]


def test_gaussian2_with_c1_above_c2_is_accepted_and_never_full():
    text = "rulebook t\ninput d [0, 10]\n    a: gaussian2(1, 6, 1, 4)\n    b: trapezoid(0, 0, 10, 10)\n" + OUT
    diagnostics = parse(text + "if d is a then r is low\nif d is b then r is high\n", "fz", "t.fz")[1]
    assert [(d.code, d.message) for d in diagnostics] == [
        ("never-full", "term 'a' of 'd' never reaches membership 1 inside [0, 10]")
    ]


# ---- no output can be produced --------------------------------------------------------
def test_a_rulebook_cut_before_its_rules_is_one_error():
    text = (Path(__file__).resolve().parents[1] / "rulebooks" / "paper.yaml").read_text()
    # the case: cut at 55 % of the file as it was, variables intact and the table gone
    # (the file has grown expect lines since, so cut where its rules begin)
    cut = text[: text.index("\nrules:") + 1]
    assert "VP:" in cut
    diagnostics = parse(cut, "yaml", "paper.yaml")[1]
    assert [(d.code, d.severity) for d in diagnostics] == [("no-rules", "error")]
    assert "no rule concludes any output" in diagnostics[0].message


def test_an_expression_output_is_an_output_produced():
    text = "rulebook t\n" + OTHER + "output r = 2 * e\n"
    assert ("no-rules", "error") not in codes(text)


# ---- where no rule fires ----------------------------------------------------------------
NAN_RULEBOOK = (
    "rulebook n\n"
    + BOX
    + OUT.replace("[0, 1]", "[0, 1] default nan")
    + ("if d is near then r is low\nif d is far then r is high\n")
)


def test_default_nan_reads_writes_and_validates():
    rulebook = fuzzyc.loads(NAN_RULEBOOK)
    assert math.isnan(rulebook.outputs[0].default)
    assert "output r [0, 1] default nan" in fuzzyc.dumps(rulebook)
    yaml_text = fuzzyc.dumps(rulebook, "yaml")
    assert "default: nan" in yaml_text
    assert fuzzyc.loads(yaml_text, "yaml") == rulebook == fuzzyc.loads(fuzzyc.dumps(rulebook))
    assert [d for d in parse(NAN_RULEBOOK)[1] if d.severity == "error"] == []


def test_a_default_word_other_than_nan_is_an_error():
    diagnostics = parse(NAN_RULEBOOK.replace("default nan", "default none"))[1]
    assert [(d.code, d.line, d.column) for d in diagnostics if d.code == "bad-structure"] == [("bad-structure", 5, 25)]


@pytest.mark.parametrize(
    "backend, defuzz, jit",
    [("numpy", "matlab", True), ("numpy", "matlab", False), ("numpy", "exact", None), ("torch", "matlab", None)]
    + [("torch", "exact", None)],
)
def test_every_backend_returns_nan_where_no_rule_fires(backend, defuzz, jit):
    if backend == "torch":
        pytest.importorskip("torch")
    if jit:
        pytest.importorskip("numba")
    rulebook = fuzzyc.loads(NAN_RULEBOOK)
    kernel = fuzzyc.compile(rulebook, backend=backend, defuzz=defuzz, jit=jit)
    got = np.asarray(kernel(np.array([[1.0], [5.0], [9.0]])).tolist())
    assert math.isnan(got[1]) and not np.isnan(got[[0, 2]]).any()
    assert math.isnan(reference.evaluate(rulebook, {"d": 5.0}, defuzz)["r"])


def test_the_standalone_module_returns_nan_where_no_rule_fires():
    namespace = {}
    exec(module_source(fuzzyc.loads(NAN_RULEBOOK)), namespace)
    got = namespace["evaluate"](np.array([[1.0], [5.0]]))
    assert math.isnan(got[1]) and not math.isnan(got[0])


def test_a_fis_import_returns_the_middle_of_the_range_as_matlab_does():
    text = (FOREIGN / "tipper.fis").read_text().replace("MF2='good':'gaussmf',[1.5 5]", "MF2='good':'trimf',[4 5 6]")
    text = text.replace("MF3='excellent':'gaussmf',[1.5 10]", "MF3='excellent':'trimf',[9 10 10]")
    rulebook = fuzzyc.loads(text.replace("MF1='poor':'gaussmf',[1.5 0]", "MF1='poor':'trimf',[0 0 1]"), "fis")
    assert rulebook.outputs[0].default == 15
    # service = 3, food = 5: no rule fires; MATLAB returns the middle of [0, 30]
    assert fuzzyc.compile(rulebook)(np.array([[3.0, 5.0]]))[0] == 15


# ---- quoted names -------------------------------------------------------------------------
def test_sugeno1_with_variables_named_input_and_output():
    rulebook, diagnostics = parse((FOREIGN / "sugeno1.fis").read_text(), "fis", "sugeno1.fis")
    assert [d for d in diagnostics if d.severity == "error"] == []
    assert [v.name for v in (*rulebook.inputs, *rulebook.outputs)] == ["input", "output"]
    x = np.array([-5.0, -2.0, 0.0, 3.0, 5.0])
    # wtaver of line1 = -x - 1 and line2 = x - 1 weighted by gaussmf [4 -5] and [4 5]
    w1, w2 = np.exp(-((x + 5) ** 2) / 32), np.exp(-((x - 5) ** 2) / 32)
    expected = (w1 * (-x - 1) + w2 * (x - 1)) / (w1 + w2)
    np.testing.assert_allclose(fuzzyc.compile(rulebook)(x[:, None]), expected, rtol=1e-12)
    text = fuzzyc.dumps(rulebook)
    assert "input `input` [-5, 5]" in text and "if `input` is low then `output` is line1" in text
    for format in ("fz", "yaml", "fis"):
        assert fuzzyc.loads(fuzzyc.dumps(rulebook, format), format) == rulebook


def test_hyphenated_names_read_write_and_evaluate():
    rulebook, diagnostics = parse((FOREIGN / "food_quality.fis").read_text(), "fis", "food_quality.fis")
    assert diagnostics == []
    assert rulebook.inputs[0].name == "Food-Quality" and rulebook.outputs[0].terms[0].name == "About-Ten"
    text = fuzzyc.dumps(rulebook)
    assert "if `Food-Quality` is Bad and Service is Bad then Tip is `About-Ten`" in text
    assert fuzzyc.loads(text) == rulebook == fuzzyc.loads(fuzzyc.dumps(rulebook, "yaml"), "yaml")
    kernel = fuzzyc.compile(rulebook)
    # both bad: only About-Ten fires, fully: its centroid is 10; both good: About-Twenty at 1 and
    # About-Fifteen at 0.5, symmetric triangles 5 apart
    assert kernel(np.array([[1.0, 2.0]]))[0] == pytest.approx(10, abs=0.01)  # 101 samples: 10 is not one
    both = kernel(np.array([[9.0, 10.0]]))[0]
    assert reference.evaluate(rulebook, {"Food-Quality": 9.0, "Service": 10.0})["Tip"] == pytest.approx(both, abs=1e-9)
    assert 15 < both < 20
    namespace = {}  # names reach generated code only as data: the standalone module takes them
    exec(module_source(rulebook), namespace)
    assert namespace["evaluate"](np.array([[9.0, 10.0]]))[0] == both
    assert kernel(**{"Food-Quality": np.array([9.0]), "Service": np.array([10.0])})[0] == both


def test_quoted_names_work_wherever_a_name_does():
    text = (
        "rulebook `my-rules`\ninput `input` [0, 1]\n    `very`: triangle(0, 0, 1)\n    hi: triangle(0, 1, 1)\n"
        "input `x-y` [0, 1]\n    lo: trapezoid(0, 0, 1, 1)\n"
        "output `output` [0, 1] default 0\n    `a#b`: triangle(0, 0, 1)\n    hi: triangle(0, 1, 1)\n"
        "output total = 2 * `output`  # a comment\n"
        "if `input` is very `very` then `output` is `a#b`\n"
        "table `output`\n    rows `input`\n    columns `x-y`\n        | lo\n    hi | hi\n    `very` | -\n"
    )
    rulebook, diagnostics = parse(text)
    assert [d for d in diagnostics if d.severity == "error"] == []
    rule = rulebook.rules[0]
    assert rulebook.name == "my-rules" and rule.antecedent.hedges == ("very",) and rule.antecedent.term == "very"
    assert rulebook.outputs[1].expression.right.name == "output"
    assert rulebook.expanded_rules()[1].antecedent.items[1].variable == "x-y"
    again = fuzzyc.dumps(rulebook)
    assert fuzzyc.loads(again) == rulebook == fuzzyc.loads(fuzzyc.dumps(rulebook, "yaml"), "yaml")
    assert "`a#b`: triangle(0, 0, 1)" in again
    assert fuzzyc.compile(rulebook)(np.array([[0.0, 0.5]])).shape == (1, 2)


def test_names_no_spelling_can_hold_are_refused():
    rulebook = fuzzyc.loads((FOREIGN / "tipper.fis").read_text(), "fis")
    bad = rulebook.model_copy(update={"inputs": (rulebook.inputs[0].model_copy(update={"name": "a`b"}),)})
    assert [d.code for d in fuzzyc.check(bad) if d.code == "bad-name"] == ["bad-name"]


# ---- shapes ---------------------------------------------------------------------------------
def test_linear_s_and_z_follow_matlabs_definitions():
    from fuzzyc.compiler import membership_array as mfn
    from fuzzyc.membership import LinearS, LinearZ

    x = np.array([-np.inf, 3.0, 4.0, 4.5, 5.0, 6.0, 7.0, np.inf])
    # linsmf(x, [4 6]): 0 below 4, (x - 4) / 2 on [4, 6], 1 above; linzmf the mirror image
    np.testing.assert_array_equal(mfn.evaluate(LinearS(a=4, b=6), x), [0, 0, 0, 0.25, 0.5, 1, 1, 1])
    np.testing.assert_array_equal(mfn.evaluate(LinearZ(a=4, b=6), x), [1, 1, 1, 0.75, 0.5, 0, 0, 0])
    # a == b: crisp, 1 from a on (linsmf), 1 below a only (linzmf)
    np.testing.assert_array_equal(mfn.evaluate(LinearS(a=5, b=5), x), [0, 0, 0, 0, 1, 1, 1, 1])
    np.testing.assert_array_equal(mfn.evaluate(LinearZ(a=5, b=5), x), [1, 1, 1, 1, 0, 0, 0, 0])
    for shape in (LinearS(a=4, b=6), LinearZ(a=4, b=6), LinearS(a=5, b=5), LinearZ(a=5, b=5)):
        assert [reference.mf(shape, v) for v in x[1:-1]] == mfn.evaluate(shape, x[1:-1]).tolist()


def test_linsmf_and_linzmf_read_and_write_in_fis_and_fz():
    text = (FOREIGN / "tipper.fis").read_text()
    text = text.replace("'trapmf',[0 0 1 3]", "'linzmf',[1 3]").replace("'trapmf',[7 9 10 10]", "'linsmf',[7 9]")
    rulebook, diagnostics = parse(text, "fis", "t.fis")
    assert diagnostics == []
    assert [t.membership.type for t in rulebook.inputs[1].terms] == ["linear_z", "linear_s"]
    assert "rancid:    linear_z(1, 3)" in fuzzyc.dumps(rulebook)
    assert "MF1='rancid':'linzmf',[1 3]" in fuzzyc.dumps(rulebook, "fis")
    # the same values as the trapezoids they stand for inside the range
    np.testing.assert_allclose(
        fuzzyc.compile(rulebook)(np.array([[2.0, 1], [4, 5], [7, 8]])), [7.0169, 14.4585, 20.3414], atol=1e-4
    )
    for format in ("fz", "yaml", "fis", "fcl"):
        assert fuzzyc.loads(fuzzyc.dumps(rulebook, format), format) == rulebook, format


def test_linear_s_a_greater_than_b_is_an_order_error():
    text = "rulebook t\ninput d [0, 10]\n    a: linear_s(6, 4)\n" + OUT + "if d is a then r is low\n"
    assert ("param-order", "error") in codes(text)


def test_gauss2_with_c1_above_c2_from_a_fis_file():
    rulebook, diagnostics = parse((FOREIGN / "gauss2_below_one.fis").read_text(), "fis", "g.fis")
    assert [d.code for d in diagnostics if d.severity == "error"] == []
    assert [d.message for d in diagnostics if d.code == "never-full"] == [
        "term 'middle' of 'x' never reaches membership 1 inside [0, 10]"
    ]
    from fuzzyc.compiler import membership_array as mfn

    # gauss2mf(5, [1 6 1 4]): both halves apply, exp(-1/2) each
    assert mfn.evaluate(rulebook.inputs[0].terms[0].membership, np.array([5.0]))[0] == pytest.approx(math.exp(-1))
    for backend in ("numpy", "torch"):
        kernel = fuzzyc.compile(rulebook, backend=backend)
        got = np.asarray(kernel(np.array([[5.0], [0.0]])).tolist()).ravel()
        want = [reference.evaluate(rulebook, {"x": v})["y"] for v in (5.0, 0.0)]
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_a_ramp_fll_imports_in_both_directions_and_writes_back():
    rulebook, diagnostics = parse((FOREIGN / "ramp.fll").read_text(), "fll", "ramp.fll")
    assert diagnostics == []
    low, high = rulebook.inputs[0].terms
    assert (low.membership.type, low.membership.params()) == ("linear_z", (0.2, 0.6))  # Ramp 0.6 0.2 falls
    assert (high.membership.type, high.membership.params()) == ("linear_s", (0.4, 0.8))
    text = fuzzyc.dumps(rulebook, "fll")
    assert "term: LOW Ramp 0.6 0.2" in text and "term: HIGH Ramp 0.4 0.8" in text
    assert fuzzyc.loads(text, "fll") == rulebook
    # level 0.1: only LOW fires, fully: valve is OPEN, the ramp from 0.5 to 1, centroid 0.5 + 2/3 * 0.5
    kernel = fuzzyc.compile(rulebook, defuzz="exact")
    assert kernel(np.array([[0.1]]))[0] == pytest.approx(5 / 6, abs=1e-12)
    assert kernel(np.array([[0.5]]))[0] == pytest.approx(0.5, abs=1e-12)  # both at 0.25: symmetric
    assert fuzzyc.compile(rulebook)(np.array([[0.1]]))[0] == pytest.approx(5 / 6, abs=0.005)  # 101 samples


def test_a_ramp_without_slope_and_a_step_to_fll_are_refused():
    text = (FOREIGN / "ramp.fll").read_text().replace("HIGH Ramp 0.400 0.800", "HIGH Ramp 0.400 0.400")
    diagnostics = parse(text, "fll", "ramp.fll")[1]
    assert [(d.code, d.line) for d in diagnostics if d.severity == "error"] == [("bad-parameters", 8)]
    assert "has no slope" in diagnostics[0].message
    step = fuzzyc.loads(NAN_RULEBOOK.replace("triangle(0, 0, 3)", "linear_z(3, 3)"))
    from fuzzyc.interop import LossyConversion, convert

    with pytest.raises(LossyConversion, match=r"a step \(a == b\)"):
        convert(step, "fll")


# ---- fuzzylite's FCL ------------------------------------------------------------------------
def test_an_fcl_fuzzylite_wrote_imports_like_its_fll():
    fll = fuzzyc.load(FOREIGN / "obstacle_avoidance.fll")
    rulebook, diagnostics = parse((FOREIGN / "obstacle_avoidance.fcl").read_text(), "fcl", "o.fcl")
    assert diagnostics == []
    assert rulebook == fll
    assert math.isnan(rulebook.outputs[0].default) and rulebook.operators.implication == "prod"
    # obstacle 0.25: max(0.75 y, 0.25 (1 - y)), centroid by hand 0.2526042 / 0.40625
    kernel = fuzzyc.compile(rulebook, defuzz="exact")
    assert kernel(np.array([[0.25]]))[0] == pytest.approx(0.2526041666666667 / 0.40625, abs=1e-12)
    assert fuzzyc.loads(fuzzyc.dumps(rulebook, "fcl"), "fcl") == rulebook


def test_a_sugeno_fcl_fuzzylite_wrote_imports_like_its_fll():
    fll = fuzzyc.load(FOREIGN / "simple_dimmer.fll")
    rulebook, diagnostics = parse((FOREIGN / "simple_dimmer.fcl").read_text(), "fcl", "d.fcl")
    assert [d.code for d in diagnostics] == ["coverage-gap"]  # its triangles are 0 at 0 and at 1
    assert rulebook == fll and rulebook.system == "sugeno"
    # 0.4: DARK 0.4 (HIGH 0.75) and MEDIUM 0.6 (0.5) -> 0.6; 0: no rule fires -> fuzzylite's NaN
    got = fuzzyc.compile(rulebook)(np.array([[0.4], [0.0]]))
    assert got[0] == pytest.approx(0.6, abs=1e-12) and math.isnan(got[1])


def test_fuzzylite_fcl_extras_are_read():
    text = (FOREIGN / "obstacle_avoidance.fcl").read_text()
    text = text.replace("DEFAULT := nan;", "DEFAULT := nan | NC;\n  LOCK : RANGE;").replace(
        "  RULE 2 : if obstacle is right then mSteer is left",
        "  RULE 2 : if obstacle is right then mSteer is left with 0.5",
    )
    rulebook, diagnostics = parse(text, "fcl", "o.fcl")
    assert [d.code for d in diagnostics if d.severity == "error"] == []
    assert sorted(d.code for d in diagnostics) == ["lossy", "lossy"]
    assert rulebook.rules[1].weight == 0.5


# ---- what stays unsupported says what and why --------------------------------------------------
def test_fuzzylite_norms_are_named_in_the_users_words():
    text = (FOREIGN / "obstacle_avoidance.fcl").read_text().replace("ACT : PROD;", "ACT : EPROD;")
    (message,) = [d.message for d in parse(text, "fcl", "o.fcl")[1] if d.severity == "error"]
    assert message == "'EPROD' (fuzzylite: Einstein product) is not an ACT (implication) operator fuzzyc has"
    assert "and_" not in message


def test_a_hedge_or_not_in_a_conclusion_says_so():
    text = "rulebook t\n" + BOX + OUT + "if d is near then r is extremely low\nif d is far then r is not high\n"
    diagnostics = [d for d in parse(text, "fz", "t.fz")[1] if d.code == "syntax"]
    assert [(d.line, d.column) for d in diagnostics] == [(8, 24), (9, 23)]
    assert diagnostics[0].message == (
        "hedges are not allowed in a conclusion ('is extremely low'): they modify conditions only"
    )
    assert diagnostics[0].hint == "write 'is low', or add a term shaped like 'extremely low' and conclude that"
    assert diagnostics[1].message.startswith("a conclusion cannot be negated ('is not high')")
    yaml_text = fuzzyc.dumps(fuzzyc.loads(NAN_RULEBOOK), "yaml")
    yaml_text = yaml_text.replace('"if d is near then r is low"', '"if d is near then r is very low"')
    yaml_text = yaml_text.replace('  - "if d is far then r is high"\n', "")
    # the one rule did not parse: that is the error, not also 'no-rules'
    (found,) = [d for d in parse(yaml_text, "yaml", "t.yaml")[1] if d.severity == "error"]
    assert found.code == "syntax" and found.message.startswith("hedges are not allowed in a conclusion")


# ---- names a target format cannot hold ----------------------------------------------------------
@pytest.mark.parametrize(
    "format, name, why",
    [
        ("fis", "it's", "a ' ends a name there"),
        ("fll", "Food-Quality", "fuzzylite names hold letters"),
        ("fll", "with", "a word of fuzzylite's rules"),
        ("fcl", "Food-Quality", "FCL names are identifiers"),
        ("fcl", "range", "a keyword of FCL"),
    ],
)
def test_writers_refuse_names_their_format_cannot_hold(format, name, why):
    from fuzzyc.interop import LossyConversion, convert

    rulebook = fuzzyc.load(FOREIGN / "tipper.fis")
    service = rulebook.inputs[0]
    renamed = rulebook.model_copy(
        update={
            "inputs": (service.model_copy(update={"name": name}), rulebook.inputs[1]),
            "rules": tuple(
                r.model_copy(update={"antecedent": _rename(r.antecedent, "service", name)}) for r in rulebook.rules
            ),
        }
    )
    assert [d.severity for d in fuzzyc.check(renamed)] == []
    for lossy in (False, True):  # no drop can save a name: --lossy refuses too
        with pytest.raises(LossyConversion, match=why):
            convert(renamed, format, lossy=lossy)


def _rename(node, old, new):
    from fuzzyc.rules import Is

    if isinstance(node, Is):
        return node.model_copy(update={"variable": new}) if node.variable == old else node
    if hasattr(node, "items"):
        return node.model_copy(update={"items": tuple(_rename(i, old, new) for i in node.items)})
    return node.model_copy(update={"item": _rename(node.item, old, new)})


def test_keyword_names_survive_fll_and_fcl():
    rulebook = fuzzyc.load(FOREIGN / "sugeno1.fis")
    text = fuzzyc.dumps(rulebook, "fll")
    assert "rule: if input is low then output is line1" in text
    back = fuzzyc.loads(text, "fll")
    assert [v.name for v in (*back.inputs, *back.outputs)] == ["input", "output"]
    assert back.expanded_rules() == rulebook.expanded_rules()
    tipper = fuzzyc.load(FOREIGN / "tipper.fis")
    fcl = fuzzyc.dumps(tipper, "fcl").replace("service", "input")
    assert [v.name for v in fuzzyc.loads(fcl, "fcl").inputs] == ["input", "food"]


# ---- the coverage reasoning, against evaluation -------------------------------------------------
def _one_input_rulebooks():
    from hypothesis import strategies as st
    from rulebook_strategies import antecedents, shapes

    from fuzzyc.model import FuzzyOutput, Input, Rulebook, Term
    from fuzzyc.rules import Consequent, Rule

    @st.composite
    def build(draw):
        smooth = draw(st.booleans())
        x = Input(
            name="x",
            range=(0.0, 10.0),
            terms=tuple(Term(name=f"t{k}", membership=draw(shapes(0.0, 10.0, smooth=smooth))) for k in range(3)),
        )
        z = Input(name="z", range=(0.0, 1.0), terms=(Term(name="t0", membership=draw(shapes(0.0, 1.0, smooth=False))),))
        inputs = [x, z] if draw(st.booleans()) else [x]
        rules = tuple(
            Rule(
                antecedent=draw(antecedents(inputs)),
                consequents=(Consequent(variable="y", term="o"),),
                weight=draw(st.sampled_from([1.0, 0.5, 0.0])),
            )
            for _ in range(draw(st.integers(1, 4)))
        )
        out = FuzzyOutput(name="y", range=(0.0, 1.0), terms=(Term(name="o", membership=shapes_triangle()),))
        return Rulebook(name="g", inputs=tuple(inputs), outputs=(out,), rules=rules)

    return build()


def shapes_triangle():
    from fuzzyc.membership import Triangle

    return Triangle(a=0, b=0.5, c=1)


def test_reported_gaps_are_real_and_one_input_gaps_are_all_found():
    """Every reported interval is truly dead (no rule fires there for any value of the other
    inputs); with one input and polyline terms the reasoning is exact, so every other value
    fires a rule."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from fuzzyc.checker.coverage import Firing, dead
    from fuzzyc.compiler import membership_array as mfn

    @settings(max_examples=60, deadline=None, derandomize=True)
    @given(_one_input_rulebooks(), st.integers(0, 10_000))
    def check(rulebook, seed):
        from fuzzyc.checker.memberships import degenerate_problem, order_problem

        if any(
            order_problem(t.membership) or degenerate_problem(t.membership) for v in rulebook.inputs for t in v.terms
        ):
            return
        x = rulebook.inputs[0]
        found = dead(Firing(rulebook), x, list(rulebook.expanded_rules()))
        rng = np.random.default_rng(seed)
        samples = sorted({*rng.uniform(0, 10, 40).round(3), *(p for g in found for p in g[:2]), 0.0, 10.0})
        others = rng.uniform(0, 1, 8)
        for v in samples:
            inside = any((a < v < b) or (v == a and ca) or (v == b and cb) for a, b, ca, cb in found)
            strengths = [max(reference.firing(rulebook, {"x": v, "z": z})) for z in others]
            if inside:
                assert max(strengths) == 0, (v, found)
            elif len(rulebook.inputs) == 1 and all(t.membership.type in mfn.PIECEWISE_LINEAR for t in x.terms):
                # exact both ways (smooth shapes: positive in the mathematics, 0 in floating point far out)
                assert strengths[0] > 0, (v, found)

    check()
