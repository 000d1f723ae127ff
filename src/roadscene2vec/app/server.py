"""The FastAPI application: security middleware, error responses, assets and files.

* **Token:** with a token configured (any non-loopback host), every request must carry it, as
  ``Authorization: Bearer <token>``, an ``X-RS2V-Token`` header, a ``token`` query parameter or
  the ``rs2v_token`` cookie that a first request with the query parameter sets.
* **Host header:** on loopback, only ``127.0.0.1``, ``localhost`` and ``[::1]`` are accepted, so
  a web page cannot reach the app through DNS rebinding.
* **Writes** must be ``application/json``, which a cross-site form cannot send without CORS.
* **Errors:** every refusal is a 4xx with ``{"error": message}``; an unexpected failure is a 500
  with a one-line message, its traceback only in the server log.
"""

from __future__ import annotations

import hmac
import logging
from pathlib import Path

from roadscene2vec.app.config import AppConfig, is_loopback
from roadscene2vec.app.files import file_response
from roadscene2vec.app.paths import ASSET_SUFFIXES, PathRefused, resolve_file
from roadscene2vec.errors import RoadScene2VecError, require_module

STATIC_DIR = Path(__file__).parent / "static"
_LOOPBACK_NAMES = {"127.0.0.1", "localhost", "[::1]", "::1"}
log = logging.getLogger("roadscene2vec.app")


def _error(status: int, message: str):
    from fastapi.responses import JSONResponse

    return JSONResponse({"error": message}, status_code=status)


def _validation_message(exc) -> str:
    parts = []
    for err in exc.errors()[:5]:
        where = ".".join(str(p) for p in err.get("loc", ()) if p != "body") or "request"
        found = err.get("input")
        shown = "" if isinstance(found, dict | list) else f", found {found!r}"[:80]
        parts.append(f"{where}: {err.get('msg', 'invalid')}{shown}")
    return "; ".join(parts) or "invalid request"


def _hostname(header: str) -> str:
    """The host of a ``Host`` header, without the port (``[::1]:8765`` -> ``[::1]``)."""
    if header.startswith("["):
        return header.split("]", 1)[0] + "]"
    return header.rsplit(":", 1)[0] if ":" in header else header


def _install_security(app, config: AppConfig) -> None:
    token = config.token
    loopback = is_loopback(config.host)

    @app.middleware("http")
    async def guard(request, call_next):
        host = _hostname(request.headers.get("host") or "")
        if loopback and token is None and host not in _LOOPBACK_NAMES:
            return _error(400, f"Host header {host!r}: expected 127.0.0.1, localhost or [::1] for a loopback app")
        given = None
        if token is not None:
            auth = request.headers.get("authorization", "")
            given = (auth[7:] if auth.lower().startswith("bearer ") else None) or request.headers.get("x-rs2v-token") \
                or request.query_params.get("token") or request.cookies.get("rs2v_token")
            if not given or not hmac.compare_digest(given.encode(), token.encode()):
                return _error(401, "token: expected the token printed when rs2v app started "
                              "(?token=..., or an Authorization: Bearer header)")
        if request.method in ("POST", "PUT", "PATCH", "DELETE"):
            kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
            if kind != "application/json":
                return _error(415, f"Content-Type: expected application/json, found {kind or 'none'!r}")
        response = await call_next(request)
        if token is not None and request.query_params.get("token") == given:
            response.set_cookie("rs2v_token", token, httponly=True, samesite="strict")
        return response


def _install_errors(app) -> None:
    from fastapi.exceptions import RequestValidationError
    from starlette.exceptions import HTTPException

    @app.exception_handler(HTTPException)
    async def http_error(request, exc):
        return _error(exc.status_code, str(exc.detail))

    @app.exception_handler(RequestValidationError)
    async def invalid(request, exc):
        return _error(422, _validation_message(exc))

    @app.exception_handler(PathRefused)
    async def refused(request, exc):
        return _error(exc.status, exc.message)

    @app.exception_handler(RoadScene2VecError)
    async def data_error(request, exc):
        return _error(422, str(exc))

    @app.exception_handler(Exception)
    async def unexpected(request, exc):
        log.exception("unexpected error on %s %s", request.method, request.url.path)
        return _error(500, f"internal error ({type(exc).__name__}); the server log has the details")


def create_app(config: AppConfig):
    """Build the app: API routes (``app.routes``), the front end and the file routes.

    Raises:
        MissingExtraError: FastAPI is not installed (extra ``roadscene2vec[web]``).
    """
    require_module("fastapi", "web")
    from fastapi import FastAPI

    from roadscene2vec.app.routes import AppState, api_router, files_router

    app = FastAPI(title="roadscene2vec app", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.rs2v = AppState(config)
    _install_security(app, config)
    _install_errors(app)
    app.include_router(api_router(app.state.rs2v))
    app.include_router(files_router(app.state.rs2v))

    @app.get("/", include_in_schema=False)
    def index():
        return file_response(STATIC_DIR / "index.html")

    @app.get("/static/{path:path}", include_in_schema=False)
    def asset(path: str):
        return file_response(resolve_file(STATIC_DIR, path, ASSET_SUFFIXES))

    return app
