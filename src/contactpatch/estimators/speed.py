"""Vehicle speed and wheel slip from four wheel speeds and the longitudinal accelerometer.

METHODS §F (a design of this project; [ST] ch. 5 was not available). A Kalman filter on
x = [v, b] (v: vehicle speed [m/s], ISO 8855 x; b: accelerometer bias [m/s^2])::

    v_k = v_{k-1} + ((ax_{k-1} + ax_k)/2 - b_{k-1}) dt,   b_k = b_{k-1}
                                                       + process noise q_v dt, q_b dt

(ax integrated over the step with a first-order hold, the trapezoid; at the first sample and
on the first sample after a missing ax, ax_k alone. The former zero-order hold v += ax_k dt
used each sample over the step before it, half a step early: -dax dt/2, i.e. the estimate
drifted -5 mm/s low over a 10 m/s^2 brake ramp at 1 kHz, which cost the rear-wheel friction
peak with estimated speed ~2 %.)

is corrected by ONE wheel-speed measurement per sample, built from the four wheels:

* each wheel is referred to the CoG: ``v_i = omega_i R_i c_i + r y_i`` (c_i = cos(delta) at
  the front, 1 at the rear; y_i the wheel's lateral position, left positive; r the yaw rate).
  Deviation from METHODS §F, which says "front wheels / cos(delta)": a front wheel rolls
  along its own heading, so its centre moves at ~omega R (small slip angle) and the body-x
  component is omega R cos(delta). Checked on the bench (noise-free, front-right wheel):
  RMS(omega R c + r y - v) = 0.047 m/s (x cos) vs 0.082 m/s (/ cos) in step-steer, 0.019 vs
  0.047 m/s on the steady circle; on the real RevStED slalom (steer up to 29 deg) / cos
  put the estimate 13 % above the wheels. The slip outputs use the wheel-frame speed of the
  centre consistently, ``(v - r y_i) / c_i``;
* braking (a brake torque above ``brake_on``, or with the accelerometer ax < -``ax_brake``):
  the fastest wheel;
  driving (a drive torque above ``brake_on``): the mean of the non-driven wheels; otherwise the
  mean of all four. In steady driving with ax (v > 3 m/s, the driven wheels' mean torque
  within 5 % + 5 N m of its 0.5 s low-pass) the driven wheels' mean is a second measurement,
  ``v (1 + d)``: d, their traction slip, is a third state (random walk ``q_d``; an EKF update
  linearised at d), forgotten (sd 0.05, uncorrelated) whenever the torque is not steady. A
  constant slip offset does not hide the slope of v, so the driven wheels halve the variance
  of the bias learnt in a cruise, while v keeps the non-driven wheels' level;
* gating (braked wheels above 3 m/s only): the measurement variance ``r_meas`` is raised to
  ``r_gate`` when the wheel's slip against v_hat exceeds ``slip_gate``, or when its
  acceleration ``domega R`` differs from ax by more than ``acc_gate`` (the wheel is spinning
  up after an ABS release, or locking). While braking with the accelerometer, a braked wheel
  is slower than the car whenever it slips, and after an ABS release it can be faster: on the
  bench a wheel spinning up overshoots the car by up to 2.7 m/s (its tyre force lags the slip
  through the relaxation length). So a braked wheel is used only inside
  the window ``-up_gate <= (v_hat - z)/v_hat <= slip_scale``, by default empty (both 0): while
  braking, v_hat is dead reckoning on ax with the bias learnt before the braking (the bias
  state is frozen: a slipping wheel must not be explained as accelerometer bias). The bench's
  ABS keeps every wheel near its lambda* (the fastest wheel is 7-17 % below v on dry asphalt,
  25 % on cobblestone, 1.5 % on snow): no wheel is near free rolling, so there is nothing to
  update from (a +0.3 % or +1 % window moves the mean RMS of 64 runs by 0.01-0.02 %). Without ax
  neither hard gate is used (a differentiated wheel speed is too noisy
  to gate on, and a slip gate against v_hat locks the filter out for good once v_hat is
  high): the variance of a braked wheel below v_hat grows smoothly as
  ``r_meas*(1 + (slip/0.01)^2)``, so the estimate always comes back to the wheels.

Noise model (the defaults; issue 5 §1 over noise seeds). ``r_meas`` is the variance of ONE
wheel's speed sample; the mean of n wheels gets r_meas / n (the fastest wheel: n = 1). The
paper noise on omega is white at 1 kHz (band 1680 Hz > fs/2) with sd 5/3 % of the peak
speed, 0.37 m/s at 80 km/h, before the 50 Hz filter: its PSD is 1.4e-4 (m/s)^2 s per wheel,
i.e. r = 0.14 at 1 kHz (the sample sd after the filter is only 0.12 m/s, but the estimate
averages over longer than the filter's memory, where the PSD counts). q_v = 2.5e-4 covers
the paper ax noise (sd 5/3 % of the peak |ax|, 64 Hz band: PSD <= 2.1e-4 (m/s^2)^2 s up to a
1 g stop). q_b = 1e-4 (m/s^3)^2 s: a bias (grade) drift of 0.01 m/s^2 per sqrt(s). The bias is
also frozen below 3 m/s (start from rest, stop): there wheel speeds and standstill effects
say nothing reliable about it (on the bench's accel-brake run ax reads +2.8 m/s^2 for 0.4 s
while the car is still held; learning it as bias cost 2.8 % RMS later). The previous
defaults (r 0.01 for any mean, 7x too small for two wheels, q_v 1e-3, q_b 2.5e-3) let the bias
chase the wheel noise of the last few tenths of a second before the braking: seed 3 learnt
-0.059 m/s^2 on a bias-free accelerometer and gave 1.8-2.3 % RMS under ABS on every surface.

Known limitation: while braking with ax the wheels do not correct v_hat: the estimate is dead
reckoning on ax from the speed and bias learnt before the braking, and its error is one random
draw per run. Information limit: the bias comes from the slope of the wheels over the cruise
before braking; 1.3 s of four wheels at paper noise give sd(b) ~ 0.014 m/s^2 (two: 0.02),
i.e. ~0.09 m/s after the 6 s of ABS on snow. Even the true speed and a zero bias at the brake
onset leave up to 1.0 % RMS (ax noise and the sensors' 50 Hz filter delay: v_hat follows v
4.5 ms late, +0.045 m/s after a 1 g ramp; the wheels share the delay, so the slips stay
consistent).
Measured RMS under ABS with paper noise, 4 surfaces x 2 tyres x seeds 0-7: median 0.58 %, mean
0.61 %, max 1.64 %, 11 of 64 runs above 1 % (zero-order hold of ax: 0.57 / 0.61 / 1.56 %, 10
runs; the first-order hold moves each run by a ~+4 mm/s shift against a random draw of
+-50-150 mm/s, mean signed error -6.2 -> -2.3 mm/s; noise-free: median 0.20 -> 0.14 %; without
the driven wheels, ZOH: 0.54 / 0.65 / 1.74 %, 11 runs); the sd is calibrated (RMS of error/sd
0.93, 97.6 % within 2 sd).
A bias change after the braking began, or the r*vy term that the planar accelerometer
ax = dvx/dt - r vy hides in a braked lane change, persists until the braking ends (1.9 % in
the noise-free braked lane change).

Wheel-radius calibration: in straight, steady, torque-free running (|ax_lp| < 0.1 m/s^2,
|r| < 0.02 rad/s, all torques below 5 N m, v > 5 m/s) each wheel's radius scale tracks
``mean(omega)/omega_i`` with a time constant of ``tau_radius`` (30 s); R_i = R_nom * scale_i.
This corrects relative radius differences (the mean radius is the nominal one).

Degraded mode, NO accelerometer (a log without ``ax``, e.g. an OBD log): the state becomes
[v, a] with v' = a and a random-walk acceleration (``q_a``). "Braking" (fastest wheel) is
decided from the brake-torque channels only, never from the filter's own acceleration (a
log without torques, like the RevStED OBD log, always uses the mean of the four wheels; its
``brake_pressure`` is not a contract channel and is not read). Braked wheels slower than
v_hat are down-weighted, never locked out (above), so slip phases are bridged by the
extrapolated acceleration and the estimate recovers when the wheels roll again. On the
RevStED OBD slalom: RMS 0.11 m/s against speedometer/1.050 (a front-wheel speed, which
exceeds the CoG speed kinematically in the tight turns).
It is fine for normal driving and mild braking and is NOT meant for ABS braking (there the
error grows with the length of the slip phase); the output ``est_vx_sd`` grows accordingly.

Outputs: ``est_vx`` [m/s] with ``est_vx_sd``; ``est_kappa_<w>`` [-] (ISO-W longitudinal slip,
positive driving, -1 locked) with ``est_kappa_<w>_sd`` (from sd(v) only); ``est_speed_valid``
(1/0).

Invalid samples (the loader leaves gaps longer than ``max_gap_s`` as NaN): a non-finite value
in any input channel is a missing sample. Without ax the filter still predicts, on the last
valid ax (held); yaw rate, steer angle and torques hold their last valid values; a wheel
without a finite speed is left out of the measurement (the braking/driving/mean choice is made
from the wheels present; with none, the update is skipped), its acceleration and its slip
output are held (the slip on its last valid speed), and it re-enters its smoothed acceleration
afresh. Radius calibration pauses. ``est_speed_valid`` is 0 on such rows (and before the first
row with a finite wheel speed, where the outputs are v = 0, sd = ``v0_sd``); the outputs never
contain NaN, and the filter recovers from the wheels when they return.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit

from contactpatch.conventions import V_MIN_SLIP, WHEELS, wheel_channels
from contactpatch.errors import InputError
from contactpatch.vehicle.params import VehicleParams


@dataclass(frozen=True)
class SpeedOptions:
    """Tuning of the speed filter (units in brackets; see the module docstring).

    q_v: PSD of the accelerometer error [(m/s^2)^2 s]; q_b: PSD of the bias drift
    [(m/s^3)^2 s]; q_a: PSD of the acceleration random walk without ax [(m/s^3)^2 s];
    r_meas: variance of ONE wheel's speed sample [(m/s)^2] (a measurement that averages n
    wheels has r_meas / n); r_gate: variance of a gated
    measurement [(m/s)^2]; slip_gate [-]; acc_gate [m/s^2]; slip_scale: slip margin below
    v_hat within which a braked wheel still counts (with ax) [-]; brake_on: torque that counts as
    braking/driving [N m];
    ax_brake [m/s^2]; tau_radius [s]; tau_wheel_acc: smoothing of the wheel accelerations [s];
    v0_sd: initial sd of v [m/s]; b0_sd: initial sd of the bias [m/s^2]; up_gate: a braked
    wheel faster than v_hat by more than this fraction is ignored (a wheel spinning up after an
    ABS release overshoots the car while its tyre force relaxes) [-]; q_d: PSD of the drift of
    the driven wheels' slip ratio in steady driving [1/s].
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

    def packed(self) -> np.ndarray:
        """Kernel parameter vector."""
        return np.array([self.q_v, self.q_b, self.q_a, self.r_meas, self.r_gate, self.slip_gate,
                         self.acc_gate, self.slip_scale, self.brake_on, self.ax_brake,
                         self.tau_radius, self.tau_wheel_acc, self.v0_sd, self.b0_sd,
                         self.up_gate, self.q_d])


