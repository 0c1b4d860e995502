"""Quasi-static vertical wheel loads with longitudinal and lateral load transfer (METHODS §A).

Upper sign for the left wheel (ISO 8855: y left, ax forward, ay left)::

    Fz_f,l/r = m g Lr/(2L) - m ax h/(2L) -/+ chi_f     m ay h/Tf
    Fz_r,l/r = m g Lf/(2L) + m ax h/(2L) -/+ (1-chi_f) m ay h/Tr

A positive (leftward) ay loads the right wheels; braking (ax < 0) loads the front axle.
The split chi_f is the front share of roll stiffness (Acosta et al., SciTePress 2017).
Loads are floored at ``FZ_MIN`` so that a lifted wheel keeps a finite tyre model.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from contactpatch.conventions import G

FZ_MIN = 50.0
"""Floor [N] of a wheel load: a lifted wheel keeps this residual load in the tyre model."""


@njit(cache=True)
def _wheel_loads(ax, ay, m, lf, lr, tf, tr, h, chi_f, g, out):
    """Fill out[0:4] with Fz [N] (FL FR RL RR) for body accelerations ax, ay [m/s^2]."""
    _wheel_loads_at(ax, ay, m, lf, lr, tf, tr, h, chi_f, g, out, 0)


@njit(cache=True, error_model="numpy", fastmath={"contract"}, inline="always")
def _wheel_loads_at(ax, ay, m, lf, lr, tf, tr, h, chi_f, g, out, o):
    """Fill out[o:o + 4] with Fz [N] (FL FR RL RR) for body accelerations ax, ay [m/s^2]."""
    big_l = lf + lr
    long_f = m * g * lr / (2.0 * big_l) - m * ax * h / (2.0 * big_l)
    long_r = m * g * lf / (2.0 * big_l) + m * ax * h / (2.0 * big_l)
    lat_f = chi_f * m * ay * h / tf
    lat_r = (1.0 - chi_f) * m * ay * h / tr
    out[o + 0] = max(long_f - lat_f, FZ_MIN)
    out[o + 1] = max(long_f + lat_f, FZ_MIN)
    out[o + 2] = max(long_r - lat_r, FZ_MIN)
    out[o + 3] = max(long_r + lat_r, FZ_MIN)


def wheel_loads(vehicle, ax, ay) -> np.ndarray:
    """Quasi-static wheel loads Fz [N], shape (..., 4), FL FR RL RR, ISO-W (positive down-force).

    vehicle: :class:`contactpatch.vehicle.params.VehicleParams`; ax, ay: body accelerations at
    the CoG [m/s^2], ISO 8855 (ax positive forward, ay positive to the left), scalar or array.
    """
    ax = np.asarray(ax, dtype=float)
    ay = np.asarray(ay, dtype=float)
    m, h, big_l = vehicle.m, vehicle.h, vehicle.wheelbase
    long_f = m * G * vehicle.lr / (2.0 * big_l) - m * ax * h / (2.0 * big_l)
    long_r = m * G * vehicle.lf / (2.0 * big_l) + m * ax * h / (2.0 * big_l)
    lat_f = vehicle.chi_front * m * ay * h / vehicle.tf
    lat_r = (1.0 - vehicle.chi_front) * m * ay * h / vehicle.tr
    fz = np.stack(np.broadcast_arrays(long_f - lat_f, long_f + lat_f, long_r - lat_r,
                                      long_r + lat_r), axis=-1)
    return np.maximum(fz, FZ_MIN)


def static_loads(vehicle) -> np.ndarray:
    """Static wheel loads Fz [N] at rest on level ground, FL FR RL RR."""
    return wheel_loads(vehicle, 0.0, 0.0)
