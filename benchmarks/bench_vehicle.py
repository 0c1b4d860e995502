"""Real-time factor of the bench, side by side with commonroad-vehicle-models.

Runs, in one process, a 10 s manoeuvre at 1 kHz:

* contactpatch: the RK4 kernel with MF tyres, relaxation, load transfer and the controllers in
  the loop (``integrate.run``), and the whole ``simulate()`` (kernel + per-sample friction-peak
  truth + table); a single run and a batch of runs (sequential on one core, and the kernel
  batch on a 2-thread pool: the kernel releases the GIL);
* commonroad-vehicle-models (PyPI ``vehiclemodels``, vehicle 1 = the same Ford Escort and
  PAC2002 tyre): its multi-body model ``vehicle_dynamics_mb`` with the same fixed-step RK4 at
  1 kHz (timed on ``--mb-seconds`` simulated seconds and scaled to 10 s: it is pure Python),
  and its single-track drift model ``vehicle_dynamics_std`` with ``scipy.integrate.odeint``.

``--profile`` adds where a step's time goes: the plant right-hand side per call (stage 1 with
the outputs, stages 2-4 without), the 4-wheel MF pass alone, the controllers and recording
(kernel minus 4 right-hand sides), and a fixed reference workload (40 000 scalar MF calls)
timed in the same run, so that figures taken under different machine loads can be compared
as ratios.

Also a batch of ``--short`` short cases (1 s each) against one long run of the same total
simulated time: per-core throughput = simulated s / CPU s of the process (all threads), and
the wall time on a thread pool (bench/batch.py; at the commit before it, the same pool).

Prints wall times and CPU times (median of ``--repeat``; the machine is shared, so the CPU
time of the measuring thread, ``time.thread_time``, is the figure to compare), real-time
factors (simulated s / s), the ratios and the load average; ``--json`` writes them.
``--cold`` measures the first ``simulate()`` in a fresh process with an empty numba cache.
Side by side with another tree: benchmarks/bench_side_by_side.py. Targets: >= 500x real time
single run on one core; >= 50x faster than commonroad MB at the same step; simulate() within
10 % of the kernel; a step <= 1.5x its four 4-wheel MF passes; batch per-core throughput
>= 0.9x the long run's.

Measurements (machine, load, figures before/after each speed change): docs/notes/bench_vehicle.md.

    python benchmarks/bench_vehicle.py [--batch 8] [--short 16] [--mb-seconds 0.5] [--profile]
        [--repeat 5] [--json out.json] [--cold]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

T_SIM = 10.0
RATE = 1000.0


def _best(fn, repeat):
    """Median thread CPU time [s] of fn over repeat calls (the wall time is kept in _WALL)."""
    cpu, wall = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.thread_time()
        fn()
        cpu.append(time.thread_time() - c0)
        wall.append(time.perf_counter() - w0)
    _WALL.append(float(np.median(wall)))
    return float(np.median(cpu))


_WALL: list = []


def _pool_map(fn, items, workers):
    """This tree's batch runner (bench/batch.py), or at the commit before the same pool."""
    try:
        from contactpatch.bench.batch import _map
    except ImportError:
        _map = None
    if _map is not None:
        return _map(fn, items, workers)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(fn, items))


