"""Run a server: :func:`make_app` (store, service and application) and :func:`serve` (uvicorn)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..domain import Domain
from ..errors import ParameterError
from ..pipeline import BuildParams
from ._app import MAX_BODY, create_app
from ._security import DEFAULT_HOST, is_loopback, load_token
from ._service import MapService
from ._store import RecordStore

__all__ = ["make_app", "serve", "snapshot_folder"]


def snapshot_folder(db: str | Path) -> Path:
    """The folder of the published maps of the server on database `db`: ``<db>.maps``."""
    p = Path(db)
    return p.with_name(p.name + ".maps")


def make_app(domain: Domain, db: str | Path, *, params: BuildParams | None = None, token: str | None = None,
             read_token: bool = False, rate: float = 50.0, max_body: int = MAX_BODY,
             refresh_s: float = 0.05, worker: str = "process") -> tuple[Any, MapService]:
    """The application and its service for `domain`, with its records in the SQLite file `db`.

    Records already in `db` are loaded first (a restart rebuilds the map from the database).
    `worker` is where the map's refresher runs (:class:`MapService`). The published maps live
    in the folder ``<db>.maps`` beside the database, held by this server alone (a second server
    on the same database is refused with :class:`~swarmtopo.errors.ParameterError`) and cleared
    of what a killed server left there. Call ``service.close()`` when done.
    """
    if read_token and token is None:
        raise ParameterError("--read-token: expected --token-file as well, got no token")
    store = RecordStore(db)
    try:
        service = MapService(domain, BuildParams() if params is None else params, store, rate=rate,
                             refresh_s=refresh_s, metadata={"domain": domain.to_dict(), "source": "swarmtopo serve"},
                             worker=worker, snapshots=snapshot_folder(db))
    except BaseException:
        store.close()
        raise
    return create_app(service, token=token, read_token=read_token, max_body=max_body), service


def serve(domain: Domain, db: str | Path, *, host: str = DEFAULT_HOST, port: int = 8000,
          token_file: str | Path | None = None, read_token: bool = False, params: BuildParams | None = None,
          rate: float = 50.0, max_body: int = MAX_BODY, on_ready: Callable[[], None] | None = None) -> None:
    """Serve the live map of `domain` until interrupted (uvicorn, one process).

    `on_ready` is called once the store, the service and the application are set up, just
    before uvicorn starts (the command line announces the address there, so that a refused
    start says only why).

    Raises
    ------
    ParameterError
        A non-loopback `host` without a token file (uploads would be open to the network), a
        token file that cannot be read, or a database another server is using.
    """
    token = None if token_file is None else load_token(token_file)
    if token is None and not is_loopback(host):
        raise ParameterError(f"--host: expected a loopback address without --token-file (uploads would be open), "
                             f"got {host}")
    import uvicorn  # optional dependency (extra "server"), loaded only when serving

    app, service = make_app(domain, db, params=params, token=token, read_token=read_token, rate=rate,
                            max_body=max_body)
    try:
        if on_ready is not None:
            on_ready()
        uvicorn.run(app, host=host, port=port, log_level="warning", access_log=False)
    finally:
        service.close()
