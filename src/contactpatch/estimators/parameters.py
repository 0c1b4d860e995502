"""Online identification of mass m, yaw inertia Iz and CoG position Lf (METHODS.md §D).

[K] identifies m, Iz and Lf "with the same approach" in the first seconds of a run and then
freezes them for the force estimator; its ref. 17 was unavailable. The three steps follow
METHODS.md §D, each a recursive least-squares fit (no forgetting, mu = 1) run on the
:mod:`contactpatch.estimators.rls` kernel over the identification window [t0, t0 + window):

* **D1, mass.** Straight running (|delta| < 3 mrad, |a_y| < 0.3 m/s^2, |r| < 0.02 rad/s): the
  wheel rows give the sum of the longitudinal forces independently of m,
  ``sum_i (T_i - T_b,i - J w_dot_i)/R_w - drag = m (a_x + f_r g) + F_res`` with the believed drag
  ``0.5 rho CdA u^2`` and rolling resistance ``f_r m g`` (it scales with the unknown m, hence
  ``a_x + f_r g``); theta = [m, F_res], theta0 = [m_believed, 0], P0 = diag(500^2, 200^2) [kg^2,
  N^2], measurement sigma 200 N. Deviation from METHODS.md: no |a_x| > 0.5 m/s^2 gate: the
  low-a_x straight samples are what separates m from F_res.
* **D2, Lf and axle cornering stiffnesses.** Linear range (|a_y| < 3 m/s^2, u > 10 m/s, and
  |a_x| < 0.5 m/s^2: no braking or traction transient):
  ``m_hat a_y - (Fx_fl + Fx_fr) sin(delta) = Cf (delta - beta) - Cr beta - D r/u`` with
  ``D = Cf Lf - Cr Lr``; beta = v_y/u, v_y the leaky integral (5 s) of ``a_y - r u``; u from the
  wheel speeds (the non-driven axle, or all four for awd). The leak is a high-pass
  ``s/(s + 1/5 s)`` on beta; the same high-pass is applied to y, delta and r/u, otherwise the
  leak alone biases D (and Lf, which is 1/(Cf + Cr) times as sensitive) by tens of per cent.
  Then ``Lf = (D + Cr L)/(Cf + Cr)`` with the wheelbase L known.
  theta0 = [1e5, 1e5, 0] [N/rad, N/rad, N m/rad], P0 = 1e12 I, sigma 100 N
  (a weak prior: with 1e10 I it still pulled the weakly excited D towards 0 by 2 %).
  **Onset of saturation** (``saturation=True``, default): each axle force gets a cubic term,
  ``Fy_f = Cf a_f - Ef a_f^3``, ``Fy_r = Cr a_r - Er a_r^3`` (the odd Taylor term of any tyre
  curve, Magic Formula included), with the slip angles a_f = delta - beta - Lf r/u,
  a_r = -beta + Lr r/u of the previous pass (six passes), Ef, Er unknowns with prior 1e18.
  Why: on low friction the preamble's slip angles (~9 mrad) use half of the grip, the axle
  curves bend, and the linear fit takes that for a shorter Lf. Measured on the bench preamble
  with correct beliefs (issue 4 review): mu-split-lane-change (left mu 0.3) Lf -7.6 %
  (0.8167 vs 0.8839 m) linear, -0.7 % with the cubic term; uniform mu 0.3 -13.9 % -> -0.4 %,
  mu 0.5 -4.3 % -> -1.1 %, dry -1.2 % -> -0.4 %; Iz (D3, same cubic model) within 1.1 % on
  all four. Not the VDC (switching it off changed Lf by 0.1 %) nor the left/right asymmetry
  (uniform 0.3 is worse than the split). Beyond the cubic range (a_y near the grip limit) the
  model fails again; the |a_y| < 3 m/s^2 gate assumes mu >~ 0.3.
* **D3, yaw inertia.** ``Iz r_dot = Lf Fy_f - Lr Fy_r + M_x`` with ``Fy_f = Cf (delta - beta -
  Lf r/u)``, ``Fy_r = Cr (-beta + Lr r/u)`` and M_x the yaw moment of the longitudinal forces
  (delta and tracks as in [K] eq 1); theta = [Iz], theta0 = Iz_believed, P0 = (0.5 Iz)^2, sigma
  200 N m (with the cubic terms of D2 in Fy_f, Fy_r). D3 runs over the same window after D2
  (the window is buffered), so all three are known at the freeze time t0 + window.

Signals are those of the force estimator (same state-variable filter). A step without enough
excitation (fewer than ``min_samples`` gated samples, or a result outside its physical range)
keeps the believed value and says so in ``notes``. So does a fit whose sd from the actual
residuals (:func:`residual_scale`: rms over sigma, inflated by sqrt(n/n_eff) for their
autocorrelation) is above ``max_sd`` (``max_sd_iz``), or that moves more than ``max_change``
from the belief. Why (issue 4 review): with the bench's paper noise the fits were 9-38 % off
(step-steer seed 0: m -9.3 %, Iz -38 %, Lf -17 %) while the fixed-sigma P accepted them; the
residual sd is m 73-87 kg, Lf 0.11-0.14 m (seeds 0-4; errors -114..+75 kg, Lf -17..-5 %, about
1 sd), so all three keep their beliefs with notes; noise-free the scale stays near or below 1
(Iz 1.25) and nothing changes. Low-passing the mass regression (5/2/1 Hz, both sides) was tried
to cut the wheel-acceleration noise: no consistent gain and an over-confident sd, not kept.
Units SI; frames ISO 8855.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit
from scipy.signal import bilinear, lfilter

from contactpatch.conventions import G
from contactpatch.estimators.forces import (
    ForceEstimator,
    ForceEstimatorConfig,
    _raw_matrix,
    check_channels,
    vertical_loads,
)
from contactpatch.estimators.rls import RLSConfig, RLSState, _rls_run
from contactpatch.vehicle.params import VehicleParams

PREAMBLE_TONES = ((0.008, 0.6), (0.004, 1.9))
"""Steer of the identification preamble after its 2 s at a_x = 2 m/s^2: a sum of sines
(amplitude [rad], frequency [Hz]). METHODS.md §D proposes one tone (0.01 rad at 0.7 Hz); at one
frequency the three lateral regressors of D2 are three phasors in a plane, so Cf, Cr and D are
not separable (only the start transient informs them). Two tones make them identifiable; the
peak a_y stays below 3 m/s^2 at 100 km/h on the default car (the linear range of D2)."""


P0_LATERAL = 1e12
"""Prior variance of Cf, Cr [N^2/rad^2] and D [(N m/rad)^2] in D2."""


def preamble_steer(tau):
    """Road-wheel steer [rad], left +, of the preamble's steering part, tau [s] from its start."""
    tau = np.asarray(tau, dtype=float)
    return sum(a * np.sin(2 * np.pi * f * tau) for a, f in PREAMBLE_TONES)


