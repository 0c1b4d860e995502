"""First-run compile notice: tell the user that numba is compiling, within a second.

Numba compiles each kernel the first time it is called and stores it in its cache (beside the
source in ``__pycache__``, or under ``NUMBA_CACHE_DIR``); later runs load it in milliseconds. A
cold cache makes the first command sit silent for a minute or more, so the CLI says so.

Two mechanisms, both on stderr:

1. **Prediction, before anything heavy is imported** (:func:`cold_modules`): each command names
   the modules whose kernels it compiles (:data:`COMMAND_MODULES`); a module counts as cold when
   no numba cache index (``*.nbi``) of it, newer than its source file, exists in any place numba
   looks. Reading a directory listing costs about a millisecond, so the message
   ``compiling numerical kernels (first run only) ...`` appears right after the command starts.
   This is a file-system check, not a timing guess: it does not depend on the machine's load.
2. **Observation, while the command runs** (:class:`CompileNotice`): a listener on numba's
   ``numba:compile`` event starts a spinner when a top-level compile is still running after
   :data:`SPINNER_DELAY_S` (a cache load takes milliseconds and never shows it) and stops it
   when that compile ends. This catches what the prediction misses (a new signature, a stale
   index after an edit) and shows how long the compile has been running.

Neither changes what is computed; ``contactpatch warmup`` compiles everything ahead of time.
"""

from __future__ import annotations

import hashlib
import os
import threading
import time
from pathlib import Path

__all__ = ["COMMAND_MODULES", "MESSAGE", "CompileNotice", "cold_modules", "command_of"]

MESSAGE = "compiling numerical kernels (first run only) ..."
"""The one line a cold command prints on stderr."""

SPINNER_DELAY_S = 0.4
"""[s] A top-level compile still running after this long shows the spinner (a cache load is
~1-10 ms, a compile of the smallest kernel ~100 ms)."""

_PKG = Path(__file__).resolve().parent.parent

# The modules (relative to the package) whose kernels a command compiles, the heavy ones first.
# A command absent here compiles nothing (help, manoeuvres, tyre show, report of a table ...).
_BENCH = ("bench/integrate.py", "vehicle/model.py", "tyre/_mf_wheels4.py", "tyre/_mf_kernels.py",
          "bench/controllers.py", "vehicle/loads.py", "bench/_log_table.py",
          "bench/_peak_table.py")
_ESTIMATE = ("estimators/_forces_kernels.py", "estimators/_forces_trust.py",
             "estimators/_speed_kernels.py", "estimators/_speed_kf.py",
             "estimators/_speed_brake.py", "estimators/_peak_kernels.py",
             "estimators/_peak_oe.py", "estimators/friction_samples.py",
             "estimators/_friction_filters.py", "estimators/rls.py", "estimators/svf.py",
             "estimators/_conditioning.py", "estimators/_plausibility.py",
             "estimators/parameters.py")
_SMART = ("estimators/smart_tyre/_kernels.py",)
COMMAND_MODULES: dict[str, tuple[str, ...]] = {
    "simulate": _BENCH,
    "estimate": _ESTIMATE,
    "live": _ESTIMATE,              # speed, forces and the friction peak on the bus's frames
    "evaluate": _ESTIMATE,          # the force baselines are re-run on the log's sensor columns
    "convert": (),
    "demo": _BENCH + _ESTIMATE + _SMART,
    "warmup": _BENCH + _ESTIMATE + _SMART,
    "campaign": _BENCH + _ESTIMATE,
    "smart-tyre": _BENCH + _SMART,
    "tyre": ("tyre/_mf_kernels.py", "tyre/_mf_batch.py"),
}
"""Command name -> package modules whose numba kernels it compiles."""


def command_of(argv: list[str]) -> str | None:
    """The command of a ``contactpatch`` argument list (its first non-option word), or None."""
    for arg in argv:
        if not arg.startswith("-"):
            return arg
    return None


def _cache_dirs(source: Path) -> list[Path]:
    """Where numba keeps the cache of ``source``: the package's cache folder
    (:func:`contactpatch._cache.cache_dir`, which :mod:`contactpatch._jit` hands to numba as
    its user-provided cache dir) and numba's sub-folder for the source's directory
    (``numba.core.caching._UserProvidedCacheLocator``)."""
    from contactpatch._cache import cache_dir

    subdir = str(source.parent)
    sub = f"{source.parent.name}_{hashlib.sha1(subdir.encode()).hexdigest()}"
    return [Path(cache_dir()) / sub]


def module_is_warm(source: Path) -> bool:
    """True when a numba cache index of a kernel of ``source`` exists and is newer than it.

    Parameters
    ----------
    source : pathlib.Path
        A Python module file that defines kernels.

    Returns
    -------
    bool
        Whether its kernels have been compiled and cached since it last changed.
    """
    try:
        stamp = source.stat().st_mtime
    except OSError:
        return True  # not there (renamed): nothing to predict
    prefix = source.stem + "."
    for d in _cache_dirs(source):
        try:
            entries = list(os.scandir(d))
        except OSError:
            continue
        for e in entries:
            if e.name.startswith(prefix) and e.name.endswith(".nbi"):
                try:
                    if e.stat().st_mtime >= stamp:
                        return True
                except OSError:
                    continue
    return False


