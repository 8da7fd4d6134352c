"""The static HTML report: one page, plots as PNG files beside it."""

from __future__ import annotations

import html
import math
import platform
import time

from cdmelt.toolkit import __version__, outdir, refdata

from .registry import cases_for

INDEX = "index.html"

CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0;font-size:.85em}
td,th{border:1px solid #ccc;padding:.2em .5em;text-align:left;vertical-align:top}
.pass{color:#0a0}.FAIL{color:#c00;font-weight:bold}.reported{color:#666}
.case{border-top:2px solid #888;margin-top:2em}
img{max-width:100%;border:1px solid #eee}
code{background:#f4f4f4}
"""


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.6g}"
    return html.escape(str(x))


def _case_html(r, wall_s: float) -> str:
    e = html.escape
    status = "pass" if r.passed else "FAIL"
    out = [f'<div class="case" id="{e(r.name)}"><h2>{e(r.name)} <span class="{status}">[{status}]</span></h2>',
           f"<p><b>{e(r.title)}</b></p>"]
    if r.setup:
        out.append(f"<p>{e(r.setup)}</p>")
    if r.error:
        out.append(f'<pre class="FAIL">{e(r.error)}</pre>')
    for scene, physics in r.physics.items():
        items = ", ".join(f"{e(k)}: <b>{e(v)}</b>" for k, v in physics.items())
        out.append(f"<p>Physics switched on by <code>{e(scene)}</code> (cdmelt plan): {items}</p>")
    if r.checks:
        out.append("<table><tr><th>quantity</th><th>model</th><th>value</th><th>reference</th><th>tolerance</th>"
                   "<th>result</th><th>source of the reference</th><th>why this tolerance</th></tr>")
        for c in r.checks:
            out.append(f"<tr><td>{e(c.quantity)}</td><td>{e(c.model)}</td><td>{_fmt(c.value)}</td>"
                       f"<td>{_fmt(c.reference)}</td><td>{e(c.tolerance)}</td><td class=\"{c.kind}\">{c.kind}</td>"
                       f"<td>{e(c.source)}</td><td>{e(c.rationale)}</td></tr>")
        out.append("</table>")
    for t in r.tables:
        head = "".join(f"<th>{e(c)}</th>" for c in t.columns)
        body = "".join("<tr>" + "".join(f"<td>{_fmt(v) if isinstance(v, float) else e(str(v))}</td>" for v in row)
                       + "</tr>" for row in t.rows)
        out.append(f"<p><b>{e(t.title)}</b></p><table><tr>{head}</tr>{body}</table>")
    if r.ledger:
        rows = "".join(f"<tr><td>{e(k)}</td><td>{v:.3g}</td></tr>" for k, v in r.ledger.items())
        out.append(f"<table><tr><th>run</th><th>energy ledger relative error</th></tr>{rows}</table>")
    walls = dict(r.wall_s)
    walls["whole case"] = wall_s
    rows = "".join(f"<tr><td>{e(k)}</td><td>{v:.3g}</td></tr>" for k, v in walls.items())
    out.append(f"<table><tr><th>wall time</th><th>s</th></tr>{rows}</table>")
    for note in r.notes:
        out.append(f"<p>{e(note)}</p>")
    for p in r.plots:
        out.append(f'<p><img src="{e(r.name)}/{e(p)}" alt="{e(p)}"></p>')
    out.append("</div>")
    return "\n".join(out)


def write_index(rep, chart_files: dict[str, list[str]]) -> None:
    e = html.escape
    ok, bad, reported = rep.counts()
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>cdmelt validation ({e(rep.suite)})</title>"
             f"<style>{CSS}</style></head><body>",
             f"<h1>cdmelt validation report — {e(rep.suite)} suite</h1>",
             f"<p>cdmelt {e(__version__)}, Python {e(platform.python_version())}, "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {len(rep.results)} cases, "
             f"<span class='pass'>{ok} checks passed</span>, <span class='FAIL'>{bad} failed</span>, "
             f"{reported} figures reported; {rep.wall_s:.1f} s wall. Table of every check: "
             f"<a href='results.csv'>results.csv</a>.</p>",
             "<table><tr><th>case</th><th>suite</th><th>scenes</th><th>models</th><th>result</th><th>checks</th>"
             "<th>wall [s]</th></tr>"]
    registry = {c.name: c for c in cases_for("full")}
    for r in rep.results:
        status = "pass" if r.passed else "FAIL"
        n = sum(c.passed is not None for c in r.checks)
        c = registry.get(r.name)
        suite, scenes, models = (c.suite, ", ".join(c.scenes), ", ".join(c.models)) if c else ("", "", "")
        parts.append(f"<tr><td><a href='#{e(r.name)}'>{e(r.name)}</a></td><td>{e(suite)}</td><td>{e(scenes)}</td>"
                     f"<td>{e(models)}</td><td class='{status}'>{status}</td>"
                     f"<td>{n}</td><td>{rep.case_wall_s[r.name]:.2f}</td></tr>")
    parts.append("</table>")
    for title, key in (("Speed against accuracy", "speed_accuracy"), ("Stability maps", "stability"),
                       ("Conservation", "conservation")):
        if chart_files.get(key):
            parts.append(f"<h2>{title}</h2>")
            parts.extend(f'<p><img src="{e(f)}" alt="{e(f)}"></p>' for f in chart_files[key])
    parts.append("<h2>Reference data without digitised curves</h2><p>No comparison is made against these thesis "
                 "figures: their curves were not digitised (data/README.md gives the format to add them).</p><ul>")
    parts.extend(f"<li>Figure {e(f)}</li>" for f in refdata.missing_figures())
    parts.append("</ul>")
    parts.extend(_case_html(r, rep.case_wall_s[r.name]) for r in rep.results)
    parts.append("</body></html>")
    outdir.atomic_write_text(rep.out_dir / INDEX, "\n".join(parts))
