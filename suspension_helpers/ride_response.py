"""The exact stationary ride response on an ISO 8608 random road (issue 12), and its check by
simulation (:func:`simulated_response`). The roads are :mod:`suspension_helpers.random_roads`.

Exact stationary response (quarter car). For ``w = 2`` the road velocity is white in time,
one-sided PSD ``G_v = (2 pi n0)^2 Gd(n0) v`` (:func:`velocity_psd`), i.e. of intensity
``W = G_v / 2`` in ``E[u(t) u(s)] = W delta(t - s)``, and the state covariance solves
``A P + P A' + W B B' = 0`` (scipy's Bartels-Stewart, 0.1 ms a design) after two exact
reductions: (1) a PID integral state that is a pure read-out integrator (Ki = 0: its column of
A is zero, as in ``models.stability_eigenvalues``) is dropped; (2) the road height, a random
walk, is removed with the rigid translation ``v`` of road and car: every output used is
invariant to it (``A v = 0``, ``C v = 0``, both checked), so the model is projected on the
orthonormal complement ``Q`` of ``v``: ``A_r = Q'AQ``, ``B_r = Q'B``, ``C_r = CQ``. The
dynamic tyre load is ``kt`` times the tyre deflection: the tyre damper's share holds ``ct``
times the road velocity itself, of unbounded variance when white (over a profile's band, class
C at 20 m/s, Table 2's ct = 2 N s/m: 1.3 N RMS, 0.03 % of the static load). The exact answer
covers all wavelengths; a profile's band misses about ``Gd(n0) n0^2 / n_max`` of the tyre
deflection's variance (the wavelengths below ``1 / n_max``, which it follows one to one).

Exact stationary response (full car). The rear wheels see the front's track ``tau = wheelbase /
speed`` later, ``e^{-s tau}``, which no finite model is. On the road velocity it is taken as
``m`` identical (2,2) Pade sections of delay ``tau / m`` in series (:func:`delay_filter`), each a
balanced all-pass: gain 1 at every frequency (the rear velocity is white of intensity W,
exactly), DC gain 1, phase error ``m (x - 2 atan(6 x / (12 - x^2)))`` at ``x = w tau / m``,
about ``(w tau)^5 / (720 m^4)``. One filter per track (``"identical"``: one for both) reads the
front wheel's road velocity and gives the rear's, so the model is driven by the front
velocities alone: two independent white noises of intensity W (one for identical tracks).
Reductions: (1) the rear road heights are no states of their own: with ``K = C_F A_F^-1``,
``zr_rear - zr_front - K xi`` has rate ``(C_F xi + u) - u - (C_F xi + C_F A_F^-1 B_F u) = 0``
(unit DC gain: ``C_F A_F^-1 B_F = 0``), zero from rest; the model is restricted to that
invariant subspace, which holds B (both checked). (2) There the front heights are the only
integrators, and the null vectors of A are the rigid heave and roll of road and car (built from
the corner geometry; ``A v = 0``, ``C v = 0`` checked). Pitch and warp are not: they need rear
heights other than the front's, and there front minus rear height is ``(1 - H(s)) / s`` of the
front velocity, stable (``H(0) = 1``), so stationary. Heave and roll are projected out as the
quarter car's translation; Ki = 0 integrators are dropped. (3) The Lyapunov equation in
blocks: the filters' covariance is ``W I`` (unit gramians), the car-filter covariance one
Sylvester equation (LAPACK trsyl, the filters' Schur form shared by all designs), the car's a
Lyapunov equation of its own 22-26 states: 0.7-2.4 ms a design in a batch of 20 at 10-40 m/s,
2.5-4 ms alone (one dense solve of the 146 states at 10 m/s: 8 ms). Default ``m = ceil(2 pi
15 Hz tau)``, 1 rad a section at 15 Hz, above wheel hop (30 sections at 10 m/s, 8 at 40 m/s;
:func:`default_delay_sections`): every RMS within 2e-4 of the exact delay's (frequency-domain
quadrature with ``e^{-i w tau}``, 5-70 m/s, passive, PD and PID; tests/test_random_roads.py),
the error falling as ``m^-4``; the phase error is then 1.3e-3 m rad at 15 Hz, 5.7e-6 m rad at
5 Hz. As on the quarter car the answer covers all wavelengths: with independent tracks the warp
(one track's front minus rear height against the other's) is stationary down to the longest,
and those above a profile's 100 m hold 0.5-5 % of the travel's variance (the tests simulate
0.001-40 cycles/m).
"""
from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
import scipy.special