def batch_throughput(n_short: int, repeat: int, t_short: float = 1.0):
    """(per-core throughput of n_short runs of t_short s on threads / that of one run of
    n_short t_short s, wall [s] of the batch on 2 threads, CPU [s] of the batch, CPU [s] of the
    long run): kernel via integrate.run and simulate(); CPU = the process's (all threads)."""
    from contactpatch.bench.integrate import run
    from contactpatch.bench.manoeuvres import build
    from contactpatch.bench.simulate import _controls, simulate
    from contactpatch.vehicle.params import load_vehicle

    probe = simulate("step-steer", duration=t_short)
    pp, road, x0 = probe.plant, probe.road, probe.raw.x[0]
    veh = load_vehicle()
    t_long = n_short * t_short
    long_scn = build("step-steer", duration=t_long)
    long_case = (long_scn.tables(), _controls(long_scn, veh, {}), t_long)
    amps = np.linspace(0.01, 0.04, n_short)
    shorts = []
    for a in amps:
        scn = build("step-steer", duration=t_short, amplitude=float(a))
        shorts.append((scn.tables(), _controls(scn, veh, {}), t_short))

    def kern(case):
        return run(x0, case[2], RATE, pp, road, case[1], case[0])

    def sim(a):
        return simulate("step-steer", duration=t_short if a is not None else t_long,
                        amplitude=0.02 if a is None else float(a))

    out = {}
    for label, fn, long_item, items in (("kernel", kern, long_case, shorts),
                                        ("simulate", sim, None, list(amps))):
        cpu_l, cpu_b, wall_b = [], [], []
        for _ in range(repeat):
            c0 = time.process_time()
            fn(long_item)
            cpu_l.append(time.process_time() - c0)
            c0, w0 = time.process_time(), time.perf_counter()
            _pool_map(fn, items, 2)
            cpu_b.append(time.process_time() - c0)
            wall_b.append(time.perf_counter() - w0)
        cl, cb, wb = (float(np.median(v)) for v in (cpu_l, cpu_b, wall_b))
        out[label] = {"per_core_ratio": cl / cb, "batch_wall_s": wb, "batch_cpu_s": cb,
                      "long_cpu_s": cl, "sim_s": t_long}
    return out


def contactpatch_runs(batch: int, repeat: int):
    from contactpatch.bench.integrate import run
    from contactpatch.bench.manoeuvres import build
    from contactpatch.bench.simulate import simulate

    probe = simulate("step-steer", duration=T_SIM)      # compiles / loads the caches
    pp, road = probe.plant, probe.road
    scn = build("step-steer", duration=T_SIM)
    from contactpatch.bench.simulate import _controls
    from contactpatch.vehicle.params import load_vehicle

    veh = load_vehicle()
    ctrl = _controls(scn, veh, {})
    x0 = probe.raw.x[0]
    tables = scn.tables()
    kernel, full = [], []
    for _ in range(repeat):        # interleaved: the two see the same machine load
        kernel.append(_best(lambda: run(x0, T_SIM, RATE, pp, road, ctrl, tables), 1))
        full.append(_best(lambda: simulate("step-steer", duration=T_SIM), 1))
    kernel, full = float(np.median(kernel)), float(np.median(full))
    amps = np.linspace(0.01, 0.04, batch)

    def batch_kernel():
        for a in amps:
            b = build("step-steer", duration=T_SIM, amplitude=float(a))
            run(x0, T_SIM, RATE, pp, road, ctrl, b.tables())

    def batch_full():
        for a in amps:
            simulate("step-steer", duration=T_SIM, amplitude=float(a))

    scenarios = [build("step-steer", duration=T_SIM, amplitude=float(a)).tables() for a in amps]

    def batch_threads():
        # the kernel is nogil: a thread pool runs the batch on several cores
        _pool_map(lambda tb: run(x0, T_SIM, RATE, pp, road, ctrl, tb), scenarios, 2)

    bk, bf = _best(batch_kernel, repeat), _best(batch_full, repeat)
    _best(batch_threads, repeat)
    return kernel, full, bk, bf, _WALL[-1]


