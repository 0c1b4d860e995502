"""Run a manoeuvre on the bench: a log table with sensor and ``true_`` columns (docs/contract.md).

>>> res = simulate("step-steer")                 # doctest: +SKIP
>>> res.table[["t", "ay", "true_fy_fl"]]         # doctest: +SKIP
>>> res.write("s1.parquet")                      # doctest: +SKIP

Model: 7-DOF double track (:mod:`contactpatch.vehicle.model`), RK4 with the controllers in the
loop (:mod:`contactpatch.bench.integrate`), road map (:mod:`contactpatch.bench.road`), sensors
(:mod:`contactpatch.bench.sensors`). Ground truth of the friction peak per sample: with the MF
tyre, :func:`mf_longitudinal_peak` at each wheel's current load and road (a table in load
and friction scale built once per tyre and road, within 1e-6 of the numeric peak:
:mod:`contactpatch.bench._peak_table`); with the Burckhardt
tyre, the surface's closed form; with the brush tyre (:mod:`contactpatch.tyre.brush`), its own
braking peak at each wheel's current load, road and the car's speed (golden section).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from contactpatch.bench import _log_table as lt
from contactpatch.bench import controllers as ct
from contactpatch.bench._peak_table import peaks_from_table
from contactpatch.bench.abs_options import abs_mode, slip_target
from contactpatch.bench.integrate import RunArrays, run
from contactpatch.bench.manoeuvres import MANOEUVRES, build
from contactpatch.bench.road import Road, load_road, surface_table
from contactpatch.bench.sensors import LOWPASS_HZ, SensorOptions, apply_sensors
from contactpatch.conventions import WHEELS, G
from contactpatch.errors import InputError
from contactpatch.io.table import write_table
from contactpatch.tyre import brush
from contactpatch.tyre.magic_formula import load_tyre, mf_forces, mf_longitudinal_peak
from contactpatch.tyre.roads import road_scale
from contactpatch.vehicle import model as md
from contactpatch.vehicle.loads import static_loads
from contactpatch.vehicle.params import VehicleParams, load_vehicle

__all__ = ["simulate", "SimulationResult", "MANOEUVRES"]

MODEL_OPTIONS = ("relaxation", "aligning", "tau_load", "brake_tau", "abs", "vdc", "c_alpha",
                 "slip_target", "drag",
                 "rolling_resistance", "controls", "bias", "quantisation", "lowpass_hz")
"""Options of ``simulate`` that belong to the model/controllers, not to the manoeuvre."""

_EXTRA_COLUMNS = {
    "true_ax": {"unit": "m/s^2", "frame": "ISO 8855 body, at CoG", "sign": "positive forward"},
    "true_ay": {"unit": "m/s^2", "frame": "ISO 8855 body, at CoG", "sign": "positive left"},
}


@dataclass
class SimulationResult:
    """One bench run.

    Attributes
    ----------
    table : pandas.DataFrame
        The log table (the columns of docs/contract.md, SI).
    meta : dict
        Its metadata (docs/contract.md).
    raw : RunArrays
        The integration's raw arrays.
    plant : PlantParams
        The packed plant.
    road : Road
        The friction map.
    """

    table: pd.DataFrame
    meta: dict
    raw: RunArrays = field(repr=False)
    plant: md.PlantParams = field(repr=False)
    road: Road = field(repr=False)

    def write(self, path: str | Path, force: bool = False) -> Path:
        """Write the table and metadata to Parquet, atomically.

        Parameters
        ----------
        path : str or Path
            The Parquet file.
        force : bool
            Overwrite an existing file (refused otherwise).

        Returns
        -------
        Path
            The file written.
        """
        return write_table(path, self.table, self.meta, force=force)


_LOADED: dict = {}
"""Parsed vehicle and tyre files, keyed on the file's path, size and modification time (and
the tyre overrides): a batch of runs parses each file once. The values are immutable
(frozen VehicleParams; TyreModel with a read-only coefficient array)."""
_LOADED_MAX = 64


def _file_key(path: Path):
    st = path.stat()
    key = str(path) if path.is_absolute() else (os.getcwd(), str(path))
    resolved = _RESOLVED.get(key)
    if resolved is None:
        if len(_RESOLVED) >= _LOADED_MAX:
            _RESOLVED.clear()
        resolved = _RESOLVED[key] = str(path.resolve())
    return (resolved, st.st_size, st.st_mtime_ns)


_RESOLVED: dict = {}
"""Absolute paths of the files named (path, with the working folder if relative -> resolved);
the file's size and mtime are read every time."""


