"""m, Iz, Lf identification (METHODS.md §D): recovered from a linear single-track vehicle with
first-order tyre relaxation, integrated with solve_ivp (independent oracle), under the 4 s
identification schedule, starting from the paper's wrong beliefs (m +10 %, Iz +7 %, Lf +7 %);
no excitation -> believed values kept."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

from contactpatch.conventions import WHEELS, G
from contactpatch.estimators.parameters import (
    identify_parameters,
    preamble_steer,
    relaxation_lengths,
)
from contactpatch.vehicle.params import load_vehicle

CF, CR = 9.0e4, 1.1e5  # axle cornering stiffnesses of the oracle [N/rad]


def single_track_log(p, *, steer=True, accel=True, dur=4.0, v0=25.0, dt=1e-3):
    """The identification schedule (parameters.PREAMBLE_STEER): 2 s at a_x = 2 m/s^2, then
    two-tone steer for 2 s."""
    drag = 0.5 * p.rho_air * p.cda
    big_l = p.wheelbase

    def delta(t):
        return preamble_steer(t - 2.0) if (steer and t >= 2.0) else 0.0

    sig_f, sig_r = relaxation_lengths(p)

    def inputs(t, x):
        u, vy, r, af, ar = x
        d = delta(t)
        fyf = CF * af  # relaxed slip angles: sigma alpha' + u alpha' = u alpha
        fyr = CR * ar
        fr_roll = -p.f_roll * p.m * G * p.lf / big_l / 2  # per rear wheel, static load
        target = 2.0 if (accel and t < 2.0) else 0.0
        fxf = (p.m * target + drag * u * u - 2 * fr_roll) / 2 / math.cos(d)
        return d, fxf, fr_roll, fyf, fyr

    def rhs(t, x):
        u, vy, r, af, ar = x
        d, fxf, fxr, fyf, fyr = inputs(t, x)
        c, s = math.cos(d), math.sin(d)
        du = (2 * fxf * c - fyf * s + 2 * fxr - drag * u * u) / p.m + r * vy
        dvy = (2 * fxf * s + fyf * c + fyr) / p.m - r * u
        dr = (p.lf * (2 * fxf * s + fyf * c) - p.lr * fyr) / p.iz
        daf = u / sig_f * (d - (vy + p.lf * r) / u - af)
        dar = u / sig_r * (-(vy - p.lr * r) / u - ar)
        return [du, dvy, dr, daf, dar]

    t = np.arange(int(round(dur / dt))) * dt
    sol = solve_ivp(rhs, (0, t[-1]), [v0, 0.0, 0.0, 0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-10,
                    max_step=2e-3)
    u, vy, r = sol.y[:3]
    rows = [inputs(tk, xk) for tk, xk in zip(t, sol.y.T, strict=True)]
    d, fxf, fxr, _, _ = (np.array(v) for v in zip(*rows, strict=True))
    der = np.array([rhs(tk, xk) for tk, xk in zip(t, sol.y.T, strict=True)])
    ax = der[:, 0] - r * vy
    ay = der[:, 1] + r * u
    omega = u / p.rw
    omega_dot = der[:, 0] / p.rw
    fz_f = p.m * G * p.lr / big_l / 2 - p.m * ax * p.h / big_l / 2
    torque_f = p.rw * fxf + p.f_roll * fz_f * p.rw + p.jw * omega_dot
    torque_r = p.jw * omega_dot  # rear Fx = -f_r Fz (static in the oracle: 0.3 % on m)
    cols = {"t": t, "steer_angle": d, "yaw_rate": r, "ax": ax, "ay": ay}
    for i, w in enumerate(WHEELS):
        cols[f"omega_{w}"] = omega
        cols[f"drive_torque_{w}"] = torque_f if i < 2 else torque_r
        cols[f"brake_torque_{w}"] = np.zeros_like(t)
    return pd.DataFrame(cols)


@pytest.fixture(scope="module")
def car():
    return load_vehicle()


@pytest.fixture(scope="module")
def oracle_log(car):
    return single_track_log(car)


def test_recovers_m_iz_lf_from_wrong_beliefs(car, oracle_log):
    believed = car.perturbed(m=1.10, iz=1.07, lf=1.07)
    ident = identify_parameters(oracle_log, believed)
    errs = {"m": ident.m / car.m - 1, "iz": ident.iz / car.iz - 1, "lf": ident.lf / car.lf - 1}
    # the model is the estimator's own: what is left is SVF lag and the leaky sideslip
    # integrator; 1 % (m, Lf) and 3 % (Iz, a second-stage fit) are a fifth of the errors removed
    assert abs(errs["m"]) < 0.01 and abs(errs["lf"]) < 0.01 and abs(errs["iz"]) < 0.03, (
        errs, ident.notes)
    assert abs(ident.cf / CF - 1) < 0.05 and abs(ident.cr / CR - 1) < 0.05, (ident.cf, ident.cr)
    assert ident.t_freeze == pytest.approx(4.0)
    assert ident.vehicle.lr == pytest.approx(car.wheelbase - ident.lf)


def test_without_excitation_keeps_believed_values_and_says_so(car):
    log = single_track_log(car, steer=False, accel=False)
    believed = car.perturbed(m=1.10, iz=1.07, lf=1.07)
    ident = identify_parameters(log, believed)
    assert ident.lf == believed.lf and ident.iz == believed.iz, ident
    assert any(n.startswith("Lf") for n in ident.notes), ident.notes


def test_lag_filter_kernel_matches_scipy_lfilter_at_constant_speed():
    """The relaxation lag x_k = a x_(k-1) + (1 - a) in_k, x_0 = in_0, is a one-pole IIR filter."""
    import numpy as np
    from scipy.signal import lfilter

    from contactpatch.estimators.parameters import _lag_filter

    rng = np.random.default_rng(0)
    x = rng.normal(size=2000)
    u, sigma, dt = np.full(2000, 20.0), 0.5, 1e-3
    a = np.exp(-20.0 * dt / sigma)
    expected, _ = lfilter([1 - a], [1, -a], x, zi=[a * x[0]])
    got = _lag_filter(u, sigma, dt)(x)
    assert np.allclose(got, expected, rtol=0, atol=1e-12), np.abs(got - expected).max()


def test_residual_scale_matches_ar1_variance_inflation():
    """residual_scale on AR(1) residuals e_k = a e_{k-1} + w_k (phi = 0, so y is the residual):
    n / n_eff must approach the AR(1) long-run factor (1 + a) / (1 - a) = 19 for a = 0.9, and
    k^2 = s^2/sigma^2 * 19 with s^2 = sigma_w^2/(1 - a^2). 200 000 samples: the sampling
    error of the summed autocorrelation is a few per cent, 10 % is the bound."""
    from scipy.signal import lfilter as _lf

    from contactpatch.estimators.parameters import residual_scale

    rng = np.random.default_rng(1)
    a, n = 0.9, 200_000
    e = _lf([1.0], [1.0, -a], rng.normal(0.0, 1.0, n))
    k, s, n_eff = residual_scale(e, np.zeros((n, 1)), np.ones(n, bool), [0.0], 1.0)
    ratio = n / n_eff
    assert abs(ratio / ((1 + a) / (1 - a)) - 1) < 0.10, ratio
    assert abs(s**2 / (1 / (1 - a**2)) - 1) < 0.05, s
    assert k == pytest.approx(math.sqrt(s**2 * ratio), rel=1e-12)


def test_change_beyond_max_change_from_belief_keeps_belief_with_note(car, oracle_log):
    """A belief 40 % heavier than the car: the (correct, noise-free) mass fit is -29 % from the
    belief, beyond max_change 25 %: the belief is kept and the note names mass and the change."""
    believed = car.perturbed(m=1.40)
    ident = identify_parameters(oracle_log, believed)
    assert ident.m == believed.m, ident.m
    assert any(n.startswith("mass") and "from the belief" in n for n in ident.notes), ident.notes


NOISE_SEEDS = (0, 3)
NOISE_BOUND = 5.0
"""|error| % of truth an identified value may have under paper noise without a note."""


@pytest.fixture(scope="module")
def noisy_preambles():
    """The bench's step-steer with its identification preamble and the paper's sensor noise,
    seeds 0 and 3 (shared by the tests below)."""
    sim = pytest.importorskip("contactpatch.bench.simulate")
    return {seed: sim.simulate("step-steer", noise="paper", seed=seed,
                               preamble="identification").table for seed in NOISE_SEEDS}


@pytest.mark.parametrize("seed", NOISE_SEEDS)
def test_paper_noise_identification_is_within_5_percent_or_keeps_belief_with_note(
        car, noisy_preambles, seed):
    """Under paper noise the fit of m, Iz, Lf was 9-38 % off with no note (issue 4 review).
    Each parameter must now be within NOISE_BOUND of truth, or keep its belief exactly with a
    note naming it: never silently wrong."""
    believed = car.perturbed(m=1.10, iz=1.07, lf=1.07)
    ident = identify_parameters(noisy_preambles[seed], believed)
    for key, prefix in (("m", "mass"), ("iz", "Iz"), ("lf", "Lf")):
        got, true, bel = getattr(ident, key), getattr(car, key), getattr(believed, key)
        err = 100 * (got / true - 1)
        noted = [n for n in ident.notes if n.startswith(prefix)]
        if noted:
            assert got == bel, (key, got, bel, noted)
        else:
            assert abs(err) <= NOISE_BOUND, (key, f"{err:+.1f} % with no note", ident.notes)
