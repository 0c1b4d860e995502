"""Numba kernels of the wheel-dynamics friction-peak fit (private; see friction_oe.py).

Model of one wheel, pooled over the ABS cycles of one braking event (docs/friction_oe.md)::

    J dω/dt = T_drive − g·T_brake − R·Fz·(μ(λ + δ; θ) − f_r)

with g the brake-torque gain and δ the slip offset (nuisance parameters). Divided by R·Fz and
averaged over windows of H samples, the left side is the wheel-speed difference across the
window (a short-horizon output error, the state re-set to the measured wheel speed at each
window start), so that no derivative of the wheel speed is regressed::

    r_j = A_j + g·Bb_j − μ(λ_j + δ; θ),   A = (J dω/dt − T_drive)/(R Fz) + f_r,  Bb = T_b/(R Fz)

Curve families (``fam``): 0 a simplified Magic Formula μ = D sin(C atan(Bu − E(Bu − atan Bu))),
u = λ + δ, parameters [D, B, C, E, g, δ], priors on C, E, g, δ; 1 the Burckhardt curve
μ = c1 (1 − exp(−c2 u)) − c3 u, parameters [c1, c2, c3, g, δ, -], priors on g, δ. Both are fitted
by Levenberg–Marquardt with the priors as extra residuals; the second family's disagreement
widens the interval.

State of one event (:func:`new_state`): ``buf`` (NMAX, 3) samples (λ, A, Bb), ``par`` (2, 6)
parameters of both families, ``misc`` (:data:`Misc`), ``last`` (:data:`OutOE`) the outputs of
the last update, held until the next.
"""

from __future__ import annotations

import math

import numpy as np

from contactpatch._jit import kernel
from contactpatch.estimators._layout import layout

Cfg = layout("Cfg", "H", "EVERY", "N_MIN", "C0", "SIG_C", "E0", "SIG_E", "SIG_G", "SIG_D",
             "S_FLOOR", "W_FLOOR", "TOL", "TOL_REACHED", "PEAK_FRAC", "ITERS", "FIT_G", "MU_LOW")
"""Packed settings of the fit (friction_oe.OEConfig fills them)."""
Misc = layout("Misc", "COUNT", "LAM_SEEN", "MU_SEEN", "UPDATES", "S2")
"""Slots of ``misc``: samples so far, largest slip and friction sample seen, fits so far, the
residual variance of the last fit."""
OutOE = layout("OutOE", "LAM", "MU", "LAM_SD", "MU_SD", "STATUS", "STIFF", "MU_USED", "UTIL",
               "UTIL_SD", "LAM_STAT_SD", "SPREAD", "GAIN", "OFFSET", "TAU", "LAM_LB", "MU_LB")
"""Columns of the output block: lambda*, mu*, their sd, status, braking stiffness dmu/dlam at 0
[-], mu used (fitted, at the last window), utilisation mu_used/mu* and its sd, the statistical
sd of lambda* alone, the model-form spread of lambda*, brake gain g, slip offset delta, the
coloured-noise inflation factor, the lower bounds of lambda* and mu* (:func:`_lower_bound`)."""

NPAR = 6
LO = np.array([[0.02, 1.0, 1.05, -3.0, 0.5, -0.05], [0.02, 2.0, 0.0, 0.5, -0.05, -1.0]])
HI = np.array([[2.5, 300.0, 2.6, 0.95, 1.6, 0.05], [2.5, 400.0, 1.5, 1.6, 0.05, 1.0]])
"""Bounds of the parameters of both families (rows: MF, Burckhardt)."""

# status codes (friction_peak.STATUS names them)
_INIT, _VALID, _NO_PEAK, _IMPLAUSIBLE, _WIDE = 1, 2, 4, 5, 8


def new_state(nmax: int):
    """Fresh state arrays (buf, par, misc, last) of one event of at most ``nmax`` samples."""
    last = np.zeros(int(OutOE.SIZE))
    last[OutOE.LAM_SD] = 1.0
    last[OutOE.MU_SD] = 1.0
    last[OutOE.UTIL_SD] = 1.0
    last[OutOE.STATUS] = _INIT
    return (np.zeros((nmax, 3)), np.zeros((2, NPAR)), np.zeros(int(Misc.SIZE)), last)


