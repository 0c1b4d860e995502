"""7-DOF double-track vehicle model (docs/methods.md §A, [K] eq 1-3): the plant ``f(t, x, u, p)``.

Frames and signs: ISO 8855 body frame (x forward, y left, z up, yaw rate positive
counter-clockwise from above); tyre forces in ISO-W wheel frames (the front wheels are turned
by the road-wheel steer delta, positive to the left). Wheels FL FR RL RR at
(Lf, +Tf/2), (Lf, -Tf/2), (-Lr, +Tr/2), (-Lr, -Tr/2).

Equations of motion (body-frame wheel forces Fxb = c Fx - s Fy, Fyb = s Fx + c Fy at the
front, c = cos delta, s = sin delta; identity at the rear)::

    m (dvx/dt - r vy) = sum Fxb - F_aero,       F_aero = 1/2 rho CdA vx |vx|
    m (dvy/dt + r vx) = sum Fyb
    Iz dr/dt          = sum (x_i Fyb_i - y_i Fxb_i) + sum Mz_i,   Mz_i = -arm Fy_i
    J domega_i/dt     = T_drive,i - R Fx_i - T_f,i
    T_f,i = sat(T_drive,i - R Fx_i + J omega_i BRAKE_RATE_MAX; T_c,i)
    sat(h; c) = h / (1 + (h/c)^4)^(1/4)
    T_c,i = T_brake,i + f_r Fz_i R

which is [K] eq 1-3 written per wheel (the moment form expands to the printed one).
T_f is a smooth stick/slip friction clamp (brake and rolling resistance): up to its capacity T_c it
holds the wheel (the spin then decays at BRAKE_RATE_MAX, a bounded stiffness), beyond it it is
the full kinetic torque against the spin; a brake never reverses the wheel and a braked wheel
at standstill stays still.

Tyre relaxation (first order, Pacejka 2006 §7; on by default) with the low-speed guard
``v_g = max(|v_wx|, V_MIN_SLIP)``::

    sigma_kappa dk/dt = omega R - v_wx - v_g k        (steady state: the ISO-W kappa)
    sigma_alpha dq/dt = v_wy - v_g q                  (steady state: tan alpha)

so below 1 m/s the slips relax towards deflections instead of dividing by a vanishing speed;
standstill and reversing stay finite. The tyre sees alpha = atan(q) and the longitudinal slip

    kappa = k + w (kappa_kin - k),    w = max(0, 1 - |v_wx|/V_BLEND)
    kappa_kin = (omega R - v_wx)/v_g  (the non-lagging slip)

Below V_SIGMA_LOW the relaxation lengths shrink with |v_wx| (floor SIGMA_MIN) and below
V_BLEND the non-lagging slip takes over, so that a braked car comes to rest without rolling
back (why: docs/notes/vehicle_model.md).

Load transfer (vehicle/loads.py) uses the accelerometer signals through a first-order lag
(states ax_l, ay_l, time constant ``tau_load``): the quasi-static formula of docs/methods.md §A
with the "previous step's accelerations" made a proper ODE state, so that the fixed-step
integrator and ``solve_ivp`` integrate exactly the same equations.

Hydraulic brake actuator (states TB, one per wheel): every brake-torque command u_b (driver
pedal, ABS, VDC: the modulator's target) reaches the wheel through a first-order lag with a
pressure-rate limit::

    dT_b/dt = clip((u_b - T_b)/tau_b, -R_down, +R_up),     T_b >= 0 the torque at the wheel

(values TAU_BRAKE, BRAKE_UP, BRAKE_DOWN: docs/notes/vehicle_model.md); ``tau_b = 0`` switches
it off (torque = command). The plant also carries the ground position (X, Y) and heading psi.

Evaluation: the right-hand side runs its per-wheel work in branch-free loops over the four
wheels, keeps every intermediate in the caller's buffer ``out`` (layout: the O_* outputs, then
the _W_* scratch fields and the 4-wheel MF work buffer; no allocation, no array views), caches
cos/sin of the steer over the RK4 step (u is held), and hands the four tyres to the 4-wheel MF
pass of ``tyre/_mf_wheels4.py``. exp(-PTX3 dfz), exp(PKX3 dfz) and the kinematic slip angle use
the bounded-error functions of ``tyre/_mf_math.py`` (tested in tests/vehicle/test_fast_paths.py
against the library functions). How the evaluation was made fast: docs/notes/vehicle_model.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contactpatch._jit import formula, kernel
from contactpatch.conventions import V_MIN_SLIP, G
from contactpatch.tyre import _mf_params as _mf_ix
from contactpatch.tyre import _mf_wheels4 as _mf4
from contactpatch.tyre._mf_equations import coefficients, relaxation_mf52
from contactpatch.tyre._mf_math import EXP_SMALL_MAX, atan_sel, exp_poly
from contactpatch.tyre.brush import BR_NODES, brush_forces_table
from contactpatch.tyre.friction import burckhardt_forces
from contactpatch.tyre.magic_formula import mf_fx_fy, relaxation_lengths
from contactpatch.vehicle._wheel_torques import (  # noqa: F401 - re-exported for the bench
    BRAKE_RATE_MAX,
    _brake_rate,
    _friction_torque,
    _friction_torque_sel,
)
from contactpatch.vehicle.loads import _wheel_loads_at

# ---- state indices -----------------------------------------------------------------------
VX, VY, R = 0, 1, 2
OMEGA = 3          # 3..6 wheel spin [rad/s]
KAPPA = 7          # 7..10 relaxed longitudinal slip [-]
TANA = 11          # 11..14 relaxed tan(slip angle) [-]
AXL, AYL = 15, 16  # lagged body accelerations for the load transfer [m/s^2]
X, Y, PSI = 17, 18, 19
TB = 20            # 20..23 brake torque applied at the wheel [N m] (hydraulic actuator)
N_STATE = 24

# ---- input indices: u = [delta, T_drive x4, T_brake x4] ----------------------------------
U_DELTA = 0
U_DRIVE = 1        # 1..4 drive torque [N m], positive forward
U_BRAKE = 5        # 5..8 brake torque command [N m], >= 0 (the actuator's input)
N_INPUT = 9

# ---- outputs of the right-hand side (out[:N_OUT]) ----------------------------------------
O_AX, O_AY = 0, 1   # body accelerations at the CoG [m/s^2], ISO 8855
O_FX, O_FY, O_FZ, O_KAPPA, O_ALPHA = range(2, 22, 4)
"""First of the four wheels' tyre forces Fx, Fy, Fz [N] (ISO-W) and kinematic slips kappa [-],
alpha [rad] in the outputs, wheel order FL FR RL RR."""
N_OUT = 22
"""Length of the output vector of the right-hand side."""

# ---- packed vehicle/model parameters -----------------------------------------------------
P_M, P_IZ, P_LF, P_LR, P_TF, P_TR, P_H, P_RW, P_JW = range(9)
P_FROLL, P_CDA, P_RHO, P_CHI, P_ARM, P_G, P_TAU_LOAD, P_RELAX, P_TYRE_MODEL = range(9, 18)
P_CALPHA = 18      # normalised cornering stiffness of the Burckhardt tyre [1/rad]
P_V_MF = 19        # speed floor [m/s] handed to the Magic Formula (2 VXLOW of the .tir)
P_TAU_BRAKE = 20   # time constant [s] of the hydraulic brake actuator (0: torque = command)
P_BRAKE_UP = 21    # largest rate [N m/s] of brake-torque build-up
P_BRAKE_DOWN = 22  # largest rate [N m/s] of brake-torque reduction (dump)
P_TAN_LO, P_TAN_HI = 23, 24   # tan of the .tir's slip-angle limits [-] (_mf_wheels4.tan_limits)
P_MF_BENCH = 25    # 1: the tyre has _mf_wheels4.bench_case (the specialised 4-wheel MF pass)
P_KX_MAX = 26      # upper estimate of dFx/dkappa per unit load [-] (integrate._crawl_substeps)
N_PARAM = 27

TYRE_MF, TYRE_BURCKHARDT, TYRE_BRUSH = 0, 1, 2
TYRE_MODELS = {"mf": TYRE_MF, "burckhardt": TYRE_BURCKHARDT, "brush": TYRE_BRUSH}

# ---- per-surface table columns (road.py builds it) ---------------------------------------
S_MU, S_C1, S_C2, S_C3, S_LAMSTAR, S_MUSTAR = range(6)
N_SURF_COL = 6
S_BRUSH = N_SURF_COL
"""First column of the brush tyre's table (tyre/brush.py) in a surface row, when the tyre
model is 'brush' (bench/simulate.py appends it)."""

SIGMA_MIN = 0.02
"""Floor [m] of the relaxation lengths."""
V_SIGMA_LOW = 1.0
"""Speed [m/s] below which the relaxation lengths shrink in proportion to |v_wx|."""
V_BLEND = 0.5
"""Speed [m/s] below which the tyre's slip blends linearly into the non-lagging slip."""
TAU_BRAKE = 0.015
"""Time constant [s] of the hydraulic brake actuator (see the module docstring)."""
BRAKE_UP = 25000.0
"""Largest brake-torque build-up rate [N m/s] (about 1100 bar/s at 23 N m/bar)."""
BRAKE_DOWN = 50000.0
"""Largest brake-torque dump rate [N m/s] (about 2200 bar/s at 23 N m/bar)."""


