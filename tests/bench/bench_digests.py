"""Digests of bench runs: every manoeuvre (and the tyre models, ABS modes, noise modes and
options that take other paths through the kernel), for the proof that a speed change kept the
results (tests/bench/test_simulate_unchanged.py).

Per case: a SHA-256 of each log column and each raw array (bytes, dtype and shape), and two
weighted sums per column (sum x, sum w x with fixed pseudo-random weights w in [0.5, 1.5]) with
sum |x|. The truth-peak columns (``true_slip_peak_*``, ``true_mu_peak_*``) are left out:
they are checked against the numeric peak instead (they come from a table, 1e-6).

Regenerate (from the commit the speed work started from, 99daeb8, in a scratch worktree, with
a fresh numba cache: a warm cache's history once changed the brush case's digests):

    git worktree add /tmp/ref-bench 99daeb8
    NUMBA_CACHE_DIR=$(mktemp -d) PYTHONPATH=/tmp/ref-bench/src \
        python tests/bench/bench_digests.py --write [case ...]

Cases named after --write replace only those records. drive-cycle did not exist at 99daeb8:
its record was made at 2109c2d (the file's "notes" say so for each such record).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

DIGEST_FILE = Path(__file__).parent / "bench_digests_99daeb8.json"
PEAK_PREFIXES = ("true_slip_peak_", "true_mu_peak_")
RAW_FIELDS = ("t", "x", "u", "out", "abs_active", "wheel_surface", "u_grid", "theta_grid",
              "omega_grid")

CASES: dict[str, tuple[str, dict]] = {
    "step-steer": ("step-steer", {}),
    "brake-lane-change": ("brake-lane-change", {}),
    "mu-split-lane-change": ("mu-split-lane-change", {}),
    "straight-braking": ("straight-braking", {}),
    "split-mu-braking": ("split-mu-braking", {}),
    "steady-circle": ("steady-circle", {}),
    "sine-with-dwell": ("sine-with-dwell", {}),
    "double-lane-change": ("double-lane-change", {}),
    "quasi-static": ("quasi-static", {}),
    "accel-brake": ("accel-brake", {}),
    "drive-cycle": ("drive-cycle", {}),     # recorded at 2109c2d (not in 99daeb8)
    "straight-braking/threshold": ("straight-braking", {"abs": "threshold"}),
    "straight-braking/slip-control": ("straight-braking", {"abs": "slip-control"}),
    "straight-braking/abs-off/snow": ("straight-braking", {"abs": "off", "road": "snow"}),
    "split-mu-braking/threshold": ("split-mu-braking", {"abs": "threshold"}),
    "step-steer/burckhardt": ("step-steer", {"tyre_model": "burckhardt"}),
    "straight-braking/burckhardt": ("straight-braking", {"tyre_model": "burckhardt"}),
    "straight-braking/brush": ("straight-braking", {"tyre_model": "brush", "duration": 4.0}),
    "step-steer/paper-noise": ("step-steer", {"noise": "paper", "seed": 1}),
    "step-steer/no-relaxation": ("step-steer", {"relaxation": False}),
    "double-lane-change/500Hz": ("double-lane-change", {"rate_hz": 500.0}),
    "straight-braking/production": ("straight-braking", {"noise": "production"}),
    "brake-lane-change/suv": ("brake-lane-change", {"vehicle": "suv"}),
}
"""name -> (manoeuvre, simulate keyword arguments)."""


def _weights(n: int) -> np.ndarray:
    return 0.5 + np.random.default_rng(12345).random(n)


def _array_record(a) -> dict:
    a = np.ascontiguousarray(a)
    h = hashlib.sha256()
    h.update(str(a.dtype).encode())
    h.update(str(a.shape).encode())
    h.update(a.tobytes())
    rec = {"sha256": h.hexdigest(), "dtype": str(a.dtype), "shape": list(a.shape)}
    if a.dtype.kind in "fiub" and a.size:
        f = np.asarray(a, dtype=float).reshape(a.shape[0], -1)
        w = _weights(f.shape[0])
        rec["sum"] = [float(v) for v in f.sum(axis=0)]
        rec["wsum"] = [float(v) for v in (w[:, None] * f).sum(axis=0)]
        rec["abssum"] = [float(v) for v in np.abs(f).sum(axis=0)]
    return rec


def run_case(name: str):
    """The SimulationResult of a named case."""
    from contactpatch.bench.simulate import simulate

    man, kw = CASES[name]
    return simulate(man, **dict(kw))


def case_record(res) -> dict:
    """The digests of one run: columns (minus the truth peaks, recorded by name only) and raw."""
    table = res.table
    cols = {}
    for c in table.columns:
        if c.startswith(PEAK_PREFIXES):
            continue
        cols[c] = _array_record(table[c].to_numpy())
    raw = {f: _array_record(getattr(res.raw, f)) for f in RAW_FIELDS
           if getattr(res.raw, f) is not None}
    return {"columns": list(table.columns), "column_digests": cols, "raw": raw}


def machine() -> dict:
    """What the digests depend on (last-bit identity holds on the same CPU and numba)."""
    import llvmlite.binding as llvm
    import numba

    return {"cpu": llvm.get_host_cpu_name(), "numba": numba.__version__,
            "numpy": np.__version__}


def main(argv) -> None:
    if "--write" not in argv:
        print(__doc__)
        return
    names = [a for a in argv if a != "--write"]
    out = json.loads(DIGEST_FILE.read_text()) if names else {"machine": machine(), "cases": {}}
    for name in names or CASES:
        out["cases"][name] = case_record(run_case(name))
        print(name, flush=True)
    DIGEST_FILE.write_text(json.dumps(out, indent=0, sort_keys=True) + "\n")
    print(f"wrote {DIGEST_FILE}")


if __name__ == "__main__":
    main(sys.argv[1:])
