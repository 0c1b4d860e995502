"""Tyre-force estimator of Khaknejad et al. (2012): VEF-RLS on the 7-DOF equations.

Unknowns [K eq 28, METHODS.md §C]: ``a = [Fx_fl, Fx_fr, Fx_rl, Fx_rr, Fy_f, Fy_r]`` [N], the
longitudinal forces in each wheel's frame (ISO-W, positive traction) and the axle sums of the
lateral forces in the wheel frames (positive to the left); optionally a 7th unknown F_res [N]
(aero drag, grade, model error; positive retarding) with regressor column ``[-1/m, 0, ...]``.

Outputs y from sensor channels only (contract columns, SI, ISO 8855):

* ``a_x``, ``a_y`` [m/s^2] (accelerometer), ``r_dot`` [rad/s^2] (derivative of the yaw rate from
  the state-variable filter, :mod:`contactpatch.estimators.svf`);
* wheel rows [K eq 2-3]: ``y_w,i = (T_i - T_b,i sgn(w_i) - T_roll,i)/J - w_dot_i = (R_w/J) Fx_i``
  with ``T_roll = f_r Fz_i R_w`` and ``Fz_i`` from the quasi-static load transfer (METHODS.md §A)
  computed with the estimator's parameters and the measured (filtered) a_x, a_y.

The 7 x 6 regressor W(delta) is :func:`regressor`. The update is :mod:`contactpatch.estimators.rls`
(bounded-gain variable exponential forgetting by default).

**P(0) and the 7th unknown.** The seed prints a 7 x 7 P(0) = 1000 diag(5, 5, 5, 5, 5e4, 5e4, 1e4)
but W has six columns. Default: the six published entries and six unknowns; ``fres=True`` adds
F_res with the seventh published entry (1e7). Decided with numbers on the bench (clean runs,
e_max % Fx / axle Fy, 6 vs 7 unknowns; re-measured in session 2 on the current bench):
step-steer 0.66/2.42 vs 0.67/2.48, brake-lane-change 2.37/1.97 vs 2.78/2.26, mu-split
2.51/2.48 vs 3.19/2.60. With F_res the a_x row is absorbed, so
the drag no longer leaks into Fy_f through the ``-sin(delta)/m`` entry, but Fx is fixed by the
much heavier wheel rows anyway, and the 1e7 entry raises ||P||_F, lowering the forgetting rate
(more lag). F_res is worth it only where an unmodelled longitudinal force is large (grade).

**Standard deviations** (``_sd`` columns). With exponential weighting at rate lambda and row
noise variances sigma_r^2, ``cov(a_hat) ~= dt/(2 lambda) P (sum_r sigma_r^2 w_r^T w_r) P``
(sandwich form: P^-1 = sum mu^j dt W^T W, the noise enters with weights mu^2j dt^2). sigma_r^2 is
an exponentially weighted mean (time constant ``sd_tau``) of each row's squared a-priori residual,
times the AR(1) factor (1 + rho)/(1 - rho) of its lag-1 autocorrelation rho (clipped to 0.99): the
residuals of filtered sensors are coloured, and without it the sd came out 5-10 times below the
bench's actual errors. It contains tracking lag and model error only as far as they show in the
residuals: an approximate 1-sigma, not a guarantee (calibration numbers in the report).
**The _sd columns are the noise-driven part only**: a bias from wrong parameters (or any model
error that the a-priori residuals do not show) is not in them. Measured sd/RMS error after
0.7 s (est_fx_fl, est_fy_front, est_fy_rear): with the paper's noise and correct parameters
0.85-3.1; with m +10 %, Iz +7 %, Lf +7 % and no noise 1.2-4.6 (Fx), 0.49-1.6 (front Fy) but
0.08-0.36 (rear Fy: the bias is 3-12 times the sd); with both 0.22-0.53 on rear Fy.

**Per-wheel lateral forces** (est_fy_<w>) are the axle force split in the ratio of the
estimated loads; the tyres' load sensitivity (and on mu-split the different friction of the
two sides) make the true split differ: e_max 9.1/9.5/16.9 % on the clean step-steer,
brake-lane-change and mu-split runs, against 2.4/2.0/2.5 % on the axle forces (test
``test_wheel_lateral_forces_against_bench_truth``). est_fz_<w>: e_max 1.2-1.7 % clean,
1.9-2.2 % with the paper's noise.

**Fx at a drive-torque step.** Where the drive torque steps (the bench's identification
preamble hands over to the manoeuvre at t = 4 s, 85 -> 0 N m at once) the true Fx swings by
~350 N in 25 ms (wheel/tyre longitudinal mode), beyond the estimator's bandwidth (50 Hz
filter, 4.5 ms delay, plus the RLS time constant of ~5 ms): errors of 128 N (brake-lane-change)
and 153 N (mu-split) for ~20 ms, e_max 6.0 % and 13.5 % on those runs with correct
parameters. Not the raw-torque vs filtered-omega_dot misalignment: passing the torques
through the same filter as the wheel speeds (tried) gives 130 / 143 N at a fixed 50 Hz wheel
cut-off and 16.5 / 31.1 % e_max with the automatic cut-off (torques at 2 Hz for the first
0.5 s), and worse clean targets (brake-lane-change Fx 2.37 -> 3.52 %, mu-split 2.51 -> 4.08 %);
the 50 Hz filter alone applied to the true Fx already errs by 73 / 80 N there. Not adopted.

**Invalid samples.** A non-finite value in any used channel: the filters hold that channel's last
valid value, the RLS update is skipped (estimates held), and ``est_forces_valid`` is False for that
row. The output never contains NaN.

**Variable vs fixed forgetting (issue 4 §3), measured.** On the three bench manoeuvres, each
clean, with the paper's noise and with m +10 %, Iz +7 %, Lf +7 % (nine cases, 18 (case, force)
pairs Fx / axle Fy; sweep :func:`contactpatch.evaluate.forces.forgetting_sweep`, per-sample
factors 0.1 ... 0.9999; tests ``test_vef_*``, ``test_memoryless_ls_*``). The force table of
``contactpatch evaluate`` shows the fixed 0.99 and memoryless-LS baselines beside VEF on the
same data (:func:`contactpatch.evaluate.forces.baseline_metrics`).

* The variable rate never varies. W(delta) has full rank at every sample and depends on the steer
  angle only (not on speed, slip or the ABS/VDC brake steps of mu-split), so the bounded-gain law
  settles within milliseconds and stays at lambda_eq = 192 1/s (177 1/s with the parameter error;
  spread <= 2e-4 of it), i.e. a per-sample factor of 0.825 at 1 kHz. Fixed forgetting at that rate
  gives the same NRMSE to 1e-4 relative: here VEF *is* fixed forgetting at lambda_eq.
* Against the MATLAB-typical factor 0.99 (lambda = 10 1/s) VEF has the lower NRMSE on 17 of the
  18 pairs, NOT on all: step steer with the parameter error, axle Fy, 0.99 gives 11.77 % against
  VEF 12.27 % (the wrong parameters' bias dominates; slow forgetting averages it). On e_max VEF
  wins all 18. On the mean regret over the nine cases (NRMSE over the best fixed factor chosen
  per case in hindsight) VEF beats every fixed factor >= 0.85: that is its rate, not its
  variability.
* The best fixed factors are fast: 0.1-0.4 per sample (lambda 900-2300 1/s) have the lowest
  worst-case Fx regret (1.09, Fy 1.12-1.13) against VEF's 4.07 (Fy 1.10); f = 0.7-0.8 beats VEF
  on all four aggregate figures (0.8: worst 3.48 / 1.05, mean 1.46 / 1.02 against 4.07 / 1.10,
  1.59 / 1.03). VEF is up to 4x the best factor on clean Fx (mu-split NRMSE 0.56 % vs 0.14 %),
  where lag is the only error.
* The memoryless per-sample LS (the f -> 0 limit) beats VEF on 8 of the 18 pairs by NRMSE
  (11 of 18 by e_max), including every clean Fx case (0.10/0.27/0.14 % vs 0.18/0.44/0.56 %),
  and is never worse than VEF by more than 12 % (brake-lane-change with noise, axle Fy 4.86 %
  vs 4.34 %). On this bench the seven rows determine the six unknowns at every sample, so the
  memory of RLS buys noise averaging only.
* The defaults were not retuned on this finding.

**Speed.** The default problem (six unknowns, RLS) runs :func:`_forces_run6`, a specialisation of
the generic reference kernel :func:`_forces_run` that gives the same numbers bitwise (tested);
figures in ``benchmarks/bench_rls.py`` (~1.4 M samples/s per core in batch, a streaming
:meth:`ForceEstimator.step` ~5 us).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import operator
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numba import njit

from contactpatch.conventions import WHEELS, wheel_channels
from contactpatch.errors import InputError
from contactpatch.estimators.rls import MODE_FIXED, MODE_VEF_FREEZE, RLSConfig, _rls_step
from contactpatch.estimators.svf import _svf_run, svf_coefficients, svf_initial_state
from contactpatch.vehicle.params import VehicleParams

P0_PUBLISHED = 1000.0 * np.array([5.0, 5.0, 5.0, 5.0, 5e4, 5e4, 1e4])
"""The seed's printed P(0) diagonal [K]; the 7th entry is used only with ``fres=True``."""

