"""The bench's manoeuvres: names (the contract), defaults and options.

Each builder returns a :class:`Scenario`: initial speed, duration, driver tables (steer, brake
demand, target speed, or a path for the path follower), controller switches and the default
road. Angles are road-wheel steer [rad], positive to the left (ISO 8855); brake demand is the
deceleration [m/s^2] that the pedal's torque would give without wheel lock (torque = m a R,
split front/rear by the vehicle's brake share); speeds in m/s inside (``speed_kph`` at the edge).
All scenarios start straight at steady speed, so estimators can settle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from contactpatch.conventions import KPH, G
from contactpatch.errors import InputError

MANOEUVRES: dict[str, str] = {
    "step-steer": "ISO 7401 step steer, 100 km/h: steer ramps 0 -> 0.036 rad in 0.5 s from "
                  "t = 1 s (about 0.7 g), speed held (seed S1)",
    "brake-lane-change": "lane change while braking on a dry road from 100 km/h: steer "
                         "0.03 sin(pi (t - 1)) for one period, brake ramp to 0.5 g (seed S2)",
    "mu-split-lane-change": "lane change (steer 0.02 sin(pi (t - 1)), one period) on mu-split "
                            "(0.8 right / 0.3 left wheels), braking at 0.25 g from t = 1 s, "
                            "VDC active (seed S3)",
    "straight-braking": "ABS braking on a straight road (any --road) after 1.5 s at steady "
                        "speed; wheels reach lambda* after about 0.4 s, then ABS cycles",
    "split-mu-braking": "ISO 14512 straight braking on split mu (dry right / 0.3 left), "
                        "ABS on, a path follower holds the lane (driver=False: steer fixed)",
    "steady-circle": "ISO 4138 steady-state circular driving, constant-speed method: "
                     "80 km/h, steer increased slowly 0 -> 0.05 rad over 12 s",
    "sine-with-dwell": "ISO 19365 / FMVSS 126 sine with dwell, 80 km/h: 0.7 Hz sine, "
                       "500 ms dwell at the second peak, 0.08 rad road-wheel amplitude",
    "double-lane-change": "ISO 3888-1 double lane change at 80 km/h with a path follower",
    "quasi-static": "slow acceleration 10 -> 25 m/s at 0.75 m/s^2, then coast-down "
                    "(smart-tyre calibration run)",
    "accel-brake": "from rest: accelerate to 80 km/h, cruise, brake at 0.3 g to a stop, "
                   "stand still (smart-tyre dynamic run)",
    "drive-cycle": "90 s of ordinary driving at 50-100 km/h: accelerating, braking, lane "
                   "changes and bends at changing speeds, |a_y| up to 2.7 m/s^2 (the test of the "
                   "identification without a preamble)",
}
"""Manoeuvre name -> one-line description (``contactpatch manoeuvres`` lists these)."""


@dataclass(frozen=True)
class Scenario:
    """What the driver and the controllers do in one run (SI, ISO 8855).

    Attributes
    ----------
    name : str
        Manoeuvre name.
    speed : float [m/s]
        Initial speed.
    duration : float [s]
        Length of the run.
    steer : tuple of (t [s], delta [rad])
        Road-wheel steer table, positive left.
    brake : tuple of (t [s], demand [m/s^2])
        Braking-demand table (the deceleration without wheel lock), >= 0.
    speed_target : tuple of (t [s], v [m/s])
        Speed-controller target; < 0 coasts.
    path : tuple of (x [m], y [m]) or None
        Path for the path follower.
    abs_on, vdc_on : bool
        The controllers on or off.
    road : object
        Default road (None: the caller's road or dry asphalt).
    settings : dict
        The options the manoeuvre was built with.
    """

    name: str
    speed: float                       # initial speed [m/s]
    duration: float                    # [s]
    steer: tuple = ((0.0, 1.0), (0.0, 0.0))          # (t [s], delta [rad])
    brake: tuple = ((0.0, 1.0), (0.0, 0.0))          # (t [s], demand [m/s^2])
    speed_target: tuple = ((0.0, 1.0), (-1.0, -1.0))  # (t [s], v [m/s]); < 0 coasts
    path: tuple | None = None                         # (x [m], y [m]) for the path follower
    abs_on: bool = True
    vdc_on: bool = False
    road: object = None                # default road (None: --road or asphalt_dry)
    settings: dict = field(default_factory=dict)

    def tables(self) -> dict:
        """The driver tables as float arrays for the integration kernel.

        Returns
        -------
        dict of str to tuple of numpy.ndarray
            'steer', 'brake', 'speed' as (t, value) and the path 'path_x', 'path_y'.
        """
        def arr(pair):
            return tuple(np.ascontiguousarray(a, dtype=float) for a in pair)
        path = self.path if self.path is not None else ((0.0, 1.0), (0.0, 0.0))
        px, py = arr(path)
        return {"steer": arr(self.steer), "brake": arr(self.brake),
                "speed": arr(self.speed_target), "path_x": px, "path_y": py}


def _opts(options: dict, defaults: dict, name: str) -> dict:
    unknown = set(options) - set(defaults)
    if unknown:
        raise InputError(f"manoeuvre '{name}' has no option '{sorted(unknown)[0]}' (options: "
                         f"{', '.join(sorted(defaults))})", channel=name)
    out = {**defaults, **options}
    for k, v in out.items():
        if isinstance(defaults[k], float) and not isinstance(v, bool):
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                raise InputError(f"option '{k}' of '{name}' must be a number", channel=k) from None
    return out


SPEED_MAX_KPH = 400.0
"""Largest initial/cruise speed [km/h] a manoeuvre accepts: above a road car's top speed (and
beyond it the tyre data and the drag model are extrapolated far outside their range)."""


def _speed(speed_kph, default_kph):
    v = default_kph if speed_kph is None else float(speed_kph)
    if not v > 0.0 or not math.isfinite(v):
        raise InputError(f"speed must be > 0 km/h, got {speed_kph}", channel="speed-kph")
    if v > SPEED_MAX_KPH:
        raise InputError(f"speed must be <= {SPEED_MAX_KPH:g} km/h, got {speed_kph}",
                         channel="speed-kph")
    return v * KPH


def _hold(v, duration):
    return ((0.0, duration + 1.0), (v, v))


def _step_steer(speed_kph=None, **o):
    """S1 (docs/methods.md §H): steer 0 -> amplitude in ramp_s from t_start; speed held."""
    o = _opts(o, {"amplitude": 0.036, "t_start": 1.0, "ramp_s": 0.5, "duration": 5.0,
                  "hold_speed": True}, "step-steer")
    v = _speed(speed_kph, 100.0)
    t0, a = o["t_start"], o["amplitude"]
    return Scenario(
        "step-steer", v, o["duration"],
        steer=((0.0, t0, t0 + o["ramp_s"], o["duration"] + 1), (0.0, 0.0, a, a)),
        speed_target=_hold(v if o["hold_speed"] else -1.0, o["duration"]), settings=o)


def _sine_period(t0, amp, period, n=64):
    ts = t0 + np.linspace(0.0, period, n)
    return ts, amp * np.sin(2 * np.pi * (ts - t0) / period)


def _braked_lane_change(name, v, o, t_brake, **extra):
    """One sine period of steer from t_start; a brake ramp to decel_g from t_brake."""
    ts, ds = _sine_period(o["t_start"], o["amplitude"], o["period_s"])
    d = o["duration"]
    return Scenario(
        name, v, d, steer=(np.r_[0.0, ts, d + 1], np.r_[0.0, ds, 0.0]),
        brake=((0.0, t_brake, t_brake + o["brake_ramp_s"], d + 1),
               (0.0, 0.0, o["decel_g"] * G, o["decel_g"] * G)),
        settings=o, **extra)


def _brake_lane_change(speed_kph=None, **o):
    """S2: steer amplitude sin(pi (t - t_start)) for one period, brake ramp to decel_g."""
    o = _opts(o, {"amplitude": 0.03, "t_start": 1.0, "period_s": 2.0, "decel_g": 0.5,
                  "brake_ramp_s": 0.5, "duration": 5.0}, "brake-lane-change")
    return _braked_lane_change("brake-lane-change", _speed(speed_kph, 100.0), o, o["t_start"])


def _mu_split_lane_change(speed_kph=None, **o):
    """S3: lane change on a wheel-side mu-split, braking at decel_g from t_brake, VDC on."""
    from contactpatch.bench.road import mu_split

    o = _opts(o, {"amplitude": 0.02, "t_start": 1.0, "period_s": 2.0, "decel_g": 0.25,
                  "t_brake": 1.0, "brake_ramp_s": 0.3, "mu_left": 0.3, "mu_right": 0.8,
                  "duration": 5.0}, "mu-split-lane-change")
    return _braked_lane_change("mu-split-lane-change", _speed(speed_kph, 100.0), o,
                               o["t_brake"], vdc_on=True,
                               road=mu_split(o["mu_left"], o["mu_right"], by="wheel-side"))


def _straight_braking(speed_kph=None, *, mu_star=1.17, **o):
    """ABS braking: steady for t_brake, then a pedal ramp that reaches lambda* in ~0.4 s.

    The demand ramps to ``overshoot`` times mu* g in ``ramp_s`` and stays there; mu* is the
    road's peak friction (passed in by simulate), so the time to lock is the same on every
    surface.
    """
    o = _opts(o, {"t_brake": 1.5, "ramp_s": 0.55, "overshoot": 1.6, "duration": 0.0},
              "straight-braking")
    v = _speed(speed_kph, 80.0)
    tb = o["t_brake"]
    d = o["duration"] or min(tb + v / (0.85 * mu_star * G) + 0.5, 8.0)
    a_max = o["overshoot"] * mu_star * G
    return Scenario(
        "straight-braking", v, d,
        brake=((0.0, tb, tb + o["ramp_s"], d + 1), (0.0, 0.0, a_max, a_max)),
        speed_target=((0.0, tb, tb + 1e-6, d + 1), (v, v, -1.0, -1.0)), settings=o)


def _split_mu_braking(speed_kph=None, *, mu_star=1.17, **o):
    """ISO 14512: straight-line braking on split mu (by road side, split line at y = 0)."""
    from contactpatch.bench.road import mu_split

    o = _opts(o, {"t_brake": 1.0, "ramp_s": 0.3, "decel_g": 1.2, "mu_left": 0.3,
                  "mu_right": 1.0, "duration": 4.0, "vdc": False, "driver": True},
              "split-mu-braking")
    v = _speed(speed_kph, 100.0)
    tb, d = o["t_brake"], o["duration"]
    a = o["decel_g"] * G
    return Scenario(
        "split-mu-braking", v, d,
        brake=((0.0, tb, tb + o["ramp_s"], d + 1), (0.0, 0.0, a, a)),
        speed_target=((0.0, tb, tb + 1e-6, d + 1), (v, v, -1.0, -1.0)),
        path=((0.0, 1e4), (0.0, 0.0)) if o["driver"] else None,
        vdc_on=bool(o["vdc"]), road=mu_split(o["mu_left"], o["mu_right"], by="road"),
        settings=o)


def _steady_circle(speed_kph=None, **o):
    """ISO 4138 constant-speed method: steer rises linearly from 0 at t_start to amplitude."""
    o = _opts(o, {"amplitude": 0.05, "t_start": 1.0, "duration": 13.0}, "steady-circle")
    v = _speed(speed_kph, 80.0)
    d = o["duration"]
    return Scenario(
        "steady-circle", v, d,
        steer=((0.0, o["t_start"], d, d + 1), (0.0, 0.0, o["amplitude"], o["amplitude"])),
        speed_target=_hold(v, d), settings=o)


def _sine_with_dwell(speed_kph=None, **o):
    """ISO 19365: 0.7 Hz sine, dwell of dwell_s at the second (negative) peak, coasting."""
    o = _opts(o, {"amplitude": 0.08, "frequency_hz": 0.7, "dwell_s": 0.5, "t_start": 1.0,
                  "duration": 5.0, "vdc": False}, "sine-with-dwell")
    v = _speed(speed_kph, 80.0)
    f, a, t0, dw, d = (o["frequency_hz"], o["amplitude"], o["t_start"], o["dwell_s"],
                       o["duration"])
    t1 = np.linspace(0.0, 0.75 / f, 48)
    t2 = np.linspace(0.75 / f, 1.0 / f, 16)
    ts = np.r_[0.0, t0 + t1, t0 + dw + t2, d + 1]
    ds = np.r_[0.0, a * np.sin(2 * np.pi * f * t1), a * np.sin(2 * np.pi * f * t2), 0.0]
    return Scenario("sine-with-dwell", v, d, steer=(ts, ds), vdc_on=bool(o["vdc"]),
                    settings=o)


def _iso3888_path(offset, lead_in):
    """ISO 3888-1 centre line: 15 m lane, 30 m change, 25 m lane, 25 m change, 30 m lane."""
    x = [0.0, lead_in + 15.0]
    y = [0.0, 0.0]
    def blend(x0, length, y0, y1):
        s = np.linspace(0.0, 1.0, 40)[1:]
        x.extend(x0 + s * length)
        y.extend(y0 + (y1 - y0) * (1 - np.cos(np.pi * s)) / 2)
    blend(lead_in + 15.0, 30.0, 0.0, offset)
    x.append(lead_in + 70.0)
    y.append(offset)
    blend(lead_in + 70.0, 25.0, offset, 0.0)
    x.append(lead_in + 125.0 + 1000.0)
    y.append(0.0)
    return np.array(x), np.array(y)


def _double_lane_change(speed_kph=None, **o):
    """ISO 3888-1 with a pure-pursuit path follower, speed held."""
    o = _opts(o, {"offset_m": 3.5, "lead_in_m": 30.0, "duration": 0.0}, "double-lane-change")
    v = _speed(speed_kph, 80.0)
    px, py = _iso3888_path(o["offset_m"], o["lead_in_m"])
    d = o["duration"] or min((o["lead_in_m"] + 135.0) / v + 0.5, 12.0)
    return Scenario("double-lane-change", v, d, path=(px, py), speed_target=_hold(v, d),
                    settings=o)


def _quasi_static(speed_kph=None, **o):
    """Slow acceleration v_start -> v_end [m/s] at accel [m/s^2], then coast for coast_s."""
    o = _opts(o, {"v_start": 10.0, "v_end": 25.0, "accel": 0.75, "hold_s": 2.0,
                  "coast_s": 12.0}, "quasi-static")
    if speed_kph is not None:
        o["v_end"] = _speed(speed_kph, 90.0)
    v0, v1 = o["v_start"], o["v_end"]
    t_acc = o["hold_s"] + (v1 - v0) / o["accel"]
    d = t_acc + o["coast_s"]
    return Scenario(
        "quasi-static", v0, d,
        speed_target=((0.0, o["hold_s"], t_acc, t_acc + 1e-6, d + 1), (v0, v0, v1, -1, -1)),
        settings=o)


def _accel_brake(speed_kph=None, **o):
    """From rest: speed target rises at accel to speed_kph, cruise, brake at decel_g, stop."""
    o = _opts(o, {"accel": 2.5, "cruise_s": 3.0, "decel_g": 0.3, "stand_s": 1.5,
                  "t_start": 0.5}, "accel-brake")
    v = _speed(speed_kph, 80.0)
    t1 = o["t_start"] + v / o["accel"]
    t2 = t1 + o["cruise_s"]
    a = o["decel_g"] * G
    t3 = t2 + v / (0.9 * a)
    d = t3 + o["stand_s"]
    return Scenario(
        "accel-brake", 0.0, d,
        speed_target=((0.0, o["t_start"], t1, t2, t2 + 1e-6, d + 1), (0.0, 0.0, v, v, -1, -1)),
        brake=((0.0, t2, t2 + 0.5, d + 1), (0.0, 0.0, a, a)), settings=o)


DRIVE_CYCLE_EVENTS = (
    # (t [s], kind, length [s], a_y [m/s^2]): kind "lc" one sine period of steer (a lane
    # change), "bend" a raised-cosine ramp in, hold, ramp out (ramps of a quarter of the length)
    (11.0, "lc", 3.0, 2.0), (15.5, "bend", 6.0, 2.0), (29.0, "lc", 2.0, 1.5),
    (32.0, "lc", 2.0, -1.5), (35.0, "bend", 5.0, -2.5), (40.5, "bend", 4.0, 1.8),
    (51.0, "lc", 1.5, 1.2), (53.5, "lc", 4.0, -2.0), (63.0, "bend", 7.0, 2.5),
    (70.5, "lc", 2.5, -1.5), (79.0, "bend", 5.0, -2.0), (84.5, "lc", 3.0, 1.5),
)
"""Steering events of ``drive-cycle``, each sized for its lateral acceleration at the planned
speed (:func:`_drive_cycle`)."""
DRIVE_CYCLE_SPEED = ((0.0, 16.7), (3.0, 16.7), (10.0, 27.8), (24.0, 27.8), (28.0, 20.0),
                     (44.0, 20.0), (48.5, 25.0), (57.0, 25.0), (60.5, 17.0), (72.0, 17.0),
                     (77.0, 22.5), (87.0, 22.5), (90.0, 13.5))
"""(t [s], planned speed [m/s]) of ``drive-cycle`` at the default 60 km/h start, the braking
phases included; the speeds scale with ``speed_kph``."""
DRIVE_CYCLE_BRAKE = ((24.0, 28.0, 2.0), (57.0, 60.5, 2.5), (87.0, 90.0, 3.0))
"""(t_start [s], t_end [s], demand [m/s^2]) of the straight braking phases of ``drive-cycle``."""
DRIVE_CYCLE_MARGIN = 2.0
"""How far the speed target stays below the planned speed while braking [m/s], so that the
speed controller lifts off (drive torque 0) rather than drives against the brake."""


def _drive_cycle_speed(tg, scale, brake):
    """Speed target on the grid tg [s]: the planned speeds (1 s moving average, so that the
    drive torque has no steps), minus a margin that lifts the throttle over the 0.6 s before
    each braking, holds it off while braking and gives it back over 3 s after."""
    st, sv = np.array(DRIVE_CYCLE_SPEED, float).T
    plan = np.interp(tg, st, sv * scale)
    n = int(round(1.0 / (tg[1] - tg[0])))
    pad = np.r_[np.full(n // 2, plan[0]), plan, np.full(n - n // 2 - 1, plan[-1])]
    plan = np.convolve(pad, np.ones(n) / n, mode="valid")
    margin = np.zeros_like(tg)
    for t0, t1, _ in brake:
        knots = ([t0 - 0.6, t0, t0 + 0.5, t1, t1 + 3.0], [0.0, 0.2, DRIVE_CYCLE_MARGIN,
                                                          DRIVE_CYCLE_MARGIN, 0.0])
        margin = np.maximum(margin, np.interp(tg, *knots, left=0.0, right=0.0))
    return plan, plan - margin


def _drive_cycle(speed_kph=None, **o):
    """Ordinary driving: speed changes on the straights, steering at (nearly) steady speed.

    The steer of an event of lateral acceleration a_y at speed v is a_y (L/v^2 + K) rad with
    L = 2.39 m and K = 0.0018 rad s^2/m (the default sedan's wheelbase and understeer at
    these levels, from ``step-steer``), times ``ay_scale``; brake ramps of 0.4 s; the speed
    target of :func:`_drive_cycle_speed` (no coasting: the drive torque has no steps).
    """
    o = _opts(o, {"ay_scale": 1.0, "decel_scale": 1.0, "duration": 90.0}, "drive-cycle")
    scale = _speed(speed_kph, 60.0) / 16.7
    d = o["duration"]
    tg = np.arange(0.0, d + 1.0, 0.02)
    plan, target = _drive_cycle_speed(tg, scale, DRIVE_CYCLE_BRAKE)
    delta = np.zeros_like(tg)
    for t0, kind, length, ay in DRIVE_CYCLE_EVENTS:
        v = float(np.interp(t0, tg, plan))
        amp = o["ay_scale"] * ay * (2.39 / v**2 + 0.0018)
        x = (tg - t0) / length
        inside = (x >= 0) & (x <= 1)
        if kind == "lc":
            delta += np.where(inside, amp * np.sin(2 * np.pi * x), 0.0)
        else:
            ramp = np.clip(np.minimum(x, 1 - x) * 4, 0.0, 1.0)
            delta += np.where(inside, amp * 0.5 * (1 - np.cos(np.pi * ramp)), 0.0)
    bt, bv = [0.0], [0.0]
    for t0, t1, a in DRIVE_CYCLE_BRAKE:
        a *= o["decel_scale"]
        bt += [t0, t0 + 0.4, t1 - 0.4, t1]
        bv += [0.0, a, a, 0.0]
    bt.append(d + 2.0)
    bv.append(0.0)
    keep = np.array(bt) < d + 1.0
    keep[-1] = True
    return Scenario("drive-cycle", float(plan[0]), d, steer=(tg, delta),
                    brake=(np.array(bt)[keep], np.array(bv)[keep]),
                    speed_target=(tg, target), settings=o)


BUILDERS = {
    "step-steer": _step_steer,
    "brake-lane-change": _brake_lane_change,
    "mu-split-lane-change": _mu_split_lane_change,
    "straight-braking": _straight_braking,
    "split-mu-braking": _split_mu_braking,
    "steady-circle": _steady_circle,
    "sine-with-dwell": _sine_with_dwell,
    "double-lane-change": _double_lane_change,
    "quasi-static": _quasi_static,
    "accel-brake": _accel_brake,
    "drive-cycle": _drive_cycle,
}
NEEDS_MU_STAR = {"straight-braking", "split-mu-braking"}


PREAMBLE_S = 4.0
"""Length [s] of the parameter-identification preamble (option ``preamble="identification"``)."""
PREAMBLE_TONES = ((0.008, 0.6), (0.004, 1.9))
"""Steer of the preamble's second half, (amplitude [rad], frequency [Hz]): two tones, as
contactpatch.estimators.parameters.PREAMBLE_TONES (one tone does not separate Cf, Cr, Lf)."""


def with_identification_preamble(scn: Scenario) -> Scenario:
    """A scenario after a 4 s identification preamble (docs/methods.md §D, two-tone steer).

    2 s accelerating at 2 m/s^2 from v0 - 4 m/s to v0, then 2 s at v0 with the steer of
    PREAMBLE_TONES; the manoeuvre's own tables follow, shifted by 4 s.

    Parameters
    ----------
    scn : Scenario
        The manoeuvre (not a path follower).

    Returns
    -------
    Scenario
        The longer scenario, starting at v0 - 4 m/s.

    Raises
    ------
    InputError
        For a manoeuvre that follows a path.
    """
    import dataclasses

    t_pre, v0 = PREAMBLE_S, scn.speed

    def shift(pair, pre_t, pre_v):
        return (np.r_[pre_t, np.asarray(pair[0], float) + t_pre],
                np.r_[pre_v, np.asarray(pair[1], float)])

    tau = np.linspace(0.0, 2.0, 201)[:-1]
    tones = sum(a * np.sin(2 * np.pi * f * tau) for a, f in PREAMBLE_TONES)
    steer = shift(scn.steer, np.r_[0.0, 2.0 - 1e-3, 2.0 + tau], np.r_[0.0, 0.0, tones])
    brake = shift(scn.brake, [0.0, t_pre - 1e-3], [0.0, 0.0])
    speed = shift(scn.speed_target, [0.0, 2.0, t_pre - 1e-3], [v0 - 4.0, v0, v0])
    if scn.path is not None:
        raise InputError(f"manoeuvre '{scn.name}' follows a path: no identification preamble",
                         channel="preamble")
    return dataclasses.replace(scn, speed=v0 - 4.0, duration=scn.duration + t_pre,
                               steer=steer, brake=brake, speed_target=speed,
                               settings={**scn.settings, "preamble": "identification"})


def build(name: str, speed_kph=None, mu_star: float = 1.17, **options) -> Scenario:
    """The scenario of a named manoeuvre.

    Parameters
    ----------
    name : str
        A name of :data:`MANOEUVRES`.
    speed_kph : float or None [km/h]
        Initial (or cruise) speed; None: the manoeuvre's default.
    mu_star : float [-]
        Peak friction of the road (the braking manoeuvres scale their pedal to it).
    **options
        The manoeuvre's options (``amplitude=0.03`` ...); ``preamble="identification"`` (any
        manoeuvre) prepends :func:`with_identification_preamble`.

    Returns
    -------
    Scenario
        The driver's and the controllers' tables.

    Raises
    ------
    InputError
        Naming the choices, for an unknown manoeuvre, option or preamble, or a bad speed.
    """
    if name not in BUILDERS:
        raise InputError(f"unknown manoeuvre '{name}'; known: {', '.join(MANOEUVRES)}",
                         channel="manoeuvre")
    preamble = options.pop("preamble", None)
    if preamble not in (None, False, "none", True, "identification"):
        raise InputError(f"preamble must be 'identification' or none, got '{preamble}'",
                         channel="preamble")
    if name in NEEDS_MU_STAR:
        scn = BUILDERS[name](speed_kph, mu_star=mu_star, **options)
    else:
        scn = BUILDERS[name](speed_kph, **options)
    if preamble in (True, "identification"):
        scn = with_identification_preamble(scn)
    return scn
