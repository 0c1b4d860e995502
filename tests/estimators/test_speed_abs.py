"""Speed estimator, ABS mode (docs/speed_abs.md): a matrix Kalman-filter oracle of one braking
step, the accelerometer's scale learnt from free-rolling braked wheels, the slip-corrected
cruise of an all-wheel-drive car, the accelerometer delay, the production tuning, the outlier
guard on production logs with injected faults, and the campaign figures."""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pandas as pd
import pytest

from contactpatch.estimators import _speed_kernels as K
from contactpatch.estimators import speed as sp
from contactpatch.vehicle.params import load_vehicle

W = ("fl", "fr", "rl", "rr")
SEDAN = load_vehicle("sedan")
SUV = load_vehicle("suv")
DT = 0.005
G = 9.81


def abs_config(**kw):
    """The production tuning without the pitch inverse (a synthetic ax has no gravity), with
    the braked-wheel measurement on (``mu_gate`` 0.3; the production tuning has it off)."""
    base = sp.config_for_log({"noise": "production"}, SEDAN)
    return dataclasses.replace(base, **{"compensate_attitude": False, "mu_gate": 0.3, **kw})


def fz_static(vp, acc=0.0):
    wb = vp.lf + vp.lr
    f = vp.m * (G * vp.lr - vp.h * acc) / (2 * wb)
    r = vp.m * (G * vp.lf + vp.h * acc) / (2 * wb)
    return np.array([f, f, r, r])


def braking_log(v0=30.0, decel=6.0, duration=3.5, scale_err=0.01, mu=0.05, vp=SEDAN,
                cruise=1.5, seed=0):
    """``cruise`` s at v0 (free rolling: the slip -f_roll/c_slip the cruise model predicts),
    then braking at a constant deceleration: the wheels roll at the slip the estimator's model
    predicts for the friction ``mu`` they use (slip0 + mu/stiff_brake), the brake torque is
    what that friction and the wheel's deceleration need, and ax reads (1 + scale_err) times
    the truth."""
    cfg = abs_config()
    rng = np.random.default_rng(seed)
    n = int((cruise + duration) / DT)
    t = np.arange(n) * DT
    tb = np.clip(t - cruise, 0.0, None)
    braking = t >= cruise
    v = v0 - decel * tb
    lam = np.where(braking, cfg.slip0 + mu / cfg.stiff_brake, vp.f_roll / cfg.c_slip)
    acc = np.where(braking, -decel, 0.0)
    df = pd.DataFrame({"t": t, "ax": (1.0 + scale_err) * acc + 1e-3 * rng.standard_normal(n),
                       "yaw_rate": 0.0, "steer_angle": 0.0})
    fz = fz_static(vp, -decel)
    wacc = acc * (1.0 - lam)
    for i, w in enumerate(W):
        df[f"omega_{w}"] = v * (1.0 - lam) / vp.rw
        df[f"brake_torque_{w}"] = np.where(braking, mu * vp.rw * fz[i] - vp.jw * wacc / vp.rw,
                                           0.0)
        df[f"drive_torque_{w}"] = 0.0
    return df, v