SIGNAL_ORDER = ("delta", "r", "r_dot", "ax", "ay", "omega", "omega_dot", "torque", "brake")
"""Layout of the filtered-signal matrix: 5 scalars, then 4 x (omega, omega_dot, T, T_b)."""
N_SIG = 21
AUTO_MIN_HZ = 2.0
N_RAW = 16
N_OUT = 7

REQUIRED = ("steer_angle", "yaw_rate", "ax", "ay", *wheel_channels("omega"),
            *wheel_channels("drive_torque"), *wheel_channels("brake_torque"))
"""Sensor channels the estimator reads (DESIGN.md, log-table contract)."""


@dataclass(frozen=True)
class ForceEstimatorConfig:
    """Settings of the force estimator.

    method: "vef" (bounded-gain variable forgetting, [K]), "fixed" (fixed forgetting rate
    ``lam_fixed`` [1/s], MATLAB recursiveLS-like), "ls" (memoryless per-sample least squares);
    lam0 [1/s], k0: bounded-gain law (METHODS.md §C eq 18); fres: estimate the 7th unknown F_res;
    svf_hz: cut-off of the state-variable filter [Hz] (METHODS.md §B: 50 Hz); yaw_hz, wheel_hz:
    cut-offs of the filters whose derivative state gives r_dot and omega_dot (None: svf_hz;
    wheel_hz "auto": chosen from the wheel-speed noise, see :meth:`ForceEstimator.run`);
    filter_all: pass a_x, a_y, delta and the torques through the svf_hz filter too (equal delay
    on every row), otherwise they are used as measured (held over invalid samples); sd_tau: time
    constant of the residual-variance estimate [s]; p0_scale: multiplies the published P(0);
    noise_window [s], fx_noise_tol [N]: the automatic wheel cut-off (first noise_window
    seconds, target Fx noise).
    """

    method: str = "vef"
    lam0: float = 400.0
    k0: float = 4e8
    lam_fixed: float = 10.05
    fres: bool = False
    svf_hz: float = 50.0
    yaw_hz: float | None = 20.0
    wheel_hz: float | str | None = "auto"
    filter_all: bool = False
    sd_tau: float = 0.5
    p0_scale: float = 1.0
    noise_window: float = 0.5
    fx_noise_tol: float = 5.0

    def __post_init__(self):
        if self.method not in ("vef", "fixed", "ls", "vef-freeze"):
            raise ValueError(f"force estimator method '{self.method}': vef, fixed, ls, vef-freeze")

    @property
    def n_unknowns(self) -> int:
        return 7 if self.fres else 6


DEFAULT_CONFIG = ForceEstimatorConfig()
"""Defaults, chosen with numbers on the bench (step-steer, brake-lane-change, mu-split-lane-change,
with and without the paper's noise; grid over lambda_eq, the cut-offs and filter_all):

* lam0 = 400 1/s, k0 = 4e8: equilibrium forgetting ~190 1/s (tau ~ 5 ms; lambda_eq =
  lam0/(1 + lam0 ||P||/(lambda k0)) with ||(W^T W)^-1||_F ~ 1.2e6 on the default car), k0 >
  ||P(0)|| = 5e7. METHODS.md's lam0 = 100, k0 = 1e8 (tau ~ 20 ms) lags the 0.5 Hz lane change by
  ~7 % of the force amplitude, beyond the 5 % target.
* yaw_hz = 20 Hz for r_dot: the yaw-rate noise through a 50 Hz differentiator dominated the axle
  split under noise; 20 Hz costs < 0.1 % point without noise.
* filter_all = False: a_x, a_y, delta and the torques as measured (the bench's noisy channels
  are already 50 Hz filtered; a second filter only adds lag).
* wheel_hz = "auto", fx_noise_tol = 5 N: 50 Hz on clean wheel speeds (ABS and VDC torque steps
  need it), ~3 Hz on the paper's 5 % wheel-speed noise (which through a 50 Hz differentiator
  gives ~350 N rms on Fx). No single fixed cut-off met both the clean and the noisy targets.
  The change of cut-off at noise_window is bumpless (the chosen filter's state is rebuilt from
  the buffered window, see ``_choose_wheel_cutoff``)."""


# ---------------------------------------------------------------------------------------------
# Model pieces (kernels)
# ---------------------------------------------------------------------------------------------


