"""Force metrics of DESIGN.md: e_max% and NRMSE% against hand-computed numbers, settling
window, normalisation by the largest force of the kind, axle sums, MetricTable shape."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from _cli import run_cli
from contactpatch.conventions import WHEELS
from contactpatch.evaluate.forces import evaluate, force_metrics


@pytest.fixture
def table():
    t = np.arange(1000) * 1e-3
    cols = {"t": t}
    amps = [1000.0, 2000.0, 500.0, 0.0]  # one wheel carries nothing: no division by zero
    for w, amp in zip(WHEELS, amps, strict=True):
        cols[f"true_fx_{w}"] = amp * np.ones_like(t)
        cols[f"est_fx_{w}"] = cols[f"true_fx_{w}"] + 10.0
        cols[f"true_fy_{w}"] = 1000.0 * np.sin(2 * np.pi * t)
    cols["est_fx_fl"] = cols["est_fx_fl"].copy()
    cols["est_fx_fl"][100] += 1e6  # inside the 0.2 s settling window: ignored
    cols["est_fx_fr"] = cols["true_fx_fr"] + np.where(t > 0.5, 100.0, 0.0)
    cols["est_fy_front"] = cols["true_fy_fl"] + cols["true_fy_fr"] + 40.0
    cols["est_fy_rear"] = cols["true_fy_rl"] + cols["true_fy_rr"]
    return pd.DataFrame(cols)


def test_emax_and_nrmse_match_hand_computed(table):
    m = force_metrics(table)
    ch = m["channels"]
    # S = 2000 N (largest |Fx|), S_rms = 2000 N (largest channel RMS)
    assert ch["est_fx_fl"]["e_max"] == pytest.approx(100 * 10 / 2000)
    assert ch["est_fx_fr"]["e_max"] == pytest.approx(100 * 100 / 2000)
    keep = table["t"] >= 0.2
    frac = ((table["t"] > 0.5) & keep).sum() / keep.sum()
    assert ch["est_fx_fr"]["nrmse"] == pytest.approx(100 * 100 * np.sqrt(frac) / 2000)
    assert ch["est_fx_rr"]["e_max"] == pytest.approx(0.5)
    assert m["kinds"]["fx"]["e_max"] == pytest.approx(5.0)
    # axle: truth = sum of the wheel truths, amplitude 2000 N, RMS 2000/sqrt(2)
    sfy = np.max(np.abs(2000 * np.sin(2 * np.pi * table["t"][keep])))
    assert ch["est_fy_front"]["e_max"] == pytest.approx(100 * 40 / sfy)
    assert ch["est_fy_rear"]["e_max"] == pytest.approx(0.0, abs=1e-9)
    assert "fy_wheel" not in m["kinds"]


def test_evaluate_returns_one_force_table_or_nothing(table):
    tabs = evaluate(table, {"manoeuvre": "step-steer"})
    assert len(tabs) == 1 and tabs[0].kind == "forces"
    d = tabs[0].data
    assert {"e_max %", "NRMSE %", "published e_max %"} <= set(d.columns)
    worst = d[(d["channel"] == "worst") & (d["force"] == "Fx (wheel)")]
    assert float(worst["e_max %"].iloc[0]) == pytest.approx(5.0)
    assert float(worst["published e_max %"].iloc[0]) == 3.5
    assert evaluate(table.drop(columns=[c for c in table if c.startswith("est_fx")]), {}) == []


# ---------------------------------------------------------------------------------------------
# Command line: estimate --what forces, evaluate [--json], a missing channel -> exit 2
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def step_steer_log(tmp_path_factory):
    sim = pytest.importorskip("contactpatch.bench.simulate")
    pytest.importorskip("contactpatch.io.loaders")
    path = tmp_path_factory.mktemp("cli") / "step.parquet"
    res = sim.simulate("step-steer", noise="none")
    from contactpatch.io.table import write_table

    write_table(path, res.table, res.meta)
    return path


def test_cli_estimate_forces_then_evaluate_json(step_steer_log, tmp_path):
    import json

    out = tmp_path / "est.parquet"
    code, so, se = run_cli(["estimate", step_steer_log, "--what", "forces", "--out", out,
                            "--param-error", "m=+10%,Iz=+7%,Lf=+7%"])
    assert code == 0, (so, se)
    code, so, se = run_cli(["evaluate", out, "--json"])
    assert code == 0, (so, se)
    tables = json.loads(so)
    forces = [t for t in tables if t["kind"] == "forces"]
    assert len(forces) == 1
    worst = {r["force"]: r for r in forces[0]["rows"] if r["channel"] == "worst"}
    # the paper's robustness case: Fx within 3.5 %, Fy within 14 %
    assert worst["Fx (wheel)"]["e_max %"] <= 3.5 and worst["Fy (axle)"]["e_max %"] <= 14.0, worst
    code, so, _ = run_cli(["evaluate", out])
    assert code == 0 and "Tyre forces" in so


def test_cli_evaluate_shows_fixed_and_ls_baselines_on_the_same_data(step_steer_log, tmp_path):
    """Issue 4 §3: the force table of ``evaluate`` carries the fixed-forgetting (0.99 per
    sample) and memoryless-LS baselines beside the file's VEF estimate, re-run from the same
    sensor columns with the same believed parameters: each baseline cell equals an
    independent run of the estimator with that method (to 1e-9 %: same code, same data), and
    the VEF cells equal the scores of the file's own est_ columns."""
    import json

    import pandas as pd

    from contactpatch.estimators.forces import ForceConfig, estimate_forces
    from contactpatch.io.table import read_table
    from contactpatch.vehicle.params import load_vehicle

    out = tmp_path / "est.parquet"
    perr = "m=+10%,Iz=+7%,Lf=+7%"
    code, so, se = run_cli(["estimate", step_steer_log, "--what", "forces", "--out", out,
                            "--param-error", perr])
    assert code == 0, (so, se)
    code, so, se = run_cli(["evaluate", out, "--json"])
    assert code == 0, (so, se)
    table = [t for t in json.loads(so) if t["kind"] == "forces"][0]
    rows = {(r["force"], r["channel"]): r for r in table["rows"]}
    assert any("fixed 0.99" in n and "LS" in n for n in table["notes"]), table["notes"]
    df, _ = read_table(out)
    sensors = df[[c for c in df.columns if not c.startswith("est_")]]
    believed = load_vehicle(None).perturbed(m=1.10, iz=1.07, lf=1.07)
    assert force_metrics(df)["kinds"]["fy_axle"]["e_max"] == pytest.approx(
        rows["Fy (axle)", "worst"]["e_max %"], abs=1e-9)
    for label, cfg in (("fixed 0.99", ForceConfig(method="fixed", lam_fixed=10.0503)),
                       ("LS", ForceConfig(method="ls"))):
        est = estimate_forces(sensors, believed, cfg).to_frame(index=sensors.index)
        ref = force_metrics(pd.concat([sensors, est], axis=1))["kinds"]
        for kind, force in (("fx", "Fx (wheel)"), ("fy_axle", "Fy (axle)")):
            got = rows[force, "worst"]
            assert got[f"{label} NRMSE %"] == pytest.approx(ref[kind]["nrmse"], rel=1e-4), (
                label, kind, got, ref[kind])
            assert got[f"{label} e_max %"] == pytest.approx(ref[kind]["e_max"], rel=1e-4)
    # the 0.99 baseline lags: its Fx NRMSE is several times the VEF's on the step steer
    fx = rows["Fx (wheel)", "worst"]
    assert fx["fixed 0.99 NRMSE %"] > 1.5 * fx["NRMSE %"], fx
    code, so, _ = run_cli(["evaluate", out])
    assert code == 0 and "fixed 0.99" in so and "LS" in so, so


