"""Identification of m, Iz, Lf from a log of ordinary driving (docs/identification.md).

The steps D1-D3 of :mod:`contactpatch.estimators.parameters`, with their gates and acceptance
rules, run over everything logged so far instead of a 4 s window: at every checkpoint
``t_k = k * every`` [s] each fit takes all the gated samples of ``[0, t_k)`` (recursive least
squares without forgetting: the information ``sum phi phi^T / sigma^2`` of every gated sample
accumulates, whatever the manoeuvre), and the first checkpoint at which all three are
accepted updates the beliefs (they are frozen from then on, as after the preamble). The
signals are the causal conditioning of the whole log, so the fit at ``t_k`` uses nothing
logged after ``t_k``.

Over tens of seconds the residuals are dominated by smooth model error (tens of seconds of
correlation), so the sd of a fit is the Newey-West (HAC) sandwich of its residuals
(:func:`hac_covariance`), never below the fixed-sigma sd. The bound on Iz's sd is 4 % (2 sd
within the 8 % the drive cycle asks), m and Lf keep 2 %. Units SI; frames ISO 8855.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from contactpatch.estimators._conditioning import check_channels
from contactpatch.estimators._ident_filters import hac_covariance
from contactpatch.estimators.parameters import (
    IdentificationConfig,
    IdentifiedParameters,
    _identify_signals,
    _window,
    identify_parameters,
)
from contactpatch.vehicle.params import VehicleParams

__all__ = ["ONLINE_CONFIG", "OnlineIdentification", "hac_covariance", "identify_online",
           "identify_log", "PARAMS", "STABLE_SD", "torque_gain_sd",
           "TORQUE_GAIN_SD_DEFAULT"]

ONLINE_CONFIG = IdentificationConfig(window=math.inf, hac=True, gate_wheels=True,
                                     offsets_highpass=True, max_sd=0.02, max_sd_iz=0.04,
                                     ay_max_lateral=2.0)
"""The settings of :func:`identify_online`: the preamble's gates, sigmas and max_change, the
HAC sd, max_sd 2 % (m, Lf), max_sd_iz 4 % and the linear range |a_y| < 2 m/s^2
(docs/identification.md)."""

PARAMS = ("m", "iz", "lf")
"""The identified parameters, in the order of the history's columns."""


@dataclass(frozen=True)
class OnlineIdentification:
    """Result of :func:`identify_online`.

    Parameters
    ----------
    result : IdentifiedParameters
        What the log's force estimate believes from ``result.t_freeze`` on: the accepted
        values of the update checkpoint (the beliefs, and ``t_freeze`` after the log's end,
        when no checkpoint accepted all three); its ``notes`` say what was kept and why.
    t_update : float or None [s]
        Time of the update (None: no checkpoint accepted all three).
    history : pandas.DataFrame
        One row per checkpoint: ``t`` [s]; per parameter (``m`` [kg], ``iz`` [kg m^2], ``lf``
        [m]) the fit, ``<p>_sd``, ``<p>_fit_ok`` (the fit passed the rules of
        :mod:`~contactpatch.estimators.parameters`) and ``<p>_ok`` (passed them here and at the
        checkpoint before, within :data:`STABLE_SD` sds); ``samples_mass``,
        ``samples_lateral`` [-].
    """

    result: IdentifiedParameters
    t_update: float | None
    history: pd.DataFrame


def _prefix(s: dict, k: int, t_k: float) -> dict:
    """The conditioned signals of the first k samples (causal filters: the same as computing
    them on those samples alone)."""
    out = {key: (v[:k] if isinstance(v, np.ndarray) else v) for key, v in s.items()}
    out["t_freeze"] = float(t_k)
    return out


def _row(t_k: float, r: IdentifiedParameters, belief: VehicleParams) -> dict:
    row = {"t": t_k}
    fits = {"m": r.m, "iz": r.iz, "lf": r.lf}
    kept = {"m": "mass", "iz": "Iz", "lf": "Lf"}
    for name in PARAMS:
        ok = not any(n.startswith(kept[name]) for n in r.notes)
        row[name] = float(fits[name])
        row[f"{name}_sd"] = float(r.sd.get(name, math.inf))
        row[f"{name}_ok"] = bool(ok)
        row[f"{name}_fit_ok"] = bool(ok)
    row["samples_mass"] = int(r.samples.get("mass", 0))
    row["samples_lateral"] = int(r.samples.get("lateral", 0))
    return row


