"""Prediction and update of the speed filter's 3-state Kalman filter (private; _speed_kernels).

x = [v, b, s]: v the speed [m/s]; b the accelerometer bias [m/s^2] (without ax: the
acceleration); s the third state, which is the driven wheels' traction slip d [-] in steady
driving and the accelerometer's scale error k [-] while braking under the ABS mode
(``SpeedConfig.abs_wheels``; docs/speed_abs.md). P is stored as its upper triangle
(p00, p01, p02, p11, p12, p22). Always-inlined pieces with filterpy's symbols.
"""

from __future__ import annotations

from contactpatch._jit import formula


@formula
def _predict(x, P, u, dt, has_ax, kmode, p):
    """x = F x + B u, P = F P F^T + Q, with P = (p00, p01, p02, p11, p12, p22).

    With ax: F = [[1, -dt, f02], [0, 1, 0], [0, 0, 1]], B u = [u dt, 0, 0] with u the ax
    integrated over the step, Q = diag(q_v, q_b, q_s) dt; f02 = 0 and q_s = q_d (s = d), or
    in the braking mode (``kmode``: s = k, ``v += ((1 + k) u - b) dt``) f02 = u dt and
    q_s = q_k. Without: x = [v, a, d], F = [[1, dt, 0], [0, 1, 0], [0, 0, 1]],
    Q = diag(0, q_a, q_d) dt."""
    v, b, s = x
    p00, p01, p02, p11, p12, p22 = P
    if has_ax:
        f02 = u * dt if kmode else 0.0
        v = v + ((1.0 + s) * u - b) * dt if kmode else v + (u - b) * dt
        f01 = -dt
        n00 = (p00 + 2.0 * f01 * p01 + 2.0 * f02 * p02 + f01 * f01 * p11
               + 2.0 * f01 * f02 * p12 + f02 * f02 * p22 + p.q_v * dt)
        n01 = p01 + f01 * p11 + f02 * p12
        n02 = p02 + f01 * p12 + f02 * p22
        n11 = p11 + p.q_b * dt
        q_s = p.q_k if kmode else p.q_d
    else:
        v = v + b * dt
        n00 = p00 + 2.0 * dt * p01 + dt * dt * p11
        n01 = p01 + dt * p11
        n02 = p02 + dt * p12
        n11 = p11 + p.q_a * dt
        q_s = p.q_d
    return (v, b, s), (n00, n01, n02, n11, p12, p22 + q_s * dt)


@formula
def _update_scalar(x, P, h0, h2, y, R):
    """Kalman update of x = [x0, x1, x2] by one scalar measurement with H = [h0, 0, h2]:
    S = H P H^T + R, x += P H^T y / S, P -= P H^T H P / S."""
    x0, x1, x2 = x
    p00, p01, p02, p11, p12, p22 = P
    g0 = p00 * h0 + p02 * h2            # P H^T
    g1 = p01 * h0 + p12 * h2
    g2 = p02 * h0 + p22 * h2
    S = h0 * g0 + h2 * g2 + R
    f = y / S
    return ((x0 + g0 * f, x1 + g1 * f, x2 + g2 * f),
            (p00 - g0 * g0 / S, p01 - g0 * g1 / S, p02 - g0 * g2 / S, p11 - g1 * g1 / S,
             p12 - g1 * g2 / S, p22 - g2 * g2 / S))


@formula
def _update_frozen_bias(x, P, y, R):
    """Update by z = v + noise (H = [1, 0, 0]) with the bias frozen: the suboptimal gain
    K = [p00/S, 0, p02/S] (v and the third state learn, b does not: a slipping wheel must not
    be explained as accelerometer bias) and the Joseph form P = A P A^T + K R K^T,
    A = I - K H."""
    v, b, s = x
    p00, p01, p02, p11, p12, p22 = P
    S = p00 + R
    K0 = p00 / S
    K2 = p02 / S
    a0 = 1.0 - K0
    return ((v + K0 * y, b, s + K2 * y),
            (a0 * a0 * p00 + K0 * K0 * R, a0 * p01,
             a0 * (p02 - K2 * p00) + K0 * K2 * R, p11, p12 - K2 * p01,
             p22 - 2.0 * K2 * p02 + K2 * K2 * p00 + K2 * K2 * R))


@formula
def _update(x, P, z, R, nok, frozen_bias, steady_drive, z_d, R_d):
    """(x, P) after the wheel measurement z (H = [1, 0, 0]).

    No wheel: predict only. Frozen bias (braking with ax, or below V_GATE): see
    :func:`_update_frozen_bias` (the third state has no correlation with v outside the
    braking mode, so it is not moved there). Steady driving: two scalar updates of [v, b, d],
    z (H = [1, 0, 0]), then the driven wheels' mean z_d = v (1 + d) linearised at d
    (H = [1 + d, 0, v], variance R_d). Otherwise the standard update of [v, b]."""
    v, b, d = x
    p00, p01, p02, p11, p12, p22 = P
    S = p00 + R
    K0 = p00 / S
    y = z - v
    if nok == 0:
        return x, P
    if frozen_bias:
        return _update_frozen_bias(x, P, y, R)
    if steady_drive:
        x, P = _update_scalar(x, P, 1.0, 0.0, y, R)
        v, b, d = x
        return _update_scalar(x, P, 1.0 + d, v, z_d - v * (1.0 + d), R_d)
    K1 = p01 / S
    return ((v + K0 * y, b + K1 * y, d),
            ((1.0 - K0) * p00, (1.0 - K0) * p01, p02, p11 - K1 * p01, p12, p22))
