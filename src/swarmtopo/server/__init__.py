"""The central server: a live mapping service over HTTP (FastAPI and uvicorn, extra ``server``).

Robots (or :func:`replay`) POST their records to ``/v1/records``; every accepted record is
committed to SQLite (WAL) before the answer; a background thread keeps an
:class:`~swarmtopo.pipeline.IncrementalMap` current and publishes a snapshot (``summary.json``,
``maps.npz``, ``topomap.geojson``) that the read endpoints and the live page at ``/`` serve.

Public names::

    serve(domain, db, *, host, port, token_file, read_token, ...)   # swarmtopo serve
    make_app(domain, db, ...) -> (app, service)                     # for tests and embedding
    MapService, Snapshot, RecordStore, RateLimiter
    replay(log, client, *, rate, batch, token), robot_batches       # swarmtopo replay

Modules: ``_store`` (SQLite), ``_parse`` (upload bodies), ``_security`` (tokens, rate limit),
``_service`` (store + map + refresher), ``_live`` (the live page), ``_app`` (the routes),
``_serve`` (uvicorn), ``_replay`` (the client). FastAPI and uvicorn are imported only when an
application is made or served.
"""

from ._app import MAX_BODY, create_app
from ._live import live_document
from ._replay import ReplayError, replay, robot_batches
from ._security import DEFAULT_HOST, RateLimiter, is_loopback, load_token, token_ok
from ._serve import make_app, serve
from ._service import MapService, RateLimited, Snapshot
from ._store import COLUMNS, RecordStore

__all__ = ["COLUMNS", "DEFAULT_HOST", "MAX_BODY", "MapService", "RateLimited", "RateLimiter", "RecordStore",
           "ReplayError", "Snapshot", "create_app", "is_loopback", "live_document", "load_token", "make_app",
           "replay", "robot_batches", "serve", "token_ok"]
