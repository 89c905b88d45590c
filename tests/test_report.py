"""The HTML report: renders in headless Chromium with every figure decoded and no script error;
the results-against-the-paper table gives the right verdicts.

The report smoke test (the one plotting test of the suite) uses a synthetic chain result: the
real orbit stage of hst-1990, stand-ins for the thermal, loads, structure and control stages
with datasets of the documented variable names, and the real pointing stage on the stand-in
control history.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess

import numpy as np
import pytest
import xarray as xr

from jitterlab.chain import run_chain
from jitterlab.config import load_scenario
from jitterlab.constants import ARCSEC
from jitterlab.control import control_summary, reference_modal_model
from jitterlab.report import FIGURES, paper_checks, render_html, write_report
from jitterlab.report.figures import (bode_figure, build_figures, caption_of, cg_response_figure,
                                      frequency_response_figure, render_figures)

AX = ("V1", "V2", "V3")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--no-first-run"]


@dataclasses.dataclass(frozen=True)
class _Stage:
    dataset: xr.Dataset | None
    summary: dict = dataclasses.field(default_factory=dict)


def _t(ds_t):
    return {"time": ("time", ds_t, {"units": "s"})}


@pytest.fixture(scope="module")
def full_result():
    from jitterlab.pointing import run_stage as pointing_stage

    sc = load_scenario("hst-1990")
    res = run_chain(sc, until="orbit")
    e = res.orbit.geometry.eclipse
    t = np.arange(0.0, e.period, 0.5)
    # Disturbance after sunrise: 0.1/0.12 Hz beating in V2, 0.6 Hz in V3, decaying over ~3 min.
    since = (t - e.umbra_end) % e.period
    env = np.exp(-since / 180.0)
    att = {"V1": 0.002 * env * np.sin(2 * np.pi * 0.1 * t),
           "V2": 0.1 * env * (np.sin(2 * np.pi * 0.10 * t) + np.sin(2 * np.pi * 0.12 * t)),
           "V3": 0.05 * env * np.sin(2 * np.pi * 0.6 * t)}
    # The control stage's real loop responses (its dataset layout: controller, frequency, axis)
    # on the reference plant, with the synthetic closed-loop attitude beside them.
    ctl = control_summary(sc, {"structure": reference_modal_model(sc.control.reference_plant)})
    ctrl_ds = xr.merge([ctl.dataset, xr.Dataset({f"attitude_{a}": ("time", att[a] * ARCSEC, {"units": "rad"})
                                                 for a in att}, coords=_t(t))])
    grad = 30.0 * np.clip(since / 60.0, 0, 1) * (since < 2000)
    thermal = _Stage(xr.Dataset({"gradient": (("case", "time"), np.vstack([grad, 0.8 * grad]), {"units": "K"})},
                                coords=_t(t) | {"case": ("case", ["seams_away", "seams_toward"])},
                                attrs={"first_light_s": e.umbra_end}))
    tt = np.arange(0.0, 600.0, 0.5)
    qs = 0.5 * np.sin(0.5 * np.pi * np.clip(since / 60, 0, 1))
    rate_tr = np.column_stack([np.zeros_like(tt), 1e-7 * np.sin(2 * np.pi * 0.1 * tt), 1e-8 * np.sin(2 * np.pi * 0.6 * tt)])
    loads = _Stage(xr.Dataset({"force": (("time", "load_dof"), np.column_stack([qs, -qs]), {"units": "N"}),
                               "transition_rate": (("transition_time", "axis"), rate_tr, {"units": "rad/s"})},
                              coords=_t(t) | {"load_dof": ("load_dof", ["+V2/boom-tip:V1", "-V2/boom-tip:V1"]),
                                              "transition_time": ("transition_time", tt), "axis": list(AX)}),
                   summary={"sun_entry_s": e.umbra_end})
    structure = _Stage(None)
    control = _Stage(ctrl_ds, summary=ctl.summary)
    res = dataclasses.replace(res, thermal=thermal, loads=loads, structure=structure, control=control)
    return dataclasses.replace(res, pointing=pointing_stage(sc, {"control": control}), missing=())


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium not installed (.ci/run installs Debian's chromium package)")
    return exe


def _all_figure_names(result):
    return {name for name, _, _ in FIGURES} | {f"bode_{c}" for c in result.control.dataset["controller"].values}


def test_every_figure_renders_from_the_synthetic_run(full_result):
    figs = render_figures(full_result, dpi=40)
    assert set(figs) == _all_figure_names(full_result)
    for name, (_, _, png) in figs.items():
        assert png[:8] == b"\x89PNG\r\n\x1a\n", name
    # Jitter before/after: another controller's run adds a curve (a different image).
    from jitterlab.report.figures import figure_png, jitter_figure

    one = jitter_figure(full_result)
    two = jitter_figure(full_result, {"phase3": full_result})
    assert len(one.axes[0].lines) + 1 == len(two.axes[0].lines)
    assert figure_png(one, dpi=30) != figure_png(two, dpi=30)


def test_figures_come_from_the_cache_only_for_the_same_data(full_result, tmp_path):
    """A figure is read back from the stage cache only when what it shows is the same, every
    array to the bit: the image read back is the one rendered, a changed input re-renders exactly
    the figures that show it, and a damaged entry is a miss."""
    from jitterlab.cache import StageCache

    cold = StageCache(tmp_path)
    fresh = render_figures(full_result, dpi=30, cache=cold)
    assert (cold.figure_hits, cold.figures_stored) == (0, len(fresh)) and len(fresh) > 8
    warm = StageCache(tmp_path)
    assert render_figures(full_result, dpi=30, cache=warm) == fresh
    assert (warm.figure_hits, warm.figures_stored) == (len(fresh), 0)
    only = lambda *names: set(fresh) - set(names)  # noqa: E731  (render_figures' skip)
    # one bit of one gradient sample changed: only the gradient figure shows it
    ds = full_result.thermal.dataset.copy(deep=True)
    g = ds["gradient"].values
    g[0, g.shape[1] // 2] = np.nextafter(g[0, g.shape[1] // 2], np.inf)
    changed = dataclasses.replace(full_result, thermal=_Stage(ds, full_result.thermal.summary))
    c = StageCache(tmp_path)
    got = render_figures(changed, dpi=30, cache=c)
    assert (c.figure_hits, c.figures_stored) == (len(fresh) - 1, 1)
    assert {k: v for k, v in got.items() if k != "gradients"} == {k: v for k, v in fresh.items() if k != "gradients"}
    assert got["gradients"] == render_figures(changed, dpi=30, skip=only("gradients"))["gradients"]  # (same pixels)
    g[:] *= 0.5
    halved = render_figures(changed, dpi=30, cache=StageCache(tmp_path), skip=only("gradients"))["gradients"]
    assert halved == render_figures(changed, dpi=30, skip=only("gradients"))["gradients"] != fresh["gradients"]
    # another resolution is another image
    d = StageCache(tmp_path)
    render_figures(full_result, dpi=20, cache=d, skip=only("jitter"))
    assert (d.figure_hits, d.figures_stored) == (0, 1)
    # a damaged entry is a miss, removed, and rendered again
    for png in tmp_path.glob("figure-*/figure.png"):
        png.write_bytes(png.read_bytes()[:-1])
    e = StageCache(tmp_path)
    assert render_figures(full_result, dpi=30, cache=e, skip=only("illumination")) == {"illumination": fresh["illumination"]}
    assert (e.figure_hits, e.figures_stored) == (0, 1)


def test_every_figure_is_drawn_from_its_data_alone(full_result):
    """The part of each figure that draws sees only the data its key is made of (so a cached
    image cannot hide an input): drawing from a deep copy of the data, with the run gone, gives
    the same image."""
    import copy

    from jitterlab.report.figures import _makers, figure_png

    for name, _, _, data_of, plot in _makers(full_result, None):
        data = data_of()
        assert data is not None, name
        assert figure_png(plot(copy.deepcopy(data)), dpi=20) == figure_png(plot(data), dpi=20), name


def test_report_renders_in_headless_chromium(full_result, tmp_path):
    exe = _chromium()
    written = write_report(full_result, tmp_path, dpi=50, diagnosis_html="<p id='diag'>solar arrays</p>")
    page = tmp_path / "report.html"
    n_fig = len(_all_figure_names(full_result))
    assert page in written and len(list((tmp_path / "figures").glob("*.png"))) == n_fig
    text = page.read_text()
    # self-contained: no external URL in any attribute or style
    assert not re.search(r"""(src|href|action)\s*=\s*['"]?\s*(https?:|//)""", text, re.I)
    assert "url(" not in text and "@import" not in text
    profile = tmp_path / "profile"
    proc = subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--virtual-time-budget=10000",
                           "--enable-logging=stderr", "--v=0", "--dump-dom", page.as_uri()],
                          capture_output=True, text=True, timeout=120)
    body = re.search(r"<body([^>]*)>", proc.stdout)
    assert body, proc.stderr[-2000:]
    attrs = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', body.group(1)))
    # The page's own script counted the decoded images (naturalWidth > 0) and script errors.
    assert attrs.get("figures-total") == str(n_fig)
    assert attrs.get("figures-loaded") == str(n_fig)
    assert attrs.get("errors") == "0"
    # Chromium's console log (what the developer console would show) holds no message from the page
    assert not [ln for ln in proc.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln], proc.stderr[-2000:]
    assert "id=\"diag\"" in proc.stdout
    shot = tmp_path / "shot.png"
    subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--window-size=1280,2400",
                    "--hide-scrollbars", f"--screenshot={shot}", page.as_uri()], capture_output=True, timeout=120)
    assert shot.is_file() and shot.read_bytes()[:4] == b"\x89PNG"
    import matplotlib.image

    img = matplotlib.image.imread(shot)
    assert img.shape[1] == 1280                      # the 1280-px viewport
    # the page is laid out within the viewport: something is drawn (not a blank page) and the
    # right-most 5 % of the width stays background (no table or figure runs off the screen)
    gray = img[..., :3].mean(axis=2)
    assert gray.std() > 0.05
    assert np.all(gray[:, int(0.95 * img.shape[1]):] > 0.95)


