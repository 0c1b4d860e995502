"""bench/batch.py: a list of cases on threads gives, bit for bit, the lone runs' results."""

from __future__ import annotations

import numpy as np

from contactpatch.bench.batch import run_batch, simulate_batch
from contactpatch.bench.integrate import run
from contactpatch.bench.simulate import simulate

CASES = [("step-steer", {"duration": 2.0, "amplitude": 0.02}),
         ("straight-braking", {"duration": 2.5}),
         ("step-steer", {"duration": 1.0, "amplitude": 0.04, "tyre_model": "burckhardt"}),
         "double-lane-change"]


def _same_raw(a, b):
    for f in ("t", "x", "u", "out", "abs_active", "wheel_surface", "u_grid", "theta_grid",
              "omega_grid"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


def test_simulate_batch_equals_lone_runs():
    batch = simulate_batch(CASES, workers=2)
    assert len(batch) == len(CASES)
    for case, got in zip(CASES, batch, strict=True):
        name, kw = (case, {}) if isinstance(case, str) else case
        lone = simulate(name, **kw)
        assert list(got.table.columns) == list(lone.table.columns)
        assert np.array_equal(got.table.to_numpy(), lone.table.to_numpy())
        _same_raw(got.raw, lone.raw)


def test_run_batch_equals_lone_runs():
    from contactpatch.bench.manoeuvres import build

    base = simulate("step-steer", duration=2.0)
    cases = []
    for amp in (0.01, 0.02, 0.03):
        scn = build("step-steer", duration=2.0, amplitude=amp)
        cases.append({"x0": base.raw.x[0], "duration": 2.0, "rate_hz": 1000.0,
                      "plant_params": base.plant, "road": base.road,
                      "ctrl": _ctrl(scn), "tables": scn.tables()})
    got = run_batch(cases, workers=3)
    for c, g in zip(cases, got, strict=True):
        _same_raw(g, run(**c))
    assert not np.array_equal(got[0].x, got[2].x)       # the cases differ


def _ctrl(scn):
    from contactpatch.bench.simulate import _controls
    from contactpatch.vehicle.params import load_vehicle

    return _controls(scn, load_vehicle(), {})


def test_empty_batch():
    assert simulate_batch([]) == [] and run_batch([]) == []


def test_batch_runs_cases_at_once(monkeypatch):
    """Two workers have two runs in flight at once (a serial batch, e.g. ``_workers`` giving
    1, fails: the in-flight count never exceeds 1)."""
    import threading

    from contactpatch.bench import batch

    lock, state = threading.Lock(), {"now": 0, "most": 0}
    both = threading.Barrier(2, timeout=5)

    def counted(**kw):
        with lock:
            state["now"] += 1
            state["most"] = max(state["most"], state["now"])
        try:
            both.wait()                      # returns only when two runs are in flight
        except threading.BrokenBarrierError:
            pass
        try:
            return run(**kw)
        finally:
            with lock:
                state["now"] -= 1

    monkeypatch.setattr(batch, "run", counted)
    from contactpatch.bench.manoeuvres import build

    base, scn = simulate("step-steer", duration=0.5), build("step-steer", duration=0.5)
    case = {"x0": base.raw.x[0], "duration": 0.5, "rate_hz": 1000.0,
            "plant_params": base.plant, "road": base.road, "ctrl": _ctrl(scn),
            "tables": scn.tables()}
    batch.run_batch([case, case], workers=2)
    assert state["most"] == 2


def test_kernel_releases_the_gil():
    """While the integration kernel runs in one thread, a Python thread keeps ticking (1 ms
    sleeps): with the GIL held it could not run at all until the kernel returned. Also: the
    peak table's and the log gather's kernels are compiled nogil (simulate_batch's threads)."""
    import threading
    import time

    from contactpatch.bench import _log_table, _peak_table, integrate
    from contactpatch.bench.manoeuvres import build

    for k in (integrate._run, _peak_table._fill, _peak_table._lookup, _peak_table._refine,
              _log_table._gather):
        assert k.targetoptions.get("nogil"), k
    base = simulate("step-steer", duration=1.0)
    scn = build("step-steer", duration=8.0)
    case = {"x0": base.raw.x[0], "duration": 8.0, "rate_hz": 1000.0,
            "plant_params": base.plant, "road": base.road, "ctrl": _ctrl(scn),
            "tables": scn.tables()}
    run(**case)                                        # compiled, warm
    ticks, done = [], threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=tick)
    th.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    run(**case)
    t1 = time.perf_counter()
    done.set()
    th.join()
    inside = sum(t0 < t < t1 for t in ticks)
    assert inside >= 10, f"{inside} ticks during a {1e3 * (t1 - t0):.0f} ms kernel"