@dataclass(frozen=True)
class IdentificationConfig:
    """t0 [s] start and window [s] length of the identification (METHODS.md §D: 4 s schedule);
    leak_s: time constant of the sideslip integrator [s]; min_samples: gated samples needed per
    step; sigma_*: measurement standard deviations [N, N, N m] (they set the RLS weight against
    the prior); relaxation: model the tyres' lateral relaxation (first-order lag sigma/u);
    saturation: cubic axle-force terms in D2/D3 (onset of saturation, see the module notes);
    max_sd: a parameter is accepted only if its standard deviation is below this fraction of
    its scale (m, wheelbase, Iz); the sd is the RLS P with those sigmas, scaled up (never down)
    by :func:`residual_scale`, i.e. by the actual residuals inflated for their autocorrelation;
    max_sd_iz: the same bound for Iz, a second-stage fit on D2's model: its smooth model-error
    residuals (n_eff of a few samples) give an sd of ~2 % noise-free, beside errors below 3 %;
    max_change: an identified value more than this fraction away from the belief is
    implausible (the beliefs are expected within ~10 %) and keeps the belief, with a note."""

    t0: float = 0.0
    window: float = 4.0
    leak_s: float = 5.0
    min_samples: int = 200
    relaxation: bool = True
    saturation: bool = True
    max_sd: float = 0.02
    max_sd_iz: float = 0.03
    max_change: float = 0.25
    sigma_mass: float = 200.0
    sigma_lat: float = 100.0
    sigma_yaw: float = 200.0