def test_cli_missing_channel_exits_2_naming_it(step_steer_log, tmp_path):
    from contactpatch.io.table import read_table, write_table

    df, meta = read_table(step_steer_log)
    bad = tmp_path / "bad.parquet"
    write_table(bad, df.drop(columns=["yaw_rate"]), meta)
    code, so, se = run_cli(["estimate", bad, "--what", "forces", "--out", tmp_path / "x.parquet"])
    assert code == 2 and "yaw_rate" in (se + so), (code, so, se)
    assert not (tmp_path / "x.parquet").exists()


def test_cli_identify_params_recovers_axle_fy_under_param_error(tmp_path):
    """--identify-params on a run with the bench's identification preamble: the paper's
    parameter error (m +10 %, Iz +7 %, Lf +7 %) no longer costs ~12 % of axle Fy."""
    import json

    sim = pytest.importorskip("contactpatch.bench.simulate")
    from contactpatch.io.table import write_table

    res = sim.simulate("step-steer", noise="none", preamble="identification")
    log = tmp_path / "pre.parquet"
    write_table(log, res.table, res.meta)
    worst = {}
    for flag in ([], ["--identify-params"]):
        out = tmp_path / f"est{len(flag)}.parquet"
        code, so, se = run_cli(["estimate", log, "--what", "forces", "--out", out,
                                "--param-error", "m=+10%,Iz=+7%,Lf=+7%", *flag])
        assert code == 0, (so, se)
        code, so, se = run_cli(["evaluate", out, "--json"])
        rows = [t for t in json.loads(so) if t["kind"] == "forces"][0]["rows"]
        worst[bool(flag)] = {r["force"]: r["e_max %"] for r in rows if r["channel"] == "worst"}
    assert worst[True]["Fy (axle)"] <= 5.0 < worst[False]["Fy (axle)"], worst


