"""benchmarks/bench_vehicle.py side by side on two trees, in alternating processes.

Each round runs this tree's bench_vehicle.py once on the other tree's ``src`` and once on this
tree's (each with its own warm numba cache), in turn, so that both see the same machine load;
the figures are the medians over the rounds (each itself a median of ``--repeat``). Then
optionally the cold first ``simulate()`` of each tree (fresh numba cache), also alternating.

    git worktree add /tmp/ref-bench 99daeb8
    python benchmarks/bench_side_by_side.py --ref /tmp/ref-bench [--rounds 3] [--cold]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
TREE = HERE.parent


def _run(tree: Path, cache: str, args: list[str]) -> dict:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as fh:
        out = fh.name
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "NUMBA_CACHE_DIR": cache}
    subprocess.run([sys.executable, str(HERE / "bench_vehicle.py"), "--json", out, *args],
                   env=env, check=True, stdout=subprocess.DEVNULL)
    res = json.loads(Path(out).read_text())
    os.unlink(out)
    return res


def _flat(d: dict, prefix="") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float)):
            out[f"{prefix}{k}"] = float(v)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", required=True, help="the other tree (e.g. a worktree of 99daeb8)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cold", action="store_true")
    ap.add_argument("--json", help="write the medians here")
    a = ap.parse_args()
    trees = {"before": Path(a.ref).resolve(), "after": TREE}
    caches = {k: f"/tmp/nc-side-{k}" for k in trees}
    runs: dict = {k: [] for k in trees}
    for r in range(a.rounds):
        for k, tree in trees.items():
            extra = ["--profile", "--repeat", str(a.repeat)]
            if r < a.rounds - 1:
                extra.append("--no-commonroad")
            runs[k].append(_flat(_run(tree, caches[k], extra)))
            print(f"round {r + 1}: {k} done", flush=True)
    med = {k: {key: float(np.median([x[key] for x in v if key in x]))
               for key in v[-1]} for k, v in runs.items()}
    if a.cold:
        for k, tree in trees.items():
            with tempfile.TemporaryDirectory() as cache:
                env = {**os.environ, "PYTHONPATH": str(tree / "src"), "NUMBA_CACHE_DIR": cache}
                code = ("import time; t0 = time.perf_counter(); "
                        "from contactpatch.bench.simulate import simulate; "
                        "simulate('step-steer'); print(time.perf_counter() - t0)")
                out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                                     capture_output=True, text=True)
                med[k]["cold_first_simulate_s"] = float(out.stdout.split()[-1])
    print(f"{'figure':44s} {'before':>12s} {'after':>12s} {'after/before':>13s}")
    for key in med["after"]:
        b, n = med["before"].get(key), med["after"][key]
        ratio = f"{n / b:13.3f}" if b else ""
        print(f"{key:44s} {b if b is not None else float('nan'):12.5g} {n:12.5g} {ratio}")
    if a.json:
        Path(a.json).write_text(json.dumps({"medians": med, "runs": runs}, indent=1))


if __name__ == "__main__":
    main()
