"""Property-based tests over the public API (hypothesis, issue 22).

Any input inside the declared ranges gives finite results, or for a design that fails the
stability rule the documented unstable outcome (``stable`` False, +inf peaks,
``UNSTABLE_COST``); any input outside them (NaN, inf, wrong type, out of range) gives one
ValueError or TypeError that names the argument. The examples are derandomised (the same
examples on every run) and bounded in number, so the suite is repeatable and stays within its
budget in ``make test`` (at most 30 s; measured 10 s for 23 tests on this project's 2-core machine).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from suspension_helpers import (FullCarParameters, QuarterCarParameters, full_car, full_car_road,
                                quarter_car, quarter_car_road, simulate_peaks)
from suspension_helpers import random_roads, ride_response
from suspension_helpers.ga import ga
from suspension_helpers.objectives import (UNSTABLE_COST, FullCarCB, FullCarLQR, QuarterCarCB,
                                           QuarterCarLQR)
from suspension_helpers.parameters import RANGES
from suspension_helpers.roads import ROAD_RANGES, RoadSettings

PROPERTY = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
FEW = settings(PROPERTY, max_examples=40)


def within(name: str, log: bool | None = None):
    """Values of RANGES[name], log-uniform where the range spans decades (and includes its ends,
    which hypothesis tries first)."""
    low, high, _ = RANGES[name]
    if log is None:
        log = low > 0 and high / low > 100
    if log:
        return st.floats(math.log10(low), math.log10(high)).map(lambda e: float(min(max(10.0 ** e, low), high)))
    return st.floats(low, high)


def outside(name: str):
    """Values no parameter ``name`` may take: beyond either end, NaN, inf, a bool, a text."""
    low, high, _ = RANGES[name]
    beyond = [st.floats(high * 1.001 + 1e-9, high * 1e3 + 1.0)]
    if low > 0:
        beyond.append(st.floats(-1e6, low * 0.999 - 1e-12))
    else:
        beyond.append(st.floats(-1e6, -1e-6))
    return st.one_of(*beyond, st.just(math.nan), st.just(math.inf), st.just(-math.inf),
                     st.just(True), st.just("1000"))


QC_VEHICLE = st.fixed_dictionaries({k: within(k) for k in ("ms", "mu", "ks", "cs", "kt", "ct")})
QC_GAINS = st.fixed_dictionaries({k: within(k, log=False) | st.just(0.0) for k in ("kp", "ki", "kd")})


# ---------------------------------------------------------------------------------------------
# the models and the simulation

@PROPERTY
@given(vehicle=QC_VEHICLE, gains=QC_GAINS, active=st.booleans())
def test_every_quarter_car_in_range_simulates_to_finite_peaks_or_is_flagged_unstable(vehicle, gains, active):
    params = QuarterCarParameters.from_table(**vehicle)
    system = quarter_car(params, **(gains if active else {}))
    peaks = simulate_peaks(system, quarter_car_road(), ["zs", "zs_acc", "travel_qc", "tyre_deflection_qc"])
    event("stable" if peaks.stable[0] else "unstable")
    if peaks.stable[0]:
        assert np.all(np.isfinite(peaks.peak)) and np.all(np.isfinite(peaks.rms))
    else:
        assert np.all(peaks.peak == np.inf)
    assert peaks.stable[0] == system.stable()[0]


@FEW
@given(ms=within("ms"), mu=within("mu"), ksf=within("ks"), ksr=within("ks"), csf=within("cs"),
       kt=within("kt"), ixx=within("ixx"), iyy=within("iyy"), a=within("a"), b=within("b"),
       w=within("w"), kp=within("kp", log=False))
def test_every_full_car_in_range_simulates_to_finite_peaks_or_is_flagged_unstable(
        ms, mu, ksf, ksr, csf, kt, ixx, iyy, a, b, w, kp):
    params = FullCarParameters.from_table(ms=ms, mu=mu, ksf=ksf, ksr=ksr, csf=csf, csr=csf, kt=kt,
                                          ixx=ixx, iyy=iyy, a=a, b=b, w=w)
    system = full_car(params, kp=[kp] * 4)
    road = full_car_road(RoadSettings(horizon=60.0, dt=0.005), wheelbase=params.wheelbase)
    peaks = simulate_peaks(system, road, ["z", "theta", "phi", "travel_fl", "travel_rr"])
    event("stable" if peaks.stable[0] else "unstable")
    if peaks.stable[0]:
        assert np.all(np.isfinite(peaks.peak))
    else:
        assert np.all(peaks.peak == np.inf)


@PROPERTY
@given(name=st.sampled_from(["ms", "mu", "ks", "cs", "kt", "ct"]), data=st.data())
def test_a_quarter_car_parameter_out_of_range_is_one_error_naming_it(name, data):
    value = data.draw(outside(name))
    with pytest.raises(ValueError, match=rf"parameter '{name}'.* must be a number in \["):
        QuarterCarParameters.from_table(**{name: value})


@PROPERTY
@given(name=st.sampled_from(["ks", "cs", "kp", "ki", "kd"]), data=st.data())
def test_a_design_variable_out_of_range_is_one_error_naming_it(name, data):
    value = data.draw(outside(name))
    with pytest.raises(ValueError, match=rf"'{name}' must be"):
        quarter_car(**{name: value})


# ---------------------------------------------------------------------------------------------
# roads

def road_value(name):
    low, high, _ = ROAD_RANGES[name]
    return st.floats(low, high)


@PROPERTY
@given(height=road_value("height"), length=road_value("length"), speed=road_value("speed"),
       spacing=st.floats(0.0, 20.0), start=st.floats(0.0, 20.0), extra=st.floats(-5.0, 20.0),
       dt=st.floats(1e-3, 0.05), shape=st.sampled_from(["cosine", "rectangular"]))
def test_every_bump_road_in_range_is_finite_or_a_named_error(height, length, speed, spacing, start,
                                                             extra, dt, shape):
    """Inside the ranges a road either builds (finite samples, never above the bump's height,
    and reaching it where the bump is sampled finely enough) or is refused by one of the
    documented checks, each naming its parameters. The horizon is drawn around the time the
    road ends (``extra`` s after it, negative: before), so that both outcomes are common."""
    horizon = float(np.clip((start + 2 * length + spacing) / speed + extra, 0.1, 600.0))
    try:
        road = quarter_car_road(RoadSettings(height=height, length=length, speed=speed, spacing=spacing,
                                             start=start, horizon=horizon, dt=dt, shape=shape))
    except ValueError as err:
        event("refused")
        assert any(f"'{p}'" in str(err) for p in ("horizon", "length", "speed", "dt")), err
        return
    event("built")
    assert np.all(np.isfinite(road.z)) and np.all(np.isfinite(road.z_dot))
    assert road.z.max() <= height * (1 + 1e-12)
    if length / speed >= 50 * dt:             # at least 50 samples across the bump
        assert road.z.max() >= 0.99 * height


@PROPERTY
@given(name=st.sampled_from(sorted(ROAD_RANGES)), data=st.data())
def test_a_road_setting_out_of_range_is_one_error_naming_it(name, data):
    low, high, _ = ROAD_RANGES[name]
    value = data.draw(st.one_of(st.floats(high * 1.001 + 1e-6, high * 10 + 1), st.floats(-10.0, low - 1e-6),
                                st.just(math.nan), st.just(math.inf), st.just(True)))
    with pytest.raises(ValueError, match=rf"road parameter '{name}' must be a number in \["):
        RoadSettings(**{name: value})


# ---------------------------------------------------------------------------------------------
# the objectives

def designs_of(objective, n=6):
    """Populations of n designs of *objective*, every variable within its Table 1 bounds."""
    lower, upper = objective.bounds()
    columns = [st.lists(st.floats(lo, hi), min_size=n, max_size=n) for lo, hi in zip(lower, upper)]
    return st.tuples(*columns).map(lambda cols: np.array(cols, dtype=float).T)


@pytest.mark.parametrize("make", [QuarterCarCB, QuarterCarLQR, FullCarCB, FullCarLQR],
                         ids=["QC-CB", "QC-LQR", "FC-CB", "FC-LQR"])
@pytest.mark.parametrize("variant", ["printed", "physical"])
def test_every_objective_gives_a_finite_cost_to_every_design_within_its_bounds(make, variant):
    objective = make(variant=variant)

    @FEW
    @given(X=designs_of(objective))
    def check(X):
        ev = objective.evaluate(X)
        assert ev.J.shape == (len(X),) and np.all(np.isfinite(ev.J))
        assert np.all(ev.J[~ev.stable] == UNSTABLE_COST)
        assert np.all(ev.J[ev.stable] < UNSTABLE_COST)

    check()


@PROPERTY
@given(bad=st.sampled_from([math.nan, math.inf, -1.0, 2e7]), column=st.integers(0, 4))
def test_an_objective_refuses_a_design_outside_the_physical_range_naming_the_variable(bad, column):
    objective = QuarterCarCB()
    X = objective.design_vector({})[None].repeat(2, axis=0)
    X[1, column] = bad
    with pytest.raises(ValueError, match=rf"design variable '{objective.variables[column]}' must be in"):
        objective.evaluate(X)


# ---------------------------------------------------------------------------------------------
# the GA

@FEW
@given(lower=st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=4), width=st.floats(1e-3, 1e6),
       seed=st.integers(0, 2 ** 32 - 1))
def test_ga_returns_a_point_within_its_bounds_that_it_evaluated(lower, width, seed):
    lower = np.array(lower)
    upper = lower + width
    seen = []

    def sphere(X):
        seen.append(X.copy())
        return np.sum((X - (lower + 0.3 * width)) ** 2, axis=1)

    res = ga(sphere, lower, upper, population_size=10, max_generations=4, seed=seed, verbose=False)
    assert np.all(res.x >= lower) and np.all(res.x <= upper)
    evaluated = np.vstack(seen)
    assert np.isfinite(res.fun) and res.fun == pytest.approx(sphere(res.x[None])[0])
    assert res.fun == pytest.approx(np.min(np.sum((evaluated - (lower + 0.3 * width)) ** 2, axis=1)))


@PROPERTY
@given(bad=st.sampled_from([dict(lower=[0.0, math.nan]), dict(upper=[1.0, math.inf]), dict(lower=[2.0, 0.0]),
                            dict(lower=[-1e300, 0.0], upper=[1e300, 1.0]), dict(population_size=1),
                            dict(max_generations=0), dict(elite_count=-1), dict(crossover_fraction=1.5),
                            dict(seed=-1), dict(seed="x")]))
def test_ga_refuses_bad_arguments_naming_them(bad):
    arguments = dict(lower=[0.0, 0.0], upper=[1.0, 1.0], population_size=10, max_generations=2, seed=0)
    arguments.update(bad)
    name = next(iter(bad))
    with pytest.raises(ValueError, match=name if name not in ("lower", "upper") else "lower|upper"):
        ga(lambda X: X.sum(axis=1), np.asarray(arguments.pop("lower")), np.asarray(arguments.pop("upper")),
           verbose=False, **arguments)


# ---------------------------------------------------------------------------------------------
# random roads

@PROPERTY
@given(vehicle=QC_VEHICLE, road_class=st.sampled_from(list(random_roads.ISO_CLASSES)),
       speed=road_value("speed"))
def test_the_stationary_response_is_finite_for_every_stable_car_in_range(vehicle, road_class, speed):
    system = quarter_car(QuarterCarParameters.from_table(**vehicle))
    r = ride_response.stationary_response(system, road_class, speed)
    values = np.concatenate([r.a_w, r.travel.ravel(), r.tyre_deflection.ravel(), r.tyre_load.ravel()])
    if r.stable[0]:
        assert np.all(np.isfinite(values)) and np.all(values >= 0)
        assert 0 <= r.travel_exceedance[0, 0] <= 1 and 0 <= r.lift_off[0, 0] <= 0.5
    else:
        assert np.all(values == np.inf) and not r.within_model[0]


@PROPERTY
@given(road_class=st.one_of(st.text(max_size=2), st.just(None), st.integers()),
       speed=st.one_of(st.floats(-100.0, 0.0), st.floats(70.001, 1e4), st.just(math.nan)))
def test_the_stationary_response_refuses_a_bad_road_naming_it(road_class, speed):
    system = quarter_car()
    if road_class in random_roads.ISO_CLASSES:
        with pytest.raises(ValueError, match="speed"):
            ride_response.stationary_response(system, road_class, speed)
    else:
        with pytest.raises(ValueError, match="road_class|class"):
            ride_response.stationary_response(system, road_class, 20.0)


# ---------------------------------------------------------------------------------------------
# Pareto fronts

@FEW
@given(F=st.lists(st.tuples(st.floats(0.0, 10.0), st.floats(0.0, 10.0), st.floats(0.0, 10.0)),
                  min_size=1, max_size=40))
def test_non_dominated_keeps_exactly_the_points_no_other_dominates(F):
    """Against the definition, point by point."""
    from suspension_helpers.pareto import non_dominated

    F = np.array(F)
    kept = set(non_dominated(F).tolist())
    for i, f in enumerate(F):
        dominated = any(np.all(g <= f) and np.any(g < f) for g in F)
        assert (i in kept) is not dominated


@FEW
@given(F=st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3), st.integers(0, 3)),
                  min_size=1, max_size=40))
def test_non_dominated_with_ties_and_duplicates(F):
    """Objectives on a coarse grid, so that ties and repeated rows are common: a repeated
    row dominates neither copy, so both stay (the definition, point by point)."""
    from suspension_helpers.pareto import non_dominated

    F = np.array(F, dtype=float)
    kept = non_dominated(F)
    assert np.all(np.diff(kept) > 0)
    for i, f in enumerate(F):
        dominated = any(np.all(g <= f) and np.any(g < f) for g in F)
        assert (i in set(kept.tolist())) is not dominated


@pytest.mark.parametrize("model, variables", [("quarter", ("ks", "cs")),
                                              ("quarter", ("ks", "cs", "kp", "ki", "kd")),
                                              ("full", ("ksf", "ksr", "csf", "csr"))])
def test_every_trade_off_design_within_its_bounds_has_finite_objectives(model, variables):
    from suspension_helpers.pareto import TradeOffProblem

    problem = TradeOffProblem(model, variables)

    @FEW
    @given(X=designs_of(problem))
    def check(X):
        F, G = problem.evaluate(X)
        assert F.shape == (len(X), len(problem.objectives)) and np.all(np.isfinite(F))
        assert np.all(np.isfinite(G))

    check()
