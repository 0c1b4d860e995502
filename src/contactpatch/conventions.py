"""Axes, wheel order, slip definitions, channel names and unit conversions.

Binding for the whole package (see docs/contract.md, "Conventions"):

* SI units inside (m, s, N, rad, kg). Degrees, km/h, bar and % only at the edges.
* Vehicle axes ISO 8855: x forward, y left, z up; yaw rate positive counter-clockwise seen
  from above.
* Tyre axes ISO-W (TYDEX W, as in MF-Tyre/MFeval): x forward in the wheel plane, y left,
  z up; forces on the tyre from the road.
* Longitudinal slip ``kappa = (omega*Re - vx)/max(|vx|, v_min)``: positive when driving,
  -1 for a locked wheel. Braking slip ``lam = -kappa`` (Savaresi & Tanelli).
* Slip angle ``tan(alpha) = vy/|vx|`` of the wheel centre in wheel axes: positive alpha gives
  negative Fy.
* Inclination gamma: rotation of the wheel about its x axis, positive when the wheel top leans
  to the right (-y) seen from behind (ISO-W and SAE alike).
* Wheel order FL, FR, RL, RR = 0..3; channel suffixes ``fl fr rl rr``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

G = 9.80665
"""Standard gravity [m/s^2]."""

V_MIN_SLIP = 1.0
"""Speed floor [m/s] in the slip denominators, so that slip stays finite at standstill."""


class Wheel(IntEnum):
    """Wheel index in every 4-vector of the package."""

    FL = 0
    FR = 1
    RL = 2
    RR = 3


WHEELS: tuple[str, ...] = ("fl", "fr", "rl", "rr")
"""Channel suffixes in wheel order."""

FRONT = (Wheel.FL, Wheel.FR)
"""Front axle wheels."""
REAR = (Wheel.RL, Wheel.RR)
"""Rear axle wheels."""
LEFT = (Wheel.FL, Wheel.RL)
"""Left side wheels (+y, ISO 8855)."""
RIGHT = (Wheel.FR, Wheel.RR)
"""Right side wheels."""


def wheel_channels(stem: str) -> list[str]:
    """The four channel names of a per-wheel quantity, in wheel order.

    Parameters
    ----------
    stem : str
        Channel stem, e.g. ``"omega"``.

    Returns
    -------
    list of str
        ``[stem_fl, stem_fr, stem_rl, stem_rr]``.
    """
    return [f"{stem}_{w}" for w in WHEELS]


# ---------------------------------------------------------------------------------------------
# Slip definitions (scalar or numpy arrays)
# ---------------------------------------------------------------------------------------------


def longitudinal_slip(omega, radius, vx, v_min: float = V_MIN_SLIP):
    """Longitudinal slip, ISO-W: ``kappa = (omega*radius - vx)/max(|vx|, v_min)``.

    Parameters
    ----------
    omega : float or numpy.ndarray [rad/s]
        Wheel angular speed, positive rolling forward.
    radius : float or numpy.ndarray [m]
        Effective rolling radius.
    vx : float or numpy.ndarray [m/s]
        Wheel-centre speed along the wheel x axis, positive forward.
    v_min : float [m/s]
        Floor of the denominator, so that slip stays finite at standstill.

    Returns
    -------
    float or numpy.ndarray [-]
        kappa, positive when driving, -1 for a locked wheel moving forward.
    """
    return (np.asarray(omega) * radius - vx) / np.maximum(np.abs(vx), v_min)


def braking_slip(omega, radius, v, v_min: float = V_MIN_SLIP):
    """Braking slip of Savaresi & Tanelli: ``lambda = (v - omega*R)/max(v, omega*R, v_min)``.

    Parameters
    ----------
    omega : float or numpy.ndarray [rad/s]
        Wheel angular speed, positive rolling forward; omega R is the circumferential speed.
    radius : float or numpy.ndarray [m]
        Effective rolling radius R.
    v : float or numpy.ndarray [m/s]
        Wheel-centre speed, positive forward.
    v_min : float [m/s]
        Floor of the denominator.

    Returns
    -------
    float or numpy.ndarray [-]
        lambda, positive when braking, 1 for a locked wheel, in [-1, 1] for v >= 0.
    """
    wr = np.asarray(omega) * radius
    return (v - wr) / np.maximum(np.maximum(v, wr), v_min)


def slip_angle(vy, vx, v_min: float = 0.0):
    """Slip angle, ISO-W: ``alpha = atan(vy/max(|vx|, v_min))``.

    Parameters
    ----------
    vy : float or numpy.ndarray [m/s]
        Wheel-centre lateral velocity in wheel axes, positive to the left.
    vx : float or numpy.ndarray [m/s]
        Wheel-centre longitudinal velocity in wheel axes, positive forward.
    v_min : float [m/s]
        Floor of ``|vx|``.

    Returns
    -------
    float or numpy.ndarray [rad]
        alpha, positive when the wheel centre moves to its left; a positive alpha gives a
        negative (rightward) lateral force.
    """
    return np.arctan2(vy, np.maximum(np.abs(vx), v_min))


# ---------------------------------------------------------------------------------------------
# SAE <-> ISO-W for tyre quantities
# ---------------------------------------------------------------------------------------------
# SAE J670 tyre axes: x forward, y right, z down, i.e. ISO-W rotated by 180 deg about x.
# Vectors and pseudovectors both keep their x component and flip y and z. An angle about z
# (slip angle) flips sign; the inclination angle is about x and keeps its sign; slip ratio is a
# ratio of speeds along x and keeps its sign.


@dataclass(frozen=True)
class TyreQuantities:
    """Tyre forces, moments, slips and angles in one axis system (ISO-W or SAE J670).

    Parameters
    ----------
    fx : float or numpy.ndarray [N]
        Longitudinal force on the tyre from the road.
    fy : float or numpy.ndarray [N]
        Lateral force.
    fz : float or numpy.ndarray [N]
        Vertical force.
    mx : float or numpy.ndarray [N m]
        Overturning moment.
    my : float or numpy.ndarray [N m]
        Rolling-resistance moment.
    mz : float or numpy.ndarray [N m]
        Self-aligning moment.
    kappa : float or numpy.ndarray [-]
        Longitudinal slip.
    alpha : float or numpy.ndarray [rad]
        Slip angle.
    gamma : float or numpy.ndarray [rad]
        Inclination angle.
    """

    fx: object = 0.0
    fy: object = 0.0
    fz: object = 0.0
    mx: object = 0.0
    my: object = 0.0
    mz: object = 0.0
    kappa: object = 0.0
    alpha: object = 0.0
    gamma: object = 0.0


def sae_to_iso_w(q: TyreQuantities) -> TyreQuantities:
    """Tyre quantities from SAE J670 tyre axes to ISO-W (TYDEX W).

    Parameters
    ----------
    q : TyreQuantities
        Forces, moments, slips and angles in SAE J670 tyre axes (y right, z down).

    Returns
    -------
    TyreQuantities
        The same in ISO-W: the y and z components and the slip angle change sign; the x
        components, kappa and gamma keep theirs.
    """
    return _rotate_about_x(q)


def iso_w_to_sae(q: TyreQuantities) -> TyreQuantities:
    """Tyre quantities from ISO-W (TYDEX W) to SAE J670 tyre axes.

    Parameters
    ----------
    q : TyreQuantities
        In ISO-W axes (y left, z up).

    Returns
    -------
    TyreQuantities
        In SAE axes; the same rotation by 180 deg about x as :func:`sae_to_iso_w`.
    """
    return _rotate_about_x(q)


def _rotate_about_x(q: TyreQuantities) -> TyreQuantities:
    neg = np.negative
    return TyreQuantities(
        fx=q.fx, fy=neg(q.fy), fz=neg(q.fz),
        mx=q.mx, my=neg(q.my), mz=neg(q.mz),
        kappa=q.kappa, alpha=neg(q.alpha), gamma=q.gamma,
    )


# ---------------------------------------------------------------------------------------------
# Unit conversions (edges only)
# ---------------------------------------------------------------------------------------------

KPH = 1.0 / 3.6
"""1 km/h in m/s."""
DEG = math.pi / 180.0
"""1 degree in rad."""
BAR = 1.0e5
"""1 bar in Pa."""
PSI = 6894.757293168
"""1 psi in Pa."""

UNIT_TO_SI: dict[str, tuple[float, str]] = {
    # unit: (factor to SI, SI unit)
    "m": (1.0, "m"), "mm": (1e-3, "m"), "cm": (1e-2, "m"), "km": (1e3, "m"),
    "in": (0.0254, "m"), "inch": (0.0254, "m"),
    "s": (1.0, "s"), "ms": (1e-3, "s"), "us": (1e-6, "s"), "min": (60.0, "s"), "h": (3600.0, "s"),
    "m/s": (1.0, "m/s"), "km/h": (KPH, "m/s"), "kph": (KPH, "m/s"), "mph": (0.44704, "m/s"),
    "m/s^2": (1.0, "m/s^2"), "m/s2": (1.0, "m/s^2"), "g": (G, "m/s^2"),
    "rad": (1.0, "rad"), "deg": (DEG, "rad"),
    "rad/s": (1.0, "rad/s"), "deg/s": (DEG, "rad/s"), "rpm": (2 * math.pi / 60, "rad/s"),
    "rad/s^2": (1.0, "rad/s^2"), "deg/s^2": (DEG, "rad/s^2"),
    "N": (1.0, "N"), "kN": (1e3, "N"), "lbf": (4.4482216152605, "N"),
    "N*m": (1.0, "N*m"), "Nm": (1.0, "N*m"), "N.m": (1.0, "N*m"), "kN*m": (1e3, "N*m"),
    "Pa": (1.0, "Pa"), "kPa": (1e3, "Pa"), "bar": (BAR, "Pa"), "psi": (PSI, "Pa"),
    "kg": (1.0, "kg"), "kg*m^2": (1.0, "kg*m^2"), "kgm2": (1.0, "kg*m^2"),
    "1": (1.0, "1"), "-": (1.0, "1"), "%": (0.01, "1"), "V": (1.0, "V"),
}


def to_si(value, unit: str):
    """A value converted to SI.

    Parameters
    ----------
    value : float or array_like [unit]
        The value in ``unit``.
    unit : str
        A key of :data:`UNIT_TO_SI`.

    Returns
    -------
    float or numpy.ndarray [SI unit]
        ``value`` times the unit's factor.

    Raises
    ------
    KeyError
        For an unknown unit.
    """
    factor, _ = UNIT_TO_SI[unit]
    return np.asarray(value, dtype=float) * factor if not np.isscalar(value) else value * factor


def kph_to_mps(v_kph):
    """A speed in km/h converted to m/s.

    Parameters
    ----------
    v_kph : float or numpy.ndarray [km/h]
        Speed as a user gives it, e.g. the ``--speed-kph`` option.

    Returns
    -------
    float or numpy.ndarray [m/s]
        The speed in SI units, ``v_kph / 3.6``.
    """
    return v_kph * KPH


def mps_to_kph(v):
    """A speed in m/s converted to km/h.

    Parameters
    ----------
    v : float or numpy.ndarray [m/s]
        Speed.

    Returns
    -------
    float or numpy.ndarray [km/h]
        For display: ``3.6 v``.
    """
    return v / KPH


# ---------------------------------------------------------------------------------------------
# Channel names of the log-table contract
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ChannelInfo:
    """Unit, frame and sign of one contract column.

    Parameters
    ----------
    unit : str
        SI unit (``"1"`` for dimensionless).
    frame : str
        Axis system or frame the value is given in.
    sign : str
        What a positive value means.
    """

    unit: str
    frame: str
    sign: str


_W = "(fl|fr|rl|rr)"
_CHANNEL_PATTERNS: list[tuple[str, ChannelInfo]] = [
    (r"t", ChannelInfo("s", "-", "time since start, strictly increasing")),
    (r"steer_angle", ChannelInfo("rad", "ISO 8855", "road-wheel steer, positive to the left")),
    (r"steering_wheel_angle", ChannelInfo("rad", "ISO 8855", "positive to the left")),
    (r"yaw_rate", ChannelInfo("rad/s", "ISO 8855 body", "positive counter-clockwise from above")),
    (r"ax", ChannelInfo("m/s^2", "ISO 8855 body, at CoG", "positive forward")),
    (r"ay", ChannelInfo("m/s^2", "ISO 8855 body, at CoG", "positive to the left")),
    (rf"omega_{_W}", ChannelInfo("rad/s", "wheel", "positive rolling forward")),
    (rf"drive_torque_{_W}", ChannelInfo("N*m", "wheel", "positive forward")),
    (rf"brake_torque_{_W}", ChannelInfo("N*m", "wheel", "magnitude, >= 0")),
    (r"vx_ref", ChannelInfo("m/s", "ISO 8855 body", "positive forward")),
    (rf"encoder_{_W}", ChannelInfo("V", "-", "48-tooth encoder sinusoid")),
    (rf"tyre_accel_{_W}", ChannelInfo("m/s^2", "tyre carcass, radial", "positive outward")),
    (r"(true|est)_vx", ChannelInfo("m/s", "ISO 8855 body", "positive forward")),
    (r"(true|est)_vy", ChannelInfo("m/s", "ISO 8855 body", "positive to the left")),
    (r"true_yaw_rate", ChannelInfo("rad/s", "ISO 8855 body", "positive counter-clockwise")),
    (rf"(true|est)_fx_{_W}", ChannelInfo("N", "ISO-W, wheel frame", "positive traction")),
    (rf"(true|est)_fy_{_W}", ChannelInfo("N", "ISO-W, wheel frame", "positive to the left")),
    (r"est_fy_(front|rear)", ChannelInfo("N", "axle sum, wheel frames", "positive to the left")),
    (rf"(true|est)_fz_{_W}", ChannelInfo("N", "ISO-W", "normal load, positive")),
    (rf"(true|est)_kappa_{_W}", ChannelInfo("1", "ISO-W", "positive driving, -1 locked")),
    (rf"true_alpha_{_W}", ChannelInfo("rad", "ISO-W", "positive alpha gives negative Fy")),
    (rf"true_mu_road_{_W}", ChannelInfo("1", "-", "road friction scale at the wheel")),
    (rf"(true|est)_slip_peak_{_W}", ChannelInfo("1", "braking slip", "lambda*, positive")),
    (rf"(true|est)_mu_peak_{_W}", ChannelInfo("1", "-", "mu*, positive")),
    (rf"true_abs_active_{_W}", ChannelInfo("1", "-", "1 while ABS modulates the wheel")),
    (r"est_forces_valid", ChannelInfo("1", "-", "False where the force update was skipped "
                                      "(invalid sample; estimates held)")),
    (r"est_forces_nis", ChannelInfo("1", "-", "windowed normalised innovation of the "
                                    "force consistency test, >= 0")),
    (r"est_forces_consistent", ChannelInfo("1", "-", "False while the sensors are not "
                                           "explained by the believed model")),
    (r"est_speed_valid", ChannelInfo("1", "-", "0 where an input sample was missing "
                                     "(non-finite; estimate held over / predicted)")),
    (rf"est_friction_valid_{_W}",
     ChannelInfo("1", "-", "0 none, 1 init, 2 valid, 3 held, 4 no peak (lower bound), "
                 "5 implausible (lower bound), 6 too short (reserved, not emitted), "
                 "7 inconsistent wheels (reserved, not emitted), 8 wide interval")),
]
_COMPILED = [(re.compile(p + r"(_sd)?"), info) for p, info in _CHANNEL_PATTERNS]


def channel_info(name: str) -> ChannelInfo | None:
    """Unit, frame and sign of a contract column.

    Parameters
    ----------
    name : str
        Column name (an ``_sd`` suffix allowed).

    Returns
    -------
    ChannelInfo or None
        Its entry, None for a name outside the contract.
    """
    for pattern, info in _COMPILED:
        if pattern.fullmatch(name):
            return info
    return None


SENSOR_CHANNELS: tuple[str, ...] = (
    "steer_angle", "yaw_rate", "ax", "ay",
    *wheel_channels("omega"), *wheel_channels("drive_torque"), *wheel_channels("brake_torque"),
)
"""The ESC sensor set of the log-table contract."""
