"""The HTTP API (FastAPI): uploads, the map and its files, planning, health, the live page.

This module does not use ``from __future__ import annotations``: FastAPI reads the annotations
of the route functions, which are defined inside the ``_*_routes`` functions because FastAPI is
an optional dependency (extra ``server``), imported only when an application is made.
"""

import math
from typing import TYPE_CHECKING, Any

from ..errors import PlanningError, SwarmtopoError
from ._live import PAGE, live_document
from ._security import token_ok
from ._service import MapService, RateLimited, Snapshot

if TYPE_CHECKING:  # annotations only; FastAPI itself loads in create_app
    import fastapi

__all__ = ["MAX_BODY", "create_app"]

#: The largest upload body, bytes (default of :func:`create_app`).
MAX_BODY = 1_000_000


def _point(text: str, name: str) -> tuple[float, float]:
    """``"x,y"`` as two floats, else PlanningError naming `name`."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return float(parts[0]), float(parts[1])
    except ValueError:
        raise PlanningError(f"{name}: expected x,y in metres, got {text!r}") from None


def _error(status: int, message: str, headers: dict[str, str] | None = None) -> Any:
    """``{"error": message}`` with `status`."""
    from fastapi.responses import JSONResponse  # optional dependency (extra "server")

    return JSONResponse({"error": message}, status_code=status, headers=headers)


class _Guard:
    """Who may upload and read: the bearer token (None: open) and whether reads need it."""

    def __init__(self, token: str | None, read_token: bool) -> None:
        self.token, self.read_token = token, read_token

    def denied(self, request: Any, *, upload: bool) -> Any:
        """None when allowed, else the 401 answer."""
        if self.token is None or (not upload and not self.read_token):
            return None
        if token_ok(request.headers.get("authorization"), self.token):
            return None
        return _error(401, "authorization: expected a bearer token (Authorization: Bearer <token>)",
                      {"WWW-Authenticate": "Bearer"})

    def current(self, request: Any, service: MapService) -> Any:
        """The published snapshot, or the 401/503 answer."""
        refused = self.denied(request, upload=False)
        if refused is not None:
            return refused
        snap = service.snapshot
        return _error(503, "map: no records yet") if snap is None else snap


async def _body(request: Any, max_body: int) -> bytes | None:
    """The request body, or None when it is larger than `max_body` bytes (declared or streamed)."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > max_body:
        return None
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > max_body:
            return None
        chunks.append(chunk)
    return b"".join(chunks)


def create_app(service: MapService, *, token: str | None = None, read_token: bool = False,
               max_body: int = MAX_BODY) -> Any:
    """The FastAPI application serving `service`.

    Parameters
    ----------
    service : MapService
    token : str, optional
        Bearer token that uploads need (None: uploads are open; :func:`~swarmtopo.server.serve`
        allows that on a loopback address only).
    read_token : bool, optional
        Whether reads (``/v1/map*``, ``/v1/plan``, ``/v1/live``) need the token too.
    max_body : int, optional
        Largest upload, bytes (larger: 413).
    """
    import fastapi  # optional dependency (extra "server"), loaded only when an application is made

    app = fastapi.FastAPI(title="swarmtopo", description="Live topological map of a robot swarm's records.",
                          docs_url="/docs", openapi_url="/openapi.json")
    guard = _Guard(token, read_token)
    _upload_routes(app, service, guard, max_body)
    _map_routes(app, service, guard)
    _page_routes(app, service, guard)
    return app


