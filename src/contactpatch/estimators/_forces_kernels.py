"""Kernels of the tyre-force estimator (:mod:`contactpatch.estimators.forces`).

Per sample: signal conditioning (:func:`contactpatch.estimators._conditioning.condition`), the
quasi-static loads (:mod:`contactpatch.vehicle.loads`), the outputs y and the regressor W(delta)
of [K eq 28] (docs/methods.md §C), the a-priori residual statistics, the RLS step
(:func:`contactpatch.estimators.rls.rls_step`) or a memoryless least-squares solve, the sandwich
standard deviations and the split of the axle lateral forces by load. One loop,
:func:`_forces_loop`, specialised by literal arguments into two drivers: :func:`_forces_run`, the
readable reference (any number of unknowns, RLS or LS, dense sums), and :func:`_forces_run6`,
the default problem (six unknowns, RLS) with literal sizes, the sparsity of the wheel rows and W
refilled only when delta changes; the two give the same numbers bitwise (tested).

Both drivers take three packed vectors: parameters ``cfg`` (layout :data:`CFG`), state
``state`` (layout :data:`STATE`, carried in place) and the output rows ``out`` (layout
:data:`OUT`). [K]: Khaknejad et al. (2012).
"""

from __future__ import annotations

import math

import numpy as np

from contactpatch._jit import formula, kernel
from contactpatch.conventions import G
from contactpatch.estimators._conditioning import CCFG, CST, RAW, SIG, compensate, condition
from contactpatch.estimators._forces_trust import (
    ALARM,
    KF,
    NPAR,
    NX,
    TRUST,
    TYRE,
    kf_step,
    param_sd2,
    parity,
    split_axle,
)
from contactpatch.estimators._layout import layout
from contactpatch.estimators.rls import PRM, rls_step
from contactpatch.estimators.svf import SVF_STATE
from contactpatch.vehicle.loads import _loads_at

VEH = layout("VEH", ("m", 1), ("iz", 1), ("lf", 1), ("lr", 1), ("tf", 1), ("tr", 1), ("h", 1),
             ("rw", 1), ("jw", 1), ("f_roll", 1), ("chi_front", 1), module=__name__)
"""Vehicle parameters of the kernels (SI): see :func:`vehicle_vector`."""

ROW = layout("ROW", ("ax", 1), ("ay", 1), ("r_dot", 1), ("wheel", 4), module=__name__)
"""Rows of y and W: a_x [m/s^2], a_y [m/s^2], r_dot [rad/s^2], the four wheel rows [rad/s^2];
each wheel row has one nonzero entry, in column ``wheel index`` (Fx of that wheel)."""

A = layout("A", ("fx", 4), ("fy_axle", 2), ("fres", 1), module=__name__)
"""The unknowns [N]: Fx per wheel, axle lateral forces front and rear, F_res (7th, optional)."""

CFG = layout("CFG", ("veh", VEH.SIZE), ("prm", PRM.SIZE), ("sd_alpha", 1), ("filter_all", 1),
             ("n", 1), ("method", 1), ("svf", RAW.SIZE * 8), ("comp", CCFG.SIZE),
             ("psd", NPAR), ("alarm", ALARM.SIZE), ("tyre", TYRE.SIZE), ("kf", KF.SIZE),
             module=__name__)
"""Parameter vector: vehicle, RLS parameters, EWMA weight of the residual statistics, the
filter_all flag, the number of unknowns, the method (0 RLS, 1 LS), SVF coefficients (16 x 8),
the compensations (:data:`contactpatch.estimators._conditioning.CCFG`), the relative sds of
the believed parameters, the consistency test, the believed tyre and the Kalman filter's
settings (:mod:`contactpatch.estimators._forces_trust`)."""

STATE = layout("STATE", ("svf", RAW.SIZE * SVF_STATE), ("hold", RAW.SIZE), ("res_var", ROW.SIZE),
               ("res_cov", ROW.SIZE), ("res_last", ROW.SIZE), ("a", A.SIZE),
               ("p", A.SIZE * A.SIZE), ("comp", CST.SIZE), ("trust", TRUST.SIZE),
               ("kx", NX), ("kp", NX * NX), module=__name__)
