"""Identification of m, Iz, Lf from ordinary driving (estimators/_ident_online.py).

Truth: the bench's drive-cycle (7-DOF car, MF tyres: not the identification's single-track
regression model). Tolerances: the issue's m 3 %, Lf 3 %, Iz 8 % noise-free; with the
production sensor profile each value is accepted within twice those or kept with a note.
The HAC covariance is checked against the sandwich written with loops (numpy oracle)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from contactpatch.bench.simulate import simulate
from contactpatch.estimators._ident_filters import hac_covariance
from contactpatch.estimators._ident_online import (
    ONLINE_CONFIG,
    TORQUE_GAIN_SD_DEFAULT,
    identify_log,
    identify_online,
    torque_gain_sd,
)
from contactpatch.estimators.parameters import identify_parameters
from contactpatch.vehicle.params import load_vehicle

TOL = {"m": 0.03, "iz": 0.08, "lf": 0.03}
KEPT = {"m": "mass", "iz": "Iz", "lf": "Lf"}


@pytest.fixture(scope="module")
def car():
    return load_vehicle()


@pytest.fixture(scope="module")
def clean_drive():
    return simulate("drive-cycle")


def _errors(res, car):
    return {"m": res.m / car.m - 1, "iz": res.iz / car.iz - 1, "lf": res.lf / car.lf - 1}


def test_hac_covariance_matches_the_sandwich_written_with_loops():
    rng = np.random.default_rng(3)
    n = 300
    x = np.column_stack([np.sin(np.arange(n) / 7.0), rng.normal(size=n)])
    e = np.zeros(n)
    for k in range(1, n):                      # AR(1) residuals: a correlation length of lags
        e[k] = 0.9 * e[k - 1] + rng.normal()
    theta = np.array([2.0, -1.0])
    y = x @ theta + e
    mask = np.ones(n, bool)
    mask[::5] = False                          # gated samples, taken as one sequence
    fit = np.linalg.lstsq(x[mask], y[mask], rcond=None)[0]
    got = hac_covariance(y, x, mask, fit)
    xs, es = x[mask], (y - x @ fit)[mask]
    ec = es - es.mean()
    ac = np.array([ec[: len(ec) - k] @ ec[k:] for k in range(len(ec))])
    band = int(np.nonzero(ac[1:] <= 0)[0][0]) + 1
    g = xs * es[:, None]
    omega = g.T @ g
    for k in range(1, band + 1):
        w = 1 - k / (band + 1)
        gk = g[k:].T @ g[:-k]
        omega += w * (gk + gk.T)
    a_inv = np.linalg.inv(xs.T @ xs)
    want = a_inv @ omega @ a_inv
    np.testing.assert_allclose(got, want, rtol=1e-9)


def test_hac_covariance_on_white_residuals_is_the_least_squares_one():
    rng = np.random.default_rng(4)
    n = 20000
    x = np.column_stack([rng.normal(size=n), np.ones(n)])
    y = x @ np.array([1.0, 0.5]) + 0.3 * rng.normal(size=n)
    fit = np.linalg.lstsq(x, y, rcond=None)[0]
    got = hac_covariance(y, x, np.ones(n, bool), fit)
    want = 0.09 * np.linalg.inv(x.T @ x)
    # the bandwidth is a few lags on white noise: within 10 % (sampling error ~1 %)
    np.testing.assert_allclose(np.diag(got), np.diag(want), rtol=0.1)


@pytest.mark.slow
@pytest.mark.parametrize("scale", [(1.10, 1.07, 1.07), (0.90, 0.93, 0.93)])
def test_drive_cycle_noise_free_identifies_m_iz_lf_from_wrong_beliefs(car, clean_drive, scale):
    believed = car.perturbed(*scale)
    out = identify_online(clean_drive.table, believed)
    assert out.t_update is not None and out.t_update < clean_drive.table["t"].iloc[-1]
    err = _errors(out.result, car)
    for p, tol in TOL.items():
        assert abs(err[p]) <= tol, (p, err, out.result.notes)
    v = out.result.vehicle
    assert (v.m, v.iz, v.lf) == (out.result.m, out.result.iz, out.result.lf)
    assert v.lf + v.lr == pytest.approx(car.wheelbase)
    assert out.result.t_freeze == out.t_update
    assert set(out.result.sd) == {"m", "iz", "lf"}
    assert out.result.sd["m"] <= 0.02 * believed.m and out.result.sd["iz"] <= 0.04 * believed.iz
    h = out.history
    assert h["t"].iloc[-1] == out.t_update and bool(h[["m_ok", "iz_ok", "lf_ok"]].iloc[-1].all())
    assert not h[["m_ok", "iz_ok", "lf_ok"]].iloc[:-1].all(axis=1).any()  # the first such one
    assert out.result.notes[-1].startswith(f"updated at t = {out.t_update:.1f} s")


@pytest.mark.slow
def test_the_update_uses_nothing_logged_after_it(car, clean_drive):
    believed = car.perturbed(1.10, 1.07, 1.07)
    df = clean_drive.table
    full = identify_online(df, believed)
    # a log that ends at the update (its last checkpoint there) and one 0.5 s longer give the
    # values of the whole log (to 1e-9: dt, the median time step, and the vectorised sums differ
    # in the last bits with the length; a use of later data would move them by orders more)
    for end in (full.t_update, full.t_update + 0.5):
        again = identify_online(df[df["t"] < end], believed)
        assert again.t_update == pytest.approx(full.t_update, abs=1e-9)
        np.testing.assert_allclose([again.result.m, again.result.iz, again.result.lf],
                                   [full.result.m, full.result.iz, full.result.lf], rtol=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_production_drive_cycle_accepts_within_twice_the_tolerance_or_keeps_with_a_note(
        car, seed):
    run = simulate("drive-cycle", noise="production", seed=seed)
    config = dataclasses.replace(ONLINE_CONFIG, compensate_attitude=True,
                                 torque_gain_sd=torque_gain_sd(run.meta))
    for scale in ((1.10, 0.93, 1.07), (0.90, 1.07, 0.93)):
        believed = car.perturbed(*scale)
        res = identify_log(run.table, run.meta, believed, compensate=True)
        online = identify_online(run.table, believed, config)
        assert (online.result.m, online.result.iz, online.result.lf) == (res.m, res.iz, res.lf)
        # never accepted wrong: every checkpoint at which a fit passed the rules is within
        # twice the tolerance (not only the final values, whose notes can hide a checkpoint)
        h = online.history
        for p, tol in TOL.items():
            passed = h[h[f"{p}_fit_ok"]]
            err_p = passed[p] / getattr(car, p) - 1
            assert (err_p.abs() <= 2 * tol).all(), (seed, scale, p, passed[["t", p]])
        err = _errors(res, car)
        applied = _errors(res.vehicle, car)
        for p, tol in TOL.items():
            noted = any(n.startswith(KEPT[p]) for n in res.notes)
            if not noted:
                assert abs(err[p]) <= 2 * tol, (seed, scale, p, err, res.notes)
            if res.t_freeze <= run.table["t"].iloc[-1]:     # updated: all three applied
                assert abs(applied[p]) <= 2 * tol, (seed, scale, p, applied)
            else:                                           # not updated: the beliefs
                assert applied[p] == pytest.approx(scale[("m", "iz", "lf").index(p)] - 1)
        # the ESC's brake-torque estimate is +/-18 % per wheel: the mass sd is floored by it
        assert any(n.startswith("mass") and "gain sd" in n for n in res.notes), res.notes


def test_a_log_with_the_preamble_is_identified_over_the_preamble_as_before(car):
    run = simulate("step-steer", preamble="identification", noise="none")
    believed = car.perturbed(1.10, 1.07, 1.07)
    got = identify_log(run.table, run.meta, believed)
    want = identify_parameters(run.table, believed)
    assert (got.m, got.iz, got.lf, got.t_freeze, got.notes) == (
        want.m, want.iz, want.lf, want.t_freeze, want.notes)
    assert ONLINE_CONFIG.hac and ONLINE_CONFIG.offsets_highpass and ONLINE_CONFIG.gate_wheels
    assert math.isinf(ONLINE_CONFIG.window)


def test_torque_gain_sd_from_the_sensor_profile_floors_the_mass_sd(car):
    # a bench log with exact torques: 0; a log without a profile (a real car's): the default
    assert torque_gain_sd({"noise": "none"}) == 0.0 and torque_gain_sd({"noise": "paper"}) == 0.0
    assert torque_gain_sd({}) == TORQUE_GAIN_SD_DEFAULT
    assert torque_gain_sd({"noise": "production"}) == TORQUE_GAIN_SD_DEFAULT
    prof = {"drive": {"gain_error_pct": 5.0},
            "brakes": {"pressure_error_pct": 10.0, "pad_friction_pct": 15.0,
                       "pad_drift_pct": 3.0}}
    # uniform +/-h has sd h/sqrt(3); the brake's two gains and its drift add in quadrature
    want = math.sqrt((10.0**2 + 15.0**2) / 3 + 3.0**2) / 100
    assert torque_gain_sd({"sensor_profile": prof}) == pytest.approx(want)
    prof["brakes"] = {}
    assert torque_gain_sd({"sensor_profile": prof}) == pytest.approx(0.05 / math.sqrt(3))


@pytest.mark.slow
def test_a_production_log_without_its_sensor_profile_is_not_accepted_wrong(car):
    """A real log has no bench ``sensor_profile``: the torque gains' sd must not fall to 0
    (then m was accepted 4-6 % off on production drive cycles)."""
    run = simulate("drive-cycle", noise="production", seed=0)
    assert torque_gain_sd(run.meta) == pytest.approx(TORQUE_GAIN_SD_DEFAULT)  # shipped profile
    for meta in ({k: v for k, v in run.meta.items() if k != "sensor_profile"},
                 {"sample_rate_hz": run.meta["sample_rate_hz"]}):
        believed = car.perturbed(1.10, 0.93, 1.07)
        res = identify_log(run.table, meta, believed, compensate=True)
        err = _errors(res, car)
        for p, tol in TOL.items():
            if not any(n.startswith(KEPT[p]) for n in res.notes):
                assert abs(err[p]) <= 2 * tol, (p, err, res.notes)
        assert any(n.startswith("mass") and "gain sd" in n for n in res.notes), res.notes
