"""Online identification of mass m, yaw inertia Iz and CoG position Lf (docs/methods.md §D).

[K] (Khaknejad et al., 2012) identifies m, Iz and Lf in the first seconds of a run and then
freezes them for the force estimator. Three steps, each a recursive least-squares fit (no
forgetting) on the :mod:`contactpatch.estimators.rls` kernel over the identification window
[t0, t0 + window):

* **D1, mass.** Straight running (|delta| < 3 mrad, |a_y| < 0.3 m/s^2, |r| < 0.02 rad/s): the
  wheel rows give the sum of the longitudinal forces independently of m,
  ``sum_i (T_i - T_b,i - J w_dot_i)/R_w - drag = m (a_x + f_r g) + F_res`` with the believed drag
  ``0.5 rho CdA u^2`` and rolling resistance ``f_r m g``; theta = [m, F_res].
* **D2, Lf and axle cornering stiffnesses.** Linear range (|a_y| < 3 m/s^2, u > 10 m/s,
  |a_x| < 0.5 m/s^2): ``m_hat a_y - (Fx_fl + Fx_fr) sin(delta) = Cf (delta - beta) - Cr beta -
  D r/u`` with ``D = Cf Lf - Cr Lr``; beta = v_y/u, v_y the leaky integral (time constant
  ``leak_s``) of ``a_y - r u``, and the same high-pass ``s/(s + 1/leak_s)`` on every other term;
  then ``Lf = (D + Cr L)/(Cf + Cr)`` with the wheelbase L known. With ``saturation`` each axle
  force gets a cubic term (``Fy = C a - E a^3``, the odd Taylor term of any tyre curve), with
  the slip angles of the previous pass; with ``relaxation`` the axle forces lag the slip angles
  by sigma/u (first order).
* **D3, yaw inertia.** ``Iz r_dot = Lf Fy_f - Lr Fy_r + M_x`` with D2's axle model and M_x the
  yaw moment of the longitudinal forces ([K] eq 1); theta = [Iz].

Signals: the force estimator's conditioning, every channel through the 50 Hz state-variable
filter (:mod:`contactpatch.estimators._conditioning`). A step without enough excitation
(fewer than ``min_samples`` gated samples), whose result is unphysical, whose sd from the actual
residuals (:func:`residual_scale`) is above ``max_sd`` (``max_sd_iz``), or that moves more than
``max_change`` from the belief keeps the believed value and says so in ``notes``. The reasons
and the measurements behind these rules are in docs/notes/parameters.md. Units SI; frames
ISO 8855.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from contactpatch._jit import kernel
from contactpatch.conventions import G
from contactpatch.estimators._conditioning import (
    check_channels,
    compensation_vector,
    conditioned_signals,
    raw_matrix,
)
from contactpatch.estimators._ident_filters import (
    _highpass,
    _highpass2,
    _leaky_integral,
    _straight_offsets,
    hac_covariance,
)
from contactpatch.estimators.rls import RLSConfig, RLSState, _rls_run
from contactpatch.vehicle.loads import wheel_loads
from contactpatch.vehicle.params import VehicleParams

__all__ = ["IdentificationConfig", "IdentifiedParameters", "identify_parameters",
           "preamble_steer", "relaxation_lengths", "residual_scale", "PREAMBLE_TONES",
           "P0_LATERAL"]

PREAMBLE_TONES = ((0.008, 0.6), (0.004, 1.9))
"""Steer of the identification preamble after its 2 s at a_x = 2 m/s^2: a sum of sines
(amplitude [rad], frequency [Hz]). At one frequency the three lateral regressors of D2 are three
phasors in a plane, so Cf, Cr and D are not separable; two tones make them identifiable, with
the peak a_y below 3 m/s^2 at 100 km/h on the default car (the linear range of D2)."""

P0_LATERAL = 1e12
"""Prior variance of Cf, Cr [N^2/rad^2] and D [(N m/rad)^2] in D2."""


def preamble_steer(tau):
    """Road-wheel steer of the preamble's steering part.

    Parameters
    ----------
    tau : float or array_like [s]
        Time from the start of the steering part.

    Returns
    -------
    numpy.ndarray [rad]
        Steer angle, positive to the left (:data:`PREAMBLE_TONES`).
    """
    tau = np.asarray(tau, dtype=float)
    return sum(a * np.sin(2 * np.pi * f * tau) for a, f in PREAMBLE_TONES)


@dataclass(frozen=True)
class IdentificationConfig:
    """Settings of the identification (docs/methods.md §D: a 4 s schedule).

    Parameters
    ----------
    t0 : float [s]
        Start of the window, from the log's first sample.
    window : float [s]
        Length of the window; the values apply from its end (``t_freeze``).
    leak_s : float [s]
        Time constant of the sideslip integrator.
    min_samples : int [-]
        Gated samples needed per step.
    relaxation : bool
        Model the tyres' lateral relaxation (first-order lag sigma/u).
    saturation : bool
        Cubic axle-force terms in D2/D3 (onset of saturation).
    max_sd : float [-]
        A parameter is accepted only if its sd is below this fraction of its scale (m, the
        wheelbase); the sd is the RLS P with the sigmas below, scaled up (never down) by
        :func:`residual_scale`.
    max_sd_iz : float [-]
        The same bound for Iz.
    max_change : float [-]
        An identified value more than this fraction away from the belief keeps the belief.
    sigma_mass : float [N]
        Measurement sd of D1 (its weight against the prior).
    sigma_lat : float [N]
        Measurement sd of D2.
    sigma_yaw : float [N m]
        Measurement sd of D3.
    compensate_attitude : bool
        Invert the accelerometers' quasi-static roll and pitch and lever arm in the
        conditioning (the force estimator's option of the same name; docs/sensors.md).
    learn_offsets : bool
        Learn the yaw-rate, ay and ax offsets online from the window's first sample (the force
        estimator's option of the same name).
    ay_max_lateral : float [m/s^2]
        The linear-range gate of D2 and D3 on |a_y|.
    torque_gain_sd : float [-]
        Relative sd of the gains of the wheel-torque channels (the ESC's drive and brake
        torque estimates): a common gain error cannot be told from a mass error, so the mass
        sd is never below ``m * torque_gain_sd`` (0: torques exact, the bench's none/paper).
    offsets_highpass : bool
        High-pass every term of D2 and D3 once more, the sideslip included, so that constant
        offsets of a_y, r and delta drop out (:func:`_highpass2`; the online identification).
    gate_wheels : bool
        Gate on the non-driven wheels' acceleration and on r u instead of the accelerometers'
        a_x and a_y (immune to the accelerometers' offsets; the online identification).
    hac : bool
        The sd of a fit from the residuals by the Newey-West (HAC) sandwich instead of
        :func:`residual_scale` (what the online identification over a whole log uses:
        :mod:`contactpatch.estimators._ident_online`); never below the fixed-sigma sd.
    """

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
    compensate_attitude: bool = False
    learn_offsets: bool = False
    hac: bool = False
    gate_wheels: bool = False
    torque_gain_sd: float = 0.0
    ay_max_lateral: float = 3.0
    offsets_highpass: bool = False


@dataclass(frozen=True)
class IdentifiedParameters:
    """Result of :func:`identify_parameters`.

    Parameters
    ----------
    m : float [kg]
        Mass (the belief where not identified).
    iz : float [kg m^2]
        Yaw inertia.
    lf : float [m]
        CoG to front axle (Lr = L - Lf).
    cf : float [N/rad]
        Front axle cornering stiffness (NaN if D2 did not run).
    cr : float [N/rad]
        Rear axle cornering stiffness.
    f_res : float [N]
        Residual longitudinal force of D1, positive forward.
    t_freeze : float [s]
        Time from which the values apply.
    vehicle : VehicleParams
        The believed parameters with m, iz, lf, lr replaced.
    samples : dict of str to int
        Gated sample count per step ("mass", "lateral", "yaw").
    notes : tuple of str
        The steps that kept the believed value, and why.
    sd : dict of str to float
        The sd of each fit ("m" [kg], "iz" [kg m^2], "lf" [m]) that ran, accepted or not.
    """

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
    sd: dict = dataclasses.field(default_factory=dict)


def _rls_fit(y, phi, mask, theta0, p0, sigma, dt):
    """RLS without forgetting over the gated samples (others skipped): (theta, P), P the
    covariance for white residuals of sd sigma (scaled by :func:`residual_scale` where used)."""
    # the kernel weighs each row by dt (P^-1 += dt w^T w): scale so that the weight is 1/sigma^2
    c = 1.0 / (sigma * math.sqrt(dt))
    ys = np.ascontiguousarray(np.where(mask, y * c, np.nan)[:, None])
    ws = np.ascontiguousarray((phi * c)[:, None, :])
    st = RLSState.initial(theta0, p0)
    n_samples, n = phi.shape
    out = [np.empty((n_samples, n)), np.empty((n_samples, n)), np.empty(n_samples),
           np.empty(n_samples), np.empty(n_samples, dtype=np.bool_)]
    _rls_run(st.a, st.p.reshape(n * n), ys, ws,
             RLSConfig(mode="fixed", dt=dt, lam_fixed=0.0).params(), *out)
    return st.a, st.p


def residual_scale(y, phi, mask, theta, sigma):
    """Factor by which the fixed-sigma covariance of a fit understates the actual one.

    ``k^2 = (s^2 / sigma^2) (n / n_eff)`` with s^2 the mean square of the gated residuals
    ``y - phi theta`` and ``n / n_eff = 1 + 2 sum_k rho_k`` from their autocorrelation rho_k
    (summed up to the first non-positive lag; the gated samples taken as one sequence).

    Parameters
    ----------
    y : numpy.ndarray, shape (N,) [unit of y]
        Outputs.
    phi : numpy.ndarray, shape (N, n) [unit of y per unit of theta]
        Regressors.
    mask : numpy.ndarray of bool, shape (N,)
        Gated samples.
    theta : array_like, shape (n,) [unit of theta]
        The fit.
    sigma : float [unit of y]
        The sd the fit assumed.

    Returns
    -------
    tuple of (float [-], float [unit of y], float [-])
        (k, s, n_eff).
    """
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


def _scalar_fit(name, unit, y_unit, y, phi, mask, theta0, p0, sigma, dt, belief, max_sd,
                max_change, not_excited, hac=False, sds=None, key="", sd_floor=0.0):
    """D1 and D3: fit, sd of theta[0] from the residuals, verdict. Returns (theta, note);
    the sd goes to ``sds[key]``."""
    th, cov = _rls_fit(y, phi, mask, theta0, p0, sigma, dt)
    k, res, _ = residual_scale(y, phi, mask, th, sigma)
    sd = math.sqrt(cov[0, 0]) * max(k, 1.0)
    if hac:
        sd = max(math.sqrt(cov[0, 0]), math.sqrt(max(hac_covariance(y, phi, mask, th)[0, 0],
                                                     0.0)))
    if sd_floor > 0.0:
        sd = math.hypot(sd, sd_floor)
    if sds is not None:
        sds[key] = sd
    why = (f"residual rms {res:.0f} {y_unit} vs sigma {sigma:.0f} {y_unit}" if k > 1
           else not_excited)
    if sd_floor > 0.0:
        why += f"; with the torque channels' gain sd, {sd_floor:.0f} {unit}"
    note = _verdict(name, unit, ".0f", th[0], belief, sd, max_sd * belief,
                    f"{max_sd:.0%} of {belief:.0f} {unit}", why,
                    0.3 * belief < th[0] < 3.0 * belief, f"fit {th[0]:.0f} {unit} out of range",
                    max_change)
    return th, note


def _window(df: pd.DataFrame, vehicle: VehicleParams, config: IdentificationConfig) -> dict:
    """The conditioned signals of the window, with wheel Fx before rolling resistance, speed u
    and the time step; t_freeze [s]."""
    t = df["t"].to_numpy(dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1e-3
    t_start = t[0] + config.t0
    t_freeze = t_start + config.window
    win = (t >= t_start) & (t < t_freeze)
    comp = None
    if config.compensate_attitude or config.learn_offsets:
        comp = compensation_vector(vehicle, dt, config.compensate_attitude, config.learn_offsets)
    s = conditioned_signals(raw_matrix(df.loc[win]), dt, comp=comp)
    p = vehicle
    s["sgn"] = np.clip(s["omega"] / 0.1, -1.0, 1.0)
    s["fx_wheel"] = (s["torque"] - s["brake"] * s["sgn"] - p.jw * s["omega_dot"]) / p.rw
    drive = {"fwd": [2, 3], "rwd": [0, 1], "awd": [0, 1, 2, 3]}[p.drive]
    s["u"] = np.mean(s["omega"][:, drive], axis=1) * p.rw
    s["ax_gate"], s["ay_gate"] = s["ax"], s["ay"]
    if config.gate_wheels:
        # 0.3 s low-pass: the encoders' quantisation makes the wheel acceleration noisy
        s["ax_gate"] = lfilter([1 - math.exp(-dt / 0.3)], [1.0, -math.exp(-dt / 0.3)],
                               np.mean(s["omega_dot"][:, drive], axis=1) * p.rw)
        s["ay_gate"] = s["r"] * s["u"]
    s["dt"] = dt
    s["t_freeze"] = float(t_freeze)
    return s


def _identify_mass(s: dict, p: VehicleParams, config: IdentificationConfig, notes: list,
                   samples: dict, sds: dict | None = None) -> tuple[float, float]:
    """D1: (m [kg], F_res [N]), the belief and 0 where not identified."""
    u = s["u"]
    straight = s["valid"] & (np.abs(s["delta"]) < 3e-3) & (np.abs(s["ay_gate"]) < 0.3)
    straight &= (np.abs(s["r"]) < 0.02) & (u > 1.0)
    y1 = s["fx_wheel"].sum(axis=1) - 0.5 * p.rho_air * p.cda * u * u
    phi1 = np.column_stack([s["ax"] + p.f_roll * G, np.ones_like(u)])
    samples["mass"] = int(straight.sum())
    if samples["mass"] < config.min_samples:
        notes.append(f"mass: {samples['mass']} straight-running samples, believed value kept")
        return p.m, 0.0
    th, note = _scalar_fit("mass", "kg", "N", y1, phi1, straight, [p.m, 0.0],
                           np.diag([500.0**2, 200.0**2]), config.sigma_mass, s["dt"], p.m,
                           config.max_sd, config.max_change,
                           "not excited: needs straight running at two or more a_x levels",
                           config.hac, sds, "m", config.torque_gain_sd * p.m)
    if note:
        notes.append(note)
        return p.m, 0.0
    return float(th[0]), float(th[1])


@dataclass
class _Lateral:
    """What D2 leaves for D3: the high-passed terms, the lags and the axle model."""

    lf: float
    cf: float
    cr: float
    ef: float
    er: float
    delta_h: np.ndarray
    beta: np.ndarray
    rho: np.ndarray
    lin: np.ndarray
    lag_f: object
    lag_r: object
    u_safe: np.ndarray


def _lateral_pass(s, p, m_hat, lf_try, y2, lin, lat, config):
    """One pass of D2 at the current Lf guess: (fit, cov, k, residual rms, lag_f, lag_r)."""
    big_l = p.wheelbase
    dt = s["dt"]
    cur = dataclasses.replace(p, m=m_hat, lf=lf_try, lr=big_l - lf_try)
    sig_f, sig_r = relaxation_lengths(cur) if config.relaxation else (0.0, 0.0)
    lag_f = _lag_filter(lat.u_safe, sig_f, dt)
    lag_r = _lag_filter(lat.u_safe, sig_r, dt)
    rho_f = lag_f(lat.rho)
    d_rho = lag_r(lat.rho) - rho_f  # rear minus front lag of r/u (0 without relaxation)
    cols = [lag_f(lat.delta_h - lat.beta), -lag_r(lat.beta) + cur.lr * d_rho, -rho_f]
    if config.saturation:
        af = lat.delta_h - lat.beta - lf_try * lat.rho
        ar = -lat.beta + cur.lr * lat.rho
        cols += [-lag_f(af ** 3), -lag_r(ar ** 3)]
    phi2 = np.column_stack(cols)
    nth = phi2.shape[1]
    th, cov = _rls_fit(y2, phi2, lin, [1e5, 1e5, 0.0] + [0.0] * (nth - 3),
                       np.eye(nth) * P0_LATERAL * np.array([1, 1, 1, 1e6, 1e6][:nth]),
                       config.sigma_lat, dt)
    k_lat, res_lat, _ = residual_scale(y2, phi2, lin, th, config.sigma_lat)
    return th, cov, k_lat, res_lat, lag_f, lag_r, phi2


def _identify_lateral(s, p, m_hat, fx, config, notes, samples, sds=None) -> _Lateral:
    """D2: Lf, Cf, Cr (and the cubic terms) with sideslip from leaky integration."""
    dt, leak, big_l = s["dt"], config.leak_s, p.wheelbase
    u_safe = np.maximum(s["u"], 1.0)
    hp = _highpass2 if config.offsets_highpass else _highpass
    vy = _leaky_integral(s["ay"] - s["r"] * s["u"], dt, leak)
    beta = (_highpass2(vy, dt, leak, 0.0) if config.offsets_highpass else vy) / u_safe
    # linear range and pure cornering (no braking or traction transients)
    lin = s["valid"] & (np.abs(s["ay_gate"]) < config.ay_max_lateral) & (s["u"] > 10.0)
    lin &= np.abs(s["ax_gate"]) < 0.5
    delta = s["delta"]
    # the leak acts on beta; the same high-pass on every other term keeps the relation exact
    y2 = hp(m_hat * s["ay"] - (fx[:, 0] + fx[:, 1]) * np.sin(delta), dt, leak)
    lat = _Lateral(lf=p.lf, cf=float("nan"), cr=float("nan"), ef=0.0, er=0.0,
                   delta_h=hp(delta, dt, leak), beta=beta,
                   rho=hp(s["r"] / u_safe, dt, leak), lin=lin, lag_f=None, lag_r=None,
                   u_safe=u_safe)
    samples["lateral"] = int((lin & (np.abs(delta) > 1e-3)).sum())
    if samples["lateral"] < config.min_samples:
        notes.append(f"Lf: {samples['lateral']} steered linear-range samples, believed kept")
        return lat
    # the relaxation lengths depend on the static loads (m, Lf): passes from the believed Lf
    lf_try = p.lf
    for _ in range(6 if config.saturation else 3):
        th, cov0, k_lat, res_lat, lat.lag_f, lat.lag_r, phi2 = _lateral_pass(
            s, p, m_hat, lf_try, y2, lin, lat, config)
        cov = cov0[:3, :3] * max(k_lat, 1.0) ** 2
        cf, cr, d = (float(v) for v in th[:3])
        lat.ef, lat.er = (float(th[3]), float(th[4])) if th.shape[0] == 5 else (0.0, 0.0)
        lf_try = (d + cr * big_l) / (cf + cr) if cf + cr > 0 else float("nan")
        if not 0.0 < lf_try < big_l:
            break
    lat.cf, lat.cr = cf, cr
    grad = np.array([-lf_try, big_l - lf_try, 1.0]) / (cf + cr)
    sd_lf = math.sqrt(max(float(grad @ cov @ grad), 0.0))
    if config.hac:
        v_hac = hac_covariance(y2, phi2, lin, th)[:3, :3]
        sd_lf = math.sqrt(max(float(grad @ cov0[:3, :3] @ grad), float(grad @ v_hac @ grad),
                              0.0))
    if sds is not None:
        sds["lf"] = sd_lf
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
        lat.lf = lf_try
    return lat


def _identify_yaw(s, p, fx, lat, config, notes, samples, sds=None) -> float:
    """D3: Iz [kg m^2] from D2's lateral model (the belief where not identified)."""
    if not math.isfinite(lat.cf) or any(n.startswith("Lf") for n in notes):
        samples["yaw"] = 0
        notes.append("Iz: needs the lateral model of D2, believed value kept")
        return p.iz
    if config.hac and any(n.startswith("mass") for n in notes):
        samples["yaw"] = 0  # D2's axle forces scale with m: Iz would carry the mass error
        notes.append("Iz: needs the identified mass, believed value kept")
        return p.iz
    dt, leak = s["dt"], config.leak_s
    lf_hat = lat.lf
    lr_hat = p.wheelbase - lf_hat
    # same high-pass on every term as in D2 (beta is the leaky one)
    af = lat.delta_h - lat.beta - lf_hat * lat.rho
    ar = -lat.beta + lr_hat * lat.rho
    fyf = lat.cf * lat.lag_f(af) - lat.ef * lat.lag_f(af ** 3)
    fyr = lat.cr * lat.lag_r(ar) - lat.er * lat.lag_r(ar ** 3)
    c, sn = np.cos(s["delta"]), np.sin(s["delta"])
    mx = (0.5 * p.tf * (fx[:, 1] - fx[:, 0]) * c + 0.5 * p.tr * (fx[:, 3] - fx[:, 2])
          + lf_hat * (fx[:, 0] + fx[:, 1]) * sn)
    hp = _highpass2 if config.offsets_highpass else _highpass
    y3 = lf_hat * fyf - lr_hat * fyr + hp(mx, dt, leak)
    samples["yaw"] = samples["lateral"]
    phi3 = hp(s["r_dot"], dt, leak)[:, None]
    th, note = _scalar_fit("Iz", "kg m^2", "N m", y3, phi3, lat.lin, [p.iz],
                           np.array([[(0.5 * p.iz) ** 2]]), config.sigma_yaw, dt, p.iz,
                           config.max_sd_iz, config.max_change, "not excited", config.hac,
                           sds, "iz")
    if note:
        notes.append(note)
        return p.iz
    return float(th[0])


def identify_parameters(df: pd.DataFrame, vehicle: VehicleParams,
                        config: IdentificationConfig | None = None) -> IdentifiedParameters:
    """Identify m, Iz and Lf from the first ``config.window`` seconds of a log.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table: ``t`` [s] and the force estimator's sensor channels (contract names, SI,
        ISO 8855).
    vehicle : VehicleParams
        The believed parameters; tracks, wheelbase, wheel radius and inertia, f_r and CdA are
        taken as known.
    config : IdentificationConfig, optional
        Settings (default ``IdentificationConfig()``).

    Returns
    -------
    IdentifiedParameters
        The values, the time they apply from, and notes for the steps that kept the belief.

    Raises
    ------
    InputError
        For a missing or non-numeric channel.
    """
    config = config or IdentificationConfig()
    check_channels(df)
    return _identify_signals(_window(df, vehicle, config), vehicle, config)


def _identify_signals(s: dict, p: VehicleParams,
                      config: IdentificationConfig) -> IdentifiedParameters:
    """D1, D2, D3 on the conditioned signals ``s`` of :func:`_window` (all of them used)."""
    notes: list[str] = []
    samples: dict[str, int] = {}
    sds: dict[str, float] = {}
    if config.offsets_highpass:
        s = _straight_offsets(s)
    m_hat, f_res = _identify_mass(s, p, config, notes, samples, sds)
    # Fx with rolling resistance (loads with the identified mass)
    fz = wheel_loads(dataclasses.replace(p, m=m_hat), s["ax"], s["ay"], fz_min=0.0)
    fx = s["fx_wheel"] - p.f_roll * fz * s["sgn"]
    lat = _identify_lateral(s, p, m_hat, fx, config, notes, samples, sds)
    iz_hat = _identify_yaw(s, p, fx, lat, config, notes, samples, sds)
    lf_hat = lat.lf
    ident = dataclasses.replace(p, m=m_hat, iz=iz_hat, lf=lf_hat, lr=p.wheelbase - lf_hat)
    return IdentifiedParameters(m=m_hat, iz=iz_hat, lf=lf_hat, cf=lat.cf, cr=lat.cr,
                                f_res=f_res, t_freeze=s["t_freeze"], vehicle=ident,
                                samples=samples, notes=tuple(notes), sd=sds)


def relaxation_lengths(p: VehicleParams) -> tuple[float, float]:
    """Lateral relaxation lengths of the believed tyre at the static axle loads.

    Parameters
    ----------
    p : VehicleParams
        The vehicle (its .tir: PTY1/PTY2 for PAC2002, MF 6.x from the carcass stiffness).

    Returns
    -------
    tuple of (float [m], float [m])
        sigma_alpha front and rear; docs/methods.md §A's 0.59 m each if the tyre file cannot be
        used.
    """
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


@kernel
def _lag_run(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """x_k = a_k x_{k-1} + (1 - a_k) in_k from x_0 = in_0 (the kernel of _lag_filter)."""
    out = np.empty_like(x)
    acc = x[0] if len(x) else 0.0
    for k in range(len(x)):
        acc = a[k] * acc + (1.0 - a[k]) * x[k]
        out[k] = acc
    return out
