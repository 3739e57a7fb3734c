"""The designer's HTTP side: a starlette app over ``api`` behind ``guard``, served by uvicorn.

Every API call is one POST of JSON (the editor's text and what to compute) answered with JSON.
The one boundary where an exception becomes a response is ``_answer``: a problem the user can
fix is a 400 with its message, anything else is logged here and the page gets one line.
"""

from __future__ import annotations

import json
import logging
import socket
import threading
import webbrowser
from html import escape
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs

from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Route

from fuzzyc.designer import api, files
from fuzzyc.designer.cache import RulebookCache
from fuzzyc.designer.guard import MAX_BODY, TOKEN_HEADER, Guard, cookie_name, new_token

log = logging.getLogger("fuzzyc.designer")

STATIC = {
    "designer.js": "text/javascript; charset=utf-8",
    "editor.js": "text/javascript; charset=utf-8",
    "plot.js": "text/javascript; charset=utf-8",
    "dom.js": "text/javascript; charset=utf-8",
    "designer.css": "text/css; charset=utf-8",
}
EXPECTATIONS_FAILED = "the expect checks could not run (the server's log has the details)"
SECURITY_HEADERS = [
    (b"cache-control", b"no-store"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (
        b"content-security-policy",
        b"default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
        b"base-uri 'none'; form-action 'none'; frame-ancestors 'none'",
    ),
]


def _static(name: str) -> bytes:
    return resources.files("fuzzyc.designer").joinpath("static", name).read_bytes()


class GuardMiddleware:
    """Refuses every request ``Guard.refusal`` refuses, before any route sees it."""

    def __init__(self, app, guard: Guard):
        self.app = app
        self.guard = guard

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1"): v.decode("latin-1") for k, v in scope["headers"]}
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        cookies = {}
        for part in headers.get("cookie", "").split(";"):
            name, _, value = part.strip().partition("=")
            cookies[name] = value
        refused = self.guard.refusal(
            scope["method"],
            scope["path"],
            headers.get("host"),
            headers.get("origin"),
            (query.get("token") or [None])[0],
            cookies.get(cookie_name(self.guard.port)),
            headers.get(TOKEN_HEADER),
            headers.get("content-length"),
        )

        async def send_with_headers(message):
            if message["type"] == "http.response.start":
                message = {**message, "headers": list(message.get("headers", [])) + SECURITY_HEADERS}
            await send(message)

        if refused is not None:
            status, reason = refused
            log.warning("refused %s %s: %s", scope["method"], scope["path"], reason)
            response = JSONResponse({"error": reason}, status_code=status)
            return await response(scope, receive, send_with_headers)
        return await self.app(scope, receive, send_with_headers)


async def _json_body(request: Request) -> dict:
    body = bytearray()
    async for chunk in request.stream():
        body += chunk
        if len(body) > MAX_BODY:
            raise api.RequestError(f"the request is larger than {MAX_BODY // 1024} KB")
    try:
        data = json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise api.RequestError("the request is not JSON") from None
    if not isinstance(data, dict):
        raise api.RequestError("the request must be a JSON object")
    return data


def _text(data: dict) -> str:
    text = data.get("text")
    if not isinstance(text, str):
        raise api.RequestError("the request carries no rulebook text")
    return text


def _name(data: dict, key: str, default=None) -> str:
    value = data.get(key, default)
    if not isinstance(value, str):
        raise api.RequestError(f"'{key}' must be a name")
    return value


def _object(data: dict, key: str) -> dict | None:
    value = data.get(key)
    if value is not None and not isinstance(value, dict):
        raise api.RequestError(f"'{key}' must be a JSON object")
    return value


def create_app(opened: files.Opened, guard: Guard) -> Starlette:
    """The designer for one file: it reads and writes ``opened.path`` and nothing else."""
    from fuzzyc.compiler import InputError
    from fuzzyc.compiler.plan import PlanError

    cache = RulebookCache(opened.format, opened.path)
    # what the page last read from disk: a reload reads the file again, so it never shows stale text
    state = {"opened": opened}
    fixable = (api.RequestError, InputError, PlanError)

    async def _answer(request: Request, compute) -> Response:
        try:
            data = await _json_body(request) if request.method == "POST" else {}
            return JSONResponse(compute(data))
        except files.SaveConflict as exc:
            return JSONResponse({"error": str(exc), "conflict": True}, status_code=409)
        except fixable as exc:
            return JSONResponse({"error": str(exc)}, status_code=400)
        except Exception:
            log.exception("designer: %s failed", request.url.path)
            return JSONResponse(
                {"error": "the server hit an internal error (its log has the details)"}, status_code=500
            )

    async def index(request: Request) -> Response:
        if "token" in request.query_params:
            # Trade the URL's token for a cookie, so the address bar and history no longer show it.
            response = RedirectResponse("/", status_code=303)
            response.set_cookie(
                cookie_name(guard.port), guard.token, httponly=True, samesite="strict", path="/", secure=False
            )
            return response
        page = _static("index.html").decode("utf-8")
        page = page.replace("{{token}}", escape(guard.token)).replace("{{file}}", escape(Path(opened.path).name))
        return HTMLResponse(page)

    async def static(request: Request) -> Response:
        name = request.path_params["name"]
        if name not in STATIC:
            return JSONResponse({"error": "no such file"}, status_code=404)
        return Response(_static(name), media_type=STATIC[name])

    def file_info(_data):
        current, problems = files.open_file(opened.path)
        if current is None:
            raise api.RequestError("cannot read the file: " + "; ".join(d.message for d in problems))
        state["opened"] = current
        return {
            "text": current.text,
            "digest": current.digest,
            "name": Path(opened.path).name,
            "path": opened.path,
            "format": opened.format,
        }

    def analyze(data):
        text = _text(data)
        entry = cache.entry(text)
        result = {
            "digest": api.digest(text),
            "ok": entry.ok,
            "diagnostics": api.diagnostics_json(entry.diagnostics),
        }
        if entry.rulebook is not None:
            result["model"] = api.summary(entry.rulebook)
            result["memberships"] = api.memberships(entry.rulebook)
            result["tables"] = api.tables(entry.rulebook)
        if entry.ok:
            try:
                result["expectations"] = entry.expectations
            except Exception:
                # the diagnostics must still reach the page when the expect checks themselves fail
                log.exception("designer: the expect checks failed")
                result["expectations"] = [{"passed": False, "message": EXPECTATIONS_FAILED}]
        return result

    def view(data):
        """The numbers of the views a point moves: ``ruleview`` and ``surface``, each when asked."""
        text = _text(data)
        defuzz = _name(data, "defuzz", "matlab")
        rulebook, kernel = cache.compiled(text, defuzz)
        point = _object(data, "point") or {}
        result = {}
        wanted = _object(data, "ruleview")
        if wanted is not None:
            rules = cache.checked(text).rules
            result["ruleview"] = api.rule_view(rulebook, kernel, point, _name(wanted, "output"), defuzz, rules)
        wanted = _object(data, "surface")
        if wanted is not None:
            x, y, output = (_name(wanted, k) for k in ("x", "y", "output"))
            grid = wanted.get("grid", api.SURFACE_GRID)
            result["surface"] = api.surface(rulebook, kernel, x, y, point, output, grid)
        return result

    def edit_cell(data):
        where = [data.get(k) for k in ("table", "row", "column")]
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in where):
            raise api.RequestError("'table', 'row' and 'column' must be whole numbers")
        text = api.edit_cell(_text(data), opened.format, opened.path, *where, _name(data, "term"))
        return {"text": text}

    def save(data):
        text = _text(data)
        base = _name(data, "digest")
        read = state["opened"]
        new = files.save(opened.path, text, base, bool(data.get("force")), read.newline, read.bom)
        entry = cache.entry(text)
        errors = sum(d.severity == "error" for d in entry.diagnostics)
        log.info("saved %s (%d errors)", opened.path, errors)
        return {"digest": new, "errors": errors}

    def route(path, compute, methods=("POST",)):
        async def endpoint(request):
            return await _answer(request, compute)

        return Route(path, endpoint, methods=list(methods))

    routes = [
        Route("/", index, methods=["GET"]),
        Route("/static/{name}", static, methods=["GET"]),
        route("/api/file", file_info, methods=("GET",)),
        route("/api/analyze", analyze),
        route("/api/view", view),
        route("/api/edit-cell", edit_cell),
        route("/api/save", save),
    ]
    app = Starlette(routes=routes)
    app.add_middleware(GuardMiddleware, guard=guard)
    app.state.cache = cache
    return app


