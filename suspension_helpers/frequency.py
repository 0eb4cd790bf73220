"""Frequency responses of the (closed-loop) car models: transfer from a sinusoidal road
displacement under one wheel to the named outputs, the classical transmissibilities, and the
invariant points of the quarter car.

The inputs of a :class:`~suspension_helpers.models.LinearSystem` are road *velocities*. A road
``zr = Re(Zr e^{j w t})`` has velocity ``j w Zr``, so the transfer from road displacement is

    H(j w) = (C (j w I - A)^-1 B_v + D_v) * j w,

with ``B_v``, ``D_v`` the columns of that wheel's road-velocity input. The road displacement
states (``zr' = zr_dot``, an eigenvalue 0 of ``A``) need no special care: for ``w > 0`` the
state equation gives ``zr = zr_dot / (j w) = Zr``, so the formula includes them exactly; the
same holds for a PID's integral state. ``j w I - A`` is solved with ``np.linalg.solve``,
batched over designs and frequencies (no explicit inverse).

Weighting: ``transmissibility(..., weighted=True)`` passes the body acceleration through the
ISO 2631-1 Wk filter of :func:`~suspension_helpers.models.with_weighting` (its state-space
form), so the weighted magnitude is the unweighted one times ``|Wk(j w)|``.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .models import LinearSystem, OutputRows, full_car_geometry, quarter_car, with_weighting
from .parameters import QuarterCarParameters

__all__ = ["frequency_response", "transmissibility", "invariant_points"]

MAX_SOLVE_BYTES = 64 * 2**20      # complex matrices (j w I - A) built at once, per chunk


def _frequencies(f) -> np.ndarray:
    try:
        f = np.atleast_1d(np.asarray(f, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"'f' must be an array of frequencies in Hz; got {f!r}") from None
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f) & (f > 0)):
        raise ValueError(f"'f' must be a non-empty 1-D array of finite frequencies > 0 Hz; "
                         f"got {f!r}")
    return f


def _check_wheel(system: LinearSystem, wheel) -> int:
    if wheel not in system.corners:
        raise ValueError(f"unknown wheel {wheel!r}; allowed: {list(system.corners)}")
    return system.corners.index(wheel)


def frequency_response(system: LinearSystem, outputs, f, wheel) -> np.ndarray:
    """Complex transfer from the road displacement under ``wheel`` to each named output.

    ``outputs``: output names (a single name is accepted); ``f``: frequencies in Hz (finite,
    > 0); ``wheel``: one of ``system.corners`` ("qc", or "fl", "fr", "rl", "rr"). Returns an
    array (N, len(outputs), len(f)) in output units per metre of road displacement. Raises
    ValueError for bad ``f``, an unknown output or wheel, or any design that fails the
    stability rule (the indexes are listed: a steady state does not exist for them).
    """
    names = [outputs] if isinstance(outputs, str) else list(outputs)
    f = _frequencies(f)
    k = _check_wheel(system, wheel)
    C, D = system.output_matrices(names)                   # checks the names
    unstable = np.flatnonzero(~system.stable())
    if unstable.size:
        raise ValueError(f"'system' has unstable design(s) {unstable.tolist()}: their "
                         "frequency response (steady state) does not exist")
    N, n, _ = system.A.shape
    jw = 2j * np.pi * f                                     # (F,)
    H = np.empty((N, len(names), f.size), dtype=complex)
    per_design = f.size * n * n * 16
    for rows in np.array_split(np.arange(N), min(N, -(-N * per_design // MAX_SOLVE_BYTES))):
        M = jw[None, :, None, None] * np.eye(n) - system.A[rows, None]     # (Nc, F, n, n)
        b = np.broadcast_to(system.B[rows, None, :, k, None], M.shape[:3] + (1,))
        X = np.linalg.solve(M, b)[..., 0]                                  # (Nc, F, n)
        H[rows] = (np.einsum("dpn,dfn->dpf", C[rows], X) + D[rows, :, k, None]) * jw
    return H


def _with_body_acceleration(system: LinearSystem, wheel: str) -> tuple[LinearSystem, str]:
    """The system and the name of the body's vertical acceleration above ``wheel``.

    Quarter car: "zs_acc". Full car: a new output ``zs_acc_<corner>`` = z_acc - a theta_acc
    + (w/2) phi_acc (signs and lever arms of ``full_car_geometry``, the body point of the
    corner's suspension), exact for the small angles of the linear model.
    """
    if system.model == "quarter":
        return system, "zs_acc"
    arms = full_car_geometry(system.params)[system.corners.index(wheel), :3]   # (1, -+a, +-w/2)
    C, D = system.output_matrices(["z_acc", "theta_acc", "phi_acc"])
    name = f"zs_acc_{wheel}"
    builders = {key: (lambda key=key: system.outputs[key]) for key in system.outputs}
    builders[name] = lambda: (np.einsum("k,dkn->dn", arms, C), np.einsum("k,dkm->dm", arms, D))
    return dataclasses.replace(system, outputs=OutputRows(builders)), name


def transmissibility(system: LinearSystem, f, wheel, weighted: bool = True) -> dict:
    """Magnitudes |H| (N, len(f)) from the road displacement under ``wheel`` (Hz ``f``):

    * "body acceleration": vertical acceleration of the body above that wheel, (m/s^2)/m,
      ISO 2631-1 Wk-weighted when ``weighted`` (quarter car: "zs_acc"; full car: the corner
      point's acceleration, heave plus pitch and roll with the lever arms of eq. 2.12);
    * "travel": suspension travel ``travel_<wheel>``, m/m;
    * "tyre deflection": ``tyre_deflection_<wheel>``, m/m.
    """
    _check_wheel(system, wheel)
    system, acc = _with_body_acceleration(system, wheel)
    if weighted:
        system = with_weighting(system, acc, "Wk")
        acc = f"{acc}_Wk"
    names = {"body acceleration": acc, "travel": f"travel_{wheel}",
             "tyre deflection": f"tyre_deflection_{wheel}"}
    H = np.abs(frequency_response(system, list(names.values()), f, wheel))
    return {key: H[:, i] for i, key in enumerate(names)}


def invariant_points(params: QuarterCarParameters | None = None) -> dict:
    """Invariant points of the quarter car: the frequencies (Hz) at which a transmissibility
    from road displacement does not depend on the suspension (with tyre damping ct = 0).

    Classical quarter-car theory (Hedrick & Butsuen 1990, "Invariant properties of automotive
    suspensions"; Sharp & Crolla 1987). Adding the two equations of motion (eq. 2.1) removes
    the suspension force: ``ms zs'' + mu zu'' = -kt (zu - zr)`` (ct = 0). Hence

    * body acceleration, at ``f = sqrt(kt/mu) / (2 pi)`` (wheel hop): ``mu zu'' + kt zu = 0``,
      so ``zs''/zr = kt/ms``;
    * suspension travel, at ``f = sqrt(kt/(ms+mu)) / (2 pi)``: ``(zs - zu)/zr = -(ms+mu)/ms``.

    These hold for any passive damper (and spring): no choice of Cs can lower the body
    acceleration at wheel hop or the travel at the rattle-space point, which constrains
    what a passive damper can do. (The derivation uses only that the suspension force acts
    between body and wheel, so they bind an active force of that kind too, e.g. the PID.)

    Returns ``{"body acceleration": (f_Hz, |H|), "travel": (f_Hz, |H|)}``, |H| (unweighted,
    (m/s^2)/m and m/m) evaluated on the passive design ``params`` (Table 2 by default) with
    its own ct; with ct = 0 they equal kt/ms and (ms+mu)/ms.
    """
    p = params if params is not None else QuarterCarParameters.from_table()
    f = np.array([np.sqrt(p.kt / p.mu), np.sqrt(p.kt / (p.ms + p.mu))]) / (2 * np.pi)
    t = transmissibility(quarter_car(p), f, "qc", weighted=False)
    return {"body acceleration": (float(f[0]), float(t["body acceleration"][0, 0])),
            "travel": (float(f[1]), float(t["travel"][0, 1]))}
