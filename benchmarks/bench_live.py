"""``contactpatch live``: latency distribution, CPU per task step and per frame, and the largest
sustainable frame rate on one core.

Three measurements on the production-profile sample log (examples/logs/
esc_brake_lane_change_production.asc, 401 frames/s of 5 messages, looped), all families, four
wheels, 200 Hz task:

1. **CPU cost** (``time.process_time``, independent of the machine's load): the engine driven
   directly in bus time (no bus, no threads) over ``--cpu-seconds`` of bus time; then the
   frames alone (decode and store), the steps alone (estimators on held values) and one
   python-can ``recv`` of the virtual bus. The largest sustainable frame rate on one core is
   ``(1 - rate_hz * step_cpu) / (frame_cpu + recv_cpu)``.
2. **Real time** (``--realtime-seconds`` of wall time, speed 1, wall clock, the replay thread
   on the virtual bus, Parquet output): latency from frame arrival to estimate, p50 / p90 /
   p99 / max; the step computation; overruns; stale gaps; the process's CPU per bus second
   (the fraction of one core it needs). The load average is printed: on a shared machine the
   wall-clock figures include the time the process waits for a core.
3. **Scaled replay** at ``--speeds``: the same at 2x, 4x ... bus time per wall second, to
   find where overruns start (the frame rate is 401 x speed).
4. **Largest sustainable frame rate, measured** (``--frame-rates``): the process pinned to one
   core (``os.sched_setaffinity``), speed 1, 200 Hz task, wall clock; the log's 401 frames/s
   plus extra frames (copies of the log's mapped frames, so each is decoded) at each rate,
   served by an in-loop synthetic bus (a precomputed schedule; no sender thread competes for
   the core, as a CAN adapter would not). A rate is sustained when at most 1 % of the steps
   overrun and the frames are taken as they come (backlog at the end < 50 ms of frames). The
   formula ``(1 - rate_hz * step_cpu) / (frame_cpu + recv_cpu)`` of (1) is printed beside it
   as the CPU-only ceiling, not as the result.

    python benchmarks/bench_live.py                                  # 20 s CPU run, 30 s real time
    python benchmarks/bench_live.py --cpu-seconds 600 --realtime-seconds 600   # the 10-min run
    python benchmarks/bench_live.py --rt-priority 10     # also under SCHED_FIFO (as root)
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "examples" / "logs" / "esc_brake_lane_change_production.asc"
MAP = ROOT / "examples" / "channel_maps" / "contactpatch_esc_production_can.toml"


def looped_frames(seconds: float):
    """(bus time [s], message) of the log repeated to ``seconds``."""
    import can

    frames = list(can.LogReader(str(LOG)))
    ts = np.array([m.timestamp for m in frames]) - frames[0].timestamp
    period = ts[-1] + 0.01
    out = []
    lap = 0
    while lap * period < seconds:
        out += [(lap * period + t, m) for t, m in zip(ts, frames, strict=True)
                if lap * period + t <= seconds]
        lap += 1
    return out


def cpu_cost(seconds: float) -> dict:
    from contactpatch.live.decode import LiveDecoder
    from contactpatch.live.engine import LiveConfig, LiveEngine

    dec = LiveDecoder(None, MAP)
    frames = looped_frames(seconds)
    eng = LiveEngine(dec, config=LiveConfig(compensate=True))
    n_steps = int(seconds * 200)
    c0 = time.process_time()
    i = 0
    for k in range(n_steps):
        t = k * eng.dt
        while i < len(frames) and frames[i][0] <= t:
            eng.on_frame(frames[i][1], frames[i][0], time.perf_counter())
            i += 1
        eng.step(k, time.perf_counter())
    total = time.process_time() - c0
    eng2 = LiveEngine(dec, config=LiveConfig(compensate=True))
    c0 = time.process_time()
    for t, m in frames:
        eng2.on_frame(m, t, time.perf_counter())
    frame_cpu = (time.process_time() - c0) / len(frames)
    c0 = time.process_time()
    for k in range(n_steps):
        eng2.step(k, time.perf_counter())
    step_cpu = (time.process_time() - c0) / n_steps
    recv_cpu = recv_cost([m for _, m in frames[:20000]])
    return {"bus_s": seconds, "frames": len(frames), "steps": n_steps, "cpu_s": total,
            "core_fraction": total / seconds, "frame_cpu_us": 1e6 * frame_cpu,
            "step_cpu_us": 1e6 * step_cpu, "recv_cpu_us": 1e6 * recv_cpu,
            "max_frames_per_s": (1.0 - 200.0 * step_cpu) / (frame_cpu + recv_cpu)}


def recv_cost(frames) -> float:
    """CPU [s] of one python-can ``recv`` on the virtual bus (frames queued beforehand)."""
    import can

    rx = can.Bus(interface="virtual", channel="bench-recv", preserve_timestamps=False)
    tx = can.Bus(interface="virtual", channel="bench-recv", preserve_timestamps=False)
    for m in frames:
        tx.send(m)
    c0 = time.process_time()
    n = 0
    while rx.recv(timeout=0.0) is not None:
        n += 1
    cpu = time.process_time() - c0
    rx.shutdown()
    tx.shutdown()
    return cpu / max(n, 1)


def realtime(seconds: float, speed: float, out_dir: Path, rt: int = 0) -> dict:
    from contactpatch.live.decode import LiveDecoder
    from contactpatch.live.engine import LiveConfig
    from contactpatch.live.session import run_live

    dec = LiveDecoder(None, MAP)
    eng = {}
    c0 = time.process_time()
    s = run_live(dec, "virtual", f"bench-{speed:g}", LiveConfig(compensate=True, speed=speed),
                 out=out_dir / f"rt-{speed:g}.parquet", duration=seconds * speed, replay=LOG,
                 replay_options={"loop": True}, on_engine=lambda e: eng.setdefault("e", e),
                 rt_priority=rt)
    cpu = time.process_time() - c0
    lat = np.concatenate(eng["e"].latencies) * 1e3
    comp = np.asarray(eng["e"].compute) * 1e3
    return {"speed": speed, "rt": rt, "bus_s": s["duration_s"], "frames_per_s": 401.0 * speed,
            "lat_ms": np.percentile(lat, [50, 90, 99]).round(3).tolist() + [round(lat.max(), 2)],
            "compute_ms": np.percentile(comp, [50, 99]).round(3).tolist(),
            "overruns": s["overruns"], "steps": s["steps"],
            "stale_events": sum(s["stale_events"].values()),
            "cpu_per_bus_s": cpu / max(s["duration_s"], 1e-9), "phase_offset_ms":
            1e3 * s["phase_offset_s"]}


class ScheduledBus:
    """A bus whose frames arrive on a precomputed schedule of wall times (section 4)."""

    def __init__(self, frames, extra_hz: float, seconds: float):
        base = looped_frames(seconds)
        n = int(extra_hz * seconds)
        extra = [(i / extra_hz, base[i % len(base)][1]) for i in range(n)]
        sched = sorted(base + extra, key=lambda x: x[0])
        self.t = np.array([x[0] for x in sched])
        # the log's Message objects, shared (each is taken before the next is due)
        self.msgs = [m for _, m in sched]
        self.i = 0
        self.t0 = time.perf_counter()
        self.wall0 = time.time()

    def recv(self, timeout=None):
        now = time.perf_counter() - self.t0
        if self.i < len(self.t) and self.t[self.i] <= now:
            m = self.msgs[self.i]
            m.timestamp = self.wall0 + self.t[self.i]
            self.i += 1
            return m
        wait = min(timeout or 0.0, (self.t[self.i] - now) if self.i < len(self.t) else 1.0)
        if wait > 0:
            time.sleep(wait)
        return None

    def backlog(self) -> int:
        """Frames due by now and not yet taken."""
        return int(np.searchsorted(self.t, time.perf_counter() - self.t0)) - self.i


def frame_rate(extra_hz: float, seconds: float = 5.0) -> dict:
    from contactpatch.live.decode import LiveDecoder
    from contactpatch.live.engine import LiveConfig, LiveEngine

    eng = LiveEngine(LiveDecoder(None, MAP), config=LiveConfig(compensate=True))
    bus = ScheduledBus(None, extra_hz, seconds)
    eng.run(bus, duration=seconds, t0=bus.t0)
    s = eng.summary()
    lat = np.concatenate(eng.latencies) * 1e3 if eng.latencies else np.zeros(1)
    total = 401.0 + extra_hz
    ok = s["overruns"] <= 0.01 * s["steps"] and bus.backlog() < 0.05 * total
    return {"frames_per_s": total, "overruns": s["overruns"], "steps": s["steps"],
            "backlog": bus.backlog(), "lat_p50_ms": float(np.percentile(lat, 50)),
            "lat_p99_ms": float(np.percentile(lat, 99)), "sustained": ok}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cpu-seconds", type=float, default=20.0)
    ap.add_argument("--realtime-seconds", type=float, default=30.0)
    ap.add_argument("--speeds", default="2,4,8", help="scaled replays (each 5 s of wall time)")
    ap.add_argument("--rt-priority", type=int, default=0, help="also run each real-time "
                    "measurement under SCHED_FIFO at this priority (root)")
    ap.add_argument("--frame-rates", default="0,4000,16000,32000,64000,96000,128000",
                    help="extra frames/s of section 4 (each 5 s, pinned to one core)")
    ap.add_argument("--only-frame-rate", action="store_true", help="run section 4 only")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
        print(f"pinned to core {sorted(os.sched_getaffinity(0))}")
    print("frames/s  overruns/steps  backlog  latency p50/p99 [ms]  sustained")
    best = 0.0
    for x in [float(v) for v in args.frame_rates.split(",") if v]:
        r = frame_rate(x)
        print(f"{r['frames_per_s']:8.0f}  {r['overruns']:5d}/{r['steps']:<6d}  "
              f"{r['backlog']:7d}  {r['lat_p50_ms']:.2f}/{r['lat_p99_ms']:.2f}  "
              f"{r['sustained']}  (load {os.getloadavg()[0]:.1f})", flush=True)
        if r["sustained"]:
            best = max(best, r["frames_per_s"])
        else:
            break
    print(f"largest sustained frame rate measured on one core: {best:.0f} frames/s")
    if args.only_frame_rate:
        return
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    c = cpu_cost(args.cpu_seconds)
    print(f"CPU, engine driven in bus time over {c['bus_s']:g} s ({c['frames']} frames, "
          f"{c['steps']} steps): {c['cpu_s']:.2f} s = {100 * c['core_fraction']:.1f} % of one "
          f"core; per frame {c['frame_cpu_us']:.1f} us, per step {c['step_cpu_us']:.0f} us, "
          f"python-can recv (virtual) {c['recv_cpu_us']:.1f} us; "
          f"CPU-only ceiling (formula, not a measurement) at 200 Hz: "
          f"{c['max_frames_per_s']:.0f} frames/s")
    with tempfile.TemporaryDirectory() as tmp:
        prios = [0] + ([args.rt_priority] if args.rt_priority else [])
        runs = [realtime(args.realtime_seconds, 1.0, Path(tmp), rt) for rt in prios]
        for sp in [float(x) for x in args.speeds.split(",") if x]:
            runs += [realtime(5.0, sp, Path(tmp), rt) for rt in prios]
    print(f"load average {os.getloadavg()[0]:.2f}")
    print("speed  rt  bus s  frames/s  latency p50/p90/p99/max [ms]   compute p50/p99 [ms]  "
          "overruns/steps  gaps  CPU/bus s  phase [ms]")
    for r in runs:
        print(f"{r['speed']:5g}  {r['rt']:2d}  {r['bus_s']:5.0f}  {r['frames_per_s']:8.0f}  "
              f"{'/'.join(f'{x:.2f}' for x in r['lat_ms']):28s}  "
              f"{'/'.join(f'{x:.2f}' for x in r['compute_ms']):20s}  "
              f"{r['overruns']:5d}/{r['steps']:<6d}  {r['stale_events']:4d}  "
              f"{r['cpu_per_bus_s']:9.3f}  {r['phase_offset_ms']:.2f}")


if __name__ == "__main__":
    main()
