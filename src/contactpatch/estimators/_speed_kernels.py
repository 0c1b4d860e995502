"""Numba kernel of the vehicle-speed Kalman filter (private; the public face is speed.py).

One driver, :func:`kf_block`, advances the filter over a block of samples; the batch function
calls it on the whole log and the streaming object on one sample, so both give the same numbers
to the last bit. Per sample it calls :func:`_step`, ``(filter, held, sample) -> (filter, held,
output)``, built from always-inlined ``@formula`` pieces written with filterpy's symbols
(x state, P covariance, F transition, Q process noise, z measurement, H measurement row, R
measurement variance, y innovation, S innovation variance, K gain):

0. :func:`_plausible4` - a wheel-speed sample that no wheel can have (beyond ``v_wheel_max``,
   spinning backwards at speed, or changing faster than ``a_wheel_max`` allows since the last
   accepted sample, plus a noise allowance) is treated as missing, with a quality code;
1. :func:`_hold_inputs` - a missing (non-finite) sample holds the channel's last valid value;
2. :func:`_predict` - ``x = F x + B u``, ``P = F P F^T + Q`` on x = [v, b, d] (with ax) or
   [v, a, d] (without);
3. :func:`_mode`, :func:`_select`, :func:`_measurement_variance` - the wheel-speed measurement
   z and its variance R (braking: the fastest wheel, driving: the non-driven wheels, else all
   four; the gates);
4. :func:`_update` - ``y = z - H x``, ``S = H P H^T + R``, ``K = P H^T / S`` (bias frozen while
   braking; two scalar updates in steady driving);
5. :func:`_calibrate_radii` - the wheel-radius scales in straight, steady, torque-free running.

The ABS mode (``abs_wheels``; docs/speed_abs.md) adds, in the same step: the third state as
the accelerometer's scale error while braking (``_speed_kf._predict``), the least-slipping
braked wheel as the measurement (``_speed_brake.brake_measurement``), the wheels divided by
(1 + their predicted slip) outside braking (``_speed_brake.slip_corrected``), the
accelerometer's delay (``ax_delay``) and the crawl variance ``r_low``. The prediction and
update algebra is in ``_speed_kf``.

The pieces pass scalars and small tuples only (an array handed to an inlined function costs a
reference-count pair per call inside the loop); the state lives in a flat float64 array between
blocks, with the named layout :data:`State` generated from the same field list as the in-loop
tuples :class:`Filter` and :class:`Held`; parameters and geometry come in as flat arrays
(:data:`Par`, :data:`Geo`: a named tuple argument costs ~5 us of dispatch per call) and become
the tuples :class:`Params` and :class:`Geometry` once per block. The equations are those of
docs/methods.md §F as described in speed.py.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from contactpatch._jit import formula, kernel
from contactpatch.conventions import V_MIN_SLIP
from contactpatch.estimators._conditioning import pitch_inverse
from contactpatch.estimators._layout import layout
from contactpatch.estimators._plausibility import (  # noqa: F401 - the codes, re-exported
    ACC_MAX,
    QUAL_GOOD,
    QUAL_MISSING,
    QUAL_RANGE,
    QUAL_RATE,
    QUAL_REVERSE,
    STEER_MAX,
    YAW_MAX,
    _in_range,
    _plausible,
)
from contactpatch.estimators._speed_brake import brake_measurement, slip_corrected
from contactpatch.estimators._speed_kf import _predict, _update

PAR_FIELDS = ("q_v", "q_b", "q_a", "q_d", "r_meas", "r_gate", "slip_gate", "acc_gate",
              "slip_scale", "brake_on", "ax_brake", "tau_radius", "tau_wheel_acc", "v0_sd",
              "b0_sd", "up_gate", "v_wheel_max", "a_wheel_max", "compensate_attitude",
              "abs_wheels", "q_k", "k0_sd", "slip0", "stiff_brake", "sd_slip0", "sd_slip_mu",
              "mu_gate", "r_brake", "innov_gate", "v_abs_min",
              "mu_frac", "acc_abs_min",
              "c_slip", "ax_delay", "r_low")
"""The filter's tuning parameters (the fields of SpeedConfig, units there)."""

