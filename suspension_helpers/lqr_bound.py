"""The best any control can do under the GA-LQR cost, and how far a PID is from it.

The GA-LQR objective (``objectives.QuarterCarLQR``, ``FullCarLQR``) weighs outputs ``y = C x +
D u``: the body acceleration, the travel and tyre deflection of each corner and the actuator
forces u (the force weights make ``D'QD`` positive definite). On the bump it is computed on
the samples: ``J = 1/2 dt sum_(k<T) y[k]' Q y[k]`` (the rectangle rule), plus, for
``cost_horizon="infinite"``, the same sum over every sample after the run. A bound must be
the minimum of that same quantity, or both sides must be taken to their continuous-time
limits; this module has one of each.

**On the bump** (:func:`preview_optimum`, :func:`preview_solution`): the exact minimum of the
study's discrete cost over every actuator force history held over each sample (zero-order
hold), the whole road known in advance. The problem is the one the engine simulates
(``simulation.discrete_problem`` of the passive car, used as is): the force held over each
sample, the road velocity linear between samples (its slopes held, the velocity a state), the
outputs read on the samples with the force's feed-through ``D`` (the cross term ``C'QD``). A
backward Riccati recursion takes the known road as an affine term: with ``V_k(x) = x'P_k x +
2 p_k'x + c_k`` the least cost from sample k on, ``u[k] = -K_k x[k] - k_k`` (feedback and
feedforward), down to k = 0 from rest; the optimal force is then run forward. For
``cost_horizon="infinite"`` the force after the run is free too: the road is at rest, so the
cost-to-go is ``x' P x`` over the car's states with P the discrete algebraic Riccati solution
of the same discretised cost (:func:`terminal_cost`; the optimal force after the run is its
feedback, :meth:`PreviewSolution.continuation`). For ``cost_horizon="run"`` the cost stops at
the run's end. :func:`cost_with_force` rates any force history with the engine (simulate, the
rectangle rule, and that tail): it gives the preview optimum's own force J back, and the
engine with the objectives' own Lyapunov tail, on the road run longer with the force after the
run appended, gives the same value (tests/test_lqr_bound.py, with an independent sparse KKT
solve of the same problem).

Why it bounds: it is a minimum over every sampled force history, so no controller whose force
is held over each sample (a digital controller at the grid's rate, with or without preview,
or any open-loop force) costs less, on the study's own grid and rule. The study's PIDs (and
the continuous LQR gain) act in continuous time, their force changing within a sample, so at
a finite step their discrete cost is bounded by it as a measured fact, not a theorem (tested
for every design of the study, the paper's, the passive car and random PIDs in Table 1's box,
on both cars and under both horizons): their discrete costs converge to their integrals at
O(dt^2), the bound rises to the continuous optimum at O(dt) from below (Table 2's quarter car:
2.2678, 2.2778, 2.2820, 2.2839 at 8, 4, 2, 1 ms, limit 2.2857), and in the limit the bound is
a theorem.

The continuous-time limit (:func:`continuous_optimum`, ``cost_horizon="infinite"``): the least
``1/2 integral y'Qy dt`` of any force at all. The car's displacements are measured from the
static equilibrium on the road under it, ``e = x_car + A_cc^-1 A_cr z_r`` (z_r: the road
heights; A_cc, A_cr: the car's rows of A), so ``e' = A_cc e + B_u u + (B_w + A_cc^-1 A_cr) w``
and scipy's ``solve_continuous_are`` gives the LQR gain ``u = -K e`` (:func:`lqr_gain`).
Pontryagin's principle adds a feedforward of the known road, ``u = -K e - R^-1 (D'Q r + B_u'
g)``, with ``-g' = (A - B_u K)' g + P B_w w + (C - D K)' Q r``, ``g = 0`` after the road and ``r
= C_road z_r`` (zero for the quarter car). Costed on the 2 ms grid that control is not the
discrete minimum (Table 2's quarter car: 2.3055, against 2.2820): this module once reported
it as the bound.

**On a random road** (:func:`random_road_cost`, :func:`riccati_cost`): the expected cost per
second on a road whose velocity is white noise (ISO 8608 roads, waviness 2, are such roads at
every speed), ``1/2 tr(C_e' Q C_e S)`` with S the stationary covariance (a Lyapunov equation),
continuous-time on both sides. For the quarter car every output is a function of e and u alone
(the travel, the tyre deflection and the acceleration vanish at the static equilibrium), so
this is the H2 problem, whose optimum over every causal controller, dynamic ones such as a PID
included, is the LQR gain: **a true lower bound**, ``1/2 W tr(B_w' P B_w)`` from the Riccati
solution P. The ratio of a PID's cost to it is the same on every class and at every speed (both
scale with W). On the full car the tyre deflections do not vanish under a static twist of the
road (its four heights are not a plane), so :func:`random_road_cost` refuses it.

The LQR gain alone, which does not know the bump is coming, is no bound on the bump
(:func:`closed_loop` with ``objectives.lqr_cost``): on a slow bump it holds the body still
against the road and pays in travel and force.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.integrate
import scipy.linalg

from .models import LinearSystem
from .simulation import discrete_problem, simulate


@dataclass
class StaticCoordinates:
    """One design's car dynamics about the static equilibrium on the road under it:
    ``e' = A e + B_w w + B_u u``, outputs ``y = C e + D_u u + C_road z_r``."""

    A: np.ndarray
    B_w: np.ndarray
    B_u: np.ndarray
    C: np.ndarray
    D_u: np.ndarray
    C_road: np.ndarray
    car: np.ndarray           # indices of the car's states in the model
    road: np.ndarray          # indices of the road heights
    to_static: np.ndarray     # A_cc^-1 A_cr: e = x_car + to_static z_r


