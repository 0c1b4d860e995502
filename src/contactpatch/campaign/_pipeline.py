"""The campaign's one door to the rest of the package: bench, estimators, evaluate.

Every other module of :mod:`contactpatch.campaign` reaches the bench, the estimators and the
metrics through the functions here, so that a rename elsewhere is mended in one file. A case
runs the same steps, with the same arguments, as the command line::

    contactpatch simulate ... --out sim.parquet
    contactpatch estimate sim.parquet --out est.parquet ...
    contactpatch evaluate est.parquet --json

(``smart-tyre simulate | calibrate | estimate`` for the smart tyre), without writing the files:
the metadata takes the JSON round trip the Parquet writer gives it, so that the numbers are
the ones the commands print (tests/campaign/test_reproduce.py compares them).
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
from pathlib import Path

import pandas as pd

from contactpatch.bench.manoeuvres import MANOEUVRES, SPEED_MAX_KPH
from contactpatch.bench.road import load_road
from contactpatch.bench.simulate import RATE_MAX_HZ, RATE_MIN_HZ, simulate
from contactpatch.io.table import column_metadata, write_table
from contactpatch.tyre.friction import SURFACE_NAMES
from contactpatch.vehicle.params import (
    BUILTIN_VEHICLES,
    DATA_DIR,
    load_vehicle,
    parse_param_error,
)

try:  # the architecture refactor moves the CLI plumbing out of estimators/ into runner/
    from contactpatch.runner import EstimateOptions, run_estimators
except ImportError:  # before it lands
    from contactpatch.estimators import EstimateOptions
    from contactpatch.estimators.run import run_estimators

try:  # after the refactor ``contactpatch evaluate`` scores with the studies' score_log
    from contactpatch.studies.scoring import score_log as evaluate_table
except ImportError:  # before it lands
    from contactpatch.evaluate.summary import evaluate_table


__all__ = [
    "MANOEUVRES", "RATE_MAX_HZ", "RATE_MIN_HZ", "SPEED_MAX_KPH", "SURFACE_NAMES",
    "BUILTIN_VEHICLES", "DATA_DIR", "bench_case", "check_road", "check_vehicle",
    "smart_tyre_case", "warm_up",
]

SMART_CALIBRATION_MANOEUVRES = ("quasi-static", "accel-brake")
"""The smart tyre's calibration runs (static maps; cross-talk beta), as the demo makes them."""
SMART_CALIBRATION_SEEDS = (0, 1)
"""Seeds of the two calibration runs' in-tyre noise."""


def check_vehicle(value: str) -> None:
    """Raise the vehicle loader's InputError when ``value`` is not a readable vehicle."""
    load_vehicle(value)


def check_road(value) -> None:
    """Raise the road loader's InputError when ``value`` is not a surface, number or road TOML."""
    load_road(value)


def _roundtrip(meta: dict, table: pd.DataFrame) -> dict:
    """``meta`` as ``write_table`` then ``read_table`` give it back (columns, version, JSON)."""
    from contactpatch import __version__
    from contactpatch.io.table import _jsonable  # the writer's own conversion, to be exact

    meta = dict(meta)
    meta["columns"] = column_metadata(table.columns, meta.get("columns"))
    meta.setdefault("contactpatch_version", __version__)
    return json.loads(json.dumps(_jsonable(meta)))


def _vehicle_arg(p: dict):
    return p.get("vehicle")


def param_error_text(p: dict) -> str:
    """The ``--param-error`` text of a case, e.g. ``m=+3.25%,Iz=-1.5%`` ('' when none)."""
    parts = []
    for key, label in (("m", "m"), ("iz", "Iz"), ("lf", "Lf")):
        pct = p.get(key)
        if pct is None or float(pct) == 0.0:
            continue
        pct = float(pct)
        parts.append(f"{label}={'+' if pct >= 0 else ''}{pct!r}%")
    return ",".join(parts)


# ---------------------------------------------------------------------------------------------
# bench -> estimate -> evaluate
# ---------------------------------------------------------------------------------------------