Par = layout("Par", *(name.upper() for name in PAR_FIELDS))
"""Slots of the packed tuning parameters (``SpeedConfig.packed()``)."""
Params = namedtuple("Params", PAR_FIELDS)
"""The tuning parameters inside the kernel (floats)."""

Geo = layout("Geo", "R_NOM", ("Y", 4), ("DRIVEN", 4), "K_PITCH", "M", "LF", "LR", "H", "JW",
             "F_ROLL")
"""Slots of the packed vehicle geometry: nominal radius [m], wheel y [m] (left positive),
driven (1/0); wheel order FL FR RL RR; the believed pitch gradient [rad/(m/s^2)]; mass [kg],
CoG to front and rear axle [m], CoG height [m], wheel inertia [kg m^2], rolling resistance
coefficient [-]."""
Geometry = namedtuple("Geometry", ["r_nom", "y", "driven", "m", "lf", "lr", "h", "jw",
                                   "f_roll"])
"""The vehicle geometry inside the kernel: r_nom [m], y (4 floats) [m], driven (4 bools),
m [kg], lf, lr, h [m], jw [kg m^2], f_roll [-]."""

_FILTER = (("x", 3),            # x = [v [m/s], b [m/s^2] (a without ax), d [-]]
           ("P", 6),            # covariance of x, upper triangle p00 p01 p02 p11 p12 p22
           ("started", 1),      # a valid wheel speed has started the filter
           ("scale", 4),        # wheel-radius scales [-]
           ("wacc", 4),         # smoothed wheel accelerations domega R [m/s^2]
           ("ax_lp", 1),        # low-passed acceleration estimate [m/s^2]
           ("t_lp", 1),         # low-passed mean drive torque of the driven wheels [N m]
           ("om_prev", 4),      # previous omega [rad/s] ...
           ("om_prev_ok", 4),   # ... and whether it was valid
           ("ax_prev", 1),      # previous sample's ax (first-order hold of the prediction)
           ("ax_prev_ok", 1),   # ... and whether it was valid
           ("kmode", 1))        # the third state is the ax scale error (braking, abs_wheels)
_HELD = (("ax", 1), ("yaw", 1), ("steer", 1), ("omega", 4), ("brake", 4), ("drive", 4),
         ("om_since", 4))      # samples since each wheel's held speed was accepted [-]

Filter = namedtuple("Filter", [name for name, _ in _FILTER])
"""The filter's state inside the loop (the fields of ``_FILTER``)."""
Held = namedtuple("Held", [name for name, _ in _HELD])
"""The last valid value of every input channel (ax, yaw rate, steer angle, omega, torques)."""

State = layout("State", *((name.upper(), n) for name, n in _FILTER + _HELD))
"""Slots of the state array between blocks (one float64 array of ``State.SIZE``)."""

Out = layout("Out", "V", "V_SD", ("KAPPA", 4), ("KAPPA_SD", 4), "VALID", ("QUAL", 4))
"""Columns of the output block: v, sd(v) [m/s], kappa, sd(kappa) [-] per wheel, valid (1/0),
the quality code of each wheel-speed sample (:data:`QUAL_GOOD` ...)."""



D0_SD = 0.05
"""Prior sd of the driven slip at the start of a steady-driving stretch [-]."""
TAU_TORQUE = 0.5
"""Low-pass time constant of the drive torque for the steadiness test [s]."""
TAU_AX = 0.2
"""Low-pass time constant of the acceleration estimate for the gates [s]."""
V_GATE = 3.0
"""Speed below which the bias is frozen and no wheel is gated [m/s]."""


def new_state() -> np.ndarray:
    """Initial state array (not yet started; the first valid wheel speed initialises v)."""
    st = np.zeros(State.SIZE)
    st[State.SCALE:State.SCALE + 4] = 1.0
    return st


