"""The LQR bounds (lqr_bound.py), checked against what makes each a bound:

* on a white-velocity road (quarter car) the LQR gain's cost is the Riccati value and below the
  cost of every PID design tried (random ones across Table 1's box, the paper's, Ki -> 0);
  both sides are continuous-time (a Lyapunov equation each);
* on the bump, the preview optimum is the minimum of the study's own discrete GA-LQR cost over
  every force history held over each sample: the engine rates its force at J (simulate plus
  the Riccati tail, and simulate plus the objectives' Lyapunov tail with the force after the
  run appended); an independent direct solve (a sparse KKT system on the engine's
  discretisation, no Riccati recursion, the horizon extended instead of a terminal cost)
  finds the same cost and force; no perturbation of the force lowers it; it is below every
  design of the study (the paper's, this study's optima, the passive car, random PIDs across
  Table 1's box, the LQR gain alone) under both variants, on both cars; as dt shrinks it rises
  to the continuous-time optimum (2.2857 for Table 2's quarter car) at O(dt) while the PID
  costs stay put.
"""
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import suspension_helpers as sh
from suspension_helpers import lqr_bound, objectives, parameters, report
from suspension_helpers.roads import RoadInput
from suspension_helpers.simulation import discrete_problem, simulate

TABLE_5 = {k: parameters.published_designs()["quarter_car"]["ga_cb"][k] for k in ("ks", "cs")}


def lqr_objective(car, variant="physical", springs=None, road=None):
    """GA-LQR objective of ``car`` on the vehicle with ``springs`` (Table 2 otherwise)."""
    quarter = car == "quarter"
    params = (sh.QuarterCarParameters if quarter else sh.FullCarParameters).from_table()
    if springs:
        params = params.replace(**springs)
    kind = objectives.QuarterCarLQR if quarter else objectives.FullCarLQR
    return kind(params, road, variant=variant)


def plant_and_gain(objective):
    passive = (sh.quarter_car if objective.params.model == "quarter" else sh.full_car)(objective.params)
    return passive, lqr_bound.lqr_gain(passive, objective.weights)


@pytest.fixture(scope="module")
def quarter():
    objective = lqr_objective("quarter")
    return (objective, *plant_and_gain(objective))


@pytest.fixture(scope="module")
def full():
    objective = lqr_objective("full")
    return (objective, *plant_and_gain(objective))


@pytest.fixture(scope="module")
def cars(quarter, full):
    return {"quarter": quarter, "full": full}


def pid_designs(objective, n, seed):
    """Random designs across the objective's box (log-uniform gains), the paper's design."""
    rng = np.random.default_rng(seed)
    lower, upper = objective.bounds()
    X = np.exp(rng.uniform(np.log(lower), np.log(upper), size=(n, lower.size)))
    paper = parameters.published_designs()[
        "quarter_car" if objective.params.__class__.__name__.startswith("Quarter") else "full_car"]["ga_lqr"]
    return np.vstack([X, objective.design_vector(paper)])


def short_road(road):
    """The road run to half a second after its last wheel leaves the last bump: the car is
    still moving at the end, so the cost after the run weighs."""
    return road.with_horizon(float(np.ceil(2 * road.end_of_input + 1.0) / 2))


def horizon(variant):
    return objectives.VARIANTS[variant]["cost_horizon"]


