"""The wheel-dynamics friction-peak fit (method "oe", estimators/friction_oe.py).

Synthetic pooled events: a slip trajectory that ramps past the peak and then cycles as an ABS
does (0.5 .. 1.3 lambda*, 10 Hz), friction samples on a Magic Formula curve (the estimator's
family: the accuracy claims on other truths are the campaign's, tests/studies).
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from contactpatch.estimators import _peak_oe as k
from contactpatch.estimators._friction_config import OEConfig
from contactpatch.estimators.friction_oe import (
    WheelDynamicsPeakEstimator,
    identify_oe,
    noise_floor,
)
from contactpatch.estimators.friction_samples import FrictionSampleConfig, find_events

D, B, C, E = 1.15, 12.0, 1.65, 0.3


def mf(lam, d=D, b=B, c=C, e=E):
    bu = b * np.asarray(lam)
    return d * np.sin(c * np.arctan(bu - e * (bu - np.arctan(bu))))


def true_peak(d=D, b=B, c=C, e=E):
    r = minimize_scalar(lambda x: -mf(x, d, b, c, e), bounds=(1e-4, 0.9), method="bounded",
                        options={"xatol": 1e-12})
    return r.x, -r.fun


def abs_slip(lam_star, n=240, ramp=60, top=1.3):
    """Braking slip of a pooled event: a ramp to top lambda*, then 10 Hz cycles."""
    t = np.arange(n) / 200.0
    lam = np.empty(n)
    lam[:ramp] = np.linspace(0.0, top * lam_star, ramp)
    ph = 2 * np.pi * 10.0 * (t[ramp:] - t[ramp])
    lam[ramp:] = lam_star * (0.9 + 0.4 * np.cos(ph))
    return lam


def test_peak_of_the_kernel_matches_a_bounded_minimisation():
    """lambda* of the MF family in closed form (Newton on C atan(phi) = pi/2) against scipy's
    bounded search on the curve: to 1e-7 (the search's tolerance, scaled)."""
    for e in (-1.0, 0.0, 0.3, 0.8):
        p = np.array([D, B, C, e, 1.0, 0.0])
        lam, mu, ok = k._peak(0, p)
        ref_l, ref_m = true_peak(e=e)
        assert ok
        assert abs(lam - ref_l) < 1e-7 and abs(mu - ref_m) < 1e-9, (e, lam, ref_l, mu, ref_m)
    # Burckhardt: the closed form of docs/methods.md section E
    lam, mu, ok = k._peak(1, np.array([1.2801, 23.99, 0.52, 1.0, 0.0, 0.0]))
    assert ok and abs(lam - 0.170) < 1e-3 and abs(mu - 1.17) < 5e-3


@pytest.mark.parametrize("fam", [0, 1])
def test_analytic_jacobian_matches_central_differences(fam):
    """The residuals' analytic Jacobian (both families, every parameter) against central
    differences of the residual function (step 1e-6 relative: truncation ~1e-12, rounding
    ~1e-10 of terms of order 1, hence a tolerance of 1e-6 relative to the largest entry)."""
    rng = np.random.default_rng(2)
    sl = np.ascontiguousarray(rng.uniform(0.0, 0.3, (12, 4)))
    wa = rng.uniform(0.0, 0.5, 12)
    wb = rng.uniform(0.3, 1.0, 12)
    p = (np.array([1.1, 12.0, 1.6, 0.4, 0.95, 0.003]) if fam == 0
         else np.array([1.2, 24.0, 0.5, 0.95, 0.003, 0.0]))
    r = np.empty(12)
    jac = np.empty((12, k.NPAR))
    ss = k._jacobian(fam, p, sl, wa, wb, r, jac)
    ref_r = np.empty(12)
    assert ss == pytest.approx(k._residuals(fam, p, sl, wa, wb, ref_r), rel=1e-14)
    np.testing.assert_allclose(r, ref_r, rtol=0, atol=1e-14)
    num = np.empty_like(jac)
    for i in range(k.NPAR):
        h = 1e-6 * (abs(p[i]) + 1e-2)
        a, b = p.copy(), p.copy()
        a[i] += h
        b[i] -= h
        ra, rb = np.empty(12), np.empty(12)
        k._residuals(fam, a, sl, wa, wb, ra)
        k._residuals(fam, b, sl, wa, wb, rb)
        num[:, i] = (ra - rb) / (2 * h)
    np.testing.assert_allclose(jac, num, rtol=0, atol=1e-6 * np.abs(num).max())


def test_noise_free_pooled_event_recovers_the_peak_and_is_valid():
    """Noise-free samples on the fitted family, through the peak: lambda* within 0.5 %, mu*
    within 0.2 % (the prior on C, E pulls slightly), status valid."""
    lam_star, mu_star = true_peak()
    lam = abs_slip(lam_star)
    mu = mf(lam)
    tr = identify_oe(lam, mu, mu, OEConfig(c0=C, e0=E, sig_gain=0.0), s_floor=1e-3)
    assert tr.status[-1] == 2, tr.status[-1]
    assert abs(tr.lam_star[-1] / lam_star - 1) < 5e-3, (tr.lam_star[-1], lam_star)
    assert abs(tr.mu_star[-1] / mu_star - 1) < 2e-3, (tr.mu_star[-1], mu_star)
    assert np.all(np.isfinite(tr.lam_star)) and np.all(np.isfinite(tr.lam_star_sd))


def test_streaming_equals_batch_to_the_last_bit():
    rng = np.random.default_rng(3)
    lam_star, _ = true_peak()
    lam = abs_slip(lam_star, n=120)
    mu = mf(lam) + 0.01 * rng.standard_normal(lam.size)
    mb = 0.9 * mu
    cfg = OEConfig()
    batch = identify_oe(lam, mu, mb, cfg, s_floor=0.01, nmax=260)
    est = WheelDynamicsPeakEstimator(cfg, s_floor=0.01, nmax=260)
    rows = np.array([est.step(a, b, c) for a, b, c in zip(lam, mu, mb, strict=True)])
    np.testing.assert_array_equal(rows[:, 0], batch.lam_star)
    np.testing.assert_array_equal(rows[:, 2], batch.lam_star_sd)
    np.testing.assert_array_equal(rows[:, 4], batch.status)


def test_an_event_short_of_the_peak_is_not_valid_unless_its_interval_is_narrow():
    """Slip up to 0.5 lambda* with noise: the peak is not reached, so the estimate is valid
    only if its 95 % interval is within +-10 %; otherwise flagged (no peak / wide), sd > 0."""
    rng = np.random.default_rng(1)
    lam_star, _ = true_peak()
    lam = np.linspace(0.0, 0.5 * lam_star, 200)
    mu = mf(lam) + 0.01 * rng.standard_normal(lam.size)
    tr = identify_oe(lam, mu, mu, OEConfig(), s_floor=0.01)
    st, sl = int(tr.status[-1]), float(tr.lam_star_sd[-1])
    if st == 2:
        assert 2 * sl <= 0.1 * tr.lam_star[-1], (tr.lam_star[-1], sl)
    else:
        assert st in (4, 5, 8), st
    assert np.all(np.isfinite(tr.mu_star)) and sl > 0


def test_the_interval_is_never_narrower_than_the_noise_floor_bound():
    """Noise-free data: the residuals vanish, but the sd of lambda* keeps the Cramér-Rao sd of
    the nominal noise (s_floor): it grows with the floor as sqrt-of-variance does (x10)."""
    lam_star, _ = true_peak()
    lam = abs_slip(lam_star)
    mu = mf(lam)
    cfg = OEConfig(c0=C, e0=E, sig_gain=0.0, w_floor=0.0, sig_c=10.0, sig_e=10.0)
    a = identify_oe(lam, mu, mu, cfg, s_floor=1e-3).lam_star_sd[-1]
    b = identify_oe(lam, mu, mu, cfg, s_floor=1e-2).lam_star_sd[-1]
    assert a > 0 and 8.0 < b / a < 12.0, (a, b)


def test_the_pinned_brake_gain_enters_the_mu_interval():
    """With the gain pinned (default) the mu* sd includes sig_gain x mu*."""
    lam_star, mu_star = true_peak()
    lam = abs_slip(lam_star)
    mu = mf(lam)
    tr = identify_oe(lam, mu, mu, OEConfig(sig_gain=0.15), s_floor=1e-3)
    assert tr.mu_star_sd[-1] >= 0.15 * tr.mu_star[-1] * 0.999, (tr.mu_star_sd[-1], mu_star)


@pytest.mark.parametrize("seed", [0])
def test_coverage_of_the_interval_on_noisy_synthetic_events(seed):
    """40 events, white noise at the floor (sd 0.01 per sample): the 95 % interval of lambda*
    covers the truth in at least 85 % of the valid events (binomial: 38/40 expected, 34 is
    the 1st percentile), and no valid event is off by more than 4 sd."""
    rng = np.random.default_rng(seed)
    lam_star, mu_star = true_peak()
    cfg = OEConfig(c0=C, e0=E, sig_gain=0.0)
    s_floor = 0.01 / math.sqrt(cfg.window)
    z = []
    for _ in range(40):
        lam = abs_slip(lam_star * rng.uniform(0.95, 1.05))
        peak = true_peak(b=B * lam_star / (lam.max() / 1.3))[0]
        mu = mf(lam, b=B * lam_star / (lam.max() / 1.3)) + 0.01 * rng.standard_normal(lam.size)
        tr = identify_oe(lam, mu, mu, cfg, s_floor=s_floor)
        if tr.status[-1] == 2:
            z.append((tr.lam_star[-1] - peak) / tr.lam_star_sd[-1])
    z = np.abs(np.array(z))
    assert len(z) >= 30, len(z)
    assert np.mean(z <= 2.0) >= 0.85 and z.max() < 4.0, (np.mean(z <= 2.0), z.max())


def test_noise_floor_formula():
    cfg = OEConfig(omega_noise=0.002, window=4)
    got = noise_floor(cfg, jw=1.2, rw=0.31, fz=4000.0, dt=0.005)
    sig_w = 0.002 * 25.0 / 0.31
    assert got == pytest.approx(1.2 * math.sqrt(2) * sig_w / (4 * 0.005 * 0.31 * 4000.0))


def test_pooled_events_keep_the_abs_cycles():
    """A brake torque that dumps (ABS) ends the seed's event at the first release; the pooled
    event runs through the cycles and ends at the brake release (after the gap)."""
    n = 300
    tb = np.full((n, 1), 1500.0)
    tb[:20, 0] = np.linspace(0, 1500, 20)
    for c in range(60, 240, 40):
        tb[c:c + 10, 0] = 600.0          # dumps
    tb[260:, 0] = 0.0
    v = np.full(n, 25.0)
    lam = np.full((n, 1), 0.05)
    seed = find_events(tb, v, lam, FrictionSampleConfig())
    pooled = find_events(tb, v, lam, FrictionSampleConfig(pool=True, pool_samples=400))
    assert seed[0].stop <= 61, seed
    assert len(pooled) == 1 and pooled[0].stop == 260 and pooled[0].reason == "release", pooled


def test_brake_gains_from_the_force_balance_recover_known_gains():
    """Synthetic stop: four wheels whose brake torques cycle out of phase (ABS at 7-11 Hz),
    true gains (0.9, 1.0, 1.1, 0.95), the force balance -m ax = sum g_i T_i/R + drag plus
    white accelerometer noise (0.1 m/s^2) and an offset of 0.3 m/s^2: the posterior means
    are within 3 posterior sd of the truth and the sd are well below the prior's 0.15; with
    no braking samples the prior comes back."""
    from types import SimpleNamespace

    from contactpatch.estimators._friction_gain import brake_gains
    from contactpatch.vehicle.params import load_vehicle

    vp = load_vehicle()
    rng = np.random.default_rng(4)
    n = 800
    t = np.arange(n) / 200.0
    g_true = np.array([0.9, 1.0, 1.1, 0.95])
    tb = np.column_stack([(1400.0 if w < 2 else 500.0)
                          * (1.0 + 0.35 * np.sin(2 * np.pi * f * t + ph))
                          for w, (f, ph) in enumerate(((7.0, 0.0), (8.3, 1.0), (9.7, 2.0),
                                                       (11.0, 3.0)))])
    fz = np.tile([5000.0, 5000.0, 2500.0, 2500.0], (n, 1))
    v = np.full(n, 20.0)
    force = (g_true * tb).sum(axis=1) / vp.rw + 0.5 * vp.rho_air * vp.cda * v ** 2
    ax = -force / vp.m + 0.3 + 0.1 * rng.standard_normal(n)
    mb = tb / (vp.rw * fz)
    s = SimpleNamespace(t=t, mu=mb.copy(), mu_brake=mb, fz=fz, ax=ax, v=v, valid=None)
    g, sd = brake_gains(s, vp, 0.15)
    assert np.all(np.abs(g - g_true) <= 3 * sd), (g, sd)
    assert np.all(sd < 0.05), sd
    s0 = SimpleNamespace(t=t, mu=mb * 0, mu_brake=mb * 0, fz=fz, ax=ax, v=v, valid=None)
    g0, sd0 = brake_gains(s0, vp, 0.15)
    assert np.all(g0 == 1.0) and np.all(sd0 == 0.15)


def test_slip_model_spread_widens_and_demotes_but_never_narrows():
    """The second slip model's fit: an identical fit leaves the track as it is; a fit 30 %
    away widens lambda*'s sd to at least half the disagreement, and a valid estimate whose
    widened interval fails the rule becomes 'wide interval' (peak reached) or 'no peak'."""
    import dataclasses

    from contactpatch.estimators.friction_oe import slip_model_spread

    lam_star, mu_star = true_peak()
    lam = abs_slip(lam_star)
    tr = identify_oe(lam, mf(lam), mf(lam), OEConfig(c0=C, e0=E, sig_gain=0.0), s_floor=1e-3)
    assert tr.status[-1] == 2
    same = slip_model_spread(tr, tr, lam)
    np.testing.assert_array_equal(same.lam_star_sd, tr.lam_star_sd)
    np.testing.assert_array_equal(same.status, tr.status)
    far = dataclasses.replace(tr, lam_star=tr.lam_star * 1.3)
    out = slip_model_spread(tr, far, lam)
    v = tr.status == 2
    assert np.all(out.lam_star_sd >= tr.lam_star_sd)
    assert np.all(out.lam_star_sd[v] >= 0.5 * 0.3 * tr.lam_star[v] - 1e-12)
    assert out.status[-1] == 8 and not np.any(out.status == 2), np.unique(out.status)
    short = lam * 0.5        # the peak not reached: the lower bound, sd 1
    out2 = slip_model_spread(tr, far, short)
    assert out2.status[-1] == 4 and out2.lam_star_sd[-1] == 1.0
    # the output is the fit's lower bound (not the largest slip seen, which lies past the
    # peak under the threshold ABS), and it lies below the truth
    assert out2.lam_star[-1] == tr.lam_lb[-1] and out2.mu_star[-1] == tr.mu_lb[-1]
    assert 0.0 < out2.lam_star[-1] <= lam_star and 0.0 < out2.mu_star[-1] <= mu_star


def _brush_mu(lam, fz=4000.0, v=25.0, ck=80000.0, mu_s=1.1, mu_k0=1.0, mu_inf=0.8):
    from contactpatch.tyre.brush import brush_force

    return np.array([-brush_force(fz, -x, 0.0, v, ck, 1e5, mu_s, mu_k0, mu_inf, 10.0)[0] / fz
                     for x in lam])


def test_coverage_on_a_brush_truth_with_the_tir_priors():
    """The coverage claim on a truth the estimator does not share: a brush curve (bench's
    tyre/brush.py), the shape priors of the believed .tir at the load (not the truth's), white
    noise 0.01 per sample. The 95 % interval covers the truth in at least 85 % of the valid
    events, none valid beyond 4 sd, and the check is not empty (at least 10 valid of 30)."""
    from contactpatch.estimators.friction_oe import shape_prior
    from contactpatch.tyre.brush import brush_peak
    from contactpatch.vehicle.params import load_vehicle

    rng = np.random.default_rng(0)
    c0, e0 = shape_prior(load_vehicle(), 4000.0)
    cfg = OEConfig(c0=c0, e0=e0, sig_gain=0.0)
    s_floor = 0.01 / math.sqrt(cfg.window)
    z, codes = [], []
    for _ in range(30):
        ck = 80000.0 * rng.uniform(0.85, 1.15)
        lam_star, mu_star = brush_peak(4000.0, 25.0, ck, 1e5, 1.1, 1.0, 0.8)
        lam = abs_slip(lam_star)
        mu = _brush_mu(lam, ck=ck) + 0.01 * rng.standard_normal(lam.size)
        tr = identify_oe(lam, mu, mu, cfg, s_floor=s_floor)
        codes.append(int(tr.status[-1]))
        if tr.status[-1] == 2:
            z.append((tr.lam_star[-1] - lam_star) / tr.lam_star_sd[-1])
        else:   # flagged: a lower bound (4, 5) never above the truth
            if tr.status[-1] in (4, 5):
                assert tr.lam_star[-1] <= lam_star and tr.mu_star[-1] <= mu_star, tr
    z = np.abs(np.array(z))
    assert len(z) >= 10, codes
    assert np.mean(z <= 2.0) >= 0.85 and z.max() < 4.0, (np.mean(z <= 2.0), z.max(), codes)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_lower_bound_lies_below_the_truth_when_the_abs_runs_past_the_peak(seed):
    """The flagged lower bound (lam_lb, mu_lb: the output of 'no peak' and 'implausible') on
    events that run past the peak (the threshold ABS, up to 1.3 lambda*) with noise 3x the
    floor: never above the truth, while the largest slip seen (the old output) is 1.3 lambda*;
    and a flagged estimate outputs exactly the bound."""
    rng = np.random.default_rng(seed)
    lam_star, mu_star = true_peak()
    lam = abs_slip(lam_star)
    mu = mf(lam) + 0.03 * rng.standard_normal(lam.size)
    tr = identify_oe(lam, mu, 0.8 * mu, OEConfig(sig_gain=0.15), s_floor=0.01)
    fitted = tr.status > 1
    assert fitted.any()
    assert np.all(tr.lam_lb[fitted] <= lam_star), (tr.lam_lb[fitted].max(), lam_star)
    assert np.all(tr.mu_lb[fitted] <= mu_star), (tr.mu_lb[fitted].max(), mu_star)
    assert tr.lam_lb[-1] > 0.3 * lam_star and tr.mu_lb[-1] > 0.5 * mu_star, tr   # informative
    assert lam.max() > 1.2 * lam_star
    flag = (tr.status == 4) | (tr.status == 5)
    assert np.array_equal(tr.lam_star[flag], tr.lam_lb[flag])
    assert np.array_equal(tr.mu_star[flag], tr.mu_lb[flag])
