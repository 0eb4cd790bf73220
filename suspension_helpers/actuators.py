"""Real actuators and semi-active dampers: control laws that are not a fixed linear feedback.

The study's active designs assume an ideal actuator (``models``: the PID force enters the
state equations, any force, at once, for free). This module simulates what a car can carry:

* a **digital controller**: the control force is computed every controller sample
  ``sample_time`` (a whole multiple of the road's step ``dt``) from the signals measured at
  that instant, and held until the next sample (zero-order hold);
* an **actuator** (:class:`Actuator`) between the controller and the car: force saturation
  ``|F| <= force_limit``, a rate limit ``|dF/dt| <= rate_limit`` (on the command, per sample)
  and a first-order lag of bandwidth ``bandwidth`` Hz (``F' = (F_cmd - F) 2 pi bandwidth``);
* a **semi-active damper** (:class:`SemiActiveDamper`): a coefficient ``c`` in ``[c_min,
  c_max]`` set every sample by skyhook, groundhook or their hybrid (Karnopp et al. 1974; the
  classic blend of Ahmadian), continuous (clipped) or on/off. It can only dissipate.

The car's linear part is discretised exactly as in :mod:`simulation` (zero-order hold of the
held force, the smooth road's velocity as slope-driven states); only the controller is stepped
sample by sample, vectorised over designs (one stacked matrix product per road step).

Signs (``models``): travel ``s = zs - zu``; an actuator force ``F > 0`` pushes body and wheel
apart. The actuator's mechanical power is ``P = F ds/dt`` (positive: the actuator does work on
the car); a damper's force is ``-c ds/dt`` and its power ``-c (ds/dt)^2 <= 0``.

A PID (:class:`PIDController`) integrates the travel digitally (``I_k = sum_(j<k) T_s s_j``),
as a digital controller does; there is no anti-windup, so a saturated actuator winds its
integrator up as it would in the plain PID the paper describes.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from .models import LinearSystem
from .roads import RoadInput
from .simulation import discretise, road_inputs, road_slope_states, single_threaded_blas

# name -> (lowest, highest, unit): the physical range of each actuator setting
ACTUATOR_RANGES = {
    "force_limit": (1.0, 1e6, "N"),
    "bandwidth": (0.1, 1000.0, "Hz"),
    "rate_limit": (1.0, 1e9, "N/s"),
    "sample_time": (1e-4, 0.1, "s"),
}
DAMPER_RANGE = (0.0, 1e6, "N s/m")        # c_min, c_max, c_sky, c_gnd
LAWS = ("skyhook", "groundhook", "hybrid")
DIVERGED = 1e3        # a state beyond 1 km (or km/s): the sampled loop has gone unstable
CHECK_EVERY = 50      # road steps between divergence checks


def _check_number(name: str, value, low: float, high: float, unit: str, *, open_low=False):
    number = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if not (number and math.isfinite(value) and (low < value if open_low else low <= value)
            and value <= high):
        bracket = "(" if open_low else "["
        raise ValueError(f"'{name}' must be a number in {bracket}{low:g}, {high:g}] {unit}; "
                         f"got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Actuator:
    """What stands between a controller and the car. ``None``: the ideal actuator's value (no
    limit, no lag, a controller sample equal to the road step)."""

    force_limit: float | None = None     # N, |F| at most
    bandwidth: float | None = None       # Hz, first-order lag
    rate_limit: float | None = None      # N/s, |dF/dt| of the command at most
    sample_time: float | None = None     # s, the controller's sample

    def __post_init__(self):
        for name, (low, high, unit) in ACTUATOR_RANGES.items():
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _check_number(name, value, low, high, unit))

    def samples_per_control(self, dt: float) -> int:
        """Road steps per controller sample; ValueError if ``sample_time`` is not a whole
        multiple of ``dt``."""
        if self.sample_time is None:
            return 1
        ratio = self.sample_time / dt
        m = round(ratio)
        if m < 1 or abs(ratio - m) > 1e-6 * m:
            raise ValueError(f"'sample_time' ({self.sample_time:g} s) must be a whole multiple "
                             f"of the road's step dt = {dt:g} s (1, 2, 3 ... times it)")
        return m


def _gains(name: str, value, n_corners: int) -> np.ndarray:
    """A gain as an (N, corners) array: a scalar, one per corner, or (N, corners)."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 or (a.ndim == 1 and a.size == n_corners):
        a = np.broadcast_to(a, (1, n_corners))
    elif a.ndim == 1:
        a = a[:, None] * np.ones((1, n_corners))
    if a.ndim != 2 or a.shape[1] != n_corners or a.shape[0] < 1:
        raise ValueError(f"'{name}' must be a scalar, one value per corner ({n_corners}) or an "
                         f"(N, {n_corners}) array; got shape {np.shape(value)}")
    if not np.all(np.isfinite(a)) or np.any(a < 0) or np.any(a > 1e7):
        raise ValueError(f"'{name}' must be finite and in [0, 1e7]; got {value!r}")
    return a