def _memo(key, make):
    """make(), memoised on key; least recently used out (simulate_batch: threads)."""
    value = _LOADED.pop(key, None)      # re-inserted below: the most recently used
    value = make() if value is None else value
    _LOADED[key] = value
    while len(_LOADED) > _LOADED_MAX:
        try:
            _LOADED.pop(next(iter(_LOADED), None), None)
        except RuntimeError:            # another thread changed it meanwhile
            break
    return value


def _vehicle_dict(veh: VehicleParams) -> dict:
    """veh.to_dict(), memoised per vehicle object; a fresh copy of its containers each call
    (the values are numbers and strings)."""
    entry = _memo(("vehicle-dict", id(veh)), lambda: (veh, veh.to_dict()))
    if entry[0] is not veh:                     # an id reused by another object
        return veh.to_dict()
    return {k: (type(v)(v) if isinstance(v, (dict, list)) else v) for k, v in entry[1].items()}


def _resolve_vehicle(vehicle) -> VehicleParams:
    if isinstance(vehicle, VehicleParams):
        return vehicle
    from contactpatch.vehicle.params import BUILTIN_VEHICLES, DEFAULT_VEHICLE

    source = DEFAULT_VEHICLE if vehicle is None else vehicle
    path = BUILTIN_VEHICLES.get(str(source), Path(source))
    if not path.is_file():
        return load_vehicle(vehicle)                # raises its InputError
    return _memo(("vehicle", str(source), *_file_key(path)), lambda: load_vehicle(vehicle))


def _resolve_tyre(tyre, vehicle: VehicleParams):
    if tyre is not None and hasattr(tyre, "p"):
        return tyre
    path = Path(tyre) if tyre is not None else vehicle.tyre_file
    if not path.is_file():
        raise InputError("tyre file not found or not readable", file=path)
    overrides = tuple(vehicle.tyre_overrides)
    return _memo(("tyre", *_file_key(path), overrides),
                 lambda: load_tyre(path, overrides=dict(overrides), zero_shifts=True))


def _mf_road_scale(tyre, name: str) -> float:
    """LMUX = LMUY scale of a named surface for the MF tyre (peak matched at FNOMIN)."""
    return float(road_scale(tyre, name))


def _nominal_load(tyre) -> float:
    from contactpatch.tyre import _mf_params as ix

    return float(tyre.p[ix.FNOMIN] * tyre.p[ix.LFZO])


def _cornering_stiffness_per_load(tyre, fz: float) -> float:
    """-dFy/dalpha / Fz [1/rad] of the MF tyre at load fz, dry, small slip (central diff)."""
    d = 1e-4
    fy_p = mf_forces(tyre.p, fz, 0.0, d, 0.0, 30.0, 1.0)[1]
    fy_m = mf_forces(tyre.p, fz, 0.0, -d, 0.0, 30.0, 1.0)[1]
    return -(fy_p - fy_m) / (2 * d) / fz


def _true_peaks(tyre_model, tyre, surf, fz, wheel_surf, vx=None):
    """(lambda*, mu*) per sample and wheel, shape of fz (n, 4); vx [m/s] (n,): the speed that
    sets the brush tyre's sliding speed."""
    lam = np.empty_like(fz)
    mu = np.empty_like(fz)
    if tyre_model == "brush":
        brush.brush_peaks(surf, md.S_BRUSH, np.ascontiguousarray(fz, dtype=float),
                          np.ascontiguousarray(np.abs(vx), dtype=float),
                          np.ascontiguousarray(wheel_surf, dtype=np.int64), lam, mu)
        return lam, mu
    if tyre_model == "burckhardt":
        lam[:] = surf[wheel_surf, md.S_LAMSTAR]
        mu[:] = surf[wheel_surf, md.S_MUSTAR]
        return lam, mu
    return peaks_from_table(tyre.p, surf[:, md.S_MU], fz, wheel_surf)


