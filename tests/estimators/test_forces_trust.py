"""The force estimator's trust terms: parameter-aware sd, consistency test, tyre-curve split.

Bench truth: the 7-DOF car with the MF tyre (default sedan), the seeds' manoeuvres S1-S3 from
100 km/h, seed 0 (preamble runs: seed 1); measurements behind the bounds in docs/forces.md.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from contactpatch.conventions import WHEELS
from contactpatch.errors import InputError
from contactpatch.estimators.forces import ForceConfig, estimate_forces
from contactpatch.vehicle.params import load_vehicle

MANOEUVRES = ("step-steer", "brake-lane-change", "mu-split-lane-change")


@pytest.fixture(scope="module")
def car():
    return load_vehicle()


def _run(bench_run, name, noise="none", **kw):
    return bench_run(name, noise=noise, seed=kw.pop("seed", 0), **kw).table


def _perturbed(car, key, factor):
    if key in ("m", "iz", "lf"):
        return car.perturbed(**{key: factor})
    return dataclasses.replace(car, rw=car.rw * factor)


@pytest.mark.parametrize("key", ["m", "iz", "lf", "rw", "brake_gain"])
def test_parameter_sd_equals_finite_difference_of_the_estimate(bench_run, car, key):
    """J_p against the oracle: the estimate re-run with the parameter 2 % off (or the brake
    torques 2 % up). The RMS change of each force over the run equals the predicted parameter
    sd for a 2 % relative sd within 7 % (first order, W evaluated at the estimate: measured
    ratios 0.949-1.035); forces the parameter hardly moves (< 1 N RMS: Fx under Iz and Lf, Fy
    under R_w) are not compared."""
    df = _run(bench_run, "brake-lane-change")
    base = estimate_forces(df, car, ForceConfig(param_sd={}))
    if key == "brake_gain":
        moved = df.copy()
        for w in WHEELS:
            moved[f"brake_torque_{w}"] = df[f"brake_torque_{w}"] * 1.02
        pert = estimate_forces(moved, car, ForceConfig(param_sd={}))
    else:
        pert = estimate_forces(df, _perturbed(car, key, 1.02), ForceConfig(param_sd={}))
    pred = estimate_forces(df, car, ForceConfig(param_sd={key: 0.02}))
    keep = slice(300, None)
    compared = 0
    for name in ("fx", "fy_axle"):
        diff = (getattr(pert, name) - getattr(base, name))[keep]
        sd2 = (getattr(pred, f"{name}_sd") ** 2 - getattr(pred, f"{name}_sd_noise") ** 2)[keep]
        rms = np.sqrt((diff ** 2).mean(0))
        ratio = rms / np.sqrt(np.maximum(sd2, 0).mean(0))
        moved_ = rms > 1.0
        compared += int(moved_.sum())
        assert np.all(np.abs(ratio[moved_] - 1) < 0.07), (key, name, ratio, rms)
    assert compared >= 2, key


def test_parameter_sd_covers_the_papers_parameter_error(bench_run, car):
    """With m +10 %, Iz +7 %, Lf +7 % (the [K] robustness case, each at 2 sigma of the default
    belief, all three at once), clean step steer: the 2-sigma band covers the axle Fy truth on
    61.7 % of the samples, the noise-only sd on 32.1 % (measured). Three errors at 2 sigma in
    the same direction add, the sd adds them in quadrature: below 90 % here is expected; the
    campaign's coverage (uniform draws) is in docs/forces.md."""
    df = _run(bench_run, "step-steer")
    believed = car.perturbed(m=1.10, iz=1.07, lf=1.07)
    truth = np.column_stack([df["true_fy_fl"] + df["true_fy_fr"],
                             df["true_fy_rl"] + df["true_fy_rr"]])
    keep = df["t"].to_numpy() >= 0.2
    cover = {}
    for label, cfg in (("param", ForceConfig()), ("noise", ForceConfig(param_sd={}))):
        est = estimate_forces(df, believed, cfg)
        inside = np.abs(est.fy_axle - truth) <= 2 * est.fy_axle_sd
        cover[label] = float(inside[keep].mean())
    assert cover["param"] >= 0.55 and cover["noise"] < 0.40, cover


def _first_alarm_after(df, est, t0):
    t = df["t"].to_numpy()
    bad = ~est.consistent & (t >= t0)
    return t[np.argmax(bad)] - t0 if bad.any() else np.inf


