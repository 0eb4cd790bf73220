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
  c_max]`` set every sample by skyhook, groundhook (Karnopp et al. 1974) or their combination
  (the two desired forces summed, then realised where the damper can: not Ahmadian's hybrid,
  which gates each part on its own), continuous (clipped) or on/off. It can only dissipate.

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

import dataclasses
import math
import numbers
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .ga import GAOptions, ga
from .models import FULL_CAR_CORNERS, LinearSystem, OutputRows, full_car, quarter_car, with_weighting
from .objectives import LIMITS, Evaluation, combine_constraints
from .parameters import float_array
from .ride_response import stationary_variances
from .roads import RoadInput
from .simulation import discretise, road_inputs, road_slope_states, single_threaded_blas

# name -> (lowest, highest, unit): the physical range of each actuator setting
ACTUATOR_RANGES = {
    "force_limit": (1.0, 1e6, "N"),
    "bandwidth": (0.1, 1000.0, "Hz"),
    "rate_limit": (1.0, 1e9, "N/s"),
    "sample_time": (1e-4, 0.1, "s"),
}
DAMPER_RANGE = (0.0, 1e6, "N s/m")        # c_min, c_max
GAIN_MAX = 1e7        # PID gains (N/m, N/(m s), N s/m) and c_sky, c_gnd (N s/m), at most
LAWS = ("skyhook", "groundhook", "hybrid")
DIVERGED = 1e3        # a car state beyond 1 km (or km/s): the sampled loop has gone unstable
CHECK_EVERY = 50      # road steps between divergence checks


def _check_number(name: str, value, low: float, high: float, unit: str):
    number = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if not (number and math.isfinite(value) and low <= value <= high):
        raise ValueError(f"'{name}' must be a number in [{low:g}, {high:g}] {unit}; got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Actuator:
    """What stands between a controller and the car. Each setting is None (the ideal
    actuator's: no limit, no lag, a controller sample equal to the road step), one number, or
    one number per design (a sweep of settings runs as one vectorised population)."""

    force_limit: object = None     # N, |F| at most
    bandwidth: object = None       # Hz, first-order lag
    rate_limit: object = None      # N/s, |dF/dt| of the command at most
    sample_time: object = None     # s, the controller's sample

    def __post_init__(self):
        for name, (low, high, unit) in ACTUATOR_RANGES.items():
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, (list, tuple, np.ndarray)):
                values = np.asarray(value, dtype=object)
                most = 2 if name == "force_limit" else 1     # a force limit may differ by corner
                if not 1 <= values.ndim <= most or values.size == 0:
                    raise ValueError(f"'{name}' must be a number or a list of numbers (one per "
                                     f"design{'; or one row per design of one per corner' if most == 2 else ''})"
                                     f"; got shape {np.shape(value)}")
                checked = np.array([_check_number(name, v, low, high, unit)
                                    for v in values.ravel()]).reshape(values.shape)
            else:
                checked = np.array([_check_number(name, value, low, high, unit)])
            object.__setattr__(self, name, checked)

    def rows(self) -> int:
        """How many designs the settings give values for (1 when every one is shared)."""
        given = {k: len(getattr(self, k)) for k in ACTUATOR_RANGES if getattr(self, k) is not None}
        sizes = set(given.values())
        if len(sizes - {1}) > 1:
            raise ValueError(f"the actuator's settings give different numbers of rows: {given}")
        return max(sizes, default=1)

    def samples_per_control(self, dt: float) -> np.ndarray:
        """Road steps per controller sample, one per row; ValueError if a ``sample_time`` is
        not a whole multiple of ``dt``."""
        if self.sample_time is None:
            return np.ones(1, dtype=int)
        ratio = self.sample_time / dt
        m = np.round(ratio).astype(int)
        bad = (m < 1) | (np.abs(ratio - m) > 1e-6 * np.maximum(m, 1))
        if bad.any():
            raise ValueError(f"'sample_time' ({self.sample_time[bad][0]:g} s) must be a whole "
                             f"multiple of the road's step dt = {dt:g} s (1, 2, 3 ... times it)")
        return m


