"""The designer's pure side: text -> diagnostics, plot data, surface, rule view, table, edits,
saving, and the request guard. No server, no browser."""

import hashlib

import numpy as np
import pytest
from paths import RULEBOOKS

import fuzzyc
from fuzzyc.designer import api, files
from fuzzyc.designer.cache import RulebookCache
from fuzzyc.designer.guard import MAX_BODY, Guard

PAPER = (RULEBOOKS / "paper.fz").read_text()
POINT = {"linear_speed": 0.2, "angular_speed": -0.1, "obstacle_distance": 5.0}


@pytest.fixture(scope="module")
def paper():
    cache = RulebookCache("fz", "paper.fz")
    return cache.compiled(PAPER)


def test_diagnostics_point_at_the_misspelt_term_with_its_extent():
    text = PAPER.replace("    VNR  M  |  P   P   P   P   G", "    VNR  M  |  P   PP  P   P   G")
    assert text != PAPER
    rulebook, diagnostics = api.read(text, "fz", "paper.fz")
    found = [d for d in api.diagnostics_json(diagnostics) if d["code"] == "unknown-term"]
    line = next(i for i, s in enumerate(text.splitlines(), 1) if "|  P   PP" in s)
    assert len(found) == 1
    (d,) = found
    assert (d["line"], d["column"], d["end_line"], d["end_column"]) == (line, 20, line, 22)
    assert d["severity"] == "error" and "'PP'" in d["message"] and "'P'" in d["hint"]


def test_a_text_that_does_not_parse_gives_diagnostics_and_no_model():
    rulebook, diagnostics = api.read("rulebook x\ninput a [0, 1\n", "fz", None)
    assert rulebook is None
    assert [d["code"] for d in api.diagnostics_json(diagnostics)] == ["syntax"]


def test_memberships_are_the_shapes_sampled_with_their_peaks():
    rulebook = fuzzyc.loads(PAPER)
    curves = {v["name"]: v for v in api.memberships(rulebook)}
    assert list(curves) == ["linear_speed", "angular_speed", "obstacle_distance", "reward"]
    assert curves["reward"]["role"] == "output" and curves["linear_speed"]["role"] == "input"
    nr = next(t for t in curves["obstacle_distance"]["terms"] if t["name"] == "NR")
    x, mu = np.array(nr["x"]), np.array(nr["mu"])
    assert mu[x == 4.0].tolist() == [1.0]  # the breakpoint itself is sampled
    assert np.allclose(mu, np.interp(x, [0, 4, 8], [0, 1, 0]))


def test_surface_is_the_kernels_output_on_the_grid(paper):
    rulebook, kernel = paper
    s = api.surface(rulebook, kernel, "obstacle_distance", "angular_speed", {"linear_speed": 0.2}, "reward", 11)
    assert len(s["xs"]) == 11 and len(s["ys"]) == 11 and s["hold"] == {"linear_speed": 0.2}
    j, i = 3, 7
    expected = kernel(
        linear_speed=np.array([0.2]), angular_speed=np.array([s["ys"][j]]), obstacle_distance=np.array([s["xs"][i]])
    )
    assert s["z"][j][i] == pytest.approx(float(np.ravel(expected)[0]), abs=1e-9)
    assert s["zmin"] == pytest.approx(min(min(r) for r in s["z"]))


@pytest.mark.parametrize(
    "args, message",
    [
        (("linear_speed", "linear_speed"), "two different inputs"),
        (("speed", "angular_speed"), "no input 'speed'"),
    ],
)
def test_surface_refuses_bad_axes_with_a_reason(paper, args, message):
    rulebook, kernel = paper
    with pytest.raises(api.RequestError, match=message):
        api.surface(rulebook, kernel, *args, {}, "reward")


def test_surface_refuses_a_grid_too_large(paper):
    with pytest.raises(api.RequestError, match="between 2 and"):
        api.surface(*paper, "linear_speed", "angular_speed", {}, "reward", api.MAX_SURFACE_GRID + 1)


def test_rule_view_value_is_the_kernels_and_rules_are_strongest_first(paper):
    rulebook, kernel = paper
    view = api.rule_view(rulebook, kernel, POINT, "reward", "matlab")
    (expected,) = kernel.row(0.2, -0.1, 5.0)
    assert view["value"] == expected
    strengths = [r["strength"] for r in view["rules"]]
    assert strengths == sorted(strengths, reverse=True) and all(s > 0 for s in strengths)
    assert view["fired"] == len(view["rules"]) > 0 and view["total"] == 75
    top = view["rules"][0]
    # its line holds the table cell the rule is read from
    assert PAPER.splitlines()[top["line"] - 1][top["column"] - 1 :].startswith(top["terms"][0])
    assert top["strength"] == pytest.approx(min(a["degree"] for a in top["atoms"]))
    assert max(top["implied"]) == pytest.approx(top["strength"])  # implication min clips at the strength
    assert max(view["aggregated"]) == pytest.approx(strengths[0])