def direct_solve(passive, road, weights):
    """(J, force): the least discrete GA-LQR cost over every force history held over each
    sample, by one sparse KKT solve on the engine's own discretisation
    (``simulation.discrete_problem``): the states x_0..x_T and the forces u_0..u_(T-1) are the
    unknowns, the dynamics equality constraints, ``sum_k y_k' Q y_k`` the objective; no
    terminal cost (for the infinite horizon the caller extends the road instead)."""
    names = list(weights)
    q = np.array([weights[k] for k in names])
    n_c, T = len(passive.corners), road.t.size
    _, (Ad, Bd, C, D, U) = discrete_problem(passive, road, names, force=np.ones((n_c, T)))
    Ad, Bd, C, D = Ad[0], Bd[0], C[0], D[0]
    r = Bd.shape[1] - n_c                                # the road's columns, then the forces
    Bs, Bu, Ds, Du, s = Bd[:, :r], Bd[:, r:], D[:, :r], D[:, r:], U[:, :r]
    n, p = Ad.shape[0], len(names)
    nx = (T + 1) * n
    eye_T = sp.identity(T, format="csr")
    M = sp.hstack([sp.kron(eye_T, C), sp.csr_matrix((T * p, n)), sp.kron(eye_T, Du)]).tocsr()
    a = (s @ Ds.T).ravel()                               # y = M z + a
    Qb = sp.diags(np.tile(q, T))
    H = 2 * (M.T @ Qb @ M)
    grad = 2 * (M.T @ (Qb @ a))
    step = sp.kron(sp.eye(T, T + 1, k=1), sp.identity(n)) - sp.kron(sp.eye(T, T + 1), sp.csr_matrix(Ad))
    E = sp.vstack([sp.hstack([sp.identity(n), sp.csr_matrix((n, nx - n + T * n_c))]),   # x_0 = 0
                   sp.hstack([step, -sp.kron(eye_T, sp.csr_matrix(Bu))])]).tocsc()
    e = np.concatenate([np.zeros(n), (s @ Bs.T).ravel()])
    z = spla.spsolve(sp.bmat([[H, E.T], [E, None]]).tocsc(), np.concatenate([-grad, e]))[:nx + T * n_c]
    y = M @ z + a
    return 0.5 * road.dt * float(y @ (Qb @ y)), z[nx:].reshape(T, n_c).T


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


@pytest.mark.parametrize("cost_horizon", ["infinite", "run"])
@pytest.mark.parametrize("car", ["quarter", "full"])
def test_preview_optimum_is_the_engines_cost_of_its_force(car, cost_horizon, cars):
    objective, passive, design = cars[car]
    J, force = lqr_bound.preview_optimum(design, passive, objective.road, cost_horizon)
    assert force.shape == (len(passive.corners), objective.road.t.size)
    rated = lqr_bound.cost_with_force(design, passive, objective.road, force, cost_horizon)
    assert J == pytest.approx(rated, rel=1e-9)


@pytest.mark.parametrize("car", ["quarter", "full"])
def test_the_engine_rates_the_force_and_its_continuation_at_the_bound(car, cars):
    """simulate plus the objectives' own Lyapunov tail, on the road run 15 s longer with the
    optimal force after the run appended, gives the bound: the Riccati tail is the cost of a
    force history the engine can simulate."""
    objective, passive, design = cars[car]
    road = short_road(objective.road)
    solution = lqr_bound.preview_solution(passive, objective.weights, road)
    assert solution.J == pytest.approx(lqr_bound.preview_optimum(design, passive, road)[0], rel=1e-12)
    extra = int(round(15.0 / road.dt))
    longer = road.with_horizon(road.settings.horizon + 15.0)
    force = np.hstack([solution.force, solution.continuation(extra)])
    names = list(objective.weights)
    q = np.array([objective.weights[k] for k in names])
    result = simulate(passive, longer, outputs=names, force=force)
    J = 0.5 * road.dt * float(np.einsum("kt,k,kt->", result.signals[0], q, result.signals[0]))
    J += 0.5 * road.dt * float(objectives.lyapunov_tail(passive, names, q, result.final_state,
                                                        road.dt, result.stable)[0])
    assert J == pytest.approx(solution.J, rel=1e-9)
    # the force after the run matters: without it (the car left free) the cost is higher
    free = lqr_bound.preview_solution(passive, objective.weights, road, "run")
    assert lqr_bound.cost_with_force(design, passive, road, free.force) > solution.J * 1.0002


