"""Signal filters of the identification (contactpatch.estimators.parameters): the leaky
sideslip integral, its matching high-pass, and the online identification's offset removal and
second high-pass (docs/identification.md). Arrays [unit of the signal]; dt, tau [s]."""

from __future__ import annotations

import numpy as np
from scipy.signal import bilinear, butter, lfilter

__all__ = ["LOWPASS_HZ"]


def _leaky_integral(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """y' = x - y/tau, y(0) = 0: 1/(s + 1/tau), bilinear (trapezoidal) discretisation."""
    b, a = bilinear([1.0], [1.0, 1.0 / tau], fs=1.0 / dt)
    return lfilter(b, a, np.nan_to_num(x))


def _highpass(x: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """s/(s + 1/tau), bilinear: the leak of :func:`_leaky_integral` applied to a signal, so that
    the regression keeps its form with the leaky sideslip (H beta = leaky integral of beta')."""
    b, a = bilinear([1.0, 0.0], [1.0, 1.0 / tau], fs=1.0 / dt)
    return lfilter(b, a, np.nan_to_num(x))


def _straight_offsets(s: dict) -> dict:
    """The signals with the yaw-rate and a_y offsets taken out: their medians over the
    straight running (steer within 2 mrad of its median, |wheel a_x| < 0.5 m/s^2, u > 5 m/s),
    where both are zero on a level road."""
    d = s["delta"]
    straight = s["valid"] & (np.abs(d - np.median(d)) < 2e-3) & (np.abs(s["ax_gate"]) < 0.5)
    straight &= s["u"] > 5.0
    if straight.sum() < 100:
        return s
    out = dict(s)
    out["r"] = s["r"] - float(np.median(s["r"][straight]))
    out["ay"] = s["ay"] - float(np.median(s["ay"][straight]))
    out["ay_gate"] = out["r"] * out["u"] if s["ay_gate"] is not s["ay"] else out["ay"]
    return out


LOWPASS_HZ = 4.0
"""Corner of the 2nd-order Butterworth low-pass that :func:`_highpass2` adds [Hz]: above the
lateral dynamics of ordinary driving (< 2 Hz), it cuts the white sensor noise in the
regressors, whose errors-in-variables bias the lateral fit (docs/identification.md)."""


def _highpass2(x: np.ndarray, dt: float, tau: float, once: float = 1.0) -> np.ndarray:
    """:func:`_highpass` twice (once with ``once=0``, for the sideslip, which the leaky
    integral high-passed already), then a low-pass at :data:`LOWPASS_HZ`: a constant offset of
    a_y or r (which the leaky integral turns into a constant sideslip error) drops out."""
    y = _highpass(x, dt, tau)
    if once:
        y = _highpass(y, dt, tau)
    b, a = butter(2, LOWPASS_HZ, fs=1.0 / dt)
    return lfilter(b, a, y)