def vehicle_vector(p: VehicleParams) -> np.ndarray:
    """[m, iz, lf, lr, tf, tr, h, rw, jw, f_roll, chi_front] for the kernels (SI)."""
    return np.array([p.m, p.iz, p.lf, p.lr, p.tf, p.tr, p.h, p.rw, p.jw, p.f_roll, p.chi_front])


@njit(cache=True)
def _fill_w(w, delta, veh, fres):
    """W(delta) [K eq 28, METHODS.md §C] into w (7, 6 or 7)."""
    m, iz, lf, lr, tf, tr = veh[0], veh[1], veh[2], veh[3], veh[4], veh[5]
    rw, jw = veh[7], veh[8]
    c = math.cos(delta)
    s = math.sin(delta)
    w[:, :] = 0.0
    w[0, 0] = c / m
    w[0, 1] = c / m
    w[0, 2] = 1.0 / m
    w[0, 3] = 1.0 / m
    w[0, 4] = -s / m
    w[1, 0] = s / m
    w[1, 1] = s / m
    w[1, 4] = c / m
    w[1, 5] = 1.0 / m
    w[2, 0] = (lf * s - 0.5 * tf * c) / iz
    w[2, 1] = (lf * s + 0.5 * tf * c) / iz
    w[2, 2] = -0.5 * tr / iz
    w[2, 3] = 0.5 * tr / iz
    w[2, 4] = lf * c / iz
    w[2, 5] = -lr / iz
    for i in range(4):
        w[3 + i, i] = rw / jw
    if fres:
        w[0, 6] = -1.0 / m


@njit(cache=True)
def _fill_w_delta(w, delta, veh):
    """The delta-dependent entries of W (same expressions as :func:`_fill_w`)."""
    m, iz, lf, tf = veh[0], veh[1], veh[2], veh[4]
    c = math.cos(delta)
    s = math.sin(delta)
    w[0, 0] = c / m
    w[0, 1] = c / m
    w[0, 4] = -s / m
    w[1, 0] = s / m
    w[1, 1] = s / m
    w[1, 4] = c / m
    w[2, 0] = (lf * s - 0.5 * tf * c) / iz
    w[2, 1] = (lf * s + 0.5 * tf * c) / iz
    w[2, 4] = lf * c / iz


@njit(cache=True)
def _loads(ax, ay, veh, fz):
    """Quasi-static vertical loads [N] (METHODS.md §A) into fz (4), wheel order FL FR RL RR."""
    m, lf, lr, tf, tr, h, chi = veh[0], veh[2], veh[3], veh[4], veh[5], veh[6], veh[10]
    big_l = lf + lr
    g = 9.80665
    long_f = m * g * lr / (2 * big_l) - m * ax * h / (2 * big_l)
    long_r = m * g * lf / (2 * big_l) + m * ax * h / (2 * big_l)
    lat_f = chi * m * ay * h / tf
    lat_r = (1.0 - chi) * m * ay * h / tr
    fz[0] = long_f - lat_f
    fz[1] = long_f + lat_f
    fz[2] = long_r - lat_r
    fz[3] = long_r + lat_r
    for i in range(4):
        if fz[i] < 0.0:
            fz[i] = 0.0


@njit(cache=True)
def _outputs(sig, veh, fz, y):
    """y (7) from one row of filtered signals; fz (4) filled as a by-product."""
    ax, ay = sig[3], sig[4]
    _loads(ax, ay, veh, fz)
    rw, jw, fr = veh[7], veh[8], veh[9]
    y[0] = ax
    y[1] = ay
    y[2] = sig[2]
    for i in range(4):
        om = sig[5 + i]
        sgn = max(-1.0, min(1.0, om / 0.1))  # sgn(omega), smooth within 0.1 rad/s of standstill
        t_roll = fr * fz[i] * rw * sgn
        y[3 + i] = (sig[13 + i] - sig[17 + i] * sgn - t_roll) / jw - sig[9 + i]


@njit(cache=True)
def _svf_step(c, st, uk):
    """One sample of :func:`contactpatch.estimators.svf._svf_run` on one channel (same
    arithmetic, so bit-identical); c (8) coefficients, st (3) state in place. Returns (x, x')."""
    ok = math.isfinite(uk)
    if not math.isfinite(st[0]):
        if ok:
            st[0] = uk
            st[1] = 0.0
            st[2] = uk
            return uk, 0.0
        return 0.0, 0.0
    if not ok:
        uk = st[2]
    x = st[0]
    dx = st[1]
    du = uk - st[2]
    x_new = c[0] * x + c[1] * dx + c[4] * st[2] + c[6] * du
    dx_new = c[2] * x + c[3] * dx + c[5] * st[2] + c[7] * du
    st[0] = x_new
    st[1] = dx_new
    st[2] = uk
    return x_new, dx_new