def _with_brush_table(tyre, surf, fz0):
    """The surface table with each row's brush table appended (from column S_BRUSH) and its
    lambda*, mu* the brush's own at the nominal load and brush.V_FIT (the ABS targets)."""
    key = ("brush", np.asarray(tyre.p).tobytes(), surf[:, md.S_MU].tobytes())
    rows = _memo(key, lambda: brush.brush_table(tyre.p, surf[:, md.S_MU]))
    out = np.hstack([surf[:, :md.N_SURF_COL], rows])
    for k in range(out.shape[0]):
        params = brush._node_params(out, k, md.S_BRUSH, fz0)
        out[k, md.S_LAMSTAR], out[k, md.S_MUSTAR] = brush._peak_params(fz0, brush.V_FIT,
                                                                       *params)
    return out


ABS_MARGIN_FRONT = 1.1
"""Front slip threshold of the threshold ABS over lambda*, at the calibration point [-]."""
ABS_MARGIN_REAR = 1.4
"""Rear (select-low) slip threshold over lambda*, at the calibration point [-]."""


def _abs_calibration(veh, tyre, tyre_model) -> tuple[float, float]:
    """(front, rear) slip-threshold gains [-/g] of the threshold ABS for this car and tyre.

    The application step of a production ABS: its slip thresholds are calibrated on the car
    with its tyres. Here: margin times lambda*/mu* of the truth tyre at the axle's wheel load
    under 1 g braking on dry asphalt; the ABS then scales them with the reference deceleration
    (bench/controllers.py, docs/abs.md), which it measures, not with the road's lambda*.
    """
    from contactpatch.tyre.friction import surface as burckhardt_surface
    from contactpatch.vehicle.loads import wheel_loads

    fz = wheel_loads(veh, -G, 0.0)
    out = []
    for load, margin in ((float(fz[0]), ABS_MARGIN_FRONT), (float(fz[2]), ABS_MARGIN_REAR)):
        if tyre_model == "burckhardt":
            bc = burckhardt_surface("asphalt_dry")
            lam, mu = bc.slip_peak, bc.mu_peak
        else:
            dry = _mf_road_scale(tyre, "asphalt_dry")
            if tyre_model == "brush":
                lam, mu = brush.brush_peak(load, brush.V_FIT, *brush.fit_node(tyre.p, load, dry))
            else:
                lam, mu = mf_longitudinal_peak(tyre.p, load, dry)
        out.append(margin * float(lam) / float(mu))
    return out[0], out[1]


def _controls(scn, vehicle, opts, tyre=None, tyre_model="mf") -> np.ndarray:
    c = ct.default_controls()
    c[ct.C_SPEED_ON] = 1.0
    c[ct.C_PATH_ON] = 1.0 if scn.path is not None else 0.0
    abs_on, mode = abs_mode(opts, scn)
    c[ct.C_ABS_ON] = 1.0 if abs_on else 0.0
    if abs_on:
        c[ct.C_ABS_MODE] = ct.ABS_MODES[mode]
    if abs_on and mode == "threshold" and tyre is not None:
        c[ct.C_ABS_KLAM], c[ct.C_ABS_KLAM_R] = _memo(
            ("abs-cal", repr(vehicle), np.asarray(tyre.p).tobytes(), tyre_model),
            lambda: _abs_calibration(vehicle, tyre, tyre_model))
    c[ct.C_SLIP_TARGET] = slip_target(opts)
    c[ct.C_VDC_ON] = 1.0 if opts.get("vdc", scn.vdc_on) else 0.0
    c[ct.C_DRIVE_FRONT] = {"fwd": 1.0, "rwd": 0.0, "awd": 0.5}[vehicle.drive]
    c[ct.C_BRAKE_FRONT] = vehicle.brake_front
    for key, value in dict(opts.get("controls", {})).items():
        name = f"C_{key.upper()}"
        if not hasattr(ct, name):
            raise InputError(f"unknown controller parameter '{key}'", channel="controls")
        c[getattr(ct, name)] = float(value)
    return c