@pytest.mark.parametrize("car", ["quarter", "full"])
def test_the_infinite_horizon_bound_does_not_depend_on_the_runs_length(car, cars):
    """After the road the best force is the Riccati feedback whatever the horizon: the bound
    on a run that stops while the car still moves equals the 10 s run's. The run's own cost
    (cost_horizon="run") is lower on the shorter run."""
    objective, passive, design = cars[car]
    short = short_road(objective.road)
    assert short.t.size < objective.road.t.size
    J_short = lqr_bound.preview_optimum(design, passive, short)[0]
    assert J_short == pytest.approx(lqr_bound.preview_optimum(design, passive, objective.road)[0],
                                    rel=1e-10)
    assert lqr_bound.preview_optimum(design, passive, short, "run")[0] < J_short * 0.999


@pytest.mark.parametrize("cost_horizon", ["infinite", "run"])
@pytest.mark.parametrize("car", ["quarter", "full"])
def test_a_direct_kkt_solve_finds_the_same_optimum(car, cost_horizon, cars):
    objective, passive, design = cars[car]
    road = short_road(objective.road)
    if car == "full":                                    # a coarser step keeps the solve small
        road = sh.full_car_road(road.settings.replace(dt=0.01), wheelbase=objective.params.wheelbase)
    # the infinite horizon as a longer run (no terminal cost): the state after 10 s more is
    # negligible, so the oracle needs no Riccati equation at all
    oracle_road = road.with_horizon(road.settings.horizon + 10.0) if cost_horizon == "infinite" else road
    J_direct, f_direct = direct_solve(passive, oracle_road, objective.weights)
    J, force = lqr_bound.preview_optimum(design, passive, road, cost_horizon)
    assert J_direct == pytest.approx(J, rel=1e-9)
    assert np.abs(f_direct[:, :force.shape[1]] - force).max() < 1e-7 * np.abs(force).max()
    # the engine rates the direct solve's force (over the run) no lower than the bound
    assert lqr_bound.cost_with_force(design, passive, road, f_direct[:, :force.shape[1]],
                                     cost_horizon) >= J * (1 - 1e-12)


@pytest.mark.parametrize("car", ["quarter", "full"])
def test_no_perturbation_of_the_optimal_force_lowers_the_cost(car, cars):
    objective, passive, design = cars[car]
    road = objective.road
    J0, force = lqr_bound.preview_optimum(design, passive, road)
    rng = np.random.default_rng(3)
    t = road.t
    scale = np.abs(force).max()
    for k in range(4):
        if k < 2:    # smooth, over the road
            shape = np.sin(2 * np.pi * rng.uniform(0.2, 2.0) * t + rng.uniform(0, 2 * np.pi))
            delta = 0.05 * scale * shape * (t < road.end_of_input)
            delta = np.broadcast_to(delta, force.shape) * rng.uniform(0.5, 1.0, (force.shape[0], 1))
        else:        # a different value on every sample
            delta = 0.01 * scale * rng.standard_normal(force.shape)
        plus = lqr_bound.cost_with_force(design, passive, road, force + delta)
        minus = lqr_bound.cost_with_force(design, passive, road, force - delta)
        # J(s delta) = J0 + a s + b s^2 through the three points; the best s gains a^2 / 4b
        a, b = (plus - minus) / 2, (plus + minus - 2 * J0) / 2
        assert plus > J0 and minus > J0
        assert a ** 2 / (4 * b) < 1e-10 * J0


def bound_for(car, variant, springs, cache={}):
    """The bound of the car with ``springs`` (cached per call of the test session)."""
    key = (car, variant, tuple(sorted(springs.items())))
    if key not in cache:
        objective = lqr_objective(car, variant, springs)
        passive, design = plant_and_gain(objective)
        cache[key] = lqr_bound.preview_optimum(design, passive, objective.road, horizon(variant))[0]
    return cache[key]


