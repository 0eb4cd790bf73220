"""Exact, batched time simulation of the (closed-loop) models over a sampled road.

Method. The road velocity is held constant between samples (the road displacement, a state,
is then exactly piecewise linear), so the zero-order-hold discretisation
``x[k+1] = Ad x[k] + Bd u[k]``, ``Ad = expm(A dt)``, ``Bd = int_0^dt expm(A s) ds B``, is exact
at the samples. Both are read off one matrix exponential of ``[[A, B], [0, 0]] dt``, computed for
all designs at once.

Speed. A plain loop over time would cost one small matrix product per sample. Instead the
samples are grouped in blocks of ``m``: the states at block starts follow
``x[(c+1)m] = Ad^m x[cm] + sum_j Ad^(m-1-j) Bd u[cm+j]`` (taken a group of blocks at a time,
see ``block_starts``), and the outputs inside every block come from one large matrix product
per design: the free part ``C Ad^i x[cm]`` and the forced part, a block-Toeplitz matrix of the
Markov parameters ``C Ad^l Bd`` times the inputs, which are shared by all designs. Before the
first bump a car at rest stays at rest (nothing is computed), and after the last one the
response is free (no input columns). The result is the same recurrence, evaluated in a
different order. ``simulate_peaks`` forms an output that is another one plus a road
displacement (the tyre deflection beside the wheel displacement) by an addition (see
``road_terms``). Large full-car populations are shared between two worker processes (the
machines have two cores; see ``_pool``), which get their arrays through a shared RAM file and
write all signals straight into another (see ``_OutputFile``).

Unstable designs (an eigenvalue of the closed loop with real part >= 0) are detected before
simulating (a norm bound on powers of Ad proves most designs stable, the eigenvalues decide
the rest; see ``certified_stable``); their signals are not computed (left at zero) and
``SimulationResult.stable`` is False for them, so no overflow or NaN ever appears.
"""
from __future__ import annotations

import atexit
import ctypes
import os
import sys
import threading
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
    coef = np.zeros(20)
    coef[:19] = 1.0 / np.cumprod(np.r_[1.0, np.arange(1.0, 19.0)])   # 1/k!, k = 0..18
    powers = np.empty((4, N, n, n))                                 # X^0 .. X^3
    powers[0] = np.eye(n)
    powers[1] = X
    np.matmul(X, X, out=powers[2])
    np.matmul(powers[2], X, out=powers[3])
    X4 = powers[2] @ powers[2]
    # chunk j = sum_{i<4} c[4j+i] X^i, all five in one product
    chunks = np.tensordot(coef.reshape(5, 4), powers, axes=1)       # (5, N, n, n)
    E = chunks[4]
    for j in range(3, -1, -1):
        E = E @ X4
        E += chunks[j]
    for level in range(1, int(s.max(initial=0)) + 1):
        more = s >= level
        if more.all():
            E = E @ E
        else:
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


CERTIFY_SQUARINGS = 32     # up to Ad^(2^32): decay rates down to ~1e-7 /s at dt = 2 ms


def certified_stable(Ad: np.ndarray, mechanical: np.ndarray) -> np.ndarray:
    """True where a norm bound proves the discrete closed loop stable; False: not proved.

    ``Ad`` (N, n, n) = exp(A dt). With the road states left out (their rows of A are zero,
    so Ad is block-triangular and its mechanical block is exp(A_mm dt)), the mechanical block
    is squared repeatedly; once some power M^(2^j) has infinity norm below 1/2, every
    eigenvalue of M has modulus at most (1/2)^(1/2^j) < 1, i.e. every eigenvalue of A_mm has a
    negative real part. About 15 batched 18 x 18 products instead of the eigenvalues (half
    the time for a population here). Designs it cannot prove -- unstable ones, read-out
    integrators (Ki = 0, an exact unit eigenvalue), decay slower than about 1e-7 /s, or
    powers that grow past 1e8 -- return False and are decided by their eigenvalues
    (:func:`suspension_helpers.models.is_stable`), so the answer never depends on this test,
    only the time does (tested against the eigenvalues).
    """
    N = Ad.shape[0]
    proved = np.zeros(N, dtype=bool)
    idx = np.flatnonzero(mechanical)
    M = Ad[:, idx[:, None], idx[None, :]]
    live = np.arange(N)
    for j in range(CERTIFY_SQUARINGS + 1):
        # checked every 4th power (a norm below 1e8 then stays below 1e128 four squarings
        # on: no overflow) and from Ad^1024 (2 s) on every power; a power that passes earlier
        # passes then too (norms are submultiplicative)
        proving = j >= 10 or j == CERTIFY_SQUARINGS
        if proving or j % 4 == 0:
            norm = np.abs(M).sum(axis=2).max(axis=1)
            if proving:
                proved[live[norm < 0.5]] = True
                keep = (norm >= 0.5) & (norm < 1e8)         # 1e8: growing, leave it to eig
            else:
                keep = norm < 1e8                           # (NaN: not kept either)
            live, M = live[keep], M[keep]
            if live.size == 0:
                break
        if j < CERTIFY_SQUARINGS:
            M = M @ M
    return proved