@pytest.mark.parametrize("noise", ["none", "paper"])
def test_consistency_alarm_quiet_on_clean_runs(bench_run, car, noise):
    """Correct parameters: the alarm never fires on S1-S3 nor on their preamble runs (measured
    0 % of samples; windowed NIS at most 1.0)."""
    for name in MANOEUVRES:
        for kw in ({}, {"preamble": "identification", "seed": 1}):
            df = _run(bench_run, name, noise, **kw)
            est = estimate_forces(df, car)
            assert est.consistent.all(), (name, noise, kw, float(est.nis.max()))


@pytest.mark.parametrize("noise", ["none", "paper"])
def test_consistency_alarm_fires_within_1s_on_20_percent_mass_error(bench_run, car, noise):
    """Believed m +20 %: the balance m a_x = sum Fx shows it once the car accelerates (the
    preamble's 2 m/s^2 from 0.2 s): the alarm fires within 1 s of |a_x| > 1 m/s^2 (measured
    0.26-0.38 s)."""
    for name in MANOEUVRES:
        df = _run(bench_run, name, noise, preamble="identification", seed=1)
        t = df["t"].to_numpy()
        onset = t[np.argmax(np.abs(df["ax"].to_numpy()) > 1.0)]
        est = estimate_forces(df, car.perturbed(m=1.2))
        assert _first_alarm_after(df, est, onset) <= 1.0, (name, noise, float(est.nis.max()))


@pytest.mark.parametrize("noise", ["none", "paper"])
def test_consistency_alarm_fires_within_1s_on_20_percent_brake_gain_error(bench_run, car,
                                                                          noise):
    """Brake torques 20 % above the truth (a wrong believed brake gain): the alarm fires
    within 1 s of the first brake torque above 100 N m (measured 0.27-0.36 s)."""
    for name in ("brake-lane-change", "mu-split-lane-change"):
        df = _run(bench_run, name, noise, preamble="identification", seed=1)
        moved = df.copy()
        for w in WHEELS:
            moved[f"brake_torque_{w}"] = df[f"brake_torque_{w}"] * 1.2
        t = df["t"].to_numpy()
        onset = t[np.argmax(df["brake_torque_fl"].to_numpy() > 100.0)]
        est = estimate_forces(moved, car)
        assert _first_alarm_after(df, est, onset) <= 1.0, (name, noise, float(est.nis.max()))


PRODUCTION = ForceConfig(compensate_attitude=True, learn_offsets=True,
                         alarm_sensors="production")
"""What ``contactpatch estimate`` uses on a production-profile log."""


def _production_runs(bench_run):
    for name in MANOEUVRES:
        for kw in ({}, {"preamble": "identification", "seed": 1}):
            yield name, kw, _run(bench_run, name, "production", **kw)


@pytest.mark.slow
def test_consistency_alarm_false_alarms_below_1_percent_with_production_sensors(bench_run,
                                                                                 car):
    """Production sensors, correct parameters, S1-S3 and their preamble runs: false alarms on
    < 1 % of the samples (measured 0 % on each run; it was 19 % mean, 4-36 % per run, while the
    test took the compensation's learnt a_x offset, whose convergence at the first free rolling
    is a ramp). A 20 % mass error still fires within 1 s of |a_x| > 1 m/s^2 (measured
    0.28-0.29 s)."""
    shares = []
    for name, kw, df in _production_runs(bench_run):
        shares.append(float((~estimate_forces(df, car, PRODUCTION).consistent).mean()))
        if kw:
            t = df["t"].to_numpy()
            onset = t[np.argmax(np.abs(df["ax"].to_numpy()) > 1.0)]
            est = estimate_forces(df, car.perturbed(m=1.2), PRODUCTION)
            assert _first_alarm_after(df, est, onset) <= 1.0, (name, float(est.nis.max()))
    assert np.mean(shares) < 0.01 and max(shares) < 0.01, shares


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="production sensors: a 20 % brake-gain error fires "
                   "1.24 s (brake lane change) and 1.32 s (mu-split) after brake onset "
                   "(measured; the pads differ by +-15 % per wheel); target <= 1 s")
def test_consistency_alarm_fires_within_1s_on_brake_gain_error_with_production_sensors(
        bench_run, car):
    for name, kw, df in _production_runs(bench_run):
        if not kw or name == "step-steer":
            continue
        moved = df.copy()
        for w in WHEELS:
            moved[f"brake_torque_{w}"] = df[f"brake_torque_{w}"] * 1.2
        t = df["t"].to_numpy()
        onset = t[np.argmax(df["brake_torque_fl"].to_numpy() > 100.0)]
        est = estimate_forces(moved, car, PRODUCTION)
        assert _first_alarm_after(df, est, onset) <= 1.0, (name, float(est.nis.max()))


