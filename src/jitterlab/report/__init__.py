"""The HTML report of a chain run: one self-contained file, figures embedded as base64 PNG.

Offers
------
render_html         summary + figures (+ diagnosis fragment) -> HTML text
write_report        a ChainResult -> ``DIR/figures/*.png`` and ``DIR/report.html`` (atomic)
render_figures      (from `jitterlab.report.figures`) name -> (title, caption, PNG bytes)
paper_checks        (from `jitterlab.report.paper`) the results-against-the-paper rows

The page needs no network and no external file: styles are inline, images are ``data:`` URIs,
and a few lines of script record on ``<body>`` how many figures decoded
(``data-figures-loaded``, ``data-figures-total``) and any script error (``data-errors``), which is
what the headless-browser test reads.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Mapping
from pathlib import Path

from jitterlab.report.figures import FIGURES, render_figures
from jitterlab.report.paper import PaperCheck, paper_checks

__all__ = ["render_html", "write_report", "render_figures", "paper_checks", "PaperCheck", "FIGURES"]

_CSS = """
body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;max-width:60em;margin:2em auto;color:#222;
line-height:1.4;padding:0 1em}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}
th{background:#f3f3f3}.pass{color:#176b2c;font-weight:600}.fail{color:#b00020;font-weight:600}
.na{color:#888}figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9em;color:#555}code{background:#f6f6f6;padding:0 .2em}
"""

_SCRIPT = """
(function(){
  var errors=[];
  window.addEventListener('error',function(e){errors.push(String(e.message||e));
    document.body.setAttribute('data-errors',String(errors.length));});
  window.addEventListener('load',function(){
    var imgs=document.querySelectorAll('img.figure'),ok=0;
    for(var i=0;i<imgs.length;i++){if(imgs[i].complete&&imgs[i].naturalWidth>0){ok++;}}
    document.body.setAttribute('data-figures-total',String(imgs.length));
    document.body.setAttribute('data-figures-loaded',String(ok));
    document.body.setAttribute('data-errors',String(errors.length));
  });
})();
"""


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, Mapping):
        return ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v[:12]) + (", …" if len(v) > 12 else "") + "]"
    return "—" if v is None else str(v)


def _summary_table(name: str, part: Mapping) -> str:
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(_fmt(v))}</td></tr>"
                   for k, v in part.items() if k != "modes")
    return f"<h3>{html.escape(name)}</h3><table>{rows}</table>"


def _modes_table(modes) -> str:
    if not modes:
        return ""
    head = "<tr><th>#</th><th>frequency [Hz]</th><th>damping ratio</th><th>label</th></tr>"
    rows = []
    for i, m in enumerate(modes):
        if not isinstance(m, Mapping):
            continue
        rows.append(f"<tr><td>{i + 1}</td><td>{html.escape(_fmt(m.get('frequency_hz')))}</td>"
                    f"<td>{html.escape(_fmt(m.get('damping_ratio')))}</td>"
                    f"<td>{html.escape(str(m.get('label', '')))}</td></tr>")
    return f"<h2>Modes</h2><table>{head}{''.join(rows)}</table>"


def render_html(summary: Mapping, figures: Mapping[str, tuple[str, str, bytes]] | None = None,
                diagnosis_html: str | None = None, title: str | None = None) -> str:
    """The report page.

    Parameters
    ----------
    summary : Mapping
        The run's ``summary.json`` document.
    figures : Mapping, optional
        name -> (title, caption, PNG bytes), e.g. from `render_figures`.
    diagnosis_html : str, optional
        HTML fragment of the diagnosis (``jitterlab.diagnose``'s renderer), inserted as is;
        without it the section says why it is absent.
    title : str, optional

    Examples
    --------
    >>> page = render_html({"scenario": "demo", "orbit": {"period_s": 5815.2}})
    >>> page.startswith("<!DOCTYPE html>") and "5815.2" in page
    True
    """
    figures = figures or {}
    scen = str(summary.get("scenario", "?"))
    title = title or f"jitterlab report: {scen}"
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<meta name='viewport' content='width=device-width,initial-scale=1'>"
             f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    if summary.get("description"):
        parts.append(f"<p>{html.escape(str(summary['description']))} "
                     f"<span class='na'>({html.escape(str(summary.get('scenario_source', '')))})</span></p>")
    missing = summary.get("stages_missing") or []
    if missing:
        parts.append(f"<p class='na'>Stages not run: {html.escape(', '.join(map(str, missing)))}.</p>")

    # Reference checks the scenario declares (none for a scenario without references).
    rows = paper_checks(summary)
    if rows:
        cls = {"pass": "pass", "fail": "fail", "expected-fail": "na"}
        body = "".join(f"<tr><td>{html.escape(r.quantity)}</td><td>{html.escape(r.paper)}</td>"
                       f"<td>{html.escape(r.ours)}</td><td>{html.escape(r.basis)}</td>"
                       f"<td class='{cls.get(r.status, 'na')}'>{html.escape(r.status)}</td>"
                       f"<td>{html.escape(r.reason)}</td></tr>" for r in rows)
        parts.append("<h2>Reference checks</h2><p>The observations this scenario cites (its "
                     "<code>[references]</code>), each with the band checked; <em>fitted</em> marks a check that an "
                     "estimate was chosen to match.</p><table><tr><th>check</th><th>reference (band)</th>"
                     f"<th>this run</th><th>basis</th><th>verdict</th><th>note</th></tr>{body}</table>")

    # Pointing headline.
    p = summary.get("pointing")
    if isinstance(p, Mapping):
        parts.append("<h2>Pointing</h2>" + _summary_table("pointing", {k: v for k, v in p.items() if k != "phases"}))
    cmp_ = summary.get("controllers_compared")
    if isinstance(cmp_, Mapping) and cmp_:
        head = ("<tr><th>controller</th><th>within requirement</th><th>worst window rms [arcsec]</th>"
                "<th>peak V2 / V3 [arcsec]</th></tr>")
        rows_c = "".join(
            f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_fmt(v.get('fraction_within_requirement')))}</td>"
            f"<td>{html.escape(_fmt(v.get('worst_window_rms_arcsec')))}</td>"
            f"<td>{html.escape(_fmt((v.get('peak_arcsec') or {}).get('V2')))} / "
            f"{html.escape(_fmt((v.get('peak_arcsec') or {}).get('V3')))}</td></tr>" for k, v in cmp_.items())
        parts.append("<h3>The same loads with each controller (jitter before and after)</h3>"
                     f"<table>{head}{rows_c}</table>")
    if isinstance(summary.get("dominant_frequencies_hz"), Mapping):
        parts.append(_summary_table("dominant frequencies [Hz]", summary["dominant_frequencies_hz"]))

    # Figures.
    parts.append("<h2>Figures</h2>")
    if not figures:
        parts.append("<p class='na'>No figures: the stages that produce them did not run.</p>")
    for name, (ftitle, caption, png) in figures.items():
        b64 = base64.b64encode(png).decode("ascii")
        parts.append(f"<figure id='fig-{html.escape(name)}'><img class='figure' alt='{html.escape(ftitle)}' "
                     f"src='data:image/png;base64,{b64}'><figcaption><b>{html.escape(ftitle)}.</b> "
                     f"{html.escape(caption)}</figcaption></figure>")

    # Diagnosis.
    parts.append("<h2>Diagnosis</h2>")
    parts.append(diagnosis_html if diagnosis_html else
                 "<p class='na'>No diagnosis: simulated telemetry or the diagnose stage was not available for "
                 "this run.</p>")

    # Everything else.
    parts.append(_modes_table(summary.get("modes")))
    parts.append("<h2>All results</h2>")
    for name in ("orbit", "thermal", "loads", "structure", "control"):
        part = summary.get(name)
        if isinstance(part, Mapping):
            parts.append(_summary_table(name, part))
    parts.append("<details><summary>summary.json</summary><pre>"
                 + html.escape(json.dumps(summary, indent=1, default=str)[:200000]) + "</pre></details>")
    parts.append(f"<script>{_SCRIPT}</script></body></html>")
    return "\n".join(parts)


def write_report(result, out_dir, *, summary: Mapping | None = None, diagnosis_html: str | None = None,
                 dpi: int = 90, comparisons=None) -> list[Path]:
    """Write ``figures/<name>.png`` and ``report.html`` for a chain run into `out_dir`.

    `comparisons`: controller name -> ChainResult of the same run with that controller (the
    jitter figure shows them). Every file is written atomically. Returns the paths.
    """
    from jitterlab.io import atomic_path

    out_dir = Path(out_dir)
    summary = summary if summary is not None else result.summary()
    figs = render_figures(result, dpi=dpi, comparisons=comparisons)
    written = []
    for name, (_, _, png) in figs.items():
        path = out_dir / "figures" / f"{name}.png"
        with atomic_path(path) as tmp:
            tmp.write_bytes(png)
        written.append(path)
    with atomic_path(out_dir / "report.html") as tmp:
        tmp.write_text(render_html(summary, figs, diagnosis_html), encoding="utf-8")
    written.append(out_dir / "report.html")
    return written