# state vector layout
_V, _B, _P00, _P01, _P11, _INIT = 0, 1, 2, 3, 4, 5
_SCALE = 6      # 6..9 radius scales
_OMP = 10       # 10..13 previous omega
_WACC = 14      # 14..17 smoothed wheel accelerations [m/s^2]
_AXLP = 18
_AXH = 19       # last valid ax, yaw rate, steer angle
_YAWH = 20
_STH = 21
_OMH = 22       # 22..25 last valid omega
_OMOK = 26      # 26..29 1 if the wheel's previous sample was valid
_BRH = 30       # 30..33 last valid brake torque
_DRH = 34       # 34..37 last valid drive torque
_D = 38         # slip ratio of the driven wheels' mean in steady driving [-]
_P02, _P12, _P22 = 39, 40, 41
_TLP = 42       # low-passed mean drive torque of the driven wheels [N m]
_AXP = 43       # ax of the previous sample (first-order hold of the prediction) [m/s^2]
_AXPOK = 44     # 1 if the previous sample's ax was valid (no gap before this one)
_NSTATE = 45
_D0_SD = 0.05   # prior sd of the driven slip at the start of a steady-driving stretch [-]
_TAU_TORQUE = 0.5   # low-pass of the drive torque for the steadiness test [s]
_NOUT = 11


