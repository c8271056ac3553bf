"""The HTML of the report: style, tables and the sections that are not figures."""

from __future__ import annotations

import html
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from ..evaluate import evaluation_rows

__all__ = ["CSS", "esc", "evaluation_section", "kv_table", "fmt_value", "parameters_section", "trust_section"]

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:0;
color:#1d1d1f;background:#fafafa;line-height:1.45}
header{background:#23395d;color:#fff;padding:1.2em 2em}
header h1{margin:0 0 .3em 0;font-size:1.5em}
header p{margin:0;opacity:.9}
main{max-width:1100px;margin:0 auto;padding:1em 2em 3em}
nav{margin:1em 0;font-size:.95em}
nav a{margin-right:1em;color:#23395d}
section{background:#fff;border:1px solid #e3e3e3;border-radius:6px;padding:1em 1.5em;margin:1.2em 0}
h2{font-size:1.2em;margin:.2em 0 .6em 0}
figure{margin:0}
figure img{max-width:100%;height:auto;display:block;margin:0 auto}
figcaption{font-size:.9em;color:#555;margin-top:.5em}
table{border-collapse:collapse;font-size:.92em}
td,th{border-bottom:1px solid #e6e6e6;padding:.3em .9em .3em 0;text-align:left;vertical-align:top}
th{color:#444}
td.num{font-variant-numeric:tabular-nums}
.bad{color:#b00020;font-weight:600}
.good{color:#1b7f3b;font-weight:600}
.muted{color:#777}
.cols{display:flex;flex-wrap:wrap;gap:2em}
"""


def esc(v: Any) -> str:
    return html.escape(str(v), quote=True)


def fmt_value(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}" if math.isfinite(v) else "—"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt_value(x) for x in v) if v else "—"
    if isinstance(v, dict):
        return json.dumps(v, sort_keys=True)
    return str(v)


def kv_table(items: Mapping[str, Any]) -> str:
    rows = "".join(f"<tr><th>{esc(k)}</th><td class=num>{esc(fmt_value(v))}</td></tr>" for k, v in items.items())
    return f"<table>{rows}</table>"


def evaluation_section(evaluation: Mapping[str, Any] | None) -> str:
    if evaluation is None:
        return ("<p class=muted>No evaluation: this folder has no <code>evaluation.json</code>. Run "
                "<code>swarmtopo evaluate OUT --domain D</code> (or <code>swarmtopo report OUT --evaluate</code>) "
                "when the true domain is known.</p>")
    rows = []
    for name, text in evaluation_rows(evaluation):
        cls = ""
        if name.startswith("obstacles"):
            cls = "good" if evaluation.get("count_correct") else "bad"
        elif name == "AGVD loops match obstacles":
            cls = "good" if evaluation.get("agvd_topology_ok") else "bad"
        attr = f" class='num {cls}'" if cls else " class=num"
        rows.append(f"<tr><th>{esc(name)}</th><td{attr}>{esc(text)}</td></tr>")
    passages = evaluation.get("passages") or []
    extra = ""
    if passages:
        prow = "".join(
            f"<tr><td>{esc(' – '.join(p.get('sites', [])))}</td><td class=num>{esc(fmt_value(p.get('width_m')))}</td>"
            f"<td class='{'good' if p.get('crossed') else 'bad'}'>{'yes' if p.get('crossed') else 'no'}</td></tr>"
            for p in passages[:8])
        extra = ("<h3>Narrowest passages of the true map</h3><table><tr><th>between</th><th>width [m]</th>"
                 f"<th>AGVD runs through</th></tr>{prow}</table>")
    return f"<table>{''.join(rows)}</table>{extra}"


def parameters_section(summary: Mapping[str, Any]) -> str:
    parts = []
    params = summary.get("parameters") or {}
    parts.append(f"<div><h3>Map building</h3>{kv_table(params)}</div>")
    meta = (summary.get("log") or {}).get("metadata") or {}
    sim = meta.get("parameters") or {}
    if sim:
        sim = dict(sim)
        if "seed" in meta:
            sim["seed"] = meta["seed"]
        parts.append(f"<div><h3>Simulation</h3>{kv_table(sim)}</div>")
    grid = summary.get("grid") or {}
    other = {"grid resolution [m]": grid.get("resolution"), "grid origin [m]": grid.get("origin"),
             "grid shape (ny, nx)": grid.get("shape"), "source": summary.get("source"),
             "swarmtopo version": summary.get("version")}
    log = summary.get("log") or {}
    if log:
        other["log records"] = log.get("records")
        other["robots"] = log.get("robots")
    parts.append(f"<div><h3>Run</h3>{kv_table(other)}</div>")
    timings = summary.get("timings_s") or {}
    if timings:
        parts.append(f"<div><h3>Timings [s]</h3>{kv_table(timings)}{_compile_note(summary)}</div>")
    return f"<div class=cols>{''.join(parts)}</div>"


def _compile_note(summary: Mapping[str, Any]) -> str:
    """Under the stage timings: they leave out numba's compile time, given apart when there was any."""
    compile_s = summary.get("compile_s")
    if compile_s is None:
        return ""
    if float(compile_s) >= 0.05:
        return (f"<p class=muted>Stage times without numba's compile time ({float(compile_s):.1f} s on this run: "
                "the kernels compile once after an install and are cached).</p>")
    return "<p class=muted>Stage times without numba's compile time (none on this run: cached kernels).</p>"


def _verdict_class(verdict: Any) -> str:
    return {"confident": "good", "uncertain": "bad"}.get(str(verdict), "muted")


def _verdict_line(summary: Mapping[str, Any]) -> str:
    """``"confident (0.97): 3 obstacles"``, as ``swarmtopo build`` prints it (without "verdict: ")."""
    conf = summary.get("n_obstacles_confidence")
    n = summary.get("n_obstacles")
    shown = "" if conf is None else f" ({float(conf):.2f})"
    return f"{summary.get('verdict')}{shown}: {n} obstacle" + ("" if n == 1 else "s")


def _distribution_table(summary: Mapping[str, Any]) -> str:
    dist = summary.get("n_obstacles_distribution") or {}
    if not dist:
        return ""
    n = summary.get("n_obstacles")
    rows = "".join(
        f"<tr><td class=num>{esc(k)}{' (reported)' if str(k) == str(n) else ''}</td>"
        f"<td class=num>{float(p):.4f}</td></tr>" for k, p in sorted(dist.items(), key=lambda kv: int(kv[0])))
    return ("<div><h3>Distribution of the number of obstacles</h3><table><tr><th>N_O</th><th>probability</th></tr>"
            f"{rows}</table></div>")


def _table(title: str, headers: tuple[str, ...], rows: Sequence[tuple[str, ...]]) -> str:
    """One titled HTML table of numeric cells (already formatted and escaped)."""
    head = "".join(f"<th>{h}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td class=num>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f"<div><h3>{title}</h3><table><tr>{head}</tr>{body}</table></div>"


def _obstacle_table(summary: Mapping[str, Any]) -> str:
    obstacles = summary.get("obstacles") or []
    if not obstacles:
        return "<div><h3>Obstacles</h3><p class=muted>No obstacle was segmented.</p></div>"
    best = any("estimate_area_m2" in o for o in obstacles)  # evidence builds: both areas

    def areas(o: Mapping[str, Any]) -> tuple[str, ...]:
        keep = f"{float(o.get('area_m2', 0.0)):.4f}"
        if not best:
            return (keep,)
        return (f"{float(o['estimate_area_m2']):.4f}" if "estimate_area_m2" in o else "–", keep)

    rows = [(esc(o.get("label")), f"{float(o['centroid'][0]):.3f}, {float(o['centroid'][1]):.3f}", *areas(o),
             esc(fmt_value(o.get("confidence")))) for o in obstacles]
    heads = ("area, best estimate [m²]", "area, keep-out [m²]") if best else ("area [m²]",)
    return _table("Obstacles", ("label", "centroid x, y [m]", *heads, "confidence"), rows)


def _unknown_table(summary: Mapping[str, Any]) -> str:
    regions = summary.get("unknown_regions") or []
    if not regions:
        return ""
    rows = [(esc(r.get("label")), f"[{float(r['bbox'][0]):.2f}, {float(r['bbox'][1]):.2f}]",
             f"[{float(r['bbox'][2]):.2f}, {float(r['bbox'][3]):.2f}]", f"{float(r.get('area_m2', 0.0)):.4f}",
             esc(fmt_value(r.get("mean_coverage")))) for r in regions]
    return _table("Unknown regions", ("region", "x [m]", "y [m]", "area [m²]", "mean coverage"), rows)


def trust_section(summary: Mapping[str, Any]) -> str:
    """The verdict with its reason and advice, the count's distribution, each obstacle's
    confidence and the unknown regions (``summary.json``'s trust keys)."""
    verdict = summary.get("verdict")
    if verdict is None:
        return ("<p class=muted>No verdict: this folder was built by a version of swarmtopo without "
                "confidence; build it again for a verdict, the coverage and the unknown space.</p>")
    parts = [f"<p class='{_verdict_class(verdict)}'>verdict: {esc(_verdict_line(summary))}</p>"]
    if summary.get("reason"):
        parts.append(f"<p><b>reason:</b> {esc(summary['reason'])}</p>")
    if summary.get("advice"):
        parts.append(f"<p><b>what would help:</b> {esc(summary['advice'])}</p>")
    tables = [_distribution_table(summary), _obstacle_table(summary), _unknown_table(summary)]
    model = summary.get("confidence_model") or {}
    if model:
        tables.append(f"<div><h3>Confidence model</h3>{kv_table(model)}</div>")
    parts.append(f"<div class=cols>{''.join(t for t in tables if t)}</div>")
    return "".join(parts)
