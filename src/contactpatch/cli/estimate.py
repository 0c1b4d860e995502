"""``contactpatch estimate`` and ``contactpatch evaluate``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from contactpatch.cli._common import err, out
from contactpatch.errors import InputError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["COMMANDS", "load_input", "render"]


def load_input(path: Path, channel_map: Path | None = None,
               rate_hz: float | None = None) -> tuple[pd.DataFrame, dict]:
    """A log read by suffix through the loader (:func:`contactpatch.io.loaders.load_log`).

    Parameters
    ----------
    path : pathlib.Path
        The log.
    channel_map : pathlib.Path or None
        Channel-map TOML.
    rate_hz : float or None [Hz]
        Resample to this rate when given.

    Returns
    -------
    tuple of (pandas.DataFrame, dict)
        The table and its metadata.
    """
    from contactpatch.io.loaders import load_log

    return load_log(path, channel_map=channel_map, rate_hz=rate_hz)


def render(tables: list, wide: bool = True) -> int:
    """Print metric tables with rich (numbers to 4 significant digits, notes underneath).

    Parameters
    ----------
    tables : list of MetricTable
        The tables.
    wide : bool
        Every column, or the compact table (:mod:`contactpatch.cli._tables`).

    Returns
    -------
    int
        Number of columns left out.
    """
    from contactpatch.cli import _tables

    return _tables.render(tables, out, wide=wide)


def _estimate_cmd(
    file: str = typer.Argument(..., help="Input log (.parquet, .csv, .mf4, ...), or with "
                               "--out-dir a glob pattern of many logs ('logs/*.mf4')."),
    out_file: Path = typer.Option(None, "--out", help="Output Parquet estimate table."),
    out_dir: Path = typer.Option(None, "--out-dir", help="Many logs: one estimate table per "
                                 "log in this folder, on the campaign engine (resumable)."),
    workers: int = typer.Option(None, "--workers", help="With --out-dir: local Dask workers "
                                "(default one per core; 0 runs in this process)."),
    what: str = typer.Option("forces", help="Comma list of: forces, speed, friction."),
    vehicle: str = typer.Option(None, help="Vehicle TOML or built-in name (sedan, suv)."),
    param_error: str = typer.Option(
        "", help="Perturb the parameters the estimator believes, e.g. m=+10%,Iz=+7%,Lf=+7%."),
    identify_params: bool = typer.Option(False, help="Identify m, Iz, Lf online first."),
    method: str = typer.Option("vef", "--method", help="Force estimator: vef (default), "
                               "kf (Kalman filter with brake-gain and ax-offset states), "
                               "fixed, ls, vef-freeze."),
    param_sd: str = typer.Option(
        "", "--param-sd", help="Relative sds of the believed parameters for the force sds, "
        "e.g. m=5%,iz=3.5%,lf=3.5%,rw=1%,brake_gain=10%,drive_gain=2.5% (the bench "
        "defaults; production logs add acc_scale=1%,ay_offset=0.15 [m/s^2]); unnamed keys "
        "keep their defaults; 'none' for the noise-driven sd only."),
    speed_source: str = typer.Option(
        "estimated", help="Speed for the friction estimator: estimated, measured, true."),
    channel_map: Path = typer.Option(None, help="Channel-map TOML for a user's log."),
    force: bool = typer.Option(False, help="Overwrite an existing output."),
    rate: float = typer.Option(
        None, "--rate", help="Resample the log to this rate [Hz] first (linear; flags and "
        "'previous' channels held), overriding the channel map's [resample] rate_hz."),
) -> None:
    """Estimate tyre forces, vehicle speed and friction peak from a log."""
    from contactpatch.io.atomic import check_writable
    from contactpatch.io.table import write_table
    from contactpatch.runner import EstimateOptions, parse_what, run_estimators
    from contactpatch.vehicle.params import load_vehicle, parse_param_error

    families = parse_what(what)
    if (out_file is None) == (out_dir is None):
        raise InputError("give --out FILE (one log) or --out-dir DIR (many logs)")
    psd = parse_param_sd(param_sd)
    if method not in ("vef", "kf", "fixed", "ls", "vef-freeze"):
        raise InputError(f"--method {method}: choose vef, kf, fixed, ls, vef-freeze",
                         channel="method")
    if out_dir is not None:
        if psd is not None or method != "vef":
            raise InputError("--method and --param-sd apply to one log (--out)",
                             channel="param-sd")
        _estimate_many(file, out_dir, families, vehicle, channel_map, param_error,
                       identify_params, speed_source, rate, workers, force)
        return
    file = Path(file)
    check_writable(out_file, force, inputs=(file, channel_map), suffixes=(".parquet",))
    if speed_source not in ("estimated", "measured", "true"):
        raise InputError("--speed-source: choose estimated, measured or true",
                         channel="speed-source")
    if rate is not None and not 0 < rate < float("inf"):
        raise InputError(f"--rate must be a positive number of Hz, got {rate:g}",
                         channel="rate")
    df, meta = load_input(file, channel_map, rate)
    _check_capabilities(df, families, file)
    perr = parse_param_error(param_error)
    params = load_vehicle(vehicle).perturbed(**perr)
    options = EstimateOptions(vehicle=params, param_error=perr,
                              identify_params=identify_params, speed_source=speed_source,
                              force_method=method, param_sd=psd)
    try:
        result = run_estimators(df, meta, families, options)
    except InputError as exc:
        if exc.file is not None:
            raise
        # an estimator does not know the file: name it here
        raise InputError(exc.detail, file=file, line=exc.line, channel=exc.channel) from None
    meta = dict(meta)
    meta["estimate"] = {"what": families, "param_error": perr,
                        "identify_params": identify_params, "speed_source": speed_source,
                        "vehicle_believed": params.to_dict(), "input": str(file)}
    if method != "vef" or psd is not None:  # recorded when not the defaults
        meta["estimate"].update(force_method=method, param_sd=psd)
    ident = result.attrs.get("identification")
    if ident is not None:
        meta["estimate"]["identification"] = ident
        for note in ident["notes"]:
            err.print(f"identification: {note}", markup=False, soft_wrap=True)
    write_table(out_file, result, meta, force=force)
    out.print(f"wrote {out_file} ({len(result)} rows)")


ABSOLUTE_PARAM_SD = {"ay_offset": "m/s^2"}
"""``--param-sd`` keys given in a unit, not relative (no % allowed)."""


def parse_param_sd(text: str) -> dict | None:
    """``--param-sd``: ``m=5%,iz=3.5%`` -> ``{"m": 0.05, "iz": 0.035}`` (over the defaults).

    Parameters
    ----------
    text : str
        Comma list of ``KEY=VALUE%`` for the relative keys (a bare fraction <= 1 is also read,
        ``m=0.05``); ``ay_offset=VALUE`` in m/s^2 (no %). "" for the defaults, "none" for no
        parameter term.

    Returns
    -------
    dict of str to float [-, ay_offset m/s^2], or None
        The keys given (the runner puts them over the log's defaults); "none": every key 0;
        None for "".

    Raises
    ------
    InputError
        Naming the option for an unknown or repeated key, a value that is not a finite number
        >= 0, a bare relative value > 1 (``m=5`` is 500 %: write ``m=5%``), or a % on
        ``ay_offset``.
    """
    from contactpatch.estimators.forces import PARAM_SD

    text = text.strip()
    if not text:
        return None
    if text.lower() == "none":
        return dict.fromkeys(PARAM_SD, 0.0)
    out = {}

    def bad(item, why):
        return InputError(f"--param-sd '{item}': {why} (expected KEY=VALUE% with KEY one of "
                          f"{', '.join(PARAM_SD)}, VALUE a finite number >= 0; ay_offset in "
                          "m/s^2 without %)", channel="param-sd")

    for item in text.split(","):
        key, sep, val = item.partition("=")
        key = key.strip().lower()
        val = val.strip()
        if not sep or key not in PARAM_SD:
            raise bad(item, f"unknown key '{key}'" if sep else "no '='")
        if key in out:
            raise bad(item, f"'{key}' given twice")
        pct = val.endswith("%")
        try:
            x = float(val[:-1] if pct else val)
        except ValueError:
            raise bad(item, f"'{val}' is not a number") from None
        if not (math.isfinite(x) and x >= 0.0):
            raise bad(item, f"'{val}' is not a finite number >= 0")
        if key in ABSOLUTE_PARAM_SD:
            if pct:
                raise bad(item, f"{key} is in {ABSOLUTE_PARAM_SD[key]}, not relative: no %")
        elif pct:
            x *= 0.01
        elif x > 1.0:
            raise bad(item, f"a bare {x:g} is {x:.0%}: write {key}={val}% for {val} %")
        out[key] = x
    return out


def _check_capabilities(df, families: list[str], file: Path) -> None:
    """One message naming what the log can and cannot feed, before any estimator runs (a J1939
    truck log has a vehicle speed but no wheel speeds: no family can run on it)."""
    from contactpatch.cli.convert import capabilities

    caps = capabilities(df.columns)
    blocked = {f: caps[f] for f in families if caps.get(f)}
    if not blocked:
        return
    can = [f for f, miss in caps.items() if not miss]
    needs = "; ".join(f"{f} needs {', '.join(m[:4])}" + (f" and {len(m) - 4} more" if len(m) > 4
                                                          else "")
                      for f, m in blocked.items())
    have = [c for c in df.columns if c != "t"]
    can_text = ("--what " + ",".join(can)) if can else (
        "nothing: every estimator needs the four wheel speeds omega_fl, omega_fr, omega_rl, "
        "omega_rr")
    raise InputError(f"cannot estimate {', '.join(blocked)} from this log ({needs}); it can "
                     f"estimate {can_text}. Its channels: {', '.join(have[:10])}"
                     f"{' ...' if len(have) > 10 else ''} (`contactpatch convert` writes them "
                     "as a table)", file=file)


def _estimate_many(pattern, out_dir, families, vehicle, channel_map, param_error,
                   identify_params, speed_source, rate, workers, force) -> None:
    """``estimate 'logs/*.mf4' --out-dir DIR``: every log through the campaign engine."""
    from contactpatch.campaign.logs import run_logs

    summary = run_logs(pattern, out_dir, what=families, vehicle=vehicle,
                       channel_map=channel_map, param_error=param_error,
                       identify_params=identify_params, speed_source=speed_source,
                       rate_hz=rate, workers=workers, force=force,
                       notify=lambda msg: err.print(msg, markup=False, soft_wrap=True))
    out.print(f"{summary.ran} log(s) estimated ({summary.failed} failed), "
              f"{summary.skipped} already there, in {summary.out_dir}", markup=False)
    for row in summary.rows:
        if row.get("status") == "failed":
            err.print(f"failed: {row['input']}: {row['error_type']}: {row['error_message']}",
                      markup=False, soft_wrap=True)
    if summary.failed:
        raise typer.Exit(1)


def _evaluate_cmd(
    file: Path = typer.Argument(..., help="Estimate table with est_ and true_ columns."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of tables."),
    wide: bool = typer.Option(False, "--wide", help="Print every column (default: the "
                              "headline numbers, within 100 columns)."),
) -> None:
    """Metrics of the estimates against the true_ columns."""
    from contactpatch.io.table import read_table
    from contactpatch.studies.scoring import score_log

    df, meta = read_table(file)
    if not any(str(c).startswith("est_") for c in df.columns):
        raise InputError("no est_ columns: run contactpatch estimate first, e.g. `contactpatch "
                         f"estimate {file} --out estimates.parquet --what forces,speed,friction`",
                         file=file)
    tables = score_log(df, meta)
    if not tables:
        raise InputError("nothing to evaluate: no est_ columns with matching true_ columns",
                         file=file)
    if as_json:
        out.print_json(json.dumps([t.to_dict() for t in tables], default=float))
    else:
        hidden = render(tables, wide=wide)
        if hidden:
            out.print(f"{hidden} more column(s): --wide prints them, --json as data")


COMMANDS = {"estimate": _estimate_cmd, "evaluate": _evaluate_cmd}
"""The top-level commands of this module, registered by :mod:`contactpatch.cli`."""
