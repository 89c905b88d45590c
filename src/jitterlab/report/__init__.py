"""The HTML report of a chain run: one self-contained file, figures embedded as base64 PNG.

Offers
------
render_html         summary + figures (+ diagnosis fragment, inputs) -> HTML text
write_report        a ChainResult -> ``DIR/figures/*.png`` and ``DIR/report.html`` (atomic)
render_figures      (from `jitterlab.report.figures`) name -> (title, caption, PNG bytes)
build_figures       (from `jitterlab.report.figures`) name -> (title, caption, Figure)
paper_checks        (from `jitterlab.report.paper`) the results-against-the-paper rows
format_value        (from `jitterlab.report.format`) the one number format of tables and legends

The page, in order: header (scenario, source, scenario hash, jitterlab version, date, seed,
stages not run), contents, checks (``summary["checks"]`` with band and predicted/fitted basis
when present, else the paper table), pointing, controllers (margins and |S|), figures with
numbered full captions (one Bode plot of loop gain and |S| per controller), diagnosis, modes,
every summary number per stage as a table, and the inputs (every resolved parameter with unit
and PUB/EST/FIT tag).

The page needs no network and no external file: styles are inline, images are ``data:`` URIs,
and a few lines of script record on ``<body>`` how many figures decoded
(``data-figures-loaded``, ``data-figures-total``) and any script error (``data-errors``), which is
what the headless-browser test reads.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping
from pathlib import Path

from jitterlab.report.figures import FIGURES, build_figures, render_figures
from jitterlab.report.format import format_value, unit_of
from jitterlab.report.paper import PaperCheck, paper_checks

__all__ = ["render_html", "write_report", "render_figures", "build_figures", "paper_checks", "PaperCheck",
           "FIGURES", "format_value"]

_CSS = """
body{font-family:system-ui,Segoe UI,Helvetica,Arial,sans-serif;max-width:72em;margin:2em auto;color:#222;
line-height:1.4;padding:0 1em}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0;display:block;overflow-x:auto;max-width:100%}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}
th{background:#f3f3f3}.pass{color:#176b2c;font-weight:600}.fail{color:#b00020;font-weight:600}
.xfail{color:#8a5a00;font-weight:600}td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.tag{font-size:.8em;padding:0 .3em;border:1px solid #bbb;border-radius:3px;background:#fafafa}
table.meta th{width:12em}table.inputs{font-size:.85em}nav ol{columns:2}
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


def _esc(x) -> str:
    return html.escape(str(x), quote=True)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in text.lower()).strip("-")


def _flatten(part: Mapping, prefix: str = "") -> list[tuple[str, object]]:
    """Nested summary mapping -> (dotted key, leaf value) rows; lists of tables become a count."""
    rows = []
    for k, v in part.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            rows.extend(_flatten(v, key + "."))
        elif isinstance(v, (list, tuple)) and v and any(isinstance(x, Mapping) for x in v):
            rows.append((key, f"{len(v)} entries (see summary.json)"))
        else:
            rows.append((key, v))
    return rows


def _kv_table(part: Mapping, skip=()) -> str:
    rows = []
    for key, v in _flatten({k: v for k, v in part.items() if k not in skip}):
        parts = key.split(".")
        leaf = parts[-1]
        # the unit is named by the key or, for a table of axes (rms_arcsec.V1), by its parent
        unit = next((unit_of(p) for p in reversed(parts) if unit_of(p)), "")
        if any(p.startswith("fraction") or p.endswith("fraction") for p in parts):
            unit, leaf = "", "fraction"
        rows.append(f"<tr><th>{_esc(key)}</th><td class='num'>{_esc(format_value(v, leaf))}</td>"
                    f"<td>{_esc(unit)}</td></tr>")
    return ("<table class='kv'><tr><th>quantity</th><th>value</th><th>unit</th></tr>"
            + "".join(rows) + "</table>")


def _modes_table(modes) -> str:
    if not modes:
        return ""
    head = "<tr><th>#</th><th>frequency [Hz]</th><th>damping ratio</th><th>label</th></tr>"
    rows = []
    for i, m in enumerate(modes):
        if not isinstance(m, Mapping):
            continue
        rows.append(f"<tr><td class='num'>{i + 1}</td><td class='num'>{_esc(format_value(m.get('frequency_hz')))}</td>"
                    f"<td class='num'>{_esc(format_value(m.get('damping_ratio')))}</td>"
                    f"<td>{_esc(m.get('label', ''))}</td></tr>")
    return f"<table>{head}{''.join(rows)}</table>"


def _checks_section(summary: Mapping) -> str:
    """The checks table: ``summary["checks"]`` (id, claim, value, band, basis, verdict) when the
    run carries it, else the paper table of `jitterlab.report.paper`."""
    checks = summary.get("checks")
    if isinstance(checks, list):
        if not checks:
            return "<p class='na'>This scenario declares no reference observations to check against.</p>"
        head = ("<tr><th>id</th><th>claim</th><th>this run</th><th>band</th><th>basis</th><th>verdict</th>"
                "<th>note</th></tr>")
        rows = []
        for c in checks:
            if not isinstance(c, Mapping):
                continue
            band = c.get("band")
            if isinstance(band, (list, tuple)) and len(band) == 2:
                band_txt = f"{format_value(band[0])} … {format_value(band[1])}"
            else:
                band_txt = format_value(band)
            verdict = str(c.get("verdict", "n/a"))
            cls = {"pass": "pass", "fail": "fail", "expected-fail": "xfail"}.get(verdict, "na")
            basis = str(c.get("basis", ""))
            rows.append(f"<tr><td><code>{_esc(c.get('id', ''))}</code></td><td>{_esc(c.get('claim', ''))}</td>"
                        f"<td class='num'>{_esc(format_value(c.get('value')))}</td><td class='num'>{_esc(band_txt)}</td>"
                        f"<td><span class='tag tag-{_esc(_slug(basis))}'>{_esc(basis)}</span></td>"
                        f"<td class='{cls}'>{_esc(verdict)}</td><td>{_esc(c.get('reason', ''))}</td></tr>")
        return ("<p>Each check compares one number of this run with a reference observation; the band is "
                "what counts as agreement. <i>predicted</i>: the model was not tuned to it; <i>fitted</i>: a "
                "parameter was chosen to match it (agreement is then by construction).</p>"
                f"<table>{head}{''.join(rows)}</table>")
    rows = paper_checks(summary)
    cls = {"pass": "pass", "fail": "fail", "n/a": "na"}
    body = "".join(f"<tr><td>{_esc(r.quantity)}</td><td>{_esc(r.paper)}</td>"
                   f"<td>{_esc(r.ours)}</td><td class='{cls[r.status]}'>{_esc(r.status)}</td></tr>" for r in rows)
    return ("<p>Foster, Tinker, Nurre &amp; Till (1995). The bands behind each verdict are stated in "
            "<code>jitterlab.report.paper</code> and docs/paper-checks.md.</p><table><tr><th>quantity</th>"
            f"<th>paper</th><th>this run</th><th>verdict</th></tr>{body}</table>")


def _controllers_section(summary: Mapping) -> str:
    ctl = summary.get("control")
    if not isinstance(ctl, Mapping) or not isinstance(ctl.get("controllers"), Mapping):
        return ""
    fd = list(ctl.get("disturbance_frequencies_hz") or [])
    head = ("<tr><th>controller</th><th>kind</th><th>gain margin [dB]</th><th>at [Hz]</th>"
            "<th>phase margin [deg]</th><th>at [Hz]</th><th>disk margin</th><th>peak |S| [dB]</th>"
            + "".join(f"<th>|S| at {format_value(f)} Hz [dB]</th>" for f in fd)
            + "<th>meets margins</th></tr>")
    rows = []
    for name, c in ctl["controllers"].items():
        if not isinstance(c, Mapping):
            continue
        flown = " (flown)" if name == ctl.get("active") else ""
        s_db = list(c.get("sensitivity_db") or [])
        rows.append(f"<tr><td>{_esc(name)}{_esc(flown)}</td><td>{_esc(c.get('kind', 'pid'))}</td>"
                    + "".join(f"<td class='num'>{_esc(format_value(c.get(k)))}</td>" for k in
                              ("gain_margin_db", "gain_margin_frequency_hz", "phase_margin_deg",
                               "phase_margin_frequency_hz", "disk_margin", "peak_sensitivity_db"))
                    + "".join(f"<td class='num'>{_esc(format_value(v))}</td>" for v in s_db)
                    + f"<td>{_esc(format_value(c.get('meets_margin_requirements')))}</td></tr>")
    req = ctl.get("requirements") or {}
    return ("<p>Loop-at-a-time margins (worst axis), disk margin and sensitivity at the disturbance "
            f"frequencies. Requirements: gain margin ≥ {_esc(format_value(req.get('gain_margin_db')))} dB, phase "
            f"margin ≥ {_esc(format_value(req.get('phase_margin_deg')))} deg. A negative gain margin is the gain "
            "reduction that destabilises a conditionally stable loop.</p>"
            f"<table>{head}{''.join(rows)}</table>")


def _inputs_section(inputs) -> str:
    if not inputs:
        return "<p class='na'>The inputs of this run were not given to the report.</p>"
    head = "<tr><th>parameter</th><th>value</th><th>unit</th><th>tag</th><th>set in</th><th>what</th></tr>"
    rows = []
    for r in inputs:
        val = r.value
        if isinstance(val, Mapping):
            val = ", ".join(f"{k}: {v}" for k, v in val.items()) or "—"
        rows.append(f"<tr><td><code>{_esc(r.key)}</code></td><td class='num'>{_esc(format_value(val))}</td>"
                    f"<td>{_esc(r.unit)}</td><td>{'<span class=tag>' + _esc(r.tag) + '</span>' if r.tag else '—'}</td>"
                    f"<td>{'scenario' if r.set_by_scenario else 'default'}</td>"
                    f"<td>{_esc(r.doc)}{(' <span class=na>(' + _esc(r.source) + ')</span>') if r.source else ''}</td></tr>")
    counts = {t: sum(1 for r in inputs if r.tag == t) for t in ("PUB", "EST", "FIT")}
    return ("<p>Every parameter of the resolved scenario in SI. Tag (from the parameter's definition): "
            f"<b>PUB</b> published or derived from published values ({counts['PUB']}), <b>EST</b> engineering "
            f"estimate ({counts['EST']}), <b>FIT</b> chosen to match an observation ({counts['FIT']}); "
            "— none recorded. A value set in the scenario file carries its reasoning in that file.</p>"
            f"<table class='inputs'>{head}{''.join(rows)}</table>")


def render_html(summary: Mapping, figures: Mapping[str, tuple[str, str, bytes]] | None = None,
                diagnosis_html: str | None = None, title: str | None = None, *, inputs=None,
                generated: str | None = None) -> str:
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
    inputs : list of jitterlab.provenance.ParameterRow, optional
        The resolved scenario (`jitterlab.provenance.resolved_parameters`) for the inputs table.
    generated : str, optional
        Date and time the report was made (default: now, UTC, ISO 8601).

    Examples
    --------
    >>> page = render_html({"scenario": "demo", "orbit": {"period_s": 5815.2}})
    >>> page.startswith("<!DOCTYPE html>") and "5815" in page and "Contents" in page
    True
    """
    import datetime

    figures = figures or {}
    scen = str(summary.get("scenario", "?"))
    title = title or f"jitterlab report: {scen}"
    generated = generated or datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat()
    sections: list[tuple[str, str]] = []

    meta = [("scenario", scen), ("scenario source", summary.get("scenario_source", "—")),
            ("scenario hash", summary.get("scenario_hash", "—")),
            ("jitterlab version", summary.get("jitterlab_version", "—")), ("report generated (UTC)", generated),
            ("seed", summary.get("seed", "—"))]
    missing = summary.get("stages_missing") or []
    reasons = summary.get("stages_missing_reasons") or {}
    if missing:
        meta.append(("stages not run", "; ".join(f"{m} ({reasons.get(m, '')})" for m in missing)))
    head_tbl = "".join(f"<tr><th>{_esc(k)}</th><td>{_esc(v)}</td></tr>" for k, v in meta)

    sections.append(("Checks against reference observations", _checks_section(summary)))
    p = summary.get("pointing")
    if isinstance(p, Mapping):
        body = _kv_table(p, skip=("phases",))
        cmp_ = summary.get("controllers_compared")
        if isinstance(cmp_, Mapping) and cmp_:
            hd = ("<tr><th>controller</th><th>within requirement</th><th>worst window rms [arcsec]</th>"
                  "<th>peak V2 [arcsec]</th><th>peak V3 [arcsec]</th></tr>")
            rows_c = "".join(
                f"<tr><td>{_esc(k)}{' (flown)' if v.get('flown') else ''}</td>"
                f"<td class='num'>{_esc(format_value(v.get('fraction_within_requirement'), 'fraction'))}</td>"
                f"<td class='num'>{_esc(format_value(v.get('worst_window_rms_arcsec')))}</td>"
                f"<td class='num'>{_esc(format_value((v.get('peak_arcsec') or {}).get('V2')))}</td>"
                f"<td class='num'>{_esc(format_value((v.get('peak_arcsec') or {}).get('V3')))}</td></tr>"
                for k, v in cmp_.items() if isinstance(v, Mapping))
            body += ("<h3>The same loads with each controller (jitter before and after)</h3>"
                     f"<table>{hd}{rows_c}</table>")
        sections.append(("Pointing", body))
    ctl = _controllers_section(summary)
    if ctl:
        sections.append(("Controllers", ctl))
    figs = []
    if not figures:
        figs.append("<p class='na'>No figures: the stages that produce them did not run.</p>")
    for i, (name, (ftitle, caption, png)) in enumerate(figures.items(), start=1):
        b64 = base64.b64encode(png).decode("ascii")
        figs.append(f"<figure id='fig-{_esc(name)}' data-figure='{_esc(name)}'><img class='figure' "
                    f"alt='{_esc(ftitle)}' src='data:image/png;base64,{b64}'><figcaption><b>Figure {i}. "
                    f"{_esc(ftitle)}.</b> {_esc(caption)}</figcaption></figure>")
    sections.append(("Figures", "".join(figs)))
    sections.append(("Diagnosis", diagnosis_html if diagnosis_html else
                     "<p class='na'>No diagnosis: simulated telemetry or the diagnose stage was not available "
                     "for this run.</p>"))
    if summary.get("modes"):
        sections.append(("Modes", _modes_table(summary.get("modes"))))
    res = []
    for name in ("orbit", "thermal", "loads", "structure", "control"):
        part = summary.get(name)
        if isinstance(part, Mapping):
            skip = ("modes", "controllers") if name in ("structure", "control") else ("modes",)
            res.append(f"<h3 id='results-{_esc(name)}'>{_esc(name)}</h3>" + _kv_table(part, skip=skip))
    if isinstance(summary.get("dominant_frequencies_hz"), Mapping):
        res.append("<h3>dominant frequencies</h3>" + _kv_table({"dominant_frequencies_hz":
                                                               summary["dominant_frequencies_hz"]}))
    if res:
        sections.append(("Results by stage", "<p>Every number of <code>summary.json</code> per stage "
                         "(lists of tables, such as events, are counted here and listed in the file).</p>"
                         + "".join(res)))
    sections.append(("Inputs", _inputs_section(inputs)))

    toc = "".join(f"<li><a href='#{_slug(t)}'>{_esc(t)}</a></li>" for t, _ in sections)
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<meta name='viewport' content='width=device-width,initial-scale=1'>"
             f"<title>{_esc(title)}</title><style>{_CSS}</style></head><body>",
             f"<header><h1>{_esc(title)}</h1>"]
    if summary.get("description"):
        parts.append(f"<p>{_esc(summary['description'])}</p>")
    parts.append(f"<table class='meta'>{head_tbl}</table></header>")
    parts.append(f"<nav id='contents'><h2>Contents</h2><ol>{toc}</ol></nav>")
    for t, body in sections:
        parts.append(f"<section id='{_slug(t)}'><h2>{_esc(t)}</h2>{body}</section>")
    parts.append(f"<script>{_SCRIPT}</script></body></html>")
    return "\n".join(parts)


def write_report(result, out_dir, *, summary: Mapping | None = None, diagnosis_html: str | None = None,
                 dpi: int = 90, comparisons=None, figures=None, cache=None) -> list[Path]:
    """Write ``figures/<name>.png`` and ``report.html`` for a chain run into `out_dir`.

    `comparisons`: controller name -> ChainResult of the same run with that controller (the
    jitter figure shows them). `figures`: some already rendered at `dpi` (`render_figures`).
    `cache` (`jitterlab.cache.StageCache`): figures rendered before for the same data.
    Every file is written atomically. Returns the paths.
    """
    from jitterlab.io import atomic_path

    from jitterlab.provenance import resolved_parameters

    out_dir = Path(out_dir)
    summary = summary if summary is not None else result.summary()
    figs = render_figures(result, dpi=dpi, comparisons=comparisons, done=figures, cache=cache)
    written = []
    for name, (_, _, png) in figs.items():
        path = out_dir / "figures" / f"{name}.png"
        with atomic_path(path) as tmp:
            tmp.write_bytes(png)
        written.append(path)
    with atomic_path(out_dir / "report.html") as tmp:
        tmp.write_text(render_html(summary, figs, diagnosis_html, inputs=resolved_parameters(result.scenario)),
                       encoding="utf-8")
    written.append(out_dir / "report.html")
    return written