@kernel
def _curve(fam, p, u):
    """mu of family ``fam`` at slip u [-] (module docstring)."""
    if fam == 0:
        bu = p[1] * u
        return p[0] * math.sin(p[2] * math.atan(bu - p[3] * (bu - math.atan(bu))))
    return p[0] * (1.0 - math.exp(-p[1] * u)) - p[2] * u


@kernel
def _peak(fam, p):
    """(lambda*, mu*, has_peak) of the curve (lambda* in the offset-corrected slip)."""
    if fam == 0:
        c, e = p[2], p[3]
        if c <= 1.0 + 1e-9:
            return 1.0, _curve(0, p, 1.0), False
        tgt = math.tan(0.5 * math.pi / c)
        u = tgt
        for _ in range(40):
            f = u - e * (u - math.atan(u)) - tgt
            d = 1.0 - e * (1.0 - 1.0 / (1.0 + u * u))
            step = f / d
            u = max(u - step, 1e-9)
            if abs(step) < 1e-13 * (1.0 + u):
                break
        return u / p[1], p[0], True
    c1, c2, c3 = p[0], p[1], p[2]
    if c3 <= 0.0 or c1 * c2 <= c3:
        return 1.0, _curve(1, p, 1.0), False
    lam = math.log(c1 * c2 / c3) / c2
    if lam >= 1.0:
        return 1.0, _curve(1, p, 1.0), False
    return lam, _curve(1, p, lam), True


@kernel
def _prior(fam, cfg, p0, pinv):
    """Prior means p0 and inverse variances pinv of family ``fam`` (0 = no prior)."""
    for i in range(NPAR):
        p0[i] = 0.0
        pinv[i] = 0.0
    if fam == 0:
        p0[2], pinv[2] = cfg[Cfg.C0], 1.0 / cfg[Cfg.SIG_C] ** 2
        p0[3], pinv[3] = cfg[Cfg.E0], 1.0 / cfg[Cfg.SIG_E] ** 2
        p0[4], pinv[4] = 1.0, _gain_pinv(cfg)
        pinv[5] = 1.0 / cfg[Cfg.SIG_D] ** 2
    else:
        p0[3], pinv[3] = 1.0, _gain_pinv(cfg)
        pinv[4] = 1.0 / cfg[Cfg.SIG_D] ** 2
        pinv[5] = 1.0       # the unused slot, pinned


@kernel
def _gain_pinv(cfg):
    """Inverse prior variance of the brake gain: its prior, or pinned at 1 (FIT_G = 0: the
    gain's prior sd then enters the mu* interval directly, :func:`_update`)."""
    if cfg[Cfg.FIT_G] > 0.0:
        return 1.0 / cfg[Cfg.SIG_G] ** 2
    return 1e16


@kernel
def _residuals(fam, p, sl, wa, wb, r):
    """Data residuals r_j = A_j + g Bb_j - mean over the window of mu(lam_k + delta) (the
    curve at every sample: under ABS cycling the slip moves within a window, and the curve at
    the window's mean slip would be biased by its curvature); returns their sum of squares.
    sl: (m, H) slips of the m windows."""
    ig, idl = (4, 5) if fam == 0 else (3, 4)
    g, dl = p[ig], p[idl]
    h = sl.shape[1]
    ss = 0.0
    for j in range(sl.shape[0]):
        acc = 0.0
        for q in range(h):
            acc += _curve(fam, p, sl[j, q] + dl)
        r[j] = wa[j] + g * wb[j] - acc / h
        ss += r[j] * r[j]
    return ss


@kernel
def _prior_cost(p, p0, pinv):
    c = 0.0
    for i in range(NPAR):
        c += pinv[i] * (p[i] - p0[i]) ** 2
    return c