def test_rule_view_holds_missing_inputs_mid_range_and_refuses_non_numbers(paper):
    rulebook, kernel = paper
    view = api.rule_view(rulebook, kernel, {}, "reward", "matlab")
    assert view["point"] == {"linear_speed": 0.15, "angular_speed": 0.0, "obstacle_distance": 7.5}
    with pytest.raises(api.RequestError, match="finite number"):
        api.rule_view(rulebook, kernel, {"linear_speed": "fast"}, "reward", "matlab")
    with pytest.raises(api.RequestError, match="no output"):
        api.rule_view(rulebook, kernel, {}, "penalty", "matlab")


def test_rule_view_of_an_expression_output_says_why_it_has_no_sets():
    rulebook, kernel = RulebookCache("fz", None).compiled((RULEBOOKS / "constant.fz").read_text())
    name = rulebook.outputs[0].name
    view = api.rule_view(rulebook, kernel, {}, name, "matlab")
    assert view["rules"] == [] and "expression output" in view["note"]
    assert view["value"] == pytest.approx(float(np.ravel(kernel(np.array([[0.15, 0.0, 7.5]])))[0]))


def test_tables_give_every_cell_with_its_position():
    (table,) = api.tables(fuzzyc.loads(PAPER))
    assert table["rows"] == ["obstacle_distance", "angular_speed"] and table["column"] == "linear_speed"
    assert table["header"] == ["VL", "L", "M", "H", "VH"] and len(table["entries"]) == 15
    assert table["terms"] == ["VP", "P", "G", "VG", "E", "VE", "A"]
    cell = table["entries"][2]["cells"][4]
    assert table["entries"][2]["keys"] == ["VNR", "H"] and cell["term"] == "G"
    assert PAPER.splitlines()[cell["line"] - 1][cell["column"] - 1] == "G"


def test_edit_cell_changes_only_that_cell_and_keeps_comments():
    text = api.edit_cell(PAPER, "fz", None, 0, 2, 4, "VE")
    old, new = PAPER.splitlines(), text.splitlines()
    changed = [(a, b) for a, b in zip(old, new) if a != b]
    assert len(old) == len(new)
    assert changed == [("    VNR  H  |  VP  VP  VP  VP  G", "    VNR  H  |  VP  VP  VP  VP  VE")]
    emptied = api.edit_cell(PAPER, "fz", None, 0, 0, 0, "-")
    assert "    VNR  L  |  -   P   P   G   G" in emptied.splitlines()
    assert len(fuzzyc.loads(emptied).expanded_rules()) == 74


def test_edit_cell_in_yaml_keeps_the_yaml():
    source = (RULEBOOKS / "paper.yaml").read_text()
    text = api.edit_cell(source, "yaml", None, 0, 0, 0, "A")
    assert sum(a != b for a, b in zip(source.splitlines(), text.splitlines())) == 1
    assert fuzzyc.loads(text, format="yaml").expanded_rules()[0].consequents[0].term == "A"


@pytest.mark.parametrize(
    "where, term, message",
    [
        ((0, 0, 0), "Q", "not a term of reward"),
        ((1, 0, 0), "P", "no table 2"),
        ((0, 15, 0), "P", "no cell at row 16"),
    ],
)
def test_edit_cell_refuses_what_it_cannot_do(where, term, message):
    with pytest.raises(api.RequestError, match=message):
        api.edit_cell(PAPER, "fz", None, *where, term)


def test_edit_cell_refuses_text_that_does_not_parse():
    with pytest.raises(api.RequestError, match="does not parse"):
        api.edit_cell("rulebook x\ninput [", "fz", None, 0, 0, 0, "P")


def test_save_writes_the_text_atomically_and_returns_its_hash(tmp_path):
    path = tmp_path / "r.fz"
    path.write_text(PAPER)
    opened, problems = files.open_file(path)
    assert problems == [] and opened.digest == hashlib.sha256(PAPER.encode()).hexdigest()
    edited = PAPER.replace("# VL very low", "# VL: very low")
    new = files.save(path, edited, opened.digest, force=False)
    assert path.read_text() == edited and new == hashlib.sha256(edited.encode()).hexdigest()
    assert [p.name for p in tmp_path.iterdir()] == ["r.fz"]  # no temp file left behind


def test_save_refuses_a_file_changed_on_disk_unless_forced(tmp_path):
    path = tmp_path / "r.fz"
    path.write_text(PAPER)
    opened, _ = files.open_file(path)
    path.write_text(PAPER + "\n# edited elsewhere\n")
    with pytest.raises(files.SaveConflict, match="changed on disk"):
        files.save(path, PAPER, opened.digest, force=False)
    assert path.read_text().endswith("# edited elsewhere\n")
    files.save(path, PAPER, opened.digest, force=True)
    assert path.read_text() == PAPER