from .metrics import corner_sprung_masses
from .models import LinearSystem, full_car_geometry, with_weighting
from .parameters import GRAVITY, check_wheelbase
from .random_roads import (COHERENCES, OUTSIDE_MODEL_SHARE, SIGNAL_FLOATS, TRAVEL_LIMIT, RandomRoadSettings,
                           check_real, check_speed, velocity_psd)
from .roads import RoadInput
from .simulation import simulate


@dataclass
class RideResponse:
    """Per design: RMS Wk-weighted (ISO 2631-1) and plain body acceleration, ``a_w`` and
    ``acceleration`` (N,) in m/s^2 (heave at the CG on the full car); per corner, (N, corners):
    RMS ``travel`` and ``tyre_deflection`` (m), RMS dynamic tyre load over the static wheel
    load ``tyre_load``, and ``travel_exceedance``, the fraction of time that |travel| >
    ``travel_limit``. Designs that fail the stability rule hold +inf."""

    a_w: np.ndarray
    acceleration: np.ndarray
    travel: np.ndarray
    tyre_deflection: np.ndarray
    tyre_load: np.ndarray
    travel_exceedance: np.ndarray
    stable: np.ndarray
    corners: tuple
    travel_limit: float

    @property
    def lift_off(self) -> np.ndarray:
        """(N, corners): the share of time the dynamic tyre load exceeds the static load, so
        that the tyre would leave the ground (Gaussian, as ``travel_exceedance``); a linear
        tyre pulls on the road instead. The load is the stiffness part, kt times the tyre
        deflection, as in ``tyre_load``: the tyre damping's force is left out (2 N s/m in
        Table 2; a heavy vehicle's tyre damping would make the share larger)."""
        with np.errstate(divide="ignore"):
            return 0.5 * scipy.special.erfc(1.0 / (np.sqrt(2.0) * self.tyre_load))

    def scaled(self, factor: float) -> "RideResponse":
        """The response on a road ``factor`` times this one's variance at the same speed (an
        ISO 8608 class k steps up has ``factor = 4**k``): a linear car's RMS values scale by
        ``sqrt(factor)``, the travel's exceedance follows from its Gaussian law again."""
        root = np.sqrt(factor)
        travel = self.travel * root
        with np.errstate(divide="ignore"):
            exceedance = np.where(self.stable[:, None],
                                  scipy.special.erfc(self.travel_limit / (np.sqrt(2) * travel)), np.inf)
        return RideResponse(self.a_w * root, self.acceleration * root, travel,
                            self.tyre_deflection * root, self.tyre_load * root, exceedance,
                            self.stable, self.corners, self.travel_limit)

    @property
    def within_model(self) -> np.ndarray:
        """(N,) bool: the design stays within the linear model's range on this road, at every
        corner: the travel beyond ``travel_limit`` (the bump stops) and the tyre off the ground
        each at most :data:`OUTSIDE_MODEL_SHARE` of the time. Where not, its numbers are
        those of a car that cannot exist (issue 22: class H at 70 m/s gave 0.89 m RMS travel)."""
        return (self.stable & np.all(self.travel_exceedance <= OUTSIDE_MODEL_SHARE, axis=1)
                & np.all(self.lift_off <= OUTSIDE_MODEL_SHARE, axis=1))


def _body(system: LinearSystem):
    """The system with the Wk filter on the body acceleration, and the output names."""
    acc = "zs_acc" if system.model == "quarter" else "z_acc"
    if f"{acc}_Wk" not in system.outputs:
        system = with_weighting(system, acc, "Wk")
    return system, ([f"{acc}_Wk", acc] + [f"travel_{c}" for c in system.corners]
                    + [f"tyre_deflection_{c}" for c in system.corners])


