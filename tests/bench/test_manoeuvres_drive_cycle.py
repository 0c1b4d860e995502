"""The drive-cycle manoeuvre (ordinary driving, the identification's test drive), and every
other manoeuvre's tables unchanged by its addition (digests recorded from the tree before it,
commit 99daeb8, with the same function)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from contactpatch.bench.manoeuvres import MANOEUVRES, build
from contactpatch.conventions import KPH
from contactpatch.errors import InputError

BEFORE = {
    "step-steer": "24c2935d6be343a8", "brake-lane-change": "acab6d4f8695a9ba",
    "mu-split-lane-change": "55b7001e0bbfe5ba", "straight-braking": "56663f654b179d98",
    "split-mu-braking": "8687ba599d2a6d05", "steady-circle": "8285af28269cbdf5",
    "sine-with-dwell": "7bd46ea0b1094a15", "double-lane-change": "1e171d0b48bf6f19",
    "quasi-static": "2fec3262191ff2a5", "accel-brake": "957abdac085fe417",
}


def digest(name: str) -> str:
    scn = build(name)
    h = hashlib.sha256()
    for key, (a, b) in sorted((k, v) for k, v in scn.tables().items() if isinstance(v, tuple)):
        h.update(key.encode())
        h.update(np.ascontiguousarray(a).tobytes())
        h.update(np.ascontiguousarray(b).tobytes())
    h.update(repr((scn.speed, scn.duration, scn.abs_on, scn.vdc_on,
                   sorted(scn.settings.items()))).encode())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_existing_manoeuvres_are_bit_identical_to_before_the_drive_cycle(name):
    assert digest(name) == BEFORE[name]


def test_drive_cycle_is_listed_and_mixes_speeds_brakes_and_steer_without_a_preamble():
    assert "drive-cycle" in MANOEUVRES
    scn = build("drive-cycle")
    assert 60.0 <= scn.duration <= 120.0
    assert "preamble" not in scn.settings
    st, sv = scn.speed_target
    assert np.all(np.diff(st) > 0)                      # a table the kernel can interpolate
    assert sv.min() > 0                                 # never coasting: no torque steps
    assert sv.max() == pytest.approx(100 * KPH, rel=0.01)
    assert sv[st <= 3.0].min() == pytest.approx(60 * KPH, rel=0.01)
    # below the plan by the margin while braking (the controller lifts off), on it elsewhere
    braking = (st > 25.0) & (st < 28.0)
    assert np.all(np.diff(sv[braking]) < 0)
    bt, bv = scn.brake
    assert np.count_nonzero(np.diff(np.r_[0.0, (bv > 0).astype(float)]) > 0) == 3  # 3 brakings
    ts, ds = scn.steer
    assert np.all(np.diff(ts) > 0)
    lefts, rights = ds > 1e-3, ds < -1e-3
    assert lefts.any() and rights.any()
    assert np.abs(ds).max() < 0.03                      # |a_y| <= 2.5 m/s^2 by design


def test_drive_cycle_speed_scales_and_bad_options_are_refused():
    slow = build("drive-cycle", speed_kph=30.0)
    assert slow.speed == pytest.approx(30 * KPH)
    assert slow.speed_target[1].max() == pytest.approx(50 * KPH, rel=0.01)
    assert slow.speed_target[1][0] == pytest.approx(30 * KPH, rel=0.01)
    with pytest.raises(InputError, match="no option 'wobble'"):
        build("drive-cycle", wobble=1.0)
    short = build("drive-cycle", duration=60.0)
    assert short.duration == 60.0 and short.speed_target[0][-1] >= 60.0
    assert np.all(np.diff(short.brake[0]) > 0) and short.brake[0][-1] > 60.0


def test_drive_cycle_drives_smoothly_and_never_drives_against_the_brake():
    from contactpatch.bench.simulate import simulate

    df = simulate("drive-cycle", rate_hz=200.0).table
    t = df["t"].to_numpy()
    torque = df["drive_torque_fl"].to_numpy()
    # the PI speed controller on a smoothed target: no torque steps (a coast -> drive switch
    # stepped 285 N m in one sample); 10 N m per 5 ms sample = 2 kN m/s
    assert np.abs(np.diff(torque)).max() < 10.0
    assert not ((df["drive_torque_fl"] > 1.0) & (df["brake_torque_fl"] > 5.0)).any()
    vx, ay, ax = (df[c].to_numpy() for c in ("true_vx", "true_ay", "true_ax"))
    assert vx.min() > 13.0 and vx.max() < 28.5            # 50-100 km/h
    assert np.abs(ay).max() < 3.0                           # the identification's linear range
    assert ax.max() > 1.0 and ax.min() < -2.0               # accelerating and braking
    assert (np.abs(ay) > 1.5).mean() > 0.2 and t[-1] == pytest.approx(90.0)