@kernel
def _wheel_geometry(pv, i):
    """(x_i, y_i) [m] of wheel i in the body frame."""
    if i < 2:
        x = pv[P_LF]
        y = 0.5 * pv[P_TF] if i == 0 else -0.5 * pv[P_TF]
    else:
        x = -pv[P_LR]
        y = 0.5 * pv[P_TR] if i == 2 else -0.5 * pv[P_TR]
    return x, y


_W_XI, _W_YI, _W_C, _W_S, _W_SK, _W_SA, _W_FLAG, _W_DOM, _W_DTB = range(N_OUT, N_OUT + 36, 4)
"""Scratch fields of the buffer, four wheels each: position x, y [m], cos, sin of the steer,
relaxation lengths [m], a flag, d omega/dt [rad/s^2], d T_b/dt [N m/s]."""
_W_DELTA, _W_COS, _W_SIN, _W_VALID = range(N_OUT + 36, N_OUT + 40)
"""Cache of the steer: delta [rad], cos delta, sin delta, valid (1.0); u is held over an RK4
step."""
_W_MF = _W_VALID + 1
N_BUF = _W_MF + _mf4.N_WORK
"""Length of the buffer ``out`` that the right-hand side needs: the N_OUT outputs, then its
scratch space (per-wheel geometry, relaxation lengths, rates, the steer cache and the 4-wheel
MF work buffer, which also carries the tyres' inputs and forces), so that an evaluation
allocates nothing and makes no array views. A fresh buffer must be zeros (or at least have a
zero steer-cache flag)."""
_M_FZ, _M_KAP, _M_TANA, _M_V, _M_MU, _M_FX, _M_FY = (
    _W_MF + 4 * f for f in (_mf4.F_FZ, _mf4.F_KAPPA, _mf4.F_TAN_ALPHA, _mf4.F_VX, _mf4.F_MU,
                            _mf4.F_FX, _mf4.F_FY))


