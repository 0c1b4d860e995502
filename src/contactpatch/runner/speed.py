"""``contactpatch estimate --what speed``: the speed estimator on a log table.

Built only on the public face of :mod:`contactpatch.estimators.speed`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pandas as pd

from contactpatch.estimators.speed import config_for_log, estimate_speed
from contactpatch.runner import compensations_on

if TYPE_CHECKING:
    from contactpatch.runner import EstimateOptions


def run(df: pd.DataFrame, meta: dict, options: EstimateOptions) -> pd.DataFrame:
    """Vehicle speed and wheel slips of one log, as est_ columns.

    Parameters
    ----------
    df : pandas.DataFrame
        The log: ``t``, the wheel speeds and, where present, ax, yaw rate, steer, torques.
    meta : dict
        Its metadata: on a production-profile log (``noise`` "production" or
        "profile:NAME") the production tuning of
        :func:`~contactpatch.estimators.speed.config_for_log` (the pitch compensation of ax
        and the ABS mode, docs/speed_abs.md), else the defaults.
    options : EstimateOptions
        Its ``vehicle`` is the vehicle the filter believes.

    Returns
    -------
    pandas.DataFrame
        ``est_vx``, ``est_vx_sd`` [m/s], ``est_kappa_<w>``, ``est_kappa_<w>_sd`` [-],
        ``est_speed_valid`` (1/0), ``qual_omega_<w>`` (codes), one row per row of ``df``;
        its ``attrs["quality"]`` lists, per wheel-speed channel with a rejected sample, the
        counts by reason (what ``estimate`` prints on stderr).
    """
    config = config_for_log(meta, options.vehicle, compensations_on(meta, options))
    est = estimate_speed(df, options.vehicle, config).to_frame()
    notes = quality_notes(est)
    if notes:
        est.attrs["quality"] = notes
    return est


QUAL_REASONS = {1: "missing", 2: "beyond v_wheel_max", 3: "backwards while driving forwards",
                4: "a jump faster than a_wheel_max"}
"""The ``qual_omega_<w>`` codes other than 0 (used), as ``estimate`` names them."""


def quality_notes(est: pd.DataFrame) -> list[str]:
    """One line per wheel-speed channel whose samples were not all used.

    Parameters
    ----------
    est : pandas.DataFrame
        The speed family's columns (``qual_omega_<w>``).

    Returns
    -------
    list of str
        E.g. ``"omega_fl: 3380 of 4205 samples not used (3380 backwards while driving
        forwards)"``; empty when every sample was used.
    """
    notes = []
    for col in [c for c in est.columns if c.startswith("qual_")]:
        codes = est[col].to_numpy()
        bad = codes != 0
        if not bad.any():
            continue
        counts = ", ".join(f"{int((codes == c).sum())} {why}" for c, why in QUAL_REASONS.items()
                           if (codes == c).any())
        notes.append(f"{col[len('qual_'):]}: {int(bad.sum())} of {codes.size} samples not "
                     f"used ({counts})")
    return notes