def static_coordinates(system: LinearSystem, i: int, names) -> StaticCoordinates:
    """Design ``i`` of ``system`` in static coordinates, with the named outputs. The car's
    states are the ``mechanical`` ones that feed something back (a PID integral with Ki = 0
    reads out only and is left out, as by the stability rule)."""
    A, B = system.A[i], system.B[i]
    n_road = len(system.corners)
    road = np.flatnonzero(~system.mechanical)[:n_road]
    car = np.flatnonzero(system.mechanical & np.any(A != 0, axis=0))
    C_all, D_all = system.output_matrices(names)
    C, D = C_all[i], D_all[i]
    A_cc, A_cr = A[np.ix_(car, car)], A[np.ix_(car, road)]
    to_static = np.linalg.solve(A_cc, A_cr)
    B_road = B[road]                                     # z_r' = w: identity on the road inputs
    B_e = B[car] + to_static @ B_road
    w, u = slice(0, n_road), slice(n_road, None)
    return StaticCoordinates(A_cc, B_e[:, w], B_e[:, u], C[:, car], D[:, u],
                             C[:, road] - C[:, car] @ to_static, car, road, to_static)


def _weights(weights: dict, names) -> np.ndarray:
    return np.diag([weights[name] for name in names])


@dataclass
class LQRDesign:
    """The LQR gain ``u = -K e`` of one vehicle (``K``: forces x car states), the Riccati
    solution ``P``, and the static coordinates it was designed in."""

    K: np.ndarray
    P: np.ndarray
    coordinates: StaticCoordinates
    names: list
    weights: dict


def lqr_gain(passive: LinearSystem, weights: dict) -> LQRDesign:
    """The LQR gain of a passive car (one design) for the GA-LQR weights (output -> q)."""
    if passive.n_designs != 1 or passive.active:
        raise ValueError("lqr_gain takes one passive design (the plant; the LQR is its controller)")
    names = list(weights)
    sc = static_coordinates(passive, 0, names)
    Q = _weights(weights, names)
    R = sc.D_u.T @ Q @ sc.D_u
    if np.min(np.linalg.eigvalsh(R)) <= 0:
        raise ValueError("the cost must depend on every actuator force (R = D'QD positive "
                         "definite): weight the forces or the accelerations")
    P = scipy.linalg.solve_continuous_are(sc.A, sc.B_u, sc.C.T @ Q @ sc.C, R,
                                          s=sc.C.T @ Q @ sc.D_u)
    K = np.linalg.solve(R, sc.B_u.T @ P + sc.D_u.T @ Q @ sc.C)
    return LQRDesign(K, P, sc, names, dict(weights))


