"""The best linear state feedback under the GA-LQR cost, and how far a PID is from it.

The GA-LQR objective (``objectives.QuarterCarLQR``, ``FullCarLQR``) weighs outputs:
``J = 1/2 integral(y' Q y) dt`` with y the body acceleration, the travel and tyre deflection
of each corner and the actuator forces u, ``y = C x + D u``. Expanded, that is the standard
LQR cost ``x' C'QC x + 2 x' C'QD u + u' D'QD u`` (the force weights make ``D'QD`` positive
definite). The car's displacements are measured from the static equilibrium on the road under
it, ``e = x_car + A_cc^-1 A_cr z_r`` (z_r: the road heights, states that integrate the road
velocity w; A_cc, A_cr: the car's rows of A). Then ``e' = A_cc e + B_u u + (B_w + A_cc^-1 A_cr)
w``: the road heights themselves drop out, and scipy's ``solve_continuous_are`` gives the
optimal gain ``u = -K e`` (:func:`lqr_gain`), a feedback on every state, the road heights
included.

Two costs compare it with a PID:

* :func:`random_road_cost`, the expected cost per second on a road whose velocity is white
  noise (ISO 8608 roads, waviness 2, are such roads at every speed): ``1/2 tr(C_e' Q C_e S)``
  with S the stationary covariance (a Lyapunov equation). For the quarter car every output is
  a function of e and u alone (the travel, the tyre deflection and the acceleration vanish at
  the static equilibrium), so this is the H2 problem, whose optimum over every causal
  controller, dynamic ones such as a PID included, is the LQR gain: **a true lower bound**;
  its value is ``1/2 W tr(B_w' P B_w)`` from the Riccati solution P. The ratio of a PID's cost
  to it is the same on every class and at every speed (both scale with W).
* :func:`preview_optimum`, the GA-LQR cost on a known road (the paper's bump): the least cost
  of any control at all, even one that knows the whole road in advance. Pontryagin's principle
  gives it as the LQR gain plus a feedforward, ``u = -K e - R^-1 (D'Q r + B_u' g)``, with
  ``-g' = (A - B_u K)' g + P B_w w + (C - D K)' Q r``, ``g = 0`` after the road, and
  ``r = C_road z_r`` (zero for the quarter car). No PID can cost less: **a lower bound** on
  the bump. The LQR gain alone, which does not know the bump is coming, is no bound there
  (:func:`closed_loop` with ``objectives.lqr_cost``): on a slow bump it holds the body still
  against the road and pays in travel and force.

On the full car the tyre deflections do not vanish under a static twist of the road (its four
heights are not a plane), so :func:`random_road_cost` refuses it; the preview optimum covers
both cars.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .models import LinearSystem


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


def _first_order_hold(F, G, dt):
    """``x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]`` for ``x' = F x + G u``, u linear between
    samples (exact)."""
    n, m = G.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n], M[:n, n:n + m], M[n:n + m, n + m:] = F * dt, G * dt, np.eye(m)
    E = scipy.linalg.expm(M)
    Phi, Gamma1, Gamma2 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return Phi, Gamma1 - Gamma2, Gamma2


def preview_optimum(design: LQRDesign, passive: LinearSystem, road, cost_horizon="infinite"):
    """(J, force): the least GA-LQR cost on ``road`` of any control of the passive car
    ``passive`` (the plant of ``design``), and the actuator force (corners, T) that achieves
    it: the LQR gain and the feedforward of the known road (module docstring). J is computed
    as the objectives compute a PID's (the rectangle rule on the samples, plus the exact tail
    for ``cost_horizon="infinite"``), by simulating the LQR closed loop with the feedforward
    force (held over each sample, so J is at most a rounding above the continuous optimum)."""
    sc = design.coordinates
    Q = _weights(design.weights, design.names)
    R = sc.D_u.T @ Q @ sc.D_u
    A_cl = sc.A - sc.B_u @ design.K
    w = road.z_dot                                       # (wheels, T), the road velocity
    r = sc.C_road @ road.z                               # (outputs, T), zero for the quarter car
    inputs = np.vstack([w, r])
    G = np.hstack([design.P @ sc.B_w, (sc.C - sc.D_u @ design.K).T @ Q])
    # backward in time: h(tau) = g(T - tau), dh/dtau = A_cl' h + G (inputs at T - tau)
    Phi, G0, G1 = _first_order_hold(A_cl.T, G, road.dt)
    reversed_inputs = inputs[:, ::-1]
    h = np.zeros((road.t.size, sc.A.shape[0]))
    for k in range(road.t.size - 1):
        h[k + 1] = Phi @ h[k] + G0 @ reversed_inputs[:, k] + G1 @ reversed_inputs[:, k + 1]
    g = h[::-1].T                                        # (states, T)
    force = -np.linalg.solve(R, sc.D_u.T @ Q @ r + sc.B_u.T @ g)
    return cost_with_force(design, passive, road, force, cost_horizon), force


def cost_with_force(design: LQRDesign, passive: LinearSystem, road, force,
                    cost_horizon="infinite") -> float:
    """The GA-LQR cost of the LQR closed loop with an added actuator force (corners, T), as the
    objectives compute a PID's: the rectangle rule on the samples, plus the exact tail."""
    from .simulation import lyapunov_tail, simulate

    names, weights = design.names, design.weights
    system = closed_loop(design, passive)
    result = simulate(system, road, outputs=names, force=force)
    q = np.array([weights[k] for k in names])
    J = 0.5 * road.dt * float(np.einsum("kt,k,kt->", result.signals[0], q, result.signals[0]))
    if cost_horizon == "infinite":
        J += 0.5 * road.dt * float(lyapunov_tail(system, names, q, result.final_state, road.dt,
                                                 result.stable)[0])
    return J