def test_save_keeps_crlf_line_endings_and_a_bom(tmp_path):
    path = tmp_path / "r.fz"
    path.write_bytes(b"\xef\xbb\xbf" + PAPER.replace("\n", "\r\n").encode())
    opened, _ = files.open_file(path)
    assert "\r" not in opened.text and opened.newline == "\r\n" and opened.bom
    files.save(path, opened.text, opened.digest, False, opened.newline, opened.bom)
    assert path.read_bytes() == b"\xef\xbb\xbf" + PAPER.replace("\n", "\r\n").encode()


def test_open_file_refuses_what_is_not_a_rulebook(tmp_path):
    binary = tmp_path / "x.fz"
    binary.write_bytes(b"\x00\x01\x02")
    opened, problems = files.open_file(binary)
    assert opened is None and problems[0].code == "bad-file"
    opened, problems = files.open_file(tmp_path / "missing.fz")
    assert opened is None and "no such file" in problems[0].message


def test_expectations_carry_holds_message_line_and_counterexample():
    held = api.expectations_json(fuzzyc.loads(PAPER))
    assert held and all(item["passed"] for item in held)
    assert all("counterexample" not in item for item in held)
    line = next(i for i, text in enumerate(PAPER.splitlines(), 1) if text.startswith("expect"))
    assert held[0]["line"] == line and held[0]["column"] == 1
    failing = PAPER + "\nexpect reward in [0, 0.1]\n"
    (item,) = [i for i in api.expectations_json(fuzzyc.loads(failing)) if not i["passed"]]
    assert item["line"] == len(failing.splitlines()) and "0.1" in item["message"]
    (point,) = item["counterexample"][:1]
    kernel = fuzzyc.compile(fuzzyc.loads(PAPER))
    assert point["outputs"]["reward"] == pytest.approx(float(kernel(**point["inputs"])), abs=1e-12)
    assert point["outputs"]["reward"] > 0.1


def test_cache_compiles_once_per_text_and_refuses_text_with_errors():
    cache = RulebookCache("fz", None)
    rulebook, kernel = cache.compiled(PAPER)
    assert cache.compiled(PAPER)[1] is kernel
    assert cache.compiled(PAPER, "exact")[1] is not kernel
    with pytest.raises(api.RequestError, match="has errors"):
        cache.compiled(PAPER.replace("|  VL  L", "|  VL  LL"))
    with pytest.raises(api.RequestError, match="defuzz"):
        cache.compiled(PAPER, "mean")


GUARD = Guard("s3cret-token", 8765)


@pytest.mark.parametrize(
    "request_, status",
    [
        (dict(method="GET", path="/", host="127.0.0.1:8765", origin=None, query_token="s3cret-token"), None),
        (dict(method="GET", path="/", host="localhost:8765", origin=None, cookie_token="s3cret-token"), None),
        (
            dict(
                method="POST",
                path="/api/save",
                host="127.0.0.1:8765",
                origin="http://127.0.0.1:8765",
                header_token="s3cret-token",
            ),
            None,
        ),
        (dict(method="GET", path="/", host="127.0.0.1:8765", origin=None), 403),
        (dict(method="GET", path="/", host="127.0.0.1:8765", origin=None, query_token="s3cret-tokem"), 403),
        # the API never takes the cookie: another site could make the browser send it
        (dict(method="POST", path="/api/save", host="127.0.0.1:8765", origin=None, cookie_token="s3cret-token"), 403),
        # DNS rebinding: the right token is useless through a foreign name
        (dict(method="GET", path="/", host="evil.example:8765", origin=None, query_token="s3cret-token"), 403),
        (dict(method="GET", path="/", host="127.0.0.1:9999", origin=None, query_token="s3cret-token"), 403),
        (
            dict(
                method="POST",
                path="/api/analyze",
                host="127.0.0.1:8765",
                origin="http://evil.example",
                header_token="s3cret-token",
            ),
            403,
        ),
        (dict(method="PUT", path="/api/save", host="127.0.0.1:8765", origin=None, header_token="s3cret-token"), 405),
        (
            dict(
                method="POST",
                path="/api/analyze",
                host="127.0.0.1:8765",
                origin=None,
                header_token="s3cret-token",
                content_length=str(MAX_BODY + 1),
            ),
            413,
        ),
    ],
)
def test_guard(request_, status):
    refused = GUARD.refusal(**request_)
    assert (refused[0] if refused else None) == status


def test_numbers_that_json_cannot_carry_go_as_null():
    assert api._floats(np.array([[1.0, np.nan], [np.inf, 0.1234567891234]])) == [[1.0, None], [None, 0.123456789]]
