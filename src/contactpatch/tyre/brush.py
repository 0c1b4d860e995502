"""Combined-slip brush tyre (Pacejka, *Tire and Vehicle Dynamics*, 2006, ch. 3): a truth tyre
that is neither the Magic Formula nor the Burckhardt curve the estimators use.

Model (steady state; the bench's first-order relaxation of kappa and tan(alpha) is applied
before it, as for the MF tyre). A row of elastic bristles (stiffness c_px, c_py per unit
length) on a contact patch -a <= x <= a with the parabolic pressure

    q(x) = 3 Fz / (4 a) (1 - (x/a)^2)

Theoretical slip sigma = (kappa, tan alpha) / (1 + kappa) (ISO-W, kappa > 0 driving). In the
adhesion zone, which starts at the leading edge, the bristle deflection is (a - x) sigma; a
bristle breaks away where its stress reaches the static friction mu_s q(x); from there to the
trailing edge it slides with the kinetic friction mu_k(v_s) q(x), along the sliding velocity
(the slip velocity V_s = |V_x| (-kappa, -tan alpha)). With C_k = 2 c_px a^2 (= dFx/dkappa at 0)
and C_a = 2 c_py a^2 (= -dFy/dalpha at 0) the integrals have the closed form

    z = sqrt((C_k sigma_x)^2 + (C_a sigma_y)^2) / (3 mu_s Fz)        (z >= 1: full sliding)
    adhesion:  Fx_a = C_k sigma_x (1 - z)^2,   Fy_a = -C_a sigma_y (1 - z)^2
    sliding:   |F_s| = mu_k(v_s) Fz (3 z^2 - 2 z^3),  along (kappa, tan alpha)/|.| (sign: the
               force opposes the sliding; Fy negative for positive alpha)

(Pacejka eq. 3.46 ff.; with mu_k = mu_s the pure-slip force is the printed
mu Fz (3 z - 3 z^2 + z^3)). The kinetic friction falls with the sliding speed
v_s = |V_x| sqrt(kappa^2 + tan^2 alpha) (an exponential, Stribeck-type decay as in the LuGre
tyre models, Canudas de Wit et al., Vehicle System Dynamics 39, 2003):

    mu_k(v_s) = mu_inf + (mu_k0 - mu_inf) exp(-v_s / V_DECAY),   mu_k0 = R_KINETIC mu_s

so a locked wheel at speed slides at less than the static peak, and the curve falls past its
peak as a real tyre's does, by a mechanism the MF and Burckhardt curves do not share.

Parameterisation from any .tir (:func:`brush_table`), per load node and road friction scale:
C_k, C_a from the library's Magic Formula (central difference at zero slip, so the brush has
the .tir's slip and cornering stiffness at every load); mu_inf so that a locked wheel at
V_FIT gives the MF's locked-wheel friction |Fx(kappa = -1)| / Fz; mu_s so that the brush's
braking peak at V_FIT equals the MF's mu* (fixed-point iteration). The load dependence of all
five comes with the table (linear interpolation between nodes).

Table layout (one row per surface, from column ``off``; bench/simulate.py appends it to the
plant's surface table): [dF [N], V_DECAY [m/s], n], then n values each of C_k [N], C_a [N/rad],
mu_s, mu_k0, mu_inf [-] at the loads j dF, j = 0..n-1.
"""

from __future__ import annotations

import math

import numpy as np

from contactpatch._jit import kernel

V_DECAY = 10.0
"""Sliding speed [m/s] over which the kinetic friction falls from mu_k0 towards mu_inf."""
R_KINETIC = 0.9
"""Kinetic friction at zero sliding speed over the static friction, mu_k0 / mu_s [-]."""
V_FIT = 20.0
"""Speed [m/s] at which the brush's braking peak and locked-wheel friction are matched to the
MF tyre's."""
N_NODES = 49
"""Load nodes of the table, 0 .. FZ_SPAN FNOMIN."""
FZ_SPAN = 3.0
"""Largest tabulated load over FNOMIN (beyond: linear extrapolation of the last segment)."""
BR_DF, BR_VC, BR_N, BR_NODES = 0, 1, 2, 3
"""Offsets in a table row (see the module docstring)."""
MU_INF_FLOOR = 0.3
"""Smallest mu_inf / mu_s [-] the fit may choose."""
_GOLD = 0.5 * (math.sqrt(5.0) - 1.0)