def _response(system, mean_square, exceedance, stable, travel_limit) -> RideResponse:
    """From mean squares (N, [a_w, acc, travel..., tyre...]); static load (ms + mu) g on the
    quarter car, the axle's share of ms (``metrics.corner_sprung_masses``) plus mu on the full."""
    p, c = system.params, len(system.corners)
    shares = [p.ms] if system.model == "quarter" else np.repeat(corner_sprung_masses(p), 2)
    rms = np.sqrt(np.where(stable[:, None], mean_square, np.inf))
    return RideResponse(rms[:, 0], rms[:, 1], rms[:, 2:2 + c], rms[:, 2 + c:],
                        rms[:, 2 + c:] * p.kt / ((np.asarray(shares) + p.mu) * GRAVITY),
                        np.where(stable[:, None], exceedance, np.inf), stable,
                        system.corners, travel_limit)


def _stationary_variances(system: LinearSystem, C, intensity: float, stable) -> np.ndarray:
    """Output variances (N, p) of the stable designs (inf for the others) by the reductions of
    the module docstring and ``A_r P + P A_r' + W B_r B_r' = 0``."""
    A, B = system.A, system.B[:, :, :1]
    drop = np.all(A == 0, axis=1) & system.mechanical       # read-out integrators (Ki = 0)
    if np.any(np.where(drop[:, None, :], C, 0.0) != 0):
        raise ValueError("an output reads a pure integrator: its variance is unbounded")
    translation = np.isin(system.state_names, ["zs", "zu", "zr_qc"]).astype(float)
    variance = np.full(C.shape[:2], np.inf)
    for keep in np.unique(~drop[stable], axis=0):
        rows = np.flatnonzero(stable & np.all(~drop == keep, axis=1))
        v = translation[keep] / np.linalg.norm(translation[keep])
        Ak, Ck = A[rows][:, keep][:, :, keep], C[rows][:, :, keep]
        if max(np.abs(Ak @ v).max(), np.abs(Ck @ v).max()) > 1e-9 * np.abs(Ak).max():
            raise ValueError("the model is not invariant to a rigid translation of road and car "
                             "(A v != 0 or C v != 0): it has no stationary response")
        Q = np.linalg.qr(v[:, None], mode="complete")[0][:, 1:]   # orthonormal complement
        Ar, Br, Cr = Q.T @ Ak @ Q, Q.T @ B[rows][:, keep], Ck @ Q
        for i, row in enumerate(rows):
            P = scipy.linalg.solve_continuous_lyapunov(Ar[i], -intensity * Br[i] @ Br[i].T)
            variance[row] = np.einsum("pi,ij,pj->p", Cr[i], P, Cr[i])
    return variance


DELAY_BAND = 15.0          # Hz: the default rule's top frequency (wheel hop ~10 Hz, and above)
SECTION_PHASE = 1.0        # rad: the default rule's phase e^{-i w tau / m} per section there
MAX_DELAY_SECTIONS = 1000


def default_delay_sections(delay: float) -> int:
    """``m = ceil(2 pi DELAY_BAND delay / SECTION_PHASE)``, at least 1: one radian a section at
    15 Hz (module docstring)."""
    return max(1, math.ceil(2 * math.pi * DELAY_BAND * delay / SECTION_PHASE - 1e-9))


def check_delay_sections(sections, delay: float) -> int:
    """``sections`` (None: :func:`default_delay_sections`), or ValueError naming it."""
    if sections is None:
        sections = default_delay_sections(delay)
        if sections > MAX_DELAY_SECTIONS:
            raise ValueError(f"the delay {delay:.4g} s needs {sections} Pade sections by the "
                             f"default rule, more than {MAX_DELAY_SECTIONS}: raise the speed "
                             "or give parameter 'delay_sections'")
        return sections
    if (isinstance(sections, (bool, np.bool_)) or not isinstance(sections, numbers.Integral)
            or not 1 <= sections <= MAX_DELAY_SECTIONS):
        raise ValueError(f"parameter 'delay_sections' must be an integer in [1, "
                         f"{MAX_DELAY_SECTIONS}] (None: the default rule); got {sections!r}")
    return int(sections)


