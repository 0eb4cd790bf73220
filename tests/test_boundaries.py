"""Bad input at the public API is one clear error, never a silent result or a traceback from
deep inside numpy (issue 22). Each case here used to give NaN signals that looked stable, an
arbitrary result, or an IndexError / broadcast error / AttributeError from inside the code."""
from __future__ import annotations

import numpy as np
import pytest

from suspension_helpers import full_car, quarter_car, quarter_car_road, simulate, simulate_peaks
from suspension_helpers import random_roads, ride_response
from suspension_helpers.ga import GAOptions
from suspension_helpers.objectives import FullCarCB, FullCarLQR, QuarterCarCB, QuarterCarLQR
from suspension_helpers.roads import RoadInput, RoadSettings


def _road_like(road, **changes):
    fields = dict(t=road.t, z=road.z, z_dot=road.z_dot, wheels=road.wheels, delays=road.delays,
                  end_of_input=road.end_of_input)
    return RoadInput(**{**fields, **changes})


def test_a_road_with_one_nan_sample_is_refused():
    """It used to simulate to NaN signals, peak [[nan]] and stable [True]."""
    road = quarter_car_road()
    z = road.z.copy()
    z[0, 100] = np.nan
    with pytest.raises(ValueError, match=r"road 'z' must be finite; it has 1 NaN or infinite "
                                         r"sample\(s\)"):
        _road_like(road, z=z)
    z_dot = road.z_dot.copy()
    z_dot[0, 5] = np.inf
    with pytest.raises(ValueError, match=r"road 'z_dot' must be finite"):
        _road_like(road, z_dot=z_dot)


@pytest.mark.parametrize("changes, message", [
    (dict(t=np.array([0.0])), r"road 't' must be at least 2 finite samples"),
    (dict(t=np.arange(10) * 0.002), r"road 'z' must have shape \(wheels, samples\) = \(1, 10\)"),
    (dict(t=np.r_[0.0, 0.002, 0.005, np.arange(3, 5001) * 0.002]),
     r"road 't' must be evenly spaced and increasing"),
    (dict(t=-np.arange(5001) * 0.002), r"road 't' must be evenly spaced and increasing"),
    (dict(delays=np.zeros(2)), r"road 'delays' must be one finite delay per wheel \(1\)"),
])
def test_a_road_whose_samples_do_not_fit_is_refused(changes, message):
    """A one-sample road used to raise an IndexError, a t shorter than z a broadcast error."""
    road = quarter_car_road()
    assert road.t.size == 5001
    with pytest.raises(ValueError, match=message):
        _road_like(road, **changes)


@pytest.mark.parametrize("outputs", [[], "zs", [3]])
def test_simulations_need_named_outputs(outputs):
    """outputs=[] used to give numpy's "need at least one array to stack"."""
    system, road = quarter_car(), quarter_car_road()
    for run in (lambda: simulate(system, road, outputs=outputs),
                lambda: simulate_peaks(system, road, outputs)):
        with pytest.raises(ValueError, match=r"outputs must be a non-empty list of output names"):
            run()


def test_a_constraint_based_cost_without_constraints_is_its_comfort_alone():
    """constraints=[] used to fail inside np.stack; with no constraint J is f, the comfort
    measure the default objective reports for the same designs."""
    for make in (QuarterCarCB, FullCarCB):
        plain, default = make(constraints=[]), make()
        X = np.vstack([plain.design_vector({}), plain.bounds()[0]])
        ev = plain.evaluate(X)
        assert ev.g.shape == (2, 0) and ev.constraint_names == []
        np.testing.assert_array_equal(ev.J, ev.f)
        np.testing.assert_array_equal(ev.f, default.evaluate(X).f)
    with pytest.raises(ValueError, match=r"constraints must be a list of constraint names"):
        QuarterCarCB(constraints="g1")


@pytest.mark.parametrize("make", [QuarterCarCB, QuarterCarLQR, FullCarCB, FullCarLQR])
def test_every_objective_refuses_an_empty_population_alike(make):
    """LQR objectives used to say "design arrays disagree", CB objectives to return []."""
    objective = make()
    with pytest.raises(ValueError, match=rf"designs must have shape \(N, {len(objective.variables)}\), "
                                         r"N >= 1"):
        objective(np.empty((0, len(objective.variables))))