@formula
def _get4(a, i):
    return (a[i], a[i + 1], a[i + 2], a[i + 3])


@formula
def _set4(a, i, t):
    a[i], a[i + 1], a[i + 2], a[i + 3] = t


@formula
def _flags4(t):
    return (t[0] > 0.5, t[1] > 0.5, t[2] > 0.5, t[3] > 0.5)


@formula
def _floats4(t):
    return (1.0 if t[0] else 0.0, 1.0 if t[1] else 0.0, 1.0 if t[2] else 0.0,
            1.0 if t[3] else 0.0)


@formula
def _params(par):
    """The packed tuning parameters as :data:`Params`."""
    return Params(par[Par.Q_V], par[Par.Q_B], par[Par.Q_A], par[Par.Q_D], par[Par.R_MEAS],
                  par[Par.R_GATE], par[Par.SLIP_GATE], par[Par.ACC_GATE], par[Par.SLIP_SCALE],
                  par[Par.BRAKE_ON], par[Par.AX_BRAKE], par[Par.TAU_RADIUS],
                  par[Par.TAU_WHEEL_ACC], par[Par.V0_SD], par[Par.B0_SD], par[Par.UP_GATE],
                  par[Par.V_WHEEL_MAX], par[Par.A_WHEEL_MAX], par[Par.COMPENSATE_ATTITUDE],
                  par[Par.ABS_WHEELS], par[Par.Q_K], par[Par.K0_SD], par[Par.SLIP0],
                  par[Par.STIFF_BRAKE], par[Par.SD_SLIP0], par[Par.SD_SLIP_MU], par[Par.MU_GATE],
                  par[Par.R_BRAKE], par[Par.INNOV_GATE], par[Par.V_ABS_MIN],
                  par[Par.MU_FRAC], par[Par.ACC_ABS_MIN],
                  par[Par.C_SLIP], par[Par.AX_DELAY], par[Par.R_LOW])


@formula
def _geometry(geo):
    """The packed geometry as :data:`Geometry`."""
    d = Geo.DRIVEN
    return Geometry(geo[Geo.R_NOM], _get4(geo, Geo.Y),
                    (geo[d] > 0.5, geo[d + 1] > 0.5, geo[d + 2] > 0.5, geo[d + 3] > 0.5),
                    geo[Geo.M], geo[Geo.LF], geo[Geo.LR], geo[Geo.H], geo[Geo.JW],
                    geo[Geo.F_ROLL])


@formula
def _load(st):
    """(Filter, Held) from the state array."""
    p = State.P
    f = Filter((st[State.X], st[State.X + 1], st[State.X + 2]),
               (st[p], st[p + 1], st[p + 2], st[p + 3], st[p + 4], st[p + 5]),
               st[State.STARTED] > 0.5, _get4(st, State.SCALE), _get4(st, State.WACC),
               st[State.AX_LP], st[State.T_LP], _get4(st, State.OM_PREV),
               _flags4(_get4(st, State.OM_PREV_OK)), st[State.AX_PREV],
               st[State.AX_PREV_OK] > 0.5, st[State.KMODE] > 0.5)
    h = Held(st[State.AX], st[State.YAW], st[State.STEER], _get4(st, State.OMEGA),
             _get4(st, State.BRAKE), _get4(st, State.DRIVE), _get4(st, State.OM_SINCE))
    return f, h


