"""Kernels of the force estimator's trust terms (:mod:`contactpatch.estimators.forces`).

Three per-sample pieces beside the VEF-RLS update of :mod:`._forces_kernels` (docs/forces.md):

* :func:`param_sd2` -- the parameter-aware variance ``J_p Sigma_p J_p^T`` (docs/methods.md
  §B4): the first-order sensitivity of the least-squares solution to a relative change of each
  believed parameter p, ``da/dp = (W^T W)^-1 W^T (dy/dp - dW/dp a)``, with ``(W^T W)^-1`` read
  from the RLS gain (at the equilibrium of the discrete law ``P^-1 = dt W^T W / (1 - mu)``,
  docs/methods.md §C) or the LS inverse; Sigma_p diagonal (relative sds of m, Iz, Lf, R_w,
  the brake-torque gain and the drive-torque gain).
* :func:`parity` -- the redundant row as a consistency test: the left null vector
  ``u = (c L, s L_r, s I_z/m)`` of the lateral columns of W, applied to the outputs after the
  wheel rows' Fx, gives a force residual z [N] that does not depend on the unknowns (at
  delta = 0: ``z = m a_x - sum Fx``); it is low-passed, a slowly learnt offset (aero drag,
  grade, accelerometer offset) is taken off while |a_x| is small, and the normalised
  innovation ``nu^2 / S`` with ``S = floor^2 + (tol * sum|Fx|)^2`` is averaged over a window
  (the windowed chi^2 of one degree of freedom).
* :func:`split_axle` -- the axle lateral force split between its wheels at a common slip angle
  on the believed tyre's pure-lateral Magic Formula curve (docs/methods.md §A) at each wheel's
  estimated load; the slip angle is found by a warm-started Newton iteration per sample (a
  friction-ellipse reduction by the wheels' Fx made the split worse in braking: docs/forces.md).
"""

from __future__ import annotations

import math

from contactpatch._jit import kernel
from contactpatch.estimators._layout import layout

NPAR = 8
"""Parameters of the parameter-aware sd: m, Iz, Lf, R_w, brake gain, drive gain (relative),
the accelerometers' common scale factor (relative) and the a_y offset left after the
compensations (absolute, m/s^2)."""

PAR_NAMES = ("m", "iz", "lf", "rw", "brake_gain", "drive_gain", "acc_scale", "ay_offset")
"""Their names (``--param-sd`` keys)."""

TYRE = layout("TYRE", ("fz0", 1), ("pcy1", 1), ("pdy1", 1), ("pdy2", 1), ("pey1", 1),
              ("pey2", 1), ("pky1", 1), ("pky2", 1), ("on", 1), module=__name__)
"""The believed tyre's lateral curve: F'z0 = LFZO FNOMIN [N], the MF coefficients [-] (PKY1
as |PKY1|), and 1.0 when the split uses the tyre on both axles, 2.0 on the front axle only
(the rear by the loads), 0.0 never."""

ALARM = layout("ALARM", ("alpha_z", 1), ("alpha_w", 1), ("tau_slow", 1), ("floor", 1),
               ("tol", 1), ("ax_gate", 1), ("threshold", 1), ("sd_brake", 1), ("sd_drive", 1),
               ("sd_acc", 1), ("sd_cross", 1), module=__name__)
"""Consistency test: EWMA weights of the residual low-pass and of the window, the offset's
time constant [s], the noise floor [N], the relative tolerance [-], |a_x| below which the
offset learns [m/s^2], the windowed-NIS threshold [-], and the sensor profile's structured
errors: per-wheel brake-torque gain sd, drive-torque gain sd, accelerometer scale sd [-]
(independent between wheels) and the a_y-into-a_x cross-axis sd [rad] (docs/forces.md)."""

TRUST = layout("TRUST", ("z_lp", 1), ("f_lp", 1), ("z_slow", 1), ("n_slow", 1), ("nis", 1),
               ("alpha", 2), ("t", 1), ("v_lp", 1), module=__name__)
