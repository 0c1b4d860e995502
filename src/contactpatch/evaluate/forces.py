"""Tyre-force metrics in the paper's terms (Khaknejad et al. 2012; DESIGN.md "Evaluation metrics").

Per channel, after a settling time (default 0.2 s from the first sample):

* ``e_max% = 100 max|F_hat - F| / S``, S the largest |F| of that kind in the scored window
  (over the four wheels for Fx, both axles for axle Fy, the four wheels for wheel Fy);
* ``NRMSE% = 100 RMS(F_hat - F) / S_rms``, S_rms the largest channel RMS of that kind.

Axle lateral forces (``est_fy_front``, ``est_fy_rear``) compare with the sums of the wheel
truths ``true_fy_fl + true_fy_fr`` and ``true_fy_rl + true_fy_rr`` (wheel frames, N).
Published beside: 3.5 % (Fx) and 14 % (Fy), maximum errors under m +10 %, Iz +7 %, Lf +7 % [K].
The table also scores the issue 4 §3 baselines on the same data when the file carries the
sensor channels and the believed parameters (:func:`baseline_metrics`): fixed forgetting at
0.99 per sample and the memoryless per-sample least squares, columns ``fixed 0.99 e_max %``,
``fixed 0.99 NRMSE %``, ``LS e_max %``, ``LS NRMSE %`` (the est_ columns are not changed).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.evaluate.tables import MetricTable

SETTLE_S = 0.2
"""Settling time excluded from the scores [s] (DESIGN.md)."""
PUBLISHED = {"fx": 3.5, "fy_axle": 14.0}
"""[K]'s maximum errors under parameter error [%]: Fx 3.5, Fy 14."""

KINDS = {
    "fx": [(f"est_fx_{w}", (f"true_fx_{w}",)) for w in WHEELS],
    "fy_axle": [("est_fy_front", ("true_fy_fl", "true_fy_fr")),
                ("est_fy_rear", ("true_fy_rl", "true_fy_rr"))],
    "fy_wheel": [(f"est_fy_{w}", (f"true_fy_{w}",)) for w in WHEELS],
}
LABELS = {"fx": "Fx (wheel)", "fy_axle": "Fy (axle)", "fy_wheel": "Fy (wheel)"}


def force_metrics(df: pd.DataFrame, settle: float = SETTLE_S) -> dict:
    """e_max% and NRMSE% per force channel and per kind.

    Returns ``{"channels": {est_name: {"kind", "e_max", "nrmse"}}, "kinds": {kind: {"e_max",
    "nrmse", "s", "s_rms"}}}``, the kind values being the worst channel; kinds whose columns are
    absent are left out. Forces in N, percentages in %.
    """
    t = df["t"].to_numpy(dtype=float)
    keep = t >= t[0] + settle
    channels: dict[str, dict] = {}
    kinds: dict[str, dict] = {}
    for kind, pairs in KINDS.items():
        present = [(e, tr) for e, tr in pairs if e in df and all(c in df for c in tr)]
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


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else 0.0


def evaluate(df: pd.DataFrame, meta: dict) -> list[MetricTable]:
    """The force table ([] when the table has no est_fx columns or no matching truth)."""
    if not any(c.startswith("est_fx_") for c in df.columns) or "t" not in df:
        return []
    smart = meta.get("smart_tyre", {}) if isinstance(meta, dict) else {}
    if isinstance(smart, dict) and smart.get("per_revolution"):
        return []  # per-revolution smart-tyre estimates: scored by evaluate.smart_tyre
    m = force_metrics(df)
    if not m["channels"]:
        return []
    base, base_note = baseline_metrics(df, meta)
    rows = []
    for est, v in m["channels"].items():
        row = {"force": LABELS[v["kind"]], "channel": est.removeprefix("est_"),
               "e_max %": v["e_max"], "NRMSE %": v["nrmse"],
               "published e_max %": PUBLISHED.get(v["kind"], float("nan"))}
        for label, bm in base.items():
            ch = bm["channels"].get(est, {})
            row[f"{label} e_max %"] = ch.get("e_max", float("nan"))
            row[f"{label} NRMSE %"] = ch.get("nrmse", float("nan"))
        rows.append(row)
    for kind, v in m["kinds"].items():
        row = {"force": LABELS[kind], "channel": "worst", "e_max %": v["e_max"],
               "NRMSE %": v["nrmse"], "published e_max %": PUBLISHED.get(kind, float("nan"))}
        for label, bm in base.items():
            bk = bm["kinds"].get(kind, {})
            row[f"{label} e_max %"] = bk.get("e_max", float("nan"))
            row[f"{label} NRMSE %"] = bk.get("nrmse", float("nan"))
        rows.append(row)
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
        base_note,
    )
    return [MetricTable(title=title, data=pd.DataFrame(rows), notes=notes, kind="forces")]


