"""The designer's HTTP side on a real uvicorn server in a thread: the token, Host and Origin
checks, bounded requests, errors that never crash it or leak a traceback, saving only its file."""

import http.client
import json
import logging
import threading
import time

import pytest
from paths import RULEBOOKS

pytest.importorskip("starlette", reason="the designer's extra is not installed: pip install 'fuzzyc[designer]'")
pytest.importorskip("uvicorn", reason="the designer's extra is not installed: pip install 'fuzzyc[designer]'")

from fuzzyc.designer import api, files  # noqa: E402
from fuzzyc.designer.guard import MAX_BODY  # noqa: E402
from fuzzyc.designer.server import EXPECTATIONS_FAILED, bind, make_server  # noqa: E402

PAPER = (RULEBOOKS / "paper.fz").read_text()


@pytest.fixture()
def file(tmp_path):
    path = tmp_path / "paper.fz"
    path.write_text(PAPER)
    return path


class Client:
    """Plain http.client requests, so every header (Host included) is exactly what a test sets."""

    def __init__(self, port, token):
        self.port, self.token = port, token
        self.base = f"http://127.0.0.1:{port}"

    def request(self, method, path, body=None, headers=None, token=True, raw=None, chunked=False):
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=30)
        sent = {"x-fuzzyc-token": self.token} if token else {}
        sent.update(headers or {})
        if body is not None:
            raw = json.dumps(body).encode()
        conn.request(method, path, body=raw, headers=sent, encode_chunked=chunked)
        response = conn.getresponse()
        data = response.read()
        conn.close()
        try:
            payload = json.loads(data)
        except ValueError:
            payload = data.decode("utf-8", "replace")
        return response.status, {k.lower(): v for k, v in response.getheaders()}, payload

    def get(self, path, **kw):
        return self.request("GET", path, **kw)

    def post(self, path, body, **kw):
        return self.request("POST", path, body, **kw)


@pytest.fixture()
def client(file):
    opened, problems = files.open_file(file)
    assert problems == []
    sock = bind(0)
    server, guard, _ = make_server(opened, sock)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.started
    try:
        yield Client(sock.getsockname()[1], guard.token)
    finally:
        server.should_exit = True
        thread.join(10)
        sock.close()


def test_every_request_without_the_token_is_refused(client):
    for path in ("/", "/static/designer.js", "/api/file"):
        status, _, payload = client.get(path, token=False)
        assert status == 403, path
        assert "token" in payload["error"]
    assert client.post("/api/analyze", {"text": PAPER}, token=False)[0] == 403
    assert client.post("/api/analyze", {"text": PAPER}, token=False, headers={"x-fuzzyc-token": "guess"})[0] == 403


def test_the_url_token_becomes_a_cookie_for_the_page(client):
    status, headers, _ = client.get(f"/?token={client.token}", token=False)
    assert status == 303 and headers["location"] == "/"
    cookie = headers["set-cookie"]
    name = f"fuzzyc-designer-{client.port}"
    assert cookie.startswith(f"{name}={client.token}") and "HttpOnly" in cookie and "SameSite=strict" in cookie
    status, headers, page = client.get("/", token=False, headers={"cookie": f"{name}={client.token}"})
    assert status == 200 and f'content="{client.token}"' in page
    assert "script-src 'self'" in headers["content-security-policy"]
    assert client.get("/static/designer.js", token=False, headers={"cookie": f"{name}={client.token}"})[0] == 200


def test_a_foreign_host_or_origin_is_refused_even_with_the_token(client):
    assert client.get("/api/file", headers={"host": f"evil.example:{client.port}"})[0] == 403
    assert client.post("/api/analyze", {"text": PAPER}, headers={"origin": "http://evil.example"})[0] == 403
    assert client.post("/api/analyze", {"text": PAPER}, headers={"origin": client.base})[0] == 200
    assert client.get("/api/file", headers={"host": f"localhost:{client.port}"})[0] == 200


def test_a_broken_rulebook_gives_diagnostics_not_an_error(client):
    for text in ("", "rulebook", "\x00\x01", "input x [0, 1]\n" * 3, PAPER.replace("|  VL", "| VL VL")):
        status, _, payload = client.post("/api/analyze", {"text": text})
        assert status == 200, text
        assert payload["ok"] is False and payload["diagnostics"]
    status, _, payload = client.post("/api/view", {"text": "rulebook", "ruleview": {"output": "reward"}})
    assert status == 400 and "has errors" in payload["error"]


@pytest.mark.parametrize(
    "path, raw, message",
    [
        ("/api/analyze", b"{not json", "not JSON"),
        ("/api/analyze", b"[1, 2]", "JSON object"),
        ("/api/analyze", b'{"text": 3}', "no rulebook text"),
        ("/api/edit-cell", b'{"text": "x", "table": "0", "row": 0, "column": 0, "term": "P"}', "whole numbers"),
        ("/api/view", b'{"text": "x", "surface": {"x": 1}}', "has errors"),
        ("/api/view", json.dumps({"text": PAPER, "surface": [1]}).encode(), "JSON object"),
        ("/api/view", json.dumps({"text": PAPER, "surface": {"x": 1}}).encode(), "'x' must be a name"),
    ],
)
def test_malformed_requests_get_one_clear_error(client, path, raw, message):
    status, _, payload = client.request("POST", path, raw=raw)
    assert status == 400 and message in payload["error"]