@formula
def _store(st, f, h):
    """Write (Filter, Held) into the state array."""
    st[State.X], st[State.X + 1], st[State.X + 2] = f.x
    for j in range(6):
        st[State.P + j] = f.P[j]
    st[State.STARTED] = 1.0 if f.started else 0.0
    _set4(st, State.SCALE, f.scale)
    _set4(st, State.WACC, f.wacc)
    st[State.AX_LP] = f.ax_lp
    st[State.T_LP] = f.t_lp
    _set4(st, State.OM_PREV, f.om_prev)
    _set4(st, State.OM_PREV_OK, _floats4(f.om_prev_ok))
    st[State.AX_PREV] = f.ax_prev
    st[State.AX_PREV_OK] = 1.0 if f.ax_prev_ok else 0.0
    st[State.KMODE] = 1.0 if f.kmode else 0.0
    st[State.AX], st[State.YAW], st[State.STEER] = h.ax, h.yaw, h.steer
    _set4(st, State.OMEGA, h.omega)
    _set4(st, State.BRAKE, h.brake)
    _set4(st, State.DRIVE, h.drive)
    _set4(st, State.OM_SINCE, h.om_since)


@formula
def _held(x, last):
    ok = math.isfinite(x)
    return (x if ok else last), ok


@formula
def _held4(x, last):
    a, ok0 = _held(x[0], last[0])
    b, ok1 = _held(x[1], last[1])
    c, ok2 = _held(x[2], last[2])
    d, ok3 = _held(x[3], last[3])
    return (a, b, c, d), (ok0, ok1, ok2, ok3)


@formula
def _plausible4(omega, h, started, v, dt, p, r_nom):
    """The four wheel speeds with the implausible samples made missing: (omega, codes, since).
    Before the filter has started there is no estimate to compare with: the rate is not
    checked, and the reference of the reverse check is the fastest wheel in range."""
    if not started:
        v = 0.0
        for i in range(4):
            if math.isfinite(omega[i]) and abs(omega[i] * r_nom) <= p.v_wheel_max:
                v = max(v, omega[i] * r_nom)
    a, qa, sa = _plausible(omega[0], h.omega[0], h.om_since[0], started, v, dt, p, r_nom)
    b, qb, sb = _plausible(omega[1], h.omega[1], h.om_since[1], started, v, dt, p, r_nom)
    c, qc, sc = _plausible(omega[2], h.omega[2], h.om_since[2], started, v, dt, p, r_nom)
    d, qd, sd = _plausible(omega[3], h.omega[3], h.om_since[3], started, v, dt, p, r_nom)
    return (a, b, c, d), (qa, qb, qc, qd), (sa, sb, sc, sd)


@formula
def _hold_inputs(h, ax, yaw, steer, omega, brake, drive, has_ax, since):
    """The sample with every missing (non-finite) value replaced by the last valid one.

    Returns (held, ok, nok, valid, ax_ok): ok per wheel speed, nok of them valid, valid if every
    input was, ax_ok if ax was (False without an accelerometer); ``since`` (samples since each
    wheel's speed was accepted, from :func:`_plausible4`) is stored with the held values."""
    ax_h, ax_ok = _held(ax, h.ax) if has_ax else (h.ax, False)
    yaw_h, yaw_ok = _held(yaw, h.yaw)
    steer_h, steer_ok = _held(steer, h.steer)
    om_h, ok = _held4(omega, h.omega)
    br_h, br_ok = _held4(brake, h.brake)
    dr_h, dr_ok = _held4(drive, h.drive)
    valid = (ax_ok or not has_ax) and yaw_ok and steer_ok
    nok = 0
    for i in range(4):
        valid = valid and ok[i] and br_ok[i] and dr_ok[i]
        nok += 1 if ok[i] else 0
    return Held(ax_h, yaw_h, steer_h, om_h, br_h, dr_h, since), ok, nok, valid, ax_ok


@formula
def _at_cog(om, scale, ci, r, y, r_nom):
    """v_i = omega_i R_i c_i + r y_i: a wheel referred to the CoG along body x (c_i = cos delta
    at the front, where a wheel rolls along its own heading; 1 at the rear)."""
    return om * r_nom * scale * ci + r * y


@formula
def _wheel_speeds_at_cog(om, scale, r, c, g):
    return (_at_cog(om[0], scale[0], c, r, g.y[0], g.r_nom),
            _at_cog(om[1], scale[1], c, r, g.y[1], g.r_nom),
            _at_cog(om[2], scale[2], 1.0, r, g.y[2], g.r_nom),
            _at_cog(om[3], scale[3], 1.0, r, g.y[3], g.r_nom))


