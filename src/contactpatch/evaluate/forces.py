"""Tyre-force metrics in the terms of Khaknejad et al. 2012 [K] (docs/contract.md,
"Evaluation metrics").

Per channel, after a settling time (default 0.2 s from the first sample):

* ``e_max% = 100 max|F_hat - F| / S``, S the largest |F| of that kind in the scored window
  (over the four wheels for Fx, both axles for axle Fy, the four wheels for wheel Fy);
* ``NRMSE% = 100 RMS(F_hat - F) / S_rms``, S_rms the largest channel RMS of that kind.

Axle lateral forces (``est_fy_front``, ``est_fy_rear``) compare with the sums of the wheel
truths ``true_fy_fl + true_fy_fr`` and ``true_fy_rl + true_fy_rr`` (wheel frames, N).
Published beside: 3.5 % (Fx) and 14 % (Fy), maximum errors under m +10 %, Iz +7 %, Lf +7 % [K].

The table can also carry baselines scored on the same data (columns ``<label> e_max %`` and
``<label> NRMSE %``); they are computed by re-running the estimator, which is a study's work
(:func:`contactpatch.studies.forces.baseline_metrics`), and passed in.

[K] Khaknejad et al. 2012, the variable-exponential-forgetting RLS force estimator's paper.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.evaluate.tables import MetricTable

__all__ = ["SETTLE_S", "PUBLISHED", "KINDS", "LABELS", "force_metrics", "applies", "evaluate"]

SETTLE_S = 0.2
"""Settling time excluded from the scores [s] (docs/contract.md)."""
PUBLISHED = {"fx": 3.5, "fy_axle": 14.0}
"""[K]'s maximum errors under parameter error [%]: Fx 3.5, Fy 14."""

KINDS = {
    "fx": [(f"est_fx_{w}", (f"true_fx_{w}",)) for w in WHEELS],
    "fy_axle": [("est_fy_front", ("true_fy_fl", "true_fy_fr")),
                ("est_fy_rear", ("true_fy_rl", "true_fy_rr"))],
    "fy_wheel": [(f"est_fy_{w}", (f"true_fy_{w}",)) for w in WHEELS],
}
"""Per kind of force: (estimate column, the truth columns whose sum it is scored against)."""
LABELS = {"fx": "Fx (wheel)", "fy_axle": "Fy (axle)", "fy_wheel": "Fy (wheel)"}
"""Column ``force`` of each kind."""


def _present(df: pd.DataFrame, kind: str) -> list[tuple[str, tuple[str, ...]]]:
    return [(e, tr) for e, tr in KINDS[kind] if e in df and all(c in df for c in tr)]


def force_metrics(df: pd.DataFrame, settle: float = SETTLE_S) -> dict:
    """e_max% and NRMSE% per force channel and per kind (module docstring).

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table with ``t`` [s] and ``est_``/``true_`` force columns [N] (ISO-W, wheel
        frames; axle Fy the sum of the wheel-frame forces).
    settle : float [s]
        Time from the first sample left out of the scores.

    Returns
    -------
    dict
        ``{"channels": {est_name: {"kind", "e_max", "nrmse"}}, "kinds": {kind: {"e_max",
        "nrmse", "s", "s_rms"}}}``: percentages [%] and, per kind, the worst channel and the
        normalisers S and S_rms [N]; kinds whose columns are absent are left out.
    """
    t = df["t"].to_numpy(dtype=float)
    keep = t >= t[0] + settle
    channels: dict[str, dict] = {}
    kinds: dict[str, dict] = {}
    for kind in KINDS:
        present = _present(df, kind)
        if not present:
            continue
        errs, truths = {}, {}
        for est, trs in present:
            truth = sum(df[c].to_numpy(dtype=float) for c in trs)[keep]
            errs[est] = df[est].to_numpy(dtype=float)[keep] - truth
            truths[est] = truth
        s = max(float(np.max(np.abs(v))) for v in truths.values())
        s_rms = max(_rms(v) for v in truths.values())
        s = s if s > 0 else 1.0
        s_rms = s_rms if s_rms > 0 else 1.0
        for est, err in errs.items():
            channels[est] = {"kind": kind, "e_max": 100.0 * float(np.max(np.abs(err))) / s,
                             "nrmse": 100.0 * _rms(err) / s_rms}
        kinds[kind] = {
            "e_max": max(channels[e]["e_max"] for e in errs),
            "nrmse": max(channels[e]["nrmse"] for e in errs),
            "s": s, "s_rms": s_rms,
        }
    return {"channels": channels, "kinds": kinds}


def force_coverage(df: pd.DataFrame, settle: float = SETTLE_S, k: float = 2.0) -> dict:
    """Share of samples whose truth lies inside the estimate +- k sd, per kind of force.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table with ``t`` [s], ``est_`` force columns, their ``_sd`` columns [N] and
        the ``true_`` columns (as :func:`force_metrics`).
    settle : float [s]
        Time from the first sample left out.
    k : float [-]
        Band half-width in sds (2: the 95 % band of docs/methods.md §B4).

    Returns
    -------
    dict
        ``{kind: {"inside": int, "samples": int, "share": float [-]}}`` over all channels of
        the kind; kinds without sd columns are left out.
    """
    t = df["t"].to_numpy(dtype=float)
    keep = t >= t[0] + settle
    out = {}
    for kind in KINDS:
        inside = samples = 0
        for est, trs in _present(df, kind):
            if f"{est}_sd" not in df:
                continue
            truth = sum(df[c].to_numpy(dtype=float) for c in trs)[keep]
            err = np.abs(df[est].to_numpy(dtype=float)[keep] - truth)
            inside += int(np.sum(err <= k * df[f"{est}_sd"].to_numpy(dtype=float)[keep]))
            samples += int(err.size)
        if samples:
            out[kind] = {"inside": inside, "samples": samples, "share": inside / samples}
    return out


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else 0.0


