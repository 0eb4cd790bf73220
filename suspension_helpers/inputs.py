"""Checking a notebook's papermill parameters early, with messages that name the parameter.

Each notebook's ``parameters`` cell holds literals only; the next cell calls
:func:`check_parameters` on them, which raises ``ValueError("parameter 'road_speed' must be ...")``
before any work is done, and builds the objects the notebook needs (vehicle parameters, road).
"""
from __future__ import annotations

import math
import numbers

from .objectives import WHEEL_CONSTRAINTS
from .parameters import REAR_SPRING_CHOICES, FullCarParameters, QuarterCarParameters
from .roads import RoadSettings, full_car_road, quarter_car_road

ROAD_PARAMETERS = {"road_height": "height", "road_length": "length", "road_speed": "speed",
                   "road_spacing": "spacing", "road_start": "start",
                   "left_right_delay": "left_right_delay", "horizon": "horizon", "dt": "dt",
                   "road_shape": "shape"}


def _integer(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"parameter '{name}' must be an integer in [{low}, {high}]; "
                         f"got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"parameter '{name}' must be an integer in [{low}, {high}]; "
                         f"got {value!r}")
    return int(value)


def _number(name, value, low, high, low_open=False):
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    if ok:
        value = float(value)
        ok = math.isfinite(value) and (value > low if low_open else value >= low) and value <= high
    if not ok:
        left = "(" if low_open else "["
        raise ValueError(f"parameter '{name}' must be a number in {left}{low}, {high}]; "
                         f"got {value!r}")
    return value


def check_parameters(values: dict, model: str) -> dict:
    """Validate a notebook's parameters; return them with built objects added.

    Adds ``params`` (vehicle parameters with the ``vehicle`` overrides), ``road_settings``
    and ``road`` (the sampled road for the model). Unknown keys are passed through.
    """
    if model not in ("quarter", "full"):
        raise ValueError(f"model must be 'quarter' or 'full'; got {model!r}")
    out = dict(values)
    if "seed" in values:
        out["seed"] = _integer("seed", values["seed"], 0, 2 ** 32 - 1)
    if "population_size" in values:
        out["population_size"] = _integer("population_size", values["population_size"], 2, 10000)
    if "generations" in values:
        out["generations"] = _integer("generations", values["generations"], 1, 10000)
    if "elite_count" in values:
        top = out.get("population_size", 10000) - 1
        out["elite_count"] = _integer("elite_count", values["elite_count"], 0, top)
    if "crossover_fraction" in values:
        out["crossover_fraction"] = _number("crossover_fraction", values["crossover_fraction"],
                                            0, 1)
    if "alpha" in values:
        out["alpha"] = _number("alpha", values["alpha"], 0, 1e12)
    if "log_genes" in values and not isinstance(values["log_genes"], bool):
        raise ValueError(f"parameter 'log_genes' must be True or False; "
                         f"got {values['log_genes']!r}")
    if "wheel_constraint" in values and values["wheel_constraint"] not in WHEEL_CONSTRAINTS:
        raise ValueError(f"parameter 'wheel_constraint' must be one of {WHEEL_CONSTRAINTS}; "
                         f"got {values['wheel_constraint']!r}")
    for name in ("lower_bounds", "upper_bounds"):
        if name in values:
            bounds = values[name]
            if not isinstance(bounds, (list, tuple)) or not all(
                    isinstance(b, numbers.Real) and math.isfinite(b) and b > 0 for b in bounds):
                raise ValueError(f"parameter '{name}' must be a list of finite numbers > 0; "
                                 f"got {bounds!r}")
    if "lower_bounds" in values and "upper_bounds" in values:
        lo, hi = values["lower_bounds"], values["upper_bounds"]
        if len(lo) != len(hi):
            raise ValueError(f"parameters 'lower_bounds' and 'upper_bounds' must have the same "
                             f"length; got {len(lo)} and {len(hi)}")
        for i, (a, b) in enumerate(zip(lo, hi)):
            if not a < b:
                raise ValueError(f"parameter 'lower_bounds'[{i}] = {a} must be below "
                                 f"'upper_bounds'[{i}] = {b}")
    if "lqr_weights" in values:
        weights = values["lqr_weights"]
        if not isinstance(weights, dict):
            raise ValueError(f"parameter 'lqr_weights' must be a dict of output name -> weight "
                             f">= 0; got {weights!r}")
        for key, q in weights.items():
            _number(f"lqr_weights[{key!r}]", q, 0, 1e12)
    if "output_dir" in values and not isinstance(values["output_dir"], str):
        raise ValueError(f"parameter 'output_dir' must be a string; got {values['output_dir']!r}")

    vehicle = values.get("vehicle", {}) or {}
    if not isinstance(vehicle, dict):
        raise ValueError(f"parameter 'vehicle' must be a dict of Table 2 overrides; got {vehicle!r}")
    if model == "quarter":
        params = QuarterCarParameters.from_table(**vehicle)
    else:
        rear = values.get("rear_spring", "3800")
        rear = str(int(rear)) if isinstance(rear, numbers.Real) and not isinstance(rear, bool) else rear
        if rear not in REAR_SPRING_CHOICES:
            raise ValueError(f"parameter 'rear_spring' must be one of {sorted(REAR_SPRING_CHOICES)}"
                             f"; got {values.get('rear_spring')!r}")
        params = FullCarParameters.from_table(rear_spring=rear, **vehicle)
    road_kw = {}
    for name, field in ROAD_PARAMETERS.items():
        if name in values:
            road_kw[field] = values[name]
    try:
        settings = RoadSettings(**road_kw)
    except ValueError as err:
        text = str(err)
        for name, field in ROAD_PARAMETERS.items():
            text = text.replace(f"road parameter '{field}'", f"parameter '{name}'")
        raise ValueError(text) from None
    out["params"] = params
    out["road_settings"] = settings
    out["road"] = (quarter_car_road(settings) if model == "quarter"
                   else full_car_road(settings, wheelbase=params.wheelbase))
    return out