def _drive_cycle_mass_alarm(bench_run, car, noise):
    """(delay after |a_x| > 1 m/s^2, delay after the first brake torque > 100 N m) [s] of the
    alarm on the drive cycle with the mass believed 20 % high."""
    df = _run(bench_run, "drive-cycle", noise)
    t = df["t"].to_numpy()
    onset = t[np.argmax(np.abs(df["ax"].to_numpy()) > 1.0)]
    brake = t[np.argmax(df["brake_torque_fl"].to_numpy() > 100.0)]
    cfg = PRODUCTION if noise == "production" else ForceConfig()
    est = estimate_forces(df, car.perturbed(m=1.2), cfg)
    assert estimate_forces(df, car, cfg).consistent.all(), noise      # quiet when right
    return _first_alarm_after(df, est, onset), _first_alarm_after(df, est, brake)


@pytest.mark.slow
@pytest.mark.parametrize("noise", ["none", "production"])
def test_mass_alarm_on_ordinary_driving_fires_by_the_first_braking(bench_run, car, noise):
    """The drive cycle (no preamble), m believed +20 %: the alarm fires within 1 s of the first
    braking at the latest (measured 0.34 s clean; production 0.33 s after the first |a_x| >
    1 m/s^2, before any braking) and never on the same log with the right mass."""
    after_onset, after_brake = _drive_cycle_mass_alarm(bench_run, car, noise)
    assert min(after_onset, after_brake) <= 1.0 and after_brake <= 1.0, (after_onset,
                                                                          after_brake)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="clean drive cycle, m +20 %: the alarm fires 21.1 s "
                   "after |a_x| first exceeds 1 m/s^2 (measured): while accelerating at up to "
                   "1.65 m/s^2 (t 3.4-24 s) the windowed NIS peaks at 3.51 < 4, since S carries "
                   "the 5 % model allowance of sum |Fx|; it needs |a_x| of about 1.8 m/s^2 "
                   "(extrapolated; the preamble's 2 m/s^2 fires in 0.26-0.38 s) or "
                   "the first braking")
def test_mass_alarm_on_ordinary_driving_fires_within_1s_of_accelerating(bench_run, car):
    after_onset, _ = _drive_cycle_mass_alarm(bench_run, car, "none")
    assert after_onset <= 1.0, after_onset


def _wheel_fy_emax(df, est):
    keep = df["t"].to_numpy() >= 0.2
    truth = df[[f"true_fy_{w}" for w in WHEELS]].to_numpy()[keep]
    return 100 * np.abs(est.fy[keep] - truth).max() / np.abs(truth).max()


@pytest.mark.parametrize("name", ["step-steer", "brake-lane-change"])
def test_tyre_curve_split_wheel_fy_within_8_percent(bench_run, car, name):
    """Per-wheel Fy e_max, clean, correct parameters, the default split (front axle at a common
    slip angle on the believed tyre's curve, rear by the loads): measured 5.0 % / 5.7 % (the
    load split: 9.1 / 9.5 %; the tyre curve on both axles: 3.0 / 6.4 %), and it beats the
    load split."""
    df = _run(bench_run, name)
    tyre = _wheel_fy_emax(df, estimate_forces(df, car))
    load = _wheel_fy_emax(df, estimate_forces(df, car, ForceConfig(split="load")))
    both = _wheel_fy_emax(df, estimate_forces(df, car, ForceConfig(split="tyre")))
    assert tyre <= 8.0 and tyre < load and both <= 8.0, (tyre, load, both)


@pytest.mark.xfail(strict=True, reason="mu-split: the believed tyre has mu 1 on both sides "
                   "(truth 0.3 left, 0.8 right); per-wheel Fy e_max 17.4 % (load split 16.9 %)")
def test_tyre_curve_split_wheel_fy_within_8_percent_on_mu_split(bench_run, car):
    df = _run(bench_run, "mu-split-lane-change")
    assert _wheel_fy_emax(df, estimate_forces(df, car)) <= 8.0