@kernel
def _relaxation4(tp, fz, i):
    """relaxation_lengths(tp, fz[i]) [m] with sin(2 atan x) = 2x/(1 + x^2) for the MF 5.2
    form (``_mf_equations.relaxation_mf52``)."""
    if _relaxation_closed_form(tp):
        f = max(fz[i], 0.0)
        fz0p = tp[_mf_ix.LFZO] * tp[_mf_ix.FNOMIN]
        dfz = (f - fz0p) / fz0p
        ptx3 = tp[_mf_ix.PTX3]
        return relaxation_mf52(tp, f, math.exp(-ptx3 * dfz) if ptx3 != 0.0 else 1.0, True)
    return relaxation_lengths(tp, fz[i])


@formula(fma=True)
def _relaxation_closed_form(tp):
    """True if the relaxation lengths have the MF 5.2 closed form of ``_relaxation4``."""
    return tp[_mf_ix.SW_FAMILY] == 0.0 and tp[_mf_ix.PTX1] != 0.0 and tp[_mf_ix.PTY1] != 0.0


@formula(fma=True)
def _relaxation_wheels4(tp, out):
    """``_relaxation4`` of the four wheels (loads in the outputs' Fz) into out[_W_SK:],
    out[_W_SA:] [m] in one loop that vectorises: exp(-PTX3 dfz) from the bounded-error
    ``_mf_math.exp_poly`` (2e-15 relative); a wheel whose |PTX3 dfz| exceeds its range is redone
    with ``_relaxation4`` (math.exp)."""
    c = coefficients(tp)
    fz0p = c[_mf_ix.LFZO] * c[_mf_ix.FNOMIN]
    n_far = 0.0
    for i in range(4):
        f = max(out[O_FZ + i], 0.0)
        arg = -c[_mf_ix.PTX3] * ((f - fz0p) / fz0p)
        far = not (abs(arg) <= EXP_SMALL_MAX)
        out[_W_SK + i], out[_W_SA + i] = relaxation_mf52(c, f, exp_poly(0.0 if far else arg),
                                                         True)
        out[_W_FLAG + i] = 1.0 if far else 0.0
        n_far += out[_W_FLAG + i]
    if n_far != 0.0:
        for i in range(4):
            if out[_W_FLAG + i] != 0.0:
                out[_W_SK + i], out[_W_SA + i] = _relaxation4(tp, out[O_FZ:O_FZ + 4], i)