def closed_loop(design: LQRDesign, passive: LinearSystem) -> LinearSystem:
    """The passive car under the LQR gain as a LinearSystem of the study (one design), so the
    engine, the metrics and ``objectives.lqr_cost`` take it as they take a PID closed loop:
    ``u = -K (x_car + to_static z_r)``, every output's force columns folded into its row."""
    sc = design.coordinates
    n = passive.n_states
    n_road = len(passive.corners)
    gain = np.zeros((design.K.shape[0], n))              # u = -gain @ x, on the model's states
    gain[:, sc.car] = design.K
    gain[:, sc.road] = design.K @ sc.to_static
    A = passive.A[0] - passive.B[0][:, n_road:] @ gain
    outputs = {}
    for name, (C, D) in passive.outputs.items():
        outputs[name] = ((C[0] - D[0][n_road:] @ gain)[None], D[0][None])
    for k, corner in enumerate(passive.corners):         # the actuator force is -gain x now
        outputs[f"force_{corner}"] = ((-gain[k])[None], passive.outputs[f"force_{corner}"][1][:1])
    return LinearSystem(passive.model, A[None], passive.B[:1], passive.state_names,
                        passive.input_names, outputs, passive.corners, passive.mechanical,
                        {}, True, {}, passive.params)


def random_road_cost(system: LinearSystem, weights: dict, intensity: float = 1.0) -> np.ndarray:
    """Expected GA-LQR cost per second, ``1/2 E[y' Q y]``, of every design of ``system`` (PID
    closed loops, or :func:`closed_loop`) on a road whose velocity under each wheel is
    independent white noise of ``intensity`` W (E[w(t) w(s)] = W delta(t - s), m²/s). Designs
    that fail the stability rule cost inf. Raises if an output depends on the road heights
    themselves (then the cost grows without bound on such a road)."""
    names = list(weights)
    Q = _weights(weights, names)
    stable = system.stable()
    cost = np.full(system.n_designs, np.inf)
    for i in np.flatnonzero(stable):
        sc = static_coordinates(system, i, names)
        if np.abs(sc.C_road).max() > 1e-9 * max(1.0, np.abs(sc.C).max()):
            raise ValueError("an output depends on the road heights at static equilibrium "
                             "(the full car on untwisted roads only); its random-road cost "
                             "is unbounded")
        S = scipy.linalg.solve_continuous_lyapunov(sc.A, -intensity * sc.B_w @ sc.B_w.T)
        cost[i] = 0.5 * np.trace(sc.C.T @ Q @ sc.C @ S)
    return cost


def riccati_cost(design: LQRDesign, intensity: float = 1.0) -> float:
    """The LQR's random-road cost from the Riccati solution, ``1/2 W tr(B_w' P B_w)``: the
    least any controller achieves (quarter car)."""
    B_w = design.coordinates.B_w
    return float(0.5 * intensity * np.trace(B_w.T @ design.P @ B_w))


# ---------------------------------------------------------------------------------------------
# the bound on a known road: the discrete problem the engine simulates, solved exactly

@dataclass
class SampledProblem:
    """The passive car on ``road`` as the engine simulates it (``simulation.discrete_problem``),
    with the actuator force free: ``x[k+1] = Ad x[k] + B_road s[k] + B_force u[k]``, outputs
    ``y[k] = C x[k] + D_road s[k] + D_force u[k]``, from rest. ``x`` is the engine's state (the
    model's states, then, on a smooth road, the road velocity under each wheel); ``s`` the
    road's known inputs (the slopes of the velocity on a smooth road, else the velocity), ``u``
    the force, held over each sample. The cost is ``1/2 dt sum_k y[k]' Q y[k]``."""

    Ad: np.ndarray
    B_road: np.ndarray
    B_force: np.ndarray
    C: np.ndarray
    D_road: np.ndarray
    D_force: np.ndarray
    road_inputs: np.ndarray   # (T, inputs): s[k]
    Q: np.ndarray
    mechanical: np.ndarray    # indices of the car's states (those the tail is taken over)
    dt: float