STABLE_SD = 2.0
"""A fit counts as accepted at a checkpoint only if it was accepted at the one before too and
moved by at most this many of its sds since (a fit of few independent events can pass the sd
rule by chance: measured on the drive cycle, an Lf 30 % low with an sd of 2 % at 30 s)."""


def _stable(rows: list) -> None:
    """Apply :data:`STABLE_SD` to the last row (``<p>_ok`` False, ``<p>_why`` set)."""
    row = rows[-1]
    prev = rows[-2] if len(rows) > 1 else None
    for p in PARAMS:
        if not row[f"{p}_ok"]:
            continue
        if prev is None or not prev[f"{p}_fit_ok"]:
            row[f"{p}_ok"] = False
        elif abs(row[p] - prev[p]) > STABLE_SD * row[f"{p}_sd"]:
            row[f"{p}_ok"] = False


def identify_online(df: pd.DataFrame, vehicle: VehicleParams,
                    config: IdentificationConfig | None = None,
                    every: float = 10.0) -> OnlineIdentification:
    """Identify m, Iz and Lf over a whole log, updating the beliefs when the information
    suffices (module docstring).

    Parameters
    ----------
    df : pandas.DataFrame
        Log table: ``t`` [s] and the force estimator's sensor channels (contract names, SI,
        ISO 8855).
    vehicle : VehicleParams
        The believed parameters (tracks, wheelbase, wheel radius and inertia, f_r and CdA are
        taken as known).
    config : IdentificationConfig, optional
        Gates, sigmas and acceptance rules (default :data:`ONLINE_CONFIG`); ``t0`` and
        ``window`` are not used.
    every : float [s]
        Time between checkpoints, > 0.

    Returns
    -------
    OnlineIdentification
        The values the estimate uses and from when, and the history per checkpoint.

    Raises
    ------
    InputError
        For a missing or non-numeric channel.
    """
    config = dataclasses.replace(config or ONLINE_CONFIG, t0=0.0, window=math.inf)
    check_channels(df)
    t = df["t"].to_numpy(dtype=float)
    s = _window(df, vehicle, config)
    rows = []
    update = None
    last = None
    checkpoints = list(np.arange(t[0] + every, t[-1], every)) + [t[-1] + s["dt"]]
    for t_k in checkpoints:
        k = int(np.searchsorted(t, t_k))
        r = _identify_signals(_prefix(s, k, t_k), vehicle, config)
        rows.append(_row(float(t_k), r, vehicle))
        last = r
        _stable(rows)
        if all(rows[-1][f"{p}_ok"] for p in PARAMS):
            update = r
            break
    history = pd.DataFrame(rows)
    if update is not None:
        note = (f"updated at t = {update.t_freeze:.1f} s: m sd {update.sd['m']:.0f} kg, "
                f"Iz sd {update.sd['iz']:.0f} kg m^2, Lf sd {update.sd['lf']:.3f} m")
        res = dataclasses.replace(update, notes=(*update.notes, note))
        return OnlineIdentification(res, float(update.t_freeze), history)
    unstable = [f"{label}: fit {rows[-1][p]:.4g} passed the rules at the last checkpoint but "
                f"not at the one before within {STABLE_SD:g} sd, believed value kept"
                for p, label in (("m", "mass"), ("iz", "Iz"), ("lf", "Lf"))
                if rows[-1][f"{p}_fit_ok"] and not rows[-1][f"{p}_ok"]]
    note = (f"not updated: not excited enough, no checkpoint of {len(rows)} (every {every:g} s) "
            "accepted m, Iz and Lf together; beliefs kept for this log")
    res = dataclasses.replace(last, t_freeze=float(t[-1] + s["dt"]), vehicle=vehicle,
                              notes=(*last.notes, *unstable, note))
    return OnlineIdentification(res, None, history)


