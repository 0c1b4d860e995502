"""The braked-wheel measurement of the speed filter under ABS (private; docs/speed_abs.md).

While braking with an accelerometer, v_hat is ax integrated, with the ax scale error k as a
state (``v' = (1 + k) ax - b``). A braked wheel measures ``v (1 - lambda)`` with its slip
lambda unknown; this module turns the wheel that slips least into a measurement of v whose
variance says how little is known about its slip:

* the friction each wheel uses, from its own dynamics (J domega/dt = -Fx R - T_b, the brake
  torque the ESC estimates, the static load plus the longitudinal load transfer)::

      mu_i = (T_b,i + J domega_i/dt) / (R_i Fz_i),   Fz_i = m (g l_other - h a) / (2 L)

* its slip predicted from the pre-peak slope of the curve, ``lambda_i = slip0 + mu_i /
  stiff_brake``, with an sd that grows with the slip activity, ``sd_slip0 + sd_slip_mu mu_i``;
* the wheel with the smallest variance among those with ``-mu_gate/2 < mu_i <
  min(mu_gate, mu_frac |a|/g)`` (a wheel that uses more friction, absolutely or against what
  the car uses, may be near or past its peak: no information) gives
  ``z = v_i / (1 - lambda_i)``, ``R = r_brake + (sd_lambda v)^2``.

One always-inlined piece, :func:`brake_measurement`; the filter update is in _speed_kernels.
"""

from __future__ import annotations

from contactpatch._jit import formula

G = 9.81
"""Gravity [m/s^2] of the load model."""


@formula
def brake_measurement(vi, ok, wacc, brake, scale, v, acc, g, p):
    """(z [m/s], R [(m/s)^2], sel) of the least-slipping braked wheel; sel -1 when none
    qualifies (then R is 0 and z meaningless).

    vi: the four wheels referred to the CoG [m/s]; ok: present; wacc: their smoothed
    circumferential accelerations domega R [m/s^2]; brake: brake torques [N m]; scale: radius
    scales [-]; v: the predicted speed [m/s]; acc: the car's acceleration estimate [m/s^2];
    g: Geometry; p: Params."""
    wb = g.lf + g.lr
    fz_front = max(g.m * (G * g.lr - g.h * acc) / (2.0 * wb), 0.1 * g.m)
    fz_rear = max(g.m * (G * g.lf + g.h * acc) / (2.0 * wb), 0.1 * g.m)
    mu_max = min(p.mu_gate, p.mu_frac * abs(acc) / G)
    best_r = 0.0
    best_z = 0.0
    sel = -1
    for i in range(4):
        if not ok[i]:
            continue
        rad = g.r_nom * scale[i]
        fz = fz_front if i < 2 else fz_rear
        mu = (brake[i] + g.jw * wacc[i] / rad) / (rad * fz)
        if mu >= mu_max or mu <= -0.5 * p.mu_gate:
            continue
        mu_pos = max(mu, 0.0)
        lam = p.slip0 + mu_pos / p.stiff_brake
        sd_lam = p.sd_slip0 + p.sd_slip_mu * mu_pos
        r = p.r_brake + (sd_lam * v) ** 2
        if sel < 0 or r < best_r:
            sel = i
            best_r = r
            best_z = vi[i] / (1.0 - lam)
    return best_z, best_r, sel


@formula
def slip_corrected(vi, tnet, acc, scale, g, p):
    """The four wheels divided by (1 + kappa_i), their slip predicted from the tyre force the
    wheel torques ask for (outside braking): Fx_i / Fz_i = (T_drive - T_brake)/(R Fz_i)
    - J acc / (R^2 Fz_i) - f_roll, kappa_i = (Fx_i / Fz_i) / c_slip (the pre-peak slope; a
    driven wheel at cruise slips ~0.2-0.3 %, a free-rolling one -0.065 %: on an all-wheel-drive
    car no wheel rolls freely, so the mean of the four is high by the traction slip otherwise).

    vi: wheel speeds referred to the CoG [m/s]; tnet: drive minus brake torque [N m];
    acc: the car's acceleration [m/s^2] (the wheels' domega R in steady running)."""
    wb = g.lf + g.lr
    fz_front = max(g.m * (G * g.lr - g.h * acc) / (2.0 * wb), 0.1 * g.m)
    fz_rear = max(g.m * (G * g.lf + g.h * acc) / (2.0 * wb), 0.1 * g.m)
    out0 = vi[0]
    out1 = vi[1]
    out2 = vi[2]
    out3 = vi[3]
    for i in range(4):
        rad = g.r_nom * scale[i]
        fz = fz_front if i < 2 else fz_rear
        mux = (tnet[i] - g.jw * acc / rad) / (rad * fz) - g.f_roll
        k = max(min(mux / p.c_slip, 0.05), -0.05)
        if i == 0:
            out0 = vi[0] / (1.0 + k)
        elif i == 1:
            out1 = vi[1] / (1.0 + k)
        elif i == 2:
            out2 = vi[2] / (1.0 + k)
        else:
            out3 = vi[3] / (1.0 + k)
    return (out0, out1, out2, out3)