def table_width(n: int = N_NODES) -> int:
    """Number of columns [-] of one row of the brush table with n load nodes."""
    return BR_NODES + 5 * n


@kernel
def brush_force(fz, kappa, tan_alpha, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay):
    """Steady-state forces of the brush tyre (closed form, see the module docstring).

    Parameters
    ----------
    fz : float [N]
        Vertical load (<= 0: no force).
    kappa : float [-]
        Longitudinal slip, ISO-W, positive driving.
    tan_alpha : float [-]
        tan of the slip angle, ISO-W (positive alpha gives negative Fy).
    v : float [m/s]
        Longitudinal speed of the wheel centre (sets the sliding speed; its sign is unused).
    ck : float [N]
        Slip stiffness dFx/dkappa at zero slip.
    ca : float [N/rad]
        Cornering stiffness -dFy/dalpha at zero slip.
    mu_s : float [-]
        Static friction coefficient (adhesion limit).
    mu_k0, mu_inf : float [-]
        Kinetic friction at zero and at infinite sliding speed.
    v_decay : float [m/s]
        Sliding-speed scale of the kinetic friction.

    Returns
    -------
    fx, fy : float [N]
        ISO-W forces on the tyre.
    """
    if fz <= 0.0 or mu_s <= 0.0:
        return 0.0, 0.0
    norm = math.sqrt(kappa * kappa + tan_alpha * tan_alpha)
    if norm == 0.0:
        return 0.0, 0.0
    nx, ny = kappa / norm, tan_alpha / norm
    v_s = abs(v) * norm
    mu_k = mu_inf + (mu_k0 - mu_inf) * math.exp(-v_s / v_decay)
    d = 1.0 + kappa
    fx_a = 0.0
    fy_a = 0.0
    slide = 1.0
    if d > 0.0:
        sx, sy = kappa / d, tan_alpha / d
        z = math.sqrt((ck * sx) ** 2 + (ca * sy) ** 2) / (3.0 * mu_s * fz)
        if z < 1.0:
            w = (1.0 - z) * (1.0 - z)
            fx_a = ck * sx * w
            fy_a = -ca * sy * w
            slide = z * z * (3.0 - 2.0 * z)
    fs = mu_k * fz * slide
    return fx_a + fs * nx, fy_a - fs * ny


@kernel
def _node_params(tab, k, off, fz):
    """(C_k, C_a, mu_s, mu_k0, mu_inf, v_decay) of surface row k at load fz (linear in load)."""
    df = tab[k, off + BR_DF]
    n = int(tab[k, off + BR_N])
    s = max(fz, 0.0) / df
    j = min(int(s), n - 2)
    w = s - j
    b = off + BR_NODES
    ck = tab[k, b + j] + w * (tab[k, b + j + 1] - tab[k, b + j])
    b += n
    ca = tab[k, b + j] + w * (tab[k, b + j + 1] - tab[k, b + j])
    b += n
    mus = tab[k, b + j] + w * (tab[k, b + j + 1] - tab[k, b + j])
    b += n
    mk0 = tab[k, b + j] + w * (tab[k, b + j + 1] - tab[k, b + j])
    b += n
    minf = tab[k, b + j] + w * (tab[k, b + j + 1] - tab[k, b + j])
    return ck, ca, mus, mk0, minf, tab[k, off + BR_VC]


@kernel
def brush_forces_table(tab, k, off, fz, kappa, tan_alpha, v):
    """Brush forces with the parameters of surface row k of a brush table at load fz.

    Parameters
    ----------
    tab : numpy.ndarray, shape (n_surfaces, >= off + table_width())
        Rows holding a brush table from column off (module docstring).
    k : int
        Surface row.
    off : int
        First column of the brush table in the row.
    fz : float [N]
        Vertical load.
    kappa : float [-]
        Longitudinal slip, ISO-W.
    tan_alpha : float [-]
        tan of the slip angle, ISO-W.
    v : float [m/s]
        Longitudinal wheel-centre speed.

    Returns
    -------
    fx, fy : float [N]
        ISO-W forces.
    """
    ck, ca, mus, mk0, minf, vd = _node_params(tab, k, off, fz)
    return brush_force(fz, kappa, tan_alpha, v, ck, ca, mus, mk0, minf, vd)