def bench_simulate(p: dict) -> tuple[pd.DataFrame, dict]:
    """``contactpatch simulate`` of case parameters ``p``: (log table, metadata as read back)."""
    res = simulate(p["manoeuvre"], vehicle=_vehicle_arg(p), tyre=p.get("tyre"),
                   road=p.get("road"), speed_kph=p.get("speed_kph"), noise=p["noise"],
                   seed=int(p["seed"]),
                   rate_hz=None if p.get("rate_hz") is None else float(p["rate_hz"]),
                   tyre_model=p["tyre_model"], preamble=p["preamble"],
                   faults=p.get("fault") or None,
                   **({"abs": p["abs"]} if p.get("abs") else {}))
    return res.table, _roundtrip(res.meta, res.table)


def estimate(df: pd.DataFrame, meta: dict, what: list[str], vehicle=None,
             param_error: str = "", identify_params: bool = False,
             speed_source: str = "estimated", input_name: str = "") -> tuple[pd.DataFrame, dict]:
    """The body of ``contactpatch estimate``: (estimate table, its metadata as written)."""
    perr = parse_param_error(param_error)
    believed = load_vehicle(vehicle).perturbed(**perr)
    options = EstimateOptions(vehicle=believed, param_error=perr,
                              identify_params=identify_params, speed_source=speed_source)
    result = run_estimators(df, meta, list(what), options)
    meta = dict(meta)
    meta["estimate"] = {"what": list(what), "param_error": perr,
                        "identify_params": identify_params, "speed_source": speed_source,
                        "vehicle_believed": believed.to_dict(), "input": input_name}
    ident = result.attrs.get("identification")
    if ident is not None:
        meta["estimate"]["identification"] = ident
    return result, meta


def bench_estimate(df: pd.DataFrame, meta: dict, p: dict, what: list[str],
                   input_name: str) -> tuple[pd.DataFrame, dict]:
    """``contactpatch estimate`` of a bench case: (estimate table, metadata as read back)."""
    result, meta = estimate(df, meta, what, _vehicle_arg(p), param_error_text(p),
                            bool(p["identify_params"]), p["speed_source"], input_name)
    return result, _roundtrip(meta, result)


def evaluate(df: pd.DataFrame, meta: dict) -> list:
    """``contactpatch evaluate``: the MetricTables of an estimate table."""
    return evaluate_table(df, meta)


def bench_case(p: dict, what: list[str], names: dict) -> dict:
    """Simulate, estimate, evaluate one bench case; the tables, the evaluate tables, timings.

    names: {"sim": file name, "est": file name} as the reproduce commands call them (the
    estimate's metadata records its input's name, as the command line does).
    """
    import time

    t0 = time.perf_counter()
    log, log_meta = bench_simulate(p)
    t1 = time.perf_counter()
    est, est_meta = bench_estimate(log, log_meta, p, what, names["sim"])
    t2 = time.perf_counter()
    tables = evaluate(est, est_meta)
    t3 = time.perf_counter()
    timing = {"simulate_s": t1 - t0, "estimate_s": t2 - t1, "evaluate_s": t3 - t2}
    if p.get("fault"):
        tables = [*tables, _fault_table(p, what, est, est_meta)]
        timing["fault_score_s"] = time.perf_counter() - t3
    return {"logs": {"sim": (log, log_meta), "est": (est, est_meta)}, "tables": tables,
            "timing": timing}


_CLEAN: dict = {}
"""The last clean (fault-free) estimate of this process, keyed on the case without its fault:
the cases of one manoeuvre and seed share it."""