"""State vector: SVF states (16 x 4), last valid raw values, per row the running mean of the
squared a-priori residual, of its lag-1 product and the last residual; the estimate a and P
(row-major n x n in the first n * n entries); the compensations' state (learnt offsets,
:data:`contactpatch.estimators._conditioning.CST`); the trust terms' state (layout
TRUST); the Kalman filter's state and covariance (method kf)."""

OUT = layout("OUT", ("a", A.SIZE), ("sd", A.SIZE), ("fz", 4), ("fy", 4), ("lam", 1),
             ("ok", 1), ("sd_noise", A.SIZE), ("nis", 1), ("consistent", 1), module=__name__)
"""Output row: estimate (unknowns beyond n are 0), its sd (noise and parameters), loads Fz,
wheel Fy, lambda [1/s], 1.0 where the update was done, the noise-driven part of the sd, the
windowed NIS of the consistency test [-] and 1.0 while it holds."""

METHOD_RLS = 0
METHOD_LS = 1
METHOD_KF = 2
SGN_BAND = 0.1
"""|omega| [rad/s] below which sgn(omega) is linear (a smooth sign at standstill)."""
LAM_MIN_SD = 0.1
"""Smallest forgetting rate [1/s] used by the sandwich sd (no division by 0)."""
AR1_MAX = 0.99
"""Largest lag-1 autocorrelation of the AR(1) inflation of the residual variance."""


def vehicle_vector(p) -> np.ndarray:
    """The kernels' vehicle parameters.

    Parameters
    ----------
    p : contactpatch.vehicle.params.VehicleParams
        The believed vehicle.

    Returns
    -------
    numpy.ndarray, shape (11,)
        m [kg], iz [kg m^2], lf, lr, tf, tr, h, rw [m], jw [kg m^2], f_roll [-], chi_front [-]
        in the layout :data:`VEH`.
    """
    return np.array([p.m, p.iz, p.lf, p.lr, p.tf, p.tr, p.h, p.rw, p.jw, p.f_roll, p.chi_front])


@formula
def _fill_w_delta(w, delta, veh):
    """The delta-dependent entries of W [K eq 28] (docs/methods.md §C)."""
    m, iz, lf, tf = veh[VEH.M], veh[VEH.IZ], veh[VEH.LF], veh[VEH.TF]
    c = math.cos(delta)
    s = math.sin(delta)
    w[ROW.AX, A.FX + 0] = c / m
    w[ROW.AX, A.FX + 1] = c / m
    w[ROW.AX, A.FY_AXLE] = -s / m
    w[ROW.AY, A.FX + 0] = s / m
    w[ROW.AY, A.FX + 1] = s / m
    w[ROW.AY, A.FY_AXLE] = c / m
    w[ROW.R_DOT, A.FX + 0] = (lf * s - 0.5 * tf * c) / iz
    w[ROW.R_DOT, A.FX + 1] = (lf * s + 0.5 * tf * c) / iz
    w[ROW.R_DOT, A.FY_AXLE] = lf * c / iz


@kernel
def _fill_w(w, delta, veh, fres):
    """W(delta) [K eq 28] into w (7, 6 or 7); fres: the 7th column [-1/m, 0, ...]."""
    m, iz, lr, tr = veh[VEH.M], veh[VEH.IZ], veh[VEH.LR], veh[VEH.TR]
    w[:, :] = 0.0
    _fill_w_delta(w, delta, veh)
    w[ROW.AX, A.FX + 2] = 1.0 / m
    w[ROW.AX, A.FX + 3] = 1.0 / m
    w[ROW.AY, A.FY_AXLE + 1] = 1.0 / m
    w[ROW.R_DOT, A.FX + 2] = -0.5 * tr / iz
    w[ROW.R_DOT, A.FX + 3] = 0.5 * tr / iz
    w[ROW.R_DOT, A.FY_AXLE + 1] = -lr / iz
    for i in range(4):
        w[ROW.WHEEL + i, A.FX + i] = veh[VEH.RW] / veh[VEH.JW]
    if fres:
        w[ROW.AX, A.FRES] = -1.0 / m


