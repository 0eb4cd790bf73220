"""Vehicle parameters of the paper's Table 2, loaded from ``data/vehicle_parameters.csv``.

Two frozen dataclasses, :class:`QuarterCarParameters` and :class:`FullCarParameters`, hold the
values in SI units. Both validate on construction: masses, inertias, stiffnesses and lengths must
be finite and > 0, damping coefficients finite and >= 0, and unknown names are rejected. Every
error message names the parameter and the allowed range.

The paper prints the rear spring stiffness of the full car as Ksr = 3800 N/m, a tenth of the
front value and probably a dropped zero (NOTES section 2). The printed value is the default;
``FullCarParameters.from_table(rear_spring="38000")`` selects the alternative.
"""
from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent.parent / "data"
PARAMETER_TABLE = DATA_DIR / "vehicle_parameters.csv"

# kind of each parameter -> (allowed range text, check)
_POSITIVE = ("a finite number > 0", lambda v: math.isfinite(v) and v > 0)
_NON_NEGATIVE = ("a finite number >= 0", lambda v: math.isfinite(v) and v >= 0)

_KINDS = {
    "ms": _POSITIVE, "mu": _POSITIVE, "ks": _POSITIVE, "ksf": _POSITIVE, "ksr": _POSITIVE,
    "kt": _POSITIVE, "ixx": _POSITIVE, "iyy": _POSITIVE, "a": _POSITIVE, "b": _POSITIVE,
    "w": _POSITIVE, "cs": _NON_NEGATIVE, "csf": _NON_NEGATIVE, "csr": _NON_NEGATIVE,
    "ct": _NON_NEGATIVE,
}


def read_parameter_table(path: Path = PARAMETER_TABLE) -> list[dict]:
    """Rows of the parameter table (model, name, symbol, value, unit, description, source, note)."""
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def check_value(name: str, value, description: str = "", unit: str = "") -> float:
    """Return ``value`` as float, or raise ValueError naming ``name`` and its allowed range."""
    allowed, ok = _KINDS.get(name, _POSITIVE)
    label = f"'{name}'" + (f" ({description}, {unit})" if description else "")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {label} must be {allowed}; got {value!r}") from None
    if not ok(number):
        raise ValueError(f"parameter {label} must be {allowed}; got {value!r}")
    return number


class _Parameters:
    """Shared behaviour: validation, overrides, table access."""

    model = ""

    def __post_init__(self):
        for field in dataclasses.fields(self):
            meta = field.metadata
            value = check_value(field.name, getattr(self, field.name),
                                meta.get("description", ""), meta.get("unit", ""))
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
        import pandas as pd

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
        ``"38000"`` (the evidently intended value, NOTES section 2). An explicit ``ksr=``
        override wins over both.
        """
        if rear_spring not in REAR_SPRING_CHOICES:
            raise ValueError(
                f"rear_spring must be one of {sorted(REAR_SPRING_CHOICES)}; got {rear_spring!r}")
        chosen = {"ksr": REAR_SPRING_CHOICES[rear_spring]}
        chosen.update(overrides)
        return cls._from_rows(**chosen)

    @property
    def wheelbase(self) -> float:
        return self.a + self.b
