"""The GA objectives, vectorised over a population of designs: the paper's two (GA-LQR and
GA-CB, below) and the random-road objectives of issue 12 (:class:`QuarterCarRandomRoad`,
:class:`FullCarRandomRoad`: the exact stationary response of ``ride_response``, no simulation).

* GA-LQR (section 4.1, eq. "2.13" of section 4.1): ``J = 1/2 integral(x'Qx + u'Ru) dt``,
  optimising the PID gains only, with Table 2 springs and dampers.
  The paper gives Q and R as diagonal with entries "from 10 to 100000" but not their values
  (docs/decisions.md §6). We weight physically meaningful quantities, each normalised by the limit
  the CB objective puts on it (Bryson's rule): sprung acceleration by 0.315 m/s^2 (ISO 2631),
  suspension travel by 0.127 m, tyre deflection by 0.0508 m, actuator force by 400 N (quarter
  car) or 1000 N front / 1500 N rear (full car). So ``Q = diag(1/0.315^2, 1/0.127^2,
  1/0.0508^2) = diag(10.1, 62.0, 387.5)`` on (acceleration, travel, tyre deflection) and
  ``R = 1/400^2``: entries within the paper's stated range. All are parameters. The integral
  is the rectangle rule on the samples, over the run (``cost_horizon="run"``) or to infinity
  (``cost_horizon="infinite"``, the paper's own ``integral_0^inf``): the run plus the exact tail
  ``dt x_T' P x_T``, ``P = sum_j (Ad^j)' Q Ad^j`` (the discrete Lyapunov sum, by doubling,
  batched over designs), so that a slow mode is paid for.

* GA-CB (sections 4.2, 4.3): ``J = f + alpha * sum_i max(0, g_i)`` with ``f`` the RMS sprung
  (heave) acceleration and the constraints listed in :data:`QUARTER_CAR_CONSTRAINTS` and
  :data:`FULL_CAR_CONSTRAINTS`. Interpretations of the paper's gaps (docs/decisions.md §6):
  g4 of the quarter car is the peak tyre deflection |Zu - Zr|; the full car's missing g7-g10 are
  the tyre deflection of each wheel (0.0508 m); g17 is the jerk (printed as |Z''| - 18);
  g19 and g20, printed identical to g15 and g16, are the pitch and roll damped frequencies, as the
  text describes them; a frequency window ``0.8 <= f <= 1.5`` contributes
  ``max(0, 0.8 - f) + max(0, f - 1.5)`` (in Hz); g18 (front above rear) contributes
  ``max(0, fd_rear - fd_front)``. f (and so g1) is an RMS over the simulated samples, so it
  depends on the horizon: the horizon is stated with every cost.

Two variants, each a set of the options below (an option given explicitly wins):

=====================  =================================  ===================================
option                 ``variant="printed"`` (default)    ``variant="physical"``
=====================  =================================  ===================================
``comfort``            ``"weighted"``: f and g1 on the ISO 2631-1 Wk-weighted acceleration, as
                       the paper writes ("weighted RMS ... (ISO 2631)"), in both variants;
                       ``"unweighted"`` keeps the plain RMS
``wheel_constraint``   ``"printed"``: g5, g11-g14         ``"road"``: ``|Zu - Zr| <= 0.07 m``
                       ``|Zu| <= 0.07 m``, which cannot   (``"off"`` drops them)
                       hold on a 0.1 m bump (every
                       design pays about alpha * 0.03)
``frequencies``        ``"passive"``: g6, g15-g20 from    ``"closed_loop"``: the same formulas
                       the formulas of section 4.2 on     on the closed loop's equivalent
                       the passive Ks and Cs              suspension, Ks + Kp and Cs + Kd per
                                                          corner (``metrics.
                                                          closed_loop_frequencies``): smooth in
                                                          the design, no mode picking
``cost_horizon``       ``"run"``: the LQR integral and    ``"infinite"``: the whole response,
                       f over the simulated horizon       the run plus its exact tail (f: the
                                                          tail's energy added before the mean
                                                          over the run's samples)
``mode_limits``        ``"off"``                          ``"on"``: every mode damped (g_damping,
                                                          ratio >= 0.1) and decaying (g_decay,
                                                          >= 0.01 /s), :data:`MODE_CONSTRAINTS`;
                                                          on the LQR cost with weight
                                                          :data:`MODE_PENALTY`
=====================  =================================  ===================================

Why the physical variant is built so (docs/decisions.md §6): an optimiser exploits what an
objective does not measure. Measured over the run alone, a body mode left nearly undamped
(damping ratio 4e-5, its energy mostly after the horizon) looked optimal; a frequency window met
by picking one of the closed loop's eigenmodes could be met by a jump from one mode to another.
The whole response, limits on every mode and frequencies that move smoothly with the design
close those doors. The printed variant keeps the paper's formulas, with these flaws, so that
its optima can be set beside the paper's.

Every objective checks its designs against the physical ranges (``parameters.RANGES``) and
its GA bounds (Table 1, with optional overrides) when it is made, converts a design vector to
the model's keywords (:meth:`model_keywords`, :meth:`design_vector`), and gives a design that
fails the stability rule (``models.is_stable``) the large finite cost :data:`UNSTABLE_COST`:
no NaN or inf cost reaches the GA.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .ga import GAOptions, GAResult, ga
from .metrics import closed_loop_frequencies, full_car_frequencies, quarter_car_frequencies
from .models import (FULL_CAR_CORNERS, MIN_DAMPING_RATIO, MIN_MODE_DECAY_RATE, full_car, mode_margins,
                     quarter_car, with_weighting)
from .parameters import RANGES, FullCarParameters, QuarterCarParameters, check_type, float_array, range_text
from .random_roads import COHERENCES, TRAVEL_LIMIT, check_class, check_real, check_speed
from .ride_response import stationary_response
from .roads import RoadInput, full_car_road, quarter_car_road
from .simulation import lyapunov_tail, simulate_peaks

UNSTABLE_COST = 1e12

# paper Table 1; the full car uses the same bound per kind of variable (docs/decisions.md §5)
BOUNDS = {"ks": (15000.0, 80000.0), "cs": (400.0, 5500.0), "kp": (1.0, 150000.0),
          "ki": (1.0, 150000.0), "kd": (1.0, 150000.0)}

LIMITS = {
    "rms_acc": 0.315,       # m/s^2, ISO 2631 "comfortable"
    "travel": 0.127,        # m, 5 inches
    "peak_acc": 4.5,        # m/s^2
    "tyre": 0.0508,         # m, 2 inches
    "wheel": 0.07,          # m
    "freq_low": 0.8,        # Hz
    "freq_high": 1.5,       # Hz
    "jerk": 18.0,           # m/s^3
    "force_qc": 400.0,      # N
    "force_front": 1000.0,  # N
    "force_rear": 1500.0,   # N
}

QUARTER_CAR_CONSTRAINTS = {
    "g1": "RMS sprung acceleration - 0.315 m/s^2",
    "g2": "max |Zs - Zu| - 0.127 m",
    "g3": "max |Zs''| - 4.5 m/s^2",
    "g4": "max |Zu - Zr| - 0.0508 m",
    "g5": "max |Zu| - 0.07 m (printed; see wheel_constraint)",
    "g6": "damped ride frequency outside [0.8, 1.5] Hz",
    "g7": "max |Zs'''| - 18 m/s^3",
    "g8": "max |Fa| - 400 N",
}

FULL_CAR_CONSTRAINTS = {"g1": "RMS heave acceleration - 0.315 m/s^2"}
for _i, _c in enumerate(FULL_CAR_CORNERS):
    FULL_CAR_CONSTRAINTS[f"g{2 + _i}"] = f"max |travel {_c}| - 0.127 m"
FULL_CAR_CONSTRAINTS["g6"] = "max |Z''| - 4.5 m/s^2"
for _i, _c in enumerate(FULL_CAR_CORNERS):
    FULL_CAR_CONSTRAINTS[f"g{7 + _i}"] = f"max |Zu - Zr| {_c} - 0.0508 m (missing in the text)"
for _i, _c in enumerate(FULL_CAR_CORNERS):
    FULL_CAR_CONSTRAINTS[f"g{11 + _i}"] = f"max |Zu {_c}| - 0.07 m (printed; see wheel_constraint)"
FULL_CAR_CONSTRAINTS.update({
    "g15": "front damped ride frequency outside [0.8, 1.5] Hz",
    "g16": "rear damped ride frequency outside [0.8, 1.5] Hz",
    "g17": "max |Z'''| - 18 m/s^3 (printed as |Z''|; jerk is meant)",
    "g18": "front damped ride frequency not above the rear one",
    "g19": "pitch damped frequency outside [0.8, 1.5] Hz (printed as g15)",
    "g20": "roll damped frequency outside [0.8, 1.5] Hz (printed as g16)",
})
for _i, _c in enumerate(FULL_CAR_CORNERS):
    FULL_CAR_CONSTRAINTS[f"g{21 + _i}"] = (
        f"max |Fa {_c}| - {'1000' if _c[0] == 'f' else '1500'} N")

# The physical variant's limits on the closed loop's modes (models.mode_margins), in the units
# of their thresholds: a damping ratio and a decay rate in 1/s.
MODE_CONSTRAINTS = {
    "g_damping": f"smallest damping ratio of an oscillating mode below {MIN_DAMPING_RATIO:g}",
    "g_decay": f"slowest decay rate of a mode below {MIN_MODE_DECAY_RATE:g} /s",
}
MODE_PENALTY = 1e4      # Table 1's alpha, for the GA-LQR cost (which has no alpha of its own)

WHEEL_CONSTRAINTS = ("printed", "road", "off")
VARIANTS = {
    "printed": {"comfort": "weighted", "wheel_constraint": "printed", "frequencies": "passive",
                "cost_horizon": "run", "mode_limits": "off"},
    "physical": {"comfort": "weighted", "wheel_constraint": "road",
                 "frequencies": "closed_loop", "cost_horizon": "infinite", "mode_limits": "on"},
}
CHOICES = {"comfort": ("weighted", "unweighted"), "wheel_constraint": WHEEL_CONSTRAINTS,
           "frequencies": ("passive", "closed_loop"), "cost_horizon": ("run", "infinite"),
           "mode_limits": ("off", "on")}
FULL_CAR_GAIN_NAMES = [f"{g}_{c}" for c in FULL_CAR_CORNERS for g in ("kp", "ki", "kd")]


ALPHA_RANGE = (0.0, 1e12)


def check_alpha(alpha) -> float:
    """The penalty weight alpha as float: a number in :data:`ALPHA_RANGE`, [0, 1e12]."""
    ok = isinstance(alpha, (int, float, np.floating, np.integer)) and not isinstance(alpha, bool)
    if not (ok and np.isfinite(alpha) and ALPHA_RANGE[0] <= alpha <= ALPHA_RANGE[1]):
        raise ValueError(f"parameter 'alpha' must be a number in [0, 1e12]; got {alpha!r}")
    return float(alpha)


def check_choice(name: str, value, allowed) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"parameter {name!r} must be one of {tuple(allowed)}; got {value!r}")
    return value


def variant_options(variant: str, **options) -> dict:
    """The options of ``variant`` (see the module docstring), with those given (not None)
    replacing them; each checked."""
    check_choice("variant", variant, VARIANTS)
    chosen = {**VARIANTS[variant], **{k: v for k, v in options.items() if v is not None}}
    return {k: check_choice(k, v, CHOICES[k]) for k, v in chosen.items()}


def _window(f, low, high):
    return np.maximum(0.0, low - f) + np.maximum(0.0, f - high)


def mode_constraints(system) -> dict:
    """g_damping and g_decay (:data:`MODE_CONSTRAINTS`) of every design: the thresholds of
    ``models.mode_margins`` minus the design's smallest damping ratio and slowest decay rate,
    so ``g <= 0`` holds them."""
    margins = mode_margins(system)
    return {"g_damping": MIN_DAMPING_RATIO - margins["damping_ratio"],
            "g_decay": MIN_MODE_DECAY_RATE - margins["decay_rate"]}


@dataclass
class Evaluation:
    """Cost per design with its parts: ``J = f + alpha * sum(max(0, g))`` or the LQR J."""

    J: np.ndarray
    f: np.ndarray
    g: np.ndarray | None
    constraint_names: list[str]
    stable: np.ndarray
    horizon: float

    def constraints_frame(self, i: int = 0, descriptions: dict | None = None):
        """Table of every constraint for design ``i``: value, violation and whether it binds."""
        rows = []
        for k, name in enumerate(self.constraint_names):
            g = float(self.g[i, k])
            rows.append({"constraint": name,
                         "meaning": (descriptions or {}).get(name, ""),
                         "g": g, "violation": max(0.0, g),
                         "binds": bool(g >= -1e-9 * max(1.0, abs(g)))})
        return pd.DataFrame(rows).set_index("constraint")


def kind(variable: str) -> str:
    """The kind of a design variable, the key of its range and bounds: ksf -> ks, kd_rl -> kd."""
    return variable[:2]


DESIGN_VARIABLES = ("ks", "cs", "kp", "ki", "kd", "ksf", "ksr", "csf", "csr", *FULL_CAR_GAIN_NAMES)


def check_bounds(bounds, variables=DESIGN_VARIABLES) -> dict:
    """``bounds``, a mapping from a variable name (``"kp_fl"``) or a kind (``"kp"``: every such
    variable) to ``[low, high]``, checked against ``variables``: every pair must have
    low < high within its kind's physical range (``parameters.RANGES``), and every name must be
    one of ``variables`` or the kind of one. ValueError naming the entry and what is allowed;
    the ranges are checked first, so a bad pair is reported as such whatever else is wrong."""
    bounds = {} if bounds is None else bounds
    if not isinstance(bounds, dict):
        raise ValueError(f"parameter 'bounds' must be a dict of variable -> [low, high]; "
                         f"got {bounds!r}")
    for name, pair in bounds.items():
        if not (isinstance(name, str) and kind(name) in RANGES):
            continue
        low, high, _ = RANGES[kind(name)]
        ok = (isinstance(pair, (list, tuple)) and len(pair) == 2
              and all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in pair))
        if not (ok and low <= pair[0] < pair[1] <= high):
            raise ValueError(f"parameter 'bounds' for {name!r} must be [low, high] with "
                             f"low < high, both in {range_text(kind(name))}; got {pair!r}")
    kinds = {kind(v) for v in variables}
    unknown = [k for k in bounds if k not in variables and k not in kinds]
    if unknown:
        raise ValueError(f"parameter 'bounds' names unknown variable(s) {unknown}; "
                         f"variables: {list(variables)} or their kinds {sorted(kinds)}")
    return bounds


def stage_bounds(bounds, stages: dict) -> dict:
    """The ``bounds`` override of a GA run in stages (``{stage: [variables]}``, notebooks 03
    and 06): checked against the variables of every stage together (:func:`check_bounds`:
    refused only for a name no stage has or a range outside the physical one), then each
    stage gets the entries that name one of its variables or their kind."""
    check_bounds(bounds, tuple(dict.fromkeys(v for variables in stages.values() for v in variables)))
    bounds = bounds or {}
    return {stage: {k: pair for k, pair in bounds.items()
                    if k in variables or k in {kind(v) for v in variables}}
            for stage, variables in stages.items()}


class _Objective:
    """Shared plumbing: named variables, bounds, the design vector <-> model conversion and
    the call on a population. Subclasses set ``variables``, ``params``, ``road`` and
    ``model`` (``quarter_car`` or ``full_car``) and define :meth:`model_keywords`."""

    variables: tuple[str, ...] = ()
    limits = LIMITS      # the paper's limits (sections 4.2-4.3), read by metrics.compare_designs

    def _set_bounds(self, bounds):
        """Table 1's bounds per kind of variable (BOUNDS), overridden by ``bounds``
        (:func:`check_bounds` against this objective's variables)."""
        bounds = check_bounds(bounds, self.variables)
        pairs = [bounds.get(v, bounds.get(kind(v), BOUNDS[kind(v)])) for v in self.variables]
        self._bounds = (np.array([float(p[0]) for p in pairs]), np.array([float(p[1]) for p in pairs]))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the GA, one entry per variable."""
        return self._bounds[0].copy(), self._bounds[1].copy()

    def check(self, X) -> np.ndarray:
        """``X`` as an (N, n_variables) float array, every entry within its physical range."""
        X = float_array("designs", X)
        if X.ndim == 1:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != len(self.variables) or X.shape[0] == 0:
            raise ValueError(f"designs must have shape (N, {len(self.variables)}), N >= 1, for "
                             f"variables {list(self.variables)}; got {np.shape(X)}")
        for k, v in enumerate(self.variables):
            low, high, _ = RANGES[kind(v)]
            bad = ~(np.isfinite(X[:, k]) & (X[:, k] >= low) & (X[:, k] <= high))
            if bad.any():
                raise ValueError(f"design variable {v!r} must be in {range_text(kind(v))}; "
                                 f"got {X[bad, k][:3].tolist()}")
        return X

    def system(self, X):
        """The model of every design of ``X``, one LinearSystem of N designs."""
        return self.model(self.params, **self.model_keywords(X))

    def design_vector(self, design: dict) -> np.ndarray:
        """The variable vector of a named design; variables it does not name take the
        vehicle's value (springs, dampers) or 0 (gains)."""
        unknown = sorted(set(design) - set(self.variables))
        if unknown:
            raise ValueError(f"design names unknown variable(s) {unknown}; "
                             f"variables: {list(self.variables)}")
        values = [design.get(v, getattr(self.params, v, 0.0)) for v in self.variables]
        return self.check(np.array(values, dtype=float))[0]

    def __call__(self, X) -> np.ndarray:
        return self.evaluate(X).J

    def as_dict(self, x) -> dict[str, float]:
        return dict(zip(self.variables, np.asarray(x, dtype=float).tolist()))

    def optimise(self, options: GAOptions, log_gains: bool | None = None) -> GAResult:
        """One GA run (MATLAB ``ga`` semantics, :func:`suspension_helpers.ga.ga`) on this
        objective within its bounds; ``log_gains`` evolves the PID gains as log10;
        ``options.polish`` polishes the GA's best point locally (MATLAB's ``HybridFcn``);
        None leaves either to the objective (:attr:`wants_true_optimum`)."""
        lower, upper = self.bounds()
        log_gains = self.wants_true_optimum if log_gains is None else log_gains
        log = [log_gains and kind(v) in ("kp", "ki", "kd") for v in self.variables]
        low_gains = [v for v, is_log, low in zip(self.variables, log, lower) if is_log and low <= 0]
        if low_gains:
            raise ValueError(f"parameter 'bounds' for {low_gains} must have a low bound above 0 "
                             "when the gains are searched on a log scale (log_genes, the physical "
                             "variant's default); give low >= 1, or log_genes = False")
        chosen = options.as_dict()
        if chosen["polish"] is None:
            chosen["polish"] = self.wants_true_optimum
        return ga(self, lower, upper, log_genes=np.array(log), verbose=False, **chosen)

    @property
    def wants_true_optimum(self) -> bool:
        """Whether a GA run on this objective searches the PID gains on a log scale and ends
        with the local polish unless told otherwise: where the study wants the true optimum
        (the physical variant, and the objectives beyond the paper, which have no variant),
        not where it reproduces the paper's Table 1 runs (the printed variant: linear genes and
        no hybrid step, as MATLAB's ga runs unless asked). The gains span five decades (1 to
        150000): on a linear scale a random design almost never has the small derivative gains
        a damped closed loop needs, and the full car's physical GA-CB run found no design
        within its limits for four seeds of five."""
        return getattr(self, "variant", "physical") == "physical"


def check_variables(variables, allowed) -> tuple[str, ...]:
    """The design variables as a tuple of distinct names from *allowed*, or ValueError."""
    if isinstance(variables, str) or not hasattr(variables, "__iter__"):
        raise ValueError(f"variables must be a list of distinct names from {allowed}; got {variables!r}")
    variables = tuple(variables)
    duplicates = sorted({v for v in variables if variables.count(v) > 1})
    unknown = [v for v in variables if v not in allowed]
    if not variables or unknown or duplicates:
        raise ValueError(f"variables must be distinct names from {allowed}; got {variables}"
                         + (f" (repeated: {duplicates})" if duplicates else ""))
    return variables


def _vehicle_and_road(cls, params, road):
    """(params, road) of an objective: those given (TypeError naming either if it is no
    *cls* or no RoadInput), else Table 2's vehicle and the paper's double bump under it."""
    params = cls.from_table() if params is None else check_type("params", params, cls, f"a {cls.__name__}")
    if road is None:
        return params, (quarter_car_road() if cls is QuarterCarParameters
                        else full_car_road(wheelbase=params.wheelbase))
    return params, check_type("road", road, RoadInput, "a RoadInput (roads.quarter_car_road, ...)")


class QuarterCarDesigns(_Objective):
    """Design vector <-> ``quarter_car`` keywords: variables among (ks, cs, kp, ki, kd)."""

    model = staticmethod(quarter_car)
    allowed = ("ks", "cs", "kp", "ki", "kd")

    def model_keywords(self, X) -> dict:
        """Keywords of ``quarter_car`` for the designs ``X``; absent gains are 0 when any
        gain is a variable (the suspension is then active), absent springs from the vehicle."""
        X = self.check(X)
        kw = {v: X[:, k] for k, v in enumerate(self.variables)}
        if any(kind(v) in ("kp", "ki", "kd") for v in self.variables):
            for g in ("kp", "ki", "kd"):
                kw.setdefault(g, np.zeros(X.shape[0]))
        return kw


class FullCarDesigns(_Objective):
    """Design vector <-> ``full_car`` keywords: variables among (ksf, ksr, csf, csr) and the
    twelve gains ``kp_fl, ki_fl, kd_fl, kp_fr, ...`` (Table 4's order)."""

    model = staticmethod(full_car)
    allowed = ("ksf", "ksr", "csf", "csr", *FULL_CAR_GAIN_NAMES)

    def model_keywords(self, X) -> dict:
        """Keywords of ``full_car`` for the designs ``X``: springs and dampers (N,), gains
        (N, 4) per corner, absent gains 0 when any gain is a variable."""
        X = self.check(X)
        kw = {v: X[:, k] for k, v in enumerate(self.variables) if v in ("ksf", "ksr", "csf", "csr")}
        if any(v in FULL_CAR_GAIN_NAMES for v in self.variables):
            for g in ("kp", "ki", "kd"):
                kw[g] = np.zeros((X.shape[0], 4))
                for ci, c in enumerate(FULL_CAR_CORNERS):
                    if f"{g}_{c}" in self.variables:
                        kw[g][:, ci] = X[:, self.variables.index(f"{g}_{c}")]
        return kw


class _CB:
    """Shared set-up of the two GA-CB objectives."""

    def _init_cb(self, variables, params, road, alpha, constraints, bounds, all_constraints,
                 default_constraints, variant, options):
        self.variables = check_variables(variables, self.allowed)
        self.params = params
        self.road = road
        self.alpha = check_alpha(alpha)
        self.variant = variant
        chosen = variant_options(variant, **options)
        self.comfort, self.wheel_constraint, self.frequencies, self.cost_horizon, self.mode_limits = (
            chosen["comfort"], chosen["wheel_constraint"], chosen["frequencies"],
            chosen["cost_horizon"], chosen["mode_limits"])
        if constraints is None:
            constraints = list(default_constraints) + (
                list(MODE_CONSTRAINTS) if self.mode_limits == "on" else [])
        if isinstance(constraints, str) or not hasattr(constraints, "__iter__"):
            raise ValueError(f"constraints must be a list of constraint names; got {constraints!r}")
        constraints = list(constraints)       # once: a generator would be used up by a check
        if not all(isinstance(c, str) for c in constraints):
            raise ValueError(f"constraints must be a list of constraint names; got {constraints!r}")
        self.constraints = constraints
        known = {**all_constraints, **MODE_CONSTRAINTS}
        unknown = [c for c in self.constraints if c not in known]
        if unknown:
            raise ValueError(f"unknown constraint(s) {unknown}; known: {list(known)}")
        self._set_bounds(bounds)

    def _peaks(self, system, acceleration, outputs):
        """simulate_peaks of the outputs, with f: the RMS of the acceleration, Wk-weighted
        (``comfort="weighted"``, the filter appended to the model) or not. With
        ``cost_horizon="infinite"`` f counts the whole response: the energy after the run (its
        exact tail, :func:`lyapunov_tail`) is added to the run's before the mean over the
        run's samples, ``f = sqrt(mean(a^2) + tail / n_samples)``, so a design that still
        rings when the horizon ends pays for it."""
        if self.comfort == "weighted":
            system = with_weighting(system, acceleration, "Wk")
            outputs = [f"{acceleration}_Wk"] + outputs
        else:
            outputs = [acceleration] + [o for o in outputs if o != acceleration]
        s = simulate_peaks(system, self.road, outputs, rms_outputs=outputs[:1])
        f = s.rms[:, 0]
        if self.cost_horizon == "infinite":
            tail = lyapunov_tail(system, outputs[:1], np.ones(1), s.final_state, self.road.dt,
                                 s.stable, s.transition)
            f = np.sqrt(f ** 2 + tail / self.road.t.size)
        return dict(zip(outputs, s.peak.T)), f, s.stable

    def _mode_constraints(self, system, g: dict):
        """g_damping and g_decay into ``g`` (the values are computed either way, so a table
        can show them; they count only when listed in ``constraints``)."""
        g.update(mode_constraints(system))


class QuarterCarCB(_CB, QuarterCarDesigns):
    """GA-CB cost of the quarter car (section 4.2) over any subset of (ks, cs, kp, ki, kd).

    Stages of the paper: ``("ks", "cs")`` passive with g1-g5; ``("kp", "ki", "kd")`` PID gains
    with Table 2 springs, g1-g8; all five together, g1-g8. ``constraints`` overrides the list;
    ``bounds`` overrides Table 1's (see ``_set_bounds``); ``variant`` and the options
    ``comfort``, ``wheel_constraint``, ``frequencies``, ``cost_horizon``, ``mode_limits``: see
    the module docstring. With ``mode_limits="on"`` the constraints g_damping and g_decay
    (:data:`MODE_CONSTRAINTS`) are added to the stage's list.
    """

    def __init__(self, variables=("ks", "cs", "kp", "ki", "kd"), params=None,
                 road: RoadInput | None = None, alpha: float = 1e4, wheel_constraint=None,
                 constraints=None, bounds=None, variant="printed", comfort=None,
                 frequencies=None, cost_horizon=None, mode_limits=None):
        variables = check_variables(variables, self.allowed)
        active = any(kind(v) in ("kp", "ki", "kd") for v in variables)
        params, road = _vehicle_and_road(QuarterCarParameters, params, road)
        self._init_cb(variables, params, road, alpha, constraints, bounds,
                      QUARTER_CAR_CONSTRAINTS,
                      list(QUARTER_CAR_CONSTRAINTS) if active else ["g1", "g2", "g3", "g4", "g5"],
                      variant, dict(comfort=comfort, wheel_constraint=wheel_constraint,
                                    frequencies=frequencies, cost_horizon=cost_horizon,
                                    mode_limits=mode_limits))

    def evaluate(self, X) -> Evaluation:
        kw = self.model_keywords(X)
        system = quarter_car(self.params, **kw)
        wheel = {"printed": "zu", "road": "tyre_deflection_qc"}.get(self.wheel_constraint)
        outputs = ["zs_acc", "zs_jerk", "travel_qc", "tyre_deflection_qc", "force_qc"]
        peak, f, stable = self._peaks(system, "zs_acc", outputs + (["zu"] if wheel == "zu" else []))
        if self.frequencies == "passive":
            fd = quarter_car_frequencies(self.params, kw.get("ks"), kw.get("cs"))["damped_frequency"]
        else:
            fd = closed_loop_frequencies(system)["body"]
        fd = np.broadcast_to(fd, (system.n_designs,))
        L = LIMITS
        g = {
            "g1": f - L["rms_acc"],
            "g2": peak["travel_qc"] - L["travel"],
            "g3": peak["zs_acc"] - L["peak_acc"],
            "g4": peak["tyre_deflection_qc"] - L["tyre"],
            "g5": (peak[wheel] - L["wheel"]) if wheel
            else np.full(system.n_designs, -L["wheel"]),
            "g6": _window(fd, L["freq_low"], L["freq_high"]),
            "g7": peak["zs_jerk"] - L["jerk"],
            "g8": peak["force_qc"] - L["force_qc"],
        }
        self._mode_constraints(system, g)
        return combine_constraints(f, g, self.constraints, self.alpha, stable, self.road.settings.horizon)


class FullCarCB(_CB, FullCarDesigns):
    """GA-CB cost of the full car (section 4.3): Ksf, Ksr, Csf, Csr and/or the 12 PID gains.

    ``variables`` default: the four springs/dampers then the gains in Table 4's order
    (kp_fl, ki_fl, kd_fl, kp_fr, ...). Without gains it is the passive full-car stage.
    All of g1-g24 apply (the force constraints are zero for a passive design). With
    ``frequencies="closed_loop"``, g15 and g16 hold each front and each rear corner's ride
    frequency to the window (their violations summed), g18 asks each side's front corner to
    be above its rear one, g19 and g20 take the pitch and roll frequencies, all from the closed
    loop's equivalent suspension (``metrics.closed_loop_frequencies``).
    """

    def __init__(self, variables=None, params=None, road: RoadInput | None = None,
                 alpha: float = 1e4, wheel_constraint=None, constraints=None, bounds=None,
                 variant="printed", comfort=None, frequencies=None, cost_horizon=None,
                 mode_limits=None):
        params, road = _vehicle_and_road(FullCarParameters, params, road)
        self._init_cb(self.allowed if variables is None else variables, params, road, alpha, constraints,
                      bounds, FULL_CAR_CONSTRAINTS, list(FULL_CAR_CONSTRAINTS), variant,
                      dict(comfort=comfort, wheel_constraint=wheel_constraint,
                           frequencies=frequencies, cost_horizon=cost_horizon,
                           mode_limits=mode_limits))

    def evaluate(self, X) -> Evaluation:
        kw = self.model_keywords(X)
        system = full_car(self.params, **kw)
        c4 = FULL_CAR_CORNERS
        wheel = {"printed": "zu", "road": "tyre_deflection"}.get(self.wheel_constraint)
        outputs = (["z_acc", "z_jerk"] + [f"travel_{c}" for c in c4]
                   + [f"tyre_deflection_{c}" for c in c4]
                   + ([f"zu_{c}" for c in c4] if wheel == "zu" else [])   # "road": reused
                   + [f"force_{c}" for c in c4])
        peak, f, stable = self._peaks(system, "z_acc", outputs)
        n = system.n_designs
        L = LIMITS
        lo, hi = L["freq_low"], L["freq_high"]
        g = {"g1": f - L["rms_acc"]}
        for i, c in enumerate(c4):
            g[f"g{2 + i}"] = peak[f"travel_{c}"] - L["travel"]
            g[f"g{7 + i}"] = peak[f"tyre_deflection_{c}"] - L["tyre"]
            g[f"g{11 + i}"] = (peak[f"{wheel}_{c}"] - L["wheel"] if wheel
                               else np.full(n, -L["wheel"]))
            limit = L["force_front"] if c[0] == "f" else L["force_rear"]
            g[f"g{21 + i}"] = peak[f"force_{c}"] - limit
        g["g6"] = peak["z_acc"] - L["peak_acc"]
        g["g17"] = peak["z_jerk"] - L["jerk"]
        if self.frequencies == "passive":
            fr = full_car_frequencies(self.params, kw.get("ksf"), kw.get("ksr"), kw.get("csf"),
                                      kw.get("csr"))
            fr = {k: np.broadcast_to(v, (n,)) for k, v in fr.items()}
            g["g15"] = _window(fr["front_damped_frequency"], lo, hi)
            g["g16"] = _window(fr["rear_damped_frequency"], lo, hi)
            g["g18"] = np.maximum(0.0, fr["rear_damped_frequency"] - fr["front_damped_frequency"])
            g["g19"] = _window(fr["pitch_damped_frequency"], lo, hi)
            g["g20"] = _window(fr["roll_damped_frequency"], lo, hi)
        else:
            modes = closed_loop_frequencies(system)
            g["g15"] = _window(modes["fl"], lo, hi) + _window(modes["fr"], lo, hi)
            g["g16"] = _window(modes["rl"], lo, hi) + _window(modes["rr"], lo, hi)
            g["g18"] = (np.maximum(0.0, modes["rl"] - modes["fl"])
                        + np.maximum(0.0, modes["rr"] - modes["fr"]))
            g["g19"] = _window(modes["pitch"], lo, hi)
            g["g20"] = _window(modes["roll"], lo, hi)
        self._mode_constraints(system, g)
        return combine_constraints(f, g, self.constraints, self.alpha, stable, self.road.settings.horizon)


def _finite(J):
    """The costs, after checking that none is NaN or infinite (a bug if one were)."""
    if not np.all(np.isfinite(J)):
        raise FloatingPointError(f"non-finite cost for designs {np.flatnonzero(~np.isfinite(J))}")
    return J


def combine_constraints(f, g: dict, names, alpha, stable, horizon) -> Evaluation:
    # unstable rows hold inf (never simulated): replace them before any arithmetic
    G = np.stack([np.where(stable, g[k], 0.0) for k in names], axis=1) if len(names) \
        else np.zeros((np.size(stable), 0))          # no constraints: J = f
    f = np.where(stable, f, 0.0)
    J = f + alpha * np.maximum(G, 0.0).sum(axis=1)
    J = _finite(np.where(stable, J, UNSTABLE_COST))
    f = np.where(stable, f, UNSTABLE_COST)
    G = np.where(stable[:, None], G, UNSTABLE_COST)
    return Evaluation(J, f, G, list(names), stable, horizon)


# ---------------------------------------------------------------------------------------------
# GA-LQR

QUARTER_CAR_LQR_WEIGHTS = {"zs_acc": 1 / 0.315 ** 2, "travel_qc": 1 / 0.127 ** 2,
                           "tyre_deflection_qc": 1 / 0.0508 ** 2, "force_qc": 1 / 400.0 ** 2}


def full_car_lqr_weights() -> dict[str, float]:
    w = {"z_acc": 1 / 0.315 ** 2}
    for c in FULL_CAR_CORNERS:
        w[f"travel_{c}"] = 1 / 0.127 ** 2
        w[f"tyre_deflection_{c}"] = 1 / 0.0508 ** 2
        w[f"force_{c}"] = 1 / (1000.0 if c[0] == "f" else 1500.0) ** 2
    return w


class _LQR:
    """Shared set-up and cost of the two GA-LQR objectives (gains only)."""

    def _init_lqr(self, params, road, weights, defaults, bounds, variant, cost_horizon,
                  mode_limits):
        weights = check_lqr_weights({} if weights is None else weights, defaults)
        self.params = params
        self.road = road
        self.weights = {**defaults, **weights}
        self.variant = variant
        chosen = variant_options(variant, cost_horizon=cost_horizon, mode_limits=mode_limits)
        self.cost_horizon, self.mode_limits = chosen["cost_horizon"], chosen["mode_limits"]
        self._set_bounds(bounds)

    def evaluate(self, X) -> Evaluation:
        """The LQR cost J with its parts per weighted output (``g``, named ``J[output]``);
        with ``mode_limits="on"`` also g_damping and g_decay, whose violations add
        ``MODE_PENALTY * max(0, g)`` to J (``f`` keeps the LQR cost alone)."""
        names = list(self.weights)
        system = self.system(X)
        f, parts, stable = lqr_cost(system, self.road, self.weights, self.cost_horizon)
        columns = [f"J[{k}]" for k in names]
        J = f
        if self.mode_limits == "on":
            modes = mode_constraints(system)
            G = np.stack([np.where(stable, modes[k], 0.0) for k in MODE_CONSTRAINTS], axis=1)
            J = _finite(np.where(stable, f + MODE_PENALTY * np.maximum(G, 0.0).sum(axis=1),
                                 UNSTABLE_COST))
            parts = np.hstack([parts, np.where(stable[:, None], G, UNSTABLE_COST)])
            columns += list(MODE_CONSTRAINTS)
        return Evaluation(J, f, parts, columns, stable, self.road.settings.horizon)


def check_lqr_weights(weights, allowed) -> dict:
    """The GA-LQR weights by output name (the notebook parameter ``lqr_weights``), each a
    number in [0, 1e12] and named in *allowed*; ValueError naming the parameter otherwise."""
    if not isinstance(weights, dict):
        raise ValueError(f"parameter 'lqr_weights' must be a dict of output name -> "
                         f"weight; got {weights!r}")
    unknown = sorted(set(weights) - set(allowed), key=str)
    if unknown:
        raise ValueError(f"parameter 'lqr_weights' names unknown LQR weight(s) {unknown}; "
                         f"allowed: {list(allowed)}")
    for name, q in weights.items():
        number = isinstance(q, (int, float, np.floating, np.integer)) and not isinstance(q, bool)
        if not (number and np.isfinite(q) and 0 <= q <= 1e12):
            raise ValueError(f"parameter 'lqr_weights' for {name!r} must be a number in "
                             f"[0, 1e12]; got {q!r}")
    return weights


def lqr_cost(system, road, weights: dict, cost_horizon: str):
    """(J, parts, stable) of the GA-LQR cost ``1/2 sum_k dt sum_i q_i y_i[k]^2`` (the rectangle
    rule on the samples) of every design of ``system`` on ``road``; ``parts`` (N, n_weights)
    per weighted output; with ``cost_horizon="infinite"`` the exact tail after the run
    (:func:`lyapunov_tail`) is added to J. Unstable designs cost :data:`UNSTABLE_COST`."""
    names = list(weights)
    s = simulate_peaks(system, road, names)
    q = np.array([weights[k] for k in names])
    dt, T = road.dt, road.t.size
    rms = np.where(s.stable[:, None], s.rms, 0.0)      # unstable rows: inf, not simulated
    parts = 0.5 * dt * T * rms ** 2 * q
    J = parts.sum(axis=1)
    if cost_horizon == "infinite":
        J = J + 0.5 * dt * lyapunov_tail(system, names, q, s.final_state, dt, s.stable,
                                         s.transition)
    J = _finite(np.where(s.stable, J, UNSTABLE_COST))
    parts = np.where(s.stable[:, None], parts, UNSTABLE_COST)
    return J, parts, s.stable


class QuarterCarLQR(_LQR, QuarterCarDesigns):
    """GA-LQR cost of the quarter car over the PID gains (kp, ki, kd), Table 2 springs."""

    variables = ("kp", "ki", "kd")

    def __init__(self, params=None, road=None, weights=None, bounds=None, variant="printed",
                 cost_horizon=None, mode_limits=None):
        params, road = _vehicle_and_road(QuarterCarParameters, params, road)
        self._init_lqr(params, road, weights, QUARTER_CAR_LQR_WEIGHTS, bounds, variant, cost_horizon,
                       mode_limits)


class FullCarLQR(_LQR, FullCarDesigns):
    """GA-LQR cost of the full car over the 12 PID gains (Table 4 order), Table 2 springs."""

    variables = tuple(FULL_CAR_GAIN_NAMES)

    def __init__(self, params=None, road=None, weights=None, bounds=None, variant="printed",
                 cost_horizon=None, mode_limits=None):
        params, road = _vehicle_and_road(FullCarParameters, params, road)
        self._init_lqr(params, road, weights,
                       full_car_lqr_weights(), bounds, variant, cost_horizon, mode_limits)


# ---------------------------------------------------------------------------------------------
# the random-road objectives (issue 12): exact stationary responses, no simulation
RANDOM_ROAD_CONSTRAINTS = {
    "g1": "RMS dynamic tyre load / static wheel load - 1/3 (3 sigma keeps the tyre loaded)",
    "g2": "RMS suspension travel - 0.127/3 m (3 sigma stays within the 0.127 m travel)",
    **MODE_CONSTRAINTS,     # every mode damped and decaying, as in the physical variant's GA
}


class _RandomRoadObjective:
    """Shared by the two random-road GA objectives (this module's conventions): ``J = a_w +
    alpha (max(0, g1) + max(0, g2) + ...)``, ``a_w`` the exact stationary Wk-weighted RMS body
    (heave, on the full car) acceleration (ISO 2631-1, :func:`stationary_response`), g1 and g2
    of :data:`RANDOM_ROAD_CONSTRAINTS` with the limits ``tyre_load_limit`` and
    ``travel_rms_limit`` (the worst corner on the full car), and the physical variant's limits on
    every closed-loop mode (:data:`MODE_CONSTRAINTS`); unstable designs cost
    :data:`UNSTABLE_COST`. Table 1's bounds, overridable; ``Evaluation.horizon`` is inf."""

    def _init_random_road(self, variables, params, road_class, speed, alpha, tyre_load_limit,
                          travel_rms_limit, bounds):
        self.variables = check_variables(variables, self.allowed)
        self.params = params
        self.road_class, self.speed = check_class(road_class), check_speed(speed)
        self.alpha = check_alpha(alpha)
        self.tyre_load_limit = check_real("tyre_load_limit", tyre_load_limit, 0.01, 10.0, "", "")
        self.travel_rms_limit = check_real("travel_rms_limit", travel_rms_limit, 1e-4, 1.0, "m", "")
        self.constraints = list(RANDOM_ROAD_CONSTRAINTS)
        self._set_bounds(bounds)

    def evaluate(self, X) -> Evaluation:
        system = self.system(X)
        r = stationary_response(system, self.road_class, self.speed, **self.road_options())
        g = {"g1": r.tyre_load.max(axis=1) - self.tyre_load_limit,
             "g2": r.travel.max(axis=1) - self.travel_rms_limit, **mode_constraints(system)}
        return combine_constraints(r.a_w, g, self.constraints, self.alpha, r.stable, math.inf)

    def road_options(self) -> dict:
        return {}


class QuarterCarRandomRoad(_RandomRoadObjective, QuarterCarDesigns):
    """The random-road GA objective of the quarter car (:class:`_RandomRoadObjective`);
    variables among (ks, cs, kp, ki, kd)."""

    def __init__(self, variables=("ks", "cs", "kp", "ki", "kd"), params=None,
                 road_class: str = "C", speed: float = 20.0, alpha: float = 1e4,
                 tyre_load_limit: float = 1 / 3, travel_rms_limit: float = TRAVEL_LIMIT / 3,
                 bounds=None):
        params = QuarterCarParameters.from_table() if params is None else check_type(
            "params", params, QuarterCarParameters, "a QuarterCarParameters")
        self._init_random_road(variables, params, road_class,
                               speed, alpha, tyre_load_limit, travel_rms_limit, bounds)


class FullCarRandomRoad(_RandomRoadObjective, FullCarDesigns):
    """The random-road GA objective of the full car (:class:`_RandomRoadObjective`): heave
    a_w, the worst corner's tyre load and travel; the rear delay by Pade sections, left and
    right tracks of ``coherence`` (:data:`COHERENCES`). Variables among (ksf, ksr, csf, csr)
    and the twelve gains."""

    def __init__(self, variables=("ksf", "ksr", "csf", "csr"), params=None,
                 road_class: str = "C", speed: float = 20.0, alpha: float = 1e4,
                 tyre_load_limit: float = 1 / 3, travel_rms_limit: float = TRAVEL_LIMIT / 3,
                 coherence: str = "independent", bounds=None):
        if not isinstance(coherence, str) or coherence not in COHERENCES:
            raise ValueError(f"parameter 'coherence' must be one of {COHERENCES}; got {coherence!r}")
        self.coherence = coherence
        params = FullCarParameters.from_table() if params is None else check_type(
            "params", params, FullCarParameters, "a FullCarParameters")
        self._init_random_road(variables, params, road_class,
                               speed, alpha, tyre_load_limit, travel_rms_limit, bounds)

    def road_options(self) -> dict:
        return {"coherence": self.coherence}


def cross_costs(objectives: dict, designs: dict):
    """The cost J of every named design (rows) under every named objective (columns), as a
    pandas DataFrame; a design is a dict of variables (see ``design_vector``)."""
    return pd.DataFrame({label: {name: float(objective(objective.design_vector(d))[0])
                                 for name, d in designs.items()}
                         for label, objective in objectives.items()})