@formula
def _steer_cache(out, delta, cd, sd):
    """Fill the right-hand side's cache of the steer in ``out`` (cd, sd = cos, sin of delta
    [rad]) where :func:`_rhs_full` would on a miss; a hit is left as it is."""
    if not (out[_W_VALID] == 1.0 and out[_W_DELTA] == delta):
        out[_W_DELTA], out[_W_COS], out[_W_SIN] = delta, cd, sd
        out[_W_VALID] = 1.0


@kernel(fma=True)
def _rhs_full(t, x, u, pv, tp, surf, wheel_surf, dx, out, outputs=True):
    """Right-hand side dx/dt and outputs of the 7-DOF plant (see the module docstring).

    wheel_surf: surface index of each wheel (int array, 4) at this instant, from the road map.
    out (float array, N_BUF, zeros when fresh): ax, ay, then Fx, Fy, Fz, kappa (kinematic),
    alpha (kinematic) x4 in out[:N_OUT]; the rest is scratch (and a cache of cos/sin of the
    steer, which the RK4 stages of one step share). outputs=False skips the kinematic slips of
    the outputs (the intermediate RK4 stages need only dx).
    """
    vx, vy, r = x[VX], x[VY], x[R]
    delta = u[U_DELTA]
    if out[_W_VALID] == 1.0 and out[_W_DELTA] == delta:
        cd, sd = out[_W_COS], out[_W_SIN]
    else:
        cd, sd = math.cos(delta), math.sin(delta)
        out[_W_DELTA], out[_W_COS], out[_W_SIN] = delta, cd, sd
        out[_W_VALID] = 1.0
    _wheel_loads_at(x[AXL], x[AYL], pv[P_M], pv[P_LF], pv[P_LR], pv[P_TF], pv[P_TR], pv[P_H],
                    pv[P_CHI], pv[P_G], out, O_FZ)
    rw, jw = pv[P_RW], pv[P_JW]
    relax = pv[P_RELAX] > 0.5
    out[_W_XI + 0] = out[_W_XI + 1] = pv[P_LF]
    out[_W_XI + 2] = out[_W_XI + 3] = -pv[P_LR]
    out[_W_YI + 0] = 0.5 * pv[P_TF]
    out[_W_YI + 1] = -0.5 * pv[P_TF]
    out[_W_YI + 2] = 0.5 * pv[P_TR]
    out[_W_YI + 3] = -0.5 * pv[P_TR]
    out[_W_C + 0] = out[_W_C + 1] = cd
    out[_W_S + 0] = out[_W_S + 1] = sd
    out[_W_C + 2] = out[_W_C + 3] = 1.0
    out[_W_S + 2] = out[_W_S + 3] = 0.0
    if relax:
        if _relaxation_closed_form(tp):
            _relaxation_wheels4(tp, out)
        else:
            for i in range(4):
                out[_W_SK + i], out[_W_SA + i] = relaxation_lengths(tp, out[O_FZ + i])
    # kinematics and relaxation of the four wheels (one loop, no branch on the wheel); the
    # tyre inputs go straight into the MF work buffer's input fields
    for i in range(4):
        c, s = out[_W_C + i], out[_W_S + i]
        vbx = vx - r * out[_W_YI + i]
        vby = vy + r * out[_W_XI + i]
        vwx = c * vbx + s * vby
        vwy = -s * vbx + c * vby
        vg = max(abs(vwx), V_MIN_SLIP)
        omega = x[OMEGA + i]
        slip_kin = (omega * rw - vwx) / vg
        tana_kin = vwy / vg
        if relax:
            kap = x[KAPPA + i]
            tana = x[TANA + i]
            shrink = min(abs(vwx) / V_SIGMA_LOW, 1.0)
            dx[KAPPA + i] = (omega * rw - vwx - vg * kap) / max(out[_W_SK + i] * shrink,
                                                                SIGMA_MIN)
            dx[TANA + i] = (vwy - vg * tana) / max(out[_W_SA + i] * shrink, SIGMA_MIN)
            wb = max(0.0, 1.0 - abs(vwx) / V_BLEND)
            kap = kap + wb * (slip_kin - kap)
        else:
            kap = slip_kin
            tana = tana_kin
            dx[KAPPA + i] = 0.0
            dx[TANA + i] = 0.0
        out[_M_FZ + i] = out[O_FZ + i]
        out[_M_KAP + i] = kap
        out[_M_TANA + i] = tana
        out[_M_V + i] = vwx
        if outputs:
            out[O_KAPPA + i] = slip_kin
    if outputs:
        # kinematic slip angle atan2(v_wy, |v_wx|) = atan(v_wy/|v_wx|) (|v_wx| >= 0), with the
        # one-division arctangent of _mf_wheels4 (1e-15 relative), +-pi/2 at |v_wx| = 0
        for i in range(4):
            c, s = out[_W_C + i], out[_W_S + i]
            vbx = vx - r * out[_W_YI + i]
            vby = vy + r * out[_W_XI + i]
            vwy = -s * vbx + c * vby
            avx = abs(c * vbx + s * vby)
            a = atan_sel(vwy / avx) if avx > 0.0 else math.copysign(0.5 * math.pi, vwy)
            out[O_ALPHA + i] = a if (avx > 0.0 or vwy != 0.0) else vwy
    # the four tyres
    if int(pv[P_TYRE_MODEL]) == TYRE_BURCKHARDT:
        for i in range(4):
            k = wheel_surf[i]
            out[_M_FX + i], out[_M_FY + i] = burckhardt_forces(
                out[O_FZ + i], out[_M_KAP + i], out[_M_TANA + i], surf[k, S_C1], surf[k, S_C2],
                surf[k, S_C3], surf[k, S_MUSTAR], pv[P_CALPHA])
    elif int(pv[P_TYRE_MODEL]) == TYRE_BRUSH:
        # the brush tyre (tyre/brush.py): its per-surface, per-load table follows the surface
        # columns; the wheel-centre speed sets the sliding speed
        for i in range(4):
            out[_M_FX + i], out[_M_FY + i] = brush_forces_table(
                surf, wheel_surf[i], S_BRUSH, out[O_FZ + i], out[_M_KAP + i],
                out[_M_TANA + i], out[_M_V + i])
    else:
        # the relaxation states are this model's low-speed handling: keep the MF's own
        # low-speed reductions (below VXLOW) out of it by handing it at least 2 VXLOW; and a
        # positive speed, because kappa here is already signed for reversing (a locked wheel
        # rolling backwards has kappa = +1 and must push forward), while MFeval flips Fx for
        # vx < 0
        for i in range(4):
            out[_M_V + i] = max(abs(out[_M_V + i]), pv[P_V_MF])
            out[_M_MU + i] = surf[wheel_surf[i], S_MU]
        if pv[P_MF_BENCH] != 0.0:
            _mf4.bench4_in_buffer(tp, pv[P_TAN_LO], pv[P_TAN_HI], out, _W_MF)
        else:
            _mf4.fx_fy_wheels4_tan(tp, out[_M_FZ:_M_FZ + 4], out[_M_KAP:_M_KAP + 4],
                                   out[_M_TANA:_M_TANA + 4], out[_M_V:_M_V + 4],
                                   out[_M_MU:_M_MU + 4], out[_W_MF:_W_MF + _mf4.N_WORK],
                                   out[_M_FX:_M_FX + 4], out[_M_FY:_M_FY + 4])
    # wheel spin and brake actuators (one loop that vectorises), then the forces on the body
    actuator = pv[P_TAU_BRAKE] > 0.0
    tau_b, up, down, froll = pv[P_TAU_BRAKE], pv[P_BRAKE_UP], pv[P_BRAKE_DOWN], pv[P_FROLL]
    for i in range(4):
        fx = out[_M_FX + i]
        xtb = x[TB + i]
        tb = max(xtb, 0.0) if actuator else u[U_BRAKE + i]
        rate = _brake_rate(u[U_BRAKE + i], xtb, tau_b, up, down)
        out[_W_DTB + i] = rate if actuator else 0.0
        t_roll = froll * out[O_FZ + i] * rw
        t_other = u[U_DRIVE + i] - rw * fx
        out[_W_DOM + i] = (t_other - _friction_torque_sel(t_other, x[OMEGA + i], tb + t_roll,
                                                          jw)) / jw
    sum_fx = 0.0
    sum_fy = 0.0
    sum_mz = 0.0
    arm = pv[P_ARM]
    for i in range(4):
        c, s = out[_W_C + i], out[_W_S + i]
        fx, fy = out[_M_FX + i], out[_M_FY + i]
        fxb = c * fx - s * fy
        fyb = s * fx + c * fy
        sum_fx += fxb
        sum_fy += fyb
        sum_mz += out[_W_XI + i] * fyb - out[_W_YI + i] * fxb - arm * fy
        dx[TB + i] = out[_W_DTB + i]
        dx[OMEGA + i] = out[_W_DOM + i]
        out[O_FX + i] = fx
        out[O_FY + i] = fy
    f_aero = 0.5 * pv[P_RHO] * pv[P_CDA] * vx * abs(vx)
    ax = (sum_fx - f_aero) / pv[P_M]
    ay = sum_fy / pv[P_M]
    dx[VX] = ax + r * vy
    dx[VY] = ay - r * vx
    dx[R] = sum_mz / pv[P_IZ]
    dx[AXL] = (ax - x[AXL]) / pv[P_TAU_LOAD]
    dx[AYL] = (ay - x[AYL]) / pv[P_TAU_LOAD]
    cp, sp = math.cos(x[PSI]), math.sin(x[PSI])
    dx[X] = vx * cp - vy * sp
    dx[Y] = vx * sp + vy * cp
    dx[PSI] = r
    out[O_AX] = ax
    out[O_AY] = ay