def new_state() -> np.ndarray:
    """Initial filter state (not yet started; the first sample initialises v)."""
    s = np.zeros(_NSTATE)
    s[_SCALE:_SCALE + 4] = 1.0
    return s


@njit(cache=True, error_model="numpy")
def _update3(x0, x1, x2, p00, p01, p02, p11, p12, p22, h0, h2, inn, r):
    """Scalar Kalman update of a 3-state [x0, x1, x2] with h = [h0, 0, h2], innovation inn and
    variance r; P symmetric (6 entries). Returns the updated state and P."""
    g0 = p00 * h0 + p02 * h2
    g1 = p01 * h0 + p12 * h2
    g2 = p02 * h0 + p22 * h2
    s = h0 * g0 + h2 * g2 + r
    f = inn / s
    return (x0 + g0 * f, x1 + g1 * f, x2 + g2 * f, p00 - g0 * g0 / s, p01 - g0 * g1 / s,
            p02 - g0 * g2 / s, p11 - g1 * g1 / s, p12 - g1 * g2 / s, p22 - g2 * g2 / s)


@njit(cache=True, error_model="numpy")
def _kf_block(dt, omega, ax, has_ax, yaw, steer, brake, drive, geo, par, st, out):
    """Advance the filter over the block; out (n, 11): v, sd_v, kappa[4], sd_kappa[4], valid.

    geo: [R_nom, y_fl, y_fr, y_rl, y_rr, driven_fl..rr]; par: SpeedOptions.packed().
    Non-finite inputs are missing samples (module docstring): held, wheel left out.
    """
    q_v, q_b, q_a, r_meas, r_gate = par[0], par[1], par[2], par[3], par[4]
    slip_gate, acc_gate, slip_scale, brake_on, ax_brake = par[5], par[6], par[7], par[8], par[9]
    tau_r, tau_w, v0_sd, b0_sd, up_gate = par[10], par[11], par[12], par[13], par[14]
    q_d = par[15]
    rnom = geo[0]
    vi = np.zeros(4)
    ok = np.zeros(4, dtype=np.bool_)
    om = np.zeros(4)
    tb = np.zeros(4)
    tdr = np.zeros(4)
    for k in range(omega.shape[0]):
        # --- missing samples: hold the last valid value; a wheel without speed is left out
        valid = True
        ax_ok = False
        if has_ax:
            if math.isfinite(ax[k]):
                st[_AXH] = ax[k]
                ax_ok = True
            else:
                valid = False
        if math.isfinite(yaw[k]):
            st[_YAWH] = yaw[k]
        else:
            valid = False
        if math.isfinite(steer[k]):
            st[_STH] = steer[k]
        else:
            valid = False
        nok = 0
        for i in range(4):
            if math.isfinite(brake[k, i]):
                st[_BRH + i] = brake[k, i]
            else:
                valid = False
            if math.isfinite(drive[k, i]):
                st[_DRH + i] = drive[k, i]
            else:
                valid = False
            ok[i] = math.isfinite(omega[k, i])
            if ok[i]:
                st[_OMH + i] = omega[k, i]
                nok += 1
            else:
                valid = False
            om[i] = st[_OMH + i]
            tb[i] = st[_BRH + i]
            tdr[i] = st[_DRH + i]
        r = st[_YAWH]
        c = math.cos(st[_STH])
        a_meas = st[_AXH] if has_ax else 0.0
        for i in range(4):
            # a front wheel rolls along its own heading: body-x of its centre = omega R cos(delta)
            ci = c if i < 2 else 1.0
            vi[i] = om[i] * rnom * st[_SCALE + i] * ci + r * geo[1 + i]
        if st[_INIT] == 0.0:
            if nok == 0:
                # nothing to start from yet: flagged, finite placeholders
                out[k, 0] = 0.0
                out[k, 1] = v0_sd
                for i in range(8):
                    out[k, 2 + i] = 0.0
                out[k, 10] = 0.0
                continue
            vsum = 0.0
            for i in range(4):
                if ok[i]:
                    vsum += vi[i]
            st[_V] = max(vsum / nok, 0.0)
            st[_B] = 0.0
            st[_P00] = v0_sd * v0_sd
            st[_P01] = 0.0
            st[_P11] = b0_sd * b0_sd
            st[_D] = 0.0
            st[_P02] = 0.0
            st[_P12] = 0.0
            st[_P22] = _D0_SD * _D0_SD
            st[_TLP] = 0.0
            for i in range(4):
                st[_OMP + i] = om[i]
                st[_OMOK + i] = 1.0 if ok[i] else 0.0
                st[_WACC + i] = a_meas
            st[_AXLP] = a_meas
            st[_AXP] = a_meas       # first sample: the hold has no previous ax
            st[_AXPOK] = 1.0 if ax_ok else 0.0
            st[_INIT] = 1.0
        # wheel accelerations (first-order smoothed differences) and a slow ax for the gates;
        # held while the wheel is missing, and no difference across a gap
        aw = dt / (tau_w + dt)
        for i in range(4):
            if not ok[i]:
                st[_OMOK + i] = 0.0
                continue
            if st[_OMOK + i] > 0.5:
                acc = (om[i] - st[_OMP + i]) / dt * rnom * st[_SCALE + i]
                st[_WACC + i] += aw * (acc - st[_WACC + i])
            st[_OMP + i] = om[i]
            st[_OMOK + i] = 1.0
        # --- predict
        v, b = st[_V], st[_B]
        p00, p01, p11 = st[_P00], st[_P01], st[_P11]
        if has_ax:
            # x = [v, b]: v += (ax_avg - b) dt; F = [[1, -dt], [0, 1]]; ax_avg the trapezoid
            # over the step, or ax_k alone when either end is missing (held) or after a gap
            a_step = 0.5 * (st[_AXP] + a_meas) if (ax_ok and st[_AXPOK] > 0.5) else a_meas
            st[_AXP] = a_meas
            st[_AXPOK] = 1.0 if ax_ok else 0.0
            v = v + (a_step - b) * dt
            n00 = p00 - 2.0 * dt * p01 + dt * dt * p11 + q_v * dt
            n01 = p01 - dt * p11
            n11 = p11 + q_b * dt
        else:
            # x = [v, a]: v += a dt; F = [[1, dt], [0, 1]]
            v = v + b * dt
            n00 = p00 + 2.0 * dt * p01 + dt * dt * p11
            n01 = p01 + dt * p11
            n11 = p11 + q_a * dt
        p00, p01, p11 = n00, n01, n11
        # driven slip d: a random walk, uncorrelated with [v, b] except in steady driving
        d, p02, p12 = st[_D], st[_P02], st[_P12]
        p22 = st[_P22] + q_d * dt
        p02 = p02 - dt * p12 if has_ax else p02 + dt * p12
        acc_est = (a_meas - b) if has_ax else b
        st[_AXLP] += dt / (0.2 + dt) * (acc_est - st[_AXLP])
        # --- measurement selection
        # without ax the filter's own acceleration must not decide "braking" (once v_hat
        # drifted high it would keep choosing and distrusting the wheels): torques only
        braking = has_ax and acc_est < -ax_brake
        driving = False
        for i in range(4):
            if tb[i] > brake_on:
                braking = True
            if geo[5 + i] > 0.5 and tdr[i] > brake_on:
                driving = True
        # the measurement from the wheels present (all four when nothing is missing)
        sel = -1
        z = 0.0
        zall = 0.0
        for i in range(4):
            if ok[i]:
                zall += vi[i]
        zall = zall / nok if nok > 0 else 0.0
        n_used = float(max(nok, 1))
        z_d = 0.0       # mean of the driven wheels present (used in steady driving)
        n_d = 0.0
        t_drv = 0.0     # mean drive torque of the driven wheels
        n_drv = 0.0
        for i in range(4):
            if geo[5 + i] > 0.5:
                t_drv += tdr[i]
                n_drv += 1.0
        t_drv = t_drv / n_drv if n_drv > 0.0 else 0.0
        if braking:
            n_used = 1.0
            for i in range(4):
                if ok[i] and (sel < 0 or vi[i] > z):
                    z = vi[i]
                    sel = i
        elif driving:
            cnt = 0.0
            for i in range(4):
                if ok[i] and geo[5 + i] < 0.5:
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
                n_d = 0.0       # no non-driven wheel: the driven slip is not observable
            if n_d > 0.0:
                z_d = z_d / n_d
        else:
            z = zall
        vref = max(abs(v), V_MIN_SLIP)
        slip = (v - z) / vref
        rv = r_meas / n_used
        # the slip gate only applies to a braked wheel above walking speed: in traction the
        # reference is free-rolling (or the mean), and a gate on a lagging v_hat would lock
        # the filter out of its own measurements (start from rest, stop)
        if sel >= 0 and has_ax and abs(slip) > slip_gate and v > 3.0:
            rv = r_gate
        if sel >= 0:
            if has_ax and v > 3.0:
                if abs(st[_WACC + sel] - acc_est) > acc_gate:
                    rv = r_gate
                # braked wheels are never faster than the car: only a wheel at or above v_hat
                # says something the accelerometer does not
                if slip > slip_scale or slip < -up_gate:
                    rv = r_gate
            elif slip > 0.0:
                # no accelerometer: the wheels are all there is; trust falls with the slip
                rv = rv * (1.0 + (slip / 0.01) ** 2)
        # --- update with H = [1, 0]; while braking with the accelerometer (or below 3 m/s) the
        # bias is frozen (a suboptimal gain K = [k0, 0], Joseph-form covariance): slipping
        # wheels must not be explained as accelerometer bias.
        # Steady driving (with ax, above 3 m/s, the non-driven wheels present, the drive torque
        # steady): the driven wheels also measure v, through their slip d (constant while the
        # torque is); otherwise d is forgotten (prior sd _D0_SD, no correlation with [v, b])
        st[_TLP] += dt / (_TAU_TORQUE + dt) * (t_drv - st[_TLP])
        steady_drive = (has_ax and driving and not braking and v > 3.0 and n_d > 0.0
                        and abs(t_drv - st[_TLP]) <= 0.05 * abs(st[_TLP]) + 5.0)
        if not steady_drive:
            p02 = 0.0
            p12 = 0.0
            p22 = _D0_SD * _D0_SD
        s_inn = p00 + rv
        k0 = p00 / s_inn
        inn = z - v
        if nok == 0:
            # no wheel speed: predict only
            q00, q01, q11 = p00, p01, p11
        elif has_ax and (braking or v < 3.0):
            v = v + k0 * inn
            q00 = (1.0 - k0) * (1.0 - k0) * p00 + k0 * k0 * rv
            q01 = (1.0 - k0) * p01
            q11 = p11
        elif steady_drive:
            # two scalar updates of [v, b, d]: non-driven mean (h = [1, 0, 0]), then the
            # driven mean z_d = v (1 + d) (linearised: h = [1 + d, 0, v])
            v, b, d, p00, p01, p02, p11, p12, p22 = _update3(
                v, b, d, p00, p01, p02, p11, p12, p22, 1.0, 0.0, inn, rv)
            v, b, d, p00, p01, p02, p11, p12, p22 = _update3(
                v, b, d, p00, p01, p02, p11, p12, p22, 1.0 + d, v, z_d - v * (1.0 + d),
                r_meas / n_d)
            q00, q01, q11 = p00, p01, p11
        else:
            k1 = p01 / s_inn
            v = v + k0 * inn
            b = b + k1 * inn
            q00 = (1.0 - k0) * p00
            q01 = (1.0 - k0) * p01
            q11 = p11 - k1 * p01
        st[_V], st[_B] = v, b
        st[_P00], st[_P01], st[_P11] = q00, q01, q11
        st[_D], st[_P02], st[_P12], st[_P22] = d, p02, p12, p22
        # --- radius calibration in straight, steady, torque-free running
        steady = valid and abs(st[_AXLP]) < 0.1 and abs(r) < 0.02 and v > 5.0
        for i in range(4):
            if tb[i] > 5.0 or abs(tdr[i]) > 5.0 or om[i] <= 0.0:
                steady = False
        if steady:
            om_mean = 0.25 * (om[0] + om[1] + om[2] + om[3])
            ar = dt / (tau_r + dt)
            for i in range(4):
                st[_SCALE + i] += ar * (om_mean / om[i] - st[_SCALE + i])
        # --- outputs
        sd_v = math.sqrt(max(q00, 0.0))
        out[k, 0] = v
        out[k, 1] = sd_v
        for i in range(4):
            # wheel-frame speed of the centre, rolling along its heading: (v - r y) / cos(delta)
            ci = c if i < 2 else 1.0
            vwx = (v - r * geo[1 + i]) / ci
            den = max(abs(vwx), V_MIN_SLIP)
            wr = om[i] * rnom * st[_SCALE + i]
            out[k, 2 + i] = (wr - vwx) / den
            out[k, 6 + i] = abs(wr) / (ci * den * den) * sd_v if abs(vwx) > V_MIN_SLIP else \
                sd_v / (ci * den)
        out[k, 10] = 1.0 if valid else 0.0