def test_html_escapes_scenario_text():
    page = render_html({"scenario": "<script>alert(1)</script>", "orbit": {"note": "a<b"}})
    assert "<script>alert(1)</script>" not in page and "&lt;script&gt;" in page and "a&lt;b" in page


def _rows(doc, scenario="hst-1990"):
    from jitterlab.checks import evaluate_checks
    from jitterlab.config import load_scenario

    checks = evaluate_checks(doc, load_scenario(scenario).references)
    return {r.quantity: r for r in paper_checks({"checks": checks})}


def test_reference_checks_hst_1990_verdicts():
    doc = {"scenario": "hst-1990", "orbit": {"period_s": 5815.2, "penumbra_s": 8.61},
           "thermal": {"max_gradient_K": 29.0},
           "transition_peak_arcsec": {"V1": 0.001, "V2": 0.15, "V3": 0.08},
           "dominant_frequencies_hz": {"V1": 0.1, "V2": 0.11, "V3": 0.45},
           "modes": [{"frequency_hz": 0.0, "label": "rigid x_V1"},
                     {"frequency_hz": 0.11, "label": "-V2 wing out-of-plane 1"},
                     {"frequency_hz": 0.122, "label": "+V2 wing out-of-plane 1"}]}
    r = _rows(doc)
    assert r["transition_peak"].status == "pass" and r["transition_peak"].ours == "0.15"
    assert "band 0.1 … 0.2" in r["transition_peak"].paper
    assert r["dominant_frequency_v2"].status == "pass"
    assert r["dominant_frequency_v3"].status == "fail"   # 0.45 Hz is not the paper's 0.6 Hz
    assert r["wing_mode_split"].status == "pass" and r["wing_mode_split"].basis == "fitted"
    assert r["peak_boom_gradient"].status == "pass" and r["orbital_period"].status == "pass"