@dataclass(frozen=True)
class PlantParams:
    """Everything the plant needs, packed for the kernels (made by :func:`pack_params`).

    Attributes
    ----------
    pv : numpy.ndarray, shape (N_PARAM,)
        Packed vehicle/model parameters, SI (layout: the P_* indices).
    tp : numpy.ndarray, shape (N_PARAMS,)
        Tyre coefficient array of :func:`contactpatch.tyre.magic_formula.load_tyre`.
    surf : numpy.ndarray, shape (n, N_SURF_COL)
        Per-surface table (columns S_*): MF friction scale [-], Burckhardt c1, c2, c3 [-],
        lambda* [-], mu* [-] (built by bench/road.py).
    """

    pv: np.ndarray
    tp: np.ndarray
    surf: np.ndarray


def pack_params(vehicle, tyre_p, surf, tyre_model="mf", relaxation=True, tau_load=0.02,
                c_alpha=20.0, aligning=True, brake_tau=TAU_BRAKE, brake_up=BRAKE_UP,
                brake_down=BRAKE_DOWN) -> PlantParams:
    """Pack a vehicle, a tyre coefficient array and a surface table for the plant.

    Parameters
    ----------
    vehicle : VehicleParams
        The vehicle.
    tyre_p : numpy.ndarray, shape (N_PARAMS,)
        Tyre coefficient array (``TyreModel.p``).
    surf : numpy.ndarray, shape (n, N_SURF_COL) or (n, S_BRUSH + brush table width)
        Per-surface table (see :class:`PlantParams`); with tyre_model 'brush' followed by the
        brush table of each surface (:func:`contactpatch.tyre.brush.brush_table`).
    tyre_model : str
        'mf' (Magic Formula of the .tir), 'burckhardt'
        (:func:`contactpatch.tyre.friction.burckhardt_forces`) or 'brush'
        (:func:`contactpatch.tyre.brush.brush_forces_table`).
    relaxation : bool
        First-order tyre relaxation on/off.
    tau_load : float [s]
        Lag of the load transfer.
    c_alpha : float [1/rad]
        Normalised cornering stiffness of the Burckhardt tyre.
    aligning : bool
        The truth-only aligning moment Mz_i = -arm Fy_i on/off.
    brake_tau : float [s]
        Time constant of the hydraulic brake actuator; 0: off (the wheel gets the command).
    brake_up, brake_down : float [N m/s]
        Largest build-up and dump rates of the brake torque, > 0.

    Returns
    -------
    PlantParams
        The packed arrays, contiguous float64.

    Raises
    ------
    ValueError
        For a negative brake_tau or non-positive brake rates, or a 'brush' tyre without its
        table in surf (programming errors).
    """
    if not (brake_tau >= 0.0 and brake_up > 0.0 and brake_down > 0.0):
        raise ValueError("brake_tau must be >= 0 s and the brake rates > 0 N m/s")
    if tyre_model == "brush" and np.shape(surf)[1] < S_BRUSH + BR_NODES + 10:
        raise ValueError("the brush tyre needs its table in the surface rows "
                         "(tyre/brush.py brush_table, from column S_BRUSH)")
    pv = np.zeros(N_PARAM)
    pv[P_M], pv[P_IZ], pv[P_LF], pv[P_LR] = vehicle.m, vehicle.iz, vehicle.lf, vehicle.lr
    pv[P_TF], pv[P_TR], pv[P_H], pv[P_RW], pv[P_JW] = (vehicle.tf, vehicle.tr, vehicle.h,
                                                       vehicle.rw, vehicle.jw)
    pv[P_FROLL], pv[P_CDA], pv[P_RHO] = vehicle.f_roll, vehicle.cda, vehicle.rho_air
    pv[P_CHI], pv[P_ARM] = vehicle.chi_front, vehicle.mz_arm if aligning else 0.0
    pv[P_G], pv[P_TAU_LOAD], pv[P_RELAX] = G, tau_load, 1.0 if relaxation else 0.0
    pv[P_TYRE_MODEL] = TYRE_MODELS[tyre_model]
    pv[P_CALPHA] = c_alpha
    pv[P_V_MF] = 2.0 * float(tyre_p[_mf_ix.VXLOW])
    pv[P_TAU_BRAKE], pv[P_BRAKE_UP], pv[P_BRAKE_DOWN] = brake_tau, brake_up, brake_down
    tyre_p = np.ascontiguousarray(tyre_p, dtype=float)
    pv[P_TAN_LO], pv[P_TAN_HI] = _mf4.tan_limits(tyre_p)
    pv[P_MF_BENCH] = 1.0 if _mf4.bench_case(tyre_p) else 0.0
    surf = np.ascontiguousarray(surf, dtype=float)
    pv[P_KX_MAX] = _slip_stiffness_per_load(tyre_p, surf, tyre_model)
    return PlantParams(pv, np.ascontiguousarray(tyre_p, dtype=float),
                       np.ascontiguousarray(surf, dtype=float))