def _brake_tau(opts, hydraulic=False) -> float:
    tau = opts.get("brake_tau", 0.0 if hydraulic else md.TAU_BRAKE)
    try:
        tau = float(tau)
    except (TypeError, ValueError):
        raise InputError(f"brake_tau must be a number of seconds, got {tau!r}",
                         channel="brake_tau") from None
    if not 0.0 <= tau < 1.0:
        raise InputError(f"brake_tau must be in [0, 1) s, got {tau}", channel="brake_tau")
    return tau


RATE_MAX_HZ = 10000.0
"""Largest sample rate [Hz] of a run: ten times the 1 kHz default and about six times the
highest sensor bandwidth (wheel speeds, 1680 Hz; docs/methods.md §B)."""
RATE_MIN_HZ = 1.0
"""Smallest sample rate [Hz] (each sample is split into RK4 steps of at most 1 ms)."""
TAU_LOAD_MIN = 2e-3
"""Smallest load-transfer lag tau_load [s]: twice the largest integration step (1 ms), so
h / tau_load <= 0.5, well inside RK4's real-axis stability limit (2.79) of that mode."""


def _tau_load(opts) -> float:
    tau = opts.get("tau_load", 0.02)
    try:
        tau = float(tau)
    except (TypeError, ValueError):
        raise InputError(f"tau_load must be a number of seconds, got {tau!r}",
                         channel="tau_load") from None
    if not (math.isfinite(tau) and tau >= TAU_LOAD_MIN):
        raise InputError(f"tau_load must be finite and >= {TAU_LOAD_MIN:g} s (twice the largest "
                         f"integration step, 1 ms), got {tau}", channel="tau_load")
    return tau


def _check_finite(raw: RunArrays) -> None:
    """Raise InputError naming the first state or output that is not finite (a diverged run)."""
    names = {md.VX: "vx", md.VY: "vy", md.R: "yaw rate", md.AXL: "lagged ax",
             md.AYL: "lagged ay", md.X: "X", md.Y: "Y", md.PSI: "heading"}
    for i, w in enumerate(WHEELS):
        names.update({md.OMEGA + i: f"omega_{w}", md.KAPPA + i: f"relaxed kappa_{w}",
                      md.TANA + i: f"relaxed tan(alpha)_{w}", md.TB + i: f"brake torque_{w}"})
    if np.isfinite(raw.x.sum()) and np.isfinite(raw.out.sum()):
        return          # a finite sum: every term is finite (a NaN or inf term makes it so)
    for what, arr, label in (("state", raw.x, lambda j: names.get(j, f"x[{j}]")),
                             ("output", raw.out, lambda j: f"out[{j}]")):
        bad = ~np.isfinite(arr)
        if bad.any():
            k, j = np.argwhere(bad)[0]
            raise InputError(f"the simulation diverged: {what} {label(int(j))} is not finite "
                             f"from t = {raw.t[k]:.4g} s ({int(bad.any(axis=1).sum())} of "
                             f"{arr.shape[0]} samples); check the speed and model options",
                             channel="simulation")


def _split_options(options: dict) -> tuple[dict, dict]:
    model = {k: options.pop(k) for k in list(options) if k in MODEL_OPTIONS}
    return model, options


