"""Tables 8.4/8.5 on the bench's straight braking: format, achieved accuracy, the issue's
targets (the ones not met are strict xfails with the measured numbers and the reason), and the
command line end to end."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from contactpatch.evaluate.tables import MetricTable
from contactpatch.studies import friction as ef
from contactpatch.studies.logs import vehicle_from_meta

ROADS = ("asphalt_dry", "asphalt_wet", "cobblestone_dry", "snow")


SEEDS = (0, 1, 2, 3)


@cache
def run(road: str, noise: str = "none", tyre_model: str = "burckhardt", seed: int = 0):
    from contactpatch.bench.simulate import simulate

    return simulate("straight-braking", road=road, noise=noise, tyre_model=tyre_model, seed=seed)


@cache
def table(noise: str = "none", tyre_model: str = "burckhardt", wheels=("fl",), seed: int = 0,
          methods=("rls", "rml_ml")):
    """Rows of every road for the wheels, methods, measured and estimated speed."""
    import pandas as pd

    frames = []
    for r in ROADS:
        sim = run(r, noise, tyre_model, seed)
        d = ef.friction_table(sim.table, sim.meta, methods=methods, wheels=wheels, label=r)
        frames.append(d.assign(seed=seed))
    return pd.concat(frames, ignore_index=True)


@cache
def seeds_table(noise: str = "paper", tyre_model: str = "burckhardt"):
    """RLS rows of every road and wheel over SEEDS."""
    import pandas as pd

    return pd.concat([table(noise, tyre_model, ("fl", "fr", "rl", "rr"), s, ("rls",))
                      for s in SEEDS], ignore_index=True)


def rls(data):
    return data[data["method"] == "RLS"]


def test_evaluate_gives_the_book_table_with_published_numbers_beside():
    sim = run("asphalt_dry")
    tables = ef.friction_tables(sim.table, sim.meta)
    assert len(tables) == 1 and isinstance(tables[0], MetricTable)
    mt = tables[0]
    assert mt.kind == "friction"
    for col in ("true lambda*", "samples", "seconds", "lambda*_hat", "lambda %", "ABS sample",
                "%lambda_ACT", "true mu*", "mu*_hat", "mu %"):
        assert col in mt.data.columns, col
    assert set(mt.data["method"]) == {"OE", "RLS", "RML+ML"}
    assert set(mt.data["v"]) == {"measured", "estimated"}
    assert set(mt.data["wheel"]) == {"fl", "fr", "rl", "rr"}
    assert any("0.0955" in n for n in mt.notes) and any("0.0953" in n for n in mt.notes)
    np.testing.assert_allclose(mt.data["seconds"], mt.data["samples"] * 0.005)
    assert (mt.data["ABS sample"] <= mt.data["samples"]).all()


def test_evaluate_is_empty_without_friction_truth():
    sim = run("asphalt_dry")
    df = sim.table.drop(columns=[c for c in sim.table if c.startswith("true_slip_peak")])
    assert ef.friction_tables(df, sim.meta) == []


ALL = ("fl", "fr", "rl", "rr")
FRONT = ("fl", "fr")
REAR = ("rl", "rr")


def test_rls_noise_free_front_wheels_meet_the_two_percent_target_and_mu_within_one():
    """Issue target, noise-free Burckhardt bench, RLS, front wheels: |lambda %| <= 2 with
    measured and estimated speed (measured -0.49 .. -0.22 %, estimated -1.71 .. -0.93 %) and
    |%lambda_ACT| <= 2 at the book's virtual ABS activation (slip >= 0.08) wherever the
    estimate there is valid, with measured speed (-0.86 .. -0.29 %); with estimated speed the
    dry row is -2.28 % (see the estimated-speed xfail below: the speed estimate, not the
    friction samples). On cobblestone (lambda* = 0.4) the slip reaches 0.08 at 0.2 lambda*,
    where the estimator flags 'no peak' (see the xfail below). |mu %| <= 1 on every wheel
    (measured <= 0.2 %). Rear wheels: see the rear-wheel tests."""
    d = rls(table(wheels=ALL))
    assert len(d) == 32, d
    f = d[d["wheel"].isin(FRONT)]
    assert f["lambda %"].abs().max() <= 2.0, f[["run", "v", "wheel", "lambda %"]]
    ok = f[(f["ABS status"] == "valid") & (f["v"] == "measured")]
    assert len(ok) == 6, ok
    assert ok["%lambda_ACT"].abs().max() <= 2.0, ok[["run", "v", "wheel", "%lambda_ACT"]]
    assert set(f.loc[f["ABS status"] != "valid", "run"]) <= {"cobblestone_dry"}, f
    assert d["mu %"].abs().max() <= 1.0, d[["run", "v", "wheel", "mu %"]]
    assert (d["status"] == "valid").all(), d[["run", "v", "wheel", "status"]]


def test_rls_noise_free_measured_speed_every_wheel_within_one_and_a_half_percent():
    """Issue target met on every wheel with measured speed (noise-free Burckhardt bench, RLS):
    |lambda %| <= 1.5 (worst -0.49 % front wet, -0.47 % rear snow) and
    |%lambda_ACT| <= 1.5 where valid (worst -0.86 % front dry). The margin to the issue's 2 %
    is kept because before the first-order-hold fixes of friction_samples (the SVF
    derivative's (wc dt)^2/12 bias and the half-step lead of the relaxed slip and of the load
    lag) the rear rows were 2.6 % (dry) / 1.7 % (wet): this test fails if one comes back."""
    d = rls(table(wheels=ALL))
    m = d[d["v"] == "measured"]
    assert len(m) == 16, m
    assert m["lambda %"].abs().max() <= 1.5, m[["run", "wheel", "lambda %"]]
    ok = m[m["ABS status"] == "valid"]
    assert len(ok) == 12, ok
    assert ok["%lambda_ACT"].abs().max() <= 1.5, ok[["run", "wheel", "%lambda_ACT"]]


def test_rls_noise_free_rear_wheels_meet_the_two_percent_lambda_target():
    """Issue target on the rear wheels, noise-free Burckhardt bench: |lambda %| <= 2 with
    measured and estimated speed (measured / estimated v: 0.41 / 0.09 % dry, -0.02 / -0.39 %
    wet, 0.33 / -0.13 % cobblestone, -0.47 / -1.64 % snow; was 2.6 / 4.5 % dry before the
    first-order-hold fixes of the friction samples and of the speed filter's ax integration).
    %lambda_ACT with estimated speed: see the xfail below."""
    d = rls(table(wheels=ALL))
    r = d[d["wheel"].isin(REAR)]
    assert r["lambda %"].abs().max() <= 2.0, r[["run", "v", "wheel", "lambda %"]]


@pytest.mark.xfail(strict=True, reason="estimated speed, noise-free: front dry %lambda_ACT "
                   "-2.28 % > 2 % (every other row within 2 %: worst lambda % -1.71 front snow, "
                   "%lambda_ACT -1.52 front wet). Cause: the speed estimate's -9 mm/s offset, "
                   "the reference wheels' free-rolling slip before the brake. The speed "
                   "filter now integrates ax with a first-order hold (trapezoid), which removed "
                   "its -5 mm/s drift over a 10 m/s^2 ramp: rear dry/wet went from lambda % "
                   "2.09 / 0.77, %lambda_ACT 4.84 / 2.09 to 0.09 / -0.39, 0.23 / -0.61; the "
                   "front rows moved the other way (lambda % dry -0.59 -> -1.12, wet -0.65 -> "
                   "-1.31, snow -1.03 -> -1.71; %lambda_ACT dry -2.44 -> -2.28, wet -0.81 -> "
                   "-1.52), so the offset, not the drift, is what is left")
def test_issue_target_rls_noise_free_every_wheel_estimated_speed_two_percent():
    d = rls(table(wheels=ALL))
    e = d[d["v"] == "estimated"]
    assert e["lambda %"].abs().max() <= 2.0
    ok = e[e["ABS status"] == "valid"]
    assert ok["%lambda_ACT"].abs().max() <= 2.0


@pytest.mark.xfail(strict=True, reason="%lambda_ACT read as the book (ABS activated virtually "
                   "at the constant slip 0.08 of METHODS §E while the data continue): on "
                   "cobblestone (lambda* = 0.4) the slip reaches 0.08 at sample 38-40 of 61-85, "
                   "0.2 lambda*, where the running estimate is a flagged 'no peak' lower bound "
                   "(-80 %). A constant threshold below every surface's lambda* cannot also be "
                   "near the peak on all of them (lambda* 0.06-0.4 here; the book's 0.10/0.13)")
def test_issue_target_rls_noise_free_lambda_act_two_percent_every_surface():
    d = rls(table(wheels=FRONT))
    assert d["%lambda_ACT"].abs().max() <= 2.0


def test_lambda_act_is_the_estimate_at_the_constant_slip_threshold_not_the_final_one():
    """Where the slip crosses 0.08 inside the event (dry, wet, cobblestone), the ABS sample is
    that crossing, before the event's end, and %lambda_ACT is the running estimate there
    (differs from lambda %); on snow (lambda* = 0.06) the slip never reaches 0.08 and the
    event's end at the bench's ABS (seen as the release) is used, so the two are equal."""
    from contactpatch.estimators.friction_peak import config_for_log, identify_log

    d = rls(table(wheels=("fl",)))
    sim = run("asphalt_dry")
    # the RLS rows against the RLS identification (a log's default method is now "oe")
    import dataclasses

    opt = dataclasses.replace(config_for_log(sim.meta), method="rls")
    res = identify_log(sim.table, vehicle_from_meta(sim.meta),
                       sim.table["vx_ref"].to_numpy(float), opt)
    ev = next(e for e in res.events if e.wheel == 0)
    lam = res.samples.lam[ev.start:ev.stop, 0]
    k = int(np.argmax(lam >= 0.08)) + 1
    row = d[(d["run"] == "asphalt_dry") & (d["v"] == "measured")].iloc[0]
    assert row["ABS sample"] == k < row["samples"], (row["ABS sample"], k, row["samples"])
    lam_k = ev.track.lam_star[k - 1]
    true_k = float(sim.table["true_slip_peak_fl"].iloc[int(res.samples.index[ev.start + k - 1])])
    assert row["%lambda_ACT"] == pytest.approx(100 * (lam_k - true_k) / true_k)
    crossed = d[d["run"] != "snow"]
    assert (crossed["ABS from"] == "slip >= 0.08").all(), crossed[["run", "ABS from"]]
    assert (crossed["ABS sample"] < crossed["samples"]).all()
    assert (crossed["%lambda_ACT"] != crossed["lambda %"]).all()
    snow = d[d["run"] == "snow"]
    assert (snow["ABS from"] != "slip >= 0.08").all()
    np.testing.assert_allclose(snow["%lambda_ACT"], snow["lambda %"])


@pytest.mark.slow
def test_rls_mu_star_with_paper_noise_over_four_seeds_within_ten_percent():
    """mu* with paper noise, FL, RLS, Burckhardt bench, seeds 0-3, every road, measured and
    estimated speed: |mu %| <= 10 (measured worst per seed 4.7 / 7.9 / 5.5 / 5.3 %; the
    reviewer's 234 / 290 % were the mu(1) extrapolations of defect 1, now flagged lower
    bounds). No estimate is absurd on any wheel: mu*_hat <= 2.5 mu* (measured <= 1.12)."""
    d = seeds_table()
    fl = d[d["wheel"] == "fl"]
    assert len(fl) == 8 * len(SEEDS)
    worst = fl.groupby("seed")["mu %"].agg(lambda x: x.abs().max())
    assert worst.max() <= 10.0, worst.to_dict()
    assert (d["mu*_hat"] <= 2.5 * d["true mu*"]).all(), d[["run", "wheel", "mu*_hat"]]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="mu* within 5 % with paper noise holds for seed 0 only "
                   "(FL worst |mu %| seeds 0-3: 4.7, 7.9, 5.5, 5.3). Part of the same "
                   "information limit as lambda*: mu*_hat is biased low (FL mean over seeds and "
                   "speed sources -3.8 dry, -1.8 wet, -3.6 cobblestone, -2.6 snow %: the "
                   "estimate sits near the end of the data, 0.6-0.7 lambda*, where mu < mu*) "
                   "with a seed-to-seed sd of 1.4 / 2.6 / 4.6 / 1.8 % (all four wheels: sd 6.0 "
                   "/ 3.6 / 7.2 / 5.8 %); bias + 2 sd exceeds 5 % on every surface")
def test_issue_target_rls_mu_star_five_percent_paper_noise_every_seed():
    fl = seeds_table()
    fl = fl[fl["wheel"] == "fl"]
    assert fl["mu %"].abs().max() <= 5.0


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    'measured with paper noise (FL, Burckhardt tyre, seed 0, torques aligned with'
    " the sensors' 50 Hz filter): lambda % / %lambda_ACT (at slip 0.08) = -37/-38 "
    'dry, -37/-39 wet, -23/-80 (flagged no peak at 0.08) cobblestone, -36/-36 snow '
    '(measured v; estimated v within 4 points); seeds 1-2: '
    '-21 .. -52 % or no peak. Bound, not a tuning problem: the output-error '
    "Cramer-Rao sd of lambda* per wheel from the event's wheel speed "
    '(test_friction_bound.py; optimistic: torque, speed, load, relaxation known, '
    '3 unknowns) is 49 % dry, 94 % wet, 38 % cobblestone, 518 % snow of lambda*; '
    'the best of 27 braking-event designs (ramp 0.3-1 s, demand 1.2-2.5 mu* g, '
    'slip-only ABS at 1.5-2.5 lambda*) gives 8.9/6.7/4.1/29 %. With wheel-speed '
    'noise sd = 5/3 % of its peak a <= 100-sample event does not hold the '
    'information for 4 %; that needs about 0.2 % (dry) .. 0.02 % (snow) noise. '
    'The RLS estimate lands near the end of the data (0.6-0.7 lambda*)'
))
def test_issue_target_rls_paper_noise_four_percent():
    d = rls(table("paper"))
    assert d[["lambda %", "%lambda_ACT"]].abs().to_numpy().max() <= 4.0


@pytest.mark.slow
def test_magic_formula_tyre_mu_star_within_six_percent():
    """MF tyre (lambda* from its curve at the current load): the Burckhardt family is a model
    mismatch there; mu* stays within 6 % (measured -2.5 .. -1.4 %), lambda* does not
    (-17 .. -30 %, reported)."""
    d = rls(table("none", "mf"))
    assert len(d) == 8
    assert d["mu %"].abs().max() <= 6.0, d[["run", "v", "mu %"]]
    assert (d["lambda*_hat"] > 0).all() and np.isfinite(d["lambda %"]).all()


def test_friction_study_tabulates_every_surface():
    mt = ef.friction_study(surfaces=("asphalt_dry", "snow"), methods=("rls",), wheels=("fl",))
    assert list(mt.data["run"].unique()) == ["asphalt_dry", "snow"]
    assert mt.kind == "friction" and "burckhardt" in mt.title


def test_cli_estimate_then_evaluate_prints_the_friction_table(tmp_path):
    from typer.testing import CliRunner

    from contactpatch.cli import app
    from contactpatch.io.table import write_table

    sim = run("asphalt_dry")
    log = tmp_path / "braking.parquet"
    write_table(log, sim.table, sim.meta)
    out = tmp_path / "est.parquet"
    runner = CliRunner()
    res = runner.invoke(app, ["estimate", str(log), "--what", "speed,friction", "--out",
                              str(out)])
    assert res.exit_code == 0, res.output
    from contactpatch.io.table import read_table

    est, _ = read_table(out)
    for col in ("est_vx", "est_kappa_fl", "est_slip_peak_fl", "est_mu_peak_fl_sd",
                "est_friction_valid_fl"):
        assert col in est.columns, col
    assert not est.filter(like="est_").isna().any().any()
    assert (est["est_friction_valid_fl"] == 3).iloc[-1]
    res = runner.invoke(app, ["evaluate", str(out)])
    assert res.exit_code == 0, res.output
    assert "Friction peak" in res.output and "speed" in res.output.lower()
    res = runner.invoke(app, ["estimate", str(log), "--what", "friction", "--out", str(out)])
    from contactpatch.errors import InputError

    # refuses to overwrite without --force (main() turns the InputError into exit code 2)
    assert isinstance(res.exception, InputError) and "--force" in str(res.exception)


def _sensor_filtered(road: str):
    """The noise-free log with the paper's 50 Hz output filter on the measured channels only
    (omega, ax, ay, yaw rate, vx_ref; torques unfiltered, as the bench's paper noise does)."""
    from contactpatch.bench.sensors import lowpass

    sim = run(road)
    df = sim.table.copy()
    for c in ("ax", "ay", "yaw_rate", "vx_ref", "omega_fl", "omega_fr", "omega_rl", "omega_rr"):
        df[c] = lowpass(df[c].to_numpy(float), 1000.0, 50.0)
    return df, {**sim.meta, "sensors": {"lowpass_hz": 50.0}}


def test_torques_aligned_with_the_sensor_filter_remove_its_lambda_star_bias():
    """The sensors' 50 Hz filter delays omega by ~4.5 ms but not the brake torque; paired as
    they are, the noise-free RLS lambda* is biased by +5 .. +9 % (measured dry/wet/cobblestone,
    measured v). With the torques through the same filter (``torque_lowpass_hz``, read from the
    log's metadata) the bias goes (measured within 1.5 %; asserted 2.5 %, the noise-free bound
    of this file's other test less the unfiltered run's 0.5 %)."""
    from contactpatch.estimators.friction_peak import FrictionPeakConfig

    aligned, raw = {}, {}
    for road in ("asphalt_dry", "asphalt_wet", "cobblestone_dry"):
        df, meta = _sensor_filtered(road)
        a = ef.friction_table(df, meta, methods=("rls",), wheels=("fl",))
        r = ef.friction_table(df, meta, methods=("rls",), wheels=("fl",),
                              options=FrictionPeakConfig())
        aligned[road] = a["lambda %"].abs().max()
        raw[road] = r["lambda %"].min()
    assert max(aligned.values()) <= 2.5, aligned
    assert min(raw.values()) > 4.0, raw
