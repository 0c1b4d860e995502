"""Run estimator families over one log table, in order: the plumbing of ``contactpatch estimate``.

The runner sits above :mod:`contactpatch.estimators`: each family has one adapter module here,
``contactpatch.runner.<family>``, whose ``run(df, meta, options) -> DataFrame`` is built only on
that family's public API and returns the family's ``est_*`` columns on the input's rows
(docs/contract.md, "Log table contract"). The adapters are imported when first used, so
that a family costs nothing until it runs.

Families run in the order of :data:`WHAT`; each sees the ``est_*`` columns of the families before
it in :attr:`EstimateOptions.previous` (the speed estimate before the friction peak).
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass, field

import pandas as pd

from contactpatch.errors import InputError
from contactpatch.vehicle.params import VehicleParams

__all__ = ["WHAT", "MODULES", "EstimateOptions", "run_estimators", "parse_what",
           "compensations_on"]

WHAT: tuple[str, ...] = ("forces", "speed", "friction")
"""The estimator families of ``contactpatch estimate --what``, in the order they run."""

MODULES: dict[str, str] = {
    "forces": "contactpatch.runner.forces",
    "speed": "contactpatch.runner.speed",
    "friction": "contactpatch.runner.friction",
}
"""The adapter module of each family (imported lazily by :func:`run_estimators`)."""

MIN_DURATION_S: dict[str, float] = {"forces": 0.5, "speed": 0.2, "friction": 0.5}
"""The shortest log each family estimates from [s]: forces, the 0.2 s settling time of the
metrics and the filters' start (the SVF and the RLS need ~0.3 s more); speed, a few time
constants of its wheel-acceleration and ax filters; friction, one braking event of at least
the identification's n_init samples at 200 Hz plus the filter's settling. A shorter log is
refused, never estimated without a word."""


@dataclass(frozen=True)
class EstimateOptions:
    """What ``contactpatch estimate`` passes to each family's ``run(df, meta, options)``.

    Parameters
    ----------
    vehicle : VehicleParams
        The parameters the estimators believe (already perturbed by ``param_error``).
    param_error : dict of str to float [-]
        Scale factors applied to the believed parameters, e.g. ``{"m": 1.10, "iz": 1.07,
        "lf": 1.07}``; kept for the record.
    identify_params : bool
        Identify m, Iz and Lf online in the first seconds of the log (forces family).
    speed_source : str
        Where the friction-peak estimator takes the vehicle speed from: ``"estimated"`` (the
        speed estimator), ``"measured"`` (the ``vx_ref`` channel) or ``"true"`` (bench truth
        ``true_vx``, for scoring only).
    previous : pandas.DataFrame or None
        The ``est_*`` columns already computed by earlier families of the same run, so that a
        family can reuse them (None for the first family).
    compensate : bool or None
        The ESC's compensations in the estimators' conditioning (roll/pitch of the
        accelerometers, learnt offsets; docs/sensors.md): None (default) switches them on for a
        production-profile log (metadata ``noise`` "production" or "profile:NAME") and off
        for `none`/`paper` logs; True or False forces them on or off.
    force_method : str
        The force estimator's method (``ForceConfig.method``).
    param_sd : dict of str to float [-], or None
        Relative sds of the believed parameters for the forces' ``_sd`` (None: defaults).
    """

    vehicle: VehicleParams
    param_error: dict[str, float] = field(default_factory=dict)
    identify_params: bool = False
    speed_source: str = "estimated"
    previous: object = None
    compensate: bool | None = None
    force_method: str = "vef"
    param_sd: dict | None = None


def compensations_on(meta: dict, options: EstimateOptions) -> bool:
    """Whether the families switch the ESC's compensations on for this log.

    Parameters
    ----------
    meta : dict
        The log's metadata.
    options : EstimateOptions
        Its ``compensate`` (None: decided by the metadata).

    Returns
    -------
    bool
        ``options.compensate`` if set, else whether ``meta`` says the sensors are a production
        profile.
    """
    flag = getattr(options, "compensate", None)
    if flag is not None:
        return bool(flag)
    from contactpatch.estimators.forces import production_log

    return production_log(meta)


def run_estimators(df: pd.DataFrame, meta: dict, what: list[str],
                   options: EstimateOptions) -> pd.DataFrame:
    """The log with the ``est_*`` columns of the families in ``what`` added.

    Parameters
    ----------
    df : pandas.DataFrame
        Log table (docs/contract.md contract: ``t`` [s] and the sensor channels); not modified.
    meta : dict
        The log's metadata (sample rate, vehicle record, sensor settings ...).
    what : list of str
        Families to run, a subset of :data:`WHAT`; they run in :data:`WHAT`'s order whatever
        the order given.
    options : EstimateOptions
        Believed vehicle and estimator switches; ``previous`` is filled in by this function.

    Returns
    -------
    pandas.DataFrame
        A copy of ``df`` with the families' ``est_*`` columns; its ``attrs`` carry what the
        families report beside their columns (e.g. ``attrs["identification"]`` of the forces
        family).

    Raises
    ------
    InputError
        From a family, for a missing or invalid channel of the user's log.
    """
    _check_length(df, what)
    result = df.copy()
    for family in WHAT:
        if family not in what:
            continue
        module = importlib.import_module(MODULES[family])
        est = module.run(result, meta, _with_previous(options, result))
        for col in est.columns:
            result[col] = est[col].to_numpy()
        result.attrs.update(est.attrs)
    return result


def _check_length(df: pd.DataFrame, what: list[str]) -> None:
    if "t" not in df.columns:
        return      # the family names the missing time channel itself
    t = pd.to_numeric(df["t"], errors="coerce").to_numpy()
    span = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    for family in WHAT:
        need = MIN_DURATION_S[family]
        if family in what and not span >= need:
            raise InputError(f"the log spans {span:.3g} s ({len(df)} rows); the {family} "
                             f"estimator needs at least {need:g} s", channel="t")


def _with_previous(options: EstimateOptions, result: pd.DataFrame) -> EstimateOptions:
    est_cols = [c for c in result.columns if c.startswith("est_")]
    return dataclasses.replace(options, previous=result[est_cols] if est_cols else None)


def parse_what(spec: str) -> list[str]:
    """The families named by a ``--what`` option.

    Parameters
    ----------
    spec : str
        Comma-separated family names, e.g. ``"forces,speed"``.

    Returns
    -------
    list of str
        The names in the order given, blanks dropped.

    Raises
    ------
    InputError
        For an unknown family or an empty list (channel ``what``).
    """
    items = [s.strip() for s in spec.split(",") if s.strip()]
    bad = [s for s in items if s not in WHAT]
    if bad or not items:
        raise InputError(f"--what: unknown '{','.join(bad)}'; choose from {', '.join(WHAT)}",
                         channel="what")
    return items