def test_reference_check_of_the_identified_modes():
    def row(frac, low):
        doc = {"telemetry_analysis": {"modes": [{"frequency_hz": 0.11}] * 4, "fraction_within_2pct": frac,
                                      "lowest_modes_recovered_1pct": low}}
        return _rows(doc)["modes_recovered"].status

    # hst-1990 declares modes_recovered an expected failure (the flown lines lie below the locked
    # FE model's modes), so a value outside the band reads "expected-fail", one inside "pass"
    assert row(0.75, {"0.1116": True, "0.1244": True}) == "pass"
    assert row(0.5, {"0.1116": True, "0.1244": True}) == "expected-fail"
    assert row(1.0, {"0.1116": True, "0.1244": False}) == "expected-fail"


def test_reference_check_of_the_controller_improvement():
    def row(f1, w1):
        doc = {"controllers_compared": {
            "baseline": {"fraction_within_requirement": 0.06, "worst_window_rms_arcsec": 0.34, "flown": False},
            "phase1": {"fraction_within_requirement": f1, "worst_window_rms_arcsec": w1, "flown": True}}}
        return _rows(doc, "hst-1990-phase1")["improvement_over_baseline"].status

    assert row(0.12, 0.096) == "pass"
    assert row(0.05, 0.096) == "fail" and row(0.12, 0.5) == "fail"
    assert _rows({}, "hst-1990-phase1")["improvement_over_baseline"].ours == "n/a"


