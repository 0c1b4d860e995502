"""Force estimator: recovery of known forces from a synthetic log generated with the
estimator's own model (filter lag is the only error), invalid samples held and flagged,
streaming == batch, F_res option, baselines, missing channel; then the issue's targets on the
bench manoeuvres (step-steer, brake-lane-change, mu-split-lane-change)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from contactpatch.conventions import WHEELS
from contactpatch.errors import InputError
from contactpatch.estimators._conditioning import raw_matrix
from contactpatch.estimators._forces_kernels import OUT
from contactpatch.estimators.forces import (
    DEFAULT_CONFIG,
    ForceConfig,
    ForceEstimator,
    estimate_forces,
    regressor,
    vertical_loads,
)
from contactpatch.evaluate.forces import force_metrics
from contactpatch.runner.forces import run
from contactpatch.vehicle.params import load_vehicle

try:
    from contactpatch.runner import EstimateOptions
except ImportError:  # until contactpatch.runner holds EstimateOptions (the arrows branch)
    from contactpatch.runner import EstimateOptions


def synthetic_log(p, dur: float = 3.0, dt: float = 1e-3, f: float = 0.5) -> pd.DataFrame:
    """A 'lane change' at f [Hz]: delta = 0.03 sin, Fx braking +- 800 N, Fy_f 5 kN, Fy_r 3 kN."""
    t = np.arange(int(round(dur / dt))) * dt
    s = np.sin(2 * np.pi * f * t)
    delta = 0.03 * s
    fx = np.stack([-1500 - 800 * s, -1500 + 800 * s, -600 + 300 * s, -600 - 300 * s], 1)
    fyf = 5000 * s
    fyr = 3000 * np.sin(2 * np.pi * f * t - 0.3)
    a = np.column_stack([fx, fyf, fyr])
    y3 = np.einsum("kpn,kn->kp", np.stack([regressor(d, p)[:3] for d in delta]), a)
    ax, ay, rdot = y3.T
    r = np.cumsum(rdot) * dt
    v = 27.0 + np.cumsum(ax) * dt
    omega = np.tile(v[:, None] / p.rw, (1, 4))
    omega_dot = np.tile((ax / p.rw)[:, None], (1, 4))
    fz = vertical_loads(ax, ay, p)
    net = p.jw * omega_dot + p.rw * fx + p.f_roll * fz * p.rw
    cols = {"t": t, "steer_angle": delta, "yaw_rate": r, "ax": ax, "ay": ay}
    for i, w in enumerate(WHEELS):
        cols[f"omega_{w}"] = omega[:, i]
        cols[f"drive_torque_{w}"] = np.maximum(net[:, i], 0)
        cols[f"brake_torque_{w}"] = np.maximum(-net[:, i], 0)
        cols[f"true_fx_{w}"] = fx[:, i]
        cols[f"true_fz_{w}"] = fz[:, i]
    share_f = fz[:, 0] / (fz[:, 0] + fz[:, 1])
    share_r = fz[:, 2] / (fz[:, 2] + fz[:, 3])
    cols["true_fy_fl"] = fyf * share_f
    cols["true_fy_fr"] = fyf * (1 - share_f)
    cols["true_fy_rl"] = fyr * share_r
    cols["true_fy_rr"] = fyr * (1 - share_r)
    return pd.DataFrame(cols)


@pytest.fixture(scope="module")
def car():
    return load_vehicle()


@pytest.fixture(scope="module")
def synth(car):
    return synthetic_log(car)


# the synthetic log's forces move from t = 0: fixed filters (no automatic wheel cut-off, whose
# first 0.5 s run at 2 Hz), all channels through the 50 Hz filter as in METHODS.md §B; the
# synthetic truth splits Fy by the loads, so the exact model here is split="load"
SYNTH_KW = {"wheel_hz": 50.0, "yaw_hz": 50.0, "filter_all": True, "split": "load"}
SYNTH = ForceConfig(**SYNTH_KW)


def scored(df, est):
    return force_metrics(pd.concat([df, est.to_frame(index=df.index)], axis=1))["kinds"]


def test_recovers_known_forces_within_the_lag_bound(car, synth):
    """Noise-free, exact model: the error is the lag of the RLS (tau = 1/lambda_eq ~ 5 ms)
    plus the 50 Hz filter (group delay sqrt(2)/wc = 4.5 ms) at 0.5 Hz: omega (tau + 4.5 ms)
    = 3.0 % of the amplitude; allow 3.5 %."""
    est = estimate_forces(synth, car, SYNTH)
    k = scored(synth, est)
    lag = 2 * math.pi * 0.5 * (1 / est.lam[-1] + math.sqrt(2) / (2 * math.pi * 50))
    assert 180 < est.lam[-1] < 205, f"equilibrium forgetting {est.lam[-1]:.1f} 1/s"
    for kind in ("fx", "fy_axle", "fy_wheel"):
        assert k[kind]["e_max"] < 100 * lag * 1.17, f"{kind}: {k[kind]}, lag bound {lag:.4f}"
    fz_true = synth[[f"true_fz_{w}" for w in WHEELS]].to_numpy()
    assert np.max(np.abs(est.fz[500:] - fz_true[500:])) < 0.02 * fz_true.max()


def test_memoryless_ls_is_exact_up_to_filter_delay(car, synth):
    est = estimate_forces(synth, car, ForceConfig(method="ls", **SYNTH_KW))
    k = scored(synth, est)
    lag = 2 * math.pi * 0.5 * math.sqrt(2) / (2 * math.pi * 50)
    assert k["fy_axle"]["e_max"] < 100 * lag * 1.1, (k, lag)


def test_vef_beats_matlab_like_fixed_forgetting_on_transient(car, synth):
    vef = scored(synth, estimate_forces(synth, car, SYNTH))
    fixed = scored(synth, estimate_forces(synth, car,
                                          ForceConfig(method="fixed", **SYNTH_KW)))
    for kind in ("fx", "fy_axle"):
        assert vef[kind]["nrmse"] < 0.5 * fixed[kind]["nrmse"], (kind, vef[kind], fixed[kind])


def test_fres_unknown_absorbs_an_unmodelled_drag(car, synth):
    """A 400 N drag the model lacks (a_x lowered by 400/m): with F_res it is estimated and
    the forces keep their accuracy (to 1 % point: the extra unknown adds its P entry to
    ||P||_F, lowering lambda_eq and adding lag)."""
    df = synth.copy()
    df["ax"] = df["ax"] - 400.0 / car.m
    est = estimate_forces(df, car, ForceConfig(fres=True, **SYNTH_KW))
    assert abs(np.median(est.fres[1000:]) - 400.0) < 20.0, np.median(est.fres[1000:])
    base = scored(synth, estimate_forces(synth, car, SYNTH))
    got = scored(df, est)
    assert got["fy_axle"]["e_max"] < base["fy_axle"]["e_max"] + 1.0, (got, base)


def test_nan_and_dropout_held_flagged_and_recovered(car, synth):
    df = synth.copy()
    df.loc[1000, "ax"] = np.nan
    df.loc[1500:1549, [f"omega_{w}" for w in WHEELS]] = np.nan
    df.loc[1700, "brake_torque_fl"] = np.inf
    est = estimate_forces(df, car, SYNTH)
    out = est.to_frame()
    assert np.isfinite(out.to_numpy(dtype=float)).all(), "NaN/inf in the estimate"
    bad = np.flatnonzero(~est.valid)
    assert set(bad) == {1000, 1700, *range(1500, 1550)}, bad
    assert np.array_equal(est.fx[1549], est.fx[1499]), "not held during the dropout"
    ref = estimate_forces(synth, car, SYNTH)
    assert np.max(np.abs(est.fy_axle[2500:] - ref.fy_axle[2500:])) < 50.0, "no recovery"


def test_automatic_wheel_cutoff_follows_wheel_speed_noise(car, synth):
    """Clean wheel speeds keep 50 Hz; the paper's 5 % noise (sigma 1.35 rad/s at 81 rad/s,
    then the bench's 50 Hz filter) gives a cut-off of a few Hz."""
    from contactpatch.estimators.svf import svf_filter

    clean = estimate_forces(synth.iloc[:600], car).state
    rng = np.random.default_rng(0)
    noisy_df = synth.copy()
    for w in WHEELS:
        noise = svf_filter(1.35 * rng.standard_normal(len(synth)), 50.0).x
        noisy_df[f"omega_{w}"] = noisy_df[f"omega_{w}"] + noise
    noisy = estimate_forces(noisy_df.iloc[:600], car).state
    assert clean.wheel_hz == 50.0 and 2.0 <= noisy.wheel_hz < 6.0, (clean.wheel_hz,
                                                                     noisy.wheel_hz)


