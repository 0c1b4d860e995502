"""The friction estimates of a log's braking events held on the log's rows (private).

Each wheel's running estimate is shown on the rows of its event; between events the final
estimate of the last completed event is held, with the status of what it holds (3 for a valid
estimate, 4/5/8 for a flagged one); before any estimate the fill (0, sd 1, flag 0). An event
too short to fit (6) flags its own rows and leaves the hold as it was. A row with a missing
input shows a valid value as held (3).
"""

from __future__ import annotations

import numpy as np

from contactpatch.estimators._layout import plain
from contactpatch.estimators._peak_kernels import NO_INFO_SD, Status

_S = plain(Status)   # plain ints: an IntEnum costs ~0.3 us per use in numpy indexing

FILL = 0.0
"""Value of the est columns where there is no estimate (validity flag 0)."""

FILL_SD = NO_INFO_SD
"""sd of the est columns where there is no estimate (flag 0): 1, "no information"."""


def hold_tracks(samples, events, n_rows: int, initial=None):
    """Estimates of the events held on the log's rows.

    samples: FrictionSamples (t, index, row_valid); events: EventResult with ``track``;
    n_rows: rows of the log; initial: (values (4, 4), flags (4,)) held from a previous log.
    Returns (values (n_rows, 4, 4), flags (n_rows, 4), final values (4, 4), final flags (4,)),
    values per wheel lambda*, mu*, sd lambda*, sd mu* [-].
    """
    s = samples
    nd = len(s.t)
    vals = np.empty((nd, 4, 4))
    vals[:, :, :2] = FILL
    vals[:, :, 2:] = FILL_SD
    flag = np.zeros((nd, 4), dtype=np.int8)
    finals = np.empty((4, 4))
    final_flags = np.zeros(4, dtype=np.int8)
    for w in range(4):
        last = None
        last_flag = _S.HELD
        if initial is not None and initial[1][w] != _S.NONE:
            last, last_flag = np.array(initial[0][w], dtype=float), int(initial[1][w])
        evs = sorted((e for e in events if e.wheel == w), key=lambda e: e.start)
        pos = 0
        for e in evs:
            if last is not None:
                vals[pos:e.start, w] = last
                flag[pos:e.start, w] = last_flag
            if e.track is not None:
                tr = e.track
                vals[e.start:e.stop, w] = np.column_stack(
                    [tr.lam_star, tr.mu_star, tr.lam_star_sd, tr.mu_star_sd])
                flag[e.start:e.stop, w] = tr.status
                fin = int(tr.status[-1])
                if fin != _S.TOO_SHORT:
                    # a hold keeps the final status of what it holds unless that was valid
                    last = vals[e.stop - 1, w].copy()
                    last_flag = _S.HELD if fin == _S.VALID else fin
                # a too-short event flags its own rows and leaves the hold as it was
            elif last is not None:
                vals[e.start:e.stop, w] = last
                flag[e.start:e.stop, w] = last_flag
            pos = e.stop
        if last is not None:
            vals[pos:, w] = last
            flag[pos:, w] = last_flag
            finals[w], final_flags[w] = last, last_flag
        else:
            finals[w] = (FILL, FILL, FILL_SD, FILL_SD)
    # hold each 200 Hz value on the input rows from its sample until the next one
    rows = np.searchsorted(s.index, np.arange(n_rows), side="right") - 1
    before = rows < 0
    rows = np.clip(rows, 0, max(nd - 1, 0))
    held = vals[rows] if nd else np.empty((n_rows, 4, 4))
    hflag = flag[rows] if nd else np.zeros((n_rows, 4), dtype=np.int8)
    held[before, :, :2] = FILL
    held[before, :, 2:] = FILL_SD
    hflag[before] = _S.NONE
    if initial is not None:
        held[before] = initial[0]
        hflag[before] = initial[1]
    if s.row_valid is not None and len(s.row_valid) == n_rows:
        # a row with a missing input updates nothing: it shows the held value as held (a
        # no-peak/implausible value keeps its flag)
        gap = ~s.row_valid & (hflag == _S.VALID)
        hflag[gap] = _S.HELD
        # nor is it part of an event too short to fit: no estimate there
        short = ~s.row_valid & (hflag == _S.TOO_SHORT)
        hflag[short] = _S.NONE
        held[short, :2] = FILL
        held[short, 2:] = FILL_SD
    return held, hflag, finals, final_flags
