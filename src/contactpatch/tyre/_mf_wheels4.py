"""The four tyres of one vehicle-model evaluation at once: combined-slip Fx, Fy (ISO-W).

The bench's RK4 step evaluates the Magic Formula at the four wheels four times. This entry
point runs the four wheels through the branch-free main pass of
:mod:`contactpatch.tyre._mf_batch` (the same formulas and the same select forms of atan, sin
and cos, which LLVM can do four at a time) with a work buffer that the caller allocates once,
instead of four calls of the branching scalar kernel. gamma = 0 and nominal pressure (the
bench's case). As in ``_mf_batch``: a scalar pre-pass applies the limits, tan(alpha) and
exp(PKX3 dfz) with ``math``; points that need the scalar kernel's special handling (fz <= 0,
|vx| <= VXLOW with limits on, non-finite input, an argument beyond the fast functions' range)
are flagged and recomputed with the scalar kernel ``_fxfy``. Results equal ``mf_fx_fy`` to
rounding (tested to 1e-12).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contactpatch.tyre import _mf_params as P
from contactpatch.tyre._mf_batch import _atan_sel, _cos_sel, _sgn, _sin_sel
from contactpatch.tyre._mf_kernels import EPS, MU_ROAD_MIN, _fxfy
from contactpatch.tyre._mf_math import _TAN_3PI_8, _TAN_PI_8, _sin_folded, atan_reduced

_FLAGS = dict(cache=True, error_model="numpy", fastmath={"contract"})
_W = 4
"""Wheels per call. Fields of the work buffer sit at ``buf[field * _W + i]``."""
N_WORK = 17 * _W
"""Length of the work buffer of :func:`fx_fy_wheels4` (fields 0-11: the passes' work;
12-16: the inputs of :func:`bench4_in_buffer`)."""
F_FX, F_FY = 9, 10
"""Fields of the work buffer that hold Fx, Fy [N] after a pass."""
F_FZ, F_KAPPA, F_TAN_ALPHA, F_VX, F_MU = 12, 13, 14, 15, 16
"""Input fields of :func:`bench4_in_buffer`: Fz [N], kappa [-], tan(alpha) [-], vx [m/s],
road friction scale."""


@njit(**_FLAGS)
def _prepass4(p, fz, kappa, alpha, vx, mu, buf, tan_given):
    """tan_given: ``alpha`` holds tan(alpha) (the limits are then applied to tan(alpha), which
    is monotone in alpha on (-pi/2, pi/2): the same clip, without atan and tan)."""
    limits = p[P.SW_LIMITS] != 0.0
    astar = p[P.SW_ALPHA_STAR] != 0.0
    fz0p = p[P.LFZO] * p[P.FNOMIN]
    t_lo = math.tan(p[P.ALPMIN]) if p[P.ALPMIN] > -0.5 * math.pi else -np.inf
    t_hi = math.tan(p[P.ALPMAX]) if p[P.ALPMAX] < 0.5 * math.pi else np.inf
    for i in range(_W):
        f = fz[i]
        v = vx[i]
        k = kappa[i]
        a = alpha[i]
        g = 0.0
        if tan_given and astar:
            special = not (f > 0.0) or not (abs(v) < np.inf) or not (abs(k) < np.inf) \
                or not (abs(a) < np.inf)
            if limits:
                special = special or abs(v) <= p[P.VXLOW]
                a = min(max(a, t_lo), t_hi)
                f = min(f, p[P.FZMAX])
                k = min(max(k, p[P.KPUMIN]), p[P.KPUMAX])
            buf[8 * _W + i] = 1.0 if special else 0.0
            buf[6 * _W + i] = v
            buf[7 * _W + i] = mu[i]
            if special:
                f, k, a = fz0p, 0.0, 0.0
            dfz = (f - fz0p) / fz0p
            buf[0 * _W + i] = f
            buf[1 * _W + i] = k
            buf[2 * _W + i] = a * _sgn(v)
            buf[3 * _W + i] = 0.0
            buf[4 * _W + i] = math.exp(p[P.PKX3] * dfz)
            buf[5 * _W + i] = 0.0
            continue
        if tan_given:
            a = math.atan(a)
        special = not (f > 0.0) or not (abs(v) < np.inf) or not (abs(k) < np.inf) \
            or not (abs(a) < np.inf)
        if limits:
            special = special or abs(v) <= p[P.VXLOW]
            a = min(max(a, p[P.ALPMIN]), p[P.ALPMAX])
            g = min(max(g, p[P.CAMMIN]), p[P.CAMMAX])
            f = min(f, p[P.FZMAX])
            k = min(max(k, p[P.KPUMIN]), p[P.KPUMAX])
        buf[8 * _W + i] = 1.0 if special else 0.0
        buf[6 * _W + i] = v
        buf[7 * _W + i] = mu[i]
        if special:
            f, k, a, g = fz0p, 0.0, 0.0, 0.0     # harmless values; the scalar pass redoes them
        dfz = (f - fz0p) / fz0p
        buf[0 * _W + i] = f
        buf[1 * _W + i] = k
        buf[2 * _W + i] = math.tan(a) * _sgn(v) if astar else a
        buf[3 * _W + i] = (math.sin(g) if g != 0.0 else 0.0) if astar else g
        buf[4 * _W + i] = math.exp(p[P.PKX3] * dfz)
        buf[5 * _W + i] = g


@njit(**_FLAGS)
def _main4(p, buf):
    """The four wheels; fields as in ``_mf_batch._main`` (formulas copied from it)."""
    fz0p = p[P.LFZO] * p[P.FNOMIN]
    family0 = p[P.SW_FAMILY] == 0.0
    astar = p[P.SW_ALPHA_STAR] != 0.0
    pky4_is_2 = p[P.PKY4] == 2.0
    cx = p[P.PCX1] * p[P.LCX]
    cy = p[P.PCY1] * p[P.LCY]
    # coefficients into locals: no loads from p inside the loop
    c_lex = p[P.LEX]
    c_ley = p[P.LEY]
    c_lgax = p[P.LGAX]
    c_lhx = p[P.LHX]
    c_lhy = p[P.LHY]
    c_lkx = p[P.LKX]
    c_lky = p[P.LKY]
    c_lkyc = p[P.LKYC]
    c_lmux = p[P.LMUX]
    c_lmuy = p[P.LMUY]
    c_lvx = p[P.LVX]
    c_lvy = p[P.LVY]
    c_lvyka = p[P.LVYKA]
    c_lxal = p[P.LXAL]
    c_lyka = p[P.LYKA]
    c_pdx1 = p[P.PDX1]
    c_pdx2 = p[P.PDX2]
    c_pdx3 = p[P.PDX3]
    c_pdy1 = p[P.PDY1]
    c_pdy2 = p[P.PDY2]
    c_pdy3 = p[P.PDY3]
    c_pex1 = p[P.PEX1]
    c_pex2 = p[P.PEX2]
    c_pex3 = p[P.PEX3]
    c_pex4 = p[P.PEX4]
    c_pey1 = p[P.PEY1]
    c_pey2 = p[P.PEY2]
    c_pey3 = p[P.PEY3]
    c_pey4 = p[P.PEY4]
    c_pey5 = p[P.PEY5]
    c_phx1 = p[P.PHX1]
    c_phx2 = p[P.PHX2]
    c_phy1 = p[P.PHY1]
    c_phy2 = p[P.PHY2]
    c_phy3 = p[P.PHY3]
    c_pkx1 = p[P.PKX1]
    c_pkx2 = p[P.PKX2]
    c_pky1 = p[P.PKY1]
    c_pky2 = p[P.PKY2]
    c_pky3 = p[P.PKY3]
    c_pky4 = p[P.PKY4]
    c_pky5 = p[P.PKY5]
    c_pky6 = p[P.PKY6]
    c_pky7 = p[P.PKY7]
    c_pvx1 = p[P.PVX1]
    c_pvx2 = p[P.PVX2]
    c_pvy1 = p[P.PVY1]
    c_pvy2 = p[P.PVY2]
    c_pvy3 = p[P.PVY3]
    c_pvy4 = p[P.PVY4]
    c_rbx1 = p[P.RBX1]
    c_rbx2 = p[P.RBX2]
    c_rbx3 = p[P.RBX3]
    c_rby1 = p[P.RBY1]
    c_rby2 = p[P.RBY2]
    c_rby3 = p[P.RBY3]
    c_rby4 = p[P.RBY4]
    c_rcx1 = p[P.RCX1]
    c_rcy1 = p[P.RCY1]
    c_rex1 = p[P.REX1]
    c_rex2 = p[P.REX2]
    c_rey1 = p[P.REY1]
    c_rey2 = p[P.REY2]
    c_rhx1 = p[P.RHX1]
    c_rhy1 = p[P.RHY1]
    c_rhy2 = p[P.RHY2]
    c_rvy1 = p[P.RVY1]
    c_rvy2 = p[P.RVY2]
    c_rvy3 = p[P.RVY3]
    c_rvy4 = p[P.RVY4]
    c_rvy5 = p[P.RVY5]
    c_rvy6 = p[P.RVY6]
    for i in range(_W):
        f = buf[0 * _W + i]
        k = buf[1 * _W + i]
        a_s = buf[2 * _W + i]
        gs = buf[3 * _W + i]
        g = buf[5 * _W + i]
        v = buf[6 * _W + i]
        m = max(buf[7 * _W + i], MU_ROAD_MIN)
        lmux = c_lmux * m
        lmuy = c_lmuy * m
        dfz = (f - fz0p) / fz0p
        # pure longitudinal (4.E9-4.E18), dpi = 0
        gx = g * c_lgax
        mux = (c_pdx1 + c_pdx2 * dfz) * 1.0 * (1.0 - c_pdx3 * gx * gx) * lmux
        dx = mux * f
        kxk = f * (c_pkx1 + c_pkx2 * dfz) * buf[4 * _W + i] * 1.0 * c_lkx
        bx = kxk / (cx * dx + EPS * _sgn(dx))
        shx = (c_phx1 + c_phx2 * dfz) * c_lhx * 1.0
        svx = f * (c_pvx1 + c_pvx2 * dfz) * c_lvx * lmux * 1.0
        kx = k + shx
        ex = min((c_pex1 + c_pex2 * dfz + c_pex3 * dfz * dfz) * (1.0 - c_pex4 * _sgn(kx))
                 * c_lex, 1.0)
        bkx = bx * kx
        arg_x = cx * _atan_sel(bkx - ex * (bkx - _atan_sel(bkx)))
        fx0 = dx * _sin_sel(arg_x) + svx
        fx0 = -fx0 if v < 0.0 else fx0
        # pure lateral (4.E19-4.E30)
        xk = (f / fz0p) / ((c_pky2 + c_pky5 * gs * gs) * 1.0)
        shape = 2.0 * xk / (1.0 + xk * xk) if pky4_is_2 else _sin_sel(c_pky4 * _atan_sel(xk))
        kya = c_pky1 * fz0p * 1.0 * (1.0 - c_pky3 * abs(gs)) * shape * c_lky
        svyg = f * (c_pvy3 + c_pvy4 * dfz) * gs * c_lkyc * lmuy
        kyg0 = f * (c_pky6 + c_pky7 * dfz) * 1.0 * c_lkyc
        shy_52 = (c_phy1 + c_phy2 * dfz) * c_lhy + c_phy3 * gs * c_lkyc
        shy_61 = ((c_phy1 + c_phy2 * dfz) * c_lhy
                  + (kyg0 * gs - svyg) / (kya + EPS * _sgn(kya)))
        shy = (shy_52 if family0 else shy_61) * 1.0
        svy = (f * (c_pvy1 + c_pvy2 * dfz) * c_lvy * lmuy + svyg) * 1.0
        ay = a_s + shy
        muy = (c_pdy1 + c_pdy2 * dfz) * 1.0 * (1.0 - c_pdy3 * gs * gs) * lmuy
        dy = muy * f
        ey = min((c_pey1 + c_pey2 * dfz)
                 * (1.0 + c_pey5 * gs * gs - (c_pey3 + c_pey4 * gs) * _sgn(ay)) * c_ley,
                 1.0)
        by = kya / (cy * dy + EPS * _sgn(dy))
        bay = by * ay
        arg_y = cy * _atan_sel(bay - ey * (bay - _atan_sel(bay)))
        fy0 = dy * _sin_sel(arg_y) + svy
        fy0 = -fy0 if (astar and v < 0.0) else fy0
        # combined slip (4.E50-4.E67)
        exa = min(c_rex1 + c_rex2 * dfz, 1.0)
        r = c_rbx2 * k
        bxa = (c_rbx1 + c_rbx3 * gs * gs) * c_lxal / math.sqrt(1.0 + r * r)
        b1 = bxa * (a_s + c_rhx1)
        arg_gx = c_rcx1 * _atan_sel(b1 - exa * (b1 - _atan_sel(b1)))
        b0 = bxa * c_rhx1
        arg_gx0 = c_rcx1 * _atan_sel(b0 - exa * (b0 - _atan_sel(b0)))
        gxa = _cos_sel(arg_gx)
        gxa = gxa / _cos_sel(arg_gx0) if c_rhx1 != 0.0 else gxa
        eyk = min(c_rey1 + c_rey2 * dfz, 1.0)
        shyk = c_rhy1 + c_rhy2 * dfz
        r = c_rby2 * (a_s - c_rby3)
        byk = (c_rby1 + c_rby4 * gs * gs) * c_lyka / math.sqrt(1.0 + r * r)
        c1 = byk * (k + shyk)
        arg_gy = c_rcy1 * _atan_sel(c1 - eyk * (c1 - _atan_sel(c1)))
        c0 = byk * shyk
        arg_gy0 = c_rcy1 * _atan_sel(c0 - eyk * (c0 - _atan_sel(c0)))
        gyk = _cos_sel(arg_gy)
        gyk = gyk / _cos_sel(arg_gy0) if shyk != 0.0 else gyk
        r = c_rvy4 * a_s
        dvyk = muy * f * (c_rvy1 + c_rvy2 * dfz + c_rvy3 * gs) / math.sqrt(1.0 + r * r)
        arg_v = c_rvy5 * _atan_sel(c_rvy6 * k)
        svyk = dvyk * _sin_sel(arg_v) * c_lvyka * 1.0
        svyk = 0.0 if dvyk == 0.0 else svyk
        buf[9 * _W + i] = gxa * fx0
        buf[10 * _W + i] = gyk * fy0 + svyk
        worst = max(max(abs(arg_x), abs(arg_y)), max(max(abs(arg_gx), abs(arg_gx0)),
                                                      max(abs(arg_gy), abs(arg_gy0))))
        worst = max(worst, abs(arg_v) if dvyk != 0.0 else 0.0)
        worst = max(worst, 0.0 if pky4_is_2 else abs(c_pky4 * _atan_sel(xk)))
        buf[11 * _W + i] = 1.0 if (worst > math.pi or buf[8 * _W + i] != 0.0) else 0.0


@njit(**_FLAGS)
def fx_fy_wheels4(p, fz, kappa, alpha, vx, mu, buf, fx, fy):
    """Fill fx, fy (4) [N], ISO-W, of four tyres at gamma = 0 and nominal pressure.

    p: tyre coefficient array; fz [N], kappa [-], alpha [rad], vx [m/s], mu (road friction
    scale) and the outputs: float64 arrays of 4; buf: float64 work array of N_WORK. Same as
    four calls of ``mf_fx_fy(p, fz[i], kappa[i], alpha[i], 0.0, vx[i], mu[i])``.
    """
    _prepass4(p, fz, kappa, alpha, vx, mu, buf, False)
    _main4(p, buf)
    for i in range(_W):
        if buf[11 * _W + i] != 0.0:
            fx[i], fy[i] = _fxfy(p, fz[i], kappa[i], alpha[i], 0.0, vx[i], mu[i], 0.0)
        else:
            fx[i] = buf[9 * _W + i]
            fy[i] = buf[10 * _W + i]


@njit(**_FLAGS)
def fx_fy_wheels4_tan(p, fz, kappa, tan_alpha, vx, mu, buf, fx, fy):
    """As :func:`fx_fy_wheels4` with tan(alpha) [-] instead of alpha (the vehicle model's
    relaxed lateral slip state): no atan/tan pair per tyre. Equal to
    ``mf_fx_fy(p, fz[i], kappa[i], atan(tan_alpha[i]), 0.0, vx[i], mu[i])`` to rounding."""
    if bench_case(p):
        t_lo, t_hi = tan_limits(p)
        fx_fy_wheels4_bench(p, t_lo, t_hi, fz, kappa, tan_alpha, vx, mu, buf, fx, fy)
        return
    _prepass4(p, fz, kappa, tan_alpha, vx, mu, buf, True)
    _main4(p, buf)
    for i in range(_W):
        if buf[11 * _W + i] != 0.0:
            fx[i], fy[i] = _fxfy(p, fz[i], kappa[i], math.atan(tan_alpha[i]), 0.0, vx[i],
                                 mu[i], 0.0)
        else:
            fx[i] = buf[9 * _W + i]
            fy[i] = buf[10 * _W + i]


@njit(**_FLAGS)
def tan_limits(p):
    """(tan ALPMIN, tan ALPMAX) [-] of the slip-angle limits (+-inf: no limit, or limits off);
    constant per tyre: the bench computes them once (vehicle/model.py pack_params)."""
    if p[P.SW_LIMITS] == 0.0:
        return -np.inf, np.inf
    t_lo = math.tan(p[P.ALPMIN]) if p[P.ALPMIN] > -0.5 * math.pi else -np.inf
    t_hi = math.tan(p[P.ALPMAX]) if p[P.ALPMAX] < 0.5 * math.pi else np.inf
    return t_lo, t_hi


@njit(**_FLAGS)
def fx_fy_wheels4_bench(p, t_lo, t_hi, fz, kappa, tan_alpha, vx, mu, buf, fx, fy):
    """:func:`fx_fy_wheels4_tan` for a tyre with ``bench_case(p)`` (the caller checks it
    once), with its ``tan_limits(p)`` passed in."""
    for i in range(_W):
        buf[F_FZ * _W + i] = fz[i]
        buf[F_KAPPA * _W + i] = kappa[i]
        buf[F_TAN_ALPHA * _W + i] = tan_alpha[i]
        buf[F_VX * _W + i] = vx[i]
        buf[F_MU * _W + i] = mu[i]
    bench4_in_buffer(p, t_lo, t_hi, buf, 0)
    for i in range(_W):
        fx[i] = buf[F_FX * _W + i]
        fy[i] = buf[F_FY * _W + i]


@njit(**_FLAGS)
def bench4_in_buffer(p, t_lo, t_hi, buf, o):
    """The bench's per-stage entry point, all in one array: the work buffer is
    ``buf[o:o + N_WORK]``, the inputs sit in its fields F_FZ..F_MU (``buf[o + field * 4 + i]``,
    wheel i) and Fx, Fy [N] (ISO-W) come back in fields F_FX, F_FY. Requires ``bench_case(p)``
    (the caller checks it once); t_lo, t_hi: ``tan_limits(p)``. No array views are made (a view
    costs a reference-count round trip, more than a tyre's arithmetic here)."""
    _prepass4_bench(p, t_lo, t_hi, buf, o)
    _main4_bench(p, buf, o)
    n_flagged = 0.0
    for i in range(_W):
        n_flagged += buf[o + 11 * _W + i]
    if n_flagged != 0.0:
        _scalar_flagged(p, buf, o)


@njit(**_FLAGS)
def _scalar_flagged(p, buf, o):
    """The flagged points of ``bench4_in_buffer`` with the scalar kernel (kept out of line)."""
    for i in range(_W):
        if buf[o + 11 * _W + i] != 0.0:
            fx, fy = _fxfy(p, buf[o + F_FZ * _W + i], buf[o + F_KAPPA * _W + i],
                           math.atan(buf[o + F_TAN_ALPHA * _W + i]), 0.0,
                           buf[o + F_VX * _W + i], buf[o + F_MU * _W + i], 0.0)
            buf[o + F_FX * _W + i] = fx
            buf[o + F_FY * _W + i] = fy


# ---- the bench's case: gamma = 0, no shifts in the combined-slip weights ----------------------
#
# With gamma = 0, RHX1 = RHY1 = RHY2 = 0 and RVY1 = RVY2 = 0 (the bench's tyres: the .tir is
# loaded with zero_shifts=True), four of the thirteen arctangents of a combined-slip evaluation
# are known to be zero or unused: G_xa's and G_yk's normalisations cos(C atan(B S_H)) are
# cos(0) = 1 and divide nothing, and S_Vyk = D_Vyk sin(...) has D_Vyk = 0. With PKY4 = 2 the
# cornering-stiffness shape has its closed form (no atan). ``_main4_bench`` drops exactly those
# terms (its results equal ``_main4``'s to rounding, <= 1e-15 relative, wherever ``bench_case``
# holds: the dropped terms change which multiply-adds the compiler fuses, up to 1.8e-11 N), so the
# vectorised pass evaluates 8 arctangents, 2 sines and 2 cosines per tyre instead of 13, 3 and 4,
# and its arctangent uses one division instead of two.


EXP_SMALL_MAX = 2.0
"""|x| up to which :func:`exp_small` uses its polynomial (beyond it: ``math.exp``)."""


@njit(**_FLAGS)
def _exp_poly(x):
    """exp(x) for |x| <= EXP_SMALL_MAX, branch-free: exp(x/4)^4 with the Taylor series of
    exp(y), |y| <= 1/2, to y^15 (truncation 8e-19 relative, Estrin's scheme); the two squarings
    keep the relative error below 2e-15 (tested against 40-digit values)."""
    y = x * 0.25
    y2 = y * y
    y4 = y2 * y2
    y8 = y4 * y4
    a0 = 1.0 + y
    a1 = 0.5 + 0.16666666666666666 * y
    a2 = 0.041666666666666664 + 0.008333333333333333 * y
    a3 = 0.001388888888888889 + 0.0001984126984126984 * y
    a4 = 2.48015873015873e-05 + 2.7557319223985893e-06 * y
    a5 = 2.755731922398589e-07 + 2.505210838544172e-08 * y
    a6 = 2.08767569878681e-09 + 1.6059043836821613e-10 * y
    a7 = 1.1470745597729725e-11 + 7.647163731819816e-13 * y
    b0 = a0 + a1 * y2
    b1 = a2 + a3 * y2
    b2 = a4 + a5 * y2
    b3 = a6 + a7 * y2
    e = (b0 + b1 * y4) + (b2 + b3 * y4) * y8
    e = e * e
    return e * e


@njit(**_FLAGS)
def exp_small(x):
    """exp(x) to within 2e-15 relative; the polynomial for |x| <= EXP_SMALL_MAX (the bench's
    load factors exp(PKX3 dfz), exp(-PTX3 dfz)), ``math.exp`` beyond."""
    if abs(x) <= EXP_SMALL_MAX:
        return _exp_poly(x)
    return math.exp(x)


@njit(**_FLAGS)
def _atan1(x):
    """``_atan_sel`` with one division: the reduced argument z = num/den selects the numerator
    and the denominator (-1/|x|, (|x|-1)/(|x|+1) or |x|/1), so the result is the same, bit for
    bit, at half the divisions."""
    ax = abs(x)
    big = ax > _TAN_3PI_8
    mid = ax > _TAN_PI_8
    num = -1.0 if big else (ax - 1.0 if mid else ax)
    den = ax if big else (ax + 1.0 if mid else 1.0)
    z = num / den
    y0 = math.pi / 2.0 if big else (math.pi / 4.0 if mid else 0.0)
    r = y0 + z * atan_reduced(z)
    return r if x >= 0.0 else -r


@njit(**_FLAGS)
def _sin1(x):
    """``_sin_sel`` (|x| <= pi; the caller flags larger arguments)."""
    ax = abs(x)
    y = math.pi - ax if ax > math.pi / 2.0 else ax
    s = _sin_folded(y)
    return s if x >= 0.0 else -s


@njit(**_FLAGS)
def _cos1(x):
    """``_cos_sel`` (|x| <= pi; the caller flags larger arguments)."""
    return _sin_folded(math.pi / 2.0 - abs(x))


@njit(**_FLAGS)
def bench_case(p):
    """True if ``_main4_bench`` equals ``_main4`` (to rounding, <= 1e-15 relative) for this
    coefficient array at gamma = 0 with tan(alpha) given: MF 5.2 family, alpha* on, PKY4 = 2,
    RHX1 = RHY1 = RHY2 = 0, RVY1 = RVY2 = 0."""
    return (p[P.SW_FAMILY] == 0.0 and p[P.SW_ALPHA_STAR] != 0.0 and p[P.PKY4] == 2.0
            and p[P.RHX1] == 0.0 and p[P.RHY1] == 0.0 and p[P.RHY2] == 0.0
            and p[P.RVY1] == 0.0 and p[P.RVY2] == 0.0)


@njit(**_FLAGS)
def _prepass4_bench(p, t_lo, t_hi, buf, o):
    """``_prepass4``'s tan(alpha) path with alpha* on (``bench_case``), branch-free so that it
    vectorises, and exp(PKX3 dfz) from ``_exp_poly`` (a point whose |PKX3 dfz| exceeds
    EXP_SMALL_MAX is flagged for the scalar kernel, like the other special points).
    t_lo, t_hi: ``tan_limits(p)``; inputs from the fields F_FZ..F_MU of ``buf[o:]``."""
    limits = p[P.SW_LIMITS] != 0.0
    fz0p = p[P.LFZO] * p[P.FNOMIN]
    fz_max = p[P.FZMAX] if limits else np.inf
    k_lo = p[P.KPUMIN] if limits else -np.inf
    k_hi = p[P.KPUMAX] if limits else np.inf
    v_low = p[P.VXLOW] if limits else -1.0
    pkx3 = p[P.PKX3]
    for i in range(_W):
        f = buf[o + F_FZ * _W + i]
        v = buf[o + F_VX * _W + i]
        k = buf[o + F_KAPPA * _W + i]
        a = buf[o + F_TAN_ALPHA * _W + i]
        mu = buf[o + F_MU * _W + i]
        special = not (f > 0.0) or not (abs(v) < np.inf) or not (abs(k) < np.inf) \
            or not (abs(a) < np.inf) or abs(v) <= v_low
        a = min(max(a, t_lo), t_hi)
        f = min(f, fz_max)
        k = min(max(k, k_lo), k_hi)
        arg = pkx3 * ((f - fz0p) / fz0p)
        special = special or not (abs(arg) <= EXP_SMALL_MAX)
        buf[o + 8 * _W + i] = 1.0 if special else 0.0
        buf[o + 6 * _W + i] = v
        buf[o + 7 * _W + i] = mu
        buf[o + 0 * _W + i] = fz0p if special else f
        buf[o + 1 * _W + i] = 0.0 if special else k
        buf[o + 2 * _W + i] = 0.0 if special else a * _sgn(v)
        buf[o + 3 * _W + i] = 0.0
        buf[o + 4 * _W + i] = 1.0 if special else _exp_poly(arg)
        buf[o + 5 * _W + i] = 0.0


@njit(**_FLAGS)
def _main4_bench(p, buf, o):
    """``_main4`` for ``bench_case(p)`` and gamma = 0 (the fields of ``_prepass4``'s tan path):
    the same formulas with the terms that are exactly zero there left out."""
    fz0p = p[P.LFZO] * p[P.FNOMIN]
    cx = p[P.PCX1] * p[P.LCX]
    cy = p[P.PCY1] * p[P.LCY]
    c_lex = p[P.LEX]
    c_ley = p[P.LEY]
    c_lhx = p[P.LHX]
    c_lhy = p[P.LHY]
    c_lkx = p[P.LKX]
    c_lky = p[P.LKY]
    c_lmux = p[P.LMUX]
    c_lmuy = p[P.LMUY]
    c_lvx = p[P.LVX]
    c_lvy = p[P.LVY]
    c_lxal = p[P.LXAL]
    c_lyka = p[P.LYKA]
    c_pdx1 = p[P.PDX1]
    c_pdx2 = p[P.PDX2]
    c_pdy1 = p[P.PDY1]
    c_pdy2 = p[P.PDY2]
    c_pex1 = p[P.PEX1]
    c_pex2 = p[P.PEX2]
    c_pex3 = p[P.PEX3]
    c_pex4 = p[P.PEX4]
    c_pey1 = p[P.PEY1]
    c_pey2 = p[P.PEY2]
    c_pey3 = p[P.PEY3]
    c_phx1 = p[P.PHX1]
    c_phx2 = p[P.PHX2]
    c_phy1 = p[P.PHY1]
    c_phy2 = p[P.PHY2]
    c_pkx1 = p[P.PKX1]
    c_pkx2 = p[P.PKX2]
    c_pky1 = p[P.PKY1]
    c_pky2 = p[P.PKY2]
    c_pvx1 = p[P.PVX1]
    c_pvx2 = p[P.PVX2]
    c_pvy1 = p[P.PVY1]
    c_pvy2 = p[P.PVY2]
    c_rbx1 = p[P.RBX1]
    c_rbx2 = p[P.RBX2]
    c_rby1 = p[P.RBY1]
    c_rby2 = p[P.RBY2]
    c_rby3 = p[P.RBY3]
    c_rcx1 = p[P.RCX1]
    c_rcy1 = p[P.RCY1]
    c_rex1 = p[P.REX1]
    c_rex2 = p[P.REX2]
    c_rey1 = p[P.REY1]
    c_rey2 = p[P.REY2]
    for i in range(_W):
        f = buf[o + 0 * _W + i]
        k = buf[o + 1 * _W + i]
        a_s = buf[o + 2 * _W + i]
        v = buf[o + 6 * _W + i]
        m = max(buf[o + 7 * _W + i], MU_ROAD_MIN)
        lmux = c_lmux * m
        lmuy = c_lmuy * m
        dfz = (f - fz0p) / fz0p
        # pure longitudinal (4.E9-4.E18), gamma = 0
        mux = (c_pdx1 + c_pdx2 * dfz) * 1.0 * (1.0 - 0.0) * lmux
        dx = mux * f
        kxk = f * (c_pkx1 + c_pkx2 * dfz) * buf[o + 4 * _W + i] * 1.0 * c_lkx
        bx = kxk / (cx * dx + EPS * _sgn(dx))
        shx = (c_phx1 + c_phx2 * dfz) * c_lhx * 1.0
        svx = f * (c_pvx1 + c_pvx2 * dfz) * c_lvx * lmux * 1.0
        kx = k + shx
        ex = min((c_pex1 + c_pex2 * dfz + c_pex3 * dfz * dfz) * (1.0 - c_pex4 * _sgn(kx))
                 * c_lex, 1.0)
        bkx = bx * kx
        arg_x = cx * _atan1(bkx - ex * (bkx - _atan1(bkx)))
        fx0 = dx * _sin1(arg_x) + svx
        fx0 = -fx0 if v < 0.0 else fx0
        # pure lateral (4.E19-4.E30), MF 5.2, PKY4 = 2
        xk = (f / fz0p) / ((c_pky2 + 0.0) * 1.0)
        shape = 2.0 * xk / (1.0 + xk * xk)
        kya = c_pky1 * fz0p * 1.0 * (1.0 - 0.0) * shape * c_lky
        shy = ((c_phy1 + c_phy2 * dfz) * c_lhy + 0.0) * 1.0
        svy = (f * (c_pvy1 + c_pvy2 * dfz) * c_lvy * lmuy + 0.0) * 1.0
        ay = a_s + shy
        muy = (c_pdy1 + c_pdy2 * dfz) * 1.0 * (1.0 - 0.0) * lmuy
        dy = muy * f
        ey = min((c_pey1 + c_pey2 * dfz) * (1.0 + 0.0 - (c_pey3 + 0.0) * _sgn(ay)) * c_ley,
                 1.0)
        by = kya / (cy * dy + EPS * _sgn(dy))
        bay = by * ay
        arg_y = cy * _atan1(bay - ey * (bay - _atan1(bay)))
        fy0 = dy * _sin1(arg_y) + svy
        fy0 = -fy0 if v < 0.0 else fy0
        # combined slip (4.E50-4.E67) with S_Hxa = S_Hyk = 0 and D_Vyk = 0
        exa = min(c_rex1 + c_rex2 * dfz, 1.0)
        r = c_rbx2 * k
        bxa = (c_rbx1 + 0.0) * c_lxal / math.sqrt(1.0 + r * r)
        b1 = bxa * (a_s + 0.0)
        arg_gx = c_rcx1 * _atan1(b1 - exa * (b1 - _atan1(b1)))
        gxa = _cos1(arg_gx)
        eyk = min(c_rey1 + c_rey2 * dfz, 1.0)
        r = c_rby2 * (a_s - c_rby3)
        byk = (c_rby1 + 0.0) * c_lyka / math.sqrt(1.0 + r * r)
        c1 = byk * (k + 0.0)
        arg_gy = c_rcy1 * _atan1(c1 - eyk * (c1 - _atan1(c1)))
        gyk = _cos1(arg_gy)
        buf[o + 9 * _W + i] = gxa * fx0
        buf[o + 10 * _W + i] = gyk * fy0 + 0.0
        worst = max(max(abs(arg_x), abs(arg_y)), max(abs(arg_gx), abs(arg_gy)))
        buf[o + 11 * _W + i] = 1.0 if (worst > math.pi or buf[o + 8 * _W + i] != 0.0) else 0.0