def sampled_problem(passive: LinearSystem, road, weights: dict) -> SampledProblem:
    """The engine's own discretisation of ``passive`` (one passive design) on ``road``, with
    the force columns kept (a force of ones is passed so that none is dropped as unused)."""
    if passive.n_designs != 1 or passive.active:
        raise ValueError("the preview optimum takes one passive design (the plant)")
    names = list(weights)
    n_c = len(passive.corners)
    stable, (Ad, Bd, C, D, U) = discrete_problem(passive, road, names,
                                                 force=np.ones((n_c, road.t.size)))
    if not stable[0]:
        raise ValueError("the passive car fails the stability rule")
    known = slice(0, Bd.shape[2] - n_c)                  # the road's columns the engine kept
    force = slice(Bd.shape[2] - n_c, None)
    return SampledProblem(Ad[0], Bd[0][:, known], Bd[0][:, force], C[0], D[0][:, known],
                          D[0][:, force], U[:, known], _weights(weights, names),
                          np.flatnonzero(passive.mechanical), road.dt)


def terminal_cost(problem: SampledProblem) -> tuple[np.ndarray, np.ndarray]:
    """(P, K) over the car's states after the run: the least cost-to-go of any force held over
    each sample, ``sum_(k >= T) y[k]' Q y[k] = x' P x`` (the discrete algebraic Riccati
    equation of the same discretised cost, the cross term ``C' Q D_force`` included), and the
    force that achieves it, ``u[k] = -K x[k]``. The road is at rest after the run; like
    ``simulation.lyapunov_tail`` the road's own states are left out (back at 0)."""
    m = problem.mechanical
    Ad, Bu = problem.Ad[np.ix_(m, m)], problem.B_force[m]
    C, Du, Q = problem.C[:, m], problem.D_force, problem.Q
    R, S = Du.T @ Q @ Du, C.T @ Q @ Du
    P = scipy.linalg.solve_discrete_are(Ad, Bu, C.T @ Q @ C, R, s=S)
    K = np.linalg.solve(R + Bu.T @ P @ Bu, Bu.T @ P @ Ad + S.T)
    return P, K


@dataclass
class PreviewSolution:
    """The least GA-LQR cost ``J`` on a known road and the force (corners, T) that achieves
    it; ``final_state``: the engine's state one sample after the run; for
    ``cost_horizon="infinite"`` the force after the run is ``-tail_gain @ x`` (the car's states),
    at the cost ``1/2 dt x' tail_P x``."""

    J: float
    force: np.ndarray
    final_state: np.ndarray
    cost_horizon: str
    problem: SampledProblem
    tail_P: np.ndarray | None
    tail_gain: np.ndarray | None

    def continuation(self, samples: int) -> np.ndarray:
        """The optimal force over ``samples`` samples after the run (corners, samples): the
        tail's feedback on the free car (no road), from ``final_state``."""
        if self.tail_gain is None:
            raise ValueError("cost_horizon='run': the cost stops at the run's end; no force after it")
        pb, m = self.problem, self.problem.mechanical
        Ad, Bu = pb.Ad[np.ix_(m, m)], pb.B_force[m]
        x = self.final_state[m]
        out = np.empty((Bu.shape[1], samples))
        for k in range(samples):
            out[:, k] = -self.tail_gain @ x
            x = Ad @ x + Bu @ out[:, k]
        return out


def _check_horizon(cost_horizon):
    if cost_horizon not in ("run", "infinite"):
        raise ValueError(f"cost_horizon must be 'run' or 'infinite'; got {cost_horizon!r}")


def _check_at_rest(road):
    """The infinite-horizon tail assumes the road ends at rest, at height 0 (as the
    objectives' own tail does)."""
    scale = max(1.0, float(np.abs(road.z).max()))
    if np.abs(road.z[:, -1]).max() > 1e-9 * scale or np.abs(road.z_dot[:, -1]).max() > 1e-9 * scale:
        raise ValueError("cost_horizon='infinite' needs a road that ends at rest at height 0 "
                         "(the tail after the run has no road)")