@dataclass
class PIDController:
    """One PID per corner on the suspension travel, ``F = -(kp s + ki I + kd ds/dt)``: the
    paper's law (section 3), sampled. Gains: scalars, one per corner or (N, corners)."""

    kp: object = 0.0
    ki: object = 0.0
    kd: object = 0.0

    def prepare(self, n_corners: int) -> "PIDController":
        return PIDController(*(_gains(k, getattr(self, k), n_corners) for k in ("kp", "ki", "kd")))

    def desired_force(self, m: dict, integral: np.ndarray) -> np.ndarray:
        return -(self.kp * m["travel"] + self.ki * integral + self.kd * m["travel_rate"])


@dataclass
class SemiActiveDamper:
    """A damper whose coefficient ``c`` moves within ``[c_min, c_max]`` each sample.

    The law asks for the force a skyhook damper (``c_sky``, on the body's absolute velocity)
    and a groundhook damper (``c_gnd``, on the wheel's) would give, as a force on the body:
    ``f = -c_sky zs_dot + c_gnd zu_dot`` (``law="skyhook"``: c_gnd unused; ``"groundhook"``:
    c_sky unused; ``"hybrid"``: both, the classic blend). The damper can give it only when
    it dissipates (``f ds/dt < 0``): ``continuous`` (clipped optimal) sets ``c = -f / (ds/dt)``
    clipped to the range, ``on_off`` sets ``c_max``; otherwise ``c = c_min``.

    The car must be built with its damper at ``c_min`` (``cs=c_min``, or ``csf=csr=c_min``):
    that part acts continuously, the part above it is held over each sample.
    """

    c_min: float
    c_max: float
    c_sky: object = 0.0
    c_gnd: object = 0.0
    law: str = "skyhook"
    on_off: bool = False

    def __post_init__(self):
        low, high, unit = DAMPER_RANGE
        self.c_min = _check_number("c_min", self.c_min, low, high, unit)
        self.c_max = _check_number("c_max", self.c_max, low, high, unit)
        if self.c_min > self.c_max:
            raise ValueError(f"'c_min' ({self.c_min:g}) must not exceed 'c_max' "
                             f"({self.c_max:g}) N s/m")
        if self.law not in LAWS:
            raise ValueError(f"'law' must be one of {LAWS}; got {self.law!r}")
        if not isinstance(self.on_off, (bool, np.bool_)):
            raise ValueError(f"'on_off' must be True or False; got {self.on_off!r}")

    def prepare(self, n_corners: int) -> "SemiActiveDamper":
        use_sky, use_gnd = self.law != "groundhook", self.law != "skyhook"
        return SemiActiveDamper(self.c_min, self.c_max,
                                _gains("c_sky", self.c_sky if use_sky else 0.0, n_corners),
                                _gains("c_gnd", self.c_gnd if use_gnd else 0.0, n_corners),
                                self.law, self.on_off)

    def coefficient(self, m: dict) -> np.ndarray:
        """The damper coefficient the law sets from the measured signals, within bounds."""
        f = -self.c_sky * m["body_velocity"] + self.c_gnd * m["wheel_velocity"]
        v = m["travel_rate"]
        dissipative = f * v < 0
        if self.on_off:
            c = np.where(dissipative, self.c_max, self.c_min)
        else:
            wanted = np.divide(-f, v, out=np.zeros_like(v), where=dissipative)
            c = np.clip(wanted, self.c_min, self.c_max)
        return np.where(dissipative, c, self.c_min)


@dataclass
class SampledResult:
    """Signals of a sampled-control simulation, shapes (N, ..., T).

    ``signals`` (N, p, T) of the outputs ``names``; per corner (N, corners, T): ``force`` (the
    actuator's, or the whole damper's ``-c ds/dt``), ``command`` (the force the controller
    holds over the step: after the limits, before the lag; a damper's part above c_min),
    ``travel_rate`` and, for a semi-active damper, ``coefficient``. ``stable`` is False for a design whose sampled loop diverged
    (its signals are zero from the start)."""

    t: np.ndarray
    names: list[str]
    signals: np.ndarray
    force: np.ndarray
    travel_rate: np.ndarray
    command: np.ndarray
    stable: np.ndarray
    coefficient: np.ndarray | None = None
    corners: tuple[str, ...] = field(default_factory=tuple)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise KeyError(f"output {name!r} was not simulated; simulated: {self.names}")
        return self.signals[:, self.names.index(name)]

    @property
    def power(self) -> np.ndarray:
        """Mechanical power of each corner's actuator or damper, ``F ds/dt`` (W), (N, c, T)."""
        return self.force * self.travel_rate