@pytest.mark.parametrize("variant", ["physical", "printed"])
@pytest.mark.parametrize("springs", ["Table 2", "Table 5"])
def test_no_pid_nor_the_lqr_gain_beats_the_quarter_car_bound(springs, variant):
    """The paper's designs (Table 3's gains, GA-LQR and GA-CB), the passive car, 40 random PIDs
    in Table 1's box and the LQR gain alone, on Table 2's springs and on Table 5's."""
    chosen = {} if springs == "Table 2" else TABLE_5
    objective = lqr_objective("quarter", variant, chosen)
    paper = parameters.published_designs()["quarter_car"]
    named = [objective.design_vector({k: d[k] for k in ("kp", "ki", "kd")})
             for d in (paper["ga_lqr"], paper["ga_cb"])]
    passive_car = objective.design_vector({"kp": 0.0, "ki": 0.0, "kd": 0.0})
    X = np.vstack([pid_designs(objective, 40, seed=11), *named, passive_car])
    J = objective.evaluate(X).f            # the LQR cost itself (no mode penalty)
    bound = bound_for("quarter", variant, chosen)
    stable = J < objectives.UNSTABLE_COST
    assert stable.sum() >= 30
    assert np.all(J > bound), (J.min(), bound)
    passive, design = plant_and_gain(objective)
    alone = objectives.lqr_cost(lqr_bound.closed_loop(design, passive), objective.road,
                                objective.weights, horizon(variant))[0][0]
    assert alone > bound
    # not by a rounding: the closest of them (a random PID on Table 5's springs) is 25 % above
    # it, the paper's GA-CB design (its gains on Table 5's springs) 39 %
    assert J.min() / bound > 1.2
    if springs == "Table 5":
        assert J[-2] / bound == pytest.approx(1.3912, abs=1e-4)


@pytest.mark.parametrize("variant", ["physical", "printed"])
def test_no_pid_nor_the_lqr_gain_beats_the_full_car_bound(variant, full):
    objective = lqr_objective("full", variant)
    _, passive, design = full
    passive_car = objective.design_vector({})
    X = np.vstack([pid_designs(objective, 20, seed=11), passive_car])
    J = objective.evaluate(X).f            # the LQR cost itself (no mode penalty)
    bound = bound_for("full", variant, {})
    assert np.all(J > bound), (J.min(), bound)
    alone = objectives.lqr_cost(lqr_bound.closed_loop(design, passive), objective.road,
                                objective.weights, horizon(variant))[0][0]
    assert alone > bound


@pytest.mark.parametrize("variant", ["physical", "printed"])
@pytest.mark.parametrize("car", ["quarter", "full"])
def test_no_design_of_the_study_beats_the_bound_of_its_springs(car, variant):
    """Every named design notebook 09 compares (the passive car, the paper's Tables 3-5, this
    study's GA-LQR and GA-CB optima from the committed references), each against the bound of
    its own springs and dampers."""
    designs = report.named_designs(report.study_designs("references", "."), car)
    assert len(designs) == 9
    spring_names = ("ks", "cs") if car == "quarter" else ("ksf", "ksr", "csf", "csr")
    ratios = {}
    for name, d in designs.items():
        springs = {k: float(v) for k, v in d.items() if k in spring_names}
        objective = lqr_objective(car, variant, springs)
        x = objective.design_vector({k: v for k, v in d.items() if k in objective.variables})
        ratios[name] = float(objective.evaluate(x).f[0]) / bound_for(car, variant, springs)
    assert min(ratios.values()) > 1.0, ratios