BASELINE_FACTOR = 0.99
"""Per-sample factor of the fixed-forgetting baseline in the force table: MATLAB
``recursiveLS``'s typical ForgettingFactor (lambda = -ln(0.99)/dt = 10.05 1/s at 1 kHz)."""


def baseline_metrics(df: pd.DataFrame, meta: dict) -> tuple[dict, str]:
    """The issue 4 §3 baselines on the same data: ``({label: force_metrics(...)}, note)``.

    Re-runs the force estimator from the sensor columns of ``df`` (an estimate table keeps its
    input's channels) with the parameters the file's estimate believed
    (``meta["estimate"]["vehicle_believed"]``; with ``identify_params`` the identified m, Iz,
    Lf from ``meta["estimate"]["identification"]`` from its ``t_freeze``, re-identified if
    that record is absent), once with fixed forgetting at :data:`BASELINE_FACTOR` per sample
    (label ``"fixed 0.99"``) and once as the memoryless per-sample least squares (``"LS"``).
    The file's own est_ columns are not touched. Returns ``({}, reason)`` when the sensor
    channels or the believed parameters are missing. Percentages as :func:`force_metrics`.
    """
    from contactpatch.errors import InputError
    from contactpatch.estimators.forces import (
        REQUIRED,
        ForceEstimatorConfig,
        estimate_forces,
    )

    est_meta = meta.get("estimate", {}) if isinstance(meta, dict) else {}
    est_meta = est_meta if isinstance(est_meta, dict) else {}
    believed = est_meta.get("vehicle_believed")
    if not all(c in df.columns for c in REQUIRED) or not isinstance(believed, dict):
        return {}, ("baselines (fixed forgetting, memoryless LS): not shown, the table lacks "
                    "the sensor channels or the believed vehicle parameters")
    import dataclasses
    from pathlib import Path

    from contactpatch.vehicle.params import VehicleParams

    try:
        fields = {f.name for f in dataclasses.fields(VehicleParams)}
        vals = {k: v for k, v in believed.items() if k in fields}
        vals["tyre_file"] = Path(vals["tyre_file"])
        vals["tyre_overrides"] = tuple(dict(vals.get("tyre_overrides", {})).items())
        vehicle = VehicleParams(**vals)
        switch = None
        if est_meta.get("identify_params"):
            ident = est_meta.get("identification")
            if isinstance(ident, dict):
                switch = (float(ident["t_freeze"]), dataclasses.replace(
                    vehicle, m=float(ident["m"]), iz=float(ident["iz"]), lf=float(ident["lf"]),
                    lr=float(ident["lr"])))
            else:
                from contactpatch.estimators.parameters import identify_parameters

                found = identify_parameters(df, vehicle)
                switch = (found.t_freeze, found.vehicle)
        t = df["t"].to_numpy(dtype=float)
        dt = float(np.median(np.diff(t)))
        lam = -float(np.log(BASELINE_FACTOR)) / dt
        out = {}
        for label, cfg in ((f"fixed {BASELINE_FACTOR:g}",
                            ForceEstimatorConfig(method="fixed", lam_fixed=lam)),
                           ("LS", ForceEstimatorConfig(method="ls"))):
            est = estimate_forces(df, vehicle, cfg, switch).to_frame(index=df.index)
            scored = pd.concat([df[[c for c in df.columns if not c.startswith("est_")]], est],
                               axis=1)
            out[label] = force_metrics(scored)
    except (InputError, KeyError, TypeError, ValueError) as exc:
        return {}, f"baselines (fixed forgetting, memoryless LS): not computed ({exc})"
    note = (f"baselines re-run on the same sensor columns with the same believed parameters"
            f"{' and identified values' if switch else ''}: 'fixed {BASELINE_FACTOR:g}' = "
            f"fixed forgetting, factor {BASELINE_FACTOR:g} per sample (lambda {lam:.3g} 1/s, "
            "MATLAB recursiveLS-typical); 'LS' = memoryless per-sample least squares; the "
            "unprefixed columns score this file's est_ columns (VEF by default)")
    return out, note


