"""A notebook's papermill parameters, checked before any work.

Each notebook's ``parameters`` cell holds literals only; the next cell calls
:func:`check_parameters` on them. Every value is first checked against its declaration
(``declarations.PARAMETERS``: kind, range or choices, with the notebook's own name), so
``-p road_speed 1e6`` fails there with ``parameter 'road_speed' must be a number in [0.1, 70]
m/s; got 1000000.0``, whether or not the notebook then uses the value. Then the objects the
notebook needs are built, and each checks what only it can (a bump of at least 10 samples, a
horizon that outlasts the road, the Table 2 overrides, the ISO 8608 road's length at its
speed, built and checked even when ``random_class`` None turns it off). Such a message is a
``parameters.ParameterError``, a template over the object's names for the values, which this
module words in the notebook's names through the declarations' ``owner`` fields. The study runner
calls :func:`check_parameters` too, before any kernel starts (``notebook_parameters.check_inputs``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from .actuators import SemiActiveDamper, check_controller_rates
from .declarations import PARAMETERS, check as check_declared
from .ga import GAOptions
from .objectives import QUARTER_CAR_LQR_WEIGHTS, check_lqr_weights, full_car_lqr_weights
from .parameters import FullCarParameters, ParameterError, QuarterCarParameters
from .random_roads import MAX_SAMPLES, RandomRoadSettings, check_class, check_speed
from .roads import RoadInput, RoadSettings, full_car_road, quarter_car_road

# notebook parameter -> the name its object gives it (the declarations' owner names)
ROAD_PARAMETERS = {name: PARAMETERS[name].owner for name in
                   ("road_height", "road_length", "road_speed", "road_spacing", "road_start",
                    "left_right_delay", "horizon", "dt", "road_shape")}
# an ISO 8608 road a notebook may ride besides the bump (random_class None: none)
RANDOM_ROAD_PARAMETERS = {name: PARAMETERS[name].owner for name in
                          ("random_class", "random_speed", "random_length", "road_seed")}
GA_PARAMETERS = {name: PARAMETERS[name].owner or name for name in
                 ("seed", "population_size", "generations", "elite_count", "crossover_fraction",
                  "polish", "polish_evaluations")}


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


def _in_notebook_names(err: ParameterError, parameters: dict) -> ValueError:
    """*err* worded in the notebook's names (*parameters*: notebook name -> the object's)."""
    return ValueError(err.worded({name: notebook for notebook, name in parameters.items()}))


def check_parameters(values: dict, model: str) -> NotebookInputs:
    """Build (and so validate) what a notebook's parameters describe, before any work."""
    if model not in ("quarter", "full"):
        raise ValueError(f"model must be 'quarter' or 'full'; got {model!r}")
    if not isinstance(values.get("output_dir", ""), str):
        raise ValueError(f"parameter 'output_dir' must be a string; got {values['output_dir']!r}")
    original = dict(values)
    values = check_declared(values)
    vehicle = values.get("vehicle", {})
    if not all(isinstance(name, str) for name in vehicle):
        raise ValueError(f"parameter 'vehicle' must map Table 2 names (texts) to values; got {vehicle!r}")
    if "lqr_weights" in values:
        check_lqr_weights(values["lqr_weights"], QUARTER_CAR_LQR_WEIGHTS if model == "quarter"
                          else full_car_lqr_weights())
    if model == "quarter":
        params = QuarterCarParameters.from_table(**vehicle)
    else:
        params = FullCarParameters.from_table(rear_spring=values.get("rear_spring", "3800"), **vehicle)

    road_kw = {ROAD_PARAMETERS[k]: v for k, v in values.items() if k in ROAD_PARAMETERS}
    try:
        settings = RoadSettings(**road_kw)
        road = (quarter_car_road(settings) if model == "quarter"
                else full_car_road(settings, wheelbase=params.wheelbase))
    except ParameterError as err:
        raise _in_notebook_names(err, ROAD_PARAMETERS) from None

    options = None
    if any(k in values for k in GA_PARAMETERS):
        try:
            options = GAOptions(**{GA_PARAMETERS[k]: v for k, v in values.items()
                                   if k in GA_PARAMETERS})
        except ParameterError as err:
            raise _in_notebook_names(err, GA_PARAMETERS) from None
    log_genes = values.get("log_genes")
    random_road = None
    if "random_class" in values:
        random_road = random_road_settings(**{k: values[k] for k in RANDOM_ROAD_PARAMETERS if k in values},
                                           longest_wavelength=1000.0 if model == "full" else 100.0)
    if {"c_min", "c_max"} <= set(values):              # notebook 12's semi-active damper
        SemiActiveDamper(values["c_min"], values["c_max"])     # refuses c_min above c_max
    if "control_dt" in values:                         # notebook 12's controller rates
        for name in ("controller_rates", "controller_rate"):
            if name in values:
                check_controller_rates(values[name], values["control_dt"], name)
    kept = {k: (values[k] if k == "rear_spring" else original[k]) for k in values}
    return NotebookInputs(params, road, options, log_genes,
                          {k: v for k, v in kept.items() if k != "output_dir"}, random_road)


def notebook_inputs(namespace, model: str) -> NotebookInputs:
    """:func:`check_parameters` on a notebook's parameters, taken from its namespace (the check
    cell's ``globals()``, right after papermill's injected cell): every declared parameter the
    namespace holds, and ``output_dir``."""
    return check_parameters({name: namespace[name] for name in (*PARAMETERS, "output_dir")
                             if name in namespace}, model)


def random_road_settings(random_class=None, random_speed=20.0, random_length=2000.0,
                         road_seed=1, longest_wavelength=100.0) -> RandomRoadSettings | None:
    """The ISO 8608 road a notebook rides besides the bump (``random_roads``): class
    ``random_class`` (None: no random road) at ``random_speed`` m/s, ``random_length`` m of
    profile from seed ``road_seed``, wavelengths from ``longest_wavelength`` (100 m; the full
    car 1000 m: with independent tracks its warp is stationary down to the longest, and those
    above 100 m hold 0.5-5 % of the travel's variance) down to 0.1 m; the time step 1 ms, or
    less at speeds above 20 m/s (five samples a 0.1 m wavelength). Errors name the notebook's
    parameters; with ``random_class`` None the other values are still checked."""
    # None: no road is ridden, but its values are checked as a class C road's (the class
    # changes no check), so a value the notebook then ignores is no nonsense either
    road_class = "C" if random_class is None else random_class
    try:
        check_class(road_class), check_speed(random_speed)
    except ParameterError as err:
        raise _in_notebook_names(err, RANDOM_ROAD_PARAMETERS) from None
    dt = min(1e-3, 0.02 / random_speed)
    longest = MAX_SAMPLES * random_speed * dt
    if isinstance(random_length, (int, float)) and not isinstance(random_length, bool) and random_length > longest:
        raise ValueError(f"parameter 'random_length' must be at most {longest:g} m at {random_speed:g} m/s "
                         f"({MAX_SAMPLES:,} samples of {dt * 1e3:.3g} ms); got {random_length!r}")
    try:
        settings = RandomRoadSettings(road_class=road_class, speed=random_speed, length=random_length,
                                      seed=road_seed, dt=dt, band=(1 / longest_wavelength, 10.0))
    except ParameterError as err:
        raise _in_notebook_names(err, RANDOM_ROAD_PARAMETERS) from None
    return None if random_class is None else settings