def delay_filter(delay: float, sections: int):
    """``(A, B, C, D)`` of ``e^{-s delay}`` by ``sections`` identical (2,2) Pade sections in
    series, ``P(s) = (12 - 6 sT + (sT)^2) / (12 + 6 sT + (sT)^2)``, ``T = delay / sections``.
    Each section is the balanced all-pass ``A_s = [[-6, r], [-r, 0]] / T``, ``r = sqrt 12``,
    ``B_s = [b, 0]'``, ``C_s = -B_s'``, ``D_s = 1``, ``b = sqrt(12 / T)``: ``A + A' + B B' = 0``,
    ``C = -D B'``, so the cascade's gramians are both the identity, its gain is 1 at every
    frequency and its poles ``(-3 +- i sqrt 3) / T``."""
    delay = check_real("delay", delay, 1e-6, 1e4, "s", "")
    sections = check_delay_sections(sections, delay)
    T, r = delay / sections, math.sqrt(12.0)
    b = math.sqrt(12.0 / T)
    n = 2 * sections
    A, B, C = np.zeros((n, n)), np.zeros((n, 1)), np.tile([[-b, 0.0]], sections)
    B[0::2, 0] = b
    for k in range(sections):               # section k's input: u + the outputs before it
        A[2 * k, :2 * k:2] = -b * b
        A[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[-6 / T, r / T], [-r / T, 0.0]]
    return A, B, C, np.eye(1)


@functools.lru_cache(maxsize=32)
def _filters_schur(delay: float, sections: int, states: int):
    """Real Schur form ``(S, Z)`` of the ``states / (2 sections)`` delay filters side by side."""
    S, Z = scipy.linalg.schur(delay_filter(delay, sections)[0])
    copies = states // S.shape[0]
    S, Z = scipy.linalg.block_diag(*[S] * copies), scipy.linalg.block_diag(*[Z] * copies)
    S.flags.writeable = Z.flags.writeable = False
    return S, Z


def _rigid(system: LinearSystem, names, directions):
    """State vectors (n, k) of road and car moving together as a rigid body in ``directions``
    (rows of (heave, pitch, roll)): body, each wheel and the road under it at the body
    corner's displacement; every other state 0."""
    body = full_car_geometry(system.params)[:, :3]
    V = np.zeros((len(names), len(directions)))
    at = {s: i for i, s in enumerate(names)}
    for k, e in enumerate(np.asarray(directions, dtype=float)):
        for s, value in zip(("z", "theta", "phi"), e):
            V[at[s], k] = value
        for c, row in zip(system.corners, body):
            for s in (f"zu_{c}", f"zr_{c}"):
                if s in at:
                    V[at[s], k] = row @ e
    return V