@njit(cache=True)
def _forces_run(raw, svf_c, svf_state, hold, filter_all, veh, fres, method, a, p_mat, prm,
                sig2, sd_alpha, out):
    """The whole force estimator over raw (N, 16) (order of :func:`_raw_matrix`) in one pass:
    the generic reference (any number of unknowns, RLS or LS); the default six-unknown RLS
    runs :func:`_forces_run6`, which gives the same numbers bitwise (tested).

    Per sample: state-variable filters (channel j with coefficients svf_c[j], state
    svf_state[j]; only yaw rate and wheel speeds unless filter_all), hold of the last valid
    value (hold (16), in place), loads, W, outputs, a-priori residual statistics, RLS or LS
    update, sandwich sd and the Fy split. method 0: RLS (prm = RLS parameter vector), 1:
    memoryless least squares. sig2 (3, 7): per row, running mean of r_k^2, of r_k r_{k-1}, and
    the last residual r_k (a-priori residuals); sd_alpha: their EWMA weight per sample.
    out (N, 2n + 10): [a (n), sd (n), fz (4), fy (4), lam, ok] (ok 1.0: update done).
    """
    n_samples = raw.shape[0]
    n = a.shape[0]
    w = np.zeros((N_OUT, n))
    y = np.zeros(N_OUT)
    fz = np.zeros(4)
    g = np.zeros(n)
    work = np.zeros(n)
    sig = np.zeros(N_SIG)
    x = np.zeros(N_RAW)
    var = np.zeros(N_OUT)
    pw = np.zeros((N_OUT, n))
    dt = prm[1]
    _fill_w(w, 0.0, veh, fres)  # the entries that do not depend on delta
    for k in range(n_samples):
        bad = False
        for j in range(N_RAW):
            uk = raw[k, j]
            if math.isfinite(uk):
                hold[j] = uk
            else:
                bad = True
            if filter_all or j == 1 or 4 <= j < 8:
                xj, dxj = _svf_step(svf_c[j], svf_state[j], uk)
                x[j] = xj
                if j == 1:
                    sig[2] = dxj
                elif 4 <= j < 8:
                    sig[5 + j] = dxj
            else:
                x[j] = hold[j]
        sig[0] = x[0]
        sig[1] = x[1]
        sig[3] = x[2]
        sig[4] = x[3]
        for i in range(4):
            sig[5 + i] = x[4 + i]
        for i in range(8):
            sig[13 + i] = x[8 + i]
        _fill_w_delta(w, sig[0], veh)
        _outputs(sig, veh, fz, y)
        ok = not bad
        lam = 0.0
        if ok:
            for r in range(N_OUT):
                res = y[r]
                for j in range(n):
                    res -= w[r, j] * a[j]
                sig2[0, r] += sd_alpha * (res * res - sig2[0, r])
                sig2[1, r] += sd_alpha * (res * sig2[2, r] - sig2[1, r])
                sig2[2, r] = res
            if method == 0:
                ok, lam, _ = _rls_step(a, p_mat, y, w, prm, work)
            else:
                ok = _ls_solve(w, y, a, p_mat)
                lam = 1.0 / dt
        out[k, 2 * n + 9] = 1.0 if ok else 0.0
        # sandwich covariance diagonal: dt/(2 lam) sum_r sig2_r (P w_r)_i^2
        lam_eff = max(lam, 0.1)
        for r in range(N_OUT):
            var_r = sig2[0, r]
            if method == 0 and var_r > 0.0:
                # AR(1) inflation: the residuals are low-pass (filtered sensors, lag), so the
                # exponentially weighted mean averages fewer independent samples than dt says
                rho = min(max(sig2[1, r] / var_r, 0.0), 0.99)
                var_r *= (1.0 + rho) / (1.0 - rho)
            if r >= 3:
                # wheel rows have one nonzero entry (column r - 3): the full sum would add
                # only exact zeros to it, so this is the same number
                for i in range(n):
                    g[i] = p_mat[i, r - 3] * w[r, r - 3]
            else:
                for i in range(n):
                    acc = 0.0
                    for j in range(n):
                        acc += p_mat[i, j] * w[r, j]
                    g[i] = acc
            var[r] = var_r
            for i in range(n):
                pw[r, i] = g[i]
        scale = dt / (2.0 * lam_eff) if method == 0 else 1.0
        for i in range(n):
            acc = 0.0
            for r in range(N_OUT):
                acc += var[r] * pw[r, i] * pw[r, i]
            out[k, n + i] = math.sqrt(acc * scale)
            out[k, i] = a[i]
        for i in range(4):
            out[k, 2 * n + i] = fz[i]
        fzf = fz[0] + fz[1]
        fzr = fz[2] + fz[3]
        sf = fz[0] / fzf if fzf > 0 else 0.5
        sr = fz[2] / fzr if fzr > 0 else 0.5
        fy0 = a[4] * sf
        fy2 = a[5] * sr
        out[k, 2 * n + 4] = fy0
        out[k, 2 * n + 5] = a[4] - fy0
        out[k, 2 * n + 6] = fy2
        out[k, 2 * n + 7] = a[5] - fy2
        out[k, 2 * n + 8] = lam


# Layout of the packed parameter vector (``cfg``) and state vector of :class:`ForceEstimator`:
# one array each, so that a streaming step passes four arrays to one kernel (numba's dispatch
# costs ~0.1 us per argument).
CFG_VEH = 0  # vehicle_vector (11)
CFG_PRM = 11  # RLS parameters [mode, dt, lam0, k0, lam_fixed]
CFG_SD_ALPHA = 16
CFG_FILTER_ALL = 17
CFG_SVF = 24  # SVF coefficients (16 x 8)
N_CFG = CFG_SVF + 8 * N_RAW


def state_layout(n: int) -> dict[str, tuple[int, tuple[int, ...]]]:
    """Offsets and shapes of the estimator state in its packed vector (n unknowns)."""
    parts = (("a", (n,)), ("p", (n, n)), ("sig2", (3, N_OUT)), ("svf", (N_RAW, 3)),
             ("hold", (N_RAW,)))
    out, off = {}, 0
    for name, shape in parts:
        out[name] = (off, shape)
        off += int(np.prod(shape))
    out["size"] = (off, ())
    return out


_S6 = state_layout(6)
S6_A, S6_P, S6_SIG2, S6_SVF, S6_HOLD = (_S6[k][0] for k in ("a", "p", "sig2", "svf", "hold"))


