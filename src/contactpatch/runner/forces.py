"""The command line's face of the tyre-force estimator: est_ force columns for a log.

Built only on the public API of :mod:`contactpatch.estimators.forces` and
:mod:`contactpatch.estimators.parameters`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import pandas as pd

from contactpatch.estimators._ident_online import identify_log
from contactpatch.estimators.forces import (
    DEFAULT_CONFIG,
    KF_ROW_SD,
    PARAM_SD,
    PARAM_SD_IDENTIFIED,
    PARAM_SD_PRODUCTION,
    check_channels,
    estimate_forces,
)
from contactpatch.estimators.parameters import IdentifiedParameters
from contactpatch.runner import compensations_on

if TYPE_CHECKING:
    from contactpatch.runner import EstimateOptions


__all__ = ["run"]


def run(df: pd.DataFrame, meta: dict, options: EstimateOptions) -> pd.DataFrame:
    """Estimate the tyre forces of a log.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table (contract channels, SI, ISO 8855), uniformly sampled.
    meta : dict
        The log's metadata; ``source_file`` names the file in errors; on a production-profile
        log (``noise`` "production" or "profile:NAME") the ESC's compensations are on
        (``compensate_attitude``, ``learn_offsets``: docs/sensors.md), else off.
    options : contactpatch.runner.EstimateOptions
        ``vehicle``: the believed parameters; ``identify_params``: identify m, Iz, Lf online
        in the first seconds (:func:`~contactpatch.estimators.parameters.identify_parameters`)
        and use them from ``t_freeze`` on.

    Returns
    -------
    pandas.DataFrame
        The est_ force columns on df's rows (:meth:`ForceResult.to_frame`). With
        ``identify_params``, ``attrs["identification"]`` holds ``{"m": kg, "iz": kg m^2,
        "lf": m, "lr": m`` (the values used from ``t_freeze``; a step that was not excited
        keeps the believed value) ``, "t_freeze": s, "samples": {step: count}, "notes":
        [str, ...]}`` (the steps that kept the believed value, and why).

    Raises
    ------
    InputError
        For a missing or non-numeric channel, or a time column that is not uniform.
    """
    where = meta.get("source_file") if isinstance(meta, dict) else None
    check_channels(df, where)
    ident = None
    switch = None
    prod = compensations_on(meta, options)
    # the user's stated sds over the defaults of the log's sensor profile
    param_sd = {**(PARAM_SD_PRODUCTION if prod else PARAM_SD), **(options.param_sd or {})}
    if options.identify_params:
        ident = identify_log(df, meta, options.vehicle, prod)
        switch = (ident.t_freeze, ident.vehicle, _identified_sd(param_sd, ident,
                                                                options.vehicle))
    noise = str(meta.get("noise", "")) if isinstance(meta, dict) else ""
    kf_noise = noise if noise in KF_ROW_SD else ("production" if prod else "paper")
    config = dataclasses.replace(DEFAULT_CONFIG, method=options.force_method, param_sd=param_sd,
                                 compensate_attitude=prod, learn_offsets=prod,
                                 kf_noise=kf_noise,
                                 alarm_sensors="production" if prod else "bench")
    est = estimate_forces(df, options.vehicle, config, switch=switch)
    frame = est.to_frame(index=df.index)
    if ident is not None:
        frame.attrs["identification"] = _record(ident)
    return frame


def _identified_sd(param_sd: dict, ident: IdentifiedParameters, believed) -> dict:
    """The parameter sds from the switch on: an accepted (changed) m, Iz or Lf gets the
    identification's own relative sd (``ident.sd[key] / value``), capped at its acceptance
    bound (PARAM_SD_IDENTIFIED: an sd above it would not have been accepted) and never above
    the belief's sd; without a finite sd, the bound."""
    out = dict(param_sd)
    for key in ("m", "iz", "lf"):
        value = getattr(ident.vehicle, key)
        if value != getattr(believed, key):
            rel = float(ident.sd.get(key, math.inf)) / value
            rel = min(rel, PARAM_SD_IDENTIFIED[key]) if math.isfinite(rel) and rel >= 0.0 \
                else PARAM_SD_IDENTIFIED[key]
            out[key] = min(out.get(key, 0.0), rel)
    return out


def _record(ident: IdentifiedParameters) -> dict:
    """The identification as plain JSON-able values (the output metadata)."""
    v = ident.vehicle
    return {"m": float(v.m), "iz": float(v.iz), "lf": float(v.lf), "lr": float(v.lr),
            "t_freeze": float(ident.t_freeze),
            "samples": {str(k): int(n) for k, n in ident.samples.items()},
            "notes": list(ident.notes), "sd": {str(k): float(v) for k, v in ident.sd.items()}}
