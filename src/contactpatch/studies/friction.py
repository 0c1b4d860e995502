"""The friction-peak study: the estimator re-run on a log, scored in the format of [ST] 8.4/8.5.

A log with friction truth (``true_slip_peak_<w>``) is scored by re-running the friction-peak
identification on its sensor channels (cheap: milliseconds), so that both methods (RLS and
RML+ML) and both speed sources are scored from one file: the measured speed (``vx_ref``, or
bench truth ``true_vx`` when there is no ``vx_ref``) and the estimated one (``est_vx``, computed
by the speed estimator when the table lacks it). Each event is scored by
:func:`contactpatch.evaluate.friction.event_row`.

:func:`friction_study` runs the bench's straight braking on several surfaces and tabulates
them. The information bound on lambda* is :mod:`contactpatch.studies.friction_bound`.

[ST] S. M. Savaresi, M. Tanelli, *Active Braking Control Systems Design for Vehicles*,
Springer 2010, §8.3.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.estimators.friction_peak import (
    STATUS,
    FrictionPeakConfig,
    config_for_log,
    identify_log,
    min_event_samples,
)
from contactpatch.evaluate.friction import (
    METHOD_LABEL,
    applies,
    event_row,
    friction_metric_table,
    no_table,
    road_name,
)
from contactpatch.evaluate.tables import MetricTable
from contactpatch.studies.logs import vehicle_from_meta
from contactpatch.vehicle.params import VehicleParams

__all__ = ["speed_sources", "event_rows", "friction_table", "friction_tables", "friction_study",
           "SURFACES"]

SURFACES = ("asphalt_dry", "asphalt_wet", "cobblestone_dry", "snow")
"""The surfaces of the friction study (dry and off-road as in [ST], plus wet and snow)."""


def speed_sources(df: pd.DataFrame, meta: dict, vehicle: VehicleParams) -> dict[str, np.ndarray]:
    """The vehicle speeds the friction peak is scored with.

    Parameters
    ----------
    df : pandas.DataFrame
        Log or estimate table.
    meta : dict
        Its metadata (its sensor chain picks the speed estimator's tuning, ``config_for_log``).
    vehicle : VehicleParams
        The vehicle the speed estimator believes, when ``est_vx`` must be computed.

    Returns
    -------
    dict of str to numpy.ndarray, shape (n,) [m/s]
        ``"measured"``: ``vx_ref``, else ``true_vx`` (absent when the table has neither);
        ``"estimated"``: ``est_vx``, else the speed estimator's, ISO 8855 x, positive forward.
    """
    out = {}
    if "vx_ref" in df:
        out["measured"] = df["vx_ref"].to_numpy(float)
    elif "true_vx" in df:
        out["measured"] = df["true_vx"].to_numpy(float)
    if "est_vx" in df:
        out["estimated"] = df["est_vx"].to_numpy(float)
    else:
        from contactpatch.estimators.speed import config_for_log as speed_config
        from contactpatch.estimators.speed import estimate_speed

        out["estimated"] = estimate_speed(df, vehicle, speed_config(meta, vehicle)).vx
    return out


def event_rows(df: pd.DataFrame, vehicle: VehicleParams, speed: np.ndarray, method: str,
               wheels: Sequence[str] = WHEELS,
               options: FrictionPeakConfig | None = None,
               omega_qual: np.ndarray | None = None) -> list[dict]:
    """One scored row per wheel (its first braking event with an estimate).

    Parameters
    ----------
    df : pandas.DataFrame
        Log with the sensor channels and the friction truth.
    vehicle : VehicleParams
        The vehicle the estimator believes.
    speed : numpy.ndarray, shape (n,) [m/s]
        Vehicle speed the friction samples use, ISO 8855 x, positive forward.
    method : str
        Identification method (``rls``, ``rml_ml``, ...).
    wheels : sequence of str
        Wheels to report.
    options : FrictionPeakConfig or None
        Estimator settings (default settings when None); ``method`` overrides its method.
    omega_qual : numpy.ndarray of int, shape (n, 4), optional [-]
        The speed guard's wheel-speed codes (``identify_log``: a rejected sample is missing).

    Returns
    -------
    list of dict
        ``wheel``, ``method`` and the cells of :func:`contactpatch.evaluate.friction.event_row`.
    """
    base = options or FrictionPeakConfig()
    opt = dataclasses.replace(base, method=method)
    res = identify_log(df, vehicle, speed, opt, omega_qual=omega_qual)
    ts = 1.0 / opt.samples.rate_hz
    rows = []
    done = set()
    for ev in res.events:
        w = WHEELS[ev.wheel]
        if ev.track is None or w in done or w not in wheels:
            continue
        done.add(w)
        tr = ev.track
        rows.append({"wheel": w, "method": METHOD_LABEL.get(method, method),
                     **event_row(df, w, res.samples.index[ev.start:ev.stop], tr.lam_star,
                                 tr.mu_star, tr.status, abs_sample=ev.abs_sample, end=ev.reason,
                                 ts=ts, abs_threshold=opt.abs_threshold, status_names=STATUS,
                                 lam_sd=tr.lam_star_sd, mu_sd=tr.mu_star_sd)})
    return rows


def friction_table(df: pd.DataFrame, meta: dict,
                   methods: Sequence[str] = ("oe", "rls", "rml_ml"),
                   wheels: Sequence[str] = WHEELS, label: str | None = None,
                   options: FrictionPeakConfig | None = None) -> pd.DataFrame:
    """Rows of Tables 8.4/8.5 for one log: every speed source x method x wheel.

    Parameters
    ----------
    df : pandas.DataFrame
        Log with the sensor channels and the friction truth.
    meta : dict
        Its metadata (vehicle record, road, sensor settings).
    methods : sequence of str
        Identification methods.
    wheels : sequence of str
        Wheels to report.
    label : str or None
        Column ``run`` (default: the log's road).
    options : FrictionPeakConfig or None
        Estimator settings (default: the log's,
        :func:`~contactpatch.estimators.friction_peak.config_for_log`).

    Returns
    -------
    pandas.DataFrame
        Columns ``run``, ``v`` (speed source) and those of :func:`event_rows`.
    """
    vp = vehicle_from_meta(meta)
    options = options or config_for_log(meta)
    rows = []
    q = None
    if "est_vx" not in df and not all(f"qual_omega_{w}" in df for w in WHEELS):
        # the speed guard's rejected wheel-speed samples never feed the friction fit (a log
        # with qual_omega_<w> columns passes them itself)
        from contactpatch.estimators.speed import config_for_log as speed_config
        from contactpatch.estimators.speed import estimate_speed

        q = estimate_speed(df, vp, speed_config(meta, vp)).qual
    for src, speed in speed_sources(df, meta, vp).items():
        for m in methods:
            for r in event_rows(df, vp, speed, m, wheels, options, omega_qual=q):
                rows.append({"run": label or road_name(meta), "v": src, **r})
    return pd.DataFrame(rows)


def friction_tables(df: pd.DataFrame, meta: dict) -> list[MetricTable]:
    """The friction metric table of a braking log.

    Parameters
    ----------
    df : pandas.DataFrame
        Log or estimate table.
    meta : dict
        Its metadata.

    Returns
    -------
    list of MetricTable
        One table (kind ``"friction"``; an empty one that says why when no event could be
        scored), or [] when the table has no friction truth or lacks the sensor channels.
    """
    if not applies(df):
        return []
    data = friction_table(df, meta)
    if data.empty:
        return [no_table(_why_no_table(df, meta))]
    return [friction_metric_table(data)]


def _why_no_table(df: pd.DataFrame, meta: dict) -> str:
    """One line: why a log with friction truth gives no friction table."""
    opt = config_for_log(meta)
    col = "vx_ref" if "vx_ref" in df else "true_vx"
    if col not in df:
        return "no friction table: the log has no measured speed (vx_ref or true_vx)."
    res = identify_log(df, vehicle_from_meta(meta), df[col].to_numpy(float), opt)
    if not res.events:
        return "no friction table: no braking event was detected on any wheel."
    longest = max(e.n for e in res.events)
    return (f"no friction table: every braking event is too short to estimate "
            f"({len(res.events)} event(s), longest {longest} samples < "
            f"{min_event_samples(opt)} = max(min_samples, n_init + 1) at "
            f"{opt.samples.rate_hz:g} Hz); the estimates are flagged "
            "empty (est_friction_valid 0, value 0, sd 1).")


def friction_study(surfaces: Sequence[str] = SURFACES, noise: str = "none", seed: int = 0,
                   tyre_model: str = "burckhardt", methods: Sequence[str] = ("rls", "rml_ml"),
                   wheels: Sequence[str] = ("fl",), speed_kph: float | None = None,
                   progress: Callable[[int, int], None] | None = None) -> MetricTable:
    """Simulate ``straight-braking`` on each surface and tabulate Tables 8.4/8.5.

    Parameters
    ----------
    surfaces : sequence of str
        Road names (:func:`contactpatch.tyre.friction.surface`).
    noise : str
        Sensor noise of the bench runs, ``"none"`` or ``"paper"``.
    seed : int
        Seed of the sensor noise.
    tyre_model : str
        Bench tyre: ``"burckhardt"`` (lambda* exact) or ``"mf"``.
    methods : sequence of str
        Identification methods.
    wheels : sequence of str
        Wheels to report.
    speed_kph : float or None [km/h]
        Initial speed (the manoeuvre's default when None).
    progress : callable or None
        Called as ``progress(done, total)`` after each surface.

    Returns
    -------
    MetricTable
        Kind ``"friction"``, column ``run`` the surface.
    """
    from contactpatch.bench.simulate import simulate

    frames = []
    for i, road in enumerate(surfaces):
        sim = simulate("straight-braking", road=road, noise=noise, seed=seed,
                       tyre_model=tyre_model, speed_kph=speed_kph)
        frames.append(friction_table(sim.table, sim.meta, methods, wheels, label=road))
        if progress is not None:
            progress(i + 1, len(surfaces))
    data = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return friction_metric_table(
        data, title=f"Friction-peak study: straight braking, {tyre_model} tyre, noise {noise}, "
        f"seed {seed} (Tables 8.4/8.5 format)", notes=())