@njit(cache=True)
def _forces_run6(raw, cfg, state, out):
    """:func:`_forces_run` specialised to the default problem: six unknowns, RLS (modes vef,
    fixed, vef-freeze). Same operations in the same order, so bitwise the same numbers, with
    literal sizes (the compiler unrolls the 6 x 6 loops), the sparsity of the wheel rows used
    (one nonzero entry: the dense sums would add only exact zeros), the delta-dependent W
    entries refilled only when delta changes, and everything in two packed vectors:
    cfg (N_CFG) [veh, prm, sd_alpha, filter_all, svf coefficients (16 x 8)] and state
    (layout :func:`state_layout`) [a, P, sig2, svf state, hold], the latter in place.
    out (N, 22): [a (6), sd (6), fz (4), fy (4), lam, ok].
    """
    n_samples = raw.shape[0]
    veh = cfg[CFG_VEH:CFG_VEH + 11]
    mode = int(cfg[CFG_PRM])
    dt = cfg[CFG_PRM + 1]
    lam0 = cfg[CFG_PRM + 2]
    k0 = cfg[CFG_PRM + 3]
    lam_fixed = cfg[CFG_PRM + 4]
    sd_alpha = cfg[CFG_SD_ALPHA]
    filter_all = cfg[CFG_FILTER_ALL] != 0.0
    svf_c = cfg[CFG_SVF:CFG_SVF + 8 * N_RAW].reshape((N_RAW, 8))
    a = state[S6_A:S6_A + 6]
    pf = state[S6_P:S6_P + 36]  # P, row-major
    sig2 = state[S6_SIG2:S6_SIG2 + 3 * N_OUT].reshape((3, N_OUT))
    svf_state = state[S6_SVF:S6_SVF + 3 * N_RAW].reshape((N_RAW, 3))
    hold = state[S6_HOLD:S6_HOLD + N_RAW]
    w = np.zeros((N_OUT, 6))
    y = np.zeros(N_OUT)
    fz = np.zeros(4)
    g = np.zeros(6)
    sig = np.zeros(N_SIG)
    x = np.zeros(N_RAW)
    var = np.zeros(N_OUT)
    pw = np.zeros((N_OUT, 6))
    p_saved = np.zeros(36)
    _fill_w(w, 0.0, veh, False)
    wv = w[3, 0]  # R_w/J, the one nonzero entry of each wheel row (column r - 3)
    wheel_ok = math.isfinite(wv)
    inv_dt = 1.0 / dt
    delta_w = np.nan
    for k in range(n_samples):
        bad = False
        for j in range(N_RAW):
            uk = raw[k, j]
            if math.isfinite(uk):
                hold[j] = uk
            else:
                bad = True
        if filter_all:
            for j in range(N_RAW):
                xj, dxj = _svf_step(svf_c[j], svf_state[j], raw[k, j])
                x[j] = xj
                if j == 1:
                    sig[2] = dxj
                elif 4 <= j < 8:
                    sig[5 + j] = dxj
        else:
            for j in range(N_RAW):
                x[j] = hold[j]
            x[1], sig[2] = _svf_step(svf_c[1], svf_state[1], raw[k, 1])
            for j in range(4, 8):
                x[j], sig[5 + j] = _svf_step(svf_c[j], svf_state[j], raw[k, j])
        sig[0] = x[0]
        sig[1] = x[1]
        sig[3] = x[2]
        sig[4] = x[3]
        for i in range(4):
            sig[5 + i] = x[4 + i]
        for i in range(8):
            sig[13 + i] = x[8 + i]
        if sig[0] != delta_w:  # NaN never equals: refilled until delta is valid
            _fill_w_delta(w, sig[0], veh)
            delta_w = sig[0]
        _outputs(sig, veh, fz, y)
        ok = not bad
        lam = 0.0
        if ok:
            # a-priori residual statistics (for the sd)
            for r in range(N_OUT):
                res = y[r]
                if r < 3:
                    for j in range(6):
                        res -= w[r, j] * a[j]
                else:
                    res -= wv * a[r - 3]
                sig2[0, r] += sd_alpha * (res * res - sig2[0, r])
                sig2[1, r] += sd_alpha * (res * sig2[2, r] - sig2[1, r])
                sig2[2, r] = res
            # RLS step (rls._rls_step): a non-finite y or W skips the update
            ok = wheel_ok
            for r in range(N_OUT):
                if not math.isfinite(y[r]):
                    ok = False
            for r in range(3):
                for j in range(6):
                    if not math.isfinite(w[r, j]):
                        ok = False
        if ok:
            acc = 0.0
            for i in range(36):
                acc += pf[i] * pf[i]
            norm_p = math.sqrt(acc)
            if mode == MODE_FIXED:
                lam = lam_fixed
            else:
                lam = lam0 * (1.0 - norm_p / k0)
                lam = min(max(lam, 0.0), lam0)
            frozen = mode == MODE_VEF_FREEZE and norm_p > k0
            if frozen:
                for i in range(36):
                    p_saved[i] = pf[i]
            inv_mu = math.exp(lam * dt)
            if inv_mu != 1.0:
                for i in range(36):
                    pf[i] *= inv_mu
            for r in range(N_OUT):
                s = inv_dt
                res = y[r]
                if r < 3:
                    for i in range(6):
                        acc = 0.0
                        for j in range(6):
                            acc += pf[6 * i + j] * w[r, j]
                        g[i] = acc
                        s += w[r, i] * acc
                        res -= w[r, i] * a[i]
                else:
                    c = r - 3
                    for i in range(6):
                        g[i] = pf[6 * i + c] * wv
                    s += wv * g[c]
                    res -= wv * a[c]
                inv_s = 1.0 / s
                gain = res * inv_s
                for i in range(6):
                    a[i] += g[i] * gain
                for i in range(6):
                    hi = g[i] * inv_s
                    for j in range(i, 6):
                        pij = pf[6 * i + j] - hi * g[j]
                        pf[6 * i + j] = pij
                        pf[6 * j + i] = pij
            if frozen:
                for i in range(36):
                    pf[i] = p_saved[i]
        out[k, 21] = 1.0 if ok else 0.0
        # sandwich covariance diagonal: dt/(2 lam) sum_r sig2_r (P w_r)_i^2
        lam_eff = max(lam, 0.1)
        for r in range(N_OUT):
            var_r = sig2[0, r]
            if var_r > 0.0:
                rho = min(max(sig2[1, r] / var_r, 0.0), 0.99)
                var_r *= (1.0 + rho) / (1.0 - rho)
            if r < 3:
                for i in range(6):
                    acc = 0.0
                    for j in range(6):
                        acc += pf[6 * i + j] * w[r, j]
                    pw[r, i] = acc
            else:
                for i in range(6):
                    pw[r, i] = pf[6 * i + r - 3] * wv
            var[r] = var_r
        scale = dt / (2.0 * lam_eff)
        for i in range(6):
            acc = 0.0
            for r in range(N_OUT):
                acc += var[r] * pw[r, i] * pw[r, i]
            out[k, 6 + i] = math.sqrt(acc * scale)
            out[k, i] = a[i]
        for i in range(4):
            out[k, 12 + i] = fz[i]
        fzf = fz[0] + fz[1]
        fzr = fz[2] + fz[3]
        sf = fz[0] / fzf if fzf > 0 else 0.5
        sr = fz[2] / fzr if fzr > 0 else 0.5
        fy0 = a[4] * sf
        fy2 = a[5] * sr
        out[k, 16] = fy0
        out[k, 17] = a[4] - fy0
        out[k, 18] = fy2
        out[k, 19] = a[5] - fy2
        out[k, 20] = lam


@njit(cache=True)
def _ls_solve(w, y, a, p_out):
    """Memoryless least squares a = (W^T W)^-1 W^T y; p_out = (W^T W)^-1, so the sandwich
    formula with scale 1 gives the LS covariance."""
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
            p_out[i, j] = inv[i, j]
    return True


# ---------------------------------------------------------------------------------------------
# Public helpers
# ---------------------------------------------------------------------------------------------


def regressor(delta: float, p: VehicleParams, fres: bool = False) -> np.ndarray:
    """W(delta) (7 x 6, or 7 x 7 with F_res) of [K eq 28]; delta: road-wheel steer [rad], left +.

    Rows: a_x [m/s^2], a_y [m/s^2], r_dot [rad/s^2], 4 wheel rows [rad/s^2] per N of Fx.
    """
    w = np.zeros((N_OUT, 7 if fres else 6))
    _fill_w(w, float(delta), vehicle_vector(p), fres)
    return w


def vertical_loads(ax, ay, p: VehicleParams) -> np.ndarray:
    """Quasi-static loads Fz [N] (N, 4) from a_x, a_y [m/s^2] (METHODS.md §A, upper sign left)."""
    ax, ay = np.broadcast_arrays(np.atleast_1d(np.asarray(ax, float)),
                                 np.atleast_1d(np.asarray(ay, float)))
    out = np.empty((ax.shape[0], 4))
    _loads_run(np.ascontiguousarray(ax), np.ascontiguousarray(ay), vehicle_vector(p), out)
    return out


@njit(cache=True)
def _loads_run(ax, ay, veh, out):
    """:func:`_loads` per sample into out (N, 4) (the estimator's own arithmetic)."""
    fz = np.zeros(4)
    for k in range(ax.shape[0]):
        _loads(ax[k], ay[k], veh, fz)
        for i in range(4):
            out[k, i] = fz[i]