def test_reference_checks_missing_numbers_are_not_passes():
    rows = _rows({})
    assert rows and all(r.status in ("fail", "expected-fail") and r.ours == "n/a" for r in rows.values())


def test_reference_checks_hst_1993_limits():
    # the 1993 limits are one check of three parts (tests/test_checks_metrics.py), the third
    # against the run with the sensor noise off: without that run (a stored summary) no verdict passes
    ok = _rows({"pointing": {"fraction_within_requirement": 0.96, "worst_window_rms_arcsec": 0.011}}, "hst-1993")
    assert set(ok) == {"hst1993_requirement", "hst1993_unattenuated_vs_1990_attenuated"}
    assert all(r.ours == "n/a" and r.status in ("fail", "expected-fail") for r in ok.values())
    assert "0.012 arcsec" in ok["hst1993_requirement"].paper


def test_a_scenario_without_references_has_no_verdicts():
    from jitterlab.checks import evaluate_checks
    from jitterlab.config import load_scenario, scenario_from_raw

    raw = {k: v for k, v in load_scenario("hst-1990").raw.items() if k != "references"}
    sc = scenario_from_raw(raw, "no-refs")
    assert sc.references is None and evaluate_checks({"orbit": {"period_s": 1.0}}, sc.references) == []
    page = render_html({"scenario": "no-refs", "checks": []})
    assert "declares no reference observations" in page
    assert "class='pass'" not in page and "class='fail'" not in page and "class='xfail'" not in page
    # the same page with one check does show a verdict (the assertions above can fail)
    one = render_html({"scenario": "refs", "checks": [{"id": "p", "claim": "c", "value": 1.0, "band": [0, 2],
                                                       "basis": "predicted", "verdict": "pass"}]})
    assert "class='pass'" in one and "declares no reference observations" not in one