def simulate(manoeuvre: str, vehicle=None, tyre=None, road=None, speed_kph=None,
             noise: str = "none", seed: int = 0, rate_hz: float | None = None,
             tyre_model: str = "mf", sensors=None, faults: str | None = None,
             **manoeuvre_options) -> SimulationResult:
    """Simulate a manoeuvre and return the log table.

    Parameters
    ----------
    manoeuvre : str
        A name of :data:`MANOEUVRES`.
    vehicle : str, Path, VehicleParams or None
        'sedan', 'suv', a TOML path or parameters; None: the sedan.
    tyre : str, Path, TyreModel or None
        A .tir path or a tyre; None: the vehicle's .tir (shifts zeroed).
    road : str, float [-], Path or None
        A surface name, a friction value [-] or a road TOML (bench/road.py); None: the
        manoeuvre's default, else dry asphalt.
    speed_kph : float or None [km/h]
        Initial (or cruise) speed, > 0; None: the manoeuvre's default.
    noise : str
        'none' (ideal sensors), 'paper' (docs/methods.md §B, bench/sensors.py) or
        'production' (the built-in production profile: bench/production.py,
        docs/sensors.md).
    seed : int [-]
        Noise seed.
    rate_hz : float or None [Hz]
        Sample rate (integration step <= 1 ms); None: 1000, or with a production profile
        its ESC task rate (the only rate such a log has).
    tyre_model : str
        'mf' (Magic Formula of the .tir), 'brush' (tyre/brush.py, parameterised from the
        .tir and the road) or 'burckhardt'.
    sensors : str, Path, SensorProfile or None
        A sensor profile TOML (bench/profile.py; implies the production chains with that
        profile's values); None: as ``noise`` says.
    faults : str or None
        Sensor and bus faults applied to the finished table (bench/faults.py grammar,
        ``KIND:CHANNEL@T0+DURATION[,key=value]`` joined by ``;``, docs/faults.md), seeded by
        ``seed``; the ``true_`` values are untouched and ``meta["faults"]`` records each fault
        (kind, channel, start_s, end_s, params). None: no fault (the table is unchanged).
    **manoeuvre_options
        The manoeuvre's options (e.g. amplitude=0.03); model options: relaxation (bool),
        aligning (bool), tau_load [s], brake_tau [s] (hydraulic brake actuator, default
        15 ms, 0 = off; vehicle/model.py; default 0 under the hydraulic modulator of the
        threshold ABS and slip control), abs (None: the manoeuvre's own, DEFAULT_ABS; a bool;
        or 'threshold', 'slip-control', 'legacy', 'off': docs/abs.md), slip_target (slip
        control's target slip [-] in (0, 1); None: the surface's lambda*), vdc (bool),
        c_alpha [1/rad], drag
        (bool), rolling_resistance (bool), controls ({name: value}, bench/controllers.py);
        sensor options (bench/sensors.py): bias and quantisation ({channel: value in the
        channel's unit}), lowpass_hz [Hz] (the output filter in paper mode, default 50;
        None: off).

    Returns
    -------
    SimulationResult
        The table, its metadata and the raw arrays.

    Raises
    ------
    InputError
        For an unknown manoeuvre or option, a bad file, a speed <= 0 or above SPEED_MAX_KPH
        (400 km/h), a production profile with a rate other than its task rate, a rate
        outside [RATE_MIN_HZ, RATE_MAX_HZ] (1 Hz, 10 kHz), a tau_load that
        is not finite or below TAU_LOAD_MIN (2 ms), and for a run whose states or outputs are
        not finite (a diverged run; naming the first such state and time).
    """
    fault_list = _parse_faults(faults)
    if manoeuvre not in MANOEUVRES:
        raise InputError(f"unknown manoeuvre '{manoeuvre}'; known: {', '.join(MANOEUVRES)}",
                         channel="manoeuvre")
    if tyre_model not in md.TYRE_MODELS:
        raise InputError(f"tyre model must be 'mf', 'brush' or 'burckhardt', got "
                         f"'{tyre_model}'", channel="tyre-model")
    profile = _profile(noise, sensors)
    if profile is not None:
        task_rate = 1.0 / profile.task_period
        if rate_hz is not None and abs(float(rate_hz) - task_rate) > 1e-9 * task_rate:
            raise InputError(f"a production-profile log runs at its ESC task rate "
                             f"({task_rate:g} Hz, the profile's log.task_period_s); got "
                             f"rate {rate_hz} Hz: leave the rate out or change the profile",
                             channel="rate")
        rate_hz = task_rate
    elif rate_hz is None:
        rate_hz = 1000.0
    if not (RATE_MIN_HZ <= float(rate_hz) <= RATE_MAX_HZ):
        raise InputError(f"rate must be finite, in [{RATE_MIN_HZ:g}, {RATE_MAX_HZ:g}] Hz, got "
                         f"{rate_hz}", channel="rate")
    opts, man_opts = _split_options(dict(manoeuvre_options))
    veh = _resolve_vehicle(vehicle)
    if not opts.get("drag", True) or not opts.get("rolling_resistance", True):

        veh = dataclasses.replace(veh, cda=veh.cda if opts.get("drag", True) else 0.0,
                                  f_roll=veh.f_roll if opts.get("rolling_resistance", True)
                                  else 0.0)
    tyr = _resolve_tyre(tyre, veh)
    probe = build(manoeuvre, speed_kph, **man_opts)  # validates options; default road
    rd = load_road(road) if road is not None else (probe.road or load_road("asphalt_dry"))
    fz0 = _nominal_load(tyr)
    surf = surface_table(rd, tyre_model, mf_scale=lambda s: _mf_road_scale(tyr, s),
                         mf_peak=lambda sc: mf_longitudinal_peak(tyr.p, fz0, sc))
    if tyre_model == "brush":
        surf = _with_brush_table(tyr, surf, fz0)
    base_mu_star = float(surf[rd.base, md.S_MUSTAR])
    scn = build(manoeuvre, speed_kph, mu_star=base_mu_star, **man_opts)
    ctrl = _controls(scn, veh, opts, tyr, tyre_model)
    hydraulic = ctrl[ct.C_ABS_MODE] != ct.ABS_LEGACY
    fz_static = static_loads(veh)
    c_alpha = float(opts.get("c_alpha", _cornering_stiffness_per_load(tyr, float(
        fz_static.mean()))))
    plant = md.pack_params(veh, tyr.p, surf, tyre_model=tyre_model,
                           relaxation=bool(opts.get("relaxation", True)),
                           tau_load=_tau_load(opts), c_alpha=c_alpha,
                           aligning=bool(opts.get("aligning", True)),
                           brake_tau=_brake_tau(opts, hydraulic))
    x0 = md.initial_state(veh, scn.speed)
    extra_meta: dict = {}
    columns = _EXTRA_COLUMNS
    if profile is None:
        raw = run(x0, scn.duration, float(rate_hz), plant, rd, ctrl, scn.tables())
        _check_finite(raw)
        sensor_opts = SensorOptions(noise=noise, bias=dict(opts.get("bias", {})),
                                    quantisation=dict(opts.get("quantisation", {})),
                                    lowpass_hz=opts.get("lowpass_hz", LOWPASS_HZ))
        table = _table(raw, veh, tyr, tyre_model, surf, rate_hz, sensor_opts, seed, plant.pv)
    else:
        table, raw, extra_meta = _production_table(x0, scn, plant, rd, ctrl, veh, tyr,
                                                   tyre_model, surf, profile, seed, opts)
        noise = "production" if sensors is None else f"profile:{profile.name}"
        from contactpatch.bench.production import PRODUCTION_COLUMNS

        columns = {**_EXTRA_COLUMNS, **PRODUCTION_COLUMNS}
    meta = {
        "sample_rate_hz": float(rate_hz), "vehicle": _vehicle_dict(veh),
        "tyre_file": str(getattr(tyr.params, "path", veh.tyre_file)),
        "tyre_sha256": tyr.sha256, "tyre_model": tyre_model, "manoeuvre": manoeuvre,
        "settings": {"speed_kph": scn.speed * 3.6, "duration_s": scn.duration,
                     **{k: v for k, v in scn.settings.items()},
                     **{k: v for k, v in opts.items() if k != "controls"},
                     "abs": bool(ctrl[ct.C_ABS_ON]), "vdc": bool(ctrl[ct.C_VDC_ON]),
                     "abs_mode": ({v: k for k, v in ct.ABS_MODES.items()}[
                         int(ctrl[ct.C_ABS_MODE])] if ctrl[ct.C_ABS_ON] else "off"),
                     "integration": f"RK4, step {raw.h:.6g} s"},
        "seed": int(seed), "noise": noise, "road": rd.describe(),
        "columns": columns, **extra_meta,
    }
    if fault_list:
        from contactpatch.bench.faults import apply_faults

        table, records = apply_faults(table, fault_list, seed=seed, meta=meta)
        meta["faults"] = records
        meta["fault_spec"] = str(faults)
    return SimulationResult(table, meta, raw, plant, rd)