def _delayed(system: LinearSystem, keep, rows, delay, sections, coherence):
    """The full car (states ``keep``, designs ``rows``) driven by the front road velocities
    alone, the rear ones by the Pade cascade of each front's, restricted to the road's own
    subspace (module docstring). Returns ``A`` (N, r, r) and ``B`` (N, r, noises) of the
    reduced states ``z`` (the kept ones but the rear road heights, then the filters'), their
    names, and ``fold``: row vectors on ``x`` (the kept states, then the filters') to row vectors
    on ``z``, ``fold(c) = c T`` with ``x = T z``."""
    Af, Bf, Cf, _ = delay_filter(delay, sections)
    names = [s for s, k in zip(system.state_names, keep) if k]
    n, nf = len(names), Af.shape[0]
    noises = 2 if coherence == "independent" else 1
    noise = {c: ("l", "r").index(c[1]) if noises == 2 else 0 for c in ("fl", "fr", "rl", "rr")}
    A = system.A[rows][:, keep][:, :, keep]
    Bu = system.B[rows][:, keep, :4]                     # road velocity inputs fl, fr, rl, rr
    N, size = len(rows), n + noises * nf
    filt = [np.arange(n + j * nf, n + (j + 1) * nf) for j in range(noises)]
    Afull, Bfull = np.zeros((N, size, size)), np.zeros((N, size, noises))
    Afull[:, :n, :n] = A
    for i, c in enumerate(system.corners):
        j = noise[c]
        Bfull[:, :n, j] += Bu[:, :, i]                   # front: u_j; rear: Cf xi_j + 1 u_j
        if c[0] == "r":
            Afull[:, :n, filt[j]] += Bu[:, :, i, None] * Cf
    for j in range(noises):
        Afull[:, filt[j][:, None], filt[j]] = Af
        Bfull[:, filt[j], j] = Bf[:, 0]
    # zr_rear = zr_front + K xi_j (K = Cf Af^-1): an invariant subspace that holds B
    K = np.linalg.solve(Af.T, Cf[0])
    at = {s: i for i, s in enumerate(names)}
    pairs = [(at[f"zr_r{c}"], at[f"zr_f{c}"], filt[noise[f"r{c}"]]) for c in "lr"]
    reduced = np.setdiff1d(np.arange(size), [r for r, _, _ in pairs])

    def fold(M):
        M = np.array(M, dtype=float)
        for rear, front, f in pairs:
            M[..., front] += M[..., rear]
            M[..., f] += M[..., rear, None] * K
        return M[..., reduced]

    AT = fold(Afull)                                     # A_full T, then its rows z
    residual = max(np.abs(AT[:, r] - AT[:, fr] - K @ AT[:, f]).max()
                   for r, fr, f in pairs)
    residual_b = max(np.abs(Bfull[:, r] - Bfull[:, fr] - K @ Bfull[:, f]).max()
                     for r, fr, f in pairs)
    if max(residual, residual_b) > 1e-9 * np.abs(AT).max():
        raise ValueError("the model's rear road heights are not pure integrals of the road "
                         "velocity: the delay filter's subspace is not invariant")
    return AT[:, reduced], Bfull[:, reduced], [
        names[i] if i < n else f"delay_{(i - n) // nf}_{(i - n) % nf}" for i in reduced], fold


def _full_car_variances(system: LinearSystem, C, intensity: float, stable, delay: float,
                        sections: int, coherence: str, outputs) -> np.ndarray:
    """Output variances (N, p) of the stable full-car designs (inf for the others) on the
    delay-augmented model, heave and roll of road and car projected out, by the block solve of
    the module docstring."""
    A = system.A
    drop = np.all(A == 0, axis=1) & system.mechanical       # read-out integrators (Ki = 0)
    if np.any(np.where(drop[:, None, :], C, 0.0) != 0):
        raise ValueError("an output reads a pure integrator: its variance is unbounded")
    variance = np.full(C.shape[:2], np.inf)
    W = intensity
    for keep in np.unique(~drop[stable], axis=0):
        rows = np.flatnonzero(stable & np.all(~drop == keep, axis=1))
        Ar, Br, names, fold = _delayed(system, keep, rows, delay, sections, coherence)
        Ck = fold(np.concatenate([C[rows][:, :, keep], np.zeros(
            (len(rows), C.shape[1], len(names) + 2 - keep.sum()))], axis=2))
        V = _rigid(system, names, [(1, 0, 0), (0, 0, 1)])  # heave, roll
        moves = np.abs(Ck @ V).max(axis=(0, 2)) > 1e-9 * np.abs(Ck).max(axis=(0, 2))
        if np.any(moves):
            raise ValueError(f"output(s) {[n for n, m in zip(outputs, moves) if m]} change with "
                             "a rigid heave or roll of road and car (C v != 0): their variance "
                             "is unbounded")
        if np.abs(Ar @ V).max() > 1e-9 * np.abs(Ar).max():
            raise ValueError("the model is not invariant to a rigid heave and roll of road and "
                             "car (A v != 0): it has no stationary response")
        nc = len(names) - sum(n.startswith("delay_") for n in names)
        Q = np.linalg.qr(V[:nc], mode="complete")[0][:, V.shape[1]:]   # complement, car part
        Acc, Acx = Q.T @ Ar[:, :nc, :nc] @ Q, Q.T @ Ar[:, :nc, nc:]
        Bc, Bx = Q.T @ Br[:, :nc], Br[0, nc:]
        Cc, Cx = Ck[:, :, :nc] @ Q, Ck[:, :, nc:]
        S, Z = _filters_schur(delay, sections, len(names) - nc)  # the same for all designs
        for i, row in enumerate(rows):
            Tc, U = scipy.linalg.schur(Acc[i])
            R = -W * (Acx[i] + Bc[i] @ Bx.T)                 # P_xx = W I (unit gramians)
            Y, scale, info = scipy.linalg.lapack.dtrsyl(Tc, S, U.T @ R @ Z, tranb="T")
            if info < 0:
                raise RuntimeError(f"LAPACK dtrsyl failed (info {info})")
            X = U @ Y @ Z.T / scale                          # P_cx
            M = Acx[i] @ X.T + X @ Acx[i].T + W * Bc[i] @ Bc[i].T
            P = scipy.linalg.solve_continuous_lyapunov(Acc[i], -M)
            variance[row] = (np.einsum("pi,ij,pj->p", Cc[i], P, Cc[i])
                             + 2 * np.einsum("pi,ij,pj->p", Cc[i], X, Cx[i])
                             + W * np.einsum("pi,pi->p", Cx[i], Cx[i]))
    return variance