@pytest.mark.parametrize("system", ["x", None, 3.0])
def test_the_stationary_response_names_a_system_that_is_no_model(system):
    """It used to raise an AttributeError from inside."""
    with pytest.raises(TypeError, match=r"parameter 'system' must be a LinearSystem"):
        ride_response.stationary_response(system, "C", 20.0)


def test_real_vehicles_are_accepted_where_the_models_take_them():
    """The CTMS bus (its tyre damping 15020 N s/m used to be refused) and a full car of a
    bus's wheelbase, simulated to finite peaks on the bump."""
    from test_models import PUBLISHED_VEHICLES

    from suspension_helpers import FullCarParameters, QuarterCarParameters, full_car_road

    bus = QuarterCarParameters.from_table(**PUBLISHED_VEHICLES["ctms_bus"])
    peaks = simulate_peaks(quarter_car(bus), quarter_car_road(), ["zs", "travel_qc"])
    assert peaks.stable.all() and np.all(np.isfinite(peaks.peak))
    coach = FullCarParameters.from_table(ms=12000.0, mu=600.0, ksf=3.0e5, ksr=3.0e5, csf=2.0e4,
                                         csr=2.0e4, kt=1.6e6, ixx=1.2e4, iyy=1.2e5, a=3.5, b=2.5,
                                         w=2.1)
    peaks = simulate_peaks(full_car(coach), full_car_road(wheelbase=coach.wheelbase), ["z"])
    assert peaks.stable.all() and np.all(np.isfinite(peaks.peak))


@pytest.mark.parametrize("model, values, message", [
    ("quarter", {"random_speed": -1.0}, r"parameter 'random_speed' must be a number in \[0.1, 70\] m/s"),
    ("quarter", {"random_length": 5e5}, r"parameter 'random_length' must be at most 40000 m at 20 m/s"),
    ("quarter", {"random_speed": 70.0, "random_length": 5e4},
     r"parameter 'random_length' must be at most 40000 m at 70 m/s \(2,000,000 samples of 0.286 ms\)"),
    ("quarter", {"road_seed": -1}, r"parameter 'road_seed' must be an integer in \[0, 2\*\*32 - 1\]"),
    ("full", {"random_length": 500.0}, r"parameter 'random_length' must be a number in \[1000, 1e\+06\] m"),
])
def test_random_road_values_are_checked_when_random_class_turns_the_road_off(model, values, message):
    """random_class None (no ISO 8608 road) used to skip the random road's checks, so a -1 speed
    or a profile too long for its samples ran silently (issue 22); a notebook's check cell
    (inputs.check_parameters, which notebook_inputs calls) refuses them whether or not the road
    is ridden."""
    from suspension_helpers.inputs import check_parameters

    for random_class in ("C", None):
        with pytest.raises(ValueError, match=message):
            check_parameters({"random_class": random_class, **values}, model)
    assert check_parameters({"random_class": None}, model).random_road is None


@pytest.mark.parametrize("model, values, message", [
    ("quarter", {"road_speed": 60.0, "road_length": 0.2},
     "parameters 'road_length' / 'road_speed' give a bump crossed in 0.00333 s, less than 10 samples "
     "of 'dt' = 0.002 s: the samples cannot resolve it (lower 'road_speed' or 'dt', or lengthen the bump)"),
    ("full", {"horizon": 1.0}, "parameter 'horizon' (1 s) must be longer than the time the last wheel "
     "leaves the last bump (6.99 s); lengthen 'horizon' or shorten the road ('road_start', "
     "'road_length', 'road_spacing', 'road_speed')"),
    ("quarter", {"horizon": 300.0, "dt": 1e-4}, "parameters 'horizon' / 'dt' give 3000000 samples"),
    ("quarter", {"population_size": 10, "elite_count": 10},
     "parameter 'elite_count' must be an integer in [0, 9], got 10"),
    ("full", {"random_class": "C", "random_length": 500.0},
     "parameter 'random_length' must be a number in [1000, 1e+06] m (at least the longest wavelength"),
])
def test_what_an_object_says_of_several_values_names_the_notebooks_parameters(model, values, message):
    """The road, the GA options and the random road word a message about several values (a
    ``ParameterError``) in their own names (``speed``, ``length``), and the check cell words it
    in the notebook's (``road_speed``), by the declarations' ``owner`` fields: no text rewriting,
    so no other word of the message can change."""
    from suspension_helpers.inputs import check_parameters
    from suspension_helpers.parameters import ParameterError

    with pytest.raises(ValueError) as caught:
        check_parameters(values, model)
    assert message in str(caught.value)
    assert not isinstance(caught.value, ParameterError), "the object's own wording must not leak"
    with pytest.raises(ParameterError, match="road parameters 'length' / 'speed' give a bump crossed"):
        RoadSettings(speed=60.0, length=0.2)


