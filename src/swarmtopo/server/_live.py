"""The live page at ``/``: the current ``p_free``, coverage and roadmap, the barcode, the verdict
and the records per robot, refreshed by polling ``/v1/live`` (one small JSON document).

The maps travel as base64 bytes (one per cell, ``round(255 * value)``, rows from the lowest y),
strided down to at most :data:`MAX_SIDE` cells a side; the page draws them on canvases.
"""

from __future__ import annotations

import base64
from typing import TYPE_CHECKING, Any

import numpy as np

from ..pipeline import MapResult

if TYPE_CHECKING:  # the service imports this module
    from ._service import Snapshot

__all__ = ["MAX_SIDE", "PAGE", "live_document", "live_maps"]

#: The largest side, in cells, of the maps sent to the page.
MAX_SIDE = 256


def _bytes(a: np.ndarray) -> str:
    """A (ny, nx) array in [0, 1] as base64 of one byte per cell."""
    q = np.clip(np.rint(np.asarray(a, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)
    return base64.b64encode(np.ascontiguousarray(q).tobytes()).decode("ascii")


def live_maps(result: MapResult) -> dict[str, Any]:
    """The map part of the live document: maps as bytes, barcode, obstacle count, verdict."""
    r = result
    step = max(1, -(-max(r.p_free.shape) // MAX_SIDE))
    sl = (slice(None, None, step), slice(None, None, step))
    ny, nx = r.p_free[sl].shape
    coverage = np.ones(r.p_free.shape) if r.coverage is None else r.coverage
    overlay = np.zeros(r.p_free.shape)
    overlay[r.segmentation.labels > 0] = 0.5
    overlay[r.agvd.mask] = 1.0
    a = r.assessment
    return {
        "shape": [ny, nx], "p_free": _bytes(r.p_free[sl] / max(float(np.max(r.p_free)), 1e-12)),
        "coverage": _bytes(coverage[sl]), "roadmap": _bytes(overlay[sl]),
        "barcode": [] if r.barcode is None else r.barcode.to_list(), "n_obstacles": int(r.n_obstacles),
        "verdict": None if a is None else a.verdict, "verdict_line": None if a is None else a.line(),
    }


def live_document(snap: Snapshot | None, records_per_robot: dict[int, int], accepted: int) -> dict[str, Any]:
    """The JSON the live page polls: the snapshot's maps, barcode and verdict, and the counts."""
    doc: dict[str, Any] = {"records": accepted, "records_per_robot": {str(k): v for k, v in records_per_robot.items()},
                           "version": None if snap is None else snap.version}
    if snap is not None:
        doc.update(snap.live, snapshot_records=snap.records, made_at=snap.made_at)
    return doc


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>swarmtopo live map</title>
<meta name="viewport" content="width=device-width, initial-scale=1"><link rel="icon" href="data:,">
<style>
body{font-family:system-ui,sans-serif;margin:1em;color:#222}
.maps{display:flex;gap:1em;flex-wrap:wrap}
figure{margin:0}canvas{border:1px solid #999;image-rendering:pixelated;width:300px;height:300px}
#barcode{width:620px;height:160px}
table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}
#verdict{font-weight:bold}
</style></head>
<body>
<h1>swarmtopo live map</h1>
<p id="status">waiting for records...</p>
<p id="verdict"></p>
<div class="maps">
<figure><canvas id="p_free" width="1" height="1"></canvas><figcaption>p_free</figcaption></figure>
<figure><canvas id="coverage" width="1" height="1"></canvas><figcaption>coverage</figcaption></figure>
<figure><canvas id="roadmap" width="1" height="1"></canvas><figcaption>roadmap (red) and obstacles (blue)</figcaption></figure>
</div>
<h2>Barcode</h2>
<canvas id="barcode" width="620" height="160"></canvas>
<h2>Records per robot</h2>
<table id="robots"><thead><tr><th>robot</th><th>records</th></tr></thead><tbody></tbody></table>
<script>
"use strict";
let shown = null;
window.swarmtopoToken = new URLSearchParams(location.hash.slice(1)).get("token");
function cells(b64) { const s = atob(b64); const a = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) a[i] = s.charCodeAt(i); return a; }
function draw(id, b64, shape, colour) {
  const c = document.getElementById(id), ny = shape[0], nx = shape[1];
  c.width = nx; c.height = ny;
  const ctx = c.getContext("2d"), img = ctx.createImageData(nx, ny), v = cells(b64);
  for (let iy = 0; iy < ny; iy++) for (let ix = 0; ix < nx; ix++) {
    const rgb = colour(v[iy * nx + ix]), o = 4 * ((ny - 1 - iy) * nx + ix);
    img.data[o] = rgb[0]; img.data[o + 1] = rgb[1]; img.data[o + 2] = rgb[2]; img.data[o + 3] = 255; }
  ctx.putImageData(img, 0, 0);
}
function grey(x) { return [x, x, x]; }
function road(x) { return x > 200 ? [220, 30, 30] : (x > 100 ? [40, 70, 200] : [245, 245, 245]); }
function barcode(bars) {
  const c = document.getElementById("barcode"), ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  const h1 = bars.filter(b => b.dim === 1), n = Math.max(h1.length, 1), h = Math.min(12, (c.height - 10) / n);
  h1.forEach((b, i) => { const x0 = 10 + 600 * b.birth, x1 = 10 + 600 * (b.death === null ? 1 : b.death);
    ctx.fillStyle = b.death === null ? "#c62828" : "#555"; ctx.fillRect(x0, 5 + i * h, Math.max(x1 - x0, 1), h * 0.7); });
}
function robots(counts) {
  const body = document.querySelector("#robots tbody"); body.textContent = "";
  for (const [robot, n] of Object.entries(counts)) { const tr = document.createElement("tr");
    for (const v of [robot, n]) { const td = document.createElement("td"); td.textContent = String(v); tr.appendChild(td); }
    body.appendChild(tr); }
}
async function poll() {
  try {
    const r = await fetch("v1/live", {headers: window.swarmtopoToken ? {Authorization: "Bearer " + window.swarmtopoToken} : {}});
    if (r.ok) {
      const d = await r.json();
      robots(d.records_per_robot);
      document.getElementById("status").textContent = d.version === null ? "waiting for records..." :
        `map ${d.version}: ${d.snapshot_records} of ${d.records} records, ${d.n_obstacles} obstacle(s)`;
      document.body.dataset.records = String(d.snapshot_records || 0);
      if (d.version !== null && d.version !== shown) {
        draw("p_free", d.p_free, d.shape, grey); draw("coverage", d.coverage, d.shape, grey);
        draw("roadmap", d.roadmap, d.shape, road); barcode(d.barcode);
        document.getElementById("verdict").textContent = d.verdict_line || "";
        shown = d.version; document.body.dataset.version = String(d.version);
      }
    }
  } catch (e) { document.getElementById("status").textContent = "server unreachable; retrying"; }
  setTimeout(poll, 1000);
}
poll();
</script></body></html>
"""
