"""The information bound on lambda* behind the paper-noise target of issue 5 §5.

``lambda_star_bound`` is an output-error Cramér-Rao bound: the sd below which no unbiased
estimator can locate lambda* from one braking event's wheel speed with the paper noise, even
knowing torque, speed, load and relaxation exactly. These tests check its model against the
bench, its value against a Monte-Carlo maximum-likelihood fit, and state what it says about
the issue's 4 % target on the bench's straight braking."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from contactpatch.studies import friction_bound as ef
from contactpatch.studies.logs import vehicle_from_meta

ROADS = ("asphalt_dry", "asphalt_wet", "cobblestone_dry", "snow")


@cache
def run(road: str, noise: str = "none"):
    from contactpatch.bench.simulate import simulate

    return simulate("straight-braking", road=road, noise=noise, tyre_model="burckhardt", seed=0)


def test_single_corner_model_reproduces_the_bench_wheel_speed_within_two_percent():
    """The bound's plant (one wheel, Burckhardt curve, relaxation, driven by the log's torque,
    true speed and true load) against the bench's 7-DOF wheel speed over the FL braking event:
    within 1.5 rad/s of ~74 rad/s (2 %; measured 0.04-0.80 rad/s: the bench adds combined slip,
    load-dependent details and RK4 on the whole car)."""
    errs = {r: ef.lambda_star_bound(run(r).table, run(r).meta, "fl")["model_error"]
            for r in ROADS}
    assert max(errs.values()) < 1.5, errs


def test_bound_equals_the_spread_of_a_monte_carlo_maximum_likelihood_fit():
    """With small noise (0.25 % instead of 5 %, so the problem is locally linear) a
    least-squares (= ML for white Gaussian noise) fit of theta to noisy model wheel speeds has
    an sd of lambda*_hat equal to the bound: 60 draws give the sd to +/- 9 % (1 sigma), so the
    ratio must lie in [0.75, 1.3] (measured 1.05)."""
    from scipy.optimize import least_squares

    df, meta = run("asphalt_dry").table, run("asphalt_dry").meta
    b = ef.lambda_star_bound(df, meta, "fl", omega_noise_pct=0.25)
    th, tq, v, fz, sig, w0, k0, dt, vp, _ = ef._bound_inputs(df, meta, "fl", None)
    args = (tq, v, fz, sig, w0, k0, dt, vp.jw, vp.rw, vp.f_roll, 4)
    om = ef._corner_omega(th, *args)
    rng = np.random.default_rng(0)
    est = []
    for _ in range(60):
        y = om + rng.standard_normal(len(om)) * b["sd_omega"]
        fit = least_squares(lambda q, y=y: ef._corner_omega(th * q, *args) - y, np.ones(3),
                            x_scale=np.full(3, 0.01), method="lm")
        t1, t2, t3 = th * fit.x
        est.append(math.log(t1 * t2 / t3) / t2)
    ratio = float(np.std(est, ddof=1)) / b["sd"]
    assert 0.75 <= ratio <= 1.3, (ratio, b["sd"], np.std(est, ddof=1))
    assert abs(np.mean(est) / b["lam_star"] - 1.0) < 0.01, np.mean(est)


@pytest.mark.slow
def test_paper_noise_bound_on_lambda_star_is_wider_than_the_issue_target():
    """Why the strict xfail of the 4 % target stays: on the bench's straight braking with paper
    noise (wheel speed sd = 5/3 % of its peak, white at 1 kHz), the Cramér-Rao sd of lambda*
    for the FL event is 49 % dry, 94 % wet, 38 % cobblestone, 518 % snow of lambda* per wheel
    -- every one far above 4 %, so no unbiased per-wheel estimator (RLS or other) meets
    |lambda %| <= 4 % except by chance. (Pooling the four wheels on a uniform road: 3.2 / 9.1
    / 11.2 / 331 %, the reviewer's figures: only dry asphalt pooled comes under 4 %.)
    Asserted: the per-wheel bound exceeds 4 % on every surface."""
    sd = {r: ef.lambda_star_bound(run(r, "paper").table, run(r, "paper").meta, "fl")["sd_pct"]
          for r in ROADS}
    assert min(sd.values()) > 4.0, sd


def _fl_track(road: str, noise: str):
    import dataclasses

    from contactpatch.estimators.friction_peak import config_for_log, identify_log

    sim = run(road, noise)
    # the seed's RLS (a log's default method is now "oe")
    opt = dataclasses.replace(config_for_log(sim.meta), method="rls")
    res = identify_log(sim.table, vehicle_from_meta(sim.meta),
                       sim.table["vx_ref"].to_numpy(float), opt)
    ev = next(e for e in res.events if e.wheel == 0)
    return ev.track, float(sim.table["true_slip_peak_fl"].iloc[-1])


def test_rls_lambda_star_sd_covers_the_noise_free_error():
    """The RLS sd of lambda* (delta method at the best th2, plus the spread of lambda* over the
    bank's 1-sigma likelihood-ratio set of th2, inflated for correlated residuals) covers the
    actual noise-free error: |error| <= 3 sd on every surface (measured errors 0.1-1.9 %, sd
    0.3-5.4 %; the sd at fixed th2 alone was 0.1-2 %, e.g. snow 1.9 % error at 0.2 % sd), and
    stays informative (sd <= 10 % of lambda*)."""
    rows = {}
    for r in ROADS:
        tr, true = _fl_track(r, "none")
        rows[r] = (tr.lam_star[-1] - true, tr.lam_star_sd[-1], true)
    assert all(abs(e) <= 3 * sd for e, sd, _ in rows.values()), rows
    assert all(sd <= 0.1 * t for _, sd, t in rows.values()), rows


@pytest.mark.slow
def test_rls_says_it_does_not_know_lambda_star_on_snow_with_paper_noise():
    """Snow with paper noise (Cramér-Rao sd 518 % of lambda*): the RLS sd is >= 50 % of
    lambda* (measured 805 %), not the 14 % it claimed at fixed th2. (On dry asphalt it still
    claims 4-8 % against a -35 % error: the error there is a bias of the estimate towards the
    end of the data, which no local variance sees; reported, not asserted.)"""
    tr, true = _fl_track("snow", "paper")
    assert tr.lam_star_sd[-1] >= 0.5 * true, (tr.lam_star_sd[-1], true)