@kernel
def _peak_params(fz, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay):
    """(lambda*, mu*) of the pure braking curve (kappa in [-1, 0]) by golden section."""
    lo, hi = -1.0, 0.0
    a = hi - _GOLD * (hi - lo)
    b = lo + _GOLD * (hi - lo)
    fa = -brush_force(fz, a, 0.0, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay)[0]
    fb = -brush_force(fz, b, 0.0, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay)[0]
    for _ in range(80):
        if fa > fb:            # the maximum is in [lo, b]
            hi, b, fb = b, a, fa
            a = hi - _GOLD * (hi - lo)
            fa = -brush_force(fz, a, 0.0, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay)[0]
        else:
            lo, a, fa = a, b, fb
            b = lo + _GOLD * (hi - lo)
            fb = -brush_force(fz, b, 0.0, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay)[0]
    kap = 0.5 * (lo + hi)
    f = -brush_force(fz, kap, 0.0, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay)[0]
    f1 = -brush_force(fz, -1.0, 0.0, v, ck, ca, mu_s, mu_k0, mu_inf, v_decay)[0]
    if f1 >= f:
        return 1.0, f1 / fz
    return -kap, f / fz


@kernel
def brush_peaks(tab, off, fz, v, surf_idx, lam_out, mu_out):
    """Braking peak (lambda*, mu*) of the brush tyre per sample and wheel.

    Parameters
    ----------
    tab : numpy.ndarray
        Rows with a brush table from column off.
    off : int
        First column of the brush table.
    fz : numpy.ndarray, shape (n, 4) [N]
        Loads.
    v : numpy.ndarray, shape (n,) [m/s]
        Longitudinal speed (sets the sliding speed).
    surf_idx : numpy.ndarray of int, shape (n, 4)
        Surface row per sample and wheel.
    lam_out, mu_out : numpy.ndarray, shape (n, 4)
        Out: braking slip at the peak [-] (positive) and max |Fx|/Fz [-] (alpha = 0).
    """
    for t in range(fz.shape[0]):
        for i in range(fz.shape[1]):
            f = max(fz[t, i], 1.0)
            ck, ca, mus, mk0, minf, vd = _node_params(tab, surf_idx[t, i], off, f)
            lam_out[t, i], mu_out[t, i] = _peak_params(f, v[t], ck, ca, mus, mk0, minf, vd)


def brush_peak(fz: float, v: float, ck: float, ca: float, mu_s: float, mu_k0: float,
               mu_inf: float, v_decay: float = V_DECAY) -> tuple[float, float]:
    """Braking peak of the pure longitudinal brush curve (golden section to 1e-12 in kappa).

    Parameters
    ----------
    fz : float [N]
        Load, > 0.
    v : float [m/s]
        Speed (sets the sliding speed).
    ck : float [N]
        Slip stiffness.
    ca : float [N/rad]
        Cornering stiffness (unused at alpha = 0; kept for the signature).
    mu_s, mu_k0, mu_inf : float [-]
        Static and kinetic friction (at zero and infinite sliding speed).
    v_decay : float [m/s]
        Sliding-speed scale.

    Returns
    -------
    lam_star : float [-]
        -kappa at max |Fx| over kappa in [-1, 0].
    mu_star : float [-]
        max |Fx| / Fz.
    """
    return _peak_params(float(fz), float(v), float(ck), float(ca), float(mu_s), float(mu_k0),
                        float(mu_inf), float(v_decay))