@formula
def _initialise(f, p, om, ok, vi, nok, a_meas, ax_ok):
    """Start on the mean of the valid wheels: x = [v0, 0, 0], P = diag(v0_sd^2, b0_sd^2,
    D0_SD^2); the wheel-acceleration and ax filters start at the sample's ax."""
    vsum = 0.0
    for i in range(4):
        if ok[i]:
            vsum += vi[i]
    x = (max(vsum / nok, 0.0), 0.0, 0.0)
    P = (p.v0_sd * p.v0_sd, 0.0, 0.0, p.b0_sd * p.b0_sd, 0.0, D0_SD * D0_SD)
    return Filter(x, P, True, f.scale, (a_meas, a_meas, a_meas, a_meas), a_meas, 0.0, om, ok,
                  a_meas, ax_ok, False)


@formula
def _wheel_acceleration(om, ok, om_prev, prev_ok, wacc, scale, aw, dt, r_nom):
    """(wacc, om_prev, prev_ok) of one wheel: first-order smoothed domega R [m/s^2], held while
    the wheel is missing, and no difference across a gap."""
    if not ok:
        return wacc, om_prev, False
    if prev_ok:
        acc = (om - om_prev) / dt * r_nom * scale
        wacc = wacc + aw * (acc - wacc)
    return wacc, om, True


@formula
def _wheel_accelerations(f, om, ok, dt, tau_w, r_nom):
    aw = dt / (tau_w + dt)
    a0, o0, k0 = _wheel_acceleration(om[0], ok[0], f.om_prev[0], f.om_prev_ok[0], f.wacc[0],
                                     f.scale[0], aw, dt, r_nom)
    a1, o1, k1 = _wheel_acceleration(om[1], ok[1], f.om_prev[1], f.om_prev_ok[1], f.wacc[1],
                                     f.scale[1], aw, dt, r_nom)
    a2, o2, k2 = _wheel_acceleration(om[2], ok[2], f.om_prev[2], f.om_prev_ok[2], f.wacc[2],
                                     f.scale[2], aw, dt, r_nom)
    a3, o3, k3 = _wheel_acceleration(om[3], ok[3], f.om_prev[3], f.om_prev_ok[3], f.wacc[3],
                                     f.scale[3], aw, dt, r_nom)
    return (a0, a1, a2, a3), (o0, o1, o2, o3), (k0, k1, k2, k3)


@formula
def _mode(has_ax, acc_est, wacc, tb, tdr, g, p):
    """(braking, driving) from the torques, and from ax when there is one (without ax the
    filter's own acceleration must not decide "braking": once v_hat drifted high it would keep
    choosing and distrusting the wheels). In the ABS mode (``abs_wheels``) ax alone says
    "braking" only when the wheels' mean acceleration agrees: a bias learnt wrong would
    otherwise gate the wheels out and never be corrected."""
    braking = has_ax and acc_est < -p.ax_brake
    if braking and p.abs_wheels > 0.5:
        braking = 0.25 * (wacc[0] + wacc[1] + wacc[2] + wacc[3]) < -p.ax_brake
    driving = False
    for i in range(4):
        if tb[i] > p.brake_on:
            braking = True
        if g.driven[i] and tdr[i] > p.brake_on:
            driving = True
    return braking, driving


@formula
def _driven_torque(tdr, g):
    """Mean drive torque of the driven wheels [N m]."""
    t_drv = 0.0
    n_drv = 0.0
    for i in range(4):
        if g.driven[i]:
            t_drv += tdr[i]
            n_drv += 1.0
    return t_drv / n_drv if n_drv > 0.0 else 0.0