def applies(df: pd.DataFrame, meta: dict) -> bool:
    """True when ``df`` has force estimates to score against truth.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table.
    meta : dict
        Its metadata; a per-revolution smart-tyre table (``meta["smart_tyre"]
        ["per_revolution"]``) is scored by :mod:`contactpatch.evaluate.smart_tyre` instead.

    Returns
    -------
    bool
        The table has ``t``, an ``est_fx_<w>`` column and at least one estimate with its truth.
    """
    if not any(c.startswith("est_fx_") for c in df.columns) or "t" not in df:
        return False
    smart = meta.get("smart_tyre", {}) if isinstance(meta, dict) else {}
    if isinstance(smart, dict) and smart.get("per_revolution"):
        return False
    return any(_present(df, kind) for kind in KINDS)


def _row(force: str, channel: str, score: dict, published: float, base: dict,
         group: str, key: str) -> dict:
    """One table row: this file's scores, the published figure, each baseline's scores."""
    row = {"force": force, "channel": channel, "e_max %": score["e_max"],
           "NRMSE %": score["nrmse"], "published e_max %": published}
    for label, bm in base.items():
        b = bm[group].get(key, {})
        row[f"{label} e_max %"] = b.get("e_max", float("nan"))
        row[f"{label} NRMSE %"] = b.get("nrmse", float("nan"))
    return row


def _add_coverage(df: pd.DataFrame, m: dict, rows: list[dict]) -> None:
    """``in 2 sd %`` on every row whose channel has an ``_sd`` column: per channel its share
    of samples with |F^ - F| <= 2 sd, on the kind's "worst" row the share over all its channels
    (:func:`force_coverage`); no column when the table has no sd."""
    kinds = force_coverage(df)
    if not kinds:
        return
    t = df["t"].to_numpy(dtype=float)
    keep = t >= t[0] + SETTLE_S
    channels = dict(zip(m["channels"], rows, strict=False))
    for kind in KINDS:
        for est, trs in _present(df, kind):
            if est in channels and f"{est}_sd" in df:
                truth = sum(df[c].to_numpy(dtype=float) for c in trs)[keep]
                err = np.abs(df[est].to_numpy(dtype=float)[keep] - truth)
                inside = err <= 2.0 * df[f"{est}_sd"].to_numpy(dtype=float)[keep]
                channels[est]["in 2 sd %"] = float(100.0 * np.mean(inside)) if err.size \
                    else float("nan")
    for row in rows[len(m["channels"]):]:
        kind = next((k for k in KINDS if LABELS[k] == row["force"]), None)
        if kind in kinds:
            row["in 2 sd %"] = 100.0 * kinds[kind]["share"]
    for row in rows:
        row.setdefault("in 2 sd %", float("nan"))


def evaluate(df: pd.DataFrame, meta: dict,
             baselines: tuple[dict, str] | None = None) -> list[MetricTable]:
    """The force table of an estimate table.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table (``t`` [s], ``est_`` and ``true_`` force columns [N]).
    meta : dict
        Its metadata (manoeuvre, ``estimate`` record of the estimator's settings).
    baselines : tuple of (dict, str) or None
        ``({label: force_metrics(...)}, note)``: other estimators scored on the same data,
        shown beside as ``<label> e_max %`` / ``<label> NRMSE %`` with the note under the table
        (:func:`contactpatch.studies.forces.baseline_metrics`); None shows none.

    Returns
    -------
    list of MetricTable
        One table of kind ``"forces"`` (a row per channel, then the worst channel of each
        kind), or [] when :func:`applies` is false.
    """
    if not applies(df, meta):
        return []
    m = force_metrics(df)
    base, base_note = baselines if baselines is not None else ({}, None)
    rows = [_row(LABELS[v["kind"]], est.removeprefix("est_"), v,
                 PUBLISHED.get(v["kind"], float("nan")), base, "channels", est)
            for est, v in m["channels"].items()]
    rows += [_row(LABELS[kind], "worst", v, PUBLISHED.get(kind, float("nan")), base, "kinds",
                  kind) for kind, v in m["kinds"].items()]
    _add_coverage(df, m, rows)
    manoeuvre = meta.get("manoeuvre", "") if isinstance(meta, dict) else ""
    if isinstance(manoeuvre, dict):
        manoeuvre = manoeuvre.get("name", "")
    est_meta = meta.get("estimate", {}) if isinstance(meta, dict) else {}
    title = "Tyre forces (Khaknejad et al. 2012 format)"
    if manoeuvre:
        title += f": {manoeuvre}"
    notes = (
        f"after {SETTLE_S} s settling; e_max% = 100 max|F^ - F|/S, NRMSE% = 100 RMS(F^ - F)/S_rms, "
        "S (S_rms) the largest |F| (channel RMS) of that kind",
        "axle Fy against the sums of the wheel-frame truths",
        "published: max error 3.5 % (Fx), 14 % (Fy) with m +10 %, Iz +7 %, Lf +7 % [K]",
        f"estimator: param_error={est_meta.get('param_error', {})}, "
        f"identify_params={est_meta.get('identify_params', False)}",
        *(() if base_note is None else (base_note,)),
    )
    return [MetricTable(title=title, data=pd.DataFrame(rows), notes=notes, kind="forces")]