"""Carried state: low-passed z [N] and sum|Fx| [N], the learnt offset [N] and its sample count,
windowed NIS [-], the last slip angle per axle [rad], the samples seen, the low-passed
variance of the profile's structured errors [N^2]."""

SPLIT_ITER = 1
"""Newton iterations per axle and sample (warm-started from the last sample's slip angle: one
tracks the slowly moving root at 1 kHz; docs/forces.md)."""


@kernel
def param_sd2(w, a, y, work, veh_m, iz, lf, jw, rw, pf, scale, psd, sd2, n):
    """Add the parameter-aware variances to sd2 (n) [N^2].

    w (7, n) the regressor, a (n) the estimate, y (7) the outputs; work (23 + n): [0:4] the
    rolling-resistance torques, [4:8] their change per unit relative change of Lf, [8:12] the
    brake torques with the sign of omega, [12:16] the drive torques [N m], then workspace; pf
    the RLS gain (flat), scale dt/(1 - mu) (RLS) or 1 (LS), psd (NPAR) the sds. Rows 0..2
    dense, rows 3..6 one entry each (the wheel rows)."""
    wa0 = 0.0
    wa1 = 0.0
    wa2 = 0.0
    for j in range(n):
        wa0 += w[0, j] * a[j]
        wa1 += w[1, j] * a[j]
        wa2 += w[2, j] * a[j]
    s = w[0, 4] * (-veh_m)  # = sin(delta) (row a_x, column Fy_f is -s/m)
    c = w[1, 4] * veh_m
    for k in range(NPAR):
        sig = psd[k]
        if sig == 0.0:
            continue
        for r in range(7):
            work[16 + r] = 0.0
        if k == 0:      # m: rows a_x, a_y scale 1/m; the rolling resistance scales with m
            work[16] = wa0
            work[17] = wa1
            for i in range(4):
                work[19 + i] = -work[i] / jw
        elif k == 1:    # Iz: the yaw row scales 1/Iz
            work[18] = wa2
        elif k == 2:    # Lf (Lr = L - Lf): the yaw row's lever arms, the static loads
            work[18] = -(lf / iz) * (s * (a[0] + a[1]) + c * a[4] + a[5])
            for i in range(4):
                work[19 + i] = -work[4 + i] / jw
        elif k == 3:    # R_w: the wheel rows R/J and the rolling-resistance torque
            for i in range(4):
                work[19 + i] = -work[i] / jw - (rw / jw) * a[i]
        elif k == 4:    # brake-torque gain
            for i in range(4):
                work[19 + i] = -work[8 + i] / jw
        elif k == 5:    # drive-torque gain
            for i in range(4):
                work[19 + i] = work[12 + i] / jw
        elif k == 6:    # the accelerometers' scale factor
            work[16] = y[0]
            work[17] = y[1]
        else:           # the a_y offset [m/s^2]
            work[17] = 1.0
        for i in range(n):
            work[23 + i] = w[0, i] * work[16] + w[1, i] * work[17] + w[2, i] * work[18]
        for i in range(4):
            work[23 + i] += w[3 + i, i] * work[19 + i]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += pf[n * i + j] * work[23 + j]
            x = acc * scale * sig
            sd2[i] += x * x