@kernel
def _jacobian(fam, p, sl, wa, wb, r, jac):
    """Residuals r (m,) and their analytic Jacobian jac (m, NPAR) in one pass; returns the sum
    of squares. MF: mu = D sin(C th), th = atan(phi), phi = Bu - E (Bu - atan Bu), u = lam +
    delta; Burckhardt: mu = c1 (1 - exp(-c2 u)) - c3 u (tests: against central differences)."""
    m = sl.shape[0]
    h = sl.shape[1]
    ss = 0.0
    for j in range(m):
        for i in range(NPAR):
            jac[j, i] = 0.0
        acc = 0.0
        if fam == 0:
            d, b, c, e, dl = p[0], p[1], p[2], p[3], p[5]
            for q in range(h):
                u = sl[j, q] + dl
                bu = b * u
                at = math.atan(bu)
                phi = bu - e * (bu - at)
                th = math.atan(phi)
                sn = math.sin(c * th)
                cs = math.cos(c * th)
                acc += d * sn
                dmu_dphi = d * cs * c / (1.0 + phi * phi)
                dphi_dbu = 1.0 - e * (1.0 - 1.0 / (1.0 + bu * bu))
                jac[j, 0] -= sn
                jac[j, 1] -= dmu_dphi * dphi_dbu * u
                jac[j, 2] -= d * cs * th
                jac[j, 3] += dmu_dphi * (bu - at)
                jac[j, 5] -= dmu_dphi * dphi_dbu * b
            g = p[4]
            for i in (0, 1, 2, 3, 5):
                jac[j, i] /= h
            jac[j, 4] = wb[j]
        else:
            c1, c2, c3, dl = p[0], p[1], p[2], p[4]
            for q in range(h):
                u = sl[j, q] + dl
                ex = math.exp(-c2 * u)
                acc += c1 * (1.0 - ex) - c3 * u
                jac[j, 0] -= 1.0 - ex
                jac[j, 1] -= c1 * u * ex
                jac[j, 2] += u
                jac[j, 4] -= c1 * c2 * ex - c3
            g = p[3]
            for i in (0, 1, 2, 4):
                jac[j, i] /= h
            jac[j, 3] = wb[j]
        r[j] = wa[j] + g * wb[j] - acc / h
        ss += r[j] * r[j]
    return ss


@kernel
def _clip(fam, p):
    for i in range(NPAR):
        p[i] = min(max(p[i], LO[fam, i]), HI[fam, i])


@kernel
def _normal(jac, r, s2, hes, grad):
    """hes = J^T J/s2, grad = J^T r/s2 (NPAR, NPAR) and (NPAR,), by loops: a 6 x 6 product
    is cheaper in place than through BLAS."""
    m = jac.shape[0]
    for a in range(NPAR):
        grad[a] = 0.0
        for b in range(NPAR):
            hes[a, b] = 0.0
    for j in range(m):
        for a in range(NPAR):
            ja = jac[j, a]
            grad[a] += ja * r[j]
            for b in range(a, NPAR):
                hes[a, b] += ja * jac[j, b]
    for a in range(NPAR):
        grad[a] /= s2
        for b in range(a, NPAR):
            hes[a, b] /= s2
            hes[b, a] = hes[a, b]


@kernel
def _chol_solve(a, b, x, lw):
    """Solve a x = b for a symmetric positive-definite (NPAR, NPAR) by Cholesky (lw: work
    (NPAR, NPAR)); returns False if a is not positive definite."""
    n = a.shape[0]
    for i in range(n):
        for j in range(i + 1):
            acc = a[i, j]
            for k in range(j):
                acc -= lw[i, k] * lw[j, k]
            if i == j:
                if acc <= 0.0:
                    return False
                lw[i, i] = math.sqrt(acc)
            else:
                lw[i, j] = acc / lw[j, j]
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= lw[i, k] * x[k]
        x[i] = acc / lw[i, i]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, n):
            acc -= lw[k, i] * x[k]
        x[i] = acc / lw[i, i]
    return True


