"""Quarter-car (2 DOF) and full-car (7 DOF) models as linear state-space systems.

Both models are assembled from their suspension corners rather than typed entry by entry
(docs/decisions.md §1). A corner joins a point of the body to one wheel; its suspension travel is
``s = (body point displacement) - (wheel displacement) = d @ q`` with ``q`` the generalised
coordinates. The spring ``ks`` and damper ``cs`` of the corner add ``ks * d d^T`` and
``cs * d d^T`` to the stiffness and damping matrices, and an actuator force ``Fa`` (positive
pushing body and wheel apart) adds the generalised force ``d * Fa``. Each tyre is a spring ``kt``
and damper ``ct`` from its wheel to the road.

State vector, in the paper's order (eq. 2.3 and 2.10): positions and velocities interleaved,
then the road displacement under each wheel (the road velocities are inputs, eq. 2.7), then,
for an active suspension, one integral-of-travel state per corner (the PID's integrator).

Active suspension (paper section 3, docs/decisions.md §4): one PID per corner on the suspension
travel with setpoint 0, ``Fa = -(Kp s + Ki integral(s) dt + Kd ds/dt)``. Since ``s`` and
``ds/dt`` are combinations of states, the closed loop is linear and time-invariant. Passive is
the same model without the actuator (all gains zero, no integral states).

All builders are vectorised over designs: any design variable may be an array of length N, and
the returned :class:`LinearSystem` holds N state-space models stacked along axis 0.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .comfort import weighting_filter
from .parameters import FullCarParameters, QuarterCarParameters, check_type, check_values

QUARTER_CAR_CORNERS = ("qc",)
FULL_CAR_CORNERS = ("fl", "fr", "rl", "rr")


@dataclass
class LinearSystem:
    """N stacked continuous-time models ``x' = A x + B u``, with named outputs ``y = C x + D u``.

    ``outputs`` maps an output name to its (C, D) rows, shapes (N, n) and (N, m), so that
    ``y = C x + D u``; ``rates`` maps the outputs that also depend on the inputs' rate of change
    (the jerks: ``d/dt (C_acc x + D_acc u) = C_acc (A x + B u) + D_acc u'``) to that row, (N, m).
    The inputs are the road velocity under each wheel followed by an external (open-loop)
    actuator force per corner. ``mechanical`` marks the car's own states, whose eigenvalues
    decide stability: all but the road displacements, which only integrate the road velocity
    input, and the states of comfort-weighting filters (:func:`with_weighting`), which only
    read the car's motion.
    """

    model: str
    A: np.ndarray
    B: np.ndarray
    state_names: list[str]
    input_names: list[str]
    outputs: Mapping[str, tuple[np.ndarray, np.ndarray]]
    corners: tuple[str, ...]
    mechanical: np.ndarray
    designs: dict[str, np.ndarray] = field(default_factory=dict)
    active: bool = False
    rates: Mapping[str, np.ndarray] = field(default_factory=dict)
    params: QuarterCarParameters | FullCarParameters | None = None   # the vehicle it was built from

    @property
    def n_designs(self) -> int:
        return self.A.shape[0]

    @property
    def n_states(self) -> int:
        return self.A.shape[1]

    @property
    def road_states(self) -> np.ndarray:
        """Marks the road heights under the wheels (``zr_<corner>``), states that integrate the
        road velocity inputs."""
        return np.array([name.startswith("zr_") for name in self.state_names])

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues that decide stability, shape (N, n_mech); see :func:`stability_eigenvalues`."""
        return stability_eigenvalues(self.A, self.mechanical)

    def stable(self) -> np.ndarray:
        """Per design: the stability rule of the package (:func:`is_stable`)."""
        return is_stable(self.A, self.mechanical)

    def output_matrices(self, names) -> tuple[np.ndarray, np.ndarray]:
        """Stacked (C, D) of the named outputs, shapes (N, p, n) and (N, p, m)."""
        if isinstance(names, str) or not all(isinstance(n, str) for n in names) or not names:
            raise ValueError(f"outputs must be a non-empty list of output names from "
                             f"{list(self.outputs)}; got {names!r}")
        unknown = [n for n in names if n not in self.outputs]
        if unknown:
            raise ValueError(f"unknown output(s) {unknown}; available: {list(self.outputs)}")
        C = np.stack([self.outputs[n][0] for n in names], axis=1)
        D = np.stack([self.outputs[n][1] for n in names], axis=1)
        return C, D

    def rate_matrix(self, names) -> np.ndarray:
        """Stacked coefficients of the inputs' rate of change in the named outputs, (N, p, m)."""
        zero = np.zeros(self.B.shape[::2])
        return np.stack([self.rates.get(n, zero) for n in names], axis=1)

    def subset(self, rows) -> "LinearSystem":
        """The designs ``rows`` (an index array) alone, as a LinearSystem."""
        rows = np.asarray(rows, dtype=int)
        return LinearSystem(
            self.model, self.A[rows], self.B[rows], self.state_names, self.input_names,
            OutputRows({k: (lambda k=k: tuple(a[rows] for a in self.outputs[k]))
                        for k in self.outputs}), self.corners,
            self.mechanical, {k: v[rows] for k, v in self.designs.items()}, self.active,
            {k: v[rows] for k, v in self.rates.items()}, self.params)

    def design(self, i: int) -> "LinearSystem":
        """The i-th design alone, as a LinearSystem with N = 1 (negative i counts from the end)."""
        n = self.n_designs
        if not -n <= i < n:
            raise IndexError(f"design index {i} out of range for {n} design(s)")
        return self.subset([i % n])


class OutputRows(Mapping):
    """Output name -> (C row (N, n), D row (N, m)); each pair is built on first use."""

    def __init__(self, builders: dict):
        self._builders = builders
        self._built: dict = {}

    def __getitem__(self, name):
        if name not in self._built:
            self._built[name] = self._builders[name]()
        return self._built[name]

    def __iter__(self):
        return iter(self._builders)

    def __len__(self):
        return len(self._builders)


def with_weighting(system: LinearSystem, output: str, kind: str = "Wk") -> LinearSystem:
    """The system with an ISO 2631-1 frequency weighting (``comfort.weighting_filter``)
    appended to one of its acceleration outputs: the filter's states ``xf' = Af xf + Bf a``,
    driven by ``a = C x + D u``, and the weighted output ``f"{output}_{kind}"`` =
    ``Cf xf + Df a``. The weighted signal is then simulated as exactly as the car itself."""
    if output not in system.outputs:
        raise ValueError(f"unknown output {output!r}; available: {list(system.outputs)}")
    Af, Bf, Cf, Df = weighting_filter(kind)
    Ca, Da = system.outputs[output]
    N, n, m = system.B.shape
    nf = Af.shape[0]
    A = np.zeros((N, n + nf, n + nf))
    A[:, :n, :n] = system.A
    A[:, n:, :n] = Bf[None] * Ca[:, None, :]                # Bf (nf, 1) times a's row
    A[:, n:, n:] = Af
    B = np.concatenate([system.B, Bf[None] * Da[:, None, :]], axis=1)
    padding = np.zeros((N, nf))
    builders = {name: (lambda name=name: (np.hstack([system.outputs[name][0], padding]),
                                          system.outputs[name][1]))
                for name in system.outputs}
    builders[f"{output}_{kind}"] = lambda: (np.hstack([Df[0, 0] * Ca, np.broadcast_to(Cf, (N, nf))]),
                                            Df[0, 0] * Da)
    return LinearSystem(system.model, A, B,
                        system.state_names + [f"{output}_{kind}_filter_{i}" for i in range(nf)],
                        system.input_names, OutputRows(builders), system.corners,
                        np.concatenate([system.mechanical, np.zeros(nf, dtype=bool)]),
                        system.designs, system.active, system.rates, system.params)


def stability_eigenvalues(A: np.ndarray, mechanical: np.ndarray) -> np.ndarray:
    """Eigenvalues of stacked closed loops A (N, n, n) that decide stability, (N, n_mech).

    The road displacements (``mechanical`` False) are left out: they only integrate the bounded
    road velocity input. So is an integral state that feeds nothing back (its PID's Ki = 0):
    its exact zero eigenvalue belongs to a read-out integrator, not to the car's motion.
    """
    idx = np.flatnonzero(mechanical)
    A = A[:, idx[:, None], idx[None, :]].copy()
    n_idx, j_idx = np.nonzero(np.all(A == 0, axis=1))       # state j's column is all zero
    A[n_idx, j_idx, j_idx] = -1.0                           # block-triangular: others unchanged
    return np.linalg.eigvals(A)


MIN_DECAY_RATE = 1e-6    # 1/s: slowest decay that counts as stable (time constant 11.6 days)


def is_stable(A: np.ndarray, mechanical: np.ndarray) -> np.ndarray:
    """The one stability rule, used by the models, the objectives, the simulation and the
    notebooks: every eigenvalue that decides stability (:func:`stability_eigenvalues`) has
    real part below ``-MIN_DECAY_RATE``.

    The floor separates a slow but real decay from one that is zero within rounding: the
    slowest mode inside Table 1's bounds, an integral gain of 1 against 230,000 N/m of
    stiffness, decays at about 4e-6 /s, while the eigenvalues' rounding error is below 1e-10 /s
    for every design within the parameter ranges (``parameters.RANGES``).
    """
    eig = stability_eigenvalues(A, mechanical)
    return np.all(np.isfinite(eig), axis=1) & (eig.real.max(axis=1) < -MIN_DECAY_RATE)


# A stable design can still be one a reader cannot use: a mode that rings long after the road
# has ended, or a slow creep that the horizon never sees (docs/decisions.md §1, §6). These are
# the study's thresholds for "near the stability boundary": every oscillating mode of the car
# must have a damping ratio of at least MIN_DAMPING_RATIO (Table 2's passive quarter car has
# 0.106 on its body mode, its wheel hop 0.14) and every mode a decay rate of at least
# MIN_MODE_DECAY_RATE (a time constant of at most 100 s, ten default horizons; a PID integral
# mode decays at about Ki / (Ks + Kp), so this asks Ki >= 0.01 (Ks + Kp), about 350 N/(m s) on
# Table 2's springs). The physical variant of every objective holds its designs to them
# (objectives.MODE_CONSTRAINTS); the reports flag every design that misses them.
MIN_DAMPING_RATIO = 0.1
MIN_MODE_DECAY_RATE = 0.01    # 1/s


def car_eigenvalues(system: "LinearSystem") -> np.ndarray:
    """The eigenvalues of the car's own modes, (N, n_mech), NaN-padded: the ``mechanical``
    states without the read-out integrators of zero Ki gains (which only integrate the travel),
    so every entry belongs to a motion of the car or of a PID integral that acts on it."""
    idx = np.flatnonzero(system.mechanical)
    A = system.A[:, idx[:, None], idx[None, :]]
    read_out = np.all(A == 0, axis=1)                        # state j's column is all zero
    lam = np.full(A.shape[:2], np.nan, dtype=complex)
    for pattern in np.unique(read_out, axis=0):
        rows = np.flatnonzero(np.all(read_out == pattern, axis=1))
        keep = np.flatnonzero(~pattern)
        lam[rows, :keep.size] = np.linalg.eigvals(A[rows][:, keep[:, None], keep[None, :]])
    return lam


def mode_margins(system: "LinearSystem") -> dict:
    """Per design: ``decay_rate`` (1/s), the slowest decay ``-Re(lambda)`` of any of the car's
    modes (:func:`car_eigenvalues`); ``damping_ratio``, the smallest ``-Re(lambda)/|lambda|``
    of its oscillating modes (1 when none oscillates); ``near_boundary``, True when either is
    below its threshold (:data:`MIN_MODE_DECAY_RATE`, :data:`MIN_DAMPING_RATIO`) or the design
    fails the stability rule; and ``frequency`` (Hz) of the least damped oscillating mode
    (nan when none oscillates)."""
    lam = car_eigenvalues(system)
    valid = ~np.isnan(lam)
    decay = np.where(valid, -lam.real, np.inf)
    oscillating = valid & (lam.imag > 1e-9 * np.abs(lam))
    zeta = np.where(oscillating, -lam.real / np.where(valid, np.abs(lam), 1.0), np.inf)
    least = np.argmin(zeta, axis=1)
    rows = np.arange(lam.shape[0])
    damping = np.minimum(zeta.min(axis=1), 1.0)
    frequency = np.where(oscillating[rows, least], np.abs(lam[rows, least].imag) / (2 * np.pi),
                         np.nan)
    slowest = decay.min(axis=1)
    # a design that fails the stability rule has a mode decaying at most at MIN_DECAY_RATE,
    # far below MIN_MODE_DECAY_RATE, so it is near the boundary by its decay rate already
    # (no second eigenvalue solve for system.stable())
    near = (slowest < MIN_MODE_DECAY_RATE) | (damping < MIN_DAMPING_RATIO)
    return {"decay_rate": slowest, "damping_ratio": damping, "near_boundary": near,
            "frequency": frequency}


def _as_design_array(name: str, value, corners: int = 0):
    """Broadcast a design variable to shape (N,) or (N, corners); check it against its range."""
    if isinstance(value, (bool, np.bool_)) or np.asarray(value).dtype.kind not in "iuf":
        raise ValueError(f"'{name}' must be a number or an array of numbers; got {value!r}")
    arr = np.asarray(value, dtype=float)
    if corners:
        if arr.ndim == 0:
            arr = np.full((1, corners), float(arr))
        elif arr.ndim == 1:
            if arr.shape[0] != corners:
                raise ValueError(
                    f"'{name}' must hold one value per corner ({corners}) or an (N, {corners})"
                    f" array; got shape {arr.shape}")
            arr = arr[None, :]
        elif arr.ndim != 2 or arr.shape[1] != corners:
            raise ValueError(f"'{name}' must have shape (N, {corners}); got {arr.shape}")
    else:
        if arr.ndim > 1:
            raise ValueError(f"'{name}' must be a scalar or a 1-D array of designs; "
                             f"got shape {arr.shape}")
        arr = np.atleast_1d(arr)
    check_values(name, arr)
    return arr


def _broadcast_designs(arrays: dict[str, np.ndarray]) -> tuple[int, dict[str, np.ndarray]]:
    sizes = {k: v.shape[0] for k, v in arrays.items()}
    n = max(sizes.values())
    for k, size in sizes.items():
        if size not in (1, n):
            raise ValueError(f"design arrays disagree on the number of designs: {sizes}")
    return n, {k: np.broadcast_to(v, (n,) + v.shape[1:]).copy() for k, v in arrays.items()}


def _assemble(model, mass, geometry_d, wheel_index, ks, cs, kt, ct, kp, ki, kd,
              dof_names, corners, active, designs, extra_outputs, params):
    """Common state-space assembly for both models.

    mass: (n_q,) diagonal mass matrix; geometry_d: (n_c, n_q) travel rows d_i;
    wheel_index: (n_c,) index of each corner's wheel in q; ks, cs, kp, ki, kd: (N, n_c).
    """
    N, n_c = ks.shape
    n_q = mass.size
    D = geometry_d                                           # (n_c, n_q)
    dd = np.einsum("ci,cj->cij", D, D)                       # (n_c, n_q, n_q)
    K = np.einsum("nc,cij->nij", ks, dd)
    C = np.einsum("nc,cij->nij", cs, dd)
    tyre = np.zeros((n_c, n_q))
    tyre[np.arange(n_c), wheel_index] = 1.0
    K = K + kt * (tyre.T @ tyre)
    C = C + ct * (tyre.T @ tyre)
    # PID on travel: Fa = -(kp s + ki int(s) + kd s'), generalised force D^T Fa
    K_cl = K + np.einsum("nc,cij->nij", kp, dd)
    C_cl = C + np.einsum("nc,cij->nij", kd, dd)
    minv = 1.0 / mass

    n_i = n_c if active else 0
    n = 2 * n_q + n_c + n_i
    pos = np.arange(n_q) * 2                                 # interleaved positions
    vel = pos + 1
    road = 2 * n_q + np.arange(n_c)
    integ = 2 * n_q + n_c + np.arange(n_i)
    A = np.zeros((N, n, n))
    A[:, pos, vel] = 1.0
    A[:, vel[:, None], pos[None, :]] = -minv[None, :, None] * K_cl
    A[:, vel[:, None], vel[None, :]] = -minv[None, :, None] * C_cl
    A[:, vel[wheel_index], road] = minv[wheel_index] * kt      # tyre spring to the road
    if active:
        # generalised force of -ki * int(s): -D^T diag(ki)
        A[:, vel[:, None], integ[None, :]] = -minv[None, :, None] * np.einsum(
            "ci,nc->nic", D, ki)
        A[:, integ[:, None], pos[None, :]] = D[None, :, :]    # d/dt int(s) = s
    m = 2 * n_c
    B = np.zeros((N, n, m))
    B[:, vel[wheel_index], np.arange(n_c)] = minv[wheel_index] * ct   # tyre damper, road velocity
    B[:, road, np.arange(n_c)] = 1.0                                  # road state integrates it
    B[:, vel[:, None], n_c + np.arange(n_c)[None, :]] = minv[:, None] * D.T  # external force

    state_names = []
    for name in dof_names:
        state_names += [name, name + "_dot"]
    state_names += [f"zr_{c}" for c in corners]
    state_names += [f"int_travel_{c}" for c in corners][:n_i]
    input_names = [f"zr_dot_{c}" for c in corners] + [f"f_ext_{c}" for c in corners]
    mechanical = np.ones(n, dtype=bool)
    mechanical[road] = False

    def unit(j):
        row = np.zeros((N, n))
        row[:, j] = 1.0
        return row

    zero_d = np.zeros((N, m))
    builders = {}
    for j, s in enumerate(state_names):
        builders[s] = lambda j=j: (unit(j), zero_d)
    # accelerations straight from the state equations: rows of A and B
    for k, name in enumerate(dof_names):
        builders[name + "_acc"] = lambda k=k: (A[:, vel[k], :].copy(), B[:, vel[k], :].copy())
    rates = {}
    for k, name in enumerate(dof_names):
        # jerk = d/dt (C_acc x + D_acc u) = C_acc (A x + B u) + D_acc u'
        builders[name + "_jerk"] = lambda k=k: (np.einsum("ni,nij->nj", A[:, vel[k], :], A),
                                                np.einsum("ni,nij->nj", A[:, vel[k], :], B))
        rates[name + "_jerk"] = B[:, vel[k], :]

    def travel(ci):
        row = np.zeros((N, n))
        row[:, pos] = D[ci]
        return row, zero_d

    def tyre_deflection(ci):
        return unit(pos[wheel_index[ci]]) - unit(road[ci]), zero_d

    def force(ci):
        travel_rate = np.zeros((N, n))
        travel_rate[:, vel] = D[ci]
        row = -(kp[:, ci, None] * travel(ci)[0] + kd[:, ci, None] * travel_rate)
        if active:
            row = row - ki[:, ci, None] * unit(integ[ci])
        d_force = zero_d.copy()
        d_force[:, n_c + ci] = 1.0                           # external force adds directly
        return row, d_force

    for ci, c in enumerate(corners):
        builders[f"travel_{c}"] = lambda ci=ci: travel(ci)
        builders[f"tyre_deflection_{c}"] = lambda ci=ci: tyre_deflection(ci)
        builders[f"force_{c}"] = lambda ci=ci: force(ci)

    def body_point(row_q):
        c_row = np.zeros((N, n))
        c_row[:, pos] = row_q
        return c_row, zero_d

    for name, (row_q, _) in extra_outputs.items():
        builders[name] = lambda row_q=row_q: body_point(row_q)
    outputs = OutputRows(builders)

    return LinearSystem(model, A, B, state_names, input_names, outputs, tuple(corners),
                        mechanical, designs, active, rates, params)


def quarter_car(params: QuarterCarParameters | None = None, *, ks=None, cs=None,
                kp=None, ki=None, kd=None) -> LinearSystem:
    """Quarter car, eq. (2.1)-(2.8); states [zs, zs_dot, zu, zu_dot, zr_qc (, int_travel_qc)].

    ``ks``, ``cs`` override Table 2 and may be arrays of N designs; ``kp``, ``ki``, ``kd`` are
    the PID gains (scalars or arrays of N). Giving any gain makes the suspension active (with
    the integral state); giving none gives the passive model.
    """
    p = (QuarterCarParameters.from_table() if params is None
         else check_type("params", params, QuarterCarParameters, "a QuarterCarParameters"))
    active = any(g is not None for g in (kp, ki, kd))
    arrays = {
        "ks": _as_design_array("ks", p.ks if ks is None else ks),
        "cs": _as_design_array("cs", p.cs if cs is None else cs),
    }
    if active:
        for name, g in (("kp", kp), ("ki", ki), ("kd", kd)):
            arrays[name] = _as_design_array(name, 0.0 if g is None else g)
    n, arrays = _broadcast_designs(arrays)
    zeros = np.zeros((n, 1))
    gains = {g: arrays[g][:, None] if active else zeros for g in ("kp", "ki", "kd")}
    mass = np.array([p.ms, p.mu])
    D = np.array([[1.0, -1.0]])                              # s = zs - zu
    return _assemble(
        "quarter", mass, D, np.array([1]), arrays["ks"][:, None], arrays["cs"][:, None],
        p.kt, p.ct, gains["kp"], gains["ki"], gains["kd"], ["zs", "zu"], QUARTER_CAR_CORNERS,
        active, arrays, {}, p)


def full_car_geometry(p: FullCarParameters) -> np.ndarray:
    """Travel rows d_i (eq. 2.12) over q = [z, theta, phi, zu_fl, zu_fr, zu_rl, zu_rr].

    Body corner displacements: fl = z - a theta + (w/2) phi, fr = z - a theta - (w/2) phi,
    rl = z + b theta + (w/2) phi, rr = z + b theta - (w/2) phi.
    """
    a, b, h = p.a, p.b, p.w / 2
    body = np.array([[1, -a, h], [1, -a, -h], [1, b, h], [1, b, -h]], dtype=float)
    return np.hstack([body, -np.eye(4)])


def full_car(params: FullCarParameters | None = None, *, ksf=None, ksr=None, csf=None,
             csr=None, kp=None, ki=None, kd=None) -> LinearSystem:
    """Full car, 7 DOF, eq. (2.9)-(2.12), built from the corner geometry.

    States [z, z_dot, theta, theta_dot, phi, phi_dot, zu_fl, zu_fl_dot, ..., zu_rr_dot,
    zr_fl, zr_fr, zr_rl, zr_rr (, int_travel_fl ... int_travel_rr)]. Springs and dampers may be
    arrays of N designs. Gains are per corner (fl, fr, rl, rr): a scalar (same at each corner),
    a length-4 sequence, or an (N, 4) array. Giving any gain makes the suspension active.
    """
    p = (FullCarParameters.from_table() if params is None
         else check_type("params", params, FullCarParameters, "a FullCarParameters"))
    active = any(g is not None for g in (kp, ki, kd))
    arrays = {
        "ksf": _as_design_array("ksf", p.ksf if ksf is None else ksf),
        "ksr": _as_design_array("ksr", p.ksr if ksr is None else ksr),
        "csf": _as_design_array("csf", p.csf if csf is None else csf),
        "csr": _as_design_array("csr", p.csr if csr is None else csr),
    }
    if active:
        for name, g in (("kp", kp), ("ki", ki), ("kd", kd)):
            arrays[name] = _as_design_array(name, 0.0 if g is None else g, corners=4)
    n, arrays = _broadcast_designs(arrays)
    ks = np.stack([arrays["ksf"], arrays["ksf"], arrays["ksr"], arrays["ksr"]], axis=1)
    cs = np.stack([arrays["csf"], arrays["csf"], arrays["csr"], arrays["csr"]], axis=1)
    zeros = np.zeros((n, 4))
    gains = {g: arrays[g] if active else zeros for g in ("kp", "ki", "kd")}
    mass = np.array([p.ms, p.iyy, p.ixx, p.mu, p.mu, p.mu, p.mu])
    D = full_car_geometry(p)
    body = D[:, :3]
    extra = {f"zs_{c}": (np.hstack([body[i], np.zeros(4)]), None)
             for i, c in enumerate(FULL_CAR_CORNERS)}
    return _assemble(
        "full", mass, D, np.arange(3, 7), ks, cs, p.kt, p.ct, gains["kp"], gains["ki"],
        gains["kd"], ["z", "theta", "phi", "zu_fl", "zu_fr", "zu_rl", "zu_rr"],
        FULL_CAR_CORNERS, active, arrays, extra, p)