@kernel
def parity(w, y, veh_m, lf, lr, iz, jw, rw, st, alarm, ok, work, ax_off):
    """One sample of the consistency test; returns (nis [-], consistent). work as in
    :func:`param_sd2` ([8:12] brake torques with the sign of omega, [12:16] drive torques);
    ax_off [m/s^2] the a_x offset the compensation took off, added back: the test learns the
    raw accelerometer's offset itself (two learners in series made a ramp the test saw)."""
    s = w[0, 4] * (-veh_m)
    c = w[1, 4] * veh_m
    big_l = lf + lr
    fx_sum = 0.0
    q0 = y[0]
    q1 = y[1]
    q2 = y[2]
    for i in range(4):
        fx = y[3 + i] * jw / rw
        fx_sum += abs(fx)
        q0 -= w[0, i] * fx
        q1 -= w[1, i] * fx
        q2 -= w[2, i] * fx
    q0 += ax_off
    z = (veh_m / big_l) * (c * big_l * q0 + s * lr * q1 + s * (iz / veh_m) * q2)
    if not (ok and math.isfinite(z)):
        return st[TRUST.NIS], st[TRUST.NIS] <= alarm[ALARM.THRESHOLD]
    st[TRUST.T] += 1.0
    v_sens = ((alarm[ALARM.SD_ACC] * veh_m * y[0]) ** 2
              + (alarm[ALARM.SD_CROSS] * veh_m * y[1]) ** 2)
    for i in range(4):
        v_sens += ((alarm[ALARM.SD_BRAKE] * work[8 + i]) ** 2
                   + (alarm[ALARM.SD_DRIVE] * work[12 + i]) ** 2) / (rw * rw)
    if st[TRUST.T] == 1.0:
        st[TRUST.Z_LP] = z
        st[TRUST.F_LP] = fx_sum
        st[TRUST.V_LP] = v_sens
    az = alarm[ALARM.ALPHA_Z]
    st[TRUST.Z_LP] += az * (z - st[TRUST.Z_LP])
    st[TRUST.F_LP] += az * (fx_sum - st[TRUST.F_LP])
    st[TRUST.V_LP] += az * (v_sens - st[TRUST.V_LP])
    if abs(y[0]) < alarm[ALARM.AX_GATE]:
        # the offset: a running mean at first, then an EWMA of time constant tau_slow
        st[TRUST.N_SLOW] += 1.0
        a_slow = max(1.0 / st[TRUST.N_SLOW], alarm[ALARM.TAU_SLOW])
        st[TRUST.Z_SLOW] += a_slow * (st[TRUST.Z_LP] - st[TRUST.Z_SLOW])
    nu = st[TRUST.Z_LP] - st[TRUST.Z_SLOW]
    tol = alarm[ALARM.TOL] * st[TRUST.F_LP]
    big_s = alarm[ALARM.FLOOR] ** 2 + tol * tol + st[TRUST.V_LP]
    st[TRUST.NIS] += alarm[ALARM.ALPHA_W] * (nu * nu / big_s - st[TRUST.NIS])
    return st[TRUST.NIS], st[TRUST.NIS] <= alarm[ALARM.THRESHOLD]


@kernel
def _mf_lateral(tyre, fz, x):
    """(F, dF/dx, D) of the pure-lateral MF [N] at slip x = tan(alpha) >= 0, load fz [N]."""
    if fz <= 0.0:
        return 0.0, 0.0, 0.0
    fz0 = tyre[TYRE.FZ0]
    dfz = (fz - fz0) / fz0
    cy = tyre[TYRE.PCY1]
    dy = (tyre[TYRE.PDY1] + tyre[TYRE.PDY2] * dfz) * fz
    q = fz / (tyre[TYRE.PKY2] * fz0)
    ky = tyre[TYRE.PKY1] * fz0 * 2.0 * q / (1.0 + q * q)  # = sin(2 atan q)
    by = ky / (cy * dy)
    ey = min(tyre[TYRE.PEY1] + tyre[TYRE.PEY2] * dfz, 1.0)
    bx = by * x
    psi = bx - ey * (bx - math.atan(bx))
    phi = cy * math.atan(psi)
    f = dy * math.sin(phi)
    dpsi = by - ey * (by - by / (1.0 + bx * bx))
    df = dy * math.cos(phi) * cy * dpsi / (1.0 + psi * psi)
    return f, df, dy