@kernel
def _lm(fam, p, cfg, s2, sl, wa, wb, iters):
    """Levenberg-Marquardt on sum r^2/s2 + prior; p updated in place; returns the cost."""
    m = sl.shape[0]
    p0 = np.empty(NPAR)
    pinv = np.empty(NPAR)
    _prior(fam, cfg, p0, pinv)
    r = np.empty(m)
    work = np.empty(m)
    jac = np.empty((m, NPAR))
    trial = np.empty(NPAR)
    hes = np.empty((NPAR, NPAR))
    a = np.empty((NPAR, NPAR))
    lw = np.zeros((NPAR, NPAR))
    grad = np.empty(NPAR)
    ngrad = np.empty(NPAR)
    step = np.empty(NPAR)
    _clip(fam, p)
    cost = _residuals(fam, p, sl, wa, wb, r) / s2 + _prior_cost(p, p0, pinv)
    damp = 1e-3
    rel = 1.0
    for _ in range(iters):
        _jacobian(fam, p, sl, wa, wb, r, jac)
        _normal(jac, r, s2, hes, grad)
        for i in range(NPAR):
            hes[i, i] += pinv[i]
            grad[i] += pinv[i] * (p[i] - p0[i])
            ngrad[i] = -grad[i]
        improved = False
        for _try in range(8):
            for i in range(NPAR):
                for j in range(NPAR):
                    a[i, j] = hes[i, j]
                a[i, i] += damp * (hes[i, i] + 1e-12)
            if not _chol_solve(a, ngrad, step, lw):
                damp *= 10.0
                continue
            for i in range(NPAR):
                trial[i] = p[i] + step[i]
            _clip(fam, trial)
            c = _residuals(fam, trial, sl, wa, wb, work) / s2 + _prior_cost(trial, p0, pinv)
            if c < cost:
                rel = (cost - c) / max(cost, 1e-300)
                cost = c
                for i in range(NPAR):
                    p[i] = trial[i]
                for j in range(m):
                    r[j] = work[j]
                damp = max(damp * 0.3, 1e-9)
                improved = True
                break
            damp *= 10.0
        if not improved or rel < 1e-10:
            break
    return cost


@kernel
def _windows(buf, n, h):
    """Window means (lam, A, Bb) of the first n samples, h samples per window, and the
    windows' slips (m, h)."""
    m = n // h
    wl = np.zeros(m)
    wa = np.zeros(m)
    wb = np.zeros(m)
    sl = np.empty((m, h))
    for j in range(m):
        for k in range(j * h, (j + 1) * h):
            sl[j, k - j * h] = buf[k, 0]
            wl[j] += buf[k, 0]
            wa[j] += buf[k, 1]
            wb[j] += buf[k, 2]
        wl[j] /= h
        wa[j] /= h
        wb[j] /= h
    return wl, wa, wb, sl


@kernel
def _init_params(fam, wl, wa, wb, p):
    """A start from the data: the largest friction window and its slip."""
    m = wl.shape[0]
    best = 0
    for j in range(m):
        if wa[j] + wb[j] > wa[best] + wb[best]:
            best = j
    mu_pk = max(wa[best] + wb[best], 0.05)
    lam_pk = max(wl[best], 0.02)
    if fam == 0:
        p[0], p[2], p[3], p[4], p[5] = mu_pk, 1.65, 0.0, 1.0, 0.0
        p[1] = math.tan(0.5 * math.pi / 1.65) / lam_pk
    else:
        p[0], p[1], p[2], p[3], p[4], p[5] = 1.1 * mu_pk, 2.5 / lam_pk, 0.1, 1.0, 0.0, 0.0


@kernel
def _colour(r):
    """Coloured-noise inflation of the variance: Bartlett-weighted residual autocorrelation
    (Newey-West, 5 lags), clipped to [1, 20]."""
    m = r.shape[0]
    c0 = 0.0
    for j in range(m):
        c0 += r[j] * r[j]
    if c0 <= 0.0 or m < 8:
        return 1.0
    tau = 1.0
    lags = 5
    for k in range(1, lags + 1):
        ck = 0.0
        for j in range(k, m):
            ck += r[j] * r[j - k]
        tau += 2.0 * (1.0 - k / (lags + 1.0)) * ck / c0
    return min(max(tau, 1.0), 20.0)


