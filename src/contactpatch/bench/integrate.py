"""Fixed-step RK4 integration of the plant with the controllers in the same njit loop.

Per step k (t = k h): the controllers read the state x_k and set u_k (steer, drive and brake
torques), held constant over the step (zero-order hold); the four RK4 stages evaluate the plant
with the road map looked up from each stage's own ground position. Every ``n_sub``-th step is
recorded. ``u`` is also returned on the integration grid so that an oracle can replay it.

The four stages go through one call site of the plant (``_rhs_road`` is inlined there once),
the driver tables are read with a cursor (``_interp_cursor``, equal to ``np.interp``), and
nothing in the step makes an array view; the stages combine as the classic RK4 (k1 + 2 k2 +
2 k3 + k4, summed in that order). Why, and what it costs: docs/notes/bench_integrate.md.
bench/batch.py runs a list of cases on threads (the kernel releases the GIL).

Crawl: below V_BLEND the wheel-spin mode is stiff (about 5e3 /s for the sedan at rest, beyond
RK4's stability at 1 ms); a step whose state is there is split into equal RK4 sub-steps with u
held (``_crawl_substeps``). Above crawl a cheap bound (``_crawl_bound``) keeps one step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contactpatch._jit import formula, kernel
from contactpatch.bench import hydraulics as hy
from contactpatch.bench._borrow import borrowed, keep_alive
from contactpatch.bench.controllers import (
    ABS_SLIP_CONTROL,
    ABS_THRESHOLD,
    C_ABS_DV,
    C_ABS_KLAM,
    C_ABS_KLAM_R,
    C_ABS_LAM_MIN,
    C_ABS_MODE,
    C_BRAKE_FRONT,
    C_DRIVE_FRONT,
    C_DRIVE_MAX,
    C_PATH_ON,
    C_SLIP_TARGET,
    C_TCS_SLIP,
    C_VDC_ON,
    N_TSTATE,
    T_OFF,
    _abs_axles,
    _abs_step,
    _pure_pursuit,
    _slip_channel,
    _speed_control,
    _tcs_cap,
    _threshold_channel,
    _vdc,
)
from contactpatch.bench.road import _wheel_surfaces
from contactpatch.conventions import V_MIN_SLIP
from contactpatch.vehicle.loads import _wheel_loads_at
from contactpatch.vehicle.model import (
    AXL,
    AYL,
    N_BUF,
    N_INPUT,
    N_OUT,
    N_STATE,
    O_FZ,
    OMEGA,
    P_CDA,
    P_CHI,
    P_FROLL,
    P_G,
    P_H,
    P_JW,
    P_KX_MAX,
    P_LF,
    P_LR,
    P_M,
    P_RELAX,
    P_RHO,
    P_RW,
    P_TAU_BRAKE,
    P_TF,
    P_TR,
    PSI,
    S_LAMSTAR,
    S_MUSTAR,
    TB,
    U_BRAKE,
    U_DELTA,
    U_DRIVE,
    V_BLEND,
    VX,
    VY,
    X,
    Y,
    _rhs_full,
    _steer_cache,
    _wheel_geometry,
)
from contactpatch.vehicle.model import (
    R as R_IDX,
)


@kernel
def _wheel_xy(pv):
    wx = np.empty(4)
    wy = np.empty(4)
    for i in range(4):
        wx[i], wy[i] = _wheel_geometry(pv, i)
    return wx, wy


@formula
def _interp_cursor(x, xp, fp, cur, ic):
    """np.interp(x, xp, fp) for increasing xp, with the bracket search started at the cursor
    ``cur[ic]`` (updated in place): the driver tables are read at increasing times, so the
    search is one comparison per step instead of a bisection. Same formula as NumPy's (the
    same value, bit for bit; tested), any x (the cursor walks both ways)."""
    n = xp.size
    if n == 1 or x <= xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    j = min(max(cur[ic], 0), n - 2)
    while j > 0 and x < xp[j]:
        j -= 1
    while j < n - 2 and x >= xp[j + 1]:
        j += 1
    cur[ic] = j
    if x == xp[j]:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    res = slope * (x - xp[j]) + fp[j]
    if np.isnan(res):
        res = slope * (x - xp[j + 1]) + fp[j + 1]
        if np.isnan(res) and fp[j] == fp[j + 1]:
            res = fp[j]
    return res


@formula
def _rhs_road(t, x, u, pv, tp, surf, road_info, patches, split_y, wx, wy, ws, dx, out,
              outputs=True):
    """Plant right-hand side with the wheels' surfaces looked up from the state's pose."""
    _wheel_surfaces(road_info, patches, split_y, x[X], x[Y], x[PSI], wx, wy, ws)
    _rhs_full(t, x, u, pv, tp, surf, ws, dx, out, outputs)


@formula
def _driving_slip_excess(ctrl, x, pv, surf, ws, wx, wy, cd, sd):
    """Largest (omega R - v_wx)/max(v_wx, 1) - C_TCS_SLIP lambda* over the driven wheels [-];
    cd, sd: cos, sin of the front steer angle."""
    df = ctrl[C_DRIVE_FRONT]
    worst = -1.0
    for i in range(4):
        if (i < 2 and df <= 0.0) or (i >= 2 and df >= 1.0):
            continue
        c, s = (cd, sd) if i < 2 else (1.0, 0.0)
        vwx = c * (x[VX] - x[R_IDX] * wy[i]) + s * (x[VY] + x[R_IDX] * wx[i])
        slip = (x[OMEGA + i] * pv[P_RW] - vwx) / max(vwx, 1.0)
        worst = max(worst, slip - ctrl[C_TCS_SLIP] * surf[ws[i], S_LAMSTAR])
    return worst


@formula
def _brake_requests(ctrl, x, pv, surf, ws, delta, demand, req):
    """req [N m]: the pedal's brake torques (demand [m/s^2], split front/rear), then VDC's."""
    m, g, rw = pv[P_M], pv[P_G], pv[P_RW]
    t_brake = m * demand * rw
    bf = ctrl[C_BRAKE_FRONT]
    req[0] = req[1] = 0.5 * bf * t_brake
    req[2] = req[3] = 0.5 * (1.0 - bf) * t_brake
    mu_mean = 0.0
    for i in range(4):
        mu_mean += 0.25 * surf[ws[i], S_MUSTAR]
    _vdc(ctrl, x[R_IDX], x[VX], delta, pv[P_LF] + pv[P_LR], mu_mean, g, req)


@formula
def _wheel_slip(x, i, cd, sd, wx, wy, rw):
    """(wheel-frame speed of wheel i's centre [m/s], its braking slip [-], positive braking);
    cd, sd: cos, sin of the front steer angle."""
    c, s = (cd, sd) if i < 2 else (1.0, 0.0)
    vwx = c * (x[VX] - x[R_IDX] * wy[i]) + s * (x[VY] + x[R_IDX] * wx[i])
    wr = x[OMEGA + i] * rw
    return vwx, (vwx - wr) / max(max(vwx, wr), 1.0)


@formula
def _wheel_accel(x, omega_prev, i, h, rw, have_prev):
    """Circumferential acceleration of wheel i over the last control step [m/s^2]."""
    return (x[OMEGA + i] - omega_prev[i]) / h * rw if have_prev else 0.0


@formula
def _brakes(ctrl, x, u, pv, surf, ws, wx, wy, demand, cd, sd, t, h, have_prev, req, omega_prev,
            phase, cap, t_act, active, t_first):
    """Brake torques u[U_BRAKE:] from the pedal demand [m/s^2], VDC, then ABS per wheel;
    cd, sd: cos, sin of the front steer angle u[U_DELTA]."""
    if demand <= 0.0 and ctrl[C_VDC_ON] < 0.5 and (active[0] | active[1] | active[2]
                                                   | active[3]) == 0:
        # nothing brakes: the same result as the full block (ABS passes t_req = 0 through)
        for i in range(4):
            u[U_BRAKE + i] = 0.0
            omega_prev[i] = x[OMEGA + i]
        return
    rw = pv[P_RW]
    delta = u[U_DELTA]
    _brake_requests(ctrl, x, pv, surf, ws, delta, demand, req)
    for i in range(4):
        vwx, lam = _wheel_slip(x, i, cd, sd, wx, wy, rw)
        a_wheel = _wheel_accel(x, omega_prev, i, h, rw, have_prev)
        t_wheel = x[TB + i] if pv[P_TAU_BRAKE] > 0.0 else -1.0
        u[U_BRAKE + i] = _abs_step(ctrl, i, req[i], lam, surf[ws[i], S_LAMSTAR], a_wheel,
                                   vwx, h, phase, cap, t_act, active, t_wheel)
        omega_prev[i] = x[OMEGA + i]
    _abs_axles(ctrl, u, U_BRAKE, active, t, t_first)


@kernel
def _brakes_hydraulic(ctrl, x, u, pv, surf, ws, wx, wy, demand, h, have_prev, req, omega_prev,
                      hyd, tst, active, p_mc, inlet, outlet):
    """Brake torques u[U_BRAKE:] through the hydraulic modulator (bench/hydraulics.py) under
    the threshold ABS or the slip controller (C_ABS_MODE; bench/controllers.py, docs/abs.md).

    The pedal demand [m/s^2] (+ VDC) sets each wheel's master pressure; the ABS channels FL,
    FR and the rear axle (select-low: the larger slip and the lower wheel acceleration of the
    two rear wheels, one valve command for both) switch the valves; the wheel gets K_T times
    its line pressure at the start of the step (the valves act over the step: one control
    step of switching delay). Reference speed: the true wheel-centre speed; reference
    deceleration (for the slip threshold): the plant's lagged body deceleration.
    """
    g, rw = pv[P_G], pv[P_RW]
    delta = u[U_DELTA]
    _brake_requests(ctrl, x, pv, surf, ws, delta, max(demand, 0.0), req)
    cd, sd = math.cos(delta), math.sin(delta)
    v0, l0 = _wheel_slip(x, 0, cd, sd, wx, wy, rw)
    v1, l1 = _wheel_slip(x, 1, cd, sd, wx, wy, rw)
    v2, l2 = _wheel_slip(x, 2, cd, sd, wx, wy, rw)
    v3, l3 = _wheel_slip(x, 3, cd, sd, wx, wy, rw)
    lam, vw = (l0, l1, l2, l3), (v0, v1, v2, v3)
    aw = (_wheel_accel(x, omega_prev, 0, h, rw, have_prev),
          _wheel_accel(x, omega_prev, 1, h, rw, have_prev),
          _wheel_accel(x, omega_prev, 2, h, rw, have_prev),
          _wheel_accel(x, omega_prev, 3, h, rw, have_prev))
    for i in range(4):
        omega_prev[i] = x[OMEGA + i]
        p_mc[i] = req[i] / hy.K_T
        u[U_BRAKE + i] = hy.K_T * hyd[i]
    mode = int(ctrl[C_ABS_MODE])
    a_ref = max(-x[AXL], 0.0)
    lam1_f = max(ctrl[C_ABS_LAM_MIN], ctrl[C_ABS_KLAM] * a_ref / g)
    lam1_r = max(ctrl[C_ABS_LAM_MIN], ctrl[C_ABS_KLAM_R] * a_ref / g)
    pump = 0
    for ch in range(3):
        if ch < 2:
            l_c, a_c, v_c, pm, pw = lam[ch], aw[ch], vw[ch], p_mc[ch], hyd[ch]
            tgt_w = ch
        else:
            l_c, a_c = max(lam[2], lam[3]), min(aw[2], aw[3])
            v_c, pm, pw = min(vw[2], vw[3]), min(p_mc[2], p_mc[3]), max(hyd[2], hyd[3])
            tgt_w = 2 if surf[ws[2], S_LAMSTAR] <= surf[ws[3], S_LAMSTAR] else 3
        if mode == ABS_SLIP_CONTROL:
            target = ctrl[C_SLIP_TARGET]
            if target <= 0.0:
                target = surf[ws[tgt_w], S_LAMSTAR]
            vin, vout = _slip_channel(ctrl, tst, ch, l_c, target, a_c, v_c, pm, pw, h)
        else:
            lam1 = (lam1_f if ch < 2 else lam1_r) + ctrl[C_ABS_DV] / max(v_c, 1.0)
            vin, vout = _threshold_channel(ctrl, tst, ch, l_c, lam1, a_c, v_c, pm, pw, h)
        on = 0 if int(tst[ch]) == T_OFF else 1
        pump = max(pump, on)
        for i in range(4):
            if (ch < 2 and i == ch) or (ch == 2 and i >= 2):
                inlet[i] = vin
                outlet[i] = vout
                active[i] = on
    hy.modulator_step(hyd, p_mc, inlet, outlet, pump, h)


CRAWL_H_RATE = 1.0
"""Largest h_inner |lambda| of the wheel-spin mode at crawl (RK4's real-axis limit is 2.79)."""
CRAWL_MAX_SUB = 64
"""Most sub-steps per step at crawl."""


@formula
def _crawl_bound(x, delta, relax, ymax, xmax):
    """True if no wheel can be in the stiff low-speed region (cheap bound, see below)."""
    r = x[R_IDX]
    ad = abs(delta)
    low = (1.0 - 0.5 * ad * ad) * (abs(x[VX]) - abs(r) * ymax) - ad * (abs(x[VY]) + abs(r) * xmax)
    return relax and low > V_BLEND


@kernel
def _crawl_substeps(x, delta, pv, wx, wy, h, scratch):
    """Number of equal RK4 sub-steps for this step [-]: 1 unless a wheel is in the stiff
    low-speed region.

    Below V_BLEND the tyre's slip blends (weight w = 1 - |v_wx|/V_BLEND) into the kinematic
    slip (omega R - v_wx)/v_g, v_g = max(|v_wx|, V_MIN_SLIP), so the wheel-spin mode has the
    rate lambda_i = w R^2 K Fz_i / (J v_g) with K = dFx/dkappa per load (P_KX_MAX, an upper
    estimate): about 5e3 /s for the sedan at rest, beyond RK4's stability at h = 1 ms. The
    step is split so that (h / n) max lambda_i <= CRAWL_H_RATE. Without relaxation the slip is
    kinematic at every speed (w = 1). Loads from the lagged accelerations (scratch's O_FZ).
    The caller skips this above crawl with ``_crawl_bound``: |v_wx| >= cos(delta) |v_bx| -
    |sin delta| |v_by| >= (1 - delta^2/2)(|vx| - |r| y_max) - |delta| (|vy| + |r| x_max).
    """
    relax = pv[P_RELAX] > 0.5
    r = x[R_IDX]
    _wheel_loads_at(x[AXL], x[AYL], pv[P_M], pv[P_LF], pv[P_LR], pv[P_TF], pv[P_TR], pv[P_H],
                    pv[P_CHI], pv[P_G], scratch, O_FZ)
    cd, sd = math.cos(delta), math.sin(delta)
    rw = pv[P_RW]
    lam = 0.0
    for i in range(4):
        c, s = (cd, sd) if i < 2 else (1.0, 0.0)
        vwx = c * (x[VX] - r * wy[i]) + s * (x[VY] + r * wx[i])
        w = max(0.0, 1.0 - abs(vwx) / V_BLEND) if relax else 1.0
        vg = max(abs(vwx), V_MIN_SLIP)
        lam = max(lam, w * rw * rw * pv[P_KX_MAX] * scratch[O_FZ + i] / (pv[P_JW] * vg))
    n = int(math.ceil(h * lam / CRAWL_H_RATE - 1e-12))
    return min(max(n, 1), CRAWL_MAX_SUB)


@kernel(nogil=True)
def _run(x0, n_steps, n_sub, h, pv, tp, surf, road_info, patches, split_y, ctrl,
         steer_t, steer_v, brake_t, brake_v, speed_t, speed_v, path_x, path_y):
    """Integrate n_steps of length h [s]; record every n_sub-th step.

    Tables (t, value) are interpolated linearly: steer [rad], braking demand [m/s^2, >= 0, the
    deceleration the pedal would give without wheel lock], target speed [m/s; < 0 = coast].
    Returns recorded (x, u, outputs, abs_active, wheel surface), and on the integration grid
    (the state at the start of each step): u (empty when n_sub = 1: then it is the recorded
    u, and run() returns that), the wheel angles theta [rad] and spins omega
    [rad/s]. theta is integrated with the same RK4 stages as the state (theta' = omega, the
    stages' own omega), i.e. exactly as if it were four more states; it does not feed back, so
    the other states are bit for bit those of a run without it.
    """
    n_rec = (n_steps + n_sub - 1) // n_sub
    rec_x = np.empty((n_rec, N_STATE))
    rec_u = np.empty((n_rec, N_INPUT))
    rec_o = np.empty((n_rec, N_OUT))
    rec_abs = np.zeros((n_rec, 4))
    rec_ws = np.zeros((n_rec, 4), dtype=np.int64)
    # with one step per record the inputs on the grid are the recorded ones (run() shares them)
    u_grid = np.empty((n_steps if n_sub > 1 else 0, N_INPUT))
    theta_grid = np.empty((n_steps, 4))
    omega_grid = np.empty((n_steps, 4))
    theta = np.zeros(4)
    acc_th = np.zeros(4)
    x = x0.copy()
    xs = np.empty(N_STATE)
    dk = np.empty(N_STATE)
    acc = np.empty(N_STATE)
    out = np.zeros(N_BUF)
    scratch = np.zeros(N_BUF)
    u = np.zeros(N_INPUT)
    ws = np.zeros(4, dtype=np.int64)
    wx, wy = _wheel_xy(pv)
    wheelbase = pv[P_LF] + pv[P_LR]
    m, g, rw = pv[P_M], pv[P_G], pv[P_RW]
    phase = np.zeros(4, dtype=np.int64)
    cap = np.zeros(4)
    t_act = np.zeros(4)
    active = np.zeros(4, dtype=np.int64)
    omega_prev = x0[OMEGA:OMEGA + 4].copy()
    integ = 0.0
    tcs = ctrl[C_DRIVE_MAX]
    t_drive = 0.0
    req = np.zeros(4)
    t_first = np.array([-1.0])
    hydraulic = ctrl[C_ABS_MODE] == ABS_THRESHOLD or ctrl[C_ABS_MODE] == ABS_SLIP_CONTROL
    hyd = np.zeros(hy.N_HYD)
    tst = np.zeros(3 * N_TSTATE)
    p_mc = np.zeros(4)
    inlet = np.ones(4, dtype=np.int64)
    outlet = np.zeros(4, dtype=np.int64)
    cursors = np.zeros(3, dtype=np.int64)      # steer, speed, brake tables
    relax = pv[P_RELAX] > 0.5
    ymax = 0.5 * max(pv[P_TF], pv[P_TR])
    xmax = max(pv[P_LF], pv[P_LR])
    # the step uses borrowed views (no reference counting, bench/_borrow.py): the arguments
    # are held by the caller, the kernel's own arrays by ``owners`` up to keep_alive below
    owners = (x, xs, dk, acc, out, scratch, u, ws, wx, wy, phase, cap, t_act, active,
              omega_prev, req, t_first, hyd, tst, p_mc, inlet, outlet, cursors, theta, acc_th)
    x, xs, dk, acc = borrowed(x), borrowed(xs), borrowed(dk), borrowed(acc)
    out, scratch, u, ws = borrowed(out), borrowed(scratch), borrowed(u), borrowed(ws)
    wx, wy, phase, cap = borrowed(wx), borrowed(wy), borrowed(phase), borrowed(cap)
    t_act, active, omega_prev = borrowed(t_act), borrowed(active), borrowed(omega_prev)
    req, t_first, hyd, tst = borrowed(req), borrowed(t_first), borrowed(hyd), borrowed(tst)
    p_mc, inlet, outlet = borrowed(p_mc), borrowed(inlet), borrowed(outlet)
    cursors, theta, acc_th = borrowed(cursors), borrowed(theta), borrowed(acc_th)
    pv, tp, surf, ctrl = borrowed(pv), borrowed(tp), borrowed(surf), borrowed(ctrl)
    road_info, patches = borrowed(road_info), borrowed(patches)
    steer_t, steer_v = borrowed(steer_t), borrowed(steer_v)
    brake_t, brake_v = borrowed(brake_t), borrowed(brake_v)
    speed_t, speed_v = borrowed(speed_t), borrowed(speed_v)
    path_x, path_y = borrowed(path_x), borrowed(path_y)
    for k in range(n_steps):
        t = k * h
        _wheel_surfaces(road_info, patches, split_y, x[X], x[Y], x[PSI], wx, wy, ws)
        # --- driver: steer
        if ctrl[C_PATH_ON] > 0.5:
            delta = _pure_pursuit(ctrl, path_x, path_y, x[X], x[Y], x[PSI], x[VX], wheelbase)
        else:
            delta = _interp_cursor(t, steer_t, steer_v, cursors, 0)
        u[U_DELTA] = delta
        # cos, sin of the steer once per step: the controllers' and the plant's (its cache of
        # them in out and scratch, filled here as the plant would on a miss: the same values)
        cd, sd = math.cos(delta), math.sin(delta)
        _steer_cache(out, delta, cd, sd)
        _steer_cache(scratch, delta, cd, sd)
        # --- traction control, speed controller -> drive torque, open differentials
        df = ctrl[C_DRIVE_FRONT]
        tcs = _tcs_cap(ctrl, tcs, _driving_slip_excess(ctrl, x, pv, surf, ws, wx, wy, cd, sd),
                       t_drive, h)
        v_target = _interp_cursor(t, speed_t, speed_v, cursors, 1)
        t_drive, integ = _speed_control(ctrl, v_target, x[VX], integ, h, m, g, pv[P_FROLL], rw,
                                        pv[P_RHO], pv[P_CDA], tcs)
        u[U_DRIVE + 0] = u[U_DRIVE + 1] = 0.5 * df * t_drive
        u[U_DRIVE + 2] = u[U_DRIVE + 3] = 0.5 * (1.0 - df) * t_drive
        # --- brake pedal (+ VDC), then ABS per wheel
        demand = _interp_cursor(t, brake_t, brake_v, cursors, 2)
        if hydraulic:
            _brakes_hydraulic(ctrl, x, u, pv, surf, ws, wx, wy, demand, h, k > 0, req,
                              omega_prev, hyd, tst, active, p_mc, inlet, outlet)
        else:
            _brakes(ctrl, x, u, pv, surf, ws, wx, wy, demand, cd, sd, t, h, k > 0, req,
                    omega_prev, phase, cap, t_act, active, t_first)
        if n_sub > 1:
            for q in range(N_INPUT):
                u_grid[k, q] = u[q]
        for i in range(4):
            theta_grid[k, i] = theta[i]
            omega_grid[k, i] = x[OMEGA + i]
        # --- RK4: four stages through one call site (the plant is inlined once); stage 1
        # evaluates the outputs into ``out``, stages 2-4 use ``scratch``. At crawl the step is
        # split into n_in equal sub-steps with u held (_crawl_substeps); n_in = 1 elsewhere,
        # where hh = h and ts0 = t exactly (the same arithmetic as a plain RK4 step)
        n_in = 1
        if not _crawl_bound(x, u[U_DELTA], relax, ymax, xmax):
            n_in = _crawl_substeps(x, u[U_DELTA], pv, wx, wy, h, scratch)
        hh = h if n_in == 1 else h / n_in
        for sub in range(n_in):
            ts0 = t + sub * hh
            for q in range(N_STATE):
                acc[q] = 0.0
            for i in range(4):
                acc_th[i] = 0.0
            for st in range(4):
                if st == 0:
                    ts = ts0
                    for q in range(N_STATE):
                        xs[q] = x[q]
                elif st < 3:
                    ts = ts0 + 0.5 * hh
                    for q in range(N_STATE):
                        xs[q] = x[q] + 0.5 * hh * dk[q]
                else:
                    ts = ts0 + hh
                    for q in range(N_STATE):
                        xs[q] = x[q] + hh * dk[q]
                first = st == 0 and sub == 0
                buf = out if first else scratch
                _rhs_road(ts, xs, u, pv, tp, surf, road_info, patches, split_y, wx, wy, ws, dk,
                          buf, first)
                w = 1.0 if (st == 0 or st == 3) else 2.0
                for q in range(N_STATE):
                    acc[q] += w * dk[q]
                for i in range(4):
                    acc_th[i] += w * xs[OMEGA + i]
                if first and k % n_sub == 0:
                    j = k // n_sub
                    for q in range(N_STATE):
                        rec_x[j, q] = x[q]
                    for q in range(N_INPUT):
                        rec_u[j, q] = u[q]
                    for q in range(N_OUT):
                        rec_o[j, q] = out[q]
                    for i in range(4):
                        rec_abs[j, i] = active[i]
                        rec_ws[j, i] = ws[i]
            for q in range(N_STATE):
                x[q] += hh / 6.0 * acc[q]
            for i in range(4):
                theta[i] += hh / 6.0 * acc_th[i]
    keep_alive(owners)
    return rec_x, rec_u, rec_o, rec_abs, rec_ws, u_grid, theta_grid, omega_grid


@dataclass(frozen=True)
class RunArrays:
    """Raw output of one integration (see vehicle/model.py for the layouts).

    Attributes
    ----------
    t : numpy.ndarray, shape (n,) [s]
        Recording times.
    x : numpy.ndarray, shape (n, N_STATE)
        Recorded states, SI.
    u : numpy.ndarray, shape (n, N_INPUT)
        Recorded inputs, SI.
    out : numpy.ndarray, shape (n, N_OUT)
        Recorded plant outputs (O_* layout).
    abs_active : numpy.ndarray, shape (n, 4)
        1 where the ABS controls the wheel.
    wheel_surface : numpy.ndarray of int, shape (n, 4)
        Surface row under each wheel.
    u_grid : numpy.ndarray, shape (n_steps, N_INPUT)
        Inputs on the integration grid (for an oracle that replays them).
    theta_grid : numpy.ndarray, shape (n_steps, 4) [rad]
        Wheel angles on the integration grid (0 at t = 0, positive rolling forward), RK4 of
        theta' = omega with the state's stages (bench/wheel_speed.py reads the tooth edges).
    omega_grid : numpy.ndarray, shape (n_steps, 4) [rad/s]
        Wheel spins on the integration grid.
    h : float [s]
        Integration step.
    n_sub : int
        Integration steps per recorded sample.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    out: np.ndarray
    abs_active: np.ndarray
    wheel_surface: np.ndarray
    u_grid: np.ndarray
    h: float
    n_sub: int
    theta_grid: np.ndarray = None
    omega_grid: np.ndarray = None


def run(x0, duration, rate_hz, plant_params, road, ctrl, tables, max_step=1e-3) -> RunArrays:
    """Integrate the plant with the controllers in the loop.

    The integration step is 1/rate_hz divided into the fewest equal sub-steps that keep it at or
    below ``max_step``.

    Parameters
    ----------
    x0 : numpy.ndarray, shape (N_STATE,)
        Initial state, SI (vehicle/model.py).
    duration : float [s]
        Simulated time.
    rate_hz : float [Hz]
        Recording rate.
    plant_params : PlantParams
        The packed plant (``vehicle.model.pack_params``).
    road : Road
        The road map (bench/road.py).
    ctrl : numpy.ndarray
        Controller parameters (bench/controllers.py, C_* indices).
    tables : dict of str to numpy.ndarray
        (t, value) arrays 'steer' [rad], 'brake' [m/s^2], 'speed' [m/s] and the path
        'path_x', 'path_y' [m].
    max_step : float [s]
        Largest integration step.

    Returns
    -------
    RunArrays
        The recorded states, inputs and outputs.
    """
    n_sub = max(1, int(math.ceil((1.0 / rate_hz) / max_step - 1e-9)))
    h = 1.0 / (rate_hz * n_sub)
    n_rec = int(round(duration * rate_hz)) + 1
    n_steps = n_rec * n_sub - (n_sub - 1)
    info, patches = road.arrays()
    res = _run(np.asarray(x0, float), n_steps, n_sub, h, plant_params.pv, plant_params.tp,
               plant_params.surf, info, patches, float(road.split_y), ctrl,
               *tables["steer"], *tables["brake"], *tables["speed"],
               tables["path_x"], tables["path_y"])
    rec_x, rec_u, rec_o, rec_abs, rec_ws, u_grid, theta_grid, omega_grid = res
    if n_sub == 1:
        u_grid = rec_u          # the same rows (the kernel writes them once)
    t = np.arange(rec_x.shape[0]) / rate_hz
    return RunArrays(t, rec_x, rec_u, rec_o, rec_abs, rec_ws, u_grid, h, n_sub, theta_grid,
                     omega_grid)

