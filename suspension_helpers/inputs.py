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
from .random_roads import MAX_SAMPLES, RandomRoadSettings, check_class, check_speed
from .roads import RoadInput, RoadSettings, full_car_road, quarter_car_road

# notebook parameter -> the name its object uses
ROAD_PARAMETERS = {"road_height": "height", "road_length": "length", "road_speed": "speed",
                   "road_spacing": "spacing", "road_start": "start",
                   "left_right_delay": "left_right_delay", "horizon": "horizon", "dt": "dt",
                   "road_shape": "shape"}
# an ISO 8608 road a notebook may ride besides the bump (random_class None: none)
RANDOM_ROAD_PARAMETERS = {"random_class": "road_class", "random_speed": "speed",
                          "random_length": "length", "road_seed": "seed"}
GA_PARAMETERS = {"seed": "seed", "population_size": "population_size",
                 "generations": "max_generations", "elite_count": "elite_count",
                 "crossover_fraction": "crossover_fraction", "polish": "polish",
                 "polish_evaluations": "polish_evaluations"}


@dataclass
class NotebookInputs:
    """What a notebook's parameters build: vehicle, road, GA options (None if the notebook
    runs no GA), the parameter values themselves (``values``, for results.json), and the
    ISO 8608 road of :func:`random_road_settings` (None: the notebook has none, or
    ``random_class`` is None)."""

    params: QuarterCarParameters | FullCarParameters
    road: RoadInput
    ga: GAOptions | None
    log_genes: bool | None = None
    values: dict = field(default_factory=dict)
    random_road: RandomRoadSettings | None = None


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
    log_genes = values.get("log_genes")
    if not (log_genes is None or isinstance(log_genes, bool)):
        raise ValueError(f"parameter 'log_genes' must be True, False or None (each variant's own); "
                         f"got {log_genes!r}")
    if "alpha" in values:
        check_alpha(values["alpha"])
    for option in ("comfort", "wheel_constraint", "frequencies", "cost_horizon"):
        if values.get(option) is not None:        # None: each variant's own (objectives)
            check_choice(option, values[option], CHOICES[option])
    if "rear_spring" in values:
        values = {**values, "rear_spring": rear_spring_choice(values["rear_spring"])}
    random_road = None
    if "random_class" in values:
        random_road = random_road_settings(**{k: values[k] for k in RANDOM_ROAD_PARAMETERS if k in values},
                                           longest_wavelength=1000.0 if model == "full" else 100.0)
    return NotebookInputs(params, road, options, log_genes,
                          {k: v for k, v in values.items() if k != "output_dir"}, random_road)


def random_road_settings(random_class=None, random_speed=20.0, random_length=2000.0,
                         road_seed=1, longest_wavelength=100.0) -> RandomRoadSettings | None:
    """The ISO 8608 road a notebook rides besides the bump (``random_roads``): class
    ``random_class`` (None: no random road) at ``random_speed`` m/s, ``random_length`` m of
    profile from seed ``road_seed``, wavelengths from ``longest_wavelength`` (100 m; the full
    car 1000 m: with independent tracks its warp is stationary down to the longest, and those
    above 100 m hold 0.5-5 % of the travel's variance) down to 0.1 m; the time step 1 ms, or
    less at speeds above 20 m/s (five samples a 0.1 m wavelength). Errors name the notebook's
    parameters."""
    if random_class is None:
        return None
    try:
        check_class(random_class), check_speed(random_speed)
    except ValueError as err:
        raise _renamed(err, RANDOM_ROAD_PARAMETERS) from None
    dt = min(1e-3, 0.02 / random_speed)
    longest = MAX_SAMPLES * random_speed * dt
    if isinstance(random_length, (int, float)) and not isinstance(random_length, bool) and random_length > longest:
        raise ValueError(f"parameter 'random_length' must be at most {longest:g} m at {random_speed:g} m/s "
                         f"({MAX_SAMPLES:,} samples of {dt * 1e3:.3g} ms); got {random_length!r}")
    try:
        return RandomRoadSettings(road_class=random_class, speed=random_speed, length=random_length,
                                  seed=road_seed, dt=dt, band=(1 / longest_wavelength, 10.0))
    except ValueError as err:
        raise _renamed(err, RANDOM_ROAD_PARAMETERS) from None
