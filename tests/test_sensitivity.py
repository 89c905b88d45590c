"""Global sensitivity: Sobol' indices of the Ishigami function against their exact values, a
parameter a jitterlab metric does not depend on, Dask evaluation and resuming, bad input."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from jitterlab.cli import main
from jitterlab.errors import InputError
from jitterlab.sensitivity import (SensitivityStudy, analyse, ishigami, ishigami_indices, make_study, run_study,
                                   sample_matrix)

PI = float(np.pi)


def _ishigami_study(method="sobol", samples=4096):
    # a fourth, dummy input that the function ignores: its indices must vanish
    return SensitivityStudy(name="ishigami", scenario="none", keys=("x1", "x2", "x3", "x4"),
                            bounds=((-PI, PI),) * 4, units=("1",) * 4, metrics=("orbit.y",), method=method,
                            samples=samples, seed=3)


def test_ishigami_sobol_indices_match_exact():
    study = _ishigami_study()
    x = sample_matrix(study)
    res = analyse(study, y=ishigami(x[:, :3]))
    rows = {r["key"]: r for r in res["metrics"]["orbit.y"]["ranking"]}
    exact = ishigami_indices()
    for i, k in enumerate(("x1", "x2", "x3")):
        # N = 4096: the estimators' bootstrap 95 % half-widths are ~0.02-0.04; 0.04 absolute
        # is that sampling error, not a fudge (a wrong estimator is off by 0.1 or more)
        assert rows[k]["S1"] == pytest.approx(exact["S1"][i], abs=0.04)
        assert rows[k]["ST"] == pytest.approx(exact["ST"][i], abs=0.04)
        assert abs(rows[k]["ST"] - exact["ST"][i]) <= 2.5 * rows[k]["ST_conf"] + 1e-3
    assert abs(rows["x4"]["S1"]) < 0.02 and abs(rows["x4"]["ST"]) < 1e-12
    assert [r["key"] for r in res["metrics"]["orbit.y"]["ranking"]][:2] == ["x1", "x2"]   # ST 0.56 > 0.44


def test_ishigami_morris_dummy_is_zero():
    study = _ishigami_study("morris", samples=40)
    x = sample_matrix(study)
    res = analyse(study, y=ishigami(x[:, :3]))
    rows = {r["key"]: r for r in res["metrics"]["orbit.y"]["ranking"]}
    assert rows["x4"]["mu_star"] == 0.0
    assert min(rows[k]["mu_star"] for k in ("x1", "x2", "x3")) > 0.5


PARAMS = ('[[parameter]]\nkey = "orbit.altitude"\nbounds = ["550 km", "650 km"]\n'
          '[[parameter]]\nkey = "orbit.beta"\nbounds = ["0 deg", "40 deg"]\n'
          '[[parameter]]\nkey = "orbit.albedo"\nbounds = [0.2, 0.4]\n')


@pytest.fixture(scope="module")
def client():
    """One Dask cluster of two single-threaded workers for this module's tests, in this process
    (a process cluster costs ~10 s to start; the study and the records are plain data, and
    the same code runs with process workers in `jitterlab sensitivity`)."""
    from distributed import Client

    from jitterlab.sweep import SCHEDULER_KWARGS

    with Client(processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None,
                scheduler_kwargs=dict(SCHEDULER_KWARGS)) as c:
        yield c


def test_jitterlab_metric_on_dask_resumable(tmp_path, client):
    """The eclipse does not depend on the albedo: its indices are zero; the orbit period
    depends on the altitude alone: ST(altitude) ≈ 1. A resumed study recomputes only the
    missing cases and gives the same indices."""
    from jitterlab.sweep import read_store

    p = tmp_path / "p.toml"
    p.write_text(PARAMS)
    study = make_study("hst-1990", p, ["orbit.eclipse_s", "orbit.period_s"], samples=8, seed=1)
    store = tmp_path / "store"
    recs = run_study(study, store, client=client, batch=8)
    first = analyse(study, recs)
    for f in sorted(store.glob("case-*.parquet"))[5:12]:
        f.unlink()
    done = []
    recs2 = run_study(study, store, client=client, resume=True, on_case=done.append)
    assert len(done) == 7 and len(read_store(store)) == study.n_cases
    again = analyse(study, recs2)
    assert again == first
    ecl = {r["key"]: r for r in first["metrics"]["orbit.eclipse_s"]["ranking"]}
    assert ecl["orbit.albedo"]["S1"] == 0.0 and ecl["orbit.albedo"]["ST"] == 0.0
    per = {r["key"]: r for r in first["metrics"]["orbit.period_s"]["ranking"]}
    assert per["orbit.beta"]["ST"] == 0.0 and per["orbit.altitude"]["ST"] > 0.7


def test_cli_outputs_and_json(tmp_path, capsys, client):
    p = tmp_path / "p.toml"
    p.write_text(PARAMS)
    out = tmp_path / "study"
    rc = main(["sensitivity", "hst-1990", "--params", str(p), "--metric", "orbit.eclipse_s", "--samples", "8",
               "--method", "morris", "--scheduler", client.scheduler.address, "--batch", "16", "--out", str(out), "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    ranking = doc["metrics"]["orbit.eclipse_s"]["ranking"]
    assert ranking[-1]["key"] == "orbit.albedo" and ranking[-1]["mu_star"] == 0.0
    assert {"sensitivity.json", "sensitivity.html", "tornado-0.png"} <= {q.name for q in out.iterdir()}


@pytest.mark.parametrize("args, message", [
    (["--samples", "100"], "power of two"),
    (["--method", "fast"], "--method"),
    (["--metric", "orbit.no_such"], "orbit.no_such"),
])
def test_bad_input_exit_2(tmp_path, capsys, args, message):
    p = tmp_path / "p.toml"
    p.write_text(PARAMS)
    rc = main(["sensitivity", "hst-1990", "--params", str(p), "--samples", "8", "--out", str(tmp_path / "s")] + args)
    err = capsys.readouterr().err
    assert rc == 2 and message in err and "Traceback" not in err


def test_unknown_parameter_key(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text(PARAMS.replace("orbit.albedo", "orbit.albedoo"))
    with pytest.raises(InputError, match="orbit.albedoo"):
        make_study("hst-1990", p, ["orbit.eclipse_s"], samples=8)


def test_nested_sobol_study_and_convergence_criterion():
    """The first N/2 (D + 2) cases of a Sobol' study are the study at N/2; on the Ishigami
    function the criterion holds at N = 4096 and fails at N = 16 (intervals as wide as the
    indices)."""
    from jitterlab.sensitivity import convergence, nested_study

    big = _ishigami_study(samples=4096)
    sub = nested_study(big, 2048)
    assert np.array_equal(sample_matrix(big)[:sub.n_cases], sample_matrix(sub))
    x = sample_matrix(big)
    y = ishigami(x[:, :3])
    recs = [{"case_id": i, "metric.0": float(v), "error": ""} for i, v in enumerate(y)]
    conv = convergence(big, recs)
    assert conv["samples"] == [2048, 4096] and conv["metrics"]["orbit.y"]["converged"], conv["metrics"]["orbit.y"]["why"]
    small = convergence(big, recs, samples=16)
    assert not small["metrics"]["orbit.y"]["converged"]
    assert convergence(big, recs, samples=16) == small      # the bootstrap is seeded: reproducible intervals
    # also at seed 0 (SALib leaves its bootstrap unseeded for a seed of 0)
    zero = dataclasses.replace(big, seed=0)
    assert convergence(zero, recs, samples=16) == convergence(zero, recs, samples=16)
    with pytest.raises(InputError, match="power of two"):
        nested_study(big, 3000)


def test_doc_sobol_table_is_the_generated_one():
    """The Sobol' convergence tables in docs/calibration.md are the ones generated from
    docs/sobol-hst-1990.json (examples/sensitivity/sobol_convergence.py)."""
    from pathlib import Path

    from jitterlab.io import marked_block
    from jitterlab.sensitivity import convergence_markdown

    root = Path(__file__).resolve().parents[1]
    conv = json.loads((root / "docs" / "sobol-hst-1990.json").read_text())
    doc = (root / "docs" / "calibration.md").read_text()
    block = marked_block(doc, "<!-- sobol-convergence:start -->", "<!-- sobol-convergence:end -->")
    assert block.strip() == convergence_markdown(conv).strip()


def test_the_docs_reading_of_the_sobol_study_holds_for_its_numbers():
    """What docs/calibration.md says of the hst-1990 study (\"How to read the tables\") is what
    docs/sobol-hst-1990.json holds; a regenerated study that reads otherwise fails here."""
    from pathlib import Path

    from jitterlab.sensitivity import MAX_HALF_WIDTH

    root = Path(__file__).resolve().parents[1]
    conv = json.loads((root / "docs" / "sobol-hst-1990.json").read_text())
    bw, seed = "control.controllers.baseline.bandwidth_hz", "control.sensors.seed"
    static, kinetic, damping = (f"spacecraft.appendages.+V2.{k}" for k in
                                ("drum.static_torque", "drum.kinetic_torque", "damping_ratio"))
    assert conv["samples"] == [64, 128] and conv["noise_keys"] == [seed]
    assert all(m["converged"] for m in conv["metrics"].values())            # "converged ... at N = 128"
    rows = {m: {r["key"]: r for r in conv["metrics"][m]["rows"]} for m in conv["metrics"]}
    worst, frac = rows["pointing.worst_window_rms_arcsec"], rows["pointing.fraction_within_requirement"]
    # "at N = 64 it was not": the rows whose N/2 half-width fails the criterion's width test
    wide = {m: {k for k, r in rs.items() if not (r["ST_conf_half"] < MAX_HALF_WIDTH
                                                 or r["ST_conf_half"] < r["ST_half"] / 3)}
            for m, rs in (("worst", worst), ("frac", frac))}
    assert wide == {"worst": {bw, kinetic}, "frac": {bw, static, kinetic}}
    shrink = [r["ST_conf"] / r["ST_conf_half"] for rs in (worst, frac) for r in rs.values()]
    assert (round(min(shrink), 2), round(max(shrink), 2)) == (0.49, 0.86)  # "between 0.49 and 0.86"
    above = {m: {k for k, r in rs.items() if r["above_noise"]} for m, rs in
             (("worst", worst), ("frac", frac))}
    assert above == {"worst": {bw}, "frac": {bw, static, kinetic}}

    def overlaps_the_seed(rs, k):
        return (rs[k]["ST"] - rs[k]["ST_conf"] <= rs[seed]["ST"] + rs[seed]["ST_conf"]
                and rs[k]["ST"] + rs[k]["ST_conf"] >= rs[seed]["ST"] - rs[seed]["ST_conf"])
    # "the arrays' damping ... for either metric, nor ... the drums' friction for the worst window"
    assert all(overlaps_the_seed(worst, k) for k in (damping, static, kinetic)) and overlaps_the_seed(frac, damping)
    for rs in (worst, frac):
        assert rs[bw]["S1"] - rs[bw]["S1_conf"] > 0                  # clearly positive
        assert rs[damping]["S1"] < rs[damping]["S1_conf"]             # not clearly positive
    assert frac[static]["S1"] - frac[static]["S1_conf"] > 0          # the static torque's S1, clearly positive
    assert all(worst[k]["S1"] < worst[k]["S1_conf"] for k in (static, kinetic))
    assert worst[seed]["ST"] > frac[seed]["ST"]                      # the chaotic share
    assert sum(r["ST"] for r in worst.values()) > 1 and sum(r["ST"] for r in frac.values()) > 1


def test_doc_morris_table_is_the_generated_one_and_its_reading_holds():
    """The Morris tables in docs/calibration.md are generated from docs/morris-hst-1990.json
    (examples/sensitivity/morris_screening.py), and what the docs say of them holds for its
    numbers."""
    from pathlib import Path

    from jitterlab.io import marked_block
    from jitterlab.sensitivity import screening_markdown

    root = Path(__file__).resolve().parents[1]
    res = json.loads((root / "docs" / "morris-hst-1990.json").read_text())
    doc = (root / "docs" / "calibration.md").read_text()
    block = marked_block(doc, "<!-- morris-screening:start -->", "<!-- morris-screening:end -->")
    assert block.strip() == screening_markdown(res).strip()
    bw, seed = "control.controllers.baseline.bandwidth_hz", "control.sensors.seed"
    assert res["method"] == "morris" and res["samples"] == 8 and res["n_cases"] == 80
    assert res["noise_keys"] == [seed] and len(res["parameters"]) == 9
    rows = {m: {r["key"]: r for r in v["ranking"]} for m, v in res["metrics"].items()}
    worst, frac = rows["pointing.worst_window_rms_arcsec"], rows["pointing.fraction_within_requirement"]
    for rs in (worst, frac):
        assert {k for k, r in rs.items() if r["above_noise"]} == {bw}          # "only the bandwidth"
        lo, hi = rs[seed]["mu_star"] - rs[seed]["mu_star_conf"], rs[seed]["mu_star"] + rs[seed]["mu_star_conf"]
        for k, r in rs.items():                                  # "every other row's interval overlaps the seed's"
            if k not in (bw, seed):
                assert r["mu_star"] - r["mu_star_conf"] <= hi and r["mu_star"] + r["mu_star_conf"] >= lo
        for k in ("compensator.static_force", "compensator.kinetic_force"):  # "not inert, not told from the chaos"
            r = rs[f"spacecraft.appendages.+V2.{k}"]
            assert r["mu_star"] > 0 and r["above_noise"] is False
    order = [r["key"] for r in res["metrics"]["pointing.worst_window_rms_arcsec"]["ranking"]]
    drums = [order.index(f"spacecraft.appendages.+V2.drum.{k}") for k in ("static_torque", "kinetic_torque")]
    assert order.index("spacecraft.surfaces.hst_bistem.absorptance") < min(drums)
    assert order.index("spacecraft.appendages.+V2.compensator.static_force") < min(drums)
    assert min(drums) > order.index(seed)                                     # "fall below the seed"


def test_the_study_a_store_holds_is_read_back_and_a_foreign_store_refused(tmp_path):
    """`stored_study` returns the study a store was written for; a folder without ``sweep.json``,
    or a plain sweep's store, is refused with one line naming the file."""
    from jitterlab.sensitivity import stored_study
    from jitterlab.sweep import write_store_meta

    study = _ishigami_study("morris", samples=4)
    (tmp_path / "s").mkdir()
    write_store_meta(tmp_path / "s", study)
    assert stored_study(tmp_path / "s") == study
    with pytest.raises(InputError, match="sweep.json: not the store of a sensitivity study"):
        stored_study(tmp_path)
    (tmp_path / "sweep.json").write_text(json.dumps({"spec": {"kind": "sweep", "name": "x"}}))
    with pytest.raises(InputError, match="not a sensitivity study"):
        stored_study(tmp_path)


def test_the_sobol_parameter_file_keeps_the_screening_files_bounds():
    """examples/sensitivity-hst-1990-sobol.toml says its bounds are those of
    examples/sensitivity-hst-1990.toml: each of its parameters (key, ties, bounds) is the
    screening file's."""
    import tomllib
    from pathlib import Path

    ex = Path(__file__).resolve().parents[1] / "examples"
    table = lambda name: {p["key"]: p for p in tomllib.loads((ex / name).read_text())["parameter"]}  # noqa: E731
    screening, sobol = table("sensitivity-hst-1990.toml"), table("sensitivity-hst-1990-sobol.toml")
    assert len(sobol) == 5 and set(sobol) <= set(screening)
    for key, p in sobol.items():
        assert p == screening[key], key


def test_an_integer_key_is_sampled_and_given_to_the_chain_rounded_down(tmp_path):
    """The sensor-noise seed as a factor (the chaotic slip sequences' realisation): sampled in
    [lower, upper), the chain gets ⌊value⌋, an integer; a fit refuses such a key."""
    from jitterlab.calibration.spec import load_parameters, overrides_for, parse_scenario_key
    from jitterlab.config import load_scenario

    p = tmp_path / "p.toml"
    p.write_text(PARAMS + '[[parameter]]\nkey = "control.sensors.seed"\nbounds = [0, 1000]\n')
    study = make_study("hst-1990", p, ["orbit.eclipse_s"], samples=8, seed=1)
    seeds = sample_matrix(study)[:, 3]
    assert np.all((seeds >= 0) & (seeds < 1000)) and np.unique(np.floor(seeds)).size > 8
    sc = load_scenario("hst-1990")
    over = overrides_for(sc, [parse_scenario_key("control.sensors.seed")], [seeds[0]])
    assert over == {"control.sensors.seed": int(np.floor(seeds[0]))}
    assert load_scenario("hst-1990", overrides=over).control.sensors.seed == int(np.floor(seeds[0]))
    with pytest.raises(InputError, match="control.sensors.seed.*integer.*cannot vary"):
        load_parameters({"parameter": [{"key": "control.sensors.seed", "bounds": [0, 1000]}]}, sc)


def _rough(x1, x2, seed):
    """A deterministic but chaotic term (uniform on [-0.5, 0.5)): any change of an input, the
    seed included, draws an unrelated value, like a chaotic slip sequence."""
    v = np.sin(12.9898 * x1 + 78.233 * x2 + 0.0137 * np.floor(seed)) * 43758.5453
    return v - np.floor(v) - 0.5


def test_a_noise_factor_sets_the_floor_under_every_total_index():
    """f = 2 x1 + 2 h(x1, x2, seed) with h chaotic, uniform on [-0.5, 0.5): Var = 4/3 + 1/3.
    Changing x1, x2 or the seed redraws h, so ST(x2) = ST(seed) = (1/3)/(5/3) = 0.2, ST(x1) = 1,
    S1(x2) = S1(seed) = 0, S1(x1) = 0.8. x1 stands above the noise's ST, x2 (which f does not
    depend on otherwise) does not."""
    from jitterlab.sensitivity import convergence, convergence_markdown

    study = SensitivityStudy(name="rough", scenario="none", keys=("x1", "x2", "seed"),
                             bounds=((-1.0, 1.0), (-1.0, 1.0), (0.0, 1e6)), units=("1",) * 3,
                             metrics=("orbit.y",), samples=2048, seed=5)
    x = sample_matrix(study)
    y = 2 * x[:, 0] + 2 * _rough(x[:, 0], x[:, 1], x[:, 2])
    recs = [{"case_id": i, "metric.0": float(v), "error": ""} for i, v in enumerate(y)]
    conv = convergence(study, recs, noise_keys=["seed"])
    m = conv["metrics"]["orbit.y"]
    rows = {r["key"]: r for r in m["rows"]}
    # N = 2048: bootstrap half-widths ~0.01-0.03; 0.05 absolute is that sampling error
    assert rows["x1"]["ST"] == pytest.approx(1.0, abs=0.05) and rows["x1"]["S1"] == pytest.approx(0.8, abs=0.05)
    for k in ("x2", "seed"):
        assert rows[k]["ST"] == pytest.approx(0.2, abs=0.05) and abs(rows[k]["S1"]) < 0.05
    assert rows["x1"]["above_noise"] is True and rows["x2"]["above_noise"] is False
    assert rows["seed"]["above_noise"] is None and m["noise_ST"] == rows["seed"]["ST"]
    text = convergence_markdown(conv)
    assert "above the noise's ST" in text and "| `seed` |" in text and "(the noise) |" in text
    plain = convergence(study, recs)
    assert all(r["above_noise"] is None for r in plain["metrics"]["orbit.y"]["rows"])
    assert "above the noise" not in convergence_markdown(plain)
    with pytest.raises(InputError, match="noise key 'nope'"):
        convergence(study, recs, noise_keys=["nope"])


def test_a_noise_factor_sets_the_floor_under_every_morris_mu_star():
    """The same f = 2 x1 + 2 h(x1, x2, seed) screened by Morris. A grid step is 2/3 of a
    factor's range and an elementary effect is Δf / (2/3): a step of x1 gives 4 from 2 x1 (the
    deterministic part alone: μ* = 4 exactly, 0 for x2 and the seed), and a step of any factor
    redraws h, 3 (h' − h), whose mean absolute value is 1 for independent uniforms. So μ*(x2)
    ≈ μ*(seed) ≈ 1, and x1 (μ* ≈ 4) stands above the seed's μ* while x2 does not."""
    from jitterlab.sensitivity import screening, screening_markdown

    study = SensitivityStudy(name="rough", scenario="none", keys=("x1", "x2", "seed"),
                             bounds=((-1.0, 1.0), (-1.0, 1.0), (0.0, 1e6)), units=("1",) * 3,
                             metrics=("orbit.y",), method="morris", samples=500, seed=5)
    x = sample_matrix(study)

    def records(y):
        return [{"case_id": i, "metric.0": float(v), "error": ""} for i, v in enumerate(y)]

    exact = {r["key"]: r["mu_star"] for r in screening(study, records(2 * x[:, 0]))["metrics"]["orbit.y"]["ranking"]}
    assert exact["x1"] == pytest.approx(4.0, rel=1e-12) and exact["x2"] == exact["seed"] == 0.0
    res = screening(study, records(2 * x[:, 0] + 2 * _rough(x[:, 0], x[:, 1], x[:, 2])), noise_keys=["seed"])
    m = res["metrics"]["orbit.y"]
    rows = {r["key"]: r for r in m["ranking"]}
    # On a 4-level grid a factor's steps join only 2 pairs of levels, so the 500 effects of one
    # factor redraw h over 32 distinct pairs of the other factors' levels: the standard error of
    # a noise μ* is 0.71/√32 = 0.125, 3 of them. x1's μ* carries that redraw's bias too.
    for k in ("x2", "seed"):
        assert rows[k]["mu_star"] == pytest.approx(1.0, abs=0.375)
    assert rows["x1"]["mu_star"] == pytest.approx(4.0, abs=0.65)   # 3 (h' − h): 1.22/√32, 3 of them
    assert rows["x1"]["above_noise"] is True and rows["x2"]["above_noise"] is False
    assert rows["seed"]["above_noise"] is None and m["noise_mu_star"] == rows["seed"]["mu_star"]
    text = screening_markdown(res)
    assert "above the noise's μ*" in text and "| `seed` |" in text and "(the noise) |" in text
    recs = records(2 * x[:, 0] + 2 * _rough(x[:, 0], x[:, 1], x[:, 2]))
    plain = screening(study, recs)
    assert all(r["above_noise"] is None for r in plain["metrics"]["orbit.y"]["ranking"])
    assert "above the noise" not in screening_markdown(plain)
    with pytest.raises(InputError, match="noise key 'nope'"):
        screening(study, recs, noise_keys=["nope"])
    with pytest.raises(InputError, match="Morris"):
        screening(dataclasses.replace(study, method="sobol", samples=8), recs)


def test_a_resumed_sobol_study_of_twice_the_samples_extends_the_store(tmp_path, client):
    """N = 8 resumed on the store of N = 4 runs only the 4 (D + 2) new cases, keeps the stored
    ones untouched, and gives the indices of an N = 8 study run from scratch; a store of another
    study is still refused."""
    p = tmp_path / "p.toml"
    p.write_text(PARAMS)
    metrics = ["orbit.eclipse_s", "orbit.period_s"]
    small = make_study("hst-1990", p, metrics, samples=4, seed=2)
    store = tmp_path / "store"
    run_study(small, store, client=client, batch=8)
    kept = {f.name: f.read_bytes() for f in store.glob("case-*.parquet")}
    big = make_study("hst-1990", p, metrics, samples=8, seed=2)
    done = []
    recs = run_study(big, store, client=client, resume=True, on_case=done.append, batch=8)
    assert len(done) == big.n_cases - small.n_cases and len(recs) == big.n_cases
    assert all((store / n).read_bytes() == b for n, b in kept.items())
    fresh = run_study(big, tmp_path / "fresh", client=client, batch=8)
    assert analyse(big, recs) == analyse(big, fresh)
    other = make_study("hst-1990", p, metrics, samples=16, seed=3)
    with pytest.raises(InputError, match="different sweep"):
        run_study(other, store, client=client, resume=True)