def preview_solution(passive: LinearSystem, weights: dict, road,
                     cost_horizon: str = "infinite") -> PreviewSolution:
    """The exact minimum of the study's discrete GA-LQR cost on ``road`` (module docstring)
    over every force history held over each sample, by a backward Riccati recursion with the
    known road as an affine term, then the forward run of its optimal force."""
    _check_horizon(cost_horizon)
    pb = sampled_problem(passive, road, weights)
    Ad, Bs, Bu, C, Ds, Du, Q = pb.Ad, pb.B_road, pb.B_force, pb.C, pb.D_road, pb.D_force, pb.Q
    n, m = Bu.shape
    T = pb.road_inputs.shape[0]
    P = np.zeros((n, n))
    tail_P = tail_gain = None
    if cost_horizon == "infinite":
        _check_at_rest(road)
        tail_P, tail_gain = terminal_cost(pb)
        P[np.ix_(pb.mechanical, pb.mechanical)] = tail_P
    p = np.zeros(n)                                      # V_k(x) = x'P x + 2 p'x + const
    CQC, DQC, DQD = C.T @ Q @ C, Du.T @ Q @ C, Du.T @ Q @ Du
    a_all = pb.road_inputs @ Ds.T                        # D_road s[k], (T, outputs)
    b_all = pb.road_inputs @ Bs.T                        # B_road s[k], (T, n)
    gains = np.empty((T, m, n + 1))                      # u[k] = -gains[k] @ [x; 1]
    for k in range(T - 1, -1, -1):
        a, b = a_all[k], b_all[k]
        PB = P @ Bu
        H = DQD + Bu.T @ PB
        S = DQC + PB.T @ Ad                              # the feedback's row
        h = Du.T @ (Q @ a) + Bu.T @ (P @ b + p)           # the road's feedforward
        L = np.linalg.solve(H, np.column_stack([S, h]))
        gains[k] = L
        p = C.T @ (Q @ a) + Ad.T @ (P @ b + p) - S.T @ L[:, -1]
        P = CQC + Ad.T @ P @ Ad - S.T @ L[:, :-1]
        P = 0.5 * (P + P.T)
    x = np.zeros(n)
    force = np.empty((m, T))
    total = 0.0
    for k in range(T):
        u = -(gains[k, :, :-1] @ x + gains[k, :, -1])
        y = C @ x + a_all[k] + Du @ u
        total += y @ Q @ y
        force[:, k] = u
        x = Ad @ x + b_all[k] + Bu @ u
    if tail_P is not None:
        xm = x[pb.mechanical]
        total += xm @ tail_P @ xm
    return PreviewSolution(0.5 * pb.dt * total, force, x, cost_horizon, pb, tail_P, tail_gain)


def _check_design(design: LQRDesign, passive: LinearSystem):
    if passive.n_designs != 1 or passive.active:
        raise ValueError("the preview optimum takes one passive design (the plant)")
    sc = static_coordinates(passive, 0, design.names)
    if sc.A.shape != design.coordinates.A.shape or not np.allclose(sc.A, design.coordinates.A):
        raise ValueError("'design' was not made for this passive car (lqr_gain(passive, ...))")


def preview_optimum(design: LQRDesign, passive: LinearSystem, road, cost_horizon="infinite"):
    """(J, force): the least GA-LQR cost on ``road`` of the passive car ``passive`` (the plant
    of ``design``, whose weights are used) over every actuator force history held over each
    sample, and that force (corners, T): the bound of the module docstring, on the same
    samples and rectangle rule as the objectives, with, for ``cost_horizon="infinite"``, the
    least cost-to-go after the run (the force after it optimal too; :func:`preview_solution`
    gives it). :func:`cost_with_force` of the force gives J back."""
    _check_design(design, passive)
    solution = preview_solution(passive, design.weights, road, cost_horizon)
    return solution.J, solution.force