def _geometry(vp: VehicleParams) -> np.ndarray:
    driven = {"fwd": (1, 1, 0, 0), "rwd": (0, 0, 1, 1), "awd": (1, 1, 1, 1)}[vp.drive]
    return np.array([vp.rw, vp.tf / 2, -vp.tf / 2, vp.tr / 2, -vp.tr / 2, *driven], dtype=float)


@dataclass(frozen=True)
class SpeedResult:
    """Speed-filter output on every input row.

    vx: v_hat [m/s], ISO 8855 x; vx_sd [m/s]; kappa: ISO-W slip [-] (n, 4), positive driving;
    kappa_sd [-] (n, 4); radius: calibrated rolling radius per wheel at the end [m] (4,);
    has_ax: False in the degraded no-accelerometer mode; valid (n,) bool: False on rows with a
    missing (non-finite) input sample, where the estimate is held over / predicted.
    """

    vx: np.ndarray
    vx_sd: np.ndarray
    kappa: np.ndarray
    kappa_sd: np.ndarray
    radius: np.ndarray
    has_ax: bool
    valid: np.ndarray | None = None

    def to_frame(self) -> pd.DataFrame:
        """est_vx, est_vx_sd, est_kappa_<w>, est_kappa_<w>_sd, est_speed_valid (int8 1/0)."""
        cols = {"est_vx": self.vx, "est_vx_sd": self.vx_sd}
        for i, w in enumerate(WHEELS):
            cols[f"est_kappa_{w}"] = self.kappa[:, i]
            cols[f"est_kappa_{w}_sd"] = self.kappa_sd[:, i]
        valid = np.ones(len(self.vx), bool) if self.valid is None else self.valid
        cols["est_speed_valid"] = np.asarray(valid).astype(np.int8)
        return pd.DataFrame(cols)