def test_request_size_is_bounded(client):
    big = "#" * (MAX_BODY + 10)
    assert client.post("/api/analyze", {"text": big})[0] == 413
    # without a Content-Length the body is still cut off at the bound
    chunks = (b'{"text": "' + b"#" * 65536 for _ in range(MAX_BODY // 65536 + 2))
    status, _, payload = client.request("POST", "/api/analyze", raw=chunks, chunked=True)
    assert status == 400 and "larger than" in payload["error"]
    assert client.post("/api/analyze", {"text": PAPER})[0] == 200


def test_an_internal_error_is_logged_and_the_page_gets_no_traceback(client, monkeypatch, caplog):
    def boom(rulebook):
        raise KeyError("a bug")

    monkeypatch.setattr(api, "memberships", boom)
    with caplog.at_level(logging.ERROR, logger="fuzzyc.designer"):
        status, _, payload = client.post("/api/analyze", {"text": PAPER})
    assert status == 500
    assert payload == {"error": "the server hit an internal error (its log has the details)"}
    assert "Traceback" in caplog.text and "a bug" in caplog.text
    monkeypatch.undo()
    assert client.post("/api/analyze", {"text": PAPER})[0] == 200


def test_expect_checks_that_fail_to_run_still_let_the_diagnostics_through(client, monkeypatch, caplog):
    import fuzzyc

    def broken(rulebook, kernel=None):
        raise RuntimeError("expect bug")

    monkeypatch.setattr(fuzzyc, "check_expectations", broken, raising=False)
    with caplog.at_level(logging.ERROR, logger="fuzzyc.designer"):
        status, _, payload = client.post("/api/analyze", {"text": PAPER})
    assert status == 200 and payload["ok"] is True and payload["diagnostics"] == []
    assert payload["expectations"] == [{"passed": False, "message": EXPECTATIONS_FAILED}]
    assert "expect bug" in caplog.text


def test_expect_checks_run_once_per_text(client, monkeypatch):
    import fuzzyc

    calls = []
    check = fuzzyc.check_expectations
    monkeypatch.setattr(fuzzyc, "check_expectations", lambda rb, kernel=None: calls.append(kernel) or check(rb, kernel))
    edited = PAPER + "\n# an edit\n"
    first = client.post("/api/analyze", {"text": edited})[2]["expectations"]
    client.post("/api/analyze", {"text": edited + "x"})  # a typo: errors, no expect checks
    assert client.post("/api/analyze", {"text": edited})[2]["expectations"] == first  # deleted again
    assert len(calls) == 1 and len(first) == PAPER.count("\nexpect ")
    assert calls[0] is not None and calls[0].defuzz == "matlab"  # the text's own kernel, not a second compile
    # the shipped rulebook validates, so every one of its expectations holds, at its own line
    lines = PAPER.splitlines()
    assert all(e["passed"] and lines[e["line"] - 1].startswith("expect ") for e in first), first


def test_save_writes_only_its_file_and_refuses_a_changed_one(client, file, tmp_path):
    digest = client.get("/api/file")[2]["digest"]
    other = tmp_path / "other.fz"
    edited = PAPER.replace("rulebook paper_reward", "rulebook edited_reward")
    status, _, payload = client.post("/api/save", {"text": edited, "digest": digest, "path": str(other)})
    assert status == 200 and payload["errors"] == 0
    assert file.read_text() == edited and not other.exists()
    digest = payload["digest"]
    file.write_text(PAPER)  # someone else edits it
    status, _, payload = client.post("/api/save", {"text": edited + "# mine\n", "digest": digest})
    assert status == 409 and payload["conflict"] is True
    assert file.read_text() == PAPER
    status, _, _ = client.post("/api/save", {"text": edited + "# mine\n", "digest": digest, "force": True})
    assert status == 200 and file.read_text() == edited + "# mine\n"


def test_one_view_request_answers_the_rule_viewer_and_the_surface(client):
    point = {"linear_speed": 0.2, "angular_speed": -0.1, "obstacle_distance": 5.0}
    surface = {"x": "obstacle_distance", "y": "angular_speed", "output": "reward", "grid": 5}
    status, _, payload = client.post(
        "/api/view", {"text": PAPER, "point": point, "ruleview": {"output": "reward"}, "surface": surface}
    )
    assert status == 200 and set(payload) == {"ruleview", "surface"}
    assert payload["ruleview"]["value"] == pytest.approx(0.17052588666938442, abs=1e-15)
    assert len(payload["surface"]["z"]) == 5 and payload["surface"]["hold"] == {"linear_speed": 0.2}
    status, _, payload = client.post("/api/view", {"text": PAPER, "surface": surface})
    assert status == 200 and set(payload) == {"surface"}


def test_unknown_static_files_are_not_served(client):
    cookie = {"cookie": f"fuzzyc-designer-{client.port}={client.token}"}
    assert client.get("/static/..%2Fapi.py", token=False, headers=cookie)[0] == 404
    assert client.get("/static/server.py", token=False, headers=cookie)[0] == 404
