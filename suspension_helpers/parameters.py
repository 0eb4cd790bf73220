"""Vehicle parameters of the paper's Table 2, loaded from ``data/vehicle_parameters.csv``, and
the physical range of every vehicle parameter and design variable.

Two frozen dataclasses, :class:`QuarterCarParameters` and :class:`FullCarParameters`, hold the
values in SI units and validate themselves on construction against :data:`RANGES`; unknown
names are rejected. Every error message names the parameter, its value and the allowed range.
The same ranges bound the design variables (springs, dampers, PID gains) wherever designs
enter: the model builders, the objectives and the GA bounds.

The paper prints the rear spring stiffness of the full car as Ksr = 3800 N/m, a tenth of the
front value and probably a dropped zero (docs/decisions.md §2). The printed value is the default;
``FullCarParameters.from_table(rear_spring="38000")`` selects the alternative.

:func:`published_designs` reads the paper's own designs (Tables 3-5) and claims, as printed,
from ``data/paper/published_designs.json``.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import numbers
import string
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

GRAVITY = 9.80665              # m/s^2, standard gravity (static loads, static tyre deflection)
DATA_DIR = Path(__file__).resolve().parent.parent / "data"
PARAMETER_TABLE = DATA_DIR / "vehicle_parameters.csv"

# name -> (lowest, highest, unit): the physical range of each vehicle parameter and design
# variable in this study, inclusive. A range stops nonsense, not vehicles: it admits every
# published class from a motorcycle's quarter car (ms ~ 100 kg, mu ~ 15 kg) to a heavy truck's
# (ms ~ 4500 kg, mu ~ 1100 kg on a tandem axle, dual tyres of kt ~ 3.5e6 N/m) and the CTMS bus
# benchmark (ms 2500 kg, mu 320 kg, ct 15020 N s/m), and race cars' stiff springs and tyres
# (tests/test_roads_parameters.py). The PID gains stop at 1e6 (nearly 7 times Table 1's upper
# bound), where the simulation still agrees with a plain per-sample loop to 5e-8 of each
# signal's peak (1e-9 up to Table 1's bounds; the jerk rows, whose entries grow as gain
# squared, are the worst; tests/test_simulation.py). At 1e7 they lose about 1e-6.
RANGES = {
    "ms": (10.0, 50000.0, "kg"), "mu": (1.0, 5000.0, "kg"),
    "ks": (1e2, 1e7, "N/m"), "ksf": (1e2, 1e7, "N/m"), "ksr": (1e2, 1e7, "N/m"),
    "cs": (0.0, 1e6, "N s/m"), "csf": (0.0, 1e6, "N s/m"), "csr": (0.0, 1e6, "N s/m"),
    "kt": (1e3, 1e8, "N/m"), "ct": (0.0, 1e6, "N s/m"),
    "ixx": (0.1, 1e6, "kg m^2"), "iyy": (0.1, 1e6, "kg m^2"),
    "a": (0.1, 10.0, "m"), "b": (0.1, 10.0, "m"), "w": (0.3, 5.0, "m"),
    "kp": (0.0, 1e6, "N/m"), "ki": (0.0, 1e6, "N/(m s)"), "kd": (0.0, 1e6, "N s/m"),
}


def _number(x: float) -> str:
    """1000 -> '1000', 100000 -> '1e5', 2000000 -> '2e6'."""
    if x < 1e5:
        return f"{x:g}"
    mantissa, exponent = f"{x:e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def range_text(name: str) -> str:
    """``[low, high] unit`` of a parameter in :data:`RANGES`."""
    low, high, unit = RANGES[name]
    return f"[{_number(low)}, {_number(high)}] {unit}"


WHEELBASE_MAX = RANGES["a"][1] + RANGES["b"][1]     # m: the longest a + b the vehicle table allows


def check_wheelbase(value) -> float:
    """A wheelbase (m) above 0 and at most the longest ``a + b`` of the vehicle table's ranges,
    as a float, or ValueError naming it and the range. (Roads take any positive delay: a
    tiny wheelbase is how tests/test_random_roads.py checks the slope against the height.)"""
    ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if not (ok and math.isfinite(value) and 0 < value <= WHEELBASE_MAX):
        raise ValueError(f"parameter 'wheelbase' must be a number in (0, {WHEELBASE_MAX:g}] m "
                         f"(a + b within the vehicle table's ranges); got {value!r}")
    return float(value)


def check_value(name: str, value, description: str = "") -> float:
    """Return ``value`` as float, or raise ValueError naming ``name``, the value and its range."""
    low, high, unit = RANGES[name]
    label = f"'{name}'" + (f" ({description})" if description else "")
    ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if not (ok and math.isfinite(value) and low <= value <= high):
        raise ValueError(f"parameter {label} must be a number in {range_text(name)}; "
                         f"got {value!r}")
    return float(value)


def check_values(name: str, values: np.ndarray) -> None:
    """Raise ValueError naming ``name`` and its range if any entry is outside :data:`RANGES`."""
    low, high, _ = RANGES[name]
    bad = ~(np.isfinite(values) & (values >= low) & (values <= high))
    if np.any(bad):
        raise ValueError(f"'{name}' must be in {range_text(name)}; got "
                         f"{values[bad].ravel()[:3].tolist()}")


class ParameterError(ValueError):
    """A value an object refuses, in a message that names values as ``$speed`` (a
    ``string.Template``), so that a caller can word it in its own names with no text rewriting:
    the notebooks' check cell names the road's ``speed`` ``road_speed``, through the
    declarations' ``owner`` fields (``inputs.check_parameters``). *holder* ("road") opens only the
    object's own wording: "road parameters 'length' / 'speed' give ..."."""

    def __init__(self, template: str, holder: str = ""):
        self.template, self.holder = template, holder
        super().__init__(f"{holder} {self.worded()}".lstrip())

    def worded(self, names: Mapping[str, str] | None = None) -> str:
        """The message with each value called ``names[name]`` (default: its own name), quoted."""
        names = names or {}
        template = string.Template(self.template)
        return template.safe_substitute({name: repr(names.get(name, name))
                                         for name in template.get_identifiers()})


