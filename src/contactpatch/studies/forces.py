"""Force-estimator studies: baselines re-run on a log's sensor channels, and the forgetting sweep.

:func:`baseline_metrics` re-runs the force estimator on the sensor columns of an estimate table
(which keeps its input's channels) with the parameters the file's estimate believed, once with
fixed forgetting at :data:`BASELINE_FACTOR` per sample and once as the memoryless per-sample
least squares; :func:`force_tables` puts them beside the file's own scores in the force table
(:func:`contactpatch.evaluate.forces.evaluate`). :func:`forgetting_sweep` compares the
variable exponential forgetting (VEF) with fixed forgetting over a grid of factors.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from contactpatch.errors import InputError
from contactpatch.estimators.forces import (
    REQUIRED,
    ForceConfig,
    estimate_forces,
    production_log,
)
from contactpatch.evaluate import forces as metrics
from contactpatch.evaluate.forces import SETTLE_S, force_metrics
from contactpatch.evaluate.tables import MetricTable
from contactpatch.studies.logs import vehicle_from_record

__all__ = ["BASELINE_FACTOR", "SWEEP_FACTORS", "baseline_metrics", "force_tables",
           "forgetting_sweep", "sweep_summary"]

BASELINE_FACTOR = 0.99
"""Per-sample factor of the fixed-forgetting baseline in the force table: MATLAB
``recursiveLS``'s typical ForgettingFactor (lambda = -ln(0.99)/dt = 10.05 1/s at 1 kHz)."""

SWEEP_FACTORS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.93, 0.95, 0.97, 0.98,
                 0.99, 0.995, 0.999, 0.9999)
"""Per-sample forgetting factors f of the fixed-forgetting sweep (lambda = -ln(f)/dt); the
VEF default settles at lambda ~ 192 1/s, f ~ 0.825 at 1 kHz, inside the grid."""

_NAME = "baselines (fixed forgetting, memoryless LS)"


def _switch(df: pd.DataFrame, vehicle, est_meta: dict):
    """(t_freeze [s], identified vehicle) of an estimate that identified m, Iz, Lf, else None."""
    if not est_meta.get("identify_params"):
        return None
    import dataclasses

    ident = est_meta.get("identification")
    if isinstance(ident, dict):
        return (float(ident["t_freeze"]), dataclasses.replace(
            vehicle, m=float(ident["m"]), iz=float(ident["iz"]), lf=float(ident["lf"]),
            lr=float(ident["lr"])))
    from contactpatch.estimators.parameters import identify_parameters

    found = identify_parameters(df, vehicle)
    return (found.t_freeze, found.vehicle)


def baseline_metrics(df: pd.DataFrame, meta: dict) -> tuple[dict, str]:
    """Fixed forgetting and memoryless least squares, re-run and scored on the same data.

    The parameters are those the file's estimate believed (``meta["estimate"]
    ["vehicle_believed"]``); with ``identify_params``, the identified m, Iz, Lf of
    ``meta["estimate"]["identification"]`` from its ``t_freeze`` (re-identified when that
    record is absent). On a production-profile log (``noise`` "production", a
    ``sensor_profile``) the baselines get the ESC's compensations as the file's estimate did
    (``compensate_attitude``, ``learn_offsets``). The file's own est_ columns are not touched.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table with the sensor channels (``t`` [s], ...) and the force truth.
    meta : dict
        Its metadata.

    Returns
    -------
    tuple of (dict, str)
        ``({"fixed 0.99": ..., "LS": ..., "KF": force_metrics(...)}, note)``, percentages
        as :func:`~contactpatch.evaluate.forces.force_metrics`; ``({}, reason)`` when the
        sensor channels or the believed parameters are missing or unusable.
    """
    est_meta = meta.get("estimate", {}) if isinstance(meta, dict) else {}
    est_meta = est_meta if isinstance(est_meta, dict) else {}
    believed = est_meta.get("vehicle_believed")
    if not all(c in df.columns for c in REQUIRED) or not isinstance(believed, dict):
        return {}, (f"{_NAME}: not shown, the table lacks the sensor channels or the believed "
                    "vehicle parameters")
    try:
        vehicle = vehicle_from_record(believed)
        switch = _switch(df, vehicle, est_meta)
        t = df["t"].to_numpy(dtype=float)
        dt = float(np.median(np.diff(t)))
        lam = -float(np.log(BASELINE_FACTOR)) / dt
        out = {}
        noise = str(meta.get("noise", "paper")) if isinstance(meta, dict) else "paper"
        kf_noise = noise if noise in ("none", "paper", "production") else "paper"
        # the compensations the file's own estimate had (runner: on for a production log)
        prod = production_log(meta)
        comp = {"compensate_attitude": prod, "learn_offsets": prod}
        for label, cfg in ((f"fixed {BASELINE_FACTOR:g}",
                            ForceConfig(method="fixed", lam_fixed=lam, **comp)),
                           ("LS", ForceConfig(method="ls", **comp)),
                           ("KF", ForceConfig(method="kf", kf_noise=kf_noise, **comp))):
            est = estimate_forces(df, vehicle, cfg, switch=switch).to_frame(index=df.index)
            scored = pd.concat([df[[c for c in df.columns if not c.startswith("est_")]], est],
                               axis=1)
            out[label] = force_metrics(scored)
    except (InputError, KeyError, TypeError, ValueError) as exc:
        return {}, f"{_NAME}: not computed ({exc})"
    note = (f"baselines re-run on the same sensor columns with the same believed parameters"
            f"{' and identified values' if switch else ''}: 'fixed {BASELINE_FACTOR:g}' = "
            f"fixed forgetting, factor {BASELINE_FACTOR:g} per sample (lambda {lam:.3g} 1/s, "
            "MATLAB recursiveLS-typical); 'LS' = memoryless per-sample least squares; 'KF' = "
            f"the Kalman filter (method kf, row noises of the '{kf_noise}' profile); the "
            "unprefixed columns score this file's est_ columns (VEF by default)")
    return out, note


