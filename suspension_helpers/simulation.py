"""Exact, batched time simulation of the (closed-loop) models over a sampled road.

Method. The road velocity is held constant between samples (the road displacement, a state,
is then exactly piecewise linear), so the zero-order-hold discretisation
``x[k+1] = Ad x[k] + Bd u[k]``, ``Ad = expm(A dt)``, ``Bd = int_0^dt expm(A s) ds B``, is exact
at the samples. Both are read off one matrix exponential of ``[[A, B], [0, 0]] dt``, computed for
all designs at once.

Speed. A plain loop over time would cost one small matrix product per sample. Instead the
samples are grouped in blocks of ``m``: the states at block starts follow
``x[(c+1)m] = Ad^m x[cm] + sum_j Ad^(m-1-j) Bd u[cm+j]`` (one Python step per block), and the
outputs inside every block come from two large matrix products, the free part
``C Ad^i x[cm]`` and the forced part, a block-Toeplitz matrix of the Markov parameters
``C Ad^l Bd`` times the inputs, which are shared by all designs; both are one matrix product per
design. The result is the same recurrence, evaluated in a different order. Large full-car
populations are shared between two worker processes (the machines have two cores); see
``_pool``.

Unstable designs (an eigenvalue of the closed loop with real part >= 0) are detected before
simulating; their signals are not computed (left at zero) and ``SimulationResult.stable`` is
False for them, so no overflow or NaN ever appears.
"""
from __future__ import annotations

import atexit
import ctypes
import os
import sys
from dataclasses import dataclass

import numpy as np

from .models import LinearSystem, is_stable
from .roads import RoadInput


def _keep_freed_memory() -> None:
    """Ask glibc to keep freed memory for reuse instead of returning it to the OS.

    Every simulation call allocates and frees the same few tens of MB of work arrays; by
    default glibc hands blocks above 128 kB back to the OS, and the next call then page-faults
    them in again, which measured here as about half of a simulation call. Raising the mmap
    and trim thresholds (glibc's documented ``mallopt`` settings) removes that cost. A no-op
    where glibc is not the C library.
    """
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return
    M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024)             # glibc's maximum on 64-bit
    mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024)


_keep_freed_memory()


class UnstableDesignError(ValueError):
    """A single design whose closed loop has an eigenvalue with non-negative real part."""


@dataclass
class SimulationResult:
    """Signals of N designs: ``signals[i, k, :]`` is output ``names[k]`` of design i over ``t``."""

    t: np.ndarray
    names: list[str]
    signals: np.ndarray
    stable: np.ndarray
    road: RoadInput
    system: LinearSystem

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
        import pandas as pd

        data = {"t": self.t}
        data.update({name: self.signals[i, k] for k, name in enumerate(self.names)})
        return pd.DataFrame(data)


def expm_batched(M: np.ndarray) -> np.ndarray:
    """exp(M) for a stack (N, n, n): scaling and squaring with a degree-18 Taylor sum.

    Each matrix is scaled by 2^-s so that its 1-norm is at most 1/2 (the truncated terms are
    then below 1e-22 of the sum), summed by the Paterson-Stockmeyer scheme, and squared s
    times. Vectorised over the stack (``scipy.linalg.expm`` loops over it in Python); the tests
    check it against ``scipy.linalg.expm``.
    """
    N, n, _ = M.shape
    norm = np.abs(M).sum(axis=1).max(axis=1)
    s = np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.5)).clip(0, None).astype(int)
    X = M / (2.0 ** s)[:, None, None]
    # sum_{k<=18} X^k / k! by Paterson-Stockmeyer: powers X..X^4, then Horner in X^4
    # (7 matrix products instead of 18)
    coef = 1.0 / np.cumprod(np.r_[1.0, np.arange(1.0, 19.0)])        # 1/k!, k = 0..18
    powers = [np.broadcast_to(np.eye(n), M.shape), X, X @ X]
    powers += [powers[2] @ X, powers[2] @ powers[2]]                  # X^3, X^4

    def chunk(j):                                                   # sum_{i<4} c[4j+i] X^i
        return sum(coef[4 * j + i] * powers[i] for i in range(4) if 4 * j + i <= 18)

    E = chunk(4)
    for j in range(3, -1, -1):
        E = chunk(j) + E @ powers[4]
    for level in range(1, int(s.max(initial=0)) + 1):
        more = s >= level
        E[more] = E[more] @ E[more]
    return E


def discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold (Ad, Bd) of stacked (N, n, n), (N, n, m) systems, one exponential."""
    N, n, _ = A.shape
    m = B.shape[2]
    M = np.zeros((N, n + m, n + m))
    M[:, :n, :n] = A * dt
    M[:, :n, n:] = B * dt
    E = expm_batched(M)
    return E[:, :n, :n], E[:, :n, n:]


def choose_block(n_outputs: int, n_inputs: int) -> int:
    """Block length: the forced part costs ~ p*m*block per sample, the Python steps ~ 1/block.

    Tuned on this project's 2-core machine (16 for the quarter car, 8 for the full car).
    """
    return 16 if n_outputs * max(n_inputs, 1) <= 32 else 8


def linear_recurrence(S: np.ndarray, F: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """All ``x[c]`` of ``x[c+1] = S x[c] + F[c]``, ``x[0] = x0``: S (N, n, n), F (nb, N, n).

    Returns (nb, N, n). One small batched product per step; ``propagate`` calls this once per
    block, not per sample.
    """
    nb, N, n = F.shape
    X = np.empty((nb, N, n, 1))
    X[0, :, :, 0] = x0
    F = F[..., None]
    for c in range(1, nb):
        np.matmul(S, X[c - 1], out=X[c])
        X[c] += F[c - 1]
    return X[..., 0]


def propagate(Ad, Bd, C, D, U, x0, consumer, block: int | None = None):
    """Outputs ``y[k] = C x[k] + D u[k]`` of ``x[k+1] = Ad x[k] + Bd u[k]``, k = 0..T-1.

    Ad (N, n, n), Bd (N, n, m), C (N, p, n), D (N, p, m), U (T, m) shared by all designs,
    x0 (N, n). Evaluated block-wise (see the module docstring). For each design ``d`` in turn
    ``consumer(d, Y)`` receives its outputs as an array (p, block, n_blocks): sample
    ``c * block + i`` is ``Y[:, i, c]``; samples from T on (padding of the last block) are zero.
    """
    N, n, _ = Ad.shape
    T, m = U.shape
    p = C.shape[1]
    mb = block or choose_block(p, m)
    nb = -(-T // mb)
    Up = np.zeros((nb * mb, m))
    Up[:T] = U
    U_blocks = np.ascontiguousarray(Up.reshape(nb, mb * m).T)   # column c: inputs of block c

    powers = np.empty((N, mb + 1, n, n))                    # Ad^i, i = 0..mb
    powers[:, 0] = np.eye(n)
    for i in range(1, mb + 1):
        powers[:, i] = Ad @ powers[:, i - 1]
    # one matrix per design maps [block-start state; block inputs] to the block's outputs,
    # rows ordered (output, i): the free part C Ad^i, then the forced part
    # D u[i] + sum_{j<i} C Ad^(i-1-j) Bd u[j] (a block-Toeplitz matrix of Markov parameters)
    block_maps = np.zeros((N, p, mb, n + mb * m))
    block_maps[:, :, :, :n] = (C[:, None] @ powers[:, :mb]).transpose(0, 2, 1, 3)
    forced_next = np.zeros((nb, N, n))
    if m:
        powers_b = powers[:, :mb] @ Bd[:, None]             # Ad^l Bd, (N, mb, n, m)
        # state at the next block start: sum_j Ad^(mb-1-j) Bd u[j]
        to_next = powers_b[:, ::-1].transpose(0, 2, 1, 3).reshape(N * n, mb * m)
        forced_next = (U_blocks.T @ to_next.T).reshape(nb, N, n)   # computed in (nb, N, n) order
        markov = C[:, None] @ powers_b[:, : mb - 1]         # (N, mb-1, p, m)
        toeplitz = block_maps[:, :, :, n:].reshape(N, p, mb, mb, m)   # a view
        diag = np.arange(mb)
        toeplitz[:, :, diag, diag, :] = D[:, :, None, :]
        ii, jj = np.tril_indices(mb, -1)
        toeplitz[:, :, ii, jj, :] = markov[:, ii - jj - 1].transpose(0, 2, 1, 3)
    block_maps = block_maps.reshape(N, p * mb, n + mb * m)

    starts = linear_recurrence(powers[:, mb], forced_next, x0)   # states at block starts

    pad = nb * mb - T
    operand = np.empty((n + mb * m, nb))
    operand[n:] = U_blocks
    for d in range(N):
        operand[:n] = starts[:, d, :].T
        Y = (block_maps[d] @ operand).reshape(p, mb, nb)
        if pad:
            Y[:, mb - pad:, nb - 1] = 0.0
        consumer(d, Y)


def _store_into(out: np.ndarray, T: int):
    def consumer(d, Y):
        out[d] = Y.transpose(0, 2, 1).reshape(Y.shape[0], -1)[:, :T]
    return consumer


def _reduce_into(peak: np.ndarray, sumsq: np.ndarray, rms_rows):
    def consumer(d, Y):
        flat = Y.reshape(Y.shape[0], -1)
        peak[d] = np.maximum(flat.max(axis=1), -flat.min(axis=1))
        picked = flat[rms_rows]
        sumsq[d] = np.einsum("pt,pt->p", picked, picked)
    return consumer


def road_inputs(system: LinearSystem, road: RoadInput, force=None) -> np.ndarray:
    """Input samples (T, m): road velocity per wheel (slope of each segment), then force."""
    n_c = len(system.corners)
    if tuple(road.wheels) != tuple(system.corners):
        raise ValueError(f"road wheels {road.wheels} do not match the model's corners "
                         f"{system.corners}; use quarter_car_road for the quarter car and "
                         "full_car_road for the full car")
    if np.any(road.z[:, 0] != 0):
        raise ValueError("the road must start at height 0 under every wheel "
                         "(the car starts at rest in static equilibrium)")
    T = road.t.size
    U = np.zeros((T, 2 * n_c))
    U[:-1, :n_c] = (np.diff(road.z, axis=1) / road.dt).T
    if force is not None:
        f = np.asarray(force, dtype=float)
        if f.ndim == 1:
            f = f[None, :]
        if f.shape != (n_c, T):
            raise ValueError(f"'force' must have shape ({n_c}, {T}) (corner, time); "
                             f"got {f.shape}")
        if not np.all(np.isfinite(f)):
            raise ValueError("'force' must be finite")
        U[:, n_c:] = f.T
    return U


def simulate(system: LinearSystem, road: RoadInput, outputs=None, force=None,
             block: int | None = None) -> SimulationResult:
    """Simulate every design of ``system`` over ``road``; vectorised across designs.

    ``outputs``: names to compute (default: all of ``system.outputs``). ``force``: optional
    open-loop actuator force per corner, shape (corners, T), held between samples.
    The car starts at rest in static equilibrium on a road at height 0.
    """
    names = list(system.outputs) if outputs is None else list(outputs)
    C, D = system.output_matrices(names)                    # checks the names
    U = road_inputs(system, road, force)
    stable = system.stable()
    N = system.n_designs
    signals = np.zeros((N, len(names), road.t.size))
    idx = np.flatnonzero(stable)
    if idx.size:
        used = np.flatnonzero(np.any(U != 0, axis=0))       # drop inputs that stay zero
        Ad, Bd = discretise(system.A[idx], system.B[idx][:, :, used], road.dt)
        x0 = np.zeros((idx.size, system.n_states))
        kept = np.empty((idx.size, len(names), road.t.size))
        propagate(Ad, Bd, C[idx], D[idx][:, :, used], U[:, used], x0,
                  _store_into(kept, road.t.size), block)
        signals[idx] = kept
    return SimulationResult(road.t, names, signals, stable, road, system)


@dataclass
class PeakSummary:
    """Per design: peak of |y| for each output (N, p), RMS for the outputs in ``rms_names``."""

    names: list[str]
    peak: np.ndarray
    rms: np.ndarray
    stable: np.ndarray
    rms_names: list[str] | None = None

    def __getitem__(self, name):
        """(peak, rms) of output ``name``; rms is None when it was not asked for."""
        k = self.names.index(name)
        rms_names = self.names if self.rms_names is None else self.rms_names
        rms = self.rms[:, rms_names.index(name)] if name in rms_names else None
        return self.peak[:, k], rms


def simulate_peaks(system: LinearSystem, road: RoadInput, outputs, block: int | None = None,
                   rms_outputs=None) -> PeakSummary:
    """Peak |y| and RMS of the named outputs for every design, without keeping the signals.

    The same exact simulation as :func:`simulate`, reduced on the fly (the fast path used by
    the GA objectives). ``rms_outputs`` (default: all of ``outputs``) limits the RMS to some of
    them. Unstable designs get peak and RMS = +inf.
    """
    names = list(outputs)
    rms_names = names if rms_outputs is None else list(rms_outputs)
    missing = [r for r in rms_names if r not in names]
    if missing:
        raise ValueError(f"rms_outputs {missing} are not among the outputs {names}")
    rms_rows = [names.index(r) for r in rms_names]
    C, D = system.output_matrices(names)                    # checks the names
    U = road_inputs(system, road)
    N, p, T = system.n_designs, len(names), road.t.size
    used = np.flatnonzero(np.any(U != 0, axis=0))
    work = N * T * p * system.n_states
    parts = [(system.A[i], system.B[i][:, :, used], C[i], D[i][:, :, used], U[:, used],
              road.dt, block, rms_rows, system.mechanical)
             for i in np.array_split(np.arange(N), _worker_count(N, work))]
    done = _run_parts(parts)
    stable = np.concatenate([st for st, _, _ in done])
    peak = np.concatenate([pk for _, pk, _ in done])
    rms = np.sqrt(np.concatenate([ss for _, _, ss in done]) / T)
    return PeakSummary(names, peak, rms, stable, rms_names)


def _run_parts(parts):
    """Each part in a worker process when there are several; here if a worker has died."""
    if len(parts) > 1:
        from concurrent.futures.process import BrokenProcessPool

        global _POOL
        try:
            return list(_pool().map(_peaks_part, *zip(*parts)))
        except BrokenProcessPool:                   # a worker was killed: start afresh later
            _POOL = None
    return [_peaks_part(*part) for part in parts]


def _peaks_part(A, B, C, D, U, dt, block, rms_rows, mechanical):
    """Stability, peaks and sums of squares for some designs (one worker's share, or all).

    Unstable designs are not simulated: their peak and sum of squares are +inf.
    """
    stable = is_stable(A, mechanical)
    pk = np.full((A.shape[0], C.shape[1]), np.inf)
    ss = np.full((A.shape[0], len(rms_rows)), np.inf)
    idx = np.flatnonzero(stable)
    if idx.size:
        Ad, Bd = discretise(A[idx], B[idx], dt)
        pk_s = np.empty((idx.size, C.shape[1]))
        ss_s = np.empty((idx.size, len(rms_rows)))
        propagate(Ad, Bd, C[idx], D[idx], U, np.zeros((idx.size, A.shape[1])),
                  _reduce_into(pk_s, ss_s, rms_rows), block)
        pk[idx] = pk_s
        ss[idx] = ss_s
    return stable, pk, ss


# ---------------------------------------------------------------------------------------------
# two worker processes for large populations (the project's machines have two cores)

WORKERS = int(os.environ.get("SUSPENSION_WORKERS", min(2, os.cpu_count() or 1)))
MIN_DESIGNS_PER_WORKER = 24
MIN_WORK = 5e7          # designs x samples x outputs x states; below it one process is faster
_POOL = None
# environment of the workers: single-threaded BLAS, and no workers of their own
_SINGLE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                  "SUSPENSION_WORKERS": "1"}


def _worker_count(n_designs: int, work: float) -> int:
    """How many processes share a population: several only for large full-car-sized work
    (measured: a full-car population of 100 over 5001 samples takes 0.74x the time on two
    processes; a quarter-car one is faster in one, the transfer costing more than it saves)."""
    if work < MIN_WORK:
        return 1
    return max(1, min(WORKERS, n_designs // MIN_DESIGNS_PER_WORKER))


def _pool():
    """Worker processes, started on first use with single-threaded BLAS (spawned, not forked:
    forking a process that runs BLAS or Jupyter threads is unsafe). ``SUSPENSION_WORKERS=1``
    turns them off."""
    global _POOL
    if _POOL is None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        saved = {k: os.environ.get(k) for k in _SINGLE_THREAD}
        os.environ.update(_SINGLE_THREAD)             # inherited by the spawned workers
        # the workers need only this module: keep them from re-running the caller's script
        # (spawn re-imports a __main__ that has a file, running any unguarded code in it)
        main = sys.modules.get("__main__")
        main_file = main.__dict__.pop("__file__", None) if main is not None else None
        main_spec = getattr(main, "__spec__", None)
        if main is not None:
            main.__spec__ = None
        try:
            pool = ProcessPoolExecutor(max_workers=WORKERS,
                                       mp_context=multiprocessing.get_context("spawn"))
            list(pool.map(int, range(WORKERS)))       # start them now, under this environment
        finally:
            if main is not None:
                main.__spec__ = main_spec
                if main_file is not None:
                    main.__file__ = main_file
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        _POOL = pool
        atexit.register(pool.shutdown, wait=False, cancel_futures=True)
    return _POOL



def simulate_frame(system: LinearSystem, road: RoadInput, force=None):
    """One design as a DataFrame: time, road per wheel, every state and derived signal.

    Raises :class:`UnstableDesignError` (with the offending eigenvalue) for an unstable design.
    """
    if system.n_designs != 1:
        raise ValueError(f"simulate_frame takes one design; got {system.n_designs} "
                         "(use simulate(...) for a population, or system.design(i))")
    if not system.stable()[0]:
        eig = system.eigenvalues()[0]
        worst = eig[np.argmax(eig.real)]
        raise UnstableDesignError(
            f"the closed loop is unstable: eigenvalue {worst:.4g} has real part >= 0 "
            f"(design {({k: v[0].tolist() for k, v in system.designs.items()})})")
    return simulate(system, road, force=force).frame(0)