def shown(value) -> str:
    """``repr(value)`` inside a :class:`ParameterError` template: a ``$`` in it doubled, so that
    the template shows it as given rather than taking it for a value's name."""
    return repr(value).replace("$", "$$")


def check_type(name: str, value, cls, what: str):
    """*value* if it is a *cls*, else TypeError: ``parameter 'name' must be <what>; got <type>``
    (instead of an AttributeError from deep inside)."""
    if not isinstance(value, cls):
        raise TypeError(f"parameter {name!r} must be {what}; got {type(value).__name__}")
    return value


def float_array(name: str, value) -> np.ndarray:
    """*value* as a float array, or ValueError naming *name* if it holds no numbers (a text,
    None, a ragged list): numpy's own message does not say which argument it was."""
    if value is None or isinstance(value, (str, dict)):
        raise ValueError(f"parameter {name!r} must be numbers (an array); got {value!r}")
    try:
        return np.asarray(value, dtype=float)
    except (ValueError, TypeError):
        raise ValueError(f"parameter {name!r} must be numbers (an array); got "
                         f"{repr(value)[:80]}") from None


def read_parameter_table(path: Path = PARAMETER_TABLE) -> list[dict]:
    """Rows of the parameter table (model, name, symbol, value, unit, description, source, note)."""
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