def _slip_stiffness_per_load(tyre_p, surf, tyre_model) -> float:
    """Upper estimate [-] of the longitudinal slip stiffness per unit load, dFx/dkappa / Fz.

    Sets the sub-stepping of the integrator at crawl (bench/integrate.py ``_crawl_substeps``):
    below V_BLEND the wheel-spin mode's rate is about w R^2 (dFx/dkappa) / (J v_g).
    Burckhardt: the slope c1 c2 of mu(lambda) at lambda = 0 (largest over the surfaces). MF:
    central difference (kappa = +-1e-4) of the library's Fx at 0.25..2.5 FNOMIN on the
    surfaces' largest friction scale, the largest value, times 1.2 (margin for the slope's
    growth off kappa = 0 and for loads outside the sampled range).
    """
    if TYRE_MODELS[tyre_model] == TYRE_BURCKHARDT:
        return float(np.max(surf[:, S_C1] * surf[:, S_C2]))
    key = (np.asarray(tyre_p).tobytes(), float(np.max(surf[:, S_MU])))
    value = _KX_MAX.get(key)             # one read: another thread may clear the memo
    if value is None:
        value = _mf_slip_stiffness_per_load(tyre_p, key[1])
        if len(_KX_MAX) > 64:
            _KX_MAX.clear()
        _KX_MAX[key] = value
    return value


