"""Identification from ordinary driving, scored: the drive cycle before and after the update.

Each case simulates ``drive-cycle`` (MF truth, the default sedan) with a sensor profile and a
seed, believes m, Iz and Lf scaled by its errors, identifies them over the whole log
(:func:`contactpatch.estimators.parameters.identify_log`, as ``contactpatch estimate
--identify-params`` does for a log without the preamble), estimates the forces with the
update from ``t_update`` on, and scores the axle Fy and wheel Fx e_max (docs/contract.md
metric) over the whole log, from the update on, and, as a floor, with the true parameters
over the whole log. The campaign ``drive-cycle-ident`` runs the same cases on the campaign
engine, scored over the whole log only. docs/identification.md gives the figures.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from contactpatch.bench.simulate import simulate
from contactpatch.estimators._ident_online import identify_log
from contactpatch.estimators.forces import DEFAULT_CONFIG, estimate_forces, production_log
from contactpatch.evaluate.forces import SETTLE_S, force_metrics
from contactpatch.vehicle.params import load_vehicle

__all__ = ["TOLERANCE", "drive_cycle_case", "drive_cycle_study", "summary"]

TOLERANCE = {"m": 3.0, "iz": 8.0, "lf": 3.0}
"""Noise-free accuracy asked of the identification on the drive cycle [%]; with production
sensors an accepted value must be within twice these."""

ERRORS = {"m": 10.0, "iz": 7.0, "lf": 7.0}
"""Half-widths of the uniform belief errors of the study [%] (the kh2012 robustness draws)."""


def _scores(df: pd.DataFrame, frame: pd.DataFrame, t_from: float | None) -> dict:
    merged = pd.concat([df, frame], axis=1)
    if t_from is not None:
        merged = merged[merged["t"] >= t_from - SETTLE_S]
    k = force_metrics(merged)["kinds"]
    return {"fy_axle": k["fy_axle"]["e_max"], "fx": k["fx"]["e_max"]}


def drive_cycle_case(noise: str, seed: int, errors: dict, vehicle: str = "sedan",
                     run=None) -> dict:
    """One case of the study (module docstring).

    Parameters
    ----------
    noise : str
        Sensor profile: "none", "paper" or "production".
    seed : int
        Noise seed.
    errors : dict of str to float [%]
        Errors of the believed ``m``, ``iz``, ``lf`` (e.g. ``{"m": 10.0}``: believed 10 %
        heavy).
    vehicle : str
        The truth's vehicle (built-in name or TOML).
    run : SimulationResult, optional
        The simulation of that noise and seed, if already made.

    Returns
    -------
    dict
        ``noise, seed, m_err, iz_err, lf_err`` [%] (beliefs); ``t_update`` [s] (NaN: no
        update); per parameter ``<p>_id`` [%] (identified minus truth, over truth, at the
        update or the log's end) and ``<p>_accepted`` (bool); ``fy_axle_all``, ``fx_all``
        (whole log), ``fy_axle_after``, ``fx_after`` (from the update on, NaN without one),
        ``fy_axle_true``, ``fx_true`` (true parameters, whole log) [%]; ``notes``.
    """
    if run is None:
        run = simulate("drive-cycle", vehicle=vehicle, noise=noise, seed=int(seed))
    df, meta = run.table, run.meta
    truth = load_vehicle(vehicle)
    scale = {p: 1.0 + float(errors.get(p, 0.0)) / 100.0 for p in ("m", "iz", "lf")}
    believed = truth.perturbed(**scale)
    prod = production_log(meta)
    config = DEFAULT_CONFIG
    if prod:
        config = dataclasses.replace(DEFAULT_CONFIG, compensate_attitude=True, learn_offsets=True)
    ident = identify_log(df, meta, believed, prod)
    t = df["t"].to_numpy(dtype=float)
    updated = ident.t_freeze <= t[-1]
    est = estimate_forces(df, believed, config, switch=(ident.t_freeze, ident.vehicle))
    ref = estimate_forces(df, truth, config)
    frame = est.to_frame(index=df.index)
    row = {"noise": noise, "seed": int(seed),
           **{f"{p}_err": float(errors.get(p, 0.0)) for p in ("m", "iz", "lf")},
           "t_update": float(ident.t_freeze) if updated else float("nan")}
    kept = {"m": "mass", "iz": "Iz", "lf": "Lf"}
    fits = {"m": (ident.m, truth.m), "iz": (ident.iz, truth.iz), "lf": (ident.lf, truth.lf)}
    for p, (fit, true) in fits.items():
        row[f"{p}_id"] = 100.0 * (fit / true - 1.0)
        row[f"{p}_accepted"] = not any(n.startswith(kept[p]) for n in ident.notes)
    whole = _scores(df, frame, None)
    after = _scores(df, frame, ident.t_freeze) if updated else {"fy_axle": np.nan, "fx": np.nan}
    true = _scores(df, ref.to_frame(index=df.index), None)
    for kind in ("fy_axle", "fx"):
        row[f"{kind}_all"] = whole[kind]
        row[f"{kind}_after"] = after[kind]
        row[f"{kind}_true"] = true[kind]
    row["notes"] = " | ".join(ident.notes)
    return row


def drive_cycle_study(n: int = 20, noises=("none", "production"), seed: int = 16,
                      vehicle: str = "sedan") -> pd.DataFrame:
    """``n`` cases per sensor profile: belief errors uniform within :data:`ERRORS`, seeds drawn.

    Parameters
    ----------
    n : int
        Cases per profile.
    noises : sequence of str
        Sensor profiles.
    seed : int
        Seed of the draws (belief errors and noise seeds; the same draws for every profile).
    vehicle : str
        The truth's vehicle.

    Returns
    -------
    pandas.DataFrame
        One :func:`drive_cycle_case` row per case.
    """
    rng = np.random.default_rng(seed)
    draws = [({p: float(rng.uniform(-h, h)) for p, h in ERRORS.items()},
              int(rng.integers(0, 1_000_000))) for _ in range(n)]
    return pd.DataFrame([drive_cycle_case(noise, s, e, vehicle) for noise in noises
                         for e, s in draws])


def summary(table: pd.DataFrame, fy_target: float = 5.0) -> pd.DataFrame:
    """Per profile: cases, updated share, accepted wrong, and the axle-Fy e_max shares.

    Parameters
    ----------
    table : pandas.DataFrame
        A :func:`drive_cycle_study` table.
    fy_target : float [%]
        The axle-Fy e_max bound of the shares.

    Returns
    -------
    pandas.DataFrame
        Index noise; ``cases``; ``updated`` (share with an update); per parameter
        ``<p>_accepted`` (share) and ``<p>_wrong`` (accepted beyond :data:`TOLERANCE`,
        twice it for sensor noise: count); ``fy_all_ok``, ``fy_after_ok``, ``fy_true_ok``
        (share of cases with axle-Fy e_max <= fy_target over the whole log, from the update
        on (no update: the whole log), with the true parameters).
    """
    rows = {}
    for noise, g in table.groupby("noise"):
        k = 1.0 if noise == "none" else 2.0
        row = {"cases": len(g), "updated": float(g["t_update"].notna().mean())}
        for p, tol in TOLERANCE.items():
            row[f"{p}_accepted"] = float(g[f"{p}_accepted"].mean())
            row[f"{p}_wrong"] = int((g[f"{p}_accepted"] & (g[f"{p}_id"].abs() > k * tol)).sum())
        after = g["fy_axle_after"].where(g["t_update"].notna(), g["fy_axle_all"])
        row["fy_all_ok"] = float((g["fy_axle_all"] <= fy_target).mean())
        row["fy_after_ok"] = float((after <= fy_target).mean())
        row["fy_true_ok"] = float((g["fy_axle_true"] <= fy_target).mean())
        rows[noise] = row
    return pd.DataFrame.from_dict(rows, orient="index")