def test_bound_and_pid_costs_converge_to_the_continuous_limit():
    """Table 2's quarter car: the bound rises to the continuous-time optimum (2.2857) at O(dt),
    from below, while the paper's GA-LQR design's cost barely moves."""
    paper = parameters.published_designs()["quarter_car"]["ga_lqr"]
    steps = (0.004, 0.002, 0.001)
    bounds, limits, pid = [], [], []
    for dt in steps:
        objective = lqr_objective("quarter", road=sh.quarter_car_road(dt=dt))
        passive, design = plant_and_gain(objective)
        bounds.append(lqr_bound.preview_optimum(design, passive, objective.road)[0])
        limits.append(lqr_bound.continuous_optimum(design, objective.road))
        pid.append(float(objective.evaluate(objective.design_vector(paper)).f[0]))
    # the continuous optimum, computed on the samples, is second order: its changes fall 4-fold
    assert (limits[0] - limits[1]) / (limits[1] - limits[2]) == pytest.approx(4.0, rel=0.1)
    limit = (4 * limits[2] - limits[1]) / 3
    assert limit == pytest.approx(2.28566, abs=1e-5)
    gaps = limit - np.array(bounds)
    assert np.all(gaps > 0) and np.all(np.diff(bounds) > 0)     # from below, rising
    assert gaps[0] / gaps[1] == pytest.approx(2.0, rel=0.1)     # first order
    assert gaps[1] / gaps[2] == pytest.approx(2.0, rel=0.1)
    assert 2 * bounds[2] - bounds[1] == pytest.approx(limit, rel=1e-4)   # Richardson
    # the PID's cost converges at second order (its force is continuous): it moves by less
    # than 1e-5 from 2 ms to 1 ms, and by less than 5 % of the bound's move over the range
    assert pid[1] == pytest.approx(pid[2], rel=1e-5)
    assert abs(pid[0] - pid[2]) < 0.05 * (bounds[2] - bounds[0])
    assert min(pid) > limit * 1.4


@pytest.mark.parametrize("springs, bound, limit", [("Table 2", 2.28199, 2.28568),
                                                   ("Table 5", 2.55656, 2.56034)])
def test_the_quarter_car_bounds_at_the_studys_step(springs, bound, limit):
    """The values of issue 18: the discrete minimum at 2 ms (once reported as 2.3055 and 2.5935,
    the continuous optimum's control costed on the grid), below the continuous limit."""
    objective = lqr_objective("quarter", springs={} if springs == "Table 2" else TABLE_5)
    passive, design = plant_and_gain(objective)
    J, _ = lqr_bound.preview_optimum(design, passive, objective.road)
    assert J == pytest.approx(bound, abs=1e-5)
    assert lqr_bound.continuous_optimum(design, objective.road) == pytest.approx(limit, abs=1e-5)


def test_preview_optimum_checks_its_arguments(quarter, full):
    objective, passive, design = quarter
    with pytest.raises(ValueError, match="cost_horizon"):
        lqr_bound.preview_optimum(design, passive, objective.road, "forever")
    other = sh.quarter_car(objective.params.replace(ks=30000.0))
    with pytest.raises(ValueError, match="not made for this passive car"):
        lqr_bound.preview_optimum(design, other, objective.road)
    with pytest.raises(ValueError, match="one passive design"):
        lqr_bound.preview_optimum(design, objective.system(objective.design_vector({"kp": 1.0})[None]),
                                  objective.road)
    road = objective.road
    raised = RoadInput(road.t, road.z + 0.01 * (road.t > 1.0), road.z_dot, road.wheels,
                          road.delays, road.end_of_input, road.settings, road.smooth)
    with pytest.raises(ValueError, match="ends at rest at height 0"):
        lqr_bound.preview_optimum(design, passive, raised)
    solution = lqr_bound.preview_solution(passive, objective.weights, road, "run")
    with pytest.raises(ValueError, match="no force after it"):
        solution.continuation(10)


def test_lqr_gain_needs_a_passive_plant_and_force_weights(quarter):
    objective, passive, _ = quarter
    active = objective.system(objective.design_vector({"kp": 10.0})[None])
    with pytest.raises(ValueError, match="one passive design"):
        lqr_bound.lqr_gain(active, objective.weights)
    with pytest.raises(ValueError, match="cost must depend on every actuator force"):
        lqr_bound.lqr_gain(passive, {**objective.weights, "force_qc": 0.0, "zs_acc": 0.0})