def _fault_table(p: dict, what: list[str], est: pd.DataFrame, est_meta: dict):
    """The ``faults`` MetricTable of a faulted case: per family, detected, time to detect,
    worst deviation, recovered, time to recover (contactpatch.studies.faults), against the same
    case without the fault."""
    from contactpatch.evaluate.tables import MetricTable
    from contactpatch.studies.faults import score_case

    clean_p = {**p, "fault": None}
    key = json.dumps(clean_p, sort_keys=True, default=str) + "|" + ",".join(what)
    if key not in _CLEAN:
        _CLEAN.clear()
        log, meta = bench_simulate(clean_p)
        _CLEAN[key] = bench_estimate(log, meta, clean_p, what, "clean.parquet")[0]
    scores = score_case(_CLEAN[key], est, est_meta["faults"], what)
    row = {}
    for fam, sc in scores.items():
        row.update({f"{fam}/finite": float(sc["finite"]), f"{fam}/detected": float(sc["detected"]),
                    f"{fam}/t_detect s": sc["t_detect"], f"{fam}/worst bands": sc["worst"],
                    f"{fam}/worst": sc["worst_abs"], f"{fam}/recovered": float(sc["recovered"]),
                    f"{fam}/t_recover s": sc["t_recover"]})
    return MetricTable("Sensor fault: detection and recovery per family", pd.DataFrame([row]),
                       ("contactpatch.studies.faults: bands = max(3 rms clean error, floor)",),
                       kind="faults")


def bench_commands(p: dict, what: list[str], names: dict) -> list[str]:
    """The ``contactpatch`` commands that reproduce a bench case, one string each."""
    from shlex import quote

    sim = ["contactpatch", "simulate", p["manoeuvre"], "--out", names["sim"]]
    for key, flag in (("vehicle", "--vehicle"), ("tyre", "--tyre"), ("road", "--road"),
                      ("speed_kph", "--speed-kph")):
        if p.get(key) is not None:
            sim += [flag, str(p[key])]
    sim += ["--noise", p["noise"], "--seed", str(int(p["seed"]))]
    if p.get("rate_hz") is not None:
        sim += ["--rate", repr(float(p["rate_hz"]))]
    if p["tyre_model"] != "mf":
        sim += ["--tyre-model", p["tyre_model"]]
    if p["preamble"] != "none":
        sim += ["--preamble", p["preamble"]]
    if p.get("fault"):
        sim += ["--fault", str(p["fault"])]
    if p.get("abs"):
        sim += ["--abs", str(p["abs"])]
    est = ["contactpatch", "estimate", names["sim"], "--out", names["est"],
           "--what", ",".join(what)]
    if p.get("vehicle") is not None:
        est += ["--vehicle", str(p["vehicle"])]
    perr = param_error_text(p)
    if perr:
        est += ["--param-error", perr]
    if p["identify_params"]:
        est += ["--identify-params"]
    if p["speed_source"] != "estimated":
        est += ["--speed-source", p["speed_source"]]
    ev = ["contactpatch", "evaluate", names["est"], "--json"]
    return [" ".join(quote(a) for a in cmd) for cmd in (sim, est, ev)]


# ---------------------------------------------------------------------------------------------
# smart tyre: calibrate once per (vehicle, drive, pressure, wheels), then simulate -> estimate
# ---------------------------------------------------------------------------------------------


def _smart():
    """The smart-tyre names the campaign uses, imported on first use (so that a rename in the
    smart-tyre modules breaks the smart-tyre pipeline only, never the bench campaigns)."""
    from types import SimpleNamespace

    from contactpatch.bench.smart_tyre import SIGNAL_COLUMNS, SignalModel, synthesize_table
    from contactpatch.estimators.smart_tyre import (
        ESTIMATE_COLUMNS,
        Calibration,
        SmartTyreConfig,
        calibrate,
        estimate_smart_tyre,
    )

    return SimpleNamespace(SignalModel=SignalModel, synthesize_table=synthesize_table,
                           Calibration=Calibration, SmartTyreConfig=SmartTyreConfig,
                           signal_columns=SIGNAL_COLUMNS,
                           columns={**SIGNAL_COLUMNS, **ESTIMATE_COLUMNS},
                           calibrate=calibrate, estimate_smart_tyre=estimate_smart_tyre)


def _smart_vehicle(p: dict):
    return dataclasses.replace(load_vehicle(_vehicle_arg(p)), drive=p["drive"])


def _wheels(p: dict) -> list[str]:
    from contactpatch.conventions import WHEELS

    items = [w.strip().lower() for w in str(p["wheels"]).split(",") if w.strip()]
    return [w for w in WHEELS if w in items]