def force_tables(df: pd.DataFrame, meta: dict) -> list[MetricTable]:
    """The force table of an estimate table, with the baselines beside.

    Parameters
    ----------
    df : pandas.DataFrame
        Estimate table (``t`` [s], sensor, ``est_`` and ``true_`` force columns).
    meta : dict
        Its metadata.

    Returns
    -------
    list of MetricTable
        :func:`contactpatch.evaluate.forces.evaluate` with :func:`baseline_metrics`; [] when
        the table has no force estimate to score.
    """
    if not metrics.applies(df, meta):
        return []
    return metrics.evaluate(df, meta, baselines=baseline_metrics(df, meta))


def forgetting_sweep(cases: dict, factors=SWEEP_FACTORS, kinds=("fx", "fy_axle"),
                     settle: float = SETTLE_S) -> pd.DataFrame:
    """VEF (the estimator's defaults) against fixed forgetting over a grid of per-sample factors.

    Parameters
    ----------
    cases : dict
        ``{name: (log DataFrame with truth, believed VehicleParams)}``.
    factors : sequence of float [-]
        Per-sample forgetting factors f of the fixed runs (lambda = -ln(f)/dt).
    kinds : sequence of str
        Kinds of force scored (keys of :data:`contactpatch.evaluate.forces.KINDS`).
    settle : float [s]
        Settling time left out of the scores and of the VEF's rate statistics.

    Returns
    -------
    pandas.DataFrame
        Rows per case and kind: ``setting`` "vef", "fixed" (one per factor), "fixed@vef"
        (fixed at the VEF's median rate after ``settle``: the equivalence check) and "ls"
        (memoryless, the f -> 0 limit); columns ``case, kind, setting, factor``, ``lam``
        [1/s], ``nrmse`` [%], ``regret`` (NRMSE over the best fixed factor of the grid for
        that case and kind, chosen in hindsight), ``lam_spread`` (VEF rows: (max - min) /
        median of its rate after ``settle``).
    """
    rows = []
    for name, (df, vehicle) in cases.items():
        t = df["t"].to_numpy(dtype=float)
        dt = float(np.median(np.diff(t)))

        def score(cfg, df=df, vehicle=vehicle):
            est = estimate_forces(df, vehicle, cfg)
            k = force_metrics(pd.concat([df, est.to_frame(index=df.index)], axis=1), settle)
            return k["kinds"], est

        runs = []
        vef, est = score(ForceConfig())
        lam = est.lam[t >= t[0] + settle]
        lam_med = float(np.median(lam))
        spread = float((lam.max() - lam.min()) / lam_med)
        runs.append(("vef", np.exp(-lam_med * dt), lam_med, vef, spread))
        for f in factors:
            lam_f = -float(np.log(f)) / dt
            runs.append(("fixed", f, lam_f, score(ForceConfig(
                method="fixed", lam_fixed=lam_f))[0], np.nan))
        runs.append(("fixed@vef", np.exp(-lam_med * dt), lam_med, score(ForceConfig(
            method="fixed", lam_fixed=lam_med))[0], np.nan))
        runs.append(("ls", 0.0, np.inf, score(ForceConfig(method="ls"))[0], np.nan))
        for kind in kinds:
            best = min(r[3][kind]["nrmse"] for r in runs if r[0] == "fixed")
            for setting, f, lam_s, k, spr in runs:
                rows.append({"case": name, "kind": kind, "setting": setting, "factor": f,
                             "lam": lam_s, "nrmse": k[kind]["nrmse"],
                             "regret": k[kind]["nrmse"] / best, "lam_spread": spr})
    return pd.DataFrame(rows)


def sweep_summary(table: pd.DataFrame) -> pd.DataFrame:
    """The worst and mean regret of each setting over the cases of a sweep.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`forgetting_sweep` table.

    Returns
    -------
    pandas.DataFrame
        Index: setting label ("vef", "fixed 0.99", ...); columns (``worst``/``mean``, kind);
        regret [-], 1 = as good as the best fixed factor chosen per case.
    """
    keyed = table.assign(label=np.where(table["setting"] == "fixed",
                                        "fixed " + table["factor"].map("{:g}".format),
                                        table["setting"]))
    grp = keyed.groupby(["label", "kind"], sort=False)["regret"]
    return pd.DataFrame({"worst": grp.max(), "mean": grp.mean()}).unstack("kind")