def bind(port: int) -> socket.socket:
    """A listening socket on 127.0.0.1 (``port`` 0: any free one). Never another interface."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(("127.0.0.1", port))
    except OSError:
        sock.close()
        raise
    sock.listen(64)
    return sock


def warm_up(app, opened: files.Opened) -> None:
    """Compile the opened rulebook and run it once, so the page's first plot does not wait
    for the compiled loop to load."""
    cache = app.state.cache
    if cache.entry(opened.text).ok:
        rulebook, kernel = cache.compiled(opened.text)
        api.evaluate(rulebook, kernel, {})


def make_server(opened: files.Opened, sock: socket.socket):
    """(uvicorn server, its guard, the URL to open) for the designer on a bound socket."""
    import uvicorn

    port = sock.getsockname()[1]
    guard = Guard(new_token(), port)
    app = create_app(opened, guard)
    warm_up(app, opened)
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False, lifespan="off"))
    return server, guard, f"http://127.0.0.1:{port}/?token={guard.token}"


def serve(opened: files.Opened, port: int = 0, open_browser: bool = True, announce=print) -> None:
    """Serve the designer for ``opened`` until interrupted; ``announce`` gets the URL to open."""
    sock = bind(port)
    server, _, url = make_server(opened, sock)

    def when_started():
        while not server.started and not server.should_exit:
            threading.Event().wait(0.02)
        if server.started:
            announce(url)
            if open_browser:
                webbrowser.open(url)

    threading.Thread(target=when_started, daemon=True).start()
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