SWEEP_FACTORS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.93, 0.95, 0.97, 0.98,
                 0.99, 0.995, 0.999, 0.9999)
"""Per-sample forgetting factors f of the fixed-forgetting sweep (lambda = -ln(f)/dt); the
VEF default settles at lambda ~ 192 1/s, f ~ 0.825 at 1 kHz, inside the grid."""


def forgetting_sweep(cases: dict, factors=SWEEP_FACTORS, kinds=("fx", "fy_axle"),
                     settle: float = SETTLE_S) -> pd.DataFrame:
    """VEF (one setting, the estimator's defaults) against fixed forgetting over a grid of
    per-sample factors, on each case, scored by NRMSE % (:func:`force_metrics`).

    cases: ``{name: (log DataFrame with truth, believed VehicleParams)}``. Rows per case and
    kind: ``setting`` "vef", "fixed" (one per factor), "fixed@vef" (fixed at the VEF's median
    rate after ``settle``: the equivalence check) and "ls" (memoryless, the f -> 0 limit);
    columns ``case, kind, setting, factor, lam`` [1/s] ``, nrmse`` [%] ``, regret`` (NRMSE over
    the best fixed factor of the grid for that case and kind, chosen in hindsight) ``,
    lam_spread`` (VEF rows: (max - min)/median of its rate after ``settle``).
    """
    from contactpatch.estimators.forces import ForceEstimatorConfig, estimate_forces

    rows = []
    for name, (df, vehicle) in cases.items():
        t = df["t"].to_numpy(dtype=float)
        dt = float(np.median(np.diff(t)))

        def score(cfg, df=df, vehicle=vehicle):
            est = estimate_forces(df, vehicle, cfg)
            k = force_metrics(pd.concat([df, est.to_frame(index=df.index)], axis=1), settle)
            return k["kinds"], est

        runs = []
        vef, est = score(ForceEstimatorConfig())
        lam = est.lam[t >= t[0] + settle]
        lam_med = float(np.median(lam))
        spread = float((lam.max() - lam.min()) / lam_med)
        runs.append(("vef", np.exp(-lam_med * dt), lam_med, vef, spread))
        for f in factors:
            lam_f = -float(np.log(f)) / dt
            runs.append(("fixed", f, lam_f, score(ForceEstimatorConfig(
                method="fixed", lam_fixed=lam_f))[0], np.nan))
        runs.append(("fixed@vef", np.exp(-lam_med * dt), lam_med, score(ForceEstimatorConfig(
            method="fixed", lam_fixed=lam_med))[0], np.nan))
        runs.append(("ls", 0.0, np.inf, score(ForceEstimatorConfig(method="ls"))[0], np.nan))
        for kind in kinds:
            best = min(r[3][kind]["nrmse"] for r in runs if r[0] == "fixed")
            for setting, f, lam_s, k, spr in runs:
                rows.append({"case": name, "kind": kind, "setting": setting, "factor": f,
                             "lam": lam_s, "nrmse": k[kind]["nrmse"],
                             "regret": k[kind]["nrmse"] / best, "lam_spread": spr})
    return pd.DataFrame(rows)


def sweep_summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per setting (and factor) and kind of a :func:`forgetting_sweep` table: the worst and
    mean regret over the cases (1 = as good as the best fixed factor chosen per case)."""
    keyed = table.assign(label=np.where(table["setting"] == "fixed",
                                        "fixed " + table["factor"].map("{:g}".format),
                                        table["setting"]))
    grp = keyed.groupby(["label", "kind"], sort=False)["regret"]
    return pd.DataFrame({"worst": grp.max(), "mean": grp.mean()}).unstack("kind")
