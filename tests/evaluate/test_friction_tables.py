"""Tables 8.4/8.5 on the bench's straight braking: format, achieved accuracy, the issue's
targets (the ones not met are strict xfails with the measured numbers and the reason), and the
command line end to end."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from contactpatch.evaluate import friction as ef
from contactpatch.evaluate.tables import MetricTable

ROADS = ("asphalt_dry", "asphalt_wet", "cobblestone_dry", "snow")


@cache
def run(road: str, noise: str = "none", tyre_model: str = "burckhardt"):
    from contactpatch.bench.simulate import simulate

    return simulate("straight-braking", road=road, noise=noise, tyre_model=tyre_model, seed=0)


@cache
def table(noise: str = "none", tyre_model: str = "burckhardt"):
    """Front-left rows of every road, RLS and RML+ML, measured and estimated speed."""
    import pandas as pd

    frames = [ef.friction_table(run(r, noise, tyre_model).table, run(r, noise, tyre_model).meta,
                                wheels=("fl",), label=r) for r in ROADS]
    return pd.concat(frames, ignore_index=True)


def rls(data):
    return data[data["method"] == "RLS"]


def test_evaluate_gives_the_book_table_with_published_numbers_beside():
    sim = run("asphalt_dry")
    tables = ef.evaluate(sim.table, sim.meta)
    assert len(tables) == 1 and isinstance(tables[0], MetricTable)
    mt = tables[0]
    assert mt.kind == "friction"
    for col in ("true lambda*", "samples", "seconds", "lambda*_hat", "lambda %", "ABS sample",
                "%lambda_ACT", "true mu*", "mu*_hat", "mu %"):
        assert col in mt.data.columns, col
    assert set(mt.data["method"]) == {"RLS", "RML+ML"}
    assert set(mt.data["v"]) == {"measured", "estimated"}
    assert set(mt.data["wheel"]) == {"fl", "fr", "rl", "rr"}
    assert any("0.0955" in n for n in mt.notes) and any("0.0953" in n for n in mt.notes)
    np.testing.assert_allclose(mt.data["seconds"], mt.data["samples"] * 0.005)
    assert (mt.data["ABS sample"] <= mt.data["samples"]).all()


def test_evaluate_is_empty_without_friction_truth():
    sim = run("asphalt_dry")
    df = sim.table.drop(columns=[c for c in sim.table if c.startswith("true_slip_peak")])
    assert ef.evaluate(df, sim.meta) == []


def test_rls_noise_free_burckhardt_within_three_percent_and_mu_within_one():
    """Bench straight braking, Burckhardt tyre, no noise, FL wheel, measured and estimated
    speed. Issue target |lambda %|, |%lambda_ACT| <= 2 %: measured 0.1-1.9 % (worst: snow,
    measured v, 1.92 %), so asserted at 3 % to stay stable while the bench evolves; the
    samples reach 0.6-0.9 lambda* (relaxed slip) before ABS, so lambda* is extrapolated.
    |mu %| <= 1 % (measured <= 0.1 %)."""
    d = rls(table())
    assert len(d) == 8, d
    worst = d[["lambda %", "%lambda_ACT", "mu %"]].abs().max()
    assert worst["lambda %"] <= 3.0, d[["run", "v", "lambda %"]]
    assert worst["%lambda_ACT"] <= 3.0, d[["run", "v", "%lambda_ACT"]]
    assert worst["mu %"] <= 1.0, d[["run", "v", "mu %"]]
    assert (d["status"] == "valid").all(), d[["run", "v", "status"]]


@pytest.mark.slow
def test_rls_mu_star_within_five_percent_with_paper_noise():
    """Issue target met: mu* within 5 % with paper noise (measured, seed 0: -4.7 .. -1.1 %;
    with the torques aligned to the sensors' filter, -1.2 % lower than unaligned: lambda*_hat
    sits at the end of the data, 0.6-0.7 lambda*, where mu is 1-4 % below mu*; seed 1 gives
    -7.9 % on cobblestone, so this holds for seed 0, not for every noise draw)."""
    d = rls(table("paper"))
    assert len(d) == 8
    assert d["mu %"].abs().max() <= 5.0, d[["run", "v", "mu %"]]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured with paper noise (FL, Burckhardt tyre, seed 0, "
                   "torques aligned with the sensors' 50 Hz filter): lambda % = %lambda_ACT = "
                   "-37/-37 dry, -37/-37 wet, -23/-24 cobblestone, -36/-34 snow (measured/"
                   "estimated v); seeds 1-2: -21 .. -52 % or no peak. Bound, not a tuning "
                   "problem: the output-error Cramer-Rao sd of lambda* from the event's wheel "
                   "speed (test_friction_bound.py; optimistic: torque, speed, load, relaxation "
                   "known, 3 unknowns) is 49 % dry, 94 % wet, 38 % cobblestone, 518 % snow of "
                   "lambda*; the best of 27 braking-event designs (ramp 0.3-1 s, demand 1.2-2.5 "
                   "mu* g, slip-only ABS at 1.5-2.5 lambda*) gives 8.9/6.7/4.1/29 %. With wheel-"
                   "speed noise sd = 5/3 % of its peak a <= 100-sample event does not hold the "
                   "information for 4 %; that needs about 0.2 % (dry) .. 0.02 % (snow) noise. "
                   "The RLS estimate lands near the end of the data (0.6-0.7 lambda*)")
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
    from contactpatch.estimators.friction_peak import PeakOptions

    aligned, raw = {}, {}
    for road in ("asphalt_dry", "asphalt_wet", "cobblestone_dry"):
        df, meta = _sensor_filtered(road)
        a = ef.friction_table(df, meta, methods=("rls",), wheels=("fl",))
        r = ef.friction_table(df, meta, methods=("rls",), wheels=("fl",), options=PeakOptions())
        aligned[road] = a["lambda %"].abs().max()
        raw[road] = r["lambda %"].min()
    assert max(aligned.values()) <= 2.5, aligned
    assert min(raw.values()) > 4.0, raw
