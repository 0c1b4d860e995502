"""Friction peak from the wheel dynamics, pooled over the ABS cycles of one stop (method "oe").

The fit and its choices are in docs/friction_oe.md; the kernels in :mod:`._peak_oe`. Per wheel
and braking event (all ABS cycles of one stop, ``FrictionSampleConfig.pool``), the samples
(lam_k, A_k, Bb_k) of the single-corner wheel equation

    J dω/dt = T_drive − g·T_brake − R·Fz·(μ(λ + δ; θ) − f_r)

are averaged over windows of ``window`` samples (a short-horizon output error on the wheel
speed: the window mean of dω/dt is the speed difference across it) and fitted by
Levenberg–Marquardt every ``update_every`` samples with a simplified Magic Formula (priors on
the shape factors C, E), the brake gain g and the slip offset δ; a Burckhardt refit gives the
model-form spread. The interval is the Fisher information of the window residuals with the
noise variance never below the sensor's nominal (the Cramér–Rao floor of the event), inflated
for coloured residuals (Bartlett-weighted autocorrelation), plus the spread.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from contactpatch.errors import InputError
from contactpatch.estimators import _peak_oe as _k
from contactpatch.estimators._friction_config import OE_NOISE, OEConfig, PeakTrack

__all__ = ["OEConfig", "OETrack", "OE_NOISE", "WheelDynamicsPeakEstimator", "identify_oe",
           "noise_floor", "shape_prior", "slip_model_spread"]

def noise_floor(cfg: OEConfig, jw: float, rw: float, fz: float, dt: float,
                v_ref: float = 25.0) -> float:
    """Floor of the window residual sd [-]: the wheel-speed noise through J dω/dt/(R Fz).

    Parameters
    ----------
    cfg : OEConfig
        ``omega_noise``, ``window``.
    jw : float [kg m^2]
        Wheel inertia.
    rw : float [m]
        Rolling radius.
    fz : float [N]
        Normal load: the event's mean estimated load of the wheel (under braking a rear
        wheel carries a third of its static load, and its floor is three times higher).
    dt : float [s]
        Sample interval.
    v_ref : float [m/s]
        Speed at which the relative noise is taken: the event's mean vehicle speed.

    Returns
    -------
    float [-]
        sd of a window's friction residual, J sqrt(2) sigma_omega/(window dt R Fz).
    """
    sig_w = cfg.omega_noise * v_ref / rw
    return float(jw * np.sqrt(2.0) * sig_w / (cfg.window * dt * rw * max(fz, 100.0)))


_SHAPE: dict = {}


def shape_prior(vehicle, fz: float) -> tuple[float, float]:
    """Prior means of the shape factors C and E from the believed tyre at the load fz.

    Parameters
    ----------
    vehicle : VehicleParams
        The vehicle the estimator believes (its .tir).
    fz : float [N]
        Normal load (the event's mean estimated load).

    Returns
    -------
    tuple of float [-]
        (C, E): PCX1 LCX and PEX1 + PEX2 dfz + PEX3 dfz^2 (Pacejka 2006, eq. 4.E13), E capped
        at 0.9.
    """
    key = (str(vehicle.tyre_file), vehicle.tyre_overrides)
    if key not in _SHAPE:
        from contactpatch.tyre import _mf_params as P  # noqa: N812
        from contactpatch.tyre.magic_formula import load_tyre

        t = load_tyre(vehicle.tyre_file, overrides=dict(vehicle.tyre_overrides),
                      zero_shifts=True)
        p = t.p
        _SHAPE[key] = (float(p[P.PCX1] * p[P.LCX]), float(p[P.PEX1]), float(p[P.PEX2]),
                       float(p[P.PEX3]), float(t.fnomin))
    c, e1, e2, e3, fn = _SHAPE[key]
    dfz = (fz - fn) / fn
    return c, min(e1 + e2 * dfz + e3 * dfz * dfz, 0.9)


def _packed(cfg: OEConfig, s_floor: float) -> np.ndarray:
    c = np.zeros(int(_k.Cfg.SIZE))
    c[_k.Cfg.H], c[_k.Cfg.EVERY], c[_k.Cfg.N_MIN] = cfg.window, cfg.update_every, cfg.n_min
    c[_k.Cfg.C0], c[_k.Cfg.SIG_C], c[_k.Cfg.E0], c[_k.Cfg.SIG_E] = (cfg.c0, cfg.sig_c, cfg.e0,
                                                                    cfg.sig_e)
    c[_k.Cfg.SIG_G], c[_k.Cfg.SIG_D] = cfg.sig_gain, cfg.sig_offset
    c[_k.Cfg.S_FLOOR], c[_k.Cfg.W_FLOOR] = s_floor, cfg.w_floor
    c[_k.Cfg.TOL], c[_k.Cfg.TOL_REACHED] = cfg.tol, cfg.tol_reached
    c[_k.Cfg.PEAK_FRAC], c[_k.Cfg.ITERS] = cfg.peak_frac, cfg.iters
    c[_k.Cfg.FIT_G] = 1.0 if cfg.fit_gain else 0.0
    c[_k.Cfg.MU_LOW] = cfg.mu_low
    return c


@dataclass(frozen=True)
class OETrack(PeakTrack):
    """Running estimates of the wheel-dynamics fit, one entry per sample (PeakTrack plus what
    is identifiable short of the peak).

    Parameters
    ----------
    stiffness : numpy.ndarray, shape (n,) [-]
        Braking stiffness over the load, dmu/dlambda at zero slip (B C D).
    mu_used : numpy.ndarray, shape (n,) [-]
        Friction used (fitted, at the last window's slip), positive braking.
    utilisation : numpy.ndarray, shape (n,) [-]
        mu_used / mu*.
    utilisation_sd : numpy.ndarray, shape (n,) [-]
        Its standard deviation.
    spread : numpy.ndarray, shape (n,) [-]
        Disagreement of the two curve families on lambda*.
    gain : numpy.ndarray, shape (n,) [-]
        Fitted brake-torque gain g.
    offset : numpy.ndarray, shape (n,) [-]
        Fitted slip offset delta.
    lam_lb, mu_lb : numpy.ndarray, shape (n,) [-]
        Lower bounds of lambda* and mu* from the window means (the output of a flagged
        "no peak" or "implausible" estimate; docs/friction_oe.md, "Lower bound").
    """

    stiffness: np.ndarray
    mu_used: np.ndarray
    utilisation: np.ndarray
    utilisation_sd: np.ndarray
    spread: np.ndarray
    gain: np.ndarray
    offset: np.ndarray
    lam_lb: np.ndarray
    mu_lb: np.ndarray


def _track(out: np.ndarray) -> OETrack:
    O = _k.OutOE  # noqa: N806
    col = lambda j: out[:, j].copy()  # noqa: E731
    return OETrack(col(O.LAM), col(O.MU), col(O.LAM_SD), col(O.MU_SD),
                   out[:, O.STATUS].astype(np.int8), col(O.STIFF), col(O.MU_USED), col(O.UTIL),
                   col(O.UTIL_SD), col(O.SPREAD), col(O.GAIN), col(O.OFFSET),
                   col(O.LAM_LB), col(O.MU_LB))


def identify_oe(lam, mu, mu_brake=None, config: OEConfig | None = None,
                s_floor: float = 0.01, nmax: int | None = None) -> OETrack:
    """lambda*, mu* after each sample of one pooled braking event (batch face).

    Parameters
    ----------
    lam : array_like, shape (n,) [-]
        Braking slip, positive braking, 200 Hz samples in time order.
    mu : array_like, shape (n,) [-]
        Friction samples (J dω/dt + T_brake − T_drive)/(R Fz) + f_r, positive braking.
    mu_brake : array_like, shape (n,), optional [-]
        Their brake-torque part T_brake/(R Fz) (None: 0, the brake gain then stays at its
        prior).
    config : OEConfig, optional
        Settings.
    s_floor : float [-]
        Floor of the window residual sd (:func:`noise_floor`).
    nmax : int, optional [samples]
        Capacity of the event buffer (default n); later samples are not fitted.

    Returns
    -------
    OETrack
        The running estimates.

    Raises
    ------
    InputError
        Inputs not 1-D of one length or not finite.
    """
    cfg = config or OEConfig()
    lam = np.ascontiguousarray(np.asarray(lam, dtype=float))
    mu = np.ascontiguousarray(np.asarray(mu, dtype=float))
    mb = np.zeros_like(mu) if mu_brake is None else np.ascontiguousarray(
        np.asarray(mu_brake, dtype=float))
    if lam.ndim != 1 or lam.shape != mu.shape or mb.shape != mu.shape:
        raise InputError(f"lam, mu, mu_brake must be 1-D of one length, got {lam.shape}, "
                         f"{mu.shape}, {mb.shape}")
    if not (np.isfinite(lam).all() and np.isfinite(mu).all() and np.isfinite(mb).all()):
        raise InputError("friction samples contain NaN/inf", channel="lam/mu")
    state = _k.new_state(max(int(nmax or len(lam)), 1))
    out = np.zeros((len(lam), int(_k.OutOE.SIZE)))
    _k.process(_packed(cfg, s_floor), *state, lam, mu - mb, mb, out)
    return _track(out)


class WheelDynamicsPeakEstimator:
    """Streaming face of :func:`identify_oe`: :meth:`step` per 200 Hz sample of one wheel's
    pooled braking event; the same kernel, so the numbers equal the batch face's.

    Parameters
    ----------
    config : OEConfig, optional
        Settings.
    s_floor : float [-]
        Floor of the window residual sd (:func:`noise_floor`).
    nmax : int [samples]
        Longest event (later samples are not fitted).
    """

    def __init__(self, config: OEConfig | None = None, s_floor: float = 0.01,
                 nmax: int = 260) -> None:
        self._cfg = config or OEConfig()
        self._packed = _packed(self._cfg, s_floor)
        self._nmax = int(nmax)
        self._lam = np.zeros(1)
        self._a = np.zeros(1)
        self._b = np.zeros(1)
        self._out = np.zeros((1, int(_k.OutOE.SIZE)))
        self.reset()

    def reset(self) -> None:
        """Start a new braking event."""
        self._state = _k.new_state(self._nmax)

    def step(self, lam: float, mu: float, mu_brake: float = 0.0) -> tuple:
        """One sample.

        Parameters
        ----------
        lam : float [-]
            Braking slip, positive braking.
        mu : float [-]
            Friction sample, positive braking.
        mu_brake : float [-]
            Its brake-torque part T_brake/(R Fz).

        Returns
        -------
        tuple of float
            (lambda* [-], mu* [-], sd lambda*, sd mu*, status code).
        """
        self._lam[0] = lam
        self._a[0] = mu - mu_brake
        self._b[0] = mu_brake
        _k.process(self._packed, *self._state, self._lam, self._a, self._b, self._out)
        r = self._out[0]
        return (r[0], r[1], r[2], r[3], int(r[4]))


def slip_model_spread(track: OETrack, alt: OETrack, lam: np.ndarray,
                      config: OEConfig | None = None) -> OETrack:
    """Widen lambda*'s interval by the disagreement of a fit against another slip model.

    The fit against the relaxed slip (``track``) and the same event fitted against the
    kinematic slip (``alt``) differ by the tyre's relaxation, which neither models exactly
    (the believed relaxation length, the filter's delay): var(lambda*) += w (lambda*_1 -
    lambda*_2)^2 with w = ``w_floor`` (at least half the disagreement as an sd), on the
    samples that carry an estimate (valid or wide). A valid sample whose widened interval no
    longer meets the validity rule (docs/friction_oe.md, code 2) is flagged: wide interval
    (8) if the peak was reached, else no peak (4, the lower bound ``lam_lb``, ``mu_lb``,
    sd 1). Never narrows an interval.

    Parameters
    ----------
    track : OETrack
        The primary fit (relaxed slip).
    alt : OETrack
        The same event against the other slip.
    lam : numpy.ndarray, shape (n,) [-]
        The primary fit's slip samples (for the largest slip seen).
    config : OEConfig, optional
        ``w_floor``, ``tol``, ``tol_reached``, ``mu_low``, ``peak_frac``.

    Returns
    -------
    OETrack
        ``track`` with the widened lambda* sd, the status re-checked, ``spread`` the larger
        of the two spreads.
    """
    cfg = config or OEConfig()
    st = track.status.astype(np.int8).copy()
    has = (st == 2) | (st == 8)
    d = track.lam_star - alt.lam_star
    lsd = np.where(has, np.minimum(np.sqrt(track.lam_star_sd ** 2 + cfg.w_floor * d * d), 1.0),
                   track.lam_star_sd)
    lam_s, mu_s, msd = track.lam_star, track.mu_star, track.mu_star_sd
    within = (2 * lsd <= cfg.tol * lam_s) & (2 * msd <= cfg.tol * mu_s)
    seen = np.maximum.accumulate(np.asarray(lam, float)) + track.offset
    reached = seen >= cfg.peak_frac * lam_s
    ok = within | (reached & (mu_s >= cfg.mu_low) & (2 * lsd <= cfg.tol_reached * lam_s)
                   & (2 * msd <= cfg.tol_reached * mu_s))
    lam_o, mu_o, msd_o = lam_s.copy(), mu_s.copy(), msd.copy()
    wide = (st == 2) & ~ok & reached
    nopk = (st == 2) & ~ok & ~reached
    st[wide] = 8
    st[nopk] = 4
    lam_o[nopk] = track.lam_lb[nopk]
    mu_o[nopk] = track.mu_lb[nopk]
    lsd[nopk] = 1.0
    msd_o[nopk] = 1.0
    return dataclasses.replace(track, lam_star=lam_o, mu_star=mu_o, lam_star_sd=lsd,
                               mu_star_sd=msd_o, status=st,
                               spread=np.maximum(track.spread, np.abs(d) * has))
