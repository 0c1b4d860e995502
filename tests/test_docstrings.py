"""Public docstrings document every parameter, and every numeric parameter's unit.

Modelled on python-control's ``tests/docstrings_test.py``. For each name of the public API
(:data:`PUBLIC_API`, resolved lazily by import path: ``contactpatch.<name>`` first, the lazy
re-export, then the module that defines it) and, for a class, each of its public methods, the
numpydoc ``Parameters`` section (for a class: of the class or ``__init__`` docstring, its
``Attributes`` counting for dataclass fields) must

* document every parameter of the signature (``self``/``cls`` aside; ``*args``/``**kwargs``
  by that name), and no parameter that the signature does not have;
* end the type line of a numeric parameter with its unit in brackets (``dt : float [s]``,
  ``gain : float [-]``; ``, optional`` may follow). A parameter is numeric when its
  annotation, its type line or its default names or is a number (float, int, complex,
  ndarray, array, array_like).

Every offender of the whole API is listed in one failure, so that a module owner sees all of
theirs at once. ``test_checker_*`` prove the checker on a fixture module with deliberate faults.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import sys
import types

import pytest

_EST = "contactpatch.estimators"
PUBLIC_API: dict[str, tuple[str, ...]] = {
    # tyre forces and the RLS core ([K]; docs/methods.md §C, §D)
    "ForceConfig": (f"{_EST}.forces",),
    "ForceEstimator": (f"{_EST}.forces",),
    "ForceSample": (f"{_EST}.forces",),
    "ForceResult": (f"{_EST}.forces",),
    "estimate_forces": (f"{_EST}.forces",),
    "RLSConfig": (f"{_EST}.rls",),
    "RLSEstimator": (f"{_EST}.rls",),
    "RLSSample": (f"{_EST}.rls",),
    "RLSResult": (f"{_EST}.rls",),
    "IdentificationConfig": (f"{_EST}.parameters",),
    "identify_parameters": (f"{_EST}.parameters",),
    # speed, friction peak, smart tyre
    "SpeedConfig": (f"{_EST}.speed",),
    "SpeedEstimator": (f"{_EST}.speed",),
    "SpeedSample": (f"{_EST}.speed",),
    "SpeedResult": (f"{_EST}.speed",),
    "estimate_speed": (f"{_EST}.speed",),
    "FrictionPeakConfig": (f"{_EST}.friction_peak",),
    "FrictionPeakEstimator": (f"{_EST}.friction_peak",),
    "FrictionPeakSample": (f"{_EST}.friction_peak",),
    "FrictionPeakResult": (f"{_EST}.friction_peak",),
    "estimate_friction_peak": (f"{_EST}.friction_peak",),
    "SmartTyreConfig": (f"{_EST}.smart_tyre",),
    "SmartTyreEstimator": (f"{_EST}.smart_tyre",),
    "SmartTyreSample": (f"{_EST}.smart_tyre",),
    "SmartTyreResult": (f"{_EST}.smart_tyre",),
    "estimate_smart_tyre": (f"{_EST}.smart_tyre",),
    # bench, vehicle, tyre, logs, errors
    "simulate": ("contactpatch.bench.simulate", "contactpatch.bench"),
    "SimulationResult": ("contactpatch.bench.simulate", "contactpatch.bench"),
    "load_vehicle": ("contactpatch.vehicle.params", "contactpatch.vehicle"),
    "VehicleParams": ("contactpatch.vehicle.params", "contactpatch.vehicle"),
    "read_tir": ("contactpatch.tyre.tir", "contactpatch.tyre"),
    "load_tyre": ("contactpatch.tyre.magic_formula", "contactpatch.tyre"),
    "TyreModel": ("contactpatch.tyre.magic_formula", "contactpatch.tyre"),
    "mf_forces": ("contactpatch.tyre.magic_formula", "contactpatch.tyre"),
    "load_log": ("contactpatch.io.loaders", "contactpatch.io"),
    "read_table": ("contactpatch.io.table", "contactpatch.io"),
    "write_table": ("contactpatch.io.table", "contactpatch.io"),
    "InputError": ("contactpatch.errors",),
    # online estimation on a CAN bus (docs/live.md)
    "LiveConfig": ("contactpatch.live.engine",),
    "LiveEngine": ("contactpatch.live.engine",),
    "LiveDecoder": ("contactpatch.live.decode",),
    "OnlineFriction": ("contactpatch.live.friction",),
    "LiveParquetWriter": ("contactpatch.live.writer",),
    "part_path": ("contactpatch.live.writer",),
    "Replayer": ("contactpatch.live.replay",),
    "read_frames": ("contactpatch.live.replay",),
    "open_bus": ("contactpatch.live.session",),
    "run_live": ("contactpatch.live.session",),
}
"""Public name -> modules to find it in after ``contactpatch`` itself (tried in order)."""

NUMERIC = re.compile(r"\b(float|int|complex|ndarray|array|array_like|ArrayLike|number)\b")
UNIT = re.compile(r"(?:^|\s)\[[^\[\]]+\](?:\s*,\s*(?:optional|or None|default\b.*))?\s*$")
UNIT_INSIDE = re.compile(r"\b(?:float|int|ndarray|array)\b[^,()\[\]]*\s\[[^\[\]]+\]")
"""A unit beside a numeric element of a composite type (``tuple of (float [s], VehicleParams)``)."""
BOOLEAN = re.compile(r"(?:^|\bof\s)bool\b")
"""A flag or a boolean array: no unit."""
HEADER = re.compile(r"^-{3,}\s*$")


# ----------------------------------------------------------------------------- resolving
def resolve(name: str, modules: tuple[str, ...], root: str = "contactpatch"):
    """(object, where) of the first module among (root, *modules) that has ``name``, or
    (None, reason)."""
    tried = []
    for path in (root, *modules):
        try:
            mod = importlib.import_module(path)
        except ImportError as exc:
            tried.append(f"{path} ({exc.__class__.__name__}: {exc})")
            continue
        obj = getattr(mod, name, None)
        if obj is not None:
            return obj, f"{path}.{name}"
        tried.append(path)
    return None, "not found in " + ", ".join(tried)


# ------------------------------------------------------------------------- numpydoc parts
def sections(doc: str | None) -> dict[str, list[str]]:
    """Section title -> its lines, of a numpydoc docstring (title underlined by dashes)."""
    lines = inspect.cleandoc(doc or "").splitlines()
    out: dict[str, list[str]] = {}
    current = None
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and HEADER.match(lines[i + 1]) and line.strip():
            current = line.strip()
            out[current] = []
        elif current is not None and not HEADER.match(line):
            out[current].append(line)
    return out


def documented(lines: list[str]) -> dict[str, str]:
    """Parameter name -> type line ('' when none) of a Parameters-style section."""
    found: dict[str, str] = {}
    base = min((len(x) - len(x.lstrip()) for x in lines if x.strip()), default=0)
    for line in lines:
        if not line.strip() or len(line) - len(line.lstrip()) > base:
            continue
        names, colon, type_line = line.strip().partition(":")
        for n in names.split(","):
            n = n.strip().lstrip("*")
            if n.isidentifier():
                found[n] = type_line.strip() if colon else ""
    return found


def _signature(obj):
    target = getattr(obj, "py_func", obj)     # a numba dispatcher: its Python function
    try:
        return inspect.signature(target)
    except (TypeError, ValueError):
        return None


def _is_numeric(param: inspect.Parameter, type_line: str) -> bool:
    ann = param.annotation
    ann = "" if ann is inspect.Parameter.empty else (ann if isinstance(ann, str) else repr(ann))
    default = param.default
    numeric_default = isinstance(default, int | float | complex) and not isinstance(default,
                                                                                    bool)
    if BOOLEAN.search(type_line):
        return False
    return bool(NUMERIC.search(ann) or NUMERIC.search(type_line) or numeric_default)


def check_callable(label: str, obj, doc_owners=()) -> list[str]:
    """Offenders of one function, method or class (``doc_owners``: extra docstrings that may
    hold the Parameters section, e.g. a class's ``__init__``)."""
    sig = _signature(obj)
    if sig is None:
        return []
    params = [p for p in sig.parameters.values() if p.name not in ("self", "cls")]
    docs: dict[str, str] = {}
    for owner in (obj, *doc_owners):
        secs = sections(getattr(owner, "py_func", owner).__doc__)
        for title in ("Parameters", "Other Parameters") + (
                ("Attributes",) if inspect.isclass(obj) else ()):
            docs.update({k: v for k, v in documented(secs.get(title, [])).items()
                         if k not in docs})
    out = []
    if params and not docs:
        return [f"{label}: no numpydoc Parameters section for "
                f"{', '.join(p.name for p in params)}"]
    names = {p.name for p in params}
    for p in params:
        if p.name not in docs:
            out.append(f"{label}: parameter '{p.name}' is not documented")
        elif _is_numeric(p, docs[p.name]) and not (UNIT.search(docs[p.name])
                                                   or UNIT_INSIDE.search(docs[p.name])):
            out.append(f"{label}: numeric parameter '{p.name}' has no [unit] at the end of "
                       f"its type line ({docs[p.name]!r})")
    if not inspect.isclass(obj):
        out += [f"{label}: documents '{d}', which is not a parameter" for d in docs
                if d not in names]
    return out


def _methods(cls):
    for name, raw in vars(cls).items():
        if name.startswith("_") or isinstance(raw, property):
            continue
        func = raw.__func__ if isinstance(raw, staticmethod | classmethod) else raw
        if inspect.isfunction(func) or hasattr(func, "py_func"):
            yield name, func


def check_object(label: str, obj) -> list[str]:
    """Offenders of a public function, or of a class and its public methods."""
    if not inspect.isclass(obj):
        return check_callable(label, obj)
    init = vars(obj).get("__init__")
    owners = (init,) if inspect.isfunction(init) and init.__doc__ else ()
    out = check_callable(label, obj, owners)
    for name, func in _methods(obj):
        out += check_callable(f"{label}.{name}", func)
    return out


def collect(api: dict[str, tuple[str, ...]], root: str = "contactpatch"):
    """(missing names with where they were looked for, offenders) over ``api``."""
    missing, offenders, seen = [], [], set()
    for name, modules in api.items():
        obj, where = resolve(name, modules, root)
        if obj is None:
            missing.append(f"{name}: {where}")
        elif id(obj) not in seen:
            seen.add(id(obj))
            offenders += check_object(where, obj)
    return missing, offenders


# -------------------------------------------------------------------------- the real API
def test_every_public_name_resolves():
    """Each name of PUBLIC_API is importable from contactpatch or its home module."""
    missing, _ = collect(PUBLIC_API)
    assert not missing, f"{len(missing)} public names not found:\n" + "\n".join(missing)


def test_every_public_parameter_is_documented_with_its_unit():
    """No public function, class or method of the names found has an undocumented
    parameter, a documented one it does not have, or a numeric one without a [unit]."""
    _, offenders = collect(PUBLIC_API)
    assert not offenders, (f"{len(offenders)} docstring offenders:\n" + "\n".join(offenders))


# -------------------------------------------------------- the checker on a fixture module
def _undocumented(omega, dt=1e-3):
    """Has no Parameters section at all."""


def _no_unit(omega: float, dt: float, name: str, mode="a"):
    """Units missing on two numeric parameters.

    Parameters
    ----------
    omega : numpy.ndarray, shape (n, 4)
        Wheel speeds.
    dt : float
        Sample time.
    name : str
        A label (not numeric: no unit needed).
    mode : {"a", "b"}
        Not numeric either.
    """


def _good(omega, dt: float = 1e-3, *args, gains: dict[str, float] | None = None,
          verbose: bool = False, **kwargs):
    """Everything documented.

    Parameters
    ----------
    omega : numpy.ndarray, shape (n, 4) [rad/s]
        Wheel angular speeds, order FL FR RL RR, positive rolling forward.
    dt : float [s], optional
        Sample time.
    *args
        Passed on.
    gains : dict[str, float] [-]
        Dimensionless gains by name.
    verbose : bool
        Say more.
    **kwargs
        Passed on.
    """


def _stale(x: float):
    """Documents a parameter that was renamed.

    Parameters
    ----------
    x : float [m]
        Distance.
    y : float [m]
        The old name.
    """


@dataclasses.dataclass(frozen=True)
class _Config:
    """A frozen config whose fields are its parameters.

    Attributes
    ----------
    dt : float [s]
        Sample time.
    """

    dt: float = 1e-3
    gain: float = 2.0

    def scaled(self, factor):
        """A public method with an undocumented parameter."""
        return factor * self.gain


FIXTURE_API = {"_undocumented": (), "_no_unit": (), "_good": (), "_stale": (),
               "_Config": (), "NoSuchName": ()}


@pytest.fixture
def fixture_module(monkeypatch):
    mod = types.ModuleType("docstring_fixture")
    for name in FIXTURE_API:
        if name in globals():
            obj = globals()[name]
            setattr(mod, name, obj)
    monkeypatch.setitem(sys.modules, "docstring_fixture", mod)
    return mod


def test_checker_reports_every_deliberate_fault_of_a_fixture_module(fixture_module):
    """Undocumented parameters, missing units, a stale name, an undocumented dataclass field
    and method argument, and a missing name are all reported, in one pass; the fully
    documented function is not."""
    missing, offenders = collect(FIXTURE_API, root="docstring_fixture")
    assert missing == ["NoSuchName: not found in docstring_fixture"]
    p = "docstring_fixture."
    assert offenders == [
        f"{p}_undocumented: no numpydoc Parameters section for omega, dt",
        f"{p}_no_unit: numeric parameter 'omega' has no [unit] at the end of its type line "
        "('numpy.ndarray, shape (n, 4)')",
        f"{p}_no_unit: numeric parameter 'dt' has no [unit] at the end of its type line "
        "('float')",
        f"{p}_stale: documents 'y', which is not a parameter",
        f"{p}_Config: parameter 'gain' is not documented",
        f"{p}_Config.scaled: no numpydoc Parameters section for factor",
    ]


def test_checker_fails_the_real_test_on_an_undocumented_function(fixture_module):
    """The same assertion as the real test fails on the fixture module."""
    _, offenders = collect({"_undocumented": ()}, root="docstring_fixture")
    with pytest.raises(AssertionError, match="_undocumented: no numpydoc Parameters"):
        assert not offenders, "\n".join(offenders)


@pytest.mark.parametrize("type_line, has_unit", [
    ("float [s]", True), ("numpy.ndarray, shape (n, 4) [rad/s]", True),
    ("float [s], optional", True), ("float, optional [m]", True), ("float [-]", True),
    ("float", False), ("dict[str, float]", False), ("list[float]", False), ("float []", False),
])
def test_unit_is_a_bracket_at_the_end_of_the_type_line(type_line, has_unit):
    assert bool(UNIT.search(type_line)) is has_unit