def choose_block(n_outputs: int, n_inputs: int) -> int:
    """Block length: the forced part costs ~ p * (rank of the block inputs) a sample, the
    Python steps ~ 1/block.

    Tuned on this project's 2-core machine with the double bump (16 for the quarter car, 12
    for the full car, whose 48-row block inputs still have rank 16; at 16 they have 24).
    ``propagate`` falls back to 8 for the full car when the inputs do not factor.
    """
    return 16 if n_outputs * max(n_inputs, 1) <= 32 else 12


def free_response(S: np.ndarray, x0: np.ndarray, count: int) -> np.ndarray:
    """``x[c] = S^c x0`` for c = 0..count-1 (no input): S (N, n, n), x0 (N, n) -> (N, n, count).

    By doubling: with the first ``h`` states known, ``S^h`` times them gives the next ``h``;
    about log2(count) batched products instead of ``count``.
    """
    N, n = x0.shape
    X = np.empty((N, n, count))
    X[:, :, 0] = x0
    power, have = S, 1                                      # power = S^have
    while have < count:
        take = min(have, count - have)
        np.matmul(power, X[:, :, :take], out=X[:, :, have:have + take])
        have += take
        if have < count:
            power = power @ power
    return X


def block_starts(S, to_next, U_blocks, x0, stride: int = 8):
    """States at consecutive block starts, ``x[c+1] = S x[c] + to_next @ U_blocks[:, c]``.

    S (N, n, n), to_next (N, n, q), U_blocks (q, nc) with nc a multiple of ``stride``, x0 (N, n).
    Returns ``starts`` (stride, N, n, nc // stride), ``starts[i, :, :, g] = x[g*stride + i]``,
    and ``x[nc]``. The same recurrence taken in two levels, because one small batched product
    per block costs mostly Python overhead: (1) the forcing accumulated over each group of
    ``stride`` blocks, for all groups at once; (2) the group starts one after another with
    ``S^stride``; (3) the states inside the groups, again for all groups at once. About
    ``nc / stride + 2 stride`` Python steps instead of ``nc``.
    """
    N, n = x0.shape
    K = stride
    ng = U_blocks.shape[1] // K
    # one product per design (not one over all designs: a design's result must not depend on
    # which others share its call, down to the last bit); forcing[i][:, :, g] = F[g K + i]
    by_offset = U_blocks.reshape(-1, ng, K).transpose(0, 2, 1).reshape(-1, K * ng)
    forcing = (to_next @ by_offset).reshape(N, n, K, ng)
    forcing = [forcing[:, :, i] for i in range(K)]
    group_forcing, spare = np.array(forcing[0]), np.empty((N, n, ng))
    for i in range(1, K):
        np.matmul(S, group_forcing, out=spare)
        spare += forcing[i]
        group_forcing, spare = spare, group_forcing
    SK = np.linalg.matrix_power(S, K) if K > 1 else S
    group = np.empty((ng + 1, N, n, 1))
    group[0, :, :, 0] = x0
    add = group_forcing.transpose(2, 0, 1)[..., None]
    for g in range(ng):
        np.matmul(SK, group[g], out=group[g + 1])
        group[g + 1] += add[g]
    starts = np.empty((K, N, n, ng))
    starts[0] = group[:-1, :, :, 0].transpose(1, 2, 0)
    for i in range(1, K):
        np.matmul(S, starts[i - 1], out=starts[i])
        starts[i] += forcing[i - 1]
    return starts, group[-1, :, :, 0]


def toeplitz_times(lags: np.ndarray, W: np.ndarray | None) -> np.ndarray:
    """The forced part of the block matrices, times ``W`` when the inputs are factored.

    ``lags`` (N, mb, p, m) holds the Markov parameters H_0 = D, H_l = C Ad^(l-1) Bd. The forced
    output at sample i of a block is ``sum_{j<=i} H_(i-j) u[j]``: a block-Toeplitz matrix
    (N, p, mb, mb*m), columns ordered (j, input). With ``W`` (mb*m, r) it returns that matrix
    times ``W``, (N, p, mb, r), from one product per design (``W`` shifted by every lag),
    without forming the Toeplitz matrix.
    """
    N, mb, p, m = lags.shape
    if W is None:
        out = np.zeros((N, p, mb, mb, m))
        for l in range(mb):                                 # H_l on the l-th subdiagonal
            i = np.arange(l, mb)
            out[:, :, i, i - l, :] = lags[:, l, None].transpose(0, 2, 1, 3)
        return out.reshape(N, p, mb, mb * m)
    r = W.shape[1]
    W3 = W.reshape(mb, m, r)
    shifted = np.zeros((mb, m, mb, r))                      # [l, c, i] = W3[i - l, c], i >= l
    for l in range(mb):
        shifted[l, :, l:, :] = W3[: mb - l].transpose(1, 0, 2)
    H = np.ascontiguousarray(lags.transpose(0, 2, 1, 3)).reshape(N, p, mb * m)   # (l, c)
    return (H @ shifted.reshape(mb * m, mb * r)).reshape(N, p, mb, r)


INPUT_RANK_TOL = 1e-11      # relative size of what input_factors may drop (see there)


