"""Outputs of a calibration: the calibrated scenario TOML and the HTML summary.

The calibrated scenario ``extends`` the original and sets only the fitted keys, each commented
with its estimate, its one-standard-deviation uncertainty, its start and the observations that
set it, so that ``jitterlab run calibrated.toml`` runs the updated model and the file says where
every changed number came from.

Offers
------
calibrated_toml   Calibration + scenario reference -> TOML text
summary_html      Calibration -> HTML text (parameters, residuals before/after, correlation matrix)
write_outputs     both, and ``calibration.json``, into a folder all-or-nothing
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import numpy as np

from jitterlab.calibration.fit import Calibration

__all__ = ["calibrated_toml", "summary_html", "write_outputs"]

_BARE = re.compile(r"^[A-Za-z0-9_\-]+$")


def _tkey(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def _fmt(x: float) -> str:
    return repr(float(x))


def _unc_text(cal: Calibration, j: int) -> str:
    p = cal.parameters[j]
    u = "" if p.unit == "1" else f" {p.unit}"
    est = cal.estimate[j]
    if not cal.identifiable[j] and not np.isfinite(cal.uncertainty[j]):
        return f"{est:.6g}{u}, NOT CONSTRAINED by the observations (left at the fit's value)"
    return f"{est:.6g} ± {cal.uncertainty[j]:.3g}{u} (1 sigma)"


def calibrated_toml(cal: Calibration, scenario, ref: str) -> str:
    """A scenario TOML that extends `ref` with the fitted values.

    Parameters
    ----------
    cal : Calibration
    scenario : jitterlab.config.Scenario
        The scenario that was calibrated (for the other elements of array values).
    ref : str
        How the calibrated file names its parent: a built-in name, or a path (written absolute,
        so that the file may be moved).
    """
    from jitterlab.calibration.spec import overrides_for

    parent = ref if not str(ref).endswith(".toml") else str(Path(ref).resolve())
    over = overrides_for(scenario, [p.key for p in cal.parameters], cal.estimate)
    notes: dict[str, list[str]] = {}
    for j, p in enumerate(cal.parameters):
        src = ", ".join(cal.set_by[j]) if cal.set_by[j] else "no observation"
        line = (f"{p.key.text}: CALIBRATED {_unc_text(cal, j)}; start {p.start:.6g}, bounds "
                f"[{p.lower:.6g}, {p.upper:.6g}]; set by {src}")
        notes.setdefault(p.key.path, []).append(line)
    tables: dict[str, dict[str, object]] = {}
    for path, value in over.items():
        *tbl, leaf = path.split(".")
        tables.setdefault(".".join(tbl), {})[leaf] = (value, path)
    out = [f"name = {json.dumps(scenario.name + '-calibrated')}",
           f"description = {json.dumps(f'{scenario.name} with parameters calibrated by jitterlab calibrate')}",
           f"extends = {json.dumps(parent)}",
           "",
           f"# Calibrated: {len(cal.parameters)} parameter(s) to {len(cal.observations)} observation(s); "
           f"chi2 {cal.chi2_before:.4g} -> {cal.chi2_after:.4g} ({cal.dof} degrees of freedom).",
           "# Each value is an ESTIMATE from this fit; uncertainties are one standard deviation from the "
           "Jacobian at the solution."]
    for w in cal.warnings:
        out.append(f"# WARNING: {w}")
    for tbl in sorted(tables):
        out.append("")
        out.append("[" + ".".join(_tkey(s) for s in tbl.split(".")) + "]")
        for leaf, (value, path) in tables[tbl].items():
            for line in notes.get(path, []):
                out.append(f"# {line}")
            text = ("[" + ", ".join(_fmt(v) for v in value) + "]") if isinstance(value, list) else _fmt(value)
            out.append(f"{_tkey(leaf)} = {text}")
    return "\n".join(out) + "\n"


def _cell_colour(c: float) -> str:
    if not np.isfinite(c):
        return "#eeeeee"
    a = min(1.0, abs(c))
    r, g, b = (255, int(255 * (1 - a)), int(255 * (1 - a))) if c > 0 else (int(255 * (1 - a)), int(255 * (1 - a)), 255)
    return f"rgb({r},{g},{b})"


def summary_html(cal: Calibration, title: str = "calibration") -> str:
    """A self-contained HTML page: parameters, observations with residuals before and after,
    the correlation matrix and the warnings."""
    e = html.escape
    doc = cal.document()
    rows = []
    for p in doc["parameters"]:
        unc = "not constrained" if p["uncertainty"] is None else f"{p['uncertainty']:.4g}"
        rows.append(f"<tr><td>{e(p['key'])}</td><td>{p['start']:.6g}</td><td>{p['value']:.6g}</td><td>{unc}</td>"
                    f"<td>{e(p['unit'])}</td><td>[{p['bounds'][0]:.4g}, {p['bounds'][1]:.4g}]</td>"
                    f"<td>{e(', '.join(p['set_by']))}</td></tr>")
    orows = []
    for o, rb, ra in zip(doc["observations"], doc["residuals_before"], doc["residuals_after"]):
        orows.append(f"<tr><td>{e(o['key'])}</td><td>{o['value']:.6g}</td><td>{o['sigma']:.3g}</td>"
                     f"<td>{o['predicted_before']:.6g}</td><td>{rb:+.3g}</td><td>{o['predicted_after']:.6g}</td>"
                     f"<td>{ra:+.3g}</td><td>{e(o['source'])}</td></tr>")
    names = [p["key"] for p in doc["parameters"]]
    crows = ["<tr><th></th>" + "".join(f"<th>{e(n)}</th>" for n in names) + "</tr>"]
    for n, row in zip(names, cal.correlation):
        crows.append(f"<tr><th>{e(n)}</th>" + "".join(
            f"<td style='background:{_cell_colour(c)}'>{'' if not np.isfinite(c) else f'{c:+.3f}'}</td>" for c in row)
            + "</tr>")
    warn = "".join(f"<li>{e(w)}</li>" for w in doc["warnings"]) or "<li>none</li>"
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{e(title)}</title>
<style>body{{font-family:sans-serif;margin:2em}} table{{border-collapse:collapse;margin-bottom:1.5em}}
td,th{{border:1px solid #999;padding:3px 8px;text-align:right}} td:first-child{{text-align:left}}</style></head>
<body><h1>{e(title)}</h1>
<p>chi2 {doc['chi2_before']:.4g} before, {doc['chi2_after']:.4g} after; {doc['dof']} degrees of freedom;
{doc['n_evaluations']} model evaluations ({doc['n_jacobians']} Jacobians); {e(doc['message'])}</p>
<h2>Parameters (SI; uncertainty one standard deviation)</h2>
<table><tr><th>key</th><th>start</th><th>estimate</th><th>uncertainty</th><th>unit</th><th>bounds</th>
<th>set by</th></tr>{''.join(rows)}</table>
<h2>Observations and residuals ((predicted - observed)/sigma)</h2>
<table><tr><th>key</th><th>observed</th><th>sigma</th><th>predicted before</th><th>residual before</th>
<th>predicted after</th><th>residual after</th><th>source</th></tr>{''.join(orows)}</table>
<h2>Correlation matrix</h2><table>{''.join(crows)}</table>
<h2>Warnings</h2><ul>{warn}</ul>
</body></html>
"""


def write_outputs(cal: Calibration, scenario, ref: str, out_dir, extra: dict | None = None) -> list[Path]:
    """Write ``calibrated.toml``, ``calibration.json`` and ``calibration.html`` into `out_dir`
    (all or nothing, `jitterlab.io.staged_directory`)."""
    from jitterlab.io import staged_directory, to_jsonable

    doc = cal.document()
    if extra:
        doc.update(extra)
    names = ("calibrated.toml", "calibration.json", "calibration.html")
    with staged_directory(out_dir) as stage:
        (stage / names[0]).write_text(calibrated_toml(cal, scenario, ref), encoding="utf-8")
        (stage / names[1]).write_text(json.dumps(to_jsonable(doc), indent=2) + "\n", encoding="utf-8")
        (stage / names[2]).write_text(summary_html(cal, f"{scenario.name}: calibration"), encoding="utf-8")
    return [Path(out_dir) / n for n in names]
