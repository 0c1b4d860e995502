"""Brake-torque gains of the four wheels from the vehicle's force balance (method "oe").

A production log's brake torque is a model (pressure times the believed torque per pascal):
each wheel's pad friction differs by its own factor g_i. The four tyre forces sum to the
vehicle's mass times its deceleration, so over a stop

    -m a_x - F_aero = sum_i (mu_i - mb_i) Fz_i + sum_i g_i mb_i Fz_i + m b

with mu_i Fz_i the braking force of wheel i at gain 1 (friction_samples: (J dω/dt + T_b -
T_d)/R + f_r Fz), mb_i Fz_i = T_b,i/R its brake-torque part, F_aero = rho CdA v^2/2 and b an
offset of a_x (the accelerometer's, after the ESC's compensation). Under ABS the four wheels
cycle out of phase, which separates the four gains; a Gaussian prior N(1, sig^2) on each gain
and N(0, 1 m/s^2) on b keep them where the data says nothing. The posterior (a linear
Gaussian regression) is exact given the residual variance, which is estimated and inflated
for the residuals' autocorrelation (Bartlett-weighted, up to ``lags`` samples: the samples are
filtered at 25 Hz and sampled at 200 Hz).
"""

from __future__ import annotations

import numpy as np

from contactpatch.vehicle.params import VehicleParams


def brake_gains(samples, vehicle: VehicleParams, sig_prior: float, brake_on: float = 50.0,
                v_min: float = 3.0, lags: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Posterior mean and sd of the four brake-torque gains.

    Parameters
    ----------
    samples : FrictionSamples
        Decimated samples with ``mu``, ``mu_brake``, ``fz``, ``ax`` [m/s^2, ISO 8855],
        ``v`` [m/s].
    vehicle : VehicleParams
        Mass, drag area, air density, rolling radius.
    sig_prior : float [-]
        Prior sd of each gain (about 1).
    brake_on : float [N m]
        Brake torque of a braking sample (any wheel).
    v_min : float [m/s]
        Lowest speed of a sample used.
    lags : int [samples]
        Autocorrelation lags of the variance inflation.

    Returns
    -------
    tuple of numpy.ndarray, shape (4,) [-]
        (gain, sd), wheel order FL FR RL RR; (ones, sig_prior) when the log has too few
        braking samples or no acceleration.
    """
    g0 = np.ones(4)
    sd0 = np.full(4, float(sig_prior))
    s = samples
    if s.ax is None or s.v is None or s.mu_brake is None or sig_prior <= 0.0:
        return g0, sd0
    tb = s.mu_brake * s.fz * vehicle.rw         # the brake torques [N m]
    ok = (np.all(s.valid, axis=1) if s.valid is not None else np.ones(len(s.t), bool))
    ok &= (tb.max(axis=1) > brake_on) & (s.v > v_min)
    ok &= np.isfinite(s.ax) & np.isfinite(s.mu).all(axis=1)
    n = int(ok.sum())
    if n < 100:
        return g0, sd0
    x = (s.mu_brake * s.fz)[ok]                                        # [N]
    rest = ((s.mu - s.mu_brake) * s.fz)[ok].sum(axis=1)                # [N]
    aero = 0.5 * vehicle.rho_air * vehicle.cda * s.v[ok] ** 2
    y = -vehicle.m * s.ax[ok] - aero - rest
    a = np.column_stack([x, np.full(n, vehicle.m)])
    p_mean = np.array([1.0, 1.0, 1.0, 1.0, 0.0])
    p_inv = np.array([*(1.0 / sig_prior ** 2,) * 4, 1.0])
    # residual variance and its colour: a first fit with 0.5 m/s^2 of white residual, then
    # two passes with the estimated variance and colour
    theta = _solve(a, y, (0.5 * vehicle.m) ** 2, p_mean, p_inv)
    r = y - a @ theta
    s2 = max(float(r @ r) / max(n - 5, 1), 1e-12)
    tau = _colour(r, lags)
    theta = _solve(a, y, tau * s2, p_mean, p_inv)
    r = y - a @ theta
    s2 = max(float(r @ r) / max(n - 5, 1), 1e-12)
    tau = _colour(r, lags)
    theta = _solve(a, y, tau * s2, p_mean, p_inv)
    cov = np.linalg.inv(a.T @ a / (tau * s2) + np.diag(p_inv))
    g = np.clip(theta[:4], 0.5, 1.6)
    return g, np.sqrt(np.maximum(np.diag(cov)[:4], 0.0))


def _solve(a, y, var, p_mean, p_inv):
    h = a.T @ a / var + np.diag(p_inv)
    return np.linalg.solve(h, a.T @ y / var + p_inv * p_mean)


def _colour(r: np.ndarray, lags: int) -> float:
    """1 + 2 sum_k (1 - k/(L+1)) rho_k (Newey-West), clipped to [1, n/10]."""
    n = len(r)
    c0 = float(r @ r)
    if c0 <= 0.0 or n < 4 * lags:
        return 1.0
    tau = 1.0
    for k in range(1, lags + 1):
        tau += 2.0 * (1.0 - k / (lags + 1.0)) * float(r[k:] @ r[:-k]) / c0
    return float(min(max(tau, 1.0), n / 10.0))
