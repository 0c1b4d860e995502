"""The parameters a campaign case can set, per pipeline: name, kind, range, default.

Each parameter is what one command-line option sets (``contactpatch simulate --speed-kph``,
``contactpatch estimate --param-error m=...``, ``contactpatch smart-tyre simulate
--pressure-bar`` ...), so that every case has exact reproduce commands. A parameter the
command line cannot set today is not offered (docs/campaigns.md lists them).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

from contactpatch.errors import InputError


@dataclass(frozen=True)
class Param:
    """One case parameter.

    kind: "choice" (one of ``choices``), "float" or "int" (within [lo, hi], ``open_lo``
    excluding lo), "bool", "vehicle" (built-in name or TOML path), "tyre" (.tir path), "road"
    (surface name, friction scale or road TOML path), "wheels" (comma list of fl fr rl rr),
    "fault" (a ``simulate --fault`` spec, bench/faults.py; "" or "none": no fault).
    estimator: True for an option of the estimator (may also sit in the spec's [estimate]).
    unit: the unit of the value as written in the spec.
    optional: True for a parameter that a case carries only when its spec sets it (so that
    adding it to the package leaves the cases, and the hashes, of every existing spec as they
    were).
    """

    kind: str
    default: object = None
    choices: tuple = ()
    lo: float = -math.inf
    hi: float = math.inf
    open_lo: bool = False
    estimator: bool = False
    unit: str = ""
    help: str = ""
    optional: bool = False


PIPELINES = ("bench", "smart-tyre")
"""The pipelines a case can run: ``simulate -> estimate -> evaluate`` ("bench") and
``smart-tyre simulate | calibrate | estimate -> evaluate`` ("smart-tyre")."""


@functools.cache
def params_of(pipeline: str) -> dict[str, Param]:
    """The parameters of ``pipeline`` (imports the bench, to know the manoeuvres)."""
    from contactpatch.campaign import _pipeline as pl

    bench = {
        "manoeuvre": Param("choice", None, tuple(pl.MANOEUVRES), help="bench manoeuvre"),
        "vehicle": Param("vehicle", None,
                         help="sedan, suv or a vehicle TOML (truth and belief)"),
        "tyre": Param("tyre", None, help="a .tir file (default: the vehicle's)"),
        "road": Param("road", None, help="surface name, friction scale or road TOML"),
        "speed_kph": Param("float", None, lo=0.0, hi=pl.SPEED_MAX_KPH, open_lo=True,
                           unit="km/h"),
        "noise": Param("choice", "none", ("none", "paper", "production"),
                       help="sensor profile"),
        "seed": Param("int", 0, lo=0, hi=2**63 - 1, help="noise seed"),
        "rate_hz": Param("float", None, lo=pl.RATE_MIN_HZ, hi=pl.RATE_MAX_HZ, unit="Hz",
                         help="log rate (default: 1000 Hz, the ESC task rate for production)"),
        "tyre_model": Param("choice", "mf", ("mf", "brush", "burckhardt"),
                            help="truth tyre model"),
        "abs": Param("choice", None, ("threshold", "slip-control", "legacy", "off"),
                     optional=True, help="the bench's ABS (simulate --abs; docs/abs.md)"),
        "preamble": Param("choice", "none", ("none", "identification")),
        "fault": Param("fault", None, optional=True,
                       help="sensor/bus faults, the simulate --fault spec "
                       "(KIND:CHANNEL@T0+DURATION[,key=value];...; docs/faults.md)"),
        "m": Param("float", 0.0, lo=-100.0, open_lo=True, estimator=True, unit="%",
                   help="error of the mass the estimator believes"),
        "iz": Param("float", 0.0, lo=-100.0, open_lo=True, estimator=True, unit="%",
                    help="error of the yaw inertia the estimator believes"),
        "lf": Param("float", 0.0, lo=-100.0, open_lo=True, estimator=True, unit="%",
                    help="error of the CoG-front axle distance the estimator believes"),
        "identify_params": Param("bool", False, estimator=True),
        "speed_source": Param("choice", "estimated", ("estimated", "measured", "true"),
                              estimator=True),
    }
    smart = {
        "manoeuvre": Param("choice", "accel-brake", tuple(pl.MANOEUVRES)),
        "vehicle": Param("vehicle", None,
                         help="sedan, suv or a vehicle TOML: sets the loads"),
        "drive": Param("choice", "rwd", ("rwd", "fwd", "awd")),
        "speed_kph": Param("float", None, lo=0.0, hi=pl.SPEED_MAX_KPH, open_lo=True,
                           unit="km/h"),
        "pressure_bar": Param("float", 2.0, lo=0.5, hi=5.0, unit="bar"),
        "seed": Param("int", 0, lo=0, hi=2**63 - 1, help="in-tyre noise seed"),
        "wheels": Param("wheels", "fl,rl"),
        "calibration_pressure_bar": Param("float", 2.0, lo=0.5, hi=5.0, estimator=True,
                                          unit="bar"),
        "reference": Param("choice", "run", ("run", "calibration"), estimator=True),
    }

    return {"bench": bench, "smart-tyre": smart}[pipeline]


WHAT = {"bench": ("forces", "speed", "friction"), "smart-tyre": ("smart_tyre",)}
"""Estimator families each pipeline can run (``contactpatch estimate --what``)."""

NOT_AVAILABLE = {
    "brake_gain": "the estimators take no brake-gain belief on the command line today "
                  "(contactpatch estimate --param-error knows m, Iz and Lf)",
    "cz": "no perturbation of the tyre parameters the estimator believes exists today",
    "sensors": "sensor profile files (--sensors FILE.toml) are not in the bench yet; "
               "use noise = none | paper",
    "payload_kg": "the bench varies loads only through the vehicle file (sedan, suv, or "
                  "your own TOML); there is no payload option",
    "load": "the bench varies loads only through the vehicle file (sedan, suv, or your own "
            "TOML); there is no load option",
}
"""Factor names users ask for that cannot be varied today, and why."""


def check_value(name: str, p: Param, value, where: str, file, base: Path | None):
    """The value, validated and normalised (paths made absolute); InputError naming ``where``."""
    def bad(msg: str) -> InputError:
        return InputError(msg, file=file, channel=where)

    if p.kind == "choice":
        if value not in p.choices:
            raise bad(f"'{value}' is not one of {', '.join(map(str, p.choices))}")
        return value
    if p.kind == "bool":
        if not isinstance(value, bool):
            raise bad(f"expected true or false, got {value!r}")
        return value
    if p.kind in ("float", "int"):
        return _number(p, value, bad)
    if p.kind == "fault":
        return _fault(value, bad)
    if p.kind == "wheels":
        items = [w.strip().lower() for w in str(value).split(",") if w.strip()]
        if not items or any(w not in ("fl", "fr", "rl", "rr") for w in items):
            raise bad(f"expected a comma list of fl, fr, rl, rr, got {value!r}")
        return ",".join(items)
    if not isinstance(value, str | int | float) or isinstance(value, bool):
        raise bad(f"expected a name or a file path, got {value!r}")
    return _resolve_named(p.kind, value, bad, base)


def _number(p: Param, value, bad):
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise bad(f"expected a number{f' [{p.unit}]' if p.unit else ''}, got {value!r}")
    if p.kind == "int" and (not float(value).is_integer()):
        raise bad(f"expected an integer, got {value!r}")
    v = int(value) if p.kind == "int" else float(value)
    below = v <= p.lo if p.open_lo else v < p.lo
    if not math.isfinite(v) or below or v > p.hi:
        lo = "(" if p.open_lo else "["
        raise bad(f"{value!r} is outside {lo}{p.lo:g}, {p.hi:g}]{f' {p.unit}' if p.unit else ''}")
    return v


def _fault(value, bad):
    """A fault spec checked by the bench's parser; None for no fault."""
    from contactpatch.bench.faults import parse_faults

    if not isinstance(value, str):
        raise bad(f"expected a fault spec string (KIND:CHANNEL@T0+DURATION), got {value!r}")
    if value.strip().lower() in ("", "none"):
        return None
    try:
        parse_faults(value)
    except InputError as exc:
        raise bad(exc.detail) from None
    return value.strip()


def _resolve_named(kind: str, value, bad, base: Path | None):
    from contactpatch.campaign import _pipeline as pl

    """Built-in names stay names; a path is made absolute (spec folder, then the package's
    vehicle data folder for a bare file name) and must exist."""
    if kind == "vehicle" and str(value) in pl.BUILTIN_VEHICLES:
        return str(value)
    if kind == "road":
        if isinstance(value, int | float) or str(value) in pl.SURFACE_NAMES:
            pl.check_road(value)
            return value
        try:
            float(str(value))
            pl.check_road(str(value))
            return str(value)
        except ValueError:
            pass
    path = _find(str(value), base)
    if path is None:
        what = {"vehicle": "vehicle TOML (or sedan, suv)", "tyre": ".tir file",
                "road": "road TOML or surface name"}[kind]
        raise bad(f"no such {what}: {value}")
    if kind == "vehicle":
        pl.check_vehicle(str(path))
    elif kind == "road":
        pl.check_road(str(path))
    return str(path)


def _find(text: str, base: Path | None) -> Path | None:
    from contactpatch.vehicle.params import DATA_DIR

    p = Path(text).expanduser()
    candidates = [p] if p.is_absolute() else [(base or Path.cwd()) / p, DATA_DIR / p]
    for c in candidates:
        if c.is_file():
            return c.resolve()
    return None


def file_digest(path: str) -> str:
    """sha256 of a file's bytes (a case's hash covers the files it reads)."""
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
