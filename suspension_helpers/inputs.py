"""A notebook's papermill parameters, checked before any work by the objects they build.

Each notebook's ``parameters`` cell holds literals only; the next cell calls
:func:`check_parameters` on them. It checks nothing itself: it builds the objects the
notebook needs and lets each validate its own values (vehicle parameters, road settings, GA
options, the objectives' alpha and wheel constraint), translating a message's name to the
notebook's parameter name (``'speed'`` -> ``'road_speed'``). So ``-p road_speed 1e6`` fails
in that cell with ``parameter 'road_speed' must be a number in [0.1, 70] m/s; got 1000000.0``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from .ga import GAOptions
from .objectives import CHOICES, check_alpha, check_choice
from .parameters import FullCarParameters, QuarterCarParameters, rear_spring_choice
from .roads import RoadInput, RoadSettings, full_car_road, quarter_car_road

# notebook parameter -> the name its object uses
ROAD_PARAMETERS = {"road_height": "height", "road_length": "length", "road_speed": "speed",
                   "road_spacing": "spacing", "road_start": "start",
                   "left_right_delay": "left_right_delay", "horizon": "horizon", "dt": "dt",
                   "road_shape": "shape"}
GA_PARAMETERS = {"seed": "seed", "population_size": "population_size",
                 "generations": "max_generations", "elite_count": "elite_count",
                 "crossover_fraction": "crossover_fraction"}


@dataclass
class NotebookInputs:
    """What a notebook's parameters build: vehicle, road, GA options (None if the notebook
    runs no GA), and the parameter values themselves (``values``, for results.json)."""

    params: QuarterCarParameters | FullCarParameters
    road: RoadInput
    ga: GAOptions | None
    log_genes: bool = False
    values: dict = field(default_factory=dict)


def _renamed(err: ValueError, names: dict) -> ValueError:
    """The same error with each object's parameter name replaced by the notebook's."""
    text = str(err).replace("road parameter", "parameter")
    for notebook_name, name in names.items():
        text = text.replace(f"'{name}'", f"'{notebook_name}'")
        text = re.sub(rf"^{name} must", f"parameter '{notebook_name}' must", text)
    return ValueError(text)


def check_parameters(values: dict, model: str) -> NotebookInputs:
    """Build (and so validate) what a notebook's parameters describe, before any work."""
    if model not in ("quarter", "full"):
        raise ValueError(f"model must be 'quarter' or 'full'; got {model!r}")
    if not isinstance(values.get("output_dir", ""), str):
        raise ValueError(f"parameter 'output_dir' must be a string; got {values['output_dir']!r}")
    vehicle = values.get("vehicle", {})
    if not isinstance(vehicle, dict):
        raise ValueError(f"parameter 'vehicle' must be a dict of Table 2 overrides; "
                         f"got {vehicle!r}")
    if model == "quarter":
        params = QuarterCarParameters.from_table(**vehicle)
    else:
        params = FullCarParameters.from_table(
            rear_spring=rear_spring_choice(values.get("rear_spring", "3800")), **vehicle)

    road_kw = {ROAD_PARAMETERS[k]: v for k, v in values.items() if k in ROAD_PARAMETERS}
    try:
        settings = RoadSettings(**road_kw)
        road = (quarter_car_road(settings) if model == "quarter"
                else full_car_road(settings, wheelbase=params.wheelbase))
    except ValueError as err:
        raise _renamed(err, ROAD_PARAMETERS) from None

    options = None
    if any(k in values for k in GA_PARAMETERS):
        try:
            options = GAOptions(**{GA_PARAMETERS[k]: v for k, v in values.items()
                                   if k in GA_PARAMETERS})
        except ValueError as err:
            raise _renamed(err, GA_PARAMETERS) from None
    log_genes = values.get("log_genes", False)
    if not isinstance(log_genes, bool):
        raise ValueError(f"parameter 'log_genes' must be True or False; got {log_genes!r}")
    if "alpha" in values:
        check_alpha(values["alpha"])
    for option in ("comfort", "wheel_constraint", "frequencies", "cost_horizon"):
        if values.get(option) is not None:        # None: each variant's own (objectives)
            check_choice(option, values[option], CHOICES[option])
    if "rear_spring" in values:
        values = {**values, "rear_spring": rear_spring_choice(values["rear_spring"])}
    return NotebookInputs(params, road, options, log_genes,
                          {k: v for k, v in values.items() if k != "output_dir"})