@kernel
def _peak_cov(fam, p, cfg, s2, tau, sl, wa, wb, cov_out):
    """Covariance (NPAR, NPAR) of the parameters: (J^T J/(tau s2) + prior)^-1."""
    m = sl.shape[0]
    p0 = np.empty(NPAR)
    pinv = np.empty(NPAR)
    _prior(fam, cfg, p0, pinv)
    r = np.empty(m)
    jac = np.empty((m, NPAR))
    _jacobian(fam, p, sl, wa, wb, r, jac)
    hes = np.empty((NPAR, NPAR))
    grad = np.empty(NPAR)
    _normal(jac, r, tau * s2, hes, grad)
    for i in range(NPAR):
        hes[i, i] += pinv[i] + 1e-12
    lw = np.zeros((NPAR, NPAR))
    e = np.zeros(NPAR)
    col = np.empty(NPAR)
    for i in range(NPAR):
        e[i] = 1.0
        if not _chol_solve(hes, e, col, lw):
            cov_out[:, :] = np.linalg.inv(hes)
            return
        for k in range(NPAR):
            cov_out[k, i] = col[k]
        e[i] = 0.0


@kernel
def _delta(fam, p, cov, lam_used):
    """(lam*, mu*, sd lam*, sd mu*, mu_used, sd util, has_peak) by the delta method."""
    lam, mu, ok = _peak(fam, p)
    idl = 5 if fam == 0 else 4
    used = _curve(fam, p, lam_used + p[idl])
    gl = np.zeros(NPAR)
    gm = np.zeros(NPAR)
    gu = np.zeros(NPAR)
    tmp = np.empty(NPAR)
    for i in range(NPAR):
        h = 1e-6 * (abs(p[i]) + 1e-2)
        for k in range(NPAR):
            tmp[k] = p[k]
        tmp[i] = p[i] + h
        l1, m1, _ = _peak(fam, tmp)
        u1 = _curve(fam, tmp, lam_used + tmp[idl])
        tmp[i] = p[i] - h
        l2, m2, _ = _peak(fam, tmp)
        u2 = _curve(fam, tmp, lam_used + tmp[idl])
        gl[i] = (l1 - l2) / (2 * h)
        gm[i] = (m1 - m2) / (2 * h)
        gu[i] = ((u1 / max(m1, 1e-6)) - (u2 / max(m2, 1e-6))) / (2 * h)
    vl = gl @ cov @ gl
    vm = gm @ cov @ gm
    vu = gu @ cov @ gu
    return lam, mu, math.sqrt(max(vl, 0.0)), math.sqrt(max(vm, 0.0)), used, \
        math.sqrt(max(vu, 0.0)), ok