def _borrowed_intrinsic():
    """numba intrinsic: the array without an owner reference (a null meminfo: numba's reference
    counting then does no atomic operation). The same as contactpatch.bench._borrow.borrowed,
    defined here so that the loops below are the same on a tree without that module."""
    from numba.core import cgutils, types
    from numba.extending import intrinsic

    @intrinsic
    def borrowed(typingctx, arr):
        if not isinstance(arr, types.Array):
            return None

        def codegen(context, builder, sig, args):
            src = context.make_array(arr)(context, builder, value=args[0])
            dst = context.make_array(arr)(context, builder)
            dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
            dst.parent = cgutils.get_null_value(dst.parent.type)
            for f in ("nitems", "itemsize", "data", "shape", "strides"):
                setattr(dst, f, getattr(src, f))
            return dst._getvalue()

        return arr(arr), codegen

    return borrowed


def profile(repeat: int):
    """(rhs with outputs [s], rhs stage [s], MF 4-wheel pass [s], kernel per step [s],
    reference [s]) per call: where a step's time goes.

    The tight loops hand the plant and the MF pass borrowed arrays (no reference counting, as
    the kernel's step does since bench/_borrow.py), so that their figures are the functions'
    own cost, not numba's call overhead of the loop."""
    from contactpatch._jit import kernel as compiled
    from contactpatch.bench.integrate import run
    from contactpatch.bench.manoeuvres import build
    from contactpatch.bench.simulate import _controls, simulate
    from contactpatch.tyre import _mf_wheels4 as w4
    from contactpatch.tyre.magic_formula import mf_fx_fy
    from contactpatch.vehicle import model as md
    from contactpatch.vehicle.params import load_vehicle

    res = simulate("step-steer", duration=T_SIM)
    pp = res.plant
    xs, us = res.raw.x, res.raw.u
    borrowed = _borrowed_intrinsic()

    @compiled
    def rhs_loop(xs, us, pv, tp, surf, n, outputs):
        dx_o = np.zeros(md.N_STATE)
        out_o = np.zeros(md.N_BUF)
        ws_o = np.zeros(4, dtype=np.int64)
        dx, out, ws = borrowed(dx_o), borrowed(out_o), borrowed(ws_o)
        xs, us, pv = borrowed(xs), borrowed(us), borrowed(pv)
        tp, surf = borrowed(tp), borrowed(surf)
        acc = 0.0
        for k in range(n):
            j = k % xs.shape[0]
            md._rhs_full(0.0, xs[j], us[j], pv, tp, surf, ws, dx, out, outputs)
            acc += dx[0]
        return acc + dx_o[0] + out_o[0] + ws_o[0]        # (the owners live to here)

    @compiled
    def mf_loop(xs, tp, t_lo, t_hi, n):
        own = (np.zeros(w4.N_WORK), np.ones(4), np.ones(4), np.ones(4), np.ones(4),
               np.ones(4), np.ones(4), np.ones(4))
        buf, fz, kap, tana = borrowed(own[0]), borrowed(own[1]), borrowed(own[2]), borrowed(own[3])
        v, mu, fx, fy = borrowed(own[4]), borrowed(own[5]), borrowed(own[6]), borrowed(own[7])
        xs, tp = borrowed(xs), borrowed(tp)
        acc = 0.0
        for k in range(n):
            j = k % xs.shape[0]
            for i in range(4):
                fz[i] = 3500.0 + 100.0 * xs[j, md.AYL] * (i - 1.5)
                kap[i] = xs[j, md.KAPPA + i]
                tana[i] = xs[j, md.TANA + i]
                v[i] = xs[j, md.VX]
            w4.fx_fy_wheels4_bench(tp, t_lo, t_hi, fz, kap, tana, v, mu, buf, fx, fy)
            acc += fx[0] + fy[1]
        return acc + own[0][0] + own[7][0]              # (the owners live to here)

    @compiled
    def reference(p, n):
        acc = 0.0
        for k in range(n):
            fx, fy = mf_fx_fy(p, 4000.0 + k % 7, -0.01 * (k % 5), 0.02, 0.0, 25.0, 1.0)
            acc += fx + fy
        return acc

    n = 40000
    t_lo, t_hi = w4.tan_limits(pp.tp)
    rhs_loop(xs, us, pp.pv, pp.tp, pp.surf, 10, True)
    rhs_loop(xs, us, pp.pv, pp.tp, pp.surf, 10, False)
    mf_loop(xs, pp.tp, t_lo, t_hi, 10)
    reference(pp.tp, 10)
    scn = build("step-steer", duration=T_SIM)
    ctrl = _controls(scn, load_vehicle(), {})
    tables = scn.tables()
    kernel = _best(lambda: run(xs[0], T_SIM, RATE, pp, res.road, ctrl, tables), repeat)
    return (_best(lambda: rhs_loop(xs, us, pp.pv, pp.tp, pp.surf, n, True), repeat) / n,
            _best(lambda: rhs_loop(xs, us, pp.pv, pp.tp, pp.surf, n, False), repeat) / n,
            _best(lambda: mf_loop(xs, pp.tp, t_lo, t_hi, n), repeat) / n,
            kernel / (T_SIM * RATE + 1),
            _best(lambda: reference(pp.tp, n), repeat))