def test_open_loop_frf_of_a_modal_model():
    """One rigid rotation mode plus one flexible mode sharing the V2 rotation: well above the
    flexible mode |θ/τ|·ω² tends to Σφ² (all modes act as inertia); well below it, to
    φ_rigid² + φ_flex²·ω²/ω_k² → φ_rigid² (the flexible mode is stiff)."""
    from jitterlab.modal import ModalModel
    from jitterlab.report.figures import _modal_frf

    phi = np.zeros((6, 2))
    phi[4] = [0.01, 0.004]  # rot_V2 of the rigid and the 0.1 Hz mode [rad/(kg^½ m)]
    m = ModalModel(frequencies_hz=np.array([0.0, 0.1]), damping_ratio=np.array([0.0, 0.005]),
                   labels=("rigid", "flex"), phi_cg=phi, load_dofs=(), phi_loads=np.zeros((0, 2)))
    f = np.array([1e-3, 10.0])
    H = _modal_frf(m, f)[1] * (2 * np.pi * f) ** 2
    # Relative error of the asymptotes: (f/f_k)² = 1e-4 below, (f_k/f)² = 1e-4 above.
    assert abs(H[0]) == pytest.approx(0.01**2, rel=2e-3)
    assert abs(H[1]) == pytest.approx(0.01**2 + 0.004**2, rel=2e-3)


def test_frequency_response_figure_shows_every_controller_closed_loop(full_result):
    """The control dataset's dims are (controller, frequency, axis, torque_axis): the figure must
    find the frequency dimension by name and plot each controller, not fall back to the
    open-loop plot (which it did when it looked for frequency as the first dimension)."""
    ds = full_result.control.dataset
    fig = frequency_response_figure(full_result)
    assert "no control stage" not in fig.get_suptitle() and "closed loop" in fig.get_suptitle()
    names = [str(c) for c in ds["controller"].values]
    for k, ax in enumerate(fig.axes):
        assert [ln.get_label() for ln in ax.lines] == names
        for c, ln in enumerate(ax.lines):
            want = ds["torque_to_los"].isel(controller=c, axis=k, torque_axis=k).values / ARCSEC
            np.testing.assert_allclose(ln.get_ydata(), want, rtol=1e-12)
    assert fig.axes[0].get_ylabel().startswith("|θ/τ|")


def test_open_loop_frequency_response_says_so(full_result):
    ds = full_result.control.dataset
    no_ctl = dataclasses.replace(full_result, control=_Stage(ds[[v for v in ds.data_vars if "attitude" in v]]),
                                 structure=_Stage(None))
    assert frequency_response_figure(no_ctl) is None      # no structure model either: nothing to show


def test_bode_figure_shows_loop_gain_phase_and_sensitivity_of_that_controller(full_result):
    ds = full_result.control.dataset
    for c, name in enumerate(str(x) for x in ds["controller"].values):
        fig = bode_figure(full_result, name)
        gain, phase, sens = fig.axes
        assert (gain.get_ylabel(), phase.get_ylabel(), sens.get_ylabel()) == ("|L| [dB]", "∠L [deg]", "|S| [dB]")
        assert name in gain.get_title()
        for ax, var in ((gain, "loop_gain_db"), (phase, "loop_phase_deg"), (sens, "sensitivity_db")):
            curves = [ln for ln in ax.lines if ln.get_label() in AX]
            assert [ln.get_label() for ln in curves] == list(AX)
            for k, ln in enumerate(curves):
                want = ds[var].isel(controller=c, axis=k).values
                if var == "loop_phase_deg":  # drawn unwrapped: the same angle modulo 360°
                    np.testing.assert_allclose(np.exp(1j * np.deg2rad(ln.get_ydata())), np.exp(1j * np.deg2rad(want)),
                                               atol=1e-12)
                    assert np.max(np.abs(np.diff(ln.get_ydata()))) < 180.0
                else:
                    np.testing.assert_allclose(ln.get_ydata(), want, rtol=1e-12)
        summ = full_result.control.summary["controllers"][name]
        gm_line = [ln for ln in gain.lines if ln.get_label().startswith("GM")]
        if np.isfinite(summ["gain_margin_frequency_hz"]):
            assert gm_line and gm_line[0].get_xdata()[0] == pytest.approx(summ["gain_margin_frequency_hz"])