@kernel
def _update(cfg, buf, n, par, misc, last):
    """Refit both families on the first n samples; write the outputs into ``last``."""
    h = int(cfg[Cfg.H])
    wl, wa, wb, sw = _windows(buf, n, h)
    m = wl.shape[0]
    iters = int(cfg[Cfg.ITERS])
    first = misc[Misc.UPDATES] == 0
    sfl2 = cfg[Cfg.S_FLOOR] ** 2
    rss = np.zeros(2)
    r = np.empty(m)
    fresh = np.empty(NPAR)
    # the first fit: a start from the data, two passes (s2 re-estimated); later fits: a warm
    # start from the last fit (few iterations), and every 4th fit also a fresh start from the
    # data (kept if better): the cost of an update stays near one LM run per family
    fresh_too = first or int(misc[Misc.UPDATES]) % 4 == 0
    for fam in range(2):
        _init_params(fam, wl, wa, wb, fresh)
        if first:
            for i in range(NPAR):
                par[fam, i] = fresh[i]
        s2 = max(misc[Misc.S2], sfl2) if not first else sfl2
        for _pass in range(2 if first else 1):
            c_warm = _lm(fam, par[fam], cfg, s2, sw, wa, wb, iters if first else 8)
            if fresh_too and not first:
                c_fresh = _lm(fam, fresh, cfg, s2, sw, wa, wb, iters)
                if c_fresh < c_warm:
                    for i in range(NPAR):
                        par[fam, i] = fresh[i]
            ss = _residuals(fam, par[fam], sw, wa, wb, r)
            s2 = max(ss / max(m - NPAR, 1), sfl2)
        if fam == 0:
            misc[Misc.S2] = s2
        rss[fam] = _residuals(fam, par[fam], sw, wa, wb, r)
    # the primary family's interval
    ss = rss[0]
    _residuals(0, par[0], sw, wa, wb, r)
    tau = _colour(r)
    s2 = max(ss / max(m - NPAR, 1), sfl2)
    cov = np.empty((NPAR, NPAR))
    _peak_cov(0, par[0], cfg, s2, tau, sw, wa, wb, cov)
    lam_used = wl[m - 1]
    lam1, mu1, sl1, sm1, used, su, ok1 = _delta(0, par[0], cov, lam_used)
    s2b = max(rss[1] / max(m - NPAR + 1, 1), sfl2)
    _peak_cov(1, par[1], cfg, s2b, tau, sw, wa, wb, cov)
    lam2, mu2, _, _, _, _, ok2 = _delta(1, par[1], cov, lam_used)
    # model-form spread: Bayesian-model-averaging weight of the second family, floored
    bic1 = m * math.log(max(rss[0], 1e-300) / m) + 6.0 * math.log(m)
    bic2 = m * math.log(max(rss[1], 1e-300) / m) + 5.0 * math.log(m)
    x = min(max(0.5 * (bic2 - bic1), -50.0), 50.0)
    w2 = max(1.0 / (1.0 + math.exp(x)), cfg[Cfg.W_FLOOR])
    dl = lam2 - lam1 if ok2 else 1.0
    dm = mu2 - mu1 if ok2 else mu1
    sl = math.sqrt(sl1 * sl1 + w2 * dl * dl)
    sm2 = sm1 * sm1 + w2 * dm * dm
    if cfg[Cfg.FIT_G] <= 0.0:
        # the gain pinned: its prior scales mu* (and mu_used) alike
        sm2 += (cfg[Cfg.SIG_G] * mu1) ** 2
    sm = math.sqrt(sm2)
    misc[Misc.UPDATES] += 1
    seen = misc[Misc.LAM_SEEN] + par[0, 5]
    _lower_bound(cfg, wl, wa, wb, par[0], s2, tau, last)
    _status(cfg, last, lam1, mu1, sl, sm, ok1, seen, misc[Misc.MU_SEEN], used)
    last[OutOE.STIFF] = _stiffness(par[0])
    last[OutOE.MU_USED] = used
    last[OutOE.UTIL] = used / max(mu1, 1e-6)
    last[OutOE.UTIL_SD] = min(su, 1.0)
    last[OutOE.LAM_STAT_SD] = sl1
    last[OutOE.SPREAD] = abs(dl)
    last[OutOE.GAIN] = par[0, 4]
    last[OutOE.OFFSET] = par[0, 5]
    last[OutOE.TAU] = tau


