"""The diagnosis as an HTML fragment for the report (the report stage embeds it as is).

Offers
------
render_html(diagnosis)   a self-contained ``<section>`` (inline styles, text escaped)
"""

from __future__ import annotations

import html

from jitterlab.diagnose.engine import Diagnosis

__all__ = ["render_html"]

_COLOURS = {"consistent": "#1b7f3b", "undetermined": "#9a6a00", "eliminated": "#8a1c1c",
            "pass": "#1b7f3b", "undetermined-test": "#9a6a00", "fail": "#8a1c1c"}


def _fmt_hz(f) -> str:
    return "-" if f is None else f"{f:.3g} Hz"


def _share(v) -> str:
    return f"{100 * v.explained_fraction:.1f} %" if v.bands else "any frequency"


def render_html(diagnosis: Diagnosis, title: str = "Determination of disturbance source") -> str:
    """Render `diagnosis` as an HTML ``<section>``: summary, ranking table, evidence per source.

    Examples
    --------
    >>> from jitterlab.diagnose.engine import Check, Diagnosis, SourceVerdict
    >>> v = SourceVerdict("w", "Wheels <RWA>", "eliminated", 0.0, 0.0, False,
    ...                   (Check("frequency", "fail", True, "0 % in 0.35 Hz"),))
    >>> out = render_html(Diagnosis("hst", (v,), {"V1": 0.1, "V2": None, "V3": None}, {"V1": 1e-7, "V2": 0, "V3": 0}))
    >>> out.startswith('<section class="jitterlab-diagnose"'), "Wheels &lt;RWA&gt;" in out
    (True, True)
    """
    e = html.escape
    rows = []
    for i, v in enumerate(diagnosis.ranking, 1):
        col = _COLOURS[v.verdict]
        rows.append(
            f"<tr><td>{i}</td><td>{e(v.name)}</td>"
            f"<td style=\"color:{col};font-weight:bold\">{e(v.verdict)}</td>"
            f"<td style=\"text-align:right\">{v.score:.3f}</td>"
            f"<td style=\"text-align:right\">{_share(v)}</td></tr>"
        )
    details = []
    for v in diagnosis.ranking:
        items = []
        for c in v.checks:
            col = _COLOURS["undetermined-test" if c.status == "undetermined" else c.status]
            kind = "" if c.necessary else " (supporting)"
            items.append(f"<li><span style=\"color:{col};font-weight:bold\">{e(c.status)}</span> "
                         f"<em>{e(c.test)}{kind}</em>: {e(c.text)}</li>")
        details.append(f"<h4>{e(v.name)}: {e(v.verdict)}</h4><ul>{''.join(items)}</ul>")
    dom = ", ".join(f"{ax} {_fmt_hz(f)}" for ax, f in diagnosis.dominant_frequencies_hz.items())
    rms = ", ".join(f"{ax} {r:.3g} rad/s" for ax, r in diagnosis.disturbance_rms_rad_s.items())
    warn = "".join(f"<li>{e(w)}</li>" for w in diagnosis.warnings)
    return (
        '<section class="jitterlab-diagnose">'
        f"<h3>{e(title)}</h3>"
        f"<p>Catalog <code>{e(diagnosis.catalog)}</code>. Dominant lines: {e(dom)}. "
        f"Disturbance rms (above the noise floor): {e(rms)}.</p>"
        "<table><thead><tr><th>#</th><th>source</th><th>verdict</th><th>score</th>"
        "<th>variance in its bands</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>"
        + "".join(details)
        + (f"<h4>Warnings</h4><ul>{warn}</ul>" if warn else "")
        + "</section>"
    )