def test_smart_tyre_per_revolution_tables_are_not_scored_as_forces():
    """A smart-tyre estimate table carries est_fx_ per revolution: evaluate.smart_tyre scores it."""
    import numpy as np
    import pandas as pd

    from contactpatch.evaluate.forces import evaluate

    df = pd.DataFrame({"t": np.arange(10.0), "est_fx_fl": np.ones(10), "true_fx_fl": np.ones(10)})
    assert evaluate(df, {"smart_tyre": {"per_revolution": True}}) == []
    assert evaluate(df, {}) != []


def test_coverage_column_counts_the_samples_inside_two_sd(table):
    """``in 2 sd %``: est_fx_fr is 100 N off after 0.5 s, so with sd 60 N (2 sd = 120 N) it is
    inside everywhere, with sd 40 N (80 N) inside only up to 0.5 s; the kind's "worst" row
    pools its channels; a table without sd columns has no coverage."""
    df = table.copy()
    for w in WHEELS:
        df[f"est_fx_{w}_sd"] = 60.0
    df["est_fx_fr_sd"] = 40.0
    data = evaluate(df, {})[0].data.set_index(["force", "channel"])
    keep = df["t"] >= 0.2
    frac_in = ((df["t"] <= 0.5) & keep).sum() / keep.sum()
    fx = data.xs("fx_fr", level="channel")["in 2 sd %"].iloc[0]
    assert fx == pytest.approx(100 * frac_in)
    assert data.xs("fx_fl", level="channel")["in 2 sd %"].iloc[0] == pytest.approx(100.0)
    worst = data.xs("worst", level="channel")["in 2 sd %"].dropna()
    assert len(worst) == 1 and worst.iloc[0] == pytest.approx(100 * (3 + frac_in) / 4)
    assert np.isnan(data.xs("fy_front", level="channel")["in 2 sd %"].iloc[0])
    assert evaluate(table, {})[0].data.columns.tolist().count("in 2 sd %") == 0