def cost_with_force(design: LQRDesign, passive: LinearSystem, road, force,
                    cost_horizon="infinite") -> float:
    """The GA-LQR cost of the passive car driven by the actuator force (corners, T), held over
    each sample, as the objectives compute a PID's: the engine's simulation, the rectangle
    rule on the samples, and for ``cost_horizon="infinite"`` the tail after the run under the
    best force after it, ``1/2 dt x_T' P x_T`` (:func:`terminal_cost`): the least cost of any
    force history that is ``force`` over the run."""
    _check_horizon(cost_horizon)
    _check_design(design, passive)
    names, weights = design.names, design.weights
    result = simulate(passive, road, outputs=names, force=force)
    q = np.array([weights[k] for k in names])
    J = 0.5 * road.dt * float(np.einsum("kt,k,kt->", result.signals[0], q, result.signals[0]))
    if cost_horizon == "infinite":
        _check_at_rest(road)
        pb = sampled_problem(passive, road, weights)
        P, _ = terminal_cost(pb)
        x = result.final_state[0][pb.mechanical]
        J += 0.5 * road.dt * float(x @ P @ x)
    return J


# ---------------------------------------------------------------------------------------------
# the continuous-time limit

def _first_order_hold(F, G, dt):
    """``x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]`` for ``x' = F x + G u``, u linear between
    samples (exact)."""
    n, m = G.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = F * dt, G * dt, np.eye(m)
    E = scipy.linalg.expm(M)
    Phi, Gamma1, Gamma2 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return Phi, Gamma1 - Gamma2, Gamma2


def continuous_optimum(design: LQRDesign, road) -> float:
    """The continuous-time limit of the bound (``cost_horizon="infinite"``): the least
    ``1/2 integral_0^inf y' Q y dt`` of any force at all on the road's continuous profile.
    Pontryagin's principle gives the optimum as the LQR gain plus a feedforward of the known
    road, ``u = -K e - R^-1 nu``, ``nu = D'Q r + B_u' g``, with
    ``-g' = (A - B_u K)' g + P B_w w + (C - D K)' Q r``, ``g = 0`` after the road and
    ``r = C_road z_r`` (zero for the quarter car); its cost from rest is
    ``1/2 integral (r'Q r + 2 g' B_w w - nu' R^-1 nu) dt``. g is exact on the samples (the
    road velocity linear between them), the integral the trapezoid rule: the error is
    O(dt^2), against the discrete bound's O(dt)."""
    if not road.smooth:
        raise ValueError("the continuous limit needs a road with a velocity (the cosine bump)")
    _check_at_rest(road)
    sc = design.coordinates
    Q = _weights(design.weights, design.names)
    R = sc.D_u.T @ Q @ sc.D_u
    A_cl = sc.A - sc.B_u @ design.K
    w = road.z_dot                                       # (wheels, T), the road velocity
    r = sc.C_road @ road.z                               # (outputs, T)
    inputs = np.vstack([w, r])
    G = np.hstack([design.P @ sc.B_w, (sc.C - sc.D_u @ design.K).T @ Q])
    # backward in time: h(tau) = g(T - tau), dh/dtau = A_cl' h + G (inputs at T - tau)
    Phi, G0, G1 = _first_order_hold(A_cl.T, G, road.dt)
    reversed_inputs = inputs[:, ::-1]
    h = np.zeros((road.t.size, sc.A.shape[0]))
    for k in range(road.t.size - 1):
        h[k + 1] = Phi @ h[k] + G0 @ reversed_inputs[:, k] + G1 @ reversed_inputs[:, k + 1]
    g = h[::-1].T                                        # (states, T)
    nu = sc.D_u.T @ Q @ r + sc.B_u.T @ g
    integrand = (np.einsum("it,ij,jt->t", r, Q, r) + 2 * np.einsum("it,ij,jt->t", g, sc.B_w, w)
                 - np.einsum("it,ij,jt->t", nu, np.linalg.inv(R), nu))
    return float(0.5 * scipy.integrate.trapezoid(integrand, dx=road.dt))