def check_channels(df: pd.DataFrame, where: str | None = None) -> None:
    """InputError naming the first missing required channel."""
    for name in REQUIRED:
        if name not in df.columns:
            raise InputError("missing channel needed by the force estimator", file=where,
                             channel=name)
    if "t" not in df.columns:
        raise InputError("missing time column", file=where, channel="t")


def _raw_matrix(df: pd.DataFrame) -> np.ndarray:
    """Raw channels (N, 16) in filter order: delta, r, ax, ay, omega x4, T x4, T_b x4."""
    cols = ["steer_angle", "yaw_rate", "ax", "ay", *wheel_channels("omega"),
            *wheel_channels("drive_torque"), *wheel_channels("brake_torque")]
    try:
        return np.ascontiguousarray(df[cols].to_numpy(dtype=float))
    except (TypeError, ValueError) as exc:
        raise InputError(f"a force-estimator channel is not numeric ({exc})") from None


# ---------------------------------------------------------------------------------------------
# The estimator: streaming object and batch function on one kernel
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ForceEstimate:
    """Per-sample estimates, SI, wheel order FL FR RL RR.

    fx (N, 4) [N] ISO-W wheel frame, traction +; fy_axle (N, 2) [N] front, rear axle sums of
    wheel-frame lateral forces, left +; fy (N, 4) [N] axle force split by estimated Fz; fz (N, 4)
    [N] quasi-static loads; fres (N,) [N] or None; *_sd: approximate 1-sigma [N] of the
    noise-driven part only (a bias from wrong parameters or model error is not in it);
    lam (N,) forgetting rate [1/s]; valid (N,) False where the update was skipped.
    """

    fx: np.ndarray
    fy_axle: np.ndarray
    fy: np.ndarray
    fz: np.ndarray
    fres: np.ndarray | None
    fx_sd: np.ndarray
    fy_axle_sd: np.ndarray
    lam: np.ndarray
    valid: np.ndarray

    def to_frame(self, index=None) -> pd.DataFrame:
        """The contract's est_ columns (DESIGN.md) plus ``est_forces_valid``."""
        cols: dict[str, np.ndarray] = {}
        for i, wname in enumerate(WHEELS):
            cols[f"est_fx_{wname}"] = self.fx[:, i]
            cols[f"est_fx_{wname}_sd"] = self.fx_sd[:, i]
        cols["est_fy_front"] = self.fy_axle[:, 0]
        cols["est_fy_front_sd"] = self.fy_axle_sd[:, 0]
        cols["est_fy_rear"] = self.fy_axle[:, 1]
        cols["est_fy_rear_sd"] = self.fy_axle_sd[:, 1]
        share = self.fy / np.where(self.fy_axle[:, [0, 0, 1, 1]] == 0, 1.0,
                                   self.fy_axle[:, [0, 0, 1, 1]])
        for i, wname in enumerate(WHEELS):
            cols[f"est_fy_{wname}"] = self.fy[:, i]
            cols[f"est_fy_{wname}_sd"] = np.abs(share[:, i]) * self.fy_axle_sd[:, i // 2]
        for i, wname in enumerate(WHEELS):
            cols[f"est_fz_{wname}"] = self.fz[:, i]
        cols["est_forces_valid"] = self.valid
        return pd.DataFrame(cols, index=index)


class ForceSample:
    """The estimates of one streaming step: the fields of a one-row :class:`ForceEstimate`
    (same names, shapes (1, k) / (1,), units and signs), each a view of the step's own output
    row taken on access (building eight views per step cost more than the kernel).
    """

    __slots__ = ("_out", "_n")

    def __init__(self, out: np.ndarray, n: int):
        self._out = out
        self._n = n

    fx = property(lambda self: self._out[:, :4], doc="(1, 4) [N] ISO-W, traction +")
    fy_axle = property(lambda self: self._out[:, 4:6], doc="(1, 2) [N] front, rear; left +")
    fy = property(lambda self: self._out[:, 2 * self._n + 4:2 * self._n + 8], doc="(1, 4) [N]")
    fz = property(lambda self: self._out[:, 2 * self._n:2 * self._n + 4], doc="(1, 4) [N]")
    fres = property(lambda self: self._out[:, 6] if self._n == 7 else None, doc="(1,) [N]")
    fx_sd = property(lambda self: self._out[:, self._n:self._n + 4], doc="(1, 4) [N]")
    fy_axle_sd = property(lambda self: self._out[:, self._n + 4:self._n + 6], doc="(1, 2) [N]")
    lam = property(lambda self: self._out[:, 2 * self._n + 8], doc="(1,) [1/s]")
    valid = property(lambda self: self._out[:, 2 * self._n + 9] != 0.0, doc="(1,) bool")

    def to_estimate(self) -> ForceEstimate:
        """The same numbers as a one-row :class:`ForceEstimate`."""
        return ForceEstimate(**{f.name: getattr(self, f.name)
                                for f in dataclasses.fields(ForceEstimate)})

    def to_frame(self, index=None) -> pd.DataFrame:
        """One row of the contract's est_ columns (:meth:`ForceEstimate.to_frame`)."""
        return self.to_estimate().to_frame(index)


class ForceEstimator:
    """Streaming tyre-force estimator: ``step(sample)`` per sample, or ``run(raw)`` on a block.

    vehicle: the parameters the estimator believes; dt: sample time [s]; config: settings.
    ``sample``: a mapping with the contract channel names (SI), one value each; ``step`` returns
    a :class:`ForceSample` (the fields of a one-row :class:`ForceEstimate`), ``run`` a
    ForceEstimate. Both faces run the same kernels with the state carried, so block-wise and
    sample-wise numbers agree bitwise. ``a``, ``p``, ``sig2``, ``svf_state``, ``hold`` are views
    of one packed state vector (modify in place, do not rebind).
    """

    def __init__(self, vehicle: VehicleParams, dt: float = 1e-3,
                 config: ForceEstimatorConfig = DEFAULT_CONFIG):
        self.config = config
        self.dt = float(dt)
        n = config.n_unknowns
        # parameters and state each in one packed vector (see _forces_run6); the attributes
        # below are views into them
        self._cfg = np.zeros(N_CFG)
        self._veh = self._cfg[CFG_VEH:CFG_VEH + 11]
        self._prm = self._cfg[CFG_PRM:CFG_PRM + 5]
        self._svf = self._cfg[CFG_SVF:].reshape(N_RAW, 8)
        layout = state_layout(n)
        self._state = np.zeros(layout["size"][0])
        views = {name: self._state[off:off + int(np.prod(shape))].reshape(shape)
                 for name, (off, shape) in layout.items() if name != "size"}
        self.a = views["a"]
        self.p = views["p"]
        self.sig2 = views["sig2"]
        self.svf_state = views["svf"]
        self.hold = views["hold"]
        self.p[:] = np.diag(P0_PUBLISHED[:n] * config.p0_scale)
        self.svf_state[:] = svf_initial_state(N_RAW)
        self.set_vehicle(vehicle)
        self._auto = config.wheel_hz == "auto"
        self._auto_left = max(int(round(config.noise_window / self.dt)), 2) if self._auto else 0
        self._auto_buf: list[np.ndarray] = []
        self.wheel_hz = AUTO_MIN_HZ if self._auto else (config.wheel_hz or config.svf_hz)
        self._set_filters()
        rls_mode = {"vef": "vef", "fixed": "fixed", "ls": "vef", "vef-freeze": "vef-freeze"}
        self._prm[:] = RLSConfig(mode=rls_mode[config.method], dt=self.dt, lam0=config.lam0,
                                 k0=config.k0, lam_fixed=config.lam_fixed).params()
        self._sd_alpha = 1.0 - math.exp(-self.dt / config.sd_tau)
        self._cfg[CFG_SD_ALPHA] = self._sd_alpha
        self._cfg[CFG_FILTER_ALL] = 1.0 if config.filter_all else 0.0
        self._method = 1 if config.method == "ls" else 0
        # the default problem (six unknowns, RLS) runs the specialised kernel
        self._fast = n == 6 and self._method == 0
        self._n_out = 2 * n + 10
        self._row = np.empty((1, N_RAW))

    def set_vehicle(self, vehicle: VehicleParams) -> None:
        """Change the believed parameters (e.g. after identification); the state is kept."""
        self.vehicle = vehicle
        self._veh[:] = vehicle_vector(vehicle)

    def _set_filters(self) -> None:
        hz = np.full(N_RAW, self.config.svf_hz)
        hz[1] = self.config.yaw_hz or self.config.svf_hz
        hz[4:8] = self.wheel_hz
        self._svf[:] = np.stack([_svf_packed(float(f), self.dt) for f in hz])

    def run(self, raw: np.ndarray) -> ForceEstimate:
        """Process raw channels (N, 16) in the order of :func:`_raw_matrix`; state carried on.

        With ``wheel_hz="auto"`` the first ``noise_window`` seconds use the lowest cut-off
        (AUTO_MIN_HZ = 2 Hz, safe whatever the noise); then the wheel cut-off is set to
        ``svf_hz (fx_noise_tol/n50)^(2/3)`` (clipped to [2 Hz, svf_hz]),
        n50 [N] being the Fx noise that the ``svf_hz`` filter's wheel acceleration would carry,
        ``(J/R_w) std(d/dt SVF(omega - linear trend))`` over that window (the bench and most test
        procedures start straight at steady speed). The exponent: the derivative of noise
        white up to the sensor's 50 Hz band grows as f^1.5 with the cut-off f. The wheel
        filters then continue from the state the chosen filter would have had from the first
        sample (bumpless: no step in the wheel acceleration at the switch).
        """
        raw = np.ascontiguousarray(raw, dtype=float)
        out = np.empty((raw.shape[0], self._n_out))
        self._run_into(raw, out)
        return self._estimate(out)

    def _run_into(self, raw, out) -> None:
        """The kernel over raw (N, 16) into out (N, n_out), with the automatic wheel cut-off
        decided after the first noise_window seconds."""
        n_samples = raw.shape[0]
        k = 0
        if self._auto_left > 0:
            k = min(self._auto_left, n_samples)
            self._kernel(raw[:k], out[:k])
            self._auto_buf.append(raw[:k, 4:8].copy())
            self._auto_left -= k
            if self._auto_left == 0:
                self._choose_wheel_cutoff()
        if k < n_samples:
            self._kernel(raw[k:], out[k:])

    def _choose_wheel_cutoff(self) -> None:
        history = np.ascontiguousarray(np.concatenate(self._auto_buf))
        self._auto_buf = []
        om = history[np.isfinite(history).all(axis=1)]
        if om.shape[0] < 20:
            return
        tk = np.arange(om.shape[0]) * self.dt
        # linear trend per wheel, least squares in closed form, and the memoised filter
        # coefficients: no BLAS call (np.polyfit's LAPACK and expm's matrix products woke the
        # BLAS threads, whose spin-wait then cost as much CPU as the whole estimator)
        tc = tk - tk.mean()
        dev = om - om.mean(axis=0)
        slope = np.sum(tc[:, None] * dev, axis=0) / np.sum(tc * tc)
        resid = np.ascontiguousarray(dev - tc[:, None] * slope)
        c50 = np.ascontiguousarray(np.tile(_svf_packed(float(self.config.svf_hz), self.dt),
                                           (4, 1)))
        d = np.empty_like(resid)
        _svf_run(resid, c50, svf_initial_state(4), np.empty_like(resid), d,
                 np.empty(resid.shape, dtype=np.bool_))
        d = d[om.shape[0] // 4:]
        n50 = self.vehicle.jw / self.vehicle.rw * float(np.median(np.std(d, axis=0)))
        ratio = self.config.fx_noise_tol / max(n50, 1e-12)
        self.wheel_hz = float(np.clip(self.config.svf_hz * ratio ** (2 / 3), AUTO_MIN_HZ,
                                      self.config.svf_hz))
        self._set_filters()
        # Bumpless handover: the wheel filters continue from the state the chosen filter would
        # have now had it run from the first sample (re-run over the buffered window), not from
        # the 2 Hz filter's state. Carrying (x, x') across the change of cut-off is not
        # bumpless: on a speed ramp (coasting, braking) the 2 Hz state lags the input by
        # sqrt(2) omega_dot / wc(2 Hz), and the faster filter then pulls that lag in within a
        # few of its time constants, a spike in x' (~50 N of Fx for 20-30 ms at 0.5 s on the
        # bench's coasting runs). Both filters track a ramp's slope exactly, so the derivative
        # handed to the estimator is continuous up to the filters' different smoothing.
        state = svf_initial_state(4)
        scratch = np.empty_like(history)
        _svf_run(history, np.ascontiguousarray(self._svf[4:8]), state, scratch,
                 np.empty_like(history), np.empty(history.shape, dtype=np.bool_))
        self.svf_state[4:8] = state

    def _kernel(self, raw, out) -> None:
        if self._fast:
            _forces_run6(raw, self._cfg, self._state, out)
        else:
            _forces_run(raw, self._svf, self.svf_state, self.hold, self.config.filter_all,
                        self._veh, self.config.fres, self._method, self.a, self.p, self._prm,
                        self.sig2, self._sd_alpha, out)

    def _estimate(self, out) -> ForceEstimate:
        n = self.config.n_unknowns
        return ForceEstimate(fx=out[:, :4], fy_axle=out[:, 4:6], fy=out[:, 2 * n + 4:2 * n + 8],
                             fz=out[:, 2 * n:2 * n + 4],
                             fres=out[:, 6] if self.config.fres else None,
                             fx_sd=out[:, n:n + 4], fy_axle_sd=out[:, n + 4:n + 6],
                             lam=out[:, 2 * n + 8], valid=out[:, 2 * n + 9] != 0.0)

    def step(self, sample) -> ForceSample:
        """One sample (mapping of contract channel -> value, SI); returns its estimates as a
        :class:`ForceSample` (the fields of a one-row :class:`ForceEstimate`, same names and
        shapes, taken on access from one fresh output row; ``to_estimate()`` gives the
        ForceEstimate).

        One kernel call on the carried state (the same kernel as :meth:`run`, so a stream of
        steps equals one batch bitwise); each call returns a fresh row.
        """
        row = self._row
        row[0] = _get_raw(sample)
        out = np.empty((1, self._n_out))
        if self._auto_left > 0:
            self._run_into(row, out)
        elif self._fast:
            _forces_run6(row, self._cfg, self._state, out)
        else:
            self._kernel(row, out)
        return ForceSample(out, self.config.n_unknowns)

    def _filter(self, raw, finite, sig):
        """Fill sig (N, 21) from raw (N, 16): SVF on the filtered channels, hold elsewhere (the
        signals the kernel builds per sample; used by the parameter identification)."""
        x = np.empty_like(raw)
        dx = np.empty_like(raw)
        ok = np.empty(raw.shape, dtype=np.bool_)
        _svf_run(raw, self._svf, self.svf_state, x, dx, ok)
        if not self.config.filter_all:
            held = _hold(raw, finite, self.hold)
            keep = np.ones(N_RAW, dtype=bool)
            keep[[1, 4, 5, 6, 7]] = False
            x[:, keep] = held[:, keep]
        sig[:, 0] = x[:, 0]
        sig[:, 1] = x[:, 1]
        sig[:, 2] = dx[:, 1]
        sig[:, 3] = x[:, 2]
        sig[:, 4] = x[:, 3]
        sig[:, 5:9] = x[:, 4:8]
        sig[:, 9:13] = dx[:, 4:8]
        sig[:, 13:21] = x[:, 8:16]


@functools.lru_cache(maxsize=64)
def _svf_packed_cached(fc: float, dt: float) -> np.ndarray:
    c = svf_coefficients(fc, dt).packed()
    c.flags.writeable = False
    return c


def _svf_packed(fc: float, dt: float) -> np.ndarray:
    """Packed SVF coefficients (8), memoised (the matrix exponential costs ~ms per call)."""
    return _svf_packed_cached(fc, dt)



_RAW_COLS = ["steer_angle", "yaw_rate", "ax", "ay", *wheel_channels("omega"),
             *wheel_channels("drive_torque"), *wheel_channels("brake_torque")]


_get_raw = operator.itemgetter(*_RAW_COLS)


def _hold(raw, finite, last):
    """Replace non-finite entries by the previous valid value (``last`` carried, in place)."""
    out = raw.copy()
    for j in range(raw.shape[1]):
        col = out[:, j]
        good = finite[:, j]
        if good.all():
            continue
        idx = np.where(good, np.arange(len(col)), -1)
        np.maximum.accumulate(idx, out=idx)
        col[:] = np.where(idx >= 0, raw[np.maximum(idx, 0), j], last[j])
    if len(out):
        last[:] = out[-1]
    return out


def estimate_forces(df: pd.DataFrame, vehicle: VehicleParams,
                    config: ForceEstimatorConfig = DEFAULT_CONFIG,
                    switch: tuple[float, VehicleParams] | None = None) -> ForceEstimate:
    """Batch force estimation over a log (contract channels, SI, uniform sampling).

    ``switch = (t_s, params)``: from time t_s [s] on, use ``params`` (identified values).
    Raises InputError naming a missing channel.
    """
    check_channels(df)
    t = df["t"].to_numpy(dtype=float)
    dt = _sample_time(t)
    est = ForceEstimator(vehicle, dt, config)
    raw = _raw_matrix(df)
    if switch is None:
        return est.run(raw)
    k = int(np.searchsorted(t, switch[0]))
    first = est.run(raw[:k])
    est.set_vehicle(switch[1])
    second = est.run(raw[k:])
    return _concat(first, second)


def _sample_time(t: np.ndarray) -> float:
    """Sample time [s] of a uniformly sampled log; InputError naming 't' otherwise."""
    if len(t) < 2:
        return 1e-3
    d = np.diff(t)
    dt = float(np.median(d))
    if not (np.all(np.isfinite(d)) and np.all(d > 0)):
        raise InputError("time must be finite and strictly increasing", channel="t")
    if np.max(np.abs(d - dt)) > 0.01 * dt:
        raise InputError(f"the force estimator needs uniform sampling (median step {dt:.6g} s, "
                         f"steps from {d.min():.6g} to {d.max():.6g} s); resample the log "
                         "(the loader's rate option)", channel="t")
    return dt


def _concat(a: ForceEstimate, b: ForceEstimate) -> ForceEstimate:
    vals = {}
    for f in dataclasses.fields(ForceEstimate):
        x, y = getattr(a, f.name), getattr(b, f.name)
        vals[f.name] = None if x is None else np.concatenate([x, y])
    return ForceEstimate(**vals)


def run(df: pd.DataFrame, meta: dict, options) -> pd.DataFrame:
    """CLI face: est_ force columns on df's rows (``options``: EstimateOptions).

    With ``options.identify_params`` the parameters m, Iz, Lf are identified online in the
    first seconds (:mod:`contactpatch.estimators.parameters`) and used from then on; the
    returned frame's ``attrs["identification"]`` then says what came of it: ``{"m": kg,
    "iz": kg m^2, "lf": m, "lr": m`` (the values used from ``t_freeze``; a step that was not
    excited keeps the believed value) ``, "t_freeze": s, "samples": {step: count}, "notes":
    [str, ...]}`` (notes: the steps that kept the believed value, and why; empty when all
    three were identified).
    """
    where = meta.get("source_file") if isinstance(meta, dict) else None
    check_channels(df, where)
    switch = None
    ident = None
    if options.identify_params:
        from contactpatch.estimators.parameters import identify_parameters

        ident = identify_parameters(df, options.vehicle)
        switch = (ident.t_freeze, ident.vehicle)
    est = estimate_forces(df, options.vehicle, DEFAULT_CONFIG, switch)
    frame = est.to_frame(index=df.index)
    if ident is not None:
        v = ident.vehicle
        frame.attrs["identification"] = {
            "m": float(v.m), "iz": float(v.iz), "lf": float(v.lf), "lr": float(v.lr),
            "t_freeze": float(ident.t_freeze),
            "samples": {str(k): int(n) for k, n in ident.samples.items()},
            "notes": list(ident.notes)}
    return frame


__all__ = ["ForceEstimatorConfig", "ForceEstimator", "ForceEstimate", "ForceSample",
           "estimate_forces",
           "regressor", "vertical_loads", "run", "DEFAULT_CONFIG", "P0_PUBLISHED"]
