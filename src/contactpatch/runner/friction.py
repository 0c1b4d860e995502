"""``contactpatch estimate --what friction``: the friction-peak estimator on a log table.

Built only on the public faces of :mod:`contactpatch.estimators.friction_peak` and
:mod:`contactpatch.estimators.speed` (the estimated speed, unless an earlier family of the same
run already gave it).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS
from contactpatch.errors import InputError
from contactpatch.estimators.friction_peak import config_for_log, estimate_friction_peak
from contactpatch.estimators.speed import config_for_log as speed_config_for_log
from contactpatch.estimators.speed import estimate_speed
from contactpatch.runner import compensations_on

if TYPE_CHECKING:
    from contactpatch.runner import EstimateOptions


def speed_for_friction(df: pd.DataFrame, meta: dict, options: EstimateOptions) -> np.ndarray:
    """Vehicle speed for the friction samples, from ``options.speed_source``.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table.
    meta : dict
        The log's metadata.
    options : EstimateOptions
        ``speed_source``: "estimated" (``est_vx`` of an earlier family in ``previous``, else the
        speed estimator), "measured" (the ``vx_ref`` channel) or "true" (bench truth
        ``true_vx``, for scoring only); ``vehicle`` for the speed estimator.

    Returns
    -------
    numpy.ndarray, shape (n,) [m/s]
        Vehicle speed, ISO 8855 x.

    Raises
    ------
    InputError
        The chosen source's channel is missing.
    """
    src = getattr(options, "speed_source", "estimated")
    if src == "measured":
        if "vx_ref" not in df:
            raise InputError("--speed-source measured needs a 'vx_ref' channel", channel="vx_ref")
        return df["vx_ref"].to_numpy(float)
    if src == "true":
        if "true_vx" not in df:
            raise InputError("--speed-source true needs bench truth 'true_vx'", channel="true_vx")
        return df["true_vx"].to_numpy(float)
    return _estimated_speed(df, meta, options)[0]


def _estimated_speed(df: pd.DataFrame, meta: dict, options: EstimateOptions):
    """The estimated speed [m/s] and the speed guard's wheel-speed codes (n, 4) or None."""
    prev = getattr(options, "previous", None)
    if prev is not None and "est_vx" in prev:
        cols = [f"qual_omega_{w}" for w in WHEELS]
        q = prev[cols].to_numpy() if all(c in prev for c in cols) else None
        return np.asarray(prev["est_vx"], dtype=float), q
    # the speed estimator's tuning for the log's sensors (production: its ABS mode)
    sp = estimate_speed(df, options.vehicle, speed_config_for_log(
        meta, options.vehicle, compensations_on(meta, options)))
    return sp.vx, sp.qual


def run(df: pd.DataFrame, meta: dict, options: EstimateOptions) -> pd.DataFrame:
    """The friction-peak estimator's est_ columns for one log.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table (contract channels, SI units).
    meta : dict
        The log's metadata (its sensor chain sets the torque filter, ``config_for_log``).
    options : EstimateOptions
        ``vehicle``, ``speed_source`` and ``previous`` (see :func:`speed_for_friction`).

    Returns
    -------
    pandas.DataFrame
        ``est_slip_peak_<w>``, ``est_mu_peak_<w>`` [-] with ``_sd`` and
        ``est_friction_valid_<w>``, one row per row of ``df``.
    """
    # the speed guard's rejected wheel-speed samples never feed the friction fit
    if getattr(options, "speed_source", "estimated") in ("estimated", None):
        v, q = _estimated_speed(df, meta, options)
    else:
        v, q = speed_for_friction(df, meta, options), None
    config = config_for_log(meta)
    on = compensations_on(meta, options)
    if on != config.samples.compensate_attitude:
        samples = dataclasses.replace(config.samples, compensate_attitude=on, learn_offsets=on)
        config = dataclasses.replace(config, samples=samples)
    return estimate_friction_peak(df, options.vehicle, config, speed=v,
                                  omega_qual=q).to_frame()