@kernel
def split_axle(tyre, fy_axle, fz_l, fz_r, st, axle):
    """Left wheel's share [-] of the axle lateral force at a common slip angle."""
    fz_sum = fz_l + fz_r
    load_share = fz_l / fz_sum if fz_sum > 0 else 0.5
    on = tyre[TYRE.ON]
    if on == 0.0 or (on == 2.0 and axle == 1) or fy_axle == 0.0 or not math.isfinite(fy_axle):
        return load_share
    target = abs(fy_axle)
    x = st[TRUST.ALPHA + axle]
    if not (x > 0.0 and math.isfinite(x)):
        x = 1e-3
    f_l = 0.0
    f_r = 0.0
    for _ in range(SPLIT_ITER):
        f_l, d_l, _ = _mf_lateral(tyre, fz_l, x)
        f_r, d_r, _ = _mf_lateral(tyre, fz_r, x)
        slope = d_l + d_r
        if target >= f_l + f_r and slope <= 0.0:
            break   # at or past the peak: keep the peak's split
        if slope <= 0.0:
            x *= 0.5
            continue
        x = max(x + (target - f_l - f_r) / slope, 1e-6)
    st[TRUST.ALPHA + axle] = x
    tot = f_l + f_r
    if not (tot > 0.0):
        return load_share
    return f_l / tot


KF = layout("KF", ("r", 7), ("q_fx", 1), ("q_fy", 1), ("q_beta", 1), ("q_bax", 1),
            ("p0_f", 1), ("p0_beta", 1), ("p0_bax", 1), module=__name__)
"""Kalman filter settings: per-row measurement sds (rows a_x, a_y, r_dot [m/s^2, rad/s^2],
wheel rows [rad/s^2]), random-walk densities of Fx, Fy [N/sqrt(s)], of the brake-gain error
[1/sqrt(s)] and of the a_x offset [m/s^2/sqrt(s)], the initial sds of the forces [N], of the
brake-gain error [-] and of the a_x offset [m/s^2]."""

NX = 8
"""Kalman states: Fx FL FR RL RR, Fy front, rear [N], brake-gain error beta [-] (the believed
brake torque is (1 + beta) times the true one), a_x offset [m/s^2]."""


@kernel
def kf_init(x, pk, kf):
    """Initial state 0 and diagonal covariance (row-major pk, NX * NX)."""
    for i in range(NX * NX):
        pk[i] = 0.0
    for i in range(NX):
        x[i] = 0.0
    for i in range(6):
        pk[NX * i + i] = kf[KF.P0_F] ** 2
    pk[NX * 6 + 6] = kf[KF.P0_BETA] ** 2
    pk[NX * 7 + 7] = kf[KF.P0_BAX] ** 2


@kernel
def kf_step(x, pk, y, w, tb, jw, kf, dt, h, g):
    """One predict + update of the force Kalman filter in place (sequential scalar updates,
    the rows' noises independent); tb (4) the believed brake torques with the sign of omega
    [N m]; h, g (NX) workspaces. Returns False (nothing done) for a non-finite sample."""
    for r in range(7):
        if not math.isfinite(y[r]):
            return False
    for i in range(4):
        pk[NX * i + i] += kf[KF.Q_FX] ** 2 * dt
    for i in range(4, 6):
        pk[NX * i + i] += kf[KF.Q_FY] ** 2 * dt
    pk[NX * 6 + 6] += kf[KF.Q_BETA] ** 2 * dt
    pk[NX * 7 + 7] += kf[KF.Q_BAX] ** 2 * dt
    for r in range(7):
        for i in range(NX):
            h[i] = 0.0
        for j in range(6):
            h[j] = w[r, j]
        if r == 0:
            h[7] = 1.0
        elif r >= 3:
            h[6] = -tb[r - 3] / jw
        res = y[r]
        for i in range(NX):
            res -= h[i] * x[i]
        s = kf[KF.R + r] ** 2
        for i in range(NX):
            acc = 0.0
            for j in range(NX):
                acc += pk[NX * i + j] * h[j]
            g[i] = acc
            s += h[i] * acc
        inv_s = 1.0 / s
        for i in range(NX):
            x[i] += g[i] * res * inv_s
        for i in range(NX):
            hi = g[i] * inv_s
            for j in range(i, NX):
                pij = pk[NX * i + j] - hi * g[j]
                pk[NX * i + j] = pij
                pk[NX * j + i] = pij
    return True