@formula
def _outputs(sig, veh, fz, y):
    """y (7) from one conditioned sample sig (layout SIG) [K eq 2-3]; fz (4) [N] filled as a
    by-product (the loads at the measured a_x, a_y, floored at 0)."""
    _loads_at(sig[SIG.AX], sig[SIG.AY], veh[VEH.M], veh[VEH.LF], veh[VEH.LR], veh[VEH.TF],
              veh[VEH.TR], veh[VEH.H], veh[VEH.CHI_FRONT], G, 0.0, fz, 0)
    rw, jw, fr = veh[VEH.RW], veh[VEH.JW], veh[VEH.F_ROLL]
    y[ROW.AX] = sig[SIG.AX]
    y[ROW.AY] = sig[SIG.AY]
    y[ROW.R_DOT] = sig[SIG.R_DOT]
    for i in range(4):
        sgn = max(-1.0, min(1.0, sig[SIG.OMEGA + i] / SGN_BAND))
        t_roll = fr * fz[i] * rw * sgn
        y[ROW.WHEEL + i] = ((sig[SIG.TORQUE + i] - sig[SIG.BRAKE + i] * sgn - t_roll) / jw
                            - sig[SIG.OMEGA_DOT + i])


@formula
def _row_times_a(w, a, r, res, n, n_dense):
    """res - W[r] a (wheel rows r >= n_dense: their one entry)."""
    if r < n_dense:
        for j in range(n):
            res -= w[r, j] * a[j]
    else:
        c = r - n_dense
        res -= w[r, c] * a[c]
    return res


@formula
def _residual_stats(y, w, a, state, sd_alpha, n, n_dense):
    """EWMA of the a-priori residuals r_k = y - W a: mean r_k^2, mean r_k r_{k-1}, last r_k."""
    for r in range(ROW.SIZE):
        res = _row_times_a(w, a, r, y[r], n, n_dense)
        var = STATE.RES_VAR + r
        cov = STATE.RES_COV + r
        last = STATE.RES_LAST + r
        state[var] += sd_alpha * (res * res - state[var])
        state[cov] += sd_alpha * (res * state[last] - state[cov])
        state[last] = res


@formula
def _p_times_row(pf, w, r, i, n, n_dense):
    """(P w_r)_i with P row-major flat (wheel rows: one entry)."""
    if r < n_dense:
        acc = 0.0
        for j in range(n):
            acc += pf[n * i + j] * w[r, j]
        return acc
    c = r - n_dense
    return pf[n * i + c] * w[r, c]


@formula
def _sandwich_sd(pf, w, state, lam, dt, method, sd, var, pw, n, n_dense):
    """Noise-driven variance of a into sd: ``dt/(2 lam) sum_r var_r (P w_r)_i^2`` (RLS; var_r the
    residual EWMA times the AR(1) factor (1 + rho)/(1 - rho)), or ``sum_r var_r (P w_r)_i^2``
    with the LS covariance in P (docs/notes/forces.md: why the AR(1) factor)."""
    for r in range(ROW.SIZE):
        var_r = state[STATE.RES_VAR + r]
        if method == METHOD_RLS and var_r > 0.0:
            rho = min(max(state[STATE.RES_COV + r] / var_r, 0.0), AR1_MAX)
            var_r *= (1.0 + rho) / (1.0 - rho)
        var[r] = var_r
        for i in range(n):
            pw[r, i] = _p_times_row(pf, w, r, i, n, n_dense)
    scale = dt / (2.0 * max(lam, LAM_MIN_SD)) if method == METHOD_RLS else 1.0
    for i in range(n):
        acc = 0.0
        for r in range(ROW.SIZE):
            acc += var[r] * pw[r, i] * pw[r, i]
        sd[i] = acc * scale


@formula
def _write_row(out, k, a, sd2, sdn2, fz, lam, ok, n, fy_share, nis, consistent):
    """Output row k (layout OUT): a, its sd (from the variances sd2) and noise-driven sd (from
    sdn2), fz, the axle Fy split by the left shares fy_share (2), lambda, the test."""
    for i in range(A.SIZE):
        out[k, OUT.A + i] = a[i] if i < n else 0.0
        out[k, OUT.SD + i] = math.sqrt(sd2[i]) if i < n else 0.0
        out[k, OUT.SD_NOISE + i] = math.sqrt(sdn2[i]) if i < n else 0.0
    for i in range(4):
        out[k, OUT.FZ + i] = fz[i]
    for axle in range(2):
        fy_axle = a[A.FY_AXLE + axle]
        fy_left = fy_axle * fy_share[axle]
        out[k, OUT.FY + 2 * axle] = fy_left
        out[k, OUT.FY + 2 * axle + 1] = fy_axle - fy_left
    out[k, OUT.LAM] = lam
    out[k, OUT.OK] = 1.0 if ok else 0.0
    out[k, OUT.NIS] = nis
    out[k, OUT.CONSISTENT] = 1.0 if consistent else 0.0