def input_factors(U_blocks: np.ndarray):
    """``W`` (q, r) and ``Z`` (r, nc) with ``W @ Z = U_blocks`` to 1e-11 of its largest entry,
    where r is the numerical rank; None where r is more than half of q (full rank, or not
    worth it).

    The block inputs of a smooth road are far from full rank: a sampled sinusoid is a
    combination of two sequences, so every block of a cosine bump's velocity lies in a plane,
    and the double bump's 32 x 406 full-car block matrix has rank 16 (its 16th singular value
    is 6e-5 of the first, the 17th 1e-13). The block products then take the 16 coefficients
    ``Z`` instead of the 32 inputs (``C Ad^l Bd`` times ``W`` folded into the block matrices).
    The part dropped is below 1e-11 of the largest input (checked; the factors are not used
    otherwise), against the inputs' own rounding noise of about 1e-12 (each velocity is a
    difference of two road heights over dt); the responses agree with the unfactored ones to
    1e-10 of their peaks (tested).
    """
    if U_blocks.size == 0:
        return None
    key = (INPUT_RANK_TOL, U_blocks.shape, U_blocks.tobytes())   # the same road each generation
    if key in _FACTORS:
        return _FACTORS[key]
    if len(_FACTORS) >= 8:
        _FACTORS.clear()
    _FACTORS[key] = factors = _factor(U_blocks)
    return factors


_FACTORS: dict = {}


def _factor(U_blocks):
    W, sigma, Vt = np.linalg.svd(U_blocks, full_matrices=False)
    r = int(np.count_nonzero(sigma > INPUT_RANK_TOL * sigma[0])) if sigma[0] > 0 else 0
    if r > U_blocks.shape[0] // 2:                          # not worth it
        return None
    W = W[:, :r]
    Z = W.T @ U_blocks
    scale = np.abs(U_blocks).max()
    if np.abs(W @ Z - U_blocks).max() > INPUT_RANK_TOL * scale:
        return None
    return W, Z


DESIGNS_PER_BATCH = 2      # outputs of this many designs are handed to the consumer at once