class _Parameters:
    """Shared behaviour: validation, overrides, table access."""

    model = ""

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = check_value(field.name, getattr(self, field.name),
                                field.metadata.get("description", ""))
            object.__setattr__(self, field.name, value)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    def replace(self, **overrides):
        """A copy with some values changed; unknown names raise ValueError."""
        unknown = sorted(set(overrides) - set(self.names()))
        if unknown:
            raise ValueError(
                f"unknown {self.model}-car parameter(s) {unknown}; allowed names: {self.names()}")
        return dataclasses.replace(self, **overrides)

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)

    @classmethod
    def table(cls):
        """The rows of ``data/vehicle_parameters.csv`` for this model, as a pandas DataFrame."""
        rows = [r for r in read_parameter_table() if r["model"] == cls.model]
        return pd.DataFrame(rows).drop(columns="model").set_index("name")

    @classmethod
    def _from_rows(cls, **overrides):
        values = {r["name"]: float(r["value"])
                  for r in read_parameter_table() if r["model"] == cls.model}
        missing = sorted(set(cls.names()) - set(values))
        if missing:
            raise ValueError(f"{PARAMETER_TABLE} lacks {cls.model}-car parameter(s) {missing}")
        return cls(**values).replace(**overrides)


def _field(description: str, unit: str):
    return dataclasses.field(metadata={"description": description, "unit": unit})


@dataclass(frozen=True)
class QuarterCarParameters(_Parameters):
    """Quarter car (paper section 2.1, Table 2). SI units."""

    model = "quarter"
    ms: float = _field("sprung mass", "kg")
    mu: float = _field("unsprung mass", "kg")
    ks: float = _field("suspension spring stiffness", "N/m")
    cs: float = _field("suspension damping coefficient", "N s/m")
    kt: float = _field("tyre stiffness", "N/m")
    ct: float = _field("tyre damping coefficient", "N s/m")

    @classmethod
    def from_table(cls, **overrides) -> "QuarterCarParameters":
        """Table 2 values from ``data/vehicle_parameters.csv``, with optional overrides."""
        return cls._from_rows(**overrides)


REAR_SPRING_CHOICES = {"3800": 3800.0, "38000": 38000.0}


def rear_spring_choice(value) -> str:
    """The rear-spring choice ``"3800"`` or ``"38000"``, given as that text or that number."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) \
            and float(value) in REAR_SPRING_CHOICES.values():
        value = str(int(value))
    if not isinstance(value, str) or value not in REAR_SPRING_CHOICES:
        raise ValueError(f"parameter 'rear_spring' must be one of {list(REAR_SPRING_CHOICES)}"
                         f" (N/m); got {value!r}")
    return value


@dataclass(frozen=True)
class FullCarParameters(_Parameters):
    """Full car, 7 DOF (paper section 2.2, Table 2). SI units; stiffness and damping per corner."""

    model = "full"
    ms: float = _field("sprung mass", "kg")
    mu: float = _field("unsprung mass of each wheel", "kg")
    ksf: float = _field("front suspension spring stiffness", "N/m")
    ksr: float = _field("rear suspension spring stiffness", "N/m")
    csf: float = _field("front suspension damping coefficient", "N s/m")
    csr: float = _field("rear suspension damping coefficient", "N s/m")
    kt: float = _field("tyre stiffness", "N/m")
    ct: float = _field("tyre damping coefficient", "N s/m")
    ixx: float = _field("roll moment of inertia", "kg m^2")
    iyy: float = _field("pitch moment of inertia", "kg m^2")
    a: float = _field("distance from the CG to the front axle", "m")
    b: float = _field("distance from the CG to the rear axle", "m")
    w: float = _field("track (width of the sprung mass)", "m")

    @classmethod
    def from_table(cls, rear_spring: str = "3800", **overrides) -> "FullCarParameters":
        """Table 2 values, with optional overrides.

        ``rear_spring`` chooses Ksr: ``"3800"`` (the paper's printed value, default) or
        ``"38000"`` (the evidently intended value, docs/decisions.md §2). An explicit ``ksr=``
        override wins over both.
        """
        chosen = {"ksr": REAR_SPRING_CHOICES[rear_spring_choice(rear_spring)]}
        chosen.update(overrides)
        return cls._from_rows(**chosen)

    @property
    def wheelbase(self) -> float:
        return self.a + self.b


def published_designs() -> dict:
    """The paper's published designs, Tables 3-5, and its claims, as printed
    (``data/paper/published_designs.json``)."""
    with open(DATA_DIR / "paper" / "published_designs.json", encoding="utf-8") as handle:
        return json.load(handle)
