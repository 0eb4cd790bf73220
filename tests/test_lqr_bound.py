"""The LQR bound (lqr_bound.py), checked against what makes it a bound:

* on a white-velocity road (quarter car) the LQR gain's cost is the Riccati value and below the
  cost of every PID design tried (random ones across Table 1's box, the paper's, Ki -> 0);
* on the bump, the preview optimum is a minimum (a perturbation of its force in any of several
  directions raises the cost, and the best step along it would gain less than 1e-4 of the
  cost: the force is held over each sample, the optimum is the continuous one) and below
  every PID design's cost, on both cars, under the horizon-free cost the GA-LQR objective
  uses.
"""
import numpy as np
import pytest

import suspension_helpers as sh
from suspension_helpers import lqr_bound, objectives


@pytest.fixture(scope="module")
def quarter():
    objective = objectives.QuarterCarLQR(variant="physical")
    passive = sh.quarter_car(objective.params)
    return objective, passive, lqr_bound.lqr_gain(passive, objective.weights)


@pytest.fixture(scope="module")
def full():
    objective = objectives.FullCarLQR(variant="physical")
    passive = sh.full_car(objective.params)
    return objective, passive, lqr_bound.lqr_gain(passive, objective.weights)


def pid_designs(objective, n, seed):
    """Random designs across the objective's box (log-uniform gains), the paper's design."""
    rng = np.random.default_rng(seed)
    lower, upper = objective.bounds()
    X = np.exp(rng.uniform(np.log(lower), np.log(upper), size=(n, lower.size)))
    paper = objectives.published_designs()[
        "quarter_car" if objective.params.__class__.__name__.startswith("Quarter") else "full_car"]["ga_lqr"]
    return np.vstack([X, objective.design_vector(paper)])


def test_riccati_value_is_the_closed_loops_random_road_cost(quarter):
    objective, passive, design = quarter
    closed = lqr_bound.closed_loop(design, passive)
    assert closed.stable()[0]
    cost = lqr_bound.random_road_cost(closed, objective.weights, intensity=2.5)[0]
    assert cost == pytest.approx(lqr_bound.riccati_cost(design, intensity=2.5), rel=1e-9)


def test_no_pid_beats_the_lqr_on_a_random_road(quarter):
    objective, passive, design = quarter
    bound = lqr_bound.riccati_cost(design)
    X = pid_designs(objective, 60, seed=7)
    costs = lqr_bound.random_road_cost(objective.system(X), objective.weights)
    stable = np.isfinite(costs)
    assert stable.sum() >= 50
    assert np.all(costs[stable] > bound)
    # a passive car (gains at their floor) is among them, and the LQR improves on it
    floor = objective.design_vector({"kp": 1.0, "ki": 1.0, "kd": 1.0})
    assert lqr_bound.random_road_cost(objective.system(floor[None]), objective.weights)[0] > 2 * bound


def test_random_road_cost_refuses_the_full_car(full):
    objective, passive, design = full
    with pytest.raises(ValueError, match="depends on the road heights"):
        lqr_bound.random_road_cost(lqr_bound.closed_loop(design, passive), objective.weights)


@pytest.mark.parametrize("car", ["quarter", "full"])
def test_preview_optimum_is_stationary_and_a_minimum(car, quarter, full):
    objective, passive, design = quarter if car == "quarter" else full
    J0, force = lqr_bound.preview_optimum(design, passive, objective.road)
    rng = np.random.default_rng(3)
    t = objective.road.t
    for _ in range(3):
        # a smooth perturbation of 5 % of the force's peak, over the road
        shape = np.sin(2 * np.pi * rng.uniform(0.2, 2.0) * t + rng.uniform(0, 2 * np.pi))
        delta = 0.05 * np.abs(force).max() * shape * (t < objective.road.end_of_input)
        delta = np.broadcast_to(delta, force.shape) * rng.uniform(0.5, 1.0, (force.shape[0], 1))
        plus = lqr_bound.cost_with_force(design, passive, objective.road, force + delta)
        minus = lqr_bound.cost_with_force(design, passive, objective.road, force - delta)
        # J(s delta) = J0 + a s + b s^2 through the three points; the best s gains a^2 / 4b
        a, b = (plus - minus) / 2, (plus + minus - 2 * J0) / 2
        assert plus > J0 and minus > J0
        assert a ** 2 / (4 * b) < 1e-4 * J0


@pytest.mark.parametrize("car", ["quarter", "full"])
def test_no_pid_beats_the_preview_optimum_on_the_bump(car, quarter, full):
    objective, passive, design = quarter if car == "quarter" else full
    bound, _ = lqr_bound.preview_optimum(design, passive, objective.road)
    X = pid_designs(objective, 40 if car == "quarter" else 20, seed=11)
    J = objective(X)
    assert np.all(J > bound), (J.min(), bound)


def test_lqr_gain_needs_a_passive_plant_and_force_weights(quarter):
    objective, passive, _ = quarter
    active = objective.system(objective.design_vector({"kp": 10.0})[None])
    with pytest.raises(ValueError, match="one passive design"):
        lqr_bound.lqr_gain(active, objective.weights)
    with pytest.raises(ValueError, match="cost must depend on every actuator force"):
        lqr_bound.lqr_gain(passive, {**objective.weights, "force_qc": 0.0, "zs_acc": 0.0})