def _rk4(f, x0, u, p, h, n):
    x = np.array(x0, dtype=float)
    for _ in range(n):
        k1 = np.asarray(f(x, u, p))
        k2 = np.asarray(f(x + 0.5 * h * k1, u, p))
        k3 = np.asarray(f(x + 0.5 * h * k2, u, p))
        k4 = np.asarray(f(x + h * k3, u, p))
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def commonroad_runs(mb_seconds: float):
    from scipy.integrate import odeint
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.init_std import init_std
    from vehiclemodels.parameters_vehicle1 import parameters_vehicle1
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
    from vehiclemodels.vehicle_dynamics_std import vehicle_dynamics_std

    p = parameters_vehicle1()
    init = [0.0, 0.0, 0.0, 27.78, 0.0, 0.0, 0.0]     # x, y, steer, v, yaw, yaw rate, slip
    u = [0.02, 0.0]                                   # steering velocity [rad/s], accel
    x0_mb = init_mb(init, p)
    n = int(round(mb_seconds * RATE))
    t0 = time.thread_time()
    _rk4(vehicle_dynamics_mb, x0_mb, u, p, 1.0 / RATE, n)
    mb = (time.thread_time() - t0) * T_SIM / mb_seconds
    x0_std = init_std(init, p)
    t_grid = np.arange(0.0, T_SIM + 0.5 / RATE, 1.0 / RATE)
    t0 = time.thread_time()
    odeint(lambda x, t: vehicle_dynamics_std(x, u, p), x0_std, t_grid)
    std = time.thread_time() - t0
    return mb, std