@kernel
def _trust_terms(sig, w, y, a, pf, fz, veh, dt, psd, tyre, st, lam, method, sd2, sdn2,
                 fy_share, work, n):
    """The parameter-aware variance added to sd2 (sdn2 keeps the noise part), the left shares
    of the axle lateral forces. work (23 + n): y_roll and its Lf change, tb, td (4 each),
    dd (7), v (n)."""
    rw, jw, fr = veh[VEH.RW], veh[VEH.JW], veh[VEH.F_ROLL]
    for i in range(n):
        sdn2[i] = sd2[i]
    # the static load moved per unit relative change of Lf: -/+ m g Lf / (2 L) front/rear
    dfz_lf = veh[VEH.M] * G * veh[VEH.LF] / (2.0 * (veh[VEH.LF] + veh[VEH.LR]))
    for i in range(4):
        sgn = max(-1.0, min(1.0, sig[SIG.OMEGA + i] / SGN_BAND))
        work[i] = fr * fz[i] * rw * sgn
        work[4 + i] = fr * (dfz_lf if i >= 2 else -dfz_lf) * rw * sgn
        work[8 + i] = sig[SIG.BRAKE + i] * sgn
        work[12 + i] = sig[SIG.TORQUE + i]
    if method == METHOD_RLS:
        mu = math.exp(-max(lam, LAM_MIN_SD) * dt)
        scale = dt / (1.0 - mu)
    else:
        scale = 1.0
    param_sd2(w, a, y, work, veh[VEH.M], veh[VEH.IZ], veh[VEH.LF], jw, rw, pf, scale, psd,
              sd2, n)
    for axle in range(2):
        fy_share[axle] = split_axle(tyre, a[A.FY_AXLE + axle], fz[2 * axle], fz[2 * axle + 1],
                                    st, axle)


@kernel
def _ls_solve(w, y, a, pf):
    """Memoryless least squares ``a = (W^T W)^-1 W^T y``; pf (n * n) = (W^T W)^-1, so that the
    sandwich formula with scale 1 gives the LS covariance."""
    n = a.shape[0]
    p = w.shape[0]
    ata = np.zeros((n, n))
    aty = np.zeros(n)
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for r in range(p):
                acc += w[r, i] * w[r, j]
            ata[i, j] = acc
        acc = 0.0
        for r in range(p):
            acc += w[r, i] * y[r]
        aty[i] = acc
    inv = np.linalg.inv(ata)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += inv[i, j] * aty[j]
        a[i] = acc
        for j in range(n):
            pf[n * i + j] = inv[i, j]
    return True


@kernel
def _kf_update(sig, w, y, a, pf, veh, cfg, state, dt):
    """Method kf: one Kalman step (states in STATE.KX, KP); a <- its forces, pf <- the LS
    inverse (W^T W)^-1 for the parameter-aware sd."""
    tb = np.zeros(4)
    for i in range(4):
        sgn = max(-1.0, min(1.0, sig[SIG.OMEGA + i] / SGN_BAND))
        tb[i] = sig[SIG.BRAKE + i] * sgn
    x = state[STATE.KX:STATE.KX + NX]
    kp = state[STATE.KP:STATE.KP + NX * NX]
    ok = kf_step(x, kp, y, w, tb, veh[VEH.JW], cfg[CFG.KF:CFG.KF + KF.SIZE], dt, np.zeros(NX),
                 np.zeros(NX))
    scratch = np.zeros(6)
    _ls_solve(w[:, :6], y, scratch, pf)
    for i in range(6):
        a[i] = x[i]
    return ok


