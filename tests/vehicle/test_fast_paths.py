"""The bench's fast paths against the functions they replace (bench speed, issue 3 §7).

Each fast path claims an equality (bit for bit, or a bounded error); these tests check the
claim on inputs that reach every branch, so that a speed change cannot silently change the
model.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from contactpatch.bench.integrate import _interp_cursor
from contactpatch.tyre import _mf_wheels4 as w4
from contactpatch.tyre.magic_formula import load_tyre, mf_fx_fy
from contactpatch.vehicle import model as md
from contactpatch.vehicle.params import load_vehicle


@pytest.fixture(scope="module")
def tyre_arrays():
    out = {}
    for name in ("sedan", "suv"):
        veh = load_vehicle(name)
        out[name, "zero_shifts"] = load_tyre(veh.tyre_file, overrides=dict(veh.tyre_overrides),
                                             zero_shifts=True).p
        out[name, "file"] = load_tyre(veh.tyre_file).p
    return out


def test_bench_case_holds_for_the_bench_tyres_and_fails_on_any_combined_slip_shift(
        tyre_arrays):
    """The 1e-12 test of test_mf_wheels4 runs both 4-wheel paths only if this split holds
    (the SUV's own file has the shifts; the sedan's file has none)."""
    from contactpatch.tyre import _mf_params as P

    for name in ("sedan", "suv"):
        assert w4.bench_case(tyre_arrays[name, "zero_shifts"]), name
    assert not w4.bench_case(tyre_arrays["suv", "file"])
    for key in ("RHX1", "RHY1", "RHY2", "RVY1", "RVY2"):
        p = tyre_arrays["sedan", "zero_shifts"].copy()
        p[getattr(P, key)] = 0.01
        assert not w4.bench_case(p), key
    p = tyre_arrays["sedan", "zero_shifts"].copy()
    p[P.PKY4] = 1.9
    assert not w4.bench_case(p), "PKY4"


def test_bench_pass_equals_scalar_mf_to_1e12_on_the_bench_tyres(tyre_arrays):
    """bench4_in_buffer (the model's entry point: inputs and forces in one buffer, at an
    offset) against four scalar mf_fx_fy calls, including special points (low speed, zero
    load, beyond FZMAX) that go to the scalar fallback."""
    rng = np.random.default_rng(11)
    worst = 0.0
    for name in ("sedan", "suv"):
        p = tyre_arrays[name, "zero_shifts"]
        t_lo, t_hi = w4.tan_limits(p)
        o = 7
        buf = np.zeros(o + w4.N_WORK)
        for _ in range(400):
            fz = rng.uniform(-200.0, 12000.0, 4)
            kappa = rng.uniform(-1.0, 1.0, 4) * rng.choice([0.02, 0.2, 1.0], 4)
            tana = np.tan(rng.uniform(-0.6, 0.6, 4) * rng.choice([0.03, 0.3, 1.0], 4))
            vx = rng.uniform(-5.0, 45.0, 4) * rng.choice([0.01, 1.0], 4)
            mu = rng.uniform(0.05, 1.3, 4)
            for f, arr in ((w4.F_FZ, fz), (w4.F_KAPPA, kappa), (w4.F_TAN_ALPHA, tana),
                           (w4.F_VX, vx), (w4.F_MU, mu)):
                buf[o + 4 * f:o + 4 * f + 4] = arr
            w4.bench4_in_buffer(p, t_lo, t_hi, buf, o)
            for i in range(4):
                rx, ry = mf_fx_fy(p, fz[i], kappa[i], math.atan(tana[i]), 0.0, vx[i], mu[i])
                fx = buf[o + 4 * w4.F_FX + i]
                fy = buf[o + 4 * w4.F_FY + i]
                scale = max(abs(rx), abs(ry), 1.0)
                worst = max(worst, abs(fx - rx) / scale, abs(fy - ry) / scale)
    assert worst < 1e-12, f"largest difference {worst:.3g} of max(|Fx|, |Fy|, 1 N)"


def test_exp_small_is_within_2e15_relative_of_40_digit_values():
    mpmath.mp.dps = 40
    xs = np.concatenate([np.linspace(-2.0, 2.0, 4001), [-2.5, 3.0, -40.0, 0.0, -0.0]])
    worst = 0.0
    for x in xs:
        ref = mpmath.exp(mpmath.mpf(float(x)))
        worst = max(worst, float(abs((w4.exp_small(float(x)) - ref) / ref)))
    assert worst < 2e-15, f"largest relative error {worst:.3g}"
    assert w4.exp_small(0.0) == 1.0


def test_friction_torque_with_selects_equals_the_branching_form():
    rng = np.random.default_rng(3)
    for _ in range(3000):
        t_other = rng.normal(0.0, 1500.0) * rng.choice([1e-3, 1.0, 10.0])
        omega = rng.normal(0.0, 60.0)
        cap = rng.choice([0.0, rng.uniform(0.0, 3000.0)])
        a = md._friction_torque(t_other, omega, cap, 1.2)
        b = md._friction_torque_sel(t_other, omega, cap, 1.2)
        assert abs(a - b) <= 1e-12 * max(abs(a), 1.0), (t_other, omega, cap, a, b)


def test_relaxation_lengths_of_four_wheels_equal_the_scalar_form(tyre_arrays):
    """Vectorised relaxation lengths (bounded-error exp) against _relaxation4 (math.exp),
    loads from lifted (0 N, far beyond the polynomial's range for none of the tyres) to 3x
    nominal."""
    for key, p in tyre_arrays.items():
        out = np.zeros(md.N_BUF)
        for fz in (np.array([0.0, 50.0, 3000.0, 4000.0]),
                   np.array([8000.0, 12000.0, 20000.0, 1.0])):
            out[10:14] = fz
            md._relaxation_wheels4(p, out)
            for i in range(4):
                sk, sa = md._relaxation4(p, fz, i)
                assert out[md._W_SK + i] == pytest.approx(sk, rel=1e-14, abs=1e-15), key
                assert out[md._W_SA + i] == pytest.approx(sa, rel=1e-14, abs=1e-15), key


def test_cursor_interpolation_equals_numpy_interp_bit_for_bit():
    rng = np.random.default_rng(5)
    for n in (1, 2, 3, 17):
        xp = np.cumsum(rng.uniform(0.01, 1.0, n)) - 0.5
        fp = rng.normal(size=n)
        cur = np.zeros(2, dtype=np.int64)
        increasing = np.linspace(xp[0] - 1.0, xp[-1] + 1.0, 500)
        queries = np.concatenate([increasing, xp, rng.uniform(xp[0] - 1, xp[-1] + 1, 300),
                                  increasing[::-1]])
        for x in queries:
            got = _interp_cursor(float(x), xp, fp, cur, 1)
            ref = float(np.interp(x, xp, fp))
            assert got == ref, (n, x, got, ref)


def test_kinematic_slip_angle_output_equals_atan2_to_1e14():
    """Stage-1 outputs: alpha_kin = atan2(v_wy, |v_wx|) from the fast arctangent, including a
    wheel at standstill (v_wx = 0: +-pi/2 or 0) and reversing."""
    veh = load_vehicle()
    tyre = load_tyre(veh.tyre_file, overrides=dict(veh.tyre_overrides), zero_shifts=True)
    surf = np.array([[1.0, 1.28, 23.99, 0.52, 0.17, 1.17]])
    pp = md.pack_params(veh, tyre.p, surf)
    rng = np.random.default_rng(9)
    worst = 0.0
    for k in range(300):
        x = md.initial_state(veh, 20.0)
        x[md.VX] = rng.choice([rng.normal(0, 30.0), 0.0]) if k % 10 else 0.0
        x[md.VY] = rng.normal(0.0, 2.0) if k % 20 else 0.0
        x[md.R] = rng.normal(0.0, 0.5) if k % 20 else 0.0
        u = np.zeros(md.N_INPUT)
        u[md.U_DELTA] = rng.normal(0.0, 0.1)
        _, out = md.plant_outputs(0.0, x, u, pp)
        c, s = math.cos(u[0]), math.sin(u[0])
        for i in range(4):
            xi, yi = md._wheel_geometry(pp.pv, i)
            ci, si = (c, s) if i < 2 else (1.0, 0.0)
            vbx, vby = x[0] - x[2] * yi, x[1] + x[2] * xi
            ref = math.atan2(-si * vbx + ci * vby, abs(ci * vbx + si * vby))
            # 1e-15 rad absolute: the kernel forms v_wy with fused multiply-adds (a few ulps of
            # a cancelling sum); relative to the angle, the arctangent's 1e-15 and a division
            worst = max(worst, abs(out[18 + i] - ref) / (abs(ref) + 1e-1))
    assert worst < 1e-14, f"largest difference {worst:.3g} of (|alpha| + 0.1 rad)"