def smart_simulate(manoeuvre: str, p: dict, pressure_bar: float, seed: int,
                   speed_kph=None) -> tuple[pd.DataFrame, dict]:
    """``contactpatch smart-tyre simulate``: (10 kHz in-tyre table, metadata as read back)."""
    st = _smart()
    params = _smart_vehicle(p)
    wheels = _wheels(p)
    model = st.SignalModel.from_tir(params.tyre_file, pressure_bar=pressure_bar)
    run = simulate(manoeuvre, vehicle=params, speed_kph=speed_kph, noise="none", seed=seed)
    table = st.synthesize_table(run.table, wheels, model, seed=seed)
    meta = dict(run.meta)
    meta.update(sample_rate_hz=model.rate_hz, vehicle=params.to_dict(),
                smart_tyre={"wheels": wheels, "signal_model": model.to_dict(),
                            "beta_true": model.beta_true, "pressure_bar": pressure_bar,
                            "seed": seed})
    meta["columns"] = {k: v for k, v in st.signal_columns.items() if k in table.columns}
    return table, _roundtrip(meta, table)


_CALIBRATIONS: dict = {}
"""Calibrations made in this process, keyed on what makes them (a worker makes each once)."""


def smart_calibration(p: dict) -> tuple[object, float]:
    """(calibration, seconds it took here: 0 when reused) for the case's vehicle, drive,
    wheels and calibration pressure; as ``smart-tyre calibrate qs --crosstalk xt`` makes it
    (written to TOML and read back, as ``smart-tyre estimate --calibration`` reads it)."""
    import time

    key = (str(p.get("vehicle")), p["drive"], str(p["wheels"]),
           float(p["calibration_pressure_bar"]))
    if key in _CALIBRATIONS:
        return _CALIBRATIONS[key], 0.0
    t0 = time.perf_counter()
    pbar = float(p["calibration_pressure_bar"])
    (qs, qs_meta), (xt, _) = (smart_simulate(m, p, pbar, s) for m, s in
                              zip(SMART_CALIBRATION_MANOEUVRES, SMART_CALIBRATION_SEEDS,
                                  strict=True))
    v = qs_meta["vehicle"]
    from types import SimpleNamespace

    veh = SimpleNamespace(drive=str(v["drive"]), jw=float(v["jw"]), f_roll=float(v["f_roll"]),
                          rw=float(v["rw"]))
    st = _smart()
    cal = st.calibrate(qs, veh.rw, crosstalk=xt, vehicle=veh,
                       config=st.SmartTyreConfig(teeth=48))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "calibration.toml"
        cal.write_toml(path)
        cal = st.Calibration.from_toml(path)
    _CALIBRATIONS[key] = cal
    return cal, time.perf_counter() - t0


def smart_tyre_case(p: dict, what: list[str], names: dict) -> dict:
    """Calibrate (once per process), simulate, estimate per revolution, evaluate one case."""
    import time

    cal, cal_s = smart_calibration(p)
    t0 = time.perf_counter()
    log, log_meta = smart_simulate(p["manoeuvre"], p, float(p["pressure_bar"]), int(p["seed"]),
                                   p.get("speed_kph"))
    t1 = time.perf_counter()
    st = _smart()
    res = st.estimate_smart_tyre(log, cal, st.SmartTyreConfig(reference=p["reference"]))
    est, info = res.to_frame(), res.info
    meta = {k: v for k, v in log_meta.items() if k != "columns"}
    meta["smart_tyre"] = {**meta.get("smart_tyre", {}), "per_revolution": True,
                          "estimate": info, "calibration": cal.to_dict(),
                          "calibration_file": names["calibration"], "input": names["sim"]}
    meta["columns"] = {k: v for k, v in st.columns.items() if k in est.columns}
    est_meta = _roundtrip(meta, est)
    t2 = time.perf_counter()
    tables = evaluate(est, est_meta)
    t3 = time.perf_counter()
    return {"logs": {"sim": (log, log_meta), "est": (est, est_meta)}, "tables": tables,
            "timing": {"calibrate_s": cal_s, "simulate_s": t1 - t0, "estimate_s": t2 - t1,
                       "evaluate_s": t3 - t2}}