def _upload_routes(app: "fastapi.FastAPI", service: MapService, guard: _Guard, max_body: int) -> None:
    """``POST /v1/records``."""
    import fastapi  # optional dependency (extra "server")
    from fastapi.responses import JSONResponse  # optional dependency (extra "server")
    from starlette.concurrency import run_in_threadpool  # optional dependency (extra "server")

    @app.post("/v1/records")
    async def post_records(request: fastapi.Request) -> fastapi.Response:
        """Upload records (CSV or JSON, the log columns with robot and seq); idempotent per (robot, seq)."""
        refused = guard.denied(request, upload=True)
        if refused is not None:
            return refused  # type: ignore[no-any-return]
        body = await _body(request, max_body)
        if body is None:
            return _error(413, f"body: expected at most {max_body} bytes")  # type: ignore[no-any-return]
        try:
            answer = await run_in_threadpool(service.ingest, body, request.headers.get("content-type", ""))
        except RateLimited as err:
            retry = None if math.isinf(err.retry_after) else {"Retry-After": str(max(1, math.ceil(err.retry_after)))}
            return _error(429, str(err), retry)  # type: ignore[no-any-return]
        except SwarmtopoError as err:
            return _error(400, str(err))  # type: ignore[no-any-return]
        return JSONResponse(answer)


def _map_routes(app: "fastapi.FastAPI", service: MapService, guard: _Guard) -> None:
    """``GET /v1/map``, ``/v1/map/maps.npz``, ``/v1/map/topomap.geojson``, ``/v1/plan``."""
    import fastapi  # optional dependency (extra "server")
    from fastapi.responses import FileResponse, JSONResponse  # optional dependency (extra "server")

    def file(request: fastapi.Request, name: str, media: str) -> fastapi.Response:
        snap = guard.current(request, service)
        if not isinstance(snap, Snapshot):
            return snap  # type: ignore[no-any-return]
        return FileResponse(snap.folder / name, media_type=media,
                            headers={"X-Swarmtopo-Map-Records": str(snap.records),
                                     "X-Swarmtopo-Map-Version": str(snap.version)})

    @app.get("/v1/map")
    def get_map(request: fastapi.Request) -> fastapi.Response:
        """The current map's ``summary.json``."""
        return file(request, "summary.json", "application/json")

    @app.get("/v1/map/maps.npz")
    def get_maps(request: fastapi.Request) -> fastapi.Response:
        """The current map's ``maps.npz``."""
        return file(request, "maps.npz", "application/octet-stream")

    @app.get("/v1/map/topomap.geojson")
    def get_geojson(request: fastapi.Request) -> fastapi.Response:
        """The current roadmap as GeoJSON (metres, frame ``map``)."""
        return file(request, "topomap.geojson", "application/geo+json")

    @app.get("/v1/plan")
    def plan(request: fastapi.Request, start: str, goal: str, k: int = 1) -> fastapi.Response:
        """Up to `k` paths in distinct homotopy classes from ``start=x,y`` to ``goal=x,y`` (metres)."""
        snap = guard.current(request, service)
        if not isinstance(snap, Snapshot):
            return snap  # type: ignore[no-any-return]
        try:
            result = snap.topomap().plan(_point(start, "start"), _point(goal, "goal"), k=k)
        except SwarmtopoError as err:
            return _error(400, str(err))  # type: ignore[no-any-return]
        return JSONResponse(result.to_dict())


def _page_routes(app: "fastapi.FastAPI", service: MapService, guard: _Guard) -> None:
    """``GET /`` (the live page), ``/v1/live`` (what it draws), ``/v1/health``."""
    import fastapi  # optional dependency (extra "server")
    from fastapi.responses import HTMLResponse, JSONResponse  # optional dependency (extra "server")

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def page() -> HTMLResponse:
        return HTMLResponse(PAGE)

    @app.get("/v1/health")
    def health() -> dict[str, Any]:
        """Liveness and counts: records committed, records in the published map."""
        snap = service.snapshot
        return {"status": "ok", "records": service.accepted, "map_records": 0 if snap is None else snap.records,
                "map_version": None if snap is None else snap.version, "refresher": service.refresher_alive,
                "last_error": service.last_error}

    @app.get("/v1/live")
    def live(request: fastapi.Request) -> fastapi.Response:
        """What the live page draws: maps as bytes, barcode, verdict, records per robot."""
        refused = guard.denied(request, upload=False)
        if refused is not None:
            return refused  # type: ignore[no-any-return]
        return JSONResponse(live_document(service.snapshot, service.records_per_robot(), service.accepted))
