"""Pareto fronts (pareto.py): a reported front is non-dominated and feasible, repeatable bit
for bit from its seed, and bad input is refused with a message naming it."""
import numpy as np
import pytest

from suspension_helpers import pareto


@pytest.fixture(scope="module")
def passive_front():
    problem = pareto.TradeOffProblem("quarter", ("ks", "cs"))
    return pareto.pareto_front(problem, population_size=24, generations=12, seed=3)


def test_front_is_non_dominated_and_feasible(passive_front):
    F = passive_front.F
    assert len(F) >= 5
    for i in range(len(F)):
        assert not pareto.dominates(F, F[i]).any(), f"front point {i} is dominated"
    F_again, G = passive_front.problem.evaluate(passive_front.X)
    np.testing.assert_array_equal(F_again, F)
    assert np.all(G <= 0)


def test_front_repeats_bit_for_bit_from_its_seed(passive_front):
    again = pareto.pareto_front(passive_front.problem, population_size=24, generations=12, seed=3)
    np.testing.assert_array_equal(again.X, passive_front.X)
    np.testing.assert_array_equal(again.F, passive_front.F)
    other = pareto.pareto_front(passive_front.problem, population_size=24, generations=12, seed=4)
    assert other.F.shape != passive_front.F.shape or not np.array_equal(other.F, passive_front.F)


def test_objectives_are_the_cb_objectives_quantities(passive_front):
    """comfort = the CB objective's f (Wk-weighted RMS), road holding and travel = its peak
    tyre deflection and travel (g4, g2 plus their limits)."""
    problem = passive_front.problem
    x = passive_front.X[:1]
    ev = problem.cb.evaluate(x)
    F, _ = problem.evaluate(x)
    names = ev.constraint_names
    assert F[0, 0] == ev.f[0]
    assert F[0, 1] == pytest.approx(ev.g[0, names.index("g4")] + pareto.LIMITS["tyre"], rel=1e-12)
    assert F[0, 2] == pytest.approx(ev.g[0, names.index("g2")] + pareto.LIMITS["travel"], rel=1e-12)


def test_non_dominated_and_hypervolume_on_known_points():
    F = np.array([[1.0, 4.0], [2.0, 2.0], [4.0, 1.0], [3.0, 3.0], [2.0, 2.0]])
    assert set(pareto.non_dominated(F)) == {0, 1, 2, 4}          # (3, 3) is dominated by (2, 2)

    problem = pareto.TradeOffProblem("quarter", ("ks", "cs"), objectives=("comfort", "travel"))
    scales = problem.scales
    front = pareto.Front(problem, np.zeros((2, 2)), np.array([[0.5, 0.25], [0.25, 0.5]]) * scales, 0, 0)
    # union of [0.5, 1] x [0.25, 1] and [0.25, 1] x [0.5, 1]: 0.375 + 0.375 - 0.25
    assert pareto.hypervolume(front) == pytest.approx(0.5)


def test_designs_are_placed_against_the_front(passive_front):
    table = pareto.place_designs(passive_front, {"Table 2": {}, "on the front": dict(
        zip(passive_front.problem.variables, passive_front.X[0]))})
    assert table.loc["on the front", "distance to the front"] == 0.0
    assert not table.loc["on the front", "dominated by the front"]
    F, _ = passive_front.problem.evaluate(passive_front.problem.cb.design_vector({})[None])
    assert table.loc["Table 2", "dominated by the front"] == bool(
        pareto.dominates(passive_front.F, F[0]).any())


@pytest.mark.parametrize("kwargs, message", [
    (dict(objectives=("comfort", "grip")), "objectives must be two or three different names"),
    (dict(objectives=("comfort",)), "objectives must be two or three different names"),
    (dict(bounds={"ks": []}), "parameter 'bounds' for 'ks' must be [low, high]"),
    (dict(bounds={"ks": [50000, 20000]}), "parameter 'bounds' for 'ks' must be [low, high] with low < high"),
    (dict(model="half"), "model must be 'quarter' or 'full'"),
])
def test_bad_problem_is_refused(kwargs, message):
    with pytest.raises(ValueError) as err:
        pareto.TradeOffProblem(**{"variables": ("ks", "cs"), **kwargs})
    assert message in str(err.value)


@pytest.mark.parametrize("kwargs, message", [
    (dict(population_size=11), "population_size must be an integer in [12, 10000] for 3 objectives"),
    (dict(population_size=20.0), "population_size must be an integer"),
    (dict(generations=0), "generations must be an integer in [1, 10000]"),
    (dict(seed=True), "seed must be an integer >= 0"),
])
def test_bad_run_settings_are_refused(kwargs, message):
    problem = pareto.TradeOffProblem("quarter", ("ks", "cs"))
    with pytest.raises(ValueError) as err:
        pareto.pareto_front(problem, **{"population_size": 24, "generations": 2, **kwargs})
    assert message in str(err.value)


def test_a_front_started_from_another_keeps_its_ground(passive_front):
    """The PID problem started from the passive front's designs (gains 0: the same passive
    cars, evaluated identically) holds every one of them or better, so at least the passive
    front's hypervolume; started from random designs alone, a short run does not reach it (the
    PID's box is mostly poor designs)."""
    problem = pareto.TradeOffProblem("quarter", ("ks", "cs", "kp", "ki", "kd"))
    start = [dict(zip(passive_front.problem.variables, x)) for x in passive_front.X]
    F0, _ = problem.evaluate(np.array([problem.cb.design_vector(d) for d in start]))
    np.testing.assert_allclose(F0, passive_front.F, rtol=1e-12)
    started = pareto.pareto_front(problem, population_size=24, generations=4, seed=3, start=start)
    cold = pareto.pareto_front(problem, population_size=24, generations=4, seed=3)
    reference = pareto.hypervolume(passive_front)
    assert pareto.hypervolume(started) >= reference > pareto.hypervolume(cold)
    assert all(np.any(np.all(started.F <= f * (1 + 1e-12), axis=1)) for f in passive_front.F)


def test_full_car_front_on_a_random_road():
    """The full car's passive front on a class C road: non-dominated, feasible, and its
    objectives are the exact stationary response's heave a_w and worst corners."""
    from suspension_helpers import ride_response

    problem = pareto.TradeOffProblem("full", ("ksf", "ksr", "csf", "csr"), road_class="C", speed=20.0)
    front = pareto.pareto_front(problem, population_size=16, generations=4, seed=2)
    assert len(front.F) >= 3
    for i in range(len(front.F)):
        assert not pareto.dominates(front.F, front.F[i]).any(), f"front point {i} is dominated"
    r = ride_response.stationary_response(problem.cb.system(front.X), "C", 20.0)
    np.testing.assert_allclose(front.F, np.column_stack(
        [r.a_w, r.tyre_load.max(axis=1), r.travel.max(axis=1)]), rtol=1e-12)
    assert np.all(problem.evaluate(front.X)[1] <= 0)