@dataclass(frozen=True)
class IdentifiedParameters:
    """Result: m [kg], iz [kg m^2], lf [m] (Lr = L - Lf), cf, cr [N/rad] axle cornering
    stiffnesses, f_res [N]; t_freeze [s] from which they apply; vehicle: the believed parameters
    with m, iz, lf, lr replaced; samples: gated sample count per step; notes: steps that kept
    the believed value, and why."""

    m: float
    iz: float
    lf: float
    cf: float
    cr: float
    f_res: float
    t_freeze: float
    vehicle: VehicleParams
    samples: dict
    notes: tuple[str, ...]


def _rls_fit(y, phi, mask, theta0, p0, sigma, dt):
    """RLS without forgetting over the gated samples (others skipped).

    Returns (theta, P): the estimate and its covariance for white residuals of standard
    deviation sigma. Scaled by the residuals alone it gave unexcited fits false confidence, so
    the acceptance uses it scaled up, never down, by :func:`residual_scale`.
    """
    # the kernel weighs each row by dt (P^-1 += dt w^T w): scale so that the weight is 1/sigma^2
    c = 1.0 / (sigma * math.sqrt(dt))
    ys = np.ascontiguousarray(np.where(mask, y * c, np.nan)[:, None])
    ws = np.ascontiguousarray((phi * c)[:, None, :])
    st = RLSState.initial(theta0, p0)
    n_samples, n = phi.shape
    out = [np.empty((n_samples, n)), np.empty((n_samples, n)), np.empty(n_samples),
           np.empty(n_samples), np.empty(n_samples, dtype=np.bool_)]
    _rls_run(st.a, st.p, ys, ws, RLSConfig(mode="fixed", dt=dt, lam_fixed=0.0).params(), *out)
    return st.a, st.p