def _gains(name: str, value, n_corners: int) -> np.ndarray:
    """A gain as an (N, corners) array: a scalar, one per corner, or (N, corners)."""
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, (list, tuple, np.ndarray))
                                                and np.asarray(value).dtype == bool):
        raise ValueError(f"'{name}' must be numbers, not True/False; got {value!r}")
    a = float_array(name, value)
    if a.ndim == 0 or (a.ndim == 1 and a.size == n_corners):
        a = np.broadcast_to(a, (1, n_corners))
    elif a.ndim == 1:
        a = a[:, None] * np.ones((1, n_corners))
    if a.ndim != 2 or a.shape[1] != n_corners or a.shape[0] < 1:
        raise ValueError(f"'{name}' must be a scalar, one value per corner ({n_corners}) or an "
                         f"(N, {n_corners}) array; got shape {np.shape(value)}")
    if not np.all(np.isfinite(a)) or np.any(a < 0) or np.any(a > GAIN_MAX):
        bad = a[~(np.isfinite(a) & (a >= 0) & (a <= GAIN_MAX))]
        raise ValueError(f"'{name}' must be finite and in [0, {GAIN_MAX:g}]; got {bad[:3].tolist()}")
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
    c_sky unused; ``"hybrid"``: both, summed before the damper realises them; Ahmadian's hybrid
    gates each part on its own sign condition instead, which is not implemented). The damper can give it only when
    it dissipates (``f ds/dt < 0``): ``continuous`` (clipped optimal) sets ``c = -f / (ds/dt)``
    clipped to the range, ``on_off`` sets ``c_max``; otherwise ``c = c_min``.

    The car must be built with its damper at ``c_min`` (``cs=c_min``, or ``csf=csr=c_min``):
    that part acts continuously. The coefficient is held between controller samples (a valve
    setting) and the part of the force above ``c_min``, ``-(c - c_min) ds/dt``, is taken from
    the travel rate of every simulation step and held over that step, so the damper
    dissipates at every step whatever its controller's rate.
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
        flags = np.asarray(self.on_off, dtype=object)
        if flags.ndim > 2 or not all(isinstance(f, (bool, np.bool_)) for f in flags.ravel()):
            raise ValueError(f"'on_off' must be True or False, or one of them per design; "
                             f"got {self.on_off!r}")

    def prepare(self, n_corners: int) -> "SemiActiveDamper":
        use_sky, use_gnd = self.law != "groundhook", self.law != "skyhook"
        return SemiActiveDamper(self.c_min, self.c_max,
                                _gains("c_sky", self.c_sky if use_sky else 0.0, n_corners),
                                _gains("c_gnd", self.c_gnd if use_gnd else 0.0, n_corners),
                                self.law, np.atleast_1d(np.asarray(self.on_off, dtype=bool))[:, None])

    def coefficient(self, m: dict) -> np.ndarray:
        """The damper coefficient the law sets from the measured signals, within bounds."""
        f = -self.c_sky * m["body_velocity"] + self.c_gnd * m["wheel_velocity"]
        v = m["travel_rate"]
        dissipative = f * v < 0
        wanted = np.divide(-f, v, out=np.zeros_like(v), where=dissipative)
        c = np.where(self.on_off, self.c_max, np.clip(wanted, self.c_min, self.c_max))
        return np.where(dissipative, c, self.c_min)