def frame_columns(df: pd.DataFrame, names) -> np.ndarray:
    """Columns ``names`` of ``df`` as an (n, k) float64 array; missing ones are zeros.

    One ``to_numpy`` of the whole frame (a view of a single float block, ~4 us) and a dict
    lookup of the names (pandas' ``get_indexer`` on a string index costs ~0.25 ms); a frame
    with non-numeric columns goes column by column (~40 us each)."""
    names = list(names)
    pos = {c: i for i, c in enumerate(df.columns.tolist())}
    idx = [pos.get(c, -1) for c in names]
    n = len(df)
    if all(k >= 0 for k in idx):
        try:
            whole = df.to_numpy(dtype=float)
        except (TypeError, ValueError):
            whole = None
        if whole is not None:
            return np.ascontiguousarray(whole[:, idx])
    out = np.zeros((n, len(names)))
    for j, (name, k) in enumerate(zip(names, idx, strict=True)):
        if k >= 0:
            out[:, j] = df[name].to_numpy(float)
    return out


def _inputs(df: pd.DataFrame):
    if "t" not in df or len(df) < 2:
        raise InputError("speed estimator needs a time column 't' and at least 2 rows",
                         channel="t")
    missing = [c for c in wheel_channels("omega") if c not in df]
    if missing:
        raise InputError("speed estimator needs the four wheel speeds", channel=missing[0])
    names = ["t", "ax", "yaw_rate", "steer_angle", *wheel_channels("omega"),
             *wheel_channels("brake_torque"), *wheel_channels("drive_torque")]
    a = frame_columns(df, names)
    t = a[:, 0]
    dts = np.diff(t)
    if not (np.all(np.isfinite(t)) and np.all(dts > 0)):
        raise InputError("time must be finite and strictly increasing", channel="t")
    dt = float(np.median(dts))
    if np.max(np.abs(dts - dt)) > 0.01 * dt:
        raise InputError("speed estimator needs a uniform sample rate; resample first",
                         channel="t")
    # non-finite samples of the other channels are missing samples, held by the kernel
    arrays = {"ax": a[:, 1].copy(), "yaw_rate": a[:, 2].copy(), "steer_angle": a[:, 3].copy(),
              "omega": np.ascontiguousarray(a[:, 4:8]),
              "brake_torque": np.ascontiguousarray(a[:, 8:12]),
              "drive_torque": np.ascontiguousarray(a[:, 12:16])}
    return dt, arrays, "ax" in df