@formula
def _select(braking, driving, ok, vi, nok, g):
    """The measurement z [m/s] from the wheels present: braking the fastest wheel, driving the
    mean of the non-driven wheels, else the mean of all.

    Returns (z, n, sel, z_d, n_d): n wheels averaged, sel the wheel chosen while braking (-1
    otherwise), z_d the mean of the n_d driven wheels present (driving only; n_d = 0 when no
    non-driven wheel is present, since then the driven slip is not observable)."""
    sel = -1
    z = 0.0
    zall = 0.0
    for i in range(4):
        if ok[i]:
            zall += vi[i]
    zall = zall / nok if nok > 0 else 0.0
    n_used = float(max(nok, 1))
    z_d = 0.0
    n_d = 0.0
    if braking:
        n_used = 1.0
        for i in range(4):
            if ok[i] and (sel < 0 or vi[i] > z):
                z = vi[i]
                sel = i
    elif driving:
        cnt = 0.0
        for i in range(4):
            if ok[i] and not g.driven[i]:
                z += vi[i]
                cnt += 1.0
            elif ok[i]:
                z_d += vi[i]
                n_d += 1.0
        if cnt > 0.0:
            z = z / cnt
            n_used = cnt
        else:
            z = zall
            n_d = 0.0
        if n_d > 0.0:
            z_d = z_d / n_d
    else:
        z = zall
    return z, n_used, sel, z_d, n_d


@formula
def _measurement_variance(z, v, n_used, sel, wacc, has_ax, acc_est, p):
    """R [(m/s)^2] of z: r_meas / n, raised to r_gate for a braked wheel (above V_GATE, with ax)
    whose slip exceeds slip_gate, whose acceleration differs from ax by more than acc_gate, or
    that lies outside -up_gate <= slip <= slip_scale; without ax a braked wheel below v_hat is
    down-weighted smoothly, r (1 + (slip/0.01)^2)."""
    vref = max(abs(v), V_MIN_SLIP)
    slip = (v - z) / vref
    R = p.r_meas / n_used
    if sel >= 0 and has_ax and abs(slip) > p.slip_gate and v > V_GATE:
        R = p.r_gate
    if sel >= 0:
        if has_ax and v > V_GATE:
            if abs(wacc[sel] - acc_est) > p.acc_gate:
                R = p.r_gate
            if slip > p.slip_scale or slip < -p.up_gate:
                R = p.r_gate
        elif slip > 0.0:
            R = R * (1.0 + (slip / 0.01) ** 2)
    return R


@formula
def _net_torques(tb, tdr):
    """Brake minus drive torque per wheel [N m] (what the road must supply besides J domega)."""
    return (tb[0] - tdr[0], tb[1] - tdr[1], tb[2] - tdr[2], tb[3] - tdr[3])


@formula
def _calibrate_radii(scale, om, tb, tdr, steady, dt, tau_r):
    """Radius scales: in straight, steady, torque-free running (``steady``, and every torque
    below 5 N m) each tracks mean(omega)/omega_i with time constant tau_r [s]."""
    for i in range(4):
        if tb[i] > 5.0 or abs(tdr[i]) > 5.0 or om[i] <= 0.0:
            steady = False
    if not steady:
        return scale
    om_mean = 0.25 * (om[0] + om[1] + om[2] + om[3])
    ar = dt / (tau_r + dt)
    return (scale[0] + ar * (om_mean / om[0] - scale[0]),
            scale[1] + ar * (om_mean / om[1] - scale[1]),
            scale[2] + ar * (om_mean / om[2] - scale[2]),
            scale[3] + ar * (om_mean / om[3] - scale[3]))


@formula
def _slip(v, sd_v, om, scale, r, ci, y, r_nom):
    """(kappa, sd) of one wheel against the wheel-frame speed of its centre (v - r y)/c."""
    vwx = (v - r * y) / ci
    den = max(abs(vwx), V_MIN_SLIP)
    wr = om * r_nom * scale
    sd = abs(wr) / (ci * den * den) * sd_v if abs(vwx) > V_MIN_SLIP else sd_v / (ci * den)
    return (wr - vwx) / den, sd