@dataclass
class SampledResult:
    """Signals of a sampled-control simulation, shapes (N, ..., T).

    ``signals`` (N, p, T) of the outputs ``names``; per corner (N, corners, T): ``force`` (the
    actuator's, or the whole semi-active damper's ``-c ds/dt``; a passive car's own dampers
    are not counted), ``command`` (the force held over the step: after the limits, before the
    lag; a damper's part above c_min),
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
        if any(getattr(actuator, k) is not None for k in ("force_limit", "bandwidth", "rate_limit")):
            raise ValueError("a semi-active damper takes only the actuator's 'sample_time' (it "
                             "has no force limit, lag or rate limit of its own here)")
        _check_damper_plant(system, controller.c_min)
    elif not isinstance(controller, PIDController):
        raise ValueError(f"'controller' must be a PIDController or a SemiActiveDamper; got "
                         f"{type(controller).__name__}")
    law = controller.prepare(n_c)
    every = actuator.samples_per_control(road.dt)
    limit = actuator.force_limit
    if limit is not None:
        if limit.ndim == 2 and limit.shape[1] != n_c:
            raise ValueError(f"'force_limit' rows must give one limit per corner ({n_c}); got "
                             f"{limit.shape[1]}")
        limit = limit[:, None] if limit.ndim == 1 else limit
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
             "the controller's rows": max(a.shape[0] for a in _law_arrays(law)),
             "the actuator's rows": actuator.rows()}
    N = max(sizes.values())
    if set(sizes.values()) - {1, N}:
        raise ValueError(f"'system' and 'controller' (and 'actuator') must give the same number "
                         f"of designs, or one: {sizes}")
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
        if actuator.bandwidth.size > 1:      # one car per bandwidth
            A, B, C, D = (np.broadcast_to(a, (N,) + a.shape[1:]) for a in (A, B, C, D))
            M = np.broadcast_to(M, (N,) + M.shape[1:])
            Ns = N
        w = 2 * np.pi * actuator.bandwidth[:, None, None]
        lag = np.broadcast_to(w * np.eye(n_c)[None], (Ns, n_c, n_c))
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
    every = np.broadcast_to(every, (N,))
    sample = (road.dt * every)[:, None]
    most = None if actuator.rate_limit is None else actuator.rate_limit[:, None] * sample
    with single_threaded_blas():
        for k in range(T):
            s, s_dot = meas[:, :n_c], meas[:, n_c:2 * n_c]
            due = (k % every == 0)[:, None]      # a controller sample: a new command
            if semi_active:
                if due.any():                         # between samples nothing changes c
                    c = np.where(due, law.coefficient({"travel_rate": s_dot,
                                                       "body_velocity": meas[:, 2 * n_c:3 * n_c],
                                                       "wheel_velocity": meas[:, 3 * n_c:]}), c)
                command = -(c - law.c_min) * s_dot    # the coefficient is held, not the force
            elif due.any():                           # between samples the command is held
                new = law.desired_force({"travel": s, "travel_rate": s_dot}, integral)
                if limit is not None:
                    new = np.clip(new, -limit, limit)
                if most is not None:
                    new = command + np.clip(new - command, -most, most)
                integral = np.where(due, integral + sample * s, integral)
                command = np.where(due, new, command)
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
            if k % CHECK_EVERY == 0:        # the car's own states (not the lag's force, in N)
                bad = ~np.all(np.abs(z[:, :system.n_states, 0]) < DIVERGED, axis=1)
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
        return [law.c_sky, law.c_gnd, law.on_off]
    return [law.kp, law.ki, law.kd]


# ---------------------------------------------------------------------------------------------
# the study's designs on a real actuator (notebook 12)

def design_population(designs, model: str, params):
    """The passive cars and PID controllers of a list of designs (dicts of the objectives'
    variables: ``ks, cs, kp, ki, kd``, or ``ksf .. csr, kp_fl .. kd_rr``; a variable left out
    takes Table 2's value, or 0 for a gain), stacked: (LinearSystem of N, PIDController)."""
    designs = list(designs)
    if model == "quarter":
        car = quarter_car(params, ks=[d.get("ks", params.ks) for d in designs],
                          cs=[d.get("cs", params.cs) for d in designs])
        gains = {g: np.array([[d.get(g, 0.0)] for d in designs]) for g in ("kp", "ki", "kd")}
    else:
        car = full_car(params, **{k: [d.get(k, getattr(params, k)) for d in designs]
                                  for k in ("ksf", "ksr", "csf", "csr")})
        gains = {g: np.array([[d.get(f"{g}_{c}", 0.0) for c in FULL_CAR_CORNERS] for d in designs])
                 for g in ("kp", "ki", "kd")}
    return car, PIDController(**gains)


def _body(model: str) -> str:
    return "zs" if model == "quarter" else "z"


def ride_outputs(system: LinearSystem) -> tuple[LinearSystem, list[str]]:
    """The car with the ISO 2631-1 Wk filter on its body acceleration, and the outputs the
    measures need: the weighted and plain acceleration, each corner's travel and tyre
    deflection."""
    acc = f"{_body(system.model)}_acc"
    names = ([f"{acc}_Wk", acc] + [f"travel_{c}" for c in system.corners]
             + [f"tyre_deflection_{c}" for c in system.corners])
    return with_weighting(system, acc, "Wk"), names


def ride_measures(result: SampledResult, model: str) -> "pandas.DataFrame":
    """One row per design of a sampled run of :func:`ride_outputs`' outputs: comfort (a_w, the
    RMS of the Wk-weighted body acceleration over the run), the peaks the study's constraints
    limit (worst corner), the jerk as the difference of the sampled acceleration, and the
    power: peak and RMS of the total ``sum_c F_c ds_c/dt``, the mean power the actuators draw
    (``mean(max(P_c, 0))`` summed over corners: no regeneration) and the mean the car's
    actuators or dampers dissipate (``-mean(P)``). Diverged designs get NaN and
    ``stable`` False."""
    acc = f"{_body(model)}_acc"
    corners = result.corners
    dt = float(result.t[1] - result.t[0])
    total = result.power.sum(axis=1)
    columns = {
        "a_w [m/s²]": np.sqrt(np.mean(result[f"{acc}_Wk"] ** 2, axis=1)),
        "peak acceleration [m/s²]": np.abs(result[acc]).max(axis=1),
        "peak jerk [m/s³]": np.abs(np.diff(result[acc], axis=1)).max(axis=1) / dt,
        "peak travel [m]": np.max([np.abs(result[f"travel_{c}"]).max(axis=1) for c in corners], axis=0),
        "peak tyre deflection [m]": np.max([np.abs(result[f"tyre_deflection_{c}"]).max(axis=1)
                                            for c in corners], axis=0),
        "peak force [N]": np.abs(result.force).max(axis=(1, 2)),
        "peak power [W]": np.abs(total).max(axis=1),
        "RMS power [W]": np.sqrt(np.mean(total ** 2, axis=1)),
        "mean power drawn [W]": np.maximum(result.power, 0.0).mean(axis=2).sum(axis=1),
        "mean power dissipated [W]": -total.mean(axis=1),
    }
    table = pd.DataFrame({k: np.where(result.stable, v, np.nan) for k, v in columns.items()})
    table["stable"] = result.stable
    return table


def energy_per_100km(mean_power, speed: float):
    """kWh per 100 km from a mean power (W) held at ``speed`` (m/s): ``P (1e5 / v) / 3.6e6``."""
    return np.asarray(mean_power) * (1e5 / speed) / 3.6e6


def run_designs(designs: dict, model: str, params, road: RoadInput, actuator=None) -> "pandas.DataFrame":
    """:func:`ride_measures` of named PID designs (``{label: design}``, a passive one has no
    gains) on ``road`` through one ``actuator`` (None: the ideal one, sampled every step)."""
    car, pid = design_population(designs.values(), model, params)
    weighted, names = ride_outputs(car)
    table = ride_measures(simulate_sampled(weighted, road, pid, actuator, names), model)
    table.index = list(designs)
    return table


SWEEPS = {"force_limit": "force limit [N]", "bandwidth": "bandwidth [Hz]",
          "controller_rate": "controller rate [Hz]"}


def actuator_sweep(designs: dict, model: str, params, road: RoadInput, setting: str,
                   values) -> "pandas.DataFrame":
    """Every named design under every value of one actuator setting (``force_limit`` N,
    ``bandwidth`` Hz, or ``controller_rate`` Hz: a sample time of 1/rate), as one vectorised
    population; the other settings ideal. Rows: design, the setting, :func:`ride_measures`."""
    if setting not in SWEEPS:
        raise ValueError(f"'setting' must be one of {tuple(SWEEPS)}; got {setting!r}")
    values = [float(v) for v in values]
    labels = [label for label in designs for _ in values]
    tiled = [v for _ in designs for v in values]
    actuator = (Actuator(sample_time=[1.0 / v for v in tiled]) if setting == "controller_rate"
                else Actuator(**{setting: tiled}))
    car, pid = design_population([designs[label] for label in labels], model, params)
    weighted, names = ride_outputs(car)
    table = ride_measures(simulate_sampled(weighted, road, pid, actuator, names), model)
    table.insert(0, SWEEPS[setting], tiled)
    table.insert(0, "design", labels)
    return table


def semi_active_car(model: str, params, c_min: float, springs: dict | None = None) -> LinearSystem:
    """The car with its dampers at ``c_min`` (the semi-active damper's floor) on ``springs``
    (``{"ks": ...}`` or ``{"ksf": ..., "ksr": ...}``; Table 2's where not given)."""
    springs = springs or {}
    if model == "quarter":
        return quarter_car(params, ks=springs.get("ks", params.ks), cs=c_min)
    return full_car(params, ksf=springs.get("ksf", params.ksf), ksr=springs.get("ksr", params.ksr),
                    csf=c_min, csr=c_min)


def semi_active_population(dampers) -> SemiActiveDamper:
    """Named dampers of one ``c_min`` and ``c_max`` (any laws, continuous or on/off) as one
    hybrid population: skyhook is the hybrid with ``c_gnd = 0``, groundhook with ``c_sky = 0``."""
    dampers = list(dampers)
    if len({(d.c_min, d.c_max) for d in dampers}) != 1:
        raise ValueError("the dampers of one population must share c_min and c_max")
    rows = [d.prepare(1) for d in dampers]
    return SemiActiveDamper(dampers[0].c_min, dampers[0].c_max,
                            np.concatenate([np.broadcast_to(r.c_sky, (1, 1))[:, 0] for r in rows]),
                            np.concatenate([np.broadcast_to(r.c_gnd, (1, 1))[:, 0] for r in rows]),
                            "hybrid", [bool(r.on_off[0, 0]) for r in rows])


def run_semi_active(dampers: dict, model: str, params, road: RoadInput, springs: dict | None = None,
                    sample_time=None) -> "pandas.DataFrame":
    """:func:`ride_measures` of named semi-active dampers (``{label: SemiActiveDamper}``, one
    c_min and c_max for all) on ``springs`` (:func:`semi_active_car`), as one population."""
    population = semi_active_population(dampers.values())
    weighted, names = ride_outputs(semi_active_car(model, params, population.c_min, springs))
    r = simulate_sampled(weighted, road, population, Actuator(sample_time=sample_time), names)
    table = ride_measures(r, model)
    table.index = list(dampers)
    return table


class SemiActiveCB:
    """The study's GA-CB cost (physical variant, sections 4.2-4.3) of a semi-active car on the
    bump, over the law's gains: ``("c_sky",)``, ``("c_gnd",)`` or both for the hybrid; the car
    on ``springs`` (:func:`semi_active_car`).

    ``J = f + alpha sum max(0, g)`` with f the a_w over the run and the constraints the
    objectives' limits (``objectives.LIMITS``) on the signals: g1 (a_w), the peak travel, tyre
    deflection and wheel against the road at each corner, the peak body acceleration and the
    jerk (the difference of the sampled acceleration). Left out: the frequency windows and
    mode limits (the springs are Table 2's and the car's modes are not those of a linear
    law), the actuator force (a damper needs none) and the tail after the horizon (the law is
    not linear; the damper is at least c_min when the road has ended).
    """

    def __init__(self, model: str, params, road: RoadInput, law: str, c_min: float,
                 c_max: float, on_off: bool = False, alpha: float = 1e4, gain_bound: float = 5e4,
                 springs: dict | None = None):
        self.model, self.params, self.road, self.law = model, params, road, law
        self.damper = SemiActiveDamper(c_min, c_max, law=law, on_off=on_off)
        self.variables = {"skyhook": ("c_sky",), "groundhook": ("c_gnd",),
                          "hybrid": ("c_sky", "c_gnd")}[law]
        self.alpha = float(alpha)
        self.gain_bound = _check_number("gain_bound", gain_bound, 1.0, DAMPER_RANGE[1], "N s/m")
        self.car, self.names = ride_outputs(semi_active_car(model, params, c_min, springs))

    def bounds(self):
        n = len(self.variables)
        return np.zeros(n), np.full(n, self.gain_bound)

    def as_dict(self, x) -> dict[str, float]:
        return dict(zip(self.variables, np.asarray(x, dtype=float).tolist()))

    def damper_of(self, X) -> SemiActiveDamper:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        gains = dict(zip(self.variables, X.T))
        d = self.damper
        return SemiActiveDamper(d.c_min, d.c_max, gains.get("c_sky", 0.0), gains.get("c_gnd", 0.0),
                                d.law, d.on_off)

    def evaluate(self, X) -> Evaluation:
        r = simulate_sampled(self.car, self.road, self.damper_of(X), None, self.names)
        acc = f"{_body(self.model)}_acc"
        dt = self.road.dt
        L = LIMITS
        f = np.sqrt(np.mean(r[f"{acc}_Wk"] ** 2, axis=1))
        g = {"g1": f - L["rms_acc"],
             "peak_acc": np.abs(r[acc]).max(axis=1) - L["peak_acc"],
             "jerk": np.abs(np.diff(r[acc], axis=1)).max(axis=1) / dt - L["jerk"]}
        for c in r.corners:
            tyre = np.abs(r[f"tyre_deflection_{c}"]).max(axis=1)
            g[f"travel_{c}"] = np.abs(r[f"travel_{c}"]).max(axis=1) - L["travel"]
            g[f"tyre_{c}"] = tyre - L["tyre"]
            g[f"wheel_{c}"] = tyre - L["wheel"]       # |Zu - Zr|: the physical variant's g5
        return combine_constraints(f, g, list(g), self.alpha, r.stable, self.road.settings.horizon)

    def __call__(self, X) -> np.ndarray:
        return self.evaluate(X).J

    def optimise(self, options: GAOptions, population_size: int, max_generations: int):
        """The study's GA (MATLAB ``ga`` semantics, :func:`ga.ga`) on the gains, with
        ``options`` (seed, elite count, crossover fraction) but a population and a number of
        generations for one or two variables; linear genes, no polish (a local search would
        cost hundreds of sampled runs more)."""
        lower, upper = self.bounds()
        chosen = {**options.as_dict(), "polish": False, "population_size": population_size,
                  "max_generations": max_generations}
        chosen["elite_count"] = min(chosen["elite_count"], population_size - 1)
        checked = GAOptions(**chosen)       # the GA's own errors name the option
        return ga(self, lower, upper, verbose=False, **checked.as_dict())

    def grid(self, points: int):
        """The cost on a regular grid of ``points`` values per gain over the bounds: (grid's
        designs (points**n, n), their costs), the check of a GA optimum."""
        axes = [np.linspace(lo, hi, points) for lo, hi in zip(*self.bounds())]
        X = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
        return X, self(X)


# ---------------------------------------------------------------------------------------------
# power on ISO 8608 roads

def _mean_positive_product(sx, sy, cov):
    """E[max(XY, 0)] of zero-mean jointly Gaussian X, Y (standard deviations sx, sy): with
    rho = cov / (sx sy), ``sx sy ((sqrt(1 - rho^2) + rho arcsin(rho)) / pi + rho / 2)``, half
    of E|XY| = (2/pi) sx sy (sqrt(1 - rho^2) + rho arcsin rho) plus half of E[XY] = cov."""
    scale = sx * sy
    rho = np.clip(np.divide(cov, scale, out=np.zeros_like(scale), where=scale > 0), -1.0, 1.0)
    return scale * ((np.sqrt(1 - rho ** 2) + rho * np.arcsin(rho)) / np.pi + rho / 2)


def stationary_power(system: LinearSystem, road_class: str, speed: float) -> dict:
    """Exact stationary power of the ideal actuators of N active linear designs on an ISO 8608
    road (``ride_response.stationary_variances``: the force and the travel rate of each corner
    are jointly Gaussian): per design (N,), summed over the corners, the mean power drawn
    (``E[max(P_c, 0)]``, no regeneration), the mean net power ``E[P_c]`` (negative where the
    actuators absorb more than they give, as a damper would) and the RMS power of the busiest
    corner (``E[P^2] = s_F^2 s_v^2 (1 + 2 rho^2)``, Isserlis)."""
    if not system.active:
        raise ValueError("'system' must be an active design (with PID gains): a passive car has "
                         "no actuator")
    lam = 1e3       # N s/m: puts the travel rate on the force's scale in F + lam v
    extra = {}
    for c in system.corners:
        Cf, Df = system.outputs[f"force_{c}"]
        Cv = np.einsum("ni,nij->nj", system.outputs[f"travel_{c}"][0], system.A)
        extra[f"travel_rate_{c}"] = (Cv, np.zeros_like(Df))
        extra[f"force_and_rate_{c}"] = (Cf + lam * Cv, Df)
    builders = {k: (lambda k=k: system.outputs[k]) for k in system.outputs}
    builders.update({k: (lambda v=v: v) for k, v in extra.items()})
    probe = dataclasses.replace(system, outputs=OutputRows(builders))
    names = [f"{kind}_{c}" for c in system.corners for kind in ("force", "travel_rate", "force_and_rate")]
    variance, stable = stationary_variances(probe, road_class, speed, names)
    var = variance.reshape(system.n_designs, len(system.corners), 3)
    vf, vv, vs = var[..., 0], var[..., 1], var[..., 2]
    cov = (vs - vf - lam ** 2 * vv) / (2 * lam)
    sf, sv = np.sqrt(vf), np.sqrt(vv)
    rho2 = np.divide(cov ** 2, vf * vv, out=np.zeros_like(vf), where=vf * vv > 0)
    out = {"mean power drawn [W]": _mean_positive_product(sf, sv, cov).sum(axis=1),
           "mean net power [W]": cov.sum(axis=1),
           "RMS power, busiest corner [W]": np.sqrt(vf * vv * (1 + 2 * rho2)).max(axis=1)}
    return {k: np.where(stable, v, np.nan) for k, v in out.items()} | {"stable": stable}


def paper_force_limits(model: str):
    """The paper's g8 limits (``objectives.LIMITS``): 400 N on the quarter car; 1000 N at the
    front and 1500 N at the rear corners of the full car (one row of four)."""
    if model == "quarter":
        return LIMITS["force_qc"]
    return [[LIMITS["force_front"]] * 2 + [LIMITS["force_rear"]] * 2]


def check_controller_rates(rates, step: float, name: str = "controller_rates") -> list[float]:
    """The controller rates (Hz) whose sample ``1 / rate`` is a whole multiple of ``step`` (s),
    or ValueError naming the parameter."""
    rates = [float(r) for r in np.atleast_1d(rates)]
    for r in rates:
        ratio = 1.0 / (r * step)
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ValueError(f"parameter {name!r}: {r:g} Hz gives a sample of {1 / r:g} s, not a "
                             f"whole multiple of the sampled runs' step {step:g} s (control_dt); "
                             f"allowed: k x {step:g} s, i.e. {1 / step:g} Hz divided by k = 1, 2, 3 ...")
    return rates


def better_until(sweep, column: str, reference: float, designs) -> dict:
    """For each design of an :func:`actuator_sweep` table: the least demanding value of the
    setting (the lowest limit or bandwidth or rate) down to which every value keeps its a_w
    below ``reference`` (the optimised passive car's) and its loop stable; None when even
    the most demanding value of the sweep does not."""
    out = {}
    for design in designs:
        rows = sweep[sweep["design"] == design].sort_values(column, ascending=False)
        good = (rows["stable"].astype(bool) & (rows["a_w [m/s²]"] < reference)).to_numpy()
        kept = None
        for value, ok in zip(rows[column], good):
            if not ok:
                break
            kept = float(value)
        out[design] = kept
    return out