def _block_inputs(U, mb, stride, at_rest):
    """Inputs in blocks, column c holding block c's (``mb * m`` rows; ``stride`` zero columns
    appended), and the span [first, stop) of blocks to compute with inputs: from the first
    nonzero input (from 0 unless the car starts at rest) to the last, in whole groups."""
    T, m = U.shape
    nb = -(-T // mb)
    Up = np.zeros((nb * mb, m))
    Up[:T] = U
    U_blocks = np.zeros((mb * m, nb + stride))
    U_blocks[:, :nb] = Up.reshape(nb, mb * m).T
    nonzero = np.flatnonzero(np.any(U_blocks != 0, axis=0))
    if nonzero.size:
        first = nonzero[0] if at_rest else 0
        stop = first + -(-(nonzero[-1] + 1 - first) // stride) * stride
    else:
        first = stop = nb if at_rest else 0
    return nb, U_blocks, first, stop


def propagate(Ad, Bd, C, D, U, x0, consumer=None, block: int | None = None, stride: int = 8,
              out=None, rows=None):
    """Outputs ``y[k] = C x[k] + D u[k]`` of ``x[k+1] = Ad x[k] + Bd u[k]``, k = 0..T-1.

    Ad (N, n, n), Bd (N, n, m), C (N, p, n), D (N, p, m), U (T, m) shared by all designs,
    x0 (N, n). Evaluated block-wise (see the module docstring). Three spans of blocks are told
    apart, because the road is zero outside its bumps: before the first nonzero input a car
    that starts at rest stays at rest (outputs exactly zero, not computed); from there, in
    groups of ``stride`` blocks (see ``block_starts``), the full block method until the last
    nonzero input; after it the response is free (no input columns in the product, and the
    block starts by doubling, see ``free_response``). Block inputs of low rank are taken in
    factored form (see ``input_factors``, ``toeplitz_times``).

    ``consumer(d0, c0, Y)`` receives the outputs of designs ``d0 .. d0 + len(Y) - 1`` for
    ``Y.shape[3]`` consecutive blocks from block ``c0``, as an array (designs, p, block,
    blocks): sample ``(c0 + c) * block + i`` of output ``k`` is ``Y[:, k, i, c]``. Blocks not
    passed to it have zero outputs; samples from T on (padding of the last block) are zero.
    Instead of a consumer, ``out`` (indexed by ``rows``) takes the outputs: design d's are
    written into ``out[rows[d]]`` (p, T) by the block products themselves, every sample (the
    zeros too).
    """
    N, n, _ = Ad.shape
    T, m = U.shape
    p = C.shape[1]
    at_rest = not np.any(x0)
    mb = block or choose_block(p, m)
    nb, U_blocks, first, stop = _block_inputs(U, mb, stride, at_rest)
    factors = input_factors(U_blocks[:, first:stop]) if stop > first else None
    if block is None and mb > 8 and stop > first and factors is None:
        mb = 8                                              # unfactored: shorter blocks are faster
        nb, U_blocks, first, stop = _block_inputs(U, mb, stride, at_rest)
        factors = input_factors(U_blocks[:, first:stop])
    if first == nb:                                         # at rest, no input: all zero
        if out is not None:
            out[rows] = 0.0
        return

    S = np.linalg.matrix_power(Ad, mb) if mb > 1 else Ad   # Ad^mb, block start to block start
    # one matrix per design maps [block-start state; block inputs] to the block's outputs,
    # rows ordered (output, i): the free part C Ad^i, then the forced part
    # D u[i] + sum_{j<i} C Ad^(i-1-j) Bd u[j] (a block-Toeplitz matrix of Markov parameters)
    x_first = np.asarray(x0, dtype=float) if first == 0 else np.zeros((N, n))
    forced = min(stop, nb) - first                          # blocks computed with inputs
    width = n
    if stop > first:
        powers_b = np.empty((N, mb, n, m))                  # Ad^l Bd, l = 0..mb-1
        powers_b[:, 0] = Bd
        for i in range(1, mb):
            np.matmul(Ad, powers_b[:, i - 1], out=powers_b[:, i])
        # state at the next block start: sum_j Ad^(mb-1-j) Bd u[j]
        to_next = powers_b[:, ::-1].transpose(0, 2, 1, 3).reshape(N, n, mb * m)
        lags = np.empty((N, mb, p, m))                      # D, then C Ad^(l-1) Bd
        lags[:, 0] = D
        np.matmul(C[:, None], powers_b[:, : mb - 1], out=lags[:, 1:])
        inputs, W = U_blocks[:, first:stop], None
        if factors is not None:                             # inputs = W @ Z, Z has fewer rows
            W, inputs = factors
            to_next = to_next @ W
        width = n + inputs.shape[0]
    block_maps = np.empty((N, p, mb, width))
    free_map = block_maps[..., :n].transpose(0, 2, 1, 3)    # (N, mb, p, n) view: C Ad^i
    free_map[:, 0] = C
    for i in range(1, mb):
        np.matmul(free_map[:, i - 1], Ad, out=free_map[:, i])
    if stop > first:
        block_maps[..., n:] = toeplitz_times(lags, W)
        starts, x_stop = block_starts(S, to_next, inputs, x_first, stride)
        operand = np.empty((n + inputs.shape[0], stop - first))   # [block starts; inputs]
        operand[n:] = inputs
    else:
        x_stop = x_first
    free = nb - stop
    free_starts = free_response(S, x_stop, free) if free > 0 else None
    block_maps = block_maps.reshape(N, p * mb, -1)

    def forced_operand(d):                                  # [design d's block starts; inputs]
        operand[:n].reshape(n, -1, stride)[...] = starts[:, d].transpose(1, 2, 0)
        return operand[:, :forced]

    if out is not None:
        for d in range(N):
            signals = out[rows[d]]
            signals[:, :first * mb] = 0.0                   # at rest before the first input
            if forced > 0:
                _write_blocks(signals, block_maps[d], forced_operand(d), first, mb)
            if free > 0:
                _write_blocks(signals, block_maps[d, :, :n], free_starts[d], stop, mb)
        return
    pad = nb * mb - T
    for d0 in range(0, N, DESIGNS_PER_BATCH):
        designs = range(d0, min(d0 + DESIGNS_PER_BATCH, N))
        Y = np.empty((len(designs), p * mb, nb - first))     # blocks first .. nb-1
        for j, d in enumerate(designs):
            if forced > 0:
                np.matmul(block_maps[d], forced_operand(d), out=Y[j, :, :forced])
            if free > 0:
                np.matmul(block_maps[d, :, :n], free_starts[d], out=Y[j, :, forced:])
        Y = Y.reshape(len(designs), p, mb, nb - first)
        if pad:
            Y[:, :, mb - pad:, -1] = 0.0
        consumer(d0, first, Y)


def _write_blocks(signals: np.ndarray, block_map: np.ndarray, operand: np.ndarray, c0: int,
                  mb: int):
    """``signals[:, t]`` (p, T) for the samples t of blocks c0, c0 + 1, ... (one a column of
    ``operand``), the outputs being ``block_map @ operand`` with rows (output, i).

    Each output's samples of whole blocks are one (blocks, mb) matrix in ``signals``, so one
    batched product (one matrix product per output) writes them in place: no (output, i,
    block) array to transpose and copy (that copy took longer than the products).
    """
    p, T = signals.shape
    whole = max(0, min(operand.shape[1], T // mb - c0))      # blocks that end by T
    k0, k1 = c0 * mb, (c0 + whole) * mb
    if whole:                                               # (p, whole, mb) views of both
        np.matmul(operand[:, :whole].T, block_map.reshape(p, mb, -1).transpose(0, 2, 1),
                  out=signals[:, k0:k1].reshape(p, whole, mb))
    if whole < operand.shape[1] and k1 < T:                 # the last block, cut at T
        last = (block_map @ operand[:, whole]).reshape(p, mb)
        signals[:, k1:T] = last[:, :T - k1]


def _reduce_into(peak: np.ndarray, sumsq: np.ndarray, rms_rows, computed, road_terms):
    """Consumer accumulating peak |y| (N, p) and sum of y^2 (N, len(rms_rows)) per design,
    both zero-initialised, in the order of all p outputs. ``Y`` holds the outputs
    ``computed``; each of ``road_terms`` (row, base, signal) is formed here as output
    ``base`` plus ``signal`` (T,), a road displacement shared by all designs."""
    computed = np.asarray(computed, dtype=int)
    position = {row: k for k, row in enumerate(computed)}
    rows = np.array([row for row, _, _ in road_terms], dtype=int)
    bases = np.array([position[base] for _, base, _ in road_terms], dtype=int)
    signals = np.array([signal for _, _, signal in road_terms])
    # the RMS rows among the computed outputs and among the formed ones: (columns of sumsq,
    # rows of Y or of the formed outputs)
    rms_computed = [(j, position[row]) for j, row in enumerate(rms_rows) if row in position]
    rms_formed = [(j, list(rows).index(row)) for j, row in enumerate(rms_rows)
                  if row not in position]
    def plan(columns, count):                               # (j, k, k is every row in order)
        j, k = np.array(columns, dtype=int).reshape(-1, 2).T
        return j, k, k.size == count and np.array_equal(k, np.arange(count))

    rms_computed, rms_formed = plan(rms_computed, computed.size), plan(rms_formed, rows.size)
    arranged = {}

    def add_squares(here, y, columns):                      # sumsq[here, j] += sum_t y[:, k]^2
        j, k, every_row = columns
        if every_row:
            sumsq[here, j] += np.vecdot(y, y)               # all rows (vecdot: 2x einsum here)
            return
        for jj, kk in zip(j, k):                            # some rows: no copy
            sumsq[here, jj] += np.vecdot(y[:, kk], y[:, kk])

    order = np.concatenate([computed, rows])                # the columns of peak, as found

    def largest_magnitude(y, out):                          # out = max_t |y|, per design and row
        low = y.min(axis=2)
        np.negative(low, out=low)
        np.maximum(y.max(axis=2), low, out=out)

    def consumer(d0, c0, Y):
        G, q, mb, count = Y.shape
        here = slice(d0, d0 + G)
        flat = Y.reshape(G, q, -1)                          # sample (c0 + c) mb + i at i count + c
        found = np.empty((G, len(computed) + len(rows)))
        largest_magnitude(flat, found[:, :q])
        formed = None
        if rows.size:
            key = (c0, mb, count)
            if key not in arranged:
                padded = np.zeros((rows.size, (c0 + count) * mb))
                padded[:, :signals.shape[1]] = signals[:, :padded.shape[1]]
                arranged[key] = np.ascontiguousarray(
                    padded[:, c0 * mb:].reshape(rows.size, count, mb).transpose(0, 2, 1)
                ).reshape(rows.size, -1)
            formed = np.empty((G, rows.size, flat.shape[2]))
            for j, base in enumerate(bases):                # one pass a row, no gathered copy
                np.add(flat[:, base], arranged[key][j], out=formed[:, j])
            largest_magnitude(formed, found[:, q:])
        peak[here, order] = np.maximum(peak[here, order], found)
        add_squares(here, flat, rms_computed)
        if formed is not None:
            add_squares(here, formed, rms_formed)
    return consumer


def road_terms(system: LinearSystem, C: np.ndarray, D: np.ndarray, U: np.ndarray, dt: float):
    """Outputs that are another requested output plus a road displacement, such as the tyre
    deflection ``zu - zr`` beside ``zu``: (row, base, signal) with output ``row`` = output
    ``base`` + ``signal``, the same (T,) signal for every design.

    Found from the matrices, not the names: rows k, l of C differ only in one road-displacement
    state j, by the same weight w in every design, and D rows are equal. The road states only
    integrate the road velocity (their rows of A are zero and their rows of B are equal in
    every design), so that state is known exactly at the samples without simulating it:
    ``zr[k + 1] = zr[k] + dt B_j u[k]`` from rest. ``simulate_peaks`` forms these outputs by
    one addition instead of the block products (a fifth fewer for the full car's GA outputs).
    """
    road = np.flatnonzero(~system.mechanical)
    A, B = system.A, system.B
    if road.size == 0 or np.any(A[:, road, :] != 0) or np.any(B[:, road, :] != B[:1, road, :]):
        return []
    mechanical = np.flatnonzero(system.mechanical)
    # candidate pairs from the first design (cheap), each then checked in every design
    diff0 = C[0][:, None, :] - C[0][None, :, :]             # (k, l, state)
    candidate = (np.all(diff0[:, :, mechanical] == 0, axis=2)
                 & (np.count_nonzero(diff0[:, :, road], axis=2) == 1)
                 & np.all(D[0][:, None, :] == D[0][None, :, :], axis=2))
    found, bases, states = [], set(), None
    for k, l in zip(*np.nonzero(candidate)):
        if k in bases or l in {row for row, _, _ in found} or k in {row for row, _, _ in found}:
            continue
        diff = C[:, k] - C[:, l]
        w = diff[0, road]
        if np.any(diff[:, mechanical] != 0) or np.any(D[:, k] != D[:, l]) \
                or np.any(diff[:, road] != w):
            continue
        j = np.flatnonzero(w)[0]
        if states is None:                                  # every road state, (road, T)
            states = np.zeros((road.size, U.shape[0]))
            np.cumsum(dt * (B[0, road] @ U[:-1].T), axis=1, out=states[:, 1:])
        found.append((int(k), int(l), w[j] * states[j]))
        bases.add(int(l))
    return found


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
    N, p, T = system.n_designs, len(names), road.t.size
    used = np.flatnonzero(np.any(U != 0, axis=0))           # drop inputs that stay zero
    parts = np.array_split(np.arange(N), _worker_count(N, N * T * p * system.n_states))
    if len(parts) > 1 and _shared_space() >= 2 * N * p * T * 8:
        signals, stable = _simulate_in_workers(system, C, D, U, used, road.dt, block, parts,
                                               (N, p, T))
    else:
        signals = np.empty((N, p, T))
        stable = _signals_part(system.A, system.B[:, :, used], C, D[:, :, used], U[:, used],
                               road.dt, block, system.mechanical, signals, np.arange(N))
    return SimulationResult(road.t, names, signals, stable, road, system)


def _signals_part(A, B, C, D, U, dt, block, mechanical, out, rows):
    """Stability of some designs, and their signals into ``out[rows]`` (an array, or a
    shared file's ``(path, shape)`` when called in a worker process); the rows of unstable
    designs are zero."""
    if isinstance(out, tuple):
        out = _mapped_output(*out)
    stable, Ad, Bd = _discretise_stable(A, B, dt, mechanical)
    out[rows[~stable]] = 0.0
    if stable.any():
        propagate(Ad, Bd, C[stable], D[stable], U, np.zeros((Ad.shape[0], A.shape[1])),
                  block=block, out=out, rows=rows[stable])
    return stable


_MAPPED_OUTPUTS = {}    # in a worker: path -> its mapping of an output file, kept between calls


def _mapped_output(path, shape):
    """In a worker: the output file ``path`` as an array of ``shape``. The mapping is kept,
    because a new one would fault in every page again (about 1.4 us a 4 kB page here, 25 ms
    for a full-car population); mappings of files that were removed (or replaced: the inode
    is checked) are dropped at the next call. In the process that made the file (a part run
    here because a worker died) its own mapping is used."""
    for f in _OUTPUT_FILES:
        if f.path == path:
            return f.array(shape)
    stat = os.stat(path)
    key = (stat.st_ino, stat.st_size)
    for old in [q for q in _MAPPED_OUTPUTS if q != path and not os.path.exists(q)]:
        del _MAPPED_OUTPUTS[old]
    if path not in _MAPPED_OUTPUTS or _MAPPED_OUTPUTS[path][0] != key:
        _MAPPED_OUTPUTS[path] = (key, np.memmap(path, dtype=np.uint8, mode="r+",
                                                shape=(stat.st_size,)))
    count = int(np.prod(shape))
    mapped = _MAPPED_OUTPUTS[path][1]
    return mapped[:count * 8].view(np.ndarray).view(np.float64).reshape(shape)


SHARED_DIR = "/dev/shm"      # a RAM file system: worker processes write signals straight into it


def _shared_space() -> int:
    """Free bytes in SHARED_DIR (0 where there is none, e.g. not Linux): the signals of a
    large population are shared with the workers only when twice their size is free there
    (writing past a full tmpfs would kill the process with SIGBUS)."""
    try:
        st = os.statvfs(SHARED_DIR)
    except (OSError, AttributeError):
        return 0
    return st.f_bavail * st.f_frsize if os.access(SHARED_DIR, os.W_OK) else 0


def _simulate_in_workers(system, C, D, U, used, dt, block, parts, shape):
    """The signals of a large population, computed by the worker processes directly into a
    shared, RAM-backed output file (no copy through a pipe; see ``_OutputFile``)."""
    with _OUTPUTS_LOCK:
        output = _output_file(int(np.prod(shape)) * 8)
        signals = output.take(shape)
    stable = _run_parts(_signals_part, [
        (system.A[rows], system.B[rows][:, :, used], C[rows], D[rows][:, :, used],
         U[:, used], dt, block, system.mechanical, (output.path, shape), rows)
        for rows in parts])
    return signals, np.concatenate(stable)


class _OutputFile:
    """A file in SHARED_DIR that worker processes write signals into, kept mapped here and in
    the workers, and reused for the next result once the last array viewing the previous one
    is gone (the weak reference ``user`` dies with it).

    Why: every 4 kB page of a shared file costs a fault (about 1.4 us here) the first time a
    process touches it through a mapping, so writing a fresh 72 MB full-car result took
    longer than computing it. Arrays a caller keeps are never written again: a result still
    alive keeps its file in use, and the next call takes another file.
    """

    def __init__(self, nbytes: int):
        import mmap
        import tempfile

        _remove_stale_files()
        fd, self.path = tempfile.mkstemp(prefix=f"suspension-signals-{_owner()}-",
                                         dir=SHARED_DIR)
        try:
            os.ftruncate(fd, nbytes)
            self.mapping = mmap.mmap(fd, nbytes)
        except BaseException:
            os.unlink(self.path)
            raise
        finally:
            os.close(fd)
        self.nbytes = nbytes
        self.user = None

    def in_use(self) -> bool:
        return self.user is not None and self.user() is not None

    def take(self, shape) -> np.ndarray:
        """An array of ``shape`` on this file (to be filled completely), marked in use."""
        import weakref

        holder = (ctypes.c_char * (int(np.prod(shape)) * 8)).from_buffer(self.mapping)
        self.user = weakref.ref(holder)
        weakref.finalize(holder, _trim_free_outputs)        # when the result is gone
        return np.frombuffer(holder, dtype=np.float64).reshape(shape)

    def array(self, shape) -> np.ndarray:
        """The file's start as an array of ``shape``, for writing into it here (a worker's
        part run in this process when a worker has died), not marked in use."""
        return np.frombuffer(self.mapping, dtype=np.float64,
                             count=int(np.prod(shape))).reshape(shape)

    def remove(self):
        """Remove the file, and unmap it unless an array still views it (then the mapping goes
        with the last such array; also while its finalizer runs, before its view is released)."""
        try:
            os.unlink(self.path)
        except OSError:
            pass
        if not self.in_use():
            try:
                self.mapping.close()
            except BufferError:
                pass


_OUTPUT_FILES: list = []
KEEP_FREE_OUTPUTS = 2       # output files kept for reuse when no result uses them
_OUTPUTS_LOCK = threading.Lock()


def _output_file(nbytes: int) -> _OutputFile:
    """A free output file of at least ``nbytes`` (the smallest such), or a new one. Files
    in use stay listed; free ones beyond KEEP_FREE_OUTPUTS are removed. The caller holds
    _OUTPUTS_LOCK until it has taken the file."""
    free = [f for f in _OUTPUT_FILES if not f.in_use()]
    fitting = [f for f in free if f.nbytes >= nbytes]
    chosen = min(fitting, key=lambda f: f.nbytes) if fitting else _OutputFile(nbytes)
    if not fitting:
        _OUTPUT_FILES.append(chosen)
    spare = [f for f in free if f is not chosen]
    _remove_free(spare, KEEP_FREE_OUTPUTS - 1)
    return chosen


def _remove_free(free, keep):
    for f in free[:max(0, len(free) - keep)]:
        f.remove()
        _OUTPUT_FILES.remove(f)


def _trim_free_outputs():
    """Called when a result's array is gone: remove free output files beyond
    KEEP_FREE_OUTPUTS at once (not only at the next call). Skipped if the list is being
    changed right now (this may run inside that change, from the garbage collector)."""
    if _OUTPUTS_LOCK.acquire(blocking=False):
        try:
            _remove_free([f for f in _OUTPUT_FILES if not f.in_use()], KEEP_FREE_OUTPUTS)
        finally:
            _OUTPUTS_LOCK.release()


def _remove_output_files():
    for f in _OUTPUT_FILES:
        try:
            os.unlink(f.path)
        except OSError:
            pass
    _OUTPUT_FILES.clear()


def _forget_shared_files_after_fork():
    """In a forked child: the shared files, and the worker pool, are the parent's. Forget
    them, so that the child neither writes into files the parent's results use nor removes
    them at its exit; the child makes its own when it needs them."""
    global _POOL
    _OUTPUT_FILES.clear()
    _INPUTS.update(path=None, buffer=None)
    _MAPPED.clear()
    _MAPPED_OUTPUTS.clear()
    _POOL = None


atexit.register(_remove_output_files)
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_shared_files_after_fork)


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
    terms = road_terms(system, C, D, U, road.dt)
    computed = [k for k in range(p) if k not in {row for row, _, _ in terms}]
    used = np.flatnonzero(np.any(U != 0, axis=0))
    work = N * T * len(computed) * system.n_states
    term_rows = [(row, base) for row, base, _ in terms]
    signals = np.array([signal for _, _, signal in terms]).reshape(len(terms), T)
    U = U[:, used]
    A, B = system.A, system.B[:, :, used]
    C, D = C[:, computed], D[:, computed][:, :, used]
    parts = [(A, B, C, D, U, road.dt, block, rms_rows, system.mechanical, computed, term_rows,
              signals, (i[0], i[-1] + 1))          # each part: the same arrays, its own rows
             for i in np.array_split(np.arange(N), _worker_count(N, work))]
    done = _run_parts(_peaks_part, parts)
    stable = np.concatenate([st for st, _, _ in done])
    peak = np.concatenate([pk for _, pk, _ in done])
    rms = np.sqrt(np.concatenate([ss for _, _, ss in done]) / T)
    return PeakSummary(names, peak, rms, stable, rms_names)


def _run_parts(function, parts):
    """``function(*part)`` for each part: in the worker processes when there are several,
    here if a worker has died. Large array arguments reach the workers through a shared RAM
    file (see ``_share_arrays``), not through the pipe."""
    if len(parts) > 1:
        from concurrent.futures.process import BrokenProcessPool

        global _POOL
        with _INPUTS_LOCK:                          # one call at a time uses the input file
            try:
                return list(_pool().map(_call_with_arrays, [function] * len(parts),
                                        _share_arrays(parts)))
            except BrokenProcessPool:               # a worker was killed: start afresh later
                _POOL = None
    return [function(*part) for part in parts]


SHARE_ABOVE = 16384     # bytes: array arguments at least this large go through SHARED_DIR
_INPUTS = {"path": None, "buffer": None}            # this process's input file, reused
_INPUTS_LOCK = threading.Lock()


@dataclass(frozen=True)
class _SharedArray:
    """Where an array argument lies in the shared input file."""

    path: str
    size: int           # of the whole file, so that a worker notices a replaced file
    offset: int
    shape: tuple
    dtype: str


def _share_arrays(parts):
    """Copy the large ndarray arguments of ``parts`` (each once, however many parts pass it)
    into this process's input file in SHARED_DIR and replace them by ``_SharedArray``
    references. Copying 0.5 MB a part through the pipe measured about 2 ms a call here;
    the file is kept from call to call (its pages stay mapped, in here and in the workers),
    grown when too small, and removed at exit. Returns the parts unchanged if SHARED_DIR
    lacks the space."""
    big = {}
    for part in parts:
        for a in part:
            if isinstance(a, np.ndarray) and a.nbytes >= SHARE_ABOVE and id(a) not in big:
                big[id(a)] = np.ascontiguousarray(a)
    size = sum(-(-a.nbytes // 64) * 64 for a in big.values())
    if not big:
        return parts
    buffer = _INPUTS["buffer"]
    if buffer is None or buffer.size < size:
        if _shared_space() < 2 * size:
            return parts
        import tempfile

        _remove_stale_files()
        _remove_input_file()                                # the old, too small one
        capacity = max(size, 2 * (0 if buffer is None else buffer.size), 1 << 20)
        fd, path = tempfile.mkstemp(prefix=f"suspension-inputs-{_owner()}-", dir=SHARED_DIR)
        os.close(fd)
        _INPUTS.update(path=path, buffer=np.memmap(path, dtype=np.uint8, mode="w+",
                                                   shape=(capacity,)))
        buffer = _INPUTS["buffer"]
    where, offset = {}, 0
    for key, a in big.items():
        buffer[offset:offset + a.nbytes] = a.reshape(-1).view(np.uint8)
        where[key] = _SharedArray(_INPUTS["path"], buffer.size, offset, a.shape, a.dtype.str)
        offset += -(-a.nbytes // 64) * 64
    return [tuple(where.get(id(a), a) if isinstance(a, np.ndarray) else a for a in part)
            for part in parts]


def _owner() -> str:
    """``pid-namespace`` of this process, carried in the names of its shared files."""
    try:
        namespace = os.stat("/proc/self/ns/pid").st_ino
    except OSError:
        namespace = 0
    return f"{os.getpid()}-{namespace}"


def _remove_stale_files():
    """Remove this package's files in SHARED_DIR whose process has ended without removing them
    (killed, or a Jupyter kernel shut down without running its exit handlers). The file
    names carry the pid and pid namespace of the process that made them; only files of this
    namespace whose pid no longer exists are removed."""
    try:
        names = os.listdir(SHARED_DIR)
    except OSError:
        return
    me, namespace = _owner().split("-")
    for name in names:
        parts = name.split("-")
        if (len(parts) < 5 or parts[0] != "suspension" or parts[3] != namespace
                or not parts[2].isdigit() or parts[2] == me):
            continue
        try:
            os.kill(int(parts[2]), 0)               # raises if there is no such process
        except ProcessLookupError:
            try:
                os.unlink(os.path.join(SHARED_DIR, name))
            except OSError:
                pass
        except OSError:                             # alive, someone else's
            pass


def _remove_input_file():
    if _INPUTS["path"] is not None:
        try:
            os.unlink(_INPUTS["path"])
        except OSError:
            pass
        _INPUTS.update(path=None, buffer=None)


atexit.register(_remove_input_file)


_MAPPED = {}            # in a worker: the input file it has mapped, kept between calls


def _call_with_arrays(function, part):
    """In a worker: ``function(*part)`` with the ``_SharedArray`` references mapped (read-only)."""

    def resolve(a):
        if not isinstance(a, _SharedArray):
            return a
        key = (a.path, a.size)
        if key not in _MAPPED:
            _MAPPED.clear()                         # a replaced (grown) file: map the new one
            _MAPPED[key] = np.memmap(a.path, dtype=np.uint8, mode="r")
        nbytes = int(np.prod(a.shape)) * np.dtype(a.dtype).itemsize
        data = _MAPPED[key][a.offset:a.offset + nbytes].view(np.ndarray)   # not a memmap
        return data.view(a.dtype).reshape(a.shape)

    return function(*[resolve(a) for a in part])


def _discretise_stable(A, B, dt, mechanical):
    """Per design: stable (see ``certified_stable``, the eigenvalues for the rest), and
    (Ad, Bd) of the stable ones. A strongly unstable design's Ad may overflow: it is never
    proved stable (an infinite or NaN norm fails the test) and is dropped, so that is not
    warned about."""
    with np.errstate(over="ignore", invalid="ignore"):
        Ad, Bd = discretise(A, B, dt)
        stable = np.zeros(A.shape[0], dtype=bool)
        if not np.any(A[:, ~mechanical, :]):                # road rows zero: block-triangular
            stable = certified_stable(Ad, mechanical)
    if not stable.all():                                    # the rest by their eigenvalues
        stable[~stable] = is_stable(A[~stable], mechanical)
    if not stable.all():
        Ad, Bd = Ad[stable], Bd[stable]
    return stable, Ad, Bd


def _peaks_part(A, B, C, D, U, dt, block, rms_rows, mechanical, computed=None, term_rows=(),
                signals=None, rows=None):
    """Stability, peaks and sums of squares for designs ``rows`` (start, stop) of the arrays
    (one worker's share; default: all).

    C, D hold the rows ``computed`` of the outputs (default: all); the others are
    ``term_rows`` (row, base) with ``signals`` (see ``road_terms``). Unstable designs are not
    simulated: their peak and sum of squares are +inf.
    """
    if rows is not None:
        A, B, C, D = (a[rows[0]:rows[1]] for a in (A, B, C, D))
    computed = list(range(C.shape[1])) if computed is None else list(computed)
    terms = [(row, base, signals[k]) for k, (row, base) in enumerate(term_rows)]
    p = len(computed) + len(terms)
    stable, Ad, Bd = _discretise_stable(A, B, dt, mechanical)
    pk = np.full((A.shape[0], p), np.inf)
    ss = np.full((A.shape[0], len(rms_rows)), np.inf)
    idx = np.flatnonzero(stable)
    if idx.size:
        pk_s = np.zeros((idx.size, p))
        ss_s = np.zeros((idx.size, len(rms_rows)))
        propagate(Ad, Bd, C[idx], D[idx], U, np.zeros((idx.size, A.shape[1])),
                  _reduce_into(pk_s, ss_s, rms_rows, computed, terms), block)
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
