"""The friction peak's accuracy and calibration over a campaign's rows (st-friction).

From the flattened friction metrics of each case (``friction/<v>/<method>/<wheel>/<column>``,
:func:`contactpatch.studies.friction.event_rows`), per group of cases (sensor profile, truth,
surface class): the number of events, the median and 90th percentile of |lambda %| and |mu %|,
the share of events flagged ``valid``, the share of valid events whose truth lies inside the
reported 95 % interval (|z| <= 2, for lambda* and mu* both) with its Wilson 95 % confidence
interval, and the share of valid events beyond 3 sd (either quantity). The targets of
docs/friction_oe.md are checked against these figures in tests/studies/test_friction_campaign.py.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS

__all__ = ["GRIP", "LOW", "event_frame", "calibration_table", "wilson"]

GRIP = ("asphalt_dry", "asphalt_wet", "concrete_dry", "cobblestone_dry")
"""Surfaces of the accuracy targets (dry and wet asphalt, concrete, cobblestone)."""
LOW = ("snow", "ice")
"""Low-friction surfaces (valid only within +-10 %)."""


def event_frame(rows: pd.DataFrame, method: str = "OE", v: str = "estimated") -> pd.DataFrame:
    """One row per (case, wheel) event of ``method`` with speed source ``v``.

    Parameters
    ----------
    rows : pandas.DataFrame
        A campaign's result rows (``contactpatch.campaign.store.read_rows``).
    method : str
        Method label of the friction table (``OE``, ``RLS``, ``RML+ML``).
    v : str
        Speed source (``estimated`` or ``measured``).

    Returns
    -------
    pandas.DataFrame
        Columns road, noise, tyre_model, speed_kph, seed, wheel and the metrics
        ``lambda %``, ``mu %`` [%], ``lambda z``, ``mu z`` [-], ``valid`` (1/0), ``status``.
    """
    out = []
    keep = [c for c in ("road", "noise", "tyre_model", "speed_kph", "seed") if c in rows]
    for _, r in rows.iterrows():
        for w in WHEELS:
            base = f"friction/{v}/{method}/{w}/"
            if base + "lambda %" not in r or pd.isna(r.get(base + "lambda %")):
                continue
            rec = {c: r[c] for c in keep}
            rec["wheel"] = w
            for col in ("lambda %", "mu %", "lambda z", "mu z", "valid", "status",
                        "lambda sd %", "mu sd %"):
                rec[col] = r.get(base + col, math.nan)
            out.append(rec)
    return pd.DataFrame(out)


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial share k/n.

    Parameters
    ----------
    k, n : int
        Successes and trials.
    z : float [-]
        Normal quantile (1.96: 95 %).

    Returns
    -------
    tuple of float [-]
        (low, high), (nan, nan) when n = 0.
    """
    if n == 0:
        return math.nan, math.nan
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return c - h, c + h


def calibration_table(events: pd.DataFrame, by=("noise", "tyre_model", "surfaces")) -> pd.DataFrame:
    """Accuracy and calibration figures per group of events (module docstring).

    Parameters
    ----------
    events : pandas.DataFrame
        :func:`event_frame`'s rows.
    by : sequence of str
        Grouping columns; ``surfaces`` is derived: ``grip`` (:data:`GRIP`), ``low``
        (:data:`LOW`).

    Returns
    -------
    pandas.DataFrame
        One row per group: events, median and p90 of |lambda %| and |mu %| [%], valid share,
        coverage of the valid events' 95 % intervals (and its Wilson interval), share of valid
        events beyond 3 sd.
    """
    ev = events.copy()
    ev["surfaces"] = np.where(ev["road"].isin(GRIP), "grip",
                              np.where(ev["road"].isin(LOW), "low", "other"))
    rows = []
    for key, g in ev.groupby(list(by)):
        lam, mu = g["lambda %"].abs(), g["mu %"].abs()
        val = g[g["valid"] == 1.0]
        zl, zm = val["lambda z"].abs(), val["mu z"].abs()
        inside = int(((zl <= 2.0) & (zm <= 2.0)).sum())
        beyond = int(((zl > 3.0) | (zm > 3.0)).sum())
        lo, hi = wilson(inside, len(val))
        rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,), strict=True)),
                     "events": len(g), "median |lambda %|": float(lam.median()),
                     "p90 |lambda %|": float(lam.quantile(0.9)),
                     "median |mu %|": float(mu.median()), "p90 |mu %|": float(mu.quantile(0.9)),
                     "valid share": float(len(val) / len(g)) if len(g) else math.nan,
                     "valid": len(val),
                     "coverage 95 %": inside / len(val) if len(val) else math.nan,
                     "coverage lo": lo, "coverage hi": hi,
                     "valid beyond 3 sd": beyond / len(val) if len(val) else math.nan,
                     "valid median |lambda %|": float(val["lambda %"].abs().median())
                     if len(val) else math.nan,
                     "valid median |mu %|": float(val["mu %"].abs().median())
                     if len(val) else math.nan})
    return pd.DataFrame(rows)
