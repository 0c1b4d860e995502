"""Signal filters of the identification (contactpatch.estimators.parameters): the leaky
sideslip integral, its matching high-pass, the online identification's offset removal and
second high-pass, and the Newey-West covariance of a fit (docs/identification.md). Arrays
[unit of the signal]; dt, tau [s]."""

from __future__ import annotations

import numpy as np
from scipy.signal import bilinear, butter, lfilter

__all__ = ["LOWPASS_HZ", "hac_covariance"]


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
    straight running (|steer| < 3 mrad, the straight gate of D1: a steering offset is ~1 mrad;
    |wheel a_x| < 0.5 m/s^2, u > 5 m/s), where both are zero on a level road."""
    straight = s["valid"] & (np.abs(s["delta"]) < 3e-3) & (np.abs(s["ax_gate"]) < 0.5)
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


def hac_covariance(y, phi, mask, theta) -> np.ndarray:
    """Newey-West covariance of a least-squares fit from its residuals.

    ``V = A^-1 Omega A^-1`` with ``A = sum phi_i phi_i^T`` and ``Omega = sum_|k|<=K w_k
    sum_i g_(i+k) g_i^T``, ``g_i = phi_i e_i``, Bartlett weights ``w_k = 1 - |k|/(K + 1)``;
    the bandwidth K is the residuals' correlation length (their first non-positive
    autocorrelation lag, as :func:`~contactpatch.estimators.parameters.residual_scale`). The
    gated samples are taken as one sequence.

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

    Returns
    -------
    numpy.ndarray, shape (n, n) [unit of theta squared]
        The covariance (all inf with fewer than two gated samples or a singular A).
    """
    theta = np.asarray(theta, float)
    x = np.asarray(phi, float)[mask]
    e = (np.asarray(y, float)[mask] - x @ theta)
    n, m = x.shape
    if n < 2:
        return np.full((m, m), np.inf)
    scale = np.sqrt(np.mean(x * x, axis=0))
    scale[scale == 0.0] = 1.0
    xs = x / scale
    ec = e - e.mean()
    f = np.fft.rfft(ec, 2 * n)
    ac = np.fft.irfft(f * np.conj(f), 2 * n)[:n]
    rho = ac / ac[0] if ac[0] > 0 else np.zeros(n)
    nonpos = np.nonzero(rho[1:] <= 0.0)[0]
    band = int(nonpos[0]) + 1 if nonpos.size else n - 1
    w = 1.0 - np.arange(band + 1) / (band + 1.0)
    g = np.fft.rfft(xs * e[:, None], 2 * n, axis=0)
    omega = np.empty((m, m))
    for a in range(m):
        for b in range(a, m):
            c = np.fft.irfft(g[:, a] * np.conj(g[:, b]), 2 * n)
            val = float(w @ c[:band + 1] + w[1:] @ c[-1:-band - 1:-1])
            omega[a, b] = omega[b, a] = val
    try:
        a_inv = np.linalg.inv(xs.T @ xs)
    except np.linalg.LinAlgError:
        return np.full((m, m), np.inf)
    v = a_inv @ omega @ a_inv
    return v / np.outer(scale, scale)
