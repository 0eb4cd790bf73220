"""Exact, batched time simulation of the (closed-loop) models over a sampled road.

Method. The inputs (road velocity under each wheel, optional actuator force) are held
constant between samples, so the road displacement, a state, is piecewise linear and the
zero-order-hold discretisation ``x[k+1] = Ad x[k] + Bd u[k]`` with ``Ad = expm(A dt)`` and
``Bd = int_0^dt expm(A s) ds B`` is exact at the samples. Both come from one matrix exponential
of ``[[A, B], [0, 0]] dt`` per design (:func:`discretise`).

Speed: the block (lifted) method. A loop over 5001 samples would cost one small matrix product
per sample and design. Instead the samples are taken in blocks of ``mb``. With ``x_c`` the
state at the start of block c and ``u_c`` the block's ``mb`` inputs stacked in one column,

    x_(c+1) = S x_c + G u_c,            S = Ad^mb,   G = [Ad^(mb-1) Bd, ..., Ad Bd, Bd]
    y_c     = F x_c + H u_c,            F = [C; C Ad; ...; C Ad^(mb-1)]

where ``y_c`` stacks the block's ``mb`` output samples and ``H`` is the block-Toeplitz matrix of
the Markov parameters ``D, C Bd, C Ad Bd, ...`` (:func:`lifted_maps`). The block starts follow
one short recurrence (one batched product per block, :func:`block_starts`); then every output
sample of a design comes from two large matrix products, ``F @ [x_c ...]`` and
``H @ [u_c ...]``, which run at the CPU's full speed. It is the same recurrence evaluated in a
different order, so the result equals a per-sample loop to rounding (tested). Two spans need
less work: before the first nonzero input a car at rest stays at rest (outputs exactly zero),
and after the last nonzero input the response is free (no ``H`` product).

Stability: one rule for the whole package, :meth:`LinearSystem.stable
<suspension_helpers.models.LinearSystem.stable>` (closed-loop eigenvalues, with the documented
minimum decay rate). Designs that fail it are not simulated: their signals are zero and
``stable`` is False (``simulate``), or their peaks and RMS are +inf (``simulate_peaks``), so no
overflow or NaN ever appears. Everything runs in the calling process: no processes or files,
and nothing is kept between calls. BLAS runs single-threaded within a call
(``threadpoolctl``, restored on return): on matrices this small OpenBLAS's threads cost more
than they give (a full-car population took 1.6 times as long with two).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pandas as pd
import scipy.linalg
from threadpoolctl import ThreadpoolController

from .models import MIN_DECAY_RATE, LinearSystem
from .parameters import check_type, float_array
from .roads import RoadInput


@cache
def _blas() -> ThreadpoolController:
    """The process's BLAS libraries, found once (0.3 ms), at the first simulation."""
    return ThreadpoolController()


def single_threaded_blas():
    """Context: BLAS limited to one thread (see the module docstring), restored on exit."""
    return _blas().limit(limits=1, user_api="blas")


class UnstableDesignError(ValueError):
    """A single design whose closed loop fails the stability rule."""


@dataclass
class SimulationResult:
    """Signals of N designs: ``signals[i, k, :]`` is output ``names[k]`` of design i over ``t``."""

    t: np.ndarray
    names: list[str]
    signals: np.ndarray
    stable: np.ndarray
    road: RoadInput
    system: LinearSystem
    final_state: np.ndarray | None = None    # (N, n): the state at t = T + dt, after the run

    def __getitem__(self, name: str) -> np.ndarray:
        """Output ``name`` for all designs, shape (N, T)."""
        try:
            return self.signals[:, self.names.index(name), :]
        except ValueError:
            raise KeyError(f"output {name!r} was not simulated; simulated: {self.names}") from None

    @property
    def n_designs(self) -> int:
        return self.signals.shape[0]

    def frame(self, i: int = 0):
        """Design ``i`` as a pandas DataFrame: a column ``t`` then one column per output."""
        data = {"t": self.t}
        data.update({name: self.signals[i, k] for k, name in enumerate(self.names)})
        return pd.DataFrame(data)


@dataclass
class PeakSummary:
    """Per design: peak |y| of each output (N, p), RMS of the outputs ``rms_names``, the
    state one sample after the run (``final_state``, (N, n)) and the one-sample transition
    ``expm(A dt)`` of the system's states (``transition``, (N, n, n), for
    :func:`lyapunov_tail`); both 0 for designs not simulated."""

    names: list[str]
    peak: np.ndarray
    rms: np.ndarray
    stable: np.ndarray
    rms_names: list[str]
    final_state: np.ndarray | None = None
    transition: np.ndarray | None = None

    def __getitem__(self, name):
        """(peak, rms) of output ``name``; rms is None when it was not asked for."""
        k = self.names.index(name)
        rms = self.rms[:, self.rms_names.index(name)] if name in self.rms_names else None
        return self.peak[:, k], rms


def discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold (Ad, Bd) of stacked (N, n, n), (N, n, m) systems, one exponential each."""
    N, n, _ = A.shape
    m = B.shape[2]
    M = np.zeros((N, n + m, n + m))
    M[:, :n, :n] = A * dt
    M[:, :n, n:] = B * dt
    E = scipy.linalg.expm(M)
    return E[:, :n, :n], E[:, :n, n:]


def block_length(n_inputs: int) -> int:
    """Samples per block: 16 for one input (quarter car), 8 for four (full car).

    The ``H`` product costs ``p mb m`` a sample and design, so longer blocks cost more there
    and less in the block-start recurrence; these lengths measured fastest in ``make bench``
    on this project's machine.
    """
    return 16 if n_inputs <= 1 else 8


def lifted_maps(Ad, Bd, C, D, mb: int):
    """The block maps of the module docstring for stacked designs.

    Ad (N, n, n), Bd (N, n, m), C (N, p, n), D (N, p, m). Returns ``S`` (N, n, n), ``G``
    (N, n, mb m) and ``[F | H]`` (N, p mb, n + mb m), F and H side by side so that one product
    with ``[x_c; u_c]`` gives a block's outputs; rows are ordered (output, sample in the
    block), the columns of G and H (sample, input).
    """
    N, n, m = Bd.shape
    p = C.shape[1]
    AB = np.empty((N, mb, n, m))                     # Ad^i Bd
    AB[:, 0] = Bd
    CA = np.empty((N, mb, p, n))                     # C Ad^i
    CA[:, 0] = C
    for i in range(1, mb):
        np.matmul(Ad, AB[:, i - 1], out=AB[:, i])
        np.matmul(CA[:, i - 1], Ad, out=CA[:, i])
    S = np.linalg.matrix_power(Ad, mb)
    G = AB[:, ::-1].transpose(0, 2, 1, 3).reshape(N, n, mb * m)
    FH = np.zeros((N, p * mb, n + mb * m))
    FH[:, :, :n] = CA.transpose(0, 2, 1, 3).reshape(N, p * mb, n)
    markov = np.empty((N, mb, p, m))                 # D, C Bd, C Ad Bd, ...
    markov[:, 0] = D
    np.matmul(C[:, None], AB[:, :mb - 1], out=markov[:, 1:])
    H = FH[:, :, n:].reshape(N, p, mb, mb, m)        # a view: [., k, i, j, .] = markov[i - j]
    for lag in range(mb):
        i = np.arange(lag, mb)
        H[:, :, i, i - lag] = markov[:, lag, :, None, :]
    return S, G, FH


def block_starts(S, G, inputs, count: int, group: int = 16) -> np.ndarray:
    """States at ``count`` consecutive block starts from rest: ``x_0 = 0``,
    ``x_(c+1) = S x_c + G inputs[:, c]`` (inputs zero after their last column).

    Returns ``X`` (group, N, n, groups) with ``X[i, :, :, j]`` the state at block
    ``j group + i``. One batched product per block would cost mostly Python overhead, so the
    recurrence is taken in groups of blocks: the forcing summed over each group (for all
    groups at once), the group starts one after the other with ``S^group``, then the starts
    inside the groups (for all groups at once): ``2 group + count / group`` steps, not
    ``count``.
    """
    N, n, _ = S.shape
    K = group
    ng = -(-count // K)
    padded = np.zeros((inputs.shape[0], ng * K))
    padded[:, :inputs.shape[1]] = inputs
    forcing = G @ np.ascontiguousarray(padded.reshape(-1, ng, K).transpose(2, 0, 1))[:, None]
    summed, spare = forcing[0].copy(), np.empty((N, n, ng))
    for i in range(1, K):                            # sum_i S^(K-1-i) forcing[i], per group
        np.matmul(S, summed, out=spare)
        spare += forcing[i]
        summed, spare = spare, summed
    SK = np.linalg.matrix_power(S, K)
    X = np.empty((K, N, n, ng))
    X[0, :, :, 0] = 0.0
    for j in range(ng - 1):                          # the group starts, one after the other
        X[0, :, :, j + 1] = (SK @ X[0, :, :, j, None])[:, :, 0] + summed[:, :, j]
    for i in range(1, K):                            # the starts inside every group
        np.matmul(S, X[i - 1], out=X[i])
        X[i] += forcing[i - 1]
    return X


def block_outputs(Ad, Bd, C, D, U):
    """Yield ``(d, first, Y, x_end)`` for every design d of ``x[k+1] = Ad x[k] + Bd u[k]``,
    ``y[k] = C x[k] + D u[k]`` from rest: ``Y`` (p, mb, blocks) holds the outputs of blocks
    ``first``, ``first + 1``, ...: sample ``(first + c) mb + i`` of output k is ``Y[k, i, c]``
    (samples from T on are padding, set to 0; those before block ``first``, the car at rest
    before the first nonzero input, are 0); ``x_end`` is ``x[T]``, the state one sample after
    the last. ``Y`` is one buffer, overwritten for the next design: use it before asking for
    the next (a fresh array per design would cost more in page faults than the products).

    Ad (N, n, n), Bd (N, n, m), C (N, p, n), D (N, p, m); U (T, m) shared by all designs.
    """
    N, n, m = Bd.shape
    p = C.shape[1]
    T = U.shape[0]
    mb = block_length(m)
    nb = -(-T // mb)
    padded = np.zeros((nb * mb, m))
    padded[:T] = U
    U_blocks = padded.reshape(nb, mb * m).T          # column c: block c's inputs
    nonzero = np.flatnonzero(np.any(U_blocks != 0, axis=0))
    if nonzero.size == 0:                            # no input: every output stays zero
        for d in range(N):
            yield d, nb, np.zeros((p, mb, 0)), np.zeros(n)
        return
    first, stop = nonzero[0], nonzero[-1] + 1
    forced = stop - first                            # blocks with inputs, then free ones
    operand = np.empty((n + mb * m, forced))
    operand[n:] = U_blocks[:, first:stop]
    tail = T - (nb - 1) * mb                         # samples of the last block before T
    Y = np.empty((p * mb, nb - first))
    S, G, block_map = lifted_maps(Ad, Bd, C, D, mb)
    # the block starts a group of designs at a time, so that they stay cache-sized (measured
    # 10 % faster for a full-car population than all at once)
    group = max(1, GROUP_FLOATS // (n * (nb - first)))
    for g0 in range(0, N, group):
        rows = slice(g0, g0 + group)
        X = block_starts(S[rows], G[rows], U_blocks[:, first:stop], nb - first)
        starts = np.ascontiguousarray(X.transpose(1, 2, 3, 0)).reshape(X.shape[1], n, -1)
        x_end = starts[:, :, nb - first - 1, None]   # start of the last block, then its samples
        for u in U[(nb - 1) * mb:]:
            x_end = Ad[rows] @ x_end + Bd[rows] @ u[:, None]
        for j, d in enumerate(range(g0, min(g0 + group, N))):
            operand[:n] = starts[j, :, :forced]
            np.matmul(block_map[d], operand, out=Y[:, :forced])
            np.matmul(block_map[d, :, :n], starts[j, :, forced:nb - first], out=Y[:, forced:])
            Y.reshape(p, mb, -1)[:, tail:, -1] = 0.0
            yield d, first, Y.reshape(p, mb, -1), x_end[j, :, 0]


GROUP_FLOATS = 300_000     # block-start states of one group of designs (2.4 MB)


def road_inputs(system: LinearSystem, road: RoadInput, force=None) -> np.ndarray:
    """Input samples (T, m): the road velocity under each wheel, then the actuator force.

    The velocity is the road's own (``road.z_dot``) for a smooth road, else the slope of each
    segment between samples (see ``RoadInput.smooth``)."""
    n_c = len(system.corners)
    if tuple(road.wheels) != tuple(system.corners):
        raise ValueError(f"road wheels {road.wheels} do not match the model's corners "
                         f"{system.corners}; use quarter_car_road for the quarter car and "
                         "full_car_road for the full car")
    if np.any(road.z[:, 0] != 0) or (road.smooth and np.any(road.z_dot[:, 0] != 0)):
        raise ValueError("the road must start at height 0 and at rest under every wheel "
                         "(the car starts at rest in static equilibrium)")
    T = road.t.size
    U = np.zeros((T, 2 * n_c))
    if road.smooth:
        U[:, :n_c] = road.z_dot.T
    else:
        U[:-1, :n_c] = (np.diff(road.z, axis=1) / road.dt).T
    if force is not None:
        f = float_array("force", force)
        if f.ndim == 1:
            f = f[None, :]
        if f.shape != (n_c, T):
            raise ValueError(f"'force' must have shape ({n_c}, {T}) (corner, time); "
                             f"got {f.shape}")
        if not np.all(np.isfinite(f)):
            raise ValueError("'force' must be finite")
        U[:, n_c:] = f.T
    return U


def road_slope_states(A, B, C, D, R, U, n_c: int, dt: float):
    """A smooth road's velocity, linear between samples, as states driven by its slopes.

    With ``A' = [[A, B_road], [0, 0]]`` and the slopes held over each sample, the zero-order
    hold is exact again (a first-order hold on the velocity); outputs take ``D u`` through the
    new states and the jerks their ``D_acc u'`` term (``R``, ``LinearSystem.rates``) on the
    slopes. The first ``n_c`` inputs are the road velocities, the others (the force) stay
    inputs. Returns the new ``(A, B, C, D, U)``."""
    N, n, m = B.shape
    A = np.block([[A, B[:, :, :n_c]], [np.zeros((N, n_c, n + n_c))]])
    B = np.concatenate([np.concatenate([np.zeros((N, n, n_c)), B[:, :, n_c:]], axis=2),
                        np.broadcast_to(np.eye(n_c, m), (N, n_c, m))], axis=1)
    C = np.concatenate([C, D[:, :, :n_c]], axis=2)
    D = np.concatenate([R[:, :, :n_c], D[:, :, n_c:]], axis=2)
    slopes = np.zeros((U.shape[0], n_c))
    slopes[:-1] = np.diff(U[:, :n_c], axis=0) / dt
    return A, B, C, D, np.concatenate([slopes, U[:, n_c:]], axis=1)


def discrete_problem(system: LinearSystem, road: RoadInput, names, force=None):
    """Stability of every design, and ``(Ad, Bd, C, D, U)`` of the stable ones for
    :func:`block_outputs`, without the inputs that stay zero (an unused force costs nothing).

    A smooth road's velocity becomes states driven by its slopes (:func:`road_slope_states`),
    so that the zero-order hold is exact. The force is held over each sample either way.
    """
    C, D = system.output_matrices(names)             # checks the names
    U = road_inputs(system, road, force)
    stable = system.stable()
    A, B, C, D = system.A[stable], system.B[stable], C[stable], D[stable]
    if road.smooth:
        A, B, C, D, U = road_slope_states(A, B, C, D, system.rate_matrix(names)[stable], U,
                                          len(system.corners), road.dt)
    used = np.flatnonzero(np.any(U != 0, axis=0))
    Ad, Bd = discretise(A, B[:, :, used], road.dt)
    return stable, (Ad, Bd, C, D[:, :, used], U[:, used])


def _checked(system, road) -> None:
    """TypeError naming 'system' or 'road' if either is no model or road of this package."""
    check_type("system", system, LinearSystem, "a LinearSystem (models.quarter_car or full_car)")
    check_type("road", road, RoadInput, "a RoadInput (roads.quarter_car_road, full_car_road, ...)")


def _output_names(outputs, system: LinearSystem, name: str = "outputs") -> list:
    """``outputs`` as a list of names (a single name is no list: "zs" is not ["z", "s"])."""
    if isinstance(outputs, str) or not hasattr(outputs, "__iter__"):
        raise ValueError(f"{name} must be a non-empty list of output names from "
                         f"{list(system.outputs)}; got {outputs!r}")
    return list(outputs)


def simulate(system: LinearSystem, road: RoadInput, outputs=None, force=None) -> SimulationResult:
    """Simulate every design of ``system`` over ``road``; vectorised across designs.

    ``outputs``: names to compute (default: all of ``system.outputs``). ``force``: optional
    open-loop actuator force per corner, shape (corners, T), held between samples.
    The car starts at rest in static equilibrium on a road at height 0. Designs that fail the
    stability rule get zero signals and ``stable`` False.
    """
    _checked(system, road)
    names = list(system.outputs) if outputs is None else _output_names(outputs, system)
    N, p, T = system.n_designs, len(names), road.t.size
    final = np.zeros((N, system.n_states))
    with single_threaded_blas():
        stable, arrays = discrete_problem(system, road, names, force)
        rows = np.flatnonzero(stable)
        mb = block_length(arrays[1].shape[2])
        signals = np.zeros((N, p, -(-T // mb), mb))  # whole blocks, cut to T at the end
        for d, first, Y, x_end in block_outputs(*arrays):
            signals[rows[d], :, first:] = Y.transpose(0, 2, 1)
            final[rows[d]] = x_end[:system.n_states]
    signals = signals.reshape(N, p, -1)[:, :, :T]
    return SimulationResult(road.t, names, signals, stable, road, system, final)


def simulate_peaks(system: LinearSystem, road: RoadInput, outputs, rms_outputs=None) -> PeakSummary:
    """Peak |y| and RMS of the named outputs for every design, without keeping the signals.

    The same simulation as :func:`simulate`, reduced design by design (the path the GA
    objectives use). ``rms_outputs`` (default: all of ``outputs``) limits the RMS to some of
    them. Designs that fail the stability rule get peak and RMS = +inf.
    """
    _checked(system, road)
    names = _output_names(outputs, system)
    rms_names = names if rms_outputs is None else _output_names(rms_outputs, system, "rms_outputs")
    missing = [r for r in rms_names if r not in names]
    if missing:
        raise ValueError(f"rms_outputs {missing} are not among the outputs {names}")
    rms_rows = [names.index(r) for r in rms_names]
    if rms_rows == list(range(len(rms_rows))):   # the leading outputs (all of them by default):
        rms_rows = slice(len(rms_rows))          # a view of Y below, not two copies of it
    N = system.n_designs
    peak = np.full((N, len(names)), np.inf)
    sum_sq = np.full((N, len(rms_names)), np.inf)
    n = system.n_states
    final, transition = np.zeros((N, n)), np.zeros((N, n, n))
    with single_threaded_blas():
        stable, arrays = discrete_problem(system, road, names)
        rows = np.flatnonzero(stable)
        # the road's slope states feed the system's and not back: their block of Ad is expm(A dt)
        transition[rows] = arrays[0][:, :n, :n]
        for d, _, Y, x_end in block_outputs(*arrays):
            Y = Y.reshape(len(names), -1)            # sample order does not matter here
            peak[rows[d]] = np.maximum(Y.max(axis=1, initial=0.0), -Y.min(axis=1, initial=0.0))
            rms_part = Y[rms_rows]
            sum_sq[rows[d]] = np.vecdot(rms_part, rms_part)
            final[rows[d]] = x_end[:n]
    return PeakSummary(names, peak, np.sqrt(sum_sq / road.t.size), stable, rms_names, final,
                       transition)


def simulate_frame(system: LinearSystem, road: RoadInput, force=None):
    """One design as a DataFrame: time, road per wheel, every state and derived signal.

    Raises :class:`UnstableDesignError` (with the offending eigenvalue) for a design that
    fails the stability rule.
    """
    if system.n_designs != 1:
        raise ValueError(f"simulate_frame takes one design; got {system.n_designs} "
                         "(use simulate(...) for a population, or system.design(i))")
    if not system.stable()[0]:
        eig = system.eigenvalues()[0]
        worst = eig[np.argmax(eig.real)]
        raise UnstableDesignError(
            f"the closed loop is not stable: eigenvalue {worst:.4g} decays slower than the "
            f"minimum rate (design {({k: v[0].tolist() for k, v in system.designs.items()})})")
    return simulate(system, road, force=force).frame(0)


def lyapunov_tail(system, names, weights, x_T, dt, stable, transition=None) -> np.ndarray:
    """``x_T' P x_T`` per design, ``P = sum_(j >= 0) (Ad^j)' Q Ad^j`` with ``Q = C' diag(q) C``:
    the sum of ``sum_i q_i y_i[k]^2`` over every sample from T on, the road having ended (no
    input). Over every state but the road heights (back at 0 at T): the car's, the PID
    integrals' and any comfort filter's; the sum by doubling, ``P <- P + M' P M``,
    ``M <- M^2``, enough times to cover e^-40 of the slowest decay the stability rule allows
    (``MIN_DECAY_RATE``). ``transition``: ``Ad = expm(A dt)`` of the system's states as
    ``simulate_peaks`` gives it (``PeakSummary.transition``), else computed here. Zero for
    the designs not simulated."""
    out = np.zeros(system.n_designs)
    if not stable.any():
        return out
    kept = np.flatnonzero(~system.road_states)
    C = system.output_matrices(names)[0][stable][:, :, kept]
    P = np.einsum("npi,p,npj->nij", C, weights, C)
    with single_threaded_blas():
        if transition is None:
            A = system.A[stable][:, kept[:, None], kept[None, :]]
            M, _ = discretise(A, np.zeros((A.shape[0], A.shape[1], 0)), dt)
        else:       # the road heights feed the other states and not back: Ad's block is theirs
            M = transition[stable][:, kept[:, None], kept[None, :]]
        for _ in range(int(np.ceil(np.log2(40.0 / (MIN_DECAY_RATE * dt))))):
            if not M.any():        # every M^(2^k) has decayed to exactly 0: so has every term left
                break
            P = P + M.transpose(0, 2, 1) @ P @ M
            M = M @ M
    x = x_T[stable][:, kept]
    out[stable] = np.einsum("ni,nij,nj->n", x, P, x)
    return out
