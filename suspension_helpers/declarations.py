"""Every notebook parameter, declared once: its name, default, kind, unit, range or choices and
meaning.

The notebooks' ``parameters`` cells hold the same defaults as literals (papermill needs
literals; ``tests/test_notebooks_clean.py`` holds every cell equal to this table). Everything
else that needs a parameter reads it here: the notebooks' check cell
(``inputs.check_parameters``), the study runner's checks before any kernel starts and its
``--list``, the reports' parameter tables (with units), the sweeps' problems and the explorer.
A range or a set of choices belongs to the object that uses the value (``roads.ROAD_RANGES``,
``ga.GAOptions``, ``objectives.CHOICES``, ...): the declarations point at it, they do not copy
it. ``owner`` is the name that object gives the value, where it differs (``road_speed`` is a
``RoadSettings``' ``speed``).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any

from .actuators import ACTUATOR_RANGES, DAMPER_RANGE
from .explorer import ROADS, check_start
from .ga import DEFAULT_POLISH_EVALUATIONS, MAX_GENERATIONS, MAX_POLISH_EVALUATIONS, MAX_POPULATION
from .objectives import ALPHA_RANGE, BOUNDS, CHOICES, VARIANTS, check_bounds
from .parameters import REAR_SPRING_CHOICES
from .pareto import MIN_POPULATION_PER_OBJECTIVE, OBJECTIVES
from .random_roads import ISO_CLASSES
from .roads import ROAD_RANGES, SHAPES

KINDS = ("int", "float", "bool", "text", "choice", "mapping", "list")


@dataclass(frozen=True)
class Parameter:
    """One notebook parameter. ``kind``: one of :data:`KINDS`; numbers in ``[low, high]``
    (``unit``); a choice among ``choices``; a list of items of kind ``items`` (numbers in
    ``[low, high]`` or among ``choices``); None allowed where ``none`` says what it means."""

    name: str
    default: Any
    kind: str
    meaning: str
    unit: str = "-"
    low: float | None = None
    high: float | None = None
    choices: tuple = ()
    none: str = ""
    items: str | None = None
    owner: str | None = None
    entries: Any = None   # a mapping's own check of its entries (ValueError naming the entry)

    def allowed(self) -> str:
        """What the parameter takes, in words."""
        if self.kind in ("int", "float"):
            unit = "" if self.unit == "-" else f" {self.unit}"
            text = (f"{'an integer' if self.kind == 'int' else 'a number'} in "
                    f"[{_number(self.low)}, {_number(self.high)}]{unit}")
        elif self.kind == "bool":
            text = "True, False or None" if self.none else "True or False"
        elif self.kind == "choice":
            text = f"one of {self.choices}"
        elif self.kind == "list":
            what = (f"numbers in [{_number(self.low)}, {_number(self.high)}]"
                    + ("" if self.unit == "-" else f" {self.unit}")) if self.items == "float" \
                else f"values of {self.choices}"
            text = f"a non-empty list of {what}"
        elif self.kind == "mapping":
            text = "a mapping (dict)"
        else:
            text = "a text"
        if self.none:
            text += f" ({self.none})" if self.kind == "bool" else f", or None ({self.none})"
        return text

    def check(self, value):
        """``value`` as the notebook gets it (an int where a float is declared becomes a float;
        ``rear_spring`` also takes the numbers 3800 and 38000), or ValueError: ``parameter
        'name' must be <allowed>; got <value>``."""
        if value is None and self.none:
            return None
        ok, passed = _fits(self, value)
        if not ok:
            raise ValueError(f"parameter {self.name!r} must be {self.allowed()}; got {value!r}")
        if self.entries is not None:
            self.entries(passed)
        return passed


def _number(x) -> str:
    return "2**32 - 1" if x == 2 ** 32 - 1 else f"{x:g}"


def _is_number(value) -> bool:
    return (isinstance(value, numbers.Real) and not isinstance(value, bool)
            and math.isfinite(float(value)))


def _fits(p: Parameter, value) -> tuple[bool, Any]:
    """(value fits the declaration, the value to pass on)."""
    if p.kind == "int":
        return (isinstance(value, numbers.Integral) and not isinstance(value, bool)
                and p.low <= value <= p.high), value
    if p.kind == "float":
        return (_is_number(value) and p.low <= value <= p.high,
                float(value) if _is_number(value) else value)
    if p.kind == "bool":
        return isinstance(value, bool), value
    if p.kind == "choice":
        if p.name == "rear_spring" and _is_number(value) and str(int(value)) in p.choices \
                and float(value) == int(value):
            return True, str(int(value))
        return isinstance(value, str) and value in p.choices, value
    if p.kind == "list":
        if not isinstance(value, list) or not value:
            return False, value
        if p.items == "float":
            ok = all(_is_number(v) and p.low <= v <= p.high for v in value)
            return ok, [float(v) for v in value] if ok else value
        return all(isinstance(v, str) and v in p.choices for v in value), value
    if p.kind == "mapping":
        return isinstance(value, dict), value
    return isinstance(value, str), value


def _road(name, owner, default, meaning):
    low, high, unit = ROAD_RANGES[owner]
    return Parameter(name, default, "float", meaning, unit, low, high, owner=owner)


_speed = ROAD_RANGES["speed"]
_height = ROAD_RANGES["height"]
_force = ACTUATOR_RANGES["force_limit"]
_bandwidth = ACTUATOR_RANGES["bandwidth"]
_sample = ACTUATOR_RANGES["sample_time"]
_rate = (1 / _sample[1], 1 / _sample[0], "Hz")     # a controller's rate: 1 / its sample time
_damper = DAMPER_RANGE
DECLARED = (
    # the GA (ga.GAOptions, paper Table 1)
    Parameter("seed", 2024, "int", "seed of the GA's (or the fronts') random generator", low=0,
              high=2 ** 32 - 1),
    Parameter("population_size", 100, "int", "designs per GA generation (Table 1)", low=2,
              high=MAX_POPULATION, owner="population_size"),
    Parameter("generations", 50, "int", "GA generations (Table 1)", low=1, high=MAX_GENERATIONS,
              owner="max_generations"),
    Parameter("elite_count", 5, "int", "designs passed on unchanged each generation (Table 1)",
              low=0, high=MAX_POPULATION - 1),
    Parameter("crossover_fraction", 0.8, "float", "share of the non-elite children made by "
              "crossover (Table 1)", low=0.0, high=1.0),
    Parameter("polish", None, "bool", "a local polish after the GA (MATLAB's HybridFcn)",
              none="each variant's own: the physical variant polished, the printed not"),
    Parameter("polish_evaluations", DEFAULT_POLISH_EVALUATIONS, "int", "the polish's budget of "
              "designs", low=1, high=MAX_POLISH_EVALUATIONS),
    Parameter("log_genes", None, "bool", "evolve the PID gains as log10",
              none="each variant's own: the physical variant log-scaled, the printed linear"),
    Parameter("bounds", {}, "mapping", "the GA's bounds by variable or kind, e.g. "
              "{'kp': [1, 50000]} (Table 1's otherwise)", entries=check_bounds),
    # the objectives
    Parameter("alpha", 10000.0, "float", "penalty weight of the constraint-based cost (Table 1)",
              low=ALPHA_RANGE[0], high=ALPHA_RANGE[1]),
    Parameter("comfort", "weighted", "choice", "f and g1 on the ISO 2631-1 Wk-weighted or the "
              "plain body acceleration", choices=CHOICES["comfort"]),
    Parameter("wheel_constraint", None, "choice", "g5 / g11-g14: the wheel against zero "
              "(printed), against the road, or off", choices=CHOICES["wheel_constraint"],
              none="each variant's own"),
    Parameter("lqr_weights", {}, "mapping", "GA-LQR weights by output name (Bryson's rule "
              "otherwise)"),
    # the bump (roads.RoadSettings)
    _road("road_height", "height", 0.10, "height of each cosine bump"),
    _road("road_length", "length", 5.0, "length of each bump along the road"),
    _road("road_speed", "speed", 2.5, "vehicle speed over the bumps"),
    _road("road_spacing", "spacing", 2.5, "flat road between the two bumps"),
    _road("road_start", "start", 1.25, "flat road before the first bump"),
    _road("left_right_delay", "left_right_delay", 0.25, "right wheels behind the left ones "
          "(full car)"),
    _road("horizon", "horizon", 10.0, "simulated time"),
    _road("dt", "dt", 0.002, "time step"),
    Parameter("road_shape", "cosine", "choice", "bump shape (eq. 2.15 or the cleat of 2.14)",
              choices=SHAPES, owner="shape"),
    # the vehicle
    Parameter("vehicle", {}, "mapping", "Table 2 values to replace, e.g. {'ms': 400.0}"),
    Parameter("rear_spring", "3800", "choice", "the full car's Ksr: as printed, or the evident "
              "38000 N/m (also given as a number)", unit="N/m", choices=tuple(REAR_SPRING_CHOICES)),
    # ISO 8608 roads
    Parameter("random_class", "C", "choice", "ISO 8608 class of the random road ridden besides "
              "the bump", choices=tuple(ISO_CLASSES), none="the bump alone", owner="road_class"),
    Parameter("random_speed", 20.0, "float", "speed on the ISO 8608 road", _speed[2], _speed[0],
              _speed[1], owner="speed"),
    Parameter("random_length", 2000.0, "float", "metres of ISO 8608 profile simulated", "m",
              100.0, 1e6, owner="length"),
    Parameter("road_seed", 1, "int", "seed of the ISO 8608 profile's phases", low=0,
              high=2 ** 32 - 1, owner="seed"),
    Parameter("road_class", "C", "choice", "ISO 8608 class of the random-road GA and fronts",
              choices=tuple(ISO_CLASSES)),
    Parameter("road_classes", ["A", "B", "C", "D", "E"], "list", "ISO 8608 classes of the "
              "tables", choices=tuple(ISO_CLASSES), items="choice"),
    Parameter("speeds", [10.0, 20.0, 30.0, 40.0], "list", "speeds of the random-road tables",
              _speed[2], _speed[0], _speed[1], items="float"),
    Parameter("simulated_seconds", 120.0, "float", "seconds of random road simulated against "
              "the exact RMS", "s", 60.0, 3600.0),
    # other notebooks
    Parameter("designs_from", "references", "choice", "the designs of notebooks 02-06: the "
              "committed references or the latest study run", choices=("references", "study")),
    Parameter("front_population", 80, "int", "NSGA-II population of each Pareto front",
              low=MIN_POPULATION_PER_OBJECTIVE * len(OBJECTIVES), high=MAX_POPULATION),
    Parameter("front_generations", 50, "int", "NSGA-II generations of each Pareto front", low=1,
              high=MAX_GENERATIONS),
    Parameter("front_seeds", 5, "int", "seeds of each Pareto front", low=1, high=50),
    Parameter("start", {}, "mapping", "the explorer's start design and road, e.g. "
              "{'kp': 20000.0}", entries=check_start),
    Parameter("road", "bump", "choice", "the explorer's road: the bump or an ISO 8608 class",
              choices=ROADS),
    Parameter("seeds", 10, "int", "GA seeds of each robustness problem", low=1, high=1000),
    Parameter("bump_speeds", [2.5, 5.0, 7.5, 10.0], "list", "bump speeds of the robustness "
              "sweep", _speed[2], _speed[0], _speed[1], items="float"),
    Parameter("bump_heights", [0.05, 0.10, 0.15], "list", "bump heights of the robustness "
              "sweep", _height[2], _height[0], _height[1], items="float"),
    Parameter("variants", ["printed", "physical"], "list", "objective variants of the "
              "robustness sweep", choices=tuple(VARIANTS), items="choice"),
    Parameter("workers", 0, "int", "dask workers of the robustness sweep (0: one per core)",
              low=0, high=1024),
    Parameter("sweep_dir", "../output/sweeps/11_robustness", "text", "where the robustness "
              "sweep keeps its finished runs"),
    # real actuators and semi-active dampers (notebook 12, suspension_helpers.actuators)
    Parameter("force_limit", None, "float", "the real actuator's force limit", _force[2],
              _force[0], _force[1], none="the paper's g8 limits: 400 N on the quarter car, 1000 N "
              "front and 1500 N rear on the full car"),
    Parameter("bandwidth", 10.0, "float", "the real actuator's bandwidth (a first-order lag)",
              _bandwidth[2], _bandwidth[0], _bandwidth[1]),
    Parameter("controller_rate", 1000.0, "float", "the real controller's sample rate",
              _rate[2], _rate[0], _rate[1]),
    Parameter("force_limits", [100.0, 200.0, 400.0, 1000.0, 2000.0], "list", "force limits of "
              "the actuator sweep", _force[2], _force[0], _force[1], items="float"),
    Parameter("bandwidths", [1.0, 2.0, 5.0, 10.0, 20.0, 50.0], "list", "bandwidths of the "
              "actuator sweep", _bandwidth[2], _bandwidth[0], _bandwidth[1], items="float"),
    Parameter("controller_rates", [2000.0, 1000.0, 500.0, 200.0, 100.0], "list", "controller "
              "rates of the actuator sweep (each sample a whole multiple of control_dt)",
              _rate[2], _rate[0], _rate[1], items="float"),
    Parameter("control_dt", 0.0005, "float", "time step of the sampled-control runs on the bump",
              "s", _sample[0], 0.002),
    Parameter("c_min", BOUNDS["cs"][0], "float", "the semi-active damper's lowest coefficient "
              "(Table 1's lower bound of Cs)",
              _damper[2], _damper[0], _damper[1]),
    Parameter("c_max", BOUNDS["cs"][1], "float", "the semi-active damper's highest coefficient "
              "(Table 1's upper bound of Cs)",
              _damper[2], _damper[0], _damper[1]),
    Parameter("semi_active_population", 30, "int", "GA population of the semi-active gains "
              "(one or two variables)", low=2, high=MAX_POPULATION, owner="population_size"),
    Parameter("semi_active_generations", 20, "int", "GA generations of the semi-active gains",
              low=1, high=MAX_GENERATIONS, owner="max_generations"),
    Parameter("power_seconds", 30.0, "float", "seconds of ISO 8608 road simulated at each speed "
              "for the actuators' power", "s", 5.0, 3600.0),
)
PARAMETERS = {p.name: p for p in DECLARED}
# the notebooks' output folder: every notebook has one, set by the runner (-o), never overridden
OUTPUT_DIR = "output_dir"


def declared(name: str) -> Parameter:
    """The declaration of a notebook parameter, or KeyError naming it."""
    try:
        return PARAMETERS[name]
    except KeyError:
        raise KeyError(f"no notebook parameter {name!r} is declared "
                       "(suspension_helpers.declarations)") from None


def check(values: dict) -> dict:
    """Every declared value of ``values`` checked and normalised (:meth:`Parameter.check`);
    undeclared names (``output_dir``) pass through."""
    return {name: PARAMETERS[name].check(v) if name in PARAMETERS else v
            for name, v in values.items()}