@formula
def _forces_loop(raw, cfg, state, out, n, method, n_dense, refill_on_change):
    """The estimator over raw (N, 16) (layout RAW) into out (N, 24) (layout OUT).

    n: number of unknowns (6, or 7 with F_res); method: METHOD_RLS or METHOD_LS; rows r >=
    n_dense of W are used sparse; refill_on_change: refill W only when delta changes.
    """
    veh = cfg[CFG.VEH:CFG.VEH + VEH.SIZE]
    prm = cfg[CFG.PRM:CFG.PRM + PRM.SIZE]
    dt = prm[PRM.DT]
    sd_alpha = cfg[CFG.SD_ALPHA]
    filter_all = cfg[CFG.FILTER_ALL] != 0.0
    svf_c = cfg[CFG.SVF:CFG.SVF + RAW.SIZE * 8].reshape((RAW.SIZE, 8))
    svf_state = state[STATE.SVF:STATE.SVF + RAW.SIZE * SVF_STATE].reshape((RAW.SIZE, SVF_STATE))
    hold = state[STATE.HOLD:STATE.HOLD + RAW.SIZE]
    ccfg = cfg[CFG.COMP:CFG.COMP + CCFG.SIZE]
    cst = state[STATE.COMP:STATE.COMP + CST.SIZE]
    comp_on = ccfg[CCFG.ATT] != 0.0 or ccfg[CCFG.LEARN] != 0.0
    a = state[STATE.A:STATE.A + n]
    pf = state[STATE.P:STATE.P + n * n]
    w = np.zeros((ROW.SIZE, n))
    y = np.zeros(ROW.SIZE)
    fz = np.zeros(4)
    g = np.zeros(n)
    p_saved = np.zeros(n * n)
    sig = np.zeros(SIG.SIZE)
    var = np.zeros(ROW.SIZE)
    pw = np.zeros((ROW.SIZE, n))
    sd = np.zeros(n)
    sdn = np.zeros(n)
    fy_share = np.zeros(2)
    work = np.zeros(23 + n)
    st = state[STATE.TRUST:STATE.TRUST + TRUST.SIZE]
    alarm = cfg[CFG.ALARM:CFG.ALARM + ALARM.SIZE]
    psd = cfg[CFG.PSD:CFG.PSD + NPAR]
    tyre = cfg[CFG.TYRE:CFG.TYRE + TYRE.SIZE]
    _fill_w(w, 0.0, veh, n > A.FRES)
    delta_w = np.nan
    for k in range(raw.shape[0]):
        ok = condition(raw, k, svf_c, svf_state, hold, filter_all, sig)
        if comp_on:
            compensate(sig, ccfg, cst, ok)
        if not refill_on_change or sig[SIG.DELTA] != delta_w:  # NaN never equals
            _fill_w_delta(w, sig[SIG.DELTA], veh)
            delta_w = sig[SIG.DELTA]
        _outputs(sig, veh, fz, y)
        lam = 0.0
        if ok:
            _residual_stats(y, w, a, state, sd_alpha, n, n_dense)
            if method == METHOD_RLS:
                ok, lam = rls_step(a, pf, y, w, prm, g, p_saved, n, ROW.SIZE, n_dense)
            elif method == METHOD_LS:
                ok = _ls_solve(w, y, a, pf)
                lam = 1.0 / dt
            else:
                ok = _kf_update(sig, w, y, a, pf, veh, cfg, state, dt)
                lam = 1.0 / dt
        _sandwich_sd(pf, w, state, lam, dt, method, sd, var, pw, n, n_dense)
        if method == METHOD_KF:
            kp = state[STATE.KP:STATE.KP + NX * NX]
            for i in range(n):
                sd[i] = kp[NX * i + i]
        _trust_terms(sig, w, y, a, pf, fz, veh, dt, psd, tyre, st, lam, method, sd, sdn,
                     fy_share, work, n)
        nis, consistent = parity(w, y, veh[VEH.M], veh[VEH.LF], veh[VEH.LR], veh[VEH.IZ],
                                 veh[VEH.JW], veh[VEH.RW], st, alarm, ok and n < A.FRES + 1,
                                 work, cst[CST.AX_OFF])
        _write_row(out, k, a, sd, sdn, fz, lam, ok, n, fy_share, nis, consistent)


@kernel
def _forces_run(raw, cfg, state, out):
    """The reference driver: n and the method from cfg, dense sums, W refilled every sample."""
    _forces_loop(raw, cfg, state, out, int(cfg[CFG.N]), int(cfg[CFG.METHOD]), ROW.SIZE, False)


@kernel
def _forces_run6(raw, cfg, state, out):
    """The default problem: six unknowns, RLS (modes vef, fixed, vef-freeze), literal sizes,
    sparse wheel rows, W refilled when delta changes; bitwise the numbers of _forces_run."""
    _forces_loop(raw, cfg, state, out, 6, METHOD_RLS, ROW.WHEEL, True)
