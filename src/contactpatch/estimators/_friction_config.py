"""The friction-peak identification's settings, its per-sample outputs and their codes.

Separate from :mod:`contactpatch.estimators.friction_peak` (which re-exports every name here)
only to keep that module a readable size; the method descriptions are in its docstring.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from contactpatch.errors import InputError
from contactpatch.estimators._peak_kernels import Method, Status
from contactpatch.estimators.friction_samples import FrictionSampleConfig

METHODS = {"rls": Method.BANK_OFFSET, "rls_burckhardt": Method.BANK,
           "rls_rational": Method.RATIONAL, "rml_ml": Method.RML_ML}
"""Method names of the (lambda, mu)-sample identification and their kernel codes; the log-level
methods are these and "oe" (:data:`LOG_METHODS`)."""
LOG_METHODS = ("oe", *METHODS)
"""Every method a log can be identified with ("oe": the wheel-dynamics fit, friction_oe.py)."""
_CODES = {name: int(code) for name, code in METHODS.items()}


OE_NOISE = {"none": 1.0e-4, "paper": 5.0e-3, "production": 2.0e-3}
"""Nominal wheel-speed noise per 200 Hz sample, relative to the wheel speed [-], per sensor
profile: production 0.2 % (the pitch error over the teeth of one 5 ms task at 90 km/h,
docs/sensors.md), paper 0.5 % (the 5/3 % white noise after the 50 Hz filter and the 25 Hz
state-variable filter), none 0.01 % (the bench's integration, a floor)."""


@dataclass(frozen=True)
class OEConfig:
    """Settings of the wheel-dynamics fit.

    Parameters
    ----------
    window : int [samples]
        Samples per residual window (4 = 20 ms at 200 Hz).
    update_every : int [samples]
        Samples between refits (40 = 0.2 s, about two ABS cycles).
    n_min : int [samples]
        Samples before the first fit.
    c0, sig_c : float [-]
        Prior mean and sd of the Magic Formula shape factor C (1.65: Pacejka 2006, Table 4.2,
        longitudinal).
    e0, sig_e : float [-]
        Prior mean and sd of the curvature factor E.
    sig_gain : float [-]
        Prior sd of the brake-torque gain g (mean 1).
    fit_gain : bool
        Fit g with that prior (True), or pin it at 1 and add ``sig_gain * mu*`` to the sd of
        mu* (False, the default: one wheel's dynamics do not separate g from the friction
        level on the bench's production logs, docs/friction_oe.md).
    gain_balance : bool
        Identify each wheel's brake gain from the vehicle's force balance over the log
        (estimators/_friction_gain.py, prior sd ``sig_gain``); the wheel's fit then uses that
        gain, and its posterior sd replaces ``sig_gain`` in the mu* interval (a log face only).
        Off by default: one stop narrows the gains' sd from 0.15 to 0.11-0.14 only on grip,
        and on snow the rear gains come out 4-5 sd from the truth (a constant gain is
        mis-specified; docs/friction_oe.md "Second pass").
    relaxed_slip : bool
        Fit the curve against the tyre's relaxed slip (friction_samples ``relaxation``, the
        believed .tir's relaxation length at the estimated load) instead of the kinematic slip.
    sig_offset : float [-]
        Prior sd of the slip offset delta (mean 0).
    omega_noise : float [-]
        Nominal wheel-speed noise per sample relative to the speed (:data:`OE_NOISE`); with
        the wheel's static load it sets the floor of the residual sd (:func:`noise_floor`).
    w_floor : float [-]
        Least weight of the second family's disagreement in the variance.
    tol : float [-]
        Relative half-width of the 95 % interval within which an estimate is valid whether or
        not the peak was reached (10 %).
    tol_reached : float [-]
        The same when the peak was reached (not below ``mu_low``).
    mu_low : float [-]
        Below this mu*, only an interval within ``tol`` is valid (snow, ice).
    peak_frac : float [-]
        The peak counts as reached when the largest slip seen is at least this fraction of
        lambda*.
    iters : int
        Levenberg-Marquardt iterations per start.
    """

    window: int = 4
    update_every: int = 40
    n_min: int = 40
    c0: float = 1.65
    sig_c: float = 0.25
    e0: float = 0.0
    sig_e: float = 0.5
    sig_gain: float = 0.15
    fit_gain: bool = False
    gain_balance: bool = False
    relaxed_slip: bool = False
    sig_offset: float = 0.01
    omega_noise: float = OE_NOISE["production"]
    w_floor: float = 0.25
    tol: float = 0.10
    tol_reached: float = 0.30
    mu_low: float = 0.3
    peak_frac: float = 0.9
    iters: int = 30

    def __post_init__(self) -> None:
        if self.window < 1 or self.update_every < self.window or self.n_min < 3 * self.window:
            raise InputError("oe: need window >= 1, update_every >= window, "
                             "n_min >= 3 window", channel="oe")

STATUS = {Status.NONE: "no estimate", Status.INITIALISING: "initialising",
          Status.VALID: "valid", Status.HELD: "held", Status.NO_PEAK: "no peak",
          Status.IMPLAUSIBLE: "implausible", Status.TOO_SHORT: "too short (reserved)",
          Status.INCONSISTENT: "inconsistent wheels (reserved)", Status.WIDE: "wide interval"}
"""Meaning of the ``est_friction_valid_<w>`` codes (module docstring)."""


@dataclass(frozen=True)
class FrictionPeakConfig:
    """Settings of the identification.

    Parameters
    ----------
    method : str
        "oe" (the wheel-dynamics fit pooled over ABS cycles, friction_oe.py: the default of
        every log, :func:`~contactpatch.estimators.friction_peak.config_for_log`), or the
        seed's "rls" (the default of the (lambda, mu)-sample face, which carries no torque
        split for "oe"), "rls_burckhardt", "rls_rational", "rml_ml".
    grid : tuple of float [-]
        th2 values of the RLS bank and of the ML multi-start.
    n_init : int [samples]
        Initialisation period (docs/methods.md §E: 20).
    min_samples : int [samples]
        Shortest event that gets an estimate.
    forgetting : float [-]
        RLS forgetting factor, in (0.5, 1].
    p0 : float [-]
        Initial covariance scale of the RLS filters.
    slip_noise : float [-]
        sd of the slip samples in the effective-variance weights of the RLS bank (errors in
        both variables; 0 gives ordinary least squares).
    mu_noise : float [-]
        sd of the friction samples in those weights.
    abs_threshold : float [-]
        Constant slip at which ABS would switch on (the %lambda_ACT sample).
    samples : FrictionSampleConfig
        The friction-sample pipeline (method "oe" pools the ABS cycles: ``pool`` is set).
    oe : OEConfig
        Settings of the wheel-dynamics fit (method "oe").

    Raises
    ------
    InputError
        An unknown method or a forgetting factor outside (0.5, 1].
    """

    method: str = "rls"
    grid: tuple[float, ...] = tuple(np.geomspace(3.0, 400.0, 96))
    n_init: int = 20
    min_samples: int = 20
    forgetting: float = 1.0
    p0: float = 1.0e6
    slip_noise: float = 0.0
    mu_noise: float = 1.0
    abs_threshold: float = 0.08
    samples: FrictionSampleConfig = field(default_factory=FrictionSampleConfig)
    oe: OEConfig = field(default_factory=OEConfig)

    def __post_init__(self) -> None:
        if self.method not in LOG_METHODS:
            raise InputError(f"friction method '{self.method}': choose {', '.join(LOG_METHODS)}",
                             channel="method")
        if not 0.5 < self.forgetting <= 1.0:
            raise InputError("forgetting factor must be in (0.5, 1]", channel="forgetting")


def min_event_samples(config: FrictionPeakConfig) -> int:
    """Shortest braking event that gets an estimate.

    Parameters
    ----------
    config : FrictionPeakConfig
        The identification settings.

    Returns
    -------
    int
        ``max(min_samples, n_init + 1)`` [samples at the friction-sample rate].
    """
    return max(int(config.min_samples), int(config.n_init) + 1)


@dataclass(frozen=True)
class PeakTrack:
    """Running estimates over one braking event, one entry per sample.

    Parameters
    ----------
    lam_star : numpy.ndarray, shape (n,) [-]
        lambda*, braking slip, positive.
    mu_star : numpy.ndarray, shape (n,) [-]
        mu*.
    lam_star_sd : numpy.ndarray, shape (n,) [-]
        Standard deviation of lambda*.
    mu_star_sd : numpy.ndarray, shape (n,) [-]
        Standard deviation of mu*.
    status : numpy.ndarray of int8, shape (n,) [-]
        1 initialising, 2 valid, 4 no peak, 5 implausible (4 and 5: a flagged lower bound, sd 1).
    """

    lam_star: np.ndarray
    mu_star: np.ndarray
    lam_star_sd: np.ndarray
    mu_star_sd: np.ndarray
    status: np.ndarray


@dataclass(frozen=True)
class FrictionPeakSample:
    """The estimate after one sample of an event (:meth:`FrictionPeakEstimator.step`).

    Parameters
    ----------
    lam_star : float [-]
        lambda*, braking slip, positive.
    mu_star : float [-]
        mu*.
    lam_star_sd : float [-]
        Standard deviation of lambda*.
    mu_star_sd : float [-]
        Standard deviation of mu*.
    status : int [-]
        1 initialising, 2 valid, 4 no peak, 5 implausible.
    """

    lam_star: float
    mu_star: float
    lam_star_sd: float
    mu_star_sd: float
    status: int


def _check_config(config) -> FrictionPeakConfig:
    if config is not None and not isinstance(config, FrictionPeakConfig):
        raise TypeError(f"config must be a FrictionPeakConfig, not {type(config).__name__}")
    return FrictionPeakConfig() if config is None else config


def _grid(config: FrictionPeakConfig) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(config.grid, dtype=float))


def _noise(config: FrictionPeakConfig) -> np.ndarray:
    return np.array([config.slip_noise, config.mu_noise], dtype=float)