TORQUE_GAIN_SD_DEFAULT = math.sqrt((10.0 ** 2 + 15.0 ** 2) / 3.0 + 3.0 ** 2) / 100.0
"""Relative sd [-] of the torque channels' gains for a log without a sensor profile (a real
car's log): the shipped production profile's brake-torque estimate (+-10 % pressure model,
+-15 % pad friction uniform, 3 % drift: 10.8 %), the larger of its drive (2.9 %) and brake
sds. A real ESC's torque signals are estimates; treating them as exact let the mass be accepted
4-6 % off on production drive cycles (docs/identification.md)."""

EXACT_TORQUE_NOISE = ("none", "paper")
"""Bench noise settings whose torque channels are the plant's exact torques (sd 0)."""


def torque_gain_sd(meta: dict) -> float:
    """Relative sd of the wheel-torque channels' gains from a log's sensor profile.

    Parameters
    ----------
    meta : dict
        Log metadata; its ``sensor_profile`` (a production-profile bench log) gives the drive
        torque's gain error (``[drive] gain_error_pct``) and the brake torque's (``[brakes]
        pressure_error_pct``, ``pad_friction_pct``, ``pad_drift_pct``), uniform draws of
        those half-widths (sd = half-width / sqrt 3) and a drift sd. Without a profile, a bench
        log whose ``noise`` is "none" or "paper" has exact torques (0); any other log (a real
        car's) gets :data:`TORQUE_GAIN_SD_DEFAULT`.

    Returns
    -------
    float [-]
        The larger of the drive and the brake gain sd (the mass fit uses both).
    """
    meta = meta if isinstance(meta, dict) else {}
    prof = meta.get("sensor_profile")
    if not isinstance(prof, dict):
        noise = str(meta.get("noise", "") or "")
        return 0.0 if noise in EXACT_TORQUE_NOISE else TORQUE_GAIN_SD_DEFAULT
    drive = prof.get("drive", {}) or {}
    brakes = prof.get("brakes", {}) or {}
    sd_drive = float(drive.get("gain_error_pct", 0.0)) / math.sqrt(3.0)
    sd_brake = math.sqrt((float(brakes.get("pressure_error_pct", 0.0)) ** 2
                          + float(brakes.get("pad_friction_pct", 0.0)) ** 2) / 3.0
                         + float(brakes.get("pad_drift_pct", 0.0)) ** 2)
    return max(sd_drive, sd_brake) / 100.0


def identify_log(df: pd.DataFrame, meta: dict, vehicle: VehicleParams,
                 compensate: bool = False) -> IdentifiedParameters:
    """m, Iz, Lf for a log: from its preamble if it has one, else from the whole drive.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table (``t`` [s], the force estimator's sensor channels; SI, ISO 8855).
    meta : dict
        Its metadata: a bench log whose ``settings["preamble"]`` is "identification" is
        identified over the preamble
        (:func:`~contactpatch.estimators.parameters.identify_parameters`), any other over the whole
        log with :func:`identify_online`.
    vehicle : VehicleParams
        The believed parameters.
    compensate : bool
        The ESC's compensations in the conditioning (``compensate_attitude`` and
        ``learn_offsets``).

    Returns
    -------
    IdentifiedParameters
        The values and ``t_freeze`` [s], the time they apply from (after the log's end when the
        online identification accepted no update); ``sd`` [kg, kg m^2, m] per fit.

    Raises
    ------
    InputError
        For a missing or non-numeric channel.
    """
    settings = meta.get("settings", {}) if isinstance(meta, dict) else {}
    if isinstance(settings, dict) and settings.get("preamble") == "identification":
        return identify_parameters(df, vehicle, IdentificationConfig(
            compensate_attitude=compensate, learn_offsets=compensate))
    # the learnt offsets are not used: D1 takes a constant a_x offset into F_res, D2 and D3
    # high-pass every term; on the drive cycle they were 0.4-0.7 m/s^2 off (docs)
    config = dataclasses.replace(ONLINE_CONFIG, compensate_attitude=compensate,
                                 torque_gain_sd=torque_gain_sd(meta))
    return identify_online(df, vehicle, config).result