def _parse_faults(faults):
    """The parsed fault spec (checked before the run), or an empty list."""
    if faults is None:
        return []
    from contactpatch.bench.faults import parse_faults

    return parse_faults(faults)


def _profile(noise, sensors):
    """The sensor profile asked for, or None for 'none' / 'paper'."""
    from contactpatch.bench.profile import NOISE_MODES, SensorProfile, load_profile

    if noise not in NOISE_MODES:
        raise InputError(f"noise must be one of {', '.join(NOISE_MODES)}, got '{noise}'",
                         channel="noise")
    if sensors is not None:
        if noise not in ("none", "production"):
            raise InputError(f"a sensor profile file replaces --noise; got noise '{noise}' "
                             f"with it", channel="sensors")
        return sensors if isinstance(sensors, SensorProfile) else load_profile(sensors)
    return load_profile("production") if noise == "production" else None


def _production_table(x0, scn, plant, rd, ctrl, veh, tyr, tyre_model, surf, profile, seed,
                      opts):
    """The log of a production-profile run: integrated at h = task / n (n = the fewest steps
    that keep h <= 1 ms) and recorded at every step, the sensor chains on that grid, the table
    at the task instants (bench/production.py)."""
    from contactpatch.bench.production import apply_production, internal_steps

    for key in ("bias", "quantisation"):
        if opts.get(key):
            raise InputError(f"option '{key}' belongs to the none/paper sensors; a production "
                             f"profile sets its errors in its TOML", channel=key)
    n_task = internal_steps(profile.task_period)
    rate_int = n_task / profile.task_period
    # the duration the task-rate run records (its rows), so that the steps are the same
    duration = round(scn.duration / profile.task_period) * profile.task_period
    raw = run(x0, duration, rate_int, plant, rd, ctrl, scn.tables())
    _check_finite(raw)
    idx = np.arange(0, raw.t.size, n_task)
    logged = dataclasses.replace(raw, t=raw.t[idx], x=raw.x[idx], u=raw.u[idx], out=raw.out[idx],
                                 abs_active=raw.abs_active[idx],
                                 wheel_surface=raw.wheel_surface[idx])
    # the truth exactly as a noise='none' run at the task rate (same integration, same rows)
    table = _table(logged, veh, tyr, tyre_model, surf, 1.0 / profile.task_period,
                   SensorOptions(noise="none"), seed, plant.pv)
    actuator_on = plant.pv[md.P_TAU_BRAKE] > 0.0
    sensors, truth, draws = apply_production(raw, veh, rd, profile, seed, n_task, actuator_on)
    sensor_cols = [c for c in table.columns if not c.startswith("true_") and c != "t"]
    table = table.drop(columns=sensor_cols)
    cols = {"t": table["t"].to_numpy(), **sensors}
    cols.update({c: table[c].to_numpy() for c in table.columns if c != "t"})
    cols.update(truth)
    meta = {"sensor_profile": profile.to_dict(), "sensor_draws": draws,
            "integration_rate_hz": rate_int}
    return pd.DataFrame(cols), raw, meta