def _position_rows(system: LinearSystem, kind: str) -> np.ndarray:
    """Rows (N, corners, n) over the states of each corner's travel, body point or wheel."""
    rows = []
    for c in system.corners:
        if kind == "travel":
            name = f"travel_{c}"
        elif kind == "body":
            name = "zs" if system.model == "quarter" else f"zs_{c}"
        else:
            name = "zu" if system.model == "quarter" else f"zu_{c}"
        rows.append(system.outputs[name][0])
    return np.stack(rows, axis=1)


def _check_damper_plant(system: LinearSystem, c_min: float):
    names = ["cs"] if system.model == "quarter" else ["csf", "csr"]
    for name in names:
        value = system.designs.get(name)
        if value is None or not np.allclose(value, c_min, rtol=1e-12, atol=1e-9):
            raise ValueError(f"a semi-active damper needs the car built with its damper at "
                             f"c_min = {c_min:g} N s/m ({'='.join(names)}=c_min); got {name} = "
                             f"{np.unique(value) if value is not None else None}")


def simulate_sampled(system: LinearSystem, road: RoadInput, controller,
                     actuator: Actuator | None = None, outputs=None) -> SampledResult:
    """Every design of a passive ``system`` on ``road`` under a sampled ``controller``
    (:class:`PIDController` or :class:`SemiActiveDamper`) through ``actuator``.

    ``system`` holds the car without its controller (``quarter_car(...)``/``full_car(...)``
    without gains, optionally ``with_weighting``); its designs pair with the controller's
    rows (N designs and N rows, or either one). ``outputs``: names of the system's outputs
    to record (default: travel and tyre deflection of each corner and the body's
    acceleration). The car starts at rest on a road at height 0.
    """
    if not isinstance(system, LinearSystem) or system.active:
        raise ValueError("'system' must be a passive LinearSystem (built without PID gains): "
                         "the controller supplies the force")
    if not isinstance(road, RoadInput):
        raise ValueError(f"'road' must be a RoadInput; got {type(road).__name__}")
    actuator = Actuator() if actuator is None else actuator
    if not isinstance(actuator, Actuator):
        raise ValueError(f"'actuator' must be an Actuator; got {type(actuator).__name__}")
    n_c = len(system.corners)
    if isinstance(controller, SemiActiveDamper):
        if (actuator.force_limit, actuator.bandwidth, actuator.rate_limit) != (None, None, None):
            raise ValueError("a semi-active damper takes only the actuator's 'sample_time' (it "
                             "has no force limit, lag or rate limit of its own here)")
        _check_damper_plant(system, controller.c_min)
    elif not isinstance(controller, PIDController):
        raise ValueError(f"'controller' must be a PIDController or a SemiActiveDamper; got "
                         f"{type(controller).__name__}")
    law = controller.prepare(n_c)
    every = actuator.samples_per_control(road.dt)
    if outputs is None:
        acc = "zs_acc" if system.model == "quarter" else "z_acc"
        outputs = ([acc] + [f"travel_{c}" for c in system.corners]
                   + [f"tyre_deflection_{c}" for c in system.corners])
    names = list(outputs)
    if any(n.startswith("force_") or n.endswith("_jerk") for n in names):
        raise ValueError("outputs 'force_*' and '*_jerk' are not recorded on this path: the "
                         "force is SampledResult.force, a jerk is the acceleration's difference")

    # designs: the car's rows and the controller's, either one or N
    sizes = {"the car's designs": system.n_designs,
             "the controller's rows": max(a.shape[0] for a in _law_arrays(law))}
    N = max(sizes.values())
    if set(sizes.values()) - {1, N}:
        raise ValueError(f"{sizes}: give as many of each, or one of either")
    A, B = system.A, system.B
    C, D = system.output_matrices(names)
    # measured signals: positions through C, their rates through C A (B adds nothing to them)
    travel = _position_rows(system, "travel")
    measured = [travel, travel @ A]
    if isinstance(law, SemiActiveDamper):
        measured += [_position_rows(system, k) @ A for k in ("body", "wheel")]
    M = np.concatenate(measured, axis=1)                        # (Ns, q, n)
    U = road_inputs(system, road)
    if road.smooth:
        A, B, C, D, U = road_slope_states(A, B, C, D, system.rate_matrix(names), U, n_c, road.dt)
    Ns, n = A.shape[:2]
    if actuator.bandwidth is not None:       # the actuator's force as states: F' = (F_cmd - F) w
        w = 2 * np.pi * actuator.bandwidth
        lag = np.broadcast_to(w * np.eye(n_c), (Ns, n_c, n_c))
        A = np.block([[A, B[:, :, n_c:]], [np.zeros((Ns, n_c, n)), -lag]])
        B = np.concatenate([np.concatenate([B[:, :, :n_c], np.zeros((Ns, n, n_c))], axis=2),
                            np.concatenate([np.zeros((Ns, n_c, n_c)), lag], axis=2)], axis=1)
        C = np.concatenate([C, D[:, :, n_c:]], axis=2)
        D = np.concatenate([D[:, :, :n_c], np.zeros_like(D[:, :, n_c:])], axis=2)
        n += n_c
    M = np.concatenate([M, np.zeros((Ns, M.shape[1], n - M.shape[2]))], axis=2)
    with single_threaded_blas():
        Ad, Bd = discretise(A, B, road.dt)
    p, q = len(names), M.shape[1]
    # one product a step: [x_k; u_k; F_k] -> [x_(k+1); y_k; measured at k+1]
    step = np.concatenate([np.concatenate([Ad, Bd], axis=2),
                           np.concatenate([C, D], axis=2),
                           np.concatenate([M @ Ad, M @ Bd], axis=2)], axis=1)
    step = np.ascontiguousarray(np.broadcast_to(step, (N,) + step.shape[1:]))
    T = road.t.size
    signals = np.zeros((N, p, T))
    force = np.zeros((N, n_c, T))
    held = np.zeros((N, n_c, T))
    rate = np.zeros((N, n_c, T))
    semi_active = isinstance(law, SemiActiveDamper)
    coefficient = np.zeros((N, n_c, T)) if semi_active else None
    z = np.zeros((N, n + 2 * n_c, 1))
    u0 = n + n_c                                  # the force's place in z
    meas = np.zeros((N, q))                       # at rest: every measured signal 0
    stable = np.ones(N, dtype=bool)
    integral = np.zeros((N, n_c))
    command = np.zeros((N, n_c))
    c = np.full((N, n_c), law.c_min) if semi_active else None
    sample = road.dt * every
    with single_threaded_blas():
        for k in range(T):
            s, s_dot = meas[:, :n_c], meas[:, n_c:2 * n_c]
            if k % every == 0:                   # a controller sample: a new command
                if semi_active:
                    c = law.coefficient({"travel_rate": s_dot, "body_velocity": meas[:, 2 * n_c:3 * n_c],
                                         "wheel_velocity": meas[:, 3 * n_c:]})
                    command = -(c - law.c_min) * s_dot      # the part above c_min, held
                else:
                    new = law.desired_force({"travel": s, "travel_rate": s_dot}, integral)
                    if actuator.force_limit is not None:
                        new = np.clip(new, -actuator.force_limit, actuator.force_limit)
                    if actuator.rate_limit is not None:
                        most = actuator.rate_limit * sample
                        new = command + np.clip(new - command, -most, most)
                    integral = integral + sample * s
                    command = new
            if semi_active:                      # c_min's force, and the held part
                force[:, :, k] = command - law.c_min * s_dot
                coefficient[:, :, k] = c
            elif actuator.bandwidth is not None:
                force[:, :, k] = z[:, n - n_c:n, 0]
            else:
                force[:, :, k] = command
            rate[:, :, k] = s_dot
            held[:, :, k] = command
            z[:, n:u0, 0] = U[k, :n_c]
            z[:, u0:, 0] = command
            out = np.matmul(step, z)[:, :, 0]
            signals[:, :, k] = out[:, n:n + p]
            z[:, :n, 0] = out[:, :n]
            meas = out[:, n + p:]
            if k % CHECK_EVERY == 0:
                bad = ~np.all(np.abs(z[:, :n, 0]) < DIVERGED, axis=1)
                if bad.any():
                    stable &= ~bad
                    z[bad] = 0.0
                    meas[bad] = integral[bad] = command[bad] = 0.0
    for a in (signals, force, held, rate) + ((coefficient,) if semi_active else ()):
        a[~stable] = 0.0
    return SampledResult(road.t, names, signals, force, rate, held, stable, coefficient,
                         tuple(system.corners))


def _law_arrays(law) -> list[np.ndarray]:
    if isinstance(law, SemiActiveDamper):
        return [law.c_sky, law.c_gnd]
    return [law.kp, law.ki, law.kd]