_KX_MAX: dict = {}
"""Memo of the MF slip stiffness estimate per (tyre coefficients, largest friction scale)."""


def _mf_slip_stiffness_per_load(tyre_p, mu) -> float:
    fz0 = float(tyre_p[_mf_ix.FNOMIN])
    v = max(10.0, 2.0 * float(tyre_p[_mf_ix.VXLOW]))
    best = 0.0
    for f in np.linspace(0.25, 2.5, 10) * fz0:
        fp = mf_fx_fy(tyre_p, f, 1e-4, 0.0, 0.0, v, mu)[0]
        fm = mf_fx_fy(tyre_p, f, -1e-4, 0.0, 0.0, v, mu)[0]
        best = max(best, abs(fp - fm) / 2e-4 / f)
    return 1.2 * best


def plant(t: float, x: np.ndarray, u: np.ndarray, p: PlantParams,
          wheel_surf: np.ndarray | None = None) -> np.ndarray:
    """dx/dt of the 7-DOF plant, ISO 8855, SI.

    Parameters
    ----------
    t : float [s]
        Time (the plant is time-invariant; kept for the ``f(t, x, u, p)`` shape).
    x : numpy.ndarray, shape (N_STATE,)
        State (layout: the state indices VX ... TB), SI.
    u : numpy.ndarray, shape (N_INPUT,)
        Input: delta [rad] (positive left), drive torque x4 [N m] (positive forward), brake
        torque command x4 [N m] (>= 0; the wheel gets the actuator state x[TB:TB+4] unless
        the actuator is off).
    p : PlantParams
        The packed parameters.
    wheel_surf : numpy.ndarray of int, shape (4,), or None
        Surface row of each wheel; None: row 0 for all four.

    Returns
    -------
    numpy.ndarray, shape (N_STATE,)
        dx/dt, SI per second.
    """
    dx, _ = plant_outputs(t, x, u, p, wheel_surf)
    return dx