@kernel
def _lower_bound(cfg, wl, wa, wb, p, s2, tau, last):
    """Lower bounds of mu* and lambda* from the window means alone, whatever the fit.

    mu_LB = max_j (A_j + g_lo Bb_j) - z s_w: g_lo = g (1 - 2 SIG_G) the brake gain's lower
    2-sd value, s_w = sqrt(s2 tau) the window residual sd with its colour, z = sqrt(2 ln m) + 2
    (the expected maximum of m Gaussian windows plus 2 sd), so mu_LB <= mu(lambda_j) <= mu*.
    lambda_LB = the smallest window slip (offset-corrected, less 2 SIG_D) whose friction
    reaches mu_LB: the curve rises up to lambda*, so a slip reaching a level below mu* lies
    at or below lambda* (the largest slip seen is no bound: the threshold ABS passes the peak).
    """
    m = wl.shape[0]
    glo = max(p[4] * (1.0 - 2.0 * cfg[Cfg.SIG_G]), 0.0)
    top = -1e300
    for j in range(m):
        top = max(top, wa[j] + glo * wb[j])
    sw = math.sqrt(max(s2, 0.0) * max(tau, 1.0))
    mlb = max(top - (math.sqrt(2.0 * math.log(max(m, 2))) + 2.0) * sw, 0.0)
    llb = 1e300
    for j in range(m):
        if wa[j] + glo * wb[j] >= mlb:
            llb = min(llb, wl[j])
    llb = llb + p[5] - 2.0 * cfg[Cfg.SIG_D] if llb < 1e299 else 0.0
    last[OutOE.LAM_LB] = max(llb, 0.0)
    last[OutOE.MU_LB] = mlb


@kernel
def _stiffness(p):
    """dmu/dlam at zero slip of the MF family: B C D (the braking stiffness over Fz) [-]."""
    return p[0] * p[1] * p[2]


@kernel
def _status(cfg, last, lam, mu, sl, sm, ok, seen, mu_seen, used):
    """Outputs and validity code of one fit (docs/friction_oe.md, "Validity")."""
    tol = cfg[Cfg.TOL]
    lo, hi = mu_seen / 3.0, min(3.0 * mu_seen, 2.0)
    if not ok or lam >= 0.6:
        code = _NO_PEAK
    elif mu < lo or mu > hi or lam <= 0.005:
        code = _IMPLAUSIBLE
    else:
        within = 2.0 * sl <= tol * lam and 2.0 * sm <= tol * mu
        reached = seen >= cfg[Cfg.PEAK_FRAC] * lam
        # on low friction only an interval within TOL makes an estimate valid
        if within or (reached and mu >= cfg[Cfg.MU_LOW]
                      and 2.0 * sl <= cfg[Cfg.TOL_REACHED] * lam
                       and 2.0 * sm <= cfg[Cfg.TOL_REACHED] * mu):
            code = _VALID
        elif reached:
            code = _WIDE
        else:
            code = _NO_PEAK
    if code == _NO_PEAK or code == _IMPLAUSIBLE:
        # a flagged lower bound (_lower_bound): not the largest slip seen, which lies past
        # the peak when the ABS ran past it
        last[OutOE.LAM] = last[OutOE.LAM_LB]
        last[OutOE.MU] = last[OutOE.MU_LB]
        last[OutOE.LAM_SD] = 1.0
        last[OutOE.MU_SD] = 1.0
    else:
        last[OutOE.LAM] = lam
        last[OutOE.MU] = mu
        last[OutOE.LAM_SD] = min(sl, 1.0)
        last[OutOE.MU_SD] = min(sm, 1.0)
    last[OutOE.STATUS] = code


@kernel
def process(cfg, buf, par, misc, last, lam, a, b, out):
    """Advance one event by the samples (lam, a, b); one output row per sample (module
    docstring); a refit every EVERY samples once N_MIN samples are in."""
    nmax = buf.shape[0]
    every = int(cfg[Cfg.EVERY])
    n_min = int(cfg[Cfg.N_MIN])
    for k in range(lam.shape[0]):
        n = int(misc[Misc.COUNT])
        if n < nmax:
            buf[n, 0] = lam[k]
            buf[n, 1] = a[k]
            buf[n, 2] = b[k]
            n += 1
            misc[Misc.COUNT] = n
            misc[Misc.LAM_SEEN] = max(misc[Misc.LAM_SEEN], lam[k])
            misc[Misc.MU_SEEN] = max(misc[Misc.MU_SEEN], a[k] + b[k])
            if n >= n_min and n % every == 0:
                _update(cfg, buf, n, par, misc, last)
        for j in range(out.shape[1]):
            out[k, j] = last[j]
