"""Vehicle speed and wheel slip from four wheel speeds and the longitudinal accelerometer.

A Kalman filter (docs/methods.md §F) on x = [v, b, d]: v the vehicle speed [m/s] (ISO 8855 x),
b the accelerometer bias [m/s^2], d the traction slip of the driven wheels in steady driving
[-]. With ax integrated over each step by a first-order hold (the trapezoid)::

    v_k = v_{k-1} + ((ax_{k-1} + ax_k)/2 - b_{k-1}) dt,   b_k = b_{k-1},   d_k = d_{k-1}
    Q = diag(q_v, q_b, q_d) dt

One wheel-speed measurement per sample, each wheel referred to the CoG along body x,
``v_i = omega_i R_i c_i + r y_i`` (c_i = cos(delta) at the front, 1 at the rear; y_i the
wheel's lateral position, left positive; r the yaw rate): braking, the fastest wheel (gated, and
the bias frozen); driving, the mean of the non-driven wheels (in steady driving the driven
wheels' mean ``v (1 + d)`` is a second, linearised measurement); otherwise the mean of all four.
The measurement variance is ``r_meas / n`` for a mean of n wheels. Wheel radii are calibrated
in straight, steady, torque-free running (``R_i = R_nom * scale_i``).

Without an accelerometer (a log without ``ax``) the state is [v, a, d] with ``v' = a`` and a
random-walk acceleration (``q_a``); braking is decided from the brake torques only, and a braked
wheel below v_hat is down-weighted, never locked out.

Outputs (:meth:`SpeedResult.to_frame`): ``est_vx`` [m/s] with ``est_vx_sd``; ``est_kappa_<w>``
[-] (ISO-W longitudinal slip against the wheel-frame speed of the centre ``(v - r y_i)/c_i``,
positive driving, -1 locked) with ``est_kappa_<w>_sd`` (from sd(v) only); ``est_speed_valid``
(1/0). A non-finite input sample is missing: held, its wheel left out of the measurement, the
row flagged 0; the outputs never contain NaN. A wheel-speed sample no wheel can have is made
missing the same way and coded in ``qual_omega_<w>`` (int8; 0 used, 1 missing, 2 beyond
``v_wheel_max``, 3 backwards while the car drives forwards, 4 a jump faster than
``a_wheel_max`` since the last accepted sample plus 6 sd of the wheel noise): a spike of 1e12,
the CAN 'invalid' value 655.35 km/h or a sign-flipped wheel is held, never averaged in. The
kernel is in ``_speed_kernels``; tuning, measurements and known limits are in
docs/notes/speed.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from contactpatch.conventions import WHEELS, wheel_channels
from contactpatch.errors import InputError
from contactpatch.estimators import _speed_kernels as _k
from contactpatch.estimators._conditioning import production_log
from contactpatch.estimators._layout import plain
from contactpatch.estimators._speed_kernels import Geo, Out, State
from contactpatch.io.columns import channel_matrix
from contactpatch.vehicle.params import VehicleParams, load_vehicle

_OUT, _STATE, _GEO = plain(Out), plain(State), plain(Geo)

__all__ = ["SpeedConfig", "SpeedEstimator", "SpeedResult", "SpeedSample", "SpeedState",
           "config_for_log", "estimate_speed", "imu_delay", "imu_scale_sd", "production_log",
           "wheel_acceleration_limit"]


@dataclass(frozen=True)
class SpeedConfig:
    """Tuning of the speed filter.

    Parameters
    ----------
    q_v : float [(m/s^2)^2 s]
        PSD of the accelerometer error (process noise of v).
    q_b : float [(m/s^3)^2 s]
        PSD of the accelerometer-bias drift.
    q_a : float [(m/s^3)^2 s]
        PSD of the acceleration random walk without ax.
    q_d : float [1/s]
        PSD of the drift of the driven wheels' slip ratio in steady driving.
    r_meas : float [(m/s)^2]
        Variance of ONE wheel's speed sample (a mean of n wheels has r_meas / n).
    r_gate : float [(m/s)^2]
        Variance of a gated measurement.
    slip_gate : float [-]
        Slip of a braked wheel against v_hat above which it is gated (with ax, above 3 m/s).
    acc_gate : float [m/s^2]
        Difference between a braked wheel's acceleration ``domega R`` and ax that gates it.
    slip_scale : float [-]
        Slip below v_hat within which a braked wheel still counts (with ax).
    brake_on : float [N m]
        Brake or drive torque that counts as braking or driving.
    ax_brake : float [m/s^2]
        Deceleration (ax < -ax_brake) that counts as braking.
    tau_radius : float [s]
        Time constant of the wheel-radius calibration.
    tau_wheel_acc : float [s]
        Smoothing of the wheel accelerations.
    v0_sd : float [m/s]
        Initial sd of v.
    b0_sd : float [m/s^2]
        Initial sd of the bias.
    up_gate : float [-]
        A braked wheel faster than v_hat by more than this fraction is ignored (a wheel spinning
        up after an ABS release overshoots the car while its tyre force relaxes).
    v_wheel_max : float [m/s]
        Largest plausible |omega R| of a wheel (default 100 m/s = 360 km/h; the CAN 'invalid'
        value 655.35 km/h and numeric spikes lie beyond it).
    a_wheel_max : float [m/s^2]
        Largest plausible circumferential acceleration |domega/dt| R of a wheel (default
        1000 m/s^2, about 100 g: twice the ~450 m/s^2 a wheel of J = 1 kg m^2 reaches when a
        full 5 kN tyre force meets a released brake, mu R Fz / J * R).
    compensate_attitude : bool
        Invert the body pitch the accelerometer sees (``ax (1 + g k_pitch)`` braking, the exact
        model of bench/imu.py with the believed vehicle's ``pitch_gradient``) before ax enters
        the filter, as a production ESC does (docs/sensors.md). Off by default (a `none` or
        `paper` log has no gravity in ax); the runner switches it on for production logs.
        The ax offset needs no switch: the bias state b is it, learnt against the wheel speeds
        (frozen while braking).
    abs_wheels : bool
        The ABS mode (docs/speed_abs.md; off by default, on in :func:`config_for_log` for a
        production log): while braking the third state is the accelerometer's scale error k
        (``v' = (1 + k) ax - b``), the least-slipping braked wheel is a measurement whose
        variance grows with the friction it uses; outside braking every wheel is divided by
        (1 + the slip its torques ask for); ax alone says "braking" only with the wheels.
    q_k : float [1/s]
        PSD of the drift of k.
    k0_sd : float [-]
        Prior sd of k at the start of each braking.
    slip0 : float [-]
        Slip of a braked wheel that uses no friction (the dynamic offset of a wheel spinning
        up, measured on the bench: 0.5-1 %).
    stiff_brake : float [-]
        Pre-peak slope mu/lambda of a braked wheel used to predict its slip.
    sd_slip0, sd_slip_mu : float [-]
        sd of the predicted slip: ``sd_slip0 + sd_slip_mu mu``.
    mu_gate : float [-]
        A braked wheel using this much friction or more is not a measurement.
    mu_frac : float [-]
        ... nor one using more than ``mu_frac`` times what the car uses, |a|/g.
    r_brake : float [(m/s)^2]
        Variance floor of the braked-wheel measurement.
    innov_gate : float [-]
        A braked-wheel measurement further than this many sd of its innovation is refused.
    v_abs_min : float [m/s]
        Below this speed no braked wheel is a measurement (a 48-tooth ring gives one edge or
        none per 5 ms task there, and the ABS cycles swing the wheels by 10 % of v).
    acc_abs_min : float [m/s^2]
        Below this deceleration no braked wheel is a measurement (on snow and ice every
        braked wheel slips by an unknown 1-3 %).
    c_slip : float [-]
        Slip stiffness (Fx/Fz)/kappa of the tyres outside braking (the shipped .tir files on
        the bench: 19-22 in cruise).
    ax_delay : float [s]
        Delay of the accelerometer's own filter, compensated in the prediction
        (``u + ax_delay dax/dt``); a 2nd-order Butterworth of corner f_c delays a ramp by
        sqrt(2)/(2 pi f_c), 4.5 ms at 50 Hz.
    r_low : float [(m/s)^2]
        Variance of the fastest braked wheel below 3 m/s in the ABS mode (there the wheels
        are the reference that brings v_hat to rest, but under ABS they swing by +-0.5 m/s).
    """

    q_v: float = 2.5e-4
    q_b: float = 1.0e-4
    q_a: float = 25.0
    q_d: float = 1.0e-6
    r_meas: float = 0.14
    r_gate: float = 1.0e6
    slip_gate: float = 0.05
    acc_gate: float = 2.0
    slip_scale: float = 0.0
    brake_on: float = 2.0
    ax_brake: float = 0.5
    tau_radius: float = 30.0
    tau_wheel_acc: float = 0.01
    v0_sd: float = 1.0
    b0_sd: float = 0.3
    up_gate: float = 0.0
    v_wheel_max: float = 100.0
    a_wheel_max: float = 1000.0
    compensate_attitude: bool = False
    abs_wheels: bool = False
    q_k: float = 0.0
    k0_sd: float = 0.003
    slip0: float = 0.01
    stiff_brake: float = 15.0
    sd_slip0: float = 0.004
    sd_slip_mu: float = 0.04
    mu_gate: float = 0.3
    r_brake: float = 0.0025
    innov_gate: float = 4.0
    v_abs_min: float = 7.0
    mu_frac: float = 1.0
    acc_abs_min: float = 4.0
    c_slip: float = 20.0
    ax_delay: float = 0.0
    r_low: float = 0.09

    def packed(self) -> np.ndarray:
        """The parameters as the kernel takes them.

        Returns
        -------
        numpy.ndarray, shape (Par.SIZE,)
            The fields above in their units, in the slots of :data:`_speed_kernels.Par`
            (generated from the same ``PAR_FIELDS``).
        """
        return np.array([getattr(self, name) for name in _k.PAR_FIELDS], dtype=float)


P_BRAKE_MAX = 200.0e5
"""Largest wheel-cylinder pressure [Pa] of an ESC unit (200 bar; hydraulic units are rated
for 160-250 bar: Reif (ed.), Brakes, Brake Control and Driver Assistance Systems, 2014)."""
MU_MAX = 1.3
"""Largest tyre-road friction a wheel can use [-] (dry asphalt peaks at 1.0-1.2)."""


def wheel_acceleration_limit(vehicle: VehicleParams) -> float:
    """Largest circumferential acceleration |domega/dt| R a wheel of ``vehicle`` can have.

    Parameters
    ----------
    vehicle : VehicleParams
        The believed vehicle (radius, wheel inertia, loads, brake gains).

    Returns
    -------
    float [m/s^2]
        ``R (T_b,max + MU_MAX R Fz_max) / J``: the full brake torque (``P_BRAKE_MAX`` times
        the larger torque per pressure) and the largest road force (the front axle's load at
        a ``MU_MAX`` g stop) acting together, a bound neither a locking nor a spinning-up
        wheel can exceed (sedan 1406, suv 1617 m/s^2).
    """
    t_brake = P_BRAKE_MAX * max(vehicle.brake_torque_per_pa_front,
                                vehicle.brake_torque_per_pa_rear)
    wb = vehicle.lf + vehicle.lr
    fz_max = vehicle.m * 9.81 * (vehicle.lr + vehicle.h * MU_MAX) / (2.0 * wb)
    return vehicle.rw * (t_brake + MU_MAX * vehicle.rw * fz_max) / vehicle.jw


def _imu_value(meta, key: str, default: float) -> float:
    prof = meta.get("sensor_profile") if isinstance(meta, dict) else None
    if isinstance(prof, dict) and isinstance(prof.get("imu"), dict):
        return float(prof["imu"].get(key, default))
    return default


def imu_delay(meta) -> float:
    """The accelerometer filter's delay [s] of a production log: sqrt(2)/(2 pi f_c) with f_c
    the profile's ``imu.bandwidth_hz`` in ``meta["sensor_profile"]`` (50 Hz when absent)."""
    return float(np.sqrt(2.0) / (2.0 * np.pi * _imu_value(meta, "bandwidth_hz", 50.0)))


def imu_scale_sd(meta) -> float:
    """sd [-] of the accelerometer's scale error of a production log: the profile's
    ``imu.scale_factor_pct`` is drawn uniform in +-x %, sd x/sqrt(3) (1 % when absent)."""
    return float(_imu_value(meta, "scale_factor_pct", 1.0) / 100.0 / np.sqrt(3.0))


def config_for_log(meta, vehicle: VehicleParams | None = None,
                   compensate: bool | None = None) -> SpeedConfig:
    """The tuning for a log: the ABS mode for production sensors, the defaults otherwise.

    Parameters
    ----------
    meta : dict or None
        Log metadata (:func:`production_log` decides).
    vehicle : VehicleParams, optional
        The believed vehicle (for the wheel-acceleration limit); default sedan.
    compensate : bool, optional
        Force the production tuning on (True) or off (False); None: the metadata decides.

    Returns
    -------
    SpeedConfig
        Production: ``compensate_attitude``, ``abs_wheels``, ``r_meas`` = 0.01 (m/s)^2 (the
        toothed-wheel chain: the 100 ms mean of one wheel errs by 0.06-0.15 %, i.e. ~0.017
        m/s at 50-100 km/h, a white-equivalent 0.006 (m/s)^2 at 200 Hz, plus margin for its
        slow aliased wander), ``q_v`` = 3e-5 (m/s^2)^2 s (14 times the accelerometer's
        white noise, 150 ug/sqrt(Hz), for what the model leaves out), ``b0_sd`` = 0.6 m/s^2 (the
        60 mg offset), ``ax_delay`` from the profile's IMU bandwidth, ``k0_sd`` from its scale
        error (:func:`imu_scale_sd`) and ``a_wheel_max`` from :func:`wheel_acceleration_limit`.
        Otherwise ``SpeedConfig()``.
    """
    on = production_log(meta) if compensate is None else bool(compensate)
    if not on:
        return SpeedConfig()
    vehicle = load_vehicle() if vehicle is None else vehicle
    return SpeedConfig(compensate_attitude=True, abs_wheels=True, r_meas=0.01, q_v=3.0e-5,
                       b0_sd=0.6, ax_delay=imu_delay(meta), k0_sd=imu_scale_sd(meta),
                       a_wheel_max=wheel_acceleration_limit(vehicle))


@dataclass(frozen=True, repr=False)
class SpeedState:
    """The filter's state after a sample; pass it as ``state=`` to continue a log.

    Parameters
    ----------
    dt : float [s]
        Sample time the state was computed with (a continuation must have the same).
    has_ax : bool
        True for the filter with an accelerometer, False for the degraded mode.
    packed : numpy.ndarray, shape (State.SIZE,) [SI, per slot]
        The kernel's state vector (slots :data:`_speed_kernels.State`), stored as a read-only copy.
    """

    dt: float
    has_ax: bool
    packed: np.ndarray

    def __post_init__(self) -> None:
        a = np.array(self.packed, dtype=float)
        if a.shape != (_STATE.SIZE,):
            raise ValueError(f"packed speed state must have shape ({_STATE.SIZE},), not {a.shape}")
        a.setflags(write=False)
        object.__setattr__(self, "packed", a)

    @property
    def started(self) -> bool:
        """True once a valid wheel speed has started the filter."""
        return bool(self.packed[_STATE.STARTED] > 0.5)

    @property
    def x(self) -> np.ndarray:
        """x = [v [m/s], b [m/s^2] (with ax; the acceleration without), d [-]], a copy."""
        return np.array(self.packed[_STATE.X:_STATE.X + 3])

    @property
    def P(self) -> np.ndarray:
        """Covariance of x, shape (3, 3), in the units of x squared (a copy)."""
        p00, p01, p02, p11, p12, p22 = self.packed[_STATE.P:_STATE.P + 6]
        return np.array([[p00, p01, p02], [p01, p11, p12], [p02, p12, p22]])

    @property
    def radius_scale(self) -> np.ndarray:
        """Calibrated radius over nominal radius per wheel [-], wheel order FL FR RL RR."""
        return np.array(self.packed[_STATE.SCALE:_STATE.SCALE + 4])

    def __repr__(self) -> str:
        v, b, d = self.x
        return (f"SpeedState(dt={self.dt!r}, has_ax={self.has_ax}, started={self.started}, "
                f"v={v:.6g}, b={b:.6g}, d={d:.6g}, radius_scale={self.radius_scale!r})")


@dataclass(frozen=True)
class SpeedSample:
    """The estimate after one sample (:meth:`SpeedEstimator.step`).

    Parameters
    ----------
    vx : float [m/s]
        Vehicle speed v_hat, ISO 8855 x.
    vx_sd : float [m/s]
        Its standard deviation.
    kappa : numpy.ndarray, shape (4,) [-]
        ISO-W longitudinal slip per wheel, FL FR RL RR, positive driving.
    kappa_sd : numpy.ndarray, shape (4,) [-]
        Its standard deviation (from sd(v) only).
    valid : bool
        False if the sample had a missing (non-finite) or implausible input, or before the
        filter started.
    qual : numpy.ndarray of int8, shape (4,) [-]
        Quality code of each wheel-speed sample (module docstring; 0 used).
    """

    vx: float
    vx_sd: float
    kappa: np.ndarray
    kappa_sd: np.ndarray
    valid: bool
    qual: np.ndarray | None = None


@dataclass(frozen=True)
class SpeedResult:
    """Speed-filter output on every input row (:func:`estimate_speed`).

    Parameters
    ----------
    vx : numpy.ndarray, shape (n,) [m/s]
        v_hat, ISO 8855 x.
    vx_sd : numpy.ndarray, shape (n,) [m/s]
        Its standard deviation.
    kappa : numpy.ndarray, shape (n, 4) [-]
        ISO-W slip per wheel, positive driving.
    kappa_sd : numpy.ndarray, shape (n, 4) [-]
        Its standard deviation.
    radius : numpy.ndarray, shape (4,) [m]
        Calibrated rolling radius per wheel at the end.
    has_ax : bool
        False in the degraded no-accelerometer mode.
    valid : numpy.ndarray of bool, shape (n,)
        False on rows with a missing or implausible input sample, where the estimate is held
        over / predicted.
    state : SpeedState
        The final state (``estimate_speed(next_df, ..., state=result.state)`` continues).
    qual : numpy.ndarray of int8, shape (n, 4) [-]
        Quality code of each wheel-speed sample (module docstring; 0 used).
    """

    vx: np.ndarray
    vx_sd: np.ndarray
    kappa: np.ndarray
    kappa_sd: np.ndarray
    radius: np.ndarray
    has_ax: bool
    valid: np.ndarray | None = None
    state: SpeedState | None = None
    qual: np.ndarray | None = None

    def to_frame(self) -> pd.DataFrame:
        """The est_ columns of the log-table contract.

        Returns
        -------
        pandas.DataFrame
            ``est_vx``, ``est_vx_sd`` [m/s], ``est_kappa_<w>``, ``est_kappa_<w>_sd`` [-],
            ``est_speed_valid`` (int8 1/0) and ``qual_omega_<w>`` (int8 codes, module
            docstring), one row per input row.
        """
        cols = {"est_vx": self.vx, "est_vx_sd": self.vx_sd}
        for i, w in enumerate(WHEELS):
            cols[f"est_kappa_{w}"] = self.kappa[:, i]
            cols[f"est_kappa_{w}_sd"] = self.kappa_sd[:, i]
        valid = np.ones(len(self.vx), bool) if self.valid is None else self.valid
        cols["est_speed_valid"] = np.asarray(valid).astype(np.int8)
        if self.qual is not None:
            for i, w in enumerate(WHEELS):
                cols[f"qual_omega_{w}"] = self.qual[:, i]
        return pd.DataFrame(cols)


def _geometry(vp: VehicleParams) -> np.ndarray:
    geo = np.zeros(_GEO.SIZE)
    geo[_GEO.R_NOM] = vp.rw
    geo[_GEO.Y:_GEO.Y + 4] = (vp.tf / 2, -vp.tf / 2, vp.tr / 2, -vp.tr / 2)
    geo[_GEO.DRIVEN:_GEO.DRIVEN + 4] = {"fwd": (1, 1, 0, 0), "rwd": (0, 0, 1, 1),
                                        "awd": (1, 1, 1, 1)}[vp.drive]
    geo[_GEO.K_PITCH] = float(getattr(vp, "pitch_gradient", 0.0))
    geo[_GEO.M], geo[_GEO.LF], geo[_GEO.LR], geo[_GEO.H], geo[_GEO.JW] = (
        vp.m, vp.lf, vp.lr, vp.h, vp.jw)
    geo[_GEO.F_ROLL] = vp.f_roll
    return geo


def _check_config(config) -> SpeedConfig:
    if config is not None and not isinstance(config, SpeedConfig):
        raise TypeError(f"config must be a SpeedConfig, not {type(config).__name__}")
    return SpeedConfig() if config is None else config


_NAMES = ["t", "ax", "yaw_rate", "steer_angle", *wheel_channels("omega"),
          *wheel_channels("brake_torque"), *wheel_channels("drive_torque")]


def _inputs(df: pd.DataFrame, state: SpeedState | None):
    """(dt, has_ax, a): the sample time [s] and the (n, 16) channel matrix of ``_NAMES``."""
    if "t" not in df or len(df) < (1 if state is not None else 2):
        raise InputError("speed estimator needs a time column 't' and at least 2 rows",
                         channel="t")
    missing = [c for c in wheel_channels("omega") if c not in df]
    if missing:
        raise InputError("speed estimator needs the four wheel speeds", channel=missing[0])
    a = channel_matrix(df, _NAMES, missing="zeros")
    t = a[:, 0]
    dts = np.diff(t)
    if not (np.all(np.isfinite(t)) and np.all(dts > 0)):
        raise InputError("time must be finite and strictly increasing", channel="t")
    dt = float(np.median(dts)) if state is None else state.dt
    if dts.size and np.max(np.abs(dts - dt)) > 0.01 * dt:
        what = "a uniform sample rate" if state is None else f"the state's sample time {dt:g} s"
        raise InputError(f"speed estimator needs {what}; resample first", channel="t")
    has_ax = "ax" in df
    if state is not None and state.has_ax != has_ax:
        with_ax = {True: "with", False: "without"}
        raise InputError(f"state= comes from a log {with_ax[state.has_ax]} an accelerometer, "
                         f"this log is {with_ax[has_ax]} one", channel="ax")
    return dt, has_ax, a


def _run(dt, has_ax, a, geo, par, st, out) -> None:
    # non-finite samples of the channels are missing samples, held by the kernel
    _k.kf_block(dt, np.ascontiguousarray(a[:, 4:8]), a[:, 1].copy(), has_ax, a[:, 2].copy(),
                a[:, 3].copy(), np.ascontiguousarray(a[:, 8:12]),
                np.ascontiguousarray(a[:, 12:16]), geo, par, st, out)


def estimate_speed(df: pd.DataFrame, vehicle: VehicleParams | None = None,
                   config: SpeedConfig | None = None,
                   state: SpeedState | None = None) -> SpeedResult:
    """v_hat and the wheel slips over a whole log (uniform sample rate; ``ax`` optional).

    Parameters
    ----------
    df : pandas.DataFrame
        Log table: ``t`` [s], ``omega_<w>`` [rad/s] required; ``ax`` [m/s^2] (ISO 8855 body x;
        absent: the degraded mode), ``yaw_rate`` [rad/s], ``steer_angle`` [rad],
        ``brake_torque_<w>``, ``drive_torque_<w>`` [N m] optional (zeros when absent).
    vehicle : VehicleParams, optional
        The vehicle the filter believes (radius, track widths, driven axle); default sedan.
    config : SpeedConfig, optional
        Filter tuning; default :class:`SpeedConfig`.
    state : SpeedState, optional
        The final state of the previous part of the same log (``result.state``): the filter
        continues from it with its sample time, to the last bit as one run over both parts.

    Returns
    -------
    SpeedResult
        Estimates on every row, and the final state.

    Raises
    ------
    InputError
        A missing time or wheel-speed channel, non-increasing or non-uniform time, or a
        continuation whose sample time or accelerometer differs from the state's.
    TypeError
        ``config`` or ``state`` of the wrong type (a misuse of the Python API).
    """
    vehicle = load_vehicle() if vehicle is None else vehicle
    config = _check_config(config)
    if state is not None and not isinstance(state, SpeedState):
        raise TypeError(f"state must be a SpeedState, not {type(state).__name__}")
    dt, has_ax, a = _inputs(df, state)
    st = _k.new_state() if state is None else np.array(state.packed)
    out = np.zeros((len(df), _OUT.SIZE))
    _run(dt, has_ax, a, _geometry(vehicle), config.packed(), st, out)
    return SpeedResult(out[:, _OUT.V], out[:, _OUT.V_SD],
                       out[:, _OUT.KAPPA:_OUT.KAPPA + 4],
                       out[:, _OUT.KAPPA_SD:_OUT.KAPPA_SD + 4],
                       vehicle.rw * st[_STATE.SCALE:_STATE.SCALE + 4].copy(), has_ax,
                       out[:, _OUT.VALID] > 0.5, SpeedState(dt, has_ax, st),
                       out[:, _OUT.QUAL:_OUT.QUAL + 4].astype(np.int8))


class SpeedEstimator:
    """Streaming face of :func:`estimate_speed`: :meth:`step` per sample, same kernel, same bits.

    Parameters
    ----------
    vehicle : VehicleParams, optional
        The vehicle the filter believes; default sedan.
    config : SpeedConfig, optional
        Filter tuning; default :class:`SpeedConfig`.
    dt : float [s]
        Sample time (keyword; taken from ``state`` when that is given).
    has_ax : bool
        False for the degraded no-accelerometer mode (``ax`` is then ignored).
    state : SpeedState, optional
        Start from this state (e.g. ``estimate_speed(...).state``) instead of a fresh filter.
    """

    def __init__(self, vehicle: VehicleParams | None = None, config: SpeedConfig | None = None,
                 *, dt: float | None = None, has_ax: bool = True,
                 state: SpeedState | None = None) -> None:
        vehicle = load_vehicle() if vehicle is None else vehicle
        config = _check_config(config)
        if state is not None:
            if not isinstance(state, SpeedState):
                raise TypeError(f"state must be a SpeedState, not {type(state).__name__}")
            if dt is not None and float(dt) != state.dt:
                raise ValueError(f"dt {dt} differs from the state's sample time {state.dt}")
            dt, has_ax = state.dt, state.has_ax
        if dt is None:
            raise TypeError("SpeedEstimator needs the sample time dt [s] (keyword)")
        self._dt = float(dt)
        self._has_ax = bool(has_ax)
        self._geo = _geometry(vehicle)
        self._par = config.packed()
        self._st = _k.new_state() if state is None else np.array(state.packed)
        self._out = np.zeros((1, _OUT.SIZE))

    @property
    def dt(self) -> float:
        """Sample time [s]."""
        return self._dt

    @property
    def has_ax(self) -> bool:
        """False in the degraded no-accelerometer mode."""
        return self._has_ax

    @property
    def state(self) -> SpeedState:
        """The filter state after the last step (a copy)."""
        return SpeedState(self._dt, self._has_ax, self._st)

    @property
    def radius(self) -> np.ndarray:
        """Calibrated rolling radius per wheel [m], FL FR RL RR (a copy)."""
        return self._geo[_GEO.R_NOM] * self._st[_STATE.SCALE:_STATE.SCALE + 4].copy()

    def step(self, omega, ax: float = 0.0, yaw_rate: float = 0.0, steer_angle: float = 0.0,
             brake_torque=(0.0, 0.0, 0.0, 0.0), drive_torque=(0.0, 0.0, 0.0, 0.0)) -> SpeedSample:
        """Advance the filter by one sample; a NaN input is a missing sample.

        Parameters
        ----------
        omega : array_like, shape (4,) [rad/s]
            Wheel angular speeds, FL FR RL RR, positive rolling forward.
        ax : float [m/s^2]
            Longitudinal acceleration, ISO 8855 body x (ignored without ax).
        yaw_rate : float [rad/s]
            Yaw rate, positive counter-clockwise seen from above.
        steer_angle : float [rad]
            Road-wheel steer angle of the front wheels, positive to the left.
        brake_torque : array_like, shape (4,) [N m]
            Brake-torque magnitude per wheel.
        drive_torque : array_like, shape (4,) [N m]
            Drive torque per wheel, positive forward.

        Returns
        -------
        SpeedSample
            The estimate after this sample.
        """
        _k.kf_block(self._dt, np.asarray(omega, float).reshape(1, 4), np.array([float(ax)]),
                    self._has_ax, np.array([float(yaw_rate)]), np.array([float(steer_angle)]),
                    np.asarray(brake_torque, float).reshape(1, 4),
                    np.asarray(drive_torque, float).reshape(1, 4), self._geo, self._par,
                    self._st, self._out)
        o = self._out[0]
        return SpeedSample(float(o[_OUT.V]), float(o[_OUT.V_SD]),
                           o[_OUT.KAPPA:_OUT.KAPPA + 4].copy(),
                           o[_OUT.KAPPA_SD:_OUT.KAPPA_SD + 4].copy(), bool(o[_OUT.VALID] > 0.5),
                           o[_OUT.QUAL:_OUT.QUAL + 4].astype(np.int8))