@pytest.mark.parametrize("make, given", [
    (lambda value: RoadSettings(shape=value), "'$speed'"),
    (lambda value: RoadSettings(shape=value), "'a$$b'"),
    (lambda value: GAOptions(seed=value), "'$seed'"),
    (lambda value: random_roads.RandomRoadSettings(coherence=value), "'$x'"),
])
def test_a_refused_value_is_shown_as_given_even_with_a_dollar(make, given):
    """A ParameterError's message is a template whose ``$speed`` is a value's name: the value
    itself, which may hold a ``$``, must come out as it was given."""
    with pytest.raises(ValueError) as caught:
        make(given[1:-1])
    assert str(caught.value).endswith(f"got {given}")


def _front():
    from suspension_helpers import pareto
def _front():
    from suspension_helpers import pareto

    problem = pareto.TradeOffProblem()
    return pareto.Front(problem, np.array([problem.cb.design_vector({})]), np.ones((1, 2)), 1, 1)


def _cases():
    """What bench/probe_boundaries.py found (make probe): each call used to return silently or
    raise an AttributeError, a numpy conversion or broadcast error, from inside."""
    from suspension_helpers import FullCarParameters, RoadSettings, cosine_bump, full_car_road, pareto
    from suspension_helpers.ga import ga
    from suspension_helpers.inputs import check_parameters
    from suspension_helpers.roads import rectangular_cleat

    road, system = quarter_car_road(), quarter_car()
    sphere = lambda X: np.sum(X ** 2, axis=1)  # noqa: E731
    return [
        (lambda: quarter_car("x"), TypeError, r"parameter 'params' must be a QuarterCarParameters; got str"),
        (lambda: full_car(QuarterCarCB().params), TypeError, r"parameter 'params' must be a FullCarParameters"),
        (lambda: quarter_car_road({}), TypeError, r"parameter 'settings' must be a RoadSettings; got dict"),
        (lambda: full_car_road(3.0), TypeError, r"parameter 'settings' must be a RoadSettings"),
        (lambda: random_roads.quarter_car_random_road(RoadSettings()), TypeError,
         r"parameter 'settings' must be a RandomRoadSettings"),
        (lambda: cosine_bump(np.linspace(0, 10, 11), -1.0, 0.1), ValueError, r"parameter 'length' must be a number in \[0.1, 100\] m"),
        (lambda: cosine_bump(np.linspace(0, 10, 11), 5.0, np.nan), ValueError, r"parameter 'height' must be a number"),
        (lambda: rectangular_cleat(None, 5.0, 0.1), ValueError, r"parameter 'x' must be numbers"),
        (lambda: _road_like(road, end_of_input=np.nan), ValueError, r"road 'end_of_input' must be a time of at least 0 s"),
        (lambda: _road_like(road, t=np.array(["a", "b"])), ValueError, r"parameter 't' must be numbers"),
        (lambda: simulate("x", road, ["zs"]), TypeError, r"parameter 'system' must be a LinearSystem"),
        (lambda: simulate_peaks(system, {}, ["zs"]), TypeError, r"parameter 'road' must be a RoadInput"),
        (lambda: simulate_peaks(system, road, ["zs"], rms_outputs="zs"), ValueError, r"rms_outputs must be a non-empty list"),
        (lambda: simulate(quarter_car(kp=1.0), road, ["zs"], force="x"), ValueError, r"parameter 'force' must be numbers"),
        (lambda: QuarterCarCB(params="x"), TypeError, r"parameter 'params' must be a QuarterCarParameters"),
        (lambda: QuarterCarLQR(road=RoadSettings()), TypeError, r"parameter 'road' must be a RoadInput"),
        (lambda: FullCarLQR(params=QuarterCarCB().params), TypeError, r"parameter 'params' must be a FullCarParameters"),
        (lambda: QuarterCarCB([3]), ValueError, r"variables must be distinct names"),
        (lambda: FullCarCB(3), ValueError, r"variables must be a list of distinct names"),
        (lambda: QuarterCarCB()([["a"] * 5]), ValueError, r"parameter 'designs' must be numbers"),
        (lambda: QuarterCarLQR(weights={"zs_acc": -1.0}), ValueError, r"parameter 'lqr_weights' for 'zs_acc' must be"),
        (lambda: ga("x", [0.0], [1.0], verbose=False), TypeError, r"fitness must be a callable"),
        (lambda: ga(lambda X: np.full(len(X), "a"), [0.0], [1.0], population_size=6, max_generations=1,
                    verbose=False), ValueError, r"fitness must return numbers"),
        (lambda: ga(sphere, ["a"], [1.0], verbose=False), ValueError, r"parameter 'lower' must be numbers"),
        (lambda: ga(sphere, [0.0], [1.0], initial_population="x", verbose=False), ValueError,
         r"parameter 'initial_population' must be numbers"),
        (lambda: pareto.TradeOffProblem(params="x"), TypeError, r"parameter 'params' must be a QuarterCarParameters"),
        (lambda: pareto.TradeOffProblem(objectives=3), ValueError, r"objectives must be two or three"),
        (lambda: pareto.pareto_front("x"), TypeError, r"parameter 'problem' must be a TradeOffProblem"),
        (lambda: pareto.pareto_front(pareto.TradeOffProblem(), population_size=12, generations=1, start=3),
         ValueError, r"start must be a list of designs"),
        (lambda: pareto.non_dominated(np.full((2, 2), np.nan)), ValueError, r"F must be an \(n, n_obj\) array"),
        (lambda: pareto.non_dominated(None), ValueError, r"parameter 'F' must be numbers"),
        (lambda: pareto.dominates(np.ones(3), np.ones(2)), ValueError, r"a and b must broadcast"),
        (lambda: pareto.hypervolume(pareto.TradeOffProblem()), TypeError, r"parameter 'front' must be a Front"),
        (lambda: pareto.place_designs(_front(), "x"), ValueError, r"designs must be a non-empty dict"),
        (lambda: FullCarParameters.from_table(rear_spring=["3800"]), ValueError, r"parameter 'rear_spring' must be"),
        (lambda: check_parameters({"vehicle": {1: 2.0}}, "quarter"), ValueError, r"parameter 'vehicle' must map Table 2 names"),
        (lambda: check_parameters({"lqr_weights": {"no_such": 1.0}}, "full"), ValueError,
         r"parameter 'lqr_weights' names unknown LQR weight\(s\) \['no_such'\]"),
    ]


@pytest.mark.parametrize("case", range(len(_cases())))
def test_what_the_probe_harness_found_is_a_clear_error(case):
    call, error, message = _cases()[case]
    with pytest.raises(error, match=message):
        call()


@pytest.mark.parametrize("name, value, message", [
    ("lqr_weights", {"zs_acc": float("nan")}, "parameter 'lqr_weights' for 'zs_acc' must be a number in [0, 1e12]"),
    ("start", {"kp": -1.0}, "parameter 'start' has a bad entry: kp must be a number in"),
    ("vehicle", {1: 2.0}, "parameter 'vehicle' must map Table 2 names (texts) to values"),
])
def test_mapping_entries_the_notebooks_checked_in_the_kernel_are_refused_before_any_kernel(name, value, message):
    """lqr_weights and start passed the runner's check and failed only in the notebook's check
    cell; the runner refuses them now (notebook_parameters.resolve_parameters, no kernel started)."""
    from suspension_helpers import notebook_parameters

    available = notebook_parameters.discover_notebooks()
    selected = [nb for nb in available if name in nb.parameters]
    with pytest.raises(notebook_parameters.StudyError) as caught:
        notebook_parameters.resolve_parameters(selected, available, {name: value})
    assert message in str(caught.value), caught.value
