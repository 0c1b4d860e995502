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
from contactpatch.estimators._speed_config import (  # noqa: F401 - re-exported
    MU_MAX,
    P_BRAKE_MAX,
    SpeedConfig,
    config_for_log,
    imu_delay,
    imu_scale_sd,
    wheel_acceleration_limit,
)
from contactpatch.estimators._speed_kernels import Geo, Out, State
from contactpatch.io.columns import channel_matrix
from contactpatch.vehicle.params import VehicleParams, load_vehicle

_OUT, _STATE, _GEO = plain(Out), plain(State), plain(Geo)

__all__ = ["SpeedConfig", "SpeedEstimator", "SpeedResult", "SpeedSample", "SpeedState",
           "config_for_log", "estimate_speed", "imu_delay", "imu_scale_sd", "production_log",
           "wheel_acceleration_limit"]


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