def _delay_options(system: LinearSystem, speed, coherence, wheelbase, delay_sections):
    """Checked ``(delay, sections)`` of a full car (None for the quarter car), or ValueError
    naming the parameter."""
    if not isinstance(coherence, str) or coherence not in COHERENCES:
        raise ValueError(f"parameter 'coherence' must be one of {COHERENCES}; got {coherence!r}")
    if system.model == "quarter":
        if wheelbase is not None or delay_sections is not None:
            raise ValueError("parameters 'wheelbase' and 'delay_sections' are for the full car; "
                             "the quarter car has one wheel")
        return None
    if system.model != "full":
        raise ValueError(f"unknown model {system.model!r}: 'quarter' or 'full'")
    if wheelbase is None:
        wheelbase = system.params.wheelbase
    wheelbase = check_wheelbase(wheelbase)
    delay = wheelbase / check_speed(speed)
    return delay, check_delay_sections(delay_sections, delay)


def stationary_variances(system: LinearSystem, road_class: str, speed: float, outputs,
                         coherence: str = "independent", wheelbase: float | None = None,
                         delay_sections: int | None = None):
    """``(variance, stable)``: exact stationary variances (N, p) of the named outputs of N
    quarter- or full-car designs on an ISO 8608 road (module docstring; inf for the designs
    that fail the stability rule), and that rule (N,). The outputs must not read the road
    velocity or move with the rigid translation (quarter car) or heave and roll (full car) of
    road and car. Full car only: ``coherence`` of the left and right tracks
    (:data:`COHERENCES`), ``wheelbase`` (default ``system.params``) and ``delay_sections``, the
    Pade sections of the rear delay (default :func:`default_delay_sections`)."""
    delay = _delay_options(system, speed, coherence, wheelbase, delay_sections)
    intensity = velocity_psd(road_class, speed) / 2
    names = list(outputs)
    C, D = system.output_matrices(names)
    if np.any(D[:, :, :len(system.corners)] != 0):
        raise ValueError(f"outputs {names} must not read the road velocity directly: its "
                         "variance is unbounded on a white road velocity")
    stable = system.stable()
    if delay is None:
        return _stationary_variances(system, C, intensity, stable), stable
    return _full_car_variances(system, C, intensity, stable, *delay, coherence, names), stable