def test_one_braking_step_equals_a_matrix_kalman_filter():
    """Oracle: the step of docs/speed_abs.md written with explicit matrices (numpy), from the
    filter's own state mid-braking: prediction x = F x + B u with F = [[1, -dt, u dt],
    [0, 1, 0], [0, 0, 1]], Q = diag(q_v, q_b, q_k) dt; the least-slipping wheel's
    z = v_i / (1 - lambda_i), R = r_brake + (sd_lambda v)^2; the frozen-bias gain
    K = [p00/S, 0, p02/S] and the Joseph form. Equal to 1e-12 (rounding)."""
    df, _ = braking_log(duration=1.0, mu=0.08, cruise=0.5)
    cfg = abs_config()
    est = sp.SpeedEstimator(SEDAN, cfg, dt=DT)
    rows = df.to_dict("records")
    for r in rows[:-1]:
        est.step([r[f"omega_{w}"] for w in W], r["ax"], 0.0, 0.0,
                 [r[f"brake_torque_{w}"] for w in W], [0.0] * 4)
    st = est.state.packed
    x = st[K.State.X:K.State.X + 3].copy()
    P = est.state.P
    assert st[K.State.KMODE] == 1.0
    last = rows[-1]
    om = np.array([last[f"omega_{w}"] for w in W])
    tb = np.array([last[f"brake_torque_{w}"] for w in W])
    a, a_prev = last["ax"], st[K.State.AX_PREV]
    scale = st[K.State.SCALE:K.State.SCALE + 4]
    rad = SEDAN.rw * scale
    # wheel accelerations (first-order smoothing of domega R)
    aw = DT / (cfg.tau_wheel_acc + DT)
    wacc = st[K.State.WACC:K.State.WACC + 4]
    om_prev = st[K.State.OM_PREV:K.State.OM_PREV + 4]
    wacc = wacc + aw * ((om - om_prev) / DT * rad - wacc)
    # prediction
    u = 0.5 * (a_prev + a) + cfg.ax_delay * (a - a_prev) / DT
    F = np.array([[1.0, -DT, u * DT], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    xp = F @ x + np.array([u * DT, 0.0, 0.0])
    Pp = F @ P @ F.T + np.diag([cfg.q_v, cfg.q_b, cfg.q_k]) * DT
    acc = a - xp[1]
    # the least-slipping wheel
    fz = fz_static(SEDAN, acc)
    mu = (tb + SEDAN.jw * wacc / rad) / (rad * fz)
    assert np.all(mu < min(cfg.mu_gate, cfg.mu_frac * abs(acc) / G))
    sd_lam = cfg.sd_slip0 + cfg.sd_slip_mu * np.maximum(mu, 0)
    R_i = cfg.r_brake + (sd_lam * xp[0]) ** 2
    i = int(np.argmin(R_i))
    z = om[i] * rad[i] / (1.0 - (cfg.slip0 + max(mu[i], 0) / cfg.stiff_brake))
    H = np.array([[1.0, 0.0, 0.0]])
    S = Pp[0, 0] + R_i[i]
    Kg = np.array([[Pp[0, 0] / S], [0.0], [Pp[0, 2] / S]])
    xo = xp + (Kg * (z - xp[0])).ravel()
    A = np.eye(3) - Kg @ H
    Po = A @ Pp @ A.T + Kg @ Kg.T * R_i[i]
    est.step(om, a, 0.0, 0.0, tb, [0.0] * 4)
    np.testing.assert_allclose(est.state.x, xo, rtol=0, atol=1e-12)
    np.testing.assert_allclose(est.state.P, Po, rtol=1e-10, atol=1e-15)


def test_free_rolling_braked_wheels_teach_the_accelerometer_scale():
    """ax reads 1 % high (a production scale error) during a 3.5 s, 0.6 g stop after 1.5 s of
    cruise. Dead reckoning (no braked wheel is a measurement: mu_gate ~ 0) ends
    0.01 * 21 m/s plus the onset transient off (measured -0.252 m/s); with braked wheels that
    use 5 % friction (the least-slipping wheel of an ABS cycle) the error stays below
    0.03 m/s (measured +0.005) and the scale state finds k = -1/101 = -0.0099 to 3e-3
    (measured -0.0119: the brake onset's transient of the wheel-acceleration filter biases
    it). Wheels using 80 % friction are no measurement: the result equals dead reckoning bit
    for bit."""
    df, v = braking_log()
    res = sp.estimate_speed(df, SEDAN, abs_config())
    dead = sp.estimate_speed(df, SEDAN, abs_config(mu_gate=1e-4))
    e_end, e_dead = res.vx[-1] - v[-1], dead.vx[-1] - v[-1]
    assert abs(e_dead) > 0.15, e_dead
    assert abs(e_end) < 0.03, e_end
    assert abs(res.state.x[2] + 1 / 101) < 3e-3, res.state.x
    hard, _ = braking_log(mu=0.8, cruise=0.0)    # no slip step at a brake onset
    gated = sp.estimate_speed(hard, SEDAN, abs_config())
    gated_dead = sp.estimate_speed(hard, SEDAN, abs_config(mu_gate=1e-4))
    np.testing.assert_array_equal(gated.vx, gated_dead.vx)
    # the sd covers what dead reckoning does not know: k0_sd * |dv| at the end
    assert dead.vx_sd[-1] > abs(e_dead) / 2.0


def test_slip_corrected_wheels_remove_the_all_wheel_drive_cruise_offset():
    """An AWD car at 108 km/h: every wheel is driven (122 N m) and slips by its traction slip
    (Fx/Fz = T/(R Fz) - f_roll, kappa = that / c_slip: ~0.2 %), so the mean of the four is
    0.07 m/s high (the default filter). The ABS mode divides each wheel by (1 + kappa):
    within 1 mm/s."""
    cfg = abs_config()
    n, v = 2000, 30.0
    df = pd.DataFrame({"t": np.arange(n) * DT, "ax": 0.0, "yaw_rate": 0.0, "steer_angle": 0.0})
    fz = fz_static(SUV)
    for i, w in enumerate(W):
        kap = (122.0 / (SUV.rw * fz[i]) - SUV.f_roll) / cfg.c_slip
        df[f"omega_{w}"] = v * (1 + kap) / SUV.rw
        df[f"drive_torque_{w}"] = 122.0
        df[f"brake_torque_{w}"] = 0.0
    plain = sp.estimate_speed(df, SUV, sp.SpeedConfig())
    corrected = sp.estimate_speed(df, SUV, cfg)
    assert plain.vx[-1] - v > 0.05, plain.vx[-1] - v
    assert abs(corrected.vx[-1] - v) < 1e-3, corrected.vx[-1] - v


def test_the_accelerometer_delay_is_compensated():
    """ax one task late (a pure 5 ms delay) during a 0.8 g stop: dead reckoning ends
    tau |a| = 0.04 m/s high; with ax_delay = 5 ms the first-order correction
    u + tau dax/dt is exact on ramps and steps of the trapezoid (error < 2 mm/s)."""
    n = 500                                     # ends at 9.8 m/s
    t = np.arange(n) * DT
    a = np.where(t < 0.5, 0.0, -8.0 * np.clip((t - 0.5) / 0.2, 0, 1))
    v = 25.0 + np.concatenate([[0], np.cumsum(0.5 * (a[1:] + a[:-1]) * DT)])
    df = pd.DataFrame({"t": t, "ax": np.concatenate([[0.0], a[:-1]]), "yaw_rate": 0.0,
                       "steer_angle": 0.0})
    for w in W:
        df[f"omega_{w}"] = np.where(t < 0.5, v, 0.9 * v) / SEDAN.rw    # braked: 10 % slip
        df[f"brake_torque_{w}"] = np.where(t < 0.5, 0.0, 1500.0)
        df[f"drive_torque_{w}"] = 0.0
    late = sp.estimate_speed(df, SEDAN, sp.SpeedConfig())
    fixed = sp.estimate_speed(df, SEDAN, sp.SpeedConfig(ax_delay=DT))
    assert 0.03 < late.vx[-1] - v[-1] < 0.05, late.vx[-1] - v[-1]
    assert abs(fixed.vx[-1] - v[-1]) < 0.002, fixed.vx[-1] - v[-1]


def test_production_tuning_comes_from_the_log_and_the_vehicle():
    """config_for_log: production metadata -> the ABS mode with the IMU's delay sqrt(2)/(2 pi
    f_c) and scale sd x/sqrt(3) from the profile, and the wheel-acceleration bound
    R (200 bar k_front + 1.3 R Fz_max)/J (hand-computed for the sedan); other logs -> the
    defaults (every none/paper result unchanged)."""
    meta = {"noise": "production", "sensor_profile": {"imu": {"bandwidth_hz": 25.0,
                                                              "scale_factor_pct": 2.0}}}
    cfg = sp.config_for_log(meta, SEDAN)
    assert cfg.abs_wheels and cfg.compensate_attitude and cfg.mu_gate == 0.0
    assert cfg.ax_delay == pytest.approx(math.sqrt(2) / (2 * math.pi * 25.0))
    assert cfg.k0_sd == pytest.approx(0.02 / math.sqrt(3))
    fz = 1225.9 * 9.81 * (1.5088 + 0.5578 * 1.3) / (2 * (0.8839 + 1.5088))
    a_max = 0.344 * (200e5 * 22.5e-5 + 1.3 * 0.344 * fz) / 1.7
    assert cfg.a_wheel_max == pytest.approx(a_max, rel=1e-9)
    assert sp.config_for_log({"noise": "paper"}) == sp.SpeedConfig()
    assert sp.config_for_log({"noise": "production"}, compensate=False) == sp.SpeedConfig()
    assert sp.config_for_log({"noise": "none"}, compensate=True).abs_wheels


@cache
def production_run(vehicle="sedan", road="asphalt_dry", seed=1, faults=None):
    from contactpatch.bench.simulate import simulate

    return simulate("straight-braking", vehicle=vehicle, road=road, speed_kph=100.0,
                    noise="production", seed=seed, abs="threshold", faults=faults)


def _est(df, vehicle=SEDAN):
    return sp.estimate_speed(df, vehicle, sp.config_for_log({"noise": "production"}, vehicle))


@pytest.mark.parametrize("kind", ["spike", "can_invalid", "flip", "jump", "jump_down"])
def test_an_impossible_wheel_sample_on_a_production_log_is_rejected_flagged_never_used(kind):
    """Production log, threshold ABS, one front-left sample under ABS (t = 2.5 s) replaced by:
    1e12 (``simulate --fault spike:omega_fl@2.5``), the CAN 'invalid' 655.35 km/h (the same
    fault with that value), its negative (a sign flip), 1.6 times or 0.4 times its value (a
    jump of ~10 m/s in one 5 ms task: beyond the wheel-acceleration bound of 1406 m/s^2 x 5 ms
    = 7 m/s plus the noise allowance). Each is coded (2 range, 3 reverse, 4 rate) in
    qual_omega_fl, its row is flagged not valid, the other wheels and samples carry no code,
    and the estimate is that of the clean log to 1 mm/s (the sample never enters)."""
    clean_run = production_run()
    clean = _est(clean_run.table).to_frame()
    assert (clean.filter(like="qual_omega_").to_numpy() == 0).all()
    faults = {"spike": "spike:omega_fl@2.5,value=1e12",
              "can_invalid": "spike:omega_fl@2.5,value=655.35kph"}.get(kind)
    df = (production_run(faults=faults).table if faults else clean_run.table).copy()
    t = df["t"].to_numpy()
    k = int(np.argmin(np.abs(t - 2.5)))
    if kind == "flip":
        df.loc[k, "omega_fl"] = -df.loc[k, "omega_fl"]
    elif kind == "jump":
        df.loc[k, "omega_fl"] *= 1.6
    elif kind == "jump_down":
        df.loc[k, "omega_fl"] *= 0.4
    bad = np.flatnonzero(df["omega_fl"].to_numpy() != clean_run.table["omega_fl"].to_numpy())
    assert bad.size == 1, bad
    k = int(bad[0])
    res = _est(df).to_frame()
    code = {"spike": 2, "can_invalid": 2, "flip": 3, "jump": 4, "jump_down": 4}[kind]
    qual = res["qual_omega_fl"].to_numpy()
    assert qual[k] == code and (np.delete(qual, k) == 0).all(), (qual[k], np.flatnonzero(qual))
    assert res["est_speed_valid"].iat[k] == 0
    for w in ("fr", "rl", "rr"):
        assert (res[f"qual_omega_{w}"] == 0).all()
    assert np.abs(res["est_vx"] - clean["est_vx"]).max() < 1e-3
    assert np.isfinite(res.to_numpy()).all()


def test_no_false_alarm_and_streaming_equals_batch_on_production_logs():
    """Clean production logs (sedan on dry asphalt, suv on snow): no wheel sample is refused
    by the outlier guard, and the streaming face gives the batch numbers bit for bit."""
    for veh, road in (("sedan", "asphalt_dry"), ("suv", "snow")):
        vp = load_vehicle(veh)
        df = production_run(veh, road).table
        batch = _est(df, vp)
        assert (batch.qual == 0).all(), (veh, road)
        if veh == "sedan":
            s = sp.SpeedEstimator(vp, sp.config_for_log({"noise": "production"}, vp),
                                  dt=batch.state.dt)
            vs = [s.step([r[f"omega_{w}"] for w in W], r["ax"], r["yaw_rate"],
                         r["steer_angle"], [r[f"brake_torque_{w}"] for w in W],
                         [r[f"drive_torque_{w}"] for w in W]).vx
                  for r in df.to_dict("records")]
            np.testing.assert_array_equal(vs, batch.vx)


@pytest.fixture(scope="module")
def study():
    from contactpatch.studies import speed_abs

    new = speed_abs.run_study(seeds=range(2))
    old = speed_abs.run_study(seeds=range(2), baseline=True)
    return speed_abs, new, old


def test_speed_under_abs_on_production_sensors_median_and_coverage(study):
    """The grid of studies/speed_abs.py (4 surfaces x 60/90/120 km/h x sedan/suv, threshold
    ABS, production sensors), seeds 0-1 (48 cases, ~11 s). Measured: RMS median 0.47 %
    (before the ABS mode: 0.94 %), worst 1.23 % (1.83 %), pooled 95 % band coverage 96.3 %
    (93.6 %). Bounds: median <= 0.6 % (the 1 % target with margin; 8 seeds: 0.57 %), at least
    25 % below the baseline's median, coverage within the 90-99 % target."""
    mod, new, old = study
    s, b = mod.summary(new), mod.summary(old)
    assert s["rms_median_pct"] <= 0.6, s
    assert s["rms_median_pct"] <= 0.75 * b["rms_median_pct"], (s, b)
    assert 0.90 <= s["cover95_pooled"] <= 0.99, s


@pytest.mark.xfail(strict=True, reason="target RMS <= 1 % in every case is not met: seeds 0-1 "
                   "worst 1.23 % (sedan, wet asphalt, 60 km/h, seed 0), 4 of 48 cases above "
                   "1 %; seeds 0-7 worst 3.22 %, 68 of 192: the accelerometer's scale error "
                   "(+-1 %) integrated over the stop, which the braked wheels cannot observe "
                   "under the threshold ABS (docs/speed_abs.md)")
def test_speed_under_abs_every_case_meets_the_one_percent_target(study):
    """The target as stated, per case (strict xfail: turns red when it starts passing)."""
    mod, new, _ = study
    assert mod.summary(new)["rms_worst_pct"] <= mod.TARGET_RMS_PCT, mod.summary(new)
