"""Performance metrics of simulated responses, and the paper's frequency formulas (section 4.2).

Response metrics are vectorised over designs: each takes a :class:`SimulationResult` and returns
one value per design (unstable designs get +inf). Frequencies follow the paper's formulas for
the passive elements: ride rate ``RR = Ks Kt / (Ks + Kt)``, ride frequency
``fn = sqrt(RR / Ms) / (2 pi)``, damping ratio ``zeta = Cs / sqrt(4 Ks Ms)`` and damped frequency
``fd = fn sqrt(1 - zeta^2)`` (0 when zeta >= 1). On the full car ``Ms`` is the axle-load share
of the body mass per corner: front ``Ms b / (a + b) / 2``, rear ``Ms a / (a + b) / 2``.

Pitch and roll (our formulas; the paper names these frequencies in g19, g20 but gives none):
with the corner ride rates RRf, RRr, the body's pitch stiffness about the CG is
``k_theta = 2 (RRf a^2 + RRr b^2)`` and its roll stiffness ``k_phi = 2 (w/2)^2 (RRf + RRr)``;
``f_pitch = sqrt(k_theta / Iyy) / (2 pi)``, ``f_roll = sqrt(k_phi / Ixx) / (2 pi)``. Their damping
ratios use ``c_theta = 2 (Csf a^2 + Csr b^2)`` and ``c_phi = 2 (w/2)^2 (Csf + Csr)``:
``zeta = c / (2 sqrt(k I))``. These are single-mode estimates that ignore heave-pitch coupling
(exact only when RRf a = RRr b).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from . import comfort
from .models import FULL_CAR_CORNERS, mode_margins, quarter_car, with_weighting
from .parameters import GRAVITY, FullCarParameters, QuarterCarParameters
from .simulation import lyapunov_tail, simulate

SETTLING_BAND = 0.02


# ---------------------------------------------------------------------------------------------
# frequencies (paper section 4.2)

def ride_rate(ks, kt):
    """Springs in series: RR = Ks Kt / (Ks + Kt) (N/m)."""
    ks, kt = np.asarray(ks, float), np.asarray(kt, float)
    return ks * kt / (ks + kt)


def ride_frequency(ks, kt, ms):
    """fn = sqrt(RR / Ms) / (2 pi) (Hz)."""
    return np.sqrt(ride_rate(ks, kt) / ms) / (2 * np.pi)


def damping_ratio(cs, ks, ms):
    """zeta = Cs / sqrt(4 Ks Ms) (as printed in section 4.2: the suspension spring, not RR)."""
    return np.asarray(cs, float) / np.sqrt(4 * np.asarray(ks, float) * ms)


def damped_frequency(fn, zeta):
    """fd = fn sqrt(1 - zeta^2) (Hz); 0 for zeta >= 1 (no oscillation)."""
    zeta = np.asarray(zeta, float)
    return np.asarray(fn, float) * np.sqrt(np.clip(1 - zeta ** 2, 0, None))


def quarter_car_frequencies(params: QuarterCarParameters, ks=None, cs=None) -> dict:
    """Ride rate, ride and damped frequency and damping ratio of the quarter car."""
    ks = params.ks if ks is None else np.asarray(ks, float)
    cs = params.cs if cs is None else np.asarray(cs, float)
    fn = ride_frequency(ks, params.kt, params.ms)
    zeta = damping_ratio(cs, ks, params.ms)
    return {"ride_rate": ride_rate(ks, params.kt), "ride_frequency": fn,
            "damping_ratio": zeta, "damped_frequency": damped_frequency(fn, zeta)}


def corner_sprung_masses(params: FullCarParameters) -> tuple[float, float]:
    """Axle-load share of the body mass per corner: (front, rear) in kg."""
    L = params.a + params.b
    return params.ms * params.b / L / 2, params.ms * params.a / L / 2


def full_car_frequencies(params: FullCarParameters, ksf=None, ksr=None, csf=None,
                         csr=None) -> dict:
    """Front and rear ride/damped frequencies, damping ratios, and pitch and roll frequencies
    of the passive springs and dampers (:func:`corner_frequencies` with each axle's values)."""
    ksf = params.ksf if ksf is None else np.asarray(ksf, float)
    ksr = params.ksr if ksr is None else np.asarray(ksr, float)
    csf = params.csf if csf is None else np.asarray(csf, float)
    csr = params.csr if csr is None else np.asarray(csr, float)
    corners = corner_frequencies(params, np.stack(np.broadcast_arrays(ksf, ksf, ksr, ksr), -1),
                                 np.stack(np.broadcast_arrays(csf, csf, csr, csr), -1))
    out = {}
    for axle, c in (("front", 0), ("rear", 2)):
        for key in ("ride_rate", "ride_frequency", "damping_ratio", "damped_frequency"):
            out[f"{axle}_{key}"] = corners[key][..., c]
    out.update({k: v for k, v in corners.items() if k.startswith(("pitch", "roll"))})
    return out


def corner_frequencies(params: FullCarParameters, ks, cs) -> dict:
    """The paper's section 4.2 formulas per corner of the full car, for springs ``ks`` and
    dampers ``cs`` of shape (..., 4) in the order fl, fr, rl, rr: ``ride_rate``,
    ``ride_frequency``, ``damping_ratio`` and ``damped_frequency`` (..., 4), each corner with
    its axle-load share of the body mass; and the pitch and roll frequencies, damping ratios
    and damped frequencies (...,) of the body on the corners' ride rates and dampers, with
    the lever arms of eq. 2.12 (``k_theta = sum RR x^2``, ``k_phi = sum RR (w/2)^2``; see the
    module docstring)."""
    ks, cs = np.asarray(ks, float), np.asarray(cs, float)
    mf, mr = corner_sprung_masses(params)
    mass = np.array([mf, mf, mr, mr])
    fn = ride_frequency(ks, params.kt, mass)
    zeta = damping_ratio(cs, ks, mass)
    out = {"ride_rate": ride_rate(ks, params.kt), "ride_frequency": fn,
           "damping_ratio": zeta, "damped_frequency": damped_frequency(fn, zeta)}
    arm = np.array([params.a, params.a, params.b, params.b])
    half_track = params.w / 2
    for mode, lever, inertia in (("pitch", arm, params.iyy), ("roll", half_track, params.ixx)):
        k = (out["ride_rate"] * lever ** 2).sum(axis=-1)
        c = (cs * lever ** 2).sum(axis=-1)
        fn = np.sqrt(k / inertia) / (2 * np.pi)
        zeta = c / (2 * np.sqrt(k * inertia))
        out[f"{mode}_frequency"] = fn
        out[f"{mode}_damping_ratio"] = zeta
        out[f"{mode}_damped_frequency"] = damped_frequency(fn, zeta)
    return out


def closed_loop_frequencies(system) -> dict:
    """The section 4.2 formulas on the closed loop's equivalent suspension: each corner's
    spring ``Ks + Kp`` and damper ``Cs + Kd`` (the PID's P and D terms act as a spring and a
    damper in parallel with the passive ones, docs/decisions.md §4). A smooth function of the
    design, so a small change of a design moves these frequencies a little (unlike picking
    the closed loop's eigenmodes, which can jump from one mode to another). The I term is left
    out: at the ride frequency it acts as a negative damper, ``-Ki / omega^2``, whose effect
    the mode constraints (``models.mode_margins``) see on the exact eigenvalues.

    Quarter car: ``{"body": fd}``; full car: ``{"fl": fd, ..., "rr": fd, "pitch": fd,
    "roll": fd}``, damped frequencies in Hz, one per design."""
    p, d = system.params, system.designs                 # design arrays of N (or N x 4)
    gain = {g: d.get(g, 0.0) for g in ("kp", "kd")}
    if system.model == "quarter":
        fr = quarter_car_frequencies(p, d["ks"] + gain["kp"], d["cs"] + gain["kd"])
        return {"body": fr["damped_frequency"]}
    axle = lambda front, rear: np.stack([front, front, rear, rear], axis=-1)
    ks = axle(d["ksf"], d["ksr"]) + gain["kp"]
    cs = axle(d["csf"], d["csr"]) + gain["kd"]
    fr = corner_frequencies(p, ks, cs)
    out = {c: fr["damped_frequency"][:, i] for i, c in enumerate(FULL_CAR_CORNERS)}
    out.update(pitch=fr["pitch_damped_frequency"], roll=fr["roll_damped_frequency"])
    return out


# ---------------------------------------------------------------------------------------------
# frequencies of the closed loop (eigenvalues and eigenvectors of the model itself)

def body_modes(system) -> dict:
    """Damped frequency (Hz) and damping ratio of the body's modes of the closed loop, per
    design, as ``{name: (f, zeta)}``: ``"body"`` for the quarter car; ``"heave"``,
    ``"pitch"`` and ``"roll"`` and the four corners' ride modes ``"fl"`` ... ``"rr"`` for the
    full car.

    A mode is an eigenvector of the car's own states (``system.mechanical``: PID integrators
    included, road and filter states left out), one per complex pair or real eigenvalue, with
    ``f = |Im lambda| / 2 pi`` (0 for a real, overdamped one) and ``zeta = -Re lambda /
    |lambda|``; its share of a degree of freedom is its kinetic energy there, ``m_j |v_j|^2``
    over the velocity states. The quarter car's body mode, and the full car's heave, pitch
    and roll modes, are the modes with the largest share on ``zs``, ``z``, ``theta`` and
    ``phi``, an oscillating mode with more than half its energy there taking precedence over
    a real one (the PID's slow integral mode moves the body almost alone, without ringing). A corner's ride mode, the closed-loop counterpart of the paper's front and rear
    ride frequencies (section 4.2), is the body mode of that corner as a quarter car: its
    share of the body mass (front ``Ms b / (a + b) / 2``, rear ``Ms a / (a + b) / 2``), its
    spring, damper and PID, the wheel and the tyre. With zero gains these are the passive
    car's frequencies, which the paper's formulas estimate (tests/test_metrics.py).
    """
    if system.model == "quarter":
        return {"body": _dominant_modes(system, ["zs"])["zs"]}
    modes = _dominant_modes(system, ["z", "theta", "phi"])
    out = {"heave": modes["z"], "pitch": modes["theta"], "roll": modes["phi"]}
    p, d = system.params, system.designs
    n = system.n_designs
    gains = {g: d[g] if g in d else np.zeros((n, 4)) for g in ("kp", "ki", "kd")}
    for axle, corners, mass in (("f", (0, 1), corner_sprung_masses(p)[0]),
                                ("r", (2, 3), corner_sprung_masses(p)[1])):
        corner_car = QuarterCarParameters(ms=mass, mu=p.mu, ks=getattr(p, f"ks{axle}"),
                                          cs=getattr(p, f"cs{axle}"), kt=p.kt, ct=p.ct)
        two = lambda v: np.concatenate([v, v])                      # left, then right
        qc = quarter_car(corner_car, ks=two(d[f"ks{axle}"]), cs=two(d[f"cs{axle}"]),
                         **{g: np.concatenate([gains[g][:, c] for c in corners])
                            for g in gains})
        f, zeta = _dominant_modes(qc, ["zs"])["zs"]
        for side, c in enumerate(corners):
            out[FULL_CAR_CORNERS[c]] = (f[side * n:(side + 1) * n], zeta[side * n:(side + 1) * n])
    return out


def _dominant_modes(system, dofs) -> dict:
    """For each degree of freedom in ``dofs``: (f, zeta) of the mode with the largest share
    of kinetic energy on it (see :func:`body_modes`)."""
    idx = np.flatnonzero(system.mechanical)
    A = system.A[:, idx[:, None], idx[None, :]].copy()
    read_out = np.nonzero(np.all(A == 0, axis=1))               # Ki = 0: an integrator that
    A[read_out[0], read_out[1], read_out[1]] = -1.0             # feeds nothing back (no share)
    lam, V = np.linalg.eig(A)
    local = {name: i for i, name in enumerate(np.array(system.state_names)[idx])}
    p = system.params
    masses = ({"zs": p.ms, "zu": p.mu} if system.model == "quarter" else
              {"z": p.ms, "theta": p.iyy, "phi": p.ixx,
               **{f"zu_{c}": p.mu for c in system.corners}})
    energy = {dof: m * np.abs(V[:, local[dof + "_dot"], :]) ** 2 for dof, m in masses.items()}
    total = sum(energy.values())
    frequency = np.abs(lam.imag) / (2 * np.pi)
    zeta = -lam.real / np.abs(lam)
    out = {}
    for dof in dofs:
        share = np.divide(energy[dof], total, out=np.zeros_like(total), where=total > 0)
        # an oscillating mode mostly on this freedom wins over a real one (a PID's slow
        # integral mode moves the body almost alone, but does not make it ring)
        score = share + ((lam.imag > 0) & (share > 0.5))
        score[lam.imag < 0] = -1.0                              # one of each conjugate pair
        k = np.argmax(score, axis=1)[:, None]
        out[dof] = (np.take_along_axis(frequency, k, axis=1)[:, 0],
                    np.take_along_axis(zeta, k, axis=1)[:, 0])
    return out


# ---------------------------------------------------------------------------------------------
# response metrics (vectorised over designs)

def _masked(result, values):
    """+inf for unstable designs."""
    return np.where(result.stable, values, np.inf)


def peak(result, name):
    """max |y(t)| over the horizon, per design."""
    return _masked(result, np.abs(result[name]).max(axis=1))


def rms(result, name):
    """sqrt(mean y(t)^2) over the horizon's samples, per design (depends on the horizon)."""
    return _masked(result, np.sqrt(np.mean(result[name] ** 2, axis=1)))


SETTLING_LIMIT = 600.0      # s: the longest run settling_time extends a simulation to
SETTLING_DEFINITIONS = ("start", "end_of_input")


def settling_time(result, name, band: float = SETTLING_BAND, since: str = "start"):
    """Time until |y| stays within ``band`` (2 %) of its peak, per design.

    ``since="start"`` (default): counted from t = 0, the time after which |y| stays inside
    the band, the last sample outside it plus one step, on a run extended until the signal
    has settled: a design still outside the band at the end of the horizon is simulated again
    on the same road with the horizon doubled, up to ``SETTLING_LIMIT`` (600 s), and gets
    +inf only if it has not settled by then. So a stable design reports neither 0 (it moved)
    nor inf. This is what the paper's "VST from 25 to 7 s" can be compared with: a time from
    the start of the run. The band is around the final value 0 (the road returns to its
    starting level); a signal that never moves (peak below 1e-15) settles at 0.

    ``since="end_of_input"``: the earlier definition, counted from the last wheel leaving
    the last bump (``road.end_of_input``), on the run as simulated: 0 if the signal is inside
    the band by then, +inf if it is still outside at the end of the horizon.

    Unstable designs get +inf.
    """
    if since not in SETTLING_DEFINITIONS:
        raise ValueError(f"parameter 'since' must be one of {SETTLING_DEFINITIONS}; "
                         f"got {since!r}")
    if not (isinstance(band, (int, float)) and 0 < band < 1):
        raise ValueError(f"parameter 'band' must be a number in (0, 1); got {band!r}")
    settle = _settling(result.t, result[name], band)
    if since == "end_of_input":
        return _masked(result, np.maximum(settle - result.road.end_of_input, 0.0))
    road = result.road
    late = np.flatnonzero(np.isinf(settle) & result.stable)
    while late.size and road.settings is not None and road.settings.horizon < SETTLING_LIMIT:
        road = road.with_horizon(min(2 * road.settings.horizon, SETTLING_LIMIT))
        longer = simulate(result.system.subset(late), road, outputs=[name])
        settle[late] = _settling(road.t, longer[name], band)
        late = late[np.isinf(settle[late])]
    return _masked(result, settle)


def _settling(t, y, band):
    """Per row of y (N, T): t of the sample after the last one outside ``band`` of the row's
    peak |y| (+inf if the last sample is outside; 0 if none is)."""
    y = np.abs(y)
    peak = y.max(axis=1, keepdims=True)
    outside = (y > band * peak) & (peak > 1e-15)
    T = y.shape[1]
    last = T - 1 - np.argmax(outside[:, ::-1], axis=1)
    settle = np.where(outside.any(axis=1), t[np.minimum(last + 1, T - 1)], 0.0)
    return np.where(outside[:, -1], np.inf, settle)


def response_metrics(result) -> "pandas.DataFrame":
    """Table of the standard metrics, one row per design (quarter or full car), SI units
    (angles in rad; ``report.readable`` shows them with names, units and angles in degrees).

    With the Wk-weighted body acceleration among the outputs (``models.with_weighting``) the
    table adds its RMS ``a_w``, MTVV and VDV (ISO 2631-1, ``comfort``).
    """
    corners = result.system.corners
    body = "zs" if result.system.model == "quarter" else "z"
    cols = {
        "rms_sprung_acc": rms(result, f"{body}_acc"),
        "peak_sprung_acc": peak(result, f"{body}_acc"),
        "peak_jerk": peak(result, f"{body}_jerk"),
        "peak_sprung_disp": peak(result, body),
        "peak_sprung_vel": peak(result, f"{body}_dot"),
    }
    weighted = f"{body}_acc_Wk"
    if weighted in result.names:
        signal = result[weighted]
        cols["a_w"] = _masked(result, comfort.rms(signal))
        cols["mtvv"] = _masked(result, comfort.mtvv(signal, result.road.dt))
        cols["vdv"] = _masked(result, comfort.vdv(signal, result.road.dt))
    if result.system.model == "quarter":
        cols.update({
            "peak_travel": peak(result, "travel_qc"),
            "peak_tyre_deflection": peak(result, "tyre_deflection_qc"),
            "peak_unsprung_disp": peak(result, "zu"),
            "peak_unsprung_vel": peak(result, "zu_dot"),
            "peak_unsprung_acc": peak(result, "zu_acc"),
            "rms_unsprung_acc": rms(result, "zu_acc"),
            "peak_force": peak(result, "force_qc"),
            "settling_time": settling_time(result, "zs"),
        })
    else:
        cols.update({
            "peak_pitch": peak(result, "theta"),
            "peak_roll": peak(result, "phi"),
            "peak_pitch_rate": peak(result, "theta_dot"),
            "peak_roll_rate": peak(result, "phi_dot"),
            "peak_pitch_acc": peak(result, "theta_acc"),
            "peak_roll_acc": peak(result, "phi_acc"),
            "rms_pitch_acc": rms(result, "theta_acc"),
            "rms_roll_acc": rms(result, "phi_acc"),
        })
        for kind, name in (("travel", "travel_{}"), ("tyre_deflection", "tyre_deflection_{}"),
                           ("unsprung_disp", "zu_{}"), ("force", "force_{}")):
            for c in corners:
                cols[f"peak_{kind}_{c}"] = peak(result, name.format(c))
        for c in corners:
            cols[f"rms_unsprung_acc_{c}"] = rms(result, f"zu_{c}_acc")
        cols["settling_time"] = settling_time(result, "z")
        cols["settling_time_pitch"] = settling_time(result, "theta")
        cols["settling_time_roll"] = settling_time(result, "phi")
        cols["settling_time_pitch_acc"] = settling_time(result, "theta_acc")
    frame = pd.DataFrame(cols)
    frame.insert(0, "stable", result.stable)
    return frame


def compare_designs(objective, designs: dict) -> "pandas.DataFrame":
    """:func:`response_metrics` of named designs on the objective's road, one row each, with
    the ISO 2631-1 comfort measures of the body's Wk-weighted acceleration, the share of that
    signal's energy that comes after the horizon (its exact tail, ``simulation.lyapunov_tail``)
    and the closed loop's mode margins (``models.mode_margins``: the slowest decay rate, the
    smallest damping ratio, and whether the design is near the stability boundary).

    ``designs`` maps a label to a design as a dict of the objective's variables; variables a
    design does not name take the vehicle's value (springs, dampers) or 0 (gains), so ``{}``
    is the passive car of Table 2.
    """
    X = np.array([objective.design_vector(d) for d in designs.values()])
    system = objective.system(X)
    body = "zs_acc" if system.model == "quarter" else "z_acc"
    weighted = with_weighting(system, body, "Wk")
    result = simulate(weighted, objective.road, outputs=[*system.outputs, f"{body}_Wk"])
    table = response_metrics(result)
    run = np.sum(result[f"{body}_Wk"] ** 2, axis=1)
    tail = lyapunov_tail(weighted, [f"{body}_Wk"], np.ones(1), result.final_state,
                         objective.road.dt, result.stable)
    table["energy_after_horizon"] = np.where(result.stable, tail / np.maximum(run + tail, 1e-300),
                                             np.nan)
    margins = mode_margins(system)
    table["slowest_decay_rate"] = margins["decay_rate"]
    table["smallest_damping_ratio"] = margins["damping_ratio"]
    table["near_boundary"] = margins["near_boundary"]
    for name, values in outside_model(result, objective.limits).items():
        table[name] = values
    table.index = list(designs)
    return table


def outside_model(result, limits: dict) -> dict:
    """How far each design of a simulation goes towards the edges of the linear model's range,
    as columns (N,), the worst corner's: ``travel_to_limit``, the peak suspension travel over
    the 0.127 m limit (where the bump stops are); ``tyre_rise_to_static``, the wheel's
    greatest rise above the road over the tyre's static deflection (above 1 the linear tyre
    pulls on the road: a real one leaves it; the tyre damping's force is left out, 2 N s/m
    in Table 2); ``force_to_limit``, the peak actuator force over
    the paper's limit (400 N on the quarter car, 1000 N front and 1500 N rear on the full
    car; ``limits``: ``objectives.LIMITS``); and ``within_model``: stable, and each ratio at
    most 1. NaN for unstable designs."""
    p, corners = result.system.params, result.system.corners
    if result.system.model == "quarter":
        loads, force_limits = [p.ms + p.mu], [limits["force_qc"]]
    else:
        front, rear = corner_sprung_masses(p)
        loads = [front + p.mu, front + p.mu, rear + p.mu, rear + p.mu]
        force_limits = [limits["force_front"]] * 2 + [limits["force_rear"]] * 2
    static = np.array(loads) * GRAVITY / p.kt                  # static tyre deflection, m
    travel = np.stack([peak(result, f"travel_{c}") for c in corners], axis=1)
    rise = np.stack([result[f"tyre_deflection_{c}"].max(axis=1) for c in corners], axis=1)
    force = np.stack([peak(result, f"force_{c}") for c in corners], axis=1)
    ratios = {"travel_to_limit": (travel / limits["travel"]).max(axis=1),
              "tyre_rise_to_static": (rise / static).max(axis=1),
              "force_to_limit": (force / np.array(force_limits)).max(axis=1)}
    ratios = {k: np.where(result.stable, v, np.nan) for k, v in ratios.items()}
    within = result.stable & np.all([np.nan_to_num(v) <= 1.0 for v in ratios.values()], axis=0)
    return {**ratios, "within_model": within}
