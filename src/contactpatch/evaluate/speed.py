"""Speed and slip metrics during braking (docs/contract.md, "Evaluation metrics": speed).

For a table with ``est_vx`` and ``true_vx``: over the braking samples (any brake torque above
``BRAKE_ON`` N m and ``true_vx > V_MIN``), the RMS and max of ``v_hat - v`` [m/s] and of the
relative error [% of v]; and per wheel with ``est_kappa_<w>`` and ``true_kappa_<w>``, the RMS and
max of the slip error [-]. The same over the ABS-active samples when the bench flags them.
With ``est_vx_sd``, the share of the samples whose 95 % band ``v_hat +- 1.96 sd`` covers v.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.evaluate.tables import MetricTable

BRAKE_ON = 50.0
"""Brake torque [N m] above which a sample counts as braking."""
V_MIN = 3.0
"""Lowest true speed [m/s] scored (slip is ill-defined near standstill)."""


def braking_mask(df: pd.DataFrame) -> np.ndarray:
    """The samples scored as braking.

    Parameters
    ----------
    df : pandas.DataFrame
        Table with ``true_vx`` [m/s] and ``brake_torque_<w>`` [N m].

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        Any brake torque above :data:`BRAKE_ON` and ``true_vx`` above :data:`V_MIN`.
    """
    cols = [f"brake_torque_{w}" for w in WHEELS if f"brake_torque_{w}" in df]
    braking = (df[cols].to_numpy(float) > BRAKE_ON).any(axis=1) if cols else \
        np.zeros(len(df), bool)
    return braking & (df["true_vx"].to_numpy(float) > V_MIN)


def abs_mask(df: pd.DataFrame) -> np.ndarray | None:
    """The samples with every wheel's ABS active (the hard case for the speed estimate).

    Parameters
    ----------
    df : pandas.DataFrame
        Table with ``true_abs_active_<w>`` and ``true_vx`` [m/s].

    Returns
    -------
    numpy.ndarray of bool, shape (n,), or None
        ABS on at all four wheels and ``true_vx`` above :data:`V_MIN`; None without the flags.
    """
    cols = [f"true_abs_active_{w}" for w in WHEELS]
    if not all(c in df for c in cols):
        return None
    return (df[cols].to_numpy(float) > 0.5).all(axis=1) & (df["true_vx"].to_numpy(float) > V_MIN)


def speed_errors(df: pd.DataFrame, mask: np.ndarray) -> dict:
    """Speed and slip errors over the selected samples.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table with ``est_vx``, ``true_vx`` [m/s] and optionally ``est_kappa_<w>``,
        ``true_kappa_<w>`` [-].
    mask : numpy.ndarray of bool, shape (n,)
        The samples scored (at least one).

    Returns
    -------
    dict
        ``samples``; RMS and max of ``v_hat - v`` [m/s] and of the relative error [%]; per
        wheel with slip columns, RMS and max of ``kappa_hat - kappa`` [-] (ISO-W); with
        ``est_vx_sd``, ``in 95 % band [%]`` (share of samples with |v_hat - v| <= 1.96 sd).
    """
    v = df["true_vx"].to_numpy(float)[mask]
    e = df["est_vx"].to_numpy(float)[mask] - v
    row = {"samples": int(mask.sum()),
           "rms v error [m/s]": float(np.sqrt(np.mean(e ** 2))),
           "max |v error| [m/s]": float(np.max(np.abs(e))),
           "rms v error [%]": float(100 * np.sqrt(np.mean((e / v) ** 2))),
           "max |v error| [%]": float(100 * np.max(np.abs(e / v)))}
    if "est_vx_sd" in df:
        sd = df["est_vx_sd"].to_numpy(float)[mask]
        row["in 95 % band [%]"] = float(100 * np.mean(np.abs(e) <= 1.96 * sd))
    for w in WHEELS:
        if f"est_kappa_{w}" in df and f"true_kappa_{w}" in df:
            ek = (df[f"est_kappa_{w}"].to_numpy(float) - df[f"true_kappa_{w}"].to_numpy(float))
            ek = ek[mask]
            row[f"rms slip error {w}"] = float(np.sqrt(np.mean(ek ** 2)))
            row[f"max |slip error| {w}"] = float(np.max(np.abs(ek)))
    return row


def evaluate(df: pd.DataFrame, meta: dict) -> list[MetricTable]:
    """The speed and slip table of an estimate table.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table.
    meta : dict
        Its metadata (not read; the evaluators share one signature).

    Returns
    -------
    list of MetricTable
        One table of kind ``"speed"`` (a row for braking and one for ABS on all wheels), or []
        without ``est_vx``/``true_vx`` or without braking samples.
    """
    if "est_vx" not in df or "true_vx" not in df:
        return []
    rows = []
    m = braking_mask(df)
    if m.sum() > 0:
        rows.append({"phase": "braking", **speed_errors(df, m)})
    a = abs_mask(df)
    if a is not None and a.sum() > 0:
        rows.append({"phase": "ABS on all wheels", **speed_errors(df, a)})
    if not rows:
        return []
    return [MetricTable(
        title="Vehicle speed and wheel slip during braking",
        data=pd.DataFrame(rows), kind="speed",
        notes=(f"braking: any brake torque > {BRAKE_ON:g} N m and true vx > {V_MIN:g} m/s; "
               "slip error: est_kappa - true_kappa (ISO-W, kinematic slip).",
               "target: rms v error <= 1 % of speed during ABS braking (paper and production "
               "sensors); the 95 % band covers v in 90-99 % of the samples."))]