def plant_outputs(t, x, u, p: PlantParams, wheel_surf=None):
    """dx/dt and the outputs of the plant.

    Parameters
    ----------
    t : float [s]
        Time.
    x : numpy.ndarray, shape (N_STATE,)
        State, SI.
    u : numpy.ndarray, shape (N_INPUT,)
        Input (see :func:`plant`).
    p : PlantParams
        The packed parameters.
    wheel_surf : numpy.ndarray of int, shape (4,), or None
        Surface row of each wheel; None: row 0.

    Returns
    -------
    dx : numpy.ndarray, shape (N_STATE,)
        dx/dt.
    outputs : numpy.ndarray, shape (N_OUT,)
        ax, ay [m/s^2] (O_AX, O_AY), then per wheel Fx, Fy, Fz [N] and the kinematic kappa
        [-], alpha [rad] (O_FX ... O_ALPHA).

    Raises
    ------
    ValueError
        For x or u of the wrong shape (a programming error).
    """
    x = np.ascontiguousarray(x, dtype=float)
    u = np.ascontiguousarray(u, dtype=float)
    if x.shape != (N_STATE,) or u.shape != (N_INPUT,):
        raise ValueError(f"x must have shape ({N_STATE},), u ({N_INPUT},)")
    ws = np.zeros(4, dtype=np.int64) if wheel_surf is None else np.asarray(wheel_surf, np.int64)
    dx = np.zeros(N_STATE)
    out = np.zeros(N_BUF)
    _rhs_full(float(t), x, u, p.pv, p.tp, p.surf, ws, dx, out)
    return dx, out[:N_OUT].copy()


def initial_state(vehicle, speed: float, relaxation_state: bool = True) -> np.ndarray:
    """The state of a car rolling straight ahead with free-rolling wheels.

    Parameters
    ----------
    vehicle : VehicleParams
        The vehicle (its rolling radius).
    speed : float [m/s]
        Forward speed.
    relaxation_state : bool
        Unused (the relaxed slips start at 0 either way); kept for callers.

    Returns
    -------
    numpy.ndarray, shape (N_STATE,)
        The state.
    """
    x0 = np.zeros(N_STATE)
    x0[VX] = speed
    x0[OMEGA:OMEGA + 4] = speed / vehicle.rw
    return x0