def cold_modules(command: str | None) -> list[str]:
    """The modules of ``command`` (see :data:`COMMAND_MODULES`) with no fresh numba cache.

    Parameters
    ----------
    command : str or None
        A top-level command name (``simulate``, ``demo`` ...).

    Returns
    -------
    list of str
        Package-relative module paths that will compile; empty when the cache is warm or the
        command compiles nothing.
    """
    if os.environ.get("NUMBA_DISABLE_JIT") == "1":
        return []
    return [m for m in COMMAND_MODULES.get(command or "", ()) if not module_is_warm(_PKG / m)]


class CompileNotice:
    """The compile message and spinner on a rich console (stderr), for one command run.

    Parameters
    ----------
    console : rich.console.Console
        Where to print (the CLI's stderr console).
    """

    def __init__(self, console) -> None:
        self.console = console
        self._status = None
        self._lock = threading.RLock()
        self._depth = 0
        self._timer: threading.Timer | None = None
        self._said = False
        self._paused = False
        self._t0 = time.perf_counter()
        self.compile_s = 0.0
        """[s] Wall time spent in top-level numba compiles (observed)."""
        self._start = 0.0
        self._listener = None

    # -- the message ---------------------------------------------------------------------
    def announce(self) -> None:
        """Print the one-line message (once, it stays in the scroll-back) and spin."""
        with self._lock:
            if not self._said:
                self._said = True
                hint = " (`contactpatch warmup` compiles them all once)" if not self._paused \
                    else ""
                self.console.print(MESSAGE + hint, markup=False, highlight=False,
                                   soft_wrap=True)
            self._spin()

    def predict(self) -> None:
        """The cache is predicted cold: show the spinner at once (terminal only; it vanishes
        if the command stops before compiling, e.g. on a bad option)."""
        with self._lock:
            self._spin()

    def _spin(self) -> None:
        if self._status is not None or self._paused or not self.console.is_terminal:
            return
        if getattr(self.console, "_live_stack", None):  # a progress bar is showing
            return
        self._status = self.console.status(MESSAGE, spinner="dots")
        self._status.start()

    def _unspin(self) -> None:
        if self._status is not None:
            self._status.stop()
            self._status = None

    def pause(self) -> None:
        """Stop the spinner for good (before the command shows its own progress display)."""
        with self._lock:
            self._paused = True
            self._unspin()

    def close(self) -> None:
        """Stop everything (end of the command)."""
        with self._lock:
            self._paused = True
            if self._timer is not None:
                self._timer.cancel()
            self._unspin()

    # -- numba events --------------------------------------------------------------------
    def install(self) -> None:
        """Listen to numba's compile events (imports numba: call it once a command runs)."""
        from numba.core import event

        notice = self

        class _Listener(event.Listener):
            def on_start(self, ev) -> None:  # noqa: D401 - numba's API
                notice._compile_started()

            def on_end(self, ev) -> None:
                notice._compile_ended()

        self._listener = _Listener()
        event.register("numba:compile", self._listener)

    def _compile_started(self) -> None:
        with self._lock:
            self._depth += 1
            if self._depth == 1:
                self._start = time.perf_counter()
                self._timer = threading.Timer(SPINNER_DELAY_S, self._slow_compile)
                self._timer.daemon = True
                self._timer.start()

    def _slow_compile(self) -> None:
        with self._lock:
            if self._depth > 0:
                self.announce()

    def _compile_ended(self) -> None:
        with self._lock:
            self._depth = max(0, self._depth - 1)
            if self._depth == 0:
                self.compile_s += time.perf_counter() - self._start
                if self._timer is not None:
                    self._timer.cancel()
                    self._timer = None
                self._unspin()


_NOTICE: CompileNotice | None = None


def notice() -> CompileNotice | None:
    """The running command's :class:`CompileNotice` (None outside the console script)."""
    return _NOTICE


def start(console, argv: list[str]) -> CompileNotice:
    """Predict, announce and observe compiles for the command in ``argv`` (the console script).

    Parameters
    ----------
    console : rich.console.Console
        The stderr console.
    argv : list of str
        The arguments after the program name.

    Returns
    -------
    CompileNotice
        Close it when the command ends.
    """
    global _NOTICE
    _NOTICE = CompileNotice(console)
    if "--help" in argv or "-h" in argv or not argv:
        return _NOTICE
    command = command_of(argv)
    if command in COMMAND_MODULES:
        if cold_modules(command):
            _NOTICE.predict()
        _NOTICE.install()
    return _NOTICE


def pause() -> None:
    """Stop the compile spinner before a command starts its own live display."""
    if _NOTICE is not None:
        _NOTICE.pause()