@formula
def _outputs(v, p00, om, scale, r, c, g, valid, qual):
    """(v, sd(v), kappa (4), sd(kappa) (4), valid, quality codes (4)) after a sample."""
    sd_v = math.sqrt(max(p00, 0.0))
    k0, s0 = _slip(v, sd_v, om[0], scale[0], r, c, g.y[0], g.r_nom)
    k1, s1 = _slip(v, sd_v, om[1], scale[1], r, c, g.y[1], g.r_nom)
    k2, s2 = _slip(v, sd_v, om[2], scale[2], r, 1.0, g.y[2], g.r_nom)
    k3, s3 = _slip(v, sd_v, om[3], scale[3], r, 1.0, g.y[3], g.r_nom)
    return v, sd_v, (k0, k1, k2, k3), (s0, s1, s2, s3), valid, qual


@formula
def _step(f, h, ax, yaw, steer, omega, brake, drive, has_ax, dt, p, g):
    """One sample: (Filter, Held, inputs) -> (Filter, Held, outputs)."""
    ax = _in_range(ax, ACC_MAX)         # beyond a channel's range: missing (_plausibility)
    yaw = _in_range(yaw, YAW_MAX)
    steer = _in_range(steer, STEER_MAX)
    omega, qual, since = _plausible4(omega, h, f.started, f.x[0], dt, p, g.r_nom)
    h, ok, nok, valid, ax_ok = _hold_inputs(h, ax, yaw, steer, omega, brake, drive, has_ax,
                                            since)
    r = h.yaw
    c = math.cos(h.steer)
    a_meas = h.ax if has_ax else 0.0
    om = h.omega
    vi = _wheel_speeds_at_cog(om, f.scale, r, c, g)
    if not f.started:
        if nok == 0:    # nothing to start from yet: flagged, finite placeholders
            return f, h, (0.0, p.v0_sd, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), False,
                          qual)
        f = _initialise(f, p, om, ok, vi, nok, a_meas, ax_ok)
    wacc, om_prev, om_prev_ok = _wheel_accelerations(f, om, ok, dt, p.tau_wheel_acc, g.r_nom)
    # ax over the step: the trapezoid, or ax_k alone when either end is missing or after a gap
    u = 0.5 * (f.ax_prev + a_meas) if (ax_ok and f.ax_prev_ok) else a_meas
    if ax_ok and f.ax_prev_ok and p.ax_delay > 0.0:    # the accelerometer's filter delay
        u = u + p.ax_delay * (a_meas - f.ax_prev) / dt
    x, P = _predict(f.x, f.P, u, dt, has_ax, f.kmode, p)
    acc_est = (a_meas - x[1]) if has_ax else x[1]
    ax_lp = f.ax_lp + dt / (TAU_AX + dt) * (acc_est - f.ax_lp)
    braking, driving = _mode(has_ax, acc_est, wacc, h.brake, h.drive, g, p)
    if p.abs_wheels > 0.5 and not braking:      # each wheel over (1 + its predicted slip)
        vi = slip_corrected(vi, _net_torques(h.drive, h.brake), acc_est, f.scale, g, p)
    z, n_used, sel, z_d, n_d = _select(braking, driving, ok, vi, nok, g)
    R = _measurement_variance(z, x[0], n_used, sel, wacc, has_ax, acc_est, p)
    # steady driving: the drive torque within 5 % + 5 N m of its low-pass; otherwise the
    # driven slip d is forgotten (prior sd D0_SD, no correlation with [v, b])
    t_drv = _driven_torque(h.drive, g)
    t_lp = f.t_lp + dt / (TAU_TORQUE + dt) * (t_drv - f.t_lp)
    steady_drive = (has_ax and driving and not braking and x[0] > V_GATE and n_d > 0.0
                    and abs(t_drv - t_lp) <= 0.05 * abs(t_lp) + 5.0)
    # the ABS mode (abs_wheels): while braking the third state is the ax scale error k
    kmode = has_ax and braking and p.abs_wheels > 0.5
    if kmode and not f.kmode:       # braking begins: k starts at 0 with its prior sd
        x = (x[0], x[1], 0.0)
        P = (P[0], P[1], 0.0, P[3], 0.0, p.k0_sd * p.k0_sd)
    elif f.kmode and not kmode:     # braking ends: the third state is d again (forgotten)
        x = (x[0], x[1], 0.0)
    if not steady_drive and not kmode:
        P = (P[0], P[1], 0.0, P[3], 0.0, D0_SD * D0_SD)
    if kmode and x[0] > V_GATE:     # the least-slipping braked wheel above v_abs_min, or none
        z, R, sel = brake_measurement(vi, ok, wacc, _net_torques(h.brake, h.drive), f.scale,
                                      x[0], acc_est, g, p)
        if (sel < 0 or x[0] < p.v_abs_min or -acc_est < p.acc_abs_min
                or (z - x[0]) ** 2 > p.innov_gate ** 2 * (P[0] + R)):
            R = p.r_gate
    elif kmode:                     # crawling under ABS: the wheels swing by +-0.5 m/s
        R = max(R, p.r_low)
    R_d = p.r_meas / n_d if steady_drive else 0.0
    frozen_bias = has_ax and (braking or x[0] < V_GATE)
    x, P = _update(x, P, z, R, nok, frozen_bias, steady_drive, z_d, R_d)
    straight = valid and abs(ax_lp) < 0.1 and abs(r) < 0.02 and x[0] > 5.0
    scale = _calibrate_radii(f.scale, om, h.brake, h.drive, straight, dt, p.tau_radius)
    f = Filter(x, P, True, scale, wacc, ax_lp, t_lp, om_prev, om_prev_ok,
               a_meas if has_ax else f.ax_prev, ax_ok if has_ax else f.ax_prev_ok, kmode)
    return f, h, _outputs(x[0], P[0], om, scale, r, c, g, valid, qual)