def residual_scale(y, phi, mask, theta, sigma):
    """Factor k [-] by which the fixed-sigma covariance of :func:`_rls_fit` understates the
    actual one: ``k^2 = (s^2 / sigma^2) (n / n_eff)`` with s^2 the mean square of the gated
    residuals ``y - phi theta`` and ``n / n_eff = 1 + 2 sum_k rho_k`` from their
    autocorrelation rho_k (summed up to the first non-positive lag; the gated samples taken as
    one sequence). Returns (k, s [unit of y], n_eff). Scaling by rho_e alone is conservative
    for regressors slower than the residuals (the exact factor is sum rho_e rho_phi)."""
    e = (y - phi @ np.asarray(theta, float))[mask]
    n = e.size
    if n < 2:
        return float("inf"), float("nan"), 0.0
    s2 = float(np.mean(e * e))
    if s2 <= 0.0:
        return 0.0, 0.0, float(n)
    f = np.fft.rfft(e - e.mean(), 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    rho = ac / ac[0]
    nonpos = np.nonzero(rho[1:] <= 0.0)[0]
    last = int(nonpos[0]) + 1 if nonpos.size else n
    ratio = max(1.0, 1.0 + 2.0 * float(rho[1:last].sum()))
    return math.sqrt(s2 / sigma**2 * ratio), math.sqrt(s2), n / ratio


def _verdict(name, unit, fmt, fit, belief, sd, sd_max, sd_of, why, physical, unphysical,
             max_change):
    """None when an identified value is accepted, else the note saying why the belief is kept:
    its sd above ``sd_max`` (``sd_of`` names the bound, ``why`` the cause), not ``physical``
    (``unphysical`` says how), or more than ``max_change`` (fraction) away from the belief."""
    def v(x):
        return f"{x:{fmt}} {unit}"
    if not sd <= sd_max:
        return f"{name}: sd {v(sd)} > {sd_of} ({why}; fit {v(fit)}), believed value kept"
    if not physical:
        return f"{name}: {unphysical}, believed value kept"
    if abs(fit / belief - 1.0) > max_change:
        return (f"{name}: fit {v(fit)} is {fit / belief - 1:+.0%} from the belief {v(belief)} "
                f"(> {max_change:.0%}), believed value kept")
    return None


def _signals(df: pd.DataFrame, vehicle: VehicleParams, dt: float) -> dict:
    """Filtered signals over the window (the force estimator's 50 Hz state-variable filter)."""
    # one filter for every channel: the regressions combine them linearly, so equal delays
    est = ForceEstimator(vehicle, dt, ForceEstimatorConfig(filter_all=True, yaw_hz=None,
                                                           wheel_hz=None))
    raw = _raw_matrix(df)
    finite = np.isfinite(raw)
    sig = np.empty((raw.shape[0], 21))
    est._filter(raw, finite, sig)
    return {"delta": sig[:, 0], "r": sig[:, 1], "r_dot": sig[:, 2], "ax": sig[:, 3],
            "ay": sig[:, 4], "omega": sig[:, 5:9], "omega_dot": sig[:, 9:13],
            "torque": sig[:, 13:17], "brake": sig[:, 17:21], "valid": finite.all(axis=1)}


def identify_parameters(df: pd.DataFrame, vehicle: VehicleParams,
                        config: IdentificationConfig = IdentificationConfig()
                        ) -> IdentifiedParameters:
    """Identify m, Iz, Lf from the first ``config.window`` seconds of a log (SI contract
    channels); ``vehicle``: the believed parameters (tracks, wheelbase, radius, J, f_r, CdA are
    taken as known). Raises InputError for a missing channel."""
    check_channels(df)
    t = df["t"].to_numpy(dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1e-3
    t_start = t[0] + config.t0
    t_freeze = t_start + config.window
    win = (t >= t_start) & (t < t_freeze)
    s = _signals(df.loc[win], vehicle, dt)
    notes: list[str] = []
    samples: dict[str, int] = {}
    p = vehicle
    rw, jw = p.rw, p.jw
    sgn = np.clip(s["omega"] / 0.1, -1.0, 1.0)
    fx_wheel = (s["torque"] - s["brake"] * sgn - jw * s["omega_dot"]) / rw  # before T_roll
    drive = {"fwd": [2, 3], "rwd": [0, 1], "awd": [0, 1, 2, 3]}[p.drive]
    u = np.mean(s["omega"][:, drive], axis=1) * rw
    ok = s["valid"]

    # D1: mass
    straight = ok & (np.abs(s["delta"]) < 3e-3) & (np.abs(s["ay"]) < 0.3) & (np.abs(s["r"]) < 0.02)
    straight &= u > 1.0
    y1 = fx_wheel.sum(axis=1) - 0.5 * p.rho_air * p.cda * u * u
    phi1 = np.column_stack([s["ax"] + p.f_roll * G, np.ones_like(u)])
    samples["mass"] = int(straight.sum())
    m_hat, f_res = p.m, 0.0
    if samples["mass"] >= config.min_samples:
        th, cov = _rls_fit(y1, phi1, straight, [p.m, 0.0], np.diag([500.0**2, 200.0**2]),
                           config.sigma_mass, dt)
        k, res, _ = residual_scale(y1, phi1, straight, th, config.sigma_mass)
        sd = math.sqrt(cov[0, 0]) * max(k, 1.0)
        why = (f"residual rms {res:.0f} N vs sigma {config.sigma_mass:.0f} N" if k > 1
               else "not excited: needs straight running at two or more a_x levels")
        note = _verdict("mass", "kg", ".0f", th[0], p.m, sd, config.max_sd * p.m,
                        f"{config.max_sd:.0%} of {p.m:.0f} kg", why,
                        0.3 * p.m < th[0] < 3.0 * p.m, f"fit {th[0]:.0f} kg out of range",
                        config.max_change)
        if note:
            notes.append(note)
        else:
            m_hat, f_res = float(th[0]), float(th[1])
    else:
        notes.append(f"mass: {samples['mass']} straight-running samples, believed value kept")

    # Fx with rolling resistance (loads with the identified mass)
    fz = vertical_loads(s["ax"], s["ay"], dataclasses.replace(p, m=m_hat))
    fx = fx_wheel - p.f_roll * fz * sgn

    # D2: Lf, Cf, Cr with sideslip from leaky integration
    u_safe = np.maximum(u, 1.0)
    vy = _leaky_integral(s["ay"] - s["r"] * u, dt, config.leak_s)
    beta = vy / u_safe
    # linear range and pure cornering (no braking or traction transients: combined slip and
    # ABS would invalidate the linear axle model)
    lin = ok & (np.abs(s["ay"]) < 3.0) & (u > 10.0) & (np.abs(s["ax"]) < 0.5)
    delta = s["delta"]
    y2 = m_hat * s["ay"] - (fx[:, 0] + fx[:, 1]) * np.sin(delta)
    # the leak acts on beta; the same high-pass on every other term keeps the relation exact
    leak = config.leak_s
    y2 = _highpass(y2, dt, leak)
    delta_h = _highpass(delta, dt, leak)
    rho = _highpass(s["r"] / u_safe, dt, leak)
    samples["lateral"] = int((lin & (np.abs(delta) > 1e-3)).sum())
    big_l = p.wheelbase
    lf_hat, cf, cr = p.lf, float("nan"), float("nan")
    if samples["lateral"] >= config.min_samples:
        # tyre relaxation: axle forces lag the slip angles by sigma/u (first order);
        # y = Cf lag_f(delta - beta) - Cr lag_r(beta) - D lag_f(r/u) + Cr Lr (lag_r - lag_f)(r/u)
        # is linear in [Cf, Cr, D] for a given Lr, and sigma depends on the static loads, i.e.
        # on m and Lf: three passes from the believed Lr (and loads) converge
        lf_try = p.lf
        for _ in range(6 if config.saturation else 3):
            cur = dataclasses.replace(p, m=m_hat, lf=lf_try, lr=big_l - lf_try)
            sig_f, sig_r = relaxation_lengths(cur) if config.relaxation else (0.0, 0.0)
            lag_f = _lag_filter(u_safe, sig_f, dt)
            lag_r = _lag_filter(u_safe, sig_r, dt)
            rho_f = lag_f(rho)
            d_rho = lag_r(rho) - rho_f  # rear minus front lag of r/u (0 without relaxation)
            cols = [lag_f(delta_h - beta), -lag_r(beta) + cur.lr * d_rho, -rho_f]
            if config.saturation:
                af = delta_h - beta - lf_try * rho
                ar = -beta + cur.lr * rho
                cols += [-lag_f(af ** 3), -lag_r(ar ** 3)]
            phi2 = np.column_stack(cols)
            nth = phi2.shape[1]
            th, cov = _rls_fit(y2, phi2, lin, [1e5, 1e5, 0.0] + [0.0] * (nth - 3),
                               np.eye(nth) * P0_LATERAL * np.array([1, 1, 1, 1e6, 1e6][:nth]),
                               config.sigma_lat, dt)
            k_lat, res_lat, _ = residual_scale(y2, phi2, lin, th, config.sigma_lat)
            cov = cov[:3, :3] * max(k_lat, 1.0) ** 2
            cf, cr, d = (float(v) for v in th[:3])
            ef, er = (float(th[3]), float(th[4])) if nth == 5 else (0.0, 0.0)
            lf_try = (d + cr * big_l) / (cf + cr) if cf + cr > 0 else float("nan")
            if not 0.0 < lf_try < big_l:
                break
        grad = np.array([-lf_try, big_l - lf_try, 1.0]) / (cf + cr)
        sd_lf = math.sqrt(max(float(grad @ cov @ grad), 0.0))
        why = (f"residual rms {res_lat:.0f} N vs sigma {config.sigma_lat:.0f} N"
               if k_lat > 1 else "not excited: needs steering with two or more "
               "frequencies in the linear range")
        note = _verdict("Lf", "m", ".3f", lf_try, p.lf, sd_lf, config.max_sd * big_l,
                        f"{config.max_sd:.0%} of the wheelbase", why,
                        cf > 0 and cr > 0 and 0.15 * big_l < lf_try < 0.85 * big_l,
                        f"fit Cf={cf:.0f}, Cr={cr:.0f}, Lf={lf_try:.3f} m not physical",
                        config.max_change)
        if note:
            notes.append(note)
        else:
            lf_hat = lf_try
    else:
        notes.append(f"Lf: {samples['lateral']} steered linear-range samples, believed kept")

    # D3: yaw inertia from the identified lateral model
    iz_hat = p.iz
    if math.isfinite(cf) and not any(n.startswith("Lf") for n in notes):
        lr_hat = big_l - lf_hat
        # same high-pass on every term as in D2 (beta is the leaky one)
        af = delta_h - beta - lf_hat * rho
        ar = -beta + lr_hat * rho
        fyf = cf * lag_f(af) - ef * lag_f(af ** 3)
        fyr = cr * lag_r(ar) - er * lag_r(ar ** 3)
        c, sn = np.cos(delta), np.sin(delta)
        mx = (0.5 * p.tf * (fx[:, 1] - fx[:, 0]) * c + 0.5 * p.tr * (fx[:, 3] - fx[:, 2])
              + lf_hat * (fx[:, 0] + fx[:, 1]) * sn)
        y3 = lf_hat * fyf - lr_hat * fyr + _highpass(mx, dt, leak)
        samples["yaw"] = samples["lateral"]
        phi3 = _highpass(s["r_dot"], dt, leak)[:, None]
        th, cov = _rls_fit(y3, phi3, lin, [p.iz], np.array([[(0.5 * p.iz) ** 2]]),
                           config.sigma_yaw, dt)
        k, res, _ = residual_scale(y3, phi3, lin, th, config.sigma_yaw)
        sd = math.sqrt(cov[0, 0]) * max(k, 1.0)
        why = (f"residual rms {res:.0f} N m vs sigma {config.sigma_yaw:.0f} N m" if k > 1
               else "not excited")
        note = _verdict("Iz", "kg m^2", ".0f", th[0], p.iz, sd, config.max_sd_iz * p.iz,
                        f"{config.max_sd_iz:.0%} of {p.iz:.0f} kg m^2", why,
                        0.3 * p.iz < th[0] < 3.0 * p.iz, f"fit {th[0]:.0f} kg m^2 out of range",
                        config.max_change)
        if note:
            notes.append(note)
        else:
            iz_hat = float(th[0])
    else:
        samples["yaw"] = 0
        notes.append("Iz: needs the lateral model of D2, believed value kept")

    ident = dataclasses.replace(p, m=m_hat, iz=iz_hat, lf=lf_hat, lr=big_l - lf_hat)
    return IdentifiedParameters(m=m_hat, iz=iz_hat, lf=lf_hat, cf=cf, cr=cr, f_res=f_res,
                                t_freeze=float(t_freeze), vehicle=ident, samples=samples,
                                notes=tuple(notes))


def relaxation_lengths(p: VehicleParams) -> tuple[float, float]:
    """Lateral relaxation lengths sigma_alpha [m] of the believed tyre at the static front and
    rear wheel loads (the vehicle's .tir, PTY1/PTY2 for PAC2002; MF 6.x from the carcass
    stiffness). Falls back to METHODS.md §A's 0.59 m if the tyre file cannot be used."""
    try:
        from contactpatch.tyre.magic_formula import load_tyre
        from contactpatch.tyre.magic_formula import relaxation_lengths as mf_relax

        tyre = load_tyre(p.tyre_file, dict(p.tyre_overrides), zero_shifts=True)
        fz_f = p.m * G * p.lr / (2 * p.wheelbase)
        fz_r = p.m * G * p.lf / (2 * p.wheelbase)
        return float(mf_relax(tyre.p, fz_f)[1]), float(mf_relax(tyre.p, fz_r)[1])
    except Exception:  # noqa: BLE001 - any tyre-file problem: documented fallback
        return 0.59, 0.59


def _lag_filter(u: np.ndarray, sigma: float, dt: float):
    """First-order lag with time constant sigma/u [s] (u [m/s] per sample), exact for inputs
    held per sample: x_k = a_k x_{k-1} + (1 - a_k) in_k, a_k = exp(-u_k dt/sigma)."""
    if sigma <= 0:
        return lambda x: np.asarray(x, float)
    a = np.exp(-u * dt / sigma)

    def apply(x):
        x = np.nan_to_num(np.asarray(x, float))
        return _lag_run(a, x)

    return apply


@njit(cache=True)
def _lag_run(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """x_k = a_k x_{k-1} + (1 - a_k) in_k from x_0 = in_0 (the kernel of _lag_filter)."""
    out = np.empty_like(x)
    acc = x[0] if len(x) else 0.0
    for k in range(len(x)):
        acc = a[k] * acc + (1.0 - a[k]) * x[k]
        out[k] = acc
    return out


def _leaky_integral(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """y' = x - y/tau, y(0) = 0: 1/(s + 1/tau), bilinear (trapezoidal) discretisation."""
    b, a = bilinear([1.0], [1.0, 1.0 / tau], fs=1.0 / dt)
    return lfilter(b, a, np.nan_to_num(x))


def _highpass(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """s/(s + 1/tau), bilinear: the leak of :func:`_leaky_integral` applied to a signal, so that
    the regression keeps its form with the leaky sideslip (H beta = leaky integral of beta')."""
    b, a = bilinear([1.0, 0.0], [1.0, 1.0 / tau], fs=1.0 / dt)
    return lfilter(b, a, np.nan_to_num(x))