def estimate_speed(df: pd.DataFrame, vehicle: VehicleParams,
                   options: SpeedOptions | None = None) -> SpeedResult:
    """Batch face: v_hat and slips over a whole log (uniform rate; ``ax`` optional)."""
    dt, a, has_ax = _inputs(df)
    st = new_state()
    out = np.zeros((len(df), _NOUT))
    _kf_block(dt, np.ascontiguousarray(a["omega"]), a["ax"], has_ax, a["yaw_rate"],
              a["steer_angle"], np.ascontiguousarray(a["brake_torque"]),
              np.ascontiguousarray(a["drive_torque"]), _geometry(vehicle),
              (options or SpeedOptions()).packed(), st, out)
    return SpeedResult(out[:, 0], out[:, 1], out[:, 2:6], out[:, 6:10],
                       vehicle.rw * st[_SCALE:_SCALE + 4].copy(), has_ax, out[:, 10] > 0.5)


class SpeedEstimator:
    """Streaming face: ``step(...)`` per sample; same kernel and numbers as the batch face.

    dt: sample time [s]; has_ax: False for the degraded no-accelerometer mode. A NaN input is
    a missing sample, as in the batch face; ``valid`` tells whether the last step had all its
    inputs.
    """

    def __init__(self, vehicle: VehicleParams, dt: float, has_ax: bool = True,
                 options: SpeedOptions | None = None) -> None:
        self.dt = float(dt)
        self.has_ax = bool(has_ax)
        self._geo = _geometry(vehicle)
        self._par = (options or SpeedOptions()).packed()
        self._rnom = vehicle.rw
        self.state = new_state()
        self._out = np.zeros((1, _NOUT))

    def step(self, omega, ax: float = 0.0, yaw_rate: float = 0.0, steer_angle: float = 0.0,
             brake_torque=(0.0, 0.0, 0.0, 0.0), drive_torque=(0.0, 0.0, 0.0, 0.0)):
        """One sample (wheel speeds [rad/s] in wheel order, ax [m/s^2], r [rad/s], delta [rad],
        torques [N m]) -> (v_hat [m/s], sd [m/s], kappa (4,), kappa_sd (4,))."""
        _kf_block(self.dt, np.asarray(omega, float).reshape(1, 4), np.array([float(ax)]),
                  self.has_ax, np.array([float(yaw_rate)]), np.array([float(steer_angle)]),
                  np.asarray(brake_torque, float).reshape(1, 4),
                  np.asarray(drive_torque, float).reshape(1, 4), self._geo, self._par,
                  self.state, self._out)
        o = self._out[0]
        return float(o[0]), float(o[1]), o[2:6].copy(), o[6:10].copy()

    @property
    def valid(self) -> bool:
        """False if the last step had a missing (non-finite) input sample."""
        return bool(self._out[0, 10] > 0.5)

    @property
    def radius(self) -> np.ndarray:
        """Calibrated rolling radius per wheel [m]."""
        return self._rnom * self.state[_SCALE:_SCALE + 4].copy()


def run(df: pd.DataFrame, meta: dict, options) -> pd.DataFrame:
    """CLI face: est_vx, est_vx_sd, est_kappa_<w>, est_kappa_<w>_sd, est_speed_valid.

    options: :class:`contactpatch.estimators.EstimateOptions` (its ``vehicle`` is used).
    """
    return estimate_speed(df, options.vehicle).to_frame()
