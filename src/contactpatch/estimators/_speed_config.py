"""The speed filter's tuning (:class:`SpeedConfig`) and the production tuning of a log.

Private module; the public face is :mod:`contactpatch.estimators.speed`, which re-exports
every name here. The ABS mode and the production defaults are described in docs/speed_abs.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contactpatch.estimators import _speed_kernels as _k
from contactpatch.estimators._conditioning import production_log
from contactpatch.vehicle.params import VehicleParams, load_vehicle

__all__ = ["MU_MAX", "P_BRAKE_MAX", "SpeedConfig", "config_for_log", "imu_delay",
           "imu_scale_sd", "wheel_acceleration_limit"]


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
        A braked wheel using this much friction or more is not a measurement (0: no braked
        wheel is ever one).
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
        error (:func:`imu_scale_sd`), ``a_wheel_max`` from :func:`wheel_acceleration_limit`,
        and ``mu_gate`` = 0: the braked-wheel measurement off (under the threshold ABS it
        changes nothing, and on split mu it takes the low side's wheels near their peak:
        RMS 0.015 -> 0.083 m/s; docs/speed_abs.md). Otherwise ``SpeedConfig()``.
    """
    on = production_log(meta) if compensate is None else bool(compensate)
    if not on:
        return SpeedConfig()
    vehicle = load_vehicle() if vehicle is None else vehicle
    return SpeedConfig(compensate_attitude=True, abs_wheels=True, r_meas=0.01, q_v=3.0e-5,
                       b0_sd=0.6, ax_delay=imu_delay(meta), k0_sd=imu_scale_sd(meta),
                       mu_gate=0.0,
                       a_wheel_max=wheel_acceleration_limit(vehicle))
