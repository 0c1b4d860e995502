"""Friction-peak metrics in the format of Savaresi & Tanelli, Tables 8.4 and 8.5 [ST].

One row scores one wheel's braking event, for one identification method and one speed source
(docs/contract.md, "Evaluation metrics"):

* the true lambda* (``true_slip_peak_<w>`` at the event's last sample), the number of samples
  and their time (Ts = 5 ms), the final lambda*_hat and
  ``lambda % = 100 (lambda*_hat - lambda*) / lambda*``;
* the sample at which ABS switches on, read as the book does (ABS activated virtually at a
  constant slip threshold while the data continue): the first sample of the event whose
  measured slip reaches the estimator's constant ``abs_threshold`` (docs/methods.md §E); when
  the slip never gets there inside the event, the first sample where the bench's
  ``true_abs_active_<w>`` is 1, or, failing that, the event's last sample when it ended on an
  ABS release seen in the brake torque (column ``ABS from`` says which); ``%lambda_ACT``, the
  same error as lambda % at that sample (the running estimate there against lambda* there),
  and the estimator's status there (``ABS status``);
* the true mu*, the final mu*_hat and ``mu %``; why the event ended; the final status
  ("no peak": the fitted curve is monotone, lambda*_hat = 1 by convention).

The events and their running estimates come from the friction-peak estimator; the study that
re-runs it on a log's sensor channels (both methods, both speed sources) is
:mod:`contactpatch.studies.friction`. This module only scores what it is given.

[ST] S. M. Savaresi, M. Tanelli, *Active Braking Control Systems Design for Vehicles*,
Springer 2010, §8.3.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.evaluate.tables import MetricTable

__all__ = ["PUBLISHED", "METHOD_LABEL", "NOTES", "TITLE", "road_name", "percent_error",
           "applies", "event_row", "friction_metric_table", "no_table"]

PUBLISHED = (
    "[ST] Table 8.4 (measured v, real data): dry RLS lambda*=0.10, 92 samples (0.46 s), "
    "0.0955, -4.5 %, ABS at 88 (0.44 s), +1.9 %; dry RML+ML 0.0942, -5.8 %, +4.7 %; "
    "off-road RLS lambda*=0.13, 52 (0.26 s), 0.1226, -5.69 %, ABS at 44 (0.22 s), -1.69 %; "
    "off-road RML+ML 0.1063, -18.23 %, -19.46 %.",
    "[ST] Table 8.5 (estimated v, RLS): dry 0.0953, -4.7 %, ABS at 88, +0.2 %; "
    "off-road 0.123, -5.3 %, ABS at 44, -1.38 %.",
)
"""The published figures of [ST] Tables 8.4/8.5, printed in the notes beside ours."""

METHOD_LABEL = {"oe": "OE", "rls": "RLS", "rls_burckhardt": "RLS (Burckhardt, no offset)",
                "rml_ml": "RML+ML", "rls_rational": "RLS (rational LP)"}
"""Column ``method`` of each identification method."""

TITLE = ("Friction peak lambda*/mu* per braking event (Savaresi & Tanelli Tables 8.4/8.5 "
         "format)")
"""Title of the per-log friction table."""

NOTES = (
    "lambda % and %lambda_ACT = 100 (lambda*_hat - lambda*)/lambda* at the last "
    "sample and at the ABS-activation sample (the book's reading: the first sample "
    "whose slip reaches the constant 0.08, the data continuing; else the bench's ABS "
    "end, see 'ABS from'); Ts = 5 ms.",
    "status: 'no peak' / 'implausible' rows are flagged lower bounds (largest slip "
    "seen, fitted mu there), not estimates of the peak.",
    "RML+ML has no slip offset: with estimated speed (offset ~0.1 %) and no noise it "
    "finds no peak on every bench surface; with paper noise it can report a 'valid' "
    "peak far off (-60 .. -87 % seen); RLS (offset model) is the method scored.",
)
"""Notes of the per-log friction table (before :data:`PUBLISHED`)."""

_NEEDED = ("t", *(f"omega_{w}" for w in WHEELS), *(f"brake_torque_{w}" for w in WHEELS))


def road_name(meta: dict | None) -> str:
    """The road of a log, from its metadata.

    Parameters
    ----------
    meta : dict or None
        Log metadata: ``road``/``surface`` as a name or a record with ``name``/``source``, or
        ``settings["road"]``.

    Returns
    -------
    str
        The road's name, or ``"log"`` when the metadata do not say.
    """
    m = meta or {}
    for key in ("road", "surface"):
        if isinstance(m.get(key), str):
            return m[key]
        if isinstance(m.get(key), dict):
            for sub in ("name", "source"):
                if sub in m[key]:
                    return str(m[key][sub])
    s = m.get("settings")
    if isinstance(s, dict) and isinstance(s.get("road"), str):
        return s["road"]
    return "log"


def percent_error(est: float, true: float) -> float:
    """Relative error ``100 (est - true) / true``.

    Parameters
    ----------
    est : float [-]
        Estimate (lambda* or mu*).
    true : float [-]
        Truth, > 0 for a defined error.

    Returns
    -------
    float [%]
        The error, NaN when ``true`` is not positive.
    """
    return 100.0 * (est - true) / true if true > 0 else math.nan


def applies(df: pd.DataFrame) -> bool:
    """True when a log can be scored for the friction peak.

    Parameters
    ----------
    df : pandas.DataFrame
        Log or estimate table.

    Returns
    -------
    bool
        The table has friction truth (``true_slip_peak_<w>``) and the channels the friction
        estimator reads (``t``, ``omega_<w>``, ``brake_torque_<w>``).
    """
    if not any(f"true_slip_peak_{w}" in df for w in WHEELS):
        return False
    return all(c in df for c in _NEEDED)


def _activation(df: pd.DataFrame, wheel: str, rows: np.ndarray, n: int, abs_sample: int,
                end: str, abs_threshold: float) -> tuple[int, str]:
    """(1-based sample of the event at which ABS switches on, 0 if none; where it came from)."""
    # the book's reading: ABS switches on virtually at a constant slip threshold while the
    # data continue; the estimate there against the final one
    k_act = abs_sample if 0 < abs_sample <= n else 0
    source = f"slip >= {abs_threshold:g}"
    col = f"true_abs_active_{wheel}"
    if k_act == 0 and col in df:
        # the slip never reached the threshold inside the event: the bench's ABS fired
        # first (on its own slip/deceleration trigger) and ended the data there
        on = np.nonzero(df[col].to_numpy()[rows] > 0.5)[0]
        k_act = int(on[0]) + 1 if len(on) else 0
        source = "bench ABS"
    if k_act == 0 and end == "abs":
        # the estimator saw the ABS release (brake-torque drop) before the bench's flag
        k_act = n
        source = "ABS release"
    return k_act, source


def event_row(df: pd.DataFrame, wheel: str, rows: np.ndarray, lam_star: np.ndarray,
              mu_star: np.ndarray, status: np.ndarray, *, abs_sample: int, end: str,
              ts: float, abs_threshold: float, status_names: Mapping[int, str],
              lam_sd: np.ndarray | None = None, mu_sd: np.ndarray | None = None) -> dict:
    """The Table 8.4/8.5 cells of one wheel's braking event.

    Parameters
    ----------
    df : pandas.DataFrame
        The log with the wheel's truth (``true_slip_peak_<w>``, optionally ``true_mu_peak_<w>``
        and ``true_abs_active_<w>``).
    wheel : str
        Wheel suffix, ``fl`` ``fr`` ``rl`` or ``rr``.
    rows : numpy.ndarray of int, shape (n,)
        Row of ``df`` (position) of each of the event's n samples.
    lam_star : numpy.ndarray, shape (n,) [-]
        Running estimate of lambda* (braking slip at the friction peak, positive).
    mu_star : numpy.ndarray, shape (n,) [-]
        Running estimate of the peak friction mu*, positive.
    status : numpy.ndarray of int, shape (n,)
        The estimator's status code at each sample.
    abs_sample : int
        1-based sample at which the measured slip first reaches ``abs_threshold`` (0 if never).
    end : str
        Why the event ended (``"abs"`` when the estimator saw an ABS release).
    ts : float [s]
        Sample time of the event's samples.
    abs_threshold : float [-]
        The constant braking-slip threshold of the virtual ABS activation.
    status_names : Mapping of int to str
        Label of each status code.
    lam_sd, mu_sd : numpy.ndarray, shape (n,), optional [-]
        The estimator's sd of lambda* and mu*: adds ``lambda sd %``, ``mu sd %`` (100 sd /
        truth), ``lambda z``, ``mu z`` (error / sd) and ``valid`` (1.0 when the final status is
        valid) -- the calibration figures.

    Returns
    -------
    dict
        Columns ``true lambda*``, ``samples``, ``seconds`` [s], ``lambda*_hat``, ``lambda %``,
        ``ABS sample``, ``ABS seconds`` [s], ``ABS from``, ``%lambda_ACT``, ``ABS status``,
        ``true mu*``, ``mu*_hat``, ``mu %``, ``end``, ``status`` (module docstring), and the
        calibration columns when the sd are given.
    """
    n = len(rows)
    last = int(rows[-1])
    true_lam = float(df[f"true_slip_peak_{wheel}"].iloc[last])
    true_mu = (float(df[f"true_mu_peak_{wheel}"].iloc[last]) if f"true_mu_peak_{wheel}" in df
               else math.nan)
    k_act, source = _activation(df, wheel, rows, n, abs_sample, end, abs_threshold)
    lam_act = float(lam_star[k_act - 1]) if k_act > 0 else math.nan
    true_act = (float(df[f"true_slip_peak_{wheel}"].iloc[int(rows[k_act - 1])]) if k_act > 0
                else math.nan)
    cal_l, cal_m = {}, {}
    if lam_sd is not None and mu_sd is not None:
        # the interval and the validity right beside the estimate they qualify
        sl, sm = float(lam_sd[-1]), float(mu_sd[-1])
        cal_l = {"lambda sd %": percent_error(true_lam + sl, true_lam),
                 "valid": float(int(status[-1]) == 2),
                 "lambda z": (float(lam_star[-1]) - true_lam) / sl if sl > 0 else math.nan}
        cal_m = {"mu sd %": percent_error(true_mu + sm, true_mu),
                 "mu z": (float(mu_star[-1]) - true_mu) / sm if sm > 0 else math.nan}
    return {
        "true lambda*": true_lam, "samples": n, "seconds": n * ts,
        "lambda*_hat": float(lam_star[-1]), **cal_l,
        "lambda %": percent_error(lam_star[-1], true_lam),
        "ABS sample": k_act, "ABS seconds": k_act * ts, "ABS from": source,
        "%lambda_ACT": percent_error(lam_act, true_act) if k_act > 0 else math.nan,
        "ABS status": status_names.get(int(status[k_act - 1]), "?") if k_act > 0 else "-",
        "true mu*": true_mu, "mu*_hat": float(mu_star[-1]), **cal_m,
        "mu %": percent_error(mu_star[-1], true_mu), "end": end,
        "status": status_names.get(int(status[-1]), "?"),
    }


def friction_metric_table(data: pd.DataFrame, title: str = TITLE,
                          notes: tuple[str, ...] = NOTES) -> MetricTable:
    """The friction MetricTable of a set of :func:`event_row` rows.

    Parameters
    ----------
    data : pandas.DataFrame
        One row per event, method and speed source.
    title : str
        Title line.
    notes : tuple of str
        Notes printed before the published figures (:data:`PUBLISHED`).

    Returns
    -------
    MetricTable
        Kind ``"friction"``.
    """
    return MetricTable(title=title, data=data, kind="friction", notes=(*notes, *PUBLISHED))


def no_table(reason: str) -> MetricTable:
    """The empty friction table of a log that has friction truth but no scored event.

    Parameters
    ----------
    reason : str
        One line: why there is no table.

    Returns
    -------
    MetricTable
        Kind ``"friction"``, no rows, ``reason`` as its note.
    """
    return MetricTable(title="Friction peak lambda*/mu*: no table", data=pd.DataFrame(),
                       kind="friction", notes=(reason,))