def _table(raw: RunArrays, veh, tyr, tyre_model, surf, rate_hz, sensor_opts, seed, plant_pv
           ) -> pd.DataFrame:
    """The log table (docs/contract.md columns), assembled in one pass (bench/_log_table.py)."""
    x, u, o = raw.x, raw.u, raw.out
    raw_brake_applied = plant_pv[md.P_TAU_BRAKE] > 0.0
    fz = o[:, md.O_FZ:md.O_FZ + 4]
    lam_star, mu_star = _true_peaks(tyre_model, tyr, surf, fz, raw.wheel_surface, x[:, md.VX])
    # the sensor channels' truth: (name, source, column, scale)
    sensor_spec = [
        ("steer_angle", lt.SRC_U, md.U_DELTA, 1.0),
        ("steering_wheel_angle", lt.SRC_U, md.U_DELTA, float(veh.steering_ratio)),
        ("yaw_rate", lt.SRC_X, md.R, 1.0), ("ax", lt.SRC_OUT, md.O_AX, 1.0),
        ("ay", lt.SRC_OUT, md.O_AY, 1.0),
        *[(f"omega_{w}", lt.SRC_X, md.OMEGA + i, 1.0) for i, w in enumerate(WHEELS)],
        *[(f"drive_torque_{w}", lt.SRC_U, md.U_DRIVE + i, 1.0) for i, w in enumerate(WHEELS)],
        # the torque the hydraulic actuator applies (what an ESC unit estimates from its wheel
        # pressures), not the controllers' command (raw.u)
        *[(f"brake_torque_{w}", lt.SRC_X, md.TB + i, 1.0) if raw_brake_applied else
          (f"brake_torque_{w}", lt.SRC_U, md.U_BRAKE + i, 1.0) for i, w in enumerate(WHEELS)],
        ("vx_ref", lt.SRC_X, md.VX, 1.0),
    ]
    given = None
    if not _ideal_sensors(sensor_opts):
        # noise 'none' without bias or step: the channels are the truth (gathered); otherwise
        # the sensor models run on the truth
        truth = {name: x[:, c] if s == lt.SRC_X else (o[:, c] if s == lt.SRC_OUT else u[:, c])
                 for name, s, c, _ in sensor_spec}
        truth["steering_wheel_angle"] = u[:, md.U_DELTA] * veh.steering_ratio
        given = apply_sensors(truth, float(rate_hz), sensor_opts, seed)
        sensor_spec = [(name, lt.SRC_GIVEN, 0, 1.0) for name, *_ in sensor_spec]
    spec = [("t", lt.SRC_T, 0, 1.0), *sensor_spec, ("true_vx", lt.SRC_X, md.VX, 1.0),
            ("true_vy", lt.SRC_X, md.VY, 1.0), ("true_yaw_rate", lt.SRC_X, md.R, 1.0),
            ("true_ax", lt.SRC_OUT, md.O_AX, 1.0), ("true_ay", lt.SRC_OUT, md.O_AY, 1.0)]
    for i, w in enumerate(WHEELS):
        spec += [(f"true_fx_{w}", lt.SRC_OUT, md.O_FX + i, 1.0),
                 (f"true_fy_{w}", lt.SRC_OUT, md.O_FY + i, 1.0),
                 (f"true_fz_{w}", lt.SRC_OUT, md.O_FZ + i, 1.0),
                 (f"true_kappa_{w}", lt.SRC_OUT, md.O_KAPPA + i, 1.0),
                 (f"true_alpha_{w}", lt.SRC_OUT, md.O_ALPHA + i, 1.0),
                 (f"true_mu_road_{w}", lt.SRC_MU_ROAD, i, 1.0),
                 (f"true_slip_peak_{w}", lt.SRC_LAM, i, 1.0),
                 (f"true_mu_peak_{w}", lt.SRC_MU, i, 1.0),
                 (f"true_abs_active_{w}", lt.SRC_ABS, i, 1.0)]
    return lt.gather_frame(spec, raw, surf[:, md.S_MU], lam_star, mu_star, given)


def _ideal_sensors(opts: SensorOptions) -> bool:
    """True if apply_sensors would return the true signals unchanged (bench/sensors.py)."""
    return (opts.noise == "none" and not opts.bias and not opts.quantisation
            and not opts.extra_noise)