def test_captions_are_the_whole_first_paragraph():
    cap = caption_of(cg_response_figure)
    assert "quarter-sine and physics-derived tip forces" in cap and "\n" not in cap


def test_report_page_has_contents_provenance_inputs_and_no_dict_dumps(full_result):
    from jitterlab.provenance import resolved_parameters, scenario_hash

    summary = full_result.summary() | {"jitterlab_version": "9.9.9",
                                       "scenario_hash": scenario_hash(full_result.scenario)}
    figs = {k: (t, c, b"\x89PNG") for k, (t, c, _) in build_figures(full_result).items()}
    page = render_html(summary, figs, inputs=resolved_parameters(full_result.scenario),
                       generated="2026-01-02T03:04:05+00:00")
    for sec in ("Contents", "Checks against reference observations", "Pointing", "Controllers", "Figures",
                "Inputs", "Results by stage"):
        assert f">{sec}</" in page
        assert f"href='#{sec.lower().replace(' ', '-')}'" in page or sec == "Contents"
    assert "9.9.9" in page and summary["scenario_hash"] in page and "2026-01-02T03:04:05" in page
    # the inputs table: every resolved parameter, with unit and tag
    assert "<code>control.sample_rate_hz</code></td><td class='num'>40</td><td>Hz</td><td><span class=tag>PUB</span>" in page
    assert page.count("<tr><td><code>") >= len(resolved_parameters(full_result.scenario))
    # no raw Python reprs of nested data, and fractions in one format
    assert "{'" not in page and "': " not in page
    frac = full_result.pointing.summary["fraction_within_requirement"]
    assert f"{100 * frac:.1f} %" in page and f"{frac:.6g}<" not in page
    assert "Figure 1." in page and caption_of(cg_response_figure) in page


def test_checks_list_is_rendered_with_band_and_basis():
    doc = {"scenario": "x", "checks": [
        {"id": "peak", "claim": "transition peak 0.1-0.2 arcsec", "value": 0.227, "band": [0.1, 0.2],
         "basis": "predicted", "verdict": "fail"},
        {"id": "f1", "claim": "first mode 0.11 Hz", "value": 0.1116, "band": [0.1, 0.12],
         "basis": "fitted", "verdict": "pass"},
        {"id": "phase3", "claim": "95 % within", "value": 0.73, "band": [0.9, 1.0],
         "basis": "predicted", "verdict": "expected-fail"}]}
    page = render_html(doc)
    assert "0.227" in page and "0.1 … 0.2" in page and "0.9 … 1" in page
    assert page.count("tag-predicted") == 2 and page.count("tag-fitted") == 1
    assert "class='fail'>fail<" in page and "class='xfail'>expected-fail<" in page
    assert "Foster, Tinker" not in page          # the list replaces the paper table
    assert "declares no reference" in render_html({"scenario": "x", "checks": []})


def test_a_check_of_several_parts_shows_its_criterion_and_numbers():
    from jitterlab.checks import CRITERIA
    from jitterlab.report.paper import checks_markdown, parse_checks_markdown

    text = "peak window rms: transition 0.116, early day 0.199, night 0.116, last 8 min 0.0554 arcsec; not: x"
    doc = {"scenario": "hst-1990", "checks": [
        {"id": "day_night_pattern", "claim": "transitions largest", "value": text,
         "band": CRITERIA["day_night_pattern"], "basis": "predicted", "verdict": "expected-fail",
         "parts": {"x": False}}]}
    page = render_html(doc)
    assert "early day 0.199" in page and "night &lt; early day" in page and "class='xfail'" in page
    md = checks_markdown([doc])
    assert parse_checks_markdown(md)[("hst-1990", "day_night_pattern")] == (text, "expected-fail")
    assert f"| {CRITERIA['day_night_pattern']} |" in md