def stationary_response(system: LinearSystem, road_class: str, speed: float,
                        travel_limit: float = TRAVEL_LIMIT, coherence: str = "independent",
                        wheelbase: float | None = None,
                        delay_sections: int | None = None) -> RideResponse:
    """Exact stationary response of N quarter- or full-car designs on an ISO 8608 road (w = 2,
    module docstring); ``travel_exceedance`` is Gaussian, ``erfc(limit / (sigma sqrt 2))``. The
    Wk filter is appended to the body acceleration (``zs_acc``; ``z_acc``, heave at the CG, on
    the full car) unless the system has it (``models.with_weighting``). ``coherence``,
    ``wheelbase`` and ``delay_sections``: full car only, as in :func:`stationary_variances`."""
    if not isinstance(system, LinearSystem):
        raise TypeError(f"parameter 'system' must be a LinearSystem (models.quarter_car or "
                        f"models.full_car); got {type(system).__name__}")
    travel_limit = check_real("travel_limit", travel_limit, 1e-4, 1.0, "m", "")
    system, names = _body(system)
    variance, stable = stationary_variances(system, road_class, speed, names, coherence,
                                            wheelbase, delay_sections)
    c = len(system.corners)
    exceedance = scipy.special.erfc(travel_limit / np.sqrt(2 * variance[:, 2:2 + c]))
    return _response(system, variance, exceedance, stable, travel_limit)


def simulated_response(system: LinearSystem, roads, travel_limit: float = TRAVEL_LIMIT,
                       warm_up: float | None = None, batches: int = 10):
    """``(estimate, standard_error)``, two :class:`RideResponse`, of N designs (quarter or full
    car) by time simulation (``simulation.simulate``) over a road or a list of roads (seeds).

    Batch means: each record after ``warm_up`` s (default: the lead-in under the last wheel,
    then 10 s) is cut into ``batches`` batches; a mean square (or the exceedance, here the
    fraction of samples beyond the limit) is the mean over every batch of every road, its
    standard error their standard deviation over sqrt(count); an RMS's error is its mean
    square's over 2 RMS. Batches must be much longer than the response's correlation time.
    The error is that of a Gaussian road; the profiles' amplitudes are not random, so a record
    of nearly one period (``length``) averages their sinusoids almost exactly, and the mean
    squares come out much closer (0.01-0.3 % in tests/test_random_roads.py) than stated.
    """
    roads = [roads] if isinstance(roads, RoadInput) else list(roads)
    travel_limit = check_real("travel_limit", travel_limit, 1e-4, 1.0, "m", "")
    if isinstance(batches, bool) or not isinstance(batches, numbers.Integral) or batches < 2:
        raise ValueError(f"parameter 'batches' must be an integer >= 2; got {batches!r}")
    system, names = _body(system)
    N, p, c = system.n_designs, len(names), len(system.corners)
    parts = []
    for road in roads:
        s = road.settings
        lead_in = s.lead_in / s.speed if isinstance(s, RandomRoadSettings) else 0.0
        start = road.delays.max() + lead_in + 10.0 if warm_up is None else warm_up
        first = int(math.ceil(start / road.dt))
        size = (road.t.size - first) // batches
        if size < 1:
            raise ValueError(f"parameter 'warm_up' ({start:g} s) leaves fewer than 'batches' "
                             f"({batches}) samples of the {road.t[-1]:g} s road")
        means = np.zeros((N, p + c, batches))
        group = max(1, SIGNAL_FLOATS // (p * road.t.size))
        for g0 in range(0, N, group):
            rows = np.arange(g0, min(N, g0 + group))
            y = simulate(system.subset(rows), road, names).signals[:, :, first:]
            y = y[:, :, :batches * size].reshape(rows.size, p, batches, size)
            means[rows, :p] = np.einsum("npbk,npbk->npb", y, y) / size
            means[rows, p:] = np.mean(np.abs(y[:, 2:2 + c]) > travel_limit, axis=3)
        parts.append(means)
    parts = np.concatenate(parts, axis=2)
    mean, error = parts.mean(axis=2), parts.std(axis=2, ddof=1) / np.sqrt(parts.shape[2])
    stable = system.stable()
    rms = np.sqrt(np.where(stable[:, None] & (mean[:, :p] > 0), mean[:, :p], 1.0))
    return (_response(system, mean[:, :p], mean[:, p:], stable, travel_limit),
            _response(system, (error[:, :p] / (2 * rms)) ** 2, error[:, p:], stable,
                      travel_limit))
