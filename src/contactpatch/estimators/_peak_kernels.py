"""Numba kernels of the friction-peak identification (private; see friction_peak.py).

One kernel, :func:`process`, advances the state of one braking event over a block of samples
(lam_k, mu_k) for one method; the batch function calls it on the whole event and the streaming
object on one sample at a time, so both give the same numbers to the last bit.

State (allocated by :func:`new_state`): ``th`` (G, 3) parameters, ``pm`` (G, 3, 3) covariance
(RLS form, i.e. (sum phi phi^T)^-1), ``cost`` (G,) exponentially weighted a-posteriori
squared-error sum, ``buf`` (n_init, 2) the first samples (for the ML fit), ``misc``
(:data:`Misc`: sample count and the largest slip, largest and smallest friction sample seen),
``acc`` (G, :data:`Acc`) per filter of the offset bank: the last a-posteriori residual, the sum
of products of consecutive ones and the sum of their squares (their lag-1 autocorrelation
inflates the sd, see :func:`_bank_offset_output`).

Outputs per sample (:data:`Out`): lam*, mu*, sd(lam*), sd(mu*), status (:class:`Status`). A fit
whose peak is not inside (0, 1) or lies beyond PLAUSIBLE times the largest slip seen is "no
peak"; a mu* outside [mu_seen / PLAUSIBLE, min(PLAUSIBLE * mu_seen, MU_PLAUSIBLE_MAX)] is
"implausible"; either outputs a flagged lower bound (the largest slip seen, the fitted curve
there clipped to the observed friction range, sd NO_INFO_SD), never its extrapolation. The
gate also replaces an implausible running value while initialising (status stays 1).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np

from contactpatch._jit import formula, kernel
from contactpatch.estimators._layout import layout


class Method(IntEnum):
    """Kernel codes of the identification methods (friction_peak.METHODS names them)."""

    BANK = 0            # RLS bank on the Burckhardt curve, [th1, th3] per th2
    RATIONAL = 1        # RLS on the rational parameterisation lam/mu = t0 + t1 lam + t2 lam^2
    RML_ML = 2          # ML initialisation, then recursive ML (Gauss-Newton RPEM)
    BANK_OFFSET = 3     # RLS bank on mu = a + b exp(-th2 lam) - th3 lam, [a, b, th3] per th2


class Status(IntEnum):
    """Codes of ``est_friction_valid_<w>`` (3 and 0 are set by friction_peak, not here)."""

    NONE = 0
    INITIALISING = 1
    VALID = 2
    HELD = 3
    NO_PEAK = 4
    IMPLAUSIBLE = 5
    TOO_SHORT = 6       # a pooled event that ended before its first fit (method "oe")
    INCONSISTENT = 7    # reserved: pooled wheels that do not see one curve
    WIDE = 8            # the peak was passed but the interval is wider than the tolerance


Misc = layout("Misc", "COUNT", "LAM_SEEN", "MU_SEEN", "MU_MIN_SEEN")
"""Slots of ``misc``: samples so far, largest slip, largest and smallest friction sample."""
Acc = layout("Acc", "LAST", "LAG1", "SQUARES")
"""Columns of ``acc``: last a-posteriori residual, sum of lag-1 products, sum of squares."""
Out = layout("Out", "LAM", "MU", "LAM_SD", "MU_SD", "STATUS")
"""Columns of the output block."""
_MISC_SIZE, _ACC_SIZE = int(Misc.SIZE), int(Acc.SIZE)

LAM_MAX = 1.0
TH_LO = np.array([0.02, 3.0, 0.0])
TH_HI = np.array([2.0, 400.0, 1.0])
RML_PRIOR_SD = np.array([0.3, 10.0, 0.3])
PLAUSIBLE = 3.0
"""Plausibility gate factor [-]: mu* against the largest friction sample seen, lambda* against
the largest slip seen (docs/notes/friction_peak.md)."""
MU_PLAUSIBLE_MAX = 2.0
"""Largest plausible tyre-road mu* [-] (the th1 bound of RML+ML)."""
NO_INFO_SD = 1.0
"""sd [-] that says "no information" (lambda*, mu* live in (0, 1) and [0, ~2])."""


def new_state(n_grid: int, n_init: int):
    """Fresh state arrays (th, pm, cost, buf, misc, acc) of one event (module docstring)."""
    return (np.zeros((n_grid, 3)), np.zeros((n_grid, 3, 3)), np.zeros(n_grid),
            np.zeros((max(n_init, 1), 2)), np.zeros(_MISC_SIZE), np.zeros((n_grid, _ACC_SIZE)))


@kernel
def _quad(g_l, g_m, m, scale):
    """(g_l^T M g_l, g_m^T M g_m) with M = m * scale: the delta-method variances."""
    vl = 0.0
    vm = 0.0
    for i in range(3):
        for j in range(3):
            vl += g_l[i] * m[i, j] * scale * g_l[j]
            vm += g_m[i] * m[i, j] * scale * g_m[j]
    return vl, vm


@kernel
def _burckhardt_peak(t1, t2, t3):
    """(lam*, mu*) of mu = t1 (1 - e^-t2 lam) - t3 lam on [0, LAM_MAX]."""
    if t3 > 0.0 and t1 * t2 > t3 and t2 > 0.0:
        lam = math.log(t1 * t2 / t3) / t2
        lam = min(max(lam, 0.0), LAM_MAX)
    else:
        lam = LAM_MAX
    return lam, t1 * (1.0 - math.exp(-t2 * lam)) - t3 * lam


@kernel
def _burckhardt_sd(t1, t2, t3, lam, cov, full):
    """Delta-method sd of (lam*, mu*) from the covariance of [t1, t3] (full=False) or [t1,t2,t3]."""
    if lam >= LAM_MAX or t3 <= 0.0:
        return 1.0, 1.0
    # lam* = ln(t1 t2/t3)/t2; envelope theorem for mu*: d mu*/d theta = d mu/d theta at lam*
    g_l = np.array([1.0 / (t1 * t2), (1.0 - t2 * lam) / (t2 * t2), -1.0 / (t3 * t2)])
    g_m = np.array([1.0 - t3 / (t1 * t2), lam * t3 / t2, -lam])
    if not full:
        g_l[1] = 0.0
        g_m[1] = 0.0
    vl, vm = _quad(g_l, g_m, cov, 1.0)
    return math.sqrt(max(vl, 0.0)), math.sqrt(max(vm, 0.0))


@kernel
def _rls_update(th, pm, cost, phi, y, forget, npar):
    """One RLS step on th[:npar], pm[:npar,:npar] (npar 2 or 3); returns the a-priori error."""
    e = y
    for i in range(npar):
        e -= phi[i] * th[i]
    # P phi without a temporary (this runs 96 times per sample)
    p0 = 0.0
    p1 = 0.0
    p2 = 0.0
    for j in range(npar):
        p0 += pm[0, j] * phi[j]
        p1 += pm[1, j] * phi[j]
        if npar > 2:
            p2 += pm[2, j] * phi[j]
    pphi = (p0, p1, p2)
    s = forget
    for i in range(npar):
        s += phi[i] * pphi[i]
    for i in range(npar):
        th[i] += pphi[i] * e / s
    for i in range(npar):
        for j in range(npar):
            pm[i, j] = (pm[i, j] - pphi[i] * pphi[j] / s) / forget
    cost[0] = forget * cost[0] + e * e * forget / s
    return e


@kernel
def _bank_offset_update(grid, th, pm, cost, acc, lk, mk, forget, sig_lam, sig_mu):
    """One weighted RLS step of every filter of the offset bank, phi = [1, e^(-t2 lam), -lam].

    Weight (effective variance, errors in both variables): w = 1/(sig_mu^2 + f'^2 sig_lam^2),
    f' = d mu/d lam of the filter's current curve at lam: a slip error moves a sample
    vertically by f' times itself, so samples on the steep initial slope count less. Exact
    data are still fitted exactly. The update is _rls_update written out for the symmetric
    3x3 P on sqrt(w)-scaled phi and y (the hot loop)."""
    sw0 = 1.0 / sig_mu
    for i in range(grid.shape[0]):
        ex = math.exp(-grid[i] * lk)
        if sig_lam > 0.0:
            slope = -grid[i] * th[i, 1] * ex - th[i, 2]
            sw = 1.0 / math.sqrt(sig_mu * sig_mu + slope * slope * sig_lam * sig_lam)
        else:
            sw = sw0
        f0 = sw
        f1 = ex * sw
        f2 = -lk * sw
        e = mk * sw - (f0 * th[i, 0] + f1 * th[i, 1] + f2 * th[i, 2])
        a00, a01, a02 = pm[i, 0, 0], pm[i, 0, 1], pm[i, 0, 2]
        a11, a12, a22 = pm[i, 1, 1], pm[i, 1, 2], pm[i, 2, 2]
        q0 = a00 * f0 + a01 * f1 + a02 * f2
        q1 = a01 * f0 + a11 * f1 + a12 * f2
        q2 = a02 * f0 + a12 * f1 + a22 * f2
        s = forget + f0 * q0 + f1 * q1 + f2 * q2
        g = e / s
        th[i, 0] += q0 * g
        th[i, 1] += q1 * g
        th[i, 2] += q2 * g
        inv = 1.0 / s
        r = 1.0 / forget
        pm[i, 0, 0] = (a00 - q0 * q0 * inv) * r
        pm[i, 0, 1] = (a01 - q0 * q1 * inv) * r
        pm[i, 0, 2] = (a02 - q0 * q2 * inv) * r
        pm[i, 1, 1] = (a11 - q1 * q1 * inv) * r
        pm[i, 1, 2] = (a12 - q1 * q2 * inv) * r
        pm[i, 2, 2] = (a22 - q2 * q2 * inv) * r
        pm[i, 1, 0] = pm[i, 0, 1]
        pm[i, 2, 0] = pm[i, 0, 2]
        pm[i, 2, 1] = pm[i, 1, 2]
        cost[i] = forget * cost[i] + e * e * forget * inv
        ep = e * forget * inv                  # a-posteriori residual
        acc[i, Acc.LAG1] = forget * acc[i, Acc.LAG1] + ep * acc[i, Acc.LAST]
        acc[i, Acc.SQUARES] = forget * acc[i, Acc.SQUARES] + ep * ep
        acc[i, Acc.LAST] = ep


@kernel
def _best(cost):
    """Index of the filter of least cost (the first of equals)."""
    best = 0
    for i in range(1, cost.shape[0]):
        if cost[i] < cost[best]:
            best = i
    return best


@kernel
def _refine(grid, cost, best):
    """Vertex of the parabola through the costs of the best filter and its neighbours, in grid
    steps of log(theta2) (|d| <= 0.5), as Lagrange weights: (ok, w0, w1, w2, theta2).

    ok is False at a grid end or for a concave cost (then theta2 is the grid node's)."""
    g = grid.shape[0]
    if 0 < best < g - 1:
        c0, c1, c2 = cost[best - 1], cost[best], cost[best + 1]
        den = c0 - 2.0 * c1 + c2
        if den > 0.0:
            d = 0.5 * (c0 - c2) / den
            t2 = grid[best] * (grid[best + 1] / grid[best]) ** d if d > 0.0 else \
                grid[best] * (grid[best] / grid[best - 1]) ** d
            return True, 0.5 * d * (d - 1.0), 1.0 - d * d, 0.5 * d * (d + 1.0), t2
    return False, 0.0, 1.0, 0.0, grid[best]


@kernel
def _bank_output(grid, th, pm, cost, k):
    """Best filter of the bank, refined by a parabola through the costs in log(theta2)."""
    best = _best(cost)
    lam_b, mu_b = _burckhardt_peak(th[best, 0], grid[best], th[best, 1])
    lam, mu = lam_b, mu_b
    ok, w0, w1, w2, t2 = _refine(grid, cost, best)
    if ok:
        # theta1, theta3 interpolated at the vertex with the same Lagrange weights
        t1 = w0 * th[best - 1, 0] + w1 * th[best, 0] + w2 * th[best + 1, 0]
        t3 = w0 * th[best - 1, 1] + w1 * th[best, 1] + w2 * th[best + 1, 1]
        lam, mu = _burckhardt_peak(t1, t2, t3)
    sig2 = cost[best] / max(k - 2.0, 1.0)
    cov = np.zeros((3, 3))
    cov[0, 0] = pm[best, 0, 0] * sig2
    cov[0, 2] = pm[best, 0, 1] * sig2
    cov[2, 0] = pm[best, 1, 0] * sig2
    cov[2, 2] = pm[best, 1, 1] * sig2
    sl, sm = _burckhardt_sd(th[best, 0], grid[best], th[best, 1], lam_b, cov, False)
    return lam, mu, sl, sm


@kernel
def _offset_peak(a, b, t2, t3):
    """(lam*, mu*) of mu = a + b e^(-t2 lam) - t3 lam (b < 0, t3 > 0), on [0, LAM_MAX]."""
    if t3 > 0.0 and b < 0.0 and -t2 * b > t3:
        lam = min(max(math.log(-t2 * b / t3) / t2, 0.0), LAM_MAX)
    else:
        lam = LAM_MAX
    return lam, a + b * math.exp(-t2 * lam) - t3 * lam


@kernel
def _bank_offset_output(grid, th, pm, cost, acc, k):
    """Best filter of the offset bank (parameters a, b, t3), refined as in _bank_output.

    sd of lam*, mu*: the delta method on all four parameters (a, b, t2, t3) in profile form,
    var = var(.|t2) + (d ./d t2 along the profile)^2 var(t2), with var(t2) = 2 s2 / C'' from the
    curvature C'' of the bank's costs over log(t2) (the same parabola as the refinement) and
    s2 = cost/(k - 4); times (1 + r)/(1 - r), r the lag-1 autocorrelation of the best filter's
    a-posteriori residuals clipped to [0, 0.95] (correlated sample noise: fewer independent
    samples). When t2 is not located (best filter at a grid end, or a concave cost) the sd is
    1, as for "no peak"."""
    g = grid.shape[0]
    best = _best(cost)
    lam_b, mu_b = _offset_peak(th[best, 0], th[best, 1], grid[best], th[best, 2])
    lam, mu = lam_b, mu_b
    located, w0, w1, w2, t2 = _refine(grid, cost, best)
    if located:
        tt = w0 * th[best - 1] + w1 * th[best] + w2 * th[best + 1]
        lam, mu = _offset_peak(tt[0], tt[1], t2, tt[2])
    b, t2, t3 = th[best, 1], grid[best], th[best, 2]
    if lam_b >= LAM_MAX or b >= 0.0 or t3 <= 0.0 or not located:
        return lam, mu, 1.0, 1.0
    sig2 = cost[best] / max(k - 4.0, 1.0)
    g_l = np.array([0.0, 1.0 / (t2 * b), -1.0 / (t2 * t3)])
    g_m = np.array([1.0, -t3 / (t2 * b), -lam_b])
    vl, vm = _quad(g_l, g_m, pm[best], sig2)
    r = acc[best, Acc.LAG1] / acc[best, Acc.SQUARES] if acc[best, Acc.SQUARES] > 0.0 else 0.0
    r = min(max(r, 0.0), 0.95)
    infl = (1.0 + r) / (1.0 - r)
    # profile term: the spread of lam*, mu* over the filters whose cost is within one
    # (inflated) residual variance of the best, i.e. the 1-sigma likelihood-ratio set of t2
    lo_l, hi_l, lo_m, hi_m = lam_b, lam_b, mu_b, mu_b
    for i in range(g):
        if cost[i] - cost[best] <= infl * sig2:
            li, mi = _offset_peak(th[i, 0], th[i, 1], grid[i], th[i, 2])
            lo_l, hi_l = min(lo_l, li), max(hi_l, li)
            lo_m, hi_m = min(lo_m, mi), max(hi_m, mi)
    vl = vl * infl + (0.5 * (hi_l - lo_l)) ** 2
    vm = vm * infl + (0.5 * (hi_m - lo_m)) ** 2
    return lam, mu, min(math.sqrt(max(vl, 0.0)), 1.0), min(math.sqrt(max(vm, 0.0)), 1.0)


@kernel
def _rational_output(th, pm, cost, k):
    """lam* = sqrt(t0/t2), mu* = 1/(t1 + 2 sqrt(t0 t2)) of lam/mu = t0 + t1 lam + t2 lam^2."""
    t0, t1, t2 = th[0, 0], th[0, 1], th[0, 2]
    if t0 <= 0.0 or t2 <= 0.0:
        return LAM_MAX, 0.0, 1.0, 1.0
    r = math.sqrt(t0 * t2)
    lam = min(math.sqrt(t0 / t2), LAM_MAX)
    den = t1 + 2.0 * r
    mu = 1.0 / den if den > 0.0 else 0.0
    sig2 = cost[0] / max(k - 3.0, 1.0)
    g_l = np.array([0.5 / r, 0.0, -0.5 * math.sqrt(t0) / t2 ** 1.5])
    g_m = np.array([-mu * mu * math.sqrt(t2 / t0), -mu * mu, -mu * mu * math.sqrt(t0 / t2)])
    vl, vm = _quad(g_l, g_m, pm[0], sig2)
    return lam, mu, math.sqrt(max(vl, 0.0)), math.sqrt(max(vm, 0.0))


@kernel
def _model_jac(th, lam, n, r, jac, mu):
    """Residuals mu - mu(lam; th) and the Jacobian d mu/d th (n, 3); returns the cost."""
    c = 0.0
    for i in range(n):
        ex = math.exp(-th[1] * lam[i])
        r[i] = mu[i] - (th[0] * (1.0 - ex) - th[2] * lam[i])
        jac[i, 0] = 1.0 - ex
        jac[i, 1] = th[0] * lam[i] * ex
        jac[i, 2] = -lam[i]
        c += r[i] * r[i]
    return c


@kernel
def _project(th):
    for i in range(3):
        th[i] = min(max(th[i], TH_LO[i]), TH_HI[i])


@kernel
def _grid_starts(lam, mu, grid, r, jac):
    """For each t2 of the grid the linear LS (t1, t3), projected; (starts (G, 3), costs (G,))."""
    n = lam.shape[0]
    costs = np.full(grid.shape[0], np.inf)
    starts = np.zeros((grid.shape[0], 3))
    for g in range(grid.shape[0]):
        a11 = a12 = a22 = b1 = b2 = 0.0
        for i in range(n):
            f1 = 1.0 - math.exp(-grid[g] * lam[i])
            f2 = -lam[i]
            a11 += f1 * f1
            a12 += f1 * f2
            a22 += f2 * f2
            b1 += f1 * mu[i]
            b2 += f2 * mu[i]
        det = a11 * a22 - a12 * a12
        if det <= 1e-14 * (a11 * a22 + 1e-30):
            continue
        th = np.array([(a22 * b1 - a12 * b2) / det, grid[g], (a11 * b2 - a12 * b1) / det])
        _project(th)
        starts[g] = th
        costs[g] = _model_jac(th, lam, n, r, jac, mu)
    return starts, costs


@kernel
def _lm_fit(lam, mu, grid, iters):
    """Batch Levenberg-Marquardt ML fit of (t1, t2, t3), multi-started on the t2 grid (the 3
    best grid starts)."""
    n = lam.shape[0]
    r = np.zeros(n)
    jac = np.zeros((n, 3))
    starts, costs = _grid_starts(lam, mu, grid, r, jac)
    order = np.argsort(costs)
    best_th = np.array([1.0, 20.0, 0.3])
    best_c = np.inf
    for s in range(min(3, grid.shape[0])):
        g = order[s]
        if not np.isfinite(costs[g]):
            continue
        th = starts[g].copy()
        c = costs[g]
        damp = 1e-3
        for _ in range(iters):
            c = _model_jac(th, lam, n, r, jac, mu)
            a = jac.T @ jac
            b = jac.T @ r
            improved = False
            for _try in range(8):
                aa = a.copy()
                for i in range(3):
                    aa[i, i] += damp * (a[i, i] + 1e-12)
                step = np.linalg.solve(aa, b)
                cand = th + step
                _project(cand)
                cc = _model_jac(cand, lam, n, r, jac, mu)
                if cc < c:
                    th = cand
                    c = cc
                    damp = max(damp * 0.3, 1e-9)
                    improved = True
                    break
                damp *= 10.0
            if not improved:
                break
        if c < best_c:
            best_c = c
            best_th = th
    return best_th, best_c


@kernel
def _fitted_mu(method, grid, th, cost, lk):
    """mu of the method's current best fitted curve at slip lk."""
    if method == Method.RATIONAL:
        den = th[0, 0] + th[0, 1] * lk + th[0, 2] * lk * lk
        return lk / den if den > 0.0 else 0.0
    if method == Method.RML_ML:
        return th[0, 0] * (1.0 - math.exp(-th[0, 1] * lk)) - th[0, 2] * lk
    best = _best(cost)
    ex = math.exp(-grid[best] * lk)
    if method == Method.BANK:
        return th[best, 0] * (1.0 - ex) - th[best, 1] * lk
    return th[best, 0] + th[best, 1] * ex - th[best, 2] * lk


@kernel
def _start_event(method, th, pm, cost, acc, p0):
    """Initial parameters and covariances (P0 = p0 I) of every filter (docs/methods.md §E)."""
    for i in range(th.shape[0]):
        th[i, :] = 0.0
        pm[i, :, :] = 0.0
        cost[i] = 0.0
        acc[i, :] = 0.0
        for j in range(3):
            pm[i, j, j] = p0
    if method == Method.BANK:
        for i in range(th.shape[0]):
            th[i, 0] = 1.0
            th[i, 1] = 0.3
    elif method == Method.BANK_OFFSET:
        for i in range(th.shape[0]):
            th[i, 0] = 1.0
            th[i, 1] = -1.0
            th[i, 2] = 0.3
    elif method == Method.RATIONAL:
        th[0, 0] = 0.03
        th[0, 1] = 0.5
        th[0, 2] = 1.0


@kernel
def _rml_ml(grid, forget, n_init, th, pm, cost, buf, phi, lk, mk, k, status):
    """One sample of RML+ML: nothing before n_init samples, the ML fit at n_init, then a
    projected Gauss-Newton RPEM step. Returns (lam*, mu*, sd lam*, sd mu*, status)."""
    if k < n_init:
        # no estimate yet: the fill 0 with the "no information" sd
        return 0.0, 0.0, NO_INFO_SD, NO_INFO_SD, status
    if k == n_init:
        # ML initialisation: batch LM on the first n_init samples
        t_ml, c_ml = _lm_fit(buf[:n_init, 0].copy(), buf[:n_init, 1].copy(), grid, 50)
        th[0, :] = t_ml
        r = np.zeros(n_init)
        jac = np.zeros((n_init, 3))
        _model_jac(t_ml, buf[:n_init, 0].copy(), n_init, r, jac, buf[:n_init, 1].copy())
        # RLS-form covariance (J^T J)^-1 of the fit, regularised by a prior of sd RML_PRIOR_SD
        # on each parameter so that directions the first samples do not determine stay
        # bounded (a Gauss-Newton step along them would leave the box)
        a = jac.T @ jac
        for i in range(3):
            a[i, i] += 1.0 / (RML_PRIOR_SD[i] * RML_PRIOR_SD[i])
        pm[0] = np.linalg.inv(a)
        cost[0] = c_ml
        status = Status.VALID.value
    else:
        t1, t2, t3 = th[0, 0], th[0, 1], th[0, 2]
        ex = math.exp(-t2 * lk)
        phi[0] = 1.0 - ex
        phi[1] = t1 * lk * ex
        phi[2] = -lk
        e = mk - (t1 * (1.0 - ex) - t3 * lk)
        pphi = pm[0] @ phi
        sden = forget + phi @ pphi
        for i in range(3):
            th[0, i] += pphi[i] * e / sden
        pm[0] = (pm[0] - np.outer(pphi, pphi) / sden) / forget
        cost[0] = forget * cost[0] + e * e * forget / sden
        _project(th[0])
    lo, mo = _burckhardt_peak(th[0, 0], th[0, 1], th[0, 2])
    sig2 = cost[0] / max(k - 3.0, 1.0)
    sl, sm = _burckhardt_sd(th[0, 0], th[0, 1], th[0, 2], lo, pm[0] * sig2, True)
    return lo, mo, sl, sm, status


@formula
def _unlocated(lo, mo, lam_seen, mu_seen):
    """(no peak, implausible): the plausibility gate on a fitted (lam*, mu*)."""
    no_peak = not (0.0 < lo < min(LAM_MAX, PLAUSIBLE * lam_seen))
    hi = min(PLAUSIBLE * mu_seen, MU_PLAUSIBLE_MAX)
    return no_peak, not (mu_seen / PLAUSIBLE <= mo <= hi)


@kernel
def _lower_bound(method, grid, th, cost, misc, no_peak, status):
    """The flagged lower bound that replaces a no-peak or implausible estimate: the largest
    slip seen, the fitted curve there within the observed friction range, sd 1."""
    lo = misc[Misc.LAM_SEEN]
    mo = min(max(_fitted_mu(method, grid, th, cost, lo), misc[Misc.MU_MIN_SEEN]),
             misc[Misc.MU_SEEN])
    if status == Status.VALID:
        status = Status.NO_PEAK.value if no_peak else Status.IMPLAUSIBLE.value
    return lo, mo, NO_INFO_SD, NO_INFO_SD, status


@kernel
def process(method, grid, forget, n_init, p0, noise, th, pm, cost, buf, misc, acc, lam, mu,
            out):
    """Advance one event's state over samples lam, mu (m,); write out (m, Out.SIZE).

    method: :class:`Method` code; grid: th2 values (G,) [-]; forget: forgetting factor [-];
    n_init: initialisation samples; p0: initial covariance scale; noise: [sd of lam, sd of mu]
    of the effective-variance weights (offset bank only) [-]."""
    phi = np.zeros(3)
    for s in range(lam.shape[0]):
        lk = lam[s]
        mk = mu[s]
        if misc[Misc.COUNT] == 0.0:
            _start_event(method, th, pm, cost, acc, p0)
            misc[Misc.LAM_SEEN] = lk
            misc[Misc.MU_SEEN] = mk
            misc[Misc.MU_MIN_SEEN] = mk
        k = misc[Misc.COUNT] + 1.0
        misc[Misc.COUNT] = k
        misc[Misc.LAM_SEEN] = max(misc[Misc.LAM_SEEN], lk)
        misc[Misc.MU_SEEN] = max(misc[Misc.MU_SEEN], mk)
        misc[Misc.MU_MIN_SEEN] = min(misc[Misc.MU_MIN_SEEN], mk)
        if k <= buf.shape[0]:
            buf[int(k) - 1, 0] = lk
            buf[int(k) - 1, 1] = mk
        status = Status.VALID.value if k > n_init else Status.INITIALISING.value
        if method == Method.BANK:
            for i in range(grid.shape[0]):
                phi[0] = 1.0 - math.exp(-grid[i] * lk)
                phi[1] = -lk
                _rls_update(th[i], pm[i], cost[i:i + 1], phi, mk, forget, 2)
            lo, mo, sl, sm = _bank_output(grid, th, pm, cost, k)
        elif method == Method.BANK_OFFSET:
            _bank_offset_update(grid, th, pm, cost, acc, lk, mk, forget, noise[0], noise[1])
            lo, mo, sl, sm = _bank_offset_output(grid, th, pm, cost, acc, k)
        elif method == Method.RATIONAL:
            phi[0] = mk
            phi[1] = mk * lk
            phi[2] = mk * lk * lk
            _rls_update(th[0], pm[0], cost[0:1], phi, lk, forget, 3)
            lo, mo, sl, sm = _rational_output(th, pm, cost, k)
        else:
            lo, mo, sl, sm, status = _rml_ml(grid, forget, n_init, th, pm, cost, buf, phi, lk,
                                             mk, k, status)
        if method != Method.RML_ML or k >= n_init:
            no_peak, implausible = _unlocated(lo, mo, misc[Misc.LAM_SEEN], misc[Misc.MU_SEEN])
            if no_peak or implausible:
                lo, mo, sl, sm, status = _lower_bound(method, grid, th, cost, misc, no_peak,
                                                      status)
        out[s, Out.LAM] = lo
        out[s, Out.MU] = mo
        out[s, Out.LAM_SD] = sl
        out[s, Out.MU_SD] = sm
        out[s, Out.STATUS] = status