def cold_compile() -> float:
    """Wall time [s] of the first simulate() of a fresh process with an empty numba cache."""
    code = ("import time; t0 = time.perf_counter(); "
            "from contactpatch.bench.simulate import simulate; simulate('step-steer'); "
            "print(time.perf_counter() - t0)")
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=8, help="runs in the batch")
    ap.add_argument("--short", type=int, default=16, help="short (1 s) cases in the batch")
    ap.add_argument("--repeat", type=int, default=5, help="median of N")
    ap.add_argument("--mb-seconds", type=float, default=0.5,
                    help="simulated seconds of the commonroad MB run (scaled to 10 s)")
    ap.add_argument("--profile", action="store_true", help="also print where a step goes")
    ap.add_argument("--no-commonroad", action="store_true", help="skip the commonroad runs")
    ap.add_argument("--cold", action="store_true", help="also time a cold first simulate()")
    ap.add_argument("--json", help="write the figures to this JSON file")
    a = ap.parse_args()
    res: dict = {}
    if a.profile:
        rhs_out, rhs_stage, mf4, step, ref = profile(a.repeat)
        res["profile_ns"] = {"rhs_stage1": rhs_out * 1e9, "rhs_stage": rhs_stage * 1e9,
                             "mf4": mf4 * 1e9, "step": step * 1e9,
                             "rest": (step - rhs_out - 3 * rhs_stage) * 1e9,
                             "step_over_4mf": step / (4 * mf4), "reference_ms": ref * 1e3}
        print("profile (per call, median of N, thread CPU time)")
        print(f"  plant rhs, stage 1 (with outputs)     {rhs_out * 1e9:8.0f} ns")
        print(f"  plant rhs, stages 2-4                 {rhs_stage * 1e9:8.0f} ns")
        print(f"    of which the 4-wheel MF pass        {mf4 * 1e9:8.0f} ns")
        print(f"  kernel per RK4 step                   {step * 1e9:8.0f} ns "
              f"({step / (4 * mf4):.2f}x its four MF passes)")
        print(f"  rest: controllers, road, recording, RK4 sums, in-loop cost beyond the tight "
              f"loops above {(step - rhs_out - 3 * rhs_stage) * 1e9:8.0f} ns")
        print(f"  reference: 40 000 scalar MF calls     {ref * 1e3:8.2f} ms "
              f"(kernel step / reference = {step / ref * 1e3:.3f} per mille)")
    kernel, full, bk, bf, bt = contactpatch_runs(a.batch, a.repeat)
    res.update({"kernel_s": kernel, "simulate_s": full, "batch_kernel_s": bk / a.batch,
                "batch_simulate_s": bf / a.batch, "batch_threads_wall_s": bt / a.batch,
                "simulate_over_kernel": full / kernel})
    rows = [
        ("contactpatch kernel, single 10 s run", kernel),
        ("contactpatch simulate(), single 10 s run", full),
        (f"contactpatch kernel, batch of {a.batch} (per run)", bk / a.batch),
        (f"contactpatch simulate(), batch of {a.batch} (per run)", bf / a.batch),
        (f"kernel, batch of {a.batch}, 2 threads (wall per run)", bt / a.batch),
    ]
    if not a.no_commonroad:
        mb, std = commonroad_runs(a.mb_seconds)
        res.update({"commonroad_mb_s": mb, "commonroad_std_s": std})
        rows += [("commonroad MB, RK4 1 kHz (scaled to 10 s)", mb),
                 ("commonroad STD drift model, odeint", std)]
    print(f"{'10 s manoeuvre at 1 kHz':52s} {'CPU [ms]':>10s} {'x real time':>12s}")
    for label, t in rows:
        print(f"{label:52s} {t * 1e3:10.1f} {T_SIM / t:12.0f}")
    print(f"simulate() / kernel: {full / kernel:.3f}")
    if not a.no_commonroad:
        print(f"ratio commonroad MB / contactpatch kernel:      {mb / kernel:8.1f}x")
        print(f"ratio commonroad MB / contactpatch simulate():  {mb / full:8.1f}x")
        print(f"ratio commonroad STD odeint / contactpatch kernel: {std / kernel:5.1f}x")
    bt16 = batch_throughput(a.short, a.repeat)
    res["batch_short"] = bt16
    for label, r in bt16.items():
        print(f"batch of {a.short} x 1 s ({label}) on 2 threads: per-core throughput "
              f"{r['per_core_ratio']:.3f}x the {r['sim_s']:g} s run's; wall "
              f"{r['batch_wall_s'] * 1e3:.1f} ms = {r['sim_s'] / r['batch_wall_s']:.0f}x real "
              f"time (CPU {r['batch_cpu_s'] * 1e3:.1f} ms; long run CPU "
              f"{r['long_cpu_s'] * 1e3:.1f} ms)")
    if a.cold:
        res["cold_first_simulate_s"] = cold_compile()
        print(f"cold first simulate() (fresh numba cache): {res['cold_first_simulate_s']:.1f} s")
    res["loadavg"] = list(os.getloadavg())
    print("load average: " + " ".join(f"{v:.2f}" for v in os.getloadavg()))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)


if __name__ == "__main__":
    main()
