"""The sensors' causal low-pass applied to the torque channels of the friction samples (private;
split out of friction_samples.py, which re-exports these names)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from contactpatch._jit import kernel
from contactpatch.io.columns import hold_last_valid


@lru_cache(maxsize=16)
def _sensor_sos(fc: float, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """(sos, unit-input initial state) of the causal 2nd-order Butterworth low-pass at fc."""
    from scipy import signal

    sos = signal.butter(2, fc, fs=fs, output="sos")
    return sos, signal.sosfilt_zi(sos)


@kernel
def _sosfilt1(x, sos, zi):
    """``scipy.signal.sosfilt(sos, x, axis=0, zi=zi[:, :, None] * x[:1])[0]`` for one section:
    the same transposed direct form II, the same operations in the same order (equal to the
    last bit, tested), with the channels interleaved in the inner loop. scipy filters one
    channel after the other, each a chain of dependent multiply-adds: 8x slower here (0.42 vs
    0.05 ms on 4200 x 8 samples), 8 % of the friction pipeline on a 1 kHz log."""
    n, c = x.shape
    b0, b1, b2, a1, a2 = sos[0, 0], sos[0, 1], sos[0, 2], sos[0, 4], sos[0, 5]
    out = np.empty((n, c))
    z0 = np.empty(c)
    z1 = np.empty(c)
    for j in range(c):
        z0[j] = zi[0, 0] * x[0, j]
        z1[j] = zi[0, 1] * x[0, j]
    for i in range(n):
        for j in range(c):
            u = x[i, j]
            y = b0 * u + z0[j]
            z0[j] = b1 * u - a1 * y + z1[j]
            z1[j] = b2 * u - a2 * y
            out[i, j] = y
    return out


def _sensor_lowpass(a: np.ndarray, fin: np.ndarray, fs: float, fc: float) -> np.ndarray:
    """Columns of ``a`` through the sensors' causal 2nd-order Butterworth low-pass at ``fc``
    (the filter of bench/sensors.py ``lowpass``, scipy's sosfilt started at rest on each
    column's first value, here as :func:`_sosfilt1`; none at or above fs/2); a missing
    (non-finite) value is held through the filter and stays missing in the output."""
    complete = bool(fin.all())
    held = np.ascontiguousarray(a, dtype=float) if complete else hold_last_valid(a)
    if fc >= 0.5 * fs:
        out = held.copy()
    else:
        sos, zi = _sensor_sos(float(fc), float(fs))
        out = _sosfilt1(held, sos, zi)
    if not complete:
        out[~fin] = np.nan
    return out


def without_rejected(df, omega: np.ndarray, omega_qual) -> np.ndarray:
    """The wheel speeds [rad/s] with the speed guard's rejected samples missing (NaN).

    ``omega_qual`` (n, 4) int codes, 0 used (default: the log's ``qual_omega_<w>`` columns when
    present, else every sample used): a rejected sample (a jump, a sign flip, a CAN-invalid
    value) is held and bridged by the filters, flagged, never in an event.
    """
    from contactpatch.conventions import WHEELS
    from contactpatch.errors import InputError

    if omega_qual is None and all(f"qual_omega_{w}" in df for w in WHEELS):
        omega_qual = df[[f"qual_omega_{w}" for w in WHEELS]].to_numpy()
    if omega_qual is None:
        return omega
    q = np.asarray(omega_qual)
    if q.shape != omega.shape:
        raise InputError(f"omega_qual must be (rows, 4) = {omega.shape}, got {q.shape}",
                         channel="qual_omega")
    return np.where(q != 0, np.nan, omega)