def smart_tyre_commands(p: dict, what: list[str], names: dict) -> list[str]:
    """The commands that reproduce a smart-tyre case (calibration runs first)."""
    from shlex import quote

    common = ["--drive", p["drive"], "--wheel", str(p["wheels"])]
    if p.get("vehicle") is not None:
        common += ["--vehicle", str(p["vehicle"])]
    pbar = repr(float(p["calibration_pressure_bar"]))
    cmds = []
    for man, seed, out in zip(SMART_CALIBRATION_MANOEUVRES, SMART_CALIBRATION_SEEDS,
                              (names["cal_qs"], names["cal_xt"]), strict=True):
        cmds.append(["contactpatch", "smart-tyre", "simulate", man, "--out", out,
                     "--pressure-bar", pbar, "--seed", str(seed), *common])
    cmds.append(["contactpatch", "smart-tyre", "calibrate", names["cal_qs"],
                 "--crosstalk", names["cal_xt"], "--out", names["calibration"]])
    sim = ["contactpatch", "smart-tyre", "simulate", p["manoeuvre"], "--out", names["sim"],
           "--pressure-bar", repr(float(p["pressure_bar"])), "--seed", str(int(p["seed"])),
           *common]
    if p.get("speed_kph") is not None:
        sim += ["--speed-kph", repr(float(p["speed_kph"]))]
    cmds.append(sim)
    cmds.append(["contactpatch", "smart-tyre", "estimate", names["sim"], "--calibration",
                 names["calibration"], "--out", names["est"], "--reference", p["reference"]])
    cmds.append(["contactpatch", "evaluate", names["est"], "--json"])
    return [" ".join(quote(a) for a in cmd) for cmd in cmds]


# ---------------------------------------------------------------------------------------------
# logs (many files, one estimate each) and warm-up
# ---------------------------------------------------------------------------------------------


def estimate_log(path: Path, out: Path, what: list[str], vehicle=None, channel_map=None,
                 force: bool = False, param_error: str = "", identify_params: bool = False,
                 speed_source: str = "estimated", rate_hz: float | None = None) -> dict:
    """``contactpatch estimate PATH --out OUT [options]``, the same steps: writes the estimate
    table; returns {"rows", "columns" (the est_ columns)}."""
    from contactpatch.errors import InputError
    from contactpatch.io.loaders import load_log

    df, meta = load_log(path, channel_map=channel_map, rate_hz=rate_hz)
    try:
        result, meta = estimate(df, meta, what, vehicle, param_error, identify_params,
                                speed_source, str(path))
    except InputError as exc:
        if exc.file is not None:
            raise
        raise InputError(exc.detail, file=path, line=exc.line, channel=exc.channel) from None
    write_table(out, result, meta, force=force)
    return {"rows": len(result), "columns": [c for c in result.columns if c.startswith("est_")]}


def warm_up(pipeline: str, what: list[str]) -> None:
    """Run a short case of ``pipeline`` so that every numba kernel it needs is compiled (or
    loaded from numba's cache) before the first timed case."""
    if pipeline == "smart-tyre":
        p = {"vehicle": None, "drive": "rwd", "wheels": "fl", "pressure_bar": 2.0,
             "calibration_pressure_bar": 2.0, "seed": 0, "reference": "run",
             "manoeuvre": "straight-braking", "speed_kph": 40.0}
        cal, _ = smart_calibration(p)
        _CALIBRATIONS.clear()
        log, meta = smart_simulate("straight-braking", p, 2.0, 0, 40.0)
        _smart().estimate_smart_tyre(log, cal)
        return
    p = {"manoeuvre": "brake-lane-change", "vehicle": None, "tyre": None, "road": None,
         "speed_kph": None, "noise": "paper", "seed": 0, "rate_hz": 200.0, "tyre_model": "mf",
         "preamble": "identification", "m": 1.0, "iz": 0.0, "lf": 0.0,
         "identify_params": "forces" in what, "speed_source": "estimated"}
    # every family of the spec, and the friction tables evaluate adds for a braking log
    bench_case(p, what, {"sim": "warm-up.parquet", "est": "warm-up-est.parquet"})
