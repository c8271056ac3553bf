"""The HTTP API on a TestClient: uploads, validation, idempotence, auth, limits, reads, restart."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from conftest import TOKEN, auth, records, stored_log
from swarmtopo.errors import LogFormatError
from swarmtopo.logs import RobotLog
from swarmtopo.pipeline import build_map
from swarmtopo.swarm import SimulationParams, simulate


def _post(client, body, **headers):
    return client.post("/v1/records", content=json.dumps(body),
                       headers={"Content-Type": "application/json", **auth(), **headers})


def test_upload_then_map_equals_the_batch_build(app_client, log, domain, params):
    client, service = app_client
    rows = records(log)
    rng = np.random.default_rng(0)
    for part in np.array_split(rng.permutation(len(rows)), 5):
        r = _post(client, [rows[i] for i in part])
        assert r.status_code == 200, r.text
        assert r.json()["duplicates"] == 0
    snap = service.wait_until_current()
    assert snap is not None and snap.records == len(log)
    ref = build_map(stored_log(service), domain, params)
    summary = client.get("/v1/map", headers=auth()).json()
    expect = json.loads(json.dumps(ref.summary(), default=float))
    for key in ("n_obstacles", "verdict", "barcode", "grid", "agvd"):
        assert summary[key] == expect[key], key
    assert summary["log"]["records"] == len(log)
    maps = np.load(io.BytesIO(client.get("/v1/map/maps.npz", headers=auth()).content))
    assert np.array_equal(maps["p_free"], ref.p_free)
    assert np.array_equal(maps["agvd"], ref.agvd.mask)
    geo = client.get("/v1/map/topomap.geojson", headers=auth()).json()
    assert geo["type"] == "FeatureCollection" and geo["features"]
    health = client.get("/v1/health").json()
    assert health["status"] == "ok" and health["records"] == len(log) == health["map_records"]
    assert health["refresher"] is True and health["last_error"] is None


def test_resent_batches_are_idempotent(app_client, log):
    client, service = app_client
    rows = records(log, range(20))
    assert _post(client, rows).json()["accepted"] == 20
    again = _post(client, rows).json()
    assert again == {"accepted": 0, "duplicates": 20, "records": 20}
    assert service.store.count() == 20


def test_csv_uploads_and_the_readers_messages(app_client, log):
    client, service = app_client
    rows = records(log, range(6))
    header = "robot,seq,t,x,y,var_x,cov_xy,var_y"
    lines = [",".join(str(r[c]) for c in header.split(",")) for r in rows]
    r = client.post("/v1/records", content="\n".join([header, *lines]) + "\n",
                    headers={"Content-Type": "text/csv", **auth()})
    assert r.status_code == 200 and r.json()["accepted"] == 6
    bad = lines[:]
    bad[2] = bad[2].replace(str(rows[2]["var_x"]), "-1.0")
    r = client.post("/v1/records", content="\n".join([header, *bad]), headers={"Content-Type": "text/csv", **auth()})
    assert r.status_code == 400
    message = r.json()["error"]
    # the same one-line message as the log reader (RobotLog.from_columns) for the same record
    cols = {c: [float(x.split(",")[j]) for x in bad] for j, c in enumerate(header.split(","))}
    with pytest.raises(LogFormatError) as ref:
        RobotLog.from_columns(cols, source="POST /v1/records", locate=lambda i: f"line {i + 2}")
    assert message == str(ref.value)
    assert "line 4" in message and "\n" not in message
    assert service.store.count() == 6


def test_csv_uploads_are_parsed_in_memory(app_client, log, tmp_path, monkeypatch):
    """No temporary folder and file per upload (there was one before 0.11: a file system write per
    batch), and a header error names the upload, not a file."""
    import tempfile

    client, _ = app_client
    made = []
    real = tempfile.mkdtemp

    def spy(*args, **kwargs):
        path = real(*args, **kwargs)
        made.append(path)
        return path

    monkeypatch.setattr(tempfile, "mkdtemp", spy)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    rows = records(log, range(3))
    header = "robot,seq,t,x,y,var_x,cov_xy,var_y"
    body = "\n".join([header, *(",".join(str(r[c]) for c in header.split(",")) for r in rows)]) + "\n"
    assert client.post("/v1/records", content=body, headers={"Content-Type": "text/csv", **auth()}).status_code == 200
    r = client.post("/v1/records", content="robot,seq,t,x,y\n0,0,0,1,1\n", headers={"Content-Type": "text/csv", **auth()})
    assert r.status_code == 400
    assert r.json()["error"].startswith("POST /v1/records: line 1: missing required column(s) var_x, cov_xy, var_y")
    assert list((tmp_path / "tmp").iterdir()) == []
    assert not [p for p in made if "upload" in p]  # the map's own writes may stage elsewhere; uploads do not


@pytest.mark.parametrize(("body", "match"), [
    ([{"robot": 0, "seq": 0, "t": 0.0, "x": 0.5, "y": 0.5, "var_x": 1e-4, "cov_xy": 0.0}], "missing required field var_y"),
    ([{"robot": 0, "seq": 0, "t": 0.0, "x": "a", "y": 0.5, "var_x": 1e-4, "cov_xy": 0.0, "var_y": 1e-4}],
     "field x: expected a number"),
    ([{"robot": 0.5, "seq": 0, "t": 0.0, "x": 0.5, "y": 0.5, "var_x": 1e-4, "cov_xy": 0.0, "var_y": 1e-4}],
     "field robot: expected a non-negative integer"),
    ([{"robot": 0, "seq": -1, "t": 0.0, "x": 0.5, "y": 0.5, "var_x": 1e-4, "cov_xy": 0.0, "var_y": 1e-4}],
     "field seq"),
    ({"robot": [0]}, "missing required column"),
    ("nope", "expected a list of records"),
])
def test_bad_json_bodies_get_400_and_one_line(app_client, body, match):
    client, service = app_client
    r = _post(client, body)
    assert r.status_code == 400
    assert match in r.json()["error"] and "\n" not in r.json()["error"]
    assert service.store.count() == 0


def test_not_json_and_wrong_type(app_client):
    client, _ = app_client
    r = client.post("/v1/records", content="{", headers={"Content-Type": "application/json", **auth()})
    assert r.status_code == 400 and "not valid JSON" in r.json()["error"]
    r = client.post("/v1/records", content="x", headers={"Content-Type": "image/png", **auth()})
    assert r.status_code == 400 and "content type" in r.json()["error"]


def test_uploads_need_the_token_and_reads_are_open(app_client, log):
    client, _ = app_client
    body = json.dumps(records(log, range(3)))
    assert client.post("/v1/records", content=body).status_code == 401
    r = client.post("/v1/records", content=body, headers={"Authorization": "Bearer wrong"})
    assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
    assert client.get("/v1/map").status_code in (200, 503)  # open reads
    assert client.get("/v1/health").status_code == 200


def test_read_token(tmp_path, domain, params, log):
    from fastapi.testclient import TestClient

    from swarmtopo.server import make_app

    app, service = make_app(domain, tmp_path / "r.db", params=params, token=TOKEN, read_token=True, refresh_s=0.01, worker="thread")
    try:
        with TestClient(app) as client:
            assert _post(client, records(log, range(10))).status_code == 200
            service.wait_until_current()
            for path in ("/v1/map", "/v1/map/maps.npz", "/v1/live", "/v1/plan?start=0.1,0.1&goal=1.9,1.9"):
                assert client.get(path).status_code == 401, path
            assert client.get("/v1/map", headers=auth()).status_code == 200
    finally:
        service.close()


def test_body_size_and_rate_limits(tmp_path, domain, params, log):
    from fastapi.testclient import TestClient

    from swarmtopo.server import make_app

    app, service = make_app(domain, tmp_path / "l.db", params=params, token=TOKEN, rate=2.0, max_body=4000,
                            refresh_s=0.01, worker="thread")
    try:
        with TestClient(app) as client:
            big = records(log, range(60))
            r = _post(client, big)
            assert r.status_code == 413 and "at most 4000 bytes" in r.json()["error"]
            robot0 = [row for row in records(log) if row["robot"] == int(log.robot[0])]
            assert _post(client, robot0[:10]).status_code == 200  # the burst: 5 s x 2 records/s
            r = _post(client, robot0[10:12])
            assert r.status_code == 429 and int(r.headers["retry-after"]) >= 1
            assert service.store.count() == 10
    finally:
        service.close()


def test_plan_and_errors(app_client, domain):
    client, service = app_client
    assert client.get("/v1/map").status_code == 503
    # a swarm that covers the map well enough for a roadmap that keeps the positional-uncertainty
    # margin (the session's 30 robots x 100 s leave no usable edge)
    log = simulate(domain, SimulationParams(n_robots=30, duration=160.0), rng=7)
    assert _post(client, records(log)).status_code == 200
    snap = service.wait_until_current()
    # the two ends of the longest roadmap edge
    from swarmtopo import TopoMap

    graph = TopoMap.load(snap.folder).graph
    u, v, _ = max(graph.edges(data=True), key=lambda e: e[2]["length"])
    start = f"{graph.nodes[u]['x']},{graph.nodes[u]['y']}"
    goal = f"{graph.nodes[v]['x']},{graph.nodes[v]['y']}"
    r = client.get(f"/v1/plan?start={start}&goal={goal}&k=2")
    assert r.status_code == 200, r.text
    doc = r.json()
    assert doc["paths"] and doc["paths"][0]["length"] > 0
    r = client.get("/v1/plan?start=0.15&goal=1.85,1.85")
    assert r.status_code == 400 and "start: expected x,y" in r.json()["error"]
    r = client.get("/v1/plan?start=9,9&goal=1.85,1.85")
    assert r.status_code == 400


def test_restart_rebuilds_from_the_database(tmp_path, domain, params, log):
    from fastapi.testclient import TestClient

    from swarmtopo.server import make_app

    db = tmp_path / "restart.db"
    app, service = make_app(domain, db, params=params, token=TOKEN, refresh_s=0.01, worker="thread")
    with TestClient(app) as client:
        assert _post(client, records(log)).status_code == 200
        first = service.wait_until_current()
        first_maps = dict(np.load(first.folder / "maps.npz"))
    service.close()
    app, service = make_app(domain, db, params=params, token=TOKEN, refresh_s=0.01, worker="thread")
    try:
        snap = service.wait_until_current()
        assert snap is not None and snap.records == len(log)
        again = np.load(snap.folder / "maps.npz")
        assert np.array_equal(again["p_free"], first_maps["p_free"])
        ref = build_map(stored_log(service), domain, params)
        assert np.array_equal(again["p_free"], ref.p_free) and np.array_equal(again["agvd"], ref.agvd.mask)
    finally:
        service.close()


def test_openapi_and_page(app_client):
    client, _ = app_client
    spec = client.get("/openapi.json").json()
    assert {"/v1/records", "/v1/map", "/v1/map/maps.npz", "/v1/map/topomap.geojson", "/v1/plan",
            "/v1/health"} <= set(spec["paths"])
    assert client.get("/docs").status_code == 200
    page = client.get("/")
    assert page.status_code == 200 and "swarmtopo live map" in page.text


def test_estimates_far_outside_the_domain_are_refused(app_client, log):
    client, service = app_client
    rows = records(log, range(5))
    rows[2] = {**rows[2], "x": 40.0}
    r = _post(client, rows)
    assert r.status_code == 400 and "outside the domain" in r.json()["error"]
    assert service.store.count() == 0