def fit_node(tyre_p, fz: float, mu_scale: float, v_fit: float = V_FIT,
             r_kinetic: float = R_KINETIC, v_decay: float = V_DECAY):
    """Brush parameters at one load from the Magic Formula of a .tir (module docstring).

    Parameters
    ----------
    tyre_p : numpy.ndarray
        MF coefficient array (``TyreModel.p``).
    fz : float [N]
        Load, > 0.
    mu_scale : float [-]
        Road friction scale of the MF tyre (LMUX = LMUY).
    v_fit : float [m/s]
        Speed of the match.
    r_kinetic : float [-]
        mu_k0 / mu_s.
    v_decay : float [m/s]
        Sliding-speed scale.

    Returns
    -------
    tuple of float
        C_k [N], C_a [N/rad], mu_s, mu_k0, mu_inf [-].
    """
    from contactpatch.tyre.magic_formula import mf_fx_fy, mf_longitudinal_peak

    d = 1e-4
    # one signature for every kernel call (a C-contiguous read-only float64 copy, as the
    # bench's TyreModel.p, and float scalars): with both a read-only and a writable
    # specialisation compiled, which one a caller links depends on the cache's history
    p = np.array(tyre_p, dtype=np.float64, order="C", copy=True)
    p.flags.writeable = False
    fz, mu_scale, v_fit = float(fz), float(mu_scale), float(v_fit)
    ck = (mf_fx_fy(p, fz, d, 0.0, 0.0, v_fit, mu_scale)[0]
          - mf_fx_fy(p, fz, -d, 0.0, 0.0, v_fit, mu_scale)[0]) / (2 * d)
    ca = -(mf_fx_fy(p, fz, 0.0, d, 0.0, v_fit, mu_scale)[1]
           - mf_fx_fy(p, fz, 0.0, -d, 0.0, v_fit, mu_scale)[1]) / (2 * d)
    _, mu_star = mf_longitudinal_peak(p, fz, mu_scale)
    mu_lock = abs(mf_fx_fy(p, fz, -1.0, 0.0, 0.0, v_fit, mu_scale)[0]) / fz
    e = math.exp(-v_fit / v_decay)
    mu_s = float(mu_star)
    for _ in range(60):
        mk0 = r_kinetic * mu_s
        minf = (mu_lock - mk0 * e) / (1.0 - e)
        minf = min(max(minf, MU_INF_FLOOR * mu_s), mk0)
        peak = brush_peak(fz, v_fit, ck, ca, mu_s, mk0, minf, v_decay)[1]
        step = mu_star / peak
        mu_s *= step
        if abs(step - 1.0) < 1e-13:
            break
    mk0 = r_kinetic * mu_s
    minf = min(max((mu_lock - mk0 * e) / (1.0 - e), MU_INF_FLOOR * mu_s), mk0)
    return float(ck), float(ca), float(mu_s), float(mk0), float(minf)


def brush_table(tyre_p, mu_scales, n: int = N_NODES, fz_span: float = FZ_SPAN,
                v_fit: float = V_FIT, r_kinetic: float = R_KINETIC,
                v_decay: float = V_DECAY) -> np.ndarray:
    """Brush tables of a .tir on roads of the given MF friction scales, one row per scale.

    Parameters
    ----------
    tyre_p : numpy.ndarray
        MF coefficient array (``TyreModel.p``).
    mu_scales : sequence of float [-]
        Road friction scales (LMUX = LMUY of the MF tyre), one per surface.
    n : int
        Load nodes, >= 2, at j FNOMIN fz_span / (n - 1).
    fz_span : float [-]
        Largest tabulated load over FNOMIN.
    v_fit : float [m/s]
        Speed of the match (:func:`fit_node`).
    r_kinetic : float [-]
        mu_k0 / mu_s.
    v_decay : float [m/s]
        Sliding-speed scale.

    Returns
    -------
    numpy.ndarray, shape (len(mu_scales), table_width(n))
        The rows (module docstring; column 0 is dF [N]).
    """
    from contactpatch.tyre import _mf_params as ix

    if n < 2:
        raise ValueError("a brush table needs at least 2 load nodes")
    fz0 = float(tyre_p[ix.FNOMIN])
    df = fz_span * fz0 / (n - 1)
    rows = np.zeros((len(mu_scales), table_width(n)))
    for r, scale in enumerate(mu_scales):
        rows[r, BR_DF], rows[r, BR_VC], rows[r, BR_N] = df, v_decay, n
        vals = np.array([fit_node(tyre_p, float(max(j * df, 0.02 * fz0)), float(scale),
                                  float(v_fit), float(r_kinetic), float(v_decay))
                         for j in range(n)])
        vals[0, :2] = 0.0          # no stiffness at zero load (the friction values are kept)
        for q in range(5):
            rows[r, BR_NODES + q * n:BR_NODES + (q + 1) * n] = vals[:, q]
    return rows