def test_wheel_cutoff_switch_is_bumpless_on_a_speed_ramp(car):
    """Constant forces (f = 0: steady deceleration, the wheel speeds a ramp): at the automatic
    cut-off decision (0.5 s, 2 Hz -> 50 Hz) the wheel filters continue from the state a 50 Hz
    SVF run from the first sample has (oracle: svf_filter on the raw wheel speeds), so Fx shows
    no step there. Carrying the 2 Hz state over instead gave an Fx spike of tens of N."""
    from contactpatch.estimators.svf import svf_filter

    df = synthetic_log(car, dur=0.8, f=0.0)
    raw = raw_matrix(df)
    est = estimate_forces(df.iloc[:500], car).state
    ref = svf_filter(raw[:500, 4:8], est.wheel_hz, 1e-3)
    assert est.wheel_hz == 50.0
    np.testing.assert_allclose(est.svf[4:8, 0], ref.x[-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(est.svf[4:8, 1], ref.dx[-1], rtol=0, atol=1e-7)
    out = estimate_forces(df, car)
    true = df[[f"true_fx_{w}" for w in WHEELS]].to_numpy()
    err = np.abs(out.fx - true).max(axis=1)
    t = df["t"].to_numpy()
    before = err[(t >= 0.45) & (t < 0.5)].max()  # the 2 Hz filter's start-up lag, ~2 N
    after = err[(t >= 0.5) & (t < 0.65)].max()
    assert after <= before, f"Fx error {after:.2f} N after the switch, {before:.2f} N before"


def test_streaming_step_equals_batch_bitwise(car, synth):
    """Every output field (estimates, sd, loads, lambda, flags), across the automatic cut-off
    decision at 0.5 s and across invalid samples (a wheel-speed dropout, one NaN a_x)."""
    part = synth.iloc[:700].copy()
    part.loc[550:560, "omega_fl"] = np.nan
    part.loc[600, "ax"] = np.nan
    batch = estimate_forces(part, car)
    stream = ForceEstimator(car, dt=float(np.median(np.diff(part["t"]))))
    rows = [stream.step(rec) for rec in part.to_dict("records")]
    for name in ("fx", "fy_axle", "fy", "fz", "fx_sd", "fy_axle_sd", "lam", "valid"):
        got = np.stack([getattr(r, name) for r in rows])
        assert np.array_equal(got, getattr(batch, name)), f"{name}: streaming != batch"


def test_continuing_from_the_state_equals_one_batch_bitwise(car, synth):
    """estimate_forces on three pieces of a log, each continuing from the previous result's
    state (split before and after the automatic cut-off decision at 0.5 s, across a wheel-speed
    dropout): every field and the final state equal one call over the whole log, bitwise."""
    part = synth.iloc[:1500].copy()
    part.loc[550:560, "omega_fl"] = np.nan
    part.loc[900, "ay"] = np.nan
    whole = estimate_forces(part, car)
    first = estimate_forces(part.iloc[:300], car)
    second = estimate_forces(part.iloc[300:555], car, state=first.state)
    third = estimate_forces(part.iloc[555:], car, state=second.state)
    for name in ("fx", "fy_axle", "fy", "fz", "fx_sd", "fy_axle_sd", "lam", "valid"):
        got = np.concatenate([getattr(r, name) for r in (first, second, third)])
        assert np.array_equal(got, getattr(whole, name)), f"{name}: pieces != one batch"
    assert np.array_equal(third.state.vector, whole.state.vector, equal_nan=True)
    assert third.state.wheel_hz == whole.state.wheel_hz == 50.0


def test_forces_recover_at_once_after_a_wheel_speed_dropout(car, synth):
    """A 50 ms NaN dropout of all wheel speeds: the filters hold their state over it and then
    join the last valid sample to the next by a straight line over the gap's real duration, so
    the Fx error just after the gap stays at the no-gap run's (measured 7.9 N vs 6.8 N over
    the 150 ms after it; stepping the filters once across the jump, as before, gave 206 N)."""
    df = synth.copy()
    df.loc[1500:1549, [f"omega_{w}" for w in WHEELS]] = np.nan
    truth = synth[[f"true_fx_{w}" for w in WHEELS]].to_numpy()[1550:1700]
    gap = np.abs(estimate_forces(df, car).fx[1550:1700] - truth).max()
    clean = np.abs(estimate_forces(synth, car).fx[1550:1700] - truth).max()
    assert gap <= 1.5 * clean, (gap, clean)


def test_streaming_sample_has_1d_fields_and_a_readable_repr(car, synth):
    est = ForceEstimator(car, dt=1e-3)
    sample = est.step(synth.iloc[0].to_dict())
    assert sample.fx.shape == (4,) and sample.fy_axle.shape == (2,) and sample.fz.shape == (4,)
    assert isinstance(sample.lam, float) and isinstance(sample.valid, bool)
    assert sample.fres is None
    text = repr(sample)
    assert text.startswith("ForceSample(fx=[") and "valid=True" in text, text


def test_default_vehicle_is_the_builtin_sedan(car, synth):
    part = synth.iloc[:200]
    assert np.array_equal(estimate_forces(part).fx, estimate_forces(part, car).fx)


def test_missing_channel_raises_input_error_naming_it(car, synth):
    with pytest.raises(InputError, match="brake_torque_rl"):
        run(synth.drop(columns=["brake_torque_rl"]), {}, EstimateOptions(vehicle=car))


def test_run_face_gives_contract_columns_on_input_rows(car, synth):
    out = run(synth, {}, EstimateOptions(vehicle=car))
    expected = {f"est_{q}_{w}" for q in ("fx", "fy", "fz") for w in WHEELS}
    expected |= {"est_fy_front", "est_fy_rear", "est_fy_front_sd", "est_fx_fl_sd"}
    assert expected <= set(out.columns), expected - set(out.columns)
    assert out.index.equals(synth.index) and len(out) == len(synth)
    np.testing.assert_allclose(out["est_fy_fl"] + out["est_fy_fr"], out["est_fy_front"])


def test_regressor_matches_methods_rows(car):
    w = regressor(0.1, car)
    c, s = math.cos(0.1), math.sin(0.1)
    np.testing.assert_allclose(w[0], np.array([c, c, 1, 1, -s, 0]) / car.m)
    np.testing.assert_allclose(w[2, 5], -car.lr / car.iz)
    np.testing.assert_allclose(np.diag(w[3:, :4]), car.rw / car.jw)
    assert np.linalg.matrix_rank(w) == 6
    fz = vertical_loads([0.0], [0.0], car)[0]
    np.testing.assert_allclose(fz.sum(), car.m * 9.80665)


# ---------------------------------------------------------------------------------------------
# The issue's targets on the bench (default car, seeds' manoeuvres S1-S3)
# ---------------------------------------------------------------------------------------------

MANOEUVRES = ("step-steer", "brake-lane-change", "mu-split-lane-change")
PARAM_ERROR = {"m": 1.10, "iz": 1.07, "lf": 1.07}


@pytest.fixture(scope="module")
def bench_runs():
    sim = pytest.importorskip("contactpatch.bench.simulate")
    runs = {}
    for name in MANOEUVRES:
        for noise in ("none", "paper"):
            runs[name, noise] = sim.simulate(name, noise=noise, seed=0).table
        # METHODS §D: identification in the first seconds; the bench's 4 s preamble (2 s at
        # 2 m/s^2, then two-tone steer) before the manoeuvre
        runs[name, "preamble"] = sim.simulate(name, noise="none", preamble="identification").table
    return runs


def _kinds(df, vehicle, config=None, switch=None):
    est = estimate_forces(df, vehicle, config or ForceConfig(), switch=switch)
    return force_metrics(pd.concat([df, est.to_frame(index=df.index)], axis=1))["kinds"]


def _fmt(k):
    return {kind: (round(v["e_max"], 2), round(v["nrmse"], 2)) for kind, v in k.items()}


@pytest.mark.parametrize("name", MANOEUVRES)
def test_no_noise_fx_emax_within_3_percent(bench_runs, car, name):
    k = _kinds(bench_runs[name, "none"], car)
    assert k["fx"]["e_max"] <= 3.0, _fmt(k)


@pytest.mark.parametrize("name", MANOEUVRES)
def test_no_noise_axle_fy_emax_within_5_percent(bench_runs, car, name):
    k = _kinds(bench_runs[name, "none"], car)
    assert k["fy_axle"]["e_max"] <= 5.0, _fmt(k)


@pytest.mark.parametrize("name", MANOEUVRES)
def test_param_error_without_identification_fx_within_paper_3_5(bench_runs, car, name):
    k = _kinds(bench_runs[name, "none"], car.perturbed(**PARAM_ERROR))
    assert k["fx"]["e_max"] <= 3.5, _fmt(k)


@pytest.mark.parametrize("name", MANOEUVRES)
def test_param_error_without_identification_fy_within_paper_14(bench_runs, car, name):
    k = _kinds(bench_runs[name, "none"], car.perturbed(**PARAM_ERROR))
    assert k["fy_axle"]["e_max"] <= 14.0, _fmt(k)
    # and the error is the parameter error's, not noise: it must exceed the clean result
    assert k["fy_axle"]["e_max"] > _kinds(bench_runs[name, "none"], car)["fy_axle"]["e_max"]


@pytest.mark.parametrize("name", MANOEUVRES)
def test_param_error_with_identification_fy_within_5_percent(bench_runs, car, name):
    from contactpatch.estimators.parameters import identify_parameters

    df = bench_runs[name, "preamble"]
    believed = car.perturbed(**PARAM_ERROR)
    ident = identify_parameters(df, believed)
    k = _kinds(df, believed, switch=(ident.t_freeze, ident.vehicle))
    k_bad = _kinds(df, believed)
    assert k["fy_axle"]["e_max"] <= 5.0, (_fmt(k), ident.m, ident.iz, ident.lf, ident.notes)
    assert k["fy_axle"]["e_max"] < 0.5 * k_bad["fy_axle"]["e_max"], (_fmt(k), _fmt(k_bad))


@pytest.mark.parametrize("name", MANOEUVRES)
def test_paper_noise_fx_nrmse_within_5_percent(bench_runs, car, name):
    k = _kinds(bench_runs[name, "paper"], car)
    assert k["fx"]["nrmse"] <= 5.0, _fmt(k)


@pytest.mark.parametrize("name", MANOEUVRES)
def test_paper_noise_axle_fy_nrmse_within_8_percent(bench_runs, car, name):
    k = _kinds(bench_runs[name, "paper"], car)
    assert k["fy_axle"]["nrmse"] <= 8.0, _fmt(k)


@pytest.mark.parametrize("name", MANOEUVRES)
def test_vef_beats_matlab_like_fixed_forgetting_on_bench(bench_runs, car, name):
    """Fixed forgetting factor 0.99 per sample (lam_fixed = 10.05 1/s), MATLAB-typical, on
    all three cases (clean, paper noise, m +10 % / Iz +7 % / Lf +7 %): VEF has the lower NRMSE
    on 17 of the 18 (case, force) pairs. The exception, stated in the forces docstring: the
    step steer with parameter error, axle Fy, where the bias of the wrong parameters dominates
    and the slow 0.99 averages it (measured NRMSE 11.77 % vs VEF 12.27 %): asserted to stay a
    near tie (within 10 %), not a VEF win."""
    cases = (("none", car), ("paper", car), ("param", car.perturbed(**PARAM_ERROR)))
    for case, vehicle in cases:
        df = bench_runs[name, "none" if case == "param" else case]
        vef = _kinds(df, vehicle)
        fixed = _kinds(df, vehicle, ForceConfig(method="fixed"))
        for kind in ("fx", "fy_axle"):
            if (name, case, kind) == ("step-steer", "param", "fy_axle"):
                ratio = vef[kind]["nrmse"] / fixed[kind]["nrmse"]
                assert 0.9 < ratio < 1.1, (case, ratio, _fmt(vef), _fmt(fixed))
                continue
            assert vef[kind]["nrmse"] < fixed[kind]["nrmse"], (case, _fmt(vef), _fmt(fixed))


def test_memoryless_ls_beats_vef_on_every_clean_fx_case(bench_runs, car):
    """The LS finding of docs/notes/forces.md: without noise the only error of VEF is its lag
    (tau ~ 5 ms), which the memoryless per-sample LS does not have, so LS has the lower Fx
    NRMSE on every clean run (measured 0.10/0.27/0.14 % vs VEF 0.18/0.44/0.56 %); and over
    all 18 (case, force) pairs LS is never worse than VEF by more than 20 % NRMSE (measured
    worst 1.12, brake-lane-change with noise, axle Fy): VEF's memory buys little here."""
    worst = 0.0
    for name in MANOEUVRES:
        for case, vehicle in (("none", car), ("paper", car),
                              ("param", car.perturbed(**PARAM_ERROR))):
            df = bench_runs[name, "none" if case == "param" else case]
            vef = _kinds(df, vehicle)
            ls = _kinds(df, vehicle, ForceConfig(method="ls"))
            if case == "none":
                assert ls["fx"]["nrmse"] < vef["fx"]["nrmse"], (name, _fmt(ls), _fmt(vef))
            for kind in ("fx", "fy_axle"):
                worst = max(worst, ls[kind]["nrmse"] / vef[kind]["nrmse"])
    assert worst < 1.2, worst


def _wheel_emax(df, est, prefix):
    """e_max % and NRMSE % of est_<prefix>_<w> against true_<prefix>_<w> after 0.2 s (DESIGN.md
    definitions: normalised by the largest |F| and the largest channel RMS of the kind)."""
    keep = df["t"].to_numpy() >= 0.2
    truth = df[[f"true_{prefix}_{w}" for w in WHEELS]].to_numpy()[keep]
    got = est[[f"est_{prefix}_{w}" for w in WHEELS]].to_numpy()[keep]
    err = got - truth
    return (100 * np.abs(err).max() / np.abs(truth).max(),
            100 * np.sqrt((err**2).mean(0)).max() / np.sqrt((truth**2).mean(0)).max())


@pytest.mark.parametrize("name", MANOEUVRES)
def test_vertical_loads_against_bench_truth_catch_a_swapped_roll_distribution(
        bench_runs, car, name):
    """est_fz_<w> (quasi-static load transfer, METHODS.md §A) against the bench's true_fz_<w>
    (its dynamic roll/pitch model). Measured e_max 1.22/1.70/1.54 % clean, 1.93/2.23/1.92 %
    with the paper's noise (step-steer, brake-lane-change, mu-split): bound 2.5 % clean (the
    transient load transfer the quasi-static model lacks, +50 % margin) and 3.0 % with noise.
    Swapping chi and 1 - chi (front/rear roll-stiffness share) gives 6.15/5.71/3.83 % clean:
    the bound catches it on every manoeuvre (asserted with the mutated parameters)."""
    import dataclasses

    for noise, bound in (("none", 2.5), ("paper", 3.0)):
        df = bench_runs[name, noise]
        e, _ = _wheel_emax(df, estimate_forces(df, car).to_frame(index=df.index), "fz")
        assert e <= bound, (noise, e)
    df = bench_runs[name, "none"]
    swapped = dataclasses.replace(car, chi_front=1.0 - car.chi_front)
    e_bad, _ = _wheel_emax(df, estimate_forces(df, swapped).to_frame(index=df.index), "fz")
    assert e_bad > 2.5, e_bad


WHEEL_FY_BOUND = {"step-steer": 10.5, "brake-lane-change": 11.0, "mu-split-lane-change": 19.5}
"""e_max % of est_fy_<w> (clean): measured 9.14 / 9.49 / 16.87 %, +15 % margin."""


@pytest.mark.parametrize("name", MANOEUVRES)
def test_wheel_lateral_forces_against_bench_truth(bench_runs, car, name):
    """est_fy_<w> (axle force split by estimated Fz) against true_fy_<w>, clean runs: the
    split by load is the weak part (the tyres' load sensitivity makes the inner/outer shares
    differ from the Fz shares; on mu-split the two sides also have different friction), so
    the per-wheel error is several times the axle error: measured e_max 9.14/9.49/16.87 %
    (axle 2.42/1.97/2.48 %); bounds WHEEL_FY_BOUND (+15 %). The split sums back to the axle
    force exactly. (The seed's split, ``split="load"``; the default tyre-curve split is
    tested in test_forces_trust.py.)"""
    df = bench_runs[name, "none"]
    est = estimate_forces(df, car, ForceConfig(split="load")).to_frame(index=df.index)
    e, nrmse = _wheel_emax(df, est, "fy")
    assert e <= WHEEL_FY_BOUND[name], (e, nrmse)
    k = _kinds(df, car)
    assert e > 2 * k["fy_axle"]["e_max"], "the split is no longer the dominant error: update"
    np.testing.assert_allclose(est["est_fy_fl"] + est["est_fy_fr"], est["est_fy_front"],
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(est["est_fy_rl"] + est["est_fy_rr"], est["est_fy_rear"],
                               rtol=0, atol=1e-9)


IDENT_BOUND = {"m": 2.0, "iz": 3.0, "lf": 2.0}
"""|error| % of the identified m, Iz, Lf against the bench's truth. Measured on the three
preamble runs (believed m +10 %, Iz +7 %, Lf +7 %): m -0.5/-0.5/-0.9 %, Iz +0.4/+0.4/-0.2 %,
Lf -0.4/-0.4/-0.7 % (mu 0.3 / 0.5 roads: Lf -0.4 / -1.1 %, Iz 0.0 / +1.1 %); the bounds are
about twice the worst of these. Before the cubic axle-force terms mu-split gave Lf -7.6 %."""


@pytest.mark.parametrize("name", MANOEUVRES)
def test_identification_recovers_m_iz_lf_on_the_bench(bench_runs, car, name):
    """identify_parameters on the bench's identification preamble, from the paper's wrong
    beliefs, against the true m, Iz, Lf of the simulated car (IDENT_BOUND), with no note."""
    from contactpatch.estimators.parameters import identify_parameters

    ident = identify_parameters(bench_runs[name, "preamble"], car.perturbed(**PARAM_ERROR))
    errs = {"m": 100 * (ident.m / car.m - 1), "iz": 100 * (ident.iz / car.iz - 1),
            "lf": 100 * (ident.lf / car.lf - 1)}
    assert not ident.notes, ident.notes
    for key, bound in IDENT_BOUND.items():
        assert abs(errs[key]) <= bound, (key, errs, ident.samples)


def test_vertical_loads_match_methods_formula_independently(car):
    """vertical_loads (njit kernel over samples) against METHODS.md §A written out in numpy:
    longitudinal transfer m a_x h / L, lateral m a_y h chi / T_f front and (1 - chi) rear,
    upper sign left, clipped at 0 (equal to 1e-9 N: the same formula)."""
    rng = np.random.default_rng(0)
    ax = rng.normal(0, 3, 500)
    ay = rng.normal(0, 5, 500)
    ax[0], ay[0] = 0.0, 40.0  # a lifted wheel: clipped at 0
    g = 9.80665
    m, h, big_l, chi = car.m, car.h, car.wheelbase, car.chi_front
    lon_f = m * g * car.lr / (2 * big_l) - m * ax * h / (2 * big_l)
    lon_r = m * g * car.lf / (2 * big_l) + m * ax * h / (2 * big_l)
    lat_f = chi * m * ay * h / car.tf
    lat_r = (1 - chi) * m * ay * h / car.tr
    ref = np.maximum(np.column_stack([lon_f - lat_f, lon_f + lat_f, lon_r - lat_r,
                                      lon_r + lat_r]), 0.0)
    got = vertical_loads(ax, ay, car)
    assert ref[0].min() == 0.0 and got.shape == (500, 4)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    assert vertical_loads(0.0, 0.0, car).shape == (1, 4)


@pytest.mark.parametrize("name", MANOEUVRES)
def test_sd_columns_within_factor_4_of_actual_error_under_noise(bench_runs, car, name):
    """The _sd columns (sandwich covariance with AR(1)-inflated residual variances) against
    the actual RMS error after 0.7 s; measured sd/rms 0.8-3.0 (mu-split 1.8-2.9). An
    approximate 1-sigma: a factor 4 is what it can promise. (The noise-driven sd, without the
    parameter term, param_sd={}: that one is tested in test_forces_trust.py.)"""
    df = bench_runs[name, "paper"]
    out = estimate_forces(df, car, ForceConfig(param_sd={})).to_frame(index=df.index)
    keep = df["t"] >= 0.7
    for est, truth in (("est_fx_fl", ["true_fx_fl"]), ("est_fx_fr", ["true_fx_fr"]),
                       ("est_fy_front", ["true_fy_fl", "true_fy_fr"]),
                       ("est_fy_rear", ["true_fy_rl", "true_fy_rr"])):
        err = out[est][keep] - sum(df[c][keep] for c in truth)
        rms = float(np.sqrt(np.mean(err**2)))
        sd = float(np.sqrt(np.mean(out[f"{est}_sd"][keep] ** 2)))
        assert rms / 4 < sd < 4 * rms, (est, rms, sd)


def test_non_uniform_time_raises_input_error_naming_t(car, synth):
    df = synth.copy()
    df.loc[100:, "t"] = df.loc[100:, "t"] + 0.0005
    with pytest.raises(InputError, match="'t'"):
        estimate_forces(df, car)


def _with_generic_kernel(vehicle, dt, config):
    est = ForceEstimator(vehicle, config, dt=dt)
    est._fast = False  # the readable reference kernel (_forces_run)
    return est


@pytest.mark.parametrize("method", ["vef", "fixed", "vef-freeze"])
def test_specialised_kernel_equals_generic_kernel_bitwise(car, synth, method):
    """The six-unknown fast kernel (literal sizes, sparse wheel rows, W refilled only when
    delta changes) against the generic reference kernel: every output column equal bitwise,
    across invalid samples and the automatic cut-off decision; vef-freeze with a small k0 so
    that P is actually frozen part of the time."""
    df = synth.copy()
    df.loc[700, "ax"] = np.nan
    df.loc[900:930, "omega_rl"] = np.nan
    df.loc[1200:1500, "steer_angle"] = 0.01  # constant delta: the W refill is skipped
    raw = raw_matrix(df)
    cfg = ForceConfig(method=method, k0=6e7 if method == "vef-freeze" else 4e8)
    fast = ForceEstimator(car, cfg, dt=1e-3)
    assert fast._fast
    ref = _with_generic_kernel(car, 1e-3, cfg)
    out_fast = np.empty((len(raw), OUT.SIZE))
    out_ref = np.empty_like(out_fast)
    fast._run_into(raw, out_fast)
    ref._run_into(raw, out_ref)
    differ = np.flatnonzero(~np.all(out_fast == out_ref, axis=0))
    assert differ.size == 0, f"columns {differ}: max |diff| {np.abs(out_fast - out_ref).max()}"
    assert np.array_equal(fast._state, ref._state, equal_nan=True), "carried state differs"
    if method == "vef-freeze":
        assert (out_ref[:, OUT.LAM] == 0).any(), "P never frozen: the test lost its point"


def test_specialised_kernel_equals_generic_on_noisy_bench_run(bench_runs, car):
    """The same on the mu-split run with the paper's noise (ABS/VDC steps, noise-driven
    cut-off), with the parameter error."""
    raw = raw_matrix(bench_runs["mu-split-lane-change", "paper"])
    believed = car.perturbed(**PARAM_ERROR)
    fast = ForceEstimator(believed, dt=1e-3)
    ref = _with_generic_kernel(believed, 1e-3, DEFAULT_CONFIG)
    out_fast = np.empty((len(raw), OUT.SIZE))
    out_ref = np.empty_like(out_fast)
    fast._run_into(raw, out_fast)
    ref._run_into(raw, out_ref)
    assert np.array_equal(out_fast, out_ref), np.abs(out_fast - out_ref).max()


def test_streaming_sample_is_a_one_row_estimate(car, synth):
    """step() returns a ForceSample: the fields of a one-row ForceResult (shapes, values),
    each call a fresh row (earlier samples are not overwritten)."""
    est = ForceEstimator(car, dt=1e-3)
    recs = synth.iloc[:3].to_dict("records")
    first = est.step(recs[0])
    kept = first.fx.copy()
    est.step(recs[1])
    assert np.array_equal(first.fx, kept), "an earlier step's row was overwritten"
    one = first.to_result()
    assert one.fx.shape == (1, 4) and one.fy_axle.shape == (1, 2) and one.valid.shape == (1,)
    assert one.valid.dtype == np.bool_ and one.fres is None
    frame = first.to_frame()
    assert len(frame) == 1 and "est_fy_front_sd" in frame.columns


# ---------------------------------------------------------------------------------------------
# Issue 4 §3, honestly: VEF with one setting against a sweep of fixed forgetting factors
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def forgetting_table(bench_runs, car):
    from contactpatch.studies.forces import forgetting_sweep

    cases = {}
    for name in MANOEUVRES:
        cases[f"{name}/clean"] = (bench_runs[name, "none"], car)
        cases[f"{name}/noise"] = (bench_runs[name, "paper"], car)
        cases[f"{name}/param"] = (bench_runs[name, "none"], car.perturbed(**PARAM_ERROR))
    return forgetting_sweep(cases)


def _table(df):
    return "\n" + df.round(4).to_string()


def test_vef_rate_never_varies_on_the_bench_so_it_equals_fixed_forgetting_at_that_rate(
        forgetting_table):
    """W(delta) has full rank at every sample and depends on the steer angle only (not on
    speed, wheel slip or the ABS/VDC brake steps), so the bounded-gain law settles within
    milliseconds and its rate stays put: spread < 1e-3 of the median (measured <= 2e-4) on
    all nine cases. Fixed forgetting at that median rate then reproduces the VEF's NRMSE to
    1e-3 relative (measured <= 1e-4; only the first milliseconds, P(0) -> equilibrium, differ)."""
    t = forgetting_table
    vef = t[t.setting == "vef"].set_index(["case", "kind"])
    same = t[t.setting == "fixed@vef"].set_index(["case", "kind"])
    assert (vef.lam_spread < 1e-3).all(), _table(vef[["lam", "lam_spread"]])
    rel = (same.nrmse / vef.nrmse - 1.0).abs()
    assert (rel < 1e-3).all(), _table(pd.DataFrame({"vef": vef.nrmse, "fixed@vef": same.nrmse}))


def test_vef_one_setting_against_the_fixed_factor_sweep(forgetting_table):
    """The statement of docs/notes/forces.md, with the numbers of the sweep (regret =
    NRMSE over the best fixed factor of the grid chosen per case in hindsight):

    * axle Fy: VEF within 15 % of the best in hindsight on every case (measured <= 1.105);
      Fx under the paper's noise within 10 % (measured <= 1.056);
    * on the mean regret over the nine cases VEF beats every factor >= 0.85, MATLAB's
      typical 0.99 by far (fixed 0.99: 18.6 Fx, 4.9 Fy; VEF 1.59, 1.03);
    * but it does NOT beat every single fixed factor: on the clean runs the only error is lag
      and faster forgetting wins; some factor of the grid is as good as VEF on all four
      aggregate figures (worst and mean regret of Fx and Fy; measured f = 0.7 and 0.8, better on
      all four), and the best worst-case regret over both kinds is less than half the VEF's
      (1.12 at f = 0.4 vs 4.07)."""
    from contactpatch.studies.forces import sweep_summary

    t = forgetting_table
    vef = t[t.setting == "vef"]
    fy = vef[vef.kind == "fy_axle"]
    assert (fy.regret <= 1.15).all(), _table(fy[["case", "nrmse", "regret"]])
    fx_noise = vef[(vef.kind == "fx") & vef.case.str.endswith("/noise")]
    assert (fx_noise.regret <= 1.10).all(), _table(fx_noise[["case", "nrmse", "regret"]])
    summ = sweep_summary(t)
    fixed = summ.loc[[i for i in summ.index if i.startswith("fixed ")]]
    factor = fixed.index.str.removeprefix("fixed ").astype(float)
    slow = fixed[factor >= 0.85]
    beaten = (slow["mean"]["fx"] > summ.loc["vef", ("mean", "fx")]) & (
        slow["mean"]["fy_axle"] > summ.loc["vef", ("mean", "fy_axle")])
    assert beaten.all(), _table(summ)
    # all four aggregate figures at least as good to 1 % (measured f = 0.7, 0.8 strictly better;
    # the mean Fy regrets differ by < 1 %, so the tolerance keeps bench drift from flipping it)
    vef_all = summ.loc["vef"]
    as_good = [i for i in fixed.index if (fixed.loc[i] <= 1.01 * vef_all).all()]
    assert as_good, _table(summ)
    worst_both = fixed["worst"].max(axis=1)
    assert worst_both.min() < 0.5 * vef_all["worst"].max(), _table(summ)