def test_split_sums_to_the_axle_force_and_param_sd_keys_are_checked(bench_run, car):
    df = _run(bench_run, "step-steer")
    est = estimate_forces(df, car)
    np.testing.assert_allclose(est.fy[:, 0] + est.fy[:, 1], est.fy_axle[:, 0], atol=1e-9)
    np.testing.assert_allclose(est.fy[:, 2] + est.fy[:, 3], est.fy_axle[:, 1], atol=1e-9)
    assert np.all(np.isfinite(est.fy)) and np.all(est.fx_sd >= est.fx_sd_noise)
    frame = est.to_frame(index=df.index)
    assert {"est_forces_nis", "est_forces_consistent"} <= set(frame.columns)
    with pytest.raises(InputError, match="param_sd"):
        ForceConfig(param_sd={"mass": 0.05})


def test_kf_close_to_vef_on_clean_seed_runs(bench_run, car):
    """Method kf on S1-S3, clean, correct parameters: axle Fy e_max <= 5 % and Fx e_max <= 5 %
    (measured Fx 0.6 / 3.4 / 2.8 %, axle Fy 2.4 / 1.9 / 2.2 %; VEF 0.7 / 2.4 / 2.5 and 2.4 /
    2.0 / 2.5 %)."""
    from contactpatch.evaluate.forces import force_metrics

    for name in MANOEUVRES:
        df = _run(bench_run, name)
        est = estimate_forces(df, car, ForceConfig(method="kf", kf_noise="none"))
        k = force_metrics(df.join(est.to_frame(index=df.index)))["kinds"]
        assert k["fx"]["e_max"] <= 5.0 and k["fy_axle"]["e_max"] <= 5.0, (name, k)


def test_kf_bias_state_learns_a_brake_gain_error(bench_run, car):
    """Brake torques 20 % above the truth, clean brake lane change with preamble: the kf's
    brake-gain state takes it up (Fx NRMSE measured 2.2 %), VEF has no such state (17.9 %)."""
    from contactpatch.evaluate.forces import force_metrics

    df = _run(bench_run, "brake-lane-change", preamble="identification", seed=1).copy()
    for w in WHEELS:
        df[f"brake_torque_{w}"] = df[f"brake_torque_{w}"] * 1.2
    nrmse = {}
    for method in ("kf", "vef"):
        est = estimate_forces(df, car, ForceConfig(method=method, kf_noise="none"))
        nrmse[method] = force_metrics(df.join(est.to_frame(index=df.index)))["kinds"]["fx"][
            "nrmse"]
    assert nrmse["kf"] <= 4.0 and nrmse["vef"] >= 15.0, nrmse


def test_kf_streaming_equals_batch_bitwise(bench_run, car):
    from contactpatch.estimators.forces import REQUIRED, ForceEstimator

    df = _run(bench_run, "brake-lane-change").iloc[900:1300].reset_index(drop=True)
    cfg = ForceConfig(method="kf", wheel_hz=50.0)
    batch = estimate_forces(df, car, cfg)
    est = ForceEstimator(car, cfg, dt=batch.state.dt)
    rows = [est.step(rec).fx.copy() for rec in df[list(REQUIRED)].to_dict("records")]
    assert np.array_equal(np.array(rows), batch.fx)


def test_param_sd_option_parses_percentages_and_names_the_option():
    from contactpatch.cli.estimate import parse_param_sd

    assert parse_param_sd("") is None
    assert parse_param_sd("m=8%, brake_gain=0.05") == {"m": 0.08, "brake_gain": 0.05}
    assert set(parse_param_sd("none").values()) == {0.0}
    for bad in ("mass=5%", "m=-1%", "m", "m=abc"):
        with pytest.raises(InputError, match="param-sd"):
            parse_param_sd(bad)


@pytest.mark.xfail(strict=True, reason="paper noise, correct parameters: Fx e_max 13.7 / 17.1 "
                   "/ 7.1 % on S1-S3 seed 0 (noise peaks); on 24 kh2012-like cases 25 % are "
                   "within 3.5 % Fx and 14 % axle Fy (docs/forces.md), target >= 95 %")
def test_paper_noise_seeds_within_the_papers_3_5_and_14_percent(bench_run, car):
    from contactpatch.evaluate.forces import force_metrics

    for name in MANOEUVRES:
        df = _run(bench_run, name, "paper")
        k = force_metrics(df.join(estimate_forces(df, car).to_frame(index=df.index)))["kinds"]
        assert k["fx"]["e_max"] <= 3.5 and k["fy_axle"]["e_max"] <= 14.0, (name, k)