@kernel
def kf_block(dt, omega, ax, has_ax, yaw, steer, brake, drive, geo, par, st, out):
    """Advance the state array ``st`` over n samples; write ``out`` (n, Out.SIZE).

    dt [s]; omega (n, 4) [rad/s]; ax (n,) [m/s^2] (ignored unless has_ax); yaw (n,) [rad/s];
    steer (n,) [rad]; brake, drive (n, 4) [N m]; geo: :data:`Geo`; par: :data:`Par`.
    With ``compensate_attitude`` ax is the pitch-compensated reading (before the bias b).
    Non-finite inputs are missing samples: held, a wheel without speed left out."""
    g = _geometry(geo)
    p = _params(par)
    # pitch compensation of ax (docs/sensors.md): the exact inverse of the bench's model
    k_pitch = geo[Geo.K_PITCH] if p.compensate_attitude > 0.5 else 0.0
    f, h = _load(st)
    for k in range(omega.shape[0]):
        ax_k = pitch_inverse(ax[k], k_pitch, 0.0) if k_pitch != 0.0 else ax[k]
        f, h, y = _step(f, h, ax_k, yaw[k], steer[k],
                        (omega[k, 0], omega[k, 1], omega[k, 2], omega[k, 3]),
                        (brake[k, 0], brake[k, 1], brake[k, 2], brake[k, 3]),
                        (drive[k, 0], drive[k, 1], drive[k, 2], drive[k, 3]), has_ax, dt, p, g)
        out[k, Out.V] = y[0]
        out[k, Out.V_SD] = y[1]
        for i in range(4):
            out[k, Out.KAPPA + i] = y[2][i]
            out[k, Out.KAPPA_SD + i] = y[3][i]
        out[k, Out.VALID] = 1.0 if y[4] else 0.0
        for i in range(4):
            out[k, Out.QUAL + i] = y[5][i]
    _store(st, f, h)
